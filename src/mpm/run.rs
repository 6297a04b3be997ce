//! Time loop of a scene: CFL steps landing exactly on the snapshot times, snapshots, in-memory
//! checkpoints (written if a later step fails, so no output holds a NaN), progress bar, summary.

use super::checkpoint::{self, Checkpoint, LoopState, SceneSource};
use super::particles::Particles;
use super::snapshot;
use super::solver::{Mpm, MpmError};
use crate::output::{ensure_dir, write_atomic};
use crate::scene::Scene;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Checkpoint files, resuming and interruption of a run (all off by default).
#[derive(Clone, Debug, Default)]
pub struct RunControl<'a> {
    /// The scene's source, stored in checkpoint files (required with `checkpoint_every` or `stop`).
    pub source: Option<SceneSource>,
    /// Write `checkpoint.bin` into the output directory every this many steps.
    pub checkpoint_every: Option<u64>,
    /// Continue from this checkpoint instead of the scene's initial state.
    pub resume: Option<Checkpoint>,
    /// Checked after every step: when set, write a checkpoint and stop ([`RunError::Interrupted`]).
    pub stop: Option<&'a AtomicBool>,
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Write snapshots and the summary (off for tests and benchmarks).
    pub write: bool,
    /// Override of the scene's thread count.
    pub threads: Option<usize>,
}

/// What a run reports (`summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub particles: usize,
    pub grid_cells: [usize; 2],
    /// Threads of the run's team (1: serial).
    pub threads: usize,
    /// Steps that ran on the team (with automatic threads, those long enough to gain from it).
    pub parallel_steps: u64,
    pub shape: String,
    pub update: String,
    pub cfl: f64,
    /// Speed of the CFL condition (m/s, `Material::cfl_speed`: sqrt((D + G)/rho) for elastic ice).
    pub cfl_speed: f64,
    pub steps: u64,
    pub dt_min: f64,
    pub dt_mean: f64,
    pub dt_max: f64,
    /// Smallest CFL step of the run (s). `dt_min` also counts the short steps that land exactly
    /// on the snapshot times; this one does not (a small value means a fast point).
    pub dt_cfl_min: f64,
    /// Simulated time (s).
    pub simulated_time: f64,
    /// Wall time of the whole run (s) and of the steps alone (s).
    pub wall_seconds: f64,
    pub step_seconds: f64,
    /// Split of `step_seconds` over the phases of the MPM step.
    pub phase_seconds: PhaseSeconds,
    pub particle_steps_per_second: f64,
    /// At the end (J, J, m/s, kg).
    pub kinetic_energy: f64,
    pub elastic_energy: f64,
    pub max_speed: f64,
    pub total_mass: f64,
    pub removed_particles: usize,
    pub snapshots: Vec<String>,
    /// Why the run stopped before its end (the error's message); `null` for a completed run.
    pub failure: Option<String>,
}

/// Wall time (s) of the phases of the steps ([`super::solver::Counters`]).
#[derive(Clone, Debug, Serialize)]
pub struct PhaseSeconds {
    pub sort: f64,
    pub p2g: f64,
    pub grid: f64,
    /// G2P fused with the constitutive update of every point (USL).
    pub g2p_and_material: f64,
}

/// A failed run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{error}{}", match .last_good { Some(p) => format!("; last good state written to {p}"), None => String::new() })]
    Mpm {
        error: MpmError,
        last_good: Option<String>,
    },
    #[error(
        "interrupted at step {step} (t = {time:e} s){}",
        match .checkpoint { Some(p) => format!("; checkpoint written to {p}: continue with `seaice run --resume {}`", Path::new(p).parent().map(|d| d.display().to_string()).unwrap_or_default()), None => String::new() }
    )]
    Interrupted {
        step: u64,
        time: f64,
        checkpoint: Option<String>,
    },
    #[error(
        "the kinetic energy {kinetic:.4e} J at step {step} (t = {time:e} s) exceeds {ratio} times the energy given to the ice ({given:.4e} J: initial energy plus the work of the forcing), bound {bound:.4e} J (solver.energy_limit): the run is unstable; fastest point id {id} at ({x:.1}, {y:.1}) m, |v| = {speed:.4e} m/s{}",
        match .checkpoint { Some(p) => format!("; checkpoint of this step written to {p}"), None => String::new() }
    )]
    Energy {
        step: u64,
        time: f64,
        kinetic: f64,
        bound: f64,
        given: f64,
        ratio: f64,
        id: u32,
        x: f64,
        y: f64,
        speed: f64,
        checkpoint: Option<String>,
    },
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Builds the model of a scene.
pub fn build(scene: &Scene, threads: Option<usize>) -> Result<Mpm, MpmError> {
    let mut cfg = scene.solver;
    if let Some(t) = threads {
        cfg.threads = t;
    }
    Mpm::new(
        scene.grid,
        scene.particles.clone(),
        scene.materials.clone(),
        &scene.densities,
        scene.forcing,
        cfg,
    )
}

fn write_snapshot(
    dir: &Path,
    scene: &Scene,
    p: &Particles,
    time: f64,
    prefix: &str,
) -> std::io::Result<String> {
    // a snapshot time is one of the run's (its digits suffice); the last good state's is any step's
    // time, named to the millisecond at least
    let decimals = if prefix.is_empty() || time.fract() == 0.0 {
        scene.output.tag_decimals
    } else {
        scene.output.tag_decimals.max(3)
    };
    let tg = format!("{prefix}{}", crate::scene::snapshot_tag(time, decimals));
    let o = &scene.output;
    if o.csv {
        snapshot::write_particles_csv(&dir.join(format!("particles_{tg}.csv")), p)?;
    }
    if o.vtk {
        snapshot::write_particles_vtk(
            &dir.join(format!("particles_{tg}.vtk")),
            p,
            &format!("{} t = {time} s", scene.name),
        )?;
    }
    if o.figures {
        let g = &scene.grid;
        let frame = crate::plot::MapFrame::of(g, point_spacing(&scene.particles, g.dx));
        // arrows averaged over cells of at least 2.5 km (one per grid cell on coarse grids)
        snapshot::write_figures(dir, &tg, p, time, &frame, g.dx.max(2500.0))?;
        if let Some(u0) = decohesive_u0(scene) {
            super::leads::write_lead_figures(dir, &tg, p, u0, time, &frame)?;
        }
    }
    Ok(tg)
}

/// The points' spacing at the start (m): the median of `sqrt(A_0)` (the cells of the maps), the
/// grid cell `dx` without points.
fn point_spacing(p: &Particles, dx: f64) -> f64 {
    let mut a: Vec<f64> = p.area.iter().copied().filter(|a| *a > 0.0).collect();
    if a.is_empty() {
        return dx;
    }
    let mid = a.len() / 2;
    let (_, m, _) = a.select_nth_unstable_by(mid, f64::total_cmp);
    m.sqrt()
}

/// `u_0` (m) of the scene's first decohesive material, if it has one (scales the lead figures).
fn decohesive_u0(scene: &Scene) -> Option<f64> {
    scene.materials.iter().find_map(|m| match m {
        crate::material::Material::Decohesive { params, .. } => Some(params.u0),
        _ => None,
    })
}

/// Steps between two rows of `leads.csv`.
const LEADS_EVERY: u64 = 50;

/// A snapshot time, wind change or end time closer than this fraction of the stable step to the
/// current time is reached without a step (see the time loop).
const LAND_WITHOUT_STEP: f64 = 1e-9;

/// Writes `leads.csv` and `leads.svg` (the time series of the leads: jumps, open water and failed
/// points, each on its own axis).
fn write_leads(dir: &Path, rows: &[super::leads::LeadStats], u0: f64) -> std::io::Result<()> {
    use crate::plot::{Chart, Series, Stack};
    crate::output::write_csv(
        &dir.join("leads.csv"),
        &super::leads::LeadStats::HEADER,
        rows.iter().map(|r| r.row()),
    )?;
    let days = |r: &super::leads::LeadStats| r.time / 86400.0;
    let n = rows.last().map(|r| r.ice_area).unwrap_or(0.0);
    let jumps = Chart::new("", "", "jump / u_0")
        .with(Series::line(
            "largest u_n / u_0",
            rows.iter().map(|r| (days(r), r.max_un / u0)).collect(),
        ))
        .with(Series::line(
            "largest |u_t| / u_0",
            rows.iter().map(|r| (days(r), r.max_abs_ut / u0)).collect(),
        ));
    let water = Chart::new("", "", "area (km\u{b2})").with(Series::line(
        "open water of the leads",
        rows.iter()
            .map(|r| (days(r), r.open_water_area * 1e-6))
            .collect(),
    ));
    let failed = Chart::new("", "time (days)", "points")
        .with(Series::line(
            "failed points",
            rows.iter()
                .map(|r| (days(r), r.failed_points as f64))
                .collect(),
        ))
        .note(format!("u_0 = {u0} m; ice area {:.1} km\u{b2}", n * 1e-6));
    Stack {
        title: "Leads over time".into(),
        panels: vec![jumps, water, failed],
        size: (900, 900),
    }
    .save(&dir.join("leads.svg"))
}

/// Timing and bookkeeping of a run loop for its [`Summary`].
struct LoopTally<'a> {
    t_start: Instant,
    step_secs: f64,
    dt_cfl_min: f64,
    snaps: &'a [String],
}

fn summary_of(scene: &Scene, mpm: &Mpm, t: &LoopTally, failure: Option<String>) -> Summary {
    let c = mpm.counters;
    let step_secs = t.step_secs;
    Summary {
        scene: scene.name.clone(),
        particles: mpm.particles.len(),
        grid_cells: [scene.grid.nx, scene.grid.ny],
        threads: mpm.threads(),
        parallel_steps: mpm.parallel_steps(),
        shape: scene.solver.shape.name().into(),
        update: format!("{:?}", scene.solver.order).to_lowercase(),
        cfl: scene.solver.cfl,
        cfl_speed: mpm.cfl_speed,
        steps: c.steps,
        dt_min: c.dt_min,
        dt_mean: if c.steps > 0 {
            c.dt_sum / c.steps as f64
        } else {
            0.0
        },
        dt_max: c.dt_max,
        dt_cfl_min: t.dt_cfl_min,
        simulated_time: mpm.time,
        wall_seconds: t.t_start.elapsed().as_secs_f64(),
        step_seconds: step_secs,
        phase_seconds: PhaseSeconds {
            sort: c.sort_seconds,
            p2g: c.p2g_seconds,
            grid: c.grid_seconds,
            g2p_and_material: c.g2p_seconds,
        },
        particle_steps_per_second: if step_secs > 0.0 {
            c.particle_steps as f64 / step_secs
        } else {
            0.0
        },
        kinetic_energy: finite_or_zero(mpm.kinetic_energy()),
        elastic_energy: finite_or_zero(mpm.elastic_energy()),
        max_speed: finite_or_zero(mpm.max_speed()),
        total_mass: mpm.total_mass(),
        removed_particles: c.removed,
        snapshots: t.snaps.to_vec(),
        failure,
    }
}

/// JSON has no NaN or inf: a failed run's energies are written as 0 when they are not finite
/// (the failure says why).
fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

fn write_summary(dir: &Path, s: &Summary) -> std::io::Result<()> {
    let js = serde_json::to_string_pretty(s).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("summary.json"), js.as_bytes())
}

/// Progress of a run whose stderr is not a terminal: one line per tenth of the simulated time.
struct ProgressLines {
    next_tenth: u32,
    start: f64,
}

impl ProgressLines {
    fn report(&mut self, time: f64, end: f64, steps: u64, dt: f64, wall: f64) {
        let span = end - self.start;
        if !(span > 0.0) {
            return;
        }
        let frac = ((time - self.start) / span).clamp(0.0, 1.0);
        let tenth = (frac * 10.0 + 1e-9).floor() as u32;
        if tenth < self.next_tenth {
            return;
        }
        self.next_tenth = tenth + 1;
        let eta = if frac > 0.0 {
            wall * (1.0 - frac) / frac
        } else {
            0.0
        };
        eprintln!(
            "progress: {:3}% t = {time:.0} of {end:.0} s, step {steps}, dt {dt:.3} s, {wall:.1} s elapsed, ETA {eta:.1} s",
            tenth * 10
        );
    }
}

/// Runs `scene` to its end time.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<(Mpm, Summary), RunError> {
    run_with(scene, opts, &RunControl::default())
}

/// The wind stress (N/m2) of the scene at time `t` (s): the last schedule entry at or before `t`,
/// during the spin-up (`t < wind_ramp`) scaled by `(t / wind_ramp)^2` (the wind speed by
/// `t / wind_ramp`).
pub fn wind_at(scene: &Scene, t: f64) -> [f64; 2] {
    let mut w = scene.forcing.wind_stress;
    for &(ts, ws) in &scene.wind_schedule {
        if ts <= t {
            w = ws;
        }
    }
    if t < scene.wind_ramp {
        let r = (t / scene.wind_ramp).max(0.0);
        w = [w[0] * r * r, w[1] * r * r];
    }
    w
}

/// Most steps a run may take (estimated at its start from the CFL step).
pub const MAX_RUN_STEPS: f64 = 1e9;

/// Whether `name` is one of the files a run writes: `summary.json`, `leads.csv`, `leads.svg`,
/// `leads.png`, `checkpoint.bin`, or a snapshot `PREFIX_t<digits>...` (`.csv`, `.vtk`, `.svg`,
/// `.png`) of the prefixes
/// `particles`, `particles_last_good`, `syy`, `velocity`, `un`, `ut`, `leads`.
fn is_run_output(name: &str) -> bool {
    if matches!(
        name,
        "summary.json" | "leads.csv" | "leads.svg" | "leads.png" | checkpoint::FILE_NAME
    ) {
        return true;
    }
    let snapshot_ext = [".csv", ".vtk", ".svg", ".png"]
        .iter()
        .any(|e| name.ends_with(e));
    snapshot_ext
        && [
            "particles_last_good_t",
            "particles_t",
            "syy_t",
            "velocity_t",
            "un_t",
            "ut_t",
            "leads_t",
        ]
        .iter()
        .any(|p| {
            name.strip_prefix(p)
                .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
        })
}

/// A fresh run into a directory that holds an earlier run's outputs removes them first (only
/// the file names a run writes, [`is_run_output`]), so that no stale snapshot sits beside the new
/// ones; other files are left alone.
fn remove_earlier_outputs(dir: &Path) -> Result<(), RunError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name();
        if let Some(n) = name.to_str()
            && is_run_output(n)
            && e.file_type().is_ok_and(|t| t.is_file())
        {
            std::fs::remove_file(e.path())?;
        }
    }
    Ok(())
}

/// Runs `scene` to its end time with checkpoint files, resuming or interruption (`ctl`).
pub fn run_with(
    scene: &Scene,
    opts: &RunOptions,
    ctl: &RunControl,
) -> Result<(Mpm, Summary), RunError> {
    let t_start = Instant::now();
    let mut mpm = build(scene, opts.threads).map_err(|error| RunError::Mpm {
        error,
        last_good: None,
    })?;
    if opts.write {
        ensure_dir(&opts.out_dir)?;
    }
    let times = &scene.output.times;
    let mut next = 0;
    let mut snaps = Vec::new();
    let mut lead_rows = Vec::new();
    let resumed = ctl.resume.is_some();
    if opts.write && !resumed {
        remove_earlier_outputs(&opts.out_dir)?;
    }
    if let Some(ck) = &ctl.resume {
        ck.restore_into(&mut mpm).map_err(|error| RunError::Mpm {
            error,
            last_good: None,
        })?;
        next = ck.run.next_snapshot.min(times.len());
        snaps = ck.run.snapshots.clone();
        lead_rows = ck.run.lead_rows.clone();
    }
    mpm.forcing.wind_stress = wind_at(scene, mpm.time);
    // a run of an astronomical number of steps is an input error (a density of 1e-300 kg/m3, a
    // modulus of 1e308 Pa, dt_max = 1e-9 s), not a long run
    let dt0 = mpm.stable_dt();
    let est = (scene.end - mpm.time) / dt0;
    if !(est <= MAX_RUN_STEPS) {
        return Err(RunError::Mpm {
            error: MpmError::Setup(format!(
                "the run would take about {est:.3e} steps of {dt0:.3e} s to time.end = {:e} s (the CFL step cfl dx / (c + |v|max) with grid.cell = {:e} m, the materials' wave speed c = {:.3e} m/s from their stiffness and density, and time.dt_max): at most {MAX_RUN_STEPS:e} steps; check time.end, grid.cell, time.dt_max, and the ice's density and elastic moduli",
                scene.end, scene.grid.dx, mpm.cfl_speed
            )),
            last_good: None,
        });
    }
    let ckpt_path = opts.out_dir.join(checkpoint::FILE_NAME);
    let source = ctl.source.clone().unwrap_or_default();
    let write_ckpt = |mpm: &Mpm,
                      next: usize,
                      snaps: &[String],
                      rows: &[super::leads::LeadStats],
                      dt_cfl_min: f64| {
        Checkpoint::of(
            mpm,
            &source,
            &LoopState {
                next_snapshot: next,
                snapshots: snaps.to_vec(),
                lead_rows: rows.to_vec(),
                dt_cfl_min,
            },
        )
        .write(&ckpt_path)
    };
    while !resumed && next < times.len() && times[next] <= 0.0 {
        if opts.write {
            snaps.push(write_snapshot(
                &opts.out_dir,
                scene,
                &mpm.particles,
                0.0,
                "",
            )?);
        }
        next += 1;
    }
    let mut ckpt = Particles::default();
    ckpt.copy_from(&mpm.particles);
    let mut ckpt_time = 0.0;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = if opts.progress && terminal {
        // hidden until the first step has set its position and message (no empty first frame)
        let b = indicatif::ProgressBar::with_draw_target(
            Some(scene.end.ceil() as u64),
            indicatif::ProgressDrawTarget::hidden(),
        );
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} s simulated, {msg}, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut lines = (opts.progress && !terminal).then_some(ProgressLines {
        next_tenth: 1,
        start: mpm.time,
    });
    let mut guard = super::energy::EnergyGuard::new(
        scene.energy_limit,
        mpm.kinetic_energy() + mpm.elastic_energy(),
        &mpm.forcing,
        &mpm.particles,
    );
    let mut step_secs = 0.0;
    let mut dt_cfl_min = ctl
        .resume
        .as_ref()
        .map(|c| c.run.dt_cfl_min)
        .unwrap_or(f64::INFINITY);
    let end = scene.end;
    let lead_u0 = decohesive_u0(scene);
    if lead_u0.is_some() && !resumed {
        lead_rows.push(super::leads::lead_stats(&mpm.particles, mpm.time));
    }
    let mut ramping = scene.wind_ramp > 0.0;
    // the steps run one after another with the points unchanged between them: fused where the
    // scene allows (`Stepper`), bit for bit the results of single steps
    let mut st = mpm.stepper();
    while st.time < end {
        let mut target = if next < times.len() { times[next] } else { end };
        // land exactly on the next change of the wind
        if let Some(&(ts, _)) = scene.wind_schedule.iter().find(|e| e.0 > st.time) {
            target = target.min(ts);
        }
        let rem = target - st.time;
        let mut dt = st.stable_dt();
        dt_cfl_min = dt_cfl_min.min(dt);
        let lands = dt >= rem;
        // a target closer than LAND_WITHOUT_STEP stable steps (an output time of 1e-300 s, say)
        // is reached without a step: the state would change by less than that fraction of one
        // step's change, and a step that short overflows the nodal `m / dt`
        let skip = lands && rem <= LAND_WITHOUT_STEP * dt;
        if lands {
            dt = rem;
        }
        if ramping {
            // spin-up: the wind of the step's midpoint; after it, the full (or scheduled) wind
            ramping = st.time < scene.wind_ramp;
            let t = if ramping { st.time + 0.5 * dt } else { st.time };
            st.forcing_mut().wind_stress = wind_at(scene, t);
        }
        let t0 = Instant::now();
        let res = if skip { Ok(()) } else { st.step(dt) };
        step_secs += t0.elapsed().as_secs_f64();
        if let Err(source) = res {
            if let Some(b) = &bar {
                b.abandon();
            }
            if opts.write
                && let Some(u0) = lead_u0
            {
                write_leads(&opts.out_dir, &lead_rows, u0)?;
            }
            let last_good = if opts.write {
                let tg = write_snapshot(&opts.out_dir, scene, &ckpt, ckpt_time, "last_good_")?;
                Some(
                    opts.out_dir
                        .join(format!("particles_{tg}.csv"))
                        .display()
                        .to_string(),
                )
            } else {
                None
            };
            let err = RunError::Mpm {
                error: source,
                last_good,
            };
            if opts.write {
                let tally = LoopTally {
                    t_start,
                    step_secs,
                    dt_cfl_min,
                    snaps: &snaps,
                };
                write_summary(
                    &opts.out_dir,
                    &summary_of(scene, &st, &tally, Some(err.to_string())),
                )?;
            }
            return Err(err);
        }
        if lands {
            st.set_time(target);
            if !scene.wind_schedule.is_empty() {
                let w = wind_at(scene, st.time);
                st.forcing_mut().wind_stress = w;
            }
        }
        let steps = st.counters.steps;
        if !skip && let Err(x) = guard.after_step(dt, &st.forcing, &st.particles) {
            if let Some(b) = &bar {
                b.abandon();
            }
            let (k, speed) = super::energy::fastest(&st.particles).unwrap_or((0, 0.0));
            let p = &st.particles;
            let (id, x0, y0) = if p.is_empty() {
                (0, 0.0, 0.0)
            } else {
                (p.id[k], p.x[k], p.y[k])
            };
            let checkpoint = if opts.write {
                write_ckpt(&st, next, &snaps, &lead_rows, dt_cfl_min)?;
                if let Some(u0) = lead_u0 {
                    write_leads(&opts.out_dir, &lead_rows, u0)?;
                }
                write_snapshot(&opts.out_dir, scene, &ckpt, ckpt_time, "last_good_")?;
                Some(ckpt_path.display().to_string())
            } else {
                None
            };
            let err = RunError::Energy {
                step: steps,
                time: st.time,
                kinetic: x.kinetic,
                bound: x.bound,
                given: guard.start + guard.work,
                ratio: guard.ratio,
                id,
                x: x0,
                y: y0,
                speed,
                checkpoint,
            };
            if opts.write {
                let tally = LoopTally {
                    t_start,
                    step_secs,
                    dt_cfl_min,
                    snaps: &snaps,
                };
                write_summary(
                    &opts.out_dir,
                    &summary_of(scene, &st, &tally, Some(err.to_string())),
                )?;
            }
            return Err(err);
        }
        if lands && !scene.wind_schedule.is_empty() || ramping {
            guard.forcing_changed(&st.forcing, &st.particles);
        }
        if let Some(l) = &mut lines {
            l.report(st.time, end, steps, dt, t_start.elapsed().as_secs_f64());
        }
        if lead_u0.is_some() && (steps % LEADS_EVERY == 0 || lands) {
            lead_rows.push(super::leads::lead_stats(&st.particles, st.time));
        }
        if steps % scene.output.checkpoint_every == 0 {
            ckpt.copy_from(&st.particles);
            ckpt_time = st.time;
        }
        if lands && next < times.len() && times[next] <= st.time {
            if opts.write {
                snaps.push(write_snapshot(
                    &opts.out_dir,
                    scene,
                    &st.particles,
                    st.time,
                    "",
                )?);
            }
            next += 1;
        }
        if let Some(b) = &bar
            && (steps % 64 == 0 || steps == 1 || st.time >= end)
        {
            b.set_position(st.time.min(end) as u64);
            b.set_message(format!("step {steps}, dt {dt:.2} s"));
            if b.is_hidden() {
                b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
        if opts.write
            && let Some(every) = ctl.checkpoint_every
            && steps % every == 0
            && st.time < end
        {
            write_ckpt(&st, next, &snaps, &lead_rows, dt_cfl_min)?;
        }
        if let Some(flag) = ctl.stop
            && flag.load(Ordering::SeqCst)
        {
            if let Some(b) = &bar {
                b.abandon();
            }
            let checkpoint = if opts.write {
                write_ckpt(&st, next, &snaps, &lead_rows, dt_cfl_min)?;
                Some(ckpt_path.display().to_string())
            } else {
                None
            };
            let err = RunError::Interrupted {
                step: steps,
                time: st.time,
                checkpoint,
            };
            if opts.write {
                let tally = LoopTally {
                    t_start,
                    step_secs,
                    dt_cfl_min,
                    snaps: &snaps,
                };
                write_summary(
                    &opts.out_dir,
                    &summary_of(scene, &st, &tally, Some(err.to_string())),
                )?;
            }
            return Err(err);
        }
    }
    drop(st);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let summary = summary_of(
        scene,
        &mpm,
        &LoopTally {
            t_start,
            step_secs,
            dt_cfl_min,
            snaps: &snaps,
        },
        None,
    );
    if opts.write
        && let Some(u0) = lead_u0
    {
        write_leads(&opts.out_dir, &lead_rows, u0)?;
    }
    if opts.write {
        write_summary(&opts.out_dir, &summary)?;
        // the run is complete: a checkpoint of it would only redo its tail
        if ckpt_path.exists() {
            std::fs::remove_file(&ckpt_path)?;
        }
    }
    Ok((mpm, summary))
}
