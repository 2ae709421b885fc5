//! The storage of the contact table: one [`Block`] per chunk of pairs holds their near
//! records, candidates, histories and forces, each kind in one buffer in pair order, grown and
//! compacted in place.

use super::store::{Entry, Near, Pair, Slot, Span, Wrench, FAR, NO_WRENCH};

/// The near records, candidates and histories of the pairs of one chunk of [`PAIR_CHUNK`]
/// pairs, each kind in one buffer, laid out in pair order at every level-1 rebuild: the
/// evaluation walks them forward (no pointer chasing), and a chunk's evaluation owns its block.
/// A list that outgrows its room moves to the end of its buffer; the block is compacted, in
/// place, when more than a 32nd of a buffer is unused (left behind, or spare room).
#[derive(Clone, Debug, Default)]
pub(crate) struct Block {
    pub(crate) near: Vec<Near>,
    pub(crate) cands: Vec<Entry>,
    pub(crate) slots: Vec<Slot>,
    pub(crate) wrenches: Vec<Wrench>,
    /// Entries of `near`, `cands`, `slots` and `wrenches` that hold no live record: left
    /// behind by a list that moved, spare room in a list that shrank, a pair's force once it
    /// has no active sub-contact.
    pub(crate) dead: [usize; 4],
    /// Mirror entities of sub-contacts whose history is gone, to despawn at the next
    /// synchronisation.
    pub(crate) orphans: Vec<hecs::Entity>,
}

/// Grows `v` by at least `more` entries, by a 32nd of its length at least (amortised appends
/// without doubling the buffer).
fn grow<T>(v: &mut Vec<T>, more: usize) {
    if v.capacity() - v.len() < more {
        v.reserve_exact(more.max(v.len() / 32));
    }
}

fn span_len(n: usize) -> u16 {
    u16::try_from(n).expect("fewer than 65536 feature pairs per body pair")
}

impl Block {
    /// The pair's near record (`None` for a far pair).
    #[inline]
    pub fn near(&self, p: &Pair) -> Option<&Near> {
        self.near.get(p.near as usize)
    }

    /// The pair's level-2 candidates (none for a far pair).
    #[inline]
    pub fn cands(&self, p: &Pair) -> &[Entry] {
        self.near(p).map_or(&[], |n| &self.cands[n.cands.range()])
    }

    /// The pair's sub-contacts with a history, sorted by candidate (none for a far pair).
    #[inline]
    pub fn slots(&self, p: &Pair) -> &[Slot] {
        self.near(p).map_or(&[], |n| &self.slots[n.slots.range()])
    }

    #[inline]
    pub fn slots_mut(&mut self, p: &Pair) -> &mut [Slot] {
        match self.near.get(p.near as usize) {
            Some(n) => &mut self.slots[n.slots.range()],
            None => &mut [],
        }
    }

    /// The pair's force of the last evaluation (`None`: no force).
    #[inline]
    pub fn wrench(&self, p: &Pair) -> Option<&Wrench> {
        self.near(p)
            .and_then(|n| self.wrenches.get(n.wrench as usize))
    }

    /// Sets the force of the pair with record `n`: kept if it has an active sub-contact,
    /// released otherwise.
    pub(crate) fn set_wrench(&mut self, n: usize, w: Option<Wrench>) {
        let at = self.near[n].wrench;
        match (w, at == NO_WRENCH) {
            (Some(w), true) => {
                grow(&mut self.wrenches, 1);
                self.near[n].wrench = self.wrenches.len() as u32;
                self.wrenches.push(w);
            }
            (Some(w), false) => self.wrenches[at as usize] = w,
            (None, false) => {
                self.dead[3] += 1;
                self.near[n].wrench = NO_WRENCH;
            }
            (None, true) => {}
        }
    }

    /// Appends a near record for `p` holding `cands` and `slots`, each with no spare room, and
    /// its force if any.
    pub(crate) fn push(
        &mut self,
        p: &mut Pair,
        force: Option<Wrench>,
        cands: &[Entry],
        slots: &[Slot],
    ) {
        let near = Near {
            wrench: NO_WRENCH,
            cands: Span {
                start: self.cands.len() as u32,
                len: span_len(cands.len()),
                cap: span_len(cands.len()),
            },
            slots: Span {
                start: self.slots.len() as u32,
                len: span_len(slots.len()),
                cap: span_len(slots.len()),
            },
        };
        grow(&mut self.cands, cands.len());
        self.cands.extend_from_slice(cands);
        grow(&mut self.slots, slots.len());
        self.slots.extend_from_slice(slots);
        grow(&mut self.near, 1);
        p.near = self.near.len() as u32;
        self.near.push(near);
        self.set_wrench(p.near as usize, force);
    }

    /// Appends a copy of record `n` of block `from` (its lists and force included) for `p`.
    pub(crate) fn push_from(&mut self, p: &mut Pair, from: &Block, n: &Near) {
        let (c, s) = (&from.cands[n.cands.range()], &from.slots[n.slots.range()]);
        let w = from.wrenches.get(n.wrench as usize).copied();
        self.push(p, w, c, s);
    }

    /// Replaces the pair's candidates by `new` (in place if they fit).
    pub(crate) fn set_cands(&mut self, p: &mut Pair, new: &[Entry]) {
        let Some(n) = self.near.get_mut(p.near as usize) else {
            if !new.is_empty() {
                self.push(p, None, new, &[]);
            }
            return;
        };
        // Spare room counts as dead; the old list's entries all die if it moves.
        self.dead[1] += n.cands.len as usize;
        if new.len() > n.cands.cap as usize {
            self.dead[1] += new.len();
            n.cands.start = self.cands.len() as u32;
            n.cands.cap = span_len(new.len());
            grow(&mut self.cands, new.len());
            self.cands.extend_from_slice(new);
        } else {
            let s = n.cands.start as usize;
            self.cands[s..s + new.len()].copy_from_slice(new);
        }
        self.dead[1] -= new.len();
        n.cands.len = span_len(new.len());
    }

    /// Turns a pair with neither candidate nor history back into a far pair.
    pub(crate) fn release_if_empty(&mut self, p: &mut Pair) {
        if let Some(n) = self.near.get(p.near as usize) {
            if n.cands.len == 0 && n.slots.len == 0 {
                self.set_wrench(p.near as usize, None);
                self.dead[0] += 1; // the lists' room is already counted
                p.near = FAR;
            }
        }
    }

    /// Whether more than a 32nd of some buffer is unused. Compacting costs a copy of the block;
    /// waiting costs memory: the buffers keep the room of the longest they have been, and a
    /// pair's histories move to the end of theirs at each birth in a full list (at an eighth,
    /// the histories' buffers grew by a fifth between two level-1 rebuilds, 1.3 MB at 25000
    /// bricks).
    pub(crate) fn wants_compaction(&self) -> bool {
        let worth = |dead: usize, len: usize| dead >= 2 && 32 * dead > len;
        worth(self.dead[0], self.near.len())
            || worth(self.dead[1], self.cands.len())
            || worth(self.dead[2], self.slots.len())
            || worth(self.dead[3], self.wrenches.len())
    }

    /// The block laid out anew in the order of `pairs` (its own pairs, whose indices are
    /// rewritten), without dead entries or spare room in the lists. The buffers keep their
    /// capacity: the lists grow into it again without reallocating, and the heap is not left
    /// with holes of the size of a block.
    pub(crate) fn compact(&mut self, pairs: &mut [Pair], fresh: &mut Block) {
        fresh.clear_lists();
        fresh.reserve_for(pairs.iter().filter_map(|p| self.near(p)));
        for p in pairs.iter_mut() {
            if let Some(&n) = self.near(p) {
                fresh.push_from(p, self, &n);
            }
        }
        fn refill<T: Copy>(to: &mut Vec<T>, from: &[T]) {
            to.clear();
            to.extend_from_slice(from);
        }
        refill(&mut self.near, &fresh.near);
        refill(&mut self.cands, &fresh.cands);
        refill(&mut self.slots, &fresh.slots);
        refill(&mut self.wrenches, &fresh.wrenches);
        self.dead = [0; 4];
    }

    /// Empties the block's lists, keeping their room (its orphans are left as they are).
    fn clear_lists(&mut self) {
        self.near.clear();
        self.cands.clear();
        self.slots.clear();
        self.wrenches.clear();
        self.dead = [0; 4];
    }

    /// Reserves exactly the room of the given near records.
    pub(crate) fn reserve_for<'a>(&mut self, records: impl Iterator<Item = &'a Near>) {
        let (mut n, mut c, mut s, mut w) = (0, 0, 0, 0);
        for r in records {
            (n, c, s) = (n + 1, c + r.cands.len as usize, s + r.slots.len as usize);
            w += usize::from(r.wrench != NO_WRENCH);
        }
        self.near.reserve_exact(n);
        self.cands.reserve_exact(c);
        self.slots.reserve_exact(s);
        self.wrenches.reserve_exact(w);
    }
}

/// A pair's histories within its block, as a growable list (the walk of [`eval_pair`]).
pub(crate) struct SlotList<'a> {
    pub(crate) buf: &'a mut Vec<Slot>,
    pub(crate) span: &'a mut Span,
    /// The block's count of dead history entries.
    pub(crate) dead: &'a mut usize,
}

impl SlotList<'_> {
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.span.len as usize
    }
    #[inline]
    pub(crate) fn get(&self, k: usize) -> Option<&Slot> {
        (k < self.len()).then(|| &self.buf[self.span.start as usize + k])
    }
    #[inline]
    pub(crate) fn at(&mut self, k: usize) -> &mut Slot {
        debug_assert!(k < self.len());
        &mut self.buf[self.span.start as usize + k]
    }
    /// Inserts `s` at `k`, moving the list to the end of the buffer if it has no room left.
    pub(crate) fn insert(&mut self, k: usize, s: Slot) {
        if self.span.len == self.span.cap {
            let old = self.span.range();
            *self.dead += self.span.cap as usize + 1; // the spare entry is used below
            self.span.start = self.buf.len() as u32;
            // Births are rare and most pairs hold one or two histories: one more entry.
            self.span.cap = span_len(self.span.cap as usize + 1);
            grow(self.buf, self.span.cap as usize);
            self.buf.extend_from_within(old);
            self.buf.push(s); // the spare entry, rotated into place below
        }
        *self.dead -= 1;
        let start = self.span.start as usize;
        let end = start + self.len();
        self.buf[start + k..=end].rotate_right(1);
        self.buf[start + k] = s;
        self.span.len = span_len(self.len() + 1);
    }
    /// Gives history `k` to candidate `cand` and moves it to its place in key order; returns
    /// its new index.
    pub(crate) fn rekey(&mut self, mut k: usize, cand: talus_geometry::Candidate) -> usize {
        let (start, len) = (self.span.start as usize, self.len());
        let b = &mut self.buf[start..start + len];
        b[k].set_cand(cand);
        while k > 0 && b[k - 1].key() > b[k].key() {
            b.swap(k - 1, k);
            k -= 1;
        }
        while k + 1 < b.len() && b[k + 1].key() < b[k].key() {
            b.swap(k, k + 1);
            k += 1;
        }
        k
    }
    /// Keeps the histories for which `keep` holds, in order.
    pub(crate) fn retain(&mut self, keep: impl Fn(&Slot) -> bool) {
        let start = self.span.start as usize;
        let mut w = start;
        for r in start..start + self.len() {
            if keep(&self.buf[r]) {
                self.buf.swap(w, r);
                w += 1;
            }
        }
        *self.dead += start + self.len() - w;
        self.span.len = span_len(w - start);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::solver::store::candidate_of;
    use crate::solver::store::tests::{cand, listed};
    use crate::{Real, Vector};

    pub(crate) fn features(b: &Block, p: &Pair) -> (Vec<u32>, Vec<u32>) {
        (
            b.cands(p)
                .iter()
                .map(|l| candidate_of(l.key()).feature_i)
                .collect(),
            b.slots(p).iter().map(|s| s.cand().feature_i).collect(),
        )
    }

    /// Inserts a history at `k` in the pair's list, as the evaluation does.
    pub(crate) fn insert(b: &mut Block, p: &Pair, k: usize, f: u32) {
        let Block {
            near, slots, dead, ..
        } = b;
        let mut list = SlotList {
            buf: slots,
            span: &mut near[p.near as usize].slots,
            dead: &mut dead[2],
        };
        list.insert(k, Slot::new(cand(f)));
    }

    /// The entries of each buffer that no live list entry occupies.
    fn unused(b: &Block, pairs: &[Pair]) -> [usize; 4] {
        let live = pairs.iter().filter_map(|p| b.near(p));
        let (n, c, s) = live.fold((0, 0, 0), |(n, c, s), r| {
            (n + 1, c + r.cands.len as usize, s + r.slots.len as usize)
        });
        let w = pairs.iter().filter(|p| b.wrench(p).is_some()).count();
        [
            b.near.len() - n,
            b.cands.len() - c,
            b.slots.len() - s,
            b.wrenches.len() - w,
        ]
    }

    fn wrench(x: Real) -> Wrench {
        Wrench {
            force: Vector::repeat(x),
            ..Wrench::default()
        }
    }

    #[test]
    fn lists_grow_move_and_compact_without_losing_entries() {
        let mut pairs: Vec<Pair> = (0..3).map(|k| Pair::new(k, k + 1, 0, 0, false)).collect();
        let mut b = Block::default();
        b.set_cands(&mut pairs[0], &listed(&[1, 2]));
        b.set_cands(&mut pairs[1], &listed(&[5]));
        b.set_cands(&mut pairs[2], &[]); // stays a far pair
        assert!(pairs[2].is_far() && b.near.len() == 2);
        // Growing past its room moves a list to the end of the buffer; shrinking stays in place.
        b.set_cands(&mut pairs[0], &listed(&[1, 2, 3]));
        assert_eq!(b.dead[1], 2);
        b.set_cands(&mut pairs[1], &[]);
        assert_eq!(b.dead, unused(&b, &pairs)); // pair 1's room is spare now
        assert_eq!(features(&b, &pairs[0]).0, [1, 2, 3]);
        assert!(b.cands(&pairs[1]).is_empty());
        // Histories inserted in order, the list moving when full.
        insert(&mut b, &pairs[0], 0, 2);
        insert(&mut b, &pairs[0], 0, 1);
        insert(&mut b, &pairs[0], 2, 3);
        insert(&mut b, &pairs[1], 0, 5);
        assert_eq!(features(&b, &pairs[0]).1, [1, 2, 3]);
        assert_eq!(features(&b, &pairs[1]).1, [5]);
        // Pair 0's lists of room 1 and 2 were left behind.
        assert_eq!(b.dead[2], 1 + 2);
        assert_eq!(b.dead, unused(&b, &pairs));
        // Forces only for pairs with an active sub-contact: pair 1's goes when it has none.
        b.set_wrench(pairs[0].near as usize, Some(wrench(1.0)));
        b.set_wrench(pairs[1].near as usize, Some(wrench(2.0)));
        b.set_wrench(pairs[0].near as usize, Some(wrench(3.0)));
        b.set_wrench(pairs[1].near as usize, None);
        assert_eq!((b.wrenches.len(), b.dead[3]), (2, 1));
        assert_eq!(b.dead, unused(&b, &pairs));
        // Pair 1 has no candidate and, once its history goes, nothing: a far pair again.
        let Block {
            near, slots, dead, ..
        } = &mut b;
        SlotList {
            buf: slots,
            span: &mut near[pairs[1].near as usize].slots,
            dead: &mut dead[2],
        }
        .retain(|s| s.cand().feature_i != 5);
        b.release_if_empty(&mut pairs[1]);
        assert!(pairs[1].is_far());
        assert_eq!(b.dead, unused(&b, &pairs));
        // Compaction keeps every live entry, in pair order, with no spare room, whatever the
        // reused buffer held before.
        let before: Vec<_> = pairs.iter().map(|p| features(&b, p)).collect();
        let mut fresh = Block::default();
        fresh.set_cands(&mut Pair::new(7, 8, 0, 0, false), &listed(&[7, 8, 9]));
        b.compact(&mut pairs, &mut fresh);
        let after: Vec<_> = pairs.iter().map(|p| features(&b, p)).collect();
        assert_eq!(before, after);
        assert_eq!((b.near.len(), b.cands.len(), b.slots.len()), (1, 3, 3));
        assert_eq!(b.wrench(&pairs[0]).map(|w| w.force.x), Some(3.0));
        assert_eq!(b.wrenches.len(), 1);
        assert_eq!(b.dead, [0; 4]);
    }
}
