//! Results do not depend on the number of threads, and a run continued from a checkpoint is
//! bit-identical to the uninterrupted one.

mod common;
use talus_core::Simulation;

/// Every body's pose, velocity and contact force, as raw bits, in the solver's order (a world
/// query's order depends on the spawn history; the snapshot's does not).
fn state_bits(sim: &mut Simulation) -> Vec<u64> {
    let snap = sim.snapshot();
    let mut bits = Vec::new();
    for b in &snap.bodies {
        let all = b
            .position
            .iter()
            .chain(&b.orientation)
            .chain(&b.velocity)
            .chain(&b.angular_velocity);
        bits.extend(all.chain(&b.force).chain(&b.torque).map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let run = |threads| {
        // 256 bricks dropped on a board (enough pairs for several parallel chunks), with the
        // slices observer, which folds the sub-contacts in parallel at every step.
        let mut b = common::build(
            "heap-50.ron",
            &[
                ("counts: (5, 2, 5)", "counts: (8, 4, 8)"),
                (
                    "observers: [(name: \"energy\")]",
                    "observers: [(name: \"slices\", params: (width: 0.05))]",
                ),
            ],
        );
        let dir =
            std::env::temp_dir().join(format!("talus-threads-{}-{threads}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        b.sim.set_threads(threads).unwrap();
        for o in &mut b.observers {
            o.start(&b.sim, &dir).unwrap();
        }
        b.sim.advance(20000, &mut b.observers);
        for o in &mut b.observers {
            o.finish(&b.sim).unwrap();
        }
        assert!(
            b.sim.subcontact_counts().1 > 200,
            "the heap is in contact: {:?}",
            b.sim.subcontact_counts()
        );
        let slices = std::fs::read_to_string(dir.join("slices.csv")).unwrap();
        (
            state_bits(&mut b.sim),
            b.sim.budget().dissipated().to_bits(),
            slices,
        )
    };
    let one = run(1);
    let two = run(2);
    assert!(
        one.0 == two.0,
        "positions, velocities or contact forces differ between 1 and 2 threads"
    );
    assert_eq!(one.1, two.1, "dissipated energy differs");
    // The slices hold the dissipation (not all zeros) and the same digits.
    let slices = talus_obs_slices::parse(&one.2, "slices.csv").unwrap();
    assert!(
        slices.iter().any(|s| s.energy.iter().any(|&e| e > 0.0)),
        "no dissipation in the slices:\n{}",
        one.2
    );
    assert_eq!(one.2, two.2, "slices.csv differs between 1 and 2 threads");
}

#[test]
fn restart_from_checkpoint_is_bit_identical() {
    let mut straight = common::build("heap-50.ron", &[]);
    straight.sim.advance(12_000, &mut []);
    let snap = straight.sim.snapshot();
    // Through the file format, as a user would.
    let dir = std::env::temp_dir().join(format!("talus-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("checkpoint.json");
    talus_scenario::checkpoint::write(&file, &snap).unwrap();
    straight.sim.advance(5000, &mut []);

    let mut restarted = common::build("heap-50.ron", &[]);
    restarted
        .sim
        .restore(&talus_scenario::checkpoint::read(&file).unwrap())
        .unwrap();
    assert_eq!(restarted.sim.time(), snap.time);
    assert!(
        !snap.contacts.is_empty(),
        "the checkpoint holds contact histories"
    );
    restarted.sim.advance(5000, &mut []);

    assert_eq!(straight.sim.time(), restarted.sim.time());
    assert!(
        state_bits(&mut straight.sim) == state_bits(&mut restarted.sim),
        "the restarted run diverged"
    );
    let (a, b) = (straight.sim.budget(), restarted.sim.budget());
    assert_eq!(a.dissipated().to_bits(), b.dissipated().to_bits());
    assert_eq!(a.stored_elastic.to_bits(), b.stored_elastic.to_bits());
}

#[test]
fn a_checkpoint_naming_a_missing_feature_is_refused_before_anything_changes() {
    let mut heap = common::build("heap-50.ron", &[]);
    heap.sim.advance(12_000, &mut []);
    let mut snap = heap.sim.snapshot();
    assert!(!snap.contacts.is_empty());
    snap.contacts[0].feature_i = 1 << 20; // no brick has that many features
    let mut other = common::build("heap-50.ron", &[]);
    let before = other.sim.world().len();
    let err = other.sim.restore(&snap).unwrap_err();
    assert!(err.contains("names a feature"), "{err}");
    assert_eq!(
        other.sim.world().len(),
        before,
        "the world was left as it was"
    );
}
