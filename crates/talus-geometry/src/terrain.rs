//! Terrain supports: a surface of triangles (a mesh file, an elevation raster) swept by a
//! sphere, whose triangles are looked up near each body in a bounding-volume hierarchy, so that
//! listing a body's candidates costs what the triangles near it cost, whatever the terrain's
//! size.
//!
//! The surface is one [`SpheroPolyhedron`] whose faces are the triangles: a vertex or an edge
//! shared by several triangles is one feature, so it is never counted twice. What a surface adds
//! to a closed block is which features can be touched:
//!
//! - an edge whose two triangles fold by less than the *smooth angle* is **smooth**: it is not a
//!   contact feature, and the regions of its two triangles are split by their bisecting plane
//!   (which holds the edge and the mean of the two normals) instead of the planes normal to each
//!   triangle. A body's vertex is then over exactly one of the two triangles and its overlap is
//!   the same on both sides of the split (the bisecting plane is where the heights above the two
//!   planes are equal): crossing a smooth edge changes neither the force's magnitude nor the
//!   count of points (a flat mesh behaves as one board);
//! - a sharper edge is a contact feature when convex (a ridge: rounded by the sweeping radius,
//!   as a block's edge), and is not when concave (a valley: the two triangles' own regions
//!   overlap above it, and a vertex there touches both planes, as it would two boards);
//! - an edge of one triangle (the terrain's border) is a contact feature;
//! - a vertex is a contact feature when one of its edges is.
//!
//! The listing ([`crate::listing::candidates_among`]) then takes only the live features of the
//! triangles found near the other body. LIGGGHTS and YADE give each wall triangle its own edges
//! and corners and deduplicate contacts afterwards (or transfer histories between triangles);
//! one shared topology makes that unnecessary here.

use crate::contact::{evaluate, inside_face, Candidate, CandidateScratch, SubContactGeometry};
use crate::listing::{candidates_among, Subset};
use crate::math::{Real, Vector};
use crate::posed::PosedShape;
use crate::shape::{ShapeError, SpheroPolyhedron, NONE};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Point;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use std::collections::HashMap;
use std::fmt;

/// Default smooth angle (rad): edges folding by less are smooth. 10 deg: far above the fold of
/// a raster's cells on a gentle undulation (under 2 deg on the generated slopes), far below the
/// 45 deg break of the Manzella slope.
pub const DEFAULT_SMOOTH_ANGLE: Real = 10.0 * std::f64::consts::PI / 180.0;

/// A terrain: the triangulated surface and its index.
#[derive(Clone, Debug)]
pub struct Terrain {
    /// The surface: triangles as faces (counter-clockwise seen from above, the side bodies
    /// touch), shared vertices and edges, the sweeping radius (m).
    pub shape: SpheroPolyhedron,
    /// The lookup structure and which features are live.
    pub index: TerrainIndex,
}

/// What a terrain adds to its shape: the bounding-volume hierarchy of its triangles (in the
/// shape's frame) and which of its vertices and edges are contact features.
#[derive(Clone, Debug)]
pub struct TerrainIndex {
    bvh: Bvh,
    live_vertex: Vec<bool>,
    live_edge: Vec<bool>,
    /// Edges of each triangle, from corner k to corner k + 1.
    face_edges: Vec<[u32; 3]>,
    smooth_angle: Real,
}

/// Why a set of triangles is not a terrain (triangle and vertex numbers are 0-based positions in
/// the lists given).
#[derive(Clone, Debug, PartialEq)]
pub enum TerrainError {
    /// No triangle at all.
    Empty,
    /// The sweeping radius (m) or the smooth angle (rad) is not finite and non-negative.
    BadParameter { name: &'static str, value: Real },
    /// A vertex coordinate is not finite.
    NotFinite { vertex: usize },
    /// A triangle names a vertex the terrain does not have.
    BadIndex {
        triangle: usize,
        index: u32,
        vertices: usize,
    },
    /// A triangle has no area (repeated or aligned corners).
    Degenerate { triangle: usize },
    /// Two triangles run along an edge the same way (their sides disagree), or an edge bounds
    /// more than two triangles.
    NotManifold { triangle: usize, a: u32, b: u32 },
    /// More vertices, edges or triangles than a contact list can name (2^24 of each).
    TooLarge { triangles: usize },
    /// The shape was refused.
    Shape(ShapeError),
}

impl fmt::Display for TerrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TerrainError::Empty => write!(f, "a terrain needs at least one triangle"),
            TerrainError::BadParameter { name, value } => {
                write!(f, "{name} must be finite and >= 0, got {value}")
            }
            TerrainError::NotFinite { vertex } => {
                write!(
                    f,
                    "vertex {vertex} has a coordinate that is not a finite number"
                )
            }
            TerrainError::BadIndex {
                triangle,
                index,
                vertices,
            } => write!(
                f,
                "triangle {triangle} names vertex {index}, the terrain has {vertices}"
            ),
            TerrainError::Degenerate { triangle } => write!(
                f,
                "triangle {triangle} is degenerate (no area: repeated or aligned corners)"
            ),
            TerrainError::NotManifold { triangle, a, b } => write!(
                f,
                "triangle {triangle}: edge {a}-{b} is run the same way by another triangle \
                 (their up sides disagree) or bounds more than two triangles"
            ),
            TerrainError::TooLarge { triangles } => write!(
                f,
                "{triangles} triangles: a terrain has fewer than 2^24 (16.7 million) vertices, \
                 edges and triangles each"
            ),
            TerrainError::Shape(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TerrainError {}

impl Terrain {
    /// A terrain of `triangles` (vertex indices, counter-clockwise seen from the side bodies
    /// touch) over `vertices` (m), swept by `radius` (m); edges folding by less than
    /// `smooth_angle` (rad) are smooth (see the module's documentation).
    pub fn new(
        vertices: Vec<Vector>,
        triangles: &[[u32; 3]],
        radius: Real,
        smooth_angle: Real,
    ) -> Result<Self, TerrainError> {
        for (name, value) in [("radius (m)", radius), ("smooth angle (rad)", smooth_angle)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(TerrainError::BadParameter { name, value });
            }
        }
        if triangles.is_empty() {
            return Err(TerrainError::Empty);
        }
        // Edges are about 1.5 per triangle.
        const MOST: usize = 1 << 24;
        if vertices.len() >= MOST || triangles.len().saturating_mul(3) / 2 >= MOST {
            return Err(TerrainError::TooLarge {
                triangles: triangles.len(),
            });
        }
        if let Some(v) = vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(TerrainError::NotFinite { vertex: v });
        }
        let mut directed: HashMap<(u32, u32), usize> = HashMap::with_capacity(3 * triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(TerrainError::BadIndex {
                    triangle: t,
                    index,
                    vertices: vertices.len(),
                });
            }
            let [a, b, c] = tri.map(|i| vertices[i as usize]);
            let longest = [(b - a), (c - b), (a - c)]
                .iter()
                .map(|d| d.norm_squared())
                .fold(0.0, Real::max);
            // Twice the area against the longest side squared: 1e-9 is a sliver 1e-9 as tall as
            // it is long, far below any real terrain's cell and far above rounding.
            if !((b - a).cross(&(c - a)).norm() > 1e-9 * longest) {
                return Err(TerrainError::Degenerate { triangle: t });
            }
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if directed.insert((a, b), t).is_some() {
                    return Err(TerrainError::NotManifold { triangle: t, a, b });
                }
            }
        }
        drop(directed);
        let faces: Vec<Vec<u32>> = triangles.iter().map(|t| t.to_vec()).collect();
        let mut shape =
            SpheroPolyhedron::new(vertices, &faces, &[], radius).map_err(TerrainError::Shape)?;
        drop(faces);
        let edge_of: HashMap<[u32; 2], u32> = (shape.edges().iter().enumerate())
            .map(|(e, &k)| (k, e as u32))
            .collect();
        let face_edges: Vec<[u32; 3]> = (triangles.iter())
            .map(|t| [0, 1, 2].map(|k| edge_of[&sorted(t[k], t[(k + 1) % 3])]))
            .collect();
        drop(edge_of);
        let ne = shape.edges().len();
        let mut live_edge = vec![false; ne];
        for e in 0..ne {
            let [fa, fb] = shape.edge_faces(e);
            if fb == NONE {
                live_edge[e] = true; // the border
                continue;
            }
            let (na, nb) = (
                shape.face_normals()[fa as usize],
                shape.face_normals()[fb as usize],
            );
            let fold = na.dot(&nb).clamp(-1.0, 1.0).acos();
            if fold >= smooth_angle {
                // Convex when the far corner of `fb` is behind the plane of `fa`.
                let far = far_corner(&shape, fb as usize, shape.edges()[e]);
                let base = shape.vertices()[shape.edges()[e][0] as usize];
                live_edge[e] = (far - base).dot(&na) < 0.0;
                continue;
            }
            split_smooth_edge(&mut shape, &face_edges, e as u32, fa, fb);
        }
        let mut live_vertex = vec![false; shape.vertices().len()];
        for (e, &[a, b]) in shape.edges().iter().enumerate() {
            if live_edge[e] {
                live_vertex[a as usize] = true;
                live_vertex[b as usize] = true;
            }
        }
        let v = shape.vertices();
        let boxes: Vec<Aabb> = (triangles.iter())
            .map(|t| {
                let p = t.map(|i| v[i as usize]);
                let (lo, hi) = (p[0].inf(&p[1]).inf(&p[2]), p[0].sup(&p[1]).sup(&p[2]));
                Aabb::new(Point::from(lo), Point::from(hi))
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        Ok(Terrain {
            shape,
            index: TerrainIndex {
                bvh,
                live_vertex,
                live_edge,
                face_edges,
                smooth_angle,
            },
        })
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.shape.face_count()
    }

    /// Bytes held by the terrain (shape tables and index, by length): divided by the triangle
    /// count, the memory a terrain costs per triangle.
    pub fn memory_bytes(&self) -> usize {
        self.index.memory_bytes(&self.shape)
    }
}

fn sorted(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// The corner of triangle `f` that is not on edge `[a, b]`.
fn far_corner(shape: &SpheroPolyhedron, f: usize, [a, b]: [u32; 2]) -> Vector {
    let c = shape.face(f).iter().find(|&&i| i != a && i != b);
    shape.vertices()[*c.expect("a triangle has a corner off each edge") as usize]
}

/// Bounds the regions of triangles `fa` and `fb` along their smooth edge `e` by their bisecting
/// plane: the plane of the edge and of the mean normal, facing into each triangle.
fn split_smooth_edge(
    shape: &mut SpheroPolyhedron,
    face_edges: &[[u32; 3]],
    e: u32,
    fa: u32,
    fb: u32,
) {
    let corner = |f: u32| {
        let k = face_edges[f as usize].iter().position(|&x| x == e);
        shape.face_offset(f as usize) + k.expect("a triangle's edge is one of its three")
    };
    let (ca, cb) = (corner(fa), corner(fb));
    let [a, b] = shape.edges()[e as usize];
    let d = shape.vertices()[b as usize] - shape.vertices()[a as usize];
    let mean = shape.face_normals()[fa as usize] + shape.face_normals()[fb as usize];
    let mut m = mean.cross(&d).normalize();
    if m.dot(&shape.edge_normals()[ca]) < 0.0 {
        m = -m;
    }
    shape.set_edge_normal(ca, m);
    shape.set_edge_normal(cb, -m);
}

/// Reusable buffers of a terrain lookup, so that the level-2 refreshes do not allocate.
#[derive(Clone, Debug, Default)]
pub struct TerrainScratch {
    triangles: Vec<u32>,
    vertices: Vec<u32>,
    edges: Vec<u32>,
}

impl TerrainIndex {
    /// Bytes held by the terrain `shape` (its tables, by length) and this index.
    pub fn memory_bytes(&self, shape: &SpheroPolyhedron) -> usize {
        let (nv, ne, nf, nc) = (
            shape.vertices().len(),
            shape.edges().len(),
            shape.face_count(),
            shape.face_corner_count(),
        );
        let vec = std::mem::size_of::<Vector>();
        // Shape: vertices, face normals, edge normals; edges and their faces; the face table;
        // vertex neighbours and faces (both compressed rows).
        let tables =
            vec * (nv + nf + nc) + 16 * ne + 4 * (nf + 1 + nc) + 4 * (2 * nv + 2 + 2 * ne + nc);
        tables
            + self.bvh.total_memory_size()
            + self.live_vertex.len()
            + self.live_edge.len()
            + 12 * self.face_edges.len()
    }

    /// Smooth angle (rad) the terrain was built with.
    pub fn smooth_angle(&self) -> Real {
        self.smooth_angle
    }

    /// Whether vertex `v` is a contact feature.
    pub fn live_vertex(&self, v: usize) -> bool {
        self.live_vertex[v]
    }

    /// Whether edge `e` is a contact feature.
    pub fn live_edge(&self, e: usize) -> bool {
        self.live_edge[e]
    }

    /// The edges of triangle `f`, from corner k to corner k + 1.
    pub fn face_edges(&self, f: usize) -> [u32; 3] {
        self.face_edges[f]
    }

    /// The triangle a vertex-face contact of `terrain` (posed) with face `face` goes on to when
    /// the vertex at `p` (world) has left that face's region for a neighbour's across a smooth
    /// edge or corner (a triangle sharing a corner, whose normal is within the smooth angle):
    /// its history carries over, so crossing a smooth edge changes nothing of the contact.
    /// `None` while the vertex is still over `face`, or over no such neighbour.
    pub fn successor(&self, terrain: &PosedShape, p: &Vector, face: u32) -> Option<u32> {
        let shape = terrain.shape;
        let local = terrain.to_local(p);
        if inside_face(&local, terrain, face as usize) {
            return None;
        }
        let n = shape.face_normals()[face as usize];
        let cos = self.smooth_angle.cos();
        // Across an edge first (the usual crossing), then around a corner.
        let across = (self.face_edges[face as usize].iter())
            .flat_map(|&e| shape.edge_faces(e as usize))
            .filter(|&f| f != NONE && f != face);
        let around = (shape.face(face as usize).iter())
            .flat_map(|&v| shape.vertex_faces(v as usize).iter().copied())
            .filter(|&f| f != face);
        across.chain(around).find(|&f| {
            shape.face_normals()[f as usize].dot(&n) > cos
                && inside_face(&local, terrain, f as usize)
        })
    }

    /// The triangles whose boxes meet the box `lo`..`hi` (m, the terrain's frame), in
    /// increasing order, written into `out`.
    pub fn triangles_in_box(&self, lo: Vector, hi: Vector, out: &mut Vec<u32>) {
        out.clear();
        let query = Aabb::new(Point::from(lo), Point::from(hi));
        out.extend(self.bvh.intersect_aabb(&query));
        out.sort_unstable();
    }

    /// The live features of the triangles of `terrain` (posed) whose boxes come within `reach`
    /// (m) of the core bounding box of `other` (posed): what a listing against `other` needs.
    pub fn near<'s>(
        &self,
        terrain: &PosedShape,
        other: &PosedShape,
        reach: Real,
        scratch: &'s mut TerrainScratch,
    ) -> Subset<'s> {
        let (c, h) = other.shape.core_box();
        let centre = other.position + other.rotation * c;
        // The other's box in the world, then in the terrain's frame: both conservative.
        let world = other.rotation.abs() * h;
        let local_centre = terrain.to_local(&centre);
        let half = terrain.rotation.abs().tr_mul(&world) + Vector::repeat(reach);
        let TerrainScratch {
            triangles,
            vertices,
            edges,
        } = scratch;
        self.triangles_in_box(local_centre - half, local_centre + half, triangles);
        vertices.clear();
        edges.clear();
        for &t in triangles.iter() {
            let t = t as usize;
            let corners = terrain.shape.face(t);
            vertices.extend(
                corners
                    .iter()
                    .copied()
                    .filter(|&v| self.live_vertex[v as usize]),
            );
            edges.extend(
                (self.face_edges[t].iter().copied()).filter(|&e| self.live_edge[e as usize]),
            );
        }
        vertices.sort_unstable();
        vertices.dedup();
        edges.sort_unstable();
        edges.dedup();
        Subset {
            vertices,
            edges,
            faces: triangles,
        }
    }

    /// Every active sub-contact between `terrain` (posed, the shape of this index) and `other`
    /// (posed), terrain first, among the terrain's live features near `other`: what the
    /// solver's lists hold at zero margin, found through the hierarchy. A search over every
    /// feature pair (`contact::all_contacts_brute_force`) costs the terrain's whole size per
    /// body: hours for 20 000 blocks on 80 000 triangles.
    pub fn contacts_with(
        &self,
        terrain: &PosedShape,
        other: &PosedShape,
    ) -> Vec<(Candidate, SubContactGeometry)> {
        let mut scratch = TerrainScratch::default();
        let reach = terrain.shape.radius() + other.shape.radius();
        let near = self.near(terrain, other, reach, &mut scratch);
        let mut listed = Vec::new();
        let mut geometry = CandidateScratch::default();
        candidates_among(
            terrain,
            Some(near),
            other,
            None,
            0.0,
            &mut listed,
            &mut geometry,
        );
        listed
            .into_iter()
            .filter_map(|l| evaluate(terrain, other, l.candidate).map(|g| (l.candidate, g)))
            .collect()
    }

    /// The distance (m) from `p` (world) to the core of `terrain` (posed) where it is at least
    /// `near` (m) and under `limit`; `limit` (a lower bound) when no triangle comes within it;
    /// and some distance under `near` where one does (the search stops at the first: a level-1
    /// search only needs to know that the body is near).
    pub fn distance_bound(
        &self,
        terrain: &PosedShape,
        p: &Vector,
        near: Real,
        limit: Real,
        scratch: &mut Vec<u32>,
    ) -> Real {
        let local = terrain.to_local(p);
        let half = Vector::repeat(limit);
        scratch.clear();
        let query = Aabb::new(Point::from(local - half), Point::from(local + half));
        scratch.extend(self.bvh.intersect_aabb(&query));
        let v = terrain.shape.vertices();
        let mut d = limit;
        for &t in scratch.iter() {
            let [a, b, c] = [0, 1, 2].map(|k| v[terrain.shape.face(t as usize)[k] as usize]);
            d = d.min(point_triangle_distance(&local, &a, &b, &c));
            if d < near {
                break;
            }
        }
        d
    }
}

/// Distance (m) from `p` to the triangle `a, b, c` (closed).
pub fn point_triangle_distance(p: &Vector, a: &Vector, b: &Vector, c: &Vector) -> Real {
    let n = (b - a).cross(&(c - a));
    let corners = [a, b, c];
    let inside = (0..3).all(|k| {
        let (u, w) = (corners[k], corners[(k + 1) % 3]);
        (p - u).dot(&n.cross(&(w - u))) >= 0.0
    });
    if inside {
        return (p - a).dot(&n).abs() / n.norm();
    }
    (0..3)
        .map(|k| crate::contact::point_segment_distance(p, corners[k], corners[(k + 1) % 3]))
        .fold(Real::INFINITY, Real::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (Vec<Vector>, Vec<[u32; 3]>) {
        let v = vec![
            Vector::new(0.0, 0.0, 0.0),
            Vector::new(0.0, 0.0, 1.0),
            Vector::new(1.0, 0.0, 1.0),
            Vector::new(1.0, 0.0, 0.0),
        ];
        (v, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn a_flat_square_has_a_smooth_diagonal_and_live_borders() {
        let (v, t) = square();
        let terrain = Terrain::new(v, &t, 0.001, DEFAULT_SMOOTH_ANGLE).unwrap();
        let s = &terrain.shape;
        assert_eq!(
            (s.vertices().len(), s.edges().len(), s.face_count()),
            (4, 5, 2)
        );
        for (e, &[a, b]) in s.edges().iter().enumerate() {
            let diagonal = [a, b] == [0, 2];
            assert_eq!(terrain.index.live_edge(e), !diagonal, "edge {a}-{b}");
        }
        // Either side of the diagonal, a point is over exactly one triangle.
        let posed = crate::posed::PosedBuffers::new(s, Vector::zeros(), Default::default());
        let view = posed.view(s);
        for p in [Vector::new(0.7, 0.0005, 0.3), Vector::new(0.3, 0.0005, 0.7)] {
            let over: Vec<usize> = (0..2).filter(|&f| inside_face(&p, &view, f)).collect();
            assert_eq!(over.len(), 1, "{p:?} over {over:?}");
        }
    }

    #[test]
    fn bad_triangles_are_refused() {
        let (mut v, t) = square();
        let e = Terrain::new(v.clone(), &[[0, 1, 1]], 0.001, 0.1).unwrap_err();
        assert_eq!(e, TerrainError::Degenerate { triangle: 0 });
        let e = Terrain::new(v.clone(), &[[0, 1, 2], [0, 1, 3]], 0.001, 0.1).unwrap_err();
        assert!(
            matches!(e, TerrainError::NotManifold { triangle: 1, .. }),
            "{e}"
        );
        let e = Terrain::new(v.clone(), &[[0, 1, 7]], 0.001, 0.1).unwrap_err();
        assert!(matches!(e, TerrainError::BadIndex { index: 7, .. }), "{e}");
        v[2].x = Real::NAN;
        let e = Terrain::new(v, &t, 0.001, 0.1).unwrap_err();
        assert_eq!(e, TerrainError::NotFinite { vertex: 2 });
    }
}
