//! Friction on inclines (physics.md, "Closed forms"): a brick slides down a 45 deg board with
//! a = g (sin t - mu cos t) and sticks on a 20 deg one; a sphere rolls without slip with
//! a = 5/7 g sin t when tan t <= 3.5 mu, and a sphere launched sliding ends rolling at 5/7 of
//! its speed.

mod common;
use common::*;
use talus_core::Vector;

const G: f64 = 9.81;

/// Downhill unit vector of a board turned by -t about z.
fn downhill(t_deg: f64) -> Vector {
    let t = t_deg.to_radians();
    Vector::new(t.cos(), -t.sin(), 0.0)
}

/// Mean acceleration along `dir` between times t1 and t2 (s), from the velocities there.
fn acceleration(name: &str, edits: &[(&str, &str)], dir: &Vector, t1: f64, t2: f64) -> f64 {
    let mut b = build(name, edits);
    let dt = b.sim.settings().dt;
    b.sim.advance((t1 / dt).round() as u64, &mut []);
    let v1 = speed_along(&b.sim, dir);
    b.sim.advance(((t2 - t1) / dt).round() as u64, &mut []);
    let v2 = speed_along(&b.sim, dir);
    (v2 - v1) / (t2 - t1)
}

#[test]
fn brick_slides_down_45_deg_at_g_sin_minus_mu_cos() {
    let a = acceleration("brick-slide-45.ron", &[], &downhill(45.0), 0.05, 0.2);
    let t = 45f64.to_radians();
    let expected = G * (t.sin() - 0.46 * t.cos());
    assert!((expected - 3.746).abs() < 1e-3);
    eprintln!("brick on 45 deg: a = {a:.5} m/s2 (closed form {expected:.5})");
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a = {a} m/s2, expected {expected}"
    );
}

#[test]
fn brick_sticks_on_20_deg() {
    // The same brick on a 20 deg board (tan 20 = 0.36 < mu = 0.46), placed touching it.
    let t = 20f64.to_radians();
    let (n, d) = (Vector::new(t.sin(), t.cos(), 0.0), downhill(20.0));
    let p = -d * 0.3 + n * 0.005;
    let position = format!("position: ({:.8}, {:.8}, 0.0)", p.x, p.y);
    let edits = [
        ("degrees: -45.0))]", "degrees: -20.0))]"),
        ("degrees: -45.0)])", "degrees: -20.0)])"),
        (
            "position: (-0.20859650, 0.21566757, 0.0)",
            position.as_str(),
        ),
    ];
    let mut b = build("brick-slide-45.ron", &edits);
    let start = only_body(&b.sim).0.position;
    b.sim.advance(20_000, &mut []);
    let (pose, vel, _) = only_body(&b.sim);
    let slid = (pose.position - start).dot(&d);
    eprintln!("brick on 20 deg: slid {slid:.3e} m in 0.2 s");
    // Elastic creep of the tangential springs: m g sin t / (4 kt) = 0.12 um; allow 10 um.
    assert!(slid.abs() < 1e-5, "slid {slid} m in 0.2 s");
    assert!(
        vel.linear.norm() < 1e-3,
        "still moving at {} m/s",
        vel.linear.norm()
    );
}

#[test]
fn sphere_rolls_down_20_deg_at_five_sevenths_g_sin() {
    let t = 20f64.to_radians();
    assert!(t.tan() <= 3.5 * 0.46);
    let a = acceleration("sphere-roll-20.ron", &[], &downhill(20.0), 0.05, 0.2);
    let expected = 5.0 / 7.0 * G * t.sin();
    eprintln!("sphere rolling on 20 deg: a = {a:.5} m/s2 (closed form {expected:.5})");
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a = {a} m/s2, expected {expected}"
    );
}

#[test]
fn sphere_launched_sliding_ends_rolling_at_five_sevenths() {
    let mut b = build("sphere-launch.ron", &[]);
    let v0 = speed_along(&b.sim, &Vector::x());
    // Sliding lasts 2 v0 / (7 mu g) = 0.063 s; average the speed over the last 0.05 s of 0.2 s.
    b.sim.advance(15_000, &mut []);
    let mut sum = 0.0;
    for _ in 0..50 {
        b.sim.advance(100, &mut []);
        sum += speed_along(&b.sim, &Vector::x());
    }
    let v = sum / 50.0;
    eprintln!(
        "sphere launched: v / v0 = {:.5} (5/7 = {:.5})",
        v / v0,
        5.0 / 7.0
    );
    let (_, vel, _) = only_body(&b.sim);
    // Rolling: the contact point is at rest, v = omega r (sphere radius 10 mm, contact mid-overlap).
    assert!((vel.angular.z * -0.01 - vel.linear.x).abs() < 0.01 * v0);
    assert!(
        (v / v0 - 5.0 / 7.0).abs() < 0.01 * 5.0 / 7.0,
        "v / v0 = {}, expected 5/7",
        v / v0
    );
}

/// Pair torques are summed as moments about the world's origin (`moment - x × force` per body):
/// a kilometre away, the cancellation must cost no more than the positions' own resolution.
/// A ball rolls on the board (the board is the first body of that pair) and a second one falls
/// on it off-centre (the first ball is then the first body of the pair), both with friction.
#[test]
fn two_balls_spin_the_same_a_kilometre_from_the_origin() {
    const BOTH_BALLS: &str = r#"Body(shape: "ball", material: "clay", position: (-0.5, 0.011, 0.0), velocity: (1.0, 0.0, 0.0)),
        Body(shape: "ball", material: "clay", position: (-0.492, 0.034, 0.003), velocity: (1.0, 0.0, 0.0)),"#;
    const CLAY_CLAY: &str = r#"contacts: [
        (materials: ("clay", "clay"), law: "bilinear", params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46)),"#;
    let one_ball = r#"Body(shape: "ball", material: "clay", position: (-0.5, 0.011, 0.0), velocity: (1.0, 0.0, 0.0)),"#;
    // The whole device moved by `d` (m) along x and z.
    let run = |d: f64| {
        let (x, z) = (d, d);
        let text = BOTH_BALLS
            .replace(
                "(-0.5, 0.011, 0.0)",
                &format!("({:?}, 0.011, {:?})", x - 0.5, z),
            )
            .replace(
                "(-0.492, 0.034, 0.003)",
                &format!("({:?}, 0.034, {:?})", x - 0.492, z + 0.003),
            );
        let board = format!("position: ({x:?}, 0.0, {z:?})");
        let edits = [
            (one_ball, text.as_str()),
            ("contacts: [", CLAY_CLAY),
            ("position: (0.0, 0.0, 0.0)", board.as_str()),
        ];
        let mut b = build("sphere-launch.ron", &edits);
        b.sim.advance(10_000, &mut []); // 0.1 s
        let mut q = b
            .sim
            .world()
            .query::<(&talus_core::Pose, &talus_core::Velocity)>();
        let mut v: Vec<_> = q.iter().map(|(p, v)| (p.position.y, *v)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0)); // board, lower ball, upper ball
        v.into_iter().map(|(_, v)| v).collect::<Vec<_>>()
    };
    let (near, away) = (run(0.0), run(1000.0));
    assert_eq!(near.len(), 3);
    for (k, (n, a)) in near.iter().zip(&away).enumerate().skip(1) {
        eprintln!(
            "ball {k}: spin at the origin {:?}, a kilometre away {:?} rad/s",
            n.angular.as_slice(),
            a.angular.as_slice()
        );
        // Spins of tens of rad/s. Rounding of positions near 1414 m (3e-13 m) against overlaps
        // of about a micrometre moves the forces by about 1e-6 of themselves; a torque summed
        // about the wrong point would be 1e5 times the true one.
        assert!(n.angular.norm() > 5.0, "ball {k} spins: {:?}", n.angular);
        assert!(
            (a.angular - n.angular).norm() < 1e-5 * n.angular.norm(),
            "ball {k}: spin {:?} a kilometre away, {:?} at the origin",
            a.angular,
            n.angular
        );
        assert!((a.linear - n.linear).norm() < 1e-5 * n.linear.norm());
    }
}
