//! A sweep killed in the middle of a run goes on from that run's last checkpoint when started
//! again, and the run ends with the outputs of an uninterrupted sweep, row for row: a study of
//! hours is never sent back to the start of its run by the end of a session. Meanwhile
//! `--collect` compares the runs that have finished.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-sweep-resume-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// heap-50 with a checkpoint every 0.05 s of its 0.4 s, and a sweep of it: the base, then a
/// second variant (the same run under another name).
fn sweep_file(d: &Path) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/heap-50.ron");
    let text = std::fs::read_to_string(base).unwrap();
    let text = text.replacen("dt: 1e-5,", "dt: 1e-5, checkpoint_interval: 0.05,", 1);
    assert!(
        text.contains("checkpoint_interval"),
        "heap-50's dt line changed"
    );
    std::fs::write(d.join("heap.ron"), text).unwrap();
    let sweep = d.join("sweep.ron");
    std::fs::write(
        &sweep,
        r#"Sweep(name: "resume", base: "heap.ron",
            variants: [(name: "base"), (name: "again", set: {"duration": "0.4"})])"#,
    )
    .unwrap();
    sweep
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["sweep", file.to_str().unwrap(), "--jobs", "1", "--out"])
        .arg(out)
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_killed_sweep_resumes_its_run_from_the_checkpoint() {
    let d = dir("files");
    let file = sweep_file(&d);
    let straight = d.join("straight");
    let o = sweep(&file, &straight, &[]).wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let killed = d.join("killed");
    let mut child = sweep(&file, &killed, &[]);
    // Killed in the second run once its checkpoint is complete (its checksum is its last
    // member), before its end.
    let checkpoint = killed.join("again/checkpoint.json");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&checkpoint).is_ok_and(|t| t.ends_with("\"}")) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no checkpoint came");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    assert!(!child.wait().unwrap().success());
    assert!(
        !killed.join("again/summary.json").exists(),
        "the run ended before it was killed: nothing was tested"
    );
    let at = talus_scenario::checkpoint::read(&checkpoint).unwrap().time;

    // The finished run compared alone, the other named.
    let o = sweep(&file, &killed, &["--collect"])
        .wait_with_output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("comparing the 1 finished runs of 2; not finished: again"),
        "{err}"
    );
    let table = std::fs::read_to_string(killed.join("comparison.csv")).unwrap();
    assert_eq!(table.lines().count(), 2, "a header and the base: {table}");

    let o = sweep(&file, &killed, &[]).wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("1 of 2 runs already done"), "{err}");
    assert!(err.contains("`again` resumes from its checkpoint"), "{err}");
    assert!(err.contains(&format!("at t = {at} s")), "{err}");
    // The resumed run's energy series is the uninterrupted one's, every row to the last digit.
    let read = |p: PathBuf| std::fs::read_to_string(&p).unwrap();
    assert_eq!(
        read(straight.join("again/energy.csv")),
        read(killed.join("again/energy.csv"))
    );
    let _ = std::fs::remove_dir_all(&d);
}
