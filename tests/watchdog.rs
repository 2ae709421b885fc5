//! The watchdog stops a run that is no longer physical, with a diagnostic naming the bodies and
//! the time, before anything non-finite is written: a brick far too fast for the Verlet margin
//! (at the start, and at the very step it becomes so), a brick starting inside the board, bricks
//! started interpenetrating, a brick sinking through a soft contact, a brick leaving the domain
//! (at the step it does), a state made non-finite. A scenario may make it warn instead.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Exit code of a run the watchdog stopped.
const STOPPED: i32 = 3;

fn edited(name: &str, edits: &[(&str, &str)], tag: &str) -> PathBuf {
    let mut text = std::fs::read_to_string(common::scenario_path(name)).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "`{from}` not in {name}");
        text = text.replacen(from, to, 1);
    }
    let dir = std::env::temp_dir().join(format!("talus-watchdog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

fn run(path: &Path) -> (i32, String, PathBuf) {
    let out = path.with_extension("out");
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["run", path.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .output()
        .expect("talus runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

/// No output file holds a NaN or an infinity (as CSV writes them), and every checkpoint reads
/// back (its reader refuses the `null` JSON writes for them).
/// No file of a stopped run holds a non-finite number, and its checkpoints read back; among them
/// the state at the trip (`watchdog.json`) when the run took a step (a run refused before its
/// first step keeps none: its state is the scenario's).
fn nothing_non_finite(out: &Path, stepped: bool) {
    let mut checkpoints = Vec::new();
    for e in std::fs::read_dir(out).into_iter().flatten().flatten() {
        let path = e.path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for bad in ["NaN", "inf"] {
            assert!(!text.contains(bad), "{} holds {bad}", path.display());
        }
        if text.contains("\"format\":\"talus-checkpoint\"") {
            talus_scenario::checkpoint::read(&path).expect("a checkpoint that reads back");
            checkpoints.push(e.file_name().to_string_lossy().into_owned());
        }
    }
    assert_eq!(
        checkpoints.iter().any(|n| n == "watchdog.json"),
        stepped,
        "the state at the trip in {}: {checkpoints:?}",
        out.display()
    );
}

/// The brick drop on a contact of kn = 10 N/m, with `(from, to)` edited as well.
fn soft_drop(more: (&str, &str), tag: &str) -> PathBuf {
    edited(
        "brick-drop.ron",
        &[("params: (kn: 1e5,", "params: (kn: 10.0,"), more],
        tag,
    )
}

/// When the soft drop's overlap passes 0.98 of the 2 mm sum of the radii (s). Closed form:
/// contact after a free fall of h = 50 mm, at t0 = sqrt(2h/g), speed v0 = g t0; then the
/// overlap x grows as v0 t + g t^2 / 2 less the spring's k x^2 t^2 / (2m)-order correction
/// (about 1 % over 2 mm), so it passes 0.98 x 2 mm at t0 + t1.
fn soft_overlap_time() -> f64 {
    let (g, h, x) = (9.81_f64, 0.05, 0.98 * 2e-3);
    let (t0, v0) = ((2.0 * h / g).sqrt(), (2.0 * g * h).sqrt());
    let t1 = (-v0 + (v0 * v0 + 2.0 * g * x).sqrt()) / g;
    t0 + t1
}

const BRICK_AT: &str = "position: (0.0, 0.055, 0.0)";

#[test]
fn a_brick_too_fast_for_the_margin_is_stopped_before_the_first_step() {
    // 1e4 m/s: 0.1 m per step of 1e-5 s, twenty times the 5 mm margin.
    let path = edited(
        "brick-drop.ron",
        &[(
            BRICK_AT,
            "position: (0.0, 0.055, 0.0), velocity: (0, -1e4, 0)",
        )],
        "fast",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(
        err.contains("watchdog (step) at t = 0 s: body 1 moves"),
        "{err}"
    );
    assert!(err.contains("before the first step"), "{err}");
    nothing_non_finite(&out, false);
}

#[test]
fn bodies_starting_inside_one_another_are_reported_before_the_first_step() {
    let path = edited(
        "brick-drop.ron",
        &[(BRICK_AT, "position: (0.0, 0.0, 0.0)")],
        "in-board",
    );
    let (code, err, _) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(
        err.contains("the centre of body 1") && err.contains("inside body 0"),
        "{err}"
    );
    // Layers 10 mm apart for bricks 31 mm long: the randomly turned bricks cut each other.
    let path = edited(
        "heap-50.ron",
        &[(
            "spacing: (0.036, 0.036, 0.036)",
            "spacing: (0.036, 0.01, 0.036)",
        )],
        "close",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(err.contains("(overlap) at t = 0 s"), "{err}");
    assert!(!out.join("energy.csv").exists(), "nothing ran");
}

#[test]
fn a_brick_sinking_through_a_soft_contact_is_stopped_with_a_readable_checkpoint() {
    // kn = 10 N/m: the brick (6.3 g) falling 50 mm would sink by about sqrt(2 m g h / kn) =
    // 25 mm, far beyond the 2 mm at which its core meets the board's (1 mm + 1 mm radii).
    // Outputs every 50 ms: the 0.2 mm before the cores meet are crossed in 0.2 ms, between two
    // outputs, so only the check after every step can stop it.
    let path = soft_drop(("output_interval: 1e-3,", "output_interval: 0.05,"), "soft");
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(err.contains("watchdog (overlap)"), "{err}");
    assert!(err.contains("bodies 0 and 1 overlap by"), "{err}");
    let expected = (soft_overlap_time() / 1e-5).ceil() as i64;
    let step: i64 = err
        .split("(after step ")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no step in {err}"));
    assert!(
        (step - expected).abs() <= 5,
        "stopped after step {step}, expected {expected} ({err})"
    );
    let snap = talus_scenario::checkpoint::read(&out.join("watchdog.json")).expect("readable");
    assert!(snap.time > 0.0);
    nothing_non_finite(&out, true);
    // Warned instead of stopped when the scenario says so: the run goes to its end.
    let out = soft_drop_warned("(action: Warn)", "soft-warn");
    assert!(out.join("final.json").exists());
}

/// The soft drop run for 0.15 s with the given watchdog section: it ends, with the overlap
/// check's warning printed once; its output folder.
fn soft_drop_warned(watchdog: &str, tag: &str) -> PathBuf {
    let edit = format!("duration: 0.15, watchdog: {watchdog},");
    let (code, err, out) = run(&soft_drop(("duration: 0.25,", &edit), tag));
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.matches("warning: watchdog (overlap)").count(),
        1,
        "{err}"
    );
    out
}

#[test]
fn an_overlap_that_only_warns_is_recorded_while_the_other_checks_still_stop() {
    // The soft contact above, its overlap check warning only: the run goes on, and summary.json
    // says when the overlap first passed 0.98 of the sum of the radii (the closed form above)
    // and how deep it went (never beyond 1, where the cores meet and the contact is lost).
    let out = soft_drop_warned("(overlap_action: Warn)", "soft-overlap-warn");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rec = &summary["deepest_overlap"];
    let first = rec["first_beyond_at"]
        .as_f64()
        .expect("a first step beyond");
    let expected = soft_overlap_time();
    assert!(
        (first - expected).abs() <= 5e-5,
        "first beyond at {first} s, expected {expected} s"
    );
    let deepest = rec["deepest"].as_f64().unwrap();
    assert!((0.98..=1.0).contains(&deepest), "deepest {deepest}");
    // The cores meet 0.04 mm further, crossed at about 1 m/s in a few steps: then the contact
    // is gone and the brick falls through, so only a few steps are beyond.
    let beyond = rec["steps_beyond"].as_u64().unwrap();
    assert!((1..=20).contains(&beyond), "{beyond} steps beyond");
    assert_eq!(summary["overlap_threshold"].as_f64(), Some(0.98));
    // The four vertex contacts of the flat brick ended at that depth, in one step or a few,
    // after the overlap passed the threshold: counted as lost.
    let ended = rec["ended_beyond"].as_u64().unwrap();
    assert!(
        (1..=4).contains(&ended),
        "{ended} steps with a contact lost"
    );
    assert!(rec["first_ended_beyond_at"].as_f64().unwrap() > first);
    // The same drop on the scenario's own contact (kn = 1e5 N/m) rebounds: its contacts end
    // as they separate, at no depth.
    let (code, err, out) = run(&edited("brick-drop.ron", &[], "stiff"));
    assert_eq!(code, 0, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rec = &summary["deepest_overlap"];
    assert_eq!(rec["ended_beyond"].as_u64(), Some(0), "{rec}");
    assert_eq!(rec["steps_beyond"].as_u64(), Some(0), "{rec}");
    // The domain check still stops the run: the brick that fell through leaves a domain whose
    // floor is 0.1 m below the board, at t = 0.178 s, before the first output time (0.2 s), so
    // its stop replaces the overlap's warning still waiting for that output.
    let warn_domain = "watchdog: (overlap_action: Warn, domain: ((-1, -0.1, -1), (1, 1, 1))),";
    let path = soft_drop(
        (
            "output_interval: 1e-3,",
            &format!("output_interval: 0.2, {warn_domain}"),
        ),
        "soft-overlap-warn-domain",
    );
    let (code, err, _) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(err.contains("watchdog (domain)"), "{err}");
}

#[test]
fn a_brick_leaving_the_domain_is_stopped() {
    // The brick falls below y = 0.02 m, the floor of this domain, before it reaches the board.
    let path = edited(
        "brick-drop.ron",
        &[(
            "duration: 0.25,",
            "duration: 0.25, watchdog: (domain: ((-1, 0.02, -1), (1, 1, 1))),",
        )],
        "domain",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(
        err.contains("watchdog (domain)") && err.contains("body 1 at"),
        "{err}"
    );
    talus_scenario::checkpoint::read(&out.join("watchdog.json")).expect("readable");
    // In free fall from y0 = 0.055 m the centre passes below 0.02 m after
    // t = sqrt(2 x 0.035 m / 9.81 m/s2) = 0.0844723 s: velocity Verlet is exact under constant
    // gravity, so at the end of step 8448 (8447.23 steps of 1e-5 s), not at the next output time.
    assert!(err.contains("(after step 8448)"), "{err}");
    // The last good state is the output before it (every 1e-3 s), readable and resumable.
    let good = talus_scenario::checkpoint::read(&out.join("last-good.json")).expect("readable");
    assert!(
        (good.time - 0.084).abs() < 1e-9,
        "last good at {} s",
        good.time
    );
    assert!(good.run.is_some(), "it carries its run record");
}

#[test]
fn a_brick_becoming_too_fast_is_stopped_at_that_step_before_it_passes_the_board() {
    // Under 1e7 m/s2 the half-step velocity of step n is g dt (n - 1/2): it passes the margin
    // per step (5 mm / 1e-5 s = 500 m/s) at step 6 (550 m/s), when the brick has fallen
    // g (6 dt)^2 / 2 = 18 mm of its 50 mm to the board. The next output time (1e-3 s) would find
    // it 5 m below the board.
    let path = edited(
        "brick-drop.ron",
        &[("dt: 1e-5,", "dt: 1e-5, gravity: (0.0, -1e7, 0.0),")],
        "accelerated",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(
        err.contains("watchdog (step)") && err.contains("body 1 moves"),
        "{err}"
    );
    assert!(err.contains("(after step 6)"), "{err}");
    let at_trip = talus_scenario::checkpoint::read(&out.join("watchdog.json")).expect("readable");
    let y = at_trip.bodies[1].position[1];
    assert!(
        (y - (0.055 - 0.018)).abs() < 1e-9,
        "the brick at y = {y} m, above the board"
    );
    let good = talus_scenario::checkpoint::read(&out.join("last-good.json")).expect("readable");
    assert_eq!(
        good.time, 0.0,
        "no output time before the trip: the start state"
    );
    nothing_non_finite(&out, true);
}

#[test]
fn a_state_made_non_finite_stops_the_step_loop_at_the_next_step() {
    use talus_core::watchdog::{Watchdog, WatchdogSettings};
    let mut b = common::build("brick-drop.ron", &[]);
    let dog = Watchdog::new(WatchdogSettings::default(), &b.sim);
    b.sim.set_step_guard(Some(dog.step_guard(&b.sim)));
    b.sim.advance(10, &mut []);
    assert!(b.sim.take_step_alarm().is_none(), "a free fall passes");
    // A NaN put into the world behind the scenario's checks (as a faulty plugin could).
    let brick = (b
        .sim
        .world()
        .query::<(talus_core::hecs::Entity, &talus_core::Inertia)>()
        .iter())
    .map(|(e, _)| e)
    .next()
    .unwrap();
    b.sim
        .world_mut()
        .get::<&mut talus_core::Velocity>(brick)
        .unwrap()
        .linear
        .x = f64::NAN;
    b.sim.advance(1000, &mut []);
    assert_eq!(
        b.sim.steps(),
        11,
        "stopped at the first step after the fault"
    );
    let alarm = b.sim.take_step_alarm().expect("an alarm");
    assert_eq!((alarm.check, alarm.step), ("non-finite", 11));
    let trip = dog.check_alarm(&b.sim, &alarm);
    assert!(
        trip.message
            .contains("body 1 has a state that is not finite"),
        "{trip}"
    );
    assert!(!trip.finite);
}

#[test]
fn bodies_starting_inside_a_terrain_are_reported_before_the_first_step() {
    // The board as a flat raster of 1 cm cells (5000 triangles, core at y = 0, swept by 1 mm):
    // the start check searches it through its hierarchy, near each body only.
    let raster = "\"board\": UndulatedRaster(length: 0.5, width: 0.5, cell: 0.01, amplitude: 0.0, \
                  wavelength: 1.0, radius: 0.001)";
    let board = "\"board\": Board(length: 0.5, width: 0.5, radius: 0.001)";
    let at = |y: &str| format!("position: (0.0, {y}, 0.0)");
    let short = ("duration: 0.25,", "duration: 0.005,");
    // Centre on the surface: inside the terrain's rounding.
    let inside = at("0.0");
    let path = edited(
        "brick-drop.ron",
        &[(board, raster), (BRICK_AT, &inside), short],
        "in-terrain",
    );
    let (code, err, _) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(
        err.contains("the centre of body 1") && err.contains("inside body 0"),
        "{err}"
    );
    // The brick's core 0.02 mm above the terrain's: an overlap of 1.98 mm, over 0.98 of the
    // two roundings (1.96 mm).
    let sunk = at("0.00302");
    let path = edited(
        "brick-drop.ron",
        &[(board, raster), (BRICK_AT, &sunk), short],
        "sunk-in-terrain",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(err.contains("(overlap) at t = 0 s"), "{err}");
    assert!(err.contains("before the first step"), "{err}");
    assert!(!out.join("energy.csv").exists(), "nothing ran");
    // Overlapping by 0.5 mm, under the limit: it starts (and is pushed out).
    let touching = at("0.0045");
    let path = edited(
        "brick-drop.ron",
        &[(board, raster), (BRICK_AT, &touching), short],
        "on-terrain",
    );
    let (code, err, _) = run(&path);
    assert_eq!(code, 0, "{err}");
}
