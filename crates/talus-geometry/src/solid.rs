//! Whether a polyhedral core is a proper solid: closed, consistently oriented with its faces
//! counter-clockwise seen from outside, convex, and of positive volume. The contact tests assume
//! all four for a core with several faces; a shape that breaks one of them would be accepted by
//! the face-by-face checks of [`SpheroPolyhedron::new`] and then give wrong contacts.

use crate::edges::{check_closed, EdgeFault};
use crate::math::{Real, Vector};
use crate::shape::SpheroPolyhedron;

/// Signed volume (m^3) of the core, positive when its faces are counter-clockwise seen from
/// outside (the divergence theorem over the fan triangles of each face).
pub fn core_volume(s: &SpheroPolyhedron) -> Real {
    let v = s.vertices();
    let mut six_v = 0.0;
    for f in 0..s.face_count() {
        let face = s.face(f);
        let p0 = v[face[0] as usize];
        for k in 1..face.len() - 1 {
            let (p1, p2) = (v[face[k] as usize], v[face[k + 1] as usize]);
            six_v += p0.dot(&p1.cross(&p2));
        }
    }
    six_v / 6.0
}

/// Checks that a core with two faces or more is a closed, outward-facing, convex polyhedron of
/// positive volume, or says which rule fails and where (face or edge indices). Cores with at most
/// one face (a sphere, a board, a wire) are not solids and pass.
pub fn check_solid(s: &SpheroPolyhedron) -> Result<(), String> {
    if s.face_count() < 2 {
        return Ok(());
    }
    let v = s.vertices();
    let faces = (0..s.face_count()).map(|f| s.face(f));
    match check_closed(faces) {
        Ok(()) => {}
        Err(EdgeFault::SameWay { first, face, a, b }) => {
            return Err(format!(
                "faces {first} and {face} both run along edge {a} -> {b} in the same direction: \
                 faces must be counter-clockwise seen from outside"
            ))
        }
        Err(EdgeFault::Open { face, a, b }) => {
            return Err(format!(
                "the polyhedron is open: edge {a} - {b} of face {face} bounds no other face \
                 (a solid's every edge bounds two faces)"
            ))
        }
    }
    let scale = v
        .iter()
        .map(|p| (p - v[0]).norm())
        .fold(0.0, Real::max)
        .max(Real::MIN_POSITIVE);
    let volume = core_volume(s);
    if volume.abs() <= 1e-9 * scale.powi(3) {
        return Err(format!(
            "the polyhedron has no volume ({volume:e} m^3): its vertices are coplanar"
        ));
    }
    if volume < 0.0 {
        return Err(format!(
            "the polyhedron is inside out (volume {volume:e} m^3): faces must be \
             counter-clockwise seen from outside"
        ));
    }
    // Convex: no vertex in front of a face's plane.
    for f in 0..s.face_count() {
        let n: Vector = s.face_normals()[f];
        let p0 = v[s.face(f)[0] as usize];
        for (k, p) in v.iter().enumerate() {
            let h = (p - p0).dot(&n);
            if h > 1e-9 * scale {
                return Err(format!(
                    "the polyhedron is not convex: vertex {k} lies {h:e} m in front of face {f}"
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_faces() -> Vec<Vec<u32>> {
        vec![
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
        ]
    }

    fn cube_vertices(h: Real) -> Vec<Vector> {
        (0..8)
            .map(|k| {
                let s = |b: u32| if k & b == 0 { -h } else { h };
                Vector::new(s(1), s(2), s(4))
            })
            .collect()
    }

    #[test]
    fn a_cube_is_a_solid_of_its_volume() {
        let s = SpheroPolyhedron::new(cube_vertices(0.5), &cube_faces(), &[], 0.0).unwrap();
        check_solid(&s).unwrap();
        // A unit cube: volume 1 m^3 up to rounding.
        assert!((core_volume(&s) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn inside_out_open_and_flat_cores_are_refused() {
        let reversed: Vec<Vec<u32>> = cube_faces()
            .into_iter()
            .map(|f| f.into_iter().rev().collect())
            .collect();
        let s = SpheroPolyhedron::new(cube_vertices(0.5), &reversed, &[], 0.0).unwrap();
        assert!(check_solid(&s).unwrap_err().contains("inside out"));
        let open = &cube_faces()[..5];
        let s = SpheroPolyhedron::new(cube_vertices(0.5), open, &[], 0.0).unwrap();
        assert!(check_solid(&s).unwrap_err().contains("open"));
        // Two faces back to back: closed, but flat.
        let v = vec![Vector::zeros(), Vector::x(), Vector::y()];
        let s = SpheroPolyhedron::new(v, &[vec![0, 1, 2], vec![0, 2, 1]], &[], 0.0).unwrap();
        assert!(check_solid(&s).unwrap_err().contains("no volume"));
    }

    #[test]
    fn a_dented_core_is_not_convex() {
        // A cube with its corner 7 moved inside: a dent.
        let mut v = cube_vertices(0.5);
        v[7] = Vector::new(0.1, 0.1, 0.1);
        // Triangulated faces keep every face planar whatever the dent.
        let faces: Vec<Vec<u32>> = cube_faces()
            .into_iter()
            .flat_map(|f| vec![vec![f[0], f[1], f[2]], vec![f[0], f[2], f[3]]])
            .collect();
        let s = SpheroPolyhedron::new(v, &faces, &[], 0.0).unwrap();
        assert!(check_solid(&s).unwrap_err().contains("not convex"));
    }
}
