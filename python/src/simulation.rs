//! `talus.Simulation`: a scenario built and stepped from Python, its state read as numpy
//! arrays, its energy budget, checkpoints written and restored, and Python observers called
//! every N steps.

use crate::errors::{run_error, scenario_error};
use crate::observer::view;
use crate::scenario::PyScenario;
use crate::views::{self, Bodies, Contacts, Supports};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use talus_core::snapshot::RunRecord;
use talus_core::Simulation;
use talus_scenario::checkpoint;

/// Most steps done with the interpreter released before Python's signals (Ctrl-C) are checked.
const STEPS_PER_CHECK: u64 = 2000;

/// A scenario's simulation, stepped from Python.
///
/// `Simulation(scenario, threads=0, preparation=False)`: builds the scenario (a
/// `talus.Scenario` or a path) as `talus run` does, checked the same way (raises
/// `talus.ScenarioError`), with `threads` solver threads (0: one per core; results are
/// bit-identical whatever the number). `preparation=True` builds the scenario's preparation (the
/// pour: its gravity, laws and supports) instead of the run. The scenario's own observers are
/// not attached (`talus.run` runs them); Python observers are, with `observe`.
#[pyclass(name = "Simulation", module = "talus")]
pub struct PySimulation {
    sim: Simulation,
    /// Where the energy budget started: total and potential energy (J).
    record: RunRecord,
    /// Python observers with their period (steps).
    observers: Vec<(Py<PyAny>, u64)>,
}

fn record_of(sim: &Simulation) -> RunRecord {
    let b = sim.budget();
    RunRecord {
        start_time: sim.time(),
        start_steps: sim.steps(),
        initial_total: b.total(),
        initial_potential: b.potential,
        worst_balance: 0.0,
        energy_drop: 0.0,
        overlaps: Default::default(),
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scenario, threads = 0, preparation = false))]
    fn new(scenario: &Bound<'_, PyAny>, threads: usize, preparation: bool) -> PyResult<Self> {
        let py = scenario.py();
        let loaded = PyScenario::loaded_of(scenario)?;
        let built = py
            .detach(|| {
                if preparation {
                    loaded.build_preparation()
                } else {
                    loaded.build()
                }
            })
            .map_err(|e| scenario_error(py, &e))?;
        let mut sim = built.sim;
        sim.set_threads(threads)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let record = record_of(&sim);
        Ok(PySimulation {
            sim,
            record,
            observers: Vec::new(),
        })
    }

    /// Advances by `steps` time steps of `dt` seconds, calling each Python observer at every
    /// step count that is a multiple of its period. The interpreter is released while the
    /// solver steps; Ctrl-C stops between two groups of steps (KeyboardInterrupt).
    fn advance(&mut self, py: Python<'_>, steps: u64) -> PyResult<()> {
        let mut left = steps;
        while left > 0 {
            let now = self.sim.steps();
            let to_next = self
                .observers
                .iter()
                .map(|(_, every)| every - now % every)
                .min()
                .unwrap_or(u64::MAX);
            let n = left.min(to_next).min(STEPS_PER_CHECK);
            let sim = &mut self.sim;
            py.detach(|| sim.advance(n, &mut []));
            left -= n;
            let now = self.sim.steps();
            if self
                .observers
                .iter()
                .any(|(_, every)| now.is_multiple_of(*every))
            {
                let v = view(py, &self.sim)?;
                for (callback, every) in &self.observers {
                    if now.is_multiple_of(*every) {
                        callback.call1(py, (v.clone_ref(py),))?;
                    }
                }
            }
            py.check_signals()?;
        }
        Ok(())
    }

    /// Calls `callback(view)` (a `talus.View`) every `every` steps of `advance` (at step counts
    /// that are multiples of `every`).
    #[pyo3(signature = (callback, every))]
    fn observe(&mut self, callback: Py<PyAny>, every: u64) -> PyResult<()> {
        if every == 0 {
            return Err(PyValueError::new_err("`every` is a number of steps, >= 1"));
        }
        self.observers.push((callback, every));
        Ok(())
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Steps done since the simulation began.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.steps()
    }

    /// The time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.settings().dt
    }

    /// Solver threads.
    #[getter]
    fn threads(&self) -> usize {
        self.sim.threads()
    }

    /// The material names, in the order of the scenario's `materials`.
    #[getter]
    fn materials(&self) -> Vec<String> {
        self.sim.materials().to_vec()
    }

    /// The free bodies now (`talus.Bodies`: arrays in SI units, one row per body, id order).
    fn bodies(&self, py: Python<'_>) -> PyResult<Py<Bodies>> {
        Py::new(py, views::bodies(py, &self.sim))
    }

    /// The supports still present (`talus.Supports`).
    fn supports(&self, py: Python<'_>) -> PyResult<Py<Supports>> {
        Py::new(py, views::supports(py, &self.sim))
    }

    /// The active contact points now (`talus.Contacts`: bodies, points, normals, overlaps,
    /// normal and tangential forces in SI units).
    fn contacts(&self, py: Python<'_>) -> PyResult<Py<Contacts>> {
        Py::new(py, views::contacts(py, &self.sim))
    }

    /// Centres of mass of the free bodies, (n, 3) float64, m (id order; a fresh copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        views::bodies(py, &self.sim).positions.into_bound(py)
    }

    /// Orientations of the free bodies' principal frames, (n, 4) quaternions (w, x, y, z).
    #[getter]
    fn orientations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        views::bodies(py, &self.sim).orientations.into_bound(py)
    }

    /// Velocities of the free bodies' centres of mass, (n, 3) float64, m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        views::bodies(py, &self.sim).velocities.into_bound(py)
    }

    /// Angular velocities of the free bodies, (n, 3) float64, rad/s.
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        views::bodies(py, &self.sim)
            .angular_velocities
            .into_bound(py)
    }

    /// Ids of the free bodies, (n,) int64, in the order of the other arrays.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        views::bodies(py, &self.sim).ids.into_bound(py)
    }

    /// The energy budget now (a dict, J): potential, kinetic (x, y, z), rotation, stored
    /// elastic, dissipation per material pair and mechanism (normal, friction, rolling), their
    /// total, and the balance error (total - total at the start) with the released energy it
    /// is judged against. The start is the construction, or the start recorded in a restored
    /// checkpoint.
    fn budget<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        views::budget(
            py,
            &self.sim.budget(),
            self.record.initial_total,
            self.record.initial_potential,
        )
    }

    /// Writes a checkpoint of the whole state (bodies, contacts and their histories, ledger,
    /// clock, and where the energy budget started) to `path` (JSON, as `talus run` writes).
    fn save_checkpoint(&mut self, path: PathBuf) -> PyResult<()> {
        let mut snap = self.sim.snapshot();
        snap.run = Some(self.record);
        checkpoint::write(&path, &snap).map_err(PyOSError::new_err)
    }

    /// Restores the state of a checkpoint (`checkpoint.json`, `final.json`, `prepared.json` of a
    /// run, or one written by `save_checkpoint`), checked against this simulation's scenario;
    /// the next steps are bit-identical to those the saved simulation would have made.
    fn restore(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let snap = checkpoint::read(&path).map_err(PyOSError::new_err)?;
        self.sim
            .restore(&snap)
            .map_err(|e| run_error(py, format!("{}: {e}", path.display()), 2))?;
        self.record = snap.run.unwrap_or_else(|| record_of(&self.sim));
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "talus.Simulation(t = {} s, {} steps, dt = {:e} s)",
            self.sim.time(),
            self.sim.steps(),
            self.sim.settings().dt
        )
    }
}
