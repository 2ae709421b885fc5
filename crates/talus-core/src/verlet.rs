//! The contact table: a Verlet list of body pairs, each with its candidate sub-contacts, and the
//! per-step evaluation of the contact forces.
//!
//! Layout: pairs sorted by `(i, j)` with `i < j`; each pair owns a contiguous range of slots, one
//! per candidate feature pair, sorted by [`Candidate`] order and carrying the sub-contact's history
//! inline. The list stays valid while no body has moved (translation plus rotation times its core
//! radius) by more than half the margin since the last rebuild: the distance between two features
//! then cannot have shrunk by more than the margin, so no unlisted feature pair can touch.
//! A rebuild carries every history over by merging the old and new sorted lists (no hashing).

use crate::energy::EnergyLedger;
use crate::law::{ContactKinematics, ContactLaw, ContactState};
use crate::observer::SubContactView;
use crate::{Real, Rotation, Vector};
use rayon::prelude::*;
use talus_geometry::contact::{candidates, evaluate, point_core_distance};
use talus_geometry::posed::{buffer_sizes, pose_into};
use talus_geometry::{Candidate, PosedShape, SpheroPolyhedron};

/// Pairs per parallel work item: fixed, so that every sum is done in the same order whatever the
/// number of threads.
pub(crate) const PAIR_CHUNK: usize = 256;
/// Bodies per parallel work item of the integration.
pub(crate) const BODY_CHUNK: usize = 64;

/// A shape with what the solver derives from it once.
#[derive(Debug)]
pub(crate) struct ShapeEntry {
    pub shape: SpheroPolyhedron,
    /// Distance (m) from the local origin to the farthest core vertex.
    pub core_radius: Real,
    /// Numbers of world-frame vectors per body: vertices, face normals, edge normals.
    pub sizes: (usize, usize, usize),
}

impl ShapeEntry {
    pub fn new(shape: SpheroPolyhedron) -> Self {
        let core_radius = shape
            .vertices()
            .iter()
            .map(|v| v.norm())
            .fold(0.0, Real::max);
        let sizes = buffer_sizes(&shape);
        ShapeEntry {
            shape,
            core_radius,
            sizes,
        }
    }
}

/// Dynamic state of one body in the solver's dense arrays.
#[derive(Clone, Debug)]
pub(crate) struct BodyState {
    pub pos: Vector,
    pub rot: Rotation,
    pub vel: Vector,
    /// Angular velocity (rad/s), world frame.
    pub angvel: Vector,
    /// Angular momentum about the centre of mass (kg m^2/s), world frame.
    pub angmom: Vector,
    /// Contact force (N) and torque (N m) of the last evaluation.
    pub force: Vector,
    pub torque: Vector,
    pub mass: Real,
    pub inv_mass: Real,
    pub inv_inertia: Vector,
    pub shape: u32,
    pub material: u16,
    pub support: bool,
    /// Pose at the last Verlet-list rebuild.
    pub pos0: Vector,
    pub rot0: Rotation,
}

impl BodyState {
    /// `I_world^-1 v` for the principal inverse inertia `inv_inertia` and orientation `q`.
    #[inline]
    pub fn apply_inv_inertia(q: &Rotation, inv_inertia: &Vector, v: &Vector) -> Vector {
        q * inv_inertia.component_mul(&(q.inverse() * v))
    }
}

/// World-frame features of every body, in flat buffers; body `b` starts at `offsets[b]`.
#[derive(Debug, Default)]
pub(crate) struct Features {
    pub vertices: Vec<Vector>,
    pub face_normals: Vec<Vector>,
    pub edge_normals: Vec<Vector>,
    pub offsets: Vec<[usize; 3]>,
}

impl Features {
    pub fn layout(bodies: &[BodyState], shapes: &[ShapeEntry]) -> Self {
        let mut f = Features::default();
        let mut off = [0usize; 3];
        for b in bodies {
            f.offsets.push(off);
            let s = shapes[b.shape as usize].sizes;
            off[0] += s.0;
            off[1] += s.1;
            off[2] += s.2;
        }
        f.offsets.push(off);
        f.vertices = vec![Vector::zeros(); off[0]];
        f.face_normals = vec![Vector::zeros(); off[1]];
        f.edge_normals = vec![Vector::zeros(); off[2]];
        f
    }

    #[inline]
    pub fn view<'a>(&'a self, b: usize, shape: &'a SpheroPolyhedron) -> PosedShape<'a> {
        let (o, e) = (self.offsets[b], self.offsets[b + 1]);
        PosedShape {
            shape,
            vertices: &self.vertices[o[0]..e[0]],
            face_normals: &self.face_normals[o[1]..e[1]],
            edge_normals: &self.edge_normals[o[2]..e[2]],
        }
    }

    /// Recomputes the world features of all bodies, in parallel by fixed blocks of bodies.
    pub fn pose_all(&mut self, bodies: &[BodyState], shapes: &[ShapeEntry]) {
        let bounds: Vec<[usize; 3]> = (0..=bodies.len())
            .step_by(BODY_CHUNK)
            .chain([bodies.len()])
            .map(|b| self.offsets[b])
            .collect();
        let v = split_by(&mut self.vertices, bounds.iter().map(|o| o[0]));
        let n = split_by(&mut self.face_normals, bounds.iter().map(|o| o[1]));
        let e = split_by(&mut self.edge_normals, bounds.iter().map(|o| o[2]));
        let offsets = &self.offsets;
        bodies
            .par_chunks(BODY_CHUNK)
            .zip(
                v.into_par_iter()
                    .zip(n.into_par_iter().zip(e.into_par_iter())),
            )
            .enumerate()
            .for_each(|(c, (chunk, (v, (n, e))))| {
                let base = offsets[c * BODY_CHUNK];
                for (k, b) in chunk.iter().enumerate() {
                    let (o, end) = (offsets[c * BODY_CHUNK + k], offsets[c * BODY_CHUNK + k + 1]);
                    pose_into(
                        &shapes[b.shape as usize].shape,
                        &b.pos,
                        &b.rot,
                        &mut v[o[0] - base[0]..end[0] - base[0]],
                        &mut n[o[1] - base[1]..end[1] - base[1]],
                        &mut e[o[2] - base[2]..end[2] - base[2]],
                    );
                }
            });
    }
}

/// Splits `slice` at the increasing `bounds` (first 0, last `slice.len()`, repeats allowed).
pub(crate) fn split_by<T>(
    mut slice: &mut [T],
    bounds: impl Iterator<Item = usize>,
) -> Vec<&mut [T]> {
    let mut out = Vec::new();
    let mut prev = None;
    for b in bounds {
        if let Some(p) = prev {
            let (head, tail) = std::mem::take(&mut slice).split_at_mut(b - p);
            out.push(head);
            slice = tail;
        }
        prev = Some(b);
    }
    out
}

/// One body pair of the Verlet list.
#[derive(Clone, Debug)]
pub(crate) struct Pair {
    pub i: u32,
    pub j: u32,
    /// Slots of this pair: `start..end` in the slot table.
    pub start: u32,
    pub end: u32,
    /// Material class (see [`EnergyLedger::class`]) and index of its law.
    pub class: u16,
    pub law: u16,
    pub with_support: bool,
    /// Active sub-contacts at the last evaluation.
    pub active: u16,
    /// Force on `i` (N) and torques on `i` and `j` (N m) of the last evaluation.
    pub force: Vector,
    pub torque_i: Vector,
    pub torque_j: Vector,
}

/// One candidate sub-contact with its history.
#[derive(Clone, Debug)]
pub(crate) struct Slot {
    pub cand: Candidate,
    pub active: bool,
    /// The sub-contact ended during the last step.
    pub ended: bool,
    pub state: ContactState,
    /// Contact point (m) at the last evaluation.
    pub point: Vector,
    /// Overlap (m) at the last evaluation.
    pub overlap: Real,
    /// Energy dissipated in the last step (J): normal, friction.
    pub dissipated: [Real; 2],
    /// The ECS entity mirroring this sub-contact, while active.
    pub entity: Option<hecs::Entity>,
}

impl Slot {
    fn new(cand: Candidate) -> Self {
        Slot {
            cand,
            active: false,
            ended: false,
            state: ContactState::default(),
            point: Vector::zeros(),
            overlap: 0.0,
            dissipated: [0.0; 2],
            entity: None,
        }
    }
}

/// A contact law with how it is applied to a material pair.
#[derive(Debug)]
pub(crate) struct LawEntry {
    pub law: Box<dyn ContactLaw>,
    pub name: String,
    /// Share the stiffness among the active points of a body pair.
    pub share_stiffness: bool,
}

/// The Verlet list and its sub-contacts.
#[derive(Debug, Default)]
pub(crate) struct ContactTable {
    pub pairs: Vec<Pair>,
    pub slots: Vec<Slot>,
    /// Body `b`'s pairs: `incidence[incidence_start[b]..incidence_start[b + 1]]`, each entry
    /// `pair << 1 | (1 if b is the pair's j)`, in increasing pair order.
    pub incidence_start: Vec<u32>,
    pub incidence: Vec<u32>,
    /// Per-chunk, per-class dissipation of the last step: `chunks x classes` entries.
    pub chunk_energy: Vec<[Real; 2]>,
}

/// Everything the contact evaluation reads.
pub(crate) struct EvalContext<'a> {
    pub bodies: &'a [BodyState],
    pub feats: &'a Features,
    pub shapes: &'a [ShapeEntry],
    pub laws: &'a [LawEntry],
    pub dt: Real,
}

impl ContactTable {
    /// Evaluates every candidate: forces on the pairs, histories updated, energies booked per
    /// chunk and class. Parallel over fixed chunks of pairs.
    pub fn evaluate(&mut self, ctx: &EvalContext, classes: usize) {
        let n_chunks = self.pairs.len().div_ceil(PAIR_CHUNK);
        self.chunk_energy.clear();
        self.chunk_energy.resize(n_chunks * classes, [0.0; 2]);
        let (pairs, total) = (&self.pairs, self.slots.len());
        let slot_bounds: Vec<usize> = (0..=n_chunks)
            .map(|c| {
                pairs
                    .get(c * PAIR_CHUNK)
                    .map_or(total, |p| p.start as usize)
            })
            .collect();
        let slot_chunks = split_by(&mut self.slots, slot_bounds.into_iter());
        let classes = classes.max(1);
        self.pairs
            .par_chunks_mut(PAIR_CHUNK)
            .zip(slot_chunks.into_par_iter())
            .zip(self.chunk_energy.par_chunks_mut(classes))
            .for_each(|((pairs, slots), energy)| {
                let base = pairs[0].start as usize;
                for pair in pairs.iter_mut() {
                    let s = &mut slots[pair.start as usize - base..pair.end as usize - base];
                    let d = eval_pair(pair, s, ctx);
                    let e = &mut energy[pair.class as usize];
                    e[0] += d[0];
                    e[1] += d[1];
                }
            });
    }

    /// Adds the last step's dissipation to the ledger, chunk by chunk in order.
    pub fn book(&self, ledger: &mut EnergyLedger) {
        for chunk in self.chunk_energy.chunks(ledger.class_count().max(1)) {
            ledger.add_all(chunk);
        }
    }

    /// Contact force and torque on each body, summed over its pairs in pair order.
    pub fn reduce_onto(&self, bodies: &mut [BodyState]) {
        let pairs = &self.pairs;
        let (start, inc) = (&self.incidence_start, &self.incidence);
        bodies.par_iter_mut().enumerate().for_each(|(b, body)| {
            let (mut f, mut t) = (Vector::zeros(), Vector::zeros());
            for &e in &inc[start[b] as usize..start[b + 1] as usize] {
                let p = &pairs[(e >> 1) as usize];
                if e & 1 == 0 {
                    f += p.force;
                    t += p.torque_i;
                } else {
                    f -= p.force;
                    t += p.torque_j;
                }
            }
            body.force = f;
            body.torque = t;
        });
    }

    /// Elastic energy (J) stored in all active sub-contacts.
    pub fn stored_energy(&self) -> Real {
        self.slots
            .par_chunks(4096)
            .map(|c| {
                c.iter()
                    .map(|s| s.state.stored_normal + s.state.stored_tangential)
                    .sum::<Real>()
            })
            .collect::<Vec<_>>()
            .iter()
            .sum()
    }

    /// Rebuilds the list for the current poses; histories carry over. Entities of sub-contacts
    /// that leave the list are appended to `despawn`.
    pub fn rebuild(
        &mut self,
        bodies: &mut [BodyState],
        feats: &Features,
        shapes: &[ShapeEntry],
        class_law: &[Option<u16>],
        ledger: &EnergyLedger,
        margin: Real,
        despawn: &mut Vec<hecs::Entity>,
    ) {
        let new_pairs = find_pairs(bodies, feats, shapes, class_law, ledger, margin);
        // Match each new pair with the old one of the same bodies (both lists are sorted).
        let old_pairs = std::mem::take(&mut self.pairs);
        let old_slots = std::mem::take(&mut self.slots);
        let mut matched = vec![None; new_pairs.len()];
        let mut k = 0;
        for (n, p) in new_pairs.iter().enumerate() {
            while k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) < (p.i, p.j) {
                collect_entities(
                    &old_slots[old_pairs[k].start as usize..old_pairs[k].end as usize],
                    despawn,
                );
                k += 1;
            }
            if k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) == (p.i, p.j) {
                matched[n] = Some(k);
                k += 1;
            }
        }
        for op in &old_pairs[k..] {
            collect_entities(&old_slots[op.start as usize..op.end as usize], despawn);
        }
        let ctx_bodies: &[BodyState] = bodies;
        let per_pair: Vec<(Vec<Slot>, Vec<hecs::Entity>)> = new_pairs
            .par_iter()
            .zip(matched.par_iter())
            .map(|(p, m)| {
                let (i, j) = (p.i as usize, p.j as usize);
                let (bi, bj) = (&ctx_bodies[i], &ctx_bodies[j]);
                let (shi, shj) = (&shapes[bi.shape as usize], &shapes[bj.shape as usize]);
                let mut cands = Vec::new();
                candidates(
                    &feats.view(i, &shi.shape),
                    &bi.pos,
                    shi.core_radius,
                    &feats.view(j, &shj.shape),
                    &bj.pos,
                    shj.core_radius,
                    margin,
                    &mut cands,
                );
                let mut slots: Vec<Slot> = cands.into_iter().map(Slot::new).collect();
                let mut gone = Vec::new();
                if let Some(k) = *m {
                    let old = &old_slots[old_pairs[k].start as usize..old_pairs[k].end as usize];
                    let mut a = 0;
                    for o in old {
                        while a < slots.len() && slots[a].cand < o.cand {
                            a += 1;
                        }
                        if a < slots.len() && slots[a].cand == o.cand {
                            slots[a] = o.clone();
                        } else if let Some(e) = o.entity {
                            gone.push(e);
                        }
                    }
                }
                (slots, gone)
            })
            .collect();
        let mut slots = Vec::with_capacity(per_pair.iter().map(|p| p.0.len()).sum());
        let mut pairs = new_pairs;
        for ((p, (s, gone)), m) in pairs.iter_mut().zip(per_pair).zip(&matched) {
            p.start = slots.len() as u32;
            slots.extend(s);
            p.end = slots.len() as u32;
            despawn.extend(gone);
            if let Some(k) = *m {
                let o = &old_pairs[k];
                (p.active, p.force, p.torque_i, p.torque_j) =
                    (o.active, o.force, o.torque_i, o.torque_j);
            }
        }
        // Incidence lists, for the deterministic reduction of forces onto bodies.
        let mut count = vec![0u32; bodies.len() + 1];
        for p in &pairs {
            count[p.i as usize + 1] += 1;
            count[p.j as usize + 1] += 1;
        }
        for b in 0..bodies.len() {
            count[b + 1] += count[b];
        }
        let mut fill = count.clone();
        let mut incidence = vec![0u32; 2 * pairs.len()];
        for (k, p) in pairs.iter().enumerate() {
            incidence[fill[p.i as usize] as usize] = (k as u32) << 1;
            fill[p.i as usize] += 1;
            incidence[fill[p.j as usize] as usize] = (k as u32) << 1 | 1;
            fill[p.j as usize] += 1;
        }
        self.pairs = pairs;
        self.slots = slots;
        self.incidence_start = count;
        self.incidence = incidence;
        for b in bodies.iter_mut() {
            b.pos0 = b.pos;
            b.rot0 = b.rot;
        }
    }

    /// Renumbers bodies after a structural change: `map[old] = Some(new)`, or `None` for a removed
    /// body, whose sub-contacts are dropped: their stored energy is booked as dissipated (it is
    /// lost with the body) and their entities are appended to `despawn`.
    pub fn renumber(
        &mut self,
        map: &[Option<u32>],
        ledger: &mut EnergyLedger,
        despawn: &mut Vec<hecs::Entity>,
    ) {
        let mut pairs = Vec::with_capacity(self.pairs.len());
        let mut slots = Vec::with_capacity(self.slots.len());
        for p in &self.pairs {
            let old = &self.slots[p.start as usize..p.end as usize];
            match (map[p.i as usize], map[p.j as usize]) {
                (Some(i), Some(j)) => {
                    let mut q = p.clone();
                    q.i = i;
                    q.j = j;
                    q.start = slots.len() as u32;
                    slots.extend_from_slice(old);
                    q.end = slots.len() as u32;
                    pairs.push(q);
                }
                _ => {
                    for s in old {
                        ledger.add(
                            p.class as usize,
                            crate::energy::Mechanism::Normal,
                            s.state.stored_normal,
                        );
                        ledger.add(
                            p.class as usize,
                            crate::energy::Mechanism::Friction,
                            s.state.stored_tangential,
                        );
                    }
                    collect_entities(old, despawn);
                }
            }
        }
        self.pairs = pairs;
        self.slots = slots;
        self.incidence_start.clear();
        self.incidence.clear();
    }

    /// Views of the sub-contacts active at, or ended in, the last step.
    pub fn views(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.pairs.iter().flat_map(move |p| {
            self.slots[p.start as usize..p.end as usize]
                .iter()
                .filter(|s| s.active || s.ended)
                .map(move |s| SubContactView {
                    body_i: p.i,
                    body_j: p.j,
                    class: p.class as usize,
                    with_support: p.with_support,
                    point: s.point,
                    normal_force: s.state.normal_force,
                    dissipated_normal: s.dissipated[0],
                    dissipated_friction: s.dissipated[1],
                    ended: s.ended,
                })
        })
    }
}

fn collect_entities(slots: &[Slot], despawn: &mut Vec<hecs::Entity>) {
    despawn.extend(slots.iter().filter_map(|s| s.entity));
}

/// The largest per-body displacement bound since the last rebuild (m): translation plus rotation
/// angle times the core radius.
pub(crate) fn max_displacement(bodies: &[BodyState], shapes: &[ShapeEntry]) -> Real {
    bodies
        .par_iter()
        .map(|b| {
            let turn = (b.rot * b.rot0.inverse()).angle();
            (b.pos - b.pos0).norm() + turn * shapes[b.shape as usize].core_radius
        })
        .reduce(|| 0.0, Real::max)
}

/// Body pairs whose cores may come within `margin` of touching: a uniform grid for free bodies,
/// and a direct test of each free body against each support. Sorted by `(i, j)`.
fn find_pairs(
    bodies: &[BodyState],
    feats: &Features,
    shapes: &[ShapeEntry],
    class_law: &[Option<u16>],
    ledger: &EnergyLedger,
    margin: Real,
) -> Vec<Pair> {
    let reach = |b: &BodyState| {
        let s = &shapes[b.shape as usize];
        s.core_radius + s.shape.radius()
    };
    let free: Vec<usize> = (0..bodies.len()).filter(|&b| !bodies[b].support).collect();
    let supports: Vec<usize> = (0..bodies.len()).filter(|&b| bodies[b].support).collect();
    let max_reach = free.iter().map(|&b| reach(&bodies[b])).fold(0.0, Real::max);
    let cell = 2.0 * max_reach + margin;
    let key = |p: &Vector| {
        let c = p / cell;
        (c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64)
    };
    let mut keyed: Vec<((i64, i64, i64), usize)> =
        free.iter().map(|&b| (key(&bodies[b].pos), b)).collect();
    keyed.sort_unstable();
    let make = |i: usize, j: usize| -> Option<Pair> {
        let (a, b) = (i.min(j), i.max(j));
        let class = ledger.class(bodies[a].material, bodies[b].material);
        let law = class_law[class]?;
        Some(Pair {
            i: a as u32,
            j: b as u32,
            start: 0,
            end: 0,
            class: class as u16,
            law,
            with_support: bodies[a].support || bodies[b].support,
            active: 0,
            force: Vector::zeros(),
            torque_i: Vector::zeros(),
            torque_j: Vector::zeros(),
        })
    };
    let mut pairs: Vec<Pair> = free
        .par_iter()
        .flat_map_iter(|&i| {
            let bi = &bodies[i];
            let (cx, cy, cz) = key(&bi.pos);
            let mut out = Vec::new();
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let k = (cx + dx, cy + dy, cz + dz);
                        let lo = keyed.partition_point(|e| e.0 < k);
                        for &(kk, j) in &keyed[lo..] {
                            if kk != k {
                                break;
                            }
                            if j <= i {
                                continue;
                            }
                            let bj = &bodies[j];
                            if (bi.pos - bj.pos).norm() < reach(bi) + reach(bj) + margin {
                                out.extend(make(i, j));
                            }
                        }
                    }
                }
            }
            for &s in &supports {
                let ss = &shapes[bodies[s].shape as usize].shape;
                let d = point_core_distance(&bi.pos, &feats.view(s, ss));
                if d < reach(bi) + ss.radius() + margin {
                    out.extend(make(i, s));
                }
            }
            out
        })
        .collect();
    pairs.sort_unstable_by_key(|p| (p.i, p.j));
    pairs
}

/// Evaluates the sub-contacts of one pair; returns the energy dissipated in this step (J):
/// normal, friction.
#[inline]
fn eval_pair(pair: &mut Pair, slots: &mut [Slot], ctx: &EvalContext) -> [Real; 2] {
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&ctx.bodies[i], &ctx.bodies[j]);
    let (shi, shj) = (
        &ctx.shapes[bi.shape as usize].shape,
        &ctx.shapes[bj.shape as usize].shape,
    );
    let (si, sj) = (ctx.feats.view(i, shi), ctx.feats.view(j, shj));
    let entry = &ctx.laws[pair.law as usize];
    let share = if entry.share_stiffness {
        1.0 / Real::from(pair.active.max(1))
    } else {
        1.0
    };
    let effective_mass = match (bi.support, bj.support) {
        (true, _) => bj.mass,
        (_, true) => bi.mass,
        _ => bi.mass * bj.mass / (bi.mass + bj.mass),
    };
    let radii = [shi.radius(), shj.radius()];
    let rel_vel = |p: &Vector| {
        (bi.vel + bi.angvel.cross(&(p - bi.pos))) - (bj.vel + bj.angvel.cross(&(p - bj.pos)))
    };
    let (mut force, mut ti, mut tj) = (Vector::zeros(), Vector::zeros(), Vector::zeros());
    let mut active = 0u16;
    let mut dissipated = [0.0; 2];
    for slot in slots.iter_mut() {
        slot.ended = false;
        match evaluate(&si, &sj, slot.cand) {
            Some(g) => {
                let kin = ContactKinematics {
                    overlap: g.overlap,
                    normal: g.normal,
                    relative_velocity: rel_vel(&g.point),
                    dt: ctx.dt,
                    effective_mass,
                    radii,
                    stiffness_share: share,
                };
                let r = entry.law.respond(&kin, &mut slot.state);
                slot.active = true;
                slot.point = g.point;
                slot.overlap = g.overlap;
                slot.dissipated = [r.dissipated_normal, r.dissipated_friction];
                force += r.force;
                ti += (g.point - bi.pos).cross(&r.force);
                tj -= (g.point - bj.pos).cross(&r.force);
                active += 1;
            }
            None if slot.active => {
                // The identity ended during this step. Its last force acted over the first half of
                // the step (velocity-Verlet), doing work -1/2 F.v dt on the contact; what it
                // stored is lost with it.
                let st = &slot.state;
                let v = rel_vel(&slot.point);
                let wn = -0.5 * st.normal_force * st.normal.dot(&v) * ctx.dt;
                let wt = -0.5 * st.tangential_force.dot(&v) * ctx.dt;
                slot.dissipated = [wn + st.stored_normal, wt + st.stored_tangential];
                slot.state = ContactState::default();
                slot.active = false;
                slot.ended = true;
                slot.overlap = 0.0;
            }
            None => {
                slot.dissipated = [0.0; 2];
            }
        }
        dissipated[0] += slot.dissipated[0];
        dissipated[1] += slot.dissipated[1];
    }
    pair.force = force;
    pair.torque_i = ti;
    pair.torque_j = tj;
    pair.active = active;
    dissipated
}
