//! Convex hulls of point clouds: the faces they merge, the points they drop, what they refuse, and
//! their mass properties against parry's exact ones for a polyhedron (radius 0) and against the
//! rounded box's (radius > 0).

use nalgebra::Point3;
use parry3d_f64::mass_properties::MassProperties as ParryMass;
use talus_geometry::{convex_hull, HullError, MassProperties, Real, SpheroPolyhedron, Vector};

/// The 8 corners of a box of half-sizes `h` centred on the origin.
fn corners(h: Vector) -> Vec<Vector> {
    (0..8)
        .map(|k| {
            let s = |b: u32, x: Real| if k & b == 0 { -x } else { x };
            Vector::new(s(1, h.x), s(2, h.y), s(4, h.z))
        })
        .collect()
}

/// A small deterministic generator (SplitMix64) for the random clouds: uniform in [0, 1).
struct Draw(u64);
impl Draw {
    fn next(&mut self) -> Real {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as Real / (1u64 << 53) as Real
    }
}

/// parry's mass properties of the hull's triangulation (parry's own quickhull, density 1).
fn parry_mass(points: &[Vector]) -> ParryMass {
    let cloud: Vec<Point3<Real>> = points.iter().map(|p| Point3::from(*p)).collect();
    let (v, t) = parry3d_f64::transformation::convex_hull(&cloud);
    ParryMass::from_convex_polyhedron(1.0, &v, &t)
}

fn sorted(v: Vector) -> [Real; 3] {
    let mut a = [v.x, v.y, v.z];
    a.sort_by(Real::total_cmp);
    a
}

/// The brick's core (31 x 15 x 8 mm outer, 1 mm rounding) given as points: its 8 corners, points
/// inside, points in the middle of faces and of edges. Only the corners may survive.
fn brick_cloud() -> Vec<Vector> {
    let h = Vector::new(0.0145, 0.0065, 0.0030);
    let mut p = corners(h);
    p.push(Vector::zeros());
    p.push(Vector::new(0.003, -0.002, 0.001));
    p.push(Vector::new(h.x, 0.001, -0.002)); // on the +x face
    p.push(Vector::new(-0.004, h.y, 0.0)); // on the +y face
    p.push(Vector::new(0.002, -0.003, -h.z)); // on the -z face
    p.push(Vector::new(0.0, h.y, h.z)); // middle of an edge
    p.push(Vector::new(-h.x, -h.y, 0.001)); // on an edge
    p
}

#[test]
fn a_box_from_points_is_the_rounded_box() {
    let hull = convex_hull(&brick_cloud(), 0.001).unwrap();
    // Six faces, eight corners, twelve edges: the interior, face and edge points are gone.
    assert_eq!(hull.face_count(), 6);
    assert_eq!(hull.vertices().len(), 8);
    assert_eq!(hull.edges().len(), 12);
    assert!(hull.is_solid());
    let brick = SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
    // Same corners (exactly: they are input points) and the same outward normals.
    // parry hands its points back through a normalisation: equal to a few ulps.
    for v in hull.vertices() {
        assert!(
            brick.vertices().iter().any(|c| (c - v).norm() < 1e-15),
            "{v:?} is not a corner"
        );
    }
    for n in hull.face_normals() {
        assert!(
            brick.face_normals().iter().any(|m| (n - m).norm() < 1e-12),
            "normal {n:?}"
        );
    }
    // Counter-clockwise from outside: each face's normal points away from the centre.
    for f in 0..hull.face_count() {
        let c = hull.vertices()[hull.face(f)[0] as usize];
        assert!(hull.face_normals()[f].dot(&c) > 0.0);
    }
    // The same solid to the integrator: the same volume, centre and inertia as the rounded box
    // to 1e-6 (the same cells see the same distances; only the corners' last bits differ), and
    // the Steiner volume of the rounded box to the integrator's 2e-4 at 256 cells across.
    let a = MassProperties::integrate(&hull, 1700.0, 256);
    let b = MassProperties::integrate(&brick, 1700.0, 256);
    assert!((a.volume / b.volume - 1.0).abs() < 1e-6);
    let exact = talus_geometry::mass::rounded_box_volume(0.029, 0.013, 0.006, 0.001);
    assert!(
        (a.volume / exact - 1.0).abs() < 2e-4,
        "{} {exact}",
        a.volume
    );
    assert!((a.centre_of_mass - b.centre_of_mass).norm() < 1e-9);
    let (ia, ib) = (sorted(a.principal_inertia), sorted(b.principal_inertia));
    for k in 0..3 {
        assert!((ia[k] / ib[k] - 1.0).abs() < 1e-6, "{ia:?} {ib:?}");
    }
}

#[test]
fn box_at_radius_zero_matches_parry() {
    let cloud = brick_cloud();
    let hull = convex_hull(&cloud, 0.0).unwrap();
    let ours = MassProperties::integrate(&hull, 1.0, 256);
    let theirs = parry_mass(&cloud);
    // Both exact (tetrahedra of our merged faces, of parry's own triangles): they differ by the
    // round-off of a few dozen terms; 1e-9 leaves room and still catches a lost or flipped face.
    let volume = theirs.mass();
    assert!(
        (ours.volume / volume - 1.0).abs() < 1e-9,
        "{} {volume}",
        ours.volume
    );
    assert!((ours.centre_of_mass - theirs.local_com.coords).norm() < 1e-9 * 0.031);
    let (ia, ib) = (
        sorted(ours.principal_inertia),
        sorted(theirs.principal_inertia()),
    );
    for k in 0..3 {
        assert!((ia[k] / ib[k] - 1.0).abs() < 1e-9, "{ia:?} {ib:?}");
    }
    // The octree's fraction rule, made signed inside the core, gives a rounding thinner than
    // its finest cell the Steiner volume to its own 2e-4 at 256 cells across (mass.rs): the
    // core is not halved.
    let tiny = convex_hull(&cloud, 1e-7).unwrap();
    let sampled = MassProperties::integrate(&tiny, 1.0, 256);
    let steiner = talus_geometry::mass::rounded_box_volume(0.029, 0.013, 0.006, 1e-7);
    assert!(
        (sampled.volume / steiner - 1.0).abs() < 2e-4,
        "{}",
        sampled.volume
    );
}

#[test]
fn random_hull_volume_matches_parry() {
    let mut g = Draw(7);
    let cloud: Vec<Vector> = (0..30)
        .map(|_| Vector::new(g.next(), g.next(), g.next()) * 0.02)
        .collect();
    let hull = convex_hull(&cloud, 0.0).unwrap();
    assert!(hull.is_solid());
    let ours = MassProperties::integrate(&hull, 1.0, 256);
    let theirs = parry_mass(&cloud);
    // Exact both, as for the box: 1e-9 (round-off).
    eprintln!(
        "random hull: {} faces, volume {} against parry {}, rel {:e}",
        hull.face_count(),
        ours.volume,
        theirs.mass(),
        ours.volume / theirs.mass() - 1.0
    );
    assert!((ours.volume / theirs.mass() - 1.0).abs() < 1e-9);
    assert!((ours.centre_of_mass - theirs.local_com.coords).norm() < 1e-9 * 0.02);
    let (ia, ib) = (
        sorted(ours.principal_inertia),
        sorted(theirs.principal_inertia()),
    );
    for k in 0..3 {
        assert!((ia[k] / ib[k] - 1.0).abs() < 1e-9, "{ia:?} {ib:?}");
    }
}

#[test]
fn degenerate_clouds_are_refused() {
    let h = Vector::new(0.01, 0.01, 0.01);
    let c = corners(h);
    assert_eq!(convex_hull(&c[..3], 0.0), Err(HullError::TooFewPoints(3)));
    let mut nan = c.clone();
    nan[5].y = Real::NAN;
    assert_eq!(
        convex_hull(&nan, 0.0),
        Err(HullError::NotFinite { index: 5 })
    );
    let mut dup = c.clone();
    dup.push(c[2]);
    assert_eq!(
        convex_hull(&dup, 0.0),
        Err(HullError::Duplicate {
            first: 2,
            second: 8
        })
    );
    // The four corners of the -z face: a square, no volume.
    let flat: Vec<Vector> = c.iter().copied().filter(|p| p.z < 0.0).collect();
    assert!(matches!(
        convex_hull(&flat, 0.0),
        Err(HullError::Flat { .. })
    ));
    let line: Vec<Vector> = (0..5).map(|k| Vector::x() * k as Real).collect();
    assert!(matches!(
        convex_hull(&line, 0.0),
        Err(HullError::Flat { .. })
    ));
}
