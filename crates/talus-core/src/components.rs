//! ECS components of bodies, supports and sub-contacts.
//!
//! A body is an entity with [`BodyId`], [`Pose`], [`Velocity`], [`ShapeRef`], [`Material`] and
//! either [`Inertia`] (a free body, a brick) or [`Support`] (a fixed or driven body: board, wall,
//! gate).
//! A sub-contact is an entity with [`SubContact`]: a read-only mirror of the solver's contact
//! table, refreshed at every synchronisation, whose entity lives as long as the sub-contact's
//! identity does.

use crate::{Real, Rotation, Vector};
use serde::{Deserialize, Serialize};
use talus_geometry::Candidate;

/// The identity of a body or support: given at spawn, in spawn order, supports and free bodies
/// numbered together from 0; never changed or reused during a run, whatever is removed, and kept
/// across restarts (checkpoints write it). Observers name bodies by it in their files; the
/// solver's dense order, which shifts when a body or support is removed, stays internal.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct BodyId(pub u32);

impl std::fmt::Display for BodyId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Position of the centre of mass (m) and orientation of the principal frame in the world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Centre of mass, world frame (m).
    pub position: Vector,
    /// Rotation from the body's principal (shape) frame to the world frame.
    pub orientation: Rotation,
}

/// Velocity of a body, world frame.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Velocity {
    /// Velocity of the centre of mass (m/s).
    pub linear: Vector,
    /// Angular velocity (rad/s).
    pub angular: Vector,
}

/// Mass and principal moments of inertia of a free body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: Real,
    /// Principal moments of inertia about the centre of mass (kg m^2), along the shape's axes.
    pub principal: Vector,
}

/// Marks a support: a body of infinite mass that moves only as prescribed by its [`Velocity`]
/// (zero for a fixed board), and that may be removed during a run (the box's gate).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Support {
    /// Simulated time (s) at which the support is deleted, if any.
    pub removed_at: Option<Real>,
}

/// A name given in the scenario (supports are named: "slope", "gate", ...).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Name(pub String);

/// Index of the body's shape in the simulation's shape table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShapeRef(pub u32);

/// Index of the body's material in the simulation's material table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Material(pub u16);

/// One active sub-contact between bodies `body_i` and `body_j`, as of the last synchronisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubContact {
    /// First body (the normal points towards it).
    pub body_i: hecs::Entity,
    /// Second body.
    pub body_j: hecs::Entity,
    /// Which features touch: with the two bodies, the sub-contact's identity.
    pub candidate: Candidate,
    /// Contact point, world frame (m).
    pub point: Vector,
    /// Unit normal, from `body_j` towards `body_i`.
    pub normal: Vector,
    /// Overlap of the swept spheres (m).
    pub overlap: Real,
    /// Normal force magnitude (N), >= 0.
    pub normal_force: Real,
    /// Tangential force on `body_i` (N), in the tangent plane.
    pub tangential_force: Vector,
}

/// Net contact force and torque on a body at the last step (gravity excluded). Part of the state:
/// velocity-Verlet starts each step with these, so a restart needs them.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactForce {
    /// Sum of the contact forces (N).
    pub force: Vector,
    /// Sum of their moments about the centre of mass (N m).
    pub torque: Vector,
}
