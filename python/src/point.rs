//! `seaice.point`: the single-point driver along a mixed strain/stress path.

use crate::convert::{Source, TEXT_NAME, from_toml};
use crate::errors::{input, input_msg, message, run_msg};
use crate::material::PyMaterial;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use seaice::driver::{self, PointPath};
use seaice::material::MaterialSpec;
use std::path::{Path, PathBuf};

/// Loads a path (file, TOML text or dict).
pub fn load_path(src: Source) -> PyResult<PointPath> {
    match src {
        Source::File(p) => PointPath::load(&p),
        Source::Text(t) => PointPath::parse(&t, Path::new(TEXT_NAME)),
        Source::Tree(v) => PointPath::from_value(v, Path::new(crate::convert::DICT_NAME)),
    }
    .map_err(input)
}

/// Runs the path and returns `(columns, meta)`: the columns of the CLI's `history.csv` as
/// float64 arrays (`time`, `exx`, `eyy`, `exy`, `sxx`, `syy`, `sxy`, `s1`, `s2`, `F`, `cracks`,
/// `crack{1,2}_{angle_deg,un,ut,fn,tn,tt,open}`, `dissipation`; one row per increment after the
/// initial state), and `name`, `material`, `length`, `compactness`, `thickness`. With `out`, also
/// writes `history.csv` and the figures there, as `seaice point --out`.
#[pyfunction]
#[pyo3(signature = (path, out=None))]
pub fn point(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
) -> PyResult<(Py<PyDict>, Py<PyDict>)> {
    let src = Source::of(path, "point")?;
    let name = src.name();
    let p = load_path(src)?;
    let hist = py
        .detach(|| driver::run(&p))
        .map_err(|e| run_msg(format!("running {name}: {}", message(&e))))?;
    if let Some(dir) = &out {
        driver::write_outputs(&p, &hist, dir).map_err(|e| {
            input_msg(format!(
                "key `out` = {}: writing the outputs: {}",
                dir.display(),
                message(&e)
            ))
        })?;
    }
    let header = driver::csv_header();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(hist.len()); header.len()];
    for r in &hist {
        for (c, v) in cols.iter_mut().zip(driver::csv_row(&p.material, r)) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    for (h, c) in header.iter().zip(cols) {
        d.set_item(h, PyArray1::from_vec(py, c))?;
    }
    let meta = PyDict::new(py);
    meta.set_item("name", &p.name)?;
    meta.set_item("material", PyMaterial { m: p.material })?;
    meta.set_item(
        "material_keys",
        from_toml(
            py,
            &toml::Value::try_from(MaterialSpec::from_material(&p.material))
                .map_err(|e| input_msg(e.to_string()))?,
        )?,
    )?;
    meta.set_item("length", p.length)?;
    meta.set_item("compactness", p.compactness)?;
    meta.set_item("thickness", p.thickness)?;
    Ok((d.unbind(), meta.unbind()))
}
