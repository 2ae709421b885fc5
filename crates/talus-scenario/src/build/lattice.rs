//! Free bodies on a lattice: site `(a, b, c)` at `origin + frame (a dx, b dy, c dz)`, filled
//! layer by layer along the second axis, each body turned by `frame * random * orientation`.

use super::bodies::FreeKind;
use crate::schema::BodiesDef;
use crate::{rng, rotation, v3, Loaded, ScenarioError};
use talus_core::{Real, Rotation, Simulation, Vector, Velocity};

impl Loaded {
    /// Spawns the bodies of the lattice `def` (entry `entry`, found at the needles `at`) of one
    /// kind, pushing the material of each onto `free_materials`.
    pub(super) fn spawn_lattice(
        &self,
        sim: &mut Simulation,
        kind: &FreeKind,
        def: &BodiesDef,
        entry: &str,
        at: &[&str],
        free_materials: &mut Vec<u16>,
    ) -> Result<(), ScenarioError> {
        let BodiesDef::Lattice {
            origin,
            spacing,
            counts,
            limit,
            frame,
            random_orientation_seed,
            max_tilt_deg,
            max_yaw_deg,
            orientation,
            stagger,
            velocity,
            ..
        } = def
        else {
            unreachable!("spawn_lattice is given a lattice")
        };
        let frame = rotation(frame).map_err(|e| self.err(entry.to_string(), at, e))?;
        let base = rotation(orientation).map_err(|e| self.err(entry.to_string(), at, e))?;
        if let Some(t) = max_tilt_deg {
            if !(0.0..=180.0).contains(t) {
                return Err(self.err(
                    format!("{entry}.max_tilt_deg"),
                    at,
                    format!("must be in [0, 180] degrees, got {t}"),
                ));
            }
        }
        if let Some(y) = max_yaw_deg {
            if !(0.0..=180.0).contains(y) || max_tilt_deg.is_none() {
                return Err(self.err(
                    format!("{entry}.max_yaw_deg"),
                    at,
                    format!("must be in [0, 180] degrees, with a max_tilt_deg, got {y}"),
                ));
            }
        }
        let mut rng = random_orientation_seed.map(rng::SplitMix64::new);
        let max = limit.unwrap_or(u32::MAX) as u64;
        let mut placed = 0u64;
        let sites = counts.iter().map(|&c| c as u64).product::<u64>();
        sim.reserve_bodies(sites.min(max).min(u32::MAX as u64) as u32);
        // Layer by layer along the lattice's second axis, so that a `limit` leaves the last
        // layer partly filled.
        'sites: for b in 0..counts[1] {
            for c in 0..counts[2] {
                for a in 0..counts[0] {
                    if placed >= max {
                        break 'sites;
                    }
                    let shift = if *stagger && b % 2 == 1 { 0.5 } else { 0.0 };
                    let offset = Vector::new(
                        (a as Real + shift) * spacing[0],
                        b as Real * spacing[1],
                        (c as Real + shift) * spacing[2],
                    );
                    let random = match (rng.as_mut(), max_tilt_deg) {
                        (Some(g), None) => g.rotation(),
                        (Some(g), Some(t)) => {
                            g.yaw_tilt(max_yaw_deg.map(|y| y.to_radians()), t.to_radians())
                        }
                        (None, _) => Rotation::identity(),
                    };
                    let r = frame * random * base;
                    kind.spawn(
                        sim,
                        v3(*origin) + frame * offset,
                        r,
                        Velocity {
                            linear: kind.turn(v3(*velocity)),
                            angular: Vector::zeros(),
                        },
                    );
                    placed += 1;
                    free_materials.push(kind.material);
                }
            }
        }
        if let Some(l) = limit {
            if placed < *l as u64 {
                return Err(self.err(
                    format!("{entry}.limit"),
                    at,
                    format!("the lattice has only {placed} sites, fewer than limit = {l}"),
                ));
            }
        }
        Ok(())
    }
}
