//! Hertz's reduced radius comes from the contact features (issue 21): a face has no curvature,
//! so a sphere on a board contacts with R* = its own radius, whatever the sweeping radius of the
//! board. The duration of an undamped head-on impact checks it against Hertz's closed form
//! `t = 2.87 (m*^2 / (R* E*^2 v))^(1/5)` (Johnson 1985, sec. 11.1).

mod common;
use common::*;

/// Steps (and so time, s) during which the sphere of `scenarios/sphere-hertz.ron` touches a
/// board of sweeping radius `board_radius` (m), the sphere starting 0.1 mm above it.
fn contact_duration(board_radius: f64) -> f64 {
    let height = board_radius + 0.0101;
    let shape = format!("radius: {board_radius})");
    let position = format!("position: (0.0, {height}, 0.0), velocity");
    let edits = [
        ("radius: 0.001)", shape.as_str()),
        ("position: (0.0, 0.0111, 0.0), velocity", position.as_str()),
    ];
    let mut b = build("sphere-hertz.ron", &edits);
    let dt = b.sim.settings().dt;
    let (mut steps, mut ended) = (0u64, false);
    for _ in 0..1000 {
        b.sim.advance(1, &mut []);
        if touching(&b.sim) {
            assert!(!ended, "a second contact");
            steps += 1;
        } else if steps > 0 {
            ended = true;
        }
    }
    assert!(ended, "the sphere did not leave the board in 1 ms");
    steps as f64 * dt
}

/// The same duration on a board of 1 mm and of 100 m, equal to the closed form with R* = R
/// within 2 %. The step is 1e-6 s against a contact of 3.2e-4 s: counting whole steps errs by
/// 0.3 % at most, velocity-Verlet by (omega dt)^2 ~ 1e-4; 2 % is far below the 62 % that
/// R* = R r / (R + r) would give with the 1 mm board (its sweeping radius taken as curvature).
#[test]
fn sphere_on_a_face_has_its_own_radius_whatever_the_board() {
    let (radius, young, nu, v, density) = (0.01, 1e9, 0.3, 1.0, 1700.0);
    let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius * radius * radius;
    let e_star = young / (2.0 * (1.0 - nu * nu));
    let closed = 2.87 * (mass * mass / (radius * e_star * e_star * v)).powf(0.2);
    for board in [0.001, 100.0] {
        let t = contact_duration(board);
        eprintln!(
            "board radius {board} m: contact {t:.4e} s, closed form {closed:.4e} s ({:+.2} %)",
            100.0 * (t / closed - 1.0)
        );
        assert!(
            (t - closed).abs() < 0.02 * closed,
            "board radius {board} m: {t} s against {closed} s"
        );
    }
}
