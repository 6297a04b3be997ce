//! Tests of the step that reach inside the model: the kernels on random nodal fields against the
//! reference, the column window, the checks and sorts after changed or failed steps, restore, the
//! automatic threads. (`tests/mpm_oracle.rs` checks whole steps through the public API.)

use super::bands::NodeRect;
use super::constitutive::{MODEL_DECOHESIVE, MODEL_ELASTIC, MODEL_OTHER, Stiff, model_code};
use super::forcing::Forcing;
use super::g2p::G2pUsl;
use super::grid::{Boundary, Grid, Node, Sides};
use super::p2g::P2g;
use super::particles::{NewPoint, Particles};
use super::points::{BandOut, PView, Reach, Widths};
use super::shape::{Bspline2, Gimp, GimpExact, GimpUniform, Linear, Shape, ShapeKind};
use super::simd::{Simd, dispatch, simd_level};
use super::solver::*;
use super::team::{Ptr, Team};
use crate::material::{MAX_CRACKS, Material};
use crate::tensor::Sym2;
use std::marker::PhantomData;

/// Uniform numbers in [0, 1) from a xorshift64 generator seeded with `seed` (reproducible).
fn uniform(mut r: u64) -> impl FnMut() -> f64 {
    move || {
        r ^= r << 13;
        r ^= r >> 7;
        r ^= r << 17;
        (r >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn levels() -> Vec<Simd> {
    [Simd::Off, Simd::Avx2, Simd::Avx512]
        .into_iter()
        .filter(|&l| l <= simd_level())
        .collect()
}

/// The benchmark's block (`mpm/bench-block.toml`) with cells of `cell` m and `threads`.
fn block_model(cell: f64, threads: usize) -> Mpm {
    let text = include_str!("../../mpm/bench-block.toml");
    let path = std::path::Path::new("mpm/bench-block.toml");
    let sets = [
        format!("grid.cell={cell:e}"),
        format!("solver.threads={threads}"),
    ];
    let s = crate::scene::load_scene_text(text, path, &sets).unwrap();
    crate::mpm::run::build(&s, None).unwrap()
}

/// A model of `mpm/leads-parallel.toml` (800 points with cracks) with `solver.threads = t`;
/// `team`: give it a 2-thread team whatever the machine has.
fn leads_model(t: usize, team: bool) -> Mpm {
    let text = include_str!("../../mpm/leads-parallel.toml");
    let path = std::path::Path::new("mpm/leads-parallel.toml");
    let s = crate::scene::load_scene_text(text, path, &[format!("solver.threads={t}")]).unwrap();
    let mut m = crate::mpm::run::build(&s, None).unwrap();
    if team {
        m.team = Some(Team::new(2).unwrap());
    }
    m
}

/// `k` plain steps of `m` at its stable time step.
fn run_steps(m: &mut Mpm, k: usize) {
    for _ in 0..k {
        let dt = m.stable_dt();
        m.step(dt).unwrap();
    }
}

/// The streams of the points a step writes, bit for bit, and their cracks (`Debug` prints each
/// `f64` exactly).
fn point_bits(p: &Particles) -> (Vec<u64>, String) {
    let mut v = Vec::with_capacity(10 * p.len());
    for k in 0..p.len() {
        let s = p.stress[k];
        v.extend(
            [
                p.x[k], p.y[k], p.vx[k], p.vy[k], p.area[k], s.xx, s.yy, s.xy, p.len[k],
            ]
            .map(f64::to_bits),
        );
        v.push(p.id[k] as u64);
    }
    let cracked = (0..p.len())
        .filter(|&k| p.n_cracks[k] > 0)
        .map(|k| format!("{} {:?}", p.n_cracks[k], p.cracks[k]))
        .collect();
    (v, cracked)
}

fn node_bits(n: &Node) -> [u64; 6] {
    [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits)
}

/// One step of `m` and of the reference from the same state: the points and nodes bit for bit the
/// same after it; and no node outside the step's rectangle holds a value.
fn step_alike(m: &mut Mpm, what: &str) {
    let dt = m.stable_dt();
    let (p, nodes) = m.reference_step(dt).unwrap();
    m.step(dt).unwrap();
    assert_eq!(point_bits(&p), point_bits(&m.particles), "{what}: points");
    for (k, (a, b)) in nodes.iter().zip(&m.nodes).enumerate() {
        assert_eq!(node_bits(a), node_bits(b), "{what}: node {k}");
    }
    zero_outside(m, what);
}

/// Nodes outside `dirty` are zero.
fn zero_outside(m: &Mpm, what: &str) {
    let rl = m.grid.row_len();
    let NodeRect {
        rows: (r0, r1),
        cols: (c0, c1),
    } = m.dirty;
    for (k, n) in m.nodes.iter().enumerate() {
        let (r, c) = (k / rl, k % rl);
        if !((r0..r1).contains(&r) && (c0..c1).contains(&c)) {
            assert_eq!(
                node_bits(n),
                [0; 6],
                "{what}: node ({r}, {c}) outside {:?}",
                m.dirty
            );
        }
    }
}

#[test]
fn automatic_threads_follow_the_cost_of_a_serial_step() {
    let (slow, fast) = (4.0 * AUTO_PARALLEL_SECONDS, 0.25 * AUTO_PARALLEL_SECONDS);
    let mut m = leads_model(0, true);
    let n = m.particles.len();
    assert!(n < AUTO_PARALLEL_POINTS);
    assert!(!m.parallel, "a small model starts serial");
    // single slow steps (noise) do not switch; a run of them does
    for _ in 0..10 {
        m.choose_threads(slow, n);
        m.choose_threads(fast, n);
    }
    assert!(!m.parallel);
    for k in 0..AUTO_SLOW_STEPS {
        assert!(!m.parallel, "switched after {k} slow steps");
        m.choose_threads(slow, n);
    }
    assert!(m.parallel);
    // in parallel, one serial step in AUTO_PROBE_EVERY re-measures ...
    for _ in 0..AUTO_PROBE_EVERY - 1 {
        m.choose_threads(fast, n);
        assert!(m.parallel);
    }
    m.choose_threads(fast, n);
    assert!(!m.parallel, "no probe step");
    // ... and a cheap serial step keeps the run serial
    m.choose_threads(fast, n);
    assert!(!m.parallel);
    // many points: always the team
    m.choose_threads(0.0, AUTO_PARALLEL_POINTS);
    assert!(m.parallel);
    // explicit counts are not touched
    let mut one = leads_model(1, false);
    for _ in 0..2 * AUTO_SLOW_STEPS {
        one.choose_threads(slow, n);
    }
    assert!(!one.parallel && one.team.is_none());
    let mut two = leads_model(2, false);
    assert!(two.parallel);
    for _ in 0..2 * AUTO_PROBE_EVERY {
        two.choose_threads(fast, n);
    }
    assert!(two.parallel);
}

#[test]
fn switching_between_serial_and_parallel_steps_leaves_the_results_bitwise() {
    let mut serial = leads_model(1, false);
    let mut mixed = leads_model(0, true);
    for k in 0..150 {
        // runs of parallel and serial steps, as the automatic choice makes them
        mixed.parallel = (k / 7) % 2 == 0;
        let dt = serial.stable_dt();
        assert_eq!(dt.to_bits(), mixed.stable_dt().to_bits(), "dt of step {k}");
        serial.step(dt).unwrap();
        mixed.step(dt).unwrap();
        assert_eq!(
            point_bits(&serial.particles),
            point_bits(&mixed.particles),
            "step {k}"
        );
    }
    assert!(mixed.parallel_steps() > 0 && mixed.parallel_steps() < 150);
    assert!(
        serial.particles.n_cracks.iter().any(|&c| c > 0),
        "no cracked points"
    );
}

#[test]
fn cracks_band_changes_and_removed_points_match_the_reference() {
    // cracked decohesive points (the G2P's full update), points crossing bands (sorts) and
    // points leaving the grid (removed)
    for threads in [1, 2] {
        let mut m = leads_model(threads, false);
        m.cfg.on_exit = ExitPolicy::Remove;
        let n = m.particles.len();
        for p in (0..n).step_by(53) {
            m.particles.vy[p] = 40.0;
            m.particles.vx[p] = 25.0;
        }
        let top = m.grid.y1();
        for (k, p) in (7..n).step_by(131).enumerate() {
            m.particles.y[p] = top - 300.0 - 1000.0 * k as f64;
            m.particles.vy[p] = 60.0;
        }
        for k in 0..150 {
            step_alike(&mut m, &format!("{threads} threads, step {k}"));
        }
        assert!(m.counters.removed > 0, "no point left the grid");
        assert!(m.counters.sorts > 10, "too few band changes");
        assert!(
            m.particles.n_cracks.iter().any(|&c| c > 0),
            "no cracked points"
        );
    }
}

#[test]
fn the_column_window_follows_points_that_leave_it_sideways() {
    // the benchmark's block (8,192 points) and two clusters of 16 points above it, in one cell
    // each (so that the lanes take them), thrown left and right at 200 m/s: they leave the column
    // window of the first sort within a few dozen steps and stop at the side walls. Every step
    // matches the reference, and no node outside the step's rectangle holds a value.
    for (threads, simd) in [(1, Simd::Off), (1, Simd::Avx2), (2, Simd::Avx512)] {
        for shape in [ShapeKind::Linear, ShapeKind::Gimp] {
            let mut m = block_model(0.0125, threads);
            m.cfg.shape = shape;
            m.set_simd(simd);
            for k in 0..32 {
                let p = 97 * k;
                let right = k < 16;
                let q = (k % 16) as f64;
                m.particles.x[p] = if right { 0.88 } else { 0.12 } + 4e-4 * (q % 4.0);
                m.particles.y[p] = if right { 0.8 } else { 0.9 } + 4e-4 * (q / 4.0).floor();
                m.particles.vx[p] = if right { 200.0 } else { -200.0 };
                m.particles.vy[p] = 0.0;
            }
            let rl = m.grid.row_len();
            let mut windows = vec![];
            for k in 0..90 {
                step_alike(
                    &mut m,
                    &format!("{threads} threads, {simd:?}, {shape:?}, step {k}"),
                );
                if windows.last() != Some(&m.bands.cols) {
                    windows.push(m.bands.cols);
                }
            }
            // the block alone spans storage columns 9..74 (of 83), the clusters 71..12
            assert!(windows[0].1 - windows[0].0 < rl - 6, "{windows:?}");
            let last = windows[windows.len() - 1];
            assert!(
                last.0 < windows[0].0 && last.1 > windows[0].1,
                "the window did not follow the points: {windows:?}"
            );
        }
    }
}

#[test]
fn the_column_window_holds_for_points_thrown_at_random() {
    // 24 points at random places above the block, thrown sideways at random speeds (up to
    // 200 m/s either way; both edges of the window, in no fixed order)
    let mut rnd = uniform(12345);
    for (threads, simd) in [
        (1, Simd::Off),
        (2, Simd::Avx2),
        (1, Simd::Avx512),
        (2, Simd::Avx512),
    ] {
        for trial in 0..3 {
            let mut m = block_model(0.0125, threads);
            m.set_simd(simd);
            for k in 0..24 {
                let p = 131 * k + trial;
                let (x, y, v) = (
                    0.15 + 0.7 * rnd(),
                    0.75 + 0.2 * rnd(),
                    (rnd() - 0.5) * 400.0,
                );
                let q = m.particles_mut();
                (q.x[p], q.y[p], q.vx[p], q.vy[p]) = (x, y, v, 0.0);
            }
            for k in 0..60 {
                step_alike(
                    &mut m,
                    &format!("{threads} threads, {simd:?}, trial {trial}, step {k}"),
                );
            }
        }
    }
}

#[test]
fn points_changed_through_particles_mut_are_checked_and_sorted_before_the_next_step() {
    let mut m = block_model(0.0125, 2);
    run_steps(&mut m, 5);
    // every point in the band of its stencil row
    let banded = |m: &Mpm| {
        let per_band = (m.bands.band_rows * m.grid.row_len()) as u32;
        let s = &m.bands.starts;
        (0..m.bands.count()).all(|b| {
            (s[b]..s[b + 1]).all(|p| {
                let k = super::bands::Bands::stencil_key::<Linear>(&m.grid, &m.particles, p);
                (k / per_band) as usize == b
            })
        })
    };
    // points moved across bands and sideways out of the column window, between steps
    let dx = m.grid.dx;
    let n = m.particles().len();
    for p in (0..n).step_by(7) {
        let q = m.particles_mut();
        q.y[p] += 5.0 * dx;
        q.x[p] -= 3.0 * dx;
    }
    assert!(!banded(&m));
    step_alike(&mut m, "moved points");
    assert!(banded(&m), "the step did not sort the moved points");
    // points the kernels cannot take: a setup error naming them, before anything runs
    let dt = m.stable_dt();
    let id = m.particles().id[3];
    let x = m.particles().x[3];
    let steps = m.counters.steps;
    m.particles_mut().x[3] = m.grid.x1() + 1.0;
    let e = m.step(dt).unwrap_err().to_string();
    assert!(
        e.contains(&format!("material point {id} at")) && e.contains("outside the grid"),
        "{e}"
    );
    m.particles_mut().x[3] = f64::NAN;
    let e = m.step(dt).unwrap_err().to_string();
    assert!(e.contains("outside the grid"), "{e}");
    m.particles_mut().x[3] = x;
    let a = m.particles_mut().area.pop().unwrap();
    let e = m.step(dt).unwrap_err().to_string();
    assert!(
        e.contains("`area`") && e.contains(&format!("{n} points")),
        "{e}"
    );
    m.particles_mut().area.push(a);
    m.particles_mut().mat[5] = 7;
    let e = m.step(dt).unwrap_err().to_string();
    assert!(e.contains("names material 7 of 1"), "{e}");
    m.particles_mut().mat[5] = 0;
    m.particles_mut().n_cracks[9] = (MAX_CRACKS + 1) as u8;
    let e = m.step(dt).unwrap_err().to_string();
    assert!(e.contains("cracks: at most"), "{e}");
    m.particles_mut().n_cracks[9] = 0;
    assert_eq!(m.counters.steps, steps, "a refused step ran");
    m.step(dt).unwrap();
    assert!(banded(&m));
}

#[test]
fn a_step_after_a_failed_step_checks_and_sorts_the_points_first() {
    // a time step far too long blows the block out of the box: the step fails with its points'
    // new positions written, some outside the grid; the next step must refuse them (not run the
    // kernels on them)
    let mut m = block_model(0.0125, 1);
    let dt = m.stable_dt();
    m.step(dt).unwrap();
    let e = m.step(10.0).unwrap_err();
    assert!(matches!(e, MpmError::LeftGrid { .. }), "{e}");
    let g = m.grid;
    assert!((0..m.particles.len()).any(|p| !g.contains(m.particles.x[p], m.particles.y[p])));
    for _ in 0..2 {
        let e = m.step(dt).unwrap_err().to_string();
        assert!(e.contains("outside the grid"), "{e}");
    }

    // a failed constitutive update ends a step after another point left the column window (but
    // not the grid): the next step sorts, so its window holds that point's nodes
    let text = include_str!("../../mpm/bench-block.toml");
    let path = std::path::Path::new("mpm/bench-block.toml");
    let sets = [
        "grid.cell=0.0125".to_string(),
        "solver.threads=1".to_string(),
        "ice.0.material={ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = 1.0e3, tau_sf = 6.0e2, u0 = 1.0, s_m = 4.0, fc = 5.0e3 }".to_string(),
    ];
    let sc = crate::scene::load_scene_text(text, path, &sets).unwrap();
    let mut m = crate::mpm::run::build(&sc, None).unwrap();
    let dt = m.stable_dt();
    m.step(dt).unwrap();
    let n = m.particles.len();
    {
        let q = m.particles_mut();
        // above the block, thrown 0.47 m left in one step: out of the window, in the grid
        q.x[0] = 0.5;
        q.y[0] = 0.95;
        q.vx[0] = -0.47 / dt;
        q.vy[0] = 0.0;
        // past its strength with an invalid length: its update in the G2P fails
        q.stress[n / 2] = Sym2::new(5.0e3, 0.0, 0.0);
        q.len[n / 2] = -1.0;
    }
    let before = m.bands.cols;
    assert!(m.step(dt).is_err());
    // stepping on after the error, the points untouched: the step sorts first (the window now
    // reaches the thrown point's column, 3) and the grid stays consistent
    assert!(m.step(dt).is_err());
    assert!(
        before.0 > 3 && m.bands.cols.0 <= 3,
        "{before:?} -> {:?}",
        m.bands.cols
    );
    zero_outside(&m, "after the failed steps");
}

#[test]
fn restore_sorts_by_the_restored_points_and_sets_their_window() {
    // a state whose bands do not fit its points (the same points 20 cells higher), restored with
    // `needs_sort = false`: the next step sorts them all the same
    let mut m = block_model(0.0125, 2);
    run_steps(&mut m, 3);
    let mut st = m.solver_state();
    assert!(!st.needs_sort);
    let mut p = Particles::default();
    p.copy_from(&m.particles);
    for y in p.y.iter_mut() {
        *y += 20.0 * m.grid.dx;
    }
    st.needs_sort = false;
    m.restore(p, st).unwrap();
    step_alike(&mut m, "restored higher");

    // a roll-back into a model whose window has moved on since the checkpoint: the restored
    // points get their own window
    let mut m = block_model(0.0125, 2);
    run_steps(&mut m, 3);
    let st = m.solver_state();
    let mut p = Particles::default();
    p.copy_from(&m.particles);
    let dx = m.grid.dx;
    for x in m.particles_mut().x.iter_mut() {
        *x += 8.0 * dx;
    }
    run_steps(&mut m, 1);
    m.restore(p, st).unwrap();
    for k in 0..3 {
        step_alike(&mut m, &format!("rolled back, step {k}"));
    }
}

/// A 9 x 7 grid of 0.5 m cells with slip walls and 403 points: chunks of 64 and a tail that is not
/// a multiple of the lanes, inside the domain by a margin; stresses up to 25 kPa, so that some
/// intact points of `table2` (tau_nf 15 kPa) fail and crack while the others pass the elastic
/// check. Points 96..160 come in runs of four in one cell (aligned with the four-wide groups and
/// the halves of the eight-wide ones: the shared-stencil loads), 200..250 in runs of five
/// (across those boundaries); the rest anywhere; with `edges`, points 0..3 on the domain's corners.
fn kernel_cloud(grid: &Grid, seed: u64, edges: bool) -> Particles {
    let mut u = uniform(seed);
    let mut p = Particles::default();
    let (w, h) = (grid.nx as f64 * grid.dx, grid.ny as f64 * grid.dx);
    for k in 0..403 {
        let (x, y) = match k {
            0..3 if edges => (grid.x0 + w * (k % 2) as f64, grid.y0 + h * (k / 2) as f64),
            96..160 | 200..250 => {
                let cell = if k < 160 { k / 4 } else { k / 5 };
                let (ci, cj) = (cell % grid.nx, (cell / grid.nx) % grid.ny);
                (
                    grid.x0 + (ci as f64 + 0.05 + 0.9 * u()) * grid.dx,
                    grid.y0 + (cj as f64 + 0.05 + 0.9 * u()) * grid.dx,
                )
            }
            _ => (
                grid.x0 + 0.05 + (w - 0.1) * u(),
                grid.y0 + 0.05 + (h - 0.1) * u(),
            ),
        };
        p.push(NewPoint {
            x,
            y,
            area: 0.01 + 0.05 * u(),
            thick: 0.5 + u(),
            compactness: 1.0,
            density: 900.0,
            mat: 0,
        });
        p.vx[k] = u() - 0.5;
        p.vy[k] = u() - 0.5;
        // GIMP's half-widths differ per point and per axis (0.5 sqrt(A) along x)
        p.half_width_y[k] *= 0.6 + 0.04 * ((7 * k) % 10) as f64;
        let a = if k % 3 == 0 { 2.5e4 } else { 5e3 };
        if k % 5 != 3 {
            p.stress[k] = Sym2::new(a * (u() - 0.5), a * (u() - 0.5), a * (u() - 0.5));
        }
    }
    p
}

fn kernel_grid() -> Grid {
    let s = Sides {
        left: Boundary::Slip,
        right: Boundary::Slip,
        bottom: Boundary::Slip,
        top: Boundary::Slip,
    };
    Grid {
        x0: -1.0,
        y0: 2.0,
        dx: 0.5,
        nx: 9,
        ny: 7,
        sides: s,
    }
}

/// The USL G2P kernel of model `m` over its points `lo..` at `level`, from `m.nodes`, as the step
/// runs it (band 0 of `rows` rows); the BandOut as a string.
fn run_g2p<S: Shape>(m: &mut Mpm, lo: usize, dt: f64, rows: usize, level: Simd) -> String {
    let stiff: Vec<Stiff> = m.materials.iter().map(Stiff::of).collect();
    let (grid, cfg) = (m.grid, m.cfg);
    let nodes = Ptr(m.nodes.as_mut_ptr());
    let (n, pv) = (m.particles.len(), PView::new(&mut m.particles, &grid));
    let reach = Reach {
        band: 0,
        band_rows: rows,
        cols: (0, grid.row_len()),
    };
    macro_rules! k {
        ($m:expr) => {
            dispatch(
                level,
                G2pUsl::<S, { $m }> {
                    grid: &grid,
                    nodes,
                    pv,
                    lo,
                    hi: n,
                    reach,
                    dt,
                    cfg: &cfg,
                    mats: &m.materials,
                    stiff: &stiff,
                    shape: PhantomData,
                },
            )
        };
    }
    let out: BandOut = match model_code(&m.materials) {
        MODEL_ELASTIC => k!(MODEL_ELASTIC),
        MODEL_DECOHESIVE => k!(MODEL_DECOHESIVE),
        _ => k!(MODEL_OTHER),
    };
    format!(
        "{:x} {} {} {:?}",
        out.vmax.to_bits(),
        out.moved,
        out.n_out,
        out.err
    )
}

/// The G2P kernel on random nodal fields (velocity gradients of order 1/s, FLIP increments), for
/// every shape, level and model, against the reference G2P: the points bit for bit, the faults
/// alike, and the kernels' flags alike at every level.
fn g2p_on_random_nodes<S: Shape>(shape: ShapeKind, exact: bool) {
    let grid = kernel_grid();
    let mut u = uniform(0x9e37_79b9_7f4a_7c15u64);
    let mut nodes = vec![Node::default(); grid.len()];
    for nd in nodes.iter_mut() {
        (nd.px, nd.py, nd.fx, nd.fy) = (u() - 0.5, u() - 0.5, 0.1 * (u() - 0.5), u() - 0.5);
    }
    // the nodes on the right wall move outwards: a point there leaves the domain
    for row in nodes.chunks_mut(grid.row_len()) {
        row[grid.nx + 1].px = 0.3 + 0.2 * u();
    }
    let mut p0 = kernel_cloud(&grid, 0x9e37_79b9_7f4a_7c15u64, false);
    if exact {
        exact_widths(&mut p0, grid.dx);
    }
    for (name, objective, flip) in [
        ("elastic", true, 1.0),
        ("elastic", false, 0.95),
        ("table2", true, 0.98),
        ("table2", false, 1.0),
        ("hibler", true, 1.0),
    ] {
        let mat = Material::preset(name).unwrap();
        let cfg = SolverConfig {
            shape,
            objective,
            flip,
            on_exit: ExitPolicy::Remove,
            ..Default::default()
        };
        let mut m = Mpm::new(grid, p0.clone(), vec![mat], &[900.0], Forcing::NONE, cfg).unwrap();
        m.nodes.copy_from_slice(&nodes);
        let mut changed = 0;
        // spins below and above the small-angle range, then a step of the cracked points
        for dt in [2e-5, 1e-3, 1e-3] {
            let mut want = m.particles.clone();
            super::reference::g2p_usl(&m, &nodes, &mut want, dt).unwrap();
            let before = m.particles.clone();
            let mut flags = None;
            for level in levels() {
                m.particles = before.clone();
                let rows = if dt < 1e-4 { 4 } else { grid.rows() };
                let o = run_g2p::<S>(&mut m, 0, dt, rows, level);
                assert_eq!(
                    point_bits(&want),
                    point_bits(&m.particles),
                    "{name}, dt {dt}, {level:?}"
                );
                assert_eq!(want.n_cracks, m.particles.n_cracks);
                let f = flags.get_or_insert(o.clone());
                assert_eq!(*f, o, "{name}, dt {dt}, {level:?}: flags");
                assert_eq!(o.contains(" true "), dt < 1e-4, "{name}: moved flag {o}");
            }
            changed += (0..m.particles.len())
                .filter(|&k| m.particles.stress[k] != before.stress[k])
                .count();
        }
        assert!(changed > 0, "{name}: no stress changed");
        if name == "table2" {
            let cracked = m.particles.n_cracks.iter().filter(|&&c| c > 0).count();
            assert!(cracked > 20 && cracked < 383, "{name}: {cracked} cracked");
        }
    }
    // faults in any lane, named at the first point in order: a non-finite velocity (point 13:
    // lane 5), a non-finite stress before a non-finite velocity (14, 17), a point that leaves the
    // domain (13, on the right wall: an error), over all points and from point 5 (scalar tails)
    let mat = Material::preset("elastic").unwrap();
    let cfg = SolverConfig {
        shape,
        ..Default::default()
    };
    let inf = Sym2::new(f64::INFINITY, 0.0, 0.0);
    let mut cases: Vec<(Particles, &str)> = Vec::new();
    let mut q = p0.clone();
    q.vx[13] = f64::NAN;
    cases.push((q, "Some((13, NonFinite(\"velocity\")))"));
    let mut q = p0.clone();
    q.stress[14] = inf;
    q.vx[17] = f64::NAN;
    cases.push((q, "Some((14, NonFinite(\"stress\")))"));
    let mut q = p0.clone();
    q.x[13] = grid.x1() - 1e-9;
    cases.push((q, "Some((13, Left))"));
    for (q, want) in cases {
        for lo in [0, 5] {
            let mut m = Mpm::new(grid, q.clone(), vec![mat], &[900.0], Forcing::NONE, cfg).unwrap();
            m.nodes.copy_from_slice(&nodes);
            for level in levels() {
                let o = run_g2p::<S>(&mut m, lo, 2e-5, grid.rows(), level);
                assert!(
                    o.ends_with(want),
                    "{shape:?}, {want}, from {lo}, {level:?}: {o}"
                );
                m.particles = q.clone();
            }
        }
    }
}

#[test]
fn the_g2p_kernel_on_random_nodes_matches_the_reference_at_every_level() {
    g2p_on_random_nodes::<Linear>(ShapeKind::Linear, false);
    g2p_on_random_nodes::<Gimp>(ShapeKind::Gimp, false);
    g2p_on_random_nodes::<GimpExact>(ShapeKind::Gimp, true);
    g2p_on_random_nodes::<GimpUniform>(ShapeKind::Gimp, true);
    g2p_on_random_nodes::<Bspline2>(ShapeKind::Bspline2, false);
}

/// The P2G kernel (every `MOM`/`FORCE` form, over all points and over a range that starts and
/// ends inside a run of four) against the reference P2G, and a non-finite point named alike.
fn p2g_matches<S: Shape>(shape: ShapeKind, exact: bool) {
    let mut grid = kernel_grid();
    grid.dx = 0.37;
    let mut p = kernel_cloud(&grid, 0x2545_f491_4f6c_dd1du64, true);
    if exact {
        exact_widths(&mut p, grid.dx);
    }
    let cfg = SolverConfig {
        shape,
        ..Default::default()
    };
    let mat = Material::preset("elastic").unwrap();
    let mut m = Mpm::new(grid, p.clone(), vec![mat], &[900.0], Forcing::NONE, cfg).unwrap();
    // the model takes each point's widths, or (exact) one power of two in cells for all
    let widths = if exact {
        Widths::Exact
    } else {
        Widths::PerPoint
    };
    assert!(shape != ShapeKind::Gimp || m.gimp_widths == widths);
    let bits = |v: &[Node]| v.iter().flat_map(node_bits).collect::<Vec<_>>();
    let run = |p: &mut Particles, lo: usize, hi: usize, level: Simd, form: u8| {
        let mut nodes = vec![Node::default(); grid.len()];
        let (np, pv) = (Ptr(nodes.as_mut_ptr()), PView::new(p, &grid));
        macro_rules! k {
            ($mom:expr, $force:expr) => {
                dispatch(
                    level,
                    P2g::<S, $mom, $force> {
                        grid: &grid,
                        nodes: np,
                        pv,
                        lo,
                        hi,
                        wet: false,
                        shape: PhantomData,
                    },
                )
            };
        }
        let o = match form {
            0 => k!(true, true),
            1 => k!(true, false),
            _ => k!(false, true),
        };
        (nodes, o)
    };
    let n = p.len();
    for form in 0..3u8 {
        let (mom, force) = [(true, true), (true, false), (false, true)][form as usize];
        for (lo, hi) in [(0, n), (5, n - 2)] {
            let order: Vec<usize> = (lo..hi).collect();
            m.particles = p.clone();
            let want = super::reference::p2g(&m, &p, &order, mom, force).unwrap();
            assert!(want.iter().filter(|d| d.m > 0.0 || d.fx != 0.0).count() > 50);
            for level in levels() {
                let (got, o) = run(&mut p, lo, hi, level, form);
                assert!(o.err.is_none());
                assert_eq!(
                    bits(&want),
                    bits(&got),
                    "{shape:?}, form {form}, {lo}..{hi}, {level:?}"
                );
            }
        }
    }
    // a non-finite point is named (the first one) at every level
    p.vy[397] = f64::NAN;
    p.stress[398] = Sym2::new(f64::INFINITY, 0.0, 0.0);
    p.stress[401] = Sym2::new(f64::NAN, 0.0, 0.0);
    p.stress[205] = Sym2::new(0.0, 0.0, f64::NAN);
    for level in levels() {
        for (lo, want) in [
            (0, "Some((205, NonFinite(\"stress\")))"),
            (390, "Some((397, NonFinite(\"velocity\")))"),
            (398, "Some((398, NonFinite(\"stress\")))"),
            (399, "Some((401, NonFinite(\"stress\")))"),
            (200, "Some((205, NonFinite(\"stress\")))"),
            (198, "Some((205, NonFinite(\"stress\")))"),
        ] {
            let (_, o) = run(&mut p, lo, n, level, 0);
            assert_eq!(
                format!("{:?}", o.err),
                want,
                "{shape:?}, {level:?}, from {lo}"
            );
        }
    }
}

#[test]
fn the_p2g_kernel_matches_the_reference_at_every_level() {
    p2g_matches::<Linear>(ShapeKind::Linear, false);
    p2g_matches::<Gimp>(ShapeKind::Gimp, false);
    p2g_matches::<GimpExact>(ShapeKind::Gimp, true);
    p2g_matches::<GimpUniform>(ShapeKind::Gimp, true);
    p2g_matches::<Bspline2>(ShapeKind::Bspline2, false);
}

/// One power-of-two half-width per axis in cell units (a quarter cell along x, an eighth along
/// y) for every point, for which GIMP runs as [`GimpExact`] (and may run as [`GimpUniform`]).
fn exact_widths(p: &mut Particles, dx: f64) {
    p.half_width_x.iter_mut().for_each(|h| *h = 0.25 * dx);
    p.half_width_y.iter_mut().for_each(|h| *h = 0.125 * dx);
}
