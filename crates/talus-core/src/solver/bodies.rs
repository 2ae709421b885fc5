//! The bodies' dense state: what each body and each kind of body holds, the world-frame
//! vertices of every body, and the bounds on how far the bodies have moved since the last
//! level-1 rebuild, gathered while they are posed.

use super::narrow::Depths;
use super::store::FEATURE_BITS;
use crate::{Real, Rotation, Vector};
use rayon::prelude::*;
use talus_geometry::math::Matrix3;
use talus_geometry::posed::pose_into;
use talus_geometry::{PosedShape, SpheroPolyhedron, Terrain, TerrainIndex};

/// Bodies per parallel work item of the integration.
pub(crate) const BODY_CHUNK: usize = 64;
/// A shape with what the solver derives from it once.
#[derive(Debug)]
pub(crate) struct ShapeEntry {
    pub shape: SpheroPolyhedron,
    /// Distance (m) from the local origin to the farthest core vertex.
    pub core_radius: Real,
    /// Number of vertices (world-frame vectors per body).
    pub vertex_count: usize,
    /// The lookup structure of a terrain support: its triangles near a body are the only ones
    /// listed against it.
    pub terrain: Option<TerrainIndex>,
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
            terrain: None,
        }
    }

    /// The entry of a terrain support.
    pub fn terrain(terrain: Terrain) -> Self {
        let mut entry = Self::new(terrain.shape);
        entry.terrain = Some(terrain.index);
        entry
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
    /// The terrain bodies and the pose (position, orientation) their vertices were last posed
    /// at (`None`: not yet).
    pub terrain_poses: Vec<(usize, Option<(Vector, Rotation)>)>,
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
        let terrain_poses = (0..bodies.len())
            .filter(|&b| shapes[bodies[b].shape as usize].terrain.is_some())
            .map(|b| (b, None))
            .collect();
        let mut feats = Features {
            vertices: vec![Vector::zeros(); off as usize],
            offsets,
            terrain_poses,
        };
        feats.pose_terrains(bodies, shapes);
        feats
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
        let motion = bodies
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
                    // A terrain's vertices are posed after this pass, and only when it moved.
                    if shape.terrain.is_none() {
                        pose_into(&shape.shape, &b.pos, &r, &mut v[o - base..end - base]);
                    }
                    motion.add(b, kind.support, &anchors[at], shape.core_radius);
                }
                motion
            })
            .reduce(|| MotionBounds::new(centre), MotionBounds::merge);
        self.pose_terrains(bodies, shapes);
        motion
    }

    /// Poses the vertices of every terrain whose pose differs from the one they were last
    /// posed at (a million triangles are half a million vertices: a still terrain costs
    /// nothing), in parallel over fixed blocks of vertices.
    fn pose_terrains(&mut self, bodies: &[BodyState], shapes: &[ShapeEntry]) {
        for (b, at) in self.terrain_poses.iter_mut() {
            let body = &bodies[*b];
            if *at == Some((body.pos, body.rot)) {
                continue;
            }
            *at = Some((body.pos, body.rot));
            let shape = &shapes[body.shape as usize].shape;
            let r = body.rmat();
            let (o, end) = (self.offsets[*b] as usize, self.offsets[*b + 1] as usize);
            const BLOCK: usize = 4096;
            (self.vertices[o..end].par_chunks_mut(BLOCK))
                .zip(shape.vertices().par_chunks(BLOCK))
                .for_each(|(w, v)| {
                    for (w, v) in w.iter_mut().zip(v) {
                        *w = body.pos + r * v;
                    }
                });
        }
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
    /// What the watchdog reads of this step (the same pass, no other).
    pub watch: StepWatch,
}

/// What one step's drift pass tells the watchdog: whether every body's state stayed finite, the
/// fastest free body, and the box of the free bodies' positions (every operation is exact in any
/// order, so the result does not depend on the threads).
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepWatch {
    /// Every position, velocity and angular velocity finite (a sum of them is: NaN and infinity
    /// propagate through it, where a max would drop a NaN).
    pub finite: bool,
    /// Largest squared speed of a free body during the drift (m²/s²): its step is `|v| dt`.
    pub fastest_sq: Real,
    /// Box of the free bodies' positions after the drift (m).
    pub lo: Vector,
    /// See `lo`.
    pub hi: Vector,
    /// Deepest overlaps of the step's sub-contacts, touching and ended, as fractions of the sum
    /// of the two sweeping radii (set by the force pass that follows the drift).
    pub depths: Depths,
}

impl StepWatch {
    fn new() -> Self {
        StepWatch {
            finite: true,
            fastest_sq: 0.0,
            lo: Vector::repeat(Real::INFINITY),
            hi: Vector::repeat(Real::NEG_INFINITY),
            depths: Depths::default(),
        }
    }

    #[inline]
    fn add(&mut self, b: &BodyState, support: bool) {
        let sum = b.pos.sum() + b.vel.sum() + b.angvel.sum();
        self.finite &= sum.is_finite();
        if !support {
            self.fastest_sq = self.fastest_sq.max(b.vel.norm_squared());
            self.lo = self.lo.inf(&b.pos);
            self.hi = self.hi.sup(&b.pos);
        }
    }

    fn merge(a: Self, b: Self) -> Self {
        StepWatch {
            finite: a.finite && b.finite,
            fastest_sq: a.fastest_sq.max(b.fastest_sq),
            lo: a.lo.inf(&b.lo),
            hi: a.hi.sup(&b.hi),
            depths: a.depths.max(b.depths),
        }
    }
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
            watch: StepWatch::new(),
        }
    }

    #[inline]
    fn add(&mut self, b: &BodyState, support: bool, anchor: &Vector, core_radius: Real) {
        let d = b.pos - anchor;
        let turned = Real::from(b.turned) * core_radius;
        self.watch.add(b, support);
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
            watch: StepWatch::merge(a.watch, b.watch),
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
/// How far (m) the core points of two bodies may have travelled by rotation since the last
/// level-1 rebuild: each body's accumulated rotation times its core radius, summed.
#[inline]
pub(crate) fn turn_reach(bi: &BodyState, bj: &BodyState, shapes: &[ShapeEntry]) -> Real {
    Real::from(bi.turned) * shapes[bi.shape as usize].core_radius
        + Real::from(bj.turned) * shapes[bj.shape as usize].core_radius
}
