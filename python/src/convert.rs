//! Python values to TOML trees and back; where an input comes from (a file, TOML text, a dict).

use crate::errors::input_msg;
use crate::material::PyMaterial;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// Names of inputs that are not files, in messages (in place of the file name).
pub const TEXT_NAME: &str = "<string>";
pub const DICT_NAME: &str = "<dict>";

/// An input given as a TOML file, TOML text or a dict (a TOML tree).
pub enum Source {
    File(PathBuf),
    Text(String),
    Tree(toml::Value),
}

impl Source {
    /// `obj` as an input: a `str` holding a newline or `=` is TOML text, any other `str` (and an
    /// `os.PathLike`) a file path, a dict the keys of such a file. `what` names the argument.
    pub fn of(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Source> {
        if let Ok(s) = obj.cast::<PyString>() {
            let s = s.to_str()?;
            return Ok(if s.contains(['\n', '=']) {
                Source::Text(s.to_string())
            } else {
                Source::File(PathBuf::from(s))
            });
        }
        if obj.is_instance_of::<PyDict>() {
            return Ok(Source::Tree(to_toml(obj, "")?));
        }
        if let Ok(p) = obj.extract::<PathBuf>() {
            return Ok(Source::File(p));
        }
        Err(input_msg(format!(
            "{what}: a path, TOML text or a dict, got {}",
            type_name(obj)
        )))
    }

    /// The name of the input in messages: the path as given, `<string>` or `<dict>`.
    pub fn name(&self) -> String {
        match self {
            Source::File(p) => p.display().to_string(),
            Source::Text(_) => TEXT_NAME.into(),
            Source::Tree(_) => DICT_NAME.into(),
        }
    }
}

pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn key_of(parent: &str, k: &str) -> String {
    if parent.is_empty() {
        k.to_string()
    } else {
        format!("{parent}.{k}")
    }
}

/// A Python value as a TOML value: bool, int, float, str, `os.PathLike` (its path), a
/// `seaice.Material` (its keys), numpy scalars and arrays (through `tolist`), lists, tuples and
/// dicts with string keys. `key` (dotted) names the value in errors.
pub fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    use toml::Value as V;
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(V::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(V::Integer).map_err(|_| {
            input_msg(format!(
                "key `{key}` = {}: an integer beyond 64 bits",
                obj.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(V::Float(obj.extract::<f64>()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(V::String(s.to_str()?.to_string()));
    }
    if let Ok(m) = obj.cast::<PyMaterial>() {
        return m.get().to_toml_value();
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(k) = k.cast::<PyString>() else {
                return Err(input_msg(format!(
                    "key `{}`: the keys of a table are strings, got {}",
                    key_of(key, "?"),
                    type_name(&k)
                )));
            };
            let k = k.to_str()?.to_string();
            let sub = key_of(key, &k);
            t.insert(k, to_toml(&v, &sub)?);
        }
        return Ok(V::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_toml(&v?, &key_of(key, &i.to_string()))?);
        }
        return Ok(V::Array(a));
    }
    if obj.hasattr("__fspath__")? {
        let p: PathBuf = obj.extract()?;
        return Ok(V::String(p.display().to_string()));
    }
    // numpy scalars and arrays
    if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        return to_toml(&obj.call_method0("tolist")?, key);
    }
    Err(input_msg(format!(
        "key `{key}` = {}: no TOML value (give numbers, strings, booleans, lists or dicts)",
        obj.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| type_name(obj))
    )))
}

/// A TOML value as a Python value (tables as dicts, arrays as lists, datetimes as strings).
pub fn from_toml(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    use toml::Value as V;
    Ok(match v {
        V::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        V::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        V::Float(f) => f.into_pyobject(py)?.into_any().unbind(),
        V::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        V::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        V::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any().unbind()
        }
        V::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// Overrides of scene keys: a dict `{"grid.cell": 2500.0, ...}` or a list of `"KEY=VALUE"`
/// strings (as `seaice run --set`), as `KEY=VALUE` strings whose values are TOML.
pub fn overrides(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    if obj.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut v = Vec::new();
        for (k, x) in d.iter() {
            let Ok(k) = k.cast::<PyString>() else {
                return Err(input_msg(format!(
                    "overrides: keys are dotted scene keys such as \"grid.cell\", got {}",
                    type_name(&k)
                )));
            };
            let k = k.to_str()?;
            v.push(format!("{k}={}", to_toml(&x, k)?));
        }
        return Ok(v);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        return obj
            .try_iter()?
            .map(|x| {
                x?.extract::<String>().map_err(|_| {
                    input_msg("overrides: a dict {KEY: VALUE} or a list of \"KEY=VALUE\" strings")
                })
            })
            .collect();
    }
    Err(input_msg(format!(
        "overrides: a dict {{KEY: VALUE}} or a list of \"KEY=VALUE\" strings, got {}",
        type_name(obj)
    )))
}
