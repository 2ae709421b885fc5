//! The exceptions of the package: `talus.ScenarioError` (a scenario that cannot be used, with
//! its file, line and column as the command line prints them) and `talus.RunError` (a run that
//! failed or that the watchdog stopped).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use talus_scenario::ScenarioError as Invalid;

pyo3::create_exception!(
    talus,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be used. `str(e)` is the command line's message \
     (`file:line:column: entry: what is wrong`); the attributes `file`, `line`, `column` \
     (1-based, None where unknown), `entry` (the field path) and `message` give its parts."
);

pyo3::create_exception!(
    talus,
    RunError,
    PyRuntimeError,
    "A run that failed (bad input found while building or running, an output that could not be \
     written) or that the watchdog stopped; the attribute `exit_code` is what `talus run` would \
     return (2 for bad input, 3 for the watchdog)."
);

/// The Python exception of a scenario error, its parts as attributes.
pub fn scenario_error(py: Python<'_>, e: &Invalid) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let v = err.value(py);
    let (line, column) = e.position.unzip();
    // Setting attributes on a fresh exception instance cannot fail but for memory.
    let _ = v.setattr("file", e.file.display().to_string());
    let _ = v.setattr("line", line);
    let _ = v.setattr("column", column);
    let _ = v.setattr("entry", e.entry.clone());
    let _ = v.setattr("message", e.message.clone());
    err
}

/// The Python exception of a failed run with its exit code.
pub fn run_error(py: Python<'_>, message: String, exit_code: u8) -> PyErr {
    let err = RunError::new_err(message);
    let _ = err.value(py).setattr("exit_code", exit_code);
    err
}
