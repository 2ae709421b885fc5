//! Stable body identities in the observers' files, on `scenarios/gate-release.ron`: 12 bricks
//! pressed against a gate that is removed at t = 0.2 s, which renumbers the solver's bodies and
//! ends the gate's contacts with elastic energy still stored in them. Ids: floor 0, gate 1,
//! bricks 2 to 13 (spawn order).
//! - The `body-dissipation` observer's per-body energies, summed, are the ledger's dissipation
//!   per mechanism, and no support is credited (its rule gives a support nothing).
//! - After the removal, the files still name the floor 0 and the bricks 2 to 13.
//! - A run restarted from the checkpoint at t = 0.3 s writes the same ids for the same bodies:
//!   identical frames, the same impact events, and per-body energies that continue the first
//!   run's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const FLOOR: u32 = 0;
const GATE: u32 = 1;
const BRICKS: std::ops::RangeInclusive<u32> = 2..=13;

/// Runs `talus run` on the gate scenario into `out` (with extra arguments).
fn run(out: &Path, extra: &[&str]) {
    let _ = std::fs::remove_dir_all(out);
    let scenario = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/gate-release.ron");
    let status = Command::new(env!("CARGO_BIN_EXE_talus"))
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .status()
        .expect("talus runs");
    assert!(status.success(), "talus run {extra:?} failed");
}

/// The rows of a CSV file after its header, split at commas.
fn rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|e| panic!("`{s}`: {e}"))
}

/// `body-dissipation.csv` at time `t` (s): body id -> [normal, friction] (J).
fn per_body_at(dir: &Path, t: f64) -> BTreeMap<u32, [f64; 2]> {
    rows(&dir.join("body-dissipation.csv"))
        .iter()
        .filter(|r| (num(&r[0]) - t).abs() < 1e-6)
        .map(|r| (num(&r[1]) as u32, [num(&r[2]), num(&r[3])]))
        .collect()
}

/// The ledger at the end of a run, from `summary.json`: [normal, friction] (J) over all pairs.
fn ledger(dir: &Path) -> [f64; 2] {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary is JSON");
    let mut sum = [0.0; 2];
    for d in v["final_budget"]["dissipation"].as_array().expect("pairs") {
        sum[0] += d["normal"].as_f64().expect("normal");
        sum[1] += d["friction"].as_f64().expect("friction");
    }
    sum
}

/// Every row of impacts.csv: (time, x, y, z, body_i, body_j, support_i, support_j) as text, and
/// the parsed time.
fn events(dir: &Path) -> Vec<(f64, Vec<String>)> {
    rows(&dir.join("impacts.csv"))
        .into_iter()
        .map(|r| (num(&r[0]), r[..8].to_vec()))
        .collect()
}

#[test]
fn body_ids_hold_through_a_gate_removal_and_a_restart() {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let (first, second) = (tmp.join("ids-gate"), tmp.join("ids-gate-restart"));
    run(&first, &[]);

    // The per-body split adds up to the ledger. The two sums add the same step energies in
    // different orders (per body here, per chunk and class in the ledger) over some 10^5
    // sub-contact steps, each rounding at 1e-16 relative: 1e-9 is well above that and far below
    // any energy credited twice or lost (a brick's share is about 1e-3 of the total).
    let end = per_body_at(&first, 0.35);
    let book = ledger(&first);
    for m in 0..2 {
        let sum: f64 = end.values().map(|e| e[m]).sum();
        assert!(
            (sum - book[m]).abs() <= 1e-9 * book[m],
            "mechanism {m}: bodies {sum:e} J, ledger {:e} J",
            book[m]
        );
    }
    assert!(
        end.keys().all(|id| BRICKS.contains(id)),
        "only bricks are credited: {:?}",
        end.keys()
    );

    // The gate's contacts ended with it: logged at the step after t = 0.2 s under the gate's id.
    let ev = events(&first);
    let at_removal: Vec<_> = ev
        .iter()
        .filter(|(t, r)| (0.2..0.2001).contains(t) && r[4] == GATE.to_string())
        .collect();
    assert!(
        !at_removal.is_empty(),
        "the gate held bricks when it was removed"
    );
    // After the removal, only the floor is a support and the bricks keep their ids.
    for (t, r) in ev.iter().filter(|(t, _)| *t > 0.2001) {
        let (i, j) = (num(&r[4]) as u32, num(&r[5]) as u32);
        assert!(i == FLOOR || BRICKS.contains(&i), "t = {t}: body {i}");
        assert!(BRICKS.contains(&j), "t = {t}: body {j}");
        assert_eq!(
            r[6],
            u8::from(i == FLOOR).to_string(),
            "t = {t}: support flag"
        );
        assert_eq!(r[7], "0", "t = {t}: support flag of j");
    }

    // Restart from the checkpoint written at t = 0.3 s (the gate already gone).
    run(
        &second,
        &[
            "--from",
            first.join("checkpoint.json").to_str().expect("utf-8"),
        ],
    );
    // The continuation is bit-identical, so the frames are the same bytes: same ids, same
    // states.
    for frame in ["frame-00300.csv", "frame-00350.csv"] {
        let a = std::fs::read(first.join("frames").join(frame)).expect("first run's frame");
        let b = std::fs::read(second.join("frames").join(frame)).expect("restart's frame");
        assert!(a == b, "{frame} differs after the restart");
    }
    // The same impact events (time, point, ids, flags) between 0.3 and 0.35 s.
    let window = |ev: Vec<(f64, Vec<String>)>| -> Vec<Vec<String>> {
        ev.into_iter()
            .filter(|(t, _)| *t > 0.3 && *t <= 0.35)
            .map(|(_, r)| r)
            .collect()
    };
    let (a, b) = (window(ev), window(events(&second)));
    assert!(!a.is_empty(), "some contact ends between 0.3 and 0.35 s");
    assert_eq!(a, b, "impact events after the restart");
    // What each body dissipated from 0.3 to 0.35 s, by id, in both runs. The restarted run sums
    // from zero what the first added to its total: the difference of the first run's two sums
    // rounds at 1e-16 of the total, hence the bound relative to the total.
    let (from, to, again) = (
        per_body_at(&first, 0.3),
        per_body_at(&first, 0.35),
        per_body_at(&second, 0.35),
    );
    let scale = book[0] + book[1];
    for (id, e) in &to {
        let d = from.get(id).copied().unwrap_or_default();
        let r = again.get(id).copied().unwrap_or_default();
        for m in 0..2 {
            assert!(
                ((e[m] - d[m]) - r[m]).abs() <= 1e-9 * scale,
                "body {id}, mechanism {m}: {:e} J in the first run, {:e} J after the restart",
                e[m] - d[m],
                r[m]
            );
        }
    }
}
