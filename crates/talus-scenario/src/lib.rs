//! Scenario files: the RON schema ([`schema`]), its validation, and the building of a
//! [`Simulation`] from it.
//!
//! Every error names the file, the line and column where it can be found, and what was expected:
//! a syntax error from the RON parser's position, a semantic one (an unknown name, a value out of
//! its domain) from the place of the offending entry in the text.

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

use schema::*;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use talus_core::driver::RunPlan;
use talus_core::observer::{build_observer, Observer};
use talus_core::{Inertia, Pose, Real, Rotation, Simulation, SolverSettings, Vector, Velocity};
use talus_geometry::{MassProperties, SpheroPolyhedron};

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

/// Which phase of a scenario to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// The preparation of the packing (the pour).
    Preparation,
    /// The run proper.
    Run,
}

/// A simulation ready to run, with its observers and plan.
pub struct Built {
    /// The simulation, bodies and supports spawned, laws set.
    pub sim: Simulation,
    /// The observers, built from the registry.
    pub observers: Vec<Box<dyn Observer>>,
    /// Duration, output interval, stop criterion.
    pub plan: RunPlan,
    /// Critical time step (s), if there is a free body and a law.
    pub critical_dt: Option<Real>,
    /// The watchdog's settings.
    pub watchdog: talus_core::watchdog::WatchdogSettings,
    /// The families of blocks: their laws and what was drawn (for `summary.json`).
    pub families: Vec<family::FamilySummary>,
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

    /// The tilt as a rotation and a point of its hinge line, checked: `None` without one.
    fn tilt(&self) -> Result<Option<(Rotation, Vector)>, ScenarioError> {
        let Some(t) = &self.scenario.tilt else {
            return Ok(None);
        };
        if !t.degrees.is_finite() || !t.hinge.iter().all(|x| x.is_finite()) {
            return Err(self.err(
                "tilt".into(),
                &["tilt"],
                "a tilt needs a finite hinge (m) and angle (deg)",
            ));
        }
        for f in &t.fixed {
            if !self.scenario.supports.iter().any(|d| &d.name == f) {
                let known: Vec<_> = self
                    .scenario
                    .supports
                    .iter()
                    .map(|d| d.name.as_str())
                    .collect();
                return Err(self.err(
                    "tilt.fixed".into(),
                    &["tilt", &quoted(f)],
                    format!("unknown support `{f}`; defined: {}", known.join(", ")),
                ));
            }
        }
        let r = Rotation::from_axis_angle(&Vector::z_axis(), t.degrees.to_radians());
        Ok(Some((r, Vector::new(t.hinge[0], t.hinge[1], 0.0))))
    }

    /// The watchdog's settings, checked: the scenario's, or the defaults.
    fn watchdog(&self) -> Result<talus_core::watchdog::WatchdogSettings, ScenarioError> {
        use talus_core::watchdog::{Action, WatchdogSettings};
        let mut w = WatchdogSettings::default();
        let Some(d) = &self.scenario.watchdog else {
            return Ok(w);
        };
        w.action = match d.action {
            WatchdogAction::Stop => Action::Stop,
            WatchdogAction::Warn => Action::Warn,
        };
        for (field, value, slot) in [
            (
                "overlap_fraction",
                d.overlap_fraction,
                &mut w.overlap_fraction,
            ),
            ("energy_error", d.energy_error, &mut w.energy_error),
        ] {
            // An overlap never reaches the sum of the radii (the contact is lost where the cores
            // meet): a fraction of 1 or more could never trip.
            if field == "overlap_fraction" && value.is_some_and(|x| x >= 1.0) {
                return Err(self.err(
                    format!("watchdog.{field}"),
                    &["watchdog", field],
                    format!(
                        "must be below 1 (of the sum of the two sweeping radii, where the cores \
                         meet and the contact is lost), got {}",
                        value.unwrap_or_default()
                    ),
                ));
            }
            if let Some(x) = value {
                if !(x > 0.0 && x.is_finite()) {
                    return Err(self.err(
                        format!("watchdog.{field}"),
                        &["watchdog", field],
                        format!("must be a positive fraction, got {x}"),
                    ));
                }
                *slot = x;
            }
        }
        if let Some((lo, hi)) = d.domain {
            if !(0..3).all(|k| lo[k].is_finite() && hi[k].is_finite() && lo[k] < hi[k]) {
                return Err(self.err(
                    "watchdog.domain".into(),
                    &["watchdog", "domain"],
                    format!("must be (min corner, max corner) with min < max, finite (m), got {lo:?} to {hi:?}"),
                ));
            }
            w.domain = Some((v3(lo), v3(hi)));
        }
        Ok(w)
    }

    /// Gravity (m/s^2) the packing settles under: the preparation's own, turned with the tilt,
    /// or the run's.
    pub fn preparation_gravity(&self) -> Result<Vector, ScenarioError> {
        let s = &self.scenario;
        Ok(match s.preparation.as_ref().and_then(|p| p.gravity) {
            Some(g) => self.tilt()?.map_or(v3(g), |(r, _)| r * v3(g)),
            None => v3(s.gravity),
        })
    }

    /// The device's slope angle (deg) and phi_ap top point (m) for the report, the tilt applied;
    /// `None` for what the scenario does not state.
    pub fn report_geometry(&self) -> (Option<f64>, Option<[f64; 2]>) {
        let s = &self.scenario;
        let (deg, hinge) = s
            .tilt
            .as_ref()
            .map_or((0.0, [0.0; 2]), |t| (t.degrees, t.hinge));
        let top = s.top_point.map(|[x, y]| {
            let (sin, cos) = deg.to_radians().sin_cos();
            let (dx, dy) = (x - hinge[0], y - hinge[1]);
            [
                hinge[0] + cos * dx - sin * dy,
                hinge[1] + sin * dx + cos * dy,
            ]
        });
        (s.slope_deg.map(|a| a - deg), top)
    }

    /// Builds the simulation: checks every name, value and domain, computes the mass properties
    /// of each free shape (in its principal frame), spawns everything and checks the time step.
    pub fn build(&self) -> Result<Built, ScenarioError> {
        self.build_phase(Phase::Run)
    }

    /// Builds the simulation of the preparation (the pour): its laws replace the run's for the
    /// pairs it lists, supports stay whatever their removal time, and its duration and rest
    /// criterion make the plan. An error if the scenario has no preparation.
    pub fn build_preparation(&self) -> Result<Built, ScenarioError> {
        self.build_phase(Phase::Preparation)
    }

    fn build_phase(&self, phase: Phase) -> Result<Built, ScenarioError> {
        let s = &self.scenario;
        let prep = match phase {
            Phase::Run => None,
            Phase::Preparation => Some(s.preparation.as_ref().ok_or_else(|| {
                self.err(
                    "preparation".into(),
                    &[],
                    "the scenario has no `preparation`",
                )
            })?),
        };
        let positive = |x: f64| x > 0.0 && x.is_finite();
        let problem = |(entry, at, msg): validate::Problem| {
            let at: Vec<&str> = at.iter().map(String::as_str).collect();
            self.err(entry, &at, msg)
        };
        validate::check_numbers(s).map_err(problem)?;
        for (field, v) in [
            ("dt", s.dt),
            ("duration", s.duration),
            ("output_interval", s.output_interval),
        ] {
            if !positive(v) {
                return Err(self.err(
                    field.into(),
                    &[field],
                    format!("must be a positive number of seconds, got {v}"),
                ));
            }
        }
        for (field, v) in [
            ("pair_margin", s.pair_margin),
            ("subcontact_margin", s.subcontact_margin),
        ] {
            if !positive(v) {
                return Err(self.err(
                    field.into(),
                    &[field],
                    format!("must be a positive length (m), got {v}"),
                ));
            }
        }

        // Sizes, before anything is allocated.
        validate::check_size(s).map_err(problem)?;

        // Materials.
        let mut materials: HashMap<&str, u16> = HashMap::new();
        for (k, m) in s.materials.iter().enumerate() {
            if materials.insert(m.name.as_str(), k as u16).is_some() {
                return Err(self.err(
                    format!("materials[{k}]"),
                    &["materials", &quoted(&m.name)],
                    format!("material `{}` is defined twice", m.name),
                ));
            }
            if let Some(d) = m.density {
                if !positive(d) {
                    return Err(self.err(
                        format!("materials[{k}].density"),
                        &["materials", &quoted(&m.name), "density"],
                        format!("density must be > 0 kg/m^3, got {d}"),
                    ));
                }
            }
        }
        let material = |name: &str, entry: String, at: &[&str]| {
            materials.get(name).copied().ok_or_else(|| {
                let known: Vec<_> = s.materials.iter().map(|m| m.name.as_str()).collect();
                self.err(
                    entry,
                    at,
                    format!("unknown material `{name}`; defined: {}", known.join(", ")),
                )
            })
        };

        // Shapes.
        let mut shapes: BTreeMap<&str, SpheroPolyhedron> = BTreeMap::new();
        // Terrains (support shapes only), with their index.
        let mut terrains: BTreeMap<&str, talus_geometry::Terrain> = BTreeMap::new();
        for (name, def) in &s.shapes {
            let dir = self.file.parent().unwrap_or(Path::new(""));
            let at = |e| self.err(format!("shapes[\"{name}\"]"), &["shapes", &quoted(name)], e);
            if terrainfile::is_terrain(def) {
                let t = terrainfile::make_terrain(def, dir).map_err(at)?;
                shapes.insert(name.as_str(), t.shape.clone());
                terrains.insert(name.as_str(), t);
                continue;
            }
            let shape = make_shape_in(def, dir).map_err(at)?;
            shapes.insert(name.as_str(), shape);
        }
        let shape = |name: &str, entry: String, at: &[&str]| {
            shapes.get(name).ok_or_else(|| {
                let known: Vec<_> = shapes.keys().copied().collect();
                self.err(
                    entry,
                    at,
                    format!("unknown shape `{name}`; defined: {}", known.join(", ")),
                )
            })
        };

        // The device's tilt about its hinge: a rigid rotation of what it moves.
        let tilt = self.tilt()?;
        let tilted = |p: Pose| match &tilt {
            Some((r, o)) => Pose {
                position: o + r * (p.position - o),
                orientation: r * p.orientation,
            },
            None => p,
        };
        let turn = |v: Vector| tilt.as_ref().map_or(v, |(r, _)| r * v);
        let fixed = |name: &str| {
            s.tilt
                .as_ref()
                .is_none_or(|t| t.fixed.iter().any(|f| f == name))
        };
        let gravity = match phase {
            Phase::Preparation => self.preparation_gravity()?,
            Phase::Run => v3(s.gravity),
        };
        let settings = SolverSettings {
            dt: s.dt,
            gravity,
            pair_margin: s.pair_margin,
            subcontact_margin: s.subcontact_margin,
        };
        let names: Vec<String> = s.materials.iter().map(|m| m.name.clone()).collect();
        let mut sim = Simulation::new(settings, names)
            .map_err(|e| self.err(String::new(), &[], e.to_string()))?;

        // Supports: their shapes as given.
        let mut support_materials = Vec::new();
        let mut support_shapes: HashMap<&str, talus_core::ShapeRef> = HashMap::new();
        for (k, d) in s.supports.iter().enumerate() {
            let at = ["supports", &quoted(&d.name)];
            let entry = format!("supports[{k}]");
            let m = material(&d.material, entry.clone(), &at)?;
            let sh = shape(&d.shape, entry.clone(), &at)?;
            let sref = *support_shapes.entry(d.shape.as_str()).or_insert_with(|| {
                match terrains.remove(d.shape.as_str()) {
                    Some(t) => sim.add_terrain(t),
                    None => sim.add_shape(sh.clone()),
                }
            });
            let orientation =
                rotation(&d.orientation).map_err(|e| self.err(entry.clone(), &at, e))?;
            if let Some(t) = d.removed_at {
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(self.err(
                        format!("{entry}.removed_at"),
                        &at,
                        "removal time must be >= 0 s",
                    ));
                }
            }
            let pose = Pose {
                position: v3(d.position),
                orientation,
            };
            let moves = !fixed(&d.name);
            sim.spawn_support(
                &d.name,
                sref,
                m,
                if moves { tilted(pose) } else { pose },
                // A preparation keeps every support still and in place (a gate stays closed):
                // the run moves and removes them from its t = 0, as its scenario says.
                if prep.is_some() {
                    Velocity::default()
                } else {
                    Velocity {
                        linear: if moves {
                            turn(v3(d.velocity))
                        } else {
                            v3(d.velocity)
                        },
                        angular: if moves {
                            turn(v3(d.angular_velocity))
                        } else {
                            v3(d.angular_velocity)
                        },
                    }
                },
                if prep.is_some() { None } else { d.removed_at },
            );
            support_materials.push(m);
        }

        // A preparation may shake some supports (a vibrated box).
        let mut shaken_until = None;
        if let Some(v) = prep.and_then(|p| p.vibration.as_ref()) {
            let at = ["preparation", "vibration"];
            let motion = v
                .motion()
                .map_err(|e| self.err("preparation.vibration".into(), &at, e))?;
            for name in &v.supports {
                let mut m = motion;
                if !fixed(name) {
                    m.amplitude = turn(m.amplitude);
                }
                if !sim.set_oscillation(name, Some(m)) {
                    let known: Vec<_> = s.supports.iter().map(|d| d.name.as_str()).collect();
                    return Err(self.err(
                        "preparation.vibration.supports".into(),
                        &["preparation", "vibration", &quoted(name)],
                        format!("unknown support `{name}`; defined: {}", known.join(", ")),
                    ));
                }
            }
            shaken_until = Some(motion.end);
        }

        // Free bodies: each (shape, material) gets its mass properties once, and its shape is
        // moved into the principal frame.
        let mut free: HashMap<(String, u16), (talus_core::ShapeRef, MassProperties)> =
            HashMap::new();
        let mut free_materials = Vec::new();
        let mut families = Vec::new();
        for (k, def) in s.bodies.iter().enumerate() {
            let entry = format!("bodies[{k}]");
            let (shape_name, material_name) = match def {
                BodiesDef::Body {
                    shape, material, ..
                }
                | BodiesDef::Lattice {
                    shape, material, ..
                }
                | BodiesDef::Random {
                    shape, material, ..
                } => (shape, material),
                BodiesDef::Family(f) => {
                    let at = ["bodies", "Family(", "material"];
                    let m = material(&f.material, format!("{entry}.material"), &at)?;
                    let density = s.materials[m as usize].density.ok_or_else(|| {
                        self.err(
                            entry.clone(),
                            &["materials", &quoted(&f.material)],
                            format!(
                                "material `{}` of free bodies needs a density (kg/m^3)",
                                f.material
                            ),
                        )
                    })?;
                    families.push(self.spawn_family(
                        &mut sim,
                        k,
                        families.len(),
                        f,
                        m,
                        density,
                        &tilted,
                        &turn,
                    )?);
                    free_materials.extend(std::iter::repeat_n(m, f.count as usize));
                    continue;
                }
            };
            let at = ["bodies", &quoted(shape_name)];
            let m = material(material_name, entry.clone(), &at)?;
            let density = s.materials[m as usize].density.ok_or_else(|| {
                self.err(
                    entry.clone(),
                    &["materials", &quoted(material_name)],
                    format!("material `{material_name}` of free bodies needs a density (kg/m^3)"),
                )
            })?;
            let sh = shape(shape_name, entry.clone(), &at)?;
            if s.shapes
                .get(shape_name)
                .is_some_and(terrainfile::is_terrain)
            {
                return Err(self.err(
                    entry.clone(),
                    &at,
                    format!("shape `{shape_name}` is a terrain: only a support can have it"),
                ));
            }
            let key = (shape_name.clone(), m);
            if !free.contains_key(&key) {
                let mp = MassProperties::integrate(sh, density, 256);
                let i = mp.principal_inertia;
                if !(mp.mass > 0.0 && mp.mass.is_finite() && i.min() > 0.0 && i.max().is_finite()) {
                    return Err(self.err(
                        entry.clone(),
                        &["shapes", &quoted(shape_name)],
                        format!(
                            "shape `{shape_name}` of free bodies has no volume (mass {:e} kg, \
                             inertia {:?} kg m^2): a free body needs a solid shape",
                            mp.mass,
                            [i.x, i.y, i.z]
                        ),
                    ));
                }
                let to_principal = mp.principal_frame.inverse();
                let com = mp.centre_of_mass;
                let principal = sh.transformed(|v| to_principal * (v - com));
                free.insert(key.clone(), (sim.add_shape(principal), mp));
            }
            let (sref, mp) = free[&key];
            let inertia = Inertia {
                mass: mp.mass,
                principal: mp.principal_inertia,
            };
            // A body placed with orientation R in its shape's frame has principal orientation
            // R * principal_frame, and its centre of mass at position + R com.
            let place = |position: Vector, r: Rotation| {
                tilted(Pose {
                    position: position + r * mp.centre_of_mass,
                    orientation: r * mp.principal_frame,
                })
            };
            match def {
                BodiesDef::Body {
                    position,
                    orientation,
                    velocity,
                    angular_velocity,
                    ..
                } => {
                    let r = rotation(orientation).map_err(|e| self.err(entry.clone(), &at, e))?;
                    sim.spawn_body(
                        sref,
                        m,
                        place(v3(*position), r),
                        Velocity {
                            linear: turn(v3(*velocity)),
                            angular: turn(v3(*angular_velocity)),
                        },
                        inertia,
                    );
                    free_materials.push(m);
                }
                BodiesDef::Random {
                    count,
                    region,
                    seed,
                    max_attempts,
                    velocity,
                    ..
                } => {
                    let frame =
                        rotation(&region.frame).map_err(|e| self.err(entry.clone(), &at, e))?;
                    let bodies = pour::random_fill(
                        sh,
                        *count,
                        region,
                        frame,
                        *seed,
                        max_attempts.unwrap_or(10_000),
                    )
                    .map_err(|e| self.err(format!("{entry}.region"), &at, e))?;
                    sim.reserve_bodies(*count);
                    for (p, r) in bodies {
                        sim.spawn_body(
                            sref,
                            m,
                            place(p, r),
                            Velocity {
                                linear: turn(v3(*velocity)),
                                angular: Vector::zeros(),
                            },
                            inertia,
                        );
                        free_materials.push(m);
                    }
                }
                BodiesDef::Lattice {
                    origin,
                    spacing,
                    counts,
                    limit,
                    frame,
                    random_orientation_seed,
                    max_tilt_deg,
                    max_yaw_deg,
                    orientation,
                    stagger,
                    velocity,
                    ..
                } => {
                    let frame = rotation(frame).map_err(|e| self.err(entry.clone(), &at, e))?;
                    let base =
                        rotation(orientation).map_err(|e| self.err(entry.clone(), &at, e))?;
                    if let Some(t) = max_tilt_deg {
                        if !(0.0..=180.0).contains(t) {
                            return Err(self.err(
                                format!("{entry}.max_tilt_deg"),
                                &at,
                                format!("must be in [0, 180] degrees, got {t}"),
                            ));
                        }
                    }
                    if let Some(y) = max_yaw_deg {
                        if !(0.0..=180.0).contains(y) || max_tilt_deg.is_none() {
                            return Err(self.err(
                                format!("{entry}.max_yaw_deg"),
                                &at,
                                format!(
                                    "must be in [0, 180] degrees, with a max_tilt_deg, got {y}"
                                ),
                            ));
                        }
                    }
                    let mut rng = random_orientation_seed.map(rng::SplitMix64::new);
                    let max = limit.unwrap_or(u32::MAX) as u64;
                    let mut placed = 0u64;
                    let sites = counts.iter().map(|&c| c as u64).product::<u64>();
                    sim.reserve_bodies(sites.min(max).min(u32::MAX as u64) as u32);
                    // Layer by layer along the lattice's second axis, so that a `limit` leaves the
                    // last layer partly filled.
                    'sites: for b in 0..counts[1] {
                        for c in 0..counts[2] {
                            for a in 0..counts[0] {
                                if placed >= max {
                                    break 'sites;
                                }
                                let shift = if *stagger && b % 2 == 1 { 0.5 } else { 0.0 };
                                let offset = Vector::new(
                                    (a as Real + shift) * spacing[0],
                                    b as Real * spacing[1],
                                    (c as Real + shift) * spacing[2],
                                );
                                let random = match (rng.as_mut(), max_tilt_deg) {
                                    (Some(g), None) => g.rotation(),
                                    (Some(g), Some(t)) => g.yaw_tilt(
                                        max_yaw_deg.map(|y| y.to_radians()),
                                        t.to_radians(),
                                    ),
                                    (None, _) => Rotation::identity(),
                                };
                                let r = frame * random * base;
                                sim.spawn_body(
                                    sref,
                                    m,
                                    place(v3(*origin) + frame * offset, r),
                                    Velocity {
                                        linear: turn(v3(*velocity)),
                                        angular: Vector::zeros(),
                                    },
                                    inertia,
                                );
                                placed += 1;
                                free_materials.push(m);
                            }
                        }
                    }
                    if let Some(l) = limit {
                        if placed < *l as u64 {
                            return Err(self.err(
                                format!("{entry}.limit"),
                                &at,
                                format!(
                                    "the lattice has only {placed} sites, fewer than limit = {l}"
                                ),
                            ));
                        }
                    }
                }
                BodiesDef::Family(_) => unreachable!("families are placed above"),
            }
        }

        // Contact laws per material pair.
        let mut seen = HashMap::new();
        // In a preparation, its entries replace the run's for the pairs they name.
        let same = |a: &ContactDef, b: &ContactDef| {
            let key = |c: &ContactDef| {
                let (x, y) = (c.materials.0.clone(), c.materials.1.clone());
                if x <= y {
                    (x, y)
                } else {
                    (y, x)
                }
            };
            key(a) == key(b)
        };
        let contacts: Vec<&ContactDef> = match prep {
            None => s.contacts.iter().collect(),
            Some(p) => p
                .contacts
                .iter()
                .chain(
                    s.contacts
                        .iter()
                        .filter(|c| !p.contacts.iter().any(|o| same(o, c))),
                )
                .collect(),
        };
        for (k, c) in contacts.into_iter().enumerate() {
            let entry = format!("contacts[{k}]");
            // Every entry names its materials: the (k+1)-th `materials` is entry k's.
            let law_at = |k: usize| -> Vec<&str> {
                std::iter::once("contacts")
                    .chain(std::iter::repeat_n("materials", k + 1))
                    .collect()
            };
            let at = law_at(k);
            let a = material(&c.materials.0, format!("{entry}.materials"), &at)?;
            let b = material(&c.materials.1, format!("{entry}.materials"), &at)?;
            if let Some(prev) = seen.insert((a.min(b), a.max(b)), k) {
                return Err(self.err(
                    entry,
                    &at,
                    format!(
                        "materials ({}, {}) already have a law in contacts[{prev}]",
                        c.materials.0, c.materials.1
                    ),
                ));
            }
            let (name, spec) = c.spec().map_err(|e| {
                let field = if c.model.is_some() { "model" } else { "law" };
                let mut needles = at.clone();
                needles.push(field);
                self.err(format!("{entry}.{field}"), &needles, e)
            })?;
            let given =
                law_params(&c.params).map_err(|e| self.err(format!("{entry}.params"), &at, e))?;
            let law = talus_core::model::build_model(&spec, &given).map_err(|e| {
                // Point at the parameter named in the message, when there is one (a qualified
                // `slot.name` at its name inside the slot).
                let mut needles = at.clone();
                let named: Option<&str> = given
                    .keys()
                    .find(|p| e.contains(&format!("`{p}`")))
                    .map(|p| p.as_str());
                match named {
                    Some(p) => {
                        needles.push("params");
                        needles.extend(p.split('.'));
                    }
                    // An unknown part, or a refusal of the whole model: at `model` or `law`.
                    None => needles.push(if c.model.is_some() { "model" } else { "law" }),
                }
                let what = match &c.law {
                    Some(l) => format!("law `{l}`"),
                    None => format!("model `{name}`"),
                };
                self.err(
                    format!(
                        "{entry}{}",
                        named.map(|p| format!(".params.{p}")).unwrap_or_default()
                    ),
                    &needles,
                    format!("{what}: {e}"),
                )
            })?;
            sim.set_law(a, b, &name, law, c.share_stiffness);
        }
        // Every pair of materials that can meet needs a law: free-free and free-support.
        free_materials.sort_unstable();
        let lone = |m: u16| free_materials.iter().filter(|&&x| x == m).count() == 1;
        let lone: Vec<u16> = free_materials
            .iter()
            .copied()
            .filter(|&m| lone(m))
            .collect();
        free_materials.dedup();
        support_materials.sort_unstable();
        support_materials.dedup();
        for &a in &free_materials {
            for &b in free_materials.iter().chain(&support_materials) {
                let single_body = a == b && lone.contains(&a);
                if sim.law_name(a, b).is_none() && !single_body {
                    let (na, nb) = (&s.materials[a as usize].name, &s.materials[b as usize].name);
                    return Err(self.err(
                        "contacts".into(),
                        &["contacts"],
                        format!(
                            "no contact law for materials ({na}, {nb}): add an entry to `contacts`"
                        ),
                    ));
                }
            }
        }

        // Observers.
        let mut observers = Vec::new();
        for (k, o) in s.observers.iter().enumerate() {
            let entry = format!("observers[{k}]");
            let at = ["observers", &quoted(&o.name)];
            let given = match &o.params {
                Some(v) => {
                    numeric_map(v).map_err(|e| self.err(format!("{entry}.params"), &at, e))?
                }
                None => BTreeMap::new(),
            };
            observers.push(build_observer(&o.name, &given).map_err(|e| self.err(entry, &at, e))?);
        }

        let critical_dt = sim.critical_time_step();
        sim.check_time_step()
            .map_err(|e| self.err("dt".into(), &["dt"], e.to_string()))?;
        // The preparation has its own duration and rest criterion.
        let (duration, rest) = match prep {
            Some(p) => (p.duration, &p.stop_at_rest),
            None => (s.duration, &s.stop_at_rest),
        };
        let plan = RunPlan {
            duration,
            output_interval: s.output_interval,
            // Not at rest while the box is shaken.
            rest_threshold: rest
                .as_ref()
                .map(|r| (r.kinetic_energy, r.after_s.max(shaken_until.unwrap_or(0.0)))),
        };
        let watchdog = self.watchdog()?;
        Ok(Built {
            sim,
            observers,
            plan,
            critical_dt,
            watchdog,
            families,
        })
    }
}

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
