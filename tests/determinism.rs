//! Results do not depend on the number of threads, and a run continued from a checkpoint is
//! bit-identical to the uninterrupted one.

mod common;
use talus_core::{ContactForce, Inertia, Pose, Simulation, Velocity};

/// Every free body's pose, velocity and contact force, as raw bits.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let mut q = sim
        .world()
        .query::<(&Pose, &Velocity, &ContactForce, &Inertia)>();
    let mut bits = Vec::new();
    for (p, v, f, _) in q.iter() {
        let q = p.orientation.quaternion();
        for x in p
            .position
            .iter()
            .chain(v.linear.iter())
            .chain(v.angular.iter())
        {
            bits.push(x.to_bits());
        }
        for x in [q.w, q.i, q.j, q.k]
            .iter()
            .chain(f.force.iter())
            .chain(f.torque.iter())
        {
            bits.push(x.to_bits());
        }
    }
    bits
}

/// 256 bricks dropped on a board: enough pairs for several parallel chunks.
fn heap_256() -> talus_scenario::Built {
    common::build("heap-50.ron", &[("counts: (5, 2, 5)", "counts: (8, 4, 8)")])
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let run = |threads| {
        let mut b = heap_256();
        b.sim.set_threads(threads).unwrap();
        b.sim.advance(20000, &mut []);
        assert!(
            b.sim.subcontact_counts().1 > 200,
            "the heap is in contact: {:?}",
            b.sim.subcontact_counts()
        );
        (state_bits(&b.sim), b.sim.budget().dissipated().to_bits())
    };
    let one = run(1);
    let two = run(2);
    assert!(
        one.0 == two.0,
        "positions, velocities or contact forces differ between 1 and 2 threads"
    );
    assert_eq!(one.1, two.1, "dissipated energy differs");
}

#[test]
fn restart_from_checkpoint_is_bit_identical() {
    let mut straight = common::build("heap-50.ron", &[]);
    straight.sim.advance(7000, &mut []);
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
        state_bits(&straight.sim) == state_bits(&restarted.sim),
        "the restarted run diverged"
    );
    let (a, b) = (straight.sim.budget(), restarted.sim.budget());
    assert_eq!(a.dissipated().to_bits(), b.dissipated().to_bits());
    assert_eq!(a.stored_elastic.to_bits(), b.stored_elastic.to_bits());
}
