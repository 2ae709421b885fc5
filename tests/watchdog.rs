//! The watchdog stops a run that is no longer physical, with a diagnostic naming the bodies and
//! the time, before anything non-finite is written: a brick far too fast for the Verlet margin,
//! a brick starting inside the board, bricks started interpenetrating, a brick sinking through
//! a soft contact, a brick leaving the domain. A scenario may make it warn instead.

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
fn nothing_non_finite(out: &Path) {
    for e in std::fs::read_dir(out).into_iter().flatten().flatten() {
        let path = e.path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for bad in ["NaN", "inf"] {
            assert!(!text.contains(bad), "{} holds {bad}", path.display());
        }
        if text.contains("\"format\":\"talus-checkpoint\"") {
            talus_scenario::checkpoint::read(&path).expect("a checkpoint that reads back");
        }
    }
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
    nothing_non_finite(&out);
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
    // kn = 10 N/m: the brick (6.3 g) falling 50 mm sinks by about sqrt(2 m g h / kn) = 25 mm,
    // far beyond the 1 mm sweeping radius.
    let path = edited(
        "brick-drop.ron",
        &[("params: (kn: 1e5,", "params: (kn: 10.0,")],
        "soft",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, STOPPED, "{err}");
    assert!(err.contains("watchdog (overlap)"), "{err}");
    assert!(err.contains("bodies 0 and 1 overlap by"), "{err}");
    let snap = talus_scenario::checkpoint::read(&out.join("watchdog.json")).expect("readable");
    assert!(snap.time > 0.0);
    nothing_non_finite(&out);
    // Warned instead of stopped when the scenario says so: the run goes to its end.
    let path = edited(
        "brick-drop.ron",
        &[
            ("params: (kn: 1e5,", "params: (kn: 10.0,"),
            (
                "duration: 0.25,",
                "duration: 0.15, watchdog: (action: Warn),",
            ),
        ],
        "soft-warn",
    );
    let (code, err, out) = run(&path);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.matches("warning: watchdog (overlap)").count(),
        1,
        "{err}"
    );
    assert!(out.join("final.json").exists());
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
}
