//! Hibler's viscous-plastic model (EVP scheme): single-point flow along strain-rate paths against
//! the analytical viscous-plastic law, and a small MPM run of the rectangle.
//!
//! Point values: P* = 5e3 Pa, K = 15, A = 0.9, e = 2, so `P = 5e3 * 0.9 * exp(-1.5) = 1004.2 Pa`
//! (per unit thickness), uniaxial compressive strength `2P/(1+e^2) = 401.7 Pa`,
//! `Delta_min = 2e-9 1/s`, `zeta_max = P/(2 Delta_min) = 2.51e11 Pa s`.

use seaice::material::viscous_plastic::{Regularisation, ViscousPlastic, drive_rate};
use seaice::material::{Material, MaterialError, PointState};
use seaice::tensor::Sym2;

const A: f64 = 0.9;

fn hibler() -> ViscousPlastic {
    ViscousPlastic::hibler()
}

fn p_analytic() -> f64 {
    5.0e3 * A * (-15.0f64 * (1.0 - A)).exp()
}

fn state() -> PointState {
    PointState {
        compactness: A,
        thickness: 2.0,
        ..Default::default()
    }
}

/// Principal stresses (s1 >= s2).
fn principal(s: Sym2) -> (f64, f64) {
    let m = 0.5 * (s.xx + s.yy);
    let r = (0.25 * (s.xx - s.yy).powi(2) + s.xy * s.xy).sqrt();
    (m + r, m - r)
}

/// Runs a point at constant strain rate `rate` (1/s) for `t` seconds in steps of `dt`.
fn flow(vp: ViscousPlastic, rate: Sym2, dt: f64, t: f64) -> PointState {
    let m = Material::viscous_plastic(vp);
    let mut st = state();
    drive_rate(&m, &mut st, rate, dt, (t / dt).round() as usize, 625.0).unwrap();
    st
}

#[test]
fn sustained_plastic_flow_lies_on_the_ellipse() {
    let vp = hibler();
    let p = p_analytic();
    assert!((vp.strength(A) - p).abs() < 1e-9 * p);
    let el = vp.ellipse(A, 2.0);
    let r = 1e-6; // 1/s, Delta >> Delta_min: plastic
    let dirs = [
        (
            "uniaxial compression (strain rate)",
            Sym2::new(0.0, -r, 0.0),
        ),
        ("pure shear", Sym2::new(r, -r, 0.0)),
        ("simple shear", Sym2::new(0.0, 0.0, r)),
        ("biaxial compression", Sym2::new(-r, -r, 0.0)),
        ("compression with shear", Sym2::new(-0.3 * r, -r, 0.4 * r)),
        ("divergence", Sym2::new(r, r, 0.0)),
        ("shear with opening", Sym2::new(0.5 * r, -0.2 * r, 0.7 * r)),
    ];
    for (name, d) in dirs {
        // 2 days at the MPM's step: T = zeta (1 + e^-2) / M <= 1e3 s here, many relaxation times
        let st = flow(vp, d, 17.7, 2.0 * 86400.0);
        let s = st.stress;
        let (s1, s2) = principal(s);
        let rad = s1.hypot(s2);
        if rad < 1e-6 * p {
            // only pure divergence maps onto the ellipse's vertex at the origin
            assert!(name == "divergence", "{name}: stress {s:?} at the origin");
            assert!(el.yield_value(s1, s2).abs() < 1e-9, "{name}");
            continue;
        }
        let on = el.radius(s2.atan2(s1)).unwrap();
        assert!(
            (rad / on - 1.0).abs() < 0.01,
            "{name}: |sigma| = {rad} Pa, ellipse radius {on} Pa"
        );
        // and it is the viscous-plastic stress of the flow (analytical form, below)
        let exact = analytic_vp(d, Regularisation::Hibler);
        assert!((s - exact).norm() < 1e-6 * p, "{name}: {s:?} vs {exact:?}");
    }
}

/// The viscous-plastic stress written out independently of the library: Hibler's Delta,
/// zeta = P / (2 max(Delta, Delta_min)) (Hibler) or P / (2 (Delta + Delta_min)) (Kreyscher),
/// eta = zeta / 4, P_r = 2 zeta Delta, sigma = 2 eta d + (zeta - eta) tr d I - P_r/2 I.
fn analytic_vp(d: Sym2, reg: Regularisation) -> Sym2 {
    let p = p_analytic();
    let e2 = 4.0;
    let delta = ((d.xx * d.xx + d.yy * d.yy) * (1.0 + 1.0 / e2)
        + 4.0 / e2 * d.xy * d.xy
        + 2.0 * d.xx * d.yy * (1.0 - 1.0 / e2))
        .sqrt();
    let zeta = match reg {
        Regularisation::Hibler => p / (2.0 * delta.max(2e-9)),
        Regularisation::Kreyscher => p / (2.0 * (delta + 2e-9)),
    };
    let eta = zeta / e2;
    let pr = 2.0 * zeta * delta;
    let iso = (zeta - eta) * (d.xx + d.yy) - 0.5 * pr;
    Sym2::new(
        2.0 * eta * d.xx + iso,
        2.0 * eta * d.yy + iso,
        2.0 * eta * d.xy,
    )
}

#[test]
fn uniaxial_compression_flows_at_2p_over_1_plus_e2() {
    // The ellipse's normal at the uniaxial point (s1, s2) = (0, -q), q = 2P/(1+e^2), is
    // (P - q + e^2 q, P - q - e^2 q) = P (2.2, -1.0) for e = 2: by normality, flowing along it
    // must give sigma_xx = 0, sigma_yy = -q.
    let p = p_analytic();
    let q = 2.0 * p / 5.0;
    assert!((q - 401.7).abs() < 0.1);
    let n = (p - q + 4.0 * q, p - q - 4.0 * q);
    let r = 1e-6 / n.0.hypot(n.1);
    let st = flow(
        hibler(),
        Sym2::new(r * n.0, r * n.1, 0.0),
        17.7,
        2.0 * 86400.0,
    );
    assert!(st.stress.xx.abs() < 1e-6 * p, "{:?}", st.stress);
    assert!(st.stress.xy.abs() < 1e-9 * p, "{:?}", st.stress);
    assert!(
        (st.stress.yy + q).abs() < 1e-6 * q,
        "sigma_yy = {} Pa, 2P/(1+e^2) = {q} Pa",
        st.stress.yy
    );
}

#[test]
fn viscous_regime_is_the_linear_law_with_capped_viscosities() {
    // Delta = 1e-10 and 1e-9 1/s < Delta_min = 2e-9: zeta = zeta_max = P/(2 Delta_min) (Hibler),
    // P_r = P Delta/Delta_min. The EVP relaxation time is then T = zeta_max (1 + e^-2)/M = 5.2e5 s,
    // so the point is run for 3e7 s (58 T) in 1e5 s steps (the exact integration is stable at
    // any step).
    let p = p_analytic();
    for reg in [Regularisation::Hibler, Regularisation::Kreyscher] {
        let vp = ViscousPlastic {
            regularisation: reg,
            ..hibler()
        };
        for d in [
            Sym2::new(-4e-11, 2e-11, 3e-11),
            Sym2::new(0.0, -8e-10, 0.0),
            Sym2::new(5e-10, 5e-10, 0.0),
        ] {
            let v = vp.viscosities(d, A);
            assert!(v.delta < 2e-9);
            if reg == Regularisation::Hibler {
                assert!((v.zeta - p / 4e-9).abs() < 1e-9 * v.zeta, "zeta capped");
                assert!((v.zeta - 2.5e8 * p).abs() < 1e-9 * v.zeta);
            }
            let st = flow(vp, d, 1e5, 3e7);
            let exact = analytic_vp(d, reg);
            assert!(
                (st.stress - exact).norm() < 1e-6 * exact.norm().max(1e-3 * p),
                "{reg:?} {d:?}: {:?} vs {exact:?}",
                st.stress
            );
            // inside the ellipse: strictly, except pure divergence, whose flow stress is the
            // vertex at the origin (zero stress) whatever the rate
            let (s1, s2) = principal(st.stress);
            let f = vp.ellipse(A, 2.0).yield_value(s1, s2);
            if d.xx == d.yy && d.xy == 0.0 {
                assert!(f.abs() < 1e-9 && st.stress.norm() < 1e-9 * p, "{f}");
            } else {
                assert!(f < 0.0, "{f}");
            }
        }
    }
}

#[test]
fn subcycled_backward_euler_reaches_the_same_flow_stress() {
    let d = Sym2::new(-2e-7, -5e-7, 3e-7);
    let exact = analytic_vp(d, Regularisation::Hibler);
    for n in [1, 120] {
        let vp = ViscousPlastic {
            subcycles: n,
            ..hibler()
        };
        let st = flow(vp, d, 17.7, 2.0 * 86400.0);
        assert!(
            (st.stress - exact).norm() < 1e-6 * exact.norm(),
            "{n}: {:?}",
            st.stress
        );
    }
    // one step: exact f = exp(-x) against (1 + x/n)^-n
    let vp = hibler();
    let v = vp.viscosities(d, A);
    let x = 17.7 / vp.relaxation_time(v.zeta);
    let m = Material::viscous_plastic(ViscousPlastic { subcycles: 3, ..vp });
    let mut st = state();
    m.update(&mut st, d * 17.7, 17.7, 625.0).unwrap();
    let f = (1.0 + x / 3.0).powi(-3);
    assert!((st.stress - exact * (1.0 - f)).norm() < 1e-9 * exact.norm());
}

#[test]
fn small_steps_see_the_stated_evp_stiffness_and_wave_speed() {
    // From rest at a rigid-ice strain rate, one step adds
    // dsigma = M/(1+e^-2) [2 e^-2 de + (1 - e^-2) tr(de) I - Delta(de) I] (to first order in dt/T),
    // whose largest plane-wave stiffness is M (1 + (1+e^-2)^-1/2) (compression along x).
    let vp = hibler();
    let mm = vp.evp_modulus;
    let m = Material::viscous_plastic(vp);
    let dt = 17.7;
    let de = Sym2::new(-1e-9 * dt, 0.0, 0.0);
    let mut st = state();
    m.update(&mut st, de, dt, 625.0).unwrap();
    let k = 1.0 + 1.0 / 1.25f64.sqrt();
    assert!(
        (st.stress.xx / (mm * de.xx) - k).abs() < 1e-4,
        "{}",
        st.stress.xx / (mm * de.xx)
    );
    // in tension the same step is much softer: 1 - (1+e^-2)^-1/2
    let mut st = state();
    m.update(&mut st, de * -1.0, dt, 625.0).unwrap();
    assert!((st.stress.xx / (-mm * de.xx) - (2.0 - k)).abs() < 1e-4);
    // a pure-shear step sees the shear modulus G_vp = M e^-2/(1 + e^-2) = 0.2 M
    let mut st = state();
    let g = Sym2::new(0.0, 0.0, -1e-9 * dt);
    m.update(&mut st, g, dt, 625.0).unwrap();
    assert!(
        (st.stress.xy / (2.0 * mm * g.xy) - 0.2).abs() < 1e-4,
        "{}",
        st.stress.xy / (2.0 * mm * g.xy)
    );
    // the CFL speed combines both, sqrt(M (k_p + k_s)/rho), and equals that of Table 1's
    // elasticity, sqrt((D + G)/rho) = 40.667 m/s; the plane P-wave speed is sqrt(M k_p/rho)
    let c = m.cfl_speed(917.0);
    let c_el = Material::preset("table3").unwrap().cfl_speed(917.0);
    let (d, gm): (f64, f64) = (1.0e6 / (1.0 - 0.36 * 0.36), 1.0e6 / (2.0 * 1.36));
    assert!(
        (c - c_el).abs() < 1e-9 * c_el && (c_el - ((d + gm) / 917.0).sqrt()).abs() < 1e-4 * c_el,
        "{c} {c_el}"
    );
    assert!((c - 40.667).abs() < 1e-3, "{c}");
    assert!((c - (mm * (k + 0.2) / 917.0).sqrt()).abs() < 1e-9 * c);
    assert!((m.wave_speed(917.0) - (mm * k / 917.0).sqrt()).abs() < 1e-9 * c);
}

#[test]
fn arbitrary_rate_sequences_stay_inside_the_ellipse() {
    // Random strain rates spanning rigid to fast flow, with spin: the update is a convex
    // combination of the old stress and sigma_VP, so F <= 0 up to rounding at every step.
    let vp = hibler();
    let m = Material::viscous_plastic(vp);
    let el = vp.ellipse(A, 2.0);
    let mut st = state();
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..20_000 {
        let mag = 10f64.powf(-11.0 + 6.0 * (0.5 + 0.5 * rnd()));
        let d = Sym2::new(rnd() * mag, rnd() * mag, rnd() * mag);
        let dt = 1.0 + 100.0 * (0.5 + 0.5 * rnd());
        st.rotate(rnd() * 1e-3);
        m.update(&mut st, d * dt, dt, 625.0).unwrap();
        let (s1, s2) = principal(st.stress);
        worst = worst.max(el.yield_value(s1, s2));
    }
    assert!(worst <= 1e-9, "max F = {worst}");
}

#[test]
fn bad_steps_and_states_are_errors_not_panics() {
    let m = Material::preset("hibler").unwrap();
    let mut st = state();
    let de = Sym2::new(1e-6, 0.0, 0.0);
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            m.update(&mut st, de, dt, 625.0),
            Err(MaterialError::InvalidTimeStep { .. })
        ));
    }
    st.compactness = 1.5;
    assert!(matches!(
        m.update(&mut st, de, 1.0, 625.0),
        Err(MaterialError::InvalidCompactness { .. })
    ));
    st.compactness = A;
    let e = m
        .update(&mut st, Sym2::new(f64::NAN, 0.0, 0.0), 1.0, 625.0)
        .unwrap_err();
    assert!(matches!(e, MaterialError::NonFinite { .. }), "{e}");
    assert_eq!(st.stress, Sym2::ZERO, "state unchanged on error");
    // the rate-independent models ignore dt, as before
    let el = Material::preset("table3").unwrap();
    let mut a = PointState::default();
    let mut b = PointState::default();
    el.update(&mut a, de, 1.0, 625.0).unwrap();
    el.update(&mut b, de, 1e3, 625.0).unwrap();
    assert_eq!(a, b);
}

#[test]
fn explicit_vp_step_is_four_orders_below_the_cfl_step() {
    // dt_VP = rho h dx^2 / (2 zeta_max h) = rho dx^2 Delta_min / P at 1.25 km
    let vp = hibler();
    let dt_vp = vp.explicit_vp_step(917.0, 1250.0, A);
    let exact = 917.0 * 1250.0f64.powi(2) * 2e-9 / p_analytic();
    assert!((dt_vp - exact).abs() < 1e-12 * exact);
    assert!((dt_vp - 2.854e-3).abs() < 1e-5, "{dt_vp}");
    let dt_cfl = 0.5 * 1250.0 / vp.cfl_speed(917.0);
    let ratio = dt_cfl / dt_vp;
    assert!((5e3..1e4).contains(&ratio), "{ratio}");
}

#[test]
fn mpm_vp_rectangle_runs_without_nan_inside_the_ellipse() {
    use seaice::mpm::run::{RunOptions, run};
    use seaice::scene::load_scene;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("mpm/schulkes-vp.toml");
    // a small, short version: 2.5 km cells (800 points), half a day
    let scene = load_scene(
        &path,
        &[
            "grid.cell=2500".into(),
            "time.end=43200".into(),
            "output.times=[21600.0, 43200.0]".into(),
        ],
    )
    .unwrap();
    assert!(matches!(
        scene.materials[0],
        Material::ViscousPlastic { .. }
    ));
    let opts = RunOptions {
        out_dir: std::env::temp_dir().join("seaice-vp-test"),
        progress: false,
        write: false,
        threads: Some(1),
    };
    let (mpm, s) = run(&scene, &opts).unwrap();
    // CFL on the EVP scheme's speed: 40.667 m/s, dt = 0.5 * 2500 / 40.667 = 30.7 s
    assert!((s.cfl_speed - 40.667).abs() < 1e-3, "{}", s.cfl_speed);
    assert!(s.dt_max <= 0.5 * 2500.0 / s.cfl_speed + 1e-9);
    assert!(s.steps >= 1406 && s.steps < 1500, "{}", s.steps);
    let p = mpm.particles();
    let Material::ViscousPlastic { vp, .. } = scene.materials[0] else {
        unreachable!()
    };
    let mut worst = f64::NEG_INFINITY;
    for k in 0..p.len() {
        assert!(p.x[k].is_finite() && p.y[k].is_finite());
        assert!(p.vx[k].is_finite() && p.vy[k].is_finite());
        assert!(p.stress[k].is_finite(), "point {}", p.id[k]);
        assert_eq!(p.conc[k], 0.9);
        let (s1, s2) = principal(p.stress[k]);
        worst = worst.max(vp.ellipse(p.conc[k], p.thick[k]).yield_value(s1, s2));
    }
    // the scheme's tolerance: inside or on the ellipse up to rounding (the update is a convex
    // combination; the objective rotation preserves the invariants)
    assert!(worst <= 1e-9, "max F = {worst}");
    // the ice is moving onto the shore and has reached the yield curve somewhere
    assert!(s.max_speed > 1e-3 && s.max_speed < 1.0, "{}", s.max_speed);
    assert!(worst > -0.05, "no point near yield: max F = {worst}");
}

#[test]
fn driver_uniaxial_stress_compression_flows_at_2p_over_1_plus_e2() {
    // The single-point driver with mixed control (shipped path material-tests/
    // vp-uniaxial-compression.toml): e_yy prescribed at -1e-6 1/s, sigma_xx = sigma_xy = 0. No
    // flow direction is assumed here: the lateral strain rate comes out of the driver.
    use seaice::driver::{PointPath, point_f, run};
    let path = PointPath::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("material-tests/vp-uniaxial-compression.toml"),
    )
    .unwrap();
    assert_eq!(path.compactness, 0.9);
    let h = run(&path).unwrap();
    let q = 2.0 * p_analytic() / 5.0;
    let last = h.last().unwrap();
    let s = last.state.stress;
    assert!(
        (s.yy + q).abs() < 1e-6 * q,
        "sigma_yy = {} Pa, 2P/(1+e^2) = {q} Pa",
        s.yy
    );
    assert!(s.xx.abs() < 1e-6 && s.xy.abs() < 1e-6, "{s:?}");
    // on the yield curve, and the lateral flow is the normality rule's 2.2 |e_yy|
    assert!(point_f(&path.material, &last.state).abs() < 1e-6);
    let prev = &h[h.len() - 2];
    let rate_xx = (last.strain.xx - prev.strain.xx) / (last.time - prev.time);
    assert!((rate_xx - 2.2e-6).abs() < 1e-9, "{rate_xx}");
    // every recorded state is inside or on the ellipse
    for r in &h {
        assert!(point_f(&path.material, &r.state) <= 1e-9);
    }
}

#[test]
fn bad_compactness_is_named_in_scene_and_path_errors() {
    use seaice::driver::PointPath;
    use seaice::scene::load_scene;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for bad in ["1.5", "0.0", "-0.2", "nan"] {
        let e = load_scene(
            &root.join("mpm/schulkes-vp.toml"),
            &[format!("ice.0.compactness={bad}")],
        )
        .err()
        .unwrap_or_else(|| panic!("compactness {bad} accepted"))
        .to_string();
        assert!(
            e.contains("schulkes-vp.toml")
                && e.contains("ice.0.compactness")
                && e.contains("(0, 1]"),
            "{e}"
        );
    }
    let text = "material = \"hibler\"\nlength = 625.0\ncompactness = 2.0\n[[leg]]\nduration = 1.0\nsteps = 1\nstrain = { yy = -1e-6 }\n";
    let e = PointPath::parse(text, std::path::Path::new("p.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("p.toml") && e.contains("compactness") && e.contains("2"),
        "{e}"
    );
    // an inline viscous-plastic material table in a scene, with a bad key value
    let e = load_scene(
        &root.join("mpm/schulkes-vp.toml"),
        &["ice.0.material={ model = \"viscous-plastic\", eccentricity = -2.0 }".into()],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("ice.0.material.eccentricity") && e.contains("-2"),
        "{e}"
    );
}
