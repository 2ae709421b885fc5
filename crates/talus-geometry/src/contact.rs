//! Elementary contact tests between the swept spheres of two sphero-polyhedra.
//!
//! Two bodies `i` and `j` touch at a set of *sub-contacts*, each from one pair of features whose
//! swept spheres overlap: vertex-vertex, vertex-edge (and edge-vertex), edge-edge, vertex-face (and
//! face-vertex). A face-face contact is thus the corners of the overlap polygon: the vertices of
//! each face inside the other, and the crossings of their edges.
//!
//! Conventions: the normal is a unit vector pointing from body `j` towards body `i`, so that a
//! repulsive normal force on `i` is `+f n`. The overlap `h` (m) is the sum of the radii minus the
//! distance between the two features; the contact point is the middle of the overlap zone.
//!
//! Each sub-contact is *valid* only in its own region, so that one touching is counted once:
//! a vertex-face point while the vertex lies over the face; vertex-edge and edge-edge points while
//! the closest points lie strictly inside the segments (parallel edges are left to the vertex
//! tests), and a vertex-edge point only while the vertex does not lie over a face of that edge; a
//! vertex-vertex point only while neither vertex lies alongside an edge of the other.

use crate::math::{Real, Vector};
use crate::posed::PosedShape;
use crate::shape::NONE;
use serde::{Deserialize, Serialize};

pub use crate::listing::{candidates, CandidateScratch};

/// Which pair of features a sub-contact joins: the first word names the feature of body `i`,
/// the second that of body `j`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum SubContactKind {
    /// Vertex of `i` against vertex of `j`.
    VertexVertex = 0,
    /// Vertex of `i` against edge of `j`.
    VertexEdge = 1,
    /// Edge of `i` against vertex of `j`.
    EdgeVertex = 2,
    /// Edge of `i` against edge of `j`.
    EdgeEdge = 3,
    /// Vertex of `i` against face of `j`.
    VertexFace = 4,
    /// Face of `i` against vertex of `j`.
    FaceVertex = 5,
}

impl SubContactKind {
    /// A short name for output files: `vv`, `ve`, `ev`, `ee`, `vf`, `fv`.
    pub fn short_name(self) -> &'static str {
        match self {
            SubContactKind::VertexVertex => "vv",
            SubContactKind::VertexEdge => "ve",
            SubContactKind::EdgeVertex => "ev",
            SubContactKind::EdgeEdge => "ee",
            SubContactKind::VertexFace => "vf",
            SubContactKind::FaceVertex => "fv",
        }
    }

    /// Whether the feature of body `i`, of body `j`, is curved: a vertex or an edge of a
    /// sphero-polyhedron is (its radius of curvature is the sweeping radius), a face is flat.
    #[inline]
    pub fn curved(self) -> [bool; 2] {
        match self {
            SubContactKind::VertexFace => [true, false],
            SubContactKind::FaceVertex => [false, true],
            _ => [true, true],
        }
    }
}

/// A candidate sub-contact: a pair of features that may touch. Together with the two bodies it is
/// the sub-contact's identity, which carries its history. Ordered by (kind, feature of `i`,
/// feature of `j`), the order in which the Verlet list stores them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Candidate {
    /// Which features.
    pub kind: SubContactKind,
    /// Index of the feature of body `i` (a vertex, edge or face index, by `kind`).
    pub feature_i: u32,
    /// Index of the feature of body `j`.
    pub feature_j: u32,
}

/// An entry of the level-2 Verlet list: a candidate and the gap (m) between the swept spheres of
/// its two features when it was listed (distance of the core features minus the radii), rounded
/// down. It cannot touch before the bodies have moved, relative to each other, by that much.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Listed {
    /// The feature pair.
    pub candidate: Candidate,
    /// Gap at listing (m); negative if the features overlapped.
    pub gap: f32,
}

/// Where and how deep one sub-contact is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubContactGeometry {
    /// Middle of the overlap zone, world frame (m).
    pub point: Vector,
    /// Unit normal, from body `j` towards body `i`.
    pub normal: Vector,
    /// Overlap of the swept spheres (m), > 0.
    pub overlap: Real,
}

/// Segment parameters this close to an end count as the end: the vertex tests take over there.
/// Without it, round-off decides between an edge point and a vertex point in aligned stackings.
const END_TOLERANCE: Real = 1e-9;

/// Whether `local` (a point in the frame of `s`) lies over face `f` of `s`: on the inner side of
/// every edge of the face, seen along its normal.
#[inline]
pub(crate) fn inside_face(local: &Vector, s: &PosedShape, f: usize) -> bool {
    let shape = s.shape;
    let face = shape.face(f);
    let off = shape.face_offset(f);
    let (lv, en) = (shape.vertices(), shape.edge_normals());
    face.iter()
        .enumerate()
        .all(|(k, &v)| (local - lv[v as usize]).dot(&en[off + k]) >= 0.0)
}

/// Height (m) of `local` (a point in the frame of `s`) above the plane of face `f`.
#[inline]
pub(crate) fn face_height(local: &Vector, s: &PosedShape, f: usize) -> Real {
    let shape = s.shape;
    (local - shape.vertices()[shape.face(f)[0] as usize]).dot(&shape.face_normals()[f])
}

#[inline]
fn geometry(
    on_i: Vector,
    r_i: Real,
    on_j: Vector,
    r_j: Real,
    normal: Vector,
    dist: Real,
) -> SubContactGeometry {
    SubContactGeometry {
        point: (on_i + on_j) * 0.5 + normal * ((r_j - r_i) * 0.5),
        normal,
        overlap: r_i + r_j - dist,
    }
}

/// Vertex `v` of shape `sv` against face `f` of shape `sf`; the normal points from `sf` to `sv`.
#[inline]
pub fn vertex_face(sv: &PosedShape, v: u32, sf: &PosedShape, f: u32) -> Option<SubContactGeometry> {
    let p = sv.vertices[v as usize];
    let f = f as usize;
    let local = sf.to_local(&p);
    let s = face_height(&local, sf, f);
    let (rv, rf) = (sv.shape.radius(), sf.shape.radius());
    if !(s > 0.0 && s < rv + rf && inside_face(&local, sf, f)) {
        return None;
    }
    let n = sf.to_world_dir(&sf.shape.face_normals()[f]);
    Some(geometry(p, rv, p - n * s, rf, n, s))
}

/// Vertex `v` of shape `sv` against edge `e` of shape `se`; the normal points from `se` to `sv`.
#[inline]
pub fn vertex_edge(sv: &PosedShape, v: u32, se: &PosedShape, e: u32) -> Option<SubContactGeometry> {
    let p = sv.vertices[v as usize];
    let [ia, ib] = se.shape.edges()[e as usize];
    let a = se.vertices[ia as usize];
    let d = se.vertices[ib as usize] - a;
    let t = (p - a).dot(&d) / d.norm_squared();
    if !(t > END_TOLERANCE && t < 1.0 - END_TOLERANCE) {
        return None;
    }
    let q = a + d * t;
    let diff = p - q;
    let dist2 = diff.norm_squared();
    let (rv, re) = (sv.shape.radius(), se.shape.radius());
    let rsum = rv + re;
    if !(dist2 < rsum * rsum && dist2 > 0.0) {
        return None;
    }
    let local = se.to_local(&p);
    for f in se.shape.edge_faces(e as usize) {
        if f != NONE
            && face_height(&local, se, f as usize) > 0.0
            && inside_face(&local, se, f as usize)
        {
            return None; // the vertex lies over a face of this edge: a vertex-face point
        }
    }
    let dist = dist2.sqrt();
    Some(geometry(p, rv, q, re, diff / dist, dist))
}

/// Edge `ea` of shape `sa` against edge `eb` of shape `sb`; the normal points from `sb` to `sa`.
#[inline]
pub fn edge_edge(sa: &PosedShape, ea: u32, sb: &PosedShape, eb: u32) -> Option<SubContactGeometry> {
    let [a0, a1] = sa.shape.edges()[ea as usize];
    let [b0, b1] = sb.shape.edges()[eb as usize];
    let p1 = sa.vertices[a0 as usize];
    let d1 = sa.vertices[a1 as usize] - p1;
    let p2 = sb.vertices[b0 as usize];
    let d2 = sb.vertices[b1 as usize] - p2;
    let r = p1 - p2;
    let (a, b, e) = (d1.dot(&d1), d1.dot(&d2), d2.dot(&d2));
    let denom = a * e - b * b;
    if denom <= 1e-10 * a * e {
        return None; // parallel edges: left to the vertex tests
    }
    let (c, f) = (d1.dot(&r), d2.dot(&r));
    let s = (b * f - c * e) / denom;
    let t = (a * f - b * c) / denom;
    let inside = |x: Real| x > END_TOLERANCE && x < 1.0 - END_TOLERANCE;
    if !(inside(s) && inside(t)) {
        return None;
    }
    let qa = p1 + d1 * s;
    let qb = p2 + d2 * t;
    let diff = qa - qb;
    let dist2 = diff.norm_squared();
    let (ra, rb) = (sa.shape.radius(), sb.shape.radius());
    let rsum = ra + rb;
    if !(dist2 < rsum * rsum) {
        return None;
    }
    let dist = dist2.sqrt();
    let normal = if dist > 1e-12 * rsum {
        diff / dist
    } else {
        // The core edges cross: take their common normal, turned out of `sb`.
        let mut n = d1.cross(&d2).normalize();
        let out: Vector = sb
            .shape
            .edge_faces(eb as usize)
            .iter()
            .filter(|&&f| f != NONE)
            .map(|&f| sb.to_world_dir(&sb.shape.face_normals()[f as usize]))
            .sum();
        if n.dot(&out) < 0.0 {
            n = -n;
        }
        n
    };
    Some(geometry(qa, ra, qb, rb, normal, dist))
}

/// Vertex `va` of shape `sa` against vertex `vb` of shape `sb`; the normal points from `sb` to `sa`.
#[inline]
pub fn vertex_vertex(
    sa: &PosedShape,
    va: u32,
    sb: &PosedShape,
    vb: u32,
) -> Option<SubContactGeometry> {
    let pa = sa.vertices[va as usize];
    let pb = sb.vertices[vb as usize];
    let diff = pa - pb;
    let dist2 = diff.norm_squared();
    let (ra, rb) = (sa.shape.radius(), sb.shape.radius());
    let rsum = ra + rb;
    if !(dist2 < rsum * rsum && dist2 > 0.0) {
        return None;
    }
    // Each vertex must be in the other's vertex region (behind every edge leaving it).
    let alongside = |s: &PosedShape, v: u32, x: &Vector| {
        let pv = s.vertices[v as usize];
        s.shape
            .neighbours(v as usize)
            .iter()
            .any(|&w| (x - pv).dot(&(s.vertices[w as usize] - pv)) > 0.0)
    };
    if alongside(sb, vb, &pa) || alongside(sa, va, &pb) {
        return None;
    }
    let dist = dist2.sqrt();
    Some(geometry(pa, ra, pb, rb, diff / dist, dist))
}

/// Evaluates candidate `c` between body `i` (shape `si`) and body `j` (shape `sj`): its geometry
/// if its swept spheres overlap and it is valid in its region, `None` otherwise.
#[inline]
pub fn evaluate(si: &PosedShape, sj: &PosedShape, c: Candidate) -> Option<SubContactGeometry> {
    let flip = |g: SubContactGeometry| SubContactGeometry {
        normal: -g.normal,
        ..g
    };
    match c.kind {
        SubContactKind::VertexVertex => vertex_vertex(si, c.feature_i, sj, c.feature_j),
        SubContactKind::VertexEdge => vertex_edge(si, c.feature_i, sj, c.feature_j),
        SubContactKind::EdgeVertex => vertex_edge(sj, c.feature_j, si, c.feature_i).map(flip),
        SubContactKind::EdgeEdge => edge_edge(si, c.feature_i, sj, c.feature_j),
        SubContactKind::VertexFace => vertex_face(si, c.feature_i, sj, c.feature_j),
        SubContactKind::FaceVertex => vertex_face(sj, c.feature_j, si, c.feature_i).map(flip),
    }
}

/// Distance (m) from point `p` to segment `[a, b]`.
#[inline]
pub fn point_segment_distance(p: &Vector, a: &Vector, b: &Vector) -> Real {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Distance (m) between segments `[p1, q1]` and `[p2, q2]`.
pub fn segment_segment_distance(p1: &Vector, q1: &Vector, p2: &Vector, q2: &Vector) -> Real {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (s, t);
    if a <= Real::MIN_POSITIVE && e <= Real::MIN_POSITIVE {
        return r.norm();
    }
    if a <= Real::MIN_POSITIVE {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= Real::MIN_POSITIVE {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// Distance (m) from point `p` to face `f` of `s` (the closed polygon).
pub fn point_face_distance(p: &Vector, s: &PosedShape, f: usize) -> Real {
    let face = s.shape.face(f);
    let local = s.to_local(p);
    if inside_face(&local, s, f) {
        return face_height(&local, s, f).abs();
    }
    (0..face.len())
        .map(|k| {
            let a = s.vertices[face[k] as usize];
            let b = s.vertices[face[(k + 1) % face.len()] as usize];
            point_segment_distance(p, &a, &b)
        })
        .fold(Real::INFINITY, Real::min)
}

/// Distance (m) from `p` to the core of a posed shape: zero inside a closed core, else the
/// distance to the nearest face, edge or vertex.
pub fn point_core_distance(p: &Vector, s: &PosedShape) -> Real {
    let shape = s.shape;
    if shape.is_solid() {
        let local = s.to_local(p);
        let inside = (0..shape.face_count()).all(|f| face_height(&local, s, f) <= 0.0);
        if inside {
            return 0.0;
        }
    }
    let mut d = Real::INFINITY;
    for f in 0..shape.face_count() {
        d = d.min(point_face_distance(p, s, f));
    }
    for (e, [a, b]) in shape.edges().iter().enumerate() {
        if shape.edge_faces(e)[0] == NONE {
            d = d.min(point_segment_distance(
                p,
                &s.vertices[*a as usize],
                &s.vertices[*b as usize],
            ));
        }
    }
    if shape.edges().is_empty() {
        for v in s.vertices {
            d = d.min((p - v).norm());
        }
    }
    d
}

/// Every active sub-contact between two posed shapes, found by testing all feature pairs near
/// the other core: the reference that the Verlet lists of the solver must agree with.
pub fn all_contacts(si: &PosedShape, sj: &PosedShape) -> Vec<(Candidate, SubContactGeometry)> {
    let mut cands = Vec::new();
    candidates(si, sj, 0.0, &mut cands, &mut CandidateScratch::default());
    cands
        .into_iter()
        .filter_map(|l| evaluate(si, sj, l.candidate).map(|g| (l.candidate, g)))
        .collect()
}

/// Every active sub-contact between two posed shapes, from every feature pair with no pruning
/// at all: slow, the reference for tests of [`candidates`] and of the solver's lists.
pub fn all_contacts_brute_force(
    si: &PosedShape,
    sj: &PosedShape,
) -> Vec<(Candidate, SubContactGeometry)> {
    let (nvi, nvj) = (si.vertices.len() as u32, sj.vertices.len() as u32);
    let (nei, nej) = (si.shape.edges().len() as u32, sj.shape.edges().len() as u32);
    let (nfi, nfj) = (si.shape.face_count() as u32, sj.shape.face_count() as u32);
    let mut all = Vec::new();
    let mut add = |kind, ni: u32, nj: u32| {
        for a in 0..ni {
            for b in 0..nj {
                all.push(Candidate {
                    kind,
                    feature_i: a,
                    feature_j: b,
                });
            }
        }
    };
    add(SubContactKind::VertexVertex, nvi, nvj);
    add(SubContactKind::VertexEdge, nvi, nej);
    add(SubContactKind::EdgeVertex, nei, nvj);
    add(SubContactKind::EdgeEdge, nei, nej);
    add(SubContactKind::VertexFace, nvi, nfj);
    add(SubContactKind::FaceVertex, nfi, nvj);
    all.into_iter()
        .filter_map(|c| evaluate(si, sj, c).map(|g| (c, g)))
        .collect()
}
