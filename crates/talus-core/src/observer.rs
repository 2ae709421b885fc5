//! Observers: measurements that plugins attach to a run.
//!
//! The run calls, in this order and at these points only: [`Observer::start`] once before the
//! first step; [`Observer::after_step`] after every step (only for observers whose
//! [`Observer::every_step`] is true, since it costs a call per step); [`Observer::sample`] at
//! every output time, after the ECS world was synchronised; [`Observer::finish`] once at the end.

use crate::params::{ParamSpec, Params};
use crate::simulation::Simulation;
use crate::{Real, Vector};
use std::path::Path;

/// One active sub-contact as seen by [`Observer::after_step`], with what it did this step.
#[derive(Clone, Copy, Debug)]
pub struct SubContactView {
    /// Dense index of body `i` (see [`Simulation::entity_of`]).
    pub body_i: u32,
    /// Dense index of body `j`.
    pub body_j: u32,
    /// Material class of the pair (see [`crate::EnergyLedger::class`]).
    pub class: usize,
    /// Whether one of the two bodies is a support.
    pub with_support: bool,
    /// Contact point (m).
    pub point: Vector,
    /// Normal force magnitude (N).
    pub normal_force: Real,
    /// Energy dissipated in the normal direction during this step (J).
    pub dissipated_normal: Real,
    /// Energy dissipated by friction during this step (J).
    pub dissipated_friction: Real,
    /// Energy dissipated by rolling resistance during this step (J).
    pub dissipated_rolling: Real,
    /// Whether the sub-contact ended during this step (its last force is zero).
    pub ended: bool,
}

/// What an observer sees after each step.
pub struct StepView<'a> {
    /// Simulated time after the step (s).
    pub time: Real,
    /// Time step (s).
    pub dt: Real,
    pub(crate) sim: &'a crate::simulation::Solver,
}

impl StepView<'_> {
    /// Every sub-contact that was active at this step or ended in it, in the solver's fixed order.
    pub fn sub_contacts(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.sim.table.views()
    }
    /// The sub-contacts of [`StepView::sub_contacts`] folded in parallel: `fold` adds one to an
    /// accumulator started by `init`; one accumulator per fixed block of the solver's order is
    /// returned, in that order. Merged in that order, the result does not depend on the number
    /// of threads. For observers that look at every sub-contact at every step.
    pub fn fold_sub_contacts<T: Send>(
        &self,
        init: impl Fn() -> T + Sync,
        fold: impl Fn(&mut T, SubContactView) + Sync,
    ) -> Vec<T> {
        self.sim.table.fold_views(init, fold)
    }
    /// Position of the centre of mass of the body with dense index `i` (m).
    pub fn position(&self, i: u32) -> Vector {
        self.sim.position(i)
    }
}

/// A measurement attached to a run.
pub trait Observer: Send {
    /// Called once before the first step; `out_dir` is the run's output folder.
    fn start(&mut self, _sim: &Simulation, _out_dir: &Path) -> std::io::Result<()> {
        Ok(())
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

/// An observer as registered by a plugin.
pub struct ObserverPlugin {
    /// Name used in scenarios (`observers: [(name: "energy")]`).
    pub name: &'static str,
    /// One line on what it measures and which files it writes.
    pub summary: &'static str,
    /// Its parameters, in SI units.
    pub params: &'static [ParamSpec],
    /// Builds the observer from checked parameters.
    pub build: fn(&Params) -> Result<Box<dyn Observer>, String>,
}

inventory::collect!(ObserverPlugin);

/// Every registered observer, sorted by name.
pub fn observers() -> Vec<&'static ObserverPlugin> {
    let mut v: Vec<_> = inventory::iter::<ObserverPlugin>.into_iter().collect();
    v.sort_by_key(|p| p.name);
    v
}

/// Builds the observer `name` from raw parameter values, or says why not (listing known names).
pub fn build_observer(
    name: &str,
    given: &std::collections::BTreeMap<String, Real>,
) -> Result<Box<dyn Observer>, String> {
    let all = observers();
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
