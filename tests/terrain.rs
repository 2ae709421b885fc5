//! Terrain supports (docs/geometry.md, "Terrain"): the closed forms hold on a triangle mesh as
//! on a board, and a brick sliding across a thousand triangle edges keeps its force and closes
//! its energy budget.

mod common;
use common::*;
use talus_core::{ContactForce, Inertia, Vector};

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

const BOARD: &str = "\"board\": Board(length: 2.0, width: 0.5, radius: 0.001)";
/// The same board as a terrain of two triangles.
const TWO_TRIANGLES: &str =
    "\"board\": TriangleMesh(file: \"terrain/board-2x0.5.obj\", radius: 0.001)";

#[test]
fn brick_slides_down_a_45_deg_two_triangle_mesh_at_3_746() {
    let a = acceleration(
        "brick-slide-45.ron",
        &[(BOARD, TWO_TRIANGLES)],
        &downhill(45.0),
        0.05,
        0.2,
    );
    let t = 45f64.to_radians();
    let expected = G * (t.sin() - 0.46 * t.cos());
    eprintln!("brick on a 45 deg mesh: a = {a:.5} m/s2 (closed form {expected:.5})");
    // As on the board (tests/friction.rs): 1 % covers the tangential springs' stick-slip at the
    // start, measured from 0.05 s on; a missing or doubled contact point would be tens of %.
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a = {a} m/s2, expected {expected}"
    );
}

#[test]
fn sphere_rolls_down_a_20_deg_mesh_at_five_sevenths_g_sin() {
    // A flat raster of 5 mm cells: the sphere crosses some twenty triangle edges.
    let raster = "\"board\": UndulatedRaster(length: 2.0, width: 0.5, cell: 0.005, \
                  amplitude: 0.0, wavelength: 1.0, radius: 0.001)";
    let a = acceleration(
        "sphere-roll-20.ron",
        &[(BOARD, raster)],
        &downhill(20.0),
        0.05,
        0.2,
    );
    let t = 20f64.to_radians();
    let expected = 5.0 / 7.0 * G * t.sin();
    eprintln!("sphere rolling on a 20 deg mesh: a = {a:.5} m/s2 (closed form {expected:.5})");
    // 1 %, as on the board: the slip that would follow a lost tangential history at each edge
    // (rolling turned into sliding at g (sin - mu cos)) would be far more.
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a = {a} m/s2, expected {expected}"
    );
}

/// A brick launched at 3 m/s flat on a horizontal terrain (a flat raster of `cell` m, or a board
/// with `cell` 0), turned by 30 deg so that its edges cross the triangles' edges obliquely.
fn sliding_brick(cell: f64) -> talus_scenario::Built {
    let shape = if cell > 0.0 {
        format!(
            "UndulatedRaster(length: 1.3, width: 0.1, cell: {cell}, amplitude: 0.0, \
             wavelength: 1.0, radius: 0.001)"
        )
    } else {
        "Board(length: 1.3, width: 0.1, radius: 0.001)".into()
    };
    let text = format!(
        "Scenario(name: \"terrain-slide\", dt: 1e-5, duration: 1.0, output_interval: 0.01,
          materials: [(name: \"clay\", density: 1700.0), (name: \"forex\")],
          shapes: {{\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
                    \"floor\": {shape}}},
          supports: [(name: \"floor\", shape: \"floor\", material: \"forex\",
                      position: (0.0, 0.0, 0.0))],
          bodies: [Body(shape: \"brick\", material: \"clay\", position: (-0.55, 0.005, 0.0013),
                        orientation: Sequence([AxisAngle(axis: (1.0, 0.0, 0.0), degrees: -90.0),
                                               AxisAngle(axis: (0.0, 1.0, 0.0), degrees: 30.0)]),
                        velocity: (3.0, 0.0, 0.0))],
          contacts: [(materials: (\"clay\", \"forex\"), law: \"bilinear\",
                      params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46))])"
    );
    talus_plugins::link();
    let path = scenario_path("terrain-slide.ron");
    talus_scenario::parse(&text, &path)
        .expect("scenario parses")
        .build()
        .expect("scenario builds")
}

/// Slides the brick until it stops; returns the worst energy balance error as a fraction of
/// the initial kinetic energy, the worst deviation of the normal force from the weight and of
/// the friction force from mu times the normal force (fractions of the weight), sampled every
/// 0.1 ms from 20 ms on, and the distance slid (m).
fn slide(cell: f64) -> (f64, f64, f64, f64) {
    let mut b = sliding_brick(cell);
    let e0 = b.sim.budget().total();
    let k0: f64 = b.sim.budget().kinetic.iter().sum();
    let x0 = only_body(&b.sim).0.position.x;
    let weight = only_body(&b.sim).2.mass * G;
    let (mut balance, mut normal, mut friction) = (0.0f64, 0.0f64, 0.0f64);
    let mut steps = 0;
    loop {
        b.sim.advance(10, &mut []);
        steps += 10;
        let e = b.sim.budget();
        balance = balance.max((e.total() - e0).abs() / k0);
        let (_, vel, _) = only_body(&b.sim);
        let moving = vel.linear.x > 0.05;
        if steps >= 2000 && moving {
            let mut q = b.sim.world().query::<(&ContactForce, &Inertia)>();
            let f = q.iter().next().unwrap().0.force;
            normal = normal.max((f.y - weight).abs() / weight);
            friction = friction.max((f.x + 0.46 * f.y).abs() / weight);
        }
        if !moving && steps > 2000 {
            break;
        }
        assert!(steps < 200_000, "still sliding after 2 s");
    }
    let slid = only_body(&b.sim).0.position.x - x0;
    (balance, normal, friction, slid)
}

#[test]
fn brick_slides_across_a_thousand_triangle_edges_without_a_jump() {
    // 1 mm cells: the brick's path (1 m) crosses 1000 columns, each with two edges under it
    // (a cell's side and its diagonal).
    let (balance, normal, friction, slid) = slide(0.001);
    let (b_balance, b_normal, b_friction, b_slid) = slide(0.0);
    eprintln!(
        "mesh: balance {balance:.2e}, normal {normal:.2e}, friction {friction:.2e}, slid \
         {slid:.4} m; board: {b_balance:.2e}, {b_normal:.2e}, {b_friction:.2e}, {b_slid:.4} m"
    );
    // Slid with a = mu g: v0^2 / (2 mu g) = 0.997 m, through ~1000 cells of 1 mm.
    let expected = 9.0 / (2.0 * 0.46 * G);
    assert!((slid - expected).abs() < 0.01 * expected, "slid {slid} m");
    assert!(
        balance < 1e-4,
        "energy balance error {balance} of the kinetic energy"
    );
    // A point lost or doubled at an edge would move the normal force by a quarter of the weight
    // or more; the board's own fluctuations bound what is left.
    assert!(
        normal < 1e-3,
        "normal force off the weight by {normal} of it"
    );
    assert!(
        friction < 1e-3,
        "friction off mu N by {friction} of the weight"
    );
}

/// Local inclination (deg) of the undulated slope of `scenarios/undulated-slope.ron` at
/// downhill coordinate `x` (m, along the slope plane): 20 deg less the rise of the undulation.
fn undulated_inclination(x: f64) -> f64 {
    let (a, l) = (0.02, 0.5);
    let k = 2.0 * std::f64::consts::PI / l;
    20.0 - (a * k * (k * x).cos()).atan().to_degrees()
}

/// The gentlest inclination (deg) under a brick centred at `x` (m): over its half-diagonal
/// (17.2 mm) either way, whatever its yaw.
fn gentlest_under(x: f64) -> f64 {
    (-20..=20)
        .map(|k| undulated_inclination(x + 0.0172 * k as f64 / 20.0))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn bricks_rest_on_an_undulated_slope_only_where_it_is_gentler_than_friction() {
    let mut b = build("undulated-slope.ron", &[]);
    let t = (-20f64).to_radians();
    // Downhill coordinate along the slope plane (the terrain's local x).
    let along = |p: &Vector| p.x * t.cos() + p.y * t.sin();
    let friction_deg = 0.46f64.atan().to_degrees();
    let state = |sim: &talus_core::Simulation| -> Vec<(Vector, f64)> {
        let mut q = sim
            .world()
            .query::<(&talus_core::Pose, &talus_core::Velocity, &Inertia)>();
        q.iter()
            .map(|(p, v, _)| (p.position, v.linear.norm()))
            .collect()
    };
    let start = state(&b.sim);
    let e0 = b.sim.budget().total();
    // 0.5 s of the scenario's 2 s: the bricks have landed, most have stopped.
    b.sim.advance(50_000, &mut []);
    let end = state(&b.sim);
    let e = b.sim.budget();
    let balance = (e.total() - e0).abs() / e.dissipated();
    // Bricks keep their order (one lattice, nothing removed).
    let (mut steep, mut moved_off, mut resting, mut worst) = (0, 0, 0, f64::NEG_INFINITY);
    for ((p0, _), (p, v)) in start.iter().zip(&end) {
        if gentlest_under(along(p0)) > friction_deg {
            steep += 1;
            moved_off += usize::from((p - p0).norm() > 0.02);
        }
        if *v < 1e-3 {
            resting += 1;
            worst = worst.max(gentlest_under(along(p)));
        }
    }
    eprintln!(
        "undulated slope: {steep} of {} bricks landed where all the ground under them is steeper \
         than {friction_deg:.2} deg, {moved_off} of them slid more than 2 cm; {resting} at rest \
         at 0.5 s, the steepest of them on ground no gentler than {worst:.2} deg; energy \
         balance {balance:.2e} of the dissipated ({:.3} J)",
        end.len(),
        e.dissipated()
    );
    // The case tests something: a fair share of the bricks landed where they cannot stay, and
    // most have come to rest.
    assert!(
        steep >= end.len() / 5,
        "{steep} bricks started on steep parts"
    );
    assert!(resting >= end.len() / 2, "{resting} bricks at rest");
    // Static equilibrium: no brick stays where the ground under it is steeper than friction
    // everywhere (0.2 deg: its elastic creep and the 1 mm/s taken as rest).
    assert_eq!(moved_off, steep, "a brick stayed on steep ground");
    assert!(
        worst < friction_deg + 0.2,
        "a brick rests where the gentlest ground under it is {worst} deg (friction angle \
         {friction_deg} deg)"
    );
    assert!(
        balance < 1e-3,
        "energy balance error {balance} of the dissipated"
    );
}

/// The heap of `scenarios/heap-50.ron` poured with lattice seed `seed` on its board, or on the
/// same floor as a flat raster of 2 cm cells (5000 triangles) with `raster`: the centre of mass
/// height and the horizontal radius of gyration of the heap at 0.4 s (m).
fn heap(seed: u32, raster: bool) -> (f64, f64) {
    let seed_edit = format!("random_orientation_seed: {seed})");
    let floor = "\"board\": UndulatedRaster(length: 1.0, width: 1.0, cell: 0.02, amplitude: 0.0, \
                 wavelength: 1.0, radius: 0.001)";
    let mut edits = vec![("random_orientation_seed: 1)", seed_edit.as_str())];
    if raster {
        edits.push((
            "\"board\": Board(length: 1.0, width: 1.0, radius: 0.001)",
            floor,
        ));
    }
    let mut b = build("heap-50.ron", &edits);
    b.sim.advance(40_000, &mut []);
    let mut q = b.sim.world().query::<(&talus_core::Pose, &Inertia)>();
    let p: Vec<Vector> = q.iter().map(|(p, _)| p.position).collect();
    let n = p.len() as f64;
    let c = p.iter().sum::<Vector>() / n;
    let gyration = (p.iter())
        .map(|x| (x.x - c.x).powi(2) + (x.z - c.z).powi(2))
        .sum::<f64>()
        / n;
    (c.y, gyration.sqrt())
}

#[test]
fn a_heap_on_a_mesh_floor_is_the_heap_on_a_board_within_the_seed_scatter() {
    let (b1, b2) = (heap(1, false), heap(2, false));
    let (m1, m2) = (heap(1, true), heap(2, true));
    eprintln!(
        "heap (centre height, radius of gyration, m): board {b1:.4?} {b2:.4?}, mesh {m1:.4?} \
         {m2:.4?}"
    );
    // The heap is chaotic: the mesh's rounding differs from the board's in the last digits and
    // the heaps part like two pours. Each measure of the mesh's heaps must lie within the
    // range of the board's widened by that range on either side (the seed scatter).
    for (name, board, mesh) in [
        ("centre height", [b1.0, b2.0], [m1.0, m2.0]),
        ("radius of gyration", [b1.1, b2.1], [m1.1, m2.1]),
    ] {
        let (lo, hi) = (board[0].min(board[1]), board[0].max(board[1]));
        let spread = hi - lo;
        for m in mesh {
            assert!(
                m > lo - spread && m < hi + spread,
                "{name} {m} m on the mesh, {board:?} m on the board"
            );
        }
    }
}
