//! What a run reports besides its snapshots: `summary.json` (also for a failed or interrupted run,
//! with the failure), `leads.csv` and `leads.svg` (the time series of the leads), and progress
//! lines for a stderr that is not a terminal.

use super::leads::LeadStats;
use super::solver::Mpm;
use crate::output::write_atomic;
use crate::scene::Scene;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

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
    /// MPI ranks of the run (1: one process), and the balance of their slabs (`mpm::dist`): the
    /// most loaded rank's point cost over the mean, at the end and the largest of the run; the
    /// times the slab edges were moved; the wall time (s) of rank 0's exchanges and reductions.
    pub ranks: usize,
    pub imbalance: f64,
    pub imbalance_max: f64,
    pub rebalances: u64,
    pub exchange_seconds: f64,
}

impl Summary {
    /// The ranks' fields of a decomposed run's record `d` (`None`: one process).
    pub fn set_ranks(&mut self, d: Option<&super::dist::Dist>) {
        if let Some(d) = d {
            self.ranks = d.size();
            self.imbalance = d.imbalance;
            self.imbalance_max = d.imbalance_max;
            self.rebalances = d.rebalances;
            self.exchange_seconds = d.comm_seconds;
        }
    }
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

/// Timing and bookkeeping of a run loop for its [`Summary`].
pub(crate) struct LoopTally<'a> {
    pub(crate) t_start: Instant,
    pub(crate) step_secs: f64,
    pub(crate) dt_cfl_min: f64,
    pub(crate) snaps: &'a [String],
}

/// The summary of `mpm`, a run of `scene`; `failure`: why it stopped before its end.
pub(crate) fn summary_of(
    scene: &Scene,
    mpm: &Mpm,
    t: &LoopTally,
    failure: Option<String>,
) -> Summary {
    let c = mpm.counters;
    let step_secs = t.step_secs;
    let mut s = Summary {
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
        ranks: 1,
        imbalance: 1.0,
        imbalance_max: 1.0,
        rebalances: 0,
        exchange_seconds: 0.0,
    };
    s.set_ranks(mpm.dist());
    s
}

/// JSON has no NaN or inf: a failed run's energies are written as 0 when they are not finite
/// (the failure says why).
fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

/// Writes `summary.json` into `dir`.
pub(crate) fn write_summary(dir: &Path, s: &Summary) -> std::io::Result<()> {
    let js = serde_json::to_string_pretty(s).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("summary.json"), js.as_bytes())
}

/// Writes `leads.csv` and `leads.svg` (the time series of the leads: jumps, open water and failed
/// points, each on its own axis).
pub(crate) fn write_leads(dir: &Path, rows: &[LeadStats], u0: f64) -> std::io::Result<()> {
    use crate::plot::{Chart, Series, Stack};
    crate::output::write_csv(
        &dir.join("leads.csv"),
        &LeadStats::HEADER,
        rows.iter().map(|r| r.row()),
    )?;
    let days = |r: &LeadStats| r.time / 86400.0;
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

/// Progress of a run whose stderr is not a terminal: one line per tenth of the simulated time.
pub(crate) struct ProgressLines {
    pub(crate) next_tenth: u32,
    pub(crate) start: f64,
}

impl ProgressLines {
    /// Reports the state at simulated time `time` (s) of a run to `end` (s) after `steps` steps,
    /// the last of `dt` (s), `wall` (s) into the run, if it has passed the next tenth.
    pub(crate) fn report(&mut self, time: f64, end: f64, steps: u64, dt: f64, wall: f64) {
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
