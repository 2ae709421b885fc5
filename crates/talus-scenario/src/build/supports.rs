//! The supports: spawned with their shapes as given (a terrain handed to the simulation once),
//! tilted with the device unless fixed, still during a preparation; and the shaking of some of
//! them while preparing (a vibrated box).

use super::catalogue::{Catalogue, Terrains};
use super::device::Tilt;
use crate::schema::Preparation;
use crate::{quoted, rotation, v3, Loaded, ScenarioError};
use std::collections::HashMap;
use talus_core::{Pose, Real, Simulation, Velocity};

impl Loaded {
    /// Spawns every support; `preparing` keeps each still and in place whatever its velocity
    /// and removal time. Returns the material of each support, in order.
    pub(super) fn spawn_supports(
        &self,
        sim: &mut Simulation,
        catalogue: &Catalogue,
        terrains: &mut Terrains,
        tilt: &Tilt,
        preparing: bool,
    ) -> Result<Vec<u16>, ScenarioError> {
        let mut support_materials = Vec::new();
        let mut support_shapes: HashMap<&str, talus_core::ShapeRef> = HashMap::new();
        for (k, d) in self.scenario.supports.iter().enumerate() {
            let at = ["supports", &quoted(&d.name)];
            let entry = format!("supports[{k}]");
            let m = catalogue.material(&d.material, entry.clone(), &at)?;
            let sh = catalogue.shape(&d.shape, entry.clone(), &at)?;
            let sref = *support_shapes.entry(d.shape.as_str()).or_insert_with(|| {
                match terrains.remove(d.shape.as_str()) {
                    Some(t) => sim.add_terrain(t),
                    None => sim.add_shape(sh.clone()),
                }
            });
            let orientation =
                rotation(&d.orientation).map_err(|e| self.err(entry.clone(), &at, e))?;
            if let Some(t) = d.removed_at {
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(self.err(
                        format!("{entry}.removed_at"),
                        &at,
                        "removal time must be >= 0 s",
                    ));
                }
            }
            let pose = Pose {
                position: v3(d.position),
                orientation,
            };
            let moves = !tilt.keeps(&d.name);
            sim.spawn_support(
                &d.name,
                sref,
                m,
                if moves { tilt.pose(pose) } else { pose },
                // A preparation keeps every support still and in place (a gate stays closed):
                // the run moves and removes them from its t = 0, as its scenario says.
                if preparing {
                    Velocity::default()
                } else {
                    Velocity {
                        linear: if moves {
                            tilt.vector(v3(d.velocity))
                        } else {
                            v3(d.velocity)
                        },
                        angular: if moves {
                            tilt.vector(v3(d.angular_velocity))
                        } else {
                            v3(d.angular_velocity)
                        },
                    }
                },
                if preparing { None } else { d.removed_at },
            );
            support_materials.push(m);
        }
        Ok(support_materials)
    }

    /// Sets the oscillation of the supports a preparation shakes (the amplitude turned with the
    /// tilt for those it moves). Returns when the shaking ends (s), `None` without one.
    pub(super) fn shake(
        &self,
        sim: &mut Simulation,
        tilt: &Tilt,
        prep: Option<&Preparation>,
    ) -> Result<Option<Real>, ScenarioError> {
        let Some(v) = prep.and_then(|p| p.vibration.as_ref()) else {
            return Ok(None);
        };
        let at = ["preparation", "vibration"];
        let motion = v
            .motion()
            .map_err(|e| self.err("preparation.vibration".into(), &at, e))?;
        for name in &v.supports {
            let mut m = motion;
            if !tilt.keeps(name) {
                m.amplitude = tilt.vector(m.amplitude);
            }
            if !sim.set_oscillation(name, Some(m)) {
                let needles = ["preparation", "vibration", &quoted(name)];
                return Err(self.unknown_support("preparation.vibration.supports", &needles, name));
            }
        }
        Ok(Some(motion.end))
    }
}
