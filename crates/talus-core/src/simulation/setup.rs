//! Building a simulation: shapes, bodies, supports, laws, removal times, threads.

use super::*;

impl Simulation {
    /// Adds a shape to the shape table. Shapes of free bodies must be given in their principal
    /// frame (centre of mass at the origin, axes along the principal axes of inertia).
    pub fn add_shape(&mut self, shape: SpheroPolyhedron) -> ShapeRef {
        self.solver.shapes.push(ShapeEntry::new(shape));
        ShapeRef(self.solver.shapes.len() as u32 - 1)
    }

    /// Adds a terrain support's shape to the shape table (see [`talus_geometry::terrain`]):
    /// its triangles near a body are found in its bounding-volume hierarchy.
    pub fn add_terrain(&mut self, terrain: talus_geometry::Terrain) -> ShapeRef {
        self.solver.shapes.push(ShapeEntry::terrain(terrain));
        ShapeRef(self.solver.shapes.len() as u32 - 1)
    }

    /// The index of a terrain shape (`None` for any other shape).
    pub fn terrain(&self, s: ShapeRef) -> Option<&talus_geometry::TerrainIndex> {
        self.solver.shapes[s.0 as usize].terrain.as_ref()
    }

    /// Empties the shape table; only while no body refers to a shape (a restore).
    pub(crate) fn clear_shapes(&mut self) {
        assert!(self.solver.bodies.is_empty());
        self.solver.shapes.clear();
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
        self.world.reserve::<(
            Pose,
            Velocity,
            Inertia,
            ShapeRef,
            Material,
            ContactForce,
            BodyId,
        )>(n);
    }

    /// Starts from an empty world, its storage released (a restore replaces every entity). The
    /// solver must already hold no body and no sub-contact.
    pub(crate) fn fresh_world(&mut self) {
        let s = &mut self.solver;
        assert!(s.bodies.is_empty() && s.table.pairs.is_empty());
        // Handles of the old world mean nothing in the new one.
        s.despawn.clear();
        s.spawned.clear();
        s.by_id.clear();
        s.structure_dirty = true;
        self.world = hecs::World::new();
    }

    /// The next unused [`BodyId`].
    fn fresh_id(&self) -> BodyId {
        BodyId(self.solver.by_id.len() as u32)
    }

    /// Records that `id` names `e` from now on.
    fn register(&mut self, id: BodyId, e: Entity) {
        let by_id = &mut self.solver.by_id;
        let k = id.0 as usize;
        if k >= by_id.len() {
            by_id.resize(k + 1, None);
        }
        by_id[k] = Some(e);
        self.solver.spawned.push(e);
        self.solver.structure_dirty = true;
    }

    /// Spawns a free body (a brick) and returns its entity; its [`BodyId`] is the next unused.
    pub fn spawn_body(
        &mut self,
        shape: ShapeRef,
        material: u16,
        pose: Pose,
        velocity: Velocity,
        inertia: Inertia,
    ) -> Entity {
        self.spawn_body_as(self.fresh_id(), shape, material, pose, velocity, inertia)
    }

    /// [`Simulation::spawn_body`] with a given id (a restart's), which must be unused.
    pub(crate) fn spawn_body_as(
        &mut self,
        id: BodyId,
        shape: ShapeRef,
        material: u16,
        pose: Pose,
        velocity: Velocity,
        inertia: Inertia,
    ) -> Entity {
        let e = self.world.spawn((
            pose,
            velocity,
            inertia,
            shape,
            Material(material),
            ContactForce::default(),
            id,
        ));
        self.register(id, e);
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
        let id = self.fresh_id();
        self.spawn_support_as(id, name, shape, material, pose, velocity, removed_at)
    }

    /// [`Simulation::spawn_support`] with a given id (a restart's), which must be unused.
    pub(crate) fn spawn_support_as(
        &mut self,
        id: BodyId,
        name: &str,
        shape: ShapeRef,
        material: u16,
        pose: Pose,
        velocity: Velocity,
        removed_at: Option<Real>,
    ) -> Entity {
        let e = self.world.spawn((
            pose,
            velocity,
            Support { removed_at },
            Name(name.to_string()),
            shape,
            Material(material),
            ContactForce::default(),
            id,
        ));
        self.register(id, e);
        e
    }

    /// Removes a body or support now; its sub-contacts end and their stored energy is booked as
    /// dissipated (observers see them end at the next step). Its id is not given again.
    pub fn remove(&mut self, e: Entity) -> bool {
        self.solver.structure_dirty = true;
        if let Ok(id) = self.world.get::<&BodyId>(e).map(|id| *id) {
            if let Some(slot) = self.solver.by_id.get_mut(id.0 as usize) {
                *slot = None;
            }
        }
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
        s.next_removal = earliest_removal(&self.world);
        !found.is_empty()
    }

    /// Shakes the support called `name` with `motion` (or with `None` stops shaking it, at
    /// rest); false if there is none. Its velocity is then the motion's alone.
    pub fn set_oscillation(
        &mut self,
        name: &str,
        motion: Option<crate::oscillation::Oscillation>,
    ) -> bool {
        let found: Vec<Entity> = self
            .world
            .query::<(Entity, &Name, &Support)>()
            .iter()
            .filter(|(_, n, _)| n.0 == name)
            .map(|(e, ..)| e)
            .collect();
        for &e in &found {
            match motion {
                Some(m) => {
                    let _ = self.world.insert_one(e, m);
                }
                None => {
                    let _ = self.world.remove_one::<crate::oscillation::Oscillation>(e);
                }
            }
            if let Ok(mut v) = self.world.get::<&mut Velocity>(e) {
                *v = Velocity::default();
            }
        }
        // The list of oscillating supports is laid out with the bodies.
        self.solver.structure_dirty = true;
        !found.is_empty()
    }

    /// Starts the clock again: time and step count to zero and an empty dissipation ledger, the
    /// bodies and their contact histories kept (a run proper starting from a prepared packing).
    pub fn restart_clock(&mut self) {
        let s = &mut self.solver;
        (s.time, s.steps, s.time_origin, s.step_origin) = (0.0, 0, 0.0, 0);
        s.ledger = EnergyLedger::new(s.materials.len());
    }

    /// Sets (or with `None` removes) the watchdog's checks of every step
    /// (docs/robustness.md). A stopping guard ends [`Simulation::advance`] at the step that
    /// failed; either way the failure waits in [`Simulation::take_step_alarm`].
    pub fn set_step_guard(&mut self, guard: Option<crate::watchdog::StepGuard>) {
        self.solver.guard = guard;
    }

    /// The first failed check of the step guard since the last call, if any (taken: the next
    /// call returns `None` until another step fails).
    pub fn take_step_alarm(&mut self) -> Option<crate::watchdog::StepAlarm> {
        self.solver.alarm.take()
    }

    /// The deepest overlaps the step guard has seen (docs/robustness.md).
    pub fn overlap_record(&self) -> crate::watchdog::OverlapRecord {
        self.solver.overlaps
    }

    /// Sets the record of the deepest overlaps: a run's start clears it, a resumed run takes
    /// its checkpoint's.
    pub fn set_overlap_record(&mut self, record: crate::watchdog::OverlapRecord) {
        self.solver.overlaps = record;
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
}
