//! Time loop of a scene: CFL steps landing exactly on the snapshot times, snapshots, in-memory
//! checkpoints (written if a later step fails, so no output holds a NaN), the kinetic-energy guard
//! ([`super::energy`]), progress bar or lines, summary ([`super::run_report`]).

use super::checkpoint::{self, Checkpoint, LoopState, SceneSource};
use super::dist::Comm;
use super::fields::GriddedFields;
use super::grid::Node;
use super::particles::Particles;
use super::run_report::{LoopTally, ProgressLines, summary_of, write_leads, write_summary};
pub use super::run_report::{PhaseSeconds, Summary};
use super::snapshot;
use super::solver::{Mpm, MpmError, Stepper};
use crate::output::{ensure_dir, write_atomic};
use crate::scene::Scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;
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

/// Builds the model of a scene: with the coast conditions of its land mask, and its forcing
/// fields (if any) at t = 0 (a caller that steps the model itself refreshes them with
/// [`fill_field_forcing`] before each step).
pub fn build(scene: &Scene, threads: Option<usize>) -> Result<Mpm, MpmError> {
    let mut cfg = scene.solver;
    if let Some(t) = threads {
        cfg.threads = t;
    }
    let mut m = Mpm::new(
        scene.grid,
        scene.particles.clone(),
        scene.materials.clone(),
        &scene.densities,
        scene.forcing,
        cfg,
    )?;
    if let Some(mask) = &scene.files.mask {
        m.node_data_mut()
            .set_conditions(&scene.grid, mask.node_conditions(&scene.grid))
            .map_err(MpmError::Setup)?;
    }
    fill_field_forcing(scene, m.node_data_mut(), 0.0)?;
    Ok(m)
}

/// Sets the per-node wind stress and current of the scene's forcing files at time `t` (s) (the
/// run takes each step's midpoint), with the wind spin-up (`forcing.wind.ramp`) as for a uniform
/// wind; nothing without forcing files.
pub fn fill_field_forcing(
    scene: &Scene,
    data: &mut super::node_data::NodeData,
    t: f64,
) -> Result<(), MpmError> {
    let ff = &scene.files.forcing;
    if ff.is_empty() {
        return Ok(());
    }
    let scale = if t < scene.wind_ramp {
        let r = (t / scene.wind_ramp).max(0.0);
        r * r
    } else {
        1.0
    };
    ff.fill(&scene.grid, t, scale, data)
        .map_err(|e| MpmError::Setup(e.to_string()))
}

/// Writes the files of one snapshot of the points `p` at `time` (s); `nodes`: the nodes of the
/// model's last step, if it took one (its grid velocities enter the gridded fields; `None`: the
/// points alone, as at the start or for a last good state). A regular snapshot (empty `prefix`)
/// is also added to the netCDF files.
fn write_snapshot(
    dir: &Path,
    scene: &Scene,
    p: &Particles,
    nodes: Option<&[Node]>,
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
        super::paraview::write_particles_vtp(&dir.join(format!("particles_{tg}.vtp")), p, time)?;
    }
    let regular = prefix.is_empty();
    if o.fields || (o.netcdf && regular) {
        let f = match nodes {
            Some(n) => GriddedFields::of_nodes(&scene.grid, n, p),
            None => GriddedFields::of_points(&scene.grid, p),
        };
        if o.fields {
            f.write_csv(&dir.join(format!("fields_{tg}.csv")))?;
            if o.vtk {
                f.write_vti(&dir.join(format!("fields_{tg}.vti")), time)?;
            }
            if o.figures {
                let shores = crate::plot::shores_of(&scene.grid);
                super::fields::write_field_figures(dir, &tg, &f, time, &shores)?;
            }
        }
        if o.netcdf && regular {
            let h = nc_header(scene);
            super::nc_output::append_fields(&dir.join("fields.nc"), &h, time, &f)?;
            super::nc_output::append_particles(
                &dir.join("particles.nc"),
                &h,
                time,
                p,
                scene.particles.len(),
            )?;
        }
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

/// The global attributes of the run's netCDF files.
fn nc_header(scene: &Scene) -> super::nc_output::NcHeader {
    super::nc_output::NcHeader {
        scene: scene.name.clone(),
        scene_file: scene.file.clone(),
        start: scene.start,
    }
}

/// Writes a snapshot ([`write_snapshot`]), adds its tag to `snaps` and rewrites the ParaView
/// series over all of them (`particles.pvd`, and `fields.pvd` with the gridded fields).
fn record_snapshot(
    dir: &Path,
    scene: &Scene,
    p: &Particles,
    nodes: Option<&[Node]>,
    time: f64,
    snaps: &mut Vec<String>,
) -> std::io::Result<()> {
    snaps.push(write_snapshot(dir, scene, p, nodes, time, "")?);
    if scene.output.vtk {
        let series = |stem: &str, ext: &str| -> Vec<(f64, String)> {
            snaps
                .iter()
                .filter_map(|t| Some((super::paraview::tag_time(t)?, format!("{stem}_{t}.{ext}"))))
                .collect()
        };
        super::paraview::write_pvd(&dir.join("particles.pvd"), &series("particles", "vtp"))?;
        if scene.output.fields {
            super::paraview::write_pvd(&dir.join("fields.pvd"), &series("fields", "vti"))?;
        }
    }
    Ok(())
}

/// `u_0` (m) of the scene's first decohesive material, if it has one (scales the lead figures).
fn decohesive_u0(scene: &Scene) -> Option<f64> {
    scene.materials.iter().find_map(|m| match m {
        crate::material::Material::Decohesive { params, .. } => Some(params.u0),
        _ => None,
    })
}

/// A decomposed run agrees on a stop (Ctrl-C) every this many steps (a reduction over the
/// ranks); a whole model checks after every step.
const STOP_EVERY: u64 = 16;

/// Steps between two rows of `leads.csv`.
const LEADS_EVERY: u64 = 50;

/// A snapshot time, wind change or end time closer than this fraction of the stable step to the
/// current time is reached without a step (see the time loop).
const LAND_WITHOUT_STEP: f64 = 1e-9;

/// One step of a scene's time loop ([`SceneClock::step`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ClockStep {
    /// The step taken (s): the CFL step, or shorter to land on the target; 0 if the target was
    /// reached without a step.
    pub dt: f64,
    /// The CFL step at its start (s, [`Mpm::stable_dt`]).
    pub dt_cfl: f64,
    /// The step landed exactly on the target or on a change of the wind.
    pub landed: bool,
    /// Wall time of the step (s).
    pub seconds: f64,
}

/// The time stepping of a scene's run, one step at a time, as [`run_with`] takes it: the CFL
/// step, shortened to land exactly on a target time (the next output time, the end) and on the
/// wind schedule's changes; the spin-up wind of the step's midpoint (`forcing.wind.ramp`) and the
/// scheduled wind. A library user that steps a scene itself (the Python `Simulation`) takes the
/// steps of `seaice run`, bit for bit.
#[derive(Clone, Debug)]
pub struct SceneClock {
    ramping: bool,
}

impl SceneClock {
    /// The clock of `scene`, for a model built from it ([`build`]) whose wind is that of its
    /// current time ([`wind_at`]).
    pub fn new(scene: &Scene) -> SceneClock {
        SceneClock {
            ramping: scene.wind_ramp > 0.0,
        }
    }

    /// One step toward `target` (s, later than the model's time; `f64::INFINITY`: none): the
    /// stable step, shortened to land on `target` or on the next change of the wind, where the
    /// model's time is then set exactly.
    pub fn step(
        &mut self,
        scene: &Scene,
        st: &mut Stepper,
        target: f64,
    ) -> Result<ClockStep, MpmError> {
        let mut target = target;
        // land exactly on the next change of the wind
        if let Some(&(ts, _)) = scene.wind_schedule.iter().find(|e| e.0 > st.time) {
            target = target.min(ts);
        }
        let rem = target - st.time;
        let dt_cfl = st.stable_dt();
        let mut dt = dt_cfl;
        let lands = dt >= rem;
        // a target closer than LAND_WITHOUT_STEP stable steps (an output time of 1e-300 s, say)
        // is reached without a step: the state would change by less than that fraction of one
        // step's change, and a step that short overflows the nodal `m / dt`
        let skip = lands && rem <= LAND_WITHOUT_STEP * dt;
        if lands {
            dt = rem;
        }
        if self.ramping {
            // spin-up: the wind of the step's midpoint; after it, the full (or scheduled) wind
            self.ramping = st.time < scene.wind_ramp;
            let t = if self.ramping {
                st.time + 0.5 * dt
            } else {
                st.time
            };
            st.forcing_mut().wind_stress = wind_at(scene, t);
        }
        if !scene.files.forcing.is_empty() {
            // forcing fields from files: the nodes' wind and current at the step's midpoint
            let t = st.time + 0.5 * dt;
            fill_field_forcing(scene, st.node_data_mut(), t)?;
        }
        let t0 = Instant::now();
        if !skip {
            st.step(dt)?;
        }
        let seconds = t0.elapsed().as_secs_f64();
        if lands {
            st.set_time(target);
            if !scene.wind_schedule.is_empty() {
                let w = wind_at(scene, st.time);
                st.forcing_mut().wind_stress = w;
            }
        }
        Ok(ClockStep {
            dt: if skip { 0.0 } else { dt },
            dt_cfl,
            landed: lands,
            seconds,
        })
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
/// `leads.png`, `checkpoint.bin`, `fields.nc`, `particles.nc`, `particles.pvd`, `fields.pvd`, or a
/// snapshot `PREFIX_t<digits>...` (`.csv`, `.vtp`, `.vti`, `.vtk`, `.svg`, `.png`) of the prefixes `particles`,
/// `particles_last_good`, `fields`, `fields_last_good`, `syy`, `velocity`, `un`, `ut`, `leads`,
/// `shear`, `thickness`, `concentration`.
fn is_run_output(name: &str) -> bool {
    if matches!(
        name,
        "summary.json"
            | "leads.csv"
            | "leads.svg"
            | "leads.png"
            | "fields.nc"
            | "particles.nc"
            | "particles.pvd"
            | "fields.pvd"
            | checkpoint::FILE_NAME
            | checkpoint::RANKS_FILE
    ) {
        return true;
    }
    if name
        .strip_prefix("checkpoint.rank")
        .and_then(|r| r.strip_suffix(".bin"))
        .is_some_and(|r| !r.is_empty() && r.bytes().all(|c| c.is_ascii_digit()))
    {
        return true;
    }
    let snapshot_ext = [".csv", ".vtp", ".vti", ".vtk", ".svg", ".png"]
        .iter()
        .any(|e| name.ends_with(e));
    snapshot_ext
        && [
            "particles_last_good_t",
            "particles_t",
            "fields_last_good_t",
            "fields_t",
            "syy_t",
            "velocity_t",
            "un_t",
            "ut_t",
            "leads_t",
            "shear_t",
            "thickness_t",
            "concentration_t",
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
    run_on(scene, opts, ctl, None)
}

/// The ranks of a decomposed run ([`run_on`]).
#[derive(Clone, Debug)]
pub struct Ranks {
    pub comm: Arc<dyn Comm>,
    /// Resuming: the slab edges of the checkpoint ([`checkpoint::RANKS_FILE`]).
    pub resume_ranges: Option<Vec<usize>>,
}

/// [`run_with`] as one rank of a decomposed run (`mpm::dist`; `None`: the whole model here).
/// Every rank calls it; rank 0 writes the outputs, the files of a serial run, each rank its own
/// checkpoint file ([`checkpoint::rank_file_name`], and rank 0 [`checkpoint::RANKS_FILE`]);
/// rank 0 returns the whole model at the end.
pub fn run_on(
    scene: &Scene,
    opts: &RunOptions,
    ctl: &RunControl,
    ranks: Option<Ranks>,
) -> Result<(Mpm, Summary), RunError> {
    let t_start = Instant::now();
    let mut mpm = build(scene, opts.threads).map_err(|error| RunError::Mpm {
        error,
        last_good: None,
    })?;
    let resumed = ctl.resume.is_some();
    let setup = |error| RunError::Mpm {
        error,
        last_good: None,
    };
    let mut resume_ranges = None;
    if let Some(rk) = ranks {
        mpm.distribute(rk.comm).map_err(setup)?;
        resume_ranges = rk.resume_ranges;
        if resumed != resume_ranges.is_some() {
            return Err(setup(MpmError::Setup(
                "MPI: a decomposed run resumes from its rank files and slabs file together".into(),
            )));
        }
    }
    // the files are rank 0's; every rank takes part in gathering what they hold
    let root = mpm.is_root();
    let write = opts.write && root;
    if write {
        ensure_dir(&opts.out_dir)?;
    }
    let times = &scene.output.times;
    let mut next = 0;
    let mut snaps = Vec::new();
    let mut lead_rows = Vec::new();
    if write && !resumed {
        remove_earlier_outputs(&opts.out_dir)?;
    }
    if let Some(ck) = &ctl.resume {
        ck.restore_into(&mut mpm).map_err(setup)?;
        if let Some(r) = resume_ranges.take() {
            mpm.resume_slabs(r).map_err(setup)?;
        }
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
    let ckpt_path = opts.out_dir.join(match mpm.dist() {
        Some(d) => checkpoint::rank_file_name(d.rank()),
        None => checkpoint::FILE_NAME.to_string(),
    });
    let ranks_path = opts.out_dir.join(checkpoint::RANKS_FILE);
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
        .write(&ckpt_path)?;
        if let Some(d) = mpm.dist() {
            // the slabs, once every rank's file is written (the ranks meet first)
            mpm.any_rank(false);
            if d.rank() == 0 {
                let t = checkpoint::ranks_text(&d.ranges, mpm.counters.steps);
                write_atomic(&ranks_path, t.as_bytes())?;
            }
        }
        Ok::<(), std::io::Error>(())
    };
    while !resumed && next < times.len() && times[next] <= 0.0 {
        if opts.write
            && let Some(p) = mpm.all_points(&mpm.particles)
        {
            record_snapshot(&opts.out_dir, scene, &p, None, 0.0, &mut snaps)?;
        }
        next += 1;
    }
    let mut ckpt = Particles::default();
    ckpt.copy_from(&mpm.particles);
    let mut ckpt_time = 0.0;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = if opts.progress && root && terminal {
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
    let mut guard = super::energy::EnergyGuard::of_model(scene.energy_limit, &mpm);
    let mut step_secs = 0.0;
    let mut dt_cfl_min = ctl
        .resume
        .as_ref()
        .map(|c| c.run.dt_cfl_min)
        .unwrap_or(f64::INFINITY);
    let end = scene.end;
    let lead_u0 = decohesive_u0(scene);
    if lead_u0.is_some()
        && !resumed
        && let Some(p) = mpm.all_points(&mpm.particles)
    {
        lead_rows.push(super::leads::lead_stats(&p, mpm.time));
    }
    let mut clock = SceneClock::new(scene);
    // the steps run one after another with the points unchanged between them: fused where the
    // scene allows (`Stepper`), bit for bit the results of single steps
    let mut st = mpm.stepper();
    while st.time < end {
        let target = if next < times.len() { times[next] } else { end };
        let done = match clock.step(scene, &mut st, target) {
            Ok(done) => done,
            Err(source) => {
                if let Some(b) = &bar {
                    b.abandon();
                }
                if write && let Some(u0) = lead_u0 {
                    write_leads(&opts.out_dir, &lead_rows, u0)?;
                }
                // every rank is here (a decomposed step fails on all ranks together)
                let good = if opts.write {
                    st.all_points(&ckpt)
                } else {
                    None
                };
                let last_good = if let Some(good) = good {
                    let tg =
                        write_snapshot(&opts.out_dir, scene, &good, None, ckpt_time, "last_good_")?;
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
                if write {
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
        };
        dt_cfl_min = dt_cfl_min.min(done.dt_cfl);
        step_secs += done.seconds;
        let (lands, dt) = (done.landed, done.dt);
        let steps = st.counters.steps;
        if dt > 0.0
            && let Err(x) = guard.after_model_step(dt, &st)
        {
            if let Some(b) = &bar {
                b.abandon();
            }
            // every rank is here (the guard's sums are over all ranks); the fastest point of all
            let all = st.all_points(&st.particles);
            let p = all.as_deref().unwrap_or(&st.particles);
            let (k, speed) = super::energy::fastest(p).unwrap_or((0, 0.0));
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
                if let Some(good) = st.all_points(&ckpt) {
                    write_snapshot(&opts.out_dir, scene, &good, None, ckpt_time, "last_good_")?;
                }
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
            if write {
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
        if lands && !scene.wind_schedule.is_empty() {
            // the scheduled wind changed on landing: the power of the next step's start
            guard.forcing_changed(super::energy::model_power(&st));
        }
        if let Some(l) = &mut lines {
            l.report(st.time, end, steps, dt, t_start.elapsed().as_secs_f64());
        }
        if lead_u0.is_some()
            && (steps % LEADS_EVERY == 0 || lands)
            && let Some(p) = st.all_points(&st.particles)
        {
            lead_rows.push(super::leads::lead_stats(&p, st.time));
        }
        if steps % scene.output.checkpoint_every == 0 {
            ckpt.copy_from(&st.particles);
            ckpt_time = st.time;
        }
        if lands && next < times.len() && times[next] <= st.time {
            if opts.write {
                let (p, nodes) = (st.all_points(&st.particles), st.all_nodes());
                if let (Some(p), Some(nodes)) = (p, nodes) {
                    let nodes = (st.counters.steps > 0).then_some(&nodes[..]);
                    record_snapshot(&opts.out_dir, scene, &p, nodes, st.time, &mut snaps)?;
                }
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
            && (st.dist().is_none() || steps.is_multiple_of(STOP_EVERY))
            && st.any_rank(flag.load(Ordering::SeqCst))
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
            if write {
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
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // a decomposed run: rank 0's model becomes the whole one
    let dist = mpm.collect();
    let mut summary = summary_of(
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
    summary.set_ranks(dist.as_ref());
    if write && let Some(u0) = lead_u0 {
        write_leads(&opts.out_dir, &lead_rows, u0)?;
    }
    if write {
        write_summary(&opts.out_dir, &summary)?;
    }
    if opts.write {
        // the run is complete: a checkpoint of it would only redo its tail
        for p in [&ckpt_path, &ranks_path] {
            if p.exists() && (root || p == &ckpt_path) {
                std::fs::remove_file(p)?;
            }
        }
    }
    Ok((mpm, summary))
}
