//! Observers written in Python: a callable given the views of the bodies and contacts, called
//! at a run's output times (`talus.run`) or every N steps (`Simulation.observe`).

use crate::views::{bodies, contacts, Bodies, Contacts};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};
use talus_core::{Observer, Simulation};

/// What a Python observer is given: the state of the simulation after a step.
///
/// `time` (s) and `steps` (steps done since the simulation began); `bodies` (`talus.Bodies`:
/// ids, positions, orientations, velocities, angular velocities, masses, inertia, net contact
/// forces and torques of the free bodies, SI units); `contacts` (`talus.Contacts`: every active
/// contact point with its bodies, point, normal, overlap and forces).
#[pyclass(name = "View", module = "talus", frozen, get_all)]
pub struct View {
    /// Simulated time (s).
    pub time: f64,
    /// Steps done since the simulation began.
    pub steps: u64,
    /// The free bodies.
    pub bodies: Py<Bodies>,
    /// The active contact points.
    pub contacts: Py<Contacts>,
}

/// The view of `sim` (its world synchronised).
pub fn view(py: Python<'_>, sim: &Simulation) -> PyResult<Py<View>> {
    Py::new(
        py,
        View {
            time: sim.time(),
            steps: sim.steps(),
            bodies: Py::new(py, bodies(py, sim))?,
            contacts: Py::new(py, contacts(py, sim))?,
        },
    )
}

/// The first Python error raised in a callback during a run, kept to be raised again when the
/// run returns (the run itself only sees an output error).
pub type Raised = Arc<Mutex<Option<PyErr>>>;

/// A Python callable as a talus observer: called with a `View` at every output time.
pub struct PyObserver {
    /// The callable.
    pub callback: Py<PyAny>,
    /// Where its error is kept.
    pub raised: Raised,
}

impl Observer for PyObserver {
    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        Python::attach(|py| {
            let called = view(py, sim).and_then(|v| self.callback.call1(py, (v,)));
            called.map(drop).map_err(|e| keep(&self.raised, e))
        })
    }
}

/// Stops a run at its next output time when Python has a pending signal (Ctrl-C).
pub struct Interrupt {
    /// Where the KeyboardInterrupt is kept.
    pub raised: Raised,
}

impl Observer for Interrupt {
    fn sample(&mut self, _sim: &Simulation) -> std::io::Result<()> {
        Python::attach(|py| py.check_signals().map_err(|e| keep(&self.raised, e)))
    }
}

/// Keeps the first of the errors raised and returns the output error that stops the run.
fn keep(raised: &Raised, e: PyErr) -> std::io::Error {
    let msg = e.to_string();
    if let Ok(mut slot) = raised.lock() {
        slot.get_or_insert(e);
    }
    std::io::Error::other(format!("a Python observer raised {msg}"))
}
