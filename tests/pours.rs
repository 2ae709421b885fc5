//! The pours other than a lattice: bodies placed at random in a region (no two overlapping,
//! all inside, the same for the same seed), and supports shaken while the packing is prepared
//! (their displacement the integral of the sinusoidal velocity, in closed form).

use std::path::Path;
use talus_core::{Inertia, Name, Pose, Support, Velocity};
use talus_geometry::contact::{all_contacts, point_core_distance};
use talus_geometry::posed::PosedBuffers;
use talus_geometry::SpheroPolyhedron;

/// A scenario with a box floor, `bodies` and a `preparation` (RON text).
fn scenario(bodies: &str, preparation: &str) -> String {
    format!(
        r#"Scenario(
    name: "pours", dt: 1e-5, duration: 0.01, output_interval: 0.01,
    materials: [(name: "brick", density: 1700.0), (name: "board")],
    shapes: {{
        "brick": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
        "floor": Board(length: 1.0, width: 1.0, radius: 0.001),
    }},
    supports: [(name: "floor", shape: "floor", material: "board", position: (0.0, -0.001, 0.0))],
    bodies: [{bodies}],
    contacts: [
        (materials: ("brick", "board"), law: "bilinear", params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46)),
        (materials: ("brick", "brick"), law: "bilinear", params: (kn: 1e5, en2: 0.13, kt_over_kn: 0.27, mu: 0.86)),
    ],
    {preparation}
)"#
    )
}

/// 300 bricks in a 0.2 x 0.18 x 0.2 m box turned by 30 deg about z, its corner at (0.1, 0.05,
/// -0.07): a solid fraction of 0.15, dense enough that many candidates are refused (random
/// sequential placement of these bricks jams at about 0.21).
fn random(seed: u64) -> String {
    format!(
        "Random(shape: \"brick\", material: \"brick\", count: 300, region: (origin: (0.1, 0.05, \
         -0.07), size: (0.2, 0.18, 0.2), frame: AxisAngle(axis: (0.0, 0.0, 1.0), degrees: 30.0)), \
         seed: {seed})"
    )
}

/// Every free body's pose (centre of mass, principal orientation), in spawn order.
fn poses(text: &str) -> Vec<Pose> {
    talus_plugins::link();
    let built = talus_scenario::parse(text, Path::new("pours.ron"))
        .unwrap()
        .build()
        .unwrap();
    let mut q = built.sim.world().query::<(&Pose, &Inertia)>();
    q.iter().map(|(p, _)| *p).collect()
}

#[test]
fn random_bodies_lie_inside_their_region_apart_and_the_same_for_a_seed() {
    let text = scenario(&random(7), "");
    let placed = poses(&text);
    assert_eq!(placed.len(), 300);
    // The brick in its principal frame (its centre of mass and axes: a box's own).
    let brick =
        SpheroPolyhedron::rounded_box(talus_core::Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
    let r = brick.radius();
    let frame =
        talus_core::Rotation::from_axis_angle(&talus_core::Vector::z_axis(), 30f64.to_radians());
    let corner = talus_core::Vector::new(0.1, 0.05, -0.07);
    let size = [0.2, 0.18, 0.2];
    let posed: Vec<PosedBuffers> = placed
        .iter()
        .map(|p| PosedBuffers::new(&brick, p.position, p.orientation))
        .collect();
    for (k, b) in posed.iter().enumerate() {
        // Inside: every core vertex at least the rounding inside each face of the region, in
        // the region's frame (1e-12 m: the rounding of the frame's turn).
        for v in b.view(&brick).vertices {
            let local = frame.inverse() * (v - corner);
            for a in 0..3 {
                assert!(
                    local[a] >= r - 1e-12 && local[a] <= size[a] - r + 1e-12,
                    "body {k} leaves the region along axis {a}: {}",
                    local[a]
                );
            }
        }
    }
    // Apart: the solver's own contact detection (feature against feature, independent of the
    // placement's distance query) finds no overlap between any two bricks.
    let mut close = 0;
    for i in 0..posed.len() {
        for j in i + 1..posed.len() {
            if (placed[i].position - placed[j].position).norm() > 2.0 * brick.bounding_radius() {
                continue;
            }
            close += 1;
            let (a, b) = (posed[i].view(&brick), posed[j].view(&brick));
            let touching = all_contacts(&a, &b);
            assert!(
                touching.is_empty(),
                "bricks {i} and {j} overlap by {:e} m",
                touching.iter().map(|(_, g)| g.overlap).fold(0.0, f64::max)
            );
            // And no core vertex of one within the two roundings of the other's core (a
            // vertex deep inside, which the feature tests need not see as a contact).
            for (p, q) in [(&a, &b), (&b, &a)] {
                for v in p.vertices {
                    assert!(point_core_distance(v, q) > 2.0 * r, "bricks {i} and {j}");
                }
            }
        }
    }
    // At this fraction many pairs are close enough to be tested exactly.
    assert!(close > 300, "only {close} close pairs");
    // Orientations cover all rotations: the long axes' mean |component| along each world axis
    // is 1/2 for a uniform direction (+- 0.05: three standard errors of 300 draws, sd 0.29).
    for a in 0..3 {
        let mean = placed
            .iter()
            .map(|p| (p.orientation * talus_core::Vector::x())[a].abs())
            .sum::<f64>()
            / 300.0;
        assert!((mean - 0.5).abs() < 0.05, "axis {a}: mean |cos| {mean}");
    }
    // The same seed gives the same bodies, bit for bit; another seed others.
    assert_eq!(poses(&text), placed);
    let other = poses(&scenario(&random(8), ""));
    assert!(other
        .iter()
        .zip(&placed)
        .all(|(a, b)| a.position != b.position));
}

#[test]
fn a_region_too_small_for_its_bodies_is_refused_with_what_was_placed() {
    talus_plugins::link();
    // 300 bricks (1.1 l) in a 10 x 5 x 10 cm box (0.5 l) cannot fit.
    let text = scenario(
        "Random(shape: \"brick\", material: \"brick\", count: 300, region: (origin: (0.0, 0.0, \
         0.0), size: (0.1, 0.05, 0.1)), seed: 1, max_attempts: 200)",
        "",
    );
    let err = talus_scenario::parse(&text, Path::new("pours.ron"))
        .unwrap()
        .build()
        .err()
        .expect("refused");
    assert!(err.entry == "bodies[0].region", "{err}");
    assert!(err.message.contains("could place only"), "{err}");
}

#[test]
fn a_shaken_support_moves_by_the_integral_of_its_sinusoidal_velocity() {
    talus_plugins::link();
    // One brick held well above the floor (no contact), the floor shaken along y at 20 Hz with
    // a peak velocity of 0.3 m/s for 4 cycles from 0.05 s.
    let text = scenario(
        "Body(shape: \"brick\", material: \"brick\", position: (0.0, 0.5, 0.0))",
        "preparation: (duration: 0.5, stop_at_rest: (kinetic_energy: 1e-9, after_s: 0.0), \
         gravity: (0.0, 0.0, 0.0), vibration: (supports: [\"floor\"], velocity: (0.0, 0.3, 0.0), \
         frequency: 20.0, start: 0.05, duration: 0.2)),",
    );
    let loaded = talus_scenario::parse(&text, Path::new("pours.ron")).unwrap();
    let mut prep = loaded.build_preparation().unwrap();
    // The rest criterion waits for the end of the shaking (0.25 s).
    assert_eq!(prep.plan.rest_threshold, Some((1e-9, 0.25)));
    let floor = |sim: &talus_core::Simulation| {
        let mut q = sim.world().query::<(&Name, &Pose, &Velocity, &Support)>();
        let (_, p, v, _) = q.iter().find(|(n, ..)| n.0 == "floor").unwrap();
        (p.position, v.linear)
    };
    let (x0, _) = floor(&prep.sim);
    let w = std::f64::consts::TAU * 20.0;
    // Sampled every 1 ms for 0.3 s: the displacement is (A / w)(1 - cos w (t - 0.05)) during the
    // shaking, 0 before and after, to within the rounding of the steps' sums (1e-12 m against a
    // peak of 2 A / w = 4.8 mm); the velocity the step's mean, within A w dt / 2 = 1e-3 m/s of
    // the sinusoid.
    for k in 1..=300 {
        prep.sim.advance(100, &mut []);
        let t = k as f64 * 1e-3;
        let (x, v) = floor(&prep.sim);
        let s = (t.clamp(0.05, 0.25) - 0.05) * w;
        let exact = 0.3 / w * (1.0 - s.cos());
        assert!(
            ((x - x0).y - exact).abs() < 1e-12 && (x - x0).x == 0.0 && (x - x0).z == 0.0,
            "t = {t}: moved by {:?}, closed form {exact}",
            x - x0
        );
        let v_exact = if (0.05..=0.25).contains(&t) {
            0.3 * s.sin()
        } else {
            0.0
        };
        assert!(
            (v.y - v_exact).abs() < 0.3 * w * 1e-5,
            "t = {t}: {} against {v_exact}",
            v.y
        );
    }
    // After whole cycles the floor is back where it was, at rest.
    let (x, v) = floor(&prep.sim);
    assert!((x - x0).norm() < 1e-12 && v.norm() == 0.0);
}

#[test]
fn a_shaking_of_a_fraction_of_a_cycle_or_an_unknown_support_is_refused() {
    talus_plugins::link();
    for (vibration, needle) in [
        (
            "(supports: [\"floor\"], velocity: (0.0, 0.3, 0.0), frequency: 20.0, duration: 0.21)",
            "whole number of cycles",
        ),
        (
            "(supports: [\"box\"], velocity: (0.0, 0.3, 0.0), frequency: 20.0, duration: 0.2)",
            "unknown support `box`",
        ),
    ] {
        let text = scenario(
            "Body(shape: \"brick\", material: \"brick\", position: (0.0, 0.5, 0.0))",
            &format!("preparation: (duration: 0.5, vibration: {vibration}),"),
        );
        let err = talus_scenario::parse(&text, Path::new("pours.ron"))
            .unwrap()
            .build_preparation()
            .err()
            .expect("refused");
        assert!(err.message.contains(needle), "{err}");
    }
}
