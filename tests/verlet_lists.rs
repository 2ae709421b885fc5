//! The two-level Verlet lists miss nothing: at every step of a falling heap, every sub-contact
//! that an exhaustive test of all feature pairs of all body pairs finds is active in the lists.

mod common;

#[test]
fn lists_hold_every_active_subcontact() {
    let mut b = common::build("heap-50.ron", &[("duration: 0.4", "duration: 0.2")]);
    let mut worst = 0;
    let mut seen = 0;
    while b.sim.time() < 0.3 {
        b.sim.advance(10, &mut []);
        worst = worst.max(b.sim.missed_subcontacts());
        seen = seen.max(b.sim.subcontact_counts().1);
    }
    assert!(
        seen > 50,
        "the heap formed: {seen} active sub-contacts at most"
    );
    assert_eq!(worst, 0, "sub-contacts missed by the lists");
}

/// The lists change nothing but the cost: the heap run with the default margins and with margins
/// ten and twenty times larger (far more pairs and candidates, far fewer refreshes) ends with
/// bit-identical bodies and the same energy figures.
#[test]
fn margins_change_nothing_but_the_cost() {
    let run = |pair: &str, sub: &str| {
        let edit = format!("dt: 1e-5,\n    pair_margin: {pair},\n    subcontact_margin: {sub},");
        let mut b = common::build(
            "heap-50.ron",
            &[("dt: 1e-5,", &edit), ("duration: 0.4", "duration: 0.25")],
        );
        b.sim.advance(25_000, &mut []);
        let mut bits = Vec::new();
        for (p, v) in b
            .sim
            .world()
            .query::<(&talus_core::Pose, &talus_core::Velocity)>()
            .iter()
        {
            bits.extend(
                p.position
                    .iter()
                    .chain(v.linear.iter())
                    .map(|x| x.to_bits()),
            );
        }
        (bits, b.sim.budget(), b.sim.subcontact_counts().0)
    };
    let (a, ea, ca) = run("5e-3", "5e-4");
    let (b, eb, cb) = run("5e-2", "1e-2");
    assert!(
        cb > 3 * ca,
        "the larger margins list more candidates: {ca} vs {cb}"
    );
    assert!(a == b, "bodies differ between the two list margins");
    for (x, y) in ea.dissipation.iter().zip(&eb.dissipation) {
        assert!((x.normal - y.normal).abs() <= 1e-12 * x.normal.abs().max(1e-12));
        assert!((x.friction - y.friction).abs() <= 1e-12 * x.friction.abs().max(1e-12));
    }
}
