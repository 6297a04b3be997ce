//! Scene input, in two layers: [`spec`]'s `*Spec` structs only parse (serde, unknown keys are
//! errors); [`Scene::from_spec`] validates them into typed objects (grid, points, materials,
//! forcing, solver and output settings). [`load`] reads scene text and files and applies the
//! `--set` overrides; [`output`] holds the output settings and snapshot names. Every key, its unit
//! and default is listed in `mpm/README.md`. Errors name the file, the key, the value and what is
//! allowed ([`SpecError`]).

pub mod load;
pub mod output;
pub mod spec;

pub use load::{apply_override, load_scene, load_scene_text};
use output::snapshot_tag_decimals;
pub use output::{MAX_TAG_DECIMALS, OutputConfig, snapshot_tag};
pub use spec::*;

use crate::error::{SpecError, at_most, finite, non_negative, positive};
use crate::field::{ScalarField, VectorField};
use crate::material::{Material, resolve_material};
use crate::mpm::forcing::{Forcing, WaterDrag};
use crate::mpm::forcing_fields::{VelocitySource, WindFile};
use crate::mpm::grid::{Boundary, Grid, Sides};
use crate::mpm::particles::{NewPoint, Particles};
use crate::mpm::shape::ShapeKind;
use crate::mpm::solver::{ExitPolicy, IceStateMode, SolverConfig, StressWeight, UpdateOrder};
use std::path::{Path, PathBuf};

/// The embedded default scene (`seaice run` with no scene): the seed's calculation 1.
pub const DEFAULT_SCENE: &str = include_str!("../../mpm/schulkes-calc1.toml");
/// Its name in messages.
pub const DEFAULT_SCENE_NAME: &str = "<embedded mpm/schulkes-calc1.toml>";
/// The seed's calculation 2 (leads) with the regularisation length of its points (625 m), embedded:
/// the base of the hard cases and of the checkpoint tests.
pub const CALC2_SCENE: &str = include_str!("../../mpm/schulkes-calc2.toml");
/// Its name in messages.
pub const CALC2_SCENE_NAME: &str = "<embedded mpm/schulkes-calc2.toml>";
/// The main job: calc 2 with L = 5 km, the variant in which the seed's principal lead opens and
/// shears (validation/calc2.md), embedded: what `seaice run` and `cargo run --release` run with no
/// scene.
pub const MAIN_SCENE: &str = include_str!("../../mpm/schulkes-calc2-L5km.toml");
/// Its name in messages.
pub const MAIN_SCENE_NAME: &str = "<embedded mpm/schulkes-calc2-L5km.toml>";

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub file: String,
    pub grid: Grid,
    pub particles: Particles,
    pub materials: Vec<Material>,
    /// Density (kg/m3) paired with each entry of `materials`.
    pub densities: Vec<f64>,
    pub forcing: Forcing,
    pub solver: SolverConfig,
    /// End time (s).
    pub end: f64,
    pub output: OutputConfig,
    /// Ice regions as given (m): `(x0, x1, y0, y1)`.
    pub regions: Vec<[f64; 4]>,
    /// Changes of the wind: from time `t` (s) on, the wind stress is the paired value (N/m2);
    /// before the first, `forcing.wind_stress`. Empty: constant wind (costs nothing).
    pub wind_schedule: Vec<(f64, [f64; 2])>,
    /// Wind spin-up time (s), 0 = none: the wind speed is scaled by `min(1, t/ramp)`.
    pub wind_ramp: f64,
    /// Date of simulated time 0 (`time.start`).
    pub start: crate::io::cf_time::Epoch,
    /// Inputs read from data files: land mask, forcing fields.
    pub files: crate::scene_files::SceneFiles,
    /// The kinetic energy may reach this multiple of the energy given to the ice (initial energy
    /// plus the work of the forcing; `solver.energy_limit`, [`crate::mpm::energy`]); 0 = no guard.
    pub energy_limit: f64,
    /// Notes on how the input was read (`output.times` past `time.end` dropped), one line each.
    pub notes: Vec<String>,
}

fn choose<T: Copy>(
    file: &str,
    key: &str,
    v: &Option<String>,
    default: T,
    parse: impl Fn(&str) -> Option<T>,
    names: &[&str],
) -> Result<T, SpecError> {
    match v {
        None => Ok(default),
        Some(s) => parse(s).ok_or_else(|| {
            SpecError::value(file, key, format!("{s:?}"), format!("one of {names:?}"))
        }),
    }
}

/// Range of ice thickness accepted (m): from a film to far beyond any ridge (sea ice is 0.1-20 m).
pub const MIN_THICKNESS: f64 = 1e-6;
pub const MAX_THICKNESS: f64 = 1e4;

/// A whole count (f64) as an integer, or in exponent form when too large to read.
fn count(n: f64) -> String {
    if n < 1e12 {
        format!("{n:.0}")
    } else {
        format!("{n:.3e}")
    }
}

impl Scene {
    /// Validates a parsed scene.
    pub fn from_spec(s: &SceneSpec, file: &Path) -> Result<Scene, SpecError> {
        let f = file.display().to_string();
        let f = f.as_str();
        // grid
        let g = &s.grid;
        let dx = positive(f, "grid.cell", g.cell)?;
        let x0 = finite(f, "grid.x0", g.x0.unwrap_or(0.0))?;
        let y0 = finite(f, "grid.y0", g.y0.unwrap_or(0.0))?;
        let width = positive(f, "grid.width", g.width)?;
        let height = positive(f, "grid.height", g.height)?;
        if dx > width.min(height) {
            return Err(SpecError::value(
                f,
                "grid.cell",
                dx,
                format!(
                    "must not exceed the grid's width and height ({width:e} x {height:e} m): at least one cell each way"
                ),
            ));
        }
        let nx = (width / dx - 1e-9).ceil().max(1.0);
        let ny = (height / dx - 1e-9).ceil().max(1.0);
        if nx * ny > 5.0e7 {
            return Err(SpecError::value(
                f,
                "grid.cell",
                dx,
                format!(
                    "gives {} x {} cells; at most 5e7 cells are allowed",
                    count(nx),
                    count(ny)
                ),
            ));
        }
        let b = &g.boundary;
        let side = |k: &str, v: &Option<String>| {
            choose(
                f,
                &format!("grid.boundary.{k}"),
                v,
                Boundary::Open,
                Boundary::parse,
                Boundary::NAMES,
            )
        };
        let sides = Sides {
            left: side("left", &b.left)?,
            right: side("right", &b.right)?,
            bottom: side("bottom", &b.bottom)?,
            top: side("top", &b.top)?,
        };
        let grid = Grid {
            x0,
            y0,
            dx,
            nx: nx as usize,
            ny: ny as usize,
            sides,
        };
        let grid_extent = (grid.x1() - grid.x0).max(grid.y1() - grid.y0);
        let mut files = crate::scene_files::SceneFiles::default();
        if let Some(m) = &g.mask {
            files.mask = Some(crate::scene_files::load_mask(f, file, m, &grid)?);
        }

        // time
        let end = positive(f, "time.end", s.time.end)?;
        let cfl = s.time.cfl.unwrap_or(0.5);
        if !(cfl.is_finite() && cfl > 0.0 && cfl <= 1.0) {
            return Err(SpecError::value(f, "time.cfl", cfl, "must lie in (0, 1]"));
        }
        let dt_max = match s.time.dt_max {
            Some(v) => Some(positive(f, "time.dt_max", v)?),
            None => None,
        };
        let start = crate::io::cf_time::parse_date(
            s.time
                .start
                .as_deref()
                .unwrap_or(crate::io::cf_time::DEFAULT_START),
        )
        .map_err(|m| SpecError::value(f, "time.start", format!("{:?}", s.time.start), m))?;

        // solver
        let sv = &s.solver;
        let d = SolverConfig::default();
        let shape = choose(
            f,
            "solver.shape",
            &sv.shape,
            d.shape,
            ShapeKind::parse,
            ShapeKind::NAMES,
        )?;
        let order = choose(
            f,
            "solver.update",
            &sv.update,
            d.order,
            UpdateOrder::parse,
            UpdateOrder::NAMES,
        )?;
        let on_exit = choose(
            f,
            "solver.on_exit",
            &sv.on_exit,
            d.on_exit,
            |s| match s {
                "error" => Some(ExitPolicy::Error),
                "remove" => Some(ExitPolicy::Remove),
                _ => None,
            },
            &["error", "remove"],
        )?;
        let ice_state = choose(
            f,
            "solver.ice_state",
            &sv.ice_state,
            d.ice_state,
            IceStateMode::parse,
            IceStateMode::NAMES,
        )?;
        let stress_weight = choose(
            f,
            "forcing.stress_weight",
            &s.forcing.stress_weight,
            d.stress_weight,
            StressWeight::parse,
            StressWeight::NAMES,
        )?;
        let flip = sv.flip.unwrap_or(d.flip);
        if !(flip.is_finite() && (0.0..=1.0).contains(&flip)) {
            return Err(SpecError::value(
                f,
                "solver.flip",
                flip,
                "must lie in [0, 1]",
            ));
        }
        // default: 0.5 for linear, 0 for GIMP and the B-spline (see SolverConfig::mass_guard)
        let default_guard = if shape == ShapeKind::Linear {
            d.mass_guard
        } else {
            0.0
        };
        let mass_guard = non_negative(
            f,
            "solver.mass_guard",
            sv.mass_guard.unwrap_or(default_guard),
        )?;
        if mass_guard >= 1.0 {
            return Err(SpecError::value(
                f,
                "solver.mass_guard",
                mass_guard,
                "must lie in [0, 1) (fraction of the smallest point mass)",
            ));
        }
        let threads = sv.threads.unwrap_or(0);
        if !(0..=1024).contains(&threads) {
            return Err(SpecError::value(
                f,
                "solver.threads",
                threads,
                "0 (automatic) or a thread count 1..=1024",
            ));
        }
        let energy_limit = non_negative(
            f,
            "solver.energy_limit",
            sv.energy_limit.unwrap_or(crate::mpm::energy::DEFAULT_RATIO),
        )?;
        let solver = SolverConfig {
            shape,
            order,
            flip,
            cfl,
            dt_max,
            mass_guard,
            objective: sv.objective_rate.unwrap_or(true),
            threads: threads as usize,
            on_exit,
            ice_state,
            stress_weight,
        };
        // regions of one point per cell: (region, point mass) for the mass-guard check below
        let mut one_ppc: Vec<(usize, f64)> = Vec::new();

        // forcing
        let mut forcing = Forcing::NONE;
        let mut wind_schedule: Vec<(f64, [f64; 2])> = Vec::new();
        let mut wind_ramp = 0.0;
        if let Some(w) = &s.forcing.wind {
            let field = match &w.field {
                None => None,
                Some(x) => {
                    let other = [
                        ("velocity", w.velocity.is_some()),
                        ("file", w.file.is_some()),
                        ("schedule", w.schedule.is_some()),
                        ("reverse_at", w.reverse_at.is_some()),
                    ];
                    if let Some((k, _)) = other.iter().find(|o| o.1) {
                        return Err(SpecError::value(
                            f,
                            "forcing.wind.field",
                            x.to_string(),
                            format!(
                                "a wind field gives the wind in space and time: not together with forcing.wind.{k}"
                            ),
                        ));
                    }
                    Some(VectorField::from_toml(f, "forcing.wind.field", x)?)
                }
            };
            let v = match field {
                Some(VectorField::Uniform(v)) => v,
                _ => crate::scene_files::wind_velocity(f, w)?,
            };
            let rho_a = non_negative(f, "forcing.wind.air_density", w.air_density.unwrap_or(1.2))?;
            let c_a = non_negative(
                f,
                "forcing.wind.drag_coefficient",
                w.drag_coefficient.unwrap_or(0.0012),
            )?;
            let alpha = finite(
                f,
                "forcing.wind.turning_angle_deg",
                w.turning_angle_deg.unwrap_or(0.0),
            )?
            .to_radians();
            forcing.wind_stress = Forcing::wind_stress(c_a, rho_a, v, alpha);
            files.forcing.wind = crate::scene_files::wind_file_of(
                f,
                file,
                w,
                &grid,
                [end, start.0],
                [c_a, rho_a, alpha],
            )?;
            if let Some(vf) = field.filter(|v| !v.is_uniform()) {
                files.forcing.wind = Some(WindFile {
                    field: VelocitySource::Field(vf),
                    c_a,
                    rho_a,
                    alpha,
                });
            }
            if w.reverse_at.is_some() && w.schedule.is_some() {
                return Err(SpecError::value(
                    f,
                    "forcing.wind.reverse_at",
                    w.reverse_at.unwrap_or(0.0),
                    "give either reverse_at or schedule, not both",
                ));
            }
            if let Some(r) = w.ramp {
                wind_ramp = non_negative(f, "forcing.wind.ramp", r)?;
            }
            if let Some(t) = w.reverse_at {
                let t = positive(f, "forcing.wind.reverse_at", t)?;
                wind_schedule.push((t, Forcing::wind_stress(c_a, rho_a, [-v[0], -v[1]], alpha)));
            }
            if let Some(sch) = &w.schedule {
                let mut last = f64::NEG_INFINITY;
                for (i, e) in sch.iter().enumerate() {
                    let key = format!("forcing.wind.schedule[{i}]");
                    if !(e.iter().all(|x| x.is_finite()) && e[0] >= 0.0 && e[0] > last) {
                        return Err(SpecError::value(
                            f,
                            &key,
                            format!("{e:?}"),
                            "[t, vx, vy] (s, m/s, m/s), finite, t >= 0 and increasing",
                        ));
                    }
                    last = e[0];
                    wind_schedule
                        .push((e[0], Forcing::wind_stress(c_a, rho_a, [e[1], e[2]], alpha)));
                }
            }
        }
        if let Some(w) = &s.forcing.water {
            let rho_w = non_negative(f, "forcing.water.density", w.density.unwrap_or(1026.0))?;
            let c_w = non_negative(
                f,
                "forcing.water.drag_coefficient",
                w.drag_coefficient.unwrap_or(0.00536),
            )?;
            let turning = finite(
                f,
                "forcing.water.turning_angle_deg",
                w.turning_angle_deg.unwrap_or(0.0),
            )?
            .to_radians();
            let k = c_w * rho_w;
            forcing.water = Some(match w.law.as_deref().unwrap_or("linear") {
                "linear" => {
                    if turning != 0.0 {
                        return Err(SpecError::value(
                            f,
                            "forcing.water.turning_angle_deg",
                            w.turning_angle_deg.unwrap_or(0.0),
                            "must be 0 with law = \"linear\" (the turning angle applies to the quadratic law)",
                        ));
                    }
                    WaterDrag::Linear { k }
                }
                "quadratic" => WaterDrag::Quadratic { k, turning },
                other => {
                    return Err(SpecError::value(
                        f,
                        "forcing.water.law",
                        format!("{other:?}"),
                        "\"linear\" or \"quadratic\"",
                    ));
                }
            });
            let current = match &w.current {
                Some(c) => Some(VectorField::from_toml(f, "forcing.water.current", c)?),
                None => None,
            };
            files.forcing.current =
                crate::scene_files::current_file_of(f, file, w, &grid, [end, start.0])?
                    .map(VelocitySource::File);
            match current {
                Some(VectorField::Uniform(c)) => {
                    forcing.current = [
                        finite(f, "forcing.water.current[0]", c[0])?,
                        finite(f, "forcing.water.current[1]", c[1])?,
                    ];
                }
                Some(vf) => files.forcing.current = Some(VelocitySource::Field(vf)),
                None => {}
            }
        }
        if let Some(c) = &s.forcing.coriolis {
            forcing.coriolis = finite(f, "forcing.coriolis.parameter", c.parameter)?;
        }
        if let Some(t) = &s.forcing.tilt {
            let gr = non_negative(f, "forcing.tilt.gravity", t.gravity.unwrap_or(9.81))?;
            let gx = finite(f, "forcing.tilt.gradient[0]", t.gradient[0])?;
            let gy = finite(f, "forcing.tilt.gradient[1]", t.gradient[1])?;
            forcing.tilt_accel = [-gr * gx, -gr * gy];
        }
        if let Some(c) = &s.forcing.coriolis
            && c.relative_to_current == Some(true)
        {
            // `-m f k x (v - v_w)`: the uniform current's part `m f k x v_w` is a uniform tilt;
            // a current field's, per node (src/mpm/node_data.rs)
            let (fc, cw) = (forcing.coriolis, forcing.current);
            forcing.tilt_accel = [
                forcing.tilt_accel[0] - fc * cw[1],
                forcing.tilt_accel[1] + fc * cw[0],
            ];
            files.forcing.relative_to_current = true;
        }

        // ice
        if s.ice.is_empty() {
            return Err(SpecError::invalid(f, "the scene has no [[ice]] region"));
        }
        let mut particles = Particles::default();
        let mut materials: Vec<Material> = Vec::new();
        let mut densities: Vec<f64> = Vec::new();
        let mut regions: Vec<[f64; 4]> = Vec::new();
        let mut region_points: Vec<std::ops::Range<usize>> = Vec::new();
        for (r, ice) in s.ice.iter().enumerate() {
            let k = |n: &str| format!("ice.{r}.{n}");
            let rx0 = finite(f, &k("x0"), ice.x0)?;
            let rx1 = finite(f, &k("x1"), ice.x1)?;
            let ry0 = finite(f, &k("y0"), ice.y0)?;
            let ry1 = finite(f, &k("y1"), ice.y1)?;
            if rx1 <= rx0 {
                return Err(SpecError::value(
                    f,
                    &k("x1"),
                    rx1,
                    format!("must exceed ice.{r}.x0 = {rx0}"),
                ));
            }
            if ry1 <= ry0 {
                return Err(SpecError::value(
                    f,
                    &k("y1"),
                    ry1,
                    format!("must exceed ice.{r}.y0 = {ry0}"),
                ));
            }
            let (gx1, gy1) = (grid.x1(), grid.y1());
            for (name, v, lo, hi) in [
                ("x0", rx0, x0, gx1),
                ("x1", rx1, x0, gx1),
                ("y0", ry0, y0, gy1),
                ("y1", ry1, y0, gy1),
            ] {
                if v < lo || v > hi {
                    return Err(SpecError::value(
                        f,
                        &k(name),
                        v,
                        format!("the ice must lie inside the grid [{lo}, {hi}] m"),
                    ));
                }
            }
            for (q, o) in regions.iter().enumerate() {
                let ox = rx0.max(o[0]) < rx1.min(o[1]);
                let oy = ry0.max(o[2]) < ry1.min(o[3]);
                if ox && oy {
                    return Err(SpecError::invalid(
                        f,
                        format!(
                            "ice regions {q} ([{}, {}] x [{}, {}] m) and {r} ([{rx0}, {rx1}] x [{ry0}, {ry1}] m) overlap",
                            o[0], o[1], o[2], o[3]
                        ),
                    ));
                }
            }
            let thick_range = format!("in [{MIN_THICKNESS:e}, {MAX_THICKNESS:e}] m");
            let in_thick = |v: f64| (MIN_THICKNESS..=MAX_THICKNESS).contains(&v);
            let from_file = ice.fields.as_ref().is_some_and(|fl| fl.thickness.is_some());
            let thick_field = match (&ice.thickness, from_file) {
                (Some(t), _) => {
                    if let Some(v) = t.as_float().or(t.as_integer().map(|i| i as f64)) {
                        positive(f, &k("thickness"), v)?;
                    }
                    ScalarField::from_toml(f, &k("thickness"), t, in_thick, &thick_range, "m")?
                }
                // the file's thickness replaces this one after seeding
                (None, true) => ScalarField::Constant(1.0),
                (None, false) => {
                    return Err(SpecError::invalid(
                        f,
                        format!(
                            "key `{}` (m) is required (or `{}` naming a thickness variable)",
                            k("thickness"),
                            k("fields.thickness")
                        ),
                    ));
                }
            };
            let rho = positive(f, &k("density"), ice.density)?;
            let conc_field = match &ice.compactness {
                None => ScalarField::Constant(1.0),
                Some(v) => ScalarField::from_toml(
                    f,
                    &k("compactness"),
                    v,
                    |a| a > 0.0 && a <= 1.0,
                    "in (0, 1]",
                    "-",
                )?,
            };
            // the thinnest and thickest ice of the region bound the point masses
            let (thick_lo, thick) = thick_field.bounds();
            let ppc = ice.points_per_cell.unwrap_or(4);
            let side = (ppc as f64).sqrt().round() as i64;
            if ppc < 1 || side * side != ppc || side > 10 {
                return Err(SpecError::value(
                    f,
                    &k("points_per_cell"),
                    ppc,
                    "a square number of points per cell: 1, 4, 9, ..., 100",
                ));
            }
            let mat = resolve_material(&ice.material, file, &k("material"))?;
            let mi = match materials
                .iter()
                .zip(&densities)
                .position(|(m, d)| *m == mat && *d == rho)
            {
                Some(i) => i,
                None => {
                    materials.push(mat);
                    densities.push(rho);
                    materials.len() - 1
                }
            };
            if materials.len() > u16::MAX as usize {
                return Err(SpecError::invalid(f, "too many distinct materials"));
            }
            let v0 = ice.velocity.unwrap_or([0.0, 0.0]);
            let v0 = [
                finite(f, &k("velocity[0]"), v0[0])?,
                finite(f, &k("velocity[1]"), v0[1])?,
            ];
            let w0 = finite(
                f,
                &k("angular_velocity"),
                ice.angular_velocity.unwrap_or(0.0),
            )?;
            let len_override = match ice.length {
                Some(v) => Some(at_most(
                    f,
                    &k("length"),
                    positive(f, &k("length"), v)?,
                    grid_extent,
                    format!(
                        "must not exceed the grid's extent {grid_extent:e} m (the regularisation length scales the jumps of a point: seed eq 7)"
                    ),
                )?),
                None => None,
            };
            let sp = dx / side as f64;
            let npx = ((rx1 - rx0) / sp).round().max(1.0) as usize;
            let npy = ((ry1 - ry0) / sp).round().max(1.0) as usize;
            if (npx * npy) as f64 + particles.len() as f64 > 2.0e8 {
                return Err(SpecError::value(
                    f,
                    &k("points_per_cell"),
                    ppc,
                    "gives more than 2e8 material points",
                ));
            }
            let (hx, hy) = ((rx1 - rx0) / npx as f64, (ry1 - ry0) / npy as f64);
            let mass = rho * thick * hx * hy;
            if !(mass.is_finite() && mass > 0.0 && rho * thick_lo * hx * hy > 0.0) {
                return Err(SpecError::value(
                    f,
                    &k("density"),
                    rho,
                    format!(
                        "with thickness {thick:e} m and point area {:e} m2 gives a point mass rho h A = {mass:e} kg: must be finite and > 0",
                        hx * hy
                    ),
                ));
            }
            if ppc == 1 {
                one_ppc.push((r, mass));
            }
            let (cx, cy) = (0.5 * (rx0 + rx1), 0.5 * (ry0 + ry1));
            particles.reserve(npx * npy);
            // seeded cell row by cell row so the points start nearly sorted
            for j in 0..npy {
                for i in 0..npx {
                    let x = rx0 + (i as f64 + 0.5) * hx;
                    let y = ry0 + (j as f64 + 0.5) * hy;
                    particles.push(NewPoint {
                        x,
                        y,
                        area: hx * hy,
                        thick: thick_field.at(x, y),
                        compactness: conc_field.at(x, y),
                        density: rho,
                        mat: mi as u16,
                    });
                    let p = particles.len() - 1;
                    // the point's domain: its share of the seeding lattice (uGIMP)
                    (particles.half_width_x[p], particles.half_width_y[p]) = (0.5 * hx, 0.5 * hy);
                    if let Some(l) = len_override {
                        particles.len[p] = l;
                    }
                    particles.vx[p] = v0[0] - w0 * (y - cy);
                    particles.vy[p] = v0[1] + w0 * (x - cx);
                }
            }
            regions.push([rx0, rx1, ry0, ry1]);
            let seeded = region_points.last().map_or(0, |r| r.end)..particles.len();
            if let Some(spec) = &ice.fields {
                crate::scene_files::apply_ice_fields(
                    f,
                    file,
                    r,
                    spec,
                    &mut particles,
                    seeded.clone(),
                    rho,
                    (MIN_THICKNESS, MAX_THICKNESS),
                )?;
            }
            region_points.push(seeded);
        }
        if let Some(mask) = &files.mask {
            crate::scene_files::check_ice_on_ocean(f, mask, &grid, &particles, &region_points)?;
        }

        // One point per cell: the nodes along the free edges of such ice hold half a point's mass
        // and its corners a quarter (weights 1/2 x 1/2 per axis from the cell-centred points, for
        // every shape), and a node at or below the mass guard `mass_guard x min_p m_p` gets no
        // internal force (SolverConfig::mass_guard): the edge of the ice would be loose (calc 1:
        // 2,959 % error for linear and 4,758 % for GIMP at the guard 0.5). A guard below a quarter
        // of the region's point mass keeps the corners (calc 1 then within 0.1 %); GIMP and the
        // B-spline run without a guard by default.
        let mmin = particles.mass.iter().cloned().fold(f64::INFINITY, f64::min);
        if let Some(&(r, m)) = one_ppc
            .iter()
            .find(|(_, m)| solver.mass_guard * mmin >= 0.25 * m)
        {
            return Err(SpecError::value(
                f,
                &format!("ice.{r}.points_per_cell"),
                1,
                format!(
                    "needs 4 or more with solver.shape = \"{}\" at solver.mass_guard = {} (with one point per cell the corner nodes of the ice hold a quarter of a point's mass, {:e} kg, not above the guard {:e} kg: its free edges would get no internal force), or a mass guard below {:.3}{}",
                    solver.shape.name(),
                    solver.mass_guard,
                    0.25 * m,
                    solver.mass_guard * mmin,
                    0.25 * m / mmin,
                    if solver.shape == ShapeKind::Linear {
                        " (0.2 keeps linear cell crossings stable)"
                    } else {
                        ""
                    }
                ),
            ));
        }

        // pre-existing leads
        for (r, ld) in s.lead.iter().enumerate() {
            let k = |n: &str| format!("lead.{r}.{n}");
            let [lx0, lx1, ly0, ly1] = ld.region;
            for (i, v) in ld.region.iter().enumerate() {
                finite(f, &format!("lead.{r}.region[{i}]"), *v)?;
            }
            if lx1 <= lx0 || ly1 <= ly0 {
                return Err(SpecError::value(
                    f,
                    &k("region"),
                    format!("{:?}", ld.region),
                    "[x0, x1, y0, y1] with x1 > x0 and y1 > y0 (m)",
                ));
            }
            let theta = finite(f, &k("normal_deg"), ld.normal_deg)?.to_radians();
            let un = at_most(
                f,
                &k("opening"),
                non_negative(f, &k("opening"), ld.opening.unwrap_or(0.0))?,
                grid_extent,
                format!("must not exceed the grid's extent {grid_extent:e} m"),
            )?;
            let ut = finite(f, &k("shear"), ld.shear.unwrap_or(0.0))?;
            let spacing = match ld.spacing {
                Some(v) => Some(positive(f, &k("spacing"), v)?),
                None => None,
            };
            let cohesive = ld.cohesive.unwrap_or(false);
            let width = match ld.width {
                Some(v) => positive(f, &k("width"), v)?,
                None => dx,
            };
            let off = ld.offset.unwrap_or([0.5 * (lx0 + lx1), 0.5 * (ly0 + ly1)]);
            // a point of one of the lines: finite, and near the grid (far away, the distance of a
            // point to its nearest line loses its precision)
            let (gx0, gx1, gy0, gy1) = (
                grid.x0 - grid_extent,
                grid.x1() + grid_extent,
                grid.y0 - grid_extent,
                grid.y1() + grid_extent,
            );
            if ld.offset.is_some()
                && !(off[0] >= gx0 && off[0] <= gx1 && off[1] >= gy0 && off[1] <= gy1)
            {
                return Err(SpecError::value(
                    f,
                    &k("offset"),
                    format!("{off:?}"),
                    format!(
                        "a point [x, y] (m) of a lead line, finite and within [{gx0:e}, {gx1:e}] x [{gy0:e}, {gy1:e}] m (the grid widened by its extent on each side)"
                    ),
                ));
            }
            let n = crate::tensor::unit(theta);
            let mut count = 0usize;
            for p in 0..particles.len() {
                let (x, y) = (particles.x[p], particles.y[p]);
                if x < lx0 || x > lx1 || y < ly0 || y > ly1 {
                    continue;
                }
                if let Some(sp) = spacing {
                    // distance along the normal to the nearest line of the set
                    let d = (x - off[0]) * n[0] + (y - off[1]) * n[1];
                    let m = d - sp * (d / sp).round();
                    // half-open window of the line's width
                    if !(m >= -0.5 * width && m < 0.5 * width) {
                        continue;
                    }
                }
                let Material::Decohesive { params, .. } = materials[particles.mat[p] as usize]
                else {
                    return Err(SpecError::invalid(
                        f,
                        format!(
                            "lead {r}: the point at ({x}, {y}) m is of a material without cracks; pre-existing leads need a decohesive material"
                        ),
                    ));
                };
                if particles.n_cracks[p] as usize >= crate::material::MAX_CRACKS {
                    return Err(SpecError::invalid(
                        f,
                        format!(
                            "lead {r}: the point at ({x}, {y}) m already carries {} leads",
                            crate::material::MAX_CRACKS
                        ),
                    ));
                }
                let c = particles.n_cracks[p] as usize;
                particles.cracks[p][c] = crate::material::Crack {
                    angle: crate::tensor::wrap_line_angle(theta),
                    un,
                    ut,
                    broken: !cohesive || un >= params.u0,
                    dissipation: 0.0,
                    uc: 0.0,
                };
                particles.n_cracks[p] += 1;
                count += 1;
            }
            if count == 0 {
                return Err(SpecError::value(
                    f,
                    &k("region"),
                    format!("{:?}", ld.region),
                    "must contain at least one material point (and, with spacing, a line through one)",
                ));
            }
        }

        // output
        let o = &s.output;
        let mut times = o.times.clone().unwrap_or_else(|| vec![end]);
        let mut notes = Vec::new();
        notes.extend(output::clip_times(f, &mut times, end));
        for (i, t) in times.iter().enumerate() {
            if !(t.is_finite() && *t >= 0.0 && *t <= end) {
                return Err(SpecError::value(
                    f,
                    &format!("output.times[{i}]"),
                    t,
                    format!("must lie in [0, time.end = {end}] s"),
                ));
            }
        }
        let tag_decimals = snapshot_tag_decimals(f, &times)?;
        times.sort_by(f64::total_cmp);
        times.dedup();
        let ce = o.checkpoint_every.unwrap_or(500);
        if ce < 1 {
            return Err(SpecError::value(
                f,
                "output.checkpoint_every",
                ce,
                "must be >= 1 step",
            ));
        }
        let output = OutputConfig {
            times,
            tag_decimals,
            csv: o.csv.unwrap_or(true),
            vtk: o.vtk.unwrap_or(true),
            figures: o.figures.unwrap_or(true),
            fields: o.fields.unwrap_or(true),
            netcdf: o.netcdf.unwrap_or(false),
            checkpoint_every: ce as u64,
        };
        let name = s.name.clone().unwrap_or_else(|| {
            file.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into())
        });
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(SpecError::value(
                f,
                "name",
                format!("{name:?}"),
                "a non-empty name without path separators (it names the output directory)",
            ));
        }
        Ok(Scene {
            name,
            file: f.to_string(),
            grid,
            particles,
            materials,
            densities,
            forcing,
            solver,
            end,
            output,
            regions,
            wind_schedule,
            wind_ramp,
            start,
            files,
            energy_limit,
            notes,
        })
    }

    /// Default output directory `out/<name>`.
    pub fn default_out_dir(&self) -> PathBuf {
        PathBuf::from("out").join(&self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_default_scene_is_calc1() {
        let s = load_scene_text(DEFAULT_SCENE, Path::new(DEFAULT_SCENE_NAME), &[]).unwrap();
        assert_eq!(s.particles.len(), 800);
        assert_eq!(s.grid.dx, 2500.0);
        assert!((s.forcing.wind_stress[1] + 0.0012 * 1.2 * 5.98 * 5.98).abs() < 1e-15);
        assert!(
            matches!(s.forcing.water, Some(WaterDrag::Linear { k }) if (k - 5.49936).abs() < 1e-9)
        );
        // mass = rho h A
        let m: f64 = s.particles.mass.iter().sum();
        assert!((m - 917.0 * 2.0 * 25e3 * 50e3).abs() < 1e-6 * m);
    }

    #[test]
    fn overrides_edit_nested_keys_and_arrays() {
        let s = load_scene_text(
            DEFAULT_SCENE,
            Path::new("x.toml"),
            &[
                "grid.cell=1250".into(),
                "ice.0.thickness=3".into(),
                "solver.shape=bspline2".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.grid.dx, 1250.0);
        assert_eq!(s.particles.len(), 3200);
        assert_eq!(s.particles.thick[0], 3.0);
        assert_eq!(s.solver.shape, ShapeKind::Bspline2);
        let e = load_scene_text(
            DEFAULT_SCENE,
            Path::new("x.toml"),
            &["ice.5.thickness=3".into()],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("ice.5"), "{e}");
        // an index on a missing key starts the array: the first pre-existing lead of a scene
        // without any
        let s = load_scene_text(
            DEFAULT_SCENE,
            Path::new("x.toml"),
            &[
                "grid.cell=5000".into(),
                "lead.0={region=[0.0, 25000.0, 0.0, 50000.0], normal_deg=0.0}".into(),
            ],
        )
        .unwrap();
        assert!(s.particles.n_cracks.iter().all(|&c| c == 1));
    }
}
