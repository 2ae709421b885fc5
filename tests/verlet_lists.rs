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
