//! The free bodies: single bodies, random fills and families here, lattices in
//! [`super::lattice`]. Each (shape, material) gets its mass properties once, and its shape is
//! moved into the principal frame; every body is placed through the device's tilt.

use super::catalogue::Catalogue;
use super::device::Tilt;
use crate::schema::BodiesDef;
use crate::{family, pour, quoted, rotation, terrainfile, v3, Loaded, ScenarioError};
use std::collections::HashMap;
use talus_core::{Inertia, Pose, Real, Rotation, ShapeRef, Simulation, Vector, Velocity};
use talus_geometry::{MassProperties, SpheroPolyhedron};

/// One kind of free body: a solver shape in its principal frame, a material, its mass
/// properties, and the tilt that places it.
pub(super) struct FreeKind<'t> {
    /// The solver's shape, in the principal frame (centre of mass at the origin).
    sref: ShapeRef,
    /// The material's index.
    pub(super) material: u16,
    /// Mass properties of the shape as written (kg, m, kg m^2).
    mass: MassProperties,
    /// The device's tilt.
    tilt: &'t Tilt<'t>,
}

impl FreeKind<'_> {
    /// A velocity (m/s or rad/s) turned with the device's tilt.
    pub(super) fn turn(&self, v: Vector) -> Vector {
        self.tilt.vector(v)
    }

    /// Spawns one body whose shape's frame is at `position` (m) with orientation `r` (before
    /// the tilt), moving at `velocity` (m/s and rad/s, in the world).
    pub(super) fn spawn(
        &self,
        sim: &mut Simulation,
        position: Vector,
        r: Rotation,
        velocity: Velocity,
    ) {
        // A body placed with orientation R in its shape's frame has principal orientation
        // R * principal_frame, and its centre of mass at position + R com.
        let pose = self.tilt.pose(Pose {
            position: position + r * self.mass.centre_of_mass,
            orientation: r * self.mass.principal_frame,
        });
        let inertia = Inertia {
            mass: self.mass.mass,
            principal: self.mass.principal_inertia,
        };
        sim.spawn_body(self.sref, self.material, pose, velocity, inertia);
    }
}

impl Loaded {
    /// Spawns every free body. Returns the material of each body, in order, and what each
    /// family drew.
    pub(super) fn spawn_bodies(
        &self,
        sim: &mut Simulation,
        catalogue: &Catalogue,
        tilt: &Tilt,
    ) -> Result<(Vec<u16>, Vec<family::FamilySummary>), ScenarioError> {
        let s = &self.scenario;
        let mut free: HashMap<(String, u16), (ShapeRef, MassProperties)> = HashMap::new();
        let mut free_materials = Vec::new();
        let mut families = Vec::new();
        for (k, def) in s.bodies.iter().enumerate() {
            let entry = format!("bodies[{k}]");
            let (shape_name, material_name) = match def {
                BodiesDef::Body {
                    shape, material, ..
                }
                | BodiesDef::Lattice {
                    shape, material, ..
                }
                | BodiesDef::Random {
                    shape, material, ..
                } => (shape, material),
                BodiesDef::Family(f) => {
                    let at = ["bodies", "Family(", "material"];
                    let m = catalogue.material(&f.material, format!("{entry}.material"), &at)?;
                    let density = self.density(m, &f.material, &entry)?;
                    families.push(self.spawn_family(
                        sim,
                        k,
                        families.len(),
                        f,
                        m,
                        density,
                        &|p| tilt.pose(p),
                        &|v| tilt.vector(v),
                    )?);
                    free_materials.extend(std::iter::repeat_n(m, f.count as usize));
                    continue;
                }
            };
            let at = ["bodies", &quoted(shape_name)];
            let m = catalogue.material(material_name, entry.clone(), &at)?;
            let density = self.density(m, material_name, &entry)?;
            let sh = catalogue.shape(shape_name, entry.clone(), &at)?;
            if s.shapes
                .get(shape_name)
                .is_some_and(terrainfile::is_terrain)
            {
                return Err(self.err(
                    entry.clone(),
                    &at,
                    format!("shape `{shape_name}` is a terrain: only a support can have it"),
                ));
            }
            let key = (shape_name.clone(), m);
            if !free.contains_key(&key) {
                let mp = self.free_mass(sh, density, shape_name, &entry)?;
                let to_principal = mp.principal_frame.inverse();
                let com = mp.centre_of_mass;
                let principal = sh.transformed(|v| to_principal * (v - com));
                free.insert(key.clone(), (sim.add_shape(principal), mp));
            }
            let (sref, mass) = free[&key];
            let kind = FreeKind {
                sref,
                material: m,
                mass,
                tilt,
            };
            match def {
                BodiesDef::Body {
                    position,
                    orientation,
                    velocity,
                    angular_velocity,
                    ..
                } => {
                    let r = rotation(orientation).map_err(|e| self.err(entry.clone(), &at, e))?;
                    kind.spawn(
                        sim,
                        v3(*position),
                        r,
                        Velocity {
                            linear: kind.turn(v3(*velocity)),
                            angular: kind.turn(v3(*angular_velocity)),
                        },
                    );
                    free_materials.push(m);
                }
                BodiesDef::Random {
                    count,
                    region,
                    seed,
                    max_attempts,
                    velocity,
                    ..
                } => {
                    let frame =
                        rotation(&region.frame).map_err(|e| self.err(entry.clone(), &at, e))?;
                    let bodies = pour::random_fill(
                        sh,
                        *count,
                        region,
                        frame,
                        *seed,
                        max_attempts.unwrap_or(10_000),
                    )
                    .map_err(|e| self.err(format!("{entry}.region"), &at, e))?;
                    sim.reserve_bodies(*count);
                    for (p, r) in bodies {
                        kind.spawn(
                            sim,
                            p,
                            r,
                            Velocity {
                                linear: kind.turn(v3(*velocity)),
                                angular: Vector::zeros(),
                            },
                        );
                        free_materials.push(m);
                    }
                }
                BodiesDef::Lattice { .. } => {
                    self.spawn_lattice(sim, &kind, def, &entry, &at, &mut free_materials)?
                }
                BodiesDef::Family(_) => unreachable!("families are placed above"),
            }
        }
        Ok((free_materials, families))
    }

    /// The density (kg/m^3) of material `m`, named `name`, of free bodies of `entry`.
    fn density(&self, m: u16, name: &str, entry: &str) -> Result<Real, ScenarioError> {
        self.scenario.materials[m as usize].density.ok_or_else(|| {
            self.err(
                entry.to_string(),
                &["materials", &quoted(name)],
                format!("material `{name}` of free bodies needs a density (kg/m^3)"),
            )
        })
    }

    /// The mass properties of shape `shape_name` (`sh`) at `density` (kg/m^3), checked to be
    /// those of a solid: a positive finite mass (kg) and principal inertia (kg m^2).
    fn free_mass(
        &self,
        sh: &SpheroPolyhedron,
        density: Real,
        shape_name: &str,
        entry: &str,
    ) -> Result<MassProperties, ScenarioError> {
        let mp = MassProperties::integrate(sh, density, 256);
        let i = mp.principal_inertia;
        if !(mp.mass > 0.0 && mp.mass.is_finite() && i.min() > 0.0 && i.max().is_finite()) {
            return Err(self.err(
                entry.to_string(),
                &["shapes", &quoted(shape_name)],
                format!(
                    "shape `{shape_name}` of free bodies has no volume (mass {:e} kg, \
                     inertia {:?} kg m^2): a free body needs a solid shape",
                    mp.mass,
                    [i.x, i.y, i.z]
                ),
            ));
        }
        Ok(mp)
    }
}
