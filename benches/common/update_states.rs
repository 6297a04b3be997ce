//! The five prepared states of the constitutive benchmarks (`benches/material.rs`), shared with the
//! instruction counter `examples/update_cost.rs` so that both time and count the same updates.
//! Table 3, L = 625 m. Each case is a state (about 100 bytes, copied before every update) and the
//! strain increment of the one `Material::update` measured.
use seaice::material::{Crack, DecohesiveParams, Material, PointState};
use seaice::tensor::Sym2;

/// Regularisation length of the cases (m).
pub const L: f64 = 625.0;

/// The state after `path`'s strain increments from the unstressed state.
fn prepared(m: &Material, path: &[Sym2]) -> PointState {
    let mut st = PointState::default();
    for de in path {
        m.update(&mut st, *de, 1.0, L).unwrap();
    }
    st
}

/// The material and the five cases `(name, state, increment)`, under the criterion names.
pub fn cases() -> (Material, Vec<(&'static str, PointState, Sym2)>) {
    let m = Material::preset("table3").unwrap();
    let el = *m.elastic();
    let mut out = Vec::new();

    // 1. elastic region: biaxial compression well inside the surface
    let st = prepared(&m, &[el.strain(Sym2::new(-200.0, -100.0, 30.0))]);
    let de = el.strain(Sym2::new(-1.0, 0.5, 0.2));
    assert_eq!(
        prepared(&m, &[el.strain(Sym2::new(-200.0, -100.0, 30.0)), de]).n_cracks,
        0
    );
    out.push(("update_elastic_region", st, de));

    // a tension crack half open (u_n = u_0/2, f_n = 1/2, normal along x) with the stress on its
    // surface: tau_n = f_n tau_nf = 150 Pa (B_n = 0, tau_t = sigma_tt = 0)
    let mut cracked = PointState {
        stress: Sym2::new(150.0, 0.0, 0.0),
        n_cracks: 1,
        ..Default::default()
    };
    cracked.cracks[0] = Crack {
        angle: 0.0,
        un: 50.0,
        ..Default::default()
    };
    assert!(
        cracked.cracks[0]
            .f_value(&DecohesiveParams::table3(), cracked.stress)
            .abs()
            < 1e-12
    );

    // 2a. existing crack, elastic unloading (crack checked; the bound excludes a new crack, no search)
    out.push((
        "update_existing_crack_unloading",
        cracked,
        Sym2::new(-1e-6, 0.0, 0.0),
    ));

    // 2b. existing crack, opening further: flow rule + Newton consistency; new crack excluded by the bound
    let de_open = Sym2::new(1e-6, 0.0, 0.0);
    let mut o = cracked;
    m.update(&mut o, de_open, 1.0, L).unwrap();
    assert!(o.n_cracks == 1 && o.cracks[0].un > 50.0);
    out.push(("update_existing_crack_opening", cracked, de_open));

    // 2c. existing shear crack in compression (f_n ~ 1), loading: flow rule + full new-crack check.
    // (The 25 Pa increments of the preparation form the conjugate crack as well, so the state
    // carries two cracks and the update is the two-crack Gauss-Seidel return of calc 2's points,
    // both cracks loaded; the name is kept so that the figures stay comparable.)
    let shear_dir = el.strain(Sym2::new(-1.0, -0.3, 0.0));
    let sheared = prepared(&m, &vec![shear_dir * 25.0; 40]);
    assert!(sheared.n_cracks >= 1);
    out.push((
        "update_existing_shear_crack_with_search",
        sheared,
        shear_dir * 25.0,
    ));

    // 3. new orientation: an intact point pushed just past the surface in mixed tension-shear
    let near = prepared(&m, &[el.strain(Sym2::new(150.0, -20.0, 120.0))]);
    assert_eq!(near.n_cracks, 0);
    let de_fail = el.strain(Sym2::new(30.0, 0.0, 20.0));
    assert!(prepared(&m, &[el.strain(Sym2::new(150.0, -20.0, 120.0)), de_fail]).n_cracks >= 1);
    out.push(("update_new_orientation_search", near, de_fail));
    (m, out)
}
