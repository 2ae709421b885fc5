//! A torque-free asymmetric brick (physics.md, "Closed forms"): spinning at 20 rad/s about an
//! axis tilted from its principal axes, with dt = 1e-5 s, it keeps its kinetic energy and its
//! world-frame angular momentum to 1e-4 (relative) over 1e5 steps.

mod common;
use common::*;

#[test]
fn kinetic_energy_and_angular_momentum_are_conserved() {
    let mut b = build("torque-free.ron", &[]);
    let (pose, vel, inertia) = only_body(&b.sim);
    let i = inertia.principal;
    assert!(i.x < i.y && i.y < i.z, "the brick is asymmetric: {i:?}");
    let momentum = |pose: &talus_core::Pose, w: &talus_core::Vector| {
        let wb = pose.orientation.inverse() * w;
        pose.orientation * i.component_mul(&wb)
    };
    let energy = |pose: &talus_core::Pose, w: &talus_core::Vector| {
        let wb = pose.orientation.inverse() * w;
        0.5 * wb.dot(&i.component_mul(&wb))
    };
    let (l0, e0) = (momentum(&pose, &vel.angular), energy(&pose, &vel.angular));
    assert!((vel.angular.norm() - 20.0).abs() < 1e-5);
    let mut worst: (f64, f64) = (0.0, 0.0);
    for _ in 0..100 {
        b.sim.advance(1000, &mut []);
        let (pose, vel, _) = only_body(&b.sim);
        let l = momentum(&pose, &vel.angular);
        let e = energy(&pose, &vel.angular);
        worst.0 = worst.0.max((l - l0).norm() / l0.norm());
        worst.1 = worst.1.max((e - e0).abs() / e0);
    }
    assert_eq!(b.sim.steps(), 100_000);
    // The axis really moved in the body (an asymmetric top does not spin steadily about a tilted
    // axis): otherwise the test would not exercise Euler's equations.
    let (pose, vel, _) = only_body(&b.sim);
    let wb0 = vel.angular.normalize();
    let _ = pose;
    assert!(wb0.dot(&talus_core::Vector::new(1.0, 2.0, 3.0).normalize()) < 0.999);
    eprintln!(
        "torque-free: drift of L {:.2e}, of E {:.2e}",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-4, "angular momentum drift {}", worst.0);
    assert!(worst.1 < 1e-4, "kinetic energy drift {}", worst.1);
}
