//! `talus.run`: a scenario run as `talus run` runs it, into its run folder, with the progress
//! shown and Python observers called at its output times.

use crate::errors::run_error;
use crate::observer::{Interrupt, PyObserver, Raised};
use crate::scenario::PyScenario;
use pyo3::prelude::*;
use std::path::PathBuf;
use talus::run::{run_loaded, RunOptions};
use talus_core::Observer;

/// Runs `scenario` (a `talus.Scenario` or a path) as `talus run` does and returns the run
/// folder: the preparation if the scenario has one (or the prepared packing reused), the run,
/// `summary.json`, the observers' files, checkpoints and the report. `out`: the run folder
/// (default `runs/<name>`); `threads`: solver threads (0: one per core); `quiet`: no progress
/// bar (else drawn on the terminal's stderr, or a line a minute without one); `fresh`: pour
/// again; `from_checkpoint`: start from a checkpoint; `prepared`: start from another run's
/// `prepared.json`; `observers`: Python callables, each called with a `talus.View` at every
/// output time (every `output_interval` of simulated time). The interpreter is released while
/// the run steps; Ctrl-C stops it at the next output time.
#[pyfunction]
#[pyo3(signature = (scenario, out = None, threads = 0, quiet = false, fresh = false,
                    from_checkpoint = None, prepared = None, observers = Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    scenario: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
    threads: usize,
    quiet: bool,
    fresh: bool,
    from_checkpoint: Option<PathBuf>,
    prepared: Option<PathBuf>,
    observers: Vec<Py<PyAny>>,
) -> PyResult<PathBuf> {
    let py = scenario.py();
    let loaded = PyScenario::loaded_of(scenario)?;
    let opts = RunOptions {
        out,
        quiet,
        from: from_checkpoint,
        fresh,
        prepared,
        threads,
    };
    let raised: Raised = Default::default();
    let mut extra: Vec<Box<dyn Observer>> = vec![Box::new(Interrupt {
        raised: raised.clone(),
    })];
    for callback in observers {
        extra.push(Box::new(PyObserver {
            callback,
            raised: raised.clone(),
        }));
    }
    let result = py.detach(|| run_loaded(&loaded, &opts, extra));
    // A Python error (an observer's, Ctrl-C) is raised as itself.
    if let Some(e) = raised.lock().ok().and_then(|mut r| r.take()) {
        return Err(e);
    }
    result.map_err(|f| run_error(py, f.message, f.code))
}
