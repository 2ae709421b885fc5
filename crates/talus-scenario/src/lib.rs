//! Scenario files: the RON schema ([`schema`]), its validation, and the building of a
//! [`Simulation`](talus_core::Simulation) from it.
//!
//! Every error names the file, the line and column where it can be found, and what was expected:
//! a syntax error from the RON parser's position, a semantic one (an unknown name, a value out of
//! its domain) from the place of the offending entry in the text.

mod build;
pub mod checkpoint;
pub mod family;
pub mod meshfile;
pub mod pour;
pub mod rng;
pub mod ronedit;
pub mod ronkeys;
pub mod ronpath;
pub mod schema;
pub mod terrainfile;
pub mod validate;

pub use build::Built;
use schema::*;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use talus_core::{Real, Rotation, Vector};
use talus_geometry::SpheroPolyhedron;

/// A scenario that cannot be used, with where and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// Line and column (1-based), when the place is known.
    pub position: Option<(usize, usize)>,
    /// The entry concerned, as a path (`contacts[1].params.kn`), when known.
    pub entry: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.position {
            write!(f, ":{l}:{c}")?;
        }
        if !self.entry.is_empty() {
            write!(f, ": {}", self.entry)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// A parsed scenario with the text it came from (for locating errors).
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scenario.
    pub scenario: Scenario,
    /// Its file.
    pub file: PathBuf,
    /// Its text.
    pub text: String,
}

/// Reads and parses a scenario file.
pub fn load(path: &Path) -> Result<Loaded, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: path.to_path_buf(),
        position: None,
        entry: String::new(),
        message: format!("cannot read the file: {e}"),
    })?;
    parse(&text, path)
}

/// Parses scenario text; `file` is only used in errors. A UTF-8 byte-order mark is skipped; a
/// key given twice in one map or struct is refused (serde would keep the last one silently).
pub fn parse(text: &str, file: &Path) -> Result<Loaded, ScenarioError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let scenario: Scenario = ron::Options::default()
        .with_default_extension(
            ron::extensions::Extensions::IMPLICIT_SOME
                | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
        )
        .from_str(text)
        .map_err(|e| ScenarioError {
            file: file.to_path_buf(),
            position: Some((e.span.start.line, e.span.start.col)),
            entry: String::new(),
            message: e.code.to_string(),
        })?;
    if let Some(d) = ronkeys::find_duplicate_key(text) {
        return Err(ScenarioError {
            file: file.to_path_buf(),
            position: Some(d.at),
            entry: d.key.clone(),
            message: format!(
                "`{}` is given twice in one map or struct (first on line {}): each key once",
                d.key, d.first_line
            ),
        });
    }
    Ok(Loaded {
        scenario,
        file: file.to_path_buf(),
        text: text.to_string(),
    })
}

impl Loaded {
    /// An error at the place where the needles occur one after the other in the text.
    fn err(&self, entry: String, needles: &[&str], message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            position: locate(&self.text, needles),
            entry,
            message: message.into(),
        }
    }

    /// The error for a support `name` the scenario does not define, listing those it does.
    fn unknown_support(&self, entry: &str, needles: &[&str], name: &str) -> ScenarioError {
        let known: Vec<_> = (self.scenario.supports.iter())
            .map(|d| d.name.as_str())
            .collect();
        let message = format!("unknown support `{name}`; defined: {}", known.join(", "));
        self.err(entry.into(), needles, message)
    }
}

/// `s` between double quotes, as a name is written in the scenario's text.
fn quoted(s: &str) -> String {
    format!("\"{s}\"")
}

pub(crate) fn v3(a: Vec3) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

/// The rotation an [`Orientation`] stands for.
pub fn rotation(o: &Orientation) -> Result<Rotation, String> {
    match o {
        Orientation::Identity => Ok(Rotation::identity()),
        Orientation::AxisAngle { axis, degrees } => {
            let a = v3(*axis);
            if !(a.norm() > 0.0 && a.norm().is_finite() && degrees.is_finite()) {
                return Err(format!(
                    "an AxisAngle needs a finite non-zero axis and a finite angle, got axis \
                     {axis:?} and {degrees} deg"
                ));
            }
            Ok(Rotation::from_axis_angle(
                &nalgebra_unit(a),
                degrees.to_radians(),
            ))
        }
        Orientation::Quaternion { w, i, j, k } => {
            let q = talus_core::geometry::math::Quaternion::new(*w, *i, *j, *k);
            if !(q.norm() > 0.0 && q.norm().is_finite()) {
                return Err(format!(
                    "a Quaternion must be finite and not zero, got ({w}, {i}, {j}, {k})"
                ));
            }
            Ok(Rotation::from_quaternion(q))
        }
        Orientation::Sequence(list) => list
            .iter()
            .try_fold(Rotation::identity(), |acc, o| Ok(rotation(o)? * acc)),
    }
}

fn nalgebra_unit(a: Vector) -> talus_core::geometry::math::UnitVector {
    talus_core::geometry::math::UnitVector::new_normalize(a)
}

/// The sphero-polyhedron of a shape definition, or why it is not a valid one; mesh files are
/// found relative to the working directory.
pub fn make_shape(def: &ShapeDef) -> Result<SpheroPolyhedron, String> {
    make_shape_in(def, Path::new(""))
}

/// As [`make_shape`], with mesh files found relative to the folder `dir`.
pub fn make_shape_in(def: &ShapeDef, dir: &Path) -> Result<SpheroPolyhedron, String> {
    let r = match def {
        ShapeDef::ConvexHull { points, radius } => {
            let points: Vec<Vector> = points.iter().map(|p| v3(*p)).collect();
            return talus_geometry::convex_hull(&points, *radius)
                .map_err(|e| format!("ConvexHull: {e}"));
        }
        ShapeDef::Mesh { file, radius, hull } => {
            return meshfile::mesh_shape(&dir.join(file), *radius, *hull);
        }
        ShapeDef::TriangleMesh { .. }
        | ShapeDef::ElevationRaster { .. }
        | ShapeDef::UndulatedRaster { .. } => {
            return terrainfile::make_terrain(def, dir).map(|t| t.shape);
        }
        ShapeDef::RoundedBox { size, radius } => SpheroPolyhedron::rounded_box(v3(*size), *radius),
        ShapeDef::Sphere { radius } => SpheroPolyhedron::sphere(*radius),
        ShapeDef::Board {
            length,
            width,
            radius,
        } => {
            if !(*length > 0.0 && *width > 0.0 && length.is_finite() && width.is_finite()) {
                return Err(format!(
                    "a board needs a positive length and width (m), got {length} x {width}"
                ));
            }
            SpheroPolyhedron::board(*length, *width, *radius)
        }
        ShapeDef::Polyhedron {
            vertices,
            faces,
            edges,
            radius,
        } => SpheroPolyhedron::new(
            vertices.iter().map(|v| v3(*v)).collect(),
            faces,
            edges,
            *radius,
        ),
    };
    let shape = r.map_err(|e| e.to_string())?;
    // A core of several faces must be a closed convex solid facing outwards.
    talus_geometry::solid::check_solid(&shape)?;
    Ok(shape)
}

/// The `(name: value, ...)` entries of a parameter value, or what is wrong with it.
fn entries(v: &ron::Value) -> Result<Vec<(&str, &ron::Value)>, String> {
    let ron::Value::Map(m) = v else {
        return Err("parameters must be written `(name: value, ...)`".into());
    };
    m.iter()
        .map(|(k, v)| match k {
            ron::Value::String(name) => Ok((name.as_str(), v)),
            _ => Err("parameter names must be identifiers".to_string()),
        })
        .collect()
}

/// The number of parameter `name`, or what is wrong with it.
fn number(name: &str, v: &ron::Value) -> Result<Real, String> {
    match v {
        ron::Value::Number(n) => Ok(n.into_f64()),
        _ => Err(format!("parameter `{name}` must be a number")),
    }
}

/// A `(name: number, ...)` or `{"name": number}` value as a map of numbers (parameters in SI
/// units), or what is wrong with it.
pub fn numeric_map(v: &ron::Value) -> Result<BTreeMap<String, Real>, String> {
    entries(v)?
        .into_iter()
        .map(|(name, x)| Ok((name.to_string(), number(name, x)?)))
        .collect()
}

/// The parameters of a contact, flattened: `(name: value, ...)` with, for a name its parts
/// declare with different meanings, `slot: (name: value, ...)` read as `slot.name`.
pub fn law_params(v: &ron::Value) -> Result<BTreeMap<String, Real>, String> {
    let mut out = BTreeMap::new();
    for (name, x) in entries(v)? {
        let is_slot = talus_core::parts::Slot::ALL
            .iter()
            .any(|s| s.name() == name);
        match x {
            ron::Value::Map(_) if is_slot => {
                for (inner, y) in numeric_map(x)? {
                    out.insert(format!("{name}.{inner}"), y);
                }
            }
            _ => {
                out.insert(name.to_string(), number(name, x)?);
            }
        }
    }
    Ok(out)
}

/// Line and column (1-based) of the last of `needles`, each searched after the previous one
/// (outside comments); `None` if one is missing.
pub fn locate(text: &str, needles: &[&str]) -> Option<(usize, usize)> {
    if needles.is_empty() {
        return None;
    }
    // Blank out line comments so that names inside them are not matched.
    let clean: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(p) => format!("{}{}", &l[..p], " ".repeat(l.len() - p)),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut at = 0;
    for (k, n) in needles.iter().enumerate() {
        at += clean[at..].find(n)?;
        if k + 1 < needles.len() {
            at += n.len();
        }
    }
    let line = clean[..at].matches('\n').count() + 1;
    let col = at - clean[..at].rfind('\n').map_or(0, |p| p + 1) + 1;
    Some((line, col))
}
