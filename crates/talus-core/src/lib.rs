//! The talus engine: bodies, supports and sub-contacts as ECS entities (hecs), a velocity-Verlet
//! step over sphero-polyhedra, contact laws and observers as plugins (inventory), and an energy
//! ledger that closes the budget: potential + kinetic + stored elastic + dissipated = initial.
//!
//! The core knows no plugin and no command line. Plugins implement contact-model parts
//! ([`parts`]) or [`observer::Observer`] and register them, and named compositions of parts
//! ([`model::ContactLawPlugin`]), with `inventory::submit!`. The core registers the parts every
//! law shares: the `coulomb-spring` tangential part ([`law::tangential`]) and the two rolling
//! parts ([`rolling`]).
//! Every registration carries its `origin: talus_core::origin!()` naming the crate, so that two
//! registrations of one name are refused (see [`registry`] and [`check_registries`]).
//!
//! Files import only those before them: `params`, [`registry`], `energy`, `law`, `components`,
//! `heap`, `output` -> `solver` (`store`, `bodies`, `broad`, `block`, `narrow`, `table`) ->
//! [`views`] -> `simulation` (`mod`, `setup`, `queries`) -> [`observer`] ->
//! `simulation/stepping`, [`driver`], [`snapshot`], [`packing`].

pub mod components;
pub mod driver;
pub mod energy;
pub mod heap;
pub mod law;
pub mod model;
pub mod observer;
pub mod oscillation;
pub mod output;
pub mod packing;
pub mod params;
pub mod parts;
pub mod registry;
pub mod rolling;
pub mod simulation;
pub mod snapcheck;
pub mod snapshot;
mod solver;
pub mod views;
pub mod watchdog;

pub use components::*;
pub use energy::{EnergyBudget, EnergyLedger};
pub use law::{ContactKinematics, ContactLaw, ContactLawPlugin, ContactResponse, ContactState};
pub use observer::{Observer, ObserverPlugin, StepView};
pub use params::{Domain, ParamSpec, Params};
pub use simulation::{Simulation, SimulationError, SolverSettings};
pub use talus_geometry as geometry;
pub use talus_geometry::{Real, Rotation, Vector};

/// The ECS the world is made of ([`Simulation::world`]): its entity and query types.
pub use hecs;
/// Re-exported so that plugin crates register with the same `inventory` as the core.
pub use inventory;
/// Re-exported for what observers keep in checkpoints ([`Observer::save`]).
pub use serde_json;

/// Reads every plugin registry (contact laws, observers, contact-model parts) and refuses
/// duplicate names: what the
/// command line calls at start-up, so that a clash stops every command, not only those that
/// look the name up. The error names each clashing name with the crates that register it.
pub fn check_registries() -> Result<(), String> {
    registry::all_checked([
        law::contact_laws().err(),
        observer::observers().err(),
        parts::check_unique().err(),
    ])
}
