//! Placing a drawn family in a simulation: one solver shape per block (a scaled copy of its
//! form), its mass properties scaled from its form's, its centre of mass on a lattice site.

use super::{draw_shared, FamilyDef, FamilySummary};
use crate::{rotation, v3, Loaded, ScenarioError};
use talus_core::{Inertia, Pose, Real, Simulation, Vector, Velocity};

impl Loaded {
    /// Draws family `def` (entry `bodies[k]`, the `nth` family of the scenario) and spawns its
    /// blocks of material `m` at `density` (kg/m^3); `tilted` and `turn` apply the device's tilt
    /// to a pose and to a velocity. Returns what it drew, for the summary.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn spawn_family(
        &self,
        sim: &mut Simulation,
        k: usize,
        nth: usize,
        def: &FamilyDef,
        m: u16,
        density: Real,
        tilted: &dyn Fn(Pose) -> Pose,
        turn: &dyn Fn(Vector) -> Vector,
    ) -> Result<FamilySummary, ScenarioError> {
        let entry = format!("bodies[{k}]");
        let fail = |field: &str, msg: String| {
            let mut needles = vec!["bodies".to_string()];
            needles.extend(std::iter::repeat_n("Family(".to_string(), nth + 1));
            let e = if field.is_empty() {
                entry.clone()
            } else {
                needles.push(field.to_string());
                format!("{entry}.{field}")
            };
            let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
            self.err(e, &needles, msg)
        };
        def.check().map_err(|(f, msg)| fail(&f, msg))?;
        if def.rounding == 0.0 {
            return Err(fail(
                "rounding",
                "blocks with no sweeping radius cannot touch one another (a contact lives in \
                 the rounding: docs/robustness.md): give a rounding > 0"
                    .into(),
            ));
        }
        let frame = rotation(&def.frame).map_err(|e| fail("frame", e))?;
        let drawn = draw_shared(def).map_err(|e| fail("kind", e))?;

        // No two blocks may overlap at the start: every spacing along an axis with more than
        // one site holds the largest block's bounding sphere.
        let (mut widest, mut which) = (0.0, 0);
        for b in 0..drawn.blocks.len() {
            let d = 2.0 * drawn.reach(b);
            if d > widest {
                (widest, which) = (d, b);
            }
        }
        for a in 0..3 {
            if def.counts[a] > 1 && def.spacing[a].abs() < widest {
                return Err(fail(
                    "spacing",
                    format!(
                        "spacing {} m along the lattice axis {} is less than the largest \
                         drawn block's bounding diameter, {widest:.6} m (block {which}, size \
                         {:.6} m): neighbours could overlap; space the sites by at least that",
                        def.spacing[a],
                        ["x", "y", "z"][a],
                        drawn.blocks[which].size
                    ),
                ));
            }
        }

        sim.reserve_bodies(def.count);
        let mut placed = 0usize;
        'sites: for b in 0..def.counts[1] {
            for c in 0..def.counts[2] {
                for a in 0..def.counts[0] {
                    if placed == drawn.blocks.len() {
                        break 'sites;
                    }
                    let shift = if def.stagger && b % 2 == 1 { 0.5 } else { 0.0 };
                    let offset = Vector::new(
                        (a as Real + shift) * def.spacing[0],
                        b as Real * def.spacing[1],
                        (c as Real + shift) * def.spacing[2],
                    );
                    let block = &drawn.blocks[placed];
                    let inertia = Inertia {
                        mass: density * drawn.volume(placed),
                        principal: drawn.inertia(placed, density),
                    };
                    let sref = sim.add_shape(drawn.shape(placed));
                    // The shape is in its principal frame, centred on its centre of mass.
                    let pose = tilted(Pose {
                        position: v3(def.origin) + frame * offset,
                        orientation: frame * block.rotation,
                    });
                    sim.spawn_body(
                        sref,
                        m,
                        pose,
                        Velocity {
                            linear: turn(v3(def.velocity)),
                            angular: Vector::zeros(),
                        },
                        inertia,
                    );
                    placed += 1;
                }
            }
        }
        Ok(FamilySummary::new(entry, def, &drawn, density))
    }
}
