//! The simulated impact: one free block and its support in a `talus_core` simulation, started
//! from a given state and sampled at the frame times.

use serde::Serialize;
use std::collections::BTreeMap;
use talus_core::{Inertia, Pose, Real, Rotation, Simulation, SolverSettings, Vector, Velocity};
use talus_geometry::contact::{point_core_distance, segment_segment_distance};
use talus_geometry::posed::PosedBuffers;
use talus_geometry::{PosedShape, SpheroPolyhedron};

/// What the block hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SupportKind {
    /// A flat board.
    Board,
    /// A fixed block (a brick glued in place).
    Block,
}

/// The mechanics of one impact: the thrown block, its tracked points and its support.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The block's shape in its principal frame (centre of mass at the origin, principal axes).
    pub shape: SpheroPolyhedron,
    /// Its mass (kg) and principal moments of inertia (kg m^2).
    pub inertia: Inertia,
    /// Centre of mass in the shape's own frame (m) (zero for a brick).
    pub centre_of_mass: Vector,
    /// Rotation from the principal frame to the shape's own frame (identity for a brick).
    pub principal_frame: Rotation,
    /// The support's shape, in its own frame.
    pub support_shape: SpheroPolyhedron,
    /// The support's pose in the support's (and the measurements') frame.
    pub support_pose: Pose,
    /// Board or fixed block.
    pub support: SupportKind,
    /// Material names of the block and of the support: the pair whose law is calibrated.
    pub materials: (String, String),
    /// Gravity (m/s^2).
    pub gravity: Vector,
    /// The tracked points in the principal frame (m), in the order of the RON file's `points`.
    pub markers: Vec<Vector>,
    /// Their ids in the CSV.
    pub marker_ids: Vec<u32>,
}

/// State of the free block: pose and velocity of its principal frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Centre of mass (m).
    pub position: Vector,
    /// Rotation from the principal frame to the world.
    pub orientation: Rotation,
    /// Velocity of the centre of mass (m/s).
    pub velocity: Vector,
    /// Angular velocity (rad/s), world frame.
    pub angular_velocity: Vector,
}

impl State {
    /// The pose part.
    pub fn pose(&self) -> Pose {
        Pose {
            position: self.position,
            orientation: self.orientation,
        }
    }
}

/// A contact law by registry name with its parameter values (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawChoice {
    /// Registered name (`bilinear` is the paper's).
    pub name: String,
    /// Parameter values by name, SI units as the law declares them.
    pub params: BTreeMap<String, Real>,
}

/// Largest time step of the impact simulations (s), as in the paper's scenarios.
pub const MAX_DT: Real = 1e-5;

/// The time step is at most the critical step over this: the resolution of the paper's
/// scenarios (dt = 1e-5 s against a critical step of 7.1e-5 s for a brick at kn = 1e5 N/m), kept
/// for stiffer laws so that the error surface along kn is not an artefact of the time step.
pub const CRITICAL_FRACTION: Real = 7.0;

impl Setup {
    /// World positions (m) of the tracked points for the block at `pose`.
    pub fn marker_positions(&self, pose: &Pose) -> Vec<Vector> {
        self.markers
            .iter()
            .map(|m| pose.position + pose.orientation * m)
            .collect()
    }

    /// Gap (m) between the block at `pose` and the support: the distance between their cores
    /// minus both radii, negative when the swept shapes overlap (bounded below by minus the sum
    /// of the radii when the cores cross).
    pub fn gap(&self, pose: &Pose) -> Real {
        let a = PosedBuffers::new(&self.shape, pose.position, pose.orientation);
        let b = PosedBuffers::new(
            &self.support_shape,
            self.support_pose.position,
            self.support_pose.orientation,
        );
        let (a, b) = (a.view(&self.shape), b.view(&self.support_shape));
        core_distance(&a, &b) - self.shape.radius() - self.support_shape.radius()
    }

    /// Simulates the impact with `law` from `start` for `frames` frame periods of `period` (s),
    /// and returns the block's pose at each frame time, the start included (`frames + 1` poses).
    /// The time step is the largest below both [`MAX_DT`] and the critical step over
    /// [`CRITICAL_FRACTION`] that divides the period exactly.
    pub fn simulate(
        &self,
        law: &LawChoice,
        start: &State,
        period: Real,
        frames: usize,
    ) -> Result<Vec<Pose>, String> {
        let interval = period;
        let mut sub = (interval / MAX_DT).ceil().max(1.0) as u64;
        let mut sim = self.build(law, start, interval / sub as Real)?;
        if let Some(c) = sim.sim.critical_time_step() {
            if interval / sub as Real > c / CRITICAL_FRACTION {
                sub = (interval * CRITICAL_FRACTION / c).ceil() as u64;
                sim = self.build(law, start, interval / sub as Real)?;
            }
        }
        sim.sim.check_time_step().map_err(|e| e.to_string())?;
        let body = sim.body;
        let mut out = Vec::with_capacity(frames + 1);
        out.push(start.pose());
        for _ in 0..frames {
            sim.sim.advance(sub, &mut []);
            let pose = *sim
                .sim
                .world()
                .get::<&Pose>(body)
                .map_err(|e| format!("the block is gone: {e}"))?;
            if !pose.position.iter().all(|x| x.is_finite()) {
                return Err("the simulation diverged".into());
            }
            out.push(pose);
        }
        Ok(out)
    }

    /// The simulation of this impact with time step `dt` (s): the support, the block at `start`,
    /// the law between their materials, one thread.
    fn build(&self, law: &LawChoice, start: &State, dt: Real) -> Result<ImpactSim, String> {
        let settings = SolverSettings {
            dt,
            gravity: self.gravity,
            ..SolverSettings::default()
        };
        let (mb, ms) = &self.materials;
        let names = if mb == ms {
            vec![mb.clone()]
        } else {
            vec![mb.clone(), ms.clone()]
        };
        let (block_mat, support_mat) = (0u16, (names.len() - 1) as u16);
        let mut sim = Simulation::new(settings, names).map_err(|e| e.to_string())?;
        sim.set_threads(1).map_err(|e| e.to_string())?;
        let built = talus_core::law::build_law(&law.name, &law.params)?;
        sim.set_law(block_mat, support_mat, &law.name, built, false);
        let s = sim.add_shape(self.support_shape.clone());
        sim.spawn_support(
            "support",
            s,
            support_mat,
            self.support_pose,
            Velocity::default(),
            None,
        );
        let b = sim.add_shape(self.shape.clone());
        let body = sim.spawn_body(
            b,
            block_mat,
            start.pose(),
            Velocity {
                linear: start.velocity,
                angular: start.angular_velocity,
            },
            self.inertia,
        );
        Ok(ImpactSim { sim, body })
    }
}

/// A simulation with the entity of its one free body.
struct ImpactSim {
    sim: Simulation,
    body: hecs::Entity,
}

/// Distance (m) between the cores of two posed shapes (zero when they cross): for convex cores
/// the closest pair is a vertex of one against the other's core, or a pair of edges.
pub fn core_distance(a: &PosedShape, b: &PosedShape) -> Real {
    let mut d = Real::INFINITY;
    for v in a.vertices {
        d = d.min(point_core_distance(v, b));
    }
    for v in b.vertices {
        d = d.min(point_core_distance(v, a));
    }
    for [a0, a1] in a.shape.edges() {
        for [b0, b1] in b.shape.edges() {
            d = d.min(segment_segment_distance(
                &a.vertices[*a0 as usize],
                &a.vertices[*a1 as usize],
                &b.vertices[*b0 as usize],
                &b.vertices[*b1 as usize],
            ));
        }
    }
    d
}
