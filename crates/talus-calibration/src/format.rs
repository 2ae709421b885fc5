//! The impact-trajectory format: a RON file describing the impact and a CSV of tracked points.
//!
//! The RON file (see `docs/calibration.md`):
//!
//! ```ron
//! Impact(
//!     description: "brick on forex, camera pair A, take 12",
//!     trajectory: "take-12.csv",            // default: this file's name with .csv
//!     shape: RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),   // the default
//!     density: 1700.0,                      // kg/m^3, the default
//!     material: "clay",                     // the default
//!     points: [(id: 1, vertex: 0), (id: 2, vertex: 3), (id: 3, vertex: 5), (id: 4, vertex: 6)],
//!     support: Board(material: "forex"),    // or Brick(position: (..), orientation: ..)
//!     frame_rate: 1000.0,                   // frames per second
//! )
//! ```
//!
//! The CSV has one row per tracked point and frame, `time,point,x,y,z`: time in s (any origin),
//! the point id of the RON file, and the position in m in the support's frame. For a board that
//! frame has its origin on the board's surface and y along the board's outward normal; the
//! default gravity is (0, -9.81, 0) m/s^2 in it (a horizontal board). Lines starting with `#` are
//! comments; a point missing from a frame (tracking lost) is allowed.

use crate::model::{Setup, SupportKind};
use crate::CalibrationError;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use talus_core::{Inertia, Pose, Real, Rotation, Vector};
use talus_geometry::{MassProperties, SpheroPolyhedron};
pub use talus_scenario::make_shape;
use talus_scenario::make_shape_in;
use talus_scenario::schema::{Orientation, ShapeDef};

pub use crate::trajectory::{parse_trajectory, Frame, Observation};

/// A triple of numbers as written in RON, `(x, y, z)`.
pub type Vec3 = [f64; 3];

/// Outer size (m) of the paper's brick, 31 x 15 x 8 mm.
pub const BRICK_SIZE: Vec3 = [0.031, 0.015, 0.008];
/// Rounding radius (m) of the paper's brick.
pub const BRICK_RADIUS: f64 = 0.001;
/// Density (kg/m^3) of the paper's clay bricks.
pub const CLAY_DENSITY: f64 = 1700.0;

fn paper_brick() -> ShapeDef {
    ShapeDef::RoundedBox {
        size: BRICK_SIZE,
        radius: BRICK_RADIUS,
    }
}
fn clay_density() -> f64 {
    CLAY_DENSITY
}
fn clay() -> String {
    "clay".into()
}
fn forex() -> String {
    "forex".into()
}
fn default_gravity() -> Vec3 {
    [0.0, -9.81, 0.0]
}
fn board_radius() -> f64 {
    0.001
}
fn board_size() -> f64 {
    1.0
}

/// One impact file (RON): the thrown block, its tracked points, what it hits, the camera.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Impact")]
pub struct ImpactDef {
    /// Free text: how and where the impact was filmed (or made, for a synthetic one).
    #[serde(default)]
    pub description: String,
    /// The CSV of tracked points, relative to the RON file; default: the RON file's name with
    /// the extension `.csv`.
    #[serde(default)]
    pub trajectory: Option<String>,
    /// Shape of the thrown block, as in scenarios' `shapes` (default: the paper's brick,
    /// `RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001)`).
    #[serde(default = "paper_brick")]
    pub shape: ShapeDef,
    /// Density of the block (kg/m^3), default 1700.
    #[serde(default = "clay_density")]
    pub density: f64,
    /// Material name of the block, as in a scenario's `materials` (default `clay`).
    #[serde(default = "clay")]
    pub material: String,
    /// The tracked points: which vertex of the shape each point id of the CSV is.
    pub points: Vec<PointDef>,
    /// What the block hits.
    pub support: SupportDef,
    /// Frame rate of the camera (frames per second): the CSV's times are on its grid.
    pub frame_rate: f64,
    /// Gravity (m/s^2) in the support's frame, default (0, -9.81, 0).
    #[serde(default = "default_gravity")]
    pub gravity: Vec3,
}

/// A tracked point: a vertex of the block's shape, seen by the cameras.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDef {
    /// Its id in the CSV's `point` column.
    pub id: u32,
    /// Index of the core vertex in the shape (for a `RoundedBox`, vertex k has bit 0 for +x,
    /// bit 1 for +y and bit 2 for +z: 0 is the (-x, -y, -z) corner, 7 the (+x, +y, +z) one).
    pub vertex: u32,
    /// Offset of the tracked mark from that core vertex (m), in the shape's frame: a mark on the
    /// rounded corner of a brick of radius r is `r (sx, sy, sz) / sqrt(3)` away. Default zero.
    #[serde(default)]
    pub offset: Vec3,
}

/// What the block hits.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SupportDef {
    /// A flat board whose surface is the plane y = 0 of the support's frame, outward normal +y,
    /// centred on the origin.
    Board {
        /// Material name (default `forex`, the paper's plastic board).
        #[serde(default = "forex")]
        material: String,
        /// Rounding radius of the board (m), default 0.001; its core lies that far below y = 0.
        #[serde(default = "board_radius")]
        radius: f64,
        /// Extent along x (m), default 1.
        #[serde(default = "board_size")]
        length: f64,
        /// Extent along z (m), default 1.
        #[serde(default = "board_size")]
        width: f64,
    },
    /// A fixed block (a brick glued to the board), with its pose in the support's frame.
    Brick {
        /// Material name (default `clay`).
        #[serde(default = "clay")]
        material: String,
        /// Its shape (default: the same as the thrown block's).
        #[serde(default)]
        shape: Option<ShapeDef>,
        /// Position of the shape's origin (m), for a brick its centre.
        position: Vec3,
        /// Orientation of the shape.
        #[serde(default)]
        orientation: Orientation,
    },
}

/// An impact read from its RON and CSV files, checked.
#[derive(Clone, Debug)]
pub struct Impact {
    /// A short name: the RON file's stem.
    pub name: String,
    /// The RON file.
    pub ron_file: PathBuf,
    /// The CSV file.
    pub csv_file: PathBuf,
    /// What the RON file says.
    pub def: ImpactDef,
    /// The mechanical set-up built from it (shapes, inertia, support, tracked points).
    pub setup: Setup,
    /// Frame period (s), the inverse of the frame rate.
    pub period: Real,
    /// The frames, in time order.
    pub frames: Vec<Frame>,
}

/// Reads an impact. `path` is its RON file, or its CSV file with the RON file beside it (same
/// name, extension `.ron`).
pub fn load_impact(path: &Path) -> Result<Impact, CalibrationError> {
    let ron_file = if path.extension().is_some_and(|e| e == "csv") {
        path.with_extension("ron")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&ron_file).map_err(|e| {
        CalibrationError::file(&ron_file, format!("cannot read the impact file: {e}"))
    })?;
    let def = parse_impact_def(&text, &ron_file)?;
    let setup = setup_from_def(&def, &ron_file, &text)?;
    let csv_file = match &def.trajectory {
        Some(t) => ron_file.parent().unwrap_or(Path::new("")).join(t),
        None => ron_file.with_extension("csv"),
    };
    let csv = std::fs::read_to_string(&csv_file).map_err(|e| {
        let line = talus_scenario::locate(&text, &["trajectory"]).map(|p| p.0);
        CalibrationError {
            file: ron_file.clone(),
            line,
            message: format!("cannot read the trajectory {}: {e}", csv_file.display()),
        }
    })?;
    let frames = parse_trajectory(&csv, &csv_file, &setup, def.frame_rate, &ron_file, &text)?;
    let name = ron_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Impact {
        name,
        period: 1.0 / def.frame_rate,
        ron_file,
        csv_file,
        def,
        setup,
        frames,
    })
}

/// Parses the text of an impact's RON file (`file` is only used in errors).
/// A UTF-8 byte-order mark is skipped; a key given twice in one map or struct is refused.
pub fn parse_impact_def(text: &str, file: &Path) -> Result<ImpactDef, CalibrationError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let def = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str::<ImpactDef>(text)
        .map_err(|e| {
            CalibrationError::at(
                file,
                e.span.start.line,
                format!("col {}: {}", e.span.start.col, e.code),
            )
        })?;
    if let Some(d) = talus_scenario::ronkeys::find_duplicate_key(text) {
        return Err(CalibrationError::at(
            file,
            d.at.0,
            format!(
                "col {}: `{}` is given twice (first on line {}): each key once",
                d.at.1, d.key, d.first_line
            ),
        ));
    }
    Ok(def)
}

/// Line (1-based) where the needles occur one after the other, or the first line.
pub(crate) fn line_of(text: &str, needles: &[&str]) -> usize {
    talus_scenario::locate(text, needles).map_or(1, |p| p.0)
}

/// Builds the mechanical set-up of an impact, checking every value; errors name the RON line.
pub fn setup_from_def(def: &ImpactDef, file: &Path, text: &str) -> Result<Setup, CalibrationError> {
    let err = |needles: &[&str], m: String| CalibrationError::at(file, line_of(text, needles), m);
    if !(def.frame_rate > 0.0 && def.frame_rate.is_finite()) {
        return Err(err(
            &["frame_rate"],
            format!(
                "frame_rate must be > 0 frames per second, got {}",
                def.frame_rate
            ),
        ));
    }
    if !(def.density > 0.0 && def.density.is_finite()) {
        return Err(err(
            &["density"],
            format!("density must be > 0 kg/m^3, got {}", def.density),
        ));
    }
    if !def.gravity.iter().all(|g| g.is_finite()) {
        return Err(err(
            &["gravity"],
            format!(
                "gravity must be three finite numbers (m/s^2), got {:?}",
                def.gravity
            ),
        ));
    }
    if let Some(k) = def
        .points
        .iter()
        .position(|p| !p.offset.iter().all(|x| x.is_finite()))
    {
        return Err(err(
            &["points"],
            format!("points[{k}]: the offset must be three finite lengths (m)"),
        ));
    }
    // Mesh files are found beside the impact file, as a scenario's beside the scenario.
    let dir = file.parent().unwrap_or(Path::new(""));
    let shape =
        make_shape_in(&def.shape, dir).map_err(|m| err(&["shape"], format!("shape: {m}")))?;
    if !shape.is_solid() {
        return Err(err(
            &["shape"],
            "the thrown block must be a solid (a closed polyhedron or a sphere)".into(),
        ));
    }
    let nv = shape.vertices().len();
    if def.points.len() < 3 {
        return Err(err(
            &["points"],
            format!(
                "{} tracked points: at least 3 vertices are needed to fix the pose of the block",
                def.points.len()
            ),
        ));
    }
    let mp = MassProperties::integrate(&shape, def.density, 256);
    let to_principal = mp.principal_frame.inverse();
    let com = mp.centre_of_mass;
    let principal = shape.transformed(|v| to_principal * (v - com));
    let mut ids = Vec::new();
    let mut markers = Vec::new();
    for (k, p) in def.points.iter().enumerate() {
        let mut needles = vec!["points"];
        needles.extend(std::iter::repeat_n("vertex", k + 1));
        if p.vertex as usize >= nv {
            return Err(err(
                &needles,
                format!(
                    "points[{k}] (id {}): vertex {} is not a vertex of the shape, which has {nv} \
                     (0 to {})",
                    p.id,
                    p.vertex,
                    nv - 1
                ),
            ));
        }
        if ids.contains(&p.id) {
            return Err(err(
                &needles,
                format!("points[{k}]: point id {} is given twice", p.id),
            ));
        }
        ids.push(p.id);
        let local = shape.vertices()[p.vertex as usize] + v3(p.offset);
        markers.push(to_principal * (local - com));
    }
    let (support_shape, support_pose, support_material, kind) = match &def.support {
        SupportDef::Board {
            material,
            radius,
            length,
            width,
        } => {
            if !(*length > 0.0 && *width > 0.0 && length.is_finite() && width.is_finite()) {
                return Err(err(
                    &["support"],
                    format!(
                        "a board needs a positive length and width (m), got {length} x {width}"
                    ),
                ));
            }
            let s = SpheroPolyhedron::board(*length, *width, *radius)
                .map_err(|e| err(&["support"], format!("support: {e}")))?;
            let pose = Pose {
                position: Vector::new(0.0, -radius, 0.0),
                orientation: Rotation::identity(),
            };
            (s, pose, material.clone(), SupportKind::Board)
        }
        SupportDef::Brick {
            material,
            shape: s,
            position,
            orientation,
        } => {
            let s = match s {
                Some(d) => {
                    make_shape_in(d, dir).map_err(|m| err(&["support"], format!("support: {m}")))?
                }
                None => shape.clone(),
            };
            let r = talus_scenario::rotation(orientation)
                .map_err(|m| err(&["support", "orientation"], m))?;
            let pose = Pose {
                position: v3(*position),
                orientation: r,
            };
            (s, pose, material.clone(), SupportKind::Block)
        }
    };
    Ok(Setup {
        shape: principal,
        inertia: Inertia {
            mass: mp.mass,
            principal: mp.principal_inertia,
        },
        centre_of_mass: com,
        principal_frame: mp.principal_frame,
        support_shape,
        support_pose,
        support: kind,
        materials: (def.material.clone(), support_material),
        gravity: v3(def.gravity),
        markers,
        marker_ids: ids,
    })
}

/// A RON triple as a vector.
pub fn v3(a: Vec3) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    const RON: &str = "Impact(\n    points: [(id: 1, vertex: 0), (id: 2, vertex: 3), (id: 3, vertex: 5)],\n    support: Board(),\n    frame_rate: 1000.0,\n)\n";

    fn setup() -> (ImpactDef, Setup) {
        let f = Path::new("t.ron");
        let def = parse_impact_def(RON, f).unwrap();
        let s = setup_from_def(&def, f, RON).unwrap();
        (def, s)
    }

    #[test]
    fn defaults_are_the_papers_brick_on_a_forex_board() {
        let (def, s) = setup();
        assert_eq!(def.density, 1700.0);
        // 6.25 g (physics.md: 3.675 cm3 at 1700 kg/m3).
        assert!(
            (s.inertia.mass - 6.247e-3).abs() < 2e-6,
            "{}",
            s.inertia.mass
        );
        assert_eq!(s.materials, ("clay".to_string(), "forex".to_string()));
        // Vertex 3 is the (+x, +y, -z) corner of the 29 x 13 x 6 mm core.
        assert!((s.markers[1] - Vector::new(0.0145, 0.0065, -0.003)).norm() < 1e-12);
        // The board's surface is the plane y = 0; the brick's 15 mm side is along its y axis.
        let pose = Pose {
            position: Vector::new(0.0, 0.01, 0.0),
            orientation: Rotation::identity(),
        };
        assert!((s.gap(&pose) - (0.01 - 0.0075)).abs() < 1e-12);
    }

    #[test]
    fn a_vertex_the_shape_lacks_is_refused_at_its_line() {
        let text = RON.replace("(id: 3, vertex: 5)", "(id: 3, vertex: 8)");
        let f = Path::new("t.ron");
        let e = setup_from_def(&parse_impact_def(&text, f).unwrap(), f, &text).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e
            .message
            .contains("vertex 8 is not a vertex of the shape, which has 8"));
    }
}
