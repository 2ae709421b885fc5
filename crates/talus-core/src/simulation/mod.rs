//! The simulation: an ECS world and the solver that advances it.
//!
//! The world (hecs) is the source of truth between calls: [`Simulation::advance`] reads every
//! body's pose, velocity and contact force from it, runs the steps on dense arrays, and writes
//! them back, with the active sub-contacts mirrored as [`SubContact`] entities.
//!
//! One step (velocity-Verlet, forces `F_n` known from the previous step):
//! 1. half kick `v += (F_n/m + g) dt/2`, `L += T_n dt/2`; drift `x += v dt`, and the orientation
//!    turned by the angular velocity `I^-1 L` taken at mid-rotation (second order);
//! 2. world-frame vertices and normals of every body, once;
//! 3. Verlet list rebuilt if some body moved by more than half the margin;
//! 4. contact forces `F_{n+1}` from the laws, at the mid-step velocities;
//! 5. reduction onto bodies in a fixed order; second half kick; energy booked.

use crate::components::*;
use crate::energy::{EnergyBudget, EnergyLedger, PairDissipation};
use crate::law::{ContactLaw, ContactState};
use crate::solver::{
    f32_above, matrix, BodyKind, BodyState, ContactTable, EvalContext, Features, LawEntry, Margins,
    ShapeEntry,
};
use crate::{Real, Rotation, Vector};
use hecs::Entity;
use std::time::{Duration, Instant};
use talus_geometry::{Candidate, SpheroPolyhedron};

mod queries;
mod setup;
mod stepping;

/// The earliest removal time (s) of the world's supports, if any has one.
fn earliest_removal(world: &hecs::World) -> Option<Real> {
    world
        .query::<&Support>()
        .iter()
        .filter_map(|sp| sp.removed_at)
        .reduce(Real::min)
}

/// Settings of the solver (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSettings {
    /// Time step (s).
    pub dt: Real,
    /// Gravitational acceleration (m/s^2), world frame.
    pub gravity: Vector,
    /// Level-1 Verlet margin (m): body pairs whose bounding spheres are closer than this are
    /// listed; the list is rebuilt when two bodies may have approached by it.
    pub pair_margin: Real,
    /// Level-2 Verlet margin (m): inside a listed pair, feature pairs closer than the sum of
    /// radii plus this are candidates, refreshed when the two bodies may have moved relative to
    /// each other by it. Larger margins refresh less often but evaluate more candidates.
    pub subcontact_margin: Real,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            dt: 1e-5,
            gravity: Vector::new(0.0, -9.81, 0.0),
            pair_margin: 5e-3,
            subcontact_margin: 5e-4,
        }
    }
}

/// Why the solver refuses to run.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// The time step exceeds the critical one (both in s).
    TimeStepTooLarge { dt: Real, critical: Real },
    /// A setting is outside its domain.
    BadSetting(String),
    /// An observer failed to write its output.
    Output(String),
    /// The watchdog stopped the run (see [`crate::watchdog`]).
    Watchdog(String),
}

impl std::fmt::Display for SimulationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimulationError::TimeStepTooLarge { dt, critical } => write!(
                f,
                "time step dt = {dt:e} s is above the critical step {critical:e} s of the stiffest \
                 contact on the lightest body: velocity-Verlet would be unstable"
            ),
            SimulationError::BadSetting(s) => write!(f, "{s}"),
            SimulationError::Output(s) => write!(f, "output failed: {s}"),
            SimulationError::Watchdog(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for SimulationError {}

/// Wall-clock time spent in each phase of the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Verlet-list rebuilds.
    pub rebuild: Duration,
    /// Contact detection and laws, reduction onto bodies.
    pub contacts: Duration,
    /// Integration and posing of the bodies.
    pub integration: Duration,
    /// Observers' per-step hooks and samples.
    pub observers: Duration,
}

/// The solver's state: dense arrays mirrored from the world.
pub(crate) struct Solver {
    settings: SolverSettings,
    time: Real,
    steps: u64,
    shapes: Vec<ShapeEntry>,
    /// What bodies share (material, mass properties), indexed by [`BodyState::kind`]: laid
    /// out with the bodies.
    kinds: Vec<BodyKind>,
    materials: Vec<String>,
    laws: Vec<LawEntry>,
    /// Law index for each material class.
    class_law: Vec<Option<u16>>,
    /// Entity of each dense body index.
    order: Vec<Entity>,
    /// [`BodyId`] of each dense body index, laid out with `order`.
    ids: Vec<BodyId>,
    /// Dense index of each [`BodyId`] (`u32::MAX`: not laid out), laid out with `order`.
    dense_of: Vec<u32>,
    /// Entity of each [`BodyId`] given so far (`None` once removed): kept at every spawn and
    /// removal, so that bodies are found by id before the first step too.
    by_id: Vec<Option<Entity>>,
    /// Views of the sub-contacts dropped with their pair since the last step's observers ran
    /// (a body or support removed): the energy they held is booked as dissipated.
    dropped: Vec<crate::views::SubContactView>,
    bodies: Vec<BodyState>,
    feats: Features,
    table: ContactTable,
    ledger: EnergyLedger,
    /// Bodies were added or removed in the world since the arrays were laid out.
    structure_dirty: bool,
    list_valid: bool,
    /// Reference displacement (m) of the level-1 criterion: the middle of the last step's.
    motion_centre: Vector,
    despawn: Vec<Entity>,
    /// Bodies spawned since the last layout, in spawn order.
    spawned: Vec<Entity>,
    rebuilds: u64,
    times: PhaseTimes,
    /// Time (s) and step count from which `time` is counted: `time = time_origin + (steps -
    /// step_origin) dt` (a restart may change dt).
    pub(crate) time_origin: Real,
    pub(crate) step_origin: u64,
    /// Earliest removal time of a support still in the world (s).
    next_removal: Option<Real>,
    /// Dense index and motion of each oscillating support, laid out with the bodies (empty
    /// for almost every run).
    oscillating: Vec<(u32, crate::oscillation::Oscillation)>,
    /// The thread pool every parallel loop of the solver runs in, started at the first step
    /// (so that building many small simulations costs no threads) unless set before.
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// Threads asked for (0: one per core).
    threads: usize,
    /// The watchdog's checks of every step, if set.
    guard: Option<crate::watchdog::StepGuard>,
    /// The first failed check of `guard` not yet taken.
    alarm: Option<crate::watchdog::StepAlarm>,
    /// The deepest overlaps seen by the step guard since the run's start.
    overlaps: crate::watchdog::OverlapRecord,
}

/// A DEM simulation: the ECS world of bodies, supports and sub-contacts, and its solver.
pub struct Simulation {
    world: hecs::World,
    solver: Solver,
}

impl Simulation {
    /// An empty simulation with the given settings and material names (contact laws are set per
    /// pair of materials).
    pub fn new(settings: SolverSettings, materials: Vec<String>) -> Result<Self, SimulationError> {
        if !(settings.dt > 0.0 && settings.dt.is_finite()) {
            return Err(SimulationError::BadSetting(format!(
                "dt must be > 0 s, got {}",
                settings.dt
            )));
        }
        for (name, m) in [
            ("pair_margin", settings.pair_margin),
            ("subcontact_margin", settings.subcontact_margin),
        ] {
            if !(m > 0.0 && m.is_finite()) {
                return Err(SimulationError::BadSetting(format!(
                    "{name} must be > 0 m, got {m}"
                )));
            }
        }
        if materials.is_empty() || materials.len() > u16::MAX as usize {
            return Err(SimulationError::BadSetting(
                "between 1 and 65535 materials are needed".into(),
            ));
        }
        let n = materials.len();
        Ok(Simulation {
            world: hecs::World::new(),
            solver: Solver {
                settings,
                time: 0.0,
                steps: 0,
                shapes: Vec::new(),
                kinds: Vec::new(),
                ledger: EnergyLedger::new(n),
                class_law: vec![None; n * n],
                materials,
                laws: Vec::new(),
                order: Vec::new(),
                ids: Vec::new(),
                dense_of: Vec::new(),
                by_id: Vec::new(),
                dropped: Vec::new(),
                bodies: Vec::new(),
                feats: Features::default(),
                table: ContactTable::default(),
                structure_dirty: true,
                list_valid: false,
                motion_centre: Vector::zeros(),
                despawn: Vec::new(),
                spawned: Vec::new(),
                time_origin: 0.0,
                step_origin: 0,
                rebuilds: 0,
                times: PhaseTimes::default(),
                next_removal: None,
                oscillating: Vec::new(),
                pool: None,
                threads: 0,
                guard: None,
                alarm: None,
                overlaps: Default::default(),
            },
        })
    }

    /// The solver (read), for the crate's modules that need its dense state.
    pub(crate) fn solver(&self) -> &Solver {
        &self.solver
    }

    /// The solver (write).
    pub(crate) fn solver_mut(&mut self) -> &mut Solver {
        &mut self.solver
    }
}

fn make_pool(threads: usize) -> Result<rayon::ThreadPool, SimulationError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimulationError::BadSetting(format!("cannot start {threads} threads: {e}")))
}

impl Solver {
    /// Entity of each body, in dense order.
    pub(crate) fn order(&self) -> &[Entity] {
        &self.order
    }

    /// Dense state of each body, in dense order.
    pub(crate) fn bodies(&self) -> &[BodyState] {
        &self.bodies
    }

    /// What bodies share, indexed by [`BodyState::kind`].
    pub(crate) fn kinds(&self) -> &[BodyKind] {
        &self.kinds
    }

    /// The contact table.
    pub(crate) fn table(&self) -> &ContactTable {
        &self.table
    }

    /// [`BodyId`] of each body, in dense order.
    pub(crate) fn ids(&self) -> &[BodyId] {
        &self.ids
    }

    /// The dense index -> identity table, for observers' views.
    pub(crate) fn identities(&self) -> crate::views::Identities<'_> {
        crate::views::Identities {
            ids: &self.ids,
            dense_of: &self.dense_of,
            bodies: &self.bodies,
            kinds: &self.kinds,
        }
    }

    /// Turns the sub-contacts the table dropped into views, numbered as the bodies are now
    /// (before a renumbering: with the bodies that held them).
    pub(crate) fn take_dropped(&mut self) {
        if self.table.dropped.is_empty() {
            return;
        }
        let ids = crate::views::Identities {
            ids: &self.ids,
            dense_of: &self.dense_of,
            bodies: &self.bodies,
            kinds: &self.kinds,
        };
        self.dropped
            .extend(self.table.dropped.iter().map(|d| ids.dropped_view(d)));
        self.table.dropped.clear();
    }

    /// Marks both list levels for a fresh listing at the next step.
    pub(crate) fn invalidate_lists(&mut self) {
        self.list_valid = false;
        self.table.invalidate();
    }

    /// Sets the clock (s, steps) and the ledger to a checkpoint's and injects its sub-contacts
    /// `(i, j, candidate, point, history)`, after its bodies were laid out. The time counts on
    /// from the checkpoint's origin when the step is the same, else from the checkpoint.
    pub(crate) fn restore(
        &mut self,
        snap: &crate::snapshot::Snapshot,
        records: Vec<(u32, u32, Candidate, Vector, ContactState)>,
    ) {
        self.time = snap.time;
        self.steps = snap.steps;
        (self.time_origin, self.step_origin) = match snap.origin {
            Some((t, n)) if snap.dt == self.settings.dt && n <= snap.steps => (t, n),
            _ => (snap.time, snap.steps),
        };
        self.ledger = snap.ledger.clone();
        // What clearing the old bodies dropped belongs to the old run.
        self.table.dropped.clear();
        self.dropped.clear();
        self.table.inject(
            records,
            &self.bodies,
            &self.kinds,
            &self.ledger,
            &self.class_law,
        );
    }
}
