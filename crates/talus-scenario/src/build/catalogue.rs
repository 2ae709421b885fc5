//! The scenario's materials and shapes by name, each checked once: the lookups every later step
//! makes, with the list of what is defined when a name is unknown.

use super::positive;
use crate::{make_shape_in, quoted, terrainfile, Loaded, ScenarioError};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use talus_geometry::{SpheroPolyhedron, Terrain};

/// The terrains of the scenario (support shapes only, each with its index), by shape name:
/// each is handed to the simulation once, by the first support that has it.
pub(super) type Terrains<'a> = BTreeMap<&'a str, Terrain>;

/// The materials and shapes of a scenario, by name.
pub(super) struct Catalogue<'a> {
    /// The scenario they come from (for errors and the list of names).
    loaded: &'a Loaded,
    /// Index of each material in the scenario's list, by name.
    materials: HashMap<&'a str, u16>,
    /// Each shape's sphero-polyhedron (m), a terrain's included, by name.
    shapes: BTreeMap<&'a str, SpheroPolyhedron>,
}

impl<'a> Catalogue<'a> {
    /// The index of material `name`, or an error for `entry` at the needles `at`.
    pub(super) fn material(
        &self,
        name: &str,
        entry: String,
        at: &[&str],
    ) -> Result<u16, ScenarioError> {
        self.materials.get(name).copied().ok_or_else(|| {
            let known: Vec<_> = self
                .loaded
                .scenario
                .materials
                .iter()
                .map(|m| m.name.as_str())
                .collect();
            self.loaded.err(
                entry,
                at,
                format!("unknown material `{name}`; defined: {}", known.join(", ")),
            )
        })
    }

    /// The shape `name`, or an error for `entry` at the needles `at`.
    pub(super) fn shape(
        &self,
        name: &str,
        entry: String,
        at: &[&str],
    ) -> Result<&SpheroPolyhedron, ScenarioError> {
        self.shapes.get(name).ok_or_else(|| {
            let known: Vec<_> = self.shapes.keys().copied().collect();
            self.loaded.err(
                entry,
                at,
                format!("unknown shape `{name}`; defined: {}", known.join(", ")),
            )
        })
    }
}

impl Loaded {
    /// Checks the materials (each named once, a positive density in kg/m^3 where given), then
    /// makes every shape (mesh and terrain files found beside the scenario).
    pub(super) fn catalogue(&self) -> Result<(Catalogue<'_>, Terrains<'_>), ScenarioError> {
        let s = &self.scenario;
        let mut materials: HashMap<&str, u16> = HashMap::new();
        for (k, m) in s.materials.iter().enumerate() {
            if materials.insert(m.name.as_str(), k as u16).is_some() {
                return Err(self.err(
                    format!("materials[{k}]"),
                    &["materials", &quoted(&m.name)],
                    format!("material `{}` is defined twice", m.name),
                ));
            }
            if let Some(d) = m.density {
                if !positive(d) {
                    return Err(self.err(
                        format!("materials[{k}].density"),
                        &["materials", &quoted(&m.name), "density"],
                        format!("density must be > 0 kg/m^3, got {d}"),
                    ));
                }
            }
        }

        let mut shapes: BTreeMap<&str, SpheroPolyhedron> = BTreeMap::new();
        let mut terrains: Terrains = BTreeMap::new();
        for (name, def) in &s.shapes {
            let dir = self.file.parent().unwrap_or(Path::new(""));
            let at = |e| self.err(format!("shapes[\"{name}\"]"), &["shapes", &quoted(name)], e);
            if terrainfile::is_terrain(def) {
                let t = terrainfile::make_terrain(def, dir).map_err(at)?;
                shapes.insert(name.as_str(), t.shape.clone());
                terrains.insert(name.as_str(), t);
                continue;
            }
            let shape = make_shape_in(def, dir).map_err(at)?;
            shapes.insert(name.as_str(), shape);
        }
        Ok((
            Catalogue {
                loaded: self,
                materials,
                shapes,
            },
            terrains,
        ))
    }
}
