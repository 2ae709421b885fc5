//! Rolling resistance, closed forms (issue 15): a sphere of radius R rolling without slip against
//! a rolling moment mu_r R fn obeys (m + I / R^2) a = m g (sin t - mu_r cos t), i.e.
//! a = 5/7 g (sin t - mu_r cos t) with I = 2/5 m R^2. On a horizontal board it decelerates at
//! 5/7 mu_r g and stops after v0^2 / (2 a); on an incline with tan t < mu_r it stops and stays;
//! above, it accelerates. A brick sliding flat does not turn: the rolling part leaves it alone.
//! The rolling dissipation of the ledger is the sum of what the contacts book.

mod common;
use common::*;
use talus_core::observer::{Observer, StepView};
use talus_core::Vector;

const G: f64 = 9.81;
const R: f64 = 0.01;
const MU_R: f64 = 0.1;
/// Static overlap of the sphere on the board (m): m g cos t / kn.
fn static_overlap(t: f64) -> f64 {
    let m = 1700.0 * 4.0 / 3.0 * std::f64::consts::PI * R * R * R;
    m * G * t.cos() / 1e5
}

/// The rolling scenario on a board tilted by `t_deg` (downhill +x), the sphere 0.3 m uphill of
/// the centre at its static overlap, launched rolling downhill at `v0` (m/s), with the rolling
/// part `rolling` (and its extra parameters).
fn rolling_on(t_deg: f64, v0: f64, rolling: &str, extra: &str) -> talus_scenario::Built {
    let t = t_deg.to_radians();
    let (n, d) = (
        Vector::new(t.sin(), t.cos(), 0.0),
        Vector::new(t.cos(), -t.sin(), 0.0),
    );
    let p = -d * 0.3 + n * (0.011 - static_overlap(t));
    let (v, w) = (d * v0, n.cross(&(d * v0)) / R); // rolling without slip: w = n x v / R
    let body = format!(
        "position: ({:.10}, {:.10}, 0.0),\n             velocity: ({:.10}, {:.10}, 0.0), \
         angular_velocity: (0.0, 0.0, {:.10})),",
        p.x, p.y, v.x, v.y, w.z
    );
    let tilt = format!("degrees: {:.6}))]", -t_deg);
    let model = format!("rolling: \"{rolling}\")");
    let params = format!("mu_r: 0.1{extra})");
    let edits = [
        ("degrees: 0.0))]", tilt.as_str()),
        (
            "position: (-0.3, 0.0109993, 0.0),\n             velocity: (0.35, 0.0, 0.0), angular_velocity: (0.0, 0.0, -35.0)),",
            body.as_str(),
        ),
        ("rolling: \"constant-torque\")", model.as_str()),
        ("mu_r: 0.1)", params.as_str()),
    ];
    build("sphere-rolling-resistance.ron", &edits)
}

/// The two rolling parts: the constant torque, and the elastic-plastic spring (kr = 1 N m/rad:
/// kr dt^2 / I = 3.5e-4, at its cap after 0.07 mrad of rolling).
const PARTS: [(&str, &str); 2] = [("constant-torque", ""), ("elastic-plastic", ", kr: 1.0")];

/// On a horizontal board: deceleration 5/7 mu_r g between 0.05 and 0.4 s, and the stop after
/// v0^2 / (2 a), both within 1 %, then no motion for 0.1 s. The normal force of the one point
/// oscillates about m g by the stiffness of a 0.7 um overlap and averages out; what remains of
/// the tolerance covers the first steps, where the moment builds up.
#[test]
fn rolling_sphere_decelerates_at_5_7_mu_r_g_and_stops() {
    let v0 = 0.35;
    let a = 5.0 / 7.0 * MU_R * G;
    for (part, extra) in PARTS {
        let mut b = rolling_on(0.0, v0, part, extra);
        let x0 = only_body(&b.sim).0.position.x;
        b.sim.advance(5_000, &mut []);
        let v1 = speed_along(&b.sim, &Vector::x());
        b.sim.advance(35_000, &mut []);
        let v2 = speed_along(&b.sim, &Vector::x());
        let measured = -(v2 - v1) / 0.35;
        eprintln!("{part}: deceleration {measured:.5} m/s2, closed form {a:.5}");
        assert!(
            (measured - a).abs() < 0.01 * a,
            "{part}: {measured} m/s2 against {a}"
        );
        // Until the speed vanishes (checked every 0.1 ms: 0.07 um of travel at most).
        while speed_along(&b.sim, &Vector::x()) > 0.0 {
            b.sim.advance(10, &mut []);
            assert!(b.sim.time() < 0.6, "{part}: still rolling at 0.6 s");
        }
        let stop = only_body(&b.sim).0.position.x;
        let expected = v0 * v0 / (2.0 * a);
        eprintln!(
            "{part}: stopped after {:.5} m, closed form {expected:.5}",
            stop - x0
        );
        assert!(
            ((stop - x0) - expected).abs() < 0.01 * expected,
            "{part}: stopped after {} m, expected {expected}",
            stop - x0
        );
        // At rest it stays: the moment holds below its cap instead of flipping every step. The
        // elastic-plastic spring has no dashpot: the sphere keeps rocking on it, by M_cap / kr =
        // 0.07 mrad (0.7 um at its surface) at sqrt(kr / (7/5 m R^2)) = 1000 rad/s, up to
        // 7e-4 m/s; so the speed bound is 1e-3 m/s (0.3 % of v0) and the test is the position.
        b.sim.advance(10_000, &mut []);
        let (pose, vel, _) = only_body(&b.sim);
        eprintln!(
            "{part}: 0.1 s later moved {:.2e} m, speed {:.2e} m/s, spin {:.2e} rad/s",
            pose.position.x - stop,
            vel.linear.norm(),
            vel.angular.norm()
        );
        assert!((pose.position.x - stop).abs() < 1e-6, "{part}: creeps");
        assert!(
            vel.linear.norm() < 1e-3 && vel.angular.norm() < 0.1,
            "{part}: {vel:?}"
        );
    }
}

/// On 4 deg (tan = 0.070 < mu_r) a sphere launched rolling at 0.1 m/s decelerates at
/// 5/7 g (mu_r cos t - sin t) = 0.21 m/s2, stops within 0.5 s and stays (less than 1 um in the
/// next 0.1 s); on 10 deg (tan = 0.176 > mu_r) one released at rest accelerates at
/// 5/7 g (sin t - mu_r cos t) = 0.527 m/s2 within 1 % (tan 10 < 3.5 mu: it rolls without slip).
#[test]
fn on_an_incline_it_stops_below_mu_r_and_rolls_above() {
    for (part, extra) in PARTS {
        let t = 4f64.to_radians();
        let d = Vector::new(t.cos(), -t.sin(), 0.0);
        let mut b = rolling_on(4.0, 0.1, part, extra);
        let mut stopped = None;
        while b.sim.time() < 0.6 {
            b.sim.advance(100, &mut []);
            if speed_along(&b.sim, &d) <= 0.0 {
                stopped = Some(only_body(&b.sim).0.position);
                break;
            }
        }
        let at = stopped.unwrap_or_else(|| panic!("{part}: still rolling on 4 deg at 0.6 s"));
        let a = 5.0 / 7.0 * G * (MU_R * t.cos() - t.sin());
        eprintln!(
            "{part}: stopped on 4 deg at {:.3} s (closed form {:.3})",
            b.sim.time(),
            0.1 / a
        );
        b.sim.advance(10_000, &mut []);
        let (pose, vel, _) = only_body(&b.sim);
        eprintln!("{part}: then moved {:.2e} m", (pose.position - at).norm());
        assert!(
            (pose.position - at).norm() < 1e-6,
            "{part}: creeps on 4 deg"
        );
        // Rocking on the undamped elastic-plastic spring, as on the flat board.
        assert!(vel.linear.norm() < 1e-3, "{part}: {vel:?}");

        let t = 10f64.to_radians();
        let d = Vector::new(t.cos(), -t.sin(), 0.0);
        let mut b = rolling_on(10.0, 0.0, part, extra);
        b.sim.advance(5_000, &mut []);
        let v1 = speed_along(&b.sim, &d);
        b.sim.advance(15_000, &mut []);
        let v2 = speed_along(&b.sim, &d);
        let measured = (v2 - v1) / 0.15;
        let a = 5.0 / 7.0 * G * (t.sin() - MU_R * t.cos());
        eprintln!("{part}: on 10 deg a = {measured:.5} m/s2, closed form {a:.5}");
        assert!(
            (measured - a).abs() < 0.01 * a,
            "{part}: {measured} m/s2 against {a}"
        );
    }
}

/// A brick sliding flat down the 45 deg board does not turn: with a rolling part it slides at
/// g (sin t - mu cos t) = 3.746 m/s2 as without, within 1 % (tests/friction.rs), and its rolling
/// dissipation is below 1e-6 of the friction's.
#[test]
fn a_sliding_brick_is_unaffected_by_the_rolling_part() {
    let edits = [
        (
            "law: \"bilinear\",",
            "model: (normal: \"bilinear\", tangential: \"coulomb-spring\", rolling: \"constant-torque\"),",
        ),
        ("mu: 0.46)", "mu: 0.46, mu_r: 0.1)"),
    ];
    let mut b = build("brick-slide-45.ron", &edits);
    let d = Vector::new(1.0, -1.0, 0.0) / 2f64.sqrt();
    b.sim.advance(5_000, &mut []);
    let v1 = speed_along(&b.sim, &d);
    b.sim.advance(15_000, &mut []);
    let v2 = speed_along(&b.sim, &d);
    let a = (v2 - v1) / 0.15;
    let expected = G * (45f64.to_radians().sin() - 0.46 * 45f64.to_radians().cos());
    let e = b.sim.budget();
    let (friction, rolling) = e.dissipation.iter().fold((0.0, 0.0), |(f, r), p| {
        (f + p.friction, r + p.rolling.unwrap_or(0.0))
    });
    eprintln!("brick with a rolling part: a = {a:.5} m/s2 ({expected:.5}); rolling {rolling:.2e} J, friction {friction:.2e} J");
    assert!((a - expected).abs() < 0.01 * expected, "a = {a}");
    assert!(
        rolling.abs() < 1e-6 * friction,
        "rolling {rolling} J, friction {friction} J"
    );
}

/// Sums the rolling dissipation every sub-contact books at every step (J), into a total the
/// test keeps a handle on.
struct RollingSum(std::sync::Arc<std::sync::Mutex<f64>>);

impl Observer for RollingSum {
    fn every_step(&self) -> bool {
        true
    }
    fn after_step(&mut self, view: &StepView<'_>) {
        let step: f64 = view.sub_contacts().map(|c| c.dissipated_rolling).sum();
        *self.0.lock().unwrap() += step;
    }
}

/// heap-50 with a constant rolling torque (mu_r = 0.1 on both pairs): the energy budget closes to
/// 1e-3 of the initial potential energy at every output time (as without, tests/energy_balance.rs),
/// rolling dissipation is booked, and the ledger's is the sum of what the contacts booked, to
/// 1e-9 (the same numbers added in another order).
#[test]
fn heap_with_rolling_resistance_closes_its_budget() {
    let model = "model: (normal: \"bilinear\", tangential: \"coulomb-spring\", rolling: \"constant-torque\"),";
    let edits = [
        (
            "law: \"bilinear\", params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46)",
            &*format!(
                "{model} params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46, mu_r: 0.1)"
            ),
        ),
        (
            "law: \"bilinear\", params: (kn: 1e5, en2: 0.13, kt_over_kn: 0.27, mu: 0.86)",
            &*format!(
                "{model} params: (kn: 1e5, en2: 0.13, kt_over_kn: 0.27, mu: 0.86, mu_r: 0.1)"
            ),
        ),
    ];
    let mut b = build("heap-50.ron", &edits);
    let e0 = b.sim.budget().total();
    let pe0 = b.sim.budget().potential;
    let dt = b.sim.settings().dt;
    let sum = std::sync::Arc::new(std::sync::Mutex::new(0.0));
    let mut observers: Vec<Box<dyn Observer>> = vec![Box::new(RollingSum(sum.clone()))];
    let mut worst: f64 = 0.0;
    let mut booked = 0.0;
    while b.sim.time() < 0.4 - 0.5 * dt {
        b.sim.advance((0.01 / dt).round() as u64, &mut observers);
        let e = b.sim.budget();
        worst = worst.max((e.total() - e0).abs() / pe0);
        booked = e
            .dissipation
            .iter()
            .map(|d| d.rolling.unwrap_or(0.0))
            .sum::<f64>();
    }
    let end = b.sim.budget();
    let summed = *sum.lock().unwrap();
    eprintln!(
        "heap-50 with rolling: worst balance {worst:.2e}, rolling dissipated {booked:.4e} J of \
         {:.4e} J, summed at the contacts {summed:.4e} J",
        end.dissipated()
    );
    assert!(worst < 1e-3, "energy balance error {worst}");
    assert!(
        booked > 1e-4 * end.dissipated(),
        "rolling dissipation {booked} J"
    );
    assert!(
        (summed - booked).abs() < 1e-9 * booked,
        "{summed} against {booked}"
    );
}
