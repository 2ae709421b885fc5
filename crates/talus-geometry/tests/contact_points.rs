//! Contact points of known configurations (issue: the engine, item 3).

use approx::assert_relative_eq;
use talus_geometry::contact::all_contacts;
use talus_geometry::posed::PosedBuffers;
use talus_geometry::{Rotation, SpheroPolyhedron, SubContactKind, Vector};

fn brick() -> SpheroPolyhedron {
    SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap()
}

/// A brick lying flat (its 31 x 15 mm face down) on a board, sunk by 0.1 mm.
#[test]
fn brick_flat_on_board_gives_four_vertex_face_points() {
    let b = brick();
    let board = SpheroPolyhedron::board(1.0, 1.0, 0.0005).unwrap();
    // Brick local z (8 mm) along world y: rotate about x by -90 deg.
    let rot = Rotation::from_axis_angle(&Vector::x_axis(), -std::f64::consts::FRAC_PI_2);
    let h = 1e-4;
    let y = 0.004 + 0.0005 - h;
    let pb = PosedBuffers::new(&b, Vector::new(0.1, y, -0.05), rot);
    let pf = PosedBuffers::new(&board, Vector::zeros(), Rotation::identity());
    let contacts = all_contacts(&pb.view(&b), &pf.view(&board));
    assert_eq!(contacts.len(), 4, "{contacts:#?}");
    for (c, g) in &contacts {
        assert_eq!(c.kind, SubContactKind::VertexFace);
        assert_relative_eq!(g.overlap, h, max_relative = 1e-9);
        assert_relative_eq!(g.normal, Vector::y(), epsilon = 1e-12);
        // Middle of the overlap: between the board's surface and the vertex sphere's bottom.
        assert_relative_eq!(g.point.y, 0.0005 - h / 2.0, epsilon = 1e-12);
    }
    // The same pair seen the other way gives face-vertex points with the opposite normal.
    let back = all_contacts(&pf.view(&board), &pb.view(&b));
    assert_eq!(back.len(), 4);
    assert!(back
        .iter()
        .all(|(c, g)| c.kind == SubContactKind::FaceVertex && g.normal.y < -0.999));
}

/// Two bricks crossed at right angles, the upper one's bottom long edge on the lower one's top
/// long edge: one edge-edge point.
#[test]
fn crossed_bricks_edge_on_edge_give_one_edge_edge_point() {
    let b = brick();
    // Lower brick: long axis along x, rotated 45 deg about x so that an edge is on top.
    let q1 = Rotation::from_axis_angle(&Vector::x_axis(), std::f64::consts::FRAC_PI_4);
    // Upper brick: long axis along z, rotated 45 deg about z so that an edge points down.
    let q2 = Rotation::from_axis_angle(&Vector::y_axis(), std::f64::consts::FRAC_PI_2)
        * Rotation::from_axis_angle(&Vector::x_axis(), std::f64::consts::FRAC_PI_4);
    let (hy, hz): (f64, f64) = (0.0065, 0.003); // core half sizes across the long axis
                                                // Height of the topmost core edge of the lower brick after the 45 deg turn:
    let e_top = (hy + hz) * std::f64::consts::FRAC_1_SQRT_2;
    let lower = PosedBuffers::new(&b, Vector::zeros(), q1);
    let h = 2e-4;
    let upper = PosedBuffers::new(&b, Vector::new(0.0, 2.0 * e_top + 0.002 - h, 0.0), q2);
    let contacts = all_contacts(&upper.view(&b), &lower.view(&b));
    assert_eq!(contacts.len(), 1, "{contacts:#?}");
    let (c, g) = contacts[0];
    assert_eq!(c.kind, SubContactKind::EdgeEdge);
    assert_relative_eq!(g.overlap, h, max_relative = 1e-6);
    assert_relative_eq!(g.normal, Vector::y(), epsilon = 1e-9);
    // The lower brick's top edge runs along x at z = (hy - hz)/sqrt 2; the upper brick's bottom
    // edge along z at x = -(hy - hz)/sqrt 2: the point is their crossing, mid-overlap.
    let off = (hy - hz) * std::f64::consts::FRAC_1_SQRT_2;
    assert_relative_eq!(
        g.point,
        Vector::new(-off, e_top + 0.001 - h / 2.0, off),
        epsilon = 1e-9
    );
}

/// Two bricks lying flat, face to face, the upper one shifted along x and turned about the
/// vertical: the contact points are the corners of the overlap polygon of the two faces.
#[test]
fn brick_on_brick_face_to_face_gives_overlap_polygon_corners() {
    let b = brick();
    let flat = Rotation::from_axis_angle(&Vector::x_axis(), -std::f64::consts::FRAC_PI_2);
    let h = 1e-4;
    let lower = PosedBuffers::new(&b, Vector::zeros(), flat);
    // Upper brick shifted by 20 mm along x and 2 mm along z: the overlap of the two 29 x 13 mm
    // core faces is the rectangle x in [5.5, 14.5] mm, z in [-4.5, 6.5] mm. Its corners are one
    // upper vertex, one lower vertex and two crossings of edges.
    let upper = PosedBuffers::new(&b, Vector::new(0.020, 0.008 - h, 0.002), flat);
    let contacts = all_contacts(&upper.view(&b), &lower.view(&b));
    let count = |k| contacts.iter().filter(|(c, _)| c.kind == k).count();
    assert_eq!(contacts.len(), 4, "{contacts:#?}");
    assert_eq!(count(SubContactKind::VertexFace), 1);
    assert_eq!(count(SubContactKind::FaceVertex), 1);
    assert_eq!(count(SubContactKind::EdgeEdge), 2);
    let mut corners: Vec<(i64, i64)> = contacts
        .iter()
        .map(|(_, g)| {
            (
                (g.point.x * 1e5).round() as i64,
                (g.point.z * 1e5).round() as i64,
            )
        })
        .collect();
    corners.sort();
    assert_eq!(
        corners,
        vec![(550, -450), (550, 650), (1450, -450), (1450, 650)]
    );

    // Turned by 30 deg about the vertical as well: the overlap polygon now has corners at
    // crossings of the edges too, and every point is a vertex-face or an edge-edge one.
    let turned = Rotation::from_axis_angle(&Vector::y_axis(), std::f64::consts::FRAC_PI_6) * flat;
    let upper = PosedBuffers::new(&b, Vector::new(0.006, 0.008 - h, 0.002), turned);
    let contacts = all_contacts(&upper.view(&b), &lower.view(&b));
    let ee = contacts
        .iter()
        .filter(|(c, _)| c.kind == SubContactKind::EdgeEdge)
        .count();
    assert!(ee >= 2, "{contacts:#?}");
    for (c, g) in &contacts {
        assert!(matches!(
            c.kind,
            SubContactKind::VertexFace | SubContactKind::FaceVertex | SubContactKind::EdgeEdge
        ));
        assert_relative_eq!(g.overlap, h, max_relative = 1e-6);
        assert_relative_eq!(g.normal, Vector::y(), epsilon = 1e-9);
    }
    // The corners found bound a convex polygon whose area is the overlap of the two faces,
    // measured independently by sampling points inside both cores' rectangles.
    let pts: Vec<(f64, f64)> = contacts
        .iter()
        .map(|(_, g)| (g.point.x, g.point.z))
        .collect();
    let hull_area = convex_area(&pts);
    let (cx, cz) = (0.006, 0.002);
    let (c30, s30) = (
        std::f64::consts::FRAC_PI_6.cos(),
        std::f64::consts::FRAC_PI_6.sin(),
    );
    let n = 600;
    let mut inside = 0usize;
    for a in 0..n {
        for k in 0..n {
            let x = -0.0145 + 0.029 * (a as f64 + 0.5) / n as f64;
            let z = -0.0065 + 0.013 * (k as f64 + 0.5) / n as f64;
            // in the upper brick's frame (turned by 30 deg about +y):
            let (dx, dz) = (x - cx, z - cz);
            let (u, w) = (c30 * dx - s30 * dz, s30 * dx + c30 * dz);
            if u.abs() < 0.0145 && w.abs() < 0.0065 {
                inside += 1;
            }
        }
    }
    let sampled = inside as f64 / (n * n) as f64 * 0.029 * 0.013;
    assert_relative_eq!(hull_area, sampled, max_relative = 0.01);
}

fn convex_area(pts: &[(f64, f64)]) -> f64 {
    let (cx, cz) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let c = (cx / pts.len() as f64, cz / pts.len() as f64);
    let mut p = pts.to_vec();
    p.sort_by(|a, b| {
        (a.1 - c.1)
            .atan2(a.0 - c.0)
            .total_cmp(&(b.1 - c.1).atan2(b.0 - c.0))
    });
    let mut area = 0.0;
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        area += a.0 * b.1 - b.0 * a.1;
    }
    area.abs() / 2.0
}

/// The candidate list comes sorted (the Verlet list merges it with sorted histories): two bricks
/// turned about skew axes, within a margin wide enough for every kind of feature pair.
#[test]
fn candidates_come_sorted_and_unique() {
    use talus_geometry::contact::{candidates, CandidateScratch};
    let b = brick();
    let q1 = Rotation::from_axis_angle(&Vector::x_axis(), 0.4)
        * Rotation::from_axis_angle(&Vector::y_axis(), 0.3);
    let q2 = Rotation::from_axis_angle(&Vector::z_axis(), 0.9)
        * Rotation::from_axis_angle(&Vector::x_axis(), -0.7);
    let lower = PosedBuffers::new(&b, Vector::zeros(), q1);
    let upper = PosedBuffers::new(&b, Vector::new(0.004, 0.013, 0.002), q2);
    let mut out = Vec::new();
    candidates(
        &upper.view(&b),
        &lower.view(&b),
        0.01,
        &mut out,
        &mut CandidateScratch::default(),
    );
    let kinds: std::collections::BTreeSet<_> = out.iter().map(|l| l.candidate.kind).collect();
    assert!(
        kinds.len() >= 4,
        "too few kinds to test the order: {kinds:?}"
    );
    assert!(
        out.windows(2).all(|w| w[0].candidate < w[1].candidate),
        "{out:#?}"
    );
    // Each gap is a lower bound of the swept spheres' gap, and every listed pair is within it.
    for l in &out {
        assert!(l.gap < 0.01, "{l:?}");
    }
    let touching = all_contacts(&upper.view(&b), &lower.view(&b));
    for (c, g) in &touching {
        let l = out.iter().find(|l| l.candidate == *c).expect("listed");
        assert!(
            f64::from(l.gap) <= -g.overlap,
            "{l:?} vs overlap {}",
            g.overlap
        );
    }
}
