//! Free drift, conservation and rigid motions.
mod common;
use common::*;
use seaice::material::Material;
use seaice::mpm::Forcing;

/// With no shores, uniform wind stress and linear drag the ice moves rigidly:
/// `rho h dv/dt = t_a - k v`, `v(t) = (t_a/k)(1 - exp(-k t/(rho h)))`, terminal `t_a/(c_w rho_w)`.
#[test]
fn free_drift_reaches_the_analytic_terminal_velocity() {
    let s = scene(DRIFT, &[]);
    let mut m = model(&s);
    let ta = Forcing::wind_stress(0.0012, 1.2, [0.0, -5.98], 0.0)[1];
    let k = 0.00536 * 1026.0;
    let tau = 917.0 * 2.0 / k;
    let vt = ta / k;
    assert!((vt + 0.0515 / 5.5).abs() < 1e-4 * 0.0515 / 5.5);
    advance(&mut m, tau);
    let exact = vt * (1.0 - (-1.0f64).exp());
    for p in 0..m.particles().len() {
        // backward Euler on the nodes: first-order in dt / tau (~0.04 here)
        assert!(
            (m.particles().vy[p] - exact).abs() < 0.02 * exact.abs(),
            "v(tau) = {} vs {exact}",
            m.particles().vy[p]
        );
    }
    advance(&mut m, 30.0 * tau);
    for p in 0..m.particles().len() {
        assert!(
            (m.particles().vy[p] - vt).abs() < 1e-9 * vt.abs(),
            "terminal {} vs {vt}",
            m.particles().vy[p]
        );
        assert!(m.particles().vx[p].abs() < 1e-15);
        // a rigid translation makes no stress
        assert!(
            m.particles().stress[p].max_abs() < 1e-9,
            "stress {:?}",
            m.particles().stress[p]
        );
    }
}

/// A wind spun up over `T` (`forcing.wind.ramp`, speed `~ t/T`, stress `t_a (t/T)^2`) drives the
/// rigid block to `v(T) = t_a/(k T^2) [T^2 - 2T/a + 2/a^2 (1 - exp(-a T))]`, `a = k/(rho h)` (the
/// solution of `rho h v' = t_a t^2/T^2 - k v`, v(0) = 0): 0.432 of the terminal velocity for
/// `T = 2 rho h / k`, against 0.865 with the full wind from the start; after the ramp, the full wind.
#[test]
fn wind_spin_up_follows_the_analytic_drift() {
    use seaice::mpm::run::{RunOptions, run};
    let ta = Forcing::wind_stress(0.0012, 1.2, [0.0, -5.98], 0.0)[1];
    let k = 0.00536 * 1026.0;
    let a = k / (917.0 * 2.0);
    let t_ramp = 2.0 / a;
    let ramp = format!("forcing.wind.ramp={t_ramp:e}");
    let opts = RunOptions {
        out_dir: std::env::temp_dir(),
        progress: false,
        write: false,
        threads: Some(1),
    };
    let end = format!("time.end={t_ramp:e}");
    let (m, _) = run(&scene(DRIFT, &[&ramp, &end]), &opts).unwrap();
    let exact = ta / (k * t_ramp * t_ramp)
        * (t_ramp * t_ramp - 2.0 * t_ramp / a + 2.0 / (a * a) * (1.0 - (-a * t_ramp).exp()));
    assert!((exact / (ta / k) - 0.432).abs() < 1e-3);
    for p in 0..m.particles().len() {
        // backward Euler on the nodes, midpoint wind: first order in dt / tau (~0.04 here)
        let v = m.particles().vy[p];
        assert!(
            (v - exact).abs() < 0.02 * exact.abs(),
            "v(T) = {v} vs {exact}"
        );
    }
    // long after the ramp: the terminal velocity of the full wind
    let end = format!("time.end={:e}", 30.0 * t_ramp);
    let (m, _) = run(&scene(DRIFT, &[&ramp, &end]), &opts).unwrap();
    assert_eq!(m.forcing.wind_stress, [0.0, ta]);
    for p in 0..m.particles().len() {
        let v = m.particles().vy[p];
        assert!((v - ta / k).abs() < 1e-9 * (ta / k).abs(), "terminal {v}");
    }
}

/// The nodes carry exactly the points' mass (partition of unity) and, with no external terms and no
/// walls, the total momentum is conserved (sum_i f_i = 0 because sum_i gradN_i = 0).
#[test]
fn mass_and_momentum_are_conserved() {
    for shape in ["\"linear\"", "\"gimp\"", "\"bspline2\""] {
        let sh = format!("solver.shape={shape}");
        let s = scene(
            DRIFT,
            &[
                &sh,
                "forcing.wind.velocity=[0.0, 0.0]",
                "forcing.water.drag_coefficient=0.0",
                "ice.0.angular_velocity=2e-6",
                "ice.0.velocity=[0.003, -0.001]",
                "solver.mass_guard=0.0",
            ],
        );
        let mut m = model(&s);
        let mass0: f64 = m.total_mass();
        let mom = |m: &seaice::mpm::Mpm| {
            let p = m.particles();
            (0..p.len()).fold([0.0, 0.0], |a, k| {
                [a[0] + p.mass[k] * p.vx[k], a[1] + p.mass[k] * p.vy[k]]
            })
        };
        let q0 = mom(&m);
        let qscale = mass0 * 0.01; // |v| ~ 0.01 m/s at the block corners
        for _ in 0..200 {
            let dt = m.stable_dt();
            m.step(dt).unwrap();
            let grid_mass: f64 = m.nodes().iter().map(|n| n.m).sum();
            assert!(
                (grid_mass - mass0).abs() <= 1e-12 * mass0,
                "{shape}: grid mass {grid_mass} vs {mass0}"
            );
        }
        assert_eq!(m.total_mass(), mass0);
        let q = mom(&m);
        assert!(
            (q[0] - q0[0]).abs() < 1e-11 * qscale && (q[1] - q0[1]).abs() < 1e-11 * qscale,
            "{shape}: momentum {q:?} vs {q0:?}"
        );
    }
}

/// A rigid rotation leaves the interior points unstressed: the velocity gradient there is a pure
/// spin (the linear field is reproduced by the nodes), so the strain increment vanishes and the
/// objective update only turns the (zero) stress. Points next to a free edge do get a spurious shear
/// strain rate of at most `3w/16` (the edge node carries the mass-weighted velocity of the points
/// inside, located 3/8 of a cell from it: `dv/dn = 5w/8` instead of `w`): a known MPM limitation, which the test bounds rather than hides.
#[test]
fn rigid_rotation_makes_no_interior_stress() {
    let w = 1e-6;
    let s = scene(
        DRIFT,
        &[
            "forcing.wind.velocity=[0.0, 0.0]",
            "forcing.water.drag_coefficient=0.0",
            "ice.0.angular_velocity=1e-6",
        ],
    );
    let mut m = model(&s);
    // one step: the interior points see a pure spin
    let dt = m.stable_dt();
    m.step(dt).unwrap();
    let p = m.particles();
    let g = 2.0
        * Material::preset("elastic")
            .unwrap()
            .elastic()
            .shear_modulus();
    for k in 0..p.len() {
        let (x, y) = (p.x[k], p.y[k]);
        let interior = x > 1500.0 && x < 8500.0 && y > 1500.0 && y < 8500.0;
        let smax = p.stress[k].max_abs();
        if interior {
            assert!(
                smax < 1e-9 * g * w * dt,
                "interior point at ({x}, {y}): {:?}",
                p.stress[k]
            );
        } else {
            // edge points: |sigma_xy| <= 2G (3w/16) dt (+ rounding)
            let bound = g * w * dt * 3.0 / 16.0;
            assert!(
                smax <= 1.0001 * bound,
                "edge point at ({x}, {y}): {:?} vs {bound}",
                p.stress[k]
            );
        }
    }
}

/// Steady free drift with the optional terms, against their analytic balances:
/// quadratic drag `k |v| v = t_a` -> `|v| = sqrt(|t_a|/k)`; tilt `t_a - rho h g grad H = k v`;
/// Coriolis `t_a - rho h f k x v = k v` -> `v = (k t_a - rho h f k x t_a) / (k^2 + (rho h f)^2)`;
/// an ocean current adds `v_w` to the linear-drag drift.
#[test]
fn optional_terms_reach_their_analytic_steady_drift() {
    let ta = Forcing::wind_stress(0.0012, 1.2, [0.0, -5.98], 0.0);
    let rh = 917.0 * 2.0;
    let run = |sets: &[&str]| {
        let s = scene(DRIFT, sets);
        let mut m = model(&s);
        advance(&mut m, 40.0 * rh / 5.5);
        let p = m.particles();
        let v = [p.vx[0], p.vy[0]];
        for k in 0..p.len() {
            assert!(
                (p.vx[k] - v[0]).abs() < 1e-12 && (p.vy[k] - v[1]).abs() < 1e-12,
                "not rigid"
            );
        }
        v
    };
    // quadratic drag, c_w = 0.0055 (dimensionless)
    let v = run(&[
        "forcing.water.law=\"quadratic\"",
        "forcing.water.drag_coefficient=0.0055",
    ]);
    // rho h dv/dt = |t_a| - k v^2 from rest: v = v_t tanh(t / tau), v_t = sqrt(|t_a|/k), tau = rho h / (k v_t)
    let k = 0.0055 * 1026.0;
    let vt = (ta[1].abs() / k).sqrt();
    let exact = -vt * (40.0 * rh / 5.5 / (rh / (k * vt))).tanh();
    assert!(
        v[0].abs() < 1e-12 && (v[1] - exact).abs() < 1e-4 * vt,
        "quadratic {v:?} vs {exact}"
    );
    // tilt: grad H = (1e-7, 0)
    let v = run(&["forcing.tilt.gradient=[1e-7, 0.0]"]);
    let k = 0.00536 * 1026.0;
    let ex = [-rh * 9.81 * 1e-7 / k, ta[1] / k];
    assert!(
        (v[0] - ex[0]).abs() < 1e-9 * ex[0].abs() && (v[1] - ex[1]).abs() < 1e-9 * ex[1].abs(),
        "tilt {v:?} vs {ex:?}"
    );
    // Coriolis f = 1.46e-4 1/s
    let f = 1.46e-4;
    let v = run(&["forcing.coriolis.parameter=1.46e-4"]);
    let b = rh * f;
    // (k I + b J) v = t_a with J v = k x v = (-vy, vx)
    let det = k * k + b * b;
    let ex = [(k * ta[0] + b * ta[1]) / det, (k * ta[1] - b * ta[0]) / det];
    assert!(
        (v[0] - ex[0]).abs() < 1e-6 * ex[1].abs() && (v[1] - ex[1]).abs() < 1e-6 * ex[1].abs(),
        "coriolis {v:?} vs {ex:?}"
    );
    assert!(
        v[0] < 0.0,
        "drift turns to the right of the wind on the northern hemisphere"
    );
    // ocean current
    let v = run(&["forcing.water.current=[0.02, 0.0]"]);
    assert!(
        (v[0] - 0.02).abs() < 1e-9 && (v[1] - ta[1] / k).abs() < 1e-9 * (ta[1] / k).abs(),
        "current {v:?}"
    );
}

/// Rigid drift across cell edges (the points move 560 m, more than a cell of 1 km minus the first
/// row's 250 m): no cell-crossing blow-up, the stress stays at rounding level. With linear shape
/// functions this needs the mass guard (default 0.5 of the smallest point mass; at 0.05, as in the C
/// yardstick, this drift blows up when the first row crosses).
#[test]
fn free_drift_across_cells_stays_unstressed() {
    for shape in ["\"linear\"", "\"gimp\"", "\"bspline2\""] {
        let sh = format!("solver.shape={shape}");
        let s = scene(DRIFT, &[&sh]);
        let mut m = model(&s);
        advance(&mut m, 60000.0);
        let p = m.particles();
        let ymin = p.y.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            ymin < -300.0,
            "{shape}: the ice did not cross a cell edge (ymin {ymin})"
        );
        let smax = p.stress.iter().map(|s| s.max_abs()).fold(0.0, f64::max);
        assert!(smax < 1e-6, "{shape}: max |sigma| {smax} Pa");
        let vt = -0.0012 * 1.2 * 5.98 * 5.98 / (0.00536 * 1026.0);
        assert!(
            p.vy.iter().all(|v| (v - vt).abs() < 1e-9 * vt.abs()),
            "{shape}: not at the terminal velocity"
        );
    }
}
