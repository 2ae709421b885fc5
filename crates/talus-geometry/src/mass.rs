//! Mass properties of a rounded shape by numerical integration.
//!
//! The rounded shape is the set of points within `r` of the core. Its volume, centre of mass and
//! inertia tensor are integrated over an adaptive octree: a cell whose centre is deeper than its
//! half-diagonal inside (or outside) the shape is whole, the others are split, and the cells left
//! at the finest level count by the fraction of their width that the signed distance says is
//! inside. The distance to the core is 1-Lipschitz, which makes the whole-cell tests exact.
//! (parry's `RoundShape` mass properties ignore the radius, hence this module.)

use crate::contact::point_core_distance;
use crate::math::{Matrix3, Real, Rotation, Vector};
use crate::posed::PosedBuffers;
use crate::shape::SpheroPolyhedron;

/// Mass properties of a rigid body of uniform density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Volume (m^3).
    pub volume: Real,
    /// Mass (kg).
    pub mass: Real,
    /// Centre of mass in the shape's local frame (m).
    pub centre_of_mass: Vector,
    /// Principal moments of inertia about the centre of mass (kg m^2), along the axes of
    /// `principal_frame` (in increasing order, unless the shape's own axes are already principal).
    pub principal_inertia: Vector,
    /// Rotation from the principal frame to the shape's local frame: column k of its matrix is the
    /// k-th principal axis in local coordinates.
    pub principal_frame: Rotation,
}

#[derive(Default)]
struct Moments {
    m0: Real,
    m1: Vector,
    m2: Matrix3,
}

impl Moments {
    /// Adds a cube of side `h` centred on `c`, of which `fraction` is inside the shape.
    fn add_cube(&mut self, c: &Vector, h: Real, fraction: Real) {
        let v = h * h * h * fraction;
        self.m0 += v;
        self.m1 += c * v;
        // Second moment of a uniform cube about the origin: v (c c^T + h^2/12 I).
        self.m2 += (c * c.transpose() + Matrix3::identity() * (h * h / 12.0)) * v;
    }
}

impl MassProperties {
    /// Integrates the mass properties of `shape` with uniform `density` (kg/m^3). `resolution` is
    /// the number of finest cells across the shape's largest extent (256 gives a relative error
    /// of about 1e-5 on the brick's volume); the cost grows as its square.
    ///
    /// A closed core swept by no sphere (radius 0) is integrated exactly instead
    /// ([`Self::of_polyhedron`]).
    pub fn integrate(shape: &SpheroPolyhedron, density: Real, resolution: u32) -> MassProperties {
        if shape.radius() == 0.0 && shape.is_solid() {
            return Self::of_polyhedron(shape, density);
        }
        let posed = PosedBuffers::new(shape, Vector::zeros(), Rotation::identity());
        let r = shape.radius();
        let (mut lo, mut hi) = (
            Vector::repeat(Real::INFINITY),
            Vector::repeat(-Real::INFINITY),
        );
        for v in shape.vertices() {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        lo -= Vector::repeat(r);
        hi += Vector::repeat(r);
        let extent = (hi - lo).max();
        // A coarse grid of cubes of side `h0`, then octree refinement down to extent/resolution.
        let coarse = 8u32;
        let h0 = extent / coarse as Real;
        let depth = ((resolution.max(coarse) as Real / coarse as Real)
            .log2()
            .ceil()) as u32;
        let n = ((hi - lo) / h0).map(|x| x.ceil().max(1.0) as u32);
        // Centre the grid on the bounding box, so that a symmetric shape is sampled symmetrically.
        let lo = (lo + hi) * 0.5 - n.map(|k| k as Real) * (h0 * 0.5);
        let mut acc = Moments::default();
        for i in 0..n.x {
            for j in 0..n.y {
                for k in 0..n.z {
                    let c =
                        lo + Vector::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * h0;
                    refine(shape, &posed, r, &c, h0, depth, &mut acc);
                }
            }
        }
        Self::from_moments(&acc, density, extent)
    }

    /// Exact mass properties of a closed convex core with uniform `density` (kg/m^3), its
    /// sweeping radius ignored: the divergence theorem over the tetrahedra joining the vertices'
    /// mean to each face's fan triangles (faces counter-clockwise from outside).
    pub fn of_polyhedron(shape: &SpheroPolyhedron, density: Real) -> MassProperties {
        let v = shape.vertices();
        let o = v.iter().sum::<Vector>() / v.len() as Real;
        let mut acc = Moments::default();
        for f in 0..shape.face_count() {
            let face = shape.face(f);
            let a = v[face[0] as usize] - o;
            for k in 1..face.len() - 1 {
                let (b, c) = (v[face[k] as usize] - o, v[face[k + 1] as usize] - o);
                // Tetrahedron (0, a, b, c): volume det/6, centroid (a+b+c)/4, and second moment
                // V/20 (sum of w w^T + (sum w)(sum w)^T) over its corners w.
                let vol = a.dot(&b.cross(&c)) / 6.0;
                let sum = a + b + c;
                acc.m0 += vol;
                acc.m1 += sum * (vol / 4.0);
                acc.m2 += (a * a.transpose()
                    + b * b.transpose()
                    + c * c.transpose()
                    + sum * sum.transpose())
                    * (vol / 20.0);
            }
        }
        // Back to the shape's frame: shift the moments from `o` to the origin.
        let m1 = acc.m1 + o * acc.m0;
        acc.m2 += o * acc.m1.transpose() + acc.m1 * o.transpose() + o * o.transpose() * acc.m0;
        acc.m1 = m1;
        let (c, h) = shape.core_box();
        Self::from_moments(&acc, density, (c.abs() + h).max() * 2.0)
    }

    /// Volume, centre, principal inertia and frame from the moments of the volume about the
    /// shape's origin; `extent` (m) is the shape's size, the scale of "zero".
    fn from_moments(acc: &Moments, density: Real, extent: Real) -> MassProperties {
        let volume = acc.m0;
        let com = acc.m1 / volume;
        // Inertia tensor about the centre of mass from the second moments: I = tr(S) 1 - S.
        let s = acc.m2 - com * com.transpose() * volume;
        let inertia = (Matrix3::identity() * s.trace() - s) * density;
        let scale = inertia.trace();
        let off_diagonal = inertia[(0, 1)].abs() + inertia[(0, 2)].abs() + inertia[(1, 2)].abs();
        let com = if com.norm() < 1e-9 * extent {
            Vector::zeros()
        } else {
            com
        };
        if off_diagonal < 1e-9 * scale {
            // Already principal (a box, a sphere): keep the shape's own axes, sorted or not,
            // rather than an eigen-solver's frame that differs from them by round-off.
            return MassProperties {
                volume,
                mass: volume * density,
                centre_of_mass: com,
                principal_inertia: inertia.diagonal(),
                principal_frame: Rotation::identity(),
            };
        }
        let eig = inertia.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let mut axes = Matrix3::from_columns(&[
            eig.eigenvectors.column(order[0]).into_owned(),
            eig.eigenvectors.column(order[1]).into_owned(),
            eig.eigenvectors.column(order[2]).into_owned(),
        ]);
        if axes.determinant() < 0.0 {
            axes.set_column(2, &(-axes.column(2)));
        }
        let rot = nalgebra::Rotation3::from_matrix_unchecked(axes);
        MassProperties {
            volume,
            mass: volume * density,
            centre_of_mass: com,
            principal_inertia: Vector::new(
                eig.eigenvalues[order[0]],
                eig.eigenvalues[order[1]],
                eig.eigenvalues[order[2]],
            ),
            principal_frame: Rotation::from_rotation_matrix(&rot),
        }
    }
}

fn refine(
    shape: &SpheroPolyhedron,
    posed: &PosedBuffers,
    r: Real,
    c: &Vector,
    h: Real,
    depth: u32,
    acc: &mut Moments,
) {
    let d = point_core_distance(c, &posed.view(shape)) - r; // signed distance to the rounded surface
    let half_diag = h * 0.5 * 3f64.sqrt();
    if d <= -half_diag {
        acc.add_cube(c, h, 1.0);
    } else if d >= half_diag {
    } else if depth == 0 {
        // Inside the core the distance to it is 0; its depth below the nearest face plane makes
        // the distance signed, for a radius thinner than the finest cell (where, with a thicker
        // one, no finest cell has its centre in the core).
        let d = if d <= -r && shape.is_solid() {
            d + (0..shape.face_count())
                .map(|f| {
                    let n = shape.face_normals()[f];
                    (c - shape.vertices()[shape.face(f)[0] as usize]).dot(&n)
                })
                .fold(Real::NEG_INFINITY, Real::max)
                .min(0.0)
        } else {
            d
        };
        acc.add_cube(c, h, (0.5 - d / h).clamp(0.0, 1.0));
    } else {
        let q = h * 0.25;
        for s in 0..8 {
            let o = Vector::new(
                if s & 1 == 0 { -q } else { q },
                if s & 2 == 0 { -q } else { q },
                if s & 4 == 0 { -q } else { q },
            );
            refine(shape, posed, r, &(c + o), h * 0.5, depth - 1, acc);
        }
    }
}

/// Closed-form volume (m^3) of a box of core size `a x b x c` swept by a sphere of radius `r`:
/// `abc + 2r(ab + bc + ca) + pi r^2 (a + b + c) + 4/3 pi r^3`.
pub fn rounded_box_volume(a: Real, b: Real, c: Real, r: Real) -> Real {
    use std::f64::consts::PI;
    a * b * c
        + 2.0 * r * (a * b + b * c + c * a)
        + PI * r * r * (a + b + c)
        + 4.0 / 3.0 * PI * r.powi(3)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn brick_volume_matches_closed_form() {
        let b = SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
        let mp = MassProperties::integrate(&b, 1700.0, 256);
        let exact = rounded_box_volume(0.029, 0.013, 0.006, 0.001);
        assert_relative_eq!(exact, 3.675e-6, max_relative = 1e-3);
        assert_relative_eq!(mp.volume, exact, max_relative = 2e-4);
        assert!(mp.centre_of_mass.norm() < 1e-7);
        // Principal inertias near the box formula (physics.md: 1.50e-7, 5.34e-7, 6.17e-7 kg m^2).
        let m = mp.mass;
        let box_i = |p: Real, q: Real| m * (p * p + q * q) / 12.0;
        assert_relative_eq!(
            mp.principal_inertia.x,
            box_i(0.015, 0.008),
            max_relative = 0.03
        );
        assert_relative_eq!(
            mp.principal_inertia.y,
            box_i(0.031, 0.008),
            max_relative = 0.03
        );
        assert_relative_eq!(
            mp.principal_inertia.z,
            box_i(0.031, 0.015),
            max_relative = 0.03
        );
    }

    #[test]
    fn sphere_mass_properties() {
        let s = SpheroPolyhedron::sphere(0.01).unwrap();
        let mp = MassProperties::integrate(&s, 1000.0, 256);
        let v = 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
        assert_relative_eq!(mp.volume, v, max_relative = 2e-4);
        let i = 0.4 * mp.mass * 1e-4;
        for k in 0..3 {
            assert_relative_eq!(mp.principal_inertia[k], i, max_relative = 1e-3);
        }
    }
}

#[cfg(test)]
mod frame_tests {
    use super::*;

    #[test]
    fn box_keeps_its_own_axes() {
        let b = SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
        let mp = MassProperties::integrate(&b, 1700.0, 128);
        assert_eq!(mp.principal_frame, Rotation::identity());
        assert_eq!(mp.centre_of_mass, Vector::zeros());
    }
}
