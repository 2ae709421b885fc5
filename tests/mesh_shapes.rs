//! Block shapes from points and files (docs/geometry.md): an OBJ block has the mass properties of
//! the same block written as a `Polyhedron` and the frustum's closed-form volume; STL files, ASCII
//! and binary, read as the OBJ; a non-convex OBJ is refused with the file and the reason, its
//! hull is the cube less the dented corner; the bevelled brick slides down the 45 deg board at
//! g (sin t - mu cos t) like the brick.

mod common;
use common::*;
use talus_core::Vector;
use talus_geometry::{MassProperties, SpheroPolyhedron};
use talus_scenario::make_shape_in;
use talus_scenario::schema::ShapeDef;

fn scenarios() -> std::path::PathBuf {
    scenario_path("")
}

fn mesh(file: &str, radius: f64, hull: bool) -> Result<SpheroPolyhedron, String> {
    let def = ShapeDef::Mesh {
        file: file.into(),
        radius,
        hull,
    };
    make_shape_in(&def, &scenarios())
}

/// The frustum of scenarios/shapes/frustum-block.obj written as a `Polyhedron` with quad faces.
fn frustum_polyhedron(radius: f64) -> SpheroPolyhedron {
    let (b, t, h) = (0.01, 0.006, 0.01);
    let v = vec![
        [-b, -b, 0.0],
        [b, -b, 0.0],
        [-b, b, 0.0],
        [b, b, 0.0],
        [-t, -t, h],
        [t, -t, h],
        [-t, t, h],
        [t, t, h],
    ];
    let def = ShapeDef::Polyhedron {
        vertices: v,
        faces: vec![
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
        ],
        edges: vec![],
        radius,
    };
    make_shape_in(&def, &scenarios()).unwrap()
}

/// Frustum volume h/3 (A1 + A2 + sqrt(A1 A2)) of the 20 mm / 12 mm square frustum, 10 mm high.
const FRUSTUM_VOLUME: f64 = 0.01 / 3.0 * (4e-4 + 1.44e-4 + 2.4e-4);

#[test]
fn obj_block_is_the_polyhedron() {
    let obj = mesh("shapes/frustum-block.obj", 0.0, false).unwrap();
    // Two triangles a side in the file, one quad a face in the block.
    assert_eq!(obj.face_count(), 6);
    assert_eq!(obj.vertices().len(), 8);
    // Radius 0: exact integration, the closed form to round-off (1e-12).
    let m = MassProperties::integrate(&obj, 1.0, 256);
    assert!(
        (m.volume / FRUSTUM_VOLUME - 1.0).abs() < 1e-12,
        "{}",
        m.volume
    );
    // A quarter of the height for a pyramid's frustum: z = h (A1 + 2 sqrt(A1 A2) + 3 A2) / 4 (A1 +
    // sqrt(A1 A2) + A2).
    let zc = 0.01 * (4e-4 + 2.0 * 2.4e-4 + 3.0 * 1.44e-4) / (4.0 * (4e-4 + 2.4e-4 + 1.44e-4));
    assert!((m.centre_of_mass - Vector::new(0.0, 0.0, zc)).norm() < 1e-12);
    // Rounded by 1 mm: the same cells see the same distances whatever the vertex and face order,
    // so the mass properties agree with the `Polyhedron`'s to 1e-9.
    for r in [0.0, 0.001] {
        let a = MassProperties::integrate(
            &mesh("shapes/frustum-block.obj", r, false).unwrap(),
            2650.0,
            128,
        );
        let b = MassProperties::integrate(&frustum_polyhedron(r), 2650.0, 128);
        assert!((a.mass / b.mass - 1.0).abs() < 1e-9);
        assert!((a.centre_of_mass - b.centre_of_mass).norm() < 1e-12);
        for k in 0..3 {
            let (x, y) = (a.principal_inertia[k], b.principal_inertia[k]);
            assert!((x / y - 1.0).abs() < 1e-9, "{x} {y}");
        }
    }
}

/// The frustum's triangles as an ASCII and as a binary STL, in a folder of their own.
fn write_stls(dir: &std::path::Path) {
    let obj =
        talus_scenario::meshfile::read_mesh(&scenarios().join("shapes/frustum-block.obj")).unwrap();
    let (v, faces) = obj;
    let mut ascii = String::from("solid frustum\n");
    let mut binary = vec![0u8; 80];
    binary.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in &faces {
        let p: Vec<Vector> = f.iter().map(|&i| v[i as usize]).collect();
        let n = (p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
        ascii += &format!("facet normal {} {} {}\nouter loop\n", n.x, n.y, n.z);
        for c in n.iter() {
            binary.extend_from_slice(&(*c as f32).to_le_bytes());
        }
        for q in &p {
            ascii += &format!("vertex {} {} {}\n", q.x, q.y, q.z);
            for c in q.iter() {
                binary.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        ascii += "endloop\nendfacet\n";
        binary.extend_from_slice(&[0, 0]);
    }
    ascii += "endsolid frustum\n";
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("ascii.stl"), ascii).unwrap();
    std::fs::write(dir.join("binary.STL"), binary).unwrap();
}

#[test]
fn stl_files_read_as_the_obj() {
    let dir = std::env::temp_dir().join(format!("talus-mesh-shapes-{}", std::process::id()));
    write_stls(&dir);
    for name in ["ascii.stl", "binary.STL"] {
        let def = ShapeDef::Mesh {
            file: name.into(),
            radius: 0.0,
            hull: false,
        };
        let s = make_shape_in(&def, &dir).unwrap();
        // STL stores f32: the corners move by up to 6e-8 relative, the volume by about as much.
        let m = MassProperties::integrate(&s, 1.0, 256);
        assert!(
            (m.volume / FRUSTUM_VOLUME - 1.0).abs() < 1e-6,
            "{name}: {}",
            m.volume
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_convex_obj_is_refused_with_the_file_and_the_reason() {
    let edit = (
        "\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001)",
        "\"brick\": Mesh(file: \"shapes/dented-cube.obj\", radius: 0.001)",
    );
    let e = match load("brick-slide-45.ron", &[edit]).build() {
        Ok(_) => panic!("a dented cube was accepted"),
        Err(e) => e.to_string(),
    };
    eprintln!("{e}");
    assert!(e.contains("shapes[\"brick\"]"), "{e}");
    assert!(e.contains("dented-cube.obj"), "{e}");
    assert!(e.contains("not convex: vertex"), "{e}");
    // Its hull is the cube less the dented corner's tetrahedron: a^3 (1 - 1/6), 7 corners.
    let hull = mesh("shapes/dented-cube.obj", 0.0, true).unwrap();
    assert_eq!(hull.vertices().len(), 7);
    assert_eq!(hull.face_count(), 7);
    let v = MassProperties::integrate(&hull, 1.0, 256).volume;
    assert!((v / (1e-6 * 5.0 / 6.0) - 1.0).abs() < 1e-12, "{v}");
    // A missing file is named too.
    let e = mesh("shapes/no-such-block.obj", 0.0, false).unwrap_err();
    assert!(
        e.contains("no-such-block.obj") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn bevelled_brick_slides_down_45_deg_at_g_sin_minus_mu_cos() {
    // The bevelled brick lies on its untouched bottom face; friction does not see the shape, so
    // a = g (sin 45 - 0.46 cos 45) = 3.746 m/s2 as for the brick, within the brick test's 1 %.
    let edit = (
        "\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001)",
        "\"brick\": Mesh(file: \"shapes/bevelled-brick.obj\", radius: 0.001)",
    );
    let t = 45f64.to_radians();
    let dir = Vector::new(t.cos(), -t.sin(), 0.0);
    let mut b = build("brick-slide-45.ron", &[edit]);
    let dt = b.sim.settings().dt;
    b.sim.advance((0.05 / dt).round() as u64, &mut []);
    let v1 = speed_along(&b.sim, &dir);
    b.sim.advance((0.15 / dt).round() as u64, &mut []);
    let v2 = speed_along(&b.sim, &dir);
    let a = (v2 - v1) / 0.15;
    let expected = 9.81 * (t.sin() - 0.46 * t.cos());
    eprintln!("bevelled brick on 45 deg: a = {a:.5} m/s2 (closed form {expected:.5})");
    assert!((a - expected).abs() < 0.01 * expected, "a = {a}");
}

#[test]
fn bevelled_brick_is_the_brick_less_its_bevels() {
    let s = mesh("shapes/bevelled-brick.obj", 0.0, false).unwrap();
    assert_eq!(s.face_count(), 6);
    // Each bevel turns its face by 2 deg: the angle between the top's normal and +z.
    let n = s
        .face_normals()
        .iter()
        .find(|n| n.z > 0.9)
        .expect("a top face");
    assert!((n.z.acos().to_degrees() - 2.0).abs() < 1e-9);
    // Core volume: the 29 x 13 x 6 mm box less the three wedges the bevels cut, (1/2) L^2
    // tan 2 deg times the width each; where two wedges overlap the sum cuts twice, so the core
    // is above box - cuts, by less than the overlaps (each under a^3 tan^2 / 3).
    let v = MassProperties::integrate(&s, 1.0, 256).volume;
    let t = 2f64.to_radians().tan();
    let (a, b, c) = (0.029, 0.013, 0.006);
    let cuts = 0.5 * a * a * t * b + 0.5 * a * a * t * c + 0.5 * c * c * t * b;
    let lower = a * b * c - cuts;
    assert!(v > lower && v < lower + a.powi(3) * t * t, "{v} {lower}");
}

#[test]
fn convex_hull_shape_in_a_scenario() {
    let from = "\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001)";
    // The brick's core corners and its centre: the same block as the RoundedBox.
    let corners = "(-0.0145, -0.0065, -0.003), (0.0145, -0.0065, -0.003), \
        (-0.0145, 0.0065, -0.003), (0.0145, 0.0065, -0.003), (-0.0145, -0.0065, 0.003), \
        (0.0145, -0.0065, 0.003), (-0.0145, 0.0065, 0.003), (0.0145, 0.0065, 0.003)";
    let hull =
        format!("\"brick\": ConvexHull(points: [{corners}, (0.0, 0.0, 0.0)], radius: 0.001)");
    let a = only_body(&build("brick-slide-45.ron", &[(from, &hull)]).sim).2;
    let b = only_body(&build("brick-slide-45.ron", &[]).sim).2;
    // The same cells see the same distances: mass and principal inertia to 1e-9.
    assert!((a.mass / b.mass - 1.0).abs() < 1e-9);
    for k in 0..3 {
        let (x, y) = (a.principal[k], b.principal[k]);
        assert!((x / y - 1.0).abs() < 1e-9, "{x} {y}");
    }
    // A repeated point is refused, with the shape and the points named.
    let twice = format!(
        "\"brick\": ConvexHull(points: [{corners}, (0.0145, 0.0065, 0.003)], radius: 0.001)"
    );
    let e = match load("brick-slide-45.ron", &[(from, &twice)]).build() {
        Ok(_) => panic!("a repeated point was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("shapes[\"brick\"]") && e.contains("points 7 and 8 are the same point"),
        "{e}"
    );
}
