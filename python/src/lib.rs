//! The extension module `talus._talus` of the talus Python package: scenarios read, edited and
//! checked ([`scenario`]), runs as `talus run` makes them ([`run`]), simulations stepped from
//! Python with their state as numpy arrays ([`simulation`], [`views`]) and observers written in
//! Python ([`observer`]). The pure-Python part (`python/talus/`) reads run folders.

pub mod errors;
pub mod observer;
pub mod run;
pub mod scenario;
pub mod simulation;
pub mod views;

use pyo3::prelude::*;

#[pymodule]
fn _talus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Keeps every plugin (contact laws, observers) linked, and refuses two of one name.
    talus_plugins::link();
    talus_core::check_registries().map_err(pyo3::exceptions::PyImportError::new_err)?;
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<views::Bodies>()?;
    m.add_class::<views::Contacts>()?;
    m.add_class::<views::Supports>()?;
    m.add_class::<observer::View>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    Ok(())
}
