//! The scenario file, as written by the user (RON). Every length in m, time in s, mass in kg,
//! angle in degrees where the field name says so.

use serde::Deserialize;
use std::collections::BTreeMap;

/// A 3-vector written `(x, y, z)`.
pub type Vec3 = [f64; 3];

/// A whole scenario.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in reports.
    pub name: String,
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Time step (s); refused above the critical step.
    pub dt: f64,
    /// Simulated time to run (s).
    pub duration: f64,
    /// Simulated time between two outputs (s).
    pub output_interval: f64,
    /// Gravitational acceleration (m/s^2).
    #[serde(default = "default_gravity")]
    pub gravity: Vec3,
    /// Level-1 Verlet margin (m): body pairs closer than this (bounding spheres) are listed.
    #[serde(default = "default_pair_margin")]
    pub pair_margin: f64,
    /// Level-2 Verlet margin (m): feature pairs closer than the radii plus this are candidates.
    #[serde(default = "default_subcontact_margin")]
    pub subcontact_margin: f64,
    /// Stop when the kinetic energy falls below `kinetic_energy` (J) after `after_s` (s).
    #[serde(default)]
    pub stop_at_rest: Option<RestCriterion>,
    /// Materials, by name.
    pub materials: Vec<MaterialDef>,
    /// Shapes, by name.
    pub shapes: BTreeMap<String, ShapeDef>,
    /// Fixed or driven bodies.
    #[serde(default)]
    pub supports: Vec<SupportDef>,
    /// Free bodies: explicit, or placed by a generator.
    #[serde(default)]
    pub bodies: Vec<BodiesDef>,
    /// Contact law per pair of materials.
    pub contacts: Vec<ContactDef>,
    /// Observers attached to the run.
    #[serde(default)]
    pub observers: Vec<ObserverDef>,
    /// How the packing is prepared before the run (a pour), if it is.
    #[serde(default)]
    pub preparation: Option<Preparation>,
    /// Slope angle of the device (deg), for the report: its ground is `Y = -X tan(slope)` for
    /// `X < 0` and `Y = 0` beyond (the hinge at the origin). With a `tilt`, the report uses
    /// `slope_deg - tilt.degrees`.
    #[serde(default)]
    pub slope_deg: Option<f64>,
    /// Top point `(X, Y)` (m) of the Fahrboeschung angle phi_ap, for the report (turned with the
    /// `tilt`).
    #[serde(default)]
    pub top_point: Option<[f64; 2]>,
    /// A rotation of the device about a hinge line parallel to Z: how a sweep changes the slope
    /// angle without rewriting the geometry.
    #[serde(default)]
    pub tilt: Option<Tilt>,
    /// Write `checkpoint.json` in the run folder every this much simulated time (s).
    #[serde(default)]
    pub checkpoint_interval: Option<f64>,
    /// The run's watchdog (docs/robustness.md); its defaults without this section.
    #[serde(default)]
    pub watchdog: Option<WatchdogDef>,
    /// The assumptions the scenario makes where its reference is silent, one sentence each;
    /// copied into the run folder's `assumptions.md` and the report.
    #[serde(default)]
    pub assumptions: Vec<String>,
}

/// The preparation of a packing: the same bodies and supports (held still, removal times
/// ignored: a gate stays closed), run with these contact laws until at rest; its final state is saved as
/// `prepared.json` in the run folder and the run proper starts from it, at t = 0 with an empty
/// dissipation ledger.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preparation {
    /// Longest preparation (s).
    pub duration: f64,
    /// Stop earlier when at rest.
    #[serde(default)]
    pub stop_at_rest: Option<RestCriterion>,
    /// Laws used while preparing, per material pair; pairs not listed keep the run's law.
    #[serde(default)]
    pub contacts: Vec<ContactDef>,
    /// Gravity while preparing (m/s^2), if not the run's: a pour "with the box flat" (gravity
    /// normal to the box floor) settles to a level fill on a slope, as a box filled before
    /// being tilted would.
    #[serde(default)]
    pub gravity: Option<Vec3>,
    /// Supports shaken while preparing (a vibrated box compacting its fill), if any.
    #[serde(default)]
    pub vibration: Option<crate::pour::Vibration>,
}

fn default_gravity() -> Vec3 {
    [0.0, -9.81, 0.0]
}
fn default_pair_margin() -> f64 {
    5e-3
}
fn default_subcontact_margin() -> f64 {
    5e-4
}

/// A rotation by `degrees` (counterclockwise seen from +Z, so that a positive tilt flattens a
/// slope descending towards +X) about the line parallel to Z through `(hinge.0, hinge.1)`,
/// applied to every support not named in `fixed`, to every free body (position, orientation,
/// velocities) and to the preparation's gravity. The run's gravity is not turned.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tilt {
    /// `(X, Y)` of the hinge line (m).
    pub hinge: [f64; 2],
    /// Rotation angle (deg).
    pub degrees: f64,
    /// Supports that stay as they are (the horizontal board).
    #[serde(default)]
    pub fixed: Vec<String>,
}

/// The watchdog's settings; every field has a default (docs/robustness.md).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WatchdogDef {
    /// `Stop` (default): a failed check stops the run with its diagnostic; `Warn`: it is
    /// printed once and the run goes on.
    #[serde(default)]
    pub action: WatchdogAction,
    /// What a failed overlap check does (default: as `action`): `Warn` for a law that crushes
    /// a contact at times, the run's `summary.json` then tells how deep and how long
    /// (`deepest_overlap`).
    #[serde(default)]
    pub overlap_action: Option<WatchdogAction>,
    /// Largest overlap of two bodies as a fraction of the sum of their sweeping radii, the
    /// overlap at which their cores touch (default 0.98).
    #[serde(default)]
    pub overlap_fraction: Option<f64>,
    /// Largest energy balance error as a fraction of the energy released (default 0.1).
    #[serde(default)]
    pub energy_error: Option<f64>,
    /// The box `(min corner, max corner)` (m) free bodies must stay in (default: the box of
    /// the bodies and supports at the start widened by ten times its diagonal, at least 10 m).
    #[serde(default)]
    pub domain: Option<(Vec3, Vec3)>,
}

/// What a failed watchdog check does.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
pub enum WatchdogAction {
    /// Stop the run.
    #[default]
    Stop,
    /// Warn once per check and go on.
    Warn,
}

/// When a run counts as finished before its duration: the mass is at rest.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestCriterion {
    /// Total kinetic energy below which the mass is at rest (J).
    pub kinetic_energy: f64,
    /// Not before this simulated time (s).
    #[serde(default)]
    pub after_s: f64,
}

/// A material.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDef {
    /// Name used by bodies, supports and contacts.
    pub name: String,
    /// Density (kg/m^3); needed for materials of free bodies.
    #[serde(default)]
    pub density: Option<f64>,
}

/// A shape.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeDef {
    /// A box of outer size `size` (m) with rounded edges of `radius` (m).
    RoundedBox { size: Vec3, radius: f64 },
    /// A sphere of `radius` (m).
    Sphere { radius: f64 },
    /// A flat rectangular board, `length` along local x and `width` along local z (m), its outer
    /// side towards local +y, swept by `radius` (m).
    Board {
        length: f64,
        width: f64,
        radius: f64,
    },
    /// A general sphero-polyhedron: core vertices (m), convex faces (vertex indices,
    /// counter-clockwise seen from outside), sweeping radius (m).
    Polyhedron {
        vertices: Vec<Vec3>,
        faces: Vec<Vec<u32>>,
        #[serde(default)]
        edges: Vec<[u32; 2]>,
        radius: f64,
    },
    /// The convex hull of `points` (m, at least 4, not coplanar, none repeated), its coplanar
    /// facets merged into one face each, swept by `radius` (m).
    ConvexHull { points: Vec<Vec3>, radius: f64 },
    /// A block read from an OBJ or STL `file` (path relative to the scenario file, coordinates
    /// in m), swept by `radius` (m): the convex hull of its vertices with `hull: true`, else the
    /// mesh itself, which must be closed and convex.
    Mesh {
        file: String,
        radius: f64,
        #[serde(default)]
        hull: bool,
    },
    /// A terrain support (docs/geometry.md, "Terrain"): the triangles of an OBJ or STL `file`
    /// (relative to the scenario file, m; polygons cut into fans), counter-clockwise seen from
    /// the side bodies touch, swept by `radius` (m); edges folding by less than `smooth_deg`
    /// (deg, default 10) are smooth.
    TriangleMesh {
        file: String,
        radius: f64,
        #[serde(default)]
        smooth_deg: Option<f64>,
    },
    /// A terrain support from an ESRI ASCII grid `file` (elevations in m, placed as a board: x
    /// east, y up, z south), swept by `radius` (m); `smooth_deg` as for a triangle mesh.
    ElevationRaster {
        file: String,
        radius: f64,
        #[serde(default)]
        smooth_deg: Option<f64>,
    },
    /// A terrain support generated as a raster: a `length` x `width` board (m, along local x
    /// and z) of square cells of `cell` (m) whose elevation along local y is `amplitude` (m)
    /// times the sine of 2 pi x / `wavelength` (m; z with `along: Z`), swept by `radius` (m).
    UndulatedRaster {
        length: f64,
        width: f64,
        cell: f64,
        amplitude: f64,
        wavelength: f64,
        #[serde(default)]
        along: UndulationAxis,
        radius: f64,
        #[serde(default)]
        smooth_deg: Option<f64>,
    },
}

/// The local axis along which a generated raster's elevation varies.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub enum UndulationAxis {
    /// Along local x (the length: down a slope placed as a board).
    #[default]
    X,
    /// Along local z (the width: across the flow).
    Z,
}

/// An orientation.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Orientation {
    /// No rotation.
    #[default]
    Identity,
    /// A rotation of `degrees` about `axis` (need not be unit).
    AxisAngle { axis: Vec3, degrees: f64 },
    /// A unit quaternion `w + i x + j y + k z` (normalised on reading).
    Quaternion { w: f64, i: f64, j: f64, k: f64 },
    /// The rotations of the list applied one after the other, the first one first.
    Sequence(Vec<Orientation>),
}

/// A support: a body of infinite mass, fixed or moving at a constant velocity. A preparation
/// (the pour) keeps every support still; the run moves it from its t = 0 (a gate lifted at a
/// finite speed: its velocity, and a `removed_at` once it is clear).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportDef {
    /// Name (for removal and reports).
    pub name: String,
    /// Shape name.
    pub shape: String,
    /// Material name.
    pub material: String,
    /// Position of the shape's origin (m).
    pub position: Vec3,
    /// Orientation of the shape.
    #[serde(default)]
    pub orientation: Orientation,
    /// Prescribed velocity (m/s).
    #[serde(default)]
    pub velocity: Vec3,
    /// Prescribed angular velocity (rad/s).
    #[serde(default)]
    pub angular_velocity: Vec3,
    /// Simulated time (s) at which it is removed (the gate of a box).
    #[serde(default)]
    pub removed_at: Option<f64>,
}

/// Free bodies.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BodiesDef {
    /// One body.
    Body {
        shape: String,
        material: String,
        /// Centre of mass (m).
        position: Vec3,
        #[serde(default)]
        orientation: Orientation,
        /// (m/s)
        #[serde(default)]
        velocity: Vec3,
        /// (rad/s), world frame.
        #[serde(default)]
        angular_velocity: Vec3,
    },
    /// Bodies on a lattice: site `(a, b, c)` is at `origin + frame (a dx, b dy, c dz)`, filled
    /// layer by layer along `b`; each body turned by `frame * random * orientation`.
    Lattice {
        shape: String,
        material: String,
        /// Centre of the first site (m).
        origin: Vec3,
        /// Site spacing along the lattice axes (m).
        spacing: Vec3,
        /// Number of sites along each axis.
        counts: [u32; 3],
        /// Stop after this many bodies (default: all sites).
        #[serde(default)]
        limit: Option<u32>,
        /// Orientation of the lattice axes in the world.
        #[serde(default)]
        frame: Orientation,
        /// Orientation of every body before the random part, in the lattice frame.
        #[serde(default)]
        orientation: Orientation,
        /// Random orientations from this seed (uniform over all rotations, unless
        /// `max_tilt_deg` is given); `None` keeps every body at `orientation`.
        #[serde(default)]
        random_orientation_seed: Option<u64>,
        /// With a seed: a uniformly random turn about the lattice's second axis (the vertical of
        /// a pour), then a tilt about a random perpendicular axis by at most this angle (deg).
        #[serde(default)]
        max_tilt_deg: Option<f64>,
        /// With a seed and `max_tilt_deg`: the turn about the second axis drawn uniformly in
        /// [-max_yaw_deg, max_yaw_deg] (deg) instead of a full turn (bricks laid in rows, each
        /// slightly askew).
        #[serde(default)]
        max_yaw_deg: Option<f64>,
        /// Shift every other layer (odd `b`) by half a spacing along the first and third axes,
        /// so that a poured layer lands across the joints of the one below instead of stacking
        /// into columns.
        #[serde(default)]
        stagger: bool,
        /// Initial velocity of every body (m/s).
        #[serde(default)]
        velocity: Vec3,
    },
    /// `count` bodies at random positions and orientations (uniform over all rotations) inside
    /// a box-shaped `region`, none overlapping another (random sequential placement, each
    /// candidate tested exactly against its neighbours): bricks dropped at random into a box.
    Random {
        shape: String,
        material: String,
        /// Number of bodies.
        count: u32,
        /// Where they are placed: each body lies wholly inside.
        region: crate::pour::Region,
        /// Seed of the positions and orientations.
        seed: u64,
        /// Candidates drawn for one body before the placement gives up (default 10 000).
        #[serde(default)]
        max_attempts: Option<u32>,
        /// Initial velocity of every body (m/s).
        #[serde(default)]
        velocity: Vec3,
    },
    /// Blocks whose shapes and sizes are drawn from laws (crate::family, docs/geometry.md).
    Family(crate::family::FamilyDef),
}

/// The contact law of one pair of materials: a registered law (a named composition of parts),
/// `law: "bilinear"`, or parts composed here, `model: (normal: "bilinear", tangential:
/// "coulomb-spring", rolling: "constant-torque")`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactDef {
    /// The two materials (in either order).
    pub materials: (String, String),
    /// Registered law name (`talus plugins` lists them); either this or `model`.
    #[serde(default)]
    pub law: Option<String>,
    /// The parts of the model, by registered name; either this or `law`.
    #[serde(default)]
    pub model: Option<ModelDef>,
    /// The parameters of the law or of all the model's parts, `(name: value, ...)`, SI units:
    /// a name declared by several parts with the same meaning feeds them all; one they declare
    /// with different meanings goes inside its part's slot, `rolling: (mu: 0.1)`.
    pub params: ron::Value,
    /// Share the stiffness among the active points of a body pair (divide by their number)
    /// instead of the paper's full stiffness at every point.
    #[serde(default)]
    pub share_stiffness: bool,
}

/// The parts of a contact model, by registered name (`talus plugins` lists them).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelDef {
    /// Normal part.
    pub normal: String,
    /// Tangential part.
    pub tangential: String,
    /// Rolling part, if any.
    #[serde(default)]
    pub rolling: Option<String>,
    /// Twisting part, if any (none is registered yet).
    #[serde(default)]
    pub twisting: Option<String>,
}

impl ContactDef {
    /// The model this entry names, with the name it is reported under (the law's, or the parts
    /// joined by `+`); an error unless exactly one of `law` and `model` is given, or for an
    /// unknown law or part. `law` may also name parts joined by `+` (`hertz+mindlin`), as
    /// `talus calibrate` writes a composition.
    pub fn spec(&self) -> Result<(String, talus_core::model::ModelSpec), String> {
        match (&self.law, &self.model) {
            (Some(l), None) => Ok((l.clone(), talus_core::model::ModelSpec::named(l)?)),
            (None, Some(m)) => {
                let spec = talus_core::model::ModelSpec {
                    normal: m.normal.clone(),
                    tangential: m.tangential.clone(),
                    rolling: m.rolling.clone(),
                    twisting: m.twisting.clone(),
                };
                Ok((spec.name(), spec))
            }
            (Some(_), Some(_)) => Err("give either `law` or `model`, not both".into()),
            (None, None) => Err("a contact needs `law: \"name\"` or `model: (normal: ..., \
                                 tangential: ...)`"
                .into()),
        }
    }
}

/// An observer with its parameters.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverDef {
    /// Registered observer name.
    pub name: String,
    /// Its parameters, `(name: value, ...)`.
    #[serde(default)]
    pub params: Option<ron::Value>,
}
