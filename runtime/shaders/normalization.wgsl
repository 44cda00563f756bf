// What the inscatter table stores: S divided by a cheap model N of it, evaluated exactly at
// the query. The WGSL twin of runtime/src/table/normalization.rs (read its module doc for the
// model); tested against it in tests/tests/wgsl_normalization.rs.
// Needs geometry.wgsl, mapping.wgsl (Planet, model_scale_height), sun_disk.wgsl and sky.wgsl
// (sky_optical_depth_to_top: the sun-attenuated model's sunlight is the set's optical-depth
// table, which sky.wgsl binds; sky.wgsl in turn decodes with this file).
//
// Pipeline-overridable constants (skylut::Luts::wgsl_constants gives a set's values):
// SKYLUT_SHADOW_MODEL cuts the model at the planet's umbra and penumbra (InscatterEncoding::
// shadow_model); SKYLUT_GEOMETRIC_SUN blends the two nearest sun-zenith texels geometrically
// (InscatterEncoding::geometric_sun, used by sky.wgsl).
override SKYLUT_SHADOW_MODEL: bool = true;
override SKYLUT_GEOMETRIC_SUN: bool = true;
// SKYLUT_SUN_MODEL attenuates the model's sunlight along the ray (InscatterEncoding::sun_model).
override SKYLUT_SUN_MODEL: bool = true;

const MIN_RAY_LENGTH: f32 = 1.0;
// Twin of skylut::normalization::NEAR_AXIS.
const NEAR_AXIS: f32 = 1e-5;
// Twin of skylut::normalization::MIN_SHADOW_FRACTION.
const MIN_SHADOW_FRACTION: f32 = 1e-6;
const MIN_SUN_TRANSMITTANCE: f32 = 1e-30;
// Twin of skylut::normalization::MODEL_SUN_INTERVALS.
const MODEL_SUN_INTERVALS: u32 = 8u;

// Distances [lo, hi] along the ray (r, μ) inside the shadow cone behind the planet whose
// radius shrinks by alpha per metre (alpha > 0: umbra; < 0: penumbra's outer edge), clipped to
// [0, d]; z = 1 when the interval is not empty. h0 = r − bottom given exactly (f32 loses it
// inside r). Twin of skylut::normalization::shadow_cone_interval.
fn shadow_cone_interval(r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32, bottom: f32, d: f32, alpha: f32) -> vec3<f32> {
    let none = vec3<f32>(0.0, 0.0, 0.0);
    let far = 1e30;
    // The valid range: behind the planet (r μs + t ν < 0) and, for the umbra, before the tip.
    var lo = 0.0;
    var hi = d;
    if (nu > 0.0) {
        hi = min(hi, -r * mu_s / nu);
    } else if (nu < 0.0) {
        lo = max(lo, -r * mu_s / nu);
    } else if (mu_s >= 0.0) {
        return none;
    }
    if (alpha > 0.0) {
        let q_tip = -bottom / alpha;
        if (nu > 0.0) {
            lo = max(lo, (q_tip - r * mu_s) / nu);
        } else if (nu < 0.0) {
            hi = min(hi, (q_tip - r * mu_s) / nu);
        } else if (r * mu_s <= q_tip) {
            return none;
        }
    }
    if (hi <= lo) {
        return none;
    }
    let k = 1.0 + alpha * alpha;
    let a = 1.0 - k * nu * nu;
    let b = r * mu - k * r * mu_s * nu - alpha * bottom * nu;
    // r² − R² = h0(2R + h0) kept exact.
    let c = h0 * (2.0 * bottom + h0) - k * (r * mu_s) * (r * mu_s) - 2.0 * alpha * bottom * r * mu_s;
    var x0 = -far;
    var x1 = far;
    if (abs(a) < NEAR_AXIS) {
        if (abs(b) < 1e-30) {
            if (c >= 0.0) {
                return none;
            }
        } else if (b > 0.0) {
            x1 = -c / (2.0 * b);
        } else {
            x0 = -c / (2.0 * b);
        }
    } else {
        let discriminant = b * b - a * c;
        if (discriminant <= 0.0) {
            if (a > 0.0) {
                return none;
            }
        } else {
            let root = sqrt(discriminant);
            var q = -(b + root);
            if (b < 0.0) {
                q = -(b - root);
            }
            var t1 = -root / a;
            var t2 = root / a;
            if (q != 0.0) {
                t1 = q / a;
                t2 = c / q;
            }
            let t_min = min(t1, t2);
            let t_max = max(t1, t2);
            if (a > 0.0) {
                x0 = t_min;
                x1 = t_max;
            } else if (t_min > lo) {
                // Inside outside the roots: the valid range holds one side.
                x1 = t_min;
            } else {
                x0 = t_max;
            }
        }
    }
    let out_lo = max(x0, lo);
    let out_hi = min(x1, hi);
    if (out_hi > out_lo) {
        return vec3<f32>(out_lo, out_hi, 1.0);
    }
    return none;
}

// Column ∫ e^{−h/H} dt (m) of the model atmosphere over [t0, t1] of the ray (r, μ):
// twin of skylut::normalization::model_column.
fn model_column(p: Planet, r: f32, h0: f32, mu: f32, t0: f32, t1: f32, scale_height: f32) -> f32 {
    if (t1 <= t0) {
        return 0.0;
    }
    let t_low = clamp(-r * mu, t0, t1);
    let n = 8u;
    let step = 1.0 / f32(n);
    var column = 0.0;
    for (var piece = 0u; piece < 2u; piece = piece + 1u) {
        var length = t_low - t0;
        var sign = -1.0;
        if (piece == 1u) {
            length = t1 - t_low;
            sign = 1.0;
        }
        if (length <= 0.0) {
            continue;
        }
        for (var i = 1u; i <= n; i = i + 1u) {
            let x = f32(i) * step;
            var c = 2.0;
            if (i == n) {
                c = 1.0;
            } else if (i % 2u == 1u) {
                c = 4.0;
            }
            let t = t_low + sign * length * x * x;
            let h = altitude_along_ray_from(r, h0, mu, t, p.bottom_radius);
            column = column + step / 3.0 * c * 2.0 * length * x * exp(-h / scale_height);
        }
    }
    return column;
}

// 1 − e^{−x} without cancellation for small x (WGSL has no expm1): the model of a short piece
// is ~x/k, which 1 − exp(−x) in f32 would get only to ~6·10⁻⁸/x relative.
fn one_minus_exp_neg(x: f32) -> f32 {
    if (x < 1e-2) {
        return x * (1.0 - x * (0.5 - x / 6.0));
    }
    return 1.0 - exp(-x);
}

// The sun disk's visible fraction at distance t along the ray (r, μ).
fn model_disk_fraction(p: Planet, r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32, t: f32, sun_angular_radius: f32) -> f32 {
    let r_t = radius_along_ray(r, mu, t);
    let h_t = max(altitude_along_ray_from(r, h0, mu, t, p.bottom_radius), 0.0);
    return sun_disk_visible_fraction(r_t, h_t, sun_mu_along_ray(r, mu_s, nu, t, r_t), p.bottom_radius, sun_angular_radius);
}

// Sorts the first `count` entries of a cut list (at most 8) in place and drops repeated cuts;
// returns how many remain. The pieces between repeated cuts are empty, and a loop over the
// pieces that never sees them is shorter: lavapipe runs a branch for its whole SIMD group
// whenever any lane takes it, and a loop as long as any lane is still in it.
fn sort_distinct_cuts(cuts: ptr<function, array<f32, 8>>, count: u32) -> u32 {
    for (var i = 1u; i < count; i = i + 1u) {
        // j ≥ 1 is tested before cuts[j − 1] is read (a `j > 0u && cuts[j − 1u] > …` condition
        // may be compiled without the short circuit).
        for (var j = i; j > 0u; j = j - 1u) {
            if ((*cuts)[j - 1u] <= (*cuts)[j]) {
                break;
            }
            let swap = (*cuts)[j];
            (*cuts)[j] = (*cuts)[j - 1u];
            (*cuts)[j - 1u] = swap;
        }
    }
    var distinct = min(count, 1u);
    for (var i = 1u; i < count; i = i + 1u) {
        if ((*cuts)[i] > (*cuts)[distinct - 1u]) {
            (*cuts)[distinct] = (*cuts)[i];
            distinct = distinct + 1u;
        }
    }
    return distinct;
}

// The planet's umbra and penumbra on the ray (r, μ) of length d: shadow_cone_interval of
// +α and −α (x, y the interval, z = 1 where the ray meets the cone).
struct ShadowCones {
    umbra: vec3<f32>,
    penumbra: vec3<f32>,
}

fn shadow_cones(r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32, bottom: f32, d: f32, sun_angular_radius: f32) -> ShadowCones {
    return ShadowCones(shadow_cone_interval(r, h0, mu, mu_s, nu, bottom, d, sun_angular_radius),
                       shadow_cone_interval(r, h0, mu, mu_s, nu, bottom, d, -sun_angular_radius));
}

// Adds the ends of the cones the ray meets to its first `count` cuts, then sorts them and
// drops repeats (sort_distinct_cuts); returns how many cuts there are.
fn add_cone_cuts(cuts: ptr<function, array<f32, 8>>, count: u32, cones: ShadowCones) -> u32 {
    var n = count;
    if (cones.umbra.z > 0.0) {
        (*cuts)[n] = cones.umbra.x;
        (*cuts)[n + 1u] = cones.umbra.y;
        n = n + 2u;
    }
    if (cones.penumbra.z > 0.0) {
        (*cuts)[n] = cones.penumbra.x;
        (*cuts)[n + 1u] = cones.penumbra.y;
        n = n + 2u;
    }
    return sort_distinct_cuts(cuts, n);
}

// The model's sunlight optical depth at radius r (altitude h, exact) for a sun at zenith
// cosine mu_s: the set's optical-depth table (sky.wgsl) along the sun ray, or along the grazing
// ray below the local horizon. Twin of skylut::normalization::model_sun_optical_depth.
fn model_sun_optical_depth(r: f32, h: f32, mu_s: f32, bottom: f32) -> vec3<f32> {
    return sky_optical_depth_to_top(r, max(mu_s, horizon_mu_at_altitude(h, bottom)));
}

// What the model needs besides the ray: twin of skylut::normalization::NormalizationModel
// (sky.wgsl's sky_normalization_model and bake_common.wgsl's bake_normalization_model build it).
struct NormalizationModel {
    reference_column: f32,         // vertical Rayleigh column c₀ (m); 0: N = 1
    mie_column: f32,               // vertical Mie column c_M (m); 0: no Mie
    sun_angular_radius: f32,       // rad
    sun_attenuation: f32,          // 1: the model's sunlight is attenuated, 0: not
    rayleigh_scattering: vec3<f32>, // β_R (m⁻¹)
    mie_extinction: vec3<f32>,     // β_M extinction (m⁻¹)
}

// The model's value for one ray, per table: twin of skylut::normalization::InscatterNorm.
struct InscatterNorm {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
}

// Twin of skylut::normalization::model_mie_scale_height.
const MODEL_MAX_MIE_SCALE_HEIGHTS: f32 = 85.0;
fn model_mie_scale_height(p: Planet, mie_column: f32) -> f32 {
    return max(mie_column, (p.top_radius - p.bottom_radius) / MODEL_MAX_MIE_SCALE_HEIGHTS);
}

struct SunlitPiece {
    norm: InscatterNorm,  // with the sun disk's visible fraction at each node
    whole: InscatterNorm, // without it (the shadow floor's reference)
    m: vec2<f32>,         // the view ray's Rayleigh (units of c₀) and Mie (units of c_M) columns at b
}

// The model's integrand at node x of one side of a piece (see model_sunlit_piece).
struct ModelNode {
    dm_dx: vec2<f32>,  // dm/dx of the Rayleigh (units of c₀) and Mie (units of c_M) columns
    sun_tau: vec3<f32>, // the sunlight's optical depth to the node
    visible: f32,      // the sun disk's visible fraction at the node (1 without the shadow model)
}

fn model_node(p: Planet, model: NormalizationModel, r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32,
              t_low: f32, length: f32, before: bool, x: f32, heights: vec2<f32>, columns: vec2<f32>) -> ModelNode {
    let bottom = p.bottom_radius;
    var t = t_low + length * x * x;
    var dt_dx = 2.0 * length * x;
    if (before) {
        t = t_low - length * (1.0 - x) * (1.0 - x);
        dt_dx = 2.0 * length * (1.0 - x);
    }
    let h = altitude_along_ray_from(r, h0, mu, t, bottom);
    let r_t = max(radius_along_ray(r, mu, t), bottom);
    let mu_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
    var out: ModelNode;
    out.visible = 1.0;
    if (SKYLUT_SHADOW_MODEL) {
        out.visible = sun_disk_visible_fraction(r_t, max(h, 0.0), mu_t, bottom, model.sun_angular_radius);
    }
    out.dm_dx = exp(-h / heights) * dt_dx / columns;
    out.sun_tau = vec3<f32>(0.0);
    if (model.sun_attenuation > 0.0) {
        out.sun_tau = model_sun_optical_depth(r_t, max(h, 0.0), mu_t, bottom);
    }
    return out;
}

// One piece [a, b] of the sun-attenuated model, the view ray's columns m_a at a: twin of
// skylut::normalization::model_sunlit_piece. The nodes are taken in pairs (odd, even): the
// columns at both come from Simpson's rule over the last even node and the pair.
fn model_sunlit_piece(p: Planet, model: NormalizationModel, r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32,
                      a: f32, b: f32, m_a: vec2<f32>) -> SunlitPiece {
    let has_mie = model.mie_column > 0.0;
    let heights = vec2<f32>(model_scale_height(p, model.reference_column), model_mie_scale_height(p, max(model.mie_column, 0.0)));
    var columns = vec2<f32>(model.reference_column, 1.0);
    var beta_mie = vec3<f32>(0.0);
    if (has_mie) {
        columns.y = model.mie_column;
        beta_mie = model.mie_extinction;
    }
    let t_low = clamp(-r * mu, a, b);
    let n = MODEL_SUN_INTERVALS;
    let dx = 1.0 / f32(n);
    var out: SunlitPiece;
    out.norm.rayleigh = vec3<f32>(0.0);
    out.norm.mie = vec3<f32>(0.0);
    out.whole = out.norm;
    var m = m_a;
    // Only the sides of nonzero length (the loop's bounds, not a branch: see sort_distinct_cuts).
    let first_side = select(0u, 1u, t_low <= a);
    let end_side = select(2u, 1u, t_low >= b);
    for (var side = first_side; side < end_side; side = side + 1u) {
        var length = b - t_low;
        if (side == 0u) {
            length = t_low - a;
        }
        let before = side == 0u;
        var n0 = model_node(p, model, r, h0, mu, mu_s, nu, t_low, length, before, 0.0, heights, columns);
        // Node 0 (Simpson weight 1), the columns unchanged.
        var tau = model.rayleigh_scattering * model.reference_column * m.x + beta_mie * columns.y * m.y + n0.sun_tau;
        var attenuation = dx / 3.0 * exp(-tau);
        out.whole.rayleigh = out.whole.rayleigh + attenuation * n0.dm_dx.x;
        out.whole.mie = out.whole.mie + attenuation * n0.dm_dx.y;
        out.norm.rayleigh = out.norm.rayleigh + n0.visible * attenuation * n0.dm_dx.x;
        out.norm.mie = out.norm.mie + n0.visible * attenuation * n0.dm_dx.y;
        for (var i = 1u; i < n; i = i + 2u) {
            let n1 = model_node(p, model, r, h0, mu, mu_s, nu, t_low, length, before, f32(i) * dx, heights, columns);
            let n2 = model_node(p, model, r, h0, mu, mu_s, nu, t_low, length, before, f32(i + 1u) * dx, heights, columns);
            let m1 = m + dx / 12.0 * (5.0 * n0.dm_dx + 8.0 * n1.dm_dx - n2.dm_dx);
            let m2 = m + dx / 3.0 * (n0.dm_dx + 4.0 * n1.dm_dx + n2.dm_dx);
            // Node i (odd, weight 4) and node i + 1 (even, weight 2; 1 at the end).
            tau = model.rayleigh_scattering * model.reference_column * m1.x + beta_mie * columns.y * m1.y + n1.sun_tau;
            attenuation = 4.0 * dx / 3.0 * exp(-tau);
            out.whole.rayleigh = out.whole.rayleigh + attenuation * n1.dm_dx.x;
            out.whole.mie = out.whole.mie + attenuation * n1.dm_dx.y;
            out.norm.rayleigh = out.norm.rayleigh + n1.visible * attenuation * n1.dm_dx.x;
            out.norm.mie = out.norm.mie + n1.visible * attenuation * n1.dm_dx.y;
            var weight = 2.0;
            if (i + 1u == n) {
                weight = 1.0;
            }
            tau = model.rayleigh_scattering * model.reference_column * m2.x + beta_mie * columns.y * m2.y + n2.sun_tau;
            attenuation = weight * dx / 3.0 * exp(-tau);
            out.whole.rayleigh = out.whole.rayleigh + attenuation * n2.dm_dx.x;
            out.whole.mie = out.whole.mie + attenuation * n2.dm_dx.y;
            out.norm.rayleigh = out.norm.rayleigh + n2.visible * attenuation * n2.dm_dx.x;
            out.norm.mie = out.norm.mie + n2.visible * attenuation * n2.dm_dx.y;
            m = m2;
            n0 = n2;
        }
    }
    if (!has_mie) {
        out.norm.mie = out.norm.rayleigh;
        out.whole.mie = out.whole.rayleigh;
    }
    out.m = m;
    return out;
}

// The model N of the ray (r, μ) (altitude h0) of length ray_length for a sun at (μs, ν), per
// table. Twin of skylut::normalization::inscatter_normalization.
fn inscatter_normalization(p: Planet, model: NormalizationModel, r: f32, h0: f32, mu: f32, mu_s: f32, nu: f32,
                           hits_ground: bool, ray_length: f32) -> InscatterNorm {
    var out: InscatterNorm;
    if (SKYLUT_LINEAR_MAPPING || model.reference_column <= 0.0) {
        out.rayleigh = vec3<f32>(1.0);
        out.mie = vec3<f32>(1.0);
        return out;
    }
    let d = max(ray_length, MIN_RAY_LENGTH);
    let c0 = model.reference_column;
    let sun_angular_radius = model.sun_angular_radius;
    let rayleigh_scattering = model.rayleigh_scattering;
    let scale_height = model_scale_height(p, c0);
    var cuts: array<f32, 8>;
    cuts[0] = 0.0;
    cuts[1] = d;
    var count = 2u;
    var cones = ShadowCones(vec3<f32>(0.0), vec3<f32>(0.0));
    if (SKYLUT_SHADOW_MODEL) {
        cones = shadow_cones(r, h0, mu, mu_s, nu, p.bottom_radius, d, sun_angular_radius);
        count = add_cone_cuts(&cuts, count, cones);
    }
    let umbra = cones.umbra;
    let penumbra = cones.penumbra;
    var lit = InscatterNorm(vec3<f32>(0.0), vec3<f32>(0.0));
    var whole = InscatterNorm(vec3<f32>(0.0), vec3<f32>(0.0)); // the model without the shadow
    var m_a = 0.0; // column from the viewer to the current cut, in units of c₀
    var m_sun = vec2<f32>(0.0); // both columns, for the sun-attenuated model
    for (var i = 0u; i + 1u < count; i = i + 1u) {
        let a = cuts[i];
        let b = cuts[i + 1u];
        if (b <= a) {
            continue;
        }
        if (SKYLUT_SUN_MODEL) {
            // The visible fraction is taken at each node: no piece weight.
            let piece = model_sunlit_piece(p, model, r, h0, mu, mu_s, nu, a, b, m_sun);
            m_sun = piece.m;
            lit.rayleigh = lit.rayleigh + piece.norm.rayleigh;
            lit.mie = lit.mie + piece.norm.mie;
            whole.rayleigh = whole.rayleigh + piece.whole.rayleigh;
            whole.mie = whole.mie + piece.whole.mie;
            continue;
        }
        let middle = 0.5 * (a + b);
        var weight = 1.0;
        if (umbra.z > 0.0 && middle > umbra.x && middle < umbra.y) {
            weight = 0.0;
        } else if (penumbra.z > 0.0 && middle > penumbra.x && middle < penumbra.y) {
            // Simpson's mean of the sun disk's visible fraction over the piece.
            weight = (model_disk_fraction(p, r, h0, mu, mu_s, nu, a, sun_angular_radius)
                + 4.0 * model_disk_fraction(p, r, h0, mu, mu_s, nu, middle, sun_angular_radius)
                + model_disk_fraction(p, r, h0, mu, mu_s, nu, b, sun_angular_radius)) / 6.0;
        }
        let m_b = m_a + model_column(p, r, h0, mu, a, b, scale_height) / c0;
        for (var c = 0; c < 3; c = c + 1) {
            let k = rayleigh_scattering[c] * c0;
            var piece_column = m_b - m_a;
            if (k > 0.0) {
                piece_column = exp(-k * m_a) * one_minus_exp_neg(k * (m_b - m_a)) / k;
            }
            lit.rayleigh[c] = lit.rayleigh[c] + weight * piece_column;
            whole.rayleigh[c] = whole.rayleigh[c] + piece_column;
        }
        m_a = m_b;
    }
    if (!SKYLUT_SUN_MODEL) {
        lit.mie = lit.rayleigh;
        whole.mie = whole.rayleigh;
    }
    out.rayleigh = max(lit.rayleigh, MIN_SHADOW_FRACTION * whole.rayleigh);
    out.mie = max(lit.mie, MIN_SHADOW_FRACTION * whole.mie);
    // Ground rays carry the sunlight at the viewer (from the table); the sun-attenuated model's
    // is already the table's there.
    if (hits_ground && !SKYLUT_SUN_MODEL && model.sun_attenuation > 0.0) {
        let sun = max(exp(-model_sun_optical_depth(r, h0, mu_s, p.bottom_radius)), vec3<f32>(MIN_SUN_TRANSMITTANCE));
        out.rayleigh = out.rayleigh * sun;
        out.mie = out.mie * sun;
    }
    return out;
}

// S/N (0 where N is 0): twin of skylut::normalization::encode_inscatter.
fn encode_inscatter(scattering: vec3<f32>, norm: vec3<f32>) -> vec3<f32> {
    return select(vec3<f32>(0.0), scattering / max(norm, vec3<f32>(1e-37)), norm > vec3<f32>(0.0));
}

// N·stored: twin of skylut::normalization::decode_inscatter.
fn decode_inscatter(stored: vec3<f32>, norm: vec3<f32>) -> vec3<f32> {
    return norm * max(stored, vec3<f32>(0.0));
}

// Blend of the two sun-zenith neighbours: twin of skylut::normalization::sun_axis_blend.
fn sun_axis_blend(a: vec3<f32>, b: vec3<f32>, f: f32) -> vec3<f32> {
    let linear = mix(a, b, f);
    if (!SKYLUT_GEOMETRIC_SUN) {
        return linear;
    }
    let positive = a > vec3<f32>(0.0) & b > vec3<f32>(0.0);
    let geometric = a * pow(max(b, vec3<f32>(1e-37)) / max(a, vec3<f32>(1e-37)), vec3<f32>(f));
    return select(linear, geometric, positive);
}
