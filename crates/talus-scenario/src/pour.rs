//! Pours other than a lattice: bodies placed at random in a region (random sequential
//! placement, exact rejection of overlaps), and the shaking of supports while the packing is
//! prepared (a vibrated box). The schema types of both, and their building.

use crate::rng::SplitMix64;
use crate::schema::{Orientation, Vec3};
use serde::Deserialize;
use std::collections::HashMap;
use talus_core::{Rotation, Vector};
use talus_geometry::separation::Core;
use talus_geometry::SpheroPolyhedron;

/// A box-shaped region: one corner at `origin`, its edges along the axes of `frame` with the
/// lengths of `size`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// The corner (m), world frame.
    pub origin: Vec3,
    /// Lengths of the edges along the frame's x, y and z (m).
    pub size: Vec3,
    /// Orientation of the region's axes in the world.
    #[serde(default)]
    pub frame: Orientation,
}

/// Supports shaken while the packing is prepared: each moves with the velocity
/// `velocity * sin(2 pi frequency (t - start))` from `start` for `duration` (a whole number of
/// cycles, so that it ends at rest where it started), then stays still. The preparation's rest
/// criterion is not tested before the shaking ends.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vibration {
    /// Names of the supports shaken together (the box: its floor and walls).
    pub supports: Vec<String>,
    /// Peak velocity (m/s), world frame: its direction is the axis of the motion (turned with
    /// the device's `tilt` for the supports it turns).
    pub velocity: Vec3,
    /// Frequency (Hz).
    pub frequency: f64,
    /// Start of the shaking (s of the preparation).
    #[serde(default)]
    pub start: f64,
    /// Its duration (s): a whole number of cycles.
    pub duration: f64,
}

impl Vibration {
    /// The motion it gives, or why it is not a valid one.
    pub fn motion(&self) -> Result<talus_core::oscillation::Oscillation, String> {
        let v = &self.velocity;
        if !v.iter().all(|x| x.is_finite()) {
            return Err(format!(
                "`velocity` must be three finite numbers (m/s), got {v:?}"
            ));
        }
        if !(self.frequency > 0.0 && self.frequency.is_finite()) {
            return Err(format!(
                "`frequency` must be > 0 Hz, got {}",
                self.frequency
            ));
        }
        if !(self.start >= 0.0 && self.start.is_finite()) {
            return Err(format!("`start` must be >= 0 s, got {}", self.start));
        }
        let cycles = self.duration * self.frequency;
        if !(self.duration > 0.0 && cycles.is_finite()) || (cycles - cycles.round()).abs() > 1e-6 {
            return Err(format!(
                "`duration` ({} s) must be a positive whole number of cycles of {} Hz (it is \
                 {cycles} cycles), so that the supports end at rest where they started",
                self.duration, self.frequency
            ));
        }
        Ok(talus_core::oscillation::Oscillation {
            amplitude: Vector::new(v[0], v[1], v[2]),
            frequency: self.frequency,
            start: self.start,
            end: self.start + cycles.round() / self.frequency,
        })
    }
}

/// Places `count` copies of `shape` (in its own frame) at random in `region`: for each body,
/// candidates (a position uniform in the region, a rotation uniform over all rotations) are
/// drawn from `seed` until one lies wholly inside the region and touches no body placed
/// before it; at most `max_attempts` per body. Returns each body's position (m) and rotation of
/// its shape frame; an error when a body cannot be placed (the region is too full).
pub fn random_fill(
    shape: &SpheroPolyhedron,
    count: u32,
    region: &Region,
    frame: Rotation,
    seed: u64,
    max_attempts: u32,
) -> Result<Vec<(Vector, Rotation)>, String> {
    let size = Vector::new(region.size[0], region.size[1], region.size[2]);
    if !(size.iter().all(|&l| l > 0.0 && l.is_finite())
        && region.origin.iter().all(|x| x.is_finite()))
    {
        return Err(format!(
            "the region needs a finite origin and positive sizes (m), got {:?} and {:?}",
            region.origin, region.size
        ));
    }
    let origin = Vector::new(region.origin[0], region.origin[1], region.origin[2]);
    let core = Core::new(shape)?;
    let r = shape.radius();
    // Neighbours are found on a grid of cells one bounding diameter wide (region frame): two
    // bodies whose centres are farther apart than that cannot touch.
    let reach = 2.0 * shape.bounding_radius();
    let cell = |p: &Vector| {
        let c = p / reach;
        (c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64)
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    // Placed bodies in the region's frame.
    let mut placed: Vec<(Vector, Rotation)> = Vec::with_capacity(count as usize);
    let mut rng = SplitMix64::new(seed);
    for n in 0..count {
        let mut done = false;
        for _ in 0..max_attempts {
            let p = Vector::new(
                rng.uniform() * size.x,
                rng.uniform() * size.y,
                rng.uniform() * size.z,
            );
            let q = rng.rotation();
            // Wholly inside the box: every core vertex at least the radius from each face
            // (the region is convex, so the rounded body is inside exactly then).
            let inside = shape.vertices().iter().all(|v| {
                let w = p + q * v;
                (0..3).all(|k| w[k] >= r && w[k] <= size[k] - r)
            });
            if !inside {
                continue;
            }
            let (cx, cy, cz) = cell(&p);
            let mut free = true;
            'near: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &j in grid.get(&(cx + dx, cy + dy, cz + dz)).into_iter().flatten() {
                            let (pj, qj) = &placed[j];
                            if (pj - p).norm() < reach && core.gap(&p, &q, &core, pj, qj) <= 0.0 {
                                free = false;
                                break 'near;
                            }
                        }
                    }
                }
            }
            if free {
                grid.entry((cx, cy, cz)).or_default().push(placed.len());
                placed.push((p, q));
                done = true;
                break;
            }
        }
        if !done {
            return Err(format!(
                "could place only {n} of {count} bodies in the region after {max_attempts} \
                 attempts for the next one: enlarge the region or place fewer"
            ));
        }
    }
    Ok(placed
        .into_iter()
        .map(|(p, q)| (origin + frame * p, frame * q))
        .collect())
}
