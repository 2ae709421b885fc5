//! A shape placed in the world: its vertices in world coordinates, computed once per body per
//! step, with the pose to bring points into the shape's own frame for face tests.

use crate::math::{Matrix3, Rotation, Vector};
use crate::shape::SpheroPolyhedron;

/// A shape with its vertices in world coordinates, borrowed from a buffer the caller owns (the
/// solver keeps one flat buffer for all bodies, filled once per step). Face normals and the
/// in-plane normals of face edges stay in the shape's local frame: tests against a face bring
/// the other point into that frame, which costs less than turning every normal every step.
#[derive(Clone, Copy, Debug)]
pub struct PosedShape<'a> {
    /// The shape (topology, radius, local normals).
    pub shape: &'a SpheroPolyhedron,
    /// World position of the shape's local origin (m).
    pub position: Vector,
    /// Rotation matrix from the shape's local frame to the world frame.
    pub rotation: Matrix3,
    /// Core vertices, world frame (m).
    pub vertices: &'a [Vector],
}

impl PosedShape<'_> {
    /// A world point in the shape's local frame (m).
    #[inline]
    pub fn to_local(&self, p: &Vector) -> Vector {
        self.rotation.tr_mul(&(p - self.position))
    }
    /// A local direction in the world frame.
    #[inline]
    pub fn to_world_dir(&self, d: &Vector) -> Vector {
        self.rotation * d
    }
}

/// Writes the world-frame vertices of `shape` placed at `position` (m) with rotation matrix
/// `rotation` into `vertices` (one per shape vertex).
#[inline]
pub fn pose_into(
    shape: &SpheroPolyhedron,
    position: &Vector,
    rotation: &Matrix3,
    vertices: &mut [Vector],
) {
    for (w, v) in vertices.iter_mut().zip(shape.vertices()) {
        *w = position + rotation * v;
    }
}

/// Owned world-frame vertices for one shape: convenient in tests and tools, where one body at a
/// time is handled. The solver uses [`pose_into`] on its flat buffer instead.
#[derive(Clone, Debug)]
pub struct PosedBuffers {
    position: Vector,
    rotation: Matrix3,
    vertices: Vec<Vector>,
}

impl PosedBuffers {
    /// Places `shape` at `position` (m) with `rotation`.
    pub fn new(shape: &SpheroPolyhedron, position: Vector, rotation: Rotation) -> Self {
        let rotation = rotation.to_rotation_matrix().into_inner();
        let mut vertices = vec![Vector::zeros(); shape.vertices().len()];
        pose_into(shape, &position, &rotation, &mut vertices);
        PosedBuffers {
            position,
            rotation,
            vertices,
        }
    }

    /// The posed view of `shape` (which must be the shape these buffers were made for).
    pub fn view<'a>(&'a self, shape: &'a SpheroPolyhedron) -> PosedShape<'a> {
        PosedShape {
            shape,
            position: self.position,
            rotation: self.rotation,
            vertices: &self.vertices,
        }
    }
}
