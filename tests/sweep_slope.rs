//! A sweep variant with another slope angle turns the device about its hinge: the slope board,
//! the box and the bricks by the difference of angles, the horizontal board not at all, the
//! pour's gravity with them; the report is told the new angle and top point.

mod common;
use talus::sweep::{plan, SweepFile, Variant};
use talus_core::{Inertia, Name, Pose, Support, Vector};

fn supports(sim: &talus_core::Simulation) -> Vec<(String, Pose)> {
    let world = sim.world();
    let mut q = world.query::<(&Name, &Pose, &Support)>();
    q.iter().map(|(n, p, _)| (n.0.clone(), *p)).collect()
}

fn bodies(sim: &talus_core::Simulation) -> Vec<Vector> {
    let world = sim.world();
    let mut q = world.query::<(&Pose, &Inertia)>();
    q.iter().map(|(p, _)| p.position).collect()
}

#[test]
fn slope_variant_turns_the_device_about_its_hinge() {
    let base = std::fs::read_to_string(common::scenario_path("manzella-2009-quick.ron")).unwrap();
    let sweep = SweepFile {
        name: "slope".into(),
        base: "manzella-2009-quick.ron".into(),
        seeds: vec![],
        variants: vec![Variant {
            name: "s35".into(),
            contacts: vec![],
            seeds: None,
            duration: None,
            slope_deg: Some(35.0),
            ..Default::default()
        }],
    };
    let runs = plan(&sweep, &base).expect("plans");
    assert_eq!(runs.len(), 1);
    assert!(runs[0].packing.contains("slope35"), "{}", runs[0].packing);
    talus_plugins::link();
    let path = std::path::Path::new("s35.ron");
    let tilted = talus_scenario::parse(&runs[0].text, path).expect("parses");
    let flat = common::load("manzella-2009-quick.ron", &[]);
    let (a, b) = (tilted.build().unwrap(), flat.build().unwrap());

    let angle = 35f64.to_radians();
    let r = talus_core::Rotation::from_axis_angle(&Vector::z_axis(), 10f64.to_radians());
    let normal = Vector::new(angle.sin(), angle.cos(), 0.0);
    let (sa, sb) = (supports(&a.sim), supports(&b.sim));
    assert!(["floor", "slope", "gate"]
        .iter()
        .all(|n| sa.iter().any(|(m, _)| m == n)));
    for ((name, pa), (_, pb)) in sa.iter().zip(&sb) {
        if name == "floor" {
            assert_eq!(pa, pb, "the horizontal board stays");
        }
        if name == "slope" {
            // A board's surface is normal to its local y; it still passes through the hinge,
            // one radius (1 mm) above the core plane.
            let n = pa.orientation * Vector::y();
            assert!((n - normal).norm() < 1e-12, "{n}");
            assert!((n.dot(&(-pa.position)) - 0.001).abs() < 1e-5);
        }
        if name == "gate" {
            assert!(
                (pa.position - r * pb.position).norm() < 1e-12,
                "the box turns"
            );
        }
    }
    // Every brick turned by the 10 deg about the hinge line (the origin, along Z).
    for (pa, pb) in bodies(&a.sim).iter().zip(bodies(&b.sim)) {
        assert!((pa - r * pb).norm() < 1e-12);
    }
    // The pour's gravity stays normal to the (new) slope.
    let g = tilted.build_preparation().unwrap().sim.settings().gravity;
    assert!((g + 9.81 * normal).norm() < 1e-4, "{g}");
    // ... and the packing's fill is measured under that same gravity.
    assert_eq!(tilted.preparation_gravity().unwrap(), g);
    // The report measures on a 35 deg slope from the turned top point.
    let (slope, top) = tilted.report_geometry();
    assert!((slope.unwrap() - 35.0).abs() < 1e-12);
    let top = top.unwrap();
    let expected = r * Vector::new(-1.424, 1.424, 0.0);
    assert!((top[0] - expected.x).abs() < 1e-12 && (top[1] - expected.y).abs() < 1e-12);
}
