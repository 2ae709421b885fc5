//! The piled arrangement (`manzella-2009-piled.ron`): 10 114 bricks laid in courses in the box,
//! none touching another, a wall or the box floor before they settle, all inside the box, and
//! their mass the experiment's 40 litres at about 1600 kg/m3.

mod common;
use talus_core::{Inertia, Pose};

#[test]
fn the_pile_is_laid_inside_the_box_without_overlaps() {
    let mut built = common::build("manzella-2009-piled.ron", &[]);
    built.sim.advance(1, &mut []);
    // Laid with gaps larger than any tilt or turn can close: no contact at all.
    let (_, active) = built.sim.subcontact_counts();
    assert_eq!(active, 0, "{active} sub-contacts before the pile settles");
    let world = built.sim.world();
    let mut q = world.query::<(&Pose, &Inertia)>();
    let bricks: Vec<_> = q.iter().map(|(p, i)| (p.position, i.mass)).collect();
    assert_eq!(bricks.len(), 10_114);
    // In the slope's frame: up the slope from the hinge (sigma), off the slope (eta), across.
    let c = std::f64::consts::FRAC_1_SQRT_2;
    for (x, _) in &bricks {
        let (sigma, eta) = (c * (x.y - x.x), c * (x.x + x.y));
        // The box: sigma in [sqrt 2, sqrt 2 + 0.6], |z| < 0.2 m; a brick's half-length 15.5 mm
        // and half-width 7.5 mm must fit inside.
        assert!(
            sigma > 2f64.sqrt() + 0.0155 && sigma < 2f64.sqrt() + 0.6 - 0.0155,
            "{x:?}"
        );
        assert!(x.z.abs() < 0.2 - 0.0075 && eta > 0.004, "{x:?}");
    }
    // 40 l at about 1600 kg/m3: 64 kg (10 114 bricks of 6.25 g: 63.2 kg).
    let mass: f64 = bricks.iter().map(|(_, m)| m).sum();
    assert!((mass - 64.0).abs() < 1.5, "mass {mass} kg");
}
