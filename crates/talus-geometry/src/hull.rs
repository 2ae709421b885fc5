//! Convex blocks from points: the convex hull of a point cloud (parry3d's quickhull) made into a
//! sphero-polyhedron whose coplanar triangles are merged into one convex face each.
//!
//! parry returns a triangulated hull; a face of the block (a brick's side) comes out as two or
//! more triangles, and points lying on a face or an edge may be kept as hull vertices. Both would
//! give the contact tests false edges and vertices, so the triangles are grown into planar
//! regions, each region's boundary loop is walked (it keeps the triangles' counter-clockwise
//! order seen from outside), and every vertex touching fewer than three of the merged faces (one
//! in the middle of a face or of an edge) is dropped.

use crate::math::{Real, Vector};
use crate::shape::{ShapeError, SpheroPolyhedron};
use nalgebra::Point3;
use std::collections::HashMap;
use std::fmt;

/// Distance (relative to the cloud's size) within which a point counts as lying on a plane:
/// coplanar triangles are merged within it, and the hull is refused as flat below it. It is well
/// above the rounding of coordinates in f64 (1e-16) and well below any real relief of a block.
pub const COPLANAR_TOLERANCE: Real = 1e-10;

/// Why a point cloud has no usable convex hull.
#[derive(Clone, Debug, PartialEq)]
pub enum HullError {
    /// A hull needs at least 4 points.
    TooFewPoints(usize),
    /// Point `index` has a coordinate that is not a finite number.
    NotFinite { index: usize },
    /// Points `first` and `second` are the same point (within the tolerance).
    Duplicate { first: usize, second: usize },
    /// Every point lies on one line or one plane: the hull has no volume.
    Flat { why: &'static str },
    /// parry's quickhull failed on the cloud (a numerically degenerate input).
    Quickhull(String),
    /// The merged faces do not make a valid sphero-polyhedron.
    Shape(ShapeError),
}

impl fmt::Display for HullError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HullError::TooFewPoints(n) => write!(
                f,
                "a convex hull needs at least 4 points that are not coplanar, got {n}"
            ),
            HullError::NotFinite { index } => {
                write!(
                    f,
                    "point {index} has a coordinate that is not a finite number"
                )
            }
            HullError::Duplicate { first, second } => {
                write!(f, "points {first} and {second} are the same point")
            }
            HullError::Flat { why } => {
                write!(f, "the points have no volume: they all lie {why}")
            }
            HullError::Quickhull(e) => write!(f, "the convex hull failed: {e}"),
            HullError::Shape(e) => write!(f, "the hull is not a valid shape: {e}"),
        }
    }
}

impl std::error::Error for HullError {}

/// The convex hull of `points` (m, local frame) swept by a sphere of `radius` (m): a closed convex
/// sphero-polyhedron whose faces are the hull's planar facets (coplanar triangles merged), whose
/// vertices are the hull's corners only (points inside, on a face or on an edge are dropped).
/// Refuses fewer than 4 points, non-finite coordinates, duplicate points and flat clouds.
pub fn convex_hull(points: &[Vector], radius: Real) -> Result<SpheroPolyhedron, HullError> {
    check_cloud(points)?;
    let scale = cloud_scale(points);
    let tol = COPLANAR_TOLERANCE * scale;
    let cloud: Vec<Point3<Real>> = points.iter().map(|p| Point3::from(*p)).collect();
    let (verts, tris) = parry3d_f64::transformation::try_convex_hull(&cloud)
        .map_err(|e| HullError::Quickhull(e.to_string()))?;
    let verts: Vec<Vector> = verts.iter().map(|p| p.coords).collect();
    let faces = merge_coplanar(&verts, &tris, tol);
    let (vertices, faces) = keep_corners(&verts, &faces);
    SpheroPolyhedron::new(vertices, &faces, &[], radius).map_err(HullError::Shape)
}

/// Refuses what has no hull: too few points, non-finite coordinates, duplicates, flat clouds.
fn check_cloud(points: &[Vector]) -> Result<(), HullError> {
    if points.len() < 4 {
        return Err(HullError::TooFewPoints(points.len()));
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(HullError::NotFinite { index });
    }
    let scale = cloud_scale(points);
    let tol = COPLANAR_TOLERANCE * scale;
    // Sorting along x makes the duplicate search n log n plus the pairs close in x.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x));
    for (k, &a) in order.iter().enumerate() {
        for &b in &order[k + 1..] {
            if points[b].x - points[a].x > tol {
                break;
            }
            if (points[b] - points[a]).norm() <= tol {
                return Err(HullError::Duplicate {
                    first: a.min(b),
                    second: a.max(b),
                });
            }
        }
    }
    // The largest tetrahedron by a greedy choice: farthest point, farthest from the line,
    // farthest from the plane. A cloud is flat when that last distance vanishes.
    let p0 = points[0];
    let p1 = *far(points, |p| (p - p0).norm());
    let axis = (p1 - p0).normalize();
    let off_line = |p: &Vector| ((p - p0) - axis * (p - p0).dot(&axis)).norm();
    let p2 = *far(points, off_line);
    if off_line(&p2) <= tol {
        return Err(HullError::Flat { why: "on one line" });
    }
    let normal = (p1 - p0).cross(&(p2 - p0)).normalize();
    let p3 = far(points, |p| (p - p0).dot(&normal).abs());
    if (p3 - p0).dot(&normal).abs() <= tol {
        return Err(HullError::Flat {
            why: "in one plane",
        });
    }
    Ok(())
}

fn far(points: &[Vector], d: impl Fn(&Vector) -> Real) -> &Vector {
    points
        .iter()
        .max_by(|a, b| d(a).total_cmp(&d(b)))
        .expect("at least 4 points")
}

/// Size of the cloud (m): the diagonal of its bounding box.
fn cloud_scale(points: &[Vector]) -> Real {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (hi - lo).norm().max(Real::MIN_POSITIVE)
}

/// Groups the triangles into planar regions and returns each region's boundary loop, in the
/// triangles' own (counter-clockwise from outside) order. A region grows from its largest
/// triangle (the best-conditioned normal) across shared edges to every triangle whose three
/// corners lie within `tol` (m) of the seed's plane.
fn merge_coplanar(verts: &[Vector], tris: &[[u32; 3]], tol: Real) -> Vec<Vec<u32>> {
    let normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| verts[i as usize]);
        (b - a).cross(&(c - a))
    };
    // Triangle across each directed edge (a, b): the one holding (b, a).
    let mut across: HashMap<(u32, u32), usize> = HashMap::new();
    for (k, t) in tris.iter().enumerate() {
        for e in 0..3 {
            across.insert((t[e], t[(e + 1) % 3]), k);
        }
    }
    let mut order: Vec<usize> = (0..tris.len()).collect();
    order.sort_by(|&a, &b| normal(&tris[b]).norm().total_cmp(&normal(&tris[a]).norm()));
    let mut region = vec![usize::MAX; tris.len()];
    let mut faces = Vec::new();
    for &seed in &order {
        if region[seed] != usize::MAX {
            continue;
        }
        let n = normal(&tris[seed]);
        if !(n.norm() > 0.0) {
            // A sliver with collinear corners: left to the regions around it.
            continue;
        }
        let n = n.normalize();
        let id = faces.len();
        let origin = verts[tris[seed][0] as usize];
        let on_plane = |t: &[u32; 3]| {
            t.iter()
                .all(|&i| (verts[i as usize] - origin).dot(&n).abs() <= tol)
        };
        let mut members = vec![seed];
        region[seed] = id;
        let mut k = 0;
        while k < members.len() {
            let t = tris[members[k]];
            for e in 0..3 {
                if let Some(&o) = across.get(&(t[(e + 1) % 3], t[e])) {
                    if region[o] == usize::MAX && on_plane(&tris[o]) {
                        region[o] = id;
                        members.push(o);
                    }
                }
            }
            k += 1;
        }
        // Boundary: directed edges of the region whose reverse is not in the region.
        let mut next: HashMap<u32, u32> = HashMap::new();
        for &m in &members {
            let t = tris[m];
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                let inner = across.get(&(b, a)).is_some_and(|&o| region[o] == id);
                if !inner {
                    next.insert(a, b);
                }
            }
        }
        let start = *next.keys().min().expect("a region has a boundary");
        let mut face = vec![start];
        let mut v = next[&start];
        while v != start && face.len() <= next.len() {
            face.push(v);
            v = next[&v];
        }
        faces.push(face);
    }
    faces
}

/// Drops the vertices that touch fewer than three faces (points in a face or on an edge: not
/// corners of the solid) and renumbers the rest.
fn keep_corners(verts: &[Vector], faces: &[Vec<u32>]) -> (Vec<Vector>, Vec<Vec<u32>>) {
    let mut touching = vec![0usize; verts.len()];
    for f in faces {
        for &v in f {
            touching[v as usize] += 1;
        }
    }
    let mut new_index = vec![u32::MAX; verts.len()];
    let mut kept = Vec::new();
    for (v, &n) in touching.iter().enumerate() {
        if n >= 3 {
            new_index[v] = kept.len() as u32;
            kept.push(verts[v]);
        }
    }
    let faces = faces
        .iter()
        .map(|f| {
            f.iter()
                .filter(|&&v| new_index[v as usize] != u32::MAX)
                .map(|&v| new_index[v as usize])
                .collect()
        })
        .collect();
    (kept, faces)
}
