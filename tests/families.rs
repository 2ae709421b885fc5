//! Families of blocks in a run (docs/geometry.md, "Families of blocks"): two families of mixed
//! shapes and sizes (scenarios/test-family-small.ron) are settled by the preparation, released
//! on the slope and run to rest by `talus run` with the energy budget closed; `summary.json`
//! holds the laws and what was drawn; the report's deposit weighs the blocks by mass, checked
//! against the centre computed here from the last frame. Bad families are refused with their
//! place in the file.

mod common;

use std::path::Path;

#[test]
fn a_mixed_family_is_poured_released_and_measured_by_volume() {
    talus_plugins::link();
    let dir = std::env::temp_dir().join(format!("talus-families-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let code = talus::run::run(
        &common::scenario_path("test-family-small.ron"),
        &talus::run::RunOptions {
            out: Some(dir.clone()),
            quiet: true,
            ..Default::default()
        },
    );
    // The watchdog (overlaps at the start and after every step, energy, speed) stops a run
    // that fails a check: success means none tripped.
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    assert!(dir.join("prepared.json").exists(), "the preparation ran");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["at_rest"], true, "{summary}");
    // The heap of 50 bricks closes to a few 1e-4 of the energy released; 1e-2 leaves room for
    // the sharper corners of hulls and stays ten times below the watchdog's 0.1.
    let err = summary["energy_balance_error"].as_f64().unwrap();
    assert!(err < 1e-2, "energy balance error {err}");

    // The families as asked and as drawn.
    let fam = summary["families"].as_array().unwrap();
    assert_eq!(fam.len(), 2);
    assert_eq!(fam[0]["realised"]["count"], 40);
    assert_eq!(fam[1]["realised"]["count"], 15);
    assert_eq!(fam[0]["size"]["LogNormal"]["median"], 0.012);
    assert_eq!(fam[1]["kind"], "Box");
    let d = &fam[0]["realised"]["size_m"];
    assert!(d["min"].as_f64().unwrap() >= 0.008 && d["max"].as_f64().unwrap() <= 0.016);
    let mass: f64 = fam
        .iter()
        .map(|f| f["realised"]["mass_kg"].as_f64().unwrap())
        .sum();
    let slabs = fam[1]["realised"]["mass_kg"].as_f64().unwrap();
    assert!(
        slabs > 0.6 * mass,
        "the slabs hold most of the mass: {slabs} of {mass} kg"
    );

    // The deposit from the last frame, by hand: the centre weighs each kept block by its mass
    // (its volume at one density), not each block once.
    let frames = talus_obs_frames::list_frames(&dir).unwrap();
    let shapes = talus_obs_frames::read_shapes(&dir).unwrap();
    assert_eq!(shapes.shapes.len(), 55, "one shape per block");
    let last = talus_obs_frames::read_frame(&frames[frames.len() - 1].path).unwrap();
    let bodies = talus_report::deposit::bricks(&last, &shapes).unwrap();
    let total: f64 = bodies.iter().map(|b| b.mass).sum();
    assert!(
        (total - mass).abs() < 1e-9 * mass,
        "{total} against {mass} kg"
    );
    let kept = talus_report::deposit::select_bodies(&bodies, &Default::default());
    let (mut m, mut mx, mut n, mut nx) = (0.0, 0.0, 0.0, 0.0);
    for (b, _) in bodies.iter().zip(&kept).filter(|(_, &k)| k) {
        m += b.mass;
        mx += b.mass * b.centre[0];
        n += 1.0;
        nx += b.centre[0];
    }
    let deposit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("deposit.json")).unwrap()).unwrap();
    let x_cm = deposit["X_CM_cm"].as_f64().unwrap();
    assert!(
        (x_cm - 100.0 * mx / m).abs() < 1e-9,
        "X_CM {x_cm} against {}",
        100.0 * mx / m
    );
    // The case tells the weightings apart: by count the centre would be elsewhere.
    assert!(
        (x_cm - 100.0 * nx / n).abs() > 0.5,
        "by mass {x_cm} cm, by count {} cm",
        100.0 * nx / n
    );
    let kept_kg = deposit["mass_kept_kg"].as_f64().unwrap();
    let out_kg = deposit["mass_excluded_kg"].as_f64().unwrap();
    assert!((kept_kg - m).abs() < 1e-9 * m && (kept_kg + out_kg - mass).abs() < 1e-9 * mass);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The error of building `bodies: [family]` in a small scenario.
fn build_error(family: &str) -> String {
    let text = format!(
        "Scenario(name: \"t\", dt: 1e-5, duration: 0.1, output_interval: 0.1,\n\
         materials: [(name: \"rock\", density: 2600.0), (name: \"forex\")],\n\
         shapes: {{ \"board\": Board(length: 1.0, width: 1.0, radius: 0.001) }},\n\
         supports: [(name: \"floor\", shape: \"board\", material: \"forex\", position: (0, 0, 0))],\n\
         bodies: [\n{family}\n],\n\
         contacts: [\n\
         (materials: (\"rock\", \"forex\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.5, kt_over_kn: 0.4, mu: 0.5)),\n\
         (materials: (\"rock\", \"rock\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.5, kt_over_kn: 0.4, mu: 0.5))])"
    );
    talus_plugins::link();
    match talus_scenario::parse(&text, Path::new("t.ron")).and_then(|l| l.build()) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_families_are_refused_with_their_place() {
    let ok = "Family(material: \"rock\", count: 8, seed: 1, kind: Hull(points: 8),\n\
              size: Fixed(0.02), rounding: 0.1, origin: (0, 0.05, 0), spacing: (0.05, 0.05, 0.05),\n\
              counts: (2, 2, 2))";
    assert_eq!(build_error(ok), "");
    for (from, to, want) in [
        ("Fixed(0.02)", "LogNormal(median: 0.02, sigma: -1)", "t.ron:7:1: bodies[0].size: LogNormal"),
        ("Fixed(0.02)", "Uniform(min: 0.03, max: 0.02)", "t.ron:7:1: bodies[0].size: Uniform(min: 0.03"),
        ("rounding: 0.1", "rounding: 0.1, elongation: Fixed(1.5)", "t.ron:7:35: bodies[0].elongation: Fixed(1.5): expected a ratio in (0, 1]"),
        (
            "rounding: 0.1",
            "rounding: 0.1, flatness: LogNormal(median: 0.5, sigma: 0.1)",
            "t.ron:7:35: bodies[0].flatness: a ratio cannot be LogNormal",
        ),
        ("rounding: 0.1", "rounding: 0.5", "t.ron:7:20: bodies[0].rounding: expected a fraction"),
        ("rounding: 0.1", "rounding: 0.0", "t.ron:7:20: bodies[0].rounding: blocks with no sweeping radius"),
        ("points: 8", "points: 3", "t.ron:6:45: bodies[0].kind: Hull(points: 3)"),
        ("counts: (2, 2, 2)", "counts: (2, 2, 1)", "t.ron:8:1: bodies[0].counts: the lattice [2, 2, 1] has 4 sites, fewer than the 8 blocks"),
        (
            "spacing: (0.05, 0.05, 0.05)",
            "spacing: (0.05, 0.02, 0.05)",
            "t.ron:7:57: bodies[0].spacing: spacing 0.02 m along the lattice axis y is less than \
             the largest drawn block's bounding diameter",
        ),
        ("origin: (0, 0.05, 0)", "origin: (0, inf, 0)", "t.ron:7:35: bodies[0].origin: `origin` must be three finite numbers"),
        ("material: \"rock\"", "material: \"forex\"", "t.ron:2:53: bodies[0]: material `forex` of free bodies needs a density"),
        ("material: \"rock\"", "material: \"clay\"", "t.ron:6:8: bodies[0].material: unknown material `clay`"),
    ] {
        let e = build_error(&ok.replace(from, to));
        assert!(e.contains(want), "{to}: {e}");
    }
}
