//! A shape placed in the world: its features in world coordinates, computed once per body per step.

use crate::math::{Rotation, Vector};
use crate::shape::SpheroPolyhedron;

/// A shape with its features in world coordinates, borrowed from buffers the caller owns (the
/// solver keeps one flat buffer for all bodies, filled once per step).
#[derive(Clone, Copy, Debug)]
pub struct PosedShape<'a> {
    /// The shape (topology, radius).
    pub shape: &'a SpheroPolyhedron,
    /// World position of the shape's local origin (m).
    pub position: Vector,
    /// Rotation from the shape's local frame to the world frame.
    pub rotation: Rotation,
    /// Core vertices, world frame (m).
    pub vertices: &'a [Vector],
    /// Outward unit face normals, world frame.
    pub face_normals: &'a [Vector],
    /// For each corner `k` of each face (flattened like the shape's face table), the in-plane unit
    /// normal of the face edge that starts at that corner, pointing into the face. A point lies
    /// over the face when it is on the inner side of every such edge.
    pub edge_normals: &'a [Vector],
}

/// Number of vectors [`pose_into`] writes for `shape`: (vertices, face normals, edge normals).
pub fn buffer_sizes(shape: &SpheroPolyhedron) -> (usize, usize, usize) {
    (
        shape.vertices().len(),
        shape.face_count(),
        shape.face_corner_count(),
    )
}

/// Writes the world-frame features of `shape` placed at `position` (m) with `rotation` into the
/// three buffers, sized as [`buffer_sizes`] says.
pub fn pose_into(
    shape: &SpheroPolyhedron,
    position: &Vector,
    rotation: &Rotation,
    vertices: &mut [Vector],
    face_normals: &mut [Vector],
    edge_normals: &mut [Vector],
) {
    let m = rotation.to_rotation_matrix();
    for (w, v) in vertices.iter_mut().zip(shape.vertices()) {
        *w = position + m * v;
    }
    for (w, n) in face_normals.iter_mut().zip(shape.face_normals()) {
        *w = m * n;
    }
    for (w, n) in edge_normals.iter_mut().zip(shape.edge_normals()) {
        *w = m * n;
    }
}

/// Owned world-frame features for one shape: convenient in tests and tools, where one body at a
/// time is handled. The solver uses [`pose_into`] on its flat buffers instead.
#[derive(Clone, Debug)]
pub struct PosedBuffers {
    position: Vector,
    rotation: Rotation,
    vertices: Vec<Vector>,
    face_normals: Vec<Vector>,
    edge_normals: Vec<Vector>,
}

impl PosedBuffers {
    /// Places `shape` at `position` (m) with `rotation`.
    pub fn new(shape: &SpheroPolyhedron, position: Vector, rotation: Rotation) -> Self {
        let (nv, nf, ne) = buffer_sizes(shape);
        let mut b = PosedBuffers {
            position,
            rotation,
            vertices: vec![Vector::zeros(); nv],
            face_normals: vec![Vector::zeros(); nf],
            edge_normals: vec![Vector::zeros(); ne],
        };
        pose_into(
            shape,
            &position,
            &rotation,
            &mut b.vertices,
            &mut b.face_normals,
            &mut b.edge_normals,
        );
        b
    }

    /// The posed view of `shape` (which must be the shape these buffers were made for).
    pub fn view<'a>(&'a self, shape: &'a SpheroPolyhedron) -> PosedShape<'a> {
        PosedShape {
            shape,
            position: self.position,
            rotation: self.rotation,
            vertices: &self.vertices,
            face_normals: &self.face_normals,
            edge_normals: &self.edge_normals,
        }
    }
}
