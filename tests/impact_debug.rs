use talus_core::*;
use talus_geometry::SpheroPolyhedron;
use talus_law_bilinear::Bilinear;

#[test]
fn sphere_impact() {
    let mut sim = Simulation::new(SolverSettings { dt: 1e-5, gravity: Vector::zeros(), verlet_margin: 5e-4 }, vec!["a".into(), "b".into()]).unwrap();
    let ball = sim.add_shape(SpheroPolyhedron::sphere(0.01).unwrap());
    let board = sim.add_shape(SpheroPolyhedron::board(1.0, 1.0, 0.001).unwrap());
    let m = 0.01;
    sim.set_law(0, 1, "bilinear", Box::new(Bilinear { kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46 }), false);
    sim.spawn_support("floor", board, 1, Pose { position: Vector::zeros(), orientation: Rotation::identity() }, Velocity::default(), None);
    let e = sim.spawn_body(ball, 0, Pose { position: Vector::new(0.0, 0.0111, 0.0), orientation: Rotation::identity() },
        Velocity { linear: Vector::new(0.0, -1.0, 0.0), angular: Vector::zeros() }, Inertia { mass: m, principal: Vector::repeat(0.4 * m * 1e-4) });
    println!("dt crit {:?}", sim.critical_time_step());
    let mut obs: Vec<Box<dyn Observer>> = vec![];
    for _ in 0..100 {
        sim.advance(100, &mut obs);
        let v = sim.world().get::<&Velocity>(e).unwrap().linear;
        let b = sim.budget();
        println!("t {:.4} vy {:.6} total {:.3e} stored {:.3e} diss {:.3e} rebuilds {}", sim.time(), v.y, b.total(), b.stored_elastic, b.dissipated(), sim.list_rebuilds());
    }
}
