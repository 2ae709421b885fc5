//! What a simulation tells about itself: its clock, settings, ledger and energy budget, its
//! lists' counts and memory, and the critical time step.

use super::*;

impl Simulation {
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

    /// Entity of body or support `id` (as observer views name them), if it is in the world:
    /// at any time, before the first step too.
    pub fn entity_of(&self, id: BodyId) -> Option<Entity> {
        let e = (*self.solver.by_id.get(id.0 as usize)?)?;
        self.world.contains(e).then_some(e)
    }

    /// The [`BodyId`] of entity `e`, if it is a body or support.
    pub fn body_id(&self, e: Entity) -> Option<BodyId> {
        self.world.get::<&BodyId>(e).ok().map(|id| *id)
    }

    /// Every body and support in the solver's order (their dense indices, as in checkpoints),
    /// those spawned since the last step last, in spawn order, as the next step lays them out.
    pub fn dense_order(&self) -> Vec<Entity> {
        let s = &self.solver;
        let alive = |e: &Entity| self.world.contains(*e);
        let mut order: Vec<Entity> = s.order.iter().copied().filter(alive).collect();
        let known: std::collections::HashSet<Entity> = order.iter().copied().collect();
        order.extend(
            s.spawned
                .iter()
                .copied()
                .filter(|e| alive(e) && !known.contains(e)),
        );
        order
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

    /// Free bodies (those with mass and inertia; supports excluded) in the world.
    pub fn free_body_count(&self) -> usize {
        self.world.query::<&crate::Inertia>().iter().count()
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
        use crate::solver::bytes;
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
