//! A support moving at a prescribed velocity, such as a gate lifted at a finite speed, is held
//! still by the preparation (the pour happens with the box closed) and moves from the run's
//! t = 0: its position is x0 + v t.

mod common;
use talus_core::snapshot::Snapshot;

fn gate(snap: &Snapshot) -> Option<[f64; 3]> {
    snap.bodies
        .iter()
        .find(|b| b.support.as_deref() == Some("gate"))
        .map(|b| b.position)
}

#[test]
fn a_gate_stays_closed_during_the_pour_and_lifts_at_its_speed_in_the_run() {
    talus_plugins::link();
    let out = std::env::temp_dir().join(format!("talus-gate-lift-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let code = talus::run::run(
        &common::scenario_path("gate-lift.ron"),
        &talus::run::RunOptions {
            out: Some(out.clone()),
            quiet: true,
            threads: 1,
            ..Default::default()
        },
    );
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let read = |f: &str| talus_scenario::checkpoint::read(&out.join(f)).unwrap();
    // After the pour (0.05 s): exactly where the scenario put it.
    assert_eq!(gate(&read("prepared.json")), Some([0.0175, 0.05, 0.0]));
    // At the end of the run, t = 0.05 s: lifted by 0.5 m/s x 0.05 s = 25 mm (to the rounding of
    // 5000 drifts of 5 um each), neither turned nor moved sideways.
    let end = read("final.json");
    assert!(
        (end.time - 0.05).abs() < 1e-9,
        "final state at {} s",
        end.time
    );
    let p = gate(&end).expect("the gate is there");
    assert!(
        (p[1] - 0.075).abs() < 1e-9 && p[0] == 0.0175 && p[2] == 0.0,
        "{p:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
