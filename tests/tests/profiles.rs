//! Scene profiles (`skylut_baker::profile`) and the eval machinery behind them: the Pareto
//! front, the error model, what each profile drops, and that a planned bake meets its target
//! when measured against the float64 reference.

use skylut::Atmosphere;
use skylut_baker::eval::pareto_front;
use skylut_baker::profile::{domain_reference, plan, verify, ErrorModel, Profile};

#[test]
fn pareto_front_keeps_exactly_the_undominated_points() {
    // (cost, error): b dominates c (cheaper and better); a and d trade cost for error; e ties
    // a on cost but is worse, so a dominates it.
    let points = [(1.0, 5.0), (2.0, 2.0), (3.0, 3.0), (4.0, 1.0), (1.0, 6.0)];
    assert_eq!(pareto_front(&points), vec![0, 1, 3]);
}

/// A synthetic sweep in the CSV layout `skylut eval` writes, with sky RMS = 0.3 % × (32/μs)
/// along the μs axis and 0.3 % × (24/r)² along r: the model's piecewise log-log fit is exact
/// for power laws between measured sizes, flat above the largest.
fn synthetic_sweep() -> String {
    let mut csv = String::from("name,axis,mapping,od_mu,od_r,nu,mu_s,mu,r,precision,samples_od,samples_view,samples_sun,sky_all_rms,twilight_all_rms\n");
    let row = |name: &str, axis: &str, mu_s: u32, r: u32| {
        let e = 0.003 * (32.0 / mu_s as f64) * (24.0 / r as f64).powi(2);
        // The model fits only rows baked at the default quadrature.
        let view = skylut_baker::Samples::BAKE.view;
        format!("{name},{axis},horizon-aware,256,64,8,{mu_s},96,{r},half,256,{view},32,{e},{}\n", 10.0 * e)
    };
    csv += &row("default", "default", 32, 24);
    csv += &row("mu_s=16", "mu_s", 16, 24);
    csv += &row("mu_s=64", "mu_s", 64, 24);
    csv += &row("r=12", "r", 32, 12);
    csv += &row("r=48", "r", 32, 48);
    csv
}

#[test]
fn error_model_interpolates_power_laws_and_never_extrapolates_a_gain() {
    let model = ErrorModel::from_sweep_csv(&synthetic_sweep()).unwrap();
    let (sky, twilight) = model.predict([8.0, 32.0, 96.0, 24.0]).unwrap();
    assert!((sky - 0.003).abs() < 1e-12 && (twilight - 0.03).abs() < 1e-12, "{sky} {twilight}");
    // Between measured sizes: exact for the power laws (within rounding).
    let (sky, _) = model.predict([8.0, 20.0, 96.0, 18.0]).unwrap();
    let want = 0.003 * (32.0 / 20.0) * (24.0f64 / 18.0).powi(2);
    assert!((sky / want - 1.0).abs() < 1e-9, "{sky} vs {want}");
    // Beyond the largest measured size no further gain is assumed.
    let (sky, _) = model.predict([8.0, 256.0, 96.0, 24.0]).unwrap();
    assert!((sky / (0.003 * 0.5) - 1.0).abs() < 1e-9, "{sky}");
    // Below the smallest measured size it makes no prediction.
    assert_eq!(model.predict([8.0, 8.0, 96.0, 24.0]), None);
}

#[test]
fn bad_profiles_are_refused_naming_the_field() {
    let e = Profile::builtin("moon").unwrap_err();
    assert!(e.to_string().contains("moon"), "{e}");
    let e = Profile::from_toml_str("name = \"x\"\nmax_view_height_m = 10.0\ntwilight = true\nmie = true\nozone = true\ntarget_rms = 0.0\n").unwrap_err();
    assert!(e.to_string().contains("target_rms") && e.to_string().contains('0'), "{e}");
    let e = Profile::from_toml_str("name = \"x\"\nmax_view_height_m = -1.0\ntwilight = true\nmie = true\nozone = true\ntarget_rms = 0.01\n").unwrap_err();
    assert!(e.to_string().contains("max_view_height_m"), "{e}");
    let e = Profile::from_toml_str("name = \"x\"\nmax_view_height_m = 1.0\ntwilight = true\nmie = true\nozone = true\ntarget_rms = 0.01\nbogus = 1\n").unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");
    // An unreachable target is an error, not a silently worse table.
    let model = ErrorModel::committed().unwrap();
    let p = Profile { target_rms: 1e-6, ..Profile::builtin("flight").unwrap() };
    let e = plan(&Atmosphere::earth(), &p, &model).unwrap_err();
    assert!(e.to_string().contains("target_rms"), "{e}");
}

#[test]
fn profiles_drop_what_the_scene_does_not_use() {
    let earth = Atmosphere::earth();
    let model = ErrorModel::committed().unwrap();
    let ground = plan(&earth, &Profile::builtin("ground").unwrap(), &model).unwrap();
    let flight = plan(&earth, &Profile::builtin("flight").unwrap(), &model).unwrap();
    let orbit = plan(&earth, &Profile::builtin("orbit").unwrap(), &model).unwrap();
    // Fewer heights: the ground table covers less than the flight table, which covers less
    // than the whole atmosphere (orbit).
    let height = |p: &skylut_baker::profile::Plan| p.options.domain.max_view_height.unwrap_or(f64::INFINITY);
    assert!(height(&ground) < height(&flight) && height(&flight) < height(&orbit), "{} {} {}", height(&ground), height(&flight), height(&orbit));
    assert!(ground.bytes < flight.bytes && flight.bytes <= orbit.bytes);
    assert!(ground.bytes < ground.full_bytes / 4, "ground {} vs full {}", ground.bytes, ground.full_bytes);
    // Day only: the sun axis ends where the sun disk sets for the highest viewer (20 km:
    // 90° + 4.5° dip + 0.27° radius), not at the preset's 102°.
    let p = Profile { twilight: false, ..Profile::builtin("flight").unwrap() };
    let day = plan(&earth, &p, &model).unwrap();
    let dip = (earth.bottom_radius / (earth.bottom_radius + 20_000.0)).acos().to_degrees();
    assert!((day.atmosphere.max_sun_zenith_deg - (90.0 + dip + earth.sun_angular_radius.to_degrees())).abs() < 0.1);
    assert!(day.bytes <= flight.bytes);
    // No Mie: the atmosphere has none and the bake will carry no Mie table.
    let p = Profile { mie: false, ..Profile::builtin("flight").unwrap() };
    let no_mie = plan(&earth, &p, &model).unwrap();
    assert!(!no_mie.atmosphere.mie_enabled && no_mie.bytes < flight.bytes);
}

/// The plan for the ground profile, baked on the CPU and measured against the reference over
/// the standard queries in its domain (viewers 0–100 m: ~330 of 2 000), meets the profile's
/// 1 % target — the model's prediction is only first order, this is what holds.
#[test]
fn the_ground_plan_meets_its_target() {
    let earth = Atmosphere::earth();
    let model = ErrorModel::committed().unwrap();
    let profile = Profile::builtin("ground").unwrap();
    let plan = plan(&earth, &profile, &model).unwrap();
    let queries = skylut_baker::accuracy::standard_queries(2000, earth.bottom_radius);
    let thickness = earth.top_radius - earth.bottom_radius;
    let queries: Vec<_> = queries.into_iter().filter(|q| profile.covers(q, thickness)).collect();
    let reference = skylut_baker::accuracy::reference_samples(&earth, &queries, skylut_baker::Samples::REFERENCE);
    let (q, r) = domain_reference(&plan, &earth, (&queries, &reference));
    assert_eq!(q.len(), queries.len());
    let (_, verified) = verify(&plan, None, true, &q, &r).unwrap();
    let e = &verified.errors;
    println!("ground plan {:?}: {} queries, sky {}, horizon {}, twilight {}", plan.options.sizes, q.len(), e.sky.all, e.horizon.all, e.twilight.all);
    assert!(verified.queries > 200, "too few queries in the ground domain: {}", verified.queries);
    assert!(e.sky.all.rms <= profile.target_rms, "ground plan misses its target: {}", e.sky.all);
}
