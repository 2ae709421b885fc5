//! The contact table's orchestration: the level-1 rebuild with histories carried over, the
//! renumbering and injection of pairs, the parallel evaluation over chunks, and the reduction
//! of the pairs' forces onto the bodies in a fixed order.

use super::block::Block;
use super::bodies::{turn_reach, BodyKind, BodyState, Features, ShapeEntry};
use super::broad::find_pairs;
use super::narrow::{evaluate_chunk, Depths, EvalContext, Scratch, SCRATCH};
use super::store::{bytes, f32_below, Pair, Slot, PAIR_CHUNK};
use crate::energy::EnergyLedger;
use crate::law::ContactState;
use crate::{Real, Vector};
use rayon::prelude::*;
use talus_geometry::Candidate;

/// Old blocks released by a layout walk between two hand-backs of the free heap pages.
const RELEASE_EVERY: usize = 32;
/// The margins of the two list levels (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Margins {
    pub pair: Real,
    pub subcontact: Real,
}

/// The two-level Verlet list and its sub-contacts.
#[derive(Debug, Default)]
pub(crate) struct ContactTable {
    pub pairs: Vec<Pair>,
    /// Block `b` holds the near records of `pairs[b * PAIR_CHUNK..(b + 1) * PAIR_CHUNK]`.
    pub blocks: Vec<Block>,
    /// Positions of the bodies (m) at the last level-1 rebuild, for its criterion.
    pub anchors: Vec<Vector>,
    /// The pairs whose first body is `b`: `pairs[pair_start[b]..pair_start[b + 1]]` (the pairs
    /// are sorted by `(i, j)`).
    pub pair_start: Vec<u32>,
    /// The pairs whose second body is `b`, in increasing order:
    /// `j_pairs[j_start[b]..j_start[b + 1]]`. They all come before `b`'s own (their first
    /// body is below `b`), so that a body's pairs are summed in pair order.
    pub j_start: Vec<u32>,
    pub j_pairs: Vec<u32>,
    /// Per-chunk, per-class dissipation of the last step: `chunks x classes` entries.
    pub chunk_energy: Vec<[Real; 3]>,
    /// Level-2 refreshes since the start.
    pub refreshes: u64,
    /// Deepest overlaps of the last evaluation, as fractions of the sum of the two bodies'
    /// sweeping radii (1: their cores meet): of the sub-contacts touching, and of those that
    /// ended in the step.
    pub deepest: Depths,
    /// Sub-contacts dropped with their pair (a body removed, or the pair left the list) since
    /// the simulation last took them: their stored energy went to the ledger as dissipated.
    pub dropped: Vec<Dropped>,
}

/// A sub-contact dropped with its pair, in the body numbering of the moment it was dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dropped {
    /// Dense indices of the pair's bodies.
    pub i: u32,
    pub j: u32,
    /// Material class.
    pub class: u16,
    /// Last contact point (m).
    pub point: Vector,
    /// Last normal force (N).
    pub normal_force: Real,
    /// Elastic energy it held, normal, tangential and rolling (J): booked as dissipated.
    pub stored: [Real; 3],
}

/// The blocks taken off the pair list while it is reordered: a pair's `near` is then a global
/// index, and block `b`'s records are numbered from `first[b]` (one more entry, the total).
struct Detached {
    blocks: Vec<Block>,
    first: Vec<u32>,
}

impl Detached {
    /// Block and local index of the record with global index `id`.
    fn locate(&self, id: u32) -> (usize, usize) {
        let b = self.first.partition_point(|&f| f <= id) - 1;
        (b, (id - self.first[b]) as usize)
    }

    /// A detached pair's histories.
    fn slots(&self, p: &Pair) -> &[Slot] {
        if p.is_far() {
            return &[];
        }
        let (b, r) = self.locate(p.near);
        &self.blocks[b].slots[self.blocks[b].near[r].slots.range()]
    }
}
impl ContactTable {
    /// Evaluates every pair (refreshing its candidates first if its bodies moved too much):
    /// forces on the pairs, histories updated, energies booked per chunk and class. Parallel
    /// over fixed chunks of pairs, each with its block.
    pub fn evaluate(&mut self, ctx: &EvalContext, classes: usize) {
        let classes = classes.max(1);
        let n_chunks = self.pairs.len().div_ceil(PAIR_CHUNK);
        assert_eq!(self.blocks.len(), n_chunks, "one block per chunk of pairs");
        self.chunk_energy.clear();
        self.chunk_energy.resize(n_chunks * classes, [0.0; 3]);
        let (refreshes, deepest) = self
            .pairs
            .par_chunks_mut(PAIR_CHUNK)
            .zip(self.blocks.par_iter_mut())
            .zip(self.chunk_energy.par_chunks_mut(classes))
            .map(|((pairs, block), energy)| {
                SCRATCH.with(|cell| match cell.try_borrow_mut() {
                    Ok(mut scratch) => evaluate_chunk(pairs, block, energy, ctx, &mut scratch),
                    // Entered again on this thread (a law running parallel work of its own).
                    Err(_) => evaluate_chunk(pairs, block, energy, ctx, &mut Scratch::default()),
                })
            })
            // A sum of integers and a max: the same in any order, for any thread count.
            .reduce(|| (0, Depths::default()), |a, b| (a.0 + b.0, a.1.max(b.1)));
        self.refreshes += refreshes;
        self.deepest = deepest;
    }

    /// Adds the last step's dissipation to the ledger, chunk by chunk in order.
    pub fn book(&self, ledger: &mut EnergyLedger) {
        for chunk in self.chunk_energy.chunks(ledger.class_count().max(1)) {
            ledger.add_all(chunk);
        }
    }

    /// Contact force and torque on each body, summed over its pairs in pair order, then `then`
    /// applied to the body (in the same pass).
    pub fn reduce_onto(&self, bodies: &mut [BodyState], then: impl Fn(&mut BodyState) + Sync) {
        let (pairs, blocks) = (&self.pairs, &self.blocks);
        let (own, j_start, j_pairs) = (&self.pair_start, &self.j_start, &self.j_pairs);
        // A pair has a force exactly when it has an active sub-contact: the others (far pairs,
        // and half the near ones) are skipped without reading their block.
        let force_of = |k: usize| {
            let (p, block) = (&pairs[k], &blocks[k / PAIR_CHUNK]);
            debug_assert!(p.active > 0 || block.wrench(p).is_none());
            (p.active > 0).then(|| block.wrench(p)).flatten()
        };
        bodies.par_iter_mut().enumerate().for_each(|(b, body)| {
            let (mut f, mut m) = (Vector::zeros(), Vector::zeros());
            for &k in &j_pairs[j_start[b] as usize..j_start[b + 1] as usize] {
                if let Some(w) = force_of(k as usize) {
                    f -= w.force;
                    m -= w.moment;
                }
            }
            for k in own[b] as usize..own[b + 1] as usize {
                if let Some(w) = force_of(k) {
                    f += w.force;
                    m += w.moment;
                }
            }
            body.force = f;
            body.torque = m - body.pos.cross(&f);
            then(body);
        });
    }

    /// Every pair with its histories, in pair order.
    pub fn pairs_slots(&self) -> impl Iterator<Item = (&Pair, &[Slot])> + '_ {
        self.pairs
            .chunks(PAIR_CHUNK)
            .zip(&self.blocks)
            .flat_map(|(ps, b)| ps.iter().map(move |p| (p, b.slots(p))))
    }

    /// `f` applied to every history with its pair, in pair order.
    pub fn for_each_slot_mut(&mut self, mut f: impl FnMut(&Pair, &mut Slot)) {
        for (ps, b) in self.pairs.chunks(PAIR_CHUNK).zip(&mut self.blocks) {
            for p in ps {
                for s in b.slots_mut(p) {
                    f(p, s);
                }
            }
        }
    }

    /// Elastic energy (J) stored in all active sub-contacts.
    pub fn stored_energy(&self) -> Real {
        self.pairs
            .par_chunks(PAIR_CHUNK)
            .zip(self.blocks.par_iter())
            .map(|(ps, b)| {
                ps.iter()
                    .flat_map(|p| b.slots(p))
                    .map(|s| {
                        let st = &s.state;
                        st.stored_normal + st.stored_tangential + st.stored_rolling
                    })
                    .sum::<Real>()
            })
            .collect::<Vec<_>>()
            .iter()
            .sum()
    }

    /// Takes the blocks off the pair list, each pair's `near` made a global index; their
    /// orphaned mirror entities go to `despawn`.
    fn detach(&mut self, despawn: &mut Vec<hecs::Entity>) -> Detached {
        self.drain_orphans(despawn);
        let blocks = std::mem::take(&mut self.blocks);
        let mut first = Vec::with_capacity(blocks.len() + 1);
        let mut total = 0u32;
        for b in &blocks {
            first.push(total);
            total += b.near.len() as u32;
        }
        first.push(total);
        for (k, p) in self.pairs.iter_mut().enumerate() {
            if !p.is_far() {
                p.near += first[k / PAIR_CHUNK];
            }
        }
        Detached { blocks, first }
    }

    /// Lays the detached records out in new blocks, in the order of the (possibly reordered)
    /// pair list. The pairs must have kept their relative order: an old block is released as
    /// soon as the walk has passed it, so that the records are never held twice.
    ///
    /// The heap's free pages are handed back before the walk, every [`RELEASE_EVERY`] old
    /// blocks during it and after it: otherwise the new blocks take fresh pages while the
    /// released ones stay resident, and the peak holds both layouts.
    fn attach(&mut self, mut old: Detached) {
        crate::heap::release_free_heap();
        let mut blocks = Vec::with_capacity(self.pairs.len().div_ceil(PAIR_CHUNK));
        let mut released = 0;
        for chunk in self.pairs.chunks_mut(PAIR_CHUNK) {
            let mut block = Block::default();
            block.reserve_for(chunk.iter().filter(|p| !p.is_far()).map(|p| {
                let (b, r) = old.locate(p.near);
                &old.blocks[b].near[r]
            }));
            for p in chunk.iter_mut().filter(|p| !p.is_far()) {
                let (b, r) = old.locate(p.near);
                debug_assert!(b >= released, "pairs kept their order");
                while released < b {
                    old.blocks[released] = Block::default();
                    released += 1;
                    if released.is_multiple_of(RELEASE_EVERY) {
                        crate::heap::release_free_heap();
                    }
                }
                let n = old.blocks[b].near[r];
                block.push_from(p, &old.blocks[b], &n);
            }
            blocks.push(block);
        }
        self.blocks = blocks;
        drop(old);
        crate::heap::release_free_heap();
    }

    /// Rebuilds level 1 for the current positions; pairs that remain keep their candidates and
    /// histories. Entities of sub-contacts whose pair left the list go to `despawn`.
    pub fn rebuild(
        &mut self,
        bodies: &mut [BodyState],
        feats: &Features,
        shapes: &[ShapeEntry],
        kinds: &[BodyKind],
        class_law: &[Option<u16>],
        ledger: &mut EnergyLedger,
        margins: Margins,
        despawn: &mut Vec<hecs::Entity>,
    ) {
        // Keys first (8 bytes a pair); the list is then updated in place, so that a rebuild
        // never holds two copies of it.
        let keys = find_pairs(
            bodies,
            feats,
            shapes,
            kinds,
            class_law,
            ledger,
            margins.pair,
        );
        let old = self.detach(despawn);
        // Pairs that remain keep their candidates and histories; the others go.
        let mut next = keys.iter().peekable();
        self.pairs.retain(|p| {
            while next.next_if(|&k| k < (p.i, p.j)).is_some() {}
            let keep = next.next_if_eq(&(p.i, p.j)).is_some();
            if !keep {
                drop_pair(p, old.slots(p), ledger, despawn, &mut self.dropped);
            }
            keep
        });
        drop(next);
        // The keys not yet listed, in order.
        let mut born = Vec::with_capacity(keys.len() - self.pairs.len());
        let mut listed = self.pairs.iter().map(|p| (p.i, p.j)).peekable();
        for key in keys.iter() {
            if listed.next_if_eq(&key).is_none() {
                born.push(key);
            }
        }
        drop(keys);
        // Merge from the back: the kept pairs move up to their final places, the new ones are
        // written into the gaps. Every pair moves at most once.
        let kept = self.pairs.len();
        self.pairs.reserve_exact(born.len());
        self.pairs
            .resize_with(kept + born.len(), || Pair::new(0, 0, 0, 0, false));
        let (mut r, mut q) = (kept, born.len());
        for w in (0..self.pairs.len()).rev() {
            if q == 0 {
                break; // the rest of the kept pairs are already in place
            }
            let from_kept = r > 0 && {
                let p = &self.pairs[r - 1];
                (p.i, p.j) > born[q - 1]
            };
            if from_kept {
                self.pairs.swap(w, r - 1);
                r -= 1;
            } else {
                let (i, j) = born[q - 1];
                let (a, b) = (
                    bodies[i as usize].kind_in(kinds),
                    bodies[j as usize].kind_in(kinds),
                );
                let class = ledger.class(a.material, b.material);
                let law = class_law[class].expect("find_pairs keeps pairs with a law");
                self.pairs[w] = Pair::new(i, j, class as u16, law, a.support || b.support);
                q -= 1;
            }
        }
        debug_assert!(self
            .pairs
            .windows(2)
            .all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j)));
        drop(born);
        self.index_pairs(bodies.len());
        // The level-1 criterion counts from here: positions kept, rotations from zero (the
        // pairs' level-2 references follow, still rounded down).
        self.anchors.clear();
        self.anchors.extend(bodies.iter().map(|b| b.pos));
        for p in &mut self.pairs {
            let reach = turn_reach(&bodies[p.i as usize], &bodies[p.j as usize], shapes);
            p.turn0 = f32_below(Real::from(p.turn0) - reach);
        }
        for b in bodies.iter_mut() {
            b.turned = 0.0;
        }
        // The blocks are laid out last, into the heap's pages that the temporaries above and
        // the lists' growth since the last rebuild left free.
        self.attach(old);
    }

    /// Renumbers bodies after a structural change: `map[old] = Some(new)`, or `None` for a removed
    /// body, whose pairs are dropped (their stored energy is booked as dissipated: it is lost
    /// with the body). Surviving bodies keep their order, so the pairs stay sorted.
    pub fn renumber(
        &mut self,
        map: &[Option<u32>],
        ledger: &mut EnergyLedger,
        despawn: &mut Vec<hecs::Entity>,
    ) {
        let old = self.detach(despawn);
        self.pairs
            .retain_mut(|p| match (map[p.i as usize], map[p.j as usize]) {
                (Some(i), Some(j)) => {
                    (p.i, p.j) = (i, j);
                    true
                }
                _ => {
                    drop_pair(p, old.slots(p), ledger, despawn, &mut self.dropped);
                    false
                }
            });
        self.attach(old);
        self.clear_pair_index();
    }

    /// Replaces the table by restored active sub-contacts `(i, j, candidate, point, state)`.
    pub fn inject(
        &mut self,
        mut records: Vec<(u32, u32, Candidate, Vector, ContactState)>,
        bodies: &[BodyState],
        kinds: &[BodyKind],
        ledger: &EnergyLedger,
        class_law: &[Option<u16>],
    ) {
        debug_assert!(self.blocks.iter().all(|b| b.orphans.is_empty()));
        records.sort_by_key(|r| (r.0, r.1, r.2));
        // The pairs, each with the range of its records (those of a class without law dropped).
        self.pairs.clear();
        let mut ranges: Vec<std::ops::Range<usize>> = Vec::new();
        for (k, r) in records.iter().enumerate() {
            if let Some(p) = self.pairs.last_mut().filter(|p| (p.i, p.j) == (r.0, r.1)) {
                p.active += 1;
                ranges.last_mut().expect("one per pair").end = k + 1;
                continue;
            }
            let (a, b) = (
                bodies[r.0 as usize].kind_in(kinds),
                bodies[r.1 as usize].kind_in(kinds),
            );
            let class = ledger.class(a.material, b.material);
            if let Some(law) = class_law[class] {
                let mut pair = Pair::new(r.0, r.1, class as u16, law, a.support || b.support);
                pair.active = 1;
                self.pairs.push(pair);
                ranges.push(k..k + 1);
            }
        }
        let mut slots = Vec::new();
        self.blocks =
            (self
                .pairs
                .chunks_mut(PAIR_CHUNK)
                .zip(ranges.chunks(PAIR_CHUNK)))
            .map(|(chunk, ranges)| {
                let mut block = Block::default();
                for (p, range) in chunk.iter_mut().zip(ranges) {
                    slots.clear();
                    slots.extend(records[range.clone()].iter().map(
                        |&(_, _, cand, point, state)| {
                            let mut slot = Slot::new(cand);
                            slot.set_flags(true, false);
                            (slot.point, slot.state) = (point, state);
                            slot
                        },
                    ));
                    block.push(p, None, &[], &slots);
                }
                block
            })
            .collect();
        self.clear_pair_index();
    }

    /// Indexes the pairs by body, for the deterministic reduction of forces onto bodies (the
    /// buffers reused when large enough).
    fn index_pairs(&mut self, bodies: usize) {
        let pairs = &self.pairs;
        let (own, start) = (&mut self.pair_start, &mut self.j_start);
        own.clear();
        own.resize(bodies + 1, 0);
        start.clear();
        start.resize(bodies + 1, 0);
        for p in pairs {
            own[p.i as usize + 1] += 1;
            start[p.j as usize + 1] += 1;
        }
        for b in 0..bodies {
            own[b + 1] += own[b];
            start[b + 1] += start[b];
        }
        if self.j_pairs.capacity() < pairs.len() {
            self.j_pairs = Vec::new(); // freed before the larger one is taken, not after
        }
        self.j_pairs.clear();
        self.j_pairs.resize(pairs.len(), 0);
        // `start[j]` serves as the fill cursor of body `j`, then is shifted back.
        for (k, p) in pairs.iter().enumerate() {
            let at = &mut start[p.j as usize];
            self.j_pairs[*at as usize] = k as u32;
            *at += 1;
        }
        for b in (1..=bodies).rev() {
            start[b] = start[b - 1];
        }
        start[0] = 0;
    }

    /// Forgets the index of the pairs by body (the pairs changed; the next rebuild redoes it).
    fn clear_pair_index(&mut self) {
        self.pair_start.clear();
        self.j_start.clear();
        self.j_pairs.clear();
    }

    /// Marks every pair's candidates for refresh (after a checkpoint, so that a restarted run
    /// and the uninterrupted one continue from identical lists).
    pub fn invalidate(&mut self) {
        for p in &mut self.pairs {
            p.stale = true;
        }
    }

    /// Bytes held by the table's buffers (by capacity): pairs, near records, candidates,
    /// histories, the rest (incidence lists, rebuild positions, chunk energies).
    pub fn memory(&self) -> [usize; 5] {
        let mut m = [bytes(&self.pairs), 0, 0, 0, 0];
        for b in &self.blocks {
            m[1] += bytes(&b.near) + bytes(&b.wrenches);
            m[2] += bytes(&b.cands);
            m[3] += bytes(&b.slots);
        }
        m[4] = bytes(&self.blocks)
            + bytes(&self.anchors)
            + bytes(&self.pair_start)
            + bytes(&self.j_start)
            + bytes(&self.j_pairs)
            + bytes(&self.chunk_energy);
        m
    }

    /// Moves the mirror entities of sub-contacts whose history is gone to `despawn`.
    pub fn drain_orphans(&mut self, despawn: &mut Vec<hecs::Entity>) {
        for b in &mut self.blocks {
            despawn.append(&mut b.orphans);
        }
    }

    /// Hands every orphaned mirror entity to `despawn`, one at a time (no list of them all),
    /// and frees the blocks' lists of orphans.
    pub fn despawn_orphans(&mut self, mut despawn: impl FnMut(hecs::Entity)) {
        for b in &mut self.blocks {
            std::mem::take(&mut b.orphans)
                .into_iter()
                .for_each(&mut despawn);
        }
    }

    /// Number of candidate and of active sub-contacts.
    pub fn counts(&self) -> (usize, usize) {
        let c = (self.pairs.chunks(PAIR_CHUNK).zip(&self.blocks))
            .map(|(ps, b)| ps.iter().map(|p| b.cands(p).len()).sum::<usize>())
            .sum();
        let a = self.pairs.iter().map(|p| p.active as usize).sum();
        (c, a)
    }
}
/// Books what a dropped pair's histories still store as dissipated and collects their entities.
fn drop_pair(
    p: &Pair,
    slots: &[Slot],
    ledger: &mut EnergyLedger,
    despawn: &mut Vec<hecs::Entity>,
    dropped: &mut Vec<Dropped>,
) {
    for s in slots {
        let st = &s.state;
        let stored = [st.stored_normal, st.stored_tangential, st.stored_rolling];
        if s.active() || stored != [0.0; 3] {
            dropped.push(Dropped {
                i: p.i,
                j: p.j,
                class: p.class,
                point: s.point,
                normal_force: s.state.normal_force,
                stored,
            });
        }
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
        ledger.add(
            p.class as usize,
            crate::energy::Mechanism::Rolling,
            s.state.stored_rolling,
        );
        despawn.extend(s.entity);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::block::tests::features;
    use crate::solver::store::tests::listed;

    #[test]
    fn relaying_the_blocks_follows_the_pairs() {
        // Three chunks' worth of pairs, each with one candidate naming it.
        let n = 3 * PAIR_CHUNK;
        let mut table = ContactTable {
            pairs: (0..n as u32)
                .map(|k| Pair::new(k, n as u32, 0, 0, false))
                .collect(),
            ..ContactTable::default()
        };
        for (ps, k) in table.pairs.chunks_mut(PAIR_CHUNK).zip(0..) {
            let mut b = Block::default();
            for (p, m) in ps.iter_mut().zip(0..) {
                if !(k * PAIR_CHUNK + m).is_multiple_of(3) {
                    b.set_cands(p, &listed(&[(k * PAIR_CHUNK + m) as u32]));
                }
            }
            table.blocks.push(b);
        }
        // Every other pair leaves; the survivors move up across block boundaries.
        let mut despawn = Vec::new();
        let old = table.detach(&mut despawn);
        table.pairs.retain(|p| p.i.is_multiple_of(2));
        table.attach(old);
        assert_eq!(table.blocks.len(), table.pairs.len().div_ceil(PAIR_CHUNK));
        for (ps, b) in table.pairs.chunks(PAIR_CHUNK).zip(&table.blocks) {
            for p in ps {
                let expect: Vec<u32> = if p.i.is_multiple_of(3) {
                    vec![]
                } else {
                    vec![p.i]
                };
                assert_eq!(features(b, p).0, expect, "pair {}", p.i);
            }
        }
    }
}
