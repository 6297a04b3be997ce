//! The static FE reference against the numbers of validation/physics.md, and its mesh convergence.
use seaice::material::Elastic;
use seaice::reference::{rel_l2, sigma_yy_1d, static_fe::StaticFe};

#[test]
fn static_fe_reference_matches_physics_md_and_converges() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let solve =
        |n: usize| StaticFe::solve(25e3, 50e3, n, 2 * n, Elastic::seed(), [0.0, by]).unwrap();
    let (coarse, fine) = (solve(20), solve(40));
    for fe in [&coarse, &fine] {
        let tl = fe.displacement_at(0.0, 50e3)[1];
        let tr = fe.displacement_at(25e3, 50e3)[1];
        assert!(
            (tl + 33.1).abs() < 0.05 && (tr + 30.3).abs() < 0.05,
            "corners {tl} {tr}"
        );
    }
    // mesh convergence of the corner settlements (the 160 x 320 values are 33.117 and 30.282 m)
    let d = (coarse.displacement_at(25e3, 50e3)[1] - fine.displacement_at(25e3, 50e3)[1]).abs();
    assert!(
        d < 0.01,
        "top-right settlement changes by {d} m from 20x40 to 40x80"
    );
    let (mut a, mut b, mut sxx, mut sxy) = (vec![], vec![], 0.0f64, 0.0f64);
    for j in 0..40 {
        for i in 0..20 {
            let (x, y) = ((i as f64 + 0.5) * 1250.0, (j as f64 + 0.5) * 1250.0);
            let s = fine.stress_at(x, y);
            a.push(s.yy);
            b.push(sigma_yy_1d(y, 50e3, by));
            sxx = sxx.max(s.xx.abs());
            sxy = sxy.max(s.xy.abs());
        }
    }
    let e = rel_l2(&a, &b);
    assert!((0.025..0.04).contains(&e), "FE vs 1D {e}");
    assert!(
        (45.0..70.0).contains(&sxx) && (15.0..25.0).contains(&sxy),
        "sxx {sxx} sxy {sxy}"
    );
}
