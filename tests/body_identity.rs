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
//! - In-process: every body is found by id before the first step, the removed gate's id names
//!   nothing and is not given again, and a restore keeps the ids.

mod common;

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

/// The rows of a CSV file after its header, each field as written (the shared reader checks
/// that every row has the header's number of fields and ends with its end of line).
fn rows(path: &Path) -> Vec<Vec<String>> {
    talus_csv::read::<Vec<String>>(path, Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .rows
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

/// Ids found in-process: every body by id before the first step, the removed gate's id gone
/// (and never given again), the same ids after a restore.
#[test]
fn bodies_are_found_by_id_before_the_first_step_and_after_a_restore() {
    use talus_core::{BodyId, Name, Pose, Support};
    let mut built = common::build("gate-release.ron", &[]);
    let sim = &mut built.sim;
    // Before any step (as when `Observer::start` runs): all 14 by id, the gate under id 1.
    for id in 0..14 {
        let e = sim
            .entity_of(BodyId(id))
            .expect("every id is found before a step");
        assert_eq!(sim.body_id(e), Some(BodyId(id)));
        assert_eq!(
            sim.world().get::<&Support>(e).is_ok(),
            id <= GATE,
            "id {id}"
        );
    }
    let gate = sim.entity_of(BodyId(GATE)).expect("gate");
    assert_eq!(sim.world().get::<&Name>(gate).unwrap().0, "gate");
    // Past the removal at 0.2 s: the gate's id names nothing, the others are unchanged.
    sim.advance(20_100, &mut []);
    assert!(sim.entity_of(BodyId(GATE)).is_none());
    let position = |sim: &talus_core::Simulation, id: u32| {
        let e = sim.entity_of(BodyId(id)).expect("still there");
        sim.world().get::<&Pose>(e).unwrap().position
    };
    let before: Vec<_> = BRICKS.map(|id| position(sim, id)).collect();
    // Restored into a fresh build of the scenario, the same ids name the same bodies.
    let snap = sim.snapshot();
    let mut again = common::build("gate-release.ron", &[]);
    again.sim.restore(&snap).expect("restores");
    assert!(again.sim.entity_of(BodyId(GATE)).is_none());
    let after: Vec<_> = BRICKS.map(|id| position(&again.sim, id)).collect();
    assert_eq!(before, after, "the same state under the same ids");
    // A body spawned after the restore gets a new id, not the gate's.
    let e = again.sim.entity_of(BodyId(2)).unwrap();
    let (shape, material, inertia) = {
        let w = again.sim.world();
        let shape = *w.get::<&talus_core::ShapeRef>(e).unwrap();
        let material = w.get::<&talus_core::Material>(e).unwrap().0;
        let inertia = *w.get::<&talus_core::Inertia>(e).unwrap();
        (shape, material, inertia)
    };
    let pose = Pose {
        position: talus_core::Vector::new(0.3, 0.1, 0.0),
        orientation: talus_core::Rotation::identity(),
    };
    let new = again
        .sim
        .spawn_body(shape, material, pose, Default::default(), inertia);
    assert_eq!(again.sim.body_id(new), Some(BodyId(14)));
}
