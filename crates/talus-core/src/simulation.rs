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
use crate::law::ContactLaw;
use crate::observer::{Observer, StepView};
use crate::verlet::{
    f32_above, matrix, BodyKind, BodyState, ContactTable, EvalContext, Features, LawEntry, Margins,
    ShapeEntry,
};
use crate::{Real, Rotation, Vector};
use hecs::Entity;
use std::time::{Duration, Instant};
use talus_geometry::SpheroPolyhedron;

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
    pub settings: SolverSettings,
    pub time: Real,
    pub steps: u64,
    pub shapes: Vec<ShapeEntry>,
    /// What bodies share (material, mass properties), indexed by [`BodyState::kind`]: laid
    /// out with the bodies.
    pub kinds: Vec<BodyKind>,
    pub materials: Vec<String>,
    pub laws: Vec<LawEntry>,
    /// Law index for each material class.
    pub class_law: Vec<Option<u16>>,
    /// Entity of each dense body index.
    pub order: Vec<Entity>,
    pub bodies: Vec<BodyState>,
    pub feats: Features,
    pub table: ContactTable,
    pub ledger: EnergyLedger,
    /// Bodies were added or removed in the world since the arrays were laid out.
    pub structure_dirty: bool,
    pub list_valid: bool,
    /// Reference displacement (m) of the level-1 criterion: the middle of the last step's.
    pub motion_centre: Vector,
    pub despawn: Vec<Entity>,
    /// Bodies spawned since the last layout, in spawn order.
    pub spawned: Vec<Entity>,
    pub rebuilds: u64,
    pub times: PhaseTimes,
    /// Time (s) and step count from which `time` is counted: `time = time_origin + (steps -
    /// step_origin) dt` (a restart may change dt).
    pub time_origin: Real,
    pub step_origin: u64,
    /// Earliest removal time of a support still in the world (s).
    pub next_removal: Option<Real>,
    /// The thread pool every parallel loop of the solver runs in, started at the first step
    /// (so that building many small simulations costs no threads) unless set before.
    pub pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// Threads asked for (0: one per core).
    pub threads: usize,
}

impl Solver {
    pub(crate) fn position(&self, i: u32) -> Vector {
        self.bodies[i as usize].pos
    }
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
                pool: None,
                threads: 0,
            },
        })
    }

    /// Adds a shape to the shape table. Shapes of free bodies must be given in their principal
    /// frame (centre of mass at the origin, axes along the principal axes of inertia).
    pub fn add_shape(&mut self, shape: SpheroPolyhedron) -> ShapeRef {
        self.solver.shapes.push(ShapeEntry::new(shape));
        ShapeRef(self.solver.shapes.len() as u32 - 1)
    }

    /// The shape behind a [`ShapeRef`].
    pub fn shape(&self, s: ShapeRef) -> &SpheroPolyhedron {
        &self.solver.shapes[s.0 as usize].shape
    }

    /// Number of shapes in the table.
    pub fn shape_count(&self) -> usize {
        self.solver.shapes.len()
    }

    /// Makes room in the world for `n` more free bodies at once (the world's storage otherwise
    /// grows by doubling).
    pub fn reserve_bodies(&mut self, n: u32) {
        self.world
            .reserve::<(Pose, Velocity, Inertia, ShapeRef, Material, ContactForce)>(n);
    }

    /// Starts from an empty world, its storage released (a restore replaces every entity). The
    /// solver must already hold no body and no sub-contact.
    pub(crate) fn fresh_world(&mut self) {
        let s = &mut self.solver;
        assert!(s.bodies.is_empty() && s.table.pairs.is_empty());
        // Handles of the old world mean nothing in the new one.
        s.despawn.clear();
        s.spawned.clear();
        s.structure_dirty = true;
        self.world = hecs::World::new();
    }

    /// Spawns a free body (a brick) and returns its entity.
    pub fn spawn_body(
        &mut self,
        shape: ShapeRef,
        material: u16,
        pose: Pose,
        velocity: Velocity,
        inertia: Inertia,
    ) -> Entity {
        self.solver.structure_dirty = true;
        let e = self.world.spawn((
            pose,
            velocity,
            inertia,
            shape,
            Material(material),
            ContactForce::default(),
        ));
        self.solver.spawned.push(e);
        e
    }

    /// Spawns a support moving at the constant `velocity` (zero for a fixed board), removed at
    /// time `removed_at` (s) if given.
    pub fn spawn_support(
        &mut self,
        name: &str,
        shape: ShapeRef,
        material: u16,
        pose: Pose,
        velocity: Velocity,
        removed_at: Option<Real>,
    ) -> Entity {
        self.solver.structure_dirty = true;
        let e = self.world.spawn((
            pose,
            velocity,
            Support { removed_at },
            Name(name.to_string()),
            shape,
            Material(material),
            ContactForce::default(),
        ));
        self.solver.spawned.push(e);
        e
    }

    /// Removes a body or support now; its sub-contacts end and their stored energy is booked as
    /// dissipated.
    pub fn remove(&mut self, e: Entity) -> bool {
        self.solver.structure_dirty = true;
        self.world.despawn(e).is_ok()
    }

    /// Sets the contact law between materials `a` and `b`.
    pub fn set_law(
        &mut self,
        a: u16,
        b: u16,
        name: &str,
        law: Box<dyn ContactLaw>,
        share_stiffness: bool,
    ) {
        let class = self.solver.ledger.class(a, b);
        self.solver.laws.push(LawEntry {
            moment: law.has_moment(),
            law,
            name: name.to_string(),
            share_stiffness,
        });
        self.solver.class_law[class] = Some(self.solver.laws.len() as u16 - 1);
        self.solver.list_valid = false;
    }

    /// The law set between materials `a` and `b`, by name.
    pub fn law_name(&self, a: u16, b: u16) -> Option<&str> {
        let class = self.solver.ledger.class(a, b);
        self.solver.class_law[class].map(|l| self.solver.laws[l as usize].name.as_str())
    }

    /// Sets the removal time (s) of the support called `name`; false if there is none.
    pub fn set_removal_time(&mut self, name: &str, removed_at: Option<Real>) -> bool {
        let found: Vec<Entity> = self
            .world
            .query::<(Entity, &Name, &Support)>()
            .iter()
            .filter(|(_, n, _)| n.0 == name)
            .map(|(e, ..)| e)
            .collect();
        for &e in &found {
            if let Ok(mut sp) = self.world.get::<&mut Support>(e) {
                sp.removed_at = removed_at;
            }
        }
        let s = &mut self.solver;
        s.next_removal = self
            .world
            .query::<&Support>()
            .iter()
            .filter_map(|sp| sp.removed_at)
            .reduce(Real::min);
        !found.is_empty()
    }

    /// Starts the clock again: time and step count to zero and an empty dissipation ledger, the
    /// bodies and their contact histories kept (a run proper starting from a prepared packing).
    pub fn restart_clock(&mut self) {
        let s = &mut self.solver;
        (s.time, s.steps, s.time_origin, s.step_origin) = (0.0, 0, 0.0, 0);
        s.ledger = EnergyLedger::new(s.materials.len());
    }

    /// Runs the solver on `threads` threads (0: one per core). Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), SimulationError> {
        self.solver.pool = Some(std::sync::Arc::new(make_pool(threads)?));
        self.solver.threads = threads;
        Ok(())
    }

    /// Number of threads the solver runs on.
    pub fn threads(&self) -> usize {
        match &self.solver.pool {
            Some(p) => p.current_num_threads(),
            None if self.solver.threads > 0 => self.solver.threads,
            None => rayon::current_num_threads(),
        }
    }

    /// The ECS world (read).
    pub fn world(&self) -> &hecs::World {
        &self.world
    }

    /// The ECS world (write). Edits of poses and velocities are read at the next
    /// [`Simulation::advance`]; spawning or despawning bodies re-lays the solver's arrays.
    /// Sub-contact entities are a mirror: editing them has no effect.
    pub fn world_mut(&mut self) -> &mut hecs::World {
        self.solver.structure_dirty = true;
        &mut self.world
    }

    /// Settings of the solver.
    pub fn settings(&self) -> &SolverSettings {
        &self.solver.settings
    }

    /// Simulated time (s).
    pub fn time(&self) -> Real {
        self.solver.time
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.solver.steps
    }

    /// Material names.
    pub fn materials(&self) -> &[String] {
        &self.solver.materials
    }

    /// The dissipation ledger.
    pub fn ledger(&self) -> &EnergyLedger {
        &self.solver.ledger
    }

    /// Entity of the body with dense index `i` (as in observer views), after a synchronisation.
    pub fn entity_of(&self, i: u32) -> Entity {
        self.solver.order[i as usize]
    }

    /// Number of Verlet-list rebuilds so far.
    pub fn list_rebuilds(&self) -> u64 {
        self.solver.rebuilds
    }

    /// Wall-clock time per phase so far.
    pub fn phase_times(&self) -> PhaseTimes {
        self.solver.times
    }

    /// Candidate and active sub-contacts in the Verlet list.
    pub fn subcontact_counts(&self) -> (usize, usize) {
        self.solver.table.counts()
    }

    /// Level-2 refreshes (one pair's candidates listed anew) so far.
    pub fn subcontact_refreshes(&self) -> u64 {
        self.solver.table.refreshes
    }

    /// Active sub-contacts that an exhaustive test of every feature pair of every body pair finds
    /// but the Verlet lists do not hold as active (after the last step): zero when the lists are
    /// correct. Quadratic in the number of bodies: for tests.
    pub fn missed_subcontacts(&self) -> usize {
        use talus_geometry::contact::all_contacts_brute_force;
        let s = &self.solver;
        let mut active = std::collections::BTreeSet::new();
        for (p, slots) in s.table.pairs_slots() {
            for slot in slots.iter().filter(|x| x.active()) {
                active.insert((p.i, p.j, slot.cand()));
            }
        }
        let mut missed = 0;
        for i in 0..s.bodies.len() {
            for j in i + 1..s.bodies.len() {
                let (bi, bj) = (&s.bodies[i], &s.bodies[j]);
                let (ki, kj) = (bi.kind_in(&s.kinds), bj.kind_in(&s.kinds));
                if ki.support && kj.support
                    || s.class_law[s.ledger.class(ki.material, kj.material)].is_none()
                {
                    continue;
                }
                let (shi, shj) = (
                    &s.shapes[bi.shape as usize].shape,
                    &s.shapes[bj.shape as usize].shape,
                );
                let found =
                    all_contacts_brute_force(&s.feats.view(i, bi, shi), &s.feats.view(j, bj, shj));
                missed += found
                    .iter()
                    .filter(|(c, _)| !active.contains(&(i as u32, j as u32, *c)))
                    .count();
            }
        }
        missed
    }

    /// Body pairs in the Verlet list.
    pub fn pair_count(&self) -> usize {
        self.solver.table.pairs.len()
    }

    /// Body pairs in the Verlet list with neither a candidate sub-contact within the level-2
    /// margin nor a history: listed only because their bodies are within the level-1 margin.
    pub fn far_pair_count(&self) -> usize {
        let pairs = &self.solver.table.pairs;
        pairs.iter().filter(|p| p.is_far()).count()
    }

    /// Memory held by the simulation (bytes), by part: the solver's buffers by capacity, and
    /// the world's components and sub-contact mirrors by their count (a lower bound: the world's
    /// storage grows by doubling).
    pub fn memory_use(&self) -> Vec<(&'static str, usize)> {
        use crate::verlet::bytes;
        let s = &self.solver;
        let [pairs, near, cands, slots, lists] = s.table.memory();
        let mut ecs_bodies = 0;
        let mut ecs_subcontacts = 0;
        for a in self.world.archetypes() {
            let row: usize = 4 + a.component_types().map(component_size).sum::<usize>();
            if a.has::<SubContact>() {
                ecs_subcontacts += row * a.len() as usize;
            } else {
                ecs_bodies += row * a.len() as usize;
            }
        }
        vec![
            (
                "body_states",
                bytes(&s.bodies) + bytes(&s.order) + bytes(&s.kinds),
            ),
            (
                "vertices",
                bytes(&s.feats.vertices) + bytes(&s.feats.offsets),
            ),
            ("pairs", pairs),
            ("near_records", near),
            ("candidates", cands),
            ("histories", slots),
            ("incidence_and_anchors", lists),
            ("world_bodies", ecs_bodies),
            ("world_subcontacts", ecs_subcontacts),
        ]
    }

    /// Critical time step (s) of velocity-Verlet: `2 / omega_max`, where `omega_max` bounds the
    /// fastest contact mode of any free body: four points of the stiffest law in parallel, in
    /// translation (`sqrt(4k/m)`) and in rotation (`sqrt(4k rho^2 / I_min)`, `rho` the body's
    /// bounding radius). `None` without free body or law.
    pub fn critical_time_step(&self) -> Option<Real> {
        let k = self
            .solver
            .laws
            .iter()
            .map(|l| l.law.max_stiffness())
            .fold(0.0, Real::max);
        if k <= 0.0 {
            return None;
        }
        let mut omega: Real = 0.0;
        for (inertia, shape) in self.world.query::<(&Inertia, &ShapeRef)>().iter() {
            let rho = self.solver.shapes[shape.0 as usize].shape.bounding_radius();
            let i_min = inertia.principal.min();
            omega = omega.max((4.0 * k / inertia.mass).sqrt());
            if i_min > 0.0 {
                omega = omega.max((4.0 * k * rho * rho / i_min).sqrt());
            }
        }
        (omega > 0.0).then(|| 2.0 / omega)
    }

    /// Refuses a time step above the critical one.
    pub fn check_time_step(&self) -> Result<(), SimulationError> {
        match self.critical_time_step() {
            Some(c) if self.solver.settings.dt > c => Err(SimulationError::TimeStepTooLarge {
                dt: self.solver.settings.dt,
                critical: c,
            }),
            _ => Ok(()),
        }
    }

    /// Advances by `steps` time steps, calling the per-step hooks of `observers`, then
    /// synchronises the world. Supports whose removal time comes are removed on the way.
    pub fn advance(&mut self, steps: u64, observers: &mut [Box<dyn Observer>]) {
        // Inside the pool, the many small parallel loops of a step do not pay for waking a
        // worker from outside each time.
        let pool = match &self.solver.pool {
            Some(p) => p.clone(),
            None => {
                let p = std::sync::Arc::new(
                    make_pool(self.solver.threads).expect("the solver's thread pool starts"),
                );
                self.solver.pool = Some(p.clone());
                p
            }
        };
        pool.install(|| self.advance_in_pool(steps, observers));
    }

    fn advance_in_pool(&mut self, steps: u64, observers: &mut [Box<dyn Observer>]) {
        self.gather();
        let every: Vec<usize> = (0..observers.len())
            .filter(|&k| observers[k].every_step())
            .collect();
        for _ in 0..steps {
            let due = self
                .solver
                .next_removal
                .is_some_and(|t| self.solver.time + 0.5 * self.solver.settings.dt >= t);
            if due && self.remove_due_supports() {
                self.gather();
            }
            self.step();
            if !every.is_empty() {
                let t0 = Instant::now();
                let view = StepView {
                    time: self.solver.time,
                    dt: self.solver.settings.dt,
                    sim: &self.solver,
                };
                for &k in &every {
                    observers[k].after_step(&view);
                }
                self.solver.times.observers += t0.elapsed();
            }
        }
        self.scatter();
    }

    /// Despawns supports whose removal time has come (within half a step); true if any.
    fn remove_due_supports(&mut self) -> bool {
        let t = self.solver.time + 0.5 * self.solver.settings.dt;
        let due: Vec<Entity> = self
            .world
            .query::<(Entity, &Support)>()
            .iter()
            .filter(|(_, s)| s.removed_at.is_some_and(|r| r <= t))
            .map(|(e, _)| e)
            .collect();
        if due.is_empty() {
            return false;
        }
        self.scatter();
        for e in due {
            self.remove(e);
        }
        true
    }

    pub(crate) fn solver(&self) -> &Solver {
        &self.solver
    }

    pub(crate) fn solver_mut(&mut self) -> &mut Solver {
        &mut self.solver
    }

    /// Lays the solver's arrays out anew after bodies were added or removed.
    pub(crate) fn relayout(&mut self) {
        self.gather();
    }

    /// Reads the world into the dense arrays (re-laying them out after a structural change).
    fn gather(&mut self) {
        let s = &mut self.solver;
        if s.structure_dirty {
            // Keep the order of surviving bodies; append new ones in spawn order (then any spawned
            // through the world directly, in entity order): a checkpoint restores its order.
            let mut alive: Vec<Entity> = self
                .world
                .query::<(Entity, &Pose, &ShapeRef, &Material)>()
                .iter()
                .map(|(e, ..)| e)
                .collect();
            alive.sort_by_key(|e| e.to_bits());
            let mut map = vec![None; s.order.len()];
            let mut order = Vec::with_capacity(alive.len());
            for (old, e) in s.order.iter().enumerate() {
                if alive
                    .binary_search_by_key(&e.to_bits(), |a| a.to_bits())
                    .is_ok()
                {
                    map[old] = Some(order.len() as u32);
                    order.push(*e);
                }
            }
            let mut known: std::collections::BTreeSet<u64> =
                order.iter().map(|e| e.to_bits().get()).collect();
            let is_alive = |e: &Entity| {
                alive
                    .binary_search_by_key(&e.to_bits(), |a| a.to_bits())
                    .is_ok()
            };
            for e in s.spawned.drain(..).chain(alive.iter().copied()) {
                if is_alive(&e) && known.insert(e.to_bits().get()) {
                    order.push(e);
                }
            }
            s.table.renumber(&map, &mut s.ledger, &mut s.despawn);
            s.table.invalidate();
            // Bodies that share material and mass properties share a kind.
            let mut index = std::collections::BTreeMap::new();
            s.kinds.clear();
            s.bodies = Vec::with_capacity(order.len());
            for &e in &order {
                let (mut b, kind) = body_state(&self.world, e);
                b.kind = *index.entry(kind.key()).or_insert_with(|| {
                    s.kinds.push(kind);
                    (s.kinds.len() - 1) as u32
                });
                s.bodies.push(b);
            }
            s.order = order;
            s.feats = Features::layout(&s.bodies, &s.shapes);
            s.table.anchors = s.bodies.iter().map(|b| b.pos).collect();
            s.structure_dirty = false;
            s.list_valid = false;
            s.next_removal = self
                .world
                .query::<&Support>()
                .iter()
                .filter_map(|sp| sp.removed_at)
                .reduce(Real::min);
        } else {
            for (b, &e) in s.bodies.iter_mut().zip(&s.order) {
                let (fresh, _) = body_state(&self.world, e);
                (b.pos, b.rot, b.vel, b.angvel, b.angmom, b.force, b.torque) = (
                    fresh.pos,
                    fresh.rot,
                    fresh.vel,
                    fresh.angvel,
                    fresh.angmom,
                    fresh.force,
                    fresh.torque,
                );
            }
        }
    }

    /// Writes the dense arrays back into the world and mirrors the sub-contacts.
    fn scatter(&mut self) {
        let s = &mut self.solver;
        for (b, &e) in s.bodies.iter().zip(&s.order) {
            let mut q = self
                .world
                .query_one::<(&mut Pose, &mut Velocity, &mut ContactForce)>(e);
            {
                if let Ok((pose, vel, cf)) = q.get() {
                    *pose = Pose {
                        position: b.pos,
                        orientation: b.rot,
                    };
                    *vel = Velocity {
                        linear: b.vel,
                        angular: b.angvel,
                    };
                    *cf = ContactForce {
                        force: b.force,
                        torque: b.torque,
                    };
                }
            }
        }
        for e in s.despawn.drain(..) {
            let _ = self.world.despawn(e);
        }
        let world = &mut self.world;
        s.table.despawn_orphans(|e| {
            let _ = world.despawn(e);
        });
        // Room for the new mirrors at once. Spawned one at a time into empty storage, they
        // would grow it by doubling, each doubling holding the old copy and the new one (the
        // peak of a restore): the first time, room for as many again is taken (room not yet
        // written takes no memory); later, the rows that despawned mirrors left are reused.
        let (mut new, mut mirrored) = (0u32, 0u32);
        for slot in s.table.pairs_slots().flat_map(|(_, slots)| slots) {
            mirrored += u32::from(slot.entity.is_some());
            new += u32::from(slot.active() && slot.entity.is_none());
        }
        let room = if mirrored == 0 {
            new.saturating_mul(2)
        } else {
            new
        };
        self.world.reserve::<(SubContact,)>(room);
        let (order, world) = (&s.order, &mut self.world);
        s.table.for_each_slot_mut(|p, slot| {
            if slot.active() {
                let c = SubContact {
                    body_i: order[p.i as usize],
                    body_j: order[p.j as usize],
                    candidate: slot.cand(),
                    point: slot.point,
                    normal: slot.state.normal,
                    overlap: slot.state.overlap,
                    normal_force: slot.state.normal_force,
                    tangential_force: slot.state.tangential_force,
                };
                match slot.entity {
                    Some(e) => {
                        if let Ok(mut sc) = world.get::<&mut SubContact>(e) {
                            *sc = c;
                        }
                    }
                    None => slot.entity = Some(world.spawn((c,))),
                }
            } else if let Some(e) = slot.entity.take() {
                let _ = world.despawn(e);
            }
        });
    }

    /// One velocity-Verlet step on the dense arrays.
    fn step(&mut self) {
        let s = &mut self.solver;
        let dt = s.settings.dt;
        let g = s.settings.gravity;
        let t0 = Instant::now();
        // First half-kick and drift, world vertices and the list's motion bounds: one pass.
        let kinds = &s.kinds;
        // The rotation bound is accumulated in single precision, rounded up.
        let turn = |b: &mut BodyState, angle: Real| {
            b.turned = f32_above(Real::from(b.turned) + angle);
        };
        let motion = s.feats.move_all(
            &mut s.bodies,
            &s.table.anchors,
            &s.shapes,
            kinds,
            s.motion_centre,
            |b, k| {
                if k.support {
                    b.pos += b.vel * dt;
                    b.rot = Rotation::from_scaled_axis(b.angvel * dt) * b.rot;
                    turn(b, b.angvel.norm() * dt);
                    return b.rmat();
                }
                let inv_inertia = &k.inv_inertia;
                b.vel += (b.force * k.inv_mass + g) * (0.5 * dt);
                b.angmom += b.torque * (0.5 * dt);
                b.pos += b.vel * dt;
                // Orientation: turn by the angular velocity at mid-rotation, for second order.
                let w0 = BodyState::apply_inv_inertia(&b.rmat(), inv_inertia, &b.angmom);
                let mid = Rotation::from_scaled_axis(w0 * (0.5 * dt)) * b.rot;
                let wm = BodyState::apply_inv_inertia(&matrix(&mid), inv_inertia, &b.angmom);
                b.rot = Rotation::from_scaled_axis(wm * dt) * b.rot;
                b.rot.renormalize();
                let r = b.rmat();
                turn(b, wm.norm() * dt);
                b.angvel = BodyState::apply_inv_inertia(&r, inv_inertia, &b.angmom);
                r
            },
        );
        s.times.integration += t0.elapsed();

        let t1 = Instant::now();
        let margins = Margins {
            pair: s.settings.pair_margin,
            subcontact: s.settings.subcontact_margin,
        };
        s.motion_centre = motion.middle();
        if !s.list_valid || motion.level1_stale(margins.pair) {
            s.table.rebuild(
                &mut s.bodies,
                &s.feats,
                &s.shapes,
                &s.kinds,
                &s.class_law,
                &mut s.ledger,
                margins,
                &mut s.despawn,
            );
            s.list_valid = true;
            s.rebuilds += 1;
            s.motion_centre = Vector::zeros(); // displacements count from here again
        }
        let t2 = Instant::now();
        s.times.rebuild += t2 - t1;

        let ctx = EvalContext {
            bodies: &s.bodies,
            feats: &s.feats,
            shapes: &s.shapes,
            kinds: &s.kinds,
            laws: &s.laws,
            dt,
            margin: margins.subcontact,
        };
        s.table.evaluate(&ctx, s.ledger.class_count());
        // Forces onto bodies and the second half-kick: one pass.
        let kinds = &s.kinds;
        s.table.reduce_onto(&mut s.bodies, |b| {
            let k = b.kind_in(kinds);
            if !k.support {
                b.vel += (b.force * k.inv_mass + g) * (0.5 * dt);
                b.angmom += b.torque * (0.5 * dt);
                b.angvel = BodyState::apply_inv_inertia(&b.rmat(), &k.inv_inertia, &b.angmom);
            }
        });
        s.table.book(&mut s.ledger);
        s.times.contacts += t2.elapsed();

        s.steps += 1;
        s.time = s.time_origin + (s.steps - s.step_origin) as Real * dt;
    }

    /// The energy budget now (J), from the world as last synchronised.
    pub fn budget(&self) -> EnergyBudget {
        let g = self.solver.settings.gravity;
        let (mut potential, mut kinetic, mut rotation) = (0.0, [0.0; 3], 0.0);
        for (pose, vel, inertia) in self.world.query::<(&Pose, &Velocity, &Inertia)>().iter() {
            potential -= inertia.mass * g.dot(&pose.position);
            for k in 0..3 {
                kinetic[k] += 0.5 * inertia.mass * vel.linear[k] * vel.linear[k];
            }
            let w = pose.orientation.inverse() * vel.angular;
            rotation += 0.5 * w.dot(&inertia.principal.component_mul(&w));
        }
        let ledger = &self.solver.ledger;
        let m = &self.solver.materials;
        let mut dissipation = Vec::new();
        for a in 0..m.len() as u16 {
            for b in a..m.len() as u16 {
                if let Some(law) = self.solver.class_law[ledger.class(a, b)] {
                    let rolling = self.solver.laws[law as usize].moment || ledger.has_rolling();
                    dissipation.push(PairDissipation {
                        materials: [m[a as usize].clone(), m[b as usize].clone()],
                        normal: ledger.dissipated(a, b, crate::energy::Mechanism::Normal),
                        friction: ledger.dissipated(a, b, crate::energy::Mechanism::Friction),
                        rolling: rolling
                            .then(|| ledger.dissipated(a, b, crate::energy::Mechanism::Rolling)),
                    });
                }
            }
        }
        EnergyBudget {
            time: self.solver.time,
            potential,
            kinetic,
            kinetic_rotation: rotation,
            stored_elastic: self.solver.table.stored_energy(),
            dissipation,
        }
    }
}

fn make_pool(threads: usize) -> Result<rayon::ThreadPool, SimulationError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimulationError::BadSetting(format!("cannot start {threads} threads: {e}")))
}

/// Size (bytes) of a component type of the world.
fn component_size(t: std::any::TypeId) -> usize {
    use std::any::TypeId;
    use std::mem::size_of;
    [
        (TypeId::of::<Pose>(), size_of::<Pose>()),
        (TypeId::of::<Velocity>(), size_of::<Velocity>()),
        (TypeId::of::<Inertia>(), size_of::<Inertia>()),
        (TypeId::of::<Support>(), size_of::<Support>()),
        (TypeId::of::<Name>(), size_of::<Name>()),
        (TypeId::of::<ShapeRef>(), size_of::<ShapeRef>()),
        (TypeId::of::<Material>(), size_of::<Material>()),
        (TypeId::of::<ContactForce>(), size_of::<ContactForce>()),
        (TypeId::of::<SubContact>(), size_of::<SubContact>()),
    ]
    .iter()
    .find(|(id, _)| *id == t)
    .map_or(0, |(_, s)| *s)
}

/// The solver's view of one entity: its dense state (kind not yet set) and its kind.
fn body_state(world: &hecs::World, e: Entity) -> (BodyState, BodyKind) {
    let pose = *world.get::<&Pose>(e).expect("body has a Pose");
    let vel = world.get::<&Velocity>(e).map(|v| *v).unwrap_or_default();
    let shape = world.get::<&ShapeRef>(e).expect("body has a ShapeRef").0;
    let material = world.get::<&Material>(e).expect("body has a Material").0;
    let cf = world
        .get::<&ContactForce>(e)
        .map(|c| *c)
        .unwrap_or_default();
    let inertia = world.get::<&Inertia>(e).ok().map(|i| *i);
    let support = inertia.is_none();
    let (mass, inv_mass, inv_inertia) = match inertia {
        Some(i) => (
            i.mass,
            1.0 / i.mass,
            i.principal.map(|x| if x > 0.0 { 1.0 / x } else { 0.0 }),
        ),
        None => (Real::INFINITY, 0.0, Vector::zeros()),
    };
    let angmom = match inertia {
        Some(i) => {
            pose.orientation
                * i.principal
                    .component_mul(&(pose.orientation.inverse() * vel.angular))
        }
        None => Vector::zeros(),
    };
    let state = BodyState {
        pos: pose.position,
        rot: pose.orientation,
        vel: vel.linear,
        angvel: vel.angular,
        angmom,
        force: cf.force,
        torque: cf.torque,
        shape,
        kind: 0,
        turned: 0.0,
        support_slack: 0.0,
    };
    let kind = BodyKind {
        material,
        support,
        mass,
        inv_mass,
        inv_inertia,
    };
    (state, kind)
}
