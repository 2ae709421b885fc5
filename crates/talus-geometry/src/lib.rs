//! Geometry of sphero-polyhedra, knowing nothing of the ECS or of contact laws.
//!
//! A sphero-polyhedron is the Minkowski sum of a polyhedral *core* (vertices, edges, convex planar
//! faces) with a sphere of radius `r`. Its contacts with another one are found by four elementary
//! tests between the swept spheres of features ([`contact`]): vertex-vertex, vertex-edge,
//! edge-edge and vertex-face. Every length is in metres.

pub mod contact;
pub mod edges;
pub mod hull;
pub mod listing;
pub mod mass;
pub mod math;
pub mod mesh;
pub mod posed;
pub mod separation;
pub mod shape;
pub mod solid;
pub mod terrain;

pub use contact::{Candidate, CandidateScratch, Listed, SubContactGeometry, SubContactKind};
pub use hull::{convex_hull, HullError};
pub use mass::MassProperties;
pub use math::{Real, Rotation, Vector};
pub use mesh::{mesh_block, MeshError};
pub use posed::PosedShape;
pub use shape::{ShapeError, SpheroPolyhedron};
pub use terrain::{Terrain, TerrainError, TerrainIndex, TerrainScratch};
