//! Observers: measurements that plugins attach to a run.
//!
//! The run calls, in this order and at these points only: [`Observer::start`] once before the
//! first step; [`Observer::after_step`] after every step (only for observers whose
//! [`Observer::every_step`] is true, since it costs a call per step); [`Observer::sample`] at
//! every output time, after the ECS world was synchronised; [`Observer::save`] when a checkpoint
//! is taken; [`Observer::finish`] once at the end. A run resumed into its own folder calls
//! [`Observer::resume`] instead of [`Observer::start`].

use crate::params::{ParamSpec, Params};
use crate::simulation::Simulation;
use crate::Real;
use std::path::Path;

pub use crate::views::{StepView, SubContactView};

/// A measurement attached to a run.
pub trait Observer: Send {
    /// Called once before the first step; `out_dir` is the run's output folder.
    fn start(&mut self, _sim: &Simulation, _out_dir: &Path) -> std::io::Result<()> {
        Ok(())
    }
    /// What this observer needs to go on from the current time as the uninterrupted run would,
    /// kept in every checkpoint of a run under the observer's name (on a synchronised world,
    /// after [`Observer::sample`]). Keep it small: counters, sums, a
    /// [`crate::output::FileMark`] of each growing file, never the outputs themselves. `None`
    /// (the default): nothing to keep.
    fn save(&self) -> Option<serde_json::Value> {
        None
    }
    /// Called instead of [`Observer::start`] when a run resumes from a checkpoint into the
    /// folder of the run that wrote it: keep the outputs up to the current time (dropping what
    /// the interrupted run wrote after it), and append from there as the uninterrupted run
    /// would. `run` is where that run started; `saved` is what [`Observer::save`] returned when
    /// the checkpoint was taken (`None` if it returned nothing or the checkpoint predates it).
    /// `Ok(false)`: this observer cannot (the resume is refused before the first step).
    fn resume(
        &mut self,
        _sim: &Simulation,
        _out_dir: &Path,
        _run: &crate::snapshot::RunRecord,
        _saved: Option<&serde_json::Value>,
    ) -> std::io::Result<bool> {
        Ok(false)
    }
    /// Whether [`Observer::after_step`] must be called after every step.
    fn every_step(&self) -> bool {
        false
    }
    /// Called after every step when [`Observer::every_step`] is true.
    fn after_step(&mut self, _view: &StepView<'_>) {}
    /// Called at every output time, on a synchronised world.
    fn sample(&mut self, _sim: &Simulation) -> std::io::Result<()> {
        Ok(())
    }
    /// Called once at the end of the run; write and flush files here.
    fn finish(&mut self, _sim: &Simulation) -> std::io::Result<()> {
        Ok(())
    }
}

/// What [`Observer::save`] kept, read back as `T`: `None` if nothing was kept or it is not a
/// `T` (a checkpoint of another version), and the observer then refuses the resume.
pub fn read_saved<T: serde::de::DeserializeOwned>(saved: Option<&serde_json::Value>) -> Option<T> {
    saved.and_then(|v| T::deserialize(v).ok())
}

/// An observer as registered by a plugin.
pub struct ObserverPlugin {
    /// Name used in scenarios (`observers: [(name: "energy")]`).
    pub name: &'static str,
    /// The crate that registers it: `origin: talus_core::origin!()`.
    pub origin: crate::registry::Origin,
    /// One line on what it measures and which files it writes.
    pub summary: &'static str,
    /// Its parameters, in SI units.
    pub params: &'static [ParamSpec],
    /// Builds the observer from checked parameters.
    pub build: fn(&Params) -> Result<Box<dyn Observer>, String>,
}

inventory::collect!(ObserverPlugin);

/// Every registered observer, sorted by name, or the error that names the crates of a name
/// registered twice. Read once and cached.
pub fn observers() -> Result<&'static [&'static ObserverPlugin], String> {
    static OBSERVERS: std::sync::OnceLock<Result<Vec<&'static ObserverPlugin>, String>> =
        std::sync::OnceLock::new();
    OBSERVERS
        .get_or_init(|| {
            crate::registry::sorted_unique(
                "observer",
                inventory::iter::<ObserverPlugin>,
                |p| p.name,
                |p| p.origin,
            )
        })
        .as_deref()
        .map_err(Clone::clone)
}

/// Builds the observer `name` from raw parameter values, or says why not (listing known names).
pub fn build_observer(
    name: &str,
    given: &std::collections::BTreeMap<String, Real>,
) -> Result<Box<dyn Observer>, String> {
    let all = observers()?;
    let plugin = all.iter().find(|p| p.name == name).ok_or_else(|| {
        let known: Vec<_> = all.iter().map(|p| p.name).collect();
        format!(
            "unknown observer `{name}`; known observers: {}",
            known.join(", ")
        )
    })?;
    let params =
        Params::check(plugin.params, given).map_err(|e| format!("observer `{name}`: {e}"))?;
    (plugin.build)(&params).map_err(|e| format!("observer `{name}`: {e}"))
}
