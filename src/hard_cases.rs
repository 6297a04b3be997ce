//! Hard cases (`seaice validate --hard`, report `validation/hard-cases/report.md`): runs at the edges
//! of what the scenes allow, each checked for
//! - no NaN / Inf and no other step failure (the solver checks every point every step);
//! - `F <= F_TOL` at every point ([`crate::driver::point_f`]: live cracks and, while a point can take
//!   another crack, every admissible new direction), checked every [`CHECK_EVERY`] steps and at the end;
//! - bounded energy: kinetic + elastic energy `E(t)` never above [`ENERGY_RATIO_MAX`] times the work
//!   `W(t) = int sum_p t_a . v_p A_p dt` the wind has done on the ice so far (trapezoidal in time):
//!   the water drag, the decohesion and the free-slip shores only take energy out, so `E <= W`
//!   holds for the continuum; a larger ratio means the discretisation created energy. The report also
//!   gives, for scale, the static estimate `B = 10 (E_k^fd + E_el^1D)`: `E_k^fd = M |v_fd|^2 / 2` (the
//!   whole ice mass at the free-drift speed `|v_fd| = |t_a| / (c_w rho_w)` of the strongest wind) and
//!   `E_el^1D = W |t_a|^2 L^3 / (6 E' h)` (the 1D static column `sigma = (|t_a| / h)(y - L)`, ice width
//!   `W`, length `L`, `E' = E/(1-nu^2)`). Failed ice can exceed `B` legitimately: it locks in residual
//!   stress (confined compression up to `fc^2 / tau_nf` is admissible), paid for by the wind's work.
//!
//!
//! Beyond these common checks a case can demand more ([`Expect`]): the wind reversal must close the
//! leads it opened, and `wind-20-printed` is a *model finding*: with the seed's printed flow rule the
//! energy must be seen to grow beyond the wind's work (cohesive leads opening against compression
//! beyond `f'_c`, see src/material/decohesive.rs), while the same scene with `flow = "dissipative"`
//! (`wind-20`) passes the common checks.
//!
//! The scenes are the shipped ones with `--set` overrides (listed in the report and written as
//! `validation/hard-cases/*.toml` scene files); the reduced set (`reduced = true`, the tests) uses
//! coarser cells, a smaller domain or a shorter time.

use crate::driver::point_f;
use crate::mpm::leads::lead_stats;
use crate::mpm::run::build;
use crate::mpm::{Mpm, WaterDrag};
use crate::output::{ensure_dir, write_atomic};
use crate::scene::{CALC2_SCENE, DEFAULT_SCENE, Scene, load_scene_text};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Largest failure-function value accepted at a point (-).
pub const F_TOL: f64 = 1e-6;
/// Largest accepted ratio of kinetic + elastic energy to the wind's work so far (-): the water
/// drag, the decohesion and the free-slip shores only take energy out, so the ratio cannot exceed 1
/// but for the time discretisation of the work (10% slack).
pub const ENERGY_RATIO_MAX: f64 = 1.1;
/// Steps between two checks of F over all points.
pub const CHECK_EVERY: u64 = 100;

/// What a case must show beyond the common checks.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Expect {
    /// The common checks only.
    Stable,
    /// The common checks, and the leads close after the wind reversal: their open-water area at
    /// the end is at most [`CLOSED_FRACTION`] of that at the reversal (and that is > 0).
    LeadsClose,
    /// A model finding, not a stability check: the seed's printed flow rule creates energy here
    /// (`E/W > ENERGY_RATIO_MAX`); the case passes when it reproduces that and stays finite or
    /// stops with a clean error (the same scene with `flow = "dissipative"` is a stability case).
    EnergyCreated,
}

/// Largest ratio of the leads' open water at the end to that at the reversal for
/// [`Expect::LeadsClose`] (-).
pub const CLOSED_FRACTION: f64 = 0.5;

/// One hard case: a base scene and overrides.
#[derive(Clone, Debug)]
pub struct HardCase {
    pub name: &'static str,
    pub what: &'static str,
    /// `"calc1"` or `"calc2"`.
    pub base: &'static str,
    pub sets: Vec<String>,
    pub expect: Expect,
}

/// What a case showed.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub name: String,
    pub what: String,
    pub sets: Vec<String>,
    pub particles: usize,
    pub cell: f64,
    pub steps: u64,
    pub simulated: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    /// Step failure (NaN, left the grid, ...), if any.
    pub failure: Option<String>,
    pub max_f: f64,
    /// Largest kinetic + elastic energy over the run (J), and the bound (J).
    pub max_energy: f64,
    /// Work done on the ice by the wind up to the time of the largest energy (J).
    pub work_at_max_energy: f64,
    /// Largest ratio (E_k + E_el) / W_wind over the run (-): above 1, energy was created.
    pub max_energy_ratio: f64,
    /// Wind work over the whole run (J).
    pub wind_work: f64,
    /// Time (s) of the largest energy, its kinetic part (J) and the largest point speed (m/s)
    /// seen over the run.
    pub max_energy_time: f64,
    pub max_energy_kinetic: f64,
    pub peak_speed: f64,
    /// Free-drift speed of the strongest wind (m/s).
    pub free_drift: f64,
    pub energy_bound: f64,
    pub final_kinetic: f64,
    pub final_elastic: f64,
    pub max_speed: f64,
    pub failed_points: usize,
    pub max_un: f64,
    pub max_abs_ut: f64,
    pub open_water_area: f64,
    /// Open-water area of the leads (m2) at the wind reversal, if the case has one.
    pub open_water_at_reversal: Option<f64>,
    pub removed: usize,
    pub wall: f64,
    pub expect: Expect,
}

impl CaseResult {
    /// The common checks: no step failure, `F <= F_TOL`, finite energy below
    /// `ENERGY_RATIO_MAX` times the wind's work.
    pub fn stable(&self) -> bool {
        self.failure.is_none()
            && self.max_f <= F_TOL
            && self.max_energy.is_finite()
            && self.max_energy_ratio <= ENERGY_RATIO_MAX
    }

    /// Did the leads close after the reversal ([`Expect::LeadsClose`])?
    pub fn leads_closed(&self) -> bool {
        matches!(self.open_water_at_reversal, Some(a) if a > 0.0
            && self.open_water_area <= CLOSED_FRACTION * a)
    }

    /// `pass`, `FAIL`, or for a model finding `finding` (reproduced) / `FAIL`.
    pub fn verdict(&self) -> &'static str {
        match (self.ok(), self.expect) {
            (true, Expect::EnergyCreated) => "finding",
            (true, _) => "pass",
            (false, _) => "FAIL",
        }
    }

    /// The case showed what it must ([`Expect`]).
    pub fn ok(&self) -> bool {
        match self.expect {
            Expect::Stable => self.stable(),
            Expect::LeadsClose => self.stable() && self.leads_closed(),
            Expect::EnergyCreated => {
                self.max_energy_ratio > ENERGY_RATIO_MAX
                    && self.max_f <= F_TOL
                    && self.failure.as_deref().is_none_or(|f| f.contains("step"))
            }
        }
    }
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// The cases; `reduced` for the test suite.
pub fn cases(reduced: bool) -> Vec<HardCase> {
    let day = 86400.0;
    let (cell2, end2) = if reduced {
        ("grid.cell=2500", day)
    } else {
        ("grid.cell=1250", 3.0 * day)
    };
    let end = format!("time.end={end2}");
    let times = format!("output.times=[{end2}]");
    let dissipative = "ice.0.material={preset=\"table3\", flow=\"dissipative\"}";
    // 20 m/s on calc 2, the grid twice as wide: the ice spreads out by 25 km
    let wind20: Vec<String> = vec![
        cell2.into(),
        end.clone(),
        times.clone(),
        "forcing.wind.velocity=[0.0, -20.0]".into(),
        "grid.width=100000.0".into(),
    ];
    vec![
        HardCase {
            name: "wind-20",
            what: "calc 2 with a 20 m/s wind (3.3 times the seed's), the dissipative flow rule \
                   (`flow = \"dissipative\"`) and a grid twice as wide (the ice spreads out by 25 km)",
            base: "calc2",
            sets: [wind20.clone(), vec![dissipative.into()]].concat(),
            expect: Expect::Stable,
        },
        HardCase {
            name: "wind-20-printed",
            what: "wind-20 with the seed's printed flow rule (model finding: cohesive leads open \
                   against compression beyond f'_c and create energy)",
            base: "calc2",
            sets: wind20,
            expect: Expect::EnergyCreated,
        },
        HardCase {
            name: "wind-reversal",
            what: "calc 2 with the wind first offshore, (0, +5.98) m/s, pulling the ice off the bottom \
                   shore, then reversed half-way (seed: after 1.5 days) to the seed's onshore wind, so \
                   that the leads close",
            base: "calc2",
            sets: vec![
                cell2.into(),
                end.clone(),
                times.clone(),
                "forcing.wind.velocity=[0.0, 5.98]".into(),
                format!("forcing.wind.reverse_at={}", end2 / 2.0),
            ],
            expect: Expect::LeadsClose,
        },
        HardCase {
            name: "wind-reversal-seed",
            what: "calc 2 with the seed's onshore wind reversed half-way: the reversed wind pulls the \
                   ice off the shore, the leads open further (no closing expected)",
            base: "calc2",
            sets: vec![
                cell2.into(),
                end.clone(),
                times.clone(),
                format!("forcing.wind.reverse_at={}", end2 / 2.0),
            ],
            expect: Expect::Stable,
        },
        HardCase {
            name: "thirty-days",
            what: "calc 1 (intact ice) for 30 days",
            base: "calc1",
            sets: vec![
                if reduced {
                    "grid.cell=5000".into()
                } else {
                    "grid.cell=2500".into()
                },
                format!("time.end={}", 30.0 * day),
                format!("output.times=[{}]", 30.0 * day),
            ],
            expect: Expect::Stable,
        },
        HardCase {
            name: "cfl-0.9",
            what: "calc 2 with the CFL factor 0.9",
            base: "calc2",
            sets: vec![cell2.into(), end.clone(), times.clone(), "time.cfl=0.9".into()],
            expect: Expect::Stable,
        },
        HardCase {
            name: "lone-point-tiny-mass",
            what: "calc 2 plus a lone point (a quarter-cell region at 4 points per cell: one point, as GIMP needs) in its own cell in open water and a 1 cm thick strip \
                   along the free top edge (nodes with tiny mass)",
            base: "calc2",
            sets: vec![
                cell2.into(),
                end.clone(),
                times.clone(),
                if reduced {
                    "ice.1={x0=35000.0, x1=36250.0, y0=60000.0, y1=61250.0, material=\"table3\", thickness=2.0, density=917.0, points_per_cell=4}".into()
                } else {
                    "ice.1={x0=35000.0, x1=35625.0, y0=60000.0, y1=60625.0, material=\"table3\", thickness=2.0, density=917.0, points_per_cell=4}".into()
                },
                "ice.2={x0=0.0, x1=25000.0, y0=50000.0, y1=52500.0, material=\"table3\", thickness=0.01, density=917.0, points_per_cell=4}".into(),
            ],
            expect: Expect::Stable,
        },
        HardCase {
            name: "cells-0.3125km",
            what: "calc 2 physics on 0.3125 km cells",
            base: "calc2",
            sets: if reduced {
                s(&[
                    "grid.cell=312.5",
                    "grid.width=10000.0",
                    "grid.height=15000.0",
                    "ice.0.x1=5000.0",
                    "ice.0.y1=10000.0",
                    "time.end=21600.0",
                    "output.times=[21600.0]",
                ])
            } else {
                s(&[
                    "grid.cell=312.5",
                    "time.end=21600.0",
                    "output.times=[21600.0]",
                ])
            },
            expect: Expect::Stable,
        },
        HardCase {
            name: "both-shores",
            what: "calc 2 pushed hard into the lower-left corner: 20 m/s wind toward it, the \
                   dissipative flow rule",
            base: "calc2",
            sets: vec![
                cell2.into(),
                end.clone(),
                times.clone(),
                "forcing.wind.velocity=[-14.142135623730951, -14.142135623730951]".into(),
                dissipative.into(),
            ],
            expect: Expect::Stable,
        },
        HardCase {
            name: "leads-45deg",
            what: "calc 1 (intact ice) with pre-existing open leads at 45 degrees, 10 km apart",
            base: "calc1",
            sets: vec![
                if reduced {
                    "grid.cell=2500".into()
                } else {
                    "grid.cell=1250".into()
                },
                end,
                times,
                "lead=[{region=[0.0, 25000.0, 0.0, 50000.0], normal_deg=45.0, spacing=10000.0}]"
                    .into(),
            ],
            expect: Expect::Stable,
        },
    ]
}

/// Free-drift speed `|t_a| / (c_w rho_w)` of the strongest wind of the scene (m/s).
pub fn free_drift(scene: &Scene) -> f64 {
    let mut ta = scene.forcing.wind_stress[0].hypot(scene.forcing.wind_stress[1]);
    for (_, w) in &scene.wind_schedule {
        ta = ta.max(w[0].hypot(w[1]));
    }
    match scene.forcing.water {
        Some(WaterDrag::Linear { k }) => ta / k,
        Some(WaterDrag::Quadratic { k, .. }) => (ta / k).sqrt(),
        None => f64::INFINITY,
    }
}

/// The energy bound of a scene (J): see the module documentation.
pub fn energy_bound(scene: &Scene) -> f64 {
    let mut ta = scene.forcing.wind_stress[0].hypot(scene.forcing.wind_stress[1]);
    for (_, w) in &scene.wind_schedule {
        ta = ta.max(w[0].hypot(w[1]));
    }
    let m: f64 = scene.particles.mass.iter().sum();
    let vfd = free_drift(scene);
    let ek = 0.5 * m * vfd * vfd;
    let r = scene.regions[0];
    let (w, l) = (r[1] - r[0], r[3] - r[2]);
    let el = scene.materials[0].elastic();
    let e = el.e / (1.0 - el.nu * el.nu);
    let h = scene.particles.thick[0];
    let eel = w * ta * ta * l.powi(3) / (6.0 * e * h);
    10.0 * (ek + eel)
}

/// Power of the wind on the ice `sum_p t_a . v_p A_p` (W).
fn wind_power(m: &Mpm) -> f64 {
    let [tx, ty] = m.forcing.wind_stress;
    let p = &m.particles;
    (0..p.len())
        .map(|k| (tx * p.vx[k] + ty * p.vy[k]) * p.area[k])
        .sum()
}

fn max_f(m: &Mpm) -> f64 {
    let p = &m.particles;
    (0..p.len())
        .map(|k| point_f(&m.materials[p.mat[k] as usize], &p.state(k)))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Runs one case.
pub fn run_case(case: &HardCase) -> Result<CaseResult, crate::SpecError> {
    let t0 = Instant::now();
    let (text, file) = match case.base {
        "calc1" => (DEFAULT_SCENE, "mpm/schulkes-calc1.toml"),
        _ => (CALC2_SCENE, "mpm/schulkes-calc2.toml"),
    };
    let scene = load_scene_text(text, Path::new(file), &case.sets)?;
    let bound = energy_bound(&scene);
    let mut r = CaseResult {
        name: case.name.into(),
        what: case.what.into(),
        sets: case.sets.clone(),
        particles: scene.particles.len(),
        cell: scene.grid.dx,
        steps: 0,
        simulated: 0.0,
        dt_min: 0.0,
        dt_max: 0.0,
        failure: None,
        max_f: f64::NEG_INFINITY,
        max_energy: 0.0,
        work_at_max_energy: 0.0,
        max_energy_ratio: 0.0,
        wind_work: 0.0,
        max_energy_time: 0.0,
        max_energy_kinetic: 0.0,
        peak_speed: 0.0,
        free_drift: free_drift(&scene),
        energy_bound: bound,
        final_kinetic: 0.0,
        final_elastic: 0.0,
        max_speed: 0.0,
        failed_points: 0,
        max_un: 0.0,
        max_abs_ut: 0.0,
        open_water_area: 0.0,
        open_water_at_reversal: None,
        removed: 0,
        wall: 0.0,
        expect: case.expect,
    };
    let mut m = match build(&scene, Some(1)) {
        Ok(m) => m,
        Err(e) => {
            r.failure = Some(e.to_string());
            return Ok(r);
        }
    };
    let switch = scene.wind_schedule.first().map(|e| e.0);
    let end = scene.end;
    // the steps one after another, the points unchanged between them (fused where they can be)
    let mut st = m.stepper();
    while st.time < end {
        let mut target = end;
        if let Some(ts) = switch
            && ts > st.time
        {
            target = ts;
        }
        let rem = target - st.time;
        let mut dt = st.stable_dt();
        let lands = dt >= rem;
        if lands {
            dt = rem;
        }
        let p0 = wind_power(&st);
        if let Err(e) = st.step(dt) {
            r.failure = Some(e.to_string());
            break;
        }
        if lands {
            st.set_time(target);
            if Some(target) == switch {
                st.forcing_mut().wind_stress = scene.wind_schedule[0].1;
                r.open_water_at_reversal = Some(lead_stats(&st.particles, st.time).open_water_area);
            }
        }
        // trapezoidal wind work (the wind acting over the step, before any change of it)
        let p1 = wind_power(&st);
        r.wind_work += 0.5 * (p0 + p1) * dt;
        let ek = st.kinetic_energy();
        let en = ek + st.elastic_energy();
        if !en.is_finite() {
            r.max_energy = f64::INFINITY;
            r.max_energy_ratio = f64::INFINITY;
        } else {
            if en > r.max_energy {
                r.max_energy = en;
                r.max_energy_time = st.time;
                r.max_energy_kinetic = ek;
                r.work_at_max_energy = r.wind_work;
            }
            if r.wind_work > 0.0 {
                r.max_energy_ratio = r.max_energy_ratio.max(en / r.wind_work);
            }
        }
        r.peak_speed = r.peak_speed.max(st.max_speed());
        if st.counters.steps % CHECK_EVERY == 0 {
            r.max_f = r.max_f.max(max_f(&st));
        }
    }
    r.max_f = r.max_f.max(max_f(&m));
    let ls = lead_stats(&m.particles, m.time);
    r.steps = m.counters.steps;
    r.simulated = m.time;
    r.dt_min = m.counters.dt_min;
    r.dt_max = m.counters.dt_max;
    r.final_kinetic = m.kinetic_energy();
    r.final_elastic = m.elastic_energy();
    r.max_speed = m.max_speed();
    r.failed_points = ls.failed_points;
    r.max_un = ls.max_un;
    r.max_abs_ut = ls.max_abs_ut;
    r.open_water_area = ls.open_water_area;
    r.removed = m.counters.removed;
    r.wall = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// Options of the study.
#[derive(Clone, Debug)]
pub struct HardOptions {
    pub reduced: bool,
    /// Where report.md and the case scenes go (None: write nothing).
    pub out_dir: Option<PathBuf>,
    pub verbose: bool,
}

/// Runs every case and writes the report.
pub fn hard_cases(opts: &HardOptions) -> anyhow::Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    for c in cases(opts.reduced) {
        let r = run_case(&c)?;
        if opts.verbose {
            println!(
                "[{}] {}: {} steps, max F {:.3e}, max energy {:.3e} J, max E/W_wind {:.3}, {:.1} s",
                r.verdict(),
                r.name,
                r.steps,
                r.max_f,
                r.max_energy,
                r.max_energy_ratio,
                r.wall
            );
        }
        out.push(r);
    }
    if let Some(dir) = &opts.out_dir {
        ensure_dir(dir)?;
        for (c, r) in cases(opts.reduced).iter().zip(&out) {
            write_atomic(
                &dir.join(format!("{}.toml", r.name)),
                case_scene(c)?.as_bytes(),
            )?;
        }
        write_atomic(
            &dir.join("report.md"),
            report(&out, opts.reduced).as_bytes(),
        )?;
    }
    Ok(out)
}

/// The scene file of a case: the base scene with the overrides applied, as TOML (runnable with
/// `seaice run FILE`).
pub fn case_scene(c: &HardCase) -> anyhow::Result<String> {
    let (text, base) = match c.base {
        "calc1" => (DEFAULT_SCENE, "schulkes-calc1.toml"),
        _ => (CALC2_SCENE, "schulkes-calc2.toml"),
    };
    let mut root = toml::Value::Table(toml::from_str::<toml::Table>(text)?);
    for o in &c.sets {
        let (k, v) = o.split_once('=').unwrap_or((o, ""));
        crate::scene::apply_override(&mut root, k.trim(), v.trim(), base)?;
    }
    if let toml::Value::Table(t) = &mut root {
        t.insert(
            "name".into(),
            toml::Value::String(format!("hard-{}", c.name)),
        );
    }
    let mut out = format!(
        "# Hard case `{}`: {}.\n# Generated by `seaice validate --hard` from mpm/{base} with: {}\n\n",
        c.name,
        c.what,
        c.sets.join("; ")
    );
    out.push_str(&toml::to_string_pretty(&root)?);
    Ok(out)
}

fn report(rs: &[CaseResult], reduced: bool) -> String {
    let mut md = String::new();
    md.push_str(&format!(
        "# Hard cases{}\n\nGenerated by `seaice validate --hard{}`. Each case must run to its end with no \
         NaN/Inf or other step failure, keep `F <= {F_TOL:e}` at every point (checked every {CHECK_EVERY} \
         steps and at the end, with `driver::point_f`), and keep the kinetic + elastic energy E at most \
         {ENERGY_RATIO_MAX} times the work W the wind has done so far (drag, decohesion and free-slip \
         shores only remove energy, so E <= W; see src/hard_cases.rs). `wind-reversal` must also show the \
         leads closing (open water at the end at most {CLOSED_FRACTION} of that at the reversal). \
         `wind-20-printed` is a model finding, not a stability case: with the seed's printed flow rule \
         the energy must be seen to grow beyond W (result `finding`), which the same scene with \
         `flow = \"dissipative\"` (`wind-20`) does not. `B` is a static estimate for scale: \
         10 (M v_fd^2 / 2 + W_ice t_a^2 L^3 / (6 E' h)). Scene files: `*.toml` here.\n\n",
        if reduced { " (reduced set)" } else { "" },
        if reduced { " --quick" } else { "" }
    ));
    md.push_str("| case | result | points | cell (m) | steps | dt min..max (s) | simulated (d) | max F | max E (J) | W at max E (J) | max E/W | B (J) | W total (J) | final E_k (J) | final E_el (J) | peak speed / v_fd | failed points | max u_n (m) | max abs u_t (m) | open water (km2) | wall (s) |\n");
    md.push_str(
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rs {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2}..{:.2} | {:.3} | {:.2e} | {:.3e} | {:.3e} | {:.3} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.2} | {} | {:.3e} | {:.3e} | {:.4} | {:.1} |\n",
            r.name,
            r.verdict(),
            r.particles,
            r.cell,
            r.steps,
            r.dt_min,
            r.dt_max,
            r.simulated / 86400.0,
            r.max_f,
            r.max_energy,
            r.work_at_max_energy,
            r.max_energy_ratio,
            r.energy_bound,
            r.wind_work,
            r.final_kinetic,
            r.final_elastic,
            r.peak_speed / r.free_drift,
            r.failed_points,
            r.max_un,
            r.max_abs_ut,
            r.open_water_area * 1e-6,
            r.wall
        ));
    }
    md.push_str("\n## Cases\n\n");
    for r in rs {
        md.push_str(&format!(
            "- **{}**: {}. Overrides: `{}`. Largest energy {:.3e} J at t = {:.0} s ({:.0}% kinetic); \
             peak point speed {:.3e} m/s against the free-drift speed {:.3e} m/s ({:.2} times).",
            r.name,
            r.what,
            r.sets.join("`, `"),
            r.max_energy,
            r.max_energy_time,
            100.0 * r.max_energy_kinetic / r.max_energy.max(1e-300),
            r.peak_speed,
            r.free_drift,
            r.peak_speed / r.free_drift
        ));
        if let Some(f) = &r.failure {
            md.push_str(&format!(" Step failure: {f}."));
        }
        if r.expect == Expect::EnergyCreated {
            md.push_str(&format!(
                " Model finding (expected): E/W reached {:.3e}, {}.",
                r.max_energy_ratio,
                if r.ok() {
                    "the printed flow rule creates energy as predicted (module doc of src/material/decohesive.rs)"
                } else {
                    "NOT reproduced"
                }
            ));
        }
        if let Some(a) = r.open_water_at_reversal {
            md.push_str(&format!(
                " Open water of the leads at the reversal {:.4} km2, at the end {:.4} km2 ({}).",
                a * 1e-6,
                r.open_water_area * 1e-6,
                if r.leads_closed() {
                    format!(
                        "the leads closed to {:.0}% of their opening",
                        100.0 * r.open_water_area / a
                    )
                } else if r.open_water_area < a {
                    format!(
                        "the leads closed only to {:.0}% of their opening",
                        100.0 * r.open_water_area / a
                    )
                } else {
                    "the leads did not close".to_string()
                }
            ));
        }
        md.push('\n');
    }
    md
}
