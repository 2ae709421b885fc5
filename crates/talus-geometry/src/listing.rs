//! The level-2 listing: every feature pair of two bodies whose core features are closer than
//! the sum of the radii plus a margin, each with a lower bound of its gap. A terrain side lists
//! only the features that its bounding-volume hierarchy finds near the other body
//! ([`crate::terrain`]).

use crate::contact::{
    face_height, point_segment_distance, segment_segment_distance, Candidate, Listed,
    SubContactKind,
};
use crate::math::{Real, Vector};
use crate::posed::PosedShape;
/// Reusable buffers for [`candidates`], so that the Verlet list's refreshes do not allocate.
#[derive(Clone, Debug, Default)]
pub struct CandidateScratch {
    near_vi: Vec<u32>,
    near_vj: Vec<u32>,
    near_ei: Vec<u32>,
    near_ej: Vec<u32>,
    locals: Vec<Vector>,
}

/// Whether a point (world) lies within `reach` (m) of the core bounding box of `s`.
#[inline]
fn near_box(p: &Vector, s: &PosedShape, reach: Real) -> bool {
    let (c, h) = s.shape.core_box();
    let local = s.to_local(p) - c;
    (0..3).all(|k| local[k].abs() <= h[k] + reach)
}

/// Whether segment `[a, b]` (world) passes within `reach` (m) of the core bounding box of `s`
/// (slab clipping against the box expanded by `reach`: conservative).
#[inline]
fn segment_near_box(a: &Vector, b: &Vector, s: &PosedShape, reach: Real) -> bool {
    let (c, h) = s.shape.core_box();
    let la = s.to_local(a) - c;
    let d = s.rotation.tr_mul(&(b - a));
    let (mut t0, mut t1) = (0.0, 1.0);
    for k in 0..3 {
        let (lo, hi) = (-h[k] - reach, h[k] + reach);
        if d[k].abs() < 1e-300 {
            if la[k] < lo || la[k] > hi {
                return false;
            }
        } else {
            let (mut u, mut v) = ((lo - la[k]) / d[k], (hi - la[k]) / d[k]);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = Real::max(t0, u);
            t1 = Real::min(t1, v);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The features of one side of a pair that a listing considers, where not all of them: those
/// of a terrain near the other body, sorted, and only the live ones (see [`crate::terrain`]).
#[derive(Clone, Copy, Debug)]
pub struct Subset<'a> {
    /// Vertex indices.
    pub vertices: &'a [u32],
    /// Edge indices.
    pub edges: &'a [u32],
    /// Face indices (triangles).
    pub faces: &'a [u32],
}

/// Appends to `out` every feature pair of bodies `i` and `j` whose core features are closer than
/// the sum of the radii plus `margin` (m): the sub-contacts that may become active while the two
/// bodies move, relative to each other, by less than `margin`. Features far from the other
/// core's bounding box are pruned first. Appended in [`Candidate`] order, each with its gap.
pub fn candidates(
    si: &PosedShape,
    sj: &PosedShape,
    margin: Real,
    out: &mut Vec<Listed>,
    scratch: &mut CandidateScratch,
) {
    candidates_among(si, None, sj, None, margin, out, scratch);
}

/// [`candidates`] among the features of `ti` on body `i` and of `tj` on body `j` where given
/// (a terrain's near features), all of them where not. The face regions of a terrain are
/// bounded by the bisecting planes of its smooth edges, so the gap listed for one of its faces
/// is the larger of the plane's gap and the distance outside the region's bounding planes: a
/// lower bound of the motion before that face's contact can start.
pub fn candidates_among(
    si: &PosedShape,
    ti: Option<Subset>,
    sj: &PosedShape,
    tj: Option<Subset>,
    margin: Real,
    out: &mut Vec<Listed>,
    scratch: &mut CandidateScratch,
) {
    let start = out.len();
    let radii = si.shape.radius() + sj.shape.radius();
    let reach = radii + margin;
    let CandidateScratch {
        near_vi,
        near_vj,
        near_ei,
        near_ej,
        locals,
    } = scratch;
    let near_vertices =
        |s: &PosedShape, t: Option<Subset>, other: &PosedShape, out: &mut Vec<u32>| {
            out.clear();
            let near = |&v: &u32| near_box(&s.vertices[v as usize], other, reach);
            match t {
                None => out.extend((0..s.vertices.len() as u32).filter(near)),
                Some(t) => out.extend(t.vertices.iter().copied().filter(near)),
            }
        };
    let near_edges = |s: &PosedShape, t: Option<Subset>, other: &PosedShape, out: &mut Vec<u32>| {
        out.clear();
        let near = |&e: &u32| {
            let [a, b] = s.shape.edges()[e as usize];
            segment_near_box(
                &s.vertices[a as usize],
                &s.vertices[b as usize],
                other,
                reach,
            )
        };
        match t {
            None => out.extend((0..s.shape.edges().len() as u32).filter(near)),
            Some(t) => out.extend(t.edges.iter().copied().filter(near)),
        }
    };
    near_vertices(si, ti, sj, near_vi);
    near_vertices(sj, tj, si, near_vj);
    near_edges(si, ti, sj, near_ei);
    near_edges(sj, tj, si, near_ej);
    // `distance`: between the core features (m); listed if under `reach`.
    let mut push = |kind, feature_i: u32, feature_j: u32, distance: Real| {
        if distance < reach {
            out.push(Listed {
                candidate: Candidate {
                    kind,
                    feature_i,
                    feature_j,
                },
                // f64 -> f32 rounds to nearest: one step down makes it a lower bound.
                gap: ((distance - radii) as f32).next_down(),
            })
        }
    };
    let edge = |s: &PosedShape, e: u32| {
        let [a, b] = s.shape.edges()[e as usize];
        (s.vertices[a as usize], s.vertices[b as usize])
    };
    for &a in near_vi.iter() {
        let pa = &si.vertices[a as usize];
        for &b in near_vj.iter() {
            push(
                SubContactKind::VertexVertex,
                a,
                b,
                (pa - sj.vertices[b as usize]).norm(),
            );
        }
        for &e in near_ej.iter() {
            let (p, q) = edge(sj, e);
            push(
                SubContactKind::VertexEdge,
                a,
                e,
                point_segment_distance(pa, &p, &q),
            );
        }
    }
    for &e in near_ei.iter() {
        let (p, q) = edge(si, e);
        for &b in near_vj.iter() {
            let d = point_segment_distance(&sj.vertices[b as usize], &p, &q);
            push(SubContactKind::EdgeVertex, e, b, d);
        }
        for &f in near_ej.iter() {
            let (r, t) = edge(sj, f);
            push(
                SubContactKind::EdgeEdge,
                e,
                f,
                segment_segment_distance(&p, &q, &r, &t),
            );
        }
    }
    // Vertex-face: each near vertex brought once into the other body's frame; the cheap
    // plane-distance test first.
    let face_distance = |local: &Vector, s: &PosedShape, f: usize, terrain: bool| {
        let h = face_height(local, s, f).abs();
        if terrain {
            h.max(radii + outside_region(local, s.shape, f))
        } else if h < reach {
            local_point_face_distance(local, s.shape, f)
        } else {
            Real::INFINITY
        }
    };
    let all_faces = |s: &PosedShape| 0..s.shape.face_count() as u32;
    for &a in near_vi.iter() {
        let local = sj.to_local(&si.vertices[a as usize]);
        let mut face = |f: u32| {
            let d = face_distance(&local, sj, f as usize, tj.is_some());
            push(SubContactKind::VertexFace, a, f, d);
        };
        match tj {
            None => all_faces(sj).for_each(&mut face),
            Some(t) => t.faces.iter().copied().for_each(&mut face),
        }
    }
    locals.clear();
    locals.extend(
        near_vj
            .iter()
            .map(|&b| si.to_local(&sj.vertices[b as usize])),
    );
    let mut face = |f: u32| {
        for (&b, local) in near_vj.iter().zip(locals.iter()) {
            let d = face_distance(local, si, f as usize, ti.is_some());
            push(SubContactKind::FaceVertex, f, b, d);
        }
    };
    match ti {
        None => all_faces(si).for_each(&mut face),
        Some(t) => t.faces.iter().copied().for_each(&mut face),
    }
    // The loops above interleave kinds (vertex-vertex and vertex-edge per vertex...): callers
    // merge these lists with sorted histories.
    out[start..].sort_unstable_by_key(|l| l.candidate);
}

/// How far (m) `local` (a point in the frame of `shape`) lies outside the planes that bound
/// the region of face `f` (negative inside): the largest distance beyond one of them.
fn outside_region(local: &Vector, shape: &crate::shape::SpheroPolyhedron, f: usize) -> Real {
    let face = shape.face(f);
    let (lv, en, off) = (shape.vertices(), shape.edge_normals(), shape.face_offset(f));
    face.iter()
        .enumerate()
        .map(|(k, &v)| -(local - lv[v as usize]).dot(&en[off + k]))
        .fold(Real::NEG_INFINITY, Real::max)
}

/// Distance (m) from `local` (a point in the frame of `shape`) to face `f` (the closed polygon).
fn local_point_face_distance(
    local: &Vector,
    shape: &crate::shape::SpheroPolyhedron,
    f: usize,
) -> Real {
    let face = shape.face(f);
    let lv = shape.vertices();
    let off = shape.face_offset(f);
    let en = shape.edge_normals();
    if face
        .iter()
        .enumerate()
        .all(|(k, &v)| (local - lv[v as usize]).dot(&en[off + k]) >= 0.0)
    {
        return (local - lv[face[0] as usize])
            .dot(&shape.face_normals()[f])
            .abs();
    }
    (0..face.len())
        .map(|k| {
            point_segment_distance(
                local,
                &lv[face[k] as usize],
                &lv[face[(k + 1) % face.len()] as usize],
            )
        })
        .fold(Real::INFINITY, Real::min)
}
