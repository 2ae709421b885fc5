//! Single normal impacts, gravity off (physics.md, "Closed forms"): rebound speed over impact
//! speed is sqrt(en2), and the contact lasts (pi/2) sqrt(m/k) (1 + 1/sqrt(en2)), with k = kn
//! for a sphere (one point) and k = 4 kn for a brick falling flat (four points in phase).

mod common;
use common::*;
use talus_core::Vector;

/// Runs an impact step by step: (rebound speed / impact speed, contact duration in s).
fn impact(name: &str, en2: f64) -> (f64, f64, f64, f64) {
    let en2_text = format!("en2: {en2}");
    let mut b = build(name, &[("en2: 0.53", &en2_text)]);
    let v0 = only_body(&b.sim).1.linear.y.abs();
    let (mut steps_in_contact, mut left) = (0u64, false);
    while !left {
        b.sim.advance(1, &mut []);
        if touching(&b.sim) {
            steps_in_contact += 1;
        } else if steps_in_contact > 0 {
            left = true;
        }
        assert!(b.sim.time() < 0.01, "no rebound");
    }
    let v1 = only_body(&b.sim).1.linear.y;
    let m = only_body(&b.sim).2.mass;
    (
        v1 / v0,
        steps_in_contact as f64 * b.sim.settings().dt,
        m,
        b.sim.settings().dt,
    )
}

fn duration(m: f64, k: f64, en2: f64) -> f64 {
    std::f64::consts::FRAC_PI_2 * (m / k).sqrt() * (1.0 + 1.0 / en2.sqrt())
}

#[test]
fn sphere_on_board_restitution_and_duration() {
    for en2 in [0.53, 0.13] {
        let (ratio, t, m, dt) = impact("sphere-impact.ron", en2);
        eprintln!("sphere en2 {en2}: ratio {ratio:.6} (sqrt {:.6}), duration {t:.6e} s (closed form {:.6e})", en2.sqrt(), duration(m, 1e5, en2));
        assert!(
            (ratio - en2.sqrt()).abs() < 1e-3,
            "en2 {en2}: rebound ratio {ratio}, expected {}",
            en2.sqrt()
        );
        let expected = duration(m, 1e5, en2);
        // The measured duration is a whole number of steps: allow one step besides the 2 %.
        assert!(
            (t - expected).abs() < 0.02 * expected + dt,
            "en2 {en2}: duration {t} s, expected {expected} s"
        );
    }
}

#[test]
fn brick_falling_flat_restitution_and_duration() {
    for en2 in [0.53, 0.13] {
        let (ratio, t, m, dt) = impact("brick-flat-impact.ron", en2);
        eprintln!("brick en2 {en2}: ratio {ratio:.6} (sqrt {:.6}), duration {t:.6e} s (closed form {:.6e})", en2.sqrt(), duration(m, 4e5, en2));
        assert!(
            (ratio - en2.sqrt()).abs() < 1e-3,
            "en2 {en2}: rebound ratio {ratio}, expected {}",
            en2.sqrt()
        );
        let expected = duration(m, 4e5, en2);
        assert!(
            (t - expected).abs() < 0.02 * expected + dt,
            "en2 {en2}: duration {t} s, expected {expected} s"
        );
    }
}

/// Dropped flat from h0 = 50 mm, the brick's centre rises again to en2 h0 above its touching
/// height (4 mm half-thickness + 1 mm board radius).
#[test]
fn brick_dropped_flat_rebounds_to_en2_h0() {
    let mut b = build("brick-drop.ron", &[]);
    let touch = 0.005;
    let h0 = only_body(&b.sim).0.position.y - touch;
    let (mut bounced, mut apex) = (false, 0.0f64);
    while b.sim.time() < 0.25 {
        b.sim.advance(10, &mut []);
        let (pose, vel, _) = only_body(&b.sim);
        bounced |= touching(&b.sim);
        if bounced && !touching(&b.sim) {
            apex = apex.max(pose.position.y - touch);
            if vel.linear.y < 0.0 {
                break;
            }
        }
    }
    let ratio = apex / h0;
    eprintln!("brick drop: rebound height / h0 = {ratio:.5} (en2 = 0.53)");
    assert!(
        (ratio - 0.53).abs() < 0.02 * 0.53,
        "rebound height ratio {ratio}, expected 0.53"
    );
    // It came straight back: no spurious tilt or drift.
    let (pose, _, _) = only_body(&b.sim);
    assert!(pose.position.x.abs() < 1e-6 && pose.position.z.abs() < 1e-6);
    let _ = Vector::zeros();
}
