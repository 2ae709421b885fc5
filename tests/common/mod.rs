//! Helpers shared by the validation tests: load a scenario of `scenarios/`, optionally edited,
//! build it, and read bodies back.
#![allow(dead_code)]

use std::path::PathBuf;
use talus_core::{Inertia, Pose, Simulation, Vector, Velocity};
use talus_scenario::{Built, Loaded};

/// Path of a scenario shipped in `scenarios/`.
pub fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// Loads `scenarios/<name>` with each `(from, to)` text replacement applied (each must match).
pub fn load(name: &str, edits: &[(&str, &str)]) -> Loaded {
    talus_plugins::link();
    let path = scenario_path(name);
    let mut text = std::fs::read_to_string(&path).expect("scenario file");
    for (from, to) in edits {
        assert!(text.contains(from), "`{from}` not in {name}");
        text = text.replace(from, to);
    }
    talus_scenario::parse(&text, &path).expect("scenario parses")
}

/// Loads and builds.
pub fn build(name: &str, edits: &[(&str, &str)]) -> Built {
    load(name, edits).build().expect("scenario builds")
}

/// The one free body of a simulation: (pose, velocity, inertia).
pub fn only_body(sim: &Simulation) -> (Pose, Velocity, Inertia) {
    let mut q = sim.world().query::<(&Pose, &Velocity, &Inertia)>();
    let all: Vec<_> = q.iter().map(|(p, v, i)| (*p, *v, *i)).collect();
    assert_eq!(all.len(), 1, "expected one free body");
    all[0]
}

/// Whether any sub-contact is active.
pub fn touching(sim: &Simulation) -> bool {
    sim.subcontact_counts().1 > 0
}

/// Velocity of the only body, component along `dir`.
pub fn speed_along(sim: &Simulation, dir: &Vector) -> f64 {
    only_body(sim).1.linear.dot(dir)
}

/// Runs the `talus` command with `args`: its exit code and what it wrote on stderr.
pub fn talus(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .output()
        .expect("talus runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
