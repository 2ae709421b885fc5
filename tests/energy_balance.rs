//! 50 bricks dropped in a heap on a board (physics.md, "Closed forms"): at every output time,
//! |potential + kinetic + stored elastic + dissipated - initial| < 1e-3 of the initial
//! potential energy.

mod common;
use common::*;

#[test]
fn heap_of_50_bricks_closes_its_energy_budget() {
    let mut b = build("heap-50.ron", &[]);
    let start = b.sim.budget();
    assert_eq!(b.sim.free_body_count(), 50);
    let e0 = start.total();
    let pe0 = start.potential;
    assert!(pe0 > 0.1, "initial potential energy {pe0} J");
    let dt = b.sim.settings().dt;
    let mut worst: f64 = 0.0;
    let mut max_contacts = 0;
    while b.sim.time() < 0.4 - 0.5 * dt {
        b.sim.advance((0.01 / dt).round() as u64, &mut []);
        let e = b.sim.budget();
        worst = worst.max((e.total() - e0).abs() / pe0);
        max_contacts = max_contacts.max(b.sim.subcontact_counts().1);
    }
    let end = b.sim.budget();
    // The heap did something: most of the energy went, through both mechanisms and both pairs.
    assert!(
        end.dissipated() > 0.5 * pe0,
        "dissipated {} of {pe0} J",
        end.dissipated()
    );
    for d in &end.dissipation {
        assert!(d.normal > 0.0 && d.friction > 0.0, "{d:?}");
    }
    assert!(
        max_contacts > 50,
        "only {max_contacts} sub-contacts at most"
    );
    assert!(
        worst < 1e-3,
        "energy balance error {worst} of the initial potential energy"
    );
}
