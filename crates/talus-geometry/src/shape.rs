//! The sphero-polyhedron: a polyhedral core swept by a sphere.

use crate::math::{Real, Vector};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt;

/// Marks "no such feature" in the small fixed-size topology tables.
pub const NONE: u32 = u32::MAX;

/// A sphero-polyhedron: the Minkowski sum of a polyhedral core with a sphere of radius `radius`.
///
/// The core is given by its vertices (in the shape's local frame, m), its edges (pairs of vertex
/// indices) and its faces (convex planar polygons, vertex indices counter-clockwise seen from
/// outside, so that the right-hand normal points out of the body). A sphere is one vertex and
/// nothing else; a board is one face. Topology (faces of an edge, neighbours of a vertex) is
/// derived once at construction, because the contact tests need it at every step.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SpheroPolyhedron {
    vertices: Vec<Vector>,
    edges: Vec<[u32; 2]>,
    /// Face `f` has vertices `face_vertices[face_start[f]..face_start[f + 1]]`.
    face_start: Vec<u32>,
    face_vertices: Vec<u32>,
    radius: Real,
    /// Outward unit normal of each face, local frame.
    face_normals: Vec<Vector>,
    /// The (at most two) faces bordering each edge, `NONE` where absent.
    edge_faces: Vec<[u32; 2]>,
    /// Neighbours of vertex `v` along edges: `vertex_neighbours[neighbour_start[v]..neighbour_start[v + 1]]`.
    neighbour_start: Vec<u32>,
    vertex_neighbours: Vec<u32>,
    /// Faces touching vertex `v`: `vertex_faces[vertex_face_start[v]..vertex_face_start[v + 1]]`.
    vertex_face_start: Vec<u32>,
    vertex_faces: Vec<u32>,
    /// In-plane inward unit normal of the face edge starting at each face corner (flattened
    /// like the face table), local frame: a point lies over a face when it is on the inner side
    /// of all of them.
    edge_normals: Vec<Vector>,
    /// Centre and half-extents (m) of the core's bounding box in the local frame.
    core_box: (Vector, Vector),
}

/// Why a set of vertices, edges and faces is not a valid sphero-polyhedron.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeError {
    /// The sweeping radius must be finite and non-negative (m).
    BadRadius(Real),
    /// A shape needs at least one vertex.
    NoVertex,
    /// An index in an edge or face does not name a vertex.
    BadIndex { index: u32, vertices: usize },
    /// A vertex coordinate is not finite.
    NotFinite,
    /// A face has fewer than three vertices, is not planar, or is not convex.
    BadFace { face: usize, why: &'static str },
    /// An edge joins a vertex to itself.
    DegenerateEdge { edge: usize },
}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShapeError::BadRadius(r) => write!(f, "radius must be finite and >= 0 m, got {r}"),
            ShapeError::NoVertex => write!(f, "a shape needs at least one vertex"),
            ShapeError::BadIndex { index, vertices } => {
                write!(
                    f,
                    "vertex index {index} out of range (the shape has {vertices} vertices)"
                )
            }
            ShapeError::NotFinite => write!(f, "a vertex coordinate is not a finite number"),
            ShapeError::BadFace { face, why } => write!(f, "face {face} {why}"),
            ShapeError::DegenerateEdge { edge } => {
                write!(f, "edge {edge} joins a vertex to itself")
            }
        }
    }
}

impl std::error::Error for ShapeError {}

impl SpheroPolyhedron {
    /// Builds a shape from its core's vertices (m, local frame), its faces (convex planar polygons,
    /// counter-clockwise seen from outside) and its sweeping radius (m). The edges are those of the
    /// faces, plus `extra_edges` (for wire shapes with edges that bound no face).
    pub fn new(
        vertices: Vec<Vector>,
        faces: &[Vec<u32>],
        extra_edges: &[[u32; 2]],
        radius: Real,
    ) -> Result<Self, ShapeError> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(ShapeError::BadRadius(radius));
        }
        if vertices.is_empty() {
            return Err(ShapeError::NoVertex);
        }
        if vertices.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(ShapeError::NotFinite);
        }
        let nv = vertices.len();
        let check = |i: u32| {
            if (i as usize) < nv {
                Ok(())
            } else {
                Err(ShapeError::BadIndex {
                    index: i,
                    vertices: nv,
                })
            }
        };
        let scale = vertices
            .iter()
            .map(|v| (v - vertices[0]).norm())
            .fold(0.0, Real::max)
            .max(Real::MIN_POSITIVE);

        let mut face_start = vec![0u32];
        let mut face_vertices = Vec::new();
        let mut face_normals = Vec::new();
        let mut edges: Vec<[u32; 2]> = Vec::new();
        let mut edge_faces: Vec<[u32; 2]> = Vec::new();
        // Edge of each vertex pair, so that a terrain of a million triangles is built in linear
        // time; edges keep their order of first appearance.
        let mut edge_of: HashMap<[u32; 2], usize> = HashMap::new();
        let mut add_edge = |a: u32, b: u32, face: u32, edges: &mut Vec<[u32; 2]>| {
            let key = [a.min(b), a.max(b)];
            match edge_of.get(&key).copied() {
                Some(k) => {
                    if face != NONE {
                        let slot = &mut edge_faces[k];
                        if slot[0] == NONE {
                            slot[0] = face;
                        } else if slot[1] == NONE && slot[0] != face {
                            slot[1] = face;
                        }
                    }
                }
                None => {
                    edge_of.insert(key, edges.len());
                    edges.push(key);
                    edge_faces.push([face, NONE]);
                }
            }
        };
        for (fi, face) in faces.iter().enumerate() {
            if face.len() < 3 {
                return Err(ShapeError::BadFace {
                    face: fi,
                    why: "has fewer than 3 vertices",
                });
            }
            for &i in face {
                check(i)?;
            }
            let p: Vec<Vector> = face.iter().map(|&i| vertices[i as usize]).collect();
            // Newell's normal: robust for any planar polygon.
            let mut n = Vector::zeros();
            for k in 0..p.len() {
                let (a, b) = (p[k], p[(k + 1) % p.len()]);
                n += a.cross(&b);
            }
            let area2 = n.norm();
            if area2 <= 1e-12 * scale * scale {
                return Err(ShapeError::BadFace {
                    face: fi,
                    why: "has zero area",
                });
            }
            n /= area2;
            for q in &p {
                if (q - p[0]).dot(&n).abs() > 1e-9 * scale {
                    return Err(ShapeError::BadFace {
                        face: fi,
                        why: "is not planar",
                    });
                }
            }
            for k in 0..p.len() {
                let (a, b, c) = (p[k], p[(k + 1) % p.len()], p[(k + 2) % p.len()]);
                if (b - a).cross(&(c - b)).dot(&n) < -1e-12 * scale * scale {
                    return Err(ShapeError::BadFace {
                        face: fi,
                        why: "is not convex",
                    });
                }
            }
            face_vertices.extend_from_slice(face);
            face_start.push(face_vertices.len() as u32);
            face_normals.push(n);
            for k in 0..face.len() {
                add_edge(face[k], face[(k + 1) % face.len()], fi as u32, &mut edges);
            }
        }
        for (ei, e) in extra_edges.iter().enumerate() {
            check(e[0])?;
            check(e[1])?;
            if e[0] == e[1] {
                return Err(ShapeError::DegenerateEdge { edge: ei });
            }
            add_edge(e[0], e[1], NONE, &mut edges);
        }

        let mut neighbours = vec![Vec::new(); nv];
        for e in &edges {
            neighbours[e[0] as usize].push(e[1]);
            neighbours[e[1] as usize].push(e[0]);
        }
        let mut incident_faces = vec![Vec::new(); nv];
        for (fi, face) in faces.iter().enumerate() {
            for &i in face {
                incident_faces[i as usize].push(fi as u32);
            }
        }
        let (neighbour_start, vertex_neighbours) = csr(&neighbours);
        let (vertex_face_start, vertex_faces) = csr(&incident_faces);
        let edge_normals = edge_normals(&vertices, &face_start, &face_vertices, &face_normals);
        let core_box = core_box(&vertices);
        Ok(SpheroPolyhedron {
            vertices,
            edges,
            face_start,
            face_vertices,
            radius,
            face_normals,
            edge_faces,
            neighbour_start,
            vertex_neighbours,
            vertex_face_start,
            vertex_faces,
            edge_normals,
            core_box,
        })
    }

    /// A rounded box of outer size `outer` (m, along the local x, y, z axes, centred on the origin)
    /// and sweeping radius `radius` (m): the core is a box of size `outer - 2 radius`.
    /// The paper's brick is `rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001)`.
    pub fn rounded_box(outer: Vector, radius: Real) -> Result<Self, ShapeError> {
        let h = outer / 2.0 - Vector::repeat(radius);
        if !(h.min() > 0.0) {
            return Err(ShapeError::BadFace {
                face: 0,
                why: "is degenerate: each outer size must exceed twice the radius",
            });
        }
        let mut v = Vec::with_capacity(8);
        for k in 0..8u32 {
            let sx = if k & 1 == 0 { -1.0 } else { 1.0 };
            let sy = if k & 2 == 0 { -1.0 } else { 1.0 };
            let sz = if k & 4 == 0 { -1.0 } else { 1.0 };
            v.push(Vector::new(sx * h.x, sy * h.y, sz * h.z));
        }
        // Vertex k has bit 0 = +x, bit 1 = +y, bit 2 = +z.
        let faces = [
            vec![0, 4, 6, 2], // -x
            vec![1, 3, 7, 5], // +x
            vec![0, 1, 5, 4], // -y
            vec![2, 6, 7, 3], // +y
            vec![0, 2, 3, 1], // -z
            vec![4, 5, 7, 6], // +z
        ];
        Self::new(v, &faces, &[], radius)
    }

    /// A sphere of radius `radius` (m): one vertex at the origin.
    pub fn sphere(radius: Real) -> Result<Self, ShapeError> {
        if !(radius > 0.0) {
            return Err(ShapeError::BadRadius(radius));
        }
        Self::new(vec![Vector::zeros()], &[], &[], radius)
    }

    /// A board: one rectangular face of `length` (m, along local x) by `width` (m, along local z)
    /// in the local y = 0 plane, centred on the origin, its outer side towards +y, swept by
    /// `radius` (m). Slopes, floors and walls are boards placed by a pose.
    pub fn board(length: Real, width: Real, radius: Real) -> Result<Self, ShapeError> {
        let (a, b) = (length / 2.0, width / 2.0);
        let v = vec![
            Vector::new(-a, 0.0, -b),
            Vector::new(-a, 0.0, b),
            Vector::new(a, 0.0, b),
            Vector::new(a, 0.0, -b),
        ];
        Self::new(v, &[vec![0, 1, 2, 3]], &[], radius)
    }

    /// The same shape with every vertex mapped by `f` (a rigid motion keeps the shape valid).
    pub fn transformed(&self, f: impl Fn(&Vector) -> Vector) -> Self {
        let mut s = self.clone();
        for v in &mut s.vertices {
            *v = f(v);
        }
        for f_ in 0..s.face_normals.len() {
            let vs = s.face(f_);
            let p: Vec<Vector> = vs.iter().map(|&i| s.vertices[i as usize]).collect();
            let mut n = Vector::zeros();
            for k in 0..p.len() {
                n += p[k].cross(&p[(k + 1) % p.len()]);
            }
            s.face_normals[f_] = n.normalize();
        }
        s.edge_normals = edge_normals(
            &s.vertices,
            &s.face_start,
            &s.face_vertices,
            &s.face_normals,
        );
        s.core_box = core_box(&s.vertices);
        s
    }

    /// The same shape scaled by `factor` (> 0) about the local origin, its sweeping radius too:
    /// a similar solid (normals unchanged; lengths times `factor`, volume times its cube).
    pub fn scaled(&self, factor: Real) -> Self {
        let mut s = self.clone();
        for v in &mut s.vertices {
            *v *= factor;
        }
        s.radius *= factor;
        s.core_box = core_box(&s.vertices);
        s
    }

    /// Core vertices in the local frame (m).
    pub fn vertices(&self) -> &[Vector] {
        &self.vertices
    }
    /// Core edges as pairs of vertex indices.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }
    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.face_normals.len()
    }
    /// The vertex indices of face `f`, counter-clockwise seen from outside.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_vertices[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }
    /// Outward unit normals of the faces, local frame.
    pub fn face_normals(&self) -> &[Vector] {
        &self.face_normals
    }
    /// The faces bordering edge `e` (`NONE` where there is no such face).
    pub fn edge_faces(&self, e: usize) -> [u32; 2] {
        self.edge_faces[e]
    }
    /// Vertices joined to vertex `v` by an edge.
    pub fn neighbours(&self, v: usize) -> &[u32] {
        &self.vertex_neighbours
            [self.neighbour_start[v] as usize..self.neighbour_start[v + 1] as usize]
    }
    /// Faces having vertex `v` as a corner.
    pub fn vertex_faces(&self, v: usize) -> &[u32] {
        &self.vertex_faces
            [self.vertex_face_start[v] as usize..self.vertex_face_start[v + 1] as usize]
    }
    /// The sweeping radius (m).
    pub fn radius(&self) -> Real {
        self.radius
    }
    /// Radius (m) of the smallest sphere centred on the local origin that holds the whole rounded
    /// shape: farthest core vertex plus the sweeping radius.
    pub fn bounding_radius(&self) -> Real {
        self.vertices.iter().map(|v| v.norm()).fold(0.0, Real::max) + self.radius
    }
    /// Whether the core is a closed convex polyhedron (so that "inside the core" is defined).
    pub fn is_solid(&self) -> bool {
        self.face_count() >= 4 && self.edge_faces.iter().all(|f| f[1] != NONE)
    }
    /// Total number of faces' vertices (size of the flattened face table).
    pub fn face_corner_count(&self) -> usize {
        self.face_vertices.len()
    }
    /// In-plane inward normals of the face edges, local frame, one per face corner (flattened
    /// like the face table).
    pub fn edge_normals(&self) -> &[Vector] {
        &self.edge_normals
    }
    /// Centre and half-extents (m) of the core's bounding box, local frame.
    pub fn core_box(&self) -> (Vector, Vector) {
        self.core_box
    }
    /// Offset of face `f` in the flattened face table (see [`Self::face_corner_count`]).
    pub fn face_offset(&self, f: usize) -> usize {
        self.face_start[f] as usize
    }
    /// Replaces the normal of the plane bounding a face's region along one of its edges
    /// (`corner`: index in the flattened face table): a terrain splits the space above a
    /// smooth edge between its two triangles by their bisecting plane (see
    /// [`crate::terrain`]). The plane must contain the edge.
    pub(crate) fn set_edge_normal(&mut self, corner: usize, normal: Vector) {
        self.edge_normals[corner] = normal;
    }
}

fn edge_normals(
    vertices: &[Vector],
    start: &[u32],
    corners: &[u32],
    normals: &[Vector],
) -> Vec<Vector> {
    let mut out = Vec::with_capacity(corners.len());
    for f in 0..normals.len() {
        let face = &corners[start[f] as usize..start[f + 1] as usize];
        for k in 0..face.len() {
            let a = vertices[face[k] as usize];
            let b = vertices[face[(k + 1) % face.len()] as usize];
            out.push(normals[f].cross(&(b - a)).normalize());
        }
    }
    out
}

fn core_box(vertices: &[Vector]) -> (Vector, Vector) {
    let (mut lo, mut hi) = (vertices[0], vertices[0]);
    for v in vertices {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    ((lo + hi) * 0.5, (hi - lo) * 0.5)
}

fn csr(lists: &[Vec<u32>]) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32];
    let mut flat = Vec::new();
    for l in lists {
        flat.extend_from_slice(l);
        start.push(flat.len() as u32);
    }
    (start, flat)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brick_topology() {
        let b = SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
        assert_eq!(b.vertices().len(), 8);
        assert_eq!(b.edges().len(), 12);
        assert_eq!(b.face_count(), 6);
        assert!(b.is_solid());
        for v in 0..8 {
            assert_eq!(b.neighbours(v).len(), 3);
            assert_eq!(b.vertex_faces(v).len(), 3);
        }
        // Every outward normal points away from the centre.
        for f in 0..6 {
            let c = b.vertices()[b.face(f)[0] as usize];
            assert!(b.face_normals()[f].dot(&c) > 0.0);
        }
    }

    #[test]
    fn rejects_bad_input() {
        assert!(SpheroPolyhedron::sphere(-1.0).is_err());
        assert!(SpheroPolyhedron::rounded_box(Vector::new(0.001, 0.01, 0.01), 0.001).is_err());
        let v = vec![
            Vector::zeros(),
            Vector::x(),
            Vector::y(),
            Vector::new(1.0, 1.0, 0.5),
        ];
        assert!(matches!(
            SpheroPolyhedron::new(v, &[vec![0, 1, 3, 2]], &[], 0.0),
            Err(ShapeError::BadFace {
                why: "is not planar",
                ..
            })
        ));
        assert!(SpheroPolyhedron::new(vec![Vector::zeros()], &[vec![0, 1, 2]], &[], 0.0).is_err());
    }
}
