//! The step loop: the world read into the dense arrays, the velocity-Verlet steps with the
//! observers' per-step hooks, and the arrays written back.

use super::*;
use crate::observer::Observer;
use crate::views::StepView;

impl Simulation {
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
            let watch = self.step();
            if let Some(guard) = &self.solver.guard {
                self.solver
                    .overlaps
                    .add(&watch, self.solver.time, guard.overlap_fraction);
                // A warning waits for the next output time; a stopping failure replaces it (and
                // is never replaced): with a warning waiting, only the stopping checks count.
                let pending = self.solver.alarm.as_ref().map(|a| guard.stops(a));
                if pending != Some(true) {
                    let (t, n) = (self.solver.time, self.solver.steps);
                    if let Some(a) = guard.test(&watch, t, n, pending.is_none()) {
                        self.solver.alarm = Some(a);
                    }
                }
                if self.solver.alarm.as_ref().is_some_and(|a| guard.stops(a)) {
                    break; // the state of the step that failed, for the diagnostic
                }
            }
            if !every.is_empty() {
                let t0 = Instant::now();
                let view = StepView {
                    time: self.solver.time,
                    dt: self.solver.settings.dt,
                    table: &self.solver.table,
                    identities: self.solver.identities(),
                    dropped: &self.solver.dropped,
                };
                for &k in &every {
                    observers[k].after_step(&view);
                }
                self.solver.times.observers += t0.elapsed();
            }
            if !self.solver.dropped.is_empty() {
                self.solver.dropped.clear();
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
            s.take_dropped(); // named with the bodies that held them, before they go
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
            // The dense index -> id table (a body spawned through the world directly gets the
            // next unused id here).
            s.ids.clear();
            for &e in &order {
                let id = match self.world.get::<&BodyId>(e).map(|id| *id) {
                    Ok(id) => id,
                    Err(_) => {
                        let id = BodyId(s.by_id.len() as u32);
                        s.by_id.push(Some(e));
                        let _ = self.world.insert_one(e, id);
                        id
                    }
                };
                s.ids.push(id);
            }
            s.dense_of.clear();
            s.dense_of.resize(s.by_id.len(), u32::MAX);
            for (k, id) in s.ids.iter().enumerate() {
                s.dense_of[id.0 as usize] = k as u32;
            }
            s.order = order;
            s.feats = Features::layout(&s.bodies, &s.shapes);
            s.table.anchors = s.bodies.iter().map(|b| b.pos).collect();
            s.structure_dirty = false;
            s.list_valid = false;
            s.next_removal = earliest_removal(&self.world);
            s.oscillating = s
                .order
                .iter()
                .enumerate()
                .filter_map(|(k, &e)| {
                    let o = self.world.get::<&crate::oscillation::Oscillation>(e).ok()?;
                    Some((k as u32, *o))
                })
                .collect();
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

    /// One velocity-Verlet step on the dense arrays; returns what its drift pass saw for the
    /// watchdog.
    fn step(&mut self) -> crate::solver::bodies::StepWatch {
        let s = &mut self.solver;
        let dt = s.settings.dt;
        let g = s.settings.gravity;
        let t0 = Instant::now();
        // Oscillating supports move by their exact displacement over the step.
        let (ta, tb) = (s.time, s.time + dt);
        for (k, o) in &s.oscillating {
            s.bodies[*k as usize].vel = o.mean_velocity(ta, tb);
        }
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
            s.take_dropped();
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
        let mut watch = motion.watch;
        watch.depths = s.table.deepest;
        watch
    }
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
