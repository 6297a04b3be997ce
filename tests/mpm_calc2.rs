//! Seed calculation 2 (mpm/schulkes-calc2.toml, Table 3) on coarse grids: the cracked points inside
//! the MPM evolve exactly as the single-point material update predicts, the return mapping keeps
//! every point admissible (`F <= tol`, seed eqs 5-6) and dissipative, the run has no NaN, and with
//! the scene's GIMP shape functions the ice never moves faster than free drift (no energy pumping).

use seaice::material::{Material, PointState, failure};
use seaice::mpm::Mpm;
use seaice::mpm::run::build;
use seaice::mpm::shape::{Gimp, Shape};
use seaice::mpm::solver::advance_state;
use seaice::scene::{Scene, load_scene_text};
use std::path::Path;

const CALC2: &str = include_str!("../mpm/schulkes-calc2.toml");

/// The calc-2 scene with 5 km cells (200 points) and the given extra overrides.
fn coarse(end: f64, extra: &[&str]) -> Scene {
    let mut o: Vec<String> = vec![
        "grid.cell=5000".into(),
        format!("time.end={end}"),
        format!("output.times=[{end}]"),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    load_scene_text(CALC2, Path::new("calc2.toml"), &o).unwrap_or_else(|e| panic!("{e}"))
}

fn state(m: &Mpm, k: usize) -> PointState {
    let p = m.particles();
    PointState {
        stress: p.stress[k],
        n_cracks: p.n_cracks[k],
        cracks: p.cracks[k],
        compactness: p.conc[k],
        thickness: p.thick[k],
    }
}

/// Velocity gradient `[dvx/dx, dvx/dy, dvy/dx, dvy/dy]` (1/s) at `(x, y)` from the nodal
/// velocities `v^{n+1}` the USL step left in the nodes, summed in the solver's order.
fn grad_at(m: &Mpm, x: f64, y: f64, hw: [f64; 2]) -> [f64; 4] {
    let g = &m.grid();
    let inv_dx = 1.0 / g.dx;
    // SAFETY: the point lies in the grid domain (the run checks it every step)
    let ((bi, wx, dwx), (bj, wy, dwy)) = unsafe {
        (
            Gimp::eval((x - g.x0) * inv_dx, hw[0] / g.dx),
            Gimp::eval((y - g.y0) * inv_dx, hw[1] / g.dx),
        )
    };
    let base = g.index(bi, bj);
    let rl = g.row_len();
    let mut l = [0.0; 4];
    for jb in 0..Gimp::N {
        for ia in 0..Gimp::N {
            let nd = &m.nodes()[base + jb * rl + ia];
            let gx = dwx[ia] * wy[jb];
            let gy = wx[ia] * dwy[jb];
            l[0] += nd.px * gx;
            l[1] += nd.px * gy;
            l[2] += nd.py * gx;
            l[3] += nd.py * gy;
        }
    }
    l.map(|v| v * inv_dx)
}

#[test]
fn cracked_points_follow_the_single_point_update_bitwise() {
    let s = coarse(86400.0, &[]);
    assert_eq!(s.solver.shape, seaice::mpm::ShapeKind::Gimp);
    let mut m = build(&s, Some(1)).unwrap();
    let n = m.particles().len();
    // per point id: position and state before the step, and the replayed state
    let mut replay: Vec<PointState> = vec![PointState::default(); n];
    let mut pos = vec![(0.0, 0.0); n];
    let (mut cracked_steps, mut steps) = (0usize, 0usize);
    while m.time < s.end {
        for k in 0..n {
            let id = m.particles().id[k] as usize;
            replay[id] = state(&m, k);
            pos[id] = (m.particles().x[k], m.particles().y[k]);
        }
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
        steps += 1;
        for k in 0..n {
            let id = m.particles().id[k] as usize;
            let p = m.particles();
            let l = grad_at(
                &m,
                pos[id].0,
                pos[id].1,
                [p.half_width_x[k], p.half_width_y[k]],
            );
            let mat = &m.materials()[m.particles().mat[k] as usize];
            let mut st = replay[id];
            advance_state(mat, &mut st, l, dt, m.particles().len[k], m.cfg().objective).unwrap();
            let got = state(&m, k);
            assert_eq!(
                st, got,
                "point {id} at step {steps}: replay differs from the MPM"
            );
            cracked_steps += (got.n_cracks > 0) as usize;
        }
    }
    // the comparison covered cracked points over many steps
    assert!(
        cracked_steps > 10 * n,
        "only {cracked_steps} cracked point-steps"
    );
}

/// Largest `F_n` over the cracks of every point and, for intact points, `max_n F_n` (`f_n = 1`);
/// smallest dissipation of a crack.
fn admissibility(m: &Mpm) -> (f64, f64) {
    let p = m.particles();
    let (mut fmax, mut dmin) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..p.len() {
        if let Material::Decohesive { params, .. } = &m.materials()[p.mat[k] as usize] {
            let nc = p.n_cracks[k] as usize;
            if nc == 0 {
                fmax = fmax.max(failure::max_over_directions(params, p.stress[k], 1.0).0);
            }
            for c in &p.cracks[k][..nc] {
                fmax = fmax.max(failure::f_n(
                    params,
                    p.stress[k],
                    c.angle,
                    c.softening(params),
                ));
                dmin = dmin.min(c.dissipation);
            }
        }
    }
    (fmax, dmin)
}

#[test]
fn every_point_stays_admissible_and_dissipative_after_every_step() {
    let s = coarse(2.0 * 86400.0, &[]);
    let mut m = build(&s, Some(1)).unwrap();
    let (mut fmax, mut dmin) = (f64::NEG_INFINITY, f64::INFINITY);
    while m.time < s.end {
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
        let (f, d) = admissibility(&m);
        fmax = fmax.max(f);
        dmin = dmin.min(d);
        assert!(f <= 1e-9, "F = {f} > tol at step {}", m.counters.steps);
        assert!(
            d >= -1e-9,
            "crack dissipation {d} < 0 at step {}",
            m.counters.steps
        );
    }
    let failed = m.particles().n_cracks.iter().filter(|&&c| c > 0).count();
    assert!(failed > 0, "calc 2 must fail somewhere");
    assert!(fmax.is_finite() && dmin.is_finite());
}

#[test]
fn coarse_calc2_completes_without_nan_and_slower_than_free_drift() {
    let s = coarse(86400.0, &[]);
    let mut m = build(&s, Some(1)).unwrap();
    while m.time < s.end {
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
    }
    let p = m.particles();
    for k in 0..p.len() {
        assert!(p.x[k].is_finite() && p.y[k].is_finite() && p.vx[k].is_finite());
        assert!(p.stress[k].is_finite());
        for c in &p.cracks[k][..p.n_cracks[k] as usize] {
            assert!(c.un.is_finite() && c.ut.is_finite() && c.un >= 0.0);
        }
    }
    // free drift t_a / (c_w rho_w): no point of ice held by shores can move faster (the wind does
    // no more work than on free ice); energy pumped in by the numerics would show here
    let free = 0.0012 * 1.2 * 5.98 * 5.98 / (0.00536 * 1026.0);
    assert!(
        m.max_speed() < free,
        "max |v| {} m/s above free drift {free} m/s",
        m.max_speed()
    );
}

#[test]
fn unilateral_shore_lets_the_ice_leave_but_not_enter() {
    // the left shore holds no tension: with it unilateral the ice may separate from it
    let s = coarse(86400.0, &["grid.boundary.left=\"contact\""]);
    let mut m = build(&s, Some(1)).unwrap();
    while m.time < s.end {
        let dt = m.stable_dt().min(s.end - m.time);
        m.step(dt).unwrap();
    }
    let p = m.particles();
    let xmin = p.x.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(xmin >= 0.0, "a point entered the left shore: x = {xmin}");
    assert!(m.max_speed().is_finite());
}

#[test]
fn regularisation_length_override_is_applied() {
    let s = coarse(1.0, &["ice.0.length=5000.0"]);
    assert!(s.particles.len.iter().all(|&l| l == 5000.0));
    let d = coarse(1.0, &[]);
    assert!(d.particles.len.iter().all(|&l| (l - 2500.0).abs() < 1e-9));
    assert!(load_scene_text(CALC2, Path::new("c.toml"), &["ice.0.length=-1.0".into()]).is_err());
}
