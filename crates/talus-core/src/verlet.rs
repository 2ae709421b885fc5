//! The contact table: a two-level Verlet list and the per-step evaluation of contact forces.
//!
//! Level 1 lists body pairs whose bounding spheres (centred on the centres of mass, so that
//! rotation does not move them) are closer than `pair_margin`; it is rebuilt only when two
//! bodies may have approached by that much: free bodies are compared with a Galilean-invariant
//! bound (twice the largest deviation of a displacement from the centre of all displacements),
//! free bodies and supports with each body's own slack to the supports it is not paired with.
//!
//! Level 2 lists, inside each pair, the candidate feature pairs (vertex-face, edge-edge, ...)
//! closer than the sum of radii plus `subcontact_margin`. A pair refreshes its own candidates when
//! its bodies may have moved *relative to each other* by that margin since its last refresh:
//! relative translation plus each body's accumulated rotation angle times its core radius. A
//! flow moving as a block therefore refreshes little, and no refresh is global.
//!
//! Both bounds are rigorous: the distance between two features changes by at most the relative
//! displacement of any two points of the two bodies, so no unlisted pair can touch. Histories
//! carry over every refresh by merging sorted lists (no hashing). Candidates, histories and
//! pair forces live in one [`Block`] per chunk of pairs, laid out in pair order at every level-1
//! rebuild, so that the evaluation reads them forward. Pairs are sorted by `(i, j)`,
//! evaluated in parallel over fixed chunks, and their forces reduced onto each body in pair
//! order: results do not depend on the number of threads.

use crate::energy::EnergyLedger;
use crate::law::{ContactKinematics, ContactLaw, ContactState};
use crate::observer::SubContactView;
use crate::{Real, Rotation, Vector};
use rayon::prelude::*;
use talus_geometry::contact::{candidates, evaluate, point_core_distance};
use talus_geometry::math::Matrix3;
use talus_geometry::posed::pose_into;
use talus_geometry::{
    Candidate, CandidateScratch, Listed, PosedShape, SpheroPolyhedron, SubContactKind,
};

/// Pairs per parallel work item: fixed, so that every sum is done in the same order whatever the
/// number of threads.
pub(crate) const PAIR_CHUNK: usize = 256;
/// Bodies per parallel work item of the integration.
pub(crate) const BODY_CHUNK: usize = 64;
/// Bodies per parallel work item of the level-1 search.
const FIND_CHUNK: usize = 512;

/// Old blocks released by a layout walk between two hand-backs of the free heap pages.
const RELEASE_EVERY: usize = 32;

/// Bits of each cell coordinate in the level-1 grid's key (three in 64 bits).
const CELL_BITS: u32 = 21;

/// A shape with what the solver derives from it once.
#[derive(Debug)]
pub(crate) struct ShapeEntry {
    pub shape: SpheroPolyhedron,
    /// Distance (m) from the local origin to the farthest core vertex.
    pub core_radius: Real,
    /// Number of vertices (world-frame vectors per body).
    pub vertex_count: usize,
}

impl ShapeEntry {
    pub fn new(shape: SpheroPolyhedron) -> Self {
        let core_radius = shape
            .vertices()
            .iter()
            .map(|v| v.norm())
            .fold(0.0, Real::max);
        let vertex_count = shape.vertices().len();
        let most = vertex_count
            .max(shape.edges().len())
            .max(shape.face_count());
        assert!(
            most < 1 << FEATURE_BITS,
            "a shape has {most} vertices, edges or faces of one kind: at most {} are supported",
            (1 << FEATURE_BITS) - 1
        );
        ShapeEntry {
            shape,
            core_radius,
            vertex_count,
        }
    }
    /// Radius (m) of the bounding sphere of the rounded shape about the local origin.
    pub fn reach(&self) -> Real {
        self.core_radius + self.shape.radius()
    }
}

/// Dynamic state of one body in the solver's dense arrays: three cache lines.
///
/// Laid out by use: the first line holds what the Verlet criteria read for every pair at every
/// step (position, accumulated rotation, shape) with the velocity and the body's kind, the
/// second the rest of what a contact evaluation reads (angular velocity, orientation);
/// integration-only fields come last. What bodies share (material, mass, inertia) is in their
/// [`BodyKind`]. The rotation matrix is not stored: it is cheaper to compute from the
/// quaternion than to fetch.
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub(crate) struct BodyState {
    /// Position of the centre of mass (m).
    pub pos: Vector,
    /// Velocity of the centre of mass (m/s).
    pub vel: Vector,
    /// Accumulated rotation angle (rad) since the last level-1 rebuild, rounded up at each
    /// step: a bound on the rotation between any two instants since. Counted from zero again
    /// at each rebuild, so that it stays small and single precision is enough.
    pub turned: f32,
    /// Least gap (m) to a support this body was not paired with at the last level-1 rebuild,
    /// rounded down.
    pub support_slack: f32,
    /// Index in the shape table.
    pub shape: u32,
    /// Index in the kind table (material, mass properties).
    pub kind: u32,
    /// Angular velocity (rad/s), world frame.
    pub angvel: Vector,
    /// Orientation (body to world).
    pub rot: Rotation,
    /// Angular momentum about the centre of mass (kg m^2/s), world frame.
    pub angmom: Vector,
    /// Contact force (N) of the last evaluation.
    pub force: Vector,
    /// Contact torque (N m) of the last evaluation.
    pub torque: Vector,
}

// What every pair reads at every step shares one cache line, what an evaluation reads two.
const _: () = assert!(std::mem::offset_of!(BodyState, kind) + 4 <= 64);
const _: () = assert!(std::mem::offset_of!(BodyState, rot) + 32 <= 128);
const _: () = assert!(std::mem::size_of::<BodyState>() == 192);

/// What the bodies of one kind share: a packing has a few kinds (one per material and mass
/// properties; all its bricks are often one), so the dense state holds only the kind's index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BodyKind {
    /// Index in the material table.
    pub material: u16,
    /// A support (infinite mass, prescribed motion).
    pub support: bool,
    /// Mass (kg); infinite for a support.
    pub mass: Real,
    /// 1 / mass (1/kg); 0 for a support.
    pub inv_mass: Real,
    /// Inverse principal moments of inertia (1/(kg m^2)), body frame; 0 for a support.
    pub inv_inertia: Vector,
}

impl BodyKind {
    /// The kind's identity: every field, bit for bit.
    pub fn key(&self) -> (u16, bool, [u64; 5]) {
        let v = &self.inv_inertia;
        (
            self.material,
            self.support,
            [self.mass, self.inv_mass, v.x, v.y, v.z].map(Real::to_bits),
        )
    }
}

impl BodyState {
    /// The body's kind in the kind table.
    #[inline]
    pub fn kind_in<'a>(&self, kinds: &'a [BodyKind]) -> &'a BodyKind {
        &kinds[self.kind as usize]
    }

    /// `I_world^-1 v` for the principal inverse inertia `inv_inertia` and rotation matrix `r`.
    #[inline]
    pub fn apply_inv_inertia(r: &Matrix3, inv_inertia: &Vector, v: &Vector) -> Vector {
        r * inv_inertia.component_mul(&r.tr_mul(v))
    }

    /// The orientation as a rotation matrix (body to world).
    #[inline]
    pub fn rmat(&self) -> Matrix3 {
        matrix(&self.rot)
    }
}

/// The rotation matrix of a unit quaternion.
#[inline]
pub(crate) fn matrix(q: &Rotation) -> Matrix3 {
    q.to_rotation_matrix().into_inner()
}

/// World-frame vertices of every body, in one flat buffer; body `b` starts at `offsets[b]`
/// (`u32`: fewer than 2^32 vertices in all).
#[derive(Debug, Default)]
pub(crate) struct Features {
    pub vertices: Vec<Vector>,
    pub offsets: Vec<u32>,
}

impl Features {
    pub fn layout(bodies: &[BodyState], shapes: &[ShapeEntry]) -> Self {
        let mut offsets = Vec::with_capacity(bodies.len() + 1);
        let mut off = 0u32;
        for b in bodies {
            offsets.push(off);
            off = u32::try_from(shapes[b.shape as usize].vertex_count)
                .ok()
                .and_then(|n| off.checked_add(n))
                .expect("fewer than 2^32 vertices in all");
        }
        offsets.push(off);
        Features {
            vertices: vec![Vector::zeros(); off as usize],
            offsets,
        }
    }

    #[inline]
    pub fn view<'a>(
        &'a self,
        b: usize,
        body: &BodyState,
        shape: &'a SpheroPolyhedron,
    ) -> PosedShape<'a> {
        PosedShape {
            shape,
            position: body.pos,
            rotation: body.rmat(),
            vertices: &self.vertices[self.offsets[b] as usize..self.offsets[b + 1] as usize],
        }
    }

    /// Moves every body with `drift` (which returns the new rotation matrix), then recomputes
    /// its world vertices and adds it to the bounds on the motion since the last level-1 rebuild
    /// (`anchors`: the positions then), measured from the reference displacement `centre` (m; any
    /// value is valid, the closer to the bodies' mean the tighter): one pass over the bodies, in
    /// parallel by fixed blocks (each body is handled alone, so the result does not depend on the
    /// blocks).
    pub fn move_all(
        &mut self,
        bodies: &mut [BodyState],
        anchors: &[Vector],
        shapes: &[ShapeEntry],
        kinds: &[BodyKind],
        centre: Vector,
        drift: impl Fn(&mut BodyState, &BodyKind) -> Matrix3 + Sync,
    ) -> MotionBounds {
        let bounds: Vec<usize> = (0..bodies.len())
            .step_by(BODY_CHUNK)
            .chain([bodies.len()])
            .map(|b| self.offsets[b] as usize)
            .collect();
        let blocks = split_by(&mut self.vertices, bounds.into_iter());
        let offsets = &self.offsets;
        bodies
            .par_chunks_mut(BODY_CHUNK)
            .zip(blocks.into_par_iter())
            .enumerate()
            .map(|(c, (chunk, v))| {
                let base = offsets[c * BODY_CHUNK] as usize;
                let mut motion = MotionBounds::new(centre);
                for (k, b) in chunk.iter_mut().enumerate() {
                    let kind = b.kind_in(kinds);
                    let r = drift(b, kind);
                    let at = c * BODY_CHUNK + k;
                    let shape = &shapes[b.shape as usize];
                    let (o, end) = (offsets[at] as usize, offsets[at + 1] as usize);
                    pose_into(&shape.shape, &b.pos, &r, &mut v[o - base..end - base]);
                    motion.add(b, kind.support, &anchors[at], shape.core_radius);
                }
                motion
            })
            .reduce(|| MotionBounds::new(centre), MotionBounds::merge)
    }
}

/// Bounds on how far the bodies have moved since the last level-1 rebuild, gathered body by body
/// (every operation is a min or a max: exact, in any order).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MotionBounds {
    /// Bounding box of the free bodies' displacements (m).
    lo: Vector,
    hi: Vector,
    /// Reference displacement (m) and the largest, over free bodies, of the distance of a
    /// displacement to it plus the rotation times the core radius (m).
    centre: Vector,
    reach_most: Real,
    /// Largest excess (m) of a free body's displacement over its slack to the supports it is
    /// not paired with.
    slack_excess: Real,
    /// Largest displacement of a point of a support (m).
    support_moved: Real,
}

impl MotionBounds {
    fn new(centre: Vector) -> Self {
        MotionBounds {
            lo: Vector::repeat(Real::INFINITY),
            hi: Vector::repeat(Real::NEG_INFINITY),
            centre,
            reach_most: 0.0,
            slack_excess: Real::NEG_INFINITY,
            support_moved: 0.0,
        }
    }

    #[inline]
    fn add(&mut self, b: &BodyState, support: bool, anchor: &Vector, core_radius: Real) {
        let d = b.pos - anchor;
        let turned = Real::from(b.turned) * core_radius;
        if support {
            self.support_moved = self.support_moved.max(d.norm() + turned);
        } else {
            self.lo = self.lo.inf(&d);
            self.hi = self.hi.sup(&d);
            self.reach_most = self.reach_most.max((d - self.centre).norm() + turned);
            self.slack_excess = self
                .slack_excess
                .max(d.norm() - Real::from(b.support_slack));
        }
    }

    fn merge(a: Self, b: Self) -> Self {
        MotionBounds {
            lo: a.lo.inf(&b.lo),
            hi: a.hi.sup(&b.hi),
            centre: a.centre,
            reach_most: a.reach_most.max(b.reach_most),
            slack_excess: a.slack_excess.max(b.slack_excess),
            support_moved: a.support_moved.max(b.support_moved),
        }
    }

    /// Whether level 1 must be rebuilt: some free body pair may have approached by the pair
    /// margin (m), or some body may have reached a support it is not paired with.
    pub fn level1_stale(&self, margin: Real) -> bool {
        if self.slack_excess + self.support_moved >= 0.0 {
            return true;
        }
        if self.lo.x > self.hi.x {
            return false; // no free body
        }
        // An unlisted free pair (a, b) had a gap of at least the margin; it has closed by at most
        // |d_a - d_b| + both rotations times core radii (free pairs are listed by the gap of
        // their core boxes, which turn with the bodies), which is at most the sum over a and b
        // of |d - centre| + rotation: twice the largest. A brick spinning in place does not add
        // to the one that moved most. With the centre at the middle of the displacements this is
        // never looser than the diagonal of their bounding box plus twice the largest rotation.
        2.0 * self.reach_most >= margin
    }

    /// The middle of the displacements' bounding box (m): the reference for the next step.
    pub fn middle(&self) -> Vector {
        if self.lo.x > self.hi.x {
            Vector::zeros()
        } else {
            0.5 * (self.lo + self.hi)
        }
    }
}

/// Splits `slice` at the increasing `bounds` (first 0, last `slice.len()`).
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

/// Bits of a feature index in an [`Entry`]: a shape has fewer than 2^24 vertices, edges and
/// faces of each kind.
const FEATURE_BITS: u32 = 24;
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
fn candidate_of(key: u64) -> Candidate {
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
    fn new(l: &Listed, step: Real) -> Self {
        let gap = Real::from(l.gap);
        let mut q = ((gap / step).floor().max(0.0) as u64).min(GAP_STEPS);
        if q > 0 && q as Real * step > gap {
            q -= 1; // the division rounded up
        }
        Entry(key_of(l.candidate) << GAP_BITS | q)
    }

    /// The candidate's key.
    #[inline]
    fn key(self) -> u64 {
        self.0 >> GAP_BITS
    }

    /// The gap at listing (m), rounded down, for the margin step `step` (m).
    #[inline]
    fn gap(self, step: Real) -> Real {
        (self.0 & GAP_STEPS) as Real * step
    }
}

/// The gap step (m) of the entries of level-2 lists of margin `margin` (m). Entries decode
/// with the margin they were listed with: the margin is fixed for the life of a simulation
/// (a settable margin would have to mark every pair stale).
#[inline]
fn gap_step(margin: Real) -> Real {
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
    fn new(cand: Candidate) -> Self {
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
    fn key(&self) -> u64 {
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

    #[inline]
    fn set_flags(&mut self, active: bool, ended: bool) {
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
    fn new(i: u32, j: u32, class: u16, law: u16, with_support: bool) -> Self {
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
    start: u32,
    len: u16,
    cap: u16,
}

impl Span {
    #[inline]
    fn range(self) -> std::ops::Range<usize> {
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
const NO_WRENCH: u32 = u32::MAX;

/// What a pair with candidates or histories holds beyond its identity: 20 bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Near {
    /// Index of the pair's force in the block's `wrenches`, or [`NO_WRENCH`]: only pairs with
    /// an active sub-contact have one (half of the near pairs of a flow have none).
    wrench: u32,
    /// The level-2 list in the block's `cands`: feature pairs within the margin at the last
    /// refresh, sorted, each with its gap then (no history, so that the many candidates that
    /// never touch cost 8 bytes).
    cands: Span,
    /// The sub-contacts with a history in the block's `slots`, sorted by candidate: every
    /// active one is among the candidates.
    slots: Span,
}

const _: () = assert!(std::mem::size_of::<Near>() == 20);

/// The near records, candidates and histories of the pairs of one chunk of [`PAIR_CHUNK`]
/// pairs, each kind in one buffer, laid out in pair order at every level-1 rebuild: the
/// evaluation walks them forward (no pointer chasing), and a chunk's evaluation owns its block.
/// A list that outgrows its room moves to the end of its buffer; the block is compacted, in
/// place, when more than a 32nd of a buffer is unused (left behind, or spare room).
#[derive(Clone, Debug, Default)]
pub(crate) struct Block {
    near: Vec<Near>,
    cands: Vec<Entry>,
    slots: Vec<Slot>,
    wrenches: Vec<Wrench>,
    /// Entries of `near`, `cands`, `slots` and `wrenches` that hold no live record: left
    /// behind by a list that moved, spare room in a list that shrank, a pair's force once it
    /// has no active sub-contact.
    dead: [usize; 4],
    /// Mirror entities of sub-contacts whose history is gone, to despawn at the next
    /// synchronisation.
    orphans: Vec<hecs::Entity>,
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
    fn set_wrench(&mut self, n: usize, w: Option<Wrench>) {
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
    fn push(&mut self, p: &mut Pair, force: Option<Wrench>, cands: &[Entry], slots: &[Slot]) {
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
    fn push_from(&mut self, p: &mut Pair, from: &Block, n: &Near) {
        let (c, s) = (&from.cands[n.cands.range()], &from.slots[n.slots.range()]);
        let w = from.wrenches.get(n.wrench as usize).copied();
        self.push(p, w, c, s);
    }

    /// Replaces the pair's candidates by `new` (in place if they fit).
    fn set_cands(&mut self, p: &mut Pair, new: &[Entry]) {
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
    fn release_if_empty(&mut self, p: &mut Pair) {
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
    fn wants_compaction(&self) -> bool {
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
    fn compact(&mut self, pairs: &mut [Pair], fresh: &mut Block) {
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
    fn reserve_for<'a>(&mut self, records: impl Iterator<Item = &'a Near>) {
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
struct SlotList<'a> {
    buf: &'a mut Vec<Slot>,
    span: &'a mut Span,
    /// The block's count of dead history entries.
    dead: &'a mut usize,
}

impl SlotList<'_> {
    #[inline]
    fn len(&self) -> usize {
        self.span.len as usize
    }
    #[inline]
    fn get(&self, k: usize) -> Option<&Slot> {
        (k < self.len()).then(|| &self.buf[self.span.start as usize + k])
    }
    #[inline]
    fn at(&mut self, k: usize) -> &mut Slot {
        debug_assert!(k < self.len());
        &mut self.buf[self.span.start as usize + k]
    }
    /// Inserts `s` at `k`, moving the list to the end of the buffer if it has no room left.
    fn insert(&mut self, k: usize, s: Slot) {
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
    /// Keeps the histories for which `keep` holds, in order.
    fn retain(&mut self, keep: impl Fn(&Slot) -> bool) {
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

/// A contact law with how it is applied to a material pair.
#[derive(Debug)]
pub(crate) struct LawEntry {
    pub law: Box<dyn ContactLaw>,
    pub name: String,
    /// Share the stiffness among the active points of a body pair.
    pub share_stiffness: bool,
    /// The law returns moments ([`ContactLaw::has_moment`]).
    pub moment: bool,
}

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

/// Everything the contact evaluation reads.
pub(crate) struct EvalContext<'a> {
    pub bodies: &'a [BodyState],
    pub feats: &'a Features,
    pub shapes: &'a [ShapeEntry],
    pub kinds: &'a [BodyKind],
    pub laws: &'a [LawEntry],
    pub dt: Real,
    pub margin: Real,
}

/// Per-thread buffers of the evaluation, kept from step to step by each worker thread: after
/// the first steps the evaluation allocates only when a block's lists outgrow their room, and
/// the threads do not contend for the allocator.
#[derive(Default)]
struct Scratch {
    geometry: CandidateScratch,
    /// A refresh's new candidates, before they are stored, and packed.
    listed: Vec<Listed>,
    entries: Vec<Entry>,
    /// A block being compacted, laid out anew before it is copied back.
    fresh: Block,
    refreshes: u64,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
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
        let refreshes: u64 = self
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
            .sum();
        self.refreshes += refreshes;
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
                drop_pair(p, old.slots(p), ledger, despawn);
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
                    drop_pair(p, old.slots(p), ledger, despawn);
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

    /// Views of the sub-contacts active at, or ended in, the last step.
    pub fn views(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.pairs_slots().flat_map(move |(p, slots)| {
            slots
                .iter()
                .filter(|s| s.active() || s.ended())
                .map(move |s| view_of(p, s))
        })
    }

    /// `fold` applied to the views of [`ContactTable::views`], in parallel over fixed groups of
    /// four blocks: one accumulator per group (started by `init`), returned in order, so that
    /// merging them in that order gives the same result whatever the number of threads.
    pub fn fold_views<T: Send>(
        &self,
        init: impl Fn() -> T + Sync,
        fold: impl Fn(&mut T, SubContactView) + Sync,
    ) -> Vec<T> {
        self.pairs
            .par_chunks(4 * PAIR_CHUNK)
            .zip(self.blocks.par_chunks(4))
            .map(|(pairs, blocks)| {
                let mut acc = init();
                for (ps, b) in pairs.chunks(PAIR_CHUNK).zip(blocks) {
                    for p in ps {
                        for s in b.slots(p).iter().filter(|s| s.active() || s.ended()) {
                            fold(&mut acc, view_of(p, s));
                        }
                    }
                }
                acc
            })
            .collect()
    }
}

/// What an observer sees of one sub-contact.
#[inline]
fn view_of(p: &Pair, s: &Slot) -> SubContactView {
    SubContactView {
        body_i: p.i,
        body_j: p.j,
        class: p.class as usize,
        with_support: p.with_support,
        point: s.point,
        normal_force: s.state.normal_force,
        dissipated_normal: s.dissipated[0],
        dissipated_friction: s.dissipated[1],
        dissipated_rolling: s.dissipated[2],
        ended: s.ended(),
    }
}

/// Books what a dropped pair's histories still store as dissipated and collects their entities.
fn drop_pair(p: &Pair, slots: &[Slot], ledger: &mut EnergyLedger, despawn: &mut Vec<hecs::Entity>) {
    for s in slots {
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

/// Asks the processor to bring the cache line at `p` closer (a hint: it never faults).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch has no effect on memory or registers and does not fault on any address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// A bound (m) on how far any core point of one body of `pair` has moved relative to the other
/// since its candidates were listed (infinite if they must be listed anew): relative translation
/// plus each body's accumulated rotation times its core radius.
#[inline]
fn relative_motion(pair: &Pair, ctx: &EvalContext) -> Real {
    if pair.stale {
        return Real::INFINITY;
    }
    let (bi, bj) = (&ctx.bodies[pair.i as usize], &ctx.bodies[pair.j as usize]);
    let rel0 = Vector::from(pair.rel0.map(Real::from));
    // Rounding to f32 moved each component by at most 2^-24 of itself (in the normal range):
    // 2^-23 of the norm covers the offset's error.
    (bi.pos - bj.pos - rel0).norm()
        + rel0.norm() * Real::from(f32::EPSILON)
        + (turn_reach(bi, bj, ctx.shapes) - Real::from(pair.turn0))
}

/// How far (m) the core points of two bodies may have travelled by rotation since the last
/// level-1 rebuild: each body's accumulated rotation times its core radius, summed.
#[inline]
fn turn_reach(bi: &BodyState, bj: &BodyState, shapes: &[ShapeEntry]) -> Real {
    Real::from(bi.turned) * shapes[bi.shape as usize].core_radius
        + Real::from(bj.turned) * shapes[bj.shape as usize].core_radius
}

/// Evaluates one chunk of pairs with its block, booking energies per class in `energy`;
/// returns the number of level-2 refreshes.
fn evaluate_chunk(
    pairs: &mut [Pair],
    block: &mut Block,
    energy: &mut [[Real; 3]],
    ctx: &EvalContext,
    scratch: &mut Scratch,
) -> u64 {
    scratch.refreshes = 0;
    for k in 0..pairs.len() {
        // The second bodies of the coming pairs are read out of order: ask for them before they
        // are needed (the pairs and their block are read in order).
        if let Some(p) = pairs.get(k + 8) {
            prefetch(&ctx.bodies[p.j as usize]);
        }
        let pair = &mut pairs[k];
        let mut moved = relative_motion(pair, ctx);
        if moved >= ctx.margin {
            refresh(pair, block, ctx, scratch);
            moved = 0.0;
        }
        let d = eval_pair(pair, block, ctx, moved);
        let e = &mut energy[pair.class as usize];
        e[0] += d[0];
        e[1] += d[1];
        e[2] += d[2];
    }
    if block.wants_compaction() {
        block.compact(pairs, &mut scratch.fresh);
    }
    scratch.refreshes
}

/// Lists the pair's candidates anew.
fn refresh(pair: &mut Pair, block: &mut Block, ctx: &EvalContext, scratch: &mut Scratch) {
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&ctx.bodies[i], &ctx.bodies[j]);
    let (shi, shj) = (
        &ctx.shapes[bi.shape as usize].shape,
        &ctx.shapes[bj.shape as usize].shape,
    );
    // Active sub-contacts are within the margin, hence always among the new candidates; the
    // histories in `slots` are untouched.
    scratch.listed.clear();
    candidates(
        &ctx.feats.view(i, bi, shi),
        &ctx.feats.view(j, bj, shj),
        ctx.margin,
        &mut scratch.listed,
        &mut scratch.geometry,
    );
    let step = gap_step(ctx.margin);
    scratch.entries.clear();
    (scratch.entries).extend(scratch.listed.iter().map(|l| Entry::new(l, step)));
    block.set_cands(pair, &scratch.entries);
    pair.rel0 = (bi.pos - bj.pos).map(|x| x as f32).into();
    pair.turn0 = f32_below(turn_reach(bi, bj, ctx.shapes));
    pair.stale = false;
    scratch.refreshes += 1;
}

/// A lower bound (m) of the gap between the rounded shapes of two bodies: the largest separation
/// of their core bounding boxes along the 15 axes of the separating-axis test (the boxes' axes
/// and their cross products), minus both radii. The true gap is at least the separation along
/// any one axis; for flat bricks it is far tighter than the bounding spheres.
fn box_gap(a: &BodyState, b: &BodyState, shapes: &[ShapeEntry]) -> Real {
    let (sa, sb) = (
        &shapes[a.shape as usize].shape,
        &shapes[b.shape as usize].shape,
    );
    let ((ca, ha), (cb, hb)) = (sa.core_box(), sb.core_box());
    let (ra, rb) = (a.rmat(), b.rmat());
    let d = (b.pos + rb * cb) - (a.pos + ra * ca);
    let extent = |r: &Matrix3, h: &Vector, axis: &Vector| {
        (0..3)
            .map(|k| h[k] * r.column(k).dot(axis).abs())
            .sum::<Real>()
    };
    let mut sep = Real::NEG_INFINITY;
    let mut test = |axis: Vector| {
        let len = axis.norm();
        if len > 1e-9 {
            let u = axis / len;
            sep = sep.max(d.dot(&u).abs() - extent(&ra, &ha, &u) - extent(&rb, &hb, &u));
        }
    };
    for k in 0..3 {
        test(ra.column(k).into_owned());
        test(rb.column(k).into_owned());
        for m in 0..3 {
            test(ra.column(k).cross(&rb.column(m)));
        }
    }
    sep - sa.radius() - sb.radius()
}

/// Keys `(i, j)` of the body pairs closer than `margin`, by bounding spheres then core boxes, and
/// only of material classes that have a law: a uniform grid for free bodies,
/// and a direct test of each free body against each support. Sorted by `(i, j)`. Also sets each
/// free body's slack to the supports it is not paired with.
fn find_pairs(
    bodies: &mut [BodyState],
    feats: &Features,
    shapes: &[ShapeEntry],
    kinds: &[BodyKind],
    class_law: &[Option<u16>],
    ledger: &EnergyLedger,
    margin: Real,
) -> Keys {
    let reach = |b: &BodyState| shapes[b.shape as usize].reach();
    let free: Vec<u32> = (0..bodies.len() as u32)
        .filter(|&b| !bodies[b as usize].kind_in(kinds).support)
        .collect();
    let supports: Vec<usize> = (0..bodies.len())
        .filter(|&b| bodies[b].kind_in(kinds).support)
        .collect();
    let max_reach = (free.iter())
        .map(|&b| reach(&bodies[b as usize]))
        .fold(0.0, Real::max);
    let cell = 2.0 * max_reach + margin;
    // Cell coordinates, each wrapped modulo 2^21 into one 64-bit key: neighbouring cells stay
    // neighbours under the wrap, so no pair is missed; far cells that alias only add pairs
    // that the distance tests below reject.
    let coords = |p: &Vector| (p / cell).map(|c| c.floor() as i64);
    let key = |c: [i64; 3]| {
        const MASK: i64 = (1 << CELL_BITS) - 1;
        c.iter()
            .fold(0u64, |k, &x| (k << CELL_BITS) | (x & MASK) as u64)
    };
    let mut keyed: Vec<(u64, u32)> = (free.iter())
        .map(|&b| (key(coords(&bodies[b as usize].pos).into()), b))
        .collect();
    keyed.par_sort_unstable();
    // Only pairs of material classes that have a law.
    let make = |i: usize, j: usize| -> Option<(u32, u32)> {
        let (a, b) = (i.min(j), i.max(j));
        let material = |b: usize| bodies[b].kind_in(kinds).material;
        class_law[ledger.class(material(a), material(b))]?;
        Some((a as u32, b as u32))
    };
    // The pairs of free body `i`, appended to `out` (those whose first body is a support of
    // lower index to `below`), and its slack to the supports (m).
    let find_for = |i: usize, out: &mut Vec<(u32, u32)>, below: &mut Vec<(u32, u32)>| -> Real {
        let bi = &bodies[i];
        let c = coords(&bi.pos);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    // Wrapping: the key is modulo 2^21 anyway (saturated coordinates of a body
                    // sent to infinity must not overflow).
                    let k = key([
                        c.x.wrapping_add(dx),
                        c.y.wrapping_add(dy),
                        c.z.wrapping_add(dz),
                    ]);
                    let lo = keyed.partition_point(|e| e.0 < k);
                    for &(kk, j) in &keyed[lo..] {
                        if kk != k {
                            break;
                        }
                        let j = j as usize;
                        let bj = &bodies[j];
                        if j > i
                            && (bi.pos - bj.pos).norm() < reach(bi) + reach(bj) + margin
                            && box_gap(bi, bj, shapes) < margin
                        {
                            out.extend(make(i, j));
                        }
                    }
                }
            }
        }
        let mut slack = Real::INFINITY;
        for &s in &supports {
            let ss = &shapes[bodies[s].shape as usize].shape;
            let gap = point_core_distance(&bi.pos, &feats.view(s, &bodies[s], ss))
                - reach(bi)
                - ss.radius();
            if gap < margin {
                if s < i {
                    below.extend(make(i, s));
                } else {
                    out.extend(make(i, s));
                }
            } else {
                slack = slack.min(gap);
            }
        }
        slack
    };
    // One list per task of bodies, not one per body: a rebuild leaves few holes in the heap.
    // A task's pairs, its pairs with a support first, its bodies' slacks:
    type Found = (Vec<(u32, u32)>, Vec<(u32, u32)>, Vec<Real>);
    let found: Vec<Found> = free
        .par_chunks(FIND_CHUNK)
        .map(|task| {
            let (mut out, mut below) = (Vec::new(), Vec::new());
            let slacks = task
                .iter()
                .map(|&i| find_for(i as usize, &mut out, &mut below))
                .collect();
            out.sort_unstable();
            out.shrink_to_fit(); // every task's list is held until the rebuild is done
            (out, below, slacks)
        })
        .collect();
    let mut keys = Keys {
        tasks: Vec::with_capacity(found.len()),
        below: Vec::new(),
    };
    for (task, (out, below, slacks)) in free.chunks(FIND_CHUNK).zip(found) {
        keys.tasks.push(out);
        keys.below.extend(below);
        for (&i, slack) in task.iter().zip(slacks) {
            bodies[i as usize].support_slack = f32_below(slack);
        }
    }
    keys.below.sort_unstable();
    debug_assert!(
        keys.iter().is_sorted_by(|a, b| a < b),
        "sorted, no key twice"
    );
    keys
}

/// The keys `(i, j)` of the level-1 pairs as [`find_pairs`] finds them, without one list that
/// holds them all (that copy was the rebuild's largest temporary): each task's pairs whose first
/// body is one of its own, sorted (the tasks follow the bodies' order, so these lists follow one
/// another), and apart the few whose first body is a support of lower index.
struct Keys {
    tasks: Vec<Vec<(u32, u32)>>,
    below: Vec<(u32, u32)>,
}

impl Keys {
    fn len(&self) -> usize {
        self.tasks.iter().map(Vec::len).sum::<usize>() + self.below.len()
    }

    /// All the keys, sorted: the tasks' lists merged with `below`.
    fn iter(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let mut own = self.tasks.iter().flatten().copied().peekable();
        let mut below = self.below.iter().copied().peekable();
        std::iter::from_fn(move || match (own.peek(), below.peek()) {
            (Some(a), Some(b)) if b < a => below.next(),
            (Some(_), _) => own.next(),
            (None, _) => below.next(),
        })
    }
}

/// Clears what an inactive history reported for the last step, its mirror entity left in
/// `orphans`: the history can go.
#[inline]
fn quiet(slot: &mut Slot, orphans: &mut Vec<hecs::Entity>) {
    slot.set_flags(slot.active(), false);
    slot.dissipated = [0.0; 3];
    orphans.extend(slot.entity.take());
}

/// Evaluates the sub-contacts of one pair whose bodies have moved, relative to each other, by at
/// most `moved` (m) since the listing; returns the energy dissipated in this step (J): normal,
/// friction, rolling. A candidate whose gap at listing exceeds `moved` cannot touch and is not evaluated.
#[inline]
fn eval_pair(pair: &mut Pair, block: &mut Block, ctx: &EvalContext, moved: Real) -> [Real; 3] {
    let mut dissipated = [0.0; 3];
    if pair.is_far() {
        // No candidate, no history, no force: half the pairs of a dense packing.
        debug_assert!(pair.active == 0);
        return dissipated;
    }
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&ctx.bodies[i], &ctx.bodies[j]);
    let (shi, shj) = (
        &ctx.shapes[bi.shape as usize].shape,
        &ctx.shapes[bj.shape as usize].shape,
    );
    let (si, sj) = (ctx.feats.view(i, bi, shi), ctx.feats.view(j, bj, shj));
    let entry = &ctx.laws[pair.law as usize];
    let share = if entry.share_stiffness {
        1.0 / Real::from(pair.active.max(1))
    } else {
        1.0
    };
    let (ki, kj) = (bi.kind_in(ctx.kinds), bj.kind_in(ctx.kinds));
    let effective_mass = match (ki.support, kj.support) {
        (true, _) => kj.mass,
        (_, true) => ki.mass,
        _ => ki.mass * kj.mass / (ki.mass + kj.mass),
    };
    // Curvature radii of the features: the sweeping radius for a vertex or an edge, none
    // (infinite) for a face.
    let swept = [shi.radius(), shj.radius()];
    let rel_angvel = bi.angvel - bj.angvel;
    // The pair's rotational inertia, for a law with moments only (smallest principal moments).
    let rotational_inertia = if entry.moment {
        let inv = |k: &BodyKind| k.inv_inertia.max();
        1.0 / (inv(ki) + inv(kj))
    } else {
        0.0
    };
    let rel_vel = |p: &Vector| {
        (bi.vel + bi.angvel.cross(&(p - bi.pos))) - (bj.vel + bj.angvel.cross(&(p - bj.pos)))
    };
    let (mut force, mut moment) = (Vector::zeros(), Vector::zeros());
    let mut active = 0u16;
    // Walk the candidates and the (sorted) histories together: `k` is the first history whose
    // candidate is not below the current one. An active history is always among the candidates
    // (it is within the margin); should one not be, it is evaluated all the same.
    let Block {
        near,
        cands,
        slots,
        dead,
        orphans,
        ..
    } = block;
    let Near {
        cands: cand_span,
        slots: slot_span,
        ..
    } = &mut near[pair.near as usize];
    let cands = &cands[cand_span.range()];
    let step = gap_step(ctx.margin);
    let mut slots = SlotList {
        buf: slots,
        span: slot_span,
        dead: &mut dead[2],
    };
    let (mut a, mut k) = (0, 0);
    let mut spent = false;
    loop {
        let (c, far) = match (cands.get(a), slots.get(k)) {
            (Some(l), h) if h.is_none_or(|h| h.key() >= l.key()) => {
                a += 1;
                (l.key(), l.gap(step) > moved)
            }
            (_, Some(h)) if h.active() => (h.key(), false),
            (_, Some(_)) => {
                quiet(slots.at(k), orphans);
                spent = true;
                k += 1;
                continue;
            }
            _ => break, // neither a candidate nor a history left
        };
        let (has, was_active) = match slots.get(k) {
            Some(h) if h.key() == c => (true, h.active()),
            _ => (false, false),
        };
        // An active one is always evaluated: it may end in this step.
        let touching = if far && !was_active {
            None
        } else {
            evaluate(&si, &sj, candidate_of(c))
        };
        match touching {
            Some(g) => {
                if !has {
                    slots.insert(k, Slot::new(candidate_of(c)));
                }
                let slot = slots.at(k);
                k += 1;
                let curved = candidate_of(c).kind.curved();
                let kin = ContactKinematics {
                    overlap: g.overlap,
                    normal: g.normal,
                    relative_velocity: rel_vel(&g.point),
                    dt: ctx.dt,
                    effective_mass,
                    radii: [0, 1].map(|s| if curved[s] { swept[s] } else { Real::INFINITY }),
                    stiffness_share: share,
                    relative_angular_velocity: rel_angvel,
                    branches: [g.point - bi.pos, g.point - bj.pos],
                    rotational_inertia,
                };
                let r = entry.law.respond(&kin, &mut slot.state);
                slot.set_flags(true, false);
                slot.point = g.point;
                slot.dissipated = [r.dissipated_normal, r.dissipated_friction, r.dissipated_rolling];
                force += r.force;
                moment += g.point.cross(&r.force);
                if entry.moment {
                    moment += r.moment; // a couple: the same about any point
                }
                active += 1;
                dissipated[0] += slot.dissipated[0];
                dissipated[1] += slot.dissipated[1];
                dissipated[2] += slot.dissipated[2];
            }
            None if was_active => {
                // The identity ended during this step. Its last force acted over the first half of
                // the step (velocity-Verlet), doing work -1/2 F.v dt on the contact; what it
                // stored is lost with it.
                let slot = slots.at(k);
                k += 1;
                let st = &slot.state;
                let v = rel_vel(&slot.point);
                let wn = -0.5 * st.normal_force * st.normal.dot(&v) * ctx.dt;
                let wt = -0.5 * st.tangential_force.dot(&v) * ctx.dt;
                let wr = -0.5 * st.rolling_moment.dot(&rel_angvel) * ctx.dt;
                slot.dissipated = [
                    wn + st.stored_normal,
                    wt + st.stored_tangential,
                    wr + st.stored_rolling,
                ];
                slot.state = ContactState::default();
                slot.set_flags(false, true);
                dissipated[0] += slot.dissipated[0];
                dissipated[1] += slot.dissipated[1];
                dissipated[2] += slot.dissipated[2];
            }
            None if has => {
                quiet(slots.at(k), orphans);
                spent = true;
                k += 1;
            }
            None => {}
        }
    }
    if spent {
        slots.retain(|s| s.active() || s.ended());
    }
    let wrench = Wrench { force, moment };
    block.set_wrench(pair.near as usize, (active > 0).then_some(wrench));
    pair.active = active;
    block.release_if_empty(pair); // a far pair again if nothing is left
    dissipated
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(f: u32) -> Candidate {
        Candidate {
            kind: SubContactKind::VertexFace,
            feature_i: f,
            feature_j: 0,
        }
    }

    fn listed(fs: &[u32]) -> Vec<Entry> {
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

    fn features(b: &Block, p: &Pair) -> (Vec<u32>, Vec<u32>) {
        (
            b.cands(p)
                .iter()
                .map(|l| candidate_of(l.key()).feature_i)
                .collect(),
            b.slots(p).iter().map(|s| s.cand().feature_i).collect(),
        )
    }

    /// Inserts a history at `k` in the pair's list, as the evaluation does.
    fn insert(b: &mut Block, p: &Pair, k: usize, f: u32) {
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

    #[test]
    fn rounding_down_to_single_precision() {
        for x in [0.0, 1.0, 0.1, 1.0 / 3.0, 12345.678901, 1e-30, -0.7] {
            let f = f32_below(x);
            assert!(Real::from(f) <= x && Real::from(f.next_up()) > x, "{x}");
        }
    }
}
