//! The MPM model and its step (seed "The material-point method", steps 1-4; Sulsky et al. 1995,
//! 2005): [`Mpm::new`] from validated objects, [`Mpm::step`] (or a [`Stepper`]), accessors,
//! checkpoint state.
//!
//! A step of length `dt`: check and sort the points if they changed (`mpm::bands`), then the
//! phases of the update scheme (`mpm::schemes`: P2G `mpm::p2g`, grid update
//! `mpm::grid_update`, G2P `mpm::g2p`; USF and MUSL `mpm::velocity_field`), then the
//! bookkeeping: time and counters, points that left the grid, the next step's CFL speed, whether
//! the next step sorts, and the automatic choice of threads. The same grid is kept (seed step 4).
//! Every phase runs at the model's vector level (`mpm::simd`) and on its thread team
//! ([`Team`]) with the same results, bit for bit, as the plain reference step
//! (`mpm::reference`).

pub use super::config::{
    ExitPolicy, IceStateMode, MpmError, SolverConfig, StressWeight, UpdateOrder,
};
pub use super::constitutive::{advance_state, strain_and_spin};
pub use super::simd::{Simd, simd_level};

use super::bands::{Bands, NodeRect};
use super::constitutive::{Stiff, model_code};
use super::dist::Dist;
use super::forcing::Forcing;
use super::grid::{Grid, Node};
use super::grid_update::zeroed_nodes;
use super::node_data::NodeData;
use super::particles::Particles;
use super::points::{BandOut, Fault, PView, Widths, check_points, gimp_widths};
use super::schemes::{self, Phases};
use super::shape::{Bspline2, Gimp, GimpExact, GimpUniform, Linear, Shape, ShapeKind};
use super::team::Team;
use crate::material::Material;
use serde::Serialize;

/// Counters of a run.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    pub steps: u64,
    pub particle_steps: u64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub dt_sum: f64,
    pub removed: usize,
    pub sorts: u64,
    /// Wall time (s) of the phases of the steps: sorting the points, P2G (mass, momentum, area,
    /// internal force), the grid update, and G2P with the constitutive updates (USL: the
    /// velocity/position update and `Material::update` of every point in one pass; USF and MUSL:
    /// everything after the first P2G). Four clock reads per step.
    pub sort_seconds: f64,
    pub p2g_seconds: f64,
    pub grid_seconds: f64,
    pub g2p_seconds: f64,
}

/// Solver state of a model beyond its points ([`Mpm::solver_state`], [`Mpm::restore`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState {
    pub time: f64,
    pub counters: Counters,
    /// Largest point speed after the last step (m/s): enters the next CFL step.
    pub vmax: f64,
    /// Mass guard (kg) fixed at setup from the smallest point mass.
    pub mtol: f64,
    pub needs_sort: bool,
    pub band_rows: usize,
    /// First point of each band, and the point count.
    pub bands: Vec<usize>,
}

/// Steps of an [`Mpm`] that the caller runs one after another without changing the points between
/// them ([`Mpm::stepper`]): it borrows the model, so the points can be read but not changed while
/// it lives (the seam for work that spans steps, such as summing the next step's P2G in a G2P).
/// Its steps are [`Mpm::step`]'s.
///
/// ```
/// use seaice::mpm::run::build;
/// use seaice::scene::load_scene;
/// // the throughput block, coarsened (512 points)
/// let scene = load_scene(
///     std::path::Path::new("mpm/bench-block.toml"),
///     &["grid.cell=0.05".to_string()],
/// )?;
/// let mut mpm = build(&scene, Some(1))?;
/// let mut st = mpm.stepper();
/// for _ in 0..10 {
///     let dt = st.stable_dt(); // the model reads through the stepper
///     st.step(dt)?;
/// }
/// assert_eq!(st.counters.steps, 10);
/// drop(st); // now the points may be changed again
/// mpm.particles_mut().vx[0] += 0.1;
/// mpm.step(mpm.stable_dt())?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Stepper<'a> {
    mpm: &'a mut Mpm,
}

impl Stepper<'_> {
    /// Advances the model by `dt` (s), as [`Mpm::step`].
    pub fn step(&mut self, dt: f64) -> Result<(), MpmError> {
        self.mpm.step(dt)
    }

    /// Steps until the simulated time reaches `end` (s): stable steps ([`Mpm::stable_dt`]), the
    /// last one shortened to land on `end`.
    pub fn run_to(&mut self, end: f64) -> Result<(), MpmError> {
        while self.time < end {
            let dt = self.stable_dt().min(end - self.time);
            self.step(dt)?;
        }
        Ok(())
    }

    /// The forcing, to change between steps (it enters the grid update).
    pub fn forcing_mut(&mut self) -> &mut Forcing {
        &mut self.mpm.forcing
    }

    /// The per-node conditions and forcing, to change between steps (as [`Stepper::forcing_mut`]).
    pub fn node_data_mut(&mut self) -> &mut NodeData {
        &mut self.mpm.node_data
    }

    /// Sets the simulated time (s) (a run that lands on an output time).
    pub fn set_time(&mut self, t: f64) {
        self.mpm.time = t;
    }
}

impl std::ops::Deref for Stepper<'_> {
    type Target = Mpm;
    fn deref(&self) -> &Mpm {
        self.mpm
    }
}

/// Automatic threads: a serial step longer than this (s, wall) moves the run to the thread team.
/// On this project's 2-core machine the team gains from about 0.25 ms of serial work per step
/// (calc 1's 40 us steps: 0.37 s on one thread, 0.41-0.46 s on two).
pub const AUTO_PARALLEL_SECONDS: f64 = 2.5e-4;
/// Automatic threads: with this many points or more, every step runs on the team.
pub const AUTO_PARALLEL_POINTS: usize = 10_000;
/// Automatic threads: this many serial steps in a row above [`AUTO_PARALLEL_SECONDS`] switch.
pub const AUTO_SLOW_STEPS: u32 = 3;
/// Automatic threads, in parallel: one serial step in this many re-measures the serial cost.
pub const AUTO_PROBE_EVERY: u32 = 200;

/// An MPM model ready to step.
///
/// The grid, its nodes, the materials and the solver settings are read through accessors only:
/// the step's kernels rely on their sizes agreeing. The points are changed through
/// [`Mpm::particles_mut`], after which the next step checks them (sizes, positions in the grid,
/// material indices) and sorts them.
pub struct Mpm {
    pub(crate) grid: Grid,
    pub(crate) nodes: Vec<Node>,
    /// Second nodal velocity field (USF, MUSL): `[vx, vy]` (m/s), or re-mapped momentum.
    grid2: Vec<[f64; 2]>,
    pub(crate) particles: Particles,
    pub(crate) materials: Vec<Material>,
    /// The plane-stress stiffness of each material, taken once.
    stiff: Vec<Stiff>,
    pub forcing: Forcing,
    /// Per-node conditions and forcing (coasts of a land mask, forcing from files); empty: the
    /// grid's sides and the uniform `forcing` ([`super::node_data`]).
    node_data: NodeData,
    pub(crate) cfg: SolverConfig,
    /// Largest CFL speed over the points' materials (m/s, [`Material::cfl_speed`]).
    pub cfl_speed: f64,
    /// Simulated time (s) and step count.
    pub time: f64,
    pub counters: Counters,
    pub(crate) bands: Bands,
    pub(crate) needs_sort: bool,
    /// The points were handed out mutably ([`Mpm::particles_mut`]): the next step checks them.
    touched: bool,
    mtol: f64,
    vmax: f64,
    pub(crate) team: Option<Team>,
    /// Automatic threads (`threads = 0`): whether the next step runs on the team; the choice
    /// follows the measured cost of a serial step (see [`Mpm::step`]) and never changes results.
    pub(crate) parallel: bool,
    auto_threads: bool,
    /// The vector level of the kernels ([`simd_level`]).
    pub(crate) simd: Simd,
    /// Automatic mode, in parallel: steps left until the next serial step that re-measures the
    /// serial cost.
    probe_in: u32,
    /// Automatic mode, serial: consecutive serial steps slower than [`AUTO_PARALLEL_SECONDS`](super::solver::AUTO_PARALLEL_SECONDS).
    slow_steps: u32,
    parallel_steps: u64,
    keep: Vec<bool>,
    /// `solver.ice_state = "evolve"`: the points' areas and lead strains before the step.
    ice_before: (Vec<f64>, Vec<f64>),
    /// The nodes that may hold non-zero values; every other node is zero.
    pub(crate) dirty: NodeRect,
    /// This model's share of a decomposed run (`mpm::dist`); `None`: the whole model.
    pub(crate) dist: Option<Dist>,
    /// How GIMP takes the points' half-widths (set with the checks of the points:
    /// [`gimp_widths`]): each point's ([`Gimp`]), or one per axis as constants ([`GimpUniform`],
    /// [`GimpExact`]).
    pub(crate) gimp_widths: Widths,
}

/// Calls `$f::<S>` with the shape `S` of `$kind`; GIMP in the form of the points' half-widths
/// `$widths` ([`Mpm::gimp_widths`]: the three forms give the same bits).
macro_rules! with_shape {
    ($kind:expr, $widths:expr, $f:ident ( $($a:expr),* )) => {
        match $kind {
            ShapeKind::Linear => $f::<Linear>($($a),*),
            ShapeKind::Gimp => match $widths {
                Widths::PerPoint => $f::<Gimp>($($a),*),
                Widths::Uniform => $f::<GimpUniform>($($a),*),
                Widths::Exact => $f::<GimpExact>($($a),*),
            },
            ShapeKind::Bspline2 => $f::<Bspline2>($($a),*),
        }
    };
}

impl Mpm {
    /// Builds the model. `densities[k]` is the density (kg/m3) paired with `materials[k]` for the
    /// speed of the CFL condition ([`Material::cfl_speed`]: `sqrt((D + G)/rho)`, or the EVP
    /// scheme's `sqrt(M (k_p + k_s) / rho)` for a viscous-plastic material).
    pub fn new(
        grid: Grid,
        mut particles: Particles,
        materials: Vec<Material>,
        densities: &[f64],
        forcing: Forcing,
        cfg: SolverConfig,
    ) -> Result<Self, MpmError> {
        check_points(&grid, &materials, &particles, cfg.shape)?;
        if grid.len() >= u32::MAX as usize {
            return Err(MpmError::Setup("grid too large".into()));
        }
        let cfl_speed = materials
            .iter()
            .zip(densities)
            .map(|(m, &rho)| m.cfl_speed(rho))
            .fold(0.0, f64::max);
        if !(cfl_speed.is_finite() && cfl_speed > 0.0) {
            return Err(MpmError::Setup(format!(
                "CFL wave speed {cfl_speed} m/s is not finite and positive"
            )));
        }
        let n = particles.len();
        if cfg.order == UpdateOrder::Musl {
            particles.gvx.resize(n, 0.0);
            particles.gvy.resize(n, 0.0);
        }
        let mmin = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let team = match cfg.threads {
            1 => None,
            0 if cores < 2 => None,
            t => {
                let t = if t == 0 { cores } else { t };
                Some(Team::new(t).map_err(|e| MpmError::Setup(format!("threads: {e}")))?)
            }
        };
        let vmax = (0..n)
            .map(|p| particles.vx[p].hypot(particles.vy[p]))
            .fold(0.0, f64::max);
        let needs_grid2 = cfg.order != UpdateOrder::Usl;
        // the lanes index nodes with i32 conversions
        let simd = if grid.len() <= i32::MAX as usize {
            simd_level()
        } else {
            Simd::Off
        };
        Ok(Mpm {
            gimp_widths: gimp_widths(&grid, &particles),
            nodes: zeroed_nodes(grid.len()),
            grid2: if needs_grid2 {
                vec![[0.0; 2]; grid.len()]
            } else {
                Vec::new()
            },
            bands: Bands::new(&grid, n),
            grid,
            particles,
            stiff: materials.iter().map(Stiff::of).collect(),
            materials,
            forcing,
            node_data: NodeData::default(),
            cfg,
            cfl_speed,
            time: 0.0,
            counters: Counters {
                dt_min: f64::INFINITY,
                ..Default::default()
            },
            needs_sort: true,
            touched: false,
            mtol: cfg.mass_guard * mmin,
            vmax,
            team,
            parallel: cfg.threads != 1 && (cfg.threads != 0 || n >= AUTO_PARALLEL_POINTS),
            auto_threads: cfg.threads == 0,
            simd,
            probe_in: AUTO_PROBE_EVERY,
            slow_steps: 0,
            parallel_steps: 0,
            keep: Vec::new(),
            ice_before: (Vec::new(), Vec::new()),
            dirty: NodeRect::EMPTY,
            dist: None,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Per-node conditions and forcing ([`super::node_data`]).
    pub fn node_data(&self) -> &NodeData {
        &self.node_data
    }

    /// Per-node conditions and forcing, to set between steps (they enter the grid update only).
    pub fn node_data_mut(&mut self) -> &mut NodeData {
        &mut self.node_data
    }

    /// The grid's nodes after the last step (storage order, [`Grid::index`]).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The material points.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The material points, to change between steps: the next step checks them (the streams
    /// of equal length, every point finite and inside the grid with a known material, else a
    /// setup error naming the point) and sorts them.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.touched = true;
        self.needs_sort = true;
        &mut self.particles
    }

    /// The materials, by index (`Particles::mat`).
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The solver settings.
    pub fn cfg(&self) -> &SolverConfig {
        &self.cfg
    }

    /// The mass guard (kg): nodes with less mass get no internal force.
    pub fn mass_guard(&self) -> f64 {
        self.mtol
    }

    /// Steps run on the thread team (with `threads = 0`, those the automatic choice sent there).
    pub fn parallel_steps(&self) -> u64 {
        self.parallel_steps
    }

    /// Bytes of the nodal fields: the grid and the second velocity field of USF and MUSL.
    pub fn grid_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.grid2.len() * std::mem::size_of::<[f64; 2]>()
    }

    /// Threads the model runs on (the team's size; with `threads = 0`, the steps that are too
    /// small to gain from it run serially: [`Mpm::parallel_steps`]).
    pub fn threads(&self) -> usize {
        self.team.as_ref().map(|p| p.threads()).unwrap_or(1)
    }

    /// The vector level of the kernels ([`simd_level`] at construction).
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Sets the vector level of the kernels, capped by what the CPU runs (for comparisons: the
    /// results are the same at every level).
    pub fn set_simd(&mut self, level: Simd) {
        self.simd = if self.grid.len() <= i32::MAX as usize {
            level.min(simd_level())
        } else {
            Simd::Off
        };
    }

    /// The CFL step `cfl dx / (c + max_p |v_p|)` (s), `c` = [`Mpm::cfl_speed`], bounded by `dt_max`.
    pub fn stable_dt(&self) -> f64 {
        let dt = self.cfg.cfl * self.grid.dx / (self.cfl_speed + self.max_speed());
        match self.cfg.dt_max {
            Some(m) => dt.min(m),
            None => dt,
        }
    }

    /// Largest point speed (m/s): after the last step, or of the points as they are if they were
    /// changed since ([`Mpm::particles_mut`]).
    pub fn max_speed(&self) -> f64 {
        if self.touched {
            self.speed_now()
        } else {
            self.vmax
        }
    }

    /// The largest speed of the points as they are (m/s; NaN if any is not finite).
    fn speed_now(&self) -> f64 {
        let p = &self.particles;
        let n = p.vx.len().min(p.vy.len());
        (0..n).fold(0.0, |m: f64, k| {
            let v = p.vx[k].hypot(p.vy[k]);
            if v > m || v.is_nan() { v } else { m }
        })
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.particles.mass.iter().sum()
    }

    /// Kinetic energy `sum_p m_p |v_p|^2 / 2` (J).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|k| 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]))
            .sum()
    }

    /// Elastic energy `sum_p A_p h_p sigma_p : E^-1 : sigma_p / 2` (J); for a viscous-plastic
    /// material `E` is the linear part of its EVP artificial elasticity
    /// ([`crate::material::ViscousPlastic::linear_elastic`]), so this is a diagnostic only.
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|k| {
                p.area[k]
                    * p.thick[k]
                    * self.materials[p.mat[k] as usize]
                        .elastic()
                        .energy(p.stress[k])
            })
            .sum()
    }

    /// The plain reference step (`mpm::reference`) of the points as the next step takes them:
    /// checks and sorts them as [`Mpm::step`] would (which then does not sort again), then runs
    /// the reference on a copy. Returns the copy after the step and the nodes as it left them.
    pub fn reference_step(&mut self, dt: f64) -> Result<(Particles, Vec<Node>), MpmError> {
        self.prepare()?;
        if self.needs_sort {
            with_shape!(self.cfg.shape, self.gimp_widths, sort_s(self))?;
        }
        let mut p = self.particles.clone();
        let nodes = super::reference::step(self, &mut p, &self.p2g_order(), dt)?;
        Ok((p, nodes))
    }

    /// The order in which the P2G sums the points (storage indices): the even bands, then the odd
    /// ones (`mpm::bands::over_bands_ordered`).
    pub fn p2g_order(&self) -> Vec<usize> {
        let (s, nb) = (&self.bands.starts, self.bands.count());
        let evens = (0..nb).step_by(2);
        evens
            .chain((1..nb).step_by(2))
            .flat_map(|b| s[b]..s[b + 1])
            .collect()
    }

    /// Steps that run on without the points being changed between them ([`Stepper`]).
    pub fn stepper(&mut self) -> Stepper<'_> {
        Stepper { mpm: self }
    }

    /// Advances the model by `dt` (s).
    pub fn step(&mut self, dt: f64) -> Result<(), MpmError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MpmError::Setup(format!(
                "time step {dt} s must be finite and > 0"
            )));
        }
        self.prepare()?;
        let r = with_shape!(self.cfg.shape, self.gimp_widths, step_s(self, dt));
        if r.is_err() {
            // a step that failed may have moved its points (out of their bands, the window or the
            // grid) without the bookkeeping of a finished step: a step after it checks and sorts
            // them first, as after `particles_mut`
            self.touched = true;
        }
        r
    }

    /// Checks the points if they were handed out mutably (the kernels need them whole and in the
    /// grid; the sort this sets up also sizes MUSL's point streams).
    fn prepare(&mut self) -> Result<(), MpmError> {
        if self.touched {
            check_points(&self.grid, &self.materials, &self.particles, self.cfg.shape)?;
            self.gimp_widths = gimp_widths(&self.grid, &self.particles);
            self.vmax = self.speed_now();
            self.touched = false;
            self.needs_sort = true;
        }
        Ok(())
    }

    /// Sorts the points and sets their bands, pieces and column window ([`Bands::sort`]; in a
    /// decomposed run `mpm::dist::sort`, which exchanges the points that left their slab).
    pub(crate) fn sort<S: Shape>(&mut self) -> Result<(), MpmError> {
        let first = self.counters.steps == 0;
        if let Some(d) = &mut self.dist {
            // a sort the serial run takes too recomputes the column window; one for the
            // balance alone keeps it (the window decides when the serial run sorts)
            let window = self.needs_sort;
            super::dist::sort::<S>(
                d,
                &mut self.bands,
                &self.grid,
                &mut self.particles,
                first,
                &mut self.counters.sorts,
                window,
            )
            .map_err(MpmError::Setup)?;
            self.needs_sort = false;
            return Ok(());
        }
        self.bands.sort::<S>(
            &self.grid,
            &mut self.particles,
            first,
            &mut self.counters.sorts,
        );
        if self.cfg.order == UpdateOrder::Musl {
            let n = self.particles.len();
            self.particles.gvx.resize(n, 0.0);
            self.particles.gvy.resize(n, 0.0);
        }
        self.needs_sort = false;
        Ok(())
    }

    /// One step of shape `S`.
    fn step_s<S: Shape>(&mut self, dt: f64) -> Result<(), MpmError> {
        let t0 = std::time::Instant::now();
        if self.needs_sort || self.dist.as_ref().is_some_and(|d| d.balance_due) {
            self.sort::<S>()?;
        }
        let t1 = std::time::Instant::now();
        let evolve = self.cfg.ice_state == IceStateMode::Evolve;
        if evolve {
            let (a, w) = &mut self.ice_before;
            super::ice_state::before_step(&self.particles, a, w);
        }
        let team = if self.parallel {
            self.team.as_ref()
        } else {
            None
        };
        let mut ph = Phases {
            grid: &self.grid,
            nodes: &mut self.nodes,
            grid2: &mut self.grid2,
            pv: PView::new(&mut self.particles, &self.grid),
            mats: &self.materials,
            stiff: &self.stiff,
            model: model_code(&self.materials),
            forcing: &self.forcing,
            node_data: &self.node_data,
            cfg: &self.cfg,
            mtol: self.mtol,
            dt,
            team,
            simd: self.simd,
            bands: &self.bands,
            dirty: &mut self.dirty,
            t_p2g: None,
            t_grid: None,
            dist: self.dist.as_mut(),
        };
        let r = match self.cfg.order {
            UpdateOrder::Usl => schemes::usl::<S>(&mut ph),
            UpdateOrder::Usf => schemes::usf::<S>(&mut ph),
            UpdateOrder::Musl => schemes::musl::<S>(&mut ph),
        };
        let (t_p2g, t_grid) = (ph.t_p2g, ph.t_grid);
        let r = match &mut self.dist {
            Some(d) => d.agree(r, self.counters.steps + 1)?,
            None => r,
        };
        let mut out = r.map_err(|f| self.fault(f))?;
        if evolve {
            // h and A follow the step's area change and cracks (src/mpm/ice_state.rs)
            let (a, w) = &self.ice_before;
            super::ice_state::after_step(&mut self.particles, &self.materials, a, w);
        }
        let t3 = std::time::Instant::now();
        let t_p2g = t_p2g.unwrap_or(t1);
        let t_grid = t_grid.unwrap_or(t_p2g);
        let c = &mut self.counters;
        c.sort_seconds += (t1 - t0).as_secs_f64();
        c.p2g_seconds += (t_p2g - t1).as_secs_f64();
        c.grid_seconds += (t_grid - t_p2g).as_secs_f64();
        c.g2p_seconds += (t3 - t_grid).as_secs_f64();
        let n_local = self.particles.len();
        let n = self.dist.as_ref().map_or(n_local, |d| d.global_len());
        self.time += dt;
        c.steps += 1;
        c.particle_steps += n as u64;
        c.dt_min = c.dt_min.min(dt);
        c.dt_max = c.dt_max.max(dt);
        c.dt_sum += dt;
        if out.n_out > 0 {
            let removed = self.counters.removed;
            self.remove_outside();
            out.moved = true;
            if let Some(d) = &mut self.dist {
                // every rank removes its own; the totals of the exchanges' checks follow
                let before = d.global_len();
                d.recount(&self.particles);
                self.counters.removed = removed + before - d.global_len();
            }
            let left = self
                .dist
                .as_ref()
                .map_or(self.particles.len(), |d| d.global_len());
            if left == 0 {
                return Err(MpmError::Setup(format!(
                    "every material point has left the grid by step {}",
                    self.counters.steps
                )));
            }
        }
        self.vmax = out.vmax.sqrt();
        if out.moved {
            self.needs_sort = true;
        }
        if let Some(d) = &mut self.dist
            && self
                .counters
                .steps
                .is_multiple_of(super::dist::BALANCE_EVERY)
        {
            // the next step checks the slabs' balance
            d.balance_due = true;
        }
        if self.parallel {
            self.parallel_steps += 1;
        }
        self.choose_threads((t3 - t1).as_secs_f64(), n_local);
        Ok(())
    }

    /// Automatic threads: the next step runs serially or on the team. A serial step that took more
    /// than [`AUTO_PARALLEL_SECONDS`](super::solver::AUTO_PARALLEL_SECONDS), [`AUTO_SLOW_STEPS`] times in a row, moves the run to the
    /// team (which then re-measures with one serial step every [`AUTO_PROBE_EVERY`]); from
    /// [`AUTO_PARALLEL_POINTS`] points on, always the team. The per-point cost differs by more
    /// than ten times between an elastic point and a point whose cracks are being returned, and
    /// changes as leads form, so a point count alone would choose wrongly (calc 2: 3200 points,
    /// 1.6x faster on 2 threads once the ice has failed; calc 1: 800 points, 1.9x slower).
    /// Results do not depend on the choice.
    pub(crate) fn choose_threads(&mut self, step_seconds: f64, n: usize) {
        if !self.auto_threads || self.team.is_none() {
            return;
        }
        if n >= AUTO_PARALLEL_POINTS {
            self.parallel = true;
        } else if self.parallel {
            self.probe_in = self.probe_in.saturating_sub(1);
            if self.probe_in == 0 {
                self.parallel = false; // one serial step to measure
            }
        } else {
            // a run of slow serial steps, so that one slow step (a page fault, the machine busy
            // elsewhere) does not switch
            self.slow_steps = if step_seconds > AUTO_PARALLEL_SECONDS {
                self.slow_steps + 1
            } else {
                0
            };
            if self.slow_steps >= AUTO_SLOW_STEPS {
                self.parallel = true;
                self.slow_steps = 0;
                self.probe_in = AUTO_PROBE_EVERY;
            }
        }
    }

    /// The solver state beyond the particles (for checkpoints): what a resumed model needs to
    /// continue bitwise identically (time, counters, CFL speed, mass guard, sort order/bands).
    pub fn solver_state(&self) -> SolverState {
        SolverState {
            time: self.time,
            counters: self.counters,
            vmax: self.vmax,
            mtol: self.mtol,
            needs_sort: self.needs_sort,
            band_rows: self.bands.band_rows,
            bands: self.bands.starts.clone(),
        }
    }

    /// Replaces the points and the solver state by a checkpoint's (see [`Mpm::solver_state`]).
    /// The model must have been built from the same scene (same grid and bands).
    pub fn restore(&mut self, mut particles: Particles, st: SolverState) -> Result<(), MpmError> {
        let (band_rows, nb) = (self.bands.band_rows, self.bands.count());
        if st.band_rows != band_rows || st.bands.len() != nb + 1 {
            return Err(MpmError::Setup(format!(
                "checkpoint bands ({} of {} rows) do not match the scene's ({nb} of {band_rows} rows)",
                st.bands.len().saturating_sub(1),
                st.band_rows,
            )));
        }
        let n = particles.len();
        if n == 0 || st.bands.last() != Some(&n) || st.bands.windows(2).any(|w| w[0] > w[1]) {
            return Err(MpmError::Setup(
                "checkpoint bands are inconsistent with its points".into(),
            ));
        }
        check_points(&self.grid, &self.materials, &particles, self.cfg.shape)
            .map_err(|e| MpmError::Setup(format!("checkpoint: {e}")))?;
        if self.cfg.order == UpdateOrder::Musl {
            particles.gvx.resize(n, 0.0);
            particles.gvy.resize(n, 0.0);
        }
        self.particles = particles;
        self.time = st.time;
        self.counters = st.counters;
        self.vmax = st.vmax;
        self.mtol = st.mtol;
        // the bands are the checkpoint's, but the next step sorts by the points themselves (which
        // reorders nothing when they are in their bands: a resumed run is bit for bit the same)
        self.needs_sort = true;
        self.gimp_widths = gimp_widths(&self.grid, &self.particles);
        let (b, g, p) = (&mut self.bands, &self.grid, &self.particles);
        with_shape!(
            self.cfg.shape,
            self.gimp_widths,
            restore_bands(b, st.bands, g, p)
        );
        Ok(())
    }

    fn remove_outside(&mut self) {
        let p = &self.particles;
        self.keep.clear();
        self.keep
            .extend((0..p.len()).map(|k| self.grid.contains(p.x[k], p.y[k])));
        let before = p.len();
        self.particles.retain(&self.keep);
        self.counters.removed += before - self.particles.len();
        // the bands lose their removed points (the order is kept); the next step sorts
        self.bands.remove(&self.keep);
        self.needs_sort = true;
    }

    pub(crate) fn fault(&self, out: BandOut) -> MpmError {
        let (p, f) = out.err.expect("fault without error");
        let id = self.particles.id[p];
        let step = self.counters.steps + 1;
        let time = self.time;
        match f {
            Fault::NonFinite(quantity) => MpmError::NonFinite {
                id,
                quantity,
                step,
                time,
            },
            Fault::Material(source) => MpmError::Material {
                id,
                step,
                time,
                source,
            },
            Fault::Left => MpmError::LeftGrid {
                id,
                x: self.particles.x[p],
                y: self.particles.y[p],
                step,
                time,
                gx0: self.grid.x0,
                gx1: self.grid.x1(),
                gy0: self.grid.y0,
                gy1: self.grid.y1(),
            },
        }
    }
}

/// [`Bands::restore`] for shape `S`.
fn restore_bands<S: Shape>(b: &mut Bands, starts: Vec<usize>, g: &Grid, p: &Particles) {
    b.restore::<S>(starts, g, p);
}

/// [`Mpm::sort`] for shape `S`.
fn sort_s<S: Shape>(m: &mut Mpm) -> Result<(), MpmError> {
    m.sort::<S>()
}

/// A step of shape `S` of `m` (`with_shape!`'s form of [`Mpm::step_s`]).
fn step_s<S: Shape>(m: &mut Mpm, dt: f64) -> Result<(), MpmError> {
    m.step_s::<S>(dt)
}
