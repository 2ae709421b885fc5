//! The full state of a simulation, for checkpoints and restarts, and for handing a packing to
//! another DEM code.
//!
//! A [`Snapshot`] holds every body and support in the solver's order (its [`BodyId`] where it
//! differs from its index in the list, shape, material, position,
//! orientation quaternion, velocity, angular velocity, mass and principal inertia, last contact
//! force and torque), the shapes themselves, every active sub-contact with its history, the
//! dissipation ledger, the time and the step count. Laws, observers and solver settings are not
//! in it: they come from the scenario, so that variants of a model restart from one packing.
//! A run continued from a snapshot is bit-identical to the uninterrupted run, because taking the
//! snapshot also makes the running simulation list its contacts anew, as the restarted one does.

use crate::components::*;
use crate::energy::EnergyLedger;
use crate::law::ContactState;
use crate::simulation::Simulation;
use crate::{Real, Rotation, Vector};
use serde::{Deserialize, Serialize};
use talus_geometry::{Candidate, SpheroPolyhedron, SubContactKind};

/// The format name written in every snapshot.
pub const FORMAT: &str = "talus-checkpoint";
/// The format version written in every snapshot.
pub const VERSION: u32 = 1;

/// A shape: core vertices (m, principal frame for free bodies), convex faces (vertex indices,
/// counter-clockwise seen from outside), extra edges bounding no face, sweeping radius (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeRecord {
    /// Core vertices (m).
    pub vertices: Vec<[Real; 3]>,
    /// Faces as vertex indices.
    pub faces: Vec<Vec<u32>>,
    /// Edges that bound no face.
    #[serde(default)]
    pub free_edges: Vec<[u32; 2]>,
    /// Sweeping radius (m).
    pub radius: Real,
    /// For a terrain support, the smooth angle (rad) its triangles were built with (see
    /// [`talus_geometry::terrain`]); its faces are then its triangles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain_smooth_angle: Option<Real>,
}

/// A shape rebuilt from its record: a block or board, or a terrain with its index.
pub enum BuiltShape {
    /// Any shape but a terrain.
    Plain(SpheroPolyhedron),
    /// A terrain.
    Terrain(talus_geometry::Terrain),
}

impl BuiltShape {
    /// The shape itself.
    pub fn shape(&self) -> &SpheroPolyhedron {
        match self {
            BuiltShape::Plain(s) => s,
            BuiltShape::Terrain(t) => &t.shape,
        }
    }
}

/// One body or support.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyRecord {
    /// Its [`BodyId`]; absent where it equals the record's index in `bodies` (a run that removed
    /// nothing yet: ids are given in spawn order, which is the solver's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u32>,
    /// Support name, `None` for a free body.
    pub support: Option<String>,
    /// Removal time of a support (s).
    #[serde(default)]
    pub removed_at: Option<Real>,
    /// Index in `shapes`.
    pub shape: u32,
    /// Index in `materials`.
    pub material: u16,
    /// Centre of mass (m); for a support, its shape's origin.
    pub position: [Real; 3],
    /// Orientation quaternion `[w, i, j, k]` from the shape's frame to the world.
    pub orientation: [Real; 4],
    /// Velocity (m/s).
    pub velocity: [Real; 3],
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: [Real; 3],
    /// Mass (kg) of a free body.
    #[serde(default)]
    pub mass: Option<Real>,
    /// Principal moments of inertia (kg m^2) along the shape's axes, for a free body.
    #[serde(default)]
    pub inertia: Option<[Real; 3]>,
    /// Net contact force (N) and torque (N m) at the last step.
    pub force: [Real; 3],
    /// See `force`.
    pub torque: [Real; 3],
}

/// One active sub-contact and its history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// Index of body `i` in `bodies` (`i < j`).
    pub i: u32,
    /// Index of body `j`.
    pub j: u32,
    /// Which features touch.
    pub kind: SubContactKind,
    /// Feature of `i`.
    pub feature_i: u32,
    /// Feature of `j`.
    pub feature_j: u32,
    /// Contact point (m).
    pub point: [Real; 3],
    /// History (overlap, normal, forces, law slots, stored energies).
    pub state: ContactState,
}

/// The full state of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// Simulated time (s).
    pub time: Real,
    /// Steps done.
    pub steps: u64,
    /// Time step (s) of the run that wrote it.
    pub dt: Real,
    /// Time (s) and step count from which that run counted its time (`time = origin.0 +
    /// (steps - origin.1) dt`): a restart at the same dt counts from there, so that its times
    /// are the uninterrupted run's to the last bit. Absent in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<(Real, u64)>,
    /// Material names; bodies refer to them by index.
    pub materials: Vec<String>,
    /// Shapes; bodies refer to them by index.
    pub shapes: Vec<ShapeRecord>,
    /// Bodies and supports, in the solver's order.
    pub bodies: Vec<BodyRecord>,
    /// Active sub-contacts.
    pub contacts: Vec<ContactRecord>,
    /// Cumulative dissipation.
    pub ledger: EnergyLedger,
    /// Where the run that wrote this checkpoint started, for a resume into its folder; absent
    /// in prepared packings and in files from other tools.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunRecord>,
    /// What each observer of the run keeps to resume its outputs ([`crate::Observer::save`]),
    /// by the observer's name in the scenario.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub observers: std::collections::BTreeMap<String, serde_json::Value>,
}

/// The start of the run a checkpoint was taken in: what a resume needs to continue its outputs
/// and its summary as the uninterrupted run would.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Simulated time at which the run started (s); it ends at this plus the scenario's
    /// duration.
    pub start_time: Real,
    /// Step count at the start.
    pub start_steps: u64,
    /// Total energy (potential + kinetic + stored + dissipated) at the start (J): the reference
    /// of the balance error.
    pub initial_total: Real,
    /// Potential energy at the start (J).
    pub initial_potential: Real,
    /// Largest |balance error| so far (J).
    pub worst_balance: Real,
    /// Largest energy drop so far (J): released potential or dissipated energy.
    pub energy_drop: Real,
    /// The deepest overlaps so far (absent from checkpoints written before it was kept).
    #[serde(default)]
    pub overlaps: crate::watchdog::OverlapRecord,
}

fn a3(v: &Vector) -> [Real; 3] {
    [v.x, v.y, v.z]
}
fn v3(a: &[Real; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

impl ShapeRecord {
    /// The record of a shape.
    pub fn of(s: &SpheroPolyhedron, terrain: Option<&talus_geometry::TerrainIndex>) -> Self {
        ShapeRecord {
            terrain_smooth_angle: terrain.map(|t| t.smooth_angle()),
            vertices: s.vertices().iter().map(a3).collect(),
            faces: (0..s.face_count()).map(|f| s.face(f).to_vec()).collect(),
            free_edges: (0..s.edges().len())
                .filter(|&e| s.edge_faces(e)[0] == talus_geometry::shape::NONE)
                .map(|e| s.edges()[e])
                .collect(),
            radius: s.radius(),
        }
    }

    /// The shape of a record.
    pub fn shape(&self) -> Result<SpheroPolyhedron, String> {
        SpheroPolyhedron::new(
            self.vertices.iter().map(v3).collect(),
            &self.faces,
            &self.free_edges,
            self.radius,
        )
        .map_err(|e| e.to_string())
    }

    /// The shape of a record, a terrain rebuilt with its index where the record is one.
    pub fn build(&self) -> Result<BuiltShape, String> {
        let Some(angle) = self.terrain_smooth_angle else {
            return self.shape().map(BuiltShape::Plain);
        };
        let triangles = (self.faces.iter().enumerate())
            .map(|(k, f)| {
                <[u32; 3]>::try_from(f.as_slice())
                    .map_err(|_| format!("terrain face {k} has {} corners, not 3", f.len()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let vertices = self.vertices.iter().map(v3).collect();
        talus_geometry::Terrain::new(vertices, &triangles, self.radius, angle)
            .map(BuiltShape::Terrain)
            .map_err(|e| e.to_string())
    }
}

impl Simulation {
    /// The full state now. The contact lists are marked for a fresh listing at the next step, as
    /// a restart from this snapshot does, so that both continue identically.
    pub fn snapshot(&mut self) -> Snapshot {
        let shapes = (0..self.shape_count())
            .map(|k| {
                let s = ShapeRef(k as u32);
                ShapeRecord::of(self.shape(s), self.terrain(s))
            })
            .collect();
        self.solver_mut().invalidate_lists();
        let s = self.solver();
        let world = self.world();
        let bodies = s
            .order()
            .iter()
            .zip(s.bodies())
            .zip(s.ids())
            .enumerate()
            .map(|(k, ((&e, b), id))| {
                let kind = b.kind_in(s.kinds());
                let support = world.get::<&Support>(e).ok().map(|sp| sp.removed_at);
                let name = world.get::<&Name>(e).ok().map(|n| n.0.clone());
                let q = b.rot.quaternion();
                BodyRecord {
                    id: (id.0 as usize != k).then_some(id.0),
                    support: support.map(|_| name.unwrap_or_default()),
                    removed_at: support.flatten(),
                    shape: b.shape,
                    material: kind.material,
                    position: a3(&b.pos),
                    orientation: [q.w, q.i, q.j, q.k],
                    velocity: a3(&b.vel),
                    angular_velocity: a3(&b.angvel),
                    mass: (!kind.support).then_some(kind.mass),
                    inertia: world.get::<&Inertia>(e).ok().map(|i| a3(&i.principal)),
                    force: a3(&b.force),
                    torque: a3(&b.torque),
                }
            })
            .collect();
        let contacts = s
            .table()
            .pairs_slots()
            .flat_map(|(p, slots)| {
                slots
                    .iter()
                    .filter(|x| x.active())
                    .map(move |x| ContactRecord {
                        i: p.i,
                        j: p.j,
                        kind: x.cand().kind,
                        feature_i: x.cand().feature_i,
                        feature_j: x.cand().feature_j,
                        point: a3(&x.point),
                        state: x.state,
                    })
            })
            .collect();
        Snapshot {
            format: FORMAT.into(),
            version: VERSION,
            time: self.time(),
            steps: self.steps(),
            dt: self.settings().dt,
            origin: Some((self.solver().time_origin, self.solver().step_origin)),
            materials: self.materials().to_vec(),
            shapes,
            bodies,
            contacts,
            ledger: self.ledger().clone(),
            run: None,
            observers: Default::default(),
        }
    }

    /// Replaces every body, support and sub-contact by those of `snap`, with its time, step count
    /// and ledger. The materials must be the scenario's, in the same order; laws, observers and
    /// settings stay the scenario's.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), String> {
        if snap.format != FORMAT || snap.version != VERSION {
            return Err(format!(
                "not a {FORMAT} version {VERSION} file (found {} {})",
                snap.format, snap.version
            ));
        }
        crate::snapcheck::check_snapshot(snap)?;
        crate::snapcheck::check_against(snap, self)?;
        let ids: Vec<BodyId> = (snap.bodies.iter().enumerate())
            .map(|(k, b)| BodyId(b.id.unwrap_or(k as u32)))
            .collect();
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("body id {} is given to two bodies", w[0]));
        }
        let shapes = (snap.shapes.iter().enumerate())
            .map(|(k, s)| s.build().map_err(|e| format!("shapes[{k}]: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        let shape_of = |b: u32| shapes[snap.bodies[b as usize].shape as usize].shape();
        for c in &snap.contacts {
            if c.i >= c.j || c.j >= snap.bodies.len() as u32 {
                return Err(format!(
                    "contact ({}, {}) does not name two bodies in order",
                    c.i, c.j
                ));
            }
            let cand = Candidate {
                kind: c.kind,
                feature_i: c.feature_i,
                feature_j: c.feature_j,
            };
            if !crate::solver::candidate_fits(&cand, shape_of(c.i), shape_of(c.j)) {
                return Err(format!(
                    "contact ({}, {}) names a feature its bodies do not have: {:?} {} / {}",
                    c.i, c.j, c.kind, c.feature_i, c.feature_j
                ));
            }
        }
        // Clear the world: bodies, supports, sub-contact mirrors.
        let all: Vec<hecs::Entity> = self.world().iter().map(|e| e.entity()).collect();
        for e in all {
            self.remove(e);
        }
        self.relayout();
        self.fresh_world();
        let free = snap.bodies.iter().filter(|b| b.support.is_none()).count();
        self.reserve_bodies(free as u32);
        // The checkpoint's shapes replace the table: kept beside them, the scenario's would be
        // written again into every later checkpoint, which would grow with each restart.
        self.clear_shapes();
        let base = self.shape_count() as u32;
        for shape in shapes {
            match shape {
                BuiltShape::Plain(s) => self.add_shape(s),
                BuiltShape::Terrain(t) => self.add_terrain(t),
            };
        }
        for (b, &id) in snap.bodies.iter().zip(&ids) {
            let q = nalgebra::Quaternion::new(
                b.orientation[0],
                b.orientation[1],
                b.orientation[2],
                b.orientation[3],
            );
            // A unit quaternion is taken as written: renormalising would change its last bits and
            // the continuation would no longer be bit-identical.
            let orientation = if (q.norm() - 1.0).abs() < 1e-12 {
                Rotation::new_unchecked(q)
            } else {
                Rotation::from_quaternion(q)
            };
            let pose = Pose {
                position: v3(&b.position),
                orientation,
            };
            let velocity = Velocity {
                linear: v3(&b.velocity),
                angular: v3(&b.angular_velocity),
            };
            let shape = ShapeRef(base + b.shape);
            let e = match (&b.support, b.mass, b.inertia) {
                (Some(name), _, _) => {
                    self.spawn_support_as(id, name, shape, b.material, pose, velocity, b.removed_at)
                }
                (None, Some(mass), Some(i)) => self.spawn_body_as(
                    id,
                    shape,
                    b.material,
                    pose,
                    velocity,
                    Inertia {
                        mass,
                        principal: v3(&i),
                    },
                ),
                _ => return Err("a free body needs a mass and an inertia".into()),
            };
            let _ = self.world_mut().insert_one(
                e,
                ContactForce {
                    force: v3(&b.force),
                    torque: v3(&b.torque),
                },
            );
        }
        self.relayout();
        let records: Vec<(u32, u32, Candidate, Vector, ContactState)> = snap
            .contacts
            .iter()
            .map(|c| {
                let cand = Candidate {
                    kind: c.kind,
                    feature_i: c.feature_i,
                    feature_j: c.feature_j,
                };
                (c.i, c.j, cand, v3(&c.point), c.state)
            })
            .collect();
        self.solver_mut().restore(snap, records);
        Ok(())
    }
}
