//! Checkpoints given to `talus run --from` are checked in themselves and against the scenario
//! before the world is touched: damaged, inconsistent or foreign ones are refused with exit
//! code 2 and a message naming the file and the body, shape or ledger entry; none panics.

mod common;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-badck-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_from(scenario: &str, from: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["run", common::scenario_path(scenario).to_str().unwrap()])
        .args(["--from", from.to_str().unwrap(), "--quiet", "--out"])
        .arg(dir().join(from.file_stem().unwrap()))
        .output()
        .expect("talus runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A checkpoint of `scenario` after 2000 steps (bricks in flight), as a JSON value.
fn checkpoint(scenario: &str) -> Value {
    let mut b = common::build(scenario, &[]);
    b.sim.advance(2000, &mut []);
    let path = dir().join(format!("{scenario}.json"));
    talus_scenario::checkpoint::write(&path, &b.sim.snapshot()).unwrap();
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn refused(v: &Value, tag: &str, expect: &str) {
    let path = dir().join(format!("{tag}.json"));
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("checksum"); // edited by hand
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let (code, err) = run_from("heap-50.ron", &path);
    assert_eq!(code, 2, "{tag}: {err}");
    assert!(!err.contains("panicked"), "{tag}: {err}");
    assert!(err.contains(&format!("{tag}.json")), "{tag}: {err}");
    assert!(err.contains(expect), "{tag}: expected `{expect}` in: {err}");
}

#[test]
fn inconsistent_checkpoints_are_refused_naming_the_entry() {
    let good = checkpoint("heap-50.ron");
    let mut v = good.clone();
    v["ledger"]["dissipated"].as_array_mut().unwrap().pop();
    refused(&v, "short-ledger", "`dissipated` has 3 entries, expected 4");
    let mut v = good.clone();
    v["ledger"]["materials"] = 3.into();
    for _ in 0..5 {
        v["ledger"]["dissipated"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!([0.0, 0.0]));
    }
    refused(&v, "more-pairs", "ledger");
    // Body 1 is a brick (body 0 is the floor, spawned first).
    let brick = 1;
    assert!(good["bodies"][brick]["support"].is_null());
    for (field, value, tag, expect) in [
        (
            "mass",
            serde_json::json!(0.0),
            "mass-0",
            "bodies[1]: `mass` must be > 0 kg",
        ),
        (
            "mass",
            serde_json::json!(-1.0),
            "mass-neg",
            "bodies[1]: `mass`",
        ),
        (
            "inertia",
            serde_json::json!([1e-6, 0.0, 1e-6]),
            "inertia-0",
            "bodies[1]: `inertia`",
        ),
        (
            "orientation",
            serde_json::json!([0.0, 0.0, 0.0, 0.0]),
            "quat-0",
            "bodies[1]: the orientation",
        ),
        (
            "shape",
            serde_json::json!(7),
            "shape-7",
            "bodies[1]: shape 7 does not exist",
        ),
    ] {
        let mut v = good.clone();
        v["bodies"][brick][field] = value;
        refused(&v, tag, expect);
    }
    let mut v = good.clone();
    v["time"] = serde_json::json!(-1.0);
    refused(&v, "time-neg", "`time`");
    let mut v = good.clone();
    v["bodies"][brick]["position"] = serde_json::json!([0.0, null, 0.0]);
    refused(&v, "pos-null", "not a talus checkpoint");
}

#[test]
fn a_checkpoint_of_another_scenario_is_refused() {
    let other = checkpoint("brick-drop.ron");
    refused(&other, "other", "1 free bodies, the scenario 50");
}

#[test]
fn a_damaged_checkpoint_is_refused_by_its_checksum() {
    let mut b = common::build("heap-50.ron", &[]);
    b.sim.advance(2000, &mut []);
    let path = dir().join("damaged.json");
    talus_scenario::checkpoint::write(&path, &b.sim.snapshot()).unwrap();
    talus_scenario::checkpoint::read(&path).expect("an intact checkpoint reads");
    // Change one digit of a number: still valid JSON, different content.
    let text = std::fs::read_to_string(&path).unwrap();
    let at = text.find("\"time\":").unwrap() + 7;
    let at = at
        + text[at..]
            .find(|c: char| c.is_ascii_digit() && c != '0')
            .unwrap();
    let mut bytes = text.into_bytes();
    bytes[at] = if bytes[at] == b'9' {
        b'8'
    } else {
        bytes[at] + 1
    };
    std::fs::write(&path, bytes).unwrap();
    let (code, err) = run_from("heap-50.ron", &path);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("damaged checkpoint"), "{err}");
}

#[test]
fn restoring_a_checkpoint_does_not_grow_the_shape_table() {
    let mut b = common::build("heap-50.ron", &[]);
    b.sim.advance(500, &mut []);
    let first = b.sim.snapshot();
    let mut again = common::build("heap-50.ron", &[]);
    again.sim.restore(&first).unwrap();
    let second = again.sim.snapshot();
    again.sim.restore(&second).unwrap();
    // The brick and the board: two shapes, however many restarts.
    assert_eq!(first.shapes.len(), 2);
    assert_eq!(again.sim.snapshot().shapes.len(), 2);
}
