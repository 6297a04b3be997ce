//! Scene input layer: `*Spec` structs only parse (serde, unknown keys are errors); [`Scene::from_spec`]
//! validates them into typed objects. Every key, its unit and default is listed in `mpm/README.md`.
//! Errors name the file, the key, the value and what is allowed ([`SpecError`]).
//!
//! Overrides (`seaice run SCENE --set KEY=VALUE`) edit the parsed TOML tree before validation: the
//! key is a dotted path (`grid.cell`, `ice.0.thickness`: an integer segment indexes an array), the
//! value is parsed as TOML (falling back to a string).

use crate::error::{SpecError, at_most, finite, non_negative, positive, read_text};
use crate::material::{Material, resolve_material};
use crate::mpm::forcing::{Forcing, WaterDrag};
use crate::mpm::grid::{Boundary, Grid, Sides};
use crate::mpm::particles::{NewPoint, Particles};
use crate::mpm::shape::ShapeKind;
use crate::mpm::solver::{ExitPolicy, SolverConfig, UpdateOrder};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The embedded default scene (`seaice run` with no scene): the seed's calculation 1.
pub const DEFAULT_SCENE: &str = include_str!("../mpm/schulkes-calc1.toml");
/// Its name in messages.
pub const DEFAULT_SCENE_NAME: &str = "<embedded mpm/schulkes-calc1.toml>";
/// The seed's calculation 2 (leads), embedded: what `seaice run` and `cargo run --release` run
/// with no scene.
pub const CALC2_SCENE: &str = include_str!("../mpm/schulkes-calc2.toml");
/// Its name in messages.
pub const CALC2_SCENE_NAME: &str = "<embedded mpm/schulkes-calc2.toml>";

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub name: Option<String>,
    pub description: Option<String>,
    pub grid: GridSpec,
    pub time: TimeSpec,
    #[serde(default)]
    pub solver: SolverSpec,
    #[serde(default)]
    pub forcing: ForcingSpec,
    pub ice: Vec<IceSpec>,
    /// Pre-existing leads (the seed's discussion cases).
    #[serde(default)]
    pub lead: Vec<LeadSpec>,
    #[serde(default)]
    pub output: OutputSpec,
}

/// A set of pre-existing leads: every decohesive point whose centre lies in `region` (or, with
/// `spacing`, on one of the lines of the set) starts with one crack of normal `normal_deg` and jumps
/// `opening` (u_n) and `shear` (u_t).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeadSpec {
    /// `[x0, x1, y0, y1]` (m).
    pub region: [f64; 4],
    /// Direction of the crack normal (deg from +x). A lead parallel to a wind along y has its
    /// normal along x (0 deg); perpendicular to it, along y (90 deg).
    pub normal_deg: f64,
    /// Initial normal opening u_n (m, >= 0; default 0).
    pub opening: Option<f64>,
    /// `false` (default): a pre-existing lead has no cohesion (a fully open crack, `f_n = 0`: it
    /// carries no traction while the gap is open, closes under compression and then transmits it).
    /// `true`: a cohesive crack softened to `f_n = <1 - opening/u_0>` (fully open if
    /// `opening >= u_0`).
    pub cohesive: Option<bool>,
    /// Initial tangential jump u_t (m; default 0).
    pub shear: Option<f64>,
    /// Spacing (m) of parallel lead lines across the region, the first through `offset`; only the
    /// points within half a point spacing of a line are cracked. Omitted: a band (every point in the
    /// region).
    pub spacing: Option<f64>,
    /// A point (m) on the first line (default: the region's centre).
    pub offset: Option<[f64; 2]>,
    /// Width (m) of each line of the set: the points within `width/2` of it are cracked. Default:
    /// one grid cell. A lead must span a whole cell row to act as a weak band: with bilinear shape
    /// functions the two point rows of a cell share one strain, so a single cracked point row inside
    /// an intact cell cannot open or close. Put the lines through cell centres.
    pub width: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    pub cell: f64,
    pub x0: Option<f64>,
    pub y0: Option<f64>,
    pub width: f64,
    pub height: f64,
    #[serde(default)]
    pub boundary: BoundarySpec,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    pub left: Option<String>,
    pub right: Option<String>,
    pub bottom: Option<String>,
    pub top: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub end: f64,
    pub cfl: Option<f64>,
    pub dt_max: Option<f64>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    pub shape: Option<String>,
    pub update: Option<String>,
    pub flip: Option<f64>,
    pub mass_guard: Option<f64>,
    pub objective_rate: Option<bool>,
    pub threads: Option<i64>,
    pub on_exit: Option<String>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcingSpec {
    pub wind: Option<WindSpec>,
    pub water: Option<WaterSpec>,
    pub coriolis: Option<CoriolisSpec>,
    pub tilt: Option<TiltSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    pub velocity: [f64; 2],
    pub air_density: Option<f64>,
    pub drag_coefficient: Option<f64>,
    pub turning_angle_deg: Option<f64>,
    /// Time (s) at which the wind reverses (`velocity` becomes `-velocity`).
    pub reverse_at: Option<f64>,
    /// Piecewise-constant wind: `[[t, vx, vy], ...]` (s, m/s, m/s), increasing `t`: from `t` on the
    /// wind is `(vx, vy)`; before the first entry it is `velocity`.
    pub schedule: Option<Vec<[f64; 3]>>,
    /// Spin-up time (s): the wind speed rises linearly from 0 at t = 0 to its full value at
    /// t = `ramp` (the stress, quadratic in the speed, as `(t/ramp)^2`). 0 (default): none.
    pub ramp: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterSpec {
    pub law: Option<String>,
    pub density: Option<f64>,
    pub drag_coefficient: Option<f64>,
    pub turning_angle_deg: Option<f64>,
    pub current: Option<[f64; 2]>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoriolisSpec {
    pub parameter: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiltSpec {
    pub gradient: [f64; 2],
    pub gravity: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IceSpec {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
    pub material: toml::Value,
    pub thickness: f64,
    pub density: f64,
    /// Ice compactness A (-), in (0, 1], default 1 (read by the viscous-plastic strength only; the
    /// point mass stays `density * thickness * area`).
    pub compactness: Option<f64>,
    pub points_per_cell: Option<i64>,
    pub velocity: Option<[f64; 2]>,
    pub angular_velocity: Option<f64>,
    /// Regularisation length `L` (m) of seed eq 7 for the points of this region. Default: the
    /// point's size `sqrt(A_0)` (half a cell with 4 points per cell). `L` sets the energy dissipated
    /// per unit lead area and scales every jump (`[u] = L x smeared strain`).
    pub length: Option<f64>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    pub times: Option<Vec<f64>>,
    pub csv: Option<bool>,
    pub vtk: Option<bool>,
    pub figures: Option<bool>,
    pub checkpoint_every: Option<i64>,
}

/// Output settings (validated).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutputConfig {
    /// Snapshot times (s), increasing, in (0, end] (0 writes the initial state).
    pub times: Vec<f64>,
    /// Fractional digits of the snapshot names (`t0000043200s` with 0, `t0000043200.2s` with 1),
    /// chosen once per run from `times`: 0 when every time is a whole number of seconds, else the
    /// fewest (at most [`MAX_TAG_DECIMALS`]) that write every time exactly.
    pub tag_decimals: usize,
    pub csv: bool,
    pub vtk: bool,
    pub figures: bool,
    /// Steps between in-memory checkpoints (the state written if a later step fails).
    pub checkpoint_every: u64,
}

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
}

/// Most fractional digits (1 ns) of a snapshot name.
pub const MAX_TAG_DECIMALS: usize = 9;

/// The name tag of a snapshot at time `t` (s) with `decimals` fractional digits: ten integer
/// digits, zero-padded (`t0000043200s`, `t0000000000.001s`).
pub fn snapshot_tag(t: f64, decimals: usize) -> String {
    if decimals == 0 {
        format!("t{t:010.0}s")
    } else {
        format!("t{t:0w$.decimals$}s", w = 11 + decimals)
    }
}

/// Fractional digits of the snapshot names of a run with snapshot `times` (s, as given, finite and
/// non-negative): 0 when all are whole seconds (the names of whole-second runs never change), else
/// the fewest digits, up to [`MAX_TAG_DECIMALS`], that write every time exactly. Two different
/// times that would still share a name (closer than 1 ns) are an error naming both keys.
fn snapshot_tag_decimals(f: &str, times: &[f64]) -> Result<usize, SpecError> {
    let exact = |d: usize| {
        times
            .iter()
            .all(|&t| format!("{t:.d$}").parse::<f64>().ok() == Some(t))
    };
    let decimals = if times.iter().all(|t| t.fract() == 0.0) {
        0
    } else {
        (1..=MAX_TAG_DECIMALS)
            .find(|&d| exact(d))
            .unwrap_or(MAX_TAG_DECIMALS)
    };
    // (tag, index) sorted: equal tags are neighbours (O(n log n) for long lists of times)
    let mut tags: Vec<(String, usize)> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| (snapshot_tag(t, decimals), k))
        .collect();
    tags.sort();
    for w in tags.windows(2) {
        let ((ta, a), (tb, b)) = (&w[0], &w[1]);
        let (i, j) = ((*a).min(*b), (*a).max(*b));
        if ta == tb && times[i] != times[j] {
            return Err(SpecError::invalid(
                f,
                format!(
                    "keys `output.times[{i}]` = {} and `output.times[{j}]` = {} give the same \
                     snapshot name {ta}: snapshot times must differ by at least 1e-{MAX_TAG_DECIMALS} s",
                    times[i], times[j]
                ),
            ));
        }
    }
    Ok(decimals)
}

/// Sets `key` (dotted path) in `root` to `raw` parsed as TOML (or a string).
pub fn apply_override(
    root: &mut toml::Value,
    key: &str,
    raw: &str,
    file: &str,
) -> Result<(), SpecError> {
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(SpecError::value(
            file,
            "--set",
            format!("{key}={raw}"),
            "KEY=VALUE with KEY a dotted path such as grid.cell or ice.0.thickness",
        ));
    }
    let mut cur = root;
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let here = parts[..=k].join(".");
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                // a missing key followed by an index is an array (`--set lead.0={...}` on a
                // scene without leads creates the first)
                let next_is_index = parts[k + 1].parse::<usize>().is_ok();
                t.entry(part.to_string()).or_insert_with(|| {
                    if next_is_index {
                        toml::Value::Array(Vec::new())
                    } else {
                        toml::Value::Table(toml::Table::new())
                    }
                })
            }
            toml::Value::Array(a) => {
                let i: usize = part.parse().map_err(|_| {
                    SpecError::value(file, &here, part, "an array index (0, 1, ...)")
                })?;
                let n = a.len();
                if i == n && last {
                    // one past the end appends (`--set ice.1={...}` adds a region)
                    a.push(value);
                    return Ok(());
                }
                let slot = a.get_mut(i).ok_or_else(|| {
                    SpecError::value(
                        file,
                        &here,
                        i,
                        format!("an index below the array length {n}"),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            other => {
                return Err(SpecError::value(
                    file,
                    &parts[..k].join("."),
                    other.to_string(),
                    format!("a table or array to hold `{part}`"),
                ));
            }
        };
    }
    Ok(())
}

/// Parses scene text (with overrides `KEY=VALUE` applied) and validates it. `file` names the source
/// in errors and anchors relative material paths.
pub fn load_scene_text(text: &str, file: &Path, overrides: &[String]) -> Result<Scene, SpecError> {
    let fname = file.display().to_string();
    let mut root: toml::Value = toml::from_str::<toml::Table>(text)
        .map(toml::Value::Table)
        .map_err(|e| SpecError::parse(&fname, e))?;
    for o in overrides {
        let (k, v) = o
            .split_once('=')
            .ok_or_else(|| SpecError::value(&fname, "--set", o, "KEY=VALUE"))?;
        apply_override(&mut root, k.trim(), v.trim(), &fname)?;
    }
    let spec: SceneSpec = match root.clone().try_into() {
        Ok(s) => s,
        Err(e) => return Err(locate_array_error(&root, &fname, e)),
    };
    Scene::from_spec(&spec, file)
}

/// toml names a bad key inside an array of tables without its index (`ice.thickness`): find the
/// entry of `[[ice]]` or `[[lead]]` that fails and name it (`ice.0.thickness`).
fn locate_array_error(root: &toml::Value, fname: &str, e: toml::de::Error) -> SpecError {
    fn entry<T: serde::de::DeserializeOwned>(v: &toml::Value) -> Option<toml::de::Error> {
        v.clone().try_into::<T>().err()
    }
    for (name, check) in [
        (
            "ice",
            entry::<IceSpec> as fn(&toml::Value) -> Option<toml::de::Error>,
        ),
        ("lead", entry::<LeadSpec>),
    ] {
        if let Some(toml::Value::Array(a)) = root.get(name) {
            for (i, v) in a.iter().enumerate() {
                if let Some(e2) = check(v) {
                    let m = crate::error::one_line(&e2.to_string());
                    let m = match m.strip_prefix("key `") {
                        Some(rest) => format!("key `{name}.{i}.{rest}"),
                        None => format!("key `{name}.{i}`: {m}"),
                    };
                    return SpecError::Parse {
                        file: fname.to_string(),
                        message: m,
                    };
                }
            }
        }
    }
    SpecError::parse(fname, e)
}

/// Loads a scene file.
pub fn load_scene(path: &Path, overrides: &[String]) -> Result<Scene, SpecError> {
    let text = read_text(path)?;
    load_scene_text(&text, path, overrides)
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
        };
        // regions of one point per cell: (region, point mass) for the mass-guard check below
        let mut one_ppc: Vec<(usize, f64)> = Vec::new();

        // forcing
        let mut forcing = Forcing::NONE;
        let mut wind_schedule: Vec<(f64, [f64; 2])> = Vec::new();
        let mut wind_ramp = 0.0;
        if let Some(w) = &s.forcing.wind {
            let v = [
                finite(f, "forcing.wind.velocity[0]", w.velocity[0])?,
                finite(f, "forcing.wind.velocity[1]", w.velocity[1])?,
            ];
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
            if let Some(c) = w.current {
                forcing.current = [
                    finite(f, "forcing.water.current[0]", c[0])?,
                    finite(f, "forcing.water.current[1]", c[1])?,
                ];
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

        // ice
        if s.ice.is_empty() {
            return Err(SpecError::invalid(f, "the scene has no [[ice]] region"));
        }
        let mut particles = Particles::default();
        let mut materials: Vec<Material> = Vec::new();
        let mut densities: Vec<f64> = Vec::new();
        let mut regions: Vec<[f64; 4]> = Vec::new();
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
            let thick = positive(f, &k("thickness"), ice.thickness)?;
            if !(MIN_THICKNESS..=MAX_THICKNESS).contains(&thick) {
                return Err(SpecError::value(
                    f,
                    &k("thickness"),
                    thick,
                    format!("must lie in [{MIN_THICKNESS:e}, {MAX_THICKNESS:e}] m"),
                ));
            }
            let rho = positive(f, &k("density"), ice.density)?;
            let conc = ice.compactness.unwrap_or(1.0);
            if !(conc.is_finite() && conc > 0.0 && conc <= 1.0) {
                return Err(SpecError::value(
                    f,
                    &k("compactness"),
                    conc,
                    "must lie in (0, 1]",
                ));
            }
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
            if !(mass.is_finite() && mass > 0.0) {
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
                        thick,
                        compactness: conc,
                        density: rho,
                        mat: mi as u16,
                    });
                    let p = particles.len() - 1;
                    // the point's domain: its share of the seeding lattice (uGIMP)
                    particles.half_width[p] = [0.5 * hx, 0.5 * hy];
                    if let Some(l) = len_override {
                        particles.len[p] = l;
                    }
                    particles.vx[p] = v0[0] - w0 * (y - cy);
                    particles.vy[p] = v0[1] + w0 * (x - cx);
                }
            }
            regions.push([rx0, rx1, ry0, ry1]);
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
