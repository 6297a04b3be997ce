//! `seaice.Material` and `seaice.State`: the constitutive models at one point.

use crate::convert::{DICT_NAME, Source, TEXT_NAME, from_toml, to_toml, type_name};
use crate::errors::{input, input_msg};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use seaice::envelope::Strengths;
use seaice::material::spec::load_material_file;
use seaice::material::{Crack, DecohesiveParams, MAX_CRACKS, Material, MaterialSpec};
use seaice::{PointState, SpecError, Sym2};
use std::path::Path;

/// A state's cracks as numbers: `(angle, un, ut, broken, dissipation, uc)`.
type CrackParts = Vec<(f64, f64, f64, bool, f64, f64)>;
/// A pickled state: `State._restore` and its arguments (cracks, stress xx, yy, xy, compactness,
/// thickness, crack count).
type Reduced<'py> = (Bound<'py, PyAny>, (CrackParts, [f64; 5], u8));

/// Name of keyword-argument materials in messages.
const KEYS_NAME: &str = "Material(**keys)";

/// A constitutive model, validated: `Material.preset("table3")`, `Material.from_toml(text_or_path)`
/// or `Material(**keys)` with the keys of a material TOML file (`preset`, `model`,
/// `youngs_modulus`, `poisson_ratio`, `tau_nf`, `tau_sf`, `fc`, `u0`, `s_m`, `flow`, ...; SI).
#[pyclass(name = "Material", module = "seaice", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyMaterial {
    pub m: Material,
}

impl PyMaterial {
    /// The material's keys as a TOML table (they reproduce it exactly).
    pub fn to_toml_value(&self) -> PyResult<toml::Value> {
        toml::Value::try_from(MaterialSpec::from_material(&self.m))
            .map_err(|e| input_msg(format!("the material's keys: {e}")))
    }
}

fn spec_of(v: toml::Value, file: &str) -> Result<Material, SpecError> {
    let spec: MaterialSpec = v.try_into().map_err(|e| SpecError::parse(file, e))?;
    spec.validate(file, "")
}

/// A material argument: a `seaice.Material`, a preset name or a material file path (as the CLI's
/// `--material`). `arg` names the argument in errors.
pub fn material_arg(obj: &Bound<'_, PyAny>, arg: &str) -> PyResult<Material> {
    if let Ok(m) = obj.cast::<PyMaterial>() {
        return Ok(m.get().m);
    }
    let path = if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        if let Some(m) = Material::preset(s) {
            return Ok(m);
        }
        if !(s.ends_with(".toml") || Path::new(s).exists()) {
            return Err(input_msg(format!(
                "{arg} = {s:?}: a preset ({}), the path of a material .toml file, or a seaice.Material",
                Material::PRESETS.join(", ")
            )));
        }
        s.into()
    } else if let Ok(p) = obj.extract::<std::path::PathBuf>() {
        p
    } else {
        return Err(input_msg(format!(
            "{arg}: a seaice.Material, a preset name or a material .toml path, got {}",
            type_name(obj)
        )));
    };
    load_material_file(&path).map_err(input)
}

/// The decohesive parameters of `m`, or the CLI's error for the other models (`arg` names the
/// argument).
pub fn decohesive(m: &Material, arg: &str) -> PyResult<DecohesiveParams> {
    match m {
        Material::Decohesive { params, .. } => Ok(*params),
        Material::Elastic { .. } => Err(input_msg(format!(
            "{arg}: an elastic material has no failure surface; give a decohesive one (e.g. table3)"
        ))),
        Material::ViscousPlastic { .. } => Err(input_msg(format!(
            "{arg}: a viscous-plastic material's yield curve is the ellipse (seaice.ellipse); give a decohesive one (e.g. table3)"
        ))),
    }
}

fn model_name(m: &Material) -> &'static str {
    match m {
        Material::Elastic { .. } => "elastic",
        Material::Decohesive { .. } => "decohesive",
        Material::ViscousPlastic { .. } => "viscous-plastic",
    }
}

/// Three numbers `(xx, yy, xy)` from a sequence or a numpy array; `what` names them.
pub fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    // a contiguous float64 vector is read directly (a copy of its three values, without the
    // borrow tracking of `PyReadonlyArray`, which would be most of the cost of a call); anything
    // else as a sequence of three numbers
    let direct = obj
        .cast::<PyArray1<f64>>()
        .ok()
        .and_then(|a| a.to_vec().ok())
        .and_then(|v| <[f64; 3]>::try_from(v).ok());
    let v = direct.or_else(|| obj.extract::<[f64; 3]>().ok());
    let v = v.ok_or_else(|| {
        input_msg(format!(
            "{what}: three tensor components (xx, yy, xy) expected, got {}",
            obj.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| type_name(obj))
        ))
    })?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(input_msg(format!("{what} = {v:?}: must be finite")));
    }
    Ok(v)
}

#[pymethods]
impl PyMaterial {
    /// `Material(**keys)`: the keys of a material TOML file (`src/material/spec.rs`), e.g.
    /// `Material(preset="table3", flow="dissipative")`.
    #[new]
    #[pyo3(signature = (**keys))]
    fn new(keys: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let v = match keys {
            Some(k) => to_toml(k.as_any(), "")?,
            None => toml::Value::Table(Default::default()),
        };
        Ok(PyMaterial {
            m: spec_of(v, KEYS_NAME).map_err(input)?,
        })
    }

    /// A named preset: `table2` (seed Tables 1+2), `table3` (Tables 1+3), `elastic`,
    /// `elastic-nu0`, `hibler` (viscous-plastic).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        let mut t = toml::Table::new();
        t.insert("preset".into(), toml::Value::String(name.into()));
        Ok(PyMaterial {
            m: spec_of(toml::Value::Table(t), "Material.preset").map_err(input)?,
        })
    }

    /// A material from a TOML file (path), TOML text (a `str` with a newline or `=`) or a dict.
    #[staticmethod]
    fn from_toml(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = match Source::of(source, "Material.from_toml")? {
            Source::File(p) => load_material_file(&p),
            Source::Text(t) => toml::from_str::<toml::Value>(&t)
                .map_err(|e| SpecError::parse(TEXT_NAME, e))
                .and_then(|v| spec_of(v, TEXT_NAME)),
            Source::Tree(v) => spec_of(v, DICT_NAME),
        };
        Ok(PyMaterial {
            m: m.map_err(input)?,
        })
    }

    /// Names accepted by `Material.preset`.
    #[classattr]
    #[allow(non_snake_case)]
    fn PRESETS() -> Vec<&'static str> {
        Material::PRESETS.to_vec()
    }

    /// `"elastic"`, `"decohesive"` or `"viscous-plastic"`.
    #[getter]
    fn model(&self) -> &'static str {
        model_name(&self.m)
    }

    /// The keys that reproduce the material exactly (those of a material TOML file).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        from_toml(py, &self.to_toml_value()?)
    }

    /// The material as the text of a material TOML file.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&MaterialSpec::from_material(&self.m))
            .map_err(|e| input_msg(format!("the material's keys: {e}")))
    }

    /// Strengths (Pa, positive magnitudes) of the intact decohesive surface (f_n = 1), the
    /// columns of the CLI's `strengths.csv`: `uniaxial_tension`, `uniaxial_compression`,
    /// `pure_shear`, `equibiaxial_tension`; `None` for one the surface does not reach.
    fn strengths(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        let p = decohesive(&self.m, "Material.strengths")?;
        let s = py.detach(|| Strengths::of(&p));
        let d = PyDict::new(py);
        for (k, v) in Strengths::NAMES.iter().zip(s.as_array()) {
            d.set_item(k, v)?;
        }
        Ok(d.unbind())
    }

    /// One constitutive update: the state after the strain increment `dstrain` (tensor
    /// components `(xx, yy, xy)`, -) at a point of regularisation length `length` (m) over the
    /// time step `dt` (s; needed by the rate-dependent viscous-plastic model only). `state`
    /// (default: unstressed, uncracked) is left unchanged; the new state is returned.
    #[pyo3(signature = (state, dstrain, length, dt=None))]
    fn update(
        &self,
        state: Option<PyRef<'_, PyState>>,
        dstrain: &Bound<'_, PyAny>,
        length: f64,
        dt: Option<f64>,
    ) -> PyResult<PyState> {
        let de = vec3(dstrain, "dstrain")?;
        let dt = match dt {
            Some(dt) => dt,
            None if self.m.is_rate_dependent() => {
                return Err(input_msg(
                    "dt: the viscous-plastic model needs the time step (s) of the increment (its strain rate is dstrain/dt)",
                ));
            }
            None => 1.0,
        };
        let mut s = state.map(|s| s.s).unwrap_or_default();
        self.m
            .update(&mut s, Sym2::new(de[0], de[1], de[2]), dt, length)
            .map_err(crate::errors::material)?;
        Ok(PyState { s })
    }

    /// The largest failure-function value at the state (-): `F` of the history (0 on the
    /// surface, < 0 inside; -1 for an elastic material).
    fn failure(&self, state: PyRef<'_, PyState>) -> f64 {
        seaice::driver::point_f(&self.m, &state.s)
    }

    /// Pickling (and copying): the material is rebuilt from its keys, exactly.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((
            slf.get_type().getattr("from_toml")?,
            (slf.get().to_toml()?,),
        ))
    }

    fn __repr__(&self) -> PyResult<String> {
        let keys = MaterialSpec::from_material(&self.m);
        let v = toml::Value::try_from(keys).map_err(|e| input_msg(e.to_string()))?;
        let inner = match v {
            toml::Value::Table(t) => t
                .iter()
                .map(|(k, x)| format!("{k}={x}"))
                .collect::<Vec<_>>()
                .join(", "),
            other => other.to_string(),
        };
        Ok(format!("seaice.Material({inner})"))
    }
}

/// The state of one material point: Cauchy stress (Pa), its cracks, compactness and thickness.
/// Immutable: `Material.update` returns a new one.
#[pyclass(name = "State", module = "seaice", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyState {
    pub s: PointState,
}

#[pymethods]
impl PyState {
    /// `State(stress=(0, 0, 0), compactness=1, thickness=1)`: an uncracked point with the stress
    /// `(xx, yy, xy)` (Pa), ice compactness (-, in (0, 1]) and thickness (m).
    #[new]
    #[pyo3(signature = (stress=None, compactness=1.0, thickness=1.0))]
    fn new(stress: Option<&Bound<'_, PyAny>>, compactness: f64, thickness: f64) -> PyResult<Self> {
        let s = match stress {
            Some(s) => vec3(s, "stress")?,
            None => [0.0; 3],
        };
        if !(compactness > 0.0 && compactness <= 1.0) {
            return Err(input_msg(format!(
                "compactness = {compactness}: must lie in (0, 1]"
            )));
        }
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(input_msg(format!(
                "thickness = {thickness}: must be finite and > 0"
            )));
        }
        Ok(PyState {
            s: PointState {
                stress: Sym2::new(s[0], s[1], s[2]),
                compactness,
                thickness,
                ..Default::default()
            },
        })
    }

    /// Cauchy stress `[xx, yy, xy]` (Pa).
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = self.s.stress;
        PyArray1::from_slice(py, &[s.xx, s.yy, s.xy])
    }

    /// Principal stresses `(s1, s2)` (Pa, s1 >= s2) and the angle of s1 from +x (deg).
    #[getter]
    fn principal(&self) -> (f64, f64, f64) {
        let p = self.s.stress.principal();
        (p.s1, p.s2, p.angle.to_degrees())
    }

    #[getter]
    fn n_cracks(&self) -> u8 {
        self.s.n_cracks
    }

    /// The live cracks: `angle_deg` (normal from +x), `un`, `ut`, `uc` (m), `broken` (fully open
    /// now or before), `dissipation` (J/m3).
    #[getter]
    fn cracks(&self, py: Python<'_>) -> PyResult<Vec<Py<PyDict>>> {
        self.s
            .live_cracks()
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("angle_deg", c.angle.to_degrees())?;
                d.set_item("un", c.un)?;
                d.set_item("ut", c.ut)?;
                d.set_item("uc", c.uc)?;
                d.set_item("broken", c.broken)?;
                d.set_item("dissipation", c.dissipation)?;
                Ok(d.unbind())
            })
            .collect()
    }

    /// Energy density dissipated by the cracks (J/m3).
    #[getter]
    fn dissipation(&self) -> f64 {
        self.s.dissipation()
    }

    #[getter]
    fn compactness(&self) -> f64 {
        self.s.compactness
    }

    #[getter]
    fn thickness(&self) -> f64 {
        self.s.thickness
    }

    /// Pickling (and copying): the state from its numbers, exactly.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let s = slf.get().s;
        let cracks = s
            .cracks
            .iter()
            .map(|c| (c.angle, c.un, c.ut, c.broken, c.dissipation, c.uc))
            .collect();
        let numbers = [
            s.stress.xx,
            s.stress.yy,
            s.stress.xy,
            s.compactness,
            s.thickness,
        ];
        Ok((
            slf.get_type().getattr("_restore")?,
            (cracks, numbers, s.n_cracks),
        ))
    }

    #[staticmethod]
    fn _restore(cracks: CrackParts, numbers: [f64; 5], n_cracks: u8) -> PyResult<Self> {
        let mut s = PointState {
            stress: Sym2::new(numbers[0], numbers[1], numbers[2]),
            compactness: numbers[3],
            thickness: numbers[4],
            n_cracks: n_cracks.min(MAX_CRACKS as u8),
            ..Default::default()
        };
        for (c, p) in s.cracks.iter_mut().zip(cracks) {
            *c = Crack {
                angle: p.0,
                un: p.1,
                ut: p.2,
                broken: p.3,
                dissipation: p.4,
                uc: p.5,
            };
        }
        Ok(PyState { s })
    }

    fn __repr__(&self) -> String {
        let s = self.s.stress;
        format!(
            "seaice.State(stress=[{}, {}, {}] Pa, {} crack(s), dissipation {} J/m3)",
            s.xx,
            s.yy,
            s.xy,
            self.s.n_cracks,
            self.s.dissipation() + 0.0 // (+ 0.0: no "-0")
        )
    }
}

/// Benchmark helper (`examples/call_cost.py`): the mean wall time (s) of `n` updates of `state`
/// by `dstrain` in a Rust loop (each from the same state), to set the cost of a call through
/// Python against.
#[pyfunction]
#[pyo3(signature = (material, state, dstrain, length, n))]
pub fn _update_seconds(
    py: Python<'_>,
    material: PyRef<'_, PyMaterial>,
    state: PyRef<'_, PyState>,
    dstrain: &Bound<'_, PyAny>,
    length: f64,
    n: u64,
) -> PyResult<f64> {
    let de = vec3(dstrain, "dstrain")?;
    let de = Sym2::new(de[0], de[1], de[2]);
    let (m, s0) = (material.m, state.s);
    let r = py.detach(|| {
        let t0 = std::time::Instant::now();
        for _ in 0..n {
            let mut s = std::hint::black_box(s0);
            m.update(&mut s, std::hint::black_box(de), 1.0, length)?;
            std::hint::black_box(s);
        }
        Ok(t0.elapsed().as_secs_f64() / n.max(1) as f64)
    });
    r.map_err(crate::errors::material)
}
