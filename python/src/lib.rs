//! Python bindings of `seaice` (PyO3 + numpy), built with maturin into the package `seaice`
//! (`python/python/seaice/`, which wraps this module `seaice._seaice`). numpy in and out, SI
//! units, the names of the CLI and of the TOML files; errors are `seaice.errors` exceptions with
//! the CLI's one-line messages. See python/README.md.

mod convert;
mod envelope;
mod errors;
mod material;
mod point;
mod sim;

use pyo3::prelude::*;

#[pymodule]
fn _seaice(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<material::PyMaterial>()?;
    m.add_class::<material::PyState>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_function(wrap_pyfunction!(point::point, m)?)?;
    m.add_function(wrap_pyfunction!(envelope::envelope, m)?)?;
    m.add_function(wrap_pyfunction!(envelope::ellipse, m)?)?;
    m.add_function(wrap_pyfunction!(envelope::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run, m)?)?;
    m.add_function(wrap_pyfunction!(material::_update_seconds, m)?)?;
    Ok(())
}
