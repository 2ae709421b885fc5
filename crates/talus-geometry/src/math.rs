//! Type aliases used across talus, so that a change of scalar or of math library is one line.

/// The scalar type: every physical quantity is an `f64` in SI units.
pub type Real = f64;
/// A vector or a position in 3D space (m, m/s, N, ... depending on use).
pub type Vector = nalgebra::Vector3<Real>;
/// A rotation, as a unit quaternion.
pub type Rotation = nalgebra::UnitQuaternion<Real>;
/// A 3x3 matrix (inertia tensors, in kg m^2).
pub type Matrix3 = nalgebra::Matrix3<Real>;
/// A quaternion (not necessarily unit).
pub type Quaternion = nalgebra::Quaternion<Real>;
/// A unit vector (a direction).
pub type UnitVector = nalgebra::Unit<Vector>;
