//! Errors as Python exceptions (`seaice.errors`) carrying the one-line messages of the CLI.

use pyo3::PyErr;

pyo3::import_exception!(seaice.errors, InputError);
pyo3::import_exception!(seaice.errors, RunError);
pyo3::import_exception!(seaice.errors, Interrupted);

/// The message `seaice` prints after `error: ` for `e` and its causes.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    seaice::error::chain_message(e)
}

/// Bad input (a file, key or argument): `seaice.InputError`, a `ValueError`.
pub fn input(e: impl std::error::Error + 'static) -> PyErr {
    InputError::new_err(message(&e))
}

/// Bad input described by `msg`.
pub fn input_msg(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

/// A computation that failed (return mapping, mixed control, MPM step): `seaice.RunError`.
pub fn run_msg(msg: impl Into<String>) -> PyErr {
    RunError::new_err(msg.into())
}

/// A constitutive update's error: invalid arguments are input errors, the rest failures.
pub fn material(e: seaice::material::MaterialError) -> PyErr {
    use seaice::material::MaterialError as E;
    match e {
        E::InvalidLength { .. } | E::InvalidTimeStep { .. } | E::InvalidCompactness { .. } => {
            input(e)
        }
        _ => RunError::new_err(message(&e)),
    }
}
