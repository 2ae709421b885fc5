//! Conformance suite for contact models: every law registered in `talus_core::law::contact_laws()`,
//! every registered part in a default composition (a normal part with the `coulomb-spring`
//! tangential part, a tangential part with the `bilinear` normal part, a rolling part with both),
//! and every composition a shipped scenario (`scenarios/**/*.ron`) uses, go through the same
//! checks with the representative parameters of their parts (`PartInfo::example`), so that a
//! new part is tested with no new test code.
//!
//! - declarations: every parameter has a unit and a meaning; the example builds;
//! - parameters outside their declared domain are refused;
//! - the stiffness share of the kinematics scales the quasi-static forces;
//! - a sphere hitting a board head-on, gravity off, rebounds at the law's own predicted
//!   restitution (`ContactLaw::predicted_restitution`), whatever the phase of the touch within
//!   the step, and the energy budget closes through the impact;
//! - a brick on an incline steeper than the friction angle slides at g (sin t - mu cos t), and
//!   sticks below it (`ContactLaw::friction_coefficient`);
//! - 20 bricks dropped in a heap close their energy budget at every output time;
//! - a model with a rolling part (`ContactLaw::rolling_coefficient`) decelerates a sphere rolling
//!   on a board at 5/7 mu_r g;
//! - in all these runs, every sub-contact has a finite, non-negative normal force within the
//!   Coulomb cap.
//!
//! Each test runs every law and reports all failures at once; the measured figures are printed
//! (`cargo test --release --test law_conformance -- --nocapture`).

use std::collections::BTreeMap;
use talus_core::geometry::{MassProperties, SpheroPolyhedron};
use talus_core::law::{contact_laws, ContactKinematics, ContactState};
use talus_core::model::{build_model, ModelSpec};
use talus_core::params::ParamSpec;
use talus_core::parts::{parts, Slot};
use talus_core::{
    ContactLaw, ContactResponse, Inertia, Pose, Real, Rotation, ShapeRef, Simulation,
    SolverSettings, SubContact, Vector, Velocity,
};

/// Time step of every run (s): the value the examples are meant for.
const DT: Real = 1e-5;
/// Gravity (m/s^2).
const G: Real = 9.81;
/// Density of the blocks (kg/m^3): the paper's clay bricks.
const DENSITY: Real = 1700.0;
/// Material indices.
const BLOCK: u16 = 0;
const BOARD: u16 = 1;

/// One model the suite runs: a registered law, a part in its default composition, or a
/// composition of a shipped scenario.
struct Case {
    name: String,
    spec: ModelSpec,
    /// The parts' examples merged.
    example: BTreeMap<String, Real>,
}

impl Case {
    fn new(name: String, spec: ModelSpec) -> Case {
        let example = spec
            .example_params()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        Case {
            name,
            spec,
            example,
        }
    }
    /// Every parameter of the model once.
    fn params(&self) -> Vec<ParamSpec> {
        let all = self
            .spec
            .params()
            .unwrap_or_else(|e| panic!("{}: {e}", self.name));
        all.into_iter().map(|(p, _)| p).collect()
    }
    fn build(&self, given: &BTreeMap<String, Real>) -> Result<Box<dyn ContactLaw>, String> {
        build_model(&self.spec, given)
    }
}

fn spec(normal: &str, tangential: &str, rolling: Option<&str>) -> ModelSpec {
    ModelSpec {
        normal: normal.into(),
        tangential: tangential.into(),
        rolling: rolling.map(str::to_string),
        twisting: None,
    }
}

/// The compositions the shipped scenarios use (`law:` or `model:`), from every file of
/// `scenarios/` that parses as a scenario (sweep and calibration files do not).
fn scenario_compositions() -> Vec<(String, ModelSpec)> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).expect("scenarios/").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "ron") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios"),
        &mut files,
    );
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let Ok(loaded) = talus_scenario::load(&f) else {
            continue;
        };
        let s = &loaded.scenario;
        let prep = s.preparation.iter().flat_map(|p| p.contacts.iter());
        for c in s.contacts.iter().chain(prep) {
            let (name, spec) = c.spec().unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            out.push((name, spec));
        }
    }
    out
}

fn laws() -> Vec<Case> {
    talus_plugins::link();
    let laws = contact_laws().expect("no law registered twice").to_vec();
    let names: Vec<_> = laws.iter().map(|p| p.name).collect();
    for expected in [
        "bilinear",
        "hertz-mindlin",
        "spring-dashpot",
        "walton-braun",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} not registered: {names:?}"
        );
    }
    let mut cases: Vec<Case> = laws
        .iter()
        .map(|p| Case::new(p.name.to_string(), p.spec()))
        .collect();
    let mut more: Vec<(String, ModelSpec)> = Vec::new();
    for n in parts(Slot::Normal) {
        more.push((String::new(), spec(n.name, "coulomb-spring", None)));
    }
    for t in parts(Slot::Tangential) {
        more.push((String::new(), spec("bilinear", t.name, None)));
    }
    for r in parts(Slot::Rolling) {
        more.push((
            String::new(),
            spec("bilinear", "coulomb-spring", Some(r.name)),
        ));
    }
    more.extend(scenario_compositions());
    for (_, s) in more {
        if !cases.iter().any(|c| c.spec == s) {
            cases.push(Case::new(s.name(), s));
        }
    }
    cases
}

fn law(p: &Case) -> Box<dyn ContactLaw> {
    p.build(&p.example)
        .unwrap_or_else(|e| panic!("the example of `{}` does not build: {e}", p.name))
}

/// Collects failures of every law, to report them all at once.
#[derive(Default)]
struct Verdict {
    failures: Vec<String>,
}

impl Verdict {
    fn check(&mut self, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.failures.push(what());
        }
    }
    fn done(self) {
        assert!(
            self.failures.is_empty(),
            "{} failure(s):\n  {}",
            self.failures.len(),
            self.failures.join("\n  ")
        );
    }
}

/// A simulation with the materials "block" and "board", the law of `p` between blocks and
/// between a block and a board, on one thread.
fn simulation(p: &Case, gravity: Vector) -> Simulation {
    let settings = SolverSettings {
        dt: DT,
        gravity,
        ..SolverSettings::default()
    };
    let mut sim = Simulation::new(settings, vec!["block".into(), "board".into()]).unwrap();
    sim.set_threads(1).unwrap();
    sim.set_law(BLOCK, BOARD, &p.name, law(p), false);
    sim.set_law(BLOCK, BLOCK, &p.name, law(p), false);
    sim
}

/// A fixed board (`length` along the downhill direction, 0.5 m wide, 1 mm sweep radius) through
/// the origin, tilted by `tilt` (rad) about z: downhill is (cos t, -sin t, 0).
fn add_board(sim: &mut Simulation, length: Real, tilt: Real) {
    let shape = sim.add_shape(SpheroPolyhedron::board(length, 0.5, 1e-3).unwrap());
    let pose = Pose {
        position: Vector::zeros(),
        orientation: Rotation::from_axis_angle(&Vector::z_axis(), -tilt),
    };
    sim.spawn_support("board", shape, BOARD, pose, Velocity::default(), None);
}

/// A free shape of the block material, moved into its principal frame once.
struct Block {
    shape: ShapeRef,
    mp: MassProperties,
}

impl Block {
    fn new(sim: &mut Simulation, shape: &SpheroPolyhedron) -> Block {
        let mp = MassProperties::integrate(shape, DENSITY, 256);
        let (to_principal, com) = (mp.principal_frame.inverse(), mp.centre_of_mass);
        let principal = shape.transformed(|v| to_principal * (v - com));
        Block {
            shape: sim.add_shape(principal),
            mp,
        }
    }

    /// Spawns it with its shape frame at `position`, turned by `r`, moving at `velocity`.
    fn spawn(&self, sim: &mut Simulation, position: Vector, r: Rotation, velocity: Vector) {
        self.spawn_turning(sim, position, r, velocity, Vector::zeros());
    }

    /// As [`Block::spawn`], turning at `angular` (rad/s, world frame).
    fn spawn_turning(
        &self,
        sim: &mut Simulation,
        position: Vector,
        r: Rotation,
        velocity: Vector,
        angular: Vector,
    ) {
        let pose = Pose {
            position: position + r * self.mp.centre_of_mass,
            orientation: r * self.mp.principal_frame,
        };
        let inertia = Inertia {
            mass: self.mp.mass,
            principal: self.mp.principal_inertia,
        };
        let v = Velocity {
            linear: velocity,
            angular,
        };
        sim.spawn_body(self.shape, BLOCK, pose, v, inertia);
    }
}

fn brick() -> SpheroPolyhedron {
    SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 1e-3).unwrap()
}

/// The one free body: (pose, velocity).
fn only_body(sim: &Simulation) -> (Pose, Velocity) {
    let mut q = sim.world().query::<(&Pose, &Velocity, &Inertia)>();
    let all: Vec<_> = q.iter().map(|(p, v, _)| (*p, *v)).collect();
    assert_eq!(all.len(), 1);
    all[0]
}

/// Checks every sub-contact mirrored in the world and every body: finite values, a non-negative
/// normal force, and `|ft| <= mu fn` when the law has a Coulomb coefficient. Returns the number
/// of active sub-contacts, or what is wrong.
fn sane(sim: &Simulation, mu: Option<Real>) -> Result<usize, String> {
    let mut n = 0;
    for c in sim.world().query::<&SubContact>().iter() {
        n += 1;
        let finite = c.normal_force.is_finite()
            && c.overlap.is_finite()
            && c.tangential_force.iter().all(|x| x.is_finite())
            && c.point.iter().all(|x| x.is_finite())
            && c.normal.iter().all(|x| x.is_finite());
        if !finite {
            return Err(format!(
                "t = {:.5} s: non-finite sub-contact {c:?}",
                sim.time()
            ));
        }
        if c.normal_force < 0.0 {
            return Err(format!(
                "t = {:.5} s: negative normal force {} N",
                sim.time(),
                c.normal_force
            ));
        }
        if let Some(mu) = mu {
            // The cap is applied to the force the law returns: only rounding may exceed it.
            let ft = c.tangential_force.norm();
            if ft > mu * c.normal_force * (1.0 + 1e-9) + 1e-15 {
                return Err(format!(
                    "t = {:.5} s: |ft| = {ft} N above mu fn = {} N",
                    sim.time(),
                    mu * c.normal_force
                ));
            }
        }
    }
    for (p, v) in sim.world().query::<(&Pose, &Velocity)>().iter() {
        let finite = p.position.iter().all(|x| x.is_finite())
            && p.orientation.coords.iter().all(|x| x.is_finite())
            && v.linear.iter().all(|x| x.is_finite())
            && v.angular.iter().all(|x| x.is_finite());
        if !finite {
            return Err(format!("t = {:.5} s: non-finite body state", sim.time()));
        }
    }
    Ok(n)
}

#[test]
fn every_law_declares_its_parameters_and_a_working_example() {
    let mut verdict = Verdict::default();
    for (slot, info) in Slot::ALL
        .iter()
        .flat_map(|s| parts(*s).into_iter().map(move |p| (*s, p)))
    {
        let name = format!("{} part {}", slot.name(), info.name);
        verdict.check(!info.summary.is_empty(), || format!("{name}: no summary"));
        for (k, s) in info.params.iter().enumerate() {
            verdict.check(!info.params[..k].iter().any(|o| o.name == s.name), || {
                format!("{name}.{}: declared twice", s.name)
            });
        }
        for (n, _) in info.example {
            verdict.check(info.params.iter().any(|s| s.name == *n), || {
                format!("{name}: example names undeclared parameter `{n}`")
            });
        }
    }
    for law in contact_laws().expect("no law registered twice") {
        verdict.check(!law.summary.is_empty(), || {
            format!("{}: no summary", law.name)
        });
    }
    for p in &laws() {
        let name = p.name.as_str();
        let params = p.params();
        for (k, s) in params.iter().enumerate() {
            verdict.check(!s.unit.is_empty() && !s.meaning.is_empty(), || {
                format!("{name}.{}: unit and meaning must be given", s.name)
            });
            verdict.check(!params[..k].iter().any(|o| o.name == s.name), || {
                format!("{name}.{}: declared twice with different meanings", s.name)
            });
            if let Some(d) = s.default {
                verdict.check(s.domain.contains(d), || {
                    format!("{name}.{}: default {d} outside {}", s.name, s.domain)
                });
            }
            let given = p.example.iter().find(|(n, _)| *n == s.name);
            verdict.check(given.is_some() || s.default.is_some(), || {
                format!("{name}.{}: required but missing from the example", s.name)
            });
            if let Some((_, v)) = given {
                verdict.check(s.domain.contains(*v), || {
                    format!("{name}.{}: example {v} outside {}", s.name, s.domain)
                });
            }
        }
        let built = match p.build(&p.example) {
            Ok(l) => l,
            Err(e) => {
                verdict
                    .failures
                    .push(format!("{name}: example refused: {e}"));
                continue;
            }
        };
        let k = built.max_stiffness();
        verdict.check(k > 0.0 && k.is_finite(), || {
            format!("{name}: max_stiffness {k} N/m")
        });
        if let Some(e) = built.predicted_restitution(7e-3, 1.0) {
            verdict.check(e > 0.0 && e <= 1.0, || {
                format!("{name}: predicted restitution {e} outside (0, 1]")
            });
        }
        if let Some(mu) = built.friction_coefficient() {
            verdict.check(mu >= 0.0 && mu.is_finite(), || format!("{name}: mu = {mu}"));
        }
        println!(
            "{name:<16} {} parameters, max_stiffness {k:.4e} N/m, restitution {:?}, mu {:?}",
            params.len(),
            built.predicted_restitution(7e-3, 1.0),
            built.friction_coefficient()
        );
    }
    verdict.done();
}

/// For every declared parameter whose domain is bounded, values at an excluded bound and clearly
/// beyond a bound are refused with a message that names the parameter; so are NaN, unknown
/// parameters and missing required ones.
#[test]
fn parameters_outside_their_domain_are_refused() {
    let mut verdict = Verdict::default();
    let mut tried = 0;
    for p in &laws() {
        let name = p.name.as_str();
        for s in p.params() {
            let d = s.domain;
            let mut bad = vec![Real::NAN];
            if d.min.is_finite() {
                bad.push(d.min - 1.0 - d.min.abs());
                if !d.min_inclusive {
                    bad.push(d.min);
                }
            }
            if d.max.is_finite() {
                bad.push(d.max + 1.0 + d.max.abs());
                if !d.max_inclusive {
                    bad.push(d.max);
                }
            }
            for v in bad {
                tried += 1;
                let mut given = p.example.clone();
                given.insert(s.name.to_string(), v);
                match p.build(&given) {
                    Ok(_) => verdict
                        .failures
                        .push(format!("{name}.{} = {v} accepted (domain {d})", s.name)),
                    Err(e) => verdict.check(e.contains(&format!("`{}`", s.name)), || {
                        format!("{name}.{} = {v}: message does not name it: {e}", s.name)
                    }),
                }
            }
            if s.default.is_none() {
                let mut given = p.example.clone();
                given.remove(s.name);
                verdict.check(p.build(&given).is_err(), || {
                    format!("{name}: built without required `{}`", s.name)
                });
            }
        }
        let mut given = p.example.clone();
        given.insert("no_such_parameter".into(), 1.0);
        verdict.check(p.build(&given).is_err(), || {
            format!("{name}: unknown parameter accepted")
        });
    }
    println!("{tried} out-of-domain values tried");
    verdict.done();
}

/// Drives a law by hand, quasi-statically (dt = 1 s, so that any rate-dependent term is below
/// 1e-6 of the elastic one): loading to 10 um of overlap in 200 steps, then 50 nm of tangential
/// sliding, well below the Coulomb cap. Returns (normal force, tangential force) in N.
fn quasi_static(law: &dyn ContactLaw, share: Real) -> (Real, Real) {
    let (steps, h_end, dt) = (200, 1e-5, 1.0);
    let mut st = ContactState::default();
    let mut kin = ContactKinematics {
        overlap: 0.0,
        normal: Vector::y(),
        relative_velocity: Vector::new(0.0, -h_end / steps as Real / dt, 0.0),
        dt,
        effective_mass: 6.25e-3,
        radii: [1e-3, 1e-3],
        stiffness_share: share,
        ..ContactKinematics::head_on(0.0, 0.0)
    };
    let mut r = ContactResponse::default();
    for k in 1..=steps {
        kin.overlap = h_end * k as Real / steps as Real;
        r = law.respond(&kin, &mut st);
    }
    kin.relative_velocity = Vector::new(1e-9 / dt, 0.0, 0.0);
    for _ in 0..50 {
        r = law.respond(&kin, &mut st);
    }
    (r.force.y, Vector::new(r.force.x, 0.0, r.force.z).norm())
}

/// The stiffness share (1/N among the N points of a pair) multiplies the stiffnesses: at
/// quasi-static rates the normal and tangential forces of a point scale with it.
#[test]
fn stiffness_share_scales_the_quasi_static_forces() {
    let mut verdict = Verdict::default();
    for p in &laws() {
        let l = law(p);
        let (fn1, ft1) = quasi_static(l.as_ref(), 1.0);
        let (fn4, ft4) = quasi_static(l.as_ref(), 0.25);
        println!(
            "{:<16} full share: fn {fn1:.5e} N, ft {ft1:.5e} N; share 1/4: ratios {:.7}, {:.7}",
            p.name,
            fn4 / fn1,
            ft4 / ft1
        );
        // Rate-dependent terms are below 1e-6 of the elastic ones at these rates; 1e-5 leaves
        // margin for them and for rounding.
        verdict.check(fn1 > 0.0 && (fn4 / fn1 - 0.25).abs() < 1e-5, || {
            format!("{}: normal force ratio {} at share 1/4", p.name, fn4 / fn1)
        });
        verdict.check(ft1 > 0.0 && (ft4 / ft1 - 0.25).abs() < 1e-5, || {
            format!(
                "{}: tangential force ratio {} at share 1/4",
                p.name,
                ft4 / ft1
            )
        });
    }
    verdict.done();
}

/// What one impact gave.
struct Impact {
    /// Rebound over impact speed.
    ratio: Real,
    steps_in_contact: u64,
    /// Largest overlap (m).
    max_overlap: Real,
    /// Largest |budget - initial| during the run, over the impact energy.
    balance_during: Real,
    /// |budget - initial| once the sphere has left, over the impact energy.
    balance_after: Real,
}

/// A 10 mm sphere hits the board head-on at `v0` (m/s), gravity off; the touch falls at the
/// fraction `phase` of a step. Runs step by step until the sphere has left the board.
fn impact(p: &Case, v0: Real, phase: Real) -> Result<(Impact, Real), String> {
    let mut sim = simulation(p, Vector::zeros());
    add_board(&mut sim, 0.5, 0.0);
    let ball = Block::new(&mut sim, &SpheroPolyhedron::sphere(0.01).unwrap());
    // Touching height: sphere radius + board radius; start 10 steps of flight above it.
    let gap = (10.0 + phase) * v0 * DT;
    let start = Vector::new(0.0, 0.011 + gap, 0.0);
    ball.spawn(
        &mut sim,
        start,
        Rotation::identity(),
        Vector::new(0.0, -v0, 0.0),
    );
    sim.check_time_step().map_err(|e| e.to_string())?;
    let e0 = sim.budget().total();
    let ke0 = 0.5 * ball.mp.mass * v0 * v0;
    let mu = law(p).friction_coefficient();
    let (mut steps_in_contact, mut max_overlap, mut balance_during) = (0, 0.0f64, 0.0f64);
    loop {
        sim.advance(1, &mut []);
        let n = sane(&sim, mu)?;
        balance_during = balance_during.max((sim.budget().total() - e0).abs() / ke0);
        if n > 0 {
            steps_in_contact += 1;
            for c in sim.world().query::<&SubContact>().iter() {
                max_overlap = max_overlap.max(c.overlap);
            }
        } else if steps_in_contact > 0 {
            break;
        }
        if sim.time() > 0.05 {
            return Err("the sphere did not leave the board within 50 ms".into());
        }
    }
    let balance_after = (sim.budget().total() - e0).abs() / ke0;
    let (_, v) = only_body(&sim);
    if v.linear.x.abs() + v.linear.z.abs() > 1e-9 * v0 {
        return Err(format!(
            "head-on impact left a lateral velocity {:?}",
            v.linear
        ));
    }
    Ok((
        Impact {
            ratio: v.linear.y / v0,
            steps_in_contact,
            max_overlap,
            balance_during,
            balance_after,
        },
        ball.mp.mass,
    ))
}

/// Rebound speed over impact speed equals the law's prediction. Tolerance 1e-3: velocity-Verlet
/// errs on the rebound at second order in omega dt, about 0.04 here ((omega dt)^2 = 2e-3, with
/// prefactors measured below 0.3 for a 1-DOF oscillator of each law), and the touch is put at
/// three phases within the step, which a first-order error in the treatment of a law's force
/// onset would show as a spread of several 1e-3.
///
/// Energy: once the sphere has left, the budget must close to 1e-9 of the impact energy: for one
/// body on one point the trapezoid work along the approach telescopes exactly with the kinetic
/// energy of velocity-Verlet, so only rounding remains. During the contact the kinetic energy
/// carries the integrator's shadow term `|F|^2 dt^2 / (8 m)`, at most `k m v0^2 dt^2 / (8 m)`,
/// i.e. `(k_max / m) dt^2 / 4` of the impact energy with the law's `max_stiffness`: allowed
/// with a factor 1.5.
#[test]
fn single_normal_impact_rebounds_at_the_predicted_restitution() {
    let mut verdict = Verdict::default();
    let v0 = 1.0;
    for p in &laws() {
        let mut worst = 0.0f64;
        let mut line = format!("{:<16}", p.name);
        for phase in [0.1, 0.5, 0.9] {
            let (imp, m) = match impact(p, v0, phase) {
                Ok(x) => x,
                Err(e) => {
                    verdict.failures.push(format!("{}: {e}", p.name));
                    continue;
                }
            };
            let predicted = law(p).predicted_restitution(m, v0);
            match predicted {
                Some(e) => {
                    worst = worst.max((imp.ratio - e).abs());
                    verdict.check((imp.ratio - e).abs() < 1e-3, || {
                        format!(
                            "{} (phase {phase}): rebound ratio {:.6}, predicted {e:.6}",
                            p.name, imp.ratio
                        )
                    });
                    line += &format!(" | e {:.6} (pred {e:.6})", imp.ratio);
                }
                None => {
                    println!(
                        "{}: no predicted restitution; checking 0 < e <= 1 only",
                        p.name
                    );
                    verdict.check(imp.ratio > 0.0 && imp.ratio <= 1.0 + 1e-3, || {
                        format!("{}: rebound ratio {}", p.name, imp.ratio)
                    });
                    line += &format!(" | e {:.6}", imp.ratio);
                }
            }
            let shadow = 1.5 * law(p).max_stiffness() / m * DT * DT / 4.0;
            verdict.check(
                imp.balance_during < shadow && imp.balance_after < 1e-9,
                || {
                    format!(
                    "{} (phase {phase}): energy balance error {:.2e} during the impact (allowed \
                     {shadow:.2e}), {:.2e} after, of the impact energy",
                    p.name, imp.balance_during, imp.balance_after
                )
                },
            );
            line += &format!(
                " {} steps, h_max {:.3e} m, balance {:.1e} / {:.0e}",
                imp.steps_in_contact, imp.max_overlap, imp.balance_during, imp.balance_after
            );
        }
        println!("{line} | worst |e - pred| {worst:.2e}");
    }
    verdict.done();
}

/// The overlap (m) at which a fresh sub-contact of `law`, loaded quasi-statically, carries
/// `load` (N): bisection on [0, 1 mm] of the force after a slow loading from zero.
fn static_overlap(law: &dyn ContactLaw, load: Real, mass: Real) -> Result<Real, String> {
    let force = |h: Real| {
        let mut st = ContactState::default();
        let mut r = ContactResponse::default();
        for k in 1..=50 {
            let kin = ContactKinematics {
                overlap: h * k as Real / 50.0,
                normal: Vector::y(),
                relative_velocity: Vector::new(0.0, -h / 50.0, 0.0),
                dt: 1.0,
                effective_mass: mass,
                radii: [1e-3, 1e-3],
                stiffness_share: 1.0,
                ..ContactKinematics::head_on(0.0, 0.0)
            };
            r = law.respond(&kin, &mut st);
        }
        r.force.y
    };
    let (mut lo, mut hi) = (0.0, 1e-3);
    if force(hi) < load {
        return Err(format!("carries less than {load} N at 1 mm of overlap"));
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < load {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// A brick lying flat on a board tilted by `tilt` (rad), 0.3 m uphill of the centre, released at
/// rest with each of its four corners at the overlap that carries a quarter of the normal weight
/// (the test is about the Coulomb cap, not about how a law damps a drop: a law without damping
/// of small oscillations, such as Walton-Braun on its unloading line, would keep the bounce of
/// a drop from zero overlap, about half the static force, and ratchet down the slope).
/// Returns the downhill acceleration between 0.05 and 0.2 s (m/s^2), the displacement along the
/// slope (m) and the speed (m/s) at 0.2 s.
fn incline(p: &Case, tilt: Real) -> Result<(Real, Real, Real), String> {
    let mu = law(p).friction_coefficient();
    let mut sim = simulation(p, Vector::new(0.0, -G, 0.0));
    add_board(&mut sim, 2.0, tilt);
    let b = Block::new(&mut sim, &brick());
    let down = Vector::new(tilt.cos(), -tilt.sin(), 0.0);
    let up_normal = Vector::new(tilt.sin(), tilt.cos(), 0.0);
    let h = static_overlap(law(p).as_ref(), b.mp.mass * G * tilt.cos() / 4.0, b.mp.mass)?;
    // Touching: half the 8 mm thickness plus the board's 1 mm radius along the normal, less the
    // static overlap; the long side downhill, the thickness along the normal.
    let start = -down * 0.3 + up_normal * (0.005 - h);
    let r = Rotation::from_axis_angle(&Vector::z_axis(), -tilt)
        * Rotation::from_axis_angle(&Vector::x_axis(), -std::f64::consts::FRAC_PI_2);
    b.spawn(&mut sim, start, r, Vector::zeros());
    sim.check_time_step().map_err(|e| e.to_string())?;
    let x0 = only_body(&sim).0.position;
    let mut v1 = 0.0;
    for chunk in 1..=20 {
        sim.advance(1000, &mut []);
        sane(&sim, mu)?;
        if chunk == 5 {
            v1 = only_body(&sim).1.linear.dot(&down);
        }
    }
    let (pose, vel) = only_body(&sim);
    let v2 = vel.linear.dot(&down);
    Ok((
        (v2 - v1) / 0.15,
        (pose.position - x0).dot(&down),
        vel.linear.norm(),
    ))
}

/// Above the friction angle (by 20 deg) the brick slides at g (sin t - mu cos t) within 2 %: the
/// settling of its four points on the board in the first 0.05 s is left out, and what remains is
/// the oscillation of the contact forces, which averages out over the 0.15 s of measurement.
/// Below it (by 5 deg) it sticks: in 0.2 s it creeps by less than 10 um (the elastic
/// deflection of the tangential springs, m g sin t / (4 kt), is below 1 um for the examples) and
/// moves at less than 1 mm/s.
#[test]
fn brick_slides_above_and_sticks_below_the_friction_angle() {
    let mut verdict = Verdict::default();
    for p in &laws() {
        let Some(mu) = law(p).friction_coefficient() else {
            println!("{}: no Coulomb coefficient; incline checks skipped", p.name);
            continue;
        };
        let phi = mu.atan();
        let slide = phi + 20f64.to_radians();
        let stick = (phi - 5f64.to_radians()).max(0.0);
        let expected = G * (slide.sin() - mu * slide.cos());
        match incline(p, slide) {
            Ok((a, _, _)) => {
                println!(
                    "{:<16} slides at {:.2} deg: a = {a:.4} m/s2, expected {expected:.4} \
                     ({:+.3} %)",
                    p.name,
                    slide.to_degrees(),
                    100.0 * (a / expected - 1.0)
                );
                verdict.check((a - expected).abs() < 0.02 * expected, || {
                    format!(
                        "{}: a = {a} m/s2 at {:.2} deg, expected {expected}",
                        p.name,
                        slide.to_degrees()
                    )
                });
            }
            Err(e) => verdict.failures.push(format!("{} (slide): {e}", p.name)),
        }
        match incline(p, stick) {
            Ok((_, slid, speed)) => {
                println!(
                    "{:<16} sticks at {:.2} deg: slid {slid:.3e} m, speed {speed:.3e} m/s",
                    p.name,
                    stick.to_degrees()
                );
                verdict.check(slid.abs() < 1e-5 && speed < 1e-3, || {
                    format!(
                        "{}: at {:.2} deg slid {slid} m, speed {speed} m/s",
                        p.name,
                        stick.to_degrees()
                    )
                });
            }
            Err(e) => verdict.failures.push(format!("{} (stick): {e}", p.name)),
        }
    }
    verdict.done();
}

/// 20 randomly oriented bricks, 2 x 5 x 2 sites 36 mm apart (no overlap whatever the
/// orientation), dropped from 30 to 174 mm onto a board, for 0.5 s. At every output time (5 ms)
/// |potential + kinetic + stored + dissipated - initial| < 1e-3 of the initial potential energy:
/// the trapezoid work along the approach is exact for one point (see the impact test), and what
/// is left comes from the contact frame turning within a step and the shadow kinetic energy of
/// the integrator, second order in dt (measured about 2e-4 for every law here). The heap must
/// also do something: most of its energy dissipated, by both mechanisms.
#[test]
fn heap_of_20_bricks_closes_its_energy_budget() {
    let mut verdict = Verdict::default();
    for p in &laws() {
        let mu = law(p).friction_coefficient();
        let mut sim = simulation(p, Vector::new(0.0, -G, 0.0));
        add_board(&mut sim, 1.0, 0.0);
        let b = Block::new(&mut sim, &brick());
        let mut rng = talus_scenario::rng::SplitMix64::new(1);
        for k in 0..2 {
            for j in 0..5 {
                for i in 0..2 {
                    let at = Vector::new(-0.018, 0.03, -0.018)
                        + Vector::new(i as Real, j as Real, k as Real) * 0.036;
                    b.spawn(&mut sim, at, rng.rotation(), Vector::zeros());
                }
            }
        }
        if let Err(e) = sim.check_time_step() {
            verdict.failures.push(format!("{}: {e}", p.name));
            continue;
        }
        let start = sim.budget();
        let (e0, pe0) = (start.total(), start.potential);
        let (mut worst, mut max_contacts, mut broken) = (0.0f64, 0, None);
        while sim.time() < 0.5 - 0.5 * DT {
            sim.advance(500, &mut []);
            match sane(&sim, mu) {
                Ok(n) => max_contacts = max_contacts.max(n),
                Err(e) => {
                    broken = Some(e);
                    break;
                }
            }
            worst = worst.max((sim.budget().total() - e0).abs() / pe0);
        }
        if let Some(e) = broken {
            verdict.failures.push(format!("{}: {e}", p.name));
            continue;
        }
        let end = sim.budget();
        let (normal, friction): (Real, Real) = end
            .dissipation
            .iter()
            .fold((0.0, 0.0), |(n, f), d| (n + d.normal, f + d.friction));
        println!(
            "{:<16} heap: worst balance error {worst:.2e} of PE0 = {pe0:.4} J; dissipated \
             {:.1} % (normal {normal:.4} J, friction {friction:.4} J); kinetic left {:.2e} J; \
             up to {max_contacts} sub-contacts",
            p.name,
            100.0 * end.dissipated() / pe0,
            end.kinetic_total()
        );
        verdict.check(worst < 1e-3, || {
            format!(
                "{}: energy balance error {worst:.3e} of the initial potential",
                p.name
            )
        });
        verdict.check(
            end.dissipated() > 0.5 * pe0 && normal > 0.0 && friction > 0.0,
            || {
                format!(
                "{}: the heap dissipated only normal {normal} J, friction {friction} J of {pe0} J",
                p.name
            )
            },
        );
        verdict.check(max_contacts > 20, || {
            format!("{}: only {max_contacts} sub-contacts at most", p.name)
        });
    }
    verdict.done();
}

/// A 10 mm sphere launched rolling without slip at 0.35 m/s on a horizontal board, at the
/// overlap that carries its weight, decelerates at 5/7 mu_r g (rolling moment mu_r R fn, R* = R
/// on a face; (m + I / R^2) a = mu_r m g) between 0.05 and 0.3 s, within 2 % (tests/rolling.rs
/// measures 0.03 % for the shipped parts; the margin covers the normal force's oscillation
/// about m g for normal parts without damping); models without a rolling part are skipped.
#[test]
fn rolling_sphere_decelerates_at_the_rolling_coefficient() {
    let mut verdict = Verdict::default();
    for p in &laws() {
        let Some(mu_r) = law(p).rolling_coefficient() else {
            continue;
        };
        let mut sim = simulation(p, Vector::new(0.0, -G, 0.0));
        add_board(&mut sim, 2.0, 0.0);
        let ball = Block::new(&mut sim, &SpheroPolyhedron::sphere(0.01).unwrap());
        let weight = ball.mp.mass * G;
        let h = match static_overlap(law(p).as_ref(), weight, ball.mp.mass) {
            Ok(h) => h,
            Err(e) => {
                verdict.failures.push(format!("{}: {e}", p.name));
                continue;
            }
        };
        let v0 = 0.35;
        ball.spawn_turning(
            &mut sim,
            Vector::new(-0.3, 0.011 - h, 0.0),
            Rotation::identity(),
            Vector::new(v0, 0.0, 0.0),
            Vector::new(0.0, 0.0, -v0 / 0.01),
        );
        sim.advance(5_000, &mut []);
        let v1 = only_body(&sim).1.linear.x;
        sim.advance(25_000, &mut []);
        let v2 = only_body(&sim).1.linear.x;
        if let Err(e) = sane(&sim, law(p).friction_coefficient()) {
            verdict.failures.push(format!("{}: {e}", p.name));
            continue;
        }
        let a = -(v2 - v1) / 0.25;
        let expected = 5.0 / 7.0 * mu_r * G;
        println!(
            "{:<16} rolling: deceleration {a:.5} m/s2, 5/7 mu_r g = {expected:.5} ({:+.3} %)",
            p.name,
            100.0 * (a / expected - 1.0)
        );
        verdict.check((a - expected).abs() < 0.02 * expected, || {
            format!(
                "{}: rolling deceleration {a} m/s2, expected {expected}",
                p.name
            )
        });
    }
    verdict.done();
}
