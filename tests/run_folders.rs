//! Run folders that cannot be mixed up: a run killed with SIGKILL and resumed from its last
//! checkpoint into its own folder ends with the outputs of the uninterrupted run, row for row;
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

/// heap-50 with a checkpoint every 0.05 s of its 0.4 s.
fn scenario() -> PathBuf {
    let text = std::fs::read_to_string(common::scenario_path("heap-50.ron")).unwrap();
    let path = std::env::temp_dir().join(format!("talus-folders-{}.ron", std::process::id()));
    std::fs::write(
        &path,
        text.replacen("dt: 1e-5,", "dt: 1e-5, checkpoint_interval: 0.05,", 1),
    )
    .unwrap();
    path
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
    std::thread::sleep(Duration::from_millis(100)); // a few samples past the checkpoint
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(
        !killed.join("final.json").exists(),
        "the run ended before it was killed: nothing was tested"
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
    for file in ["energy.csv", "final.json"] {
        let a = std::fs::read_to_string(straight.join(file)).unwrap();
        let b = std::fs::read_to_string(killed.join(file)).unwrap();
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
