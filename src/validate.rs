//! `seaice validate`: the verification and speed-against-error studies, regenerated from scratch
//! into one report (`report.md` with SVG figures and CSV tables).
//!
//! Studies:
//! 1. **Calc 1 convergence**: cell size x points per cell x shape function; relative L2 error of
//!    `sigma_yy` over all points (reference at each point's initial position) against (a) the 1D
//!    solution of the nu = 0 variant, `sigma_yy = (|t_a|/h)(y - 50 km)` (small strain), (a') the
//!    same column at finite strain ([`sigma_yy_1d_finite`], exact for the model the MPM
//!    integrates), and (b) the static 2D plane-stress finite-element reference of the seed's
//!    parameters ([`StaticFe::stress_recovered`]), over all points and (b') outside the two
//!    corner regions of the free right edge ([`CORNER_RADIUS`]); wall time; a Pareto figure (error
//!    against time) and the observed order of convergence `p = d ln(e) / d ln(dx)` (least squares
//!    over the cell sizes).
//! 2. **Time step**: CFL factor 0.1..1.0 on the nu = 0 variant; error and the stability boundary
//!    (the largest factor whose run stays bounded and static).
//! 3. **Single point**: the closing path (`material-tests/closing.toml`) against increments per leg,
//!    error of the end state against a fine run and wall time.
//! 4. **Calc 2 against resolution, and the VP run's cost**: the calc-2 scene (GIMP, Table 3,
//!    `L` = point size) at several cell sizes: failed fraction, largest `u_n/u_0` and `|u_t|/u_0`,
//!    open-water fraction, steps and wall time; and the viscous-plastic scene at the finest of them
//!    beside calc 2 (the cost of the two models at the same step).
//!
//! `--quick` runs a reduced version (coarse cells, 1 simulated day, fewer variants) that the test
//! suite runs; its checks (`Report::checks`) are asserted there.

use crate::driver::{self, PointPath};
use crate::material::Elastic;
use crate::mpm::recovery::recovered_stress;
use crate::mpm::run::build;
use crate::output::{ensure_dir, write_atomic, write_csv};
use crate::plot::{Chart, Series, Style};
use crate::reference::static_fe::StaticFe;
use crate::reference::{rel_l2, sigma_yy_1d, sigma_yy_1d_finite};
use crate::scene::{Scene, load_scene_text};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

const CALC1: &str = include_str!("../mpm/schulkes-calc1.toml");
const CALC1_NU0: &str = include_str!("../mpm/schulkes-calc1-nu0.toml");
const CLOSING: &str = include_str!("../material-tests/closing.toml");
const CALC2: &str = include_str!("../mpm/schulkes-calc2.toml");
const VP: &str = include_str!("../mpm/schulkes-vp.toml");

/// Radius (m) of the two corner regions of calc 1 left out of the error (b'): the ends of the free
/// right edge, `(25 km, 0)` on the bottom shore and the free corner `(25 km, 50 km)`, where the
/// static 2D solution has singular derivatives (its stress is bounded, but the FE reference
/// converges there at less than second order: validation/calc1.md). One coarsest cell.
pub const CORNER_RADIUS: f64 = 5000.0;

/// Whether a calc-1 point (initial position, m) lies outside both corner regions.
fn outside_corners(x: f64, y: f64) -> bool {
    (25e3 - x).hypot(y) > CORNER_RADIUS && (25e3 - x).hypot(50e3 - y) > CORNER_RADIUS
}

/// The seed's wind stress over the ice thickness: the body force (Pa/m) of the static problem.
fn body_force_y() -> f64 {
    -0.0012 * 1.2 * 5.98 * 5.98 / 2.0
}

/// Errors of a validation run.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Spec(#[from] crate::error::SpecError),
    #[error(transparent)]
    Mpm(#[from] crate::mpm::MpmError),
    #[error("single-point driver: {0}")]
    Driver(String),
    #[error("static FE reference: {0}")]
    Reference(String),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Options of `seaice validate`.
#[derive(Clone, Debug)]
pub struct ValidateOptions {
    pub quick: bool,
    pub out_dir: PathBuf,
    /// Print progress lines on stderr.
    pub verbose: bool,
}

/// One calc-1 run of the convergence study.
#[derive(Clone, Debug)]
pub struct Calc1Row {
    pub cell: f64,
    pub ppc: usize,
    pub shape: String,
    pub particles: usize,
    pub steps: u64,
    /// The run's mass guard (`solver.mass_guard`): the scene's default, except 0.2 at one point
    /// per cell with the linear shapes (their default 0.5 is refused there).
    pub guard: f64,
    /// nu = 0 against the small-strain 1D solution.
    pub err_nu0: f64,
    /// nu = 0 against the finite-strain 1D solution.
    pub err_nu0_fs: f64,
    /// Seed parameters against the static FE reference, all points.
    pub err_fe: f64,
    /// The same outside the two corner regions ([`CORNER_RADIUS`]).
    pub err_fe_out: f64,
    /// `err_nu0` and `err_fe_out` of the recovered stress ([`recovered_stress`]).
    pub err_nu0_rec: f64,
    pub err_fe_out_rec: f64,
    /// Wall time of one stress recovery over a step's (nu = 0 run, s).
    pub recovery_per_step: f64,
    /// Wall time of the two runs (s).
    pub wall: f64,
}

/// One run of the time-step study.
#[derive(Clone, Debug)]
pub struct CflRow {
    pub cfl: f64,
    pub steps: u64,
    pub err_nu0: Option<f64>,
    pub max_speed: Option<f64>,
    pub stable: bool,
    pub note: String,
}

/// One run of the single-point increment study.
#[derive(Clone, Debug)]
pub struct PointRow {
    pub increments: usize,
    /// Errors of one update per increment (`substep_tolerance = 0`): the return mapping's order.
    pub stress_err: f64,
    pub ut_err: f64,
    pub wall: f64,
    /// Stress error and wall time with the driver's sub-stepping (the default).
    pub stress_err_substep: f64,
    pub wall_substep: f64,
}

/// One run of the calc-2 resolution study (or the VP run).
#[derive(Clone, Debug)]
pub struct Calc2Row {
    /// `"decohesive"` (calc 2) or `"viscous-plastic"`.
    pub model: String,
    pub cell: f64,
    pub particles: usize,
    pub steps: u64,
    /// Points with a crack over all points (-).
    pub failed_fraction: f64,
    /// Largest `u_n / u_0` and `|u_t| / u_0` (-).
    pub max_un: f64,
    pub max_ut: f64,
    /// Open-water area of the leads over the ice area (-).
    pub open_water: f64,
    /// Largest F over the points at the end (-).
    pub max_f: f64,
    pub wall: f64,
}

/// The whole report.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub calc1: Vec<Calc1Row>,
    /// Observed order per (shape, ppc): `(shape, ppc, [order of err_nu0, err_nu0_fs, err_fe,
    /// err_fe_out])`.
    pub orders: Vec<(String, usize, [f64; 4])>,
    pub cfl: Vec<CflRow>,
    pub point: Vec<PointRow>,
    pub calc2: Vec<Calc2Row>,
    /// Checks that the quick version asserts: `(what, passed)`.
    pub checks: Vec<(String, bool)>,
    pub wall: f64,
}

fn scene_with(text: &str, name: &str, sets: &[String]) -> Result<Scene, ValidateError> {
    let mut all: Vec<String> = vec![
        "output.times=[]".into(),
        "output.csv=false".into(),
        "output.vtk=false".into(),
        "output.figures=false".into(),
    ];
    all.extend_from_slice(sets);
    Ok(load_scene_text(text, Path::new(name), &all)?)
}

/// sigma_yy (Pa) of a point with its initial position (x, y) (m).
type Syy = (f64, f64, f64);

/// A run to the scene's end: sigma_yy per point with the point's initial position, the same of
/// the recovered stress ([`recovered_stress`]), the step count, the final max speed, and the wall
/// time of one recovery and of an average step (s).
struct Run1 {
    syy: Vec<Syy>,
    recovered: Vec<Syy>,
    steps: u64,
    max_speed: f64,
    recovery_s: f64,
    step_s: f64,
}

fn run_syy(scene: &Scene) -> Result<Run1, ValidateError> {
    // automatic threads (each step serial or on all cores by its measured cost); results are
    // identical on any thread count
    let t = Instant::now();
    let mut m = build(scene, None)?;
    m.stepper().run_to(scene.end)?;
    let step_s = t.elapsed().as_secs_f64() / m.counters.steps.max(1) as f64;
    let t = Instant::now();
    let rec = recovered_stress(&m);
    let recovery_s = t.elapsed().as_secs_f64();
    let p = &m.particles;
    let at = |k: usize, v: f64| {
        let i = p.id[k] as usize;
        (scene.particles.x[i], scene.particles.y[i], v)
    };
    Ok(Run1 {
        syy: (0..p.len()).map(|k| at(k, p.stress[k].yy)).collect(),
        recovered: (0..p.len()).map(|k| at(k, rec[k].yy)).collect(),
        steps: m.counters.steps,
        max_speed: m.max_speed(),
        recovery_s,
        step_s,
    })
}

fn err_vs(values: &[(f64, f64, f64)], reference: impl Fn(f64, f64) -> f64) -> f64 {
    let num: Vec<f64> = values.iter().map(|v| v.2).collect();
    let r: Vec<f64> = values.iter().map(|v| reference(v.0, v.1)).collect();
    rel_l2(&num, &r)
}

/// [`err_vs`] over the points outside the corner regions.
fn err_vs_outside(values: &[(f64, f64, f64)], reference: impl Fn(f64, f64) -> f64) -> f64 {
    let kept: Vec<Syy> = values
        .iter()
        .filter(|v| outside_corners(v.0, v.1))
        .copied()
        .collect();
    err_vs(&kept, reference)
}

/// Least-squares slope of `ln e` against `ln h`.
pub fn observed_order(h: &[f64], e: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = h
        .iter()
        .zip(e)
        .filter(|(h, e)| **h > 0.0 && **e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Runs the studies and writes the report into `opts.out_dir`.
pub fn validate(opts: &ValidateOptions) -> Result<Report, ValidateError> {
    let t_all = Instant::now();
    ensure_dir(&opts.out_dir)?;
    let say = |s: String| {
        if opts.verbose {
            eprintln!("{s}");
        }
    };
    let quick = opts.quick;
    let end = if quick { 86400.0 } else { 259200.0 };
    let end_set = format!("time.end={end}");
    let mut rep = Report::default();

    // 1. calc 1 convergence
    let (fe_nx, fe_ny) = if quick { (40, 80) } else { (160, 320) };
    let t = Instant::now();
    let fe = StaticFe::solve(
        25e3,
        50e3,
        fe_nx,
        fe_ny,
        Elastic::seed(),
        [0.0, body_force_y()],
    )
    .map_err(ValidateError::Reference)?;
    say(format!(
        "static FE reference {fe_nx}x{fe_ny}: {:.2} s",
        t.elapsed().as_secs_f64()
    ));
    let cells: &[f64] = if quick {
        &[5000.0, 2500.0]
    } else {
        &[5000.0, 2500.0, 1250.0, 625.0]
    };
    let ppcs: &[usize] = if quick { &[1, 4] } else { &[1, 4, 9] };
    let shapes: &[&str] = if quick {
        &["linear", "bspline2"]
    } else {
        &["linear", "gimp", "bspline2"]
    };
    let by = body_force_y();
    let young = Elastic::seed().e;
    for &shape in shapes {
        for &ppc in ppcs {
            for &cell in cells {
                // one point per cell with the linear shapes: their default mass guard 0.5 is
                // refused (the ice's edge nodes would get no internal force); 0.2 keeps them
                let guard = (ppc == 1 && shape == "linear").then_some(0.2);
                let mut sets = vec![
                    format!("grid.cell={cell}"),
                    format!("ice.0.points_per_cell={ppc}"),
                    format!("solver.shape=\"{shape}\""),
                    end_set.clone(),
                ];
                if let Some(g) = guard {
                    sets.push(format!("solver.mass_guard={g}"));
                }
                let t = Instant::now();
                let s0 = scene_with(CALC1_NU0, "mpm/schulkes-calc1-nu0.toml", &sets)?;
                let r0 = run_syy(&s0)?;
                let s1 = scene_with(CALC1, "mpm/schulkes-calc1.toml", &sets)?;
                let r1 = run_syy(&s1)?;
                let (v0, v1, steps) = (&r0.syy, &r1.syy, r0.steps);
                let fe_at = |x: f64, y: f64| fe.stress_recovered(x, y).yy;
                let row = Calc1Row {
                    cell,
                    ppc,
                    shape: shape.into(),
                    particles: v0.len(),
                    steps,
                    guard: s0.solver.mass_guard,
                    err_nu0: err_vs(v0, |_, y| sigma_yy_1d(y, 50e3, by)),
                    err_nu0_fs: err_vs(v0, |_, y| sigma_yy_1d_finite(y, 50e3, by, young)),
                    err_fe: err_vs(v1, fe_at),
                    err_fe_out: err_vs_outside(v1, fe_at),
                    err_nu0_rec: err_vs(&r0.recovered, |_, y| sigma_yy_1d(y, 50e3, by)),
                    err_fe_out_rec: err_vs_outside(&r1.recovered, fe_at),
                    recovery_per_step: r0.recovery_s / r0.step_s,
                    wall: t.elapsed().as_secs_f64(),
                };
                say(format!(
                    "calc 1 {shape} ppc {ppc} cell {cell} m: err nu0 {:.4} (finite strain {:.4}), err FE {:.4} (outside the corners {:.4}), {:.2} s",
                    row.err_nu0, row.err_nu0_fs, row.err_fe, row.err_fe_out, row.wall
                ));
                rep.calc1.push(row);
            }
            let rows: Vec<&Calc1Row> = rep
                .calc1
                .iter()
                .filter(|r| r.shape == shape && r.ppc == ppc)
                .collect();
            let h: Vec<f64> = rows.iter().map(|r| r.cell).collect();
            let order = |f: fn(&Calc1Row) -> f64| {
                observed_order(&h, &rows.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            rep.orders.push((
                shape.into(),
                ppc,
                [
                    order(|r| r.err_nu0),
                    order(|r| r.err_nu0_fs),
                    order(|r| r.err_fe),
                    order(|r| r.err_fe_out),
                ],
            ));
        }
    }

    // 2. time step
    let cfls: Vec<f64> = if quick {
        vec![0.25, 0.5, 1.0]
    } else {
        (1..=10).map(|k| k as f64 / 10.0).collect()
    };
    let cfl_cell = if quick { 5000.0 } else { 2500.0 };
    for &cfl in &cfls {
        let sets = vec![
            format!("grid.cell={cfl_cell}"),
            format!("time.cfl={cfl}"),
            "time.end=86400".into(),
        ];
        let row = match scene_with(CALC1_NU0, "mpm/schulkes-calc1-nu0.toml", &sets)
            .and_then(|s| run_syy(&s))
        {
            Ok(Run1 {
                syy: v,
                steps,
                max_speed: vmax,
                ..
            }) => {
                let e = err_vs(&v, |_, y| sigma_yy_1d(y, 50e3, by));
                let stable = e.is_finite() && e < 0.5 && vmax < 1e-3;
                CflRow {
                    cfl,
                    steps,
                    err_nu0: Some(e),
                    max_speed: Some(vmax),
                    stable,
                    note: String::new(),
                }
            }
            Err(e) => CflRow {
                cfl,
                steps: 0,
                err_nu0: None,
                max_speed: None,
                stable: false,
                note: e.to_string(),
            },
        };
        say(format!(
            "cfl {cfl}: stable {} err {:?}",
            row.stable, row.err_nu0
        ));
        rep.cfl.push(row);
    }

    // 3. single point, closing path
    let base = PointPath::parse(CLOSING, Path::new("material-tests/closing.toml"))?;
    let with_sub = |n: usize, substep: bool| {
        let mut p = base.clone();
        if !substep {
            p.substep = None;
        }
        for l in &mut p.legs {
            l.steps = n;
        }
        p
    };
    let with = |n: usize| with_sub(n, false);
    let n_ref = if quick { 3000 } else { 10000 };
    // the reference: sub-stepped (to 1e-5), n_ref increments per leg
    let fine = *driver::run(&with_sub(n_ref, true))
        .map_err(|e| ValidateError::Driver(e.to_string()))?
        .last()
        .expect("a history has its initial row");
    let scale = fine.state.stress.max_abs();
    let incs: &[usize] = if quick {
        &[10, 100, 1000]
    } else {
        &[10, 30, 100, 300, 1000, 3000]
    };
    for &n in incs {
        let t = Instant::now();
        let h = driver::run(&with(n)).map_err(|e| ValidateError::Driver(e.to_string()))?;
        let wall = t.elapsed().as_secs_f64();
        let end = h.last().expect("a history has its initial row");
        let t = Instant::now();
        let hs =
            driver::run(&with_sub(n, true)).map_err(|e| ValidateError::Driver(e.to_string()))?;
        let wall_substep = t.elapsed().as_secs_f64();
        let ends = hs.last().expect("a history has its initial row");
        rep.point.push(PointRow {
            increments: n,
            stress_err: (end.state.stress - fine.state.stress).max_abs() / scale,
            ut_err: (end.state.cracks[0].ut - fine.state.cracks[0].ut).abs()
                / fine.state.cracks[0].ut.abs().max(1e-300),
            wall,
            stress_err_substep: (ends.state.stress - fine.state.stress).max_abs() / scale,
            wall_substep,
        });
    }

    // 4. calc 2 against resolution; the VP run's cost beside calc 2 at the finest cell
    let cells2: &[f64] = if quick {
        &[5000.0, 2500.0]
    } else {
        &[5000.0, 2500.0, 1250.0]
    };
    let finest2 = cells2[cells2.len() - 1];
    let mut runs2: Vec<(&str, &str, f64)> =
        cells2.iter().map(|&c| ("decohesive", CALC2, c)).collect();
    runs2.push(("viscous-plastic", VP, finest2));
    for (model, text, cell) in runs2 {
        let scene = scene_with(
            text,
            "mpm/schulkes-calc2.toml",
            &[format!("grid.cell={cell}"), end_set.clone()],
        )?;
        let t = Instant::now();
        let mut m = build(&scene, None)?;
        m.stepper().run_to(scene.end)?;
        let wall = t.elapsed().as_secs_f64();
        let ls = crate::mpm::leads::lead_stats(&m.particles, m.time);
        let p = &m.particles;
        let max_f = (0..p.len())
            .map(|k| driver::point_f(&m.materials[p.mat[k] as usize], &p.state(k)))
            .fold(f64::NEG_INFINITY, f64::max);
        let u0 = match m.materials[0] {
            crate::material::Material::Decohesive { params, .. } => params.u0,
            _ => 1.0, // no cracks: the jumps are 0
        };
        let row = Calc2Row {
            model: model.into(),
            cell,
            particles: p.len(),
            steps: m.counters.steps,
            failed_fraction: ls.failed_points as f64 / p.len() as f64,
            max_un: ls.max_un / u0,
            max_ut: ls.max_abs_ut / u0,
            open_water: ls.open_water_area / ls.ice_area,
            max_f,
            wall,
        };
        say(format!(
            "calc 2 {model} cell {cell} m: failed {:.2}, u_n/u0 {:.3}, u_t/u0 {:.3}, {wall:.2} s",
            row.failed_fraction, row.max_un, row.max_ut
        ));
        rep.calc2.push(row);
    }

    // checks (asserted by the test suite on the quick version)
    // 1 point per cell is not a convergent discretisation with linear shape functions (one point
    // cannot see the cell's hourglass mode), so the order is checked at 4 points per cell
    let lin: Vec<&(String, usize, [f64; 4])> = rep
        .orders
        .iter()
        .filter(|o| o.0 == "linear" && o.1 == 4)
        .collect();
    for o in &lin {
        rep.checks.push((
            format!(
                "observed order of calc 1 (linear, {} ppc) vs exact nu = 0 is positive: {:.2}",
                o.1, o.2[0]
            ),
            o.2[0] > 0.0,
        ));
    }
    // the quadratic B-spline at 2.5 km cells within 0.5% of the exact nu = 0 solution, at every
    // point count run; its order against the finite-strain column (the model's exact solution)
    for r in rep
        .calc1
        .iter()
        .filter(|r| r.shape == "bspline2" && r.cell == 2500.0)
    {
        rep.checks.push((
            format!(
                "B-spline, {} ppc, 2.5 km cells: error vs exact nu = 0 below 0.005: {:.4}",
                r.ppc, r.err_nu0
            ),
            r.err_nu0 < 0.005,
        ));
    }
    if !quick {
        for o in rep.orders.iter().filter(|o| o.0 == "bspline2" && o.1 > 1) {
            rep.checks.push((
                format!(
                    "B-spline, {} ppc: order vs the finite-strain nu = 0 column at least 1.5: {:.2}",
                    o.1, o.2[1]
                ),
                o.2[1] >= 1.5,
            ));
        }
    }
    let finest = rep
        .calc1
        .iter()
        .filter(|r| r.shape == "linear" && r.ppc == 4)
        .min_by(|a, b| a.cell.total_cmp(&b.cell))
        .map(|r| (r.cell, r.err_nu0, r.err_fe));
    if let Some((cell, e0, e1)) = finest {
        let bound = 0.03 * cell / 2500.0;
        rep.checks.push((format!("finest linear 4-ppc error vs exact nu = 0 at {cell} m cells below {bound:.3}: {e0:.4}"), e0 < bound));
        rep.checks.push((
            format!(
                "finest linear 4-ppc error vs FE at {cell} m cells below {:.3}: {e1:.4}",
                bound * 1.25
            ),
            e1 < bound * 1.25,
        ));
    }
    rep.checks.push((
        "time step: the CFL factor 0.5 is stable".into(),
        rep.cfl
            .iter()
            .any(|r| (r.cfl - 0.5).abs() < 1e-12 && r.stable),
    ));
    let pe: Vec<f64> = rep.point.iter().map(|r| r.ut_err).collect();
    let pe_txt: Vec<String> = pe.iter().map(|e| format!("{e:.2e}")).collect();
    rep.checks.push((
        format!(
            "single point: the closing path's u_t error decreases with increments (one update per increment): {}",
            pe_txt.join(", ")
        ),
        pe.windows(2).all(|w| w[1] < w[0]),
    ));
    let c2 = rep.calc2.iter().filter(|r| r.model == "decohesive");
    let c2_ok: Vec<bool> = c2
        .map(|r| {
            r.max_f <= 1e-6
                && r.failed_fraction > 0.0
                && r.max_un.is_finite()
                && r.max_ut.is_finite()
                && r.open_water.is_finite()
        })
        .collect();
    rep.checks.push((
        format!(
            "calc 2 at {} cell sizes: every run completes with F <= 1e-6 at every point and finite lead measures",
            c2_ok.len()
        ),
        !c2_ok.is_empty() && c2_ok.iter().all(|&o| o),
    ));
    rep.wall = t_all.elapsed().as_secs_f64();
    write_report(&rep, opts)?;
    Ok(rep)
}

fn write_report(rep: &Report, opts: &ValidateOptions) -> Result<(), ValidateError> {
    let dir = &opts.out_dir;
    write_csv(
        &dir.join("calc2_resolution.csv"),
        &[
            "model",
            "cell_m",
            "points",
            "steps",
            "failed_fraction",
            "max_un_over_u0",
            "max_abs_ut_over_u0",
            "open_water_fraction",
            "max_f",
            "wall_s",
        ],
        rep.calc2.iter().map(|r| {
            vec![
                if r.model == "decohesive" { 0.0 } else { 1.0 },
                r.cell,
                r.particles as f64,
                r.steps as f64,
                r.failed_fraction,
                r.max_un,
                r.max_ut,
                r.open_water,
                r.max_f,
                r.wall,
            ]
        }),
    )?;
    write_csv(
        &dir.join("calc1_convergence.csv"),
        &[
            "cell_m",
            "ppc",
            "shape",
            "particles",
            "steps",
            "mass_guard",
            "err_nu0_exact",
            "err_nu0_finite_strain",
            "err_seed_fe",
            "err_seed_fe_outside_corners",
            "err_nu0_exact_recovered",
            "err_seed_fe_outside_corners_recovered",
            "wall_s",
        ],
        rep.calc1.iter().map(|r| {
            let shape = match r.shape.as_str() {
                "linear" => 0.0,
                "gimp" => 1.0,
                _ => 2.0,
            };
            vec![
                r.cell,
                r.ppc as f64,
                shape,
                r.particles as f64,
                r.steps as f64,
                r.guard,
                r.err_nu0,
                r.err_nu0_fs,
                r.err_fe,
                r.err_fe_out,
                r.err_nu0_rec,
                r.err_fe_out_rec,
                r.wall,
            ]
        }),
    )?;
    // Pareto: error against wall time, one series per shape and ppc
    let mut pareto = Chart::new(
        "Calc 1: error against wall time (nu = 0, exact 1D)",
        "wall time of the run pair (s)",
        "relative L2 error of sigma_yy",
    );
    let mut conv = Chart::new(
        "Calc 1: error against cell size",
        "cell size (m)",
        "relative L2 error of sigma_yy",
    );
    pareto.log_x = true;
    pareto.log_y = true;
    conv.log_x = true;
    conv.log_y = true;
    for (shape, ppc, [o0, _, o1, _]) in &rep.orders {
        let rows: Vec<&Calc1Row> = rep
            .calc1
            .iter()
            .filter(|r| &r.shape == shape && r.ppc == *ppc)
            .collect();
        pareto.series.push(Series {
            label: format!("{shape}, {ppc} ppc"),
            points: rows.iter().map(|r| (r.wall, r.err_nu0)).collect(),
            style: Style::LinePoints,
        });
        conv.series.push(Series {
            label: format!("{shape}, {ppc} ppc vs exact nu=0 (order {o0:.2})"),
            points: rows.iter().map(|r| (r.cell, r.err_nu0)).collect(),
            style: Style::LinePoints,
        });
        conv.series.push(Series {
            label: format!("{shape}, {ppc} ppc vs FE (order {o1:.2})"),
            points: rows.iter().map(|r| (r.cell, r.err_fe)).collect(),
            style: Style::Dashed,
        });
    }
    pareto.size = (900, 650);
    conv.size = (900, 650);
    pareto.save(&dir.join("calc1_pareto.svg"))?;
    conv.save(&dir.join("calc1_convergence.svg"))?;
    let mut cflc = Chart::new(
        "Time step: error against CFL factor (calc 1, nu = 0, 1 day)",
        "CFL factor",
        "relative L2 error of sigma_yy",
    );
    cflc.series.push(Series::line_points(
        "stable runs",
        rep.cfl
            .iter()
            .filter(|r| r.stable)
            .filter_map(|r| r.err_nu0.map(|e| (r.cfl, e)))
            .collect(),
    ));
    cflc.save(&dir.join("cfl.svg"))?;
    let mut pc = Chart::new(
        "Single point: closing path against increments per leg",
        "increments per leg",
        "relative error of the end state",
    );
    pc.log_x = true;
    pc.log_y = true;
    pc.series.push(Series::line_points(
        "stress (max-norm / max |sigma|)",
        rep.point
            .iter()
            .map(|r| (r.increments as f64, r.stress_err))
            .collect(),
    ));
    pc.series.push(Series::line_points(
        "u_t of the closed lead",
        rep.point
            .iter()
            .map(|r| (r.increments as f64, r.ut_err))
            .collect(),
    ));
    pc.series.push(Series::line_points(
        "stress, sub-stepped (the default)",
        rep.point
            .iter()
            .map(|r| (r.increments as f64, r.stress_err_substep.max(1e-12)))
            .collect(),
    ));
    pc.save(&dir.join("point_increments.svg"))?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# seaice validation report{}\n",
        if opts.quick { " (quick)" } else { "" }
    );
    let _ = writeln!(
        md,
        "Regenerated from scratch by `seaice validate{}` in {:.1} s (release build; automatic threads: a step runs on both cores when its serial cost favours it, with results identical to one thread).\n",
        if opts.quick { " --quick" } else { "" },
        rep.wall
    );
    let _ = writeln!(md, "## Checks\n");
    for (what, ok) in &rep.checks {
        let _ = writeln!(md, "- [{}] {what}", if *ok { "x" } else { " " });
    }
    let _ = writeln!(md, "\n## Calc 1 convergence\n");
    let _ = writeln!(
        md,
        "Relative L2 error of sigma_yy over the points at {} day(s), the references at the points' initial positions: (a) the nu = 0 variant against the 1D solution `(|t_a|/h)(y - 50 km)` (small strain), (a') the same against the 1D column at finite strain, `-E ln(1 + |t_a|(50 km - y)/(h E))` (the exact solution of the model the MPM integrates: Cauchy stress, hypoelastic update, wind on the current area; it differs from (a) by 0.050%, a floor of (a)), (b) the seed's parameters (nu = 0.36) against the static plane-stress FE reference (`src/reference/static_fe.rs`, {}x{} Q4, recovered stress: element-centre values interpolated, second order; small strain, so the same 0.05% floor applies) over all points and (b') outside the two corner regions of the free right edge, the points within {} km of (25 km, 0) and (25 km, 50 km), where the 2D solution's derivatives are singular. Figures: `calc1_convergence.svg`, `calc1_pareto.svg`; table: `calc1_convergence.csv` (shape 0 = linear, 1 = gimp, 2 = bspline2). GIMP spreads each point over its own half-width, half its initial spacing (uGIMP), and like the B-spline runs without a mass guard by default. One point per cell with the linear shapes runs at mass guard 0.2: at their default 0.5 the scene is refused (the corner and edge nodes of such ice hold a quarter and a half of a point's mass and would get no internal force, which made calc 1 wrong by 2,959%; GIMP at the former guard 0.5: 4,758%). The quadratic B-spline uses the boundary-modified basis at the shores (Steffen, Kirby & Berzins 2008; `Bspline2::fold_edge`).\n",
        if opts.quick { 1 } else { 3 },
        if opts.quick { 40 } else { 160 },
        if opts.quick { 80 } else { 320 },
        CORNER_RADIUS / 1e3
    );
    let _ = writeln!(
        md,
        "| shape | ppc | cell (m) | points | steps | mass guard | (a) vs 1D | (a') vs 1D finite strain | (b) vs FE | (b') vs FE outside corners | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &rep.calc1 {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.5} | {:.5} | {:.5} | {:.5} | {:.3} |",
            r.shape,
            r.ppc,
            r.cell,
            r.particles,
            r.steps,
            r.guard,
            r.err_nu0,
            r.err_nu0_fs,
            r.err_fe,
            r.err_fe_out,
            r.wall
        );
    }
    let _ = writeln!(
        md,
        "\nObserved order of convergence (least-squares slope of ln e against ln dx over the cell sizes):\n\n| shape | ppc | order (a) | order (a') | order (b) | order (b') |\n|---|---|---|---|---|---|"
    );
    for (s, p, o) in &rep.orders {
        let _ = writeln!(
            md,
            "| {s} | {p} | {:.2} | {:.2} | {:.2} | {:.2} |",
            o[0], o[1], o[2], o[3]
        );
    }
    let _ = writeln!(
        md,
        "\nStress recovery (`src/mpm/recovery.rs`, for output and comparison: the points' stresses mass-weighted to the nodes with the run's shape functions and interpolated back; the run itself is unchanged). Errors (a) and (b') of the recovered stress beside the points' own, and the wall time of one recovery in steps of the same run:\n\n| shape | ppc | cell (m) | (a) points | (a) recovered | (b') points | (b') recovered | one recovery (steps) |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &rep.calc1 {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.5} | {:.5} | {:.5} | {:.5} | {:.1} |",
            r.shape,
            r.ppc,
            r.cell,
            r.err_nu0,
            r.err_nu0_rec,
            r.err_fe_out,
            r.err_fe_out_rec,
            r.recovery_per_step
        );
    }
    let _ = writeln!(
        md,
        "\n## Time step\n\nCalc 1 (nu = 0) at {} m cells, 1 day; stable = bounded, error < 0.5 and static (max |v| < 1e-3 m/s). Figure: `cfl.svg`.\n",
        if opts.quick { 5000 } else { 2500 }
    );
    let _ = writeln!(
        md,
        "| CFL factor | steps | err nu=0 | max abs v (m/s) | stable | note |\n|---|---|---|---|---|---|"
    );
    for r in &rep.cfl {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            r.cfl,
            r.steps,
            r.err_nu0
                .map(|e| format!("{e:.4}"))
                .unwrap_or_else(|| "-".into()),
            r.max_speed
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| "-".into()),
            if r.stable { "yes" } else { "no" },
            r.note
        );
    }
    let boundary = rep
        .cfl
        .iter()
        .filter(|r| r.stable)
        .map(|r| r.cfl)
        .fold(f64::NAN, f64::max);
    let _ = writeln!(md, "\nLargest stable CFL factor tried: {boundary}.\n");
    let _ = writeln!(
        md,
        "## Single point: closing path\n\n`material-tests/closing.toml` (Table 3, L = 625 m) with n increments per leg against n = {} per leg sub-stepped, one update per increment (`substep_tolerance = 0`: the return mapping's first order), and with the driver's sub-stepping (the default, tolerance 1e-5: the end state no longer depends on n). Figure: `point_increments.svg`.\n",
        if opts.quick { 3000 } else { 10000 }
    );
    let _ = writeln!(
        md,
        "| increments per leg | stress error | u_t error | wall (ms) | stress error, sub-stepped | wall, sub-stepped (ms) |\n|---|---|---|---|---|---|"
    );
    for r in &rep.point {
        let _ = writeln!(
            md,
            "| {} | {:.3e} | {:.3e} | {:.3} | {:.3e} | {:.3} |",
            r.increments,
            r.stress_err,
            r.ut_err,
            r.wall * 1e3,
            r.stress_err_substep,
            r.wall_substep * 1e3
        );
    }
    let _ = writeln!(
        md,
        "\n## Calc 2 against resolution, and the viscous-plastic run's cost\n\n`mpm/schulkes-calc2.toml` (GIMP, Table 3, L = point size) for {} day(s) at each cell size, and `mpm/schulkes-vp.toml` (Hibler VP, EVP) at the finest, same CFL step. u_n, u_t: largest jumps over the points at the end, scaled by u_0 = 100 m; open water: sum of u_n x lead length over the ice area. Wall times are on the (shared) machine of the run; ratios between rows of one report are the meaningful figure. Table: `calc2_resolution.csv` (model 0 = decohesive, 1 = viscous-plastic, which has no jumps).\n",
        if opts.quick { 1 } else { 3 }
    );
    md.push_str(
        "| model | cell (m) | points | steps | failed | max u_n/u_0 | max abs u_t/u_0 | open water | max F | wall (s) | wall per step (ms) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rep.calc2 {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2e} | {:.2e} | {:.2} | {:.3} |",
            r.model,
            r.cell,
            r.particles,
            r.steps,
            if r.model == "decohesive" {
                format!("{:.0}%", 100.0 * r.failed_fraction)
            } else {
                "-".into()
            },
            if r.model == "decohesive" {
                format!("{:.3}", r.max_un)
            } else {
                "-".into()
            },
            if r.model == "decohesive" {
                format!("{:.3}", r.max_ut)
            } else {
                "-".into()
            },
            r.open_water,
            r.max_f,
            r.wall,
            1e3 * r.wall / r.steps.max(1) as f64
        );
    }
    if let (Some(vp), Some(c2)) = (
        rep.calc2.iter().find(|r| r.model == "viscous-plastic"),
        rep.calc2.iter().rfind(|r| {
            r.model == "decohesive" && r.cell == rep.calc2.last().map_or(0.0, |l| l.cell)
        }),
    ) {
        let _ = writeln!(
            md,
            "\nAt {} m cells the viscous-plastic run costs {:.2} times the decohesive calc 2 per step ({} and {} steps).",
            vp.cell,
            (vp.wall / vp.steps.max(1) as f64) / (c2.wall / c2.steps.max(1) as f64),
            vp.steps,
            c2.steps
        );
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(())
}
