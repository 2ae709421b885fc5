//! Run folders that cannot be mixed up: a run killed with SIGKILL and resumed from its last
//! checkpoint into its own folder ends with the outputs of the uninterrupted run, row for row,
//! for every observer (energy, front, slices, impacts, body dissipation, frames, VTK, fields);
//! a second run into a folder in use is refused with the holder's process id.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-folders-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every observer, each with outputs that grow.
const OBSERVERS: &str = r#"observers: [(name: "energy"), (name: "front", params: (min_bricks: 5)),
    (name: "slices", params: (x_min: -0.3, x_max: 0.3, width: 0.05)), (name: "impacts"),
    (name: "body-dissipation", params: (interval: 0.02)), (name: "frames", params: (interval: 0.02)),
    (name: "vtk", params: (interval: 0.05)),
    (name: "fields", params: (interval: 0.1, x_min: -0.15, x_max: 0.15, y_min: -0.02, y_max: 0.3, cell: 0.03, half_width: 0.1))],"#;

/// The files they write.
const FILES: &[&str] = &[
    "energy.csv",
    "final.json",
    "front.csv",
    "slices.csv",
    "impacts.csv",
    "body-dissipation.csv",
    "frames/index.csv",
    "frames/shapes.json",
    "bodies.pvd",
    "fields/fields.pvd",
];

/// heap-50 with a checkpoint every 0.05 s of its 0.4 s, and every observer that resumes.
fn scenario() -> PathBuf {
    let text = std::fs::read_to_string(common::scenario_path("heap-50.ron")).unwrap();
    let path = std::env::temp_dir().join(format!("talus-folders-{}.ron", std::process::id()));
    let text = text
        .replacen("dt: 1e-5,", "dt: 1e-5, checkpoint_interval: 0.05,", 1)
        .replacen(r#"observers: [(name: "energy")],"#, OBSERVERS, 1);
    assert!(text.contains("frames"), "heap-50's observers line changed");
    std::fs::write(&path, text).unwrap();
    path
}

/// The names of the files in a folder of a run, sorted.
fn files_in(run: &Path, folder: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(run.join(folder))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

use common::talus;

fn run(scenario: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec![
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ];
    args.extend_from_slice(extra);
    talus(&args)
}

#[test]
fn a_killed_run_resumed_into_its_folder_ends_with_the_uninterrupted_outputs() {
    let scenario = scenario();
    let straight = dir("straight");
    let (code, err) = run(&scenario, &straight, &[]);
    assert_eq!(code, 0, "{err}");

    let killed = dir("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["run", scenario.to_str().unwrap(), "--out"])
        .arg(&killed)
        .args(["--quiet", "--threads", "2"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a checkpoint is complete (its checksum is its last member), before the end.
    let checkpoint = killed.join("checkpoint.json");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&checkpoint).is_ok_and(|t| t.ends_with("\"}")) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no checkpoint came");
        std::thread::sleep(Duration::from_millis(5));
    }
    // Then once the front observer has written a row past it (polled, not slept for: on a
    // loaded machine 100 ms may pass without a step), so that there are rows to drop.
    let past = || -> Option<bool> {
        let at = talus_scenario::checkpoint::read(&checkpoint).ok()?.time;
        let front = std::fs::read_to_string(killed.join("front.csv")).ok()?;
        let complete = &front[..front.rfind('\n')? + 1];
        let last = talus_obs_front::parse(complete, "front.csv")
            .ok()?
            .last()?
            .time;
        Some(last > at)
    };
    while past() != Some(true) && !killed.join("final.json").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no row came past the checkpoint"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(
        !killed.join("final.json").exists(),
        "the run ended before it was killed: nothing was tested"
    );

    // The killed run wrote past its checkpoint: the resume must drop those rows.
    let at = talus_scenario::checkpoint::read(&checkpoint).unwrap().time;
    let front = std::fs::read_to_string(killed.join("front.csv")).unwrap();
    let last = talus_obs_front::parse(&front, "front.csv")
        .unwrap()
        .last()
        .unwrap()
        .time;
    assert!(
        last > at,
        "front.csv ends at {last} s, the checkpoint is at {at} s"
    );
    let (code, err) = run(
        &scenario,
        &killed,
        &["--from", checkpoint.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("no longer runs"),
        "the stale lock is reported: {err}"
    );
    assert!(err.contains("resuming"), "{err}");
    let frames = files_in(&straight, "frames");
    assert!(
        frames.len() > 20,
        "frames every 0.02 s of 0.4 s: {frames:?}"
    );
    assert_eq!(frames, files_in(&killed, "frames"), "the same frame files");
    let frames = frames.iter().map(|f| format!("frames/{f}"));
    // The VTK files (compressed) and the fields' maps, byte for byte.
    for folder in ["vtk", "fields"] {
        let names = files_in(&straight, folder);
        assert!(names.len() > 4, "{folder}: {names:?}");
        assert_eq!(names, files_in(&killed, folder), "the same {folder} files");
        for f in names {
            let (a, b) = (straight.join(folder).join(&f), killed.join(folder).join(&f));
            assert!(
                std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
                "{folder}/{f} differs"
            );
        }
    }
    for file in FILES.iter().map(|f| f.to_string()).chain(frames) {
        let a = std::fs::read_to_string(straight.join(&file)).unwrap();
        let b = std::fs::read_to_string(killed.join(&file)).unwrap();
        assert!(
            a.lines().count() > 1 || file.ends_with(".json"),
            "{file} holds rows"
        );
        assert_eq!(a.lines().count(), b.lines().count(), "{file}: rows");
        for (k, (x, y)) in a.lines().zip(b.lines()).enumerate() {
            assert_eq!(x, y, "{file}: row {k} differs");
        }
    }
    // The summary's balance error covers the whole run in both.
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let (a, b) = (summary(&straight), summary(&killed));
    for key in ["energy_balance_error", "steps", "simulated_s", "bricks"] {
        assert_eq!(a[key], b[key], "summary `{key}`");
    }
    // The last checkpoint is at the end (0.4 s): resuming from it again is refused.
    let (code, err) = run(
        &scenario,
        &killed,
        &["--from", checkpoint.to_str().unwrap()],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nothing left to run"), "{err}");
}

#[test]
fn a_folder_in_use_is_refused_with_the_holders_pid() {
    let out = dir("locked");
    std::fs::create_dir_all(&out).unwrap();
    // This test's own process: alive while the run is tried.
    let me = std::process::id();
    std::fs::write(out.join("talus.lock"), format!("{me}\n")).unwrap();
    let (code, err) = run(&scenario(), &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("process {me}")), "{err}");
    assert!(!out.join("energy.csv").exists(), "nothing was written");
}
