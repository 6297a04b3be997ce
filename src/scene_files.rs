//! The scene keys that read data files: wind and currents (`[forcing.wind] file`, `[forcing.water]
//! file`), the land mask (`[grid.mask]`) and initial ice fields (`[[ice]] fields`). `*Spec` structs
//! only parse; the functions here validate them into typed objects for [`crate::scene::Scene`].
//! File paths are relative to the scene file. An error names the scene file, the key, the data
//! file and its variable ([`FileError`]), on one line.

use crate::error::{SpecError, finite};
use crate::io::cf_time::Epoch;
use crate::io::grid_file::{FileError, GridFile, Layout};
use crate::mpm::forcing_fields::{FieldForcing, WindFile};
use crate::mpm::grid::Grid;
use crate::mpm::mask::{LandMask, Shore};
use crate::mpm::particles::Particles;
use crate::scene::{WaterSpec, WindSpec};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `[grid.mask]`: coastlines from a land mask on the grid's cells.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskSpec {
    /// netCDF file, relative to the scene.
    pub file: String,
    /// Variable on `(y, x)`, 1 ocean, 0 land (default `"mask"`).
    pub variable: Option<String>,
    /// On coast nodes: `"slip"` (default), `"no-slip"` or `"contact"`.
    pub condition: Option<String>,
}

/// `[[ice]] fields`: initial thickness and concentration from a file, in place of the region's
/// `thickness` and `compactness`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IceFieldsSpec {
    /// netCDF file, relative to the scene.
    pub file: String,
    /// Variable of the thickness `h` (m) on `(y, x)`.
    pub thickness: Option<String>,
    /// Variable of the concentration `A` (-) on `(y, x)`.
    pub compactness: Option<String>,
}

/// The validated file inputs of a scene.
#[derive(Clone, Debug, Default)]
pub struct SceneFiles {
    /// The land mask, if any.
    pub mask: Option<LandMask>,
    /// Wind and current fields from files.
    pub forcing: FieldForcing,
}

/// A path of the scene relative to the scene file's directory.
pub fn resolve(scene: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scene.parent().unwrap_or(Path::new("")).join(p)
    }
}

fn file_error(f: &str, key: &str, e: FileError) -> SpecError {
    SpecError::invalid(f, format!("key `{key}`: {e}"))
}

/// Reads `[grid.mask]`.
pub fn load_mask(
    f: &str,
    scene: &Path,
    spec: &MaskSpec,
    grid: &Grid,
) -> Result<LandMask, SpecError> {
    let shore = match spec.condition.as_deref() {
        None => Shore::Slip,
        Some(s) => Shore::parse(s).ok_or_else(|| {
            SpecError::value(
                f,
                "grid.mask.condition",
                format!("{s:?}"),
                format!("one of {:?}", Shore::NAMES),
            )
        })?,
    };
    let var = spec.variable.as_deref().unwrap_or("mask");
    LandMask::open(&resolve(scene, &spec.file), var, grid, shore)
        .map_err(|e| file_error(f, "grid.mask.file", e))
}

/// Refuses ice on land: the first point in a land cell, named with its region.
pub fn check_ice_on_ocean(
    f: &str,
    mask: &LandMask,
    grid: &Grid,
    p: &Particles,
    regions: &[std::ops::Range<usize>],
) -> Result<(), SpecError> {
    if let Some((k, i, j)) = mask.point_on_land(grid, p) {
        let r = regions.iter().position(|r| r.contains(&k)).unwrap_or(0);
        return Err(SpecError::invalid(
            f,
            format!(
                "ice.{r}: the point at ({} m, {} m) lies in cell (x index {i}, y index {j}), which the land mask marks as land: ice must be placed on ocean cells",
                p.x[k], p.y[k]
            ),
        ));
    }
    Ok(())
}

/// A velocity field file (`key` = `forcing.wind` or `forcing.water`): variables `u`, `v` (default
/// `"u"`, `"v"`), covering the grid's domain and, if it has times, the run `[0, end]`.
#[allow(clippy::too_many_arguments)]
pub fn load_velocity_file(
    f: &str,
    scene: &Path,
    key: &str,
    file: &str,
    u: Option<&str>,
    v: Option<&str>,
    grid: &Grid,
    end: f64,
    start: Epoch,
) -> Result<GridFile, SpecError> {
    let names = [u.unwrap_or("u"), v.unwrap_or("v")];
    let layout = Layout {
        time: true,
        start,
        interpolate: true,
    };
    let k = format!("{key}.file");
    let g =
        GridFile::open(&resolve(scene, file), &names, layout).map_err(|e| file_error(f, &k, e))?;
    for n in names {
        g.check_covers(
            n,
            [grid.x0, grid.x1(), grid.y0, grid.y1()],
            [0.0, end],
            "the grid's domain",
        )
        .map_err(|e| file_error(f, &k, e))?;
    }
    Ok(g)
}

/// The uniform wind (m/s) of `[forcing.wind]`: its `velocity`, or zero when a `file` gives the
/// wind (one of them is required, not both).
pub fn wind_velocity(f: &str, w: &WindSpec) -> Result<[f64; 2], SpecError> {
    if w.field.is_some() {
        // `forcing.wind.field` (src/scene/mod.rs checks its exclusions)
        return Ok([0.0, 0.0]);
    }
    match (w.velocity, &w.file) {
        (Some(v), None) => Ok([
            finite(f, "forcing.wind.velocity[0]", v[0])?,
            finite(f, "forcing.wind.velocity[1]", v[1])?,
        ]),
        (None, Some(_)) => Ok([0.0, 0.0]),
        (Some(v), Some(_)) => Err(SpecError::value(
            f,
            "forcing.wind.velocity",
            format!("{v:?}"),
            "give either velocity or file, not both",
        )),
        (None, None) => Err(SpecError::invalid(
            f,
            "[forcing.wind] needs `velocity` (m/s), `field` (an analytic wind field) or `file` (a wind file)",
        )),
    }
}

/// Keys `u`, `v` without a `file`.
fn names_without_file(f: &str, key: &str) -> SpecError {
    SpecError::invalid(
        f,
        format!("keys `{key}.u` and `{key}.v` name variables of `{key}.file`, which is missing"),
    )
}

/// The wind file of `[forcing.wind]`, if it has one; `[end, start]` the run's end (s) and
/// start (s since 1970), `[c_a, rho_a, alpha]` the stress law's parameters.
pub fn wind_file_of(
    f: &str,
    scene: &Path,
    w: &WindSpec,
    grid: &Grid,
    [end, start]: [f64; 2],
    [c_a, rho_a, alpha]: [f64; 3],
) -> Result<Option<WindFile>, SpecError> {
    let Some(wf) = &w.file else {
        if w.u.is_some() || w.v.is_some() {
            return Err(names_without_file(f, "forcing.wind"));
        }
        return Ok(None);
    };
    if w.schedule.is_some() || w.reverse_at.is_some() {
        return Err(SpecError::value(
            f,
            "forcing.wind.file",
            format!("{wf:?}"),
            "a wind file gives the wind in time: not together with schedule or reverse_at",
        ));
    }
    let (u, v) = (w.u.as_deref(), w.v.as_deref());
    let field = load_velocity_file(f, scene, "forcing.wind", wf, u, v, grid, end, Epoch(start))?;
    Ok(Some(WindFile {
        field: field.into(),
        c_a,
        rho_a,
        alpha,
    }))
}

/// The current file of `[forcing.water]`, if it has one (not together with `current`).
pub fn current_file_of(
    f: &str,
    scene: &Path,
    w: &WaterSpec,
    grid: &Grid,
    [end, start]: [f64; 2],
) -> Result<Option<GridFile>, SpecError> {
    let Some(wf) = &w.file else {
        if w.u.is_some() || w.v.is_some() {
            return Err(names_without_file(f, "forcing.water"));
        }
        return Ok(None);
    };
    if w.current.is_some() {
        return Err(SpecError::value(
            f,
            "forcing.water.file",
            format!("{wf:?}"),
            "give either current or file, not both",
        ));
    }
    let (u, v) = (w.u.as_deref(), w.v.as_deref());
    let g = load_velocity_file(f, scene, "forcing.water", wf, u, v, grid, end, Epoch(start))?;
    Ok(Some(g))
}

/// Applies `[[ice]] fields` to the points `range` of region `r` (density `rho`, kg/m3): their
/// thickness and concentration from the file, sampled bilinearly at the points, each validated;
/// the mass `rho h A_p` from the new thickness.
#[allow(clippy::too_many_arguments)]
pub fn apply_ice_fields(
    f: &str,
    scene: &Path,
    r: usize,
    spec: &IceFieldsSpec,
    p: &mut Particles,
    range: std::ops::Range<usize>,
    rho: f64,
    thickness_range: (f64, f64),
) -> Result<(), SpecError> {
    let key = format!("ice.{r}.fields");
    let names: Vec<&str> = [spec.thickness.as_deref(), spec.compactness.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    if names.is_empty() {
        return Err(SpecError::value(
            f,
            &key,
            format!("{{ file = {:?} }}", spec.file),
            "name a `thickness` or a `compactness` variable of the file (or both)",
        ));
    }
    let layout = Layout {
        time: false,
        start: Epoch(0.0),
        interpolate: true,
    };
    let fk = format!("{key}.file");
    let g = GridFile::open(&resolve(scene, &spec.file), &names, layout)
        .map_err(|e| file_error(f, &fk, e))?;
    let (lo, hi) = thickness_range;
    for k in range {
        let (x, y) = (p.x[k], p.y[k]);
        let mut q = 0;
        if let Some(n) = &spec.thickness {
            let h = g.sample(q, x, y, 0.0).map_err(|e| file_error(f, &fk, e))?;
            if !(lo..=hi).contains(&h) {
                return Err(file_error(
                    f,
                    &fk,
                    FileError {
                        file: g.file.clone(),
                        variable: Some(n.clone()),
                        message: format!(
                            "thickness {h} m at the point ({x} m, {y} m): must lie in [{lo:e}, {hi:e}] m"
                        ),
                    },
                ));
            }
            p.thick[k] = h;
            p.mass[k] = rho * h * p.area[k];
            q += 1;
        }
        if let Some(n) = &spec.compactness {
            let a = g.sample(q, x, y, 0.0).map_err(|e| file_error(f, &fk, e))?;
            if !(a > 0.0 && a <= 1.0) {
                return Err(file_error(
                    f,
                    &fk,
                    FileError {
                        file: g.file.clone(),
                        variable: Some(n.clone()),
                        message: format!(
                            "concentration {a} at the point ({x} m, {y} m): must lie in (0, 1]"
                        ),
                    },
                ));
            }
            p.conc[k] = a;
        }
    }
    Ok(())
}
