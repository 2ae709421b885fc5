//! The gap between two placed sphero-polyhedra: how far apart their rounded surfaces are, for
//! tools that place bodies without overlap (a random fill). Not used by the solver, whose
//! contacts come from [`crate::contact`].

use crate::math::{Real, Rotation, Vector};
use crate::shape::SpheroPolyhedron;
use parry3d_f64::math::{Isometry, Point, Translation};
use parry3d_f64::shape::{Ball, ConvexPolyhedron, Shape};

/// A shape's core made ready for distance queries once (parry's GJK on the convex core), and
/// its sweeping radius.
pub struct Core {
    core: Box<dyn Shape>,
    radius: Real,
}

impl Core {
    /// The core of `shape`: a point (a sphere) or a closed convex polyhedron; an error for an
    /// open core (a board), whose inside is not defined.
    pub fn new(shape: &SpheroPolyhedron) -> Result<Self, String> {
        let core: Box<dyn Shape> = match shape.vertices() {
            [_] => Box::new(Ball::new(0.0)),
            v if shape.is_solid() => {
                let points: Vec<Point<Real>> = v.iter().map(|p| Point::from(*p)).collect();
                Box::new(ConvexPolyhedron::from_convex_hull(&points).ok_or_else(|| {
                    "the core's convex hull could not be built (degenerate vertices)".to_string()
                })?)
            }
            _ => {
                return Err("a gap needs a closed convex core or a sphere (not a board)".into());
            }
        };
        Ok(Core {
            core,
            radius: shape.radius(),
        })
    }

    /// The distance (m) between the rounded surfaces of this core placed at (`pa`, `ra`) and
    /// `other` at (`pb`, `rb`) (shape frames in the world): the distance between the cores
    /// minus both sweeping radii; zero or less when the bodies touch or overlap (then the
    /// value is minus the radii: cores that intersect give a distance of 0).
    pub fn gap(
        &self,
        pa: &Vector,
        ra: &Rotation,
        other: &Core,
        pb: &Vector,
        rb: &Rotation,
    ) -> Real {
        let ia = Isometry::from_parts(Translation::from(*pa), *ra);
        let ib = Isometry::from_parts(Translation::from(*pb), *rb);
        // Both are convex shapes of parry's own, for which the distance is always supported.
        let d = parry3d_f64::query::distance(&ia, &*self.core, &ib, &*other.core).unwrap_or(0.0);
        d - self.radius - other.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_of_two_boxes_face_to_face_and_edge_to_edge() {
        // Two 31 x 15 x 8 mm bricks rounded by 1 mm, side by side along x with centres 40 mm
        // apart: the rounded faces are 40 - 31 = 9 mm apart.
        let b = SpheroPolyhedron::rounded_box(Vector::new(0.031, 0.015, 0.008), 0.001).unwrap();
        let c = Core::new(&b).unwrap();
        let id = Rotation::identity();
        let g = c.gap(
            &Vector::zeros(),
            &id,
            &c,
            &Vector::new(0.040, 0.0, 0.0),
            &id,
        );
        assert!((g - 0.009).abs() < 1e-9, "{g}");
        // Turned 45 deg about z, the second one's core edge (half-diagonal of the 29 x 13 core
        // section, 0.5 sqrt(29^2 + 13^2) mm at 45 deg ... ) is checked against a direct sum:
        // the gap along x between the first core's face at 14.5 mm and the turned core's
        // nearest corner at x - (14.5 + 6.5) / sqrt(2), minus 2 mm of rounding.
        let r = Rotation::from_axis_angle(&Vector::z_axis(), std::f64::consts::FRAC_PI_4);
        let x = 0.050;
        let g = c.gap(&Vector::zeros(), &id, &c, &Vector::new(x, 0.0, 0.0), &r);
        let expect = x - 0.0210 / 2f64.sqrt() - 0.0145 - 0.002;
        assert!((g - expect).abs() < 1e-9, "{g} against {expect}");
        // Overlapping: the gap is negative.
        let g = c.gap(&Vector::zeros(), &id, &c, &Vector::new(0.0, 0.0, 0.005), &r);
        assert!(g < 0.0);
    }
}
