//! The packed records of the contact table: a candidate in 8 bytes ([`Entry`]), a history
//! ([`Slot`]), a body pair ([`Pair`]), its near record ([`Near`]) and its last force
//! ([`Wrench`]).

use crate::law::ContactState;
use crate::{Real, Vector};
use talus_geometry::{Candidate, Listed, SpheroPolyhedron, SubContactKind};

/// Pairs per parallel work item: fixed, so that every sum is done in the same order whatever the
/// number of threads.
pub(crate) const PAIR_CHUNK: usize = 256;
/// Bits of a feature index in an [`Entry`]: a shape has fewer than 2^24 vertices, edges and
/// faces of each kind.
pub(crate) const FEATURE_BITS: u32 = 24;
/// Bits of the gap in an [`Entry`]: in steps of the level-2 margin / 8191.
const GAP_BITS: u32 = 13;
const GAP_STEPS: u64 = (1 << GAP_BITS) - 1;
const KINDS: [SubContactKind; 6] = [
    SubContactKind::VertexVertex,
    SubContactKind::VertexEdge,
    SubContactKind::EdgeVertex,
    SubContactKind::EdgeEdge,
    SubContactKind::VertexFace,
    SubContactKind::FaceVertex,
];

/// One entry of a level-2 list in 8 bytes: the candidate (kind, feature of `i`, feature of `j`:
/// 3 + 24 + 24 bits, in that order so that entries sort as candidates do) and a lower bound of
/// its gap at listing (13 bits, in steps of the margin / 8191, about 60 nm for 0.5 mm; 0 for an
/// overlap). Most candidates never touch: they cost these 8 bytes and nothing else.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Entry(u64);

/// A candidate as a 51-bit key (kind, feature of `i`, feature of `j`): keys compare as their
/// candidates do.
#[inline]
fn key_of(c: Candidate) -> u64 {
    debug_assert!(c.feature_i < 1 << FEATURE_BITS && c.feature_j < 1 << FEATURE_BITS);
    ((c.kind as u64) << (2 * FEATURE_BITS))
        | (u64::from(c.feature_i) << FEATURE_BITS)
        | u64::from(c.feature_j)
}

/// The candidate of a key.
#[inline]
pub(crate) fn candidate_of(key: u64) -> Candidate {
    const MASK: u64 = (1 << FEATURE_BITS) - 1;
    Candidate {
        kind: KINDS[(key >> (2 * FEATURE_BITS)) as usize],
        feature_i: ((key >> FEATURE_BITS) & MASK) as u32,
        feature_j: (key & MASK) as u32,
    }
}

/// Whether the features of `c` exist on shapes `a` (body `i`) and `b` (body `j`).
pub(crate) fn candidate_fits(c: &Candidate, a: &SpheroPolyhedron, b: &SpheroPolyhedron) -> bool {
    use SubContactKind::*;
    let v = |s: &SpheroPolyhedron| s.vertices().len();
    let e = |s: &SpheroPolyhedron| s.edges().len();
    let f = |s: &SpheroPolyhedron| s.face_count();
    let (ni, nj) = match c.kind {
        VertexVertex => (v(a), v(b)),
        VertexEdge => (v(a), e(b)),
        EdgeVertex => (e(a), v(b)),
        EdgeEdge => (e(a), e(b)),
        VertexFace => (v(a), f(b)),
        FaceVertex => (f(a), v(b)),
    };
    (c.feature_i as usize) < ni && (c.feature_j as usize) < nj
}

impl Entry {
    /// Packs a listed candidate, its gap rounded down to `step` (m, the margin / 8191).
    pub(crate) fn new(l: &Listed, step: Real) -> Self {
        let gap = Real::from(l.gap);
        let mut q = ((gap / step).floor().max(0.0) as u64).min(GAP_STEPS);
        if q > 0 && q as Real * step > gap {
            q -= 1; // the division rounded up
        }
        Entry(key_of(l.candidate) << GAP_BITS | q)
    }

    /// The candidate's key.
    #[inline]
    pub(crate) fn key(self) -> u64 {
        self.0 >> GAP_BITS
    }

    /// The gap at listing (m), rounded down, for the margin step `step` (m).
    #[inline]
    pub(crate) fn gap(self, step: Real) -> Real {
        (self.0 & GAP_STEPS) as Real * step
    }
}

/// The gap step (m) of the entries of level-2 lists of margin `margin` (m). Entries decode
/// with the margin they were listed with: the margin is fixed for the life of a simulation
/// (a settable margin would have to mark every pair stale).
#[inline]
pub(crate) fn gap_step(margin: Real) -> Real {
    margin * (1.0 / GAP_STEPS as Real) // a product: it is taken for every pair at every step
}

/// One sub-contact with its history: active, or ended and still mirrored by an entity. 192
/// bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Slot {
    /// The candidate's key (as in an [`Entry`]) and, in the low bits, whether the sub-contact
    /// is active ([`ACTIVE`]) or ended during the last step ([`ENDED`]).
    tag: u64,
    pub state: ContactState,
    /// Contact point (m) at the last evaluation.
    pub point: Vector,
    /// Energy dissipated in the last step (J): normal, friction, rolling.
    pub dissipated: [Real; 3],
    /// The ECS entity mirroring this sub-contact, from the first synchronisation while active
    /// until the first one after it ended, or until the history goes (the entity then waits in
    /// its block's orphans) or its pair leaves the list (straight to the despawn list).
    pub entity: Option<hecs::Entity>,
}

const ACTIVE: u64 = 1;
const ENDED: u64 = 2;
const _: () = assert!(std::mem::size_of::<Slot>() == 192);

impl Slot {
    pub(crate) fn new(cand: Candidate) -> Self {
        Slot {
            tag: key_of(cand) << GAP_BITS,
            state: ContactState::default(),
            point: Vector::zeros(),
            dissipated: [0.0; 3],
            entity: None,
        }
    }

    /// The feature pair.
    #[inline]
    pub fn cand(&self) -> Candidate {
        candidate_of(self.key())
    }

    /// The feature pair's key.
    #[inline]
    pub(crate) fn key(&self) -> u64 {
        self.tag >> GAP_BITS
    }

    /// In contact at the last evaluation.
    #[inline]
    pub fn active(&self) -> bool {
        self.tag & ACTIVE != 0
    }

    /// Ended during the last step.
    #[inline]
    pub fn ended(&self) -> bool {
        self.tag & ENDED != 0
    }

    /// Gives the history to another feature pair (a terrain's vertex-face contact that crossed
    /// a smooth edge), its flags kept.
    #[inline]
    pub(crate) fn set_cand(&mut self, cand: Candidate) {
        self.tag = (key_of(cand) << GAP_BITS) | (self.tag & (ACTIVE | ENDED));
    }

    #[inline]
    pub(crate) fn set_flags(&mut self, active: bool, ended: bool) {
        self.tag = (self.tag & !(ACTIVE | ENDED))
            | if active { ACTIVE } else { 0 }
            | if ended { ENDED } else { 0 };
    }
}

/// Bytes held by a buffer (by capacity).
pub(crate) fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Marks a far pair in [`Pair::near`].
pub(crate) const FAR: u32 = u32::MAX;

/// One body pair of the level-1 list: 36 bytes. Half the pairs of a dense packing are far pairs
/// (no candidate within the level-2 margin, no history): for them this is all there is; the
/// others have a [`Near`] record in their [`Block`].
#[derive(Clone, Debug)]
pub(crate) struct Pair {
    pub i: u32,
    pub j: u32,
    /// Material class (see [`EnergyLedger::class`]) and index of its law.
    pub class: u16,
    pub law: u16,
    /// Active sub-contacts at the last evaluation.
    pub active: u16,
    pub with_support: bool,
    /// The candidates must be refreshed before the next evaluation.
    pub stale: bool,
    /// Index of the pair's [`Near`] record in its block, or [`FAR`] (zero force).
    pub near: u32,
    /// `x_i - x_j` (m) at the last refresh, to single precision: [`relative_motion`] adds the
    /// rounding error to its bound.
    pub rel0: [f32; 3],
    /// [`turn_reach`] (m) at the last refresh, rounded down: the travel by rotation since is
    /// never underestimated.
    pub turn0: f32,
}

const _: () = assert!(std::mem::size_of::<Pair>() == 36);

/// The largest `f32` not above `x`.
#[inline]
pub(crate) fn f32_below(x: Real) -> f32 {
    let f = x as f32;
    if Real::from(f) > x {
        f.next_down()
    } else {
        f
    }
}

/// The least `f32` not below `x`.
#[inline]
pub(crate) fn f32_above(x: Real) -> f32 {
    let f = x as f32;
    if Real::from(f) < x {
        f.next_up()
    } else {
        f
    }
}

impl Pair {
    pub(crate) fn new(i: u32, j: u32, class: u16, law: u16, with_support: bool) -> Self {
        Pair {
            i,
            j,
            class,
            law,
            active: 0,
            with_support,
            stale: true,
            rel0: [0.0; 3],
            turn0: 0.0,
            near: FAR,
        }
    }

    /// Neither a candidate nor a history: listed only because the bodies are within the level-1
    /// margin.
    #[inline]
    pub fn is_far(&self) -> bool {
        self.near == FAR
    }
}

/// A run of entries of one of a block's buffers: `start..start + len`, with room for `cap`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Span {
    pub(crate) start: u32,
    pub(crate) len: u16,
    pub(crate) cap: u16,
}

impl Span {
    #[inline]
    pub(crate) fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.start as usize + self.len as usize
    }
}

/// Force on `i` (N) of a pair's last evaluation and its moment (N m) about the world's origin:
/// 48 bytes. The torque on a body about its centre `x` follows from the sums over its pairs as
/// `moment - x × force`. That difference loses about `ε |x| |force|` to cancellation, the error
/// the contact points already carry (they are computed from positions of magnitude `|x|`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Wrench {
    pub force: Vector,
    pub moment: Vector,
}

/// Marks a near pair without [`Wrench`] (no active sub-contact: no force) in [`Near::wrench`].
pub(crate) const NO_WRENCH: u32 = u32::MAX;

/// What a pair with candidates or histories holds beyond its identity: 20 bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Near {
    /// Index of the pair's force in the block's `wrenches`, or [`NO_WRENCH`]: only pairs with
    /// an active sub-contact have one (half of the near pairs of a flow have none).
    pub(crate) wrench: u32,
    /// The level-2 list in the block's `cands`: feature pairs within the margin at the last
    /// refresh, sorted, each with its gap then (no history, so that the many candidates that
    /// never touch cost 8 bytes).
    pub(crate) cands: Span,
    /// The sub-contacts with a history in the block's `slots`, sorted by candidate: every
    /// active one is among the candidates.
    pub(crate) slots: Span,
}

const _: () = assert!(std::mem::size_of::<Near>() == 20);

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn cand(f: u32) -> Candidate {
        Candidate {
            kind: SubContactKind::VertexFace,
            feature_i: f,
            feature_j: 0,
        }
    }

    pub(crate) fn listed(fs: &[u32]) -> Vec<Entry> {
        let l = |f| Listed {
            candidate: cand(f),
            gap: 1e-4,
        };
        fs.iter()
            .map(|&f| Entry::new(&l(f), gap_step(5e-4)))
            .collect()
    }

    #[test]
    fn packed_entries_keep_the_candidate_its_order_and_a_lower_bound_of_the_gap() {
        let step = gap_step(5e-4);
        let most = (1 << FEATURE_BITS) - 1;
        let mut all = Vec::new();
        for kind in KINDS {
            for (fi, fj) in [(0, 0), (0, most), (7, 3), (most, 0), (most, most)] {
                all.push(Candidate {
                    kind,
                    feature_i: fi,
                    feature_j: fj,
                });
            }
        }
        // Gaps across the margin, an overlap, and one just past the margin (clamped).
        let gaps = [
            -2e-4f32, 0.0, 1e-9, 3.3e-5, 1.2345e-4, 4.99999e-4, 5e-4, 6e-4,
        ];
        for (k, &c) in all.iter().enumerate() {
            let gap = gaps[k % gaps.len()];
            let e = Entry::new(&Listed { candidate: c, gap }, step);
            assert_eq!(candidate_of(e.key()), c);
            let g = e.gap(step);
            assert!(g <= Real::from(gap).max(0.0), "{g} above {gap}");
            assert!(
                g > Real::from(gap).min(5e-4) - step,
                "{g} too far below {gap}"
            );
        }
        // Entries sort as their candidates do, whatever their gaps.
        let mut entries: Vec<Entry> = (all.iter().rev())
            .map(|&c| {
                Entry::new(
                    &Listed {
                        candidate: c,
                        gap: 1e-4,
                    },
                    step,
                )
            })
            .collect();
        entries.sort_by_key(|e| e.0);
        let sorted: Vec<Candidate> = entries.iter().map(|e| candidate_of(e.key())).collect();
        let mut expected = all.clone();
        expected.sort();
        assert_eq!(sorted, expected);
    }

    #[test]
    fn rounding_down_to_single_precision() {
        for x in [0.0, 1.0, 0.1, 1.0 / 3.0, 12345.678901, 1e-30, -0.7] {
            let f = f32_below(x);
            assert!(Real::from(f) <= x && Real::from(f.next_up()) > x, "{x}");
        }
    }
}
