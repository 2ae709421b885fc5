//! The fill of a settled packing, measured as an experimenter would: the level of its free surface
//! above the floor it rests on, the bulk volume under that surface, and the solid fraction.
//!
//! "Up" is against the gravity the packing settled under. The footprint (the bounding rectangle of
//! the free bodies seen from above) is cut into square columns; in each column the surface is the
//! highest point of any body and the floor the lowest, both over the bodies' swept vertices. The
//! bulk volume is the sum of the columns' heights times their area, so a surface rough at the scale
//! of one body counts its crests: the level is an upper bound, as a ruler laid on the grains reads
//! it; a sloping floor or surface is followed column by column. The core solid fraction counts the
//! bodies whose centre lies inside a region kept two body sizes away from the walls, the floor and
//! the surface: the packing's own density, free of those effects.

use crate::components::{Inertia, Pose, ShapeRef};
use crate::geometry::mass::MassProperties;
use crate::{Real, Simulation, Vector};
use std::collections::HashMap;

/// The fill of a packing (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackingFill {
    /// Number of free bodies.
    pub bodies: usize,
    /// Their total solid volume (m^3).
    pub solid_volume: Real,
    /// Area of the footprint, seen along gravity (m^2).
    pub footprint: Real,
    /// Mean height of the free surface above the floor, over the occupied columns (m).
    pub level: Real,
    /// Volume under the free surface (m^3).
    pub bulk_volume: Real,
    /// `solid_volume / bulk_volume`.
    pub solid_fraction: Real,
    /// Solid fraction away from the walls, floor and surface, if that core is not empty.
    pub core_solid_fraction: Option<Real>,
}

/// Measures the fill of the free bodies of `sim` settled under `gravity` (any non-zero vector,
/// m/s^2), with square columns of side `column` (m). `None` without free bodies.
pub fn measure(sim: &Simulation, gravity: Vector, column: Real) -> Option<PackingFill> {
    measure_with(sim, gravity, column, None)
}

/// As [`measure`], with each free body's volume (m^3) from `density(material)` (kg/m^3) and
/// its mass where given (bodies of a family have one shape each, which the integration per
/// shape of [`measure`] would repeat for every body).
pub fn measure_with(
    sim: &Simulation,
    gravity: Vector,
    column: Real,
    density: Option<&dyn Fn(u16) -> Option<Real>>,
) -> Option<PackingFill> {
    let up = -gravity.try_normalize(0.0)?;
    let helper = if up.x.abs() < 0.9 {
        Vector::x()
    } else {
        Vector::y()
    };
    let e1 = up.cross(&helper).normalize();
    let e2 = up.cross(&e1);

    let mut volumes: HashMap<u32, Real> = HashMap::new();
    let mut size: Real = 0.0;
    let mut sweep: Real = 0.0;
    // Plan coordinates and top and bottom heights of every swept vertex; the centre and volume
    // of each body.
    let mut points = Vec::new();
    let mut centres = Vec::new();
    let mut solid = 0.0;
    let world = sim.world();
    for (pose, shape, inertia, material) in world
        .query::<(&Pose, &ShapeRef, &Inertia, &crate::Material)>()
        .iter()
    {
        let sh = sim.shape(*shape);
        let v = match density.and_then(|d| d(material.0)) {
            Some(rho) => inertia.mass / rho,
            None => *volumes
                .entry(shape.0)
                .or_insert_with(|| MassProperties::integrate(sh, 1.0, 128).volume),
        };
        solid += v;
        size = size.max(sh.bounding_radius());
        let r = sh.radius();
        sweep = sweep.max(r);
        for p in sh.vertices() {
            let w = pose.position + pose.orientation * p;
            points.push((w.dot(&e1), w.dot(&e2), w.dot(&up) + r, w.dot(&up) - r));
        }
        let c = pose.position;
        centres.push((c.dot(&e1), c.dot(&e2), c.dot(&up), v));
    }
    if centres.is_empty() {
        return None;
    }
    let (mut a0, mut a1, mut b0, mut b1) = (Real::MAX, Real::MIN, Real::MAX, Real::MIN);
    for &(a, b, _, _) in &points {
        a0 = a0.min(a);
        a1 = a1.max(a);
        b0 = b0.min(b);
        b1 = b1.max(b);
    }
    let (a0, a1, b0, b1) = (a0 - sweep, a1 + sweep, b0 - sweep, b1 + sweep);
    let na = (((a1 - a0) / column).round() as usize).max(1);
    let nb = (((b1 - b0) / column).round() as usize).max(1);
    let (da, db) = ((a1 - a0) / na as Real, (b1 - b0) / nb as Real);
    let mut top = vec![Real::MIN; na * nb];
    let mut floor = vec![Real::MAX; na * nb];
    let column_of = |a: Real, b: Real| {
        let i = (((a - a0) / da) as usize).min(na - 1);
        let j = (((b - b0) / db) as usize).min(nb - 1);
        i * nb + j
    };
    for &(a, b, hi, lo) in &points {
        let k = column_of(a, b);
        top[k] = top[k].max(hi);
        floor[k] = floor[k].min(lo);
    }
    let heights: Vec<Real> = top
        .iter()
        .zip(&floor)
        .filter(|(t, _)| **t > Real::MIN)
        .map(|(t, f)| t - f)
        .collect();
    let level = heights.iter().sum::<Real>() / heights.len() as Real;
    let bulk = heights.iter().sum::<Real>() * da * db;

    // The core: two bounding diameters in from the footprint's edges, from each column's floor
    // and from its surface.
    let m = 4.0 * size;
    let in_core = |a: Real, b: Real| a > a0 + m && a < a1 - m && b > b0 + m && b < b1 - m;
    let mut core_volume = 0.0;
    for i in 0..na {
        for j in 0..nb {
            let (a, b) = (a0 + (i as Real + 0.5) * da, b0 + (j as Real + 0.5) * db);
            let k = i * nb + j;
            if in_core(a, b) && top[k] > Real::MIN {
                core_volume += (top[k] - floor[k] - 2.0 * m).max(0.0) * da * db;
            }
        }
    }
    let core_solid = centres
        .iter()
        .filter(|&&(a, b, h, _)| {
            let k = column_of(a, b);
            in_core(a, b) && h > floor[k] + m && h < top[k] - m
        })
        .map(|c| c.3)
        .sum::<Real>();
    let core_solid_fraction = (core_volume > 0.0).then(|| core_solid / core_volume);
    Some(PackingFill {
        bodies: centres.len(),
        solid_volume: solid,
        footprint: (a1 - a0) * (b1 - b0),
        level,
        bulk_volume: bulk,
        solid_fraction: solid / bulk,
        core_solid_fraction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::Velocity;
    use crate::geometry::SpheroPolyhedron;
    use crate::{Rotation, SolverSettings};

    /// A cubic lattice of touching spheres of radius r: level 2r x layers, bulk = box volume,
    /// solid fraction pi/6 in the core.
    #[test]
    fn cubic_lattice_of_spheres() {
        let r = 0.005;
        let mut sim = Simulation::new(SolverSettings::default(), vec!["grain".into()]).unwrap();
        let s = sim.add_shape(SpheroPolyhedron::sphere(r).unwrap());
        let mass = 1.0;
        let (n, layers) = (30, 30);
        for i in 0..n {
            for j in 0..n {
                for k in 0..layers {
                    let p = Vector::new(i as Real, k as Real, j as Real) * 2.0 * r;
                    sim.spawn_body(
                        s,
                        0,
                        Pose {
                            position: p,
                            orientation: Rotation::identity(),
                        },
                        Velocity::default(),
                        Inertia {
                            mass,
                            principal: Vector::repeat(0.4 * mass * r * r),
                        },
                    );
                }
            }
        }
        let fill = measure(&sim, Vector::new(0.0, -9.81, 0.0), 2.0 * r).unwrap();
        let side = 2.0 * r * n as Real;
        assert!(
            (fill.level - 2.0 * r * layers as Real).abs() < 1e-12,
            "{fill:?}"
        );
        assert!((fill.footprint - side * side).abs() < 1e-12);
        assert!(
            (fill.solid_fraction - std::f64::consts::PI / 6.0).abs() < 2e-3,
            "{fill:?}"
        );
        // The core's bounds cut through layers of centres: within one layer's share.
        let core = fill.core_solid_fraction.unwrap();
        assert!(
            (core / (std::f64::consts::PI / 6.0) - 1.0).abs() < 0.1,
            "{core}"
        );
    }
}
