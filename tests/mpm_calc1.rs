//! Coarse calc 1 (5 km cells) against its references, thread determinism, failure reporting.
mod common;
use common::*;
use seaice::material::Elastic;
use seaice::mpm::MpmError;
use seaice::reference::{rel_l2, sigma_yy_1d, static_fe::StaticFe};
use seaice::scene::DEFAULT_SCENE;

const NU0: &str = include_str!("../mpm/schulkes-calc1-nu0.toml");

fn syy_error(text: &str, sets: &[&str], reference: impl Fn(f64, f64) -> f64) -> (f64, f64) {
    let s = scene(text, sets);
    let mut m = model(&s);
    advance(&mut m, s.end);
    let p = m.particles();
    let num: Vec<f64> = p.stress.iter().map(|s| s.yy).collect();
    // references at the material (initial) positions; ids are seeding indices
    let r: Vec<f64> = (0..p.len())
        .map(|k| {
            reference(
                s.particles.x[p.id[k] as usize],
                s.particles.y[p.id[k] as usize],
            )
        })
        .collect();
    (rel_l2(&num, &r), m.max_speed())
}

/// nu = 0: the 1D solution sigma_yy = (|t_a|/h)(y - 50 km) is exact. At 5 km cells (200 points)
/// linear and GIMP are within 5% (measured 4.3%; 2.5 km: 2.2%, see validation/calc1.md), the
/// boundary-modified B-spline within 1.2% (measured 0.85%; 2.5 km: 0.31%), all static to 1e-6 m/s.
#[test]
fn coarse_calc1_nu0_matches_the_exact_solution() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    for (shape, tol) in [
        ("\"linear\"", 0.05),
        ("\"gimp\"", 0.05),
        ("\"bspline2\"", 0.012),
    ] {
        let sh = format!("solver.shape={shape}");
        let (e, v) = syy_error(NU0, &["grid.cell=5000", &sh], |_, y| {
            sigma_yy_1d(y, 50e3, by)
        });
        assert!(e < tol, "{shape}: rel L2 {e}");
        assert!(v < 1e-6, "{shape}: max |v| {v} m/s: not static");
    }
}

/// The quadratic B-spline at 1, 4 and 9 points per cell on the nu = 0 calc 1, 5 km cells: within
/// 0.1%, 1.2% and 1.2% of the exact solution (measured 0.06%, 0.85%, 0.81%). With the uniform
/// spline at the shores (ghost nodes mirrored, their P2G sums dropped) the errors were 0.04%, 9.5%
/// and 7.7%: the first interior node's equation lacked the ghost's share of the internal force, a
/// spurious force of about sigma(0) N_-1 at the shore (see `Bspline2::fold_edge`).
#[test]
fn bspline_matches_the_exact_solution_at_any_points_per_cell() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    for (ppc, tol) in [(1, 0.001), (4, 0.012), (9, 0.012)] {
        let p = format!("ice.0.points_per_cell={ppc}");
        let (e, v) = syy_error(
            NU0,
            &["grid.cell=5000", "solver.shape=\"bspline2\"", &p],
            |_, y| sigma_yy_1d(y, 50e3, by),
        );
        assert!(e < tol, "bspline2 {ppc} ppc: rel L2 {e}");
        assert!(v < 1e-6, "bspline2 {ppc} ppc: max |v| {v} m/s: not static");
    }
}

/// Seed parameters (nu = 0.36) against the static plane-stress FE reference, 5 km cells.
#[test]
fn coarse_calc1_matches_the_static_fe_reference() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let fe = StaticFe::solve(25e3, 50e3, 40, 80, Elastic::seed(), [0.0, by]).unwrap();
    let (e, _) = syy_error(DEFAULT_SCENE, &["grid.cell=5000"], |x, y| {
        fe.stress_at(x, y).yy
    });
    // measured 5.1% at 5 km cells (2.5% at 2.5 km)
    assert!(e < 0.06, "rel L2 vs FE {e}");
}

/// The same scene gives bitwise identical points on 1 and 2 threads (and on 3).
#[test]
fn one_and_two_threads_are_bitwise_identical() {
    for order in ["\"usl\"", "\"musl\"", "\"usf\""] {
        let o = format!("solver.update={order}");
        let run = |threads: i64| {
            let t = format!("solver.threads={threads}");
            let s = scene(
                DEFAULT_SCENE,
                &["grid.cell=625", &o, &t, "solver.shape=\"gimp\""],
            );
            let mut m = model(&s);
            assert_eq!(m.threads(), threads as usize);
            for _ in 0..40 {
                let dt = m.stable_dt();
                m.step(dt).unwrap();
            }
            m.particles().clone()
        };
        let a = run(1);
        for th in [2, 3] {
            let b = run(th);
            assert_eq!(a.id, b.id);
            for k in 0..a.len() {
                assert_eq!(a.x[k].to_bits(), b.x[k].to_bits(), "{order} x of {k}");
                assert_eq!(a.vy[k].to_bits(), b.vy[k].to_bits(), "{order} vy of {k}");
                assert_eq!(a.stress[k], b.stress[k], "{order} stress of {k}");
            }
        }
    }
}

/// A point that leaves the grid is an error naming it, its position and the step; with
/// `on_exit = "remove"` it is removed and counted.
#[test]
fn leaving_the_grid_is_reported_or_counted() {
    // free drift at 9.4 mm/s towards y < 0 from 1 km above the grid edge: about 1.2 days
    let sets = [
        "grid.y0=-1000.0",
        "grid.height=20000.0",
        "time.end=200000.0",
    ];
    let s = scene(DRIFT, &sets);
    let mut m = model(&s);
    let mut err = None;
    while m.time < s.end {
        let dt = m.stable_dt();
        if let Err(e) = m.step(dt) {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("the ice must leave the grid");
    assert!(
        matches!(e, MpmError::LeftGrid { y, step, .. } if y < -1000.0 && step > 1000),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("material point") && msg.contains("step") && msg.contains("outside"),
        "{msg}"
    );

    let mut sets2 = sets.to_vec();
    sets2.push("solver.on_exit=\"remove\"");
    // by 160,000 s the drift has carried the first point row (y = 250 m) 1,498 m down, out of the
    // grid (edge at -1 km), and the second (y = 750 m) not yet: exactly one row of 20 points leaves
    sets2.push("time.end=160000.0");
    let s = scene(DRIFT, &sets2);
    let mut m = model(&s);
    let n0 = m.particles().len();
    advance(&mut m, s.end);
    let removed = m.counters.removed;
    assert_eq!(removed, 20, "removed {removed} of {n0}");
    assert_eq!(m.particles().len() + removed, n0);

    // every update order honours the policy (USF moves the points in its own pass)
    for order in ["\"usf\"", "\"musl\""] {
        let mut sets3 = sets2.clone();
        let o = format!("solver.update={order}");
        sets3.push(&o);
        let s = scene(DRIFT, &sets3);
        let mut m = model(&s);
        advance(&mut m, s.end);
        assert_eq!(
            m.counters.removed, 20,
            "{order}: removed {}",
            m.counters.removed
        );
    }
}

/// A step far beyond the CFL limit blows up; the failure is caught the step it appears and names
/// the point and the quantity (or the point that left the grid).
#[test]
fn blow_up_is_caught_and_named() {
    let s = scene(DEFAULT_SCENE, &[]);
    let mut m = model(&s);
    let dt = 40.0 * m.stable_dt();
    let mut res = Ok(());
    for _ in 0..200 {
        res = m.step(dt);
        if res.is_err() {
            break;
        }
    }
    match res {
        Err(MpmError::NonFinite { quantity, .. }) => {
            assert!(["stress", "velocity", "position"].contains(&quantity))
        }
        Err(MpmError::LeftGrid { .. }) => {}
        other => panic!("expected a caught blow-up, got {other:?}"),
    }
}

/// GIMP with each point's half-width (half its initial size, uGIMP): at 1, 4, 9, 16 and 25 points
/// per cell the nu = 0 calc 1 at 5 km cells matches the exact solution; and so does ice seeded in
/// two regions of different points per cell (4 below 25 km, 9 above), which a single half-width per
/// scene could not run.
#[test]
fn gimp_at_any_points_per_cell_and_mixed_regions_matches_the_exact_solution() {
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let exact = |_: f64, y: f64| sigma_yy_1d(y, 50e3, by);
    for ppc in [1, 4, 9, 16, 25] {
        let p = format!("ice.0.points_per_cell={ppc}");
        let (e, v) = syy_error(NU0, &["grid.cell=5000", "solver.shape=\"gimp\"", &p], exact);
        eprintln!("gimp {ppc} ppc: rel L2 {e:.4}, max |v| {v:.2e}");
        assert!(e < 0.06, "gimp {ppc} ppc: rel L2 {e}");
        assert!(v < 1e-6, "gimp {ppc} ppc: max |v| {v} m/s: not static");
    }
    let two = NU0.replace("y1 = 50000.0", "y1 = 25000.0").replace(
        "[output]",
        "[[ice]]\nx0 = 0.0\nx1 = 25000.0\ny0 = 25000.0\ny1 = 50000.0\nmaterial = \"elastic-nu0\"\nthickness = 2.0\ndensity = 917.0\npoints_per_cell = 9\n\n[output]",
    );
    let (e, v) = syy_error(&two, &["grid.cell=5000", "solver.shape=\"gimp\""], exact);
    eprintln!("gimp 4 + 9 ppc: rel L2 {e:.4}, max |v| {v:.2e}");
    assert!(e < 0.06, "gimp 4 + 9 ppc: rel L2 {e}");
    assert!(v < 1e-6, "gimp 4 + 9 ppc: max |v| {v} m/s: not static");
}

/// One point per cell with a mass guard that would cut the ice's corner nodes (the linear shapes'
/// default 0.5, or 0.5 asked for with GIMP or the B-spline) is refused at load with one line
/// naming the key, the guard and the way out; GIMP and the B-spline run it at their default guard 0,
/// and the linear shapes below a quarter.
#[test]
fn one_point_per_cell_with_an_edge_cutting_mass_guard_is_refused() {
    let load = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        seaice::scene::load_scene_text(NU0, std::path::Path::new("nu0.toml"), &sets)
    };
    for sets in [
        [
            "solver.shape=\"linear\"",
            "ice.0.points_per_cell=1",
            "solver.mass_guard=0.5",
        ],
        [
            "solver.shape=\"gimp\"",
            "ice.0.points_per_cell=1",
            "solver.mass_guard=0.5",
        ],
        [
            "solver.shape=\"bspline2\"",
            "ice.0.points_per_cell=1",
            "solver.mass_guard=0.3",
        ],
    ] {
        let e = load(&sets).unwrap_err().to_string();
        assert!(
            e.contains("ice.0.points_per_cell")
                && e.contains("mass_guard")
                && e.contains("below 0.250")
                && !e.contains('\n'),
            "{e}"
        );
    }
    assert!(
        load(&["ice.0.points_per_cell=1"]).is_err(),
        "linear at its default"
    );
    for sets in [
        ["solver.shape=\"gimp\"", "ice.0.points_per_cell=1"],
        ["solver.shape=\"bspline2\"", "ice.0.points_per_cell=1"],
        ["solver.mass_guard=0.2", "ice.0.points_per_cell=1"],
    ] {
        assert!(load(&sets).is_ok(), "{sets:?}");
    }
}

/// A checkpoint taken on the step that removed points restores, and the resumed model goes on
/// bit for bit as the original.
#[test]
fn a_checkpoint_right_after_points_left_the_grid_restores_and_resumes_bitwise() {
    let sets = [
        "grid.y0=-1000.0",
        "grid.height=20000.0",
        "time.end=160000.0",
        "solver.on_exit=\"remove\"",
    ];
    let s = scene(DRIFT, &sets);
    let mut m = model(&s);
    while m.counters.removed == 0 {
        let dt = m.stable_dt();
        m.step(dt).unwrap();
    }
    let st = m.solver_state();
    let mut p = seaice::mpm::Particles::default();
    p.copy_from(m.particles());
    let mut resumed = model(&s);
    resumed.restore(p, st).unwrap();
    for _ in 0..20 {
        let dt = m.stable_dt();
        assert_eq!(dt.to_bits(), resumed.stable_dt().to_bits());
        m.step(dt).unwrap();
        resumed.step(dt).unwrap();
    }
    let (a, b) = (m.particles(), resumed.particles());
    assert!(!a.is_empty() && a.len() == b.len());
    for k in 0..a.len() {
        assert_eq!(
            [a.x[k], a.y[k], a.vx[k], a.vy[k], a.stress[k].yy].map(f64::to_bits),
            [b.x[k], b.y[k], b.vx[k], b.vy[k], b.stress[k].yy].map(f64::to_bits),
            "point {}",
            a.id[k]
        );
    }
}
