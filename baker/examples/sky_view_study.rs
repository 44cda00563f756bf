//! A measurement, not a check (a study example; nothing asserted): where the error of the per-frame
//! sky-view table (runtime/src/sample/sky_view.rs) comes from, and the curves behind its size,
//! mapping and march (the numbers quoted in its docs). A replica of its march and table with
//! knobs — node placement (t = d·x², x³, linear), midpoint vs Simpson, the optical-depth
//! table's vs an exact sun transmittance, f16 vs f32 texels, table size, the zenith mapping's
//! horizon row, exponent and stretch — each row of the printout is one variant's RMS / max
//! relative error vs the float64 reference over the cases of tests/tests/sky_view.rs (which
//! checks the shipped code itself; its numbers equal this replica's "64x288 simpson 48" row
//! with f16 value + residual ≈ f32). `STUDY=a` march, `s` Simpson, `m`, `c`, `d` mappings,
//! `f` the shipped mapping's curves, `b` sizes at the former mapping:
//! `STUDY=f cargo run --release -p skylut-baker --example sky_view_study`.

use rayon::prelude::*;
use skylut::geometry::{altitude_along_ray, horizon_mu, radius_along_ray, sun_mu_along_ray, sun_visible_fraction};
use skylut::glam::{DVec3, Vec3};
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::sky_view::{azimuth_cosine, sky_view_angles, sky_view_ray, sky_view_texel_pair, sky_view_uv, SkyViewRay};
use skylut::Sky;
use skylut_baker::accuracy::{error_stats_above_peak, sky_view_case_views, SKY_VIEW_CASES};
use skylut_baker::reference::{sky_sample, Samples};

const SAMPLES: Samples = Samples { optical_depth: 1024, view: 256, sun: 128 };

/// RMS and max relative error over the channels above 10⁻⁴ of the case's largest reference
/// (the metric of tests/tests/sky_view.rs).
fn errors(pairs: &[([f64; 3], [f64; 3])]) -> (f64, f64) {
    let stats = error_stats_above_peak(pairs, 1e-4);
    (stats.rms, stats.max)
}

#[derive(Clone, Copy, Debug)]
enum Nodes {
    Square,   // t = d x², midpoint
    Cube,     // t = d x³
    Linear,
}

#[derive(Clone, Copy, Debug)]
struct Opts {
    steps: u32,
    nodes: Nodes,
    exact_sun: bool,
    mid_x: bool, // evaluate at t(x_mid) instead of t midpoint
    simpson: bool,
}

fn march(sky: &Sky, height: f64, mu: f64, mu_s: f64, cos_phi: f64, o: Opts) -> [[f64; 3]; 2] {
    let a = sky.atmosphere();
    let Some(SkyViewRay { entry: e, r, length: d, .. }) = sky_view_ray(sky, height, mu, mu_s, cos_phi) else { return [[0.0; 3]; 2] };
    let bottom = a.bottom_radius;
    let n = o.steps as f64;
    let tx = |x: f64| match o.nodes {
        Nodes::Square => d * x * x,
        Nodes::Cube => d * x * x * x,
        Nodes::Linear => d * x,
    };
    let mut rayleigh = [0.0f64; 3];
    let mut mie = [0.0f64; 3];
    if o.simpson {
        // Composite Simpson in x over m (even) intervals, t = t(x); the optical depth to each
        // node by the 3-point rule h/12(−f₋₁ + 8f₀ + 5f₁) (trapezoid on the first interval).
        let m = (o.steps + 1) & !1;
        let hx = 1.0 / m as f64;
        let dtx = |x: f64| match o.nodes {
            Nodes::Square => 2.0 * d * x,
            Nodes::Cube => 3.0 * d * x * x,
            Nodes::Linear => d,
        };
        let mut tau = [0.0f64; 3];
        let mut f_prev = [0.0f64; 3];
        let mut f_prev2 = [0.0f64; 3];
        for k in 0..=m {
            let x = k as f64 * hx;
            let t = tx(x);
            let r_t = radius_along_ray(r, e.mu, t);
            let h = altitude_along_ray(r, e.mu, t, bottom).max(0.0);
            let extinction = a.extinction_at(h);
            let jac = dtx(x);
            let f: [f64; 3] = std::array::from_fn(|c| extinction[c] * jac);
            if k == 1 {
                for c in 0..3 { tau[c] += 0.5 * hx * (f_prev[c] + f[c]); }
            } else if k > 1 {
                for c in 0..3 { tau[c] += hx / 12.0 * (-f_prev2[c] + 8.0 * f_prev[c] + 5.0 * f[c]); }
            }
            f_prev2 = f_prev;
            f_prev = f;
            let (beta_r, beta_m) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
            let mu_s_t = sun_mu_along_ray(r, e.mu_s, e.nu, t, r_t);
            let sun_t = sun_tr(sky, r_t, mu_s_t, o.exact_sun);
            let wk = hx / 3.0 * if k == 0 || k == m { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 };
            for c in 0..3 {
                let g = wk * jac * (-tau[c]).exp() * a.solar_irradiance[c] * sun_t[c];
                rayleigh[c] += g * beta_r[c];
                mie[c] += g * beta_m[c];
            }
        }
        return [rayleigh, mie];
    }
    let mut transmittance = [1.0f64; 3];
    for i in 0..o.steps {
        let (x0, x1) = (i as f64 / n, (i + 1) as f64 / n);
        let (t0, t1) = (tx(x0), tx(x1));
        let t = if o.mid_x { tx(0.5 * (x0 + x1)) } else { 0.5 * (t0 + t1) };
        let dt = t1 - t0;
        let r_t = radius_along_ray(r, e.mu, t);
        let h = altitude_along_ray(r, e.mu, t, bottom).max(0.0);
        let extinction = a.extinction_at(h);
        let (beta_r, beta_m) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
        let mu_s_t = sun_mu_along_ray(r, e.mu_s, e.nu, t, r_t);
        let sun_t = sun_tr(sky, r_t, mu_s_t, o.exact_sun);
        for c in 0..3 {
            let step = (-extinction[c] * dt).exp();
            let integral = if extinction[c] > 0.0 { (1.0 - step) / extinction[c] } else { dt };
            let weight = transmittance[c] * a.solar_irradiance[c] * sun_t[c] * integral;
            rayleigh[c] += weight * beta_r[c];
            mie[c] += weight * beta_m[c];
            transmittance[c] *= step;
        }
    }
    [rayleigh, mie]
}

fn sun_tr(sky: &Sky, r_t: f64, mu_s_t: f64, exact: bool) -> [f64; 3] {
    let a = sky.atmosphere();
    let bottom = a.bottom_radius;
    let rr = r_t.max(bottom);
    if exact {
        return skylut_baker::reference::sun_transmittance(a, rr, mu_s_t, 256);
    }
    let fraction = sun_visible_fraction(rr, mu_s_t, bottom, a.sun_angular_radius);
    sky.luts().sun_transmittance(rr, mu_s_t).map(|t| fraction * t)
}

#[derive(Clone, Copy)]
struct Map { vh: f64, p: f64, k: f64 }
/// The former mapping: horizon at v = ½, square root, k = 4/π.
const MAP0: Map = Map { vh: 0.5, p: 0.5, k: 4.0 / std::f64::consts::PI };
/// The shipped one (skylut::sky_view): horizon at v = ⅔, square root, k = 2.
const SHIPPED: Map = Map { vh: 2.0 / 3.0, p: 0.5, k: 2.0 };
fn st(x: f64, k: f64) -> f64 { k * x / (1.0 + (k - 1.0) * x) }
fn ust(y: f64, k: f64) -> f64 { y / (k - (k - 1.0) * y) }
fn uv_of(m: Map, r: f64, bottom: f64, mu: f64, cos_phi: f64) -> [f64; 2] {
    let mu_h = horizon_mu(r.max(bottom), bottom);
    let mu = mu.clamp(-1.0, 1.0);
    let v = if mu > mu_h {
        let x = 1.0 - ((1.0 - mu) / (1.0 - mu_h)).min(1.0).sqrt();
        m.vh * (1.0 - st(x, m.k).max(0.0).powf(m.p))
    } else {
        let x = 1.0 - ((1.0 + mu) / (1.0 + mu_h).max(1e-12)).min(1.0).sqrt();
        m.vh + (1.0 - m.vh) * st(x, m.k).max(0.0).powf(m.p)
    };
    [sky_view_uv(r, bottom, mu, cos_phi)[0], v]
}
fn angles_of(m: Map, r: f64, bottom: f64, uv: [f64; 2]) -> (f64, f64) {
    let mu_h = horizon_mu(r.max(bottom), bottom);
    let (_, cos_phi) = sky_view_angles(r, bottom, uv);
    let v = uv[1];
    let mu = if v < m.vh {
        let c = 1.0 - v / m.vh;
        let t = 1.0 - ust(c.powf(1.0 / m.p), m.k);
        1.0 - t * t * (1.0 - mu_h)
    } else {
        let c = (v - m.vh) / (1.0 - m.vh);
        let t = 1.0 - ust(c.powf(1.0 / m.p), m.k);
        t * t * (1.0 + mu_h) - 1.0
    };
    (mu.clamp(-1.0, 1.0), cos_phi)
}

struct Table {
    map: Map,
    size: [u32; 2],
    radius: f64,
    bottom: f64,
    texels: Vec<[[f64; 3]; 2]>,
}

fn table(sky: &Sky, map: Map, height: f64, sun: DVec3, size: [u32; 2], o: Opts, f16: bool) -> Table {
    let a = sky.atmosphere();
    let radius = a.bottom_radius + height;
    let idx: Vec<_> = (0..size[1]).flat_map(|j| (0..size[0]).map(move |i| (i, j))).collect();
    let texels = idx
        .par_iter()
        .map(|&(i, j)| {
            let uv = [i as f64 / (size[0] - 1) as f64, j as f64 / (size[1] - 1) as f64];
            let (mu, cos_phi) = angles_of(map, radius, a.bottom_radius, uv);
            let t = march(sky, height, mu, sun.z, cos_phi, o);
            if f16 { t.map(|p| p.map(|v| half::f16::from_f64(v).to_f64())) } else { t }
        })
        .collect();
    Table { map, size, radius, bottom: a.bottom_radius, texels }
}

impl Table {
    fn parts(&self, view: DVec3, sun: DVec3) -> [[f64; 3]; 2] {
        let [u, v] = uv_of(self.map, self.radius, self.bottom, view.z, azimuth_cosine(view, sun));
        let (w, h) = (self.size[0], self.size[1]);
        let (i0, i1, wu) = sky_view_texel_pair(u, w);
        let (j0, j1, wv) = sky_view_texel_pair(v, h);
        let at = |i: u32, j: u32| self.texels[(j * w + i) as usize];
        let mut out = [[0.0; 3]; 2];
        for p in 0..2 {
            for c in 0..3 {
                let top = at(i0, j0)[p][c] * (1.0 - wu) + at(i1, j0)[p][c] * wu;
                let below = at(i0, j1)[p][c] * (1.0 - wu) + at(i1, j1)[p][c] * wu;
                out[p][c] = top * (1.0 - wv) + below * wv;
            }
        }
        out
    }
}

fn combine(sky: &Sky, parts: [[f64; 3]; 2], nu: f64) -> [f64; 3] {
    let a = sky.atmosphere();
    let (pr, pm) = (rayleigh_phase(nu), mie_phase(a.mie_phase, a.mie_g, nu));
    std::array::from_fn(|c| parts[0][c] * pr + parts[1][c] * pm)
}

struct Case {
    name: &'static str,
    height: f64,
    sun: DVec3,
    views: Vec<DVec3>,
    reference: Vec<[f64; 3]>,
    lut4d: (f64, f64),
}

fn cases(sky: &Sky) -> Vec<Case> {
    let a = sky.atmosphere();
    let mut out = Vec::new();
    for (name, height, sun_zenith) in SKY_VIEW_CASES {
        let height = height as f64;
        let sz = sun_zenith.to_radians();
        let sun32 = Vec3::new(sz.sin() as f32, 0.0, sz.cos() as f32);
        let sun = sun32.as_dvec3();
        let views: Vec<DVec3> = sky_view_case_views(a, height, sun32).iter().map(|v| v.as_dvec3()).collect();
        let reference: Vec<_> = views
            .par_iter()
            .map(|v| sky_sample(a, height, v.z, sun.z, v.dot(sun), None, SAMPLES).radiance)
            .collect();
        let pairs: Vec<_> = views
            .iter()
            .zip(&reference)
            .map(|(v, r)| (sky.sky_radiance(height as f32, v.as_vec3(), sun32).as_dvec3().to_array(), *r))
            .collect();
        let lut4d = errors(&pairs);
        out.push(Case { name, height, sun, views, reference, lut4d });
    }
    out
}

fn report(sky: &Sky, cases: &[Case], label: &str, map: Map, size: Option<[u32; 2]>, o: Opts, f16: bool) {
    let mut line = format!("{label:42}");
    for c in cases {
        let values: Vec<[f64; 3]> = match size {
            None => c
                .views
                .par_iter()
                .map(|v| {
                    let cos_phi = azimuth_cosine(*v, c.sun);
                    combine(sky, march(sky, c.height, v.z, c.sun.z, cos_phi, o), v.dot(c.sun))
                })
                .collect(),
            Some(size) => {
                let t = table(sky, map, c.height, c.sun, size, o, f16);
                c.views.iter().map(|v| combine(sky, t.parts(*v, c.sun), v.dot(c.sun))).collect()
            }
        };
        let pairs: Vec<_> = values.into_iter().zip(c.reference.iter().copied()).collect();
        let (rms, max) = errors(&pairs);
        line += &format!(" | {rms:.1e} {max:.1e}");
    }
    println!("{line}");
}

fn main() {
    let mut luts = Sky::earth().luts().clone();
    luts.set_multiple(None);
    let sky = Sky::new(luts);
    let cases = cases(&sky);
    let mut head = format!("{:42}", "variant");
    for c in &cases {
        head += &format!(" | {:15}", c.name);
    }
    println!("{head}");
    let mut line = format!("{:42}", "4D");
    for c in &cases {
        line += &format!(" | {:.1e} {:.1e}", c.lut4d.0, c.lut4d.1);
    }
    println!("{line}");
    let base = Opts { steps: 64, nodes: Nodes::Square, exact_sun: false, mid_x: false, simpson: false };
    let which = std::env::var("STUDY").unwrap_or_default();
    if which.contains('a') {
        report(&sky, &cases, "former table 64x144 f16", MAP0, Some([64, 144]), base, true);
        report(&sky, &cases, "table 64x144 f32", MAP0, Some([64, 144]), base, false);
        for steps in [32, 64, 128, 256, 1024] {
            report(&sky, &cases, &format!("direct march {steps} sq"), MAP0, None, Opts { steps, ..base }, false);
        }
        report(&sky, &cases, "direct march 64 sq exact sun", MAP0, None, Opts { exact_sun: true, ..base }, false);
        report(&sky, &cases, "direct march 1024 sq exact sun", MAP0, None, Opts { steps: 1024, exact_sun: true, ..base }, false);
        report(&sky, &cases, "direct march 64 sq mid_x", MAP0, None, Opts { mid_x: true, ..base }, false);
        report(&sky, &cases, "direct march 64 cube", MAP0, None, Opts { nodes: Nodes::Cube, ..base }, false);
        report(&sky, &cases, "direct march 64 linear", MAP0, None, Opts { nodes: Nodes::Linear, ..base }, false);
    }
    if which.contains('s') {
        for steps in [16, 24, 32, 48, 64, 128] {
            report(&sky, &cases, &format!("direct simpson {steps} sq"), MAP0, None, Opts { steps, simpson: true, ..base }, false);
        }
        report(&sky, &cases, "direct simpson 32 cube", MAP0, None, Opts { steps: 32, simpson: true, nodes: Nodes::Cube, ..base }, false);
        report(&sky, &cases, "direct simpson 32 sq exact", MAP0, None, Opts { steps: 32, simpson: true, exact_sun: true, ..base }, false);
    }
    if which.contains('m') {
        let fine = Opts { steps: 512, ..base };
        for rows in [144, 288] {
            for (vh, p, k) in [(0.5, 0.5, 4.0 / std::f64::consts::PI), (0.5, 0.5, 1.0), (0.5, 0.5, 2.0), (0.5, 0.4, 1.27), (0.5, 0.6, 1.27), (0.5, 0.7, 1.27), (0.5, 1.0, 1.27), (0.6655, 0.5, 1.27), (0.75, 0.5, 1.27)] {
                let map = Map { vh, p, k };
                report(&sky, &cases, &format!("rows {rows} vh {vh} p {p} k {k:.2}"), map, Some([64, rows]), fine, false);
            }
        }
    }
    if which.contains('c') {
        for (rows, vh, p, k, steps) in [
            (288u32, 191.5 / 287.0, 0.5, 1.27, 512u32),
            (288, 191.5 / 287.0, 0.4, 1.27, 512),
            (288, 191.5 / 287.0, 0.5, 2.0, 512),
            (288, 191.5 / 287.0, 0.45, 1.6, 512),
            (256, 170.5 / 255.0, 0.5, 1.27, 512),
            (256, 170.5 / 255.0, 0.45, 1.6, 512),
            (288, 191.5 / 287.0, 0.5, 1.27, 32),
            (288, 191.5 / 287.0, 0.5, 1.27, 40),
            (288, 191.5 / 287.0, 0.5, 1.27, 48),
            (288, 191.5 / 287.0, 0.45, 1.6, 40),
        ] {
            let map = Map { vh, p, k };
            let o = if steps == 512 { Opts { steps, ..base } } else { Opts { steps, simpson: true, ..base } };
            report(&sky, &cases, &format!("{rows} vh {vh:.3} p {p} k {k:.2} st {steps} f16"), map, Some([64, rows]), o, true);
        }
    }
    if which.contains('d') {
        for (rows, p, k, steps) in [
            (288u32, 0.5, 1.27, 512u32),
            (288, 0.5, 2.0, 512),
            (288, 0.4, 1.27, 512),
            (288, 0.45, 1.6, 512),
            (288, 0.5, 1.27, 40),
            (288, 0.5, 2.0, 40),
            (288, 0.5, 2.0, 32),
            (288, 0.45, 1.6, 40),
            (256, 0.5, 2.0, 40),
            (240, 0.5, 2.0, 40),
            (320, 0.5, 2.0, 40),
        ] {
            let map = Map { vh: 2.0 / 3.0, p, k };
            let o = if steps == 512 { Opts { steps, ..base } } else { Opts { steps, simpson: true, ..base } };
            report(&sky, &cases, &format!("{rows} p {p} k {k:.2} st {steps} f32"), map, Some([64, rows]), o, false);
        }
    }
    if which.contains('f') {
        // The shipped mapping (horizon at v = 2/3, k = 2, square root), f32 texels (what the
        // value + residual f16 pair holds to ~2^-22), Simpson march.
        let map = SHIPPED;
        let simpson = |steps| Opts { steps, simpson: true, ..base };
        report(&sky, &cases, "64x288 simpson 48 f16 only", map, Some([64, 288]), simpson(48), true);
        for rows in [144u32, 192, 240, 288, 384] {
            report(&sky, &cases, &format!("64x{rows} simpson 48"), map, Some([64, rows]), simpson(48), false);
        }
        for steps in [24u32, 32, 40, 64] {
            report(&sky, &cases, &format!("64x288 simpson {steps}"), map, Some([64, 288]), simpson(steps), false);
        }
        for az in [32u32, 48, 96] {
            report(&sky, &cases, &format!("{az}x288 simpson 48"), map, Some([az, 288]), simpson(48), false);
        }
    }
    if which.contains('b') {
        let fine = Opts { steps: 512, ..base };
        for size in [[64, 144], [64, 288], [128, 144], [64, 576], [32, 288]] {
            report(&sky, &cases, &format!("table {size:?} f32 march 512"), MAP0, Some(size), fine, false);
        }
    }
}
