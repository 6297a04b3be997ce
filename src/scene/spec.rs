//! The scene's parse layer: `*Spec` structs that only parse (serde; an unknown key is an error).
//! [`super::Scene::from_spec`] validates them. Every key, its unit and default is listed in
//! `mpm/README.md`.

use serde::Deserialize;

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
    /// Coastlines from a land mask file (`src/scene_files.rs`).
    pub mask: Option<crate::scene_files::MaskSpec>,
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
    /// Date of t = 0 (UTC, proleptic Gregorian): the outputs' `seconds since` and the reference of
    /// forcing files' CF times. Default [`crate::io::cf_time::DEFAULT_START`].
    pub start: Option<String>,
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
    /// Kinetic-energy guard of `seaice run` (src/mpm/energy.rs): a multiple of the energy given to
    /// the ice, 0 = off.
    pub energy_limit: Option<f64>,
    /// `"constant"` (default: each point's h and A fixed) or `"evolve"` (h and A follow the
    /// motion: Hibler's continuity for viscous-plastic points, the open-leads law otherwise;
    /// `src/mpm/ice_state.rs`).
    pub ice_state: Option<String>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcingSpec {
    pub wind: Option<WindSpec>,
    pub water: Option<WaterSpec>,
    pub coriolis: Option<CoriolisSpec>,
    pub tilt: Option<TiltSpec>,
    /// `"none"` (default: air and water stresses on the point's area) or `"concentration"` (on
    /// the ice-covered area `A a_p`, as neXtSIM-DG and ClimaSeaIce weight them).
    pub stress_weight: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Uniform wind (m/s); required unless `field` or `file` gives the wind.
    pub velocity: Option<[f64; 2]>,
    /// An analytic wind field of space and time ([`crate::field::VectorField`]: `[vx, vy]`,
    /// `{ type = "uniform" | "vortex" | "mehlmann2021-wind", ... }`), evaluated at the nodes at
    /// each step's midpoint time.
    pub field: Option<toml::Value>,
    /// Wind from a netCDF file (`src/scene_files.rs`): variables `u`, `v` (names, default "u",
    /// "v") on `(time, y, x)` or `(y, x)`.
    pub file: Option<String>,
    pub u: Option<String>,
    pub v: Option<String>,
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
    /// Ocean current (m/s): `[vx, vy]` (uniform) or an analytic field
    /// ([`crate::field::VectorField`], e.g. `{ type = "mehlmann2021-ocean" }`).
    pub current: Option<toml::Value>,
    /// Ocean current from a netCDF file (in place of `current`): variables `u`, `v`.
    pub file: Option<String>,
    pub u: Option<String>,
    pub v: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoriolisSpec {
    pub parameter: f64,
    /// `-m f k x (v - v_w)` (true: the geostrophic tilt of the current) instead of `-m f k x v`
    /// (false, default).
    pub relative_to_current: Option<bool>,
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
    /// Ice thickness h (m): a number, or a field of space ([`ScalarField`](crate::field::ScalarField): `{ mean, sines }` or
    /// `{ preset = "mehlmann2021-thickness" }`) evaluated at each point's centre; required unless
    /// `fields` names a thickness variable.
    pub thickness: Option<toml::Value>,
    /// Initial thickness and concentration from a file (`src/scene_files.rs`).
    pub fields: Option<crate::scene_files::IceFieldsSpec>,
    pub density: f64,
    /// Ice compactness A (-), in (0, 1], default 1: a number or a field of space like
    /// `thickness` (read by the viscous-plastic strength only; the point mass stays
    /// `density * thickness * area`).
    pub compactness: Option<toml::Value>,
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
    /// Gridded fields `fields_t...s.csv` (and, with `vtk`, `fields_t...s.vti`).
    pub fields: Option<bool>,
    /// `fields.nc` and `particles.nc` (CF netCDF).
    pub netcdf: Option<bool>,
    pub checkpoint_every: Option<i64>,
}
