//! `seaice.envelope`, `seaice.ellipse`, `seaice.calibrate`.

use crate::convert::{from_toml, to_toml};
use crate::errors::{input, input_msg, message, run_msg};
use crate::material::{PyMaterial, decohesive, material_arg};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use seaice::calibrate::{self as cal, Param, Ray};
use seaice::envelope::{default_r_max, trace};
use seaice::material::Material;
use seaice::material::viscous_plastic::Ellipse;
use std::path::PathBuf;

/// The failure surface `F = 0` (f_n = 1) of a decohesive material on `directions` loading rays
/// over the full circle (from beta = 0): the columns of the CLI's `envelope.csv` (`sigma1`,
/// `sigma2` in Pa, `beta_deg`, `in_range`, `normal_angle_deg`, `angle_to_max_principal_deg`;
/// NaN where the CSV is empty), and `r_max` (Pa), the search limit of the rays.
#[pyfunction]
#[pyo3(signature = (material, directions=360))]
pub fn envelope(
    py: Python<'_>,
    material: &Bound<'_, PyAny>,
    directions: i64,
) -> PyResult<Py<PyDict>> {
    let p = decohesive(&material_arg(material, "material")?, "material")?;
    if !(8..=100_000).contains(&directions) {
        return Err(input_msg(format!(
            "directions = {directions}: must lie in 8..=100000"
        )));
    }
    let r_max = default_r_max(&p);
    let pts = py.detach(|| trace(&p, directions as usize, r_max));
    let col = |f: &dyn Fn(&seaice::envelope::EnvelopePoint) -> f64| {
        PyArray1::from_vec(py, pts.iter().map(f).collect())
    };
    let d = PyDict::new(py);
    d.set_item("sigma1", col(&|q| q.sigma1))?;
    d.set_item("sigma2", col(&|q| q.sigma2))?;
    d.set_item("beta_deg", col(&|q| q.beta.to_degrees()))?;
    d.set_item(
        "in_range",
        PyArray1::from_vec(py, pts.iter().map(|q| q.in_range).collect::<Vec<bool>>()),
    )?;
    d.set_item(
        "normal_angle_deg",
        col(&|q| {
            if q.in_range {
                q.normal_angle.to_degrees()
            } else {
                f64::NAN
            }
        }),
    )?;
    d.set_item(
        "angle_to_max_principal_deg",
        col(&|q| q.angle_to_max_principal_deg),
    )?;
    d.set_item("r_max", r_max)?;
    Ok(d.unbind())
}

/// Hibler's ellipse from its keys (`p_star` N/m2, `k`, `a`, `h` m, `e`, `keep_a`; the defaults of
/// the CLI's `--ellipse`), validated.
fn ellipse_of(keys: Option<&Bound<'_, PyDict>>) -> PyResult<Ellipse> {
    let el: Ellipse = match keys {
        None => Ellipse::default(),
        Some(k) => to_toml(k.as_any(), "")?
            .try_into()
            .map_err(|e: toml::de::Error| {
                input_msg(format!(
                    "ellipse: {}",
                    seaice::error::one_line(&e.to_string())
                ))
            })?,
    };
    el.validate()
        .map_err(|e| input_msg(format!("ellipse: {e}")))?;
    Ok(el)
}

/// Hibler's viscous-plastic ellipse (seed eq 11) in principal stress space, as the CLI's
/// `ellipse.csv`: `sigma1`, `sigma2` (Pa) at `directions + 1` points (closed), with
/// `uniaxial_compression` (Pa, 2P/(1+e^2)) and the parameters used.
#[pyfunction]
#[pyo3(signature = (directions=360, **keys))]
pub fn ellipse(
    py: Python<'_>,
    directions: i64,
    keys: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyDict>> {
    let el = ellipse_of(keys)?;
    if !(8..=100_000).contains(&directions) {
        return Err(input_msg(format!(
            "directions = {directions}: must lie in 8..=100000"
        )));
    }
    let n = directions as usize;
    let pts: Vec<(f64, f64)> = (0..=n)
        .map(|i| el.point(2.0 * std::f64::consts::PI * i as f64 / n as f64))
        .collect();
    let d = PyDict::new(py);
    d.set_item(
        "sigma1",
        PyArray1::from_vec(py, pts.iter().map(|p| p.0).collect()),
    )?;
    d.set_item(
        "sigma2",
        PyArray1::from_vec(py, pts.iter().map(|p| p.1).collect()),
    )?;
    d.set_item("uniaxial_compression", el.uniaxial_compressive_strength())?;
    d.set_item("params", serialized(py, &el)?)?;
    Ok(d.unbind())
}

/// A serializable value (parameters) as a Python dict of its fields.
fn serialized(py: Python<'_>, v: &impl serde::Serialize) -> PyResult<Py<PyAny>> {
    from_toml(
        py,
        &toml::Value::try_from(v).map_err(|e| input_msg(e.to_string()))?,
    )
}

/// Least-squares fit (Levenberg-Marquardt) of the strengths `fit` (of tau_nf, tau_sf, fc, sm)
/// of a decohesive `material` (the start; the others keep its values) to a target surface, as
/// `seaice calibrate`: `target` = `"ellipse"` (Hibler's, keys `ellipse`, over the loading
/// directions `arc` = (from, to) deg with `samples` rays), `"strengths"` (the named strengths, Pa),
/// the path of a CSV `sigma1,sigma2[,weight]` (Pa), or an array of shape (N, 2) or (N, 3) of the
/// same columns. Returns the fitted `material` and `params`, the `start` params, the targets
/// (`beta_deg`, `sigma1`, `sigma2`, `radius`), the model radius and the weighted relative radial
/// residual per target, `total` (sum of squares), `rms`, `converged`, `termination`,
/// `evaluations`.
#[pyfunction]
#[pyo3(signature = (target, fit=None, material=None, ellipse=None, arc=(180.0, 270.0), samples=46,
    uniaxial_tension=None, uniaxial_compression=None, pure_shear=None, equibiaxial_tension=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    py: Python<'_>,
    target: &Bound<'_, PyAny>,
    fit: Option<&Bound<'_, PyAny>>,
    material: Option<&Bound<'_, PyAny>>,
    ellipse: Option<&Bound<'_, PyDict>>,
    arc: (f64, f64),
    samples: i64,
    uniaxial_tension: Option<f64>,
    uniaxial_compression: Option<f64>,
    pure_shear: Option<f64>,
    equibiaxial_tension: Option<f64>,
) -> PyResult<Py<PyDict>> {
    let names: Vec<String> = match fit {
        None => vec!["tau_nf".into(), "tau_sf".into(), "fc".into()],
        Some(f) => match f.cast::<PyString>() {
            Ok(s) => s.to_str()?.split(',').map(|x| x.to_string()).collect(),
            Err(_) => f.extract::<Vec<String>>().map_err(|_| {
                input_msg("fit: names of parameters: a list, or a comma-separated string, of tau_nf, tau_sf, fc, sm")
            })?,
        },
    };
    let fit: Vec<Param> = names
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            Param::parse(s).ok_or_else(|| {
                input_msg(format!(
                    "fit: unknown parameter {s:?}; allowed: tau_nf, tau_sf, fc, sm"
                ))
            })
        })
        .collect::<PyResult<_>>()?;
    let start_material = match material {
        Some(m) => material_arg(m, "material")?,
        None => Material::preset("table3").expect("a preset"),
    };
    let Material::Decohesive {
        elastic,
        params: start,
    } = start_material
    else {
        return Err(input_msg(
            "material: calibration needs a decohesive starting material (e.g. table3)",
        ));
    };
    let el = ellipse_of(ellipse)?;
    let mut csv_file: Option<String> = None;
    let rays: Vec<Ray> = if let Ok(s) = target.cast::<PyString>() {
        match s.to_str()? {
            "ellipse" => {
                if samples < 0 {
                    return Err(input_msg(format!("samples = {samples}: must be >= 2")));
                }
                cal::ellipse_rays(&el, arc, samples as usize).map_err(input)?
            }
            "strengths" => cal::strength_rays([
                uniaxial_tension,
                uniaxial_compression,
                pure_shear,
                equibiaxial_tension,
            ])
            .map_err(input)?,
            path => csv_target(path, &mut csv_file)?,
        }
    } else if let Ok(a) = target.extract::<PyReadonlyArray2<'_, f64>>() {
        let a = a.as_array();
        if !(a.ncols() == 2 || a.ncols() == 3) || a.nrows() == 0 {
            return Err(input_msg(format!(
                "target: an array of shape (N, 2) or (N, 3) (sigma1, sigma2[, weight] in Pa), got {:?}",
                a.shape()
            )));
        }
        a.rows()
            .into_iter()
            .map(|r| Ray::through(r[0], r[1], if r.len() == 3 { r[2] } else { 1.0 }))
            .collect()
    } else if let Ok(p) = target.extract::<PathBuf>() {
        csv_target(&p.display().to_string(), &mut csv_file)?
    } else {
        return Err(input_msg(
            "target: \"ellipse\", \"strengths\", the path of a CSV sigma1,sigma2[,weight], or an array of shape (N, 2) or (N, 3)",
        ));
    };
    let res = py
        .detach(|| cal::calibrate(&start, &fit, &rays))
        .map_err(|e| {
            let msg = match &csv_file {
                Some(f) => format!("{f}: {}", message(&e)),
                None => message(&e),
            };
            match e {
                cal::CalibrateError::NonFiniteMisfit { .. } => run_msg(msg),
                _ => input_msg(msg),
            }
        })?;
    let n = rays.len() as f64;
    let d = PyDict::new(py);
    d.set_item(
        "material",
        PyMaterial {
            m: Material::Decohesive {
                elastic,
                params: res.params,
            },
        },
    )?;
    d.set_item("params", serialized(py, &res.params)?)?;
    d.set_item("start", serialized(py, &res.start)?)?;
    d.set_item(
        "fitted",
        PyList::new(py, res.fitted.iter().map(|p| p.name()))?,
    )?;
    let col = |f: &dyn Fn(&Ray) -> f64| PyArray1::from_vec(py, rays.iter().map(f).collect());
    d.set_item("beta_deg", col(&|r| r.beta.to_degrees()))?;
    d.set_item("sigma1", col(&|r| r.radius * r.beta.cos()))?;
    d.set_item("sigma2", col(&|r| r.radius * r.beta.sin()))?;
    d.set_item("radius", col(&|r| r.radius))?;
    d.set_item("weight", col(&|r| r.weight))?;
    d.set_item(
        "model_radius",
        PyArray1::from_vec(
            py,
            res.model_radii
                .iter()
                .map(|m| m.unwrap_or(f64::NAN))
                .collect(),
        ),
    )?;
    d.set_item("residual", PyArray1::from_vec(py, res.residuals.clone()))?;
    d.set_item("total", res.total)?;
    d.set_item("rms", (res.total / n).sqrt())?;
    d.set_item("converged", res.converged)?;
    d.set_item("termination", &res.termination)?;
    d.set_item("evaluations", res.evaluations)?;
    Ok(d.unbind())
}

fn csv_target(path: &str, csv_file: &mut Option<String>) -> PyResult<Vec<Ray>> {
    let p = std::path::Path::new(path);
    if !p.exists() {
        return Err(input_msg(format!(
            "calibration target {path:?}: not `ellipse`, not `strengths`, and no such file"
        )));
    }
    *csv_file = Some(path.to_string());
    cal::csv_rays(p).map_err(input)
}
