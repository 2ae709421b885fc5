//! Synthetic impacts: an impact simulated with chosen contact parameters from a chosen initial
//! state, filmed at a chosen frame rate, with Gaussian measurement noise, written in the
//! impact-trajectory format. They test the calibration (it must give back the parameters that
//! made them) and let a user plan an experiment (which frame rate, how much tracking noise, which
//! throws constrain which parameter).
//!
//! A specification (RON):
//!
//! ```ron
//! SynthImpact(
//!     impact: Impact(points: [(id: 1, vertex: 0), ...], support: Board(), frame_rate: 1000.0),
//!     law: "bilinear",
//!     params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46),
//!     position: (0.0, 0.03, 0.0),           // m, the shape's origin at the first frame
//!     orientation: AxisAngle(axis: (1.0, 0.0, 0.0), degrees: 30.0),
//!     velocity: (0.5, -1.5, 0.0),           // m/s, centre of mass
//!     angular_velocity: (0.0, 0.0, 10.0),   // rad/s, world frame
//!     duration: 0.06,                       // s of film
//!     noise: 0.0002,                        // m, standard deviation of each coordinate
//!     seed: 1,
//! )
//! ```

use crate::format::{parse_impact_def, setup_from_def, v3, ImpactDef, SupportDef, Vec3};
use crate::model::{LawChoice, State};
use crate::CalibrationError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use talus_core::Real;
use talus_scenario::rng::SplitMix64;
use talus_scenario::schema::{Orientation, ShapeDef};

fn bilinear() -> String {
    "bilinear".into()
}
fn one() -> u64 {
    1
}

/// A synthetic-impact specification (RON).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "SynthImpact")]
pub struct SynthDef {
    /// The impact's description: block, tracked points, support, frame rate, gravity (its
    /// `trajectory` is replaced by the file written).
    pub impact: ImpactDef,
    /// Registered contact law (default `bilinear`).
    #[serde(default = "bilinear")]
    pub law: String,
    /// The law's parameters, `(name: value, ...)`, SI units: the "true" values.
    pub params: ron::Value,
    /// Position of the shape's origin at the first frame (m), support's frame.
    pub position: Vec3,
    /// Orientation of the shape at the first frame.
    #[serde(default)]
    pub orientation: Orientation,
    /// Velocity of the centre of mass at the first frame (m/s).
    pub velocity: Vec3,
    /// Angular velocity at the first frame (rad/s, world frame).
    #[serde(default)]
    pub angular_velocity: Vec3,
    /// Length of the film (s).
    pub duration: f64,
    /// Standard deviation of the measurement noise on each coordinate of each point (m).
    #[serde(default)]
    pub noise: f64,
    /// Seed of the noise (SplitMix64).
    #[serde(default = "one")]
    pub seed: u64,
    /// Time of the first frame (s).
    #[serde(default)]
    pub time_origin: f64,
}

/// Changes to a specification given on the command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SynthOverrides {
    /// Noise standard deviation (m).
    pub noise: Option<Real>,
    /// Noise seed.
    pub seed: Option<u64>,
    /// Frame rate (frames per second).
    pub frame_rate: Option<Real>,
}

/// What [`synthesise`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The impact's RON file.
    pub ron: PathBuf,
    /// Its CSV of tracked points.
    pub csv: PathBuf,
    /// Number of frames.
    pub frames: usize,
    /// Time (s) at which the block's free flight from the initial state first touches the
    /// support, if within the film.
    pub contact_time: Option<Real>,
}

/// Reads the specification `spec`, simulates it and writes `<out>.ron` and `<out>.csv`.
pub fn synthesise(
    spec: &Path,
    out: &Path,
    overrides: &SynthOverrides,
) -> Result<Written, CalibrationError> {
    let text = std::fs::read_to_string(spec)
        .map_err(|e| CalibrationError::file(spec, format!("cannot read: {e}")))?;
    let mut def: SynthDef = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(&text)
        .map_err(|e| {
            CalibrationError::at(
                spec,
                e.span.start.line,
                format!("col {}: {}", e.span.start.col, e.code),
            )
        })?;
    let line = |needles: &[&str]| talus_scenario::locate(&text, needles).map_or(1, |p| p.0);
    if let Some(n) = overrides.noise {
        def.noise = n;
    }
    if let Some(s) = overrides.seed {
        def.seed = s;
    }
    if let Some(f) = overrides.frame_rate {
        def.impact.frame_rate = f;
    }
    if !(def.noise >= 0.0 && def.noise.is_finite()) {
        return Err(CalibrationError::at(
            spec,
            line(&["noise"]),
            format!("noise must be >= 0 m, got {}", def.noise),
        ));
    }
    if !(def.duration > 0.0 && def.duration.is_finite()) {
        return Err(CalibrationError::at(
            spec,
            line(&["duration"]),
            format!("duration must be > 0 s, got {}", def.duration),
        ));
    }
    let params = talus_scenario::numeric_map(&def.params)
        .map_err(|m| CalibrationError::at(spec, line(&["params"]), m))?;
    let law = LawChoice {
        name: def.law.clone(),
        params,
    };
    talus_core::law::build_law(&law.name, &law.params)
        .map_err(|m| CalibrationError::at(spec, line(&["law"]), m))?;
    let setup = setup_from_def(&def.impact, spec, &text)?;
    let r = talus_scenario::rotation(&def.orientation)
        .map_err(|m| CalibrationError::at(spec, line(&["orientation"]), m))?;
    let start = State {
        position: v3(def.position) + r * setup.centre_of_mass,
        orientation: r * setup.principal_frame,
        velocity: v3(def.velocity),
        angular_velocity: v3(def.angular_velocity),
    };
    if setup.gap(&start.pose()) <= 0.0 {
        return Err(CalibrationError::at(
            spec,
            line(&["position"]),
            "the block touches the support at the first frame: start it higher",
        ));
    }
    let fps = def.impact.frame_rate;
    let period = 1.0 / fps;
    let frames = (def.duration * fps).floor() as usize;
    let poses = setup
        .simulate(&law, &start, period, frames)
        .map_err(|m| CalibrationError::file(spec, m))?;
    let flight = crate::flight::FreeFlight {
        inertia: &setup.inertia.principal,
        gravity: &setup.gravity,
    };
    let contact_time = crate::flight::first_contact(
        &setup,
        &flight,
        &start,
        0.0,
        frames as Real * period,
        period / 50.0,
    )
    .map(|t| def.time_origin + t);
    let mut rng = SplitMix64::new(def.seed);
    let mut csv = format!(
        "# synthetic impact made by `talus synth-impact` from {}\n# law {} with {}; noise {} m \
         per coordinate, seed {}\ntime,point,x,y,z\n",
        spec.display(),
        law.name,
        param_text(&law.params),
        def.noise,
        def.seed
    );
    for (k, pose) in poses.iter().enumerate() {
        let t = def.time_origin + k as Real * period;
        for (id, p) in setup.marker_ids.iter().zip(setup.marker_positions(pose)) {
            let n = [gauss(&mut rng), gauss(&mut rng), gauss(&mut rng)];
            let q = [
                p.x + def.noise * n[0],
                p.y + def.noise * n[1],
                p.z + def.noise * n[2],
            ];
            writeln!(csv, "{t:.7},{id},{:.7},{:.7},{:.7}", q[0], q[1], q[2]).expect("string");
        }
    }
    let ron_path = out.with_extension("ron");
    let csv_path = out.with_extension("csv");
    let csv_name = csv_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let description = format!(
        "synthetic: {} with {}, noise {} m, seed {}, from {}",
        law.name,
        param_text(&law.params),
        def.noise,
        def.seed,
        spec.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    );
    let mut impact = def.impact.clone();
    impact.description = description;
    impact.trajectory = Some(csv_name);
    let ron_text = impact_ron(&impact);
    // What is written must read back.
    parse_impact_def(&ron_text, &ron_path)?;
    if let Some(dir) = ron_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| CalibrationError::file(dir, format!("cannot create: {e}")))?;
    }
    std::fs::write(&csv_path, csv)
        .map_err(|e| CalibrationError::file(&csv_path, format!("cannot write: {e}")))?;
    std::fs::write(&ron_path, ron_text)
        .map_err(|e| CalibrationError::file(&ron_path, format!("cannot write: {e}")))?;
    Ok(Written {
        ron: ron_path,
        csv: csv_path,
        frames: frames + 1,
        contact_time,
    })
}

/// A standard normal deviate (Box-Muller).
fn gauss(rng: &mut SplitMix64) -> Real {
    let u1 = 1.0 - rng.uniform();
    let u2 = rng.uniform();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `name value, ...` of a parameter set, for descriptions.
pub fn param_text(p: &BTreeMap<String, Real>) -> String {
    p.iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// RON text of a number that reads back as the same `f64`.
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn triple(a: &Vec3) -> String {
    format!("({}, {}, {})", num(a[0]), num(a[1]), num(a[2]))
}

fn shape_ron(s: &ShapeDef) -> String {
    match s {
        ShapeDef::RoundedBox { size, radius } => {
            format!(
                "RoundedBox(size: {}, radius: {})",
                triple(size),
                num(*radius)
            )
        }
        ShapeDef::Sphere { radius } => format!("Sphere(radius: {})", num(*radius)),
        ShapeDef::Board {
            length,
            width,
            radius,
        } => format!(
            "Board(length: {}, width: {}, radius: {})",
            num(*length),
            num(*width),
            num(*radius)
        ),
        ShapeDef::Polyhedron {
            vertices,
            faces,
            edges,
            radius,
        } => format!(
            "Polyhedron(vertices: [{}], faces: {faces:?}, edges: [{}], radius: {})",
            vertices.iter().map(triple).collect::<Vec<_>>().join(", "),
            edges
                .iter()
                .map(|e| format!("({}, {})", e[0], e[1]))
                .collect::<Vec<_>>()
                .join(", "),
            num(*radius)
        ),
        ShapeDef::ConvexHull { points, radius } => format!(
            "ConvexHull(points: [{}], radius: {})",
            points.iter().map(triple).collect::<Vec<_>>().join(", "),
            num(*radius)
        ),
        ShapeDef::TriangleMesh {
            file,
            radius,
            smooth_deg,
        }
        | ShapeDef::ElevationRaster {
            file,
            radius,
            smooth_deg,
        } => format!(
            "{}(file: {file:?}, radius: {}{})",
            if matches!(s, ShapeDef::TriangleMesh { .. }) {
                "TriangleMesh"
            } else {
                "ElevationRaster"
            },
            num(*radius),
            smooth_deg.map_or(String::new(), |d| format!(", smooth_deg: {}", num(d)))
        ),
        ShapeDef::UndulatedRaster {
            length,
            width,
            cell,
            amplitude,
            wavelength,
            along,
            radius,
            smooth_deg,
        } => format!(
            "UndulatedRaster(length: {}, width: {}, cell: {}, amplitude: {}, wavelength: {}, \
             along: {along:?}, radius: {}{})",
            num(*length),
            num(*width),
            num(*cell),
            num(*amplitude),
            num(*wavelength),
            num(*radius),
            smooth_deg.map_or(String::new(), |d| format!(", smooth_deg: {}", num(d)))
        ),
        ShapeDef::Mesh { file, radius, hull } => {
            format!(
                "Mesh(file: {file:?}, radius: {}, hull: {hull})",
                num(*radius)
            )
        }
    }
}

fn orientation_ron(o: &Orientation) -> String {
    match o {
        Orientation::Identity => "Identity".into(),
        Orientation::AxisAngle { axis, degrees } => {
            format!(
                "AxisAngle(axis: {}, degrees: {})",
                triple(axis),
                num(*degrees)
            )
        }
        Orientation::Quaternion { w, i, j, k } => format!(
            "Quaternion(w: {}, i: {}, j: {}, k: {})",
            num(*w),
            num(*i),
            num(*j),
            num(*k)
        ),
        Orientation::Sequence(list) => format!(
            "Sequence([{}])",
            list.iter()
                .map(orientation_ron)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The RON text of an impact file.
pub fn impact_ron(d: &ImpactDef) -> String {
    let mut s = String::from("Impact(\n");
    let q = |x: &str| format!("{x:?}");
    writeln!(s, "    description: {},", q(&d.description)).expect("string");
    if let Some(t) = &d.trajectory {
        writeln!(s, "    trajectory: {},", q(t)).expect("string");
    }
    writeln!(s, "    shape: {},", shape_ron(&d.shape)).expect("string");
    writeln!(s, "    density: {},", num(d.density)).expect("string");
    writeln!(s, "    material: {},", q(&d.material)).expect("string");
    s += "    points: [\n";
    for p in &d.points {
        if p.offset == [0.0; 3] {
            writeln!(s, "        (id: {}, vertex: {}),", p.id, p.vertex).expect("string");
        } else {
            writeln!(
                s,
                "        (id: {}, vertex: {}, offset: {}),",
                p.id,
                p.vertex,
                triple(&p.offset)
            )
            .expect("string");
        }
    }
    s += "    ],\n";
    let support = match &d.support {
        SupportDef::Board {
            material,
            radius,
            length,
            width,
        } => format!(
            "Board(material: {}, radius: {}, length: {}, width: {})",
            q(material),
            num(*radius),
            num(*length),
            num(*width)
        ),
        SupportDef::Brick {
            material,
            shape,
            position,
            orientation,
        } => {
            let shape = shape
                .as_ref()
                .map(|sh| format!(", shape: {}", shape_ron(sh)))
                .unwrap_or_default();
            format!(
                "Brick(material: {}{shape}, position: {}, orientation: {})",
                q(material),
                triple(position),
                orientation_ron(orientation)
            )
        }
    };
    writeln!(s, "    support: {support},").expect("string");
    writeln!(s, "    frame_rate: {},", num(d.frame_rate)).expect("string");
    writeln!(s, "    gravity: {},", triple(&d.gravity)).expect("string");
    s += ")\n";
    s
}
