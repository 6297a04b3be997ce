//! Tests of the elastic-decohesive return mapping against analytical responses and invariants.
//! Tolerances: `F_n <= 1e-9` after every increment (the update enforces `TOL_F = 1e-10`; the margin
//! covers recomputing the tractions from the stored stress), tractions of fully open cracks within
//! `1e-6 tau_nf`.

use proptest::prelude::*;
use seaice::material::decohesive::{self, Flow, TOL_F};
use seaice::material::failure::{self, line_distance, traction};
use seaice::material::{DecohesiveParams, Elastic, MAX_CRACKS, Material, PointState};
use seaice::tensor::{Sym2, wrap_line_angle};

mod brute;
use brute::{brute_max, brute_strength};

const F_TOL: f64 = 1e-9;

fn table3_with_u0(u0: f64) -> Material {
    let mut p = DecohesiveParams::table3();
    p.u0 = u0;
    Material::Decohesive {
        elastic: Elastic::seed(),
        params: p,
    }
}

fn params(m: &Material) -> DecohesiveParams {
    match m {
        Material::Decohesive { params, .. } => *params,
        _ => unreachable!(),
    }
}

/// Every admissibility condition of the model at `st`; returns a description of the first violation.
fn check_admissible(p: &DecohesiveParams, st: &PointState) -> Result<(), String> {
    let ts = 1e-6 * p.tau_nf;
    for (i, c) in st.live_cracks().iter().enumerate() {
        if !(c.un >= 0.0) {
            return Err(format!("crack {i}: u_n = {} < 0", c.un));
        }
        let t = traction(st.stress, c.angle);
        if c.is_broken(p) {
            if c.un > 0.0 {
                if t.tn.abs() > ts || t.tt.abs() > ts {
                    return Err(format!("open crack {i} carries traction {t:?}"));
                }
            } else {
                let f = failure::f_traction(p, t, 0.0);
                if t.tn > ts || f > F_TOL {
                    return Err(format!("closed crack {i}: tau_n = {}, F_n = {f}", t.tn));
                }
            }
        } else {
            let f = c.f_value(p, st.stress);
            if f > F_TOL {
                return Err(format!("crack {i}: F_n = {f}"));
            }
        }
    }
    let n = st.n_cracks as usize;
    if n < MAX_CRACKS {
        let ex: Vec<f64> = st.live_cracks().iter().map(|c| c.angle).collect();
        if let Some((f, a)) = failure::max_over_directions_excluding(
            p,
            st.stress,
            1.0,
            &ex,
            decohesive::MIN_SEPARATION,
        ) && f > F_TOL
        {
            return Err(format!("new direction {} deg has F = {f}", a.to_degrees()));
        }
    }
    Ok(())
}

#[test]
fn elastic_response_equals_plane_stress_formulas() {
    let el = Elastic::seed();
    let d = el.e / (1.0 - el.nu * el.nu);
    for m in [
        Material::preset("table2").unwrap(),
        Material::preset("elastic").unwrap(),
    ] {
        let mut st = PointState::default();
        let mut e = Sym2::ZERO;
        for k in 0..50 {
            let de = Sym2::new(
                1e-4 * ((k as f64) * 0.7).sin(),
                -2e-4 * ((k as f64) * 0.3).cos(),
                1.5e-4 * ((k as f64) * 1.1).sin(),
            ) * 0.2;
            e += de;
            m.update(&mut st, de, 1.0, 625.0).unwrap();
            let sxx = d * (e.xx + el.nu * e.yy);
            let syy = d * (e.yy + el.nu * e.xx);
            let sxy = el.e / (1.0 + el.nu) * e.xy;
            let err = (st.stress - Sym2::new(sxx, syy, sxy)).max_abs();
            assert!(
                err <= 1e-9 * (1.0 + st.stress.max_abs()),
                "step {k}: {:?} vs ({sxx}, {syy}, {sxy})",
                st.stress
            );
            assert_eq!(st.n_cracks, 0);
        }
    }
}

#[test]
fn table3_fails_at_independent_strengths() {
    let m = Material::preset("table3").unwrap();
    let p = params(&m);
    let el = *m.elastic();
    for (name, dir) in [
        ("uniaxial tension", Sym2::new(1.0, 0.0, 0.0)),
        ("pure shear", Sym2::new(1.0, -1.0, 0.0)),
        ("equibiaxial tension", Sym2::iso(1.0)),
    ] {
        let strength = brute_strength(&p, dir);
        if name == "equibiaxial tension" {
            assert!(
                (strength - p.tau_nf).abs() <= 1e-9 * p.tau_nf,
                "equibiaxial strength {strength}"
            );
        }
        // strain path along the compliance of the stress ray: elastic just below, cracked just above
        let below = (1.0 - 1e-7) * strength;
        let above = (1.0 + 1e-7) * strength;
        let mut st = PointState::default();
        m.update(&mut st, el.strain(dir * below), 1.0, 625.0)
            .unwrap();
        assert_eq!(
            st.n_cracks, 0,
            "{name}: cracked below the strength {strength}"
        );
        assert!((st.stress - dir * below).max_abs() < 1e-9);
        m.update(&mut st, el.strain(dir * (above - below)), 1.0, 625.0)
            .unwrap();
        // equibiaxial: every direction fails at once, so a second crack at >= 30 deg follows at once
        let expect = if name == "equibiaxial tension" { 2 } else { 1 };
        assert_eq!(
            st.n_cracks, expect,
            "{name}: cracks just above the strength {strength}"
        );
        // the lead normal maximises F_n at the failure stress (up to the +-phi mirror; any for equibiaxial)
        let s_f = dir * above;
        let (_, a_brute) = brute_max(&p, s_f);
        let a = st.cracks[0].angle;
        if name != "equibiaxial tension" {
            let th1 = s_f.principal().angle;
            let mirror = wrap_line_angle(2.0 * th1 - a);
            let dist = line_distance(a, a_brute).min(line_distance(mirror, a_brute));
            assert!(
                dist < 0.01f64.to_radians(),
                "{name}: lead at {} deg, brute-force maximiser {} deg",
                a.to_degrees(),
                a_brute.to_degrees()
            );
        }
        assert!((failure::f_n(&p, s_f, a, 1.0) - brute_max(&p, s_f).0).abs() < 1e-10);
        eprintln!(
            "{name}: strength {strength:.6} Pa, lead normal {:.3} deg",
            a.to_degrees()
        );
    }
}

fn run_path(m: &Material, path: &[Sym2], len: f64) -> Vec<PointState> {
    let mut st = PointState::default();
    let mut out = Vec::with_capacity(path.len());
    for de in path {
        m.update(&mut st, *de, 1.0, len).unwrap();
        out.push(st);
    }
    out
}

fn strain_path() -> impl Strategy<Value = Vec<Sym2>> {
    prop::collection::vec(
        (
            -1.0f64..1.0,
            -1.0f64..1.0,
            -1.0f64..1.0,
            prop_oneof![Just(1e-4), Just(1e-3), Just(2e-5)],
        ),
        5..40,
    )
    .prop_map(|v| {
        v.into_iter()
            .map(|(a, b, c, s)| Sym2::new(a * s + 0.3 * s, b * s, c * s))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_paths_stay_admissible(path in strain_path(), u0 in prop_oneof![Just(100.0), Just(0.05), Just(0.5)], len in prop_oneof![Just(625.0), Just(50.0), Just(2500.0)]) {
        let m = table3_with_u0(u0);
        let p = params(&m);
        let mut st = PointState::default();
        let mut diss: f64 = 0.0;
        for (k, de) in path.iter().enumerate() {
            let before = st;
            m.update(&mut st, *de, 1.0, len).map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
            if let Err(msg) = check_admissible(&p, &st) {
                return Err(TestCaseError::fail(format!("step {k}: {msg}\nbefore {before:?}\nde {de:?}\nafter {st:?}")));
            }
            let d = st.dissipation();
            // The flow rule dissipates dw (tau_n dF/dtau_n + tau_t dF/dtau_t) / L >= 0 unless a cohesive
            // crack opens against compression with <-sigma_tt> > f'_c (module doc of decohesive): only
            // there may the dissipation decrease.
            let corner = |s: &PointState| s.live_cracks().iter().any(|c| !c.is_broken(&p) && traction(s.stress, c.angle).stt < -p.fc);
            if !(corner(&before) || corner(&st)) {
                prop_assert!(d >= diss - 1e-12 * (1.0 + diss.abs()), "step {}: dissipation {} after {}\nbefore {:?}\nafter {:?}", k, d, diss, before, st);
            }
            diss = d;
            prop_assert!(st.stress.is_finite());
            prop_assert!(st.n_cracks >= before.n_cracks);
        }
    }

    #[test]
    fn isotropy(path in strain_path(), alpha in -3.2f64..3.2, u0 in prop_oneof![Just(100.0), Just(0.05)]) {
        let m = table3_with_u0(u0);
        let a = run_path(&m, &path, 625.0);
        let rotated: Vec<Sym2> = path.iter().map(|de| de.rotated(alpha)).collect();
        let b = run_path(&m, &rotated, 625.0);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let scale = 1.0 + x.stress.max_abs();
            prop_assert!((x.stress.rotated(alpha) - y.stress).max_abs() <= 1e-7 * scale, "step {}: {:?} vs {:?}", k, x.stress.rotated(alpha), y.stress);
            prop_assert_eq!(x.n_cracks, y.n_cracks, "step {}", k);
            for (c, d) in x.live_cracks().iter().zip(y.live_cracks()) {
                prop_assert!(line_distance(c.angle + alpha, d.angle) <= 1e-7, "step {}: angle {} vs {}", k, c.angle + alpha, d.angle);
                prop_assert!((c.un - d.un).abs() <= 1e-7 * (1e-3 + c.un.abs()), "step {}: un {} vs {}", k, c.un, d.un);
                prop_assert!((c.ut - d.ut).abs() <= 1e-7 * (1e-3 + c.ut.abs()), "step {}: ut {} vs {}", k, c.ut, d.ut);
                prop_assert_eq!(c.broken, d.broken);
            }
        }
    }
}

/// Uniaxial-stress strain direction `(1, -nu, 0)`.
fn uniaxial_dir(el: &Elastic) -> Sym2 {
    Sym2::new(1.0, -el.nu, 0.0)
}

#[test]
fn fully_open_lead_transmits_no_traction_while_opening() {
    let m = Material::preset("table3").unwrap();
    let p = params(&m);
    let el = *m.elastic();
    let len = 625.0;
    let dir = uniaxial_dir(&el);
    let mut st = PointState::default();
    let mut broken_steps = 0;
    let mut last_un = 0.0;
    for _ in 0..4000 {
        m.update(&mut st, dir * 1e-4, 1.0, len).unwrap();
        if st.n_cracks > 0 && st.cracks[0].broken {
            let c = st.cracks[0];
            let t = traction(st.stress, c.angle);
            assert!(
                t.tn.abs() <= 1e-6 * p.tau_nf && t.tt.abs() <= 1e-6 * p.tau_nf,
                "{t:?}"
            );
            assert!(
                c.un >= last_un,
                "opening decreased: {} -> {}",
                last_un,
                c.un
            );
            last_un = c.un;
            broken_steps += 1;
        }
    }
    assert!(
        broken_steps > 100,
        "the lead never opened fully ({broken_steps} steps)"
    );
    assert!(st.cracks[0].un > p.u0);
}

/// The closing path of the tests and of validation/point-increments.md (table3 with `u_0 = 0.5 m`,
/// `L = 625 m`): uniaxial-stress strain direction `(1, -nu, 0)`, stretched to `e = 0.004` (the lead
/// opens fully at `e ~ 0.001`) then compressed to `e = -0.004`, each leg in `n` increments.
pub fn closing_path(el: &Elastic, n: usize) -> Vec<Sym2> {
    let dir = uniaxial_dir(el);
    let mut v = vec![dir * (0.004 / n as f64); n];
    v.extend(vec![dir * (-0.008 / n as f64); n]);
    v
}

#[test]
fn closing_path_ends_closed_in_compression() {
    let m = table3_with_u0(0.5);
    let p = params(&m);
    let el = *m.elastic();
    let states = run_path(&m, &closing_path(&el, 1000), 625.0);
    let mut was_broken = false;
    for (k, st) in states.iter().enumerate() {
        check_admissible(&p, st).unwrap_or_else(|e| panic!("step {k}: {e}"));
        for c in st.live_cracks() {
            if c.broken {
                let f = failure::f_n(&p, st.stress, c.angle, 0.0);
                assert!(f <= F_TOL || c.un > 0.0, "step {k}: closed crack F_n = {f}");
            }
        }
        was_broken |= st.n_cracks > 0 && st.cracks[0].broken;
    }
    assert!(was_broken);
    let end = states.last().unwrap();
    let c = end.cracks[0];
    assert_eq!(c.un, 0.0, "{c:?}");
    let t = traction(end.stress, c.angle);
    assert!(t.tn < -1.0, "normal traction at the end {t:?}");
    eprintln!("end state {end:?}, tractions {t:?}");
}

#[test]
fn closing_path_converges_with_increments() {
    let m = table3_with_u0(0.5);
    let el = *m.elastic();
    let fine = run_path(&m, &closing_path(&el, 20000), 625.0);
    let fine = *fine.last().unwrap();
    let mut errs = Vec::new();
    for n in [10usize, 100, 1000] {
        let t0 = std::time::Instant::now();
        let s = *run_path(&m, &closing_path(&el, n), 625.0).last().unwrap();
        let dt = t0.elapsed();
        let err = (s.stress - fine.stress).max_abs() / fine.stress.max_abs();
        errs.push(err);
        eprintln!(
            "n = {n}: relative stress error {err:.3e}, {:?}, state {s:?}",
            dt
        );
    }
    assert!(errs[1] < errs[0] && errs[2] < errs[1], "{errs:?}");
    let _ = TOL_F;
}

fn with_flow(m: &Material, flow: Flow) -> Material {
    let mut p = params(m);
    p.flow = flow;
    Material::Decohesive {
        elastic: *m.elastic(),
        params: p,
    }
}

/// Strain paths biased towards biaxial compression (beyond f'_c along the leads) with shear.
fn compressive_path() -> impl Strategy<Value = Vec<Sym2>> {
    prop::collection::vec(
        (
            -1.0f64..0.3,
            -1.0f64..0.3,
            -1.0f64..1.0,
            prop_oneof![Just(1e-4), Just(1e-3), Just(3e-3)],
        ),
        5..40,
    )
    .prop_map(|v| {
        v.into_iter()
            .map(|(a, b, c, s)| Sym2::new(a * s, b * s, c * s))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// `flow = "dissipative"`: every increment dissipates (no exemption), and the state stays
    /// admissible, on random paths through tension and through strong compression.
    #[test]
    fn dissipative_flow_dissipates_every_increment(path in prop_oneof![strain_path(), compressive_path()], len in prop_oneof![Just(625.0), Just(50.0), Just(2500.0)], u0 in prop_oneof![Just(100.0), Just(0.5)]) {
        let m = with_flow(&table3_with_u0(u0), Flow::Dissipative);
        let p = params(&m);
        let mut st = PointState::default();
        let mut diss: f64 = 0.0;
        for (k, de) in path.iter().enumerate() {
            let before = st;
            m.update(&mut st, *de, 1.0, len).map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
            if let Err(msg) = check_admissible(&p, &st) {
                return Err(TestCaseError::fail(format!("step {k}: {msg}\nbefore {before:?}\nde {de:?}\nafter {st:?}")));
            }
            let d = st.dissipation();
            prop_assert!(d >= diss - 1e-12 * (1.0 + diss.abs()), "step {}: dissipation {} after {}\nbefore {:?}\nafter {:?}", k, d, diss, before, st);
            for c in st.live_cracks() {
                prop_assert!(c.uc >= 0.0 && c.un >= 0.0, "{:?}", c);
            }
            diss = d;
        }
    }

    /// Where the printed flow's increment ends with tension (or no traction) across the new lead, the
    /// dissipative flow is the same increment.
    #[test]
    fn dissipative_flow_equals_printed_in_tension(s in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), scale in 250.0f64..600.0, len in prop_oneof![Just(625.0), Just(50.0), Just(2500.0)]) {
        let printed = table3_with_u0(100.0);
        let diss = with_flow(&printed, Flow::Dissipative);
        let el = *printed.elastic();
        let target = Sym2::new(s.0, s.1, s.2) * (scale / Sym2::new(s.0, s.1, s.2).max_abs().max(1e-3));
        let de = el.strain(target);
        let mut a = PointState::default();
        let mut b = PointState::default();
        printed.update(&mut a, de, 1.0, len).unwrap();
        diss.update(&mut b, de, 1.0, len).unwrap();
        let tension = a.live_cracks().iter().all(|c| traction(a.stress, c.angle).tn >= 0.0);
        if tension {
            prop_assert!((a.stress - b.stress).max_abs() <= 1e-9 * (1.0 + a.stress.max_abs()), "{:?} vs {:?}", a, b);
            for (c, d) in a.live_cracks().iter().zip(b.live_cracks()) {
                prop_assert!((c.un - d.un).abs() <= 1e-9 * (1e-3 + c.un), "{:?} vs {:?}", c, d);
                prop_assert_eq!(d.uc, 0.0);
            }
        }
    }
}

/// A cracked point of the 8 km box test (`mpm/mehlmann-box.toml`, point 16184 at t = 36,650 s) whose
/// update once ended in a NaN (`|F| = NaN` after 5000 iterations): two cracks, the first fully
/// open with large jumps, the second cohesive near full opening, L = 4 km, the box test's fitted
/// strengths. The update must succeed with every crack admissible and a finite state.
#[test]
fn box_test_state_with_a_wide_open_lead_returns_finitely() {
    let elastic = Elastic {
        e: 1000009.1199878147,
        nu: 0.3600015231712425,
    };
    let params = DecohesiveParams {
        tau_nf: 13164.71,
        tau_sf: 5729.73,
        u0: 100.0,
        s_m: 4.0,
        kappa: 0.06453852113757118,
        fc: 17675.83,
        flow: Flow::Printed,
    };
    let mut st = PointState {
        stress: Sym2 {
            xx: -6620.773856239633,
            yy: -209.96122479462852,
            xy: 1179.027475483393,
        },
        n_cracks: 2,
        compactness: 0.8557023294765522,
        thickness: 0.3080636523655744,
        ..PointState::default()
    };
    st.cracks[0] = decohesive::Crack {
        angle: 1.39456374363525,
        un: 537.8440155398198,
        ut: -1432.152417478672,
        broken: true,
        dissipation: 266.0980966318893,
        uc: 0.0,
    };
    st.cracks[1] = decohesive::Crack {
        angle: -1.1259641291235845,
        un: 85.48682148674904,
        ut: -342.14100792855993,
        broken: false,
        dissipation: 353.13666654848686,
        uc: 0.0,
    };
    let de = Sym2 {
        xx: -0.0001728597910486971,
        yy: 0.0003204617075372075,
        xy: 0.0005143635117395582,
    };
    let m = Material::Decohesive { elastic, params };
    m.update(&mut st, de, 96.90269678665337, 4e3)
        .expect("the return mapping converges");
    let s = st.stress;
    assert!(
        s.xx.is_finite() && s.yy.is_finite() && s.xy.is_finite(),
        "{st:?}"
    );
    assert!(
        st.live_cracks()
            .iter()
            .all(|c| c.un.is_finite() && c.ut.is_finite()),
        "{st:?}"
    );
    check_admissible(&params, &st).unwrap();
}
