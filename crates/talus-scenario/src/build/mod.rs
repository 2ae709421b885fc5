//! The building of a [`Simulation`] from a loaded scenario, step by step: the scalar settings,
//! the catalogue of materials and shapes ([`catalogue`]), the device's tilt ([`device`]), the
//! supports ([`supports`]), the free bodies ([`bodies`], [`lattice`]), the contact laws
//! ([`contacts`]), the observers, and the plan of the run with its watchdog ([`watchdog`]).
//!
//! Each step checks what it reads and fails with the place of the offending entry in the text;
//! the steps run in the order above, so that a scenario with several problems reports the first
//! one met in that order.

mod bodies;
mod catalogue;
mod contacts;
mod device;
mod lattice;
mod supports;
mod watchdog;

use crate::{family, numeric_map, quoted, v3, validate, Loaded, ScenarioError};
use std::collections::BTreeMap;
use talus_core::driver::RunPlan;
use talus_core::observer::{build_observer, Observer};
use talus_core::{Real, Simulation, SolverSettings};

/// Which phase of a scenario to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// The preparation of the packing (the pour).
    Preparation,
    /// The run proper.
    Run,
}

/// A simulation ready to run, with its observers and plan.
pub struct Built {
    /// The simulation, bodies and supports spawned, laws set.
    pub sim: Simulation,
    /// The observers, built from the registry.
    pub observers: Vec<Box<dyn Observer>>,
    /// Duration, output interval, stop criterion.
    pub plan: RunPlan,
    /// Critical time step (s), if there is a free body and a law.
    pub critical_dt: Option<Real>,
    /// The watchdog's settings.
    pub watchdog: talus_core::watchdog::WatchdogSettings,
    /// The families of blocks: their laws and what was drawn (for `summary.json`).
    pub families: Vec<family::FamilySummary>,
}

/// Whether `x` is a finite number above zero.
fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

impl Loaded {
    /// Builds the simulation: checks every name, value and domain, computes the mass properties
    /// of each free shape (in its principal frame), spawns everything and checks the time step.
    pub fn build(&self) -> Result<Built, ScenarioError> {
        self.build_phase(Phase::Run)
    }

    /// Builds the simulation of the preparation (the pour): its laws replace the run's for the
    /// pairs it lists, supports stay whatever their removal time, and its duration and rest
    /// criterion make the plan. An error if the scenario has no preparation.
    pub fn build_preparation(&self) -> Result<Built, ScenarioError> {
        self.build_phase(Phase::Preparation)
    }

    /// The steps of [`Loaded::build`] and [`Loaded::build_preparation`], in their order.
    fn build_phase(&self, phase: Phase) -> Result<Built, ScenarioError> {
        let s = &self.scenario;
        let prep = match phase {
            Phase::Run => None,
            Phase::Preparation => Some(s.preparation.as_ref().ok_or_else(|| {
                self.err(
                    "preparation".into(),
                    &[],
                    "the scenario has no `preparation`",
                )
            })?),
        };
        self.check_settings()?;
        let (catalogue, mut terrains) = self.catalogue()?;

        // The device's tilt about its hinge: a rigid rotation of what it moves.
        let tilt = self.device_tilt()?;
        let gravity = match phase {
            Phase::Preparation => self.preparation_gravity_turned(&tilt.turn),
            Phase::Run => v3(s.gravity),
        };
        let settings = SolverSettings {
            dt: s.dt,
            gravity,
            pair_margin: s.pair_margin,
            subcontact_margin: s.subcontact_margin,
        };
        let names: Vec<String> = s.materials.iter().map(|m| m.name.clone()).collect();
        let mut sim = Simulation::new(settings, names)
            .map_err(|e| self.err(String::new(), &[], e.to_string()))?;

        let support_materials =
            self.spawn_supports(&mut sim, &catalogue, &mut terrains, &tilt, prep.is_some())?;
        let shaken_until = self.shake(&mut sim, &tilt, prep)?;
        let (free_materials, families) = self.spawn_bodies(&mut sim, &catalogue, &tilt)?;
        self.set_laws(&mut sim, &catalogue, prep)?;
        self.check_coverage(&sim, free_materials, support_materials)?;
        let observers = self.observers()?;

        let critical_dt = sim.critical_time_step();
        sim.check_time_step()
            .map_err(|e| self.err("dt".into(), &["dt"], e.to_string()))?;
        // The preparation has its own duration and rest criterion.
        let (duration, rest) = match prep {
            Some(p) => (p.duration, &p.stop_at_rest),
            None => (s.duration, &s.stop_at_rest),
        };
        let plan = RunPlan {
            duration,
            output_interval: s.output_interval,
            // Not at rest while the box is shaken.
            rest_threshold: rest
                .as_ref()
                .map(|r| (r.kinetic_energy, r.after_s.max(shaken_until.unwrap_or(0.0)))),
        };
        let watchdog = self.watchdog()?;
        Ok(Built {
            sim,
            observers,
            plan,
            critical_dt,
            watchdog,
            families,
        })
    }

    /// Checks the numbers, the time settings (s), the margins (m) and the sizes, before
    /// anything is allocated.
    fn check_settings(&self) -> Result<(), ScenarioError> {
        let s = &self.scenario;
        let problem = |(entry, at, msg): validate::Problem| {
            let at: Vec<&str> = at.iter().map(String::as_str).collect();
            self.err(entry, &at, msg)
        };
        validate::check_numbers(s).map_err(problem)?;
        for (field, v) in [
            ("dt", s.dt),
            ("duration", s.duration),
            ("output_interval", s.output_interval),
        ] {
            if !positive(v) {
                return Err(self.err(
                    field.into(),
                    &[field],
                    format!("must be a positive number of seconds, got {v}"),
                ));
            }
        }
        for (field, v) in [
            ("pair_margin", s.pair_margin),
            ("subcontact_margin", s.subcontact_margin),
        ] {
            if !positive(v) {
                return Err(self.err(
                    field.into(),
                    &[field],
                    format!("must be a positive length (m), got {v}"),
                ));
            }
        }
        // Sizes, before anything is allocated.
        validate::check_size(s).map_err(problem)
    }

    /// The observers, built from the registry with their parameters.
    fn observers(&self) -> Result<Vec<Box<dyn Observer>>, ScenarioError> {
        let mut observers = Vec::new();
        for (k, o) in self.scenario.observers.iter().enumerate() {
            let entry = format!("observers[{k}]");
            let at = ["observers", &quoted(&o.name)];
            let given = match &o.params {
                Some(v) => {
                    numeric_map(v).map_err(|e| self.err(format!("{entry}.params"), &at, e))?
                }
                None => BTreeMap::new(),
            };
            observers.push(build_observer(&o.name, &given).map_err(|e| self.err(entry, &at, e))?);
        }
        Ok(observers)
    }
}
