//! Blocks from polygon meshes (as read from OBJ or STL files): either the convex hull of the
//! mesh's vertices, or the mesh itself, which must then be closed and convex.
//!
//! A mesh taken as it is must be closed (every edge bounds exactly two faces, run in opposite
//! directions, so that the faces agree on outside) and convex (every vertex on or behind every
//! face's plane). It is then its own convex hull, which is how it is built: the coplanar
//! triangles a mesh file splits a face into are merged as for a hull of points.

use crate::edges::EdgeFault;
use crate::hull::{convex_hull, HullError};
use crate::math::{Real, Vector};
use crate::shape::SpheroPolyhedron;
use std::collections::HashMap;
use std::fmt;

/// How far (relative to the mesh's size) a vertex may stand in front of a face's plane and still
/// count as on it: above the rounding of single-precision files (STL stores f32, 6e-8), far
/// below any real dent of a block.
pub const CONVEXITY_TOLERANCE: Real = 1e-6;

/// Why a mesh is not a block.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// A face has fewer than 3 corners or names a vertex the mesh does not have.
    BadFace { face: usize, why: String },
    /// An edge bounds one face only: the mesh has a hole.
    Open { face: usize, a: usize, b: usize },
    /// An edge bounds more than two faces, or two faces run along it the same way.
    NotManifold { face: usize, a: usize, b: usize },
    /// A vertex stands `height` (m) in front of a face's plane.
    NotConvex {
        vertex: usize,
        face: usize,
        height: Real,
    },
    /// The faces are oriented inwards (their enclosed volume, m^3, is negative).
    InsideOut { volume: Real },
    /// The vertices have no usable hull.
    Hull(HullError),
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::BadFace { face, why } => write!(f, "face {face} {why}"),
            MeshError::Open { face, a, b } => write!(
                f,
                "not closed: edge {a}-{b} of face {face} bounds no other face"
            ),
            MeshError::NotManifold { face, a, b } => write!(
                f,
                "not a closed surface: edge {a}-{b} of face {face} is run the same way by \
                 another face or bounds more than two faces"
            ),
            MeshError::NotConvex {
                vertex,
                face,
                height,
            } => write!(
                f,
                "not convex: vertex {vertex} is {:.3} mm outside face {face}",
                height * 1e3
            ),
            MeshError::InsideOut { volume } => write!(
                f,
                "inside out: the faces enclose {volume:e} m^3; they must be counter-clockwise \
                 seen from outside"
            ),
            MeshError::Hull(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for MeshError {}

/// The block of a polygon mesh: `vertices` (m), `faces` (vertex indices, counter-clockwise seen
/// from outside; vertex and face numbers in errors are 0-based positions in these lists), swept
/// by `radius` (m). With `hull`, the convex hull of the vertices the faces use (repeated
/// vertices merged); without, the mesh itself, refused unless closed and convex.
pub fn mesh_block(
    vertices: &[Vector],
    faces: &[Vec<u32>],
    radius: Real,
    hull: bool,
) -> Result<SpheroPolyhedron, MeshError> {
    for (k, f) in faces.iter().enumerate() {
        if f.len() < 3 {
            return Err(MeshError::BadFace {
                face: k,
                why: format!("has {} corners, fewer than 3", f.len()),
            });
        }
        if let Some(&i) = f.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(MeshError::BadFace {
                face: k,
                why: format!("names vertex {i}, the mesh has {}", vertices.len()),
            });
        }
    }
    if !hull {
        check_closed(faces)?;
        check_convex(vertices, faces)?;
    }
    // The vertices the faces use, each position once (files repeat them across groups).
    let mut seen: HashMap<[u64; 3], ()> = HashMap::new();
    let mut points = Vec::new();
    for f in faces {
        for &i in f {
            let p = vertices[i as usize];
            if seen.insert(p.map(|c| c.to_bits()).into(), ()).is_none() {
                points.push(p);
            }
        }
    }
    convex_hull(&points, radius).map_err(MeshError::Hull)
}

/// Every directed edge once, and its reverse once, in another face.
fn check_closed(faces: &[Vec<u32>]) -> Result<(), MeshError> {
    crate::edges::check_closed(faces.iter().map(Vec::as_slice)).map_err(|e| match e {
        EdgeFault::SameWay { face, a, b, .. } => MeshError::NotManifold {
            face,
            a: a as usize,
            b: b as usize,
        },
        EdgeFault::Open { face, a, b } => MeshError::Open {
            face,
            a: a as usize,
            b: b as usize,
        },
    })
}

/// Outward (positive enclosed volume) and no vertex in front of a face plane.
fn check_convex(vertices: &[Vector], faces: &[Vec<u32>]) -> Result<(), MeshError> {
    let (mut lo, mut hi) = (vertices[0], vertices[0]);
    for p in vertices {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let tol = CONVEXITY_TOLERANCE * (hi - lo).norm();
    let o = (lo + hi) * 0.5;
    // Inward faces first: they would otherwise read as a vertex in front of every face.
    let mut six_volume = 0.0;
    for f in faces {
        let p0 = vertices[f[0] as usize] - o;
        for j in 1..f.len() - 1 {
            let (a, b) = (vertices[f[j] as usize] - o, vertices[f[j + 1] as usize] - o);
            six_volume += p0.dot(&a.cross(&b));
        }
    }
    if six_volume < 0.0 {
        return Err(MeshError::InsideOut {
            volume: six_volume / 6.0,
        });
    }
    for (k, f) in faces.iter().enumerate() {
        let p: Vec<Vector> = f.iter().map(|&i| vertices[i as usize] - o).collect();
        // Newell's normal and the face's mean point: robust for any planar polygon.
        let mut n = Vector::zeros();
        for j in 0..p.len() {
            n += p[j].cross(&p[(j + 1) % p.len()]);
        }
        if !(n.norm() > 0.0) {
            return Err(MeshError::BadFace {
                face: k,
                why: "has no area".into(),
            });
        }
        let n = n.normalize();
        let c = p.iter().sum::<Vector>() / p.len() as Real;
        let worst = vertices
            .iter()
            .enumerate()
            .map(|(v, q)| (v, (q - o - c).dot(&n)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a mesh with faces has vertices");
        if worst.1 > tol {
            return Err(MeshError::NotConvex {
                vertex: worst.0,
                face: k,
                height: worst.1,
            });
        }
    }
    Ok(())
}
