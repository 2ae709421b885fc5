//! The contact laws per pair of materials, built from the registry (a preparation's entries
//! replacing the run's for the pairs they name), and the check that every pair that can meet
//! has one.

use super::catalogue::Catalogue;
use crate::schema::{ContactDef, Preparation};
use crate::{law_params, Loaded, ScenarioError};
use std::collections::HashMap;
use talus_core::Simulation;

/// Whether two entries are for the same pair of materials, in either order.
fn same_pair(a: &ContactDef, b: &ContactDef) -> bool {
    let key = |c: &ContactDef| {
        let (x, y) = (c.materials.0.clone(), c.materials.1.clone());
        if x <= y {
            (x, y)
        } else {
            (y, x)
        }
    };
    key(a) == key(b)
}

impl Loaded {
    /// Builds and sets the law of each contact entry: the run's, or while preparing the
    /// preparation's followed by the run's for the pairs it does not name.
    pub(super) fn set_laws(
        &self,
        sim: &mut Simulation,
        catalogue: &Catalogue,
        prep: Option<&Preparation>,
    ) -> Result<(), ScenarioError> {
        let s = &self.scenario;
        let mut seen = HashMap::new();
        // In a preparation, its entries replace the run's for the pairs they name.
        let contacts: Vec<&ContactDef> = match prep {
            None => s.contacts.iter().collect(),
            Some(p) => p
                .contacts
                .iter()
                .chain(
                    s.contacts
                        .iter()
                        .filter(|c| !p.contacts.iter().any(|o| same_pair(o, c))),
                )
                .collect(),
        };
        for (k, c) in contacts.into_iter().enumerate() {
            let entry = format!("contacts[{k}]");
            // Every entry names its materials: the (k+1)-th `materials` is entry k's.
            let law_at = |k: usize| -> Vec<&str> {
                std::iter::once("contacts")
                    .chain(std::iter::repeat_n("materials", k + 1))
                    .collect()
            };
            let at = law_at(k);
            let a = catalogue.material(&c.materials.0, format!("{entry}.materials"), &at)?;
            let b = catalogue.material(&c.materials.1, format!("{entry}.materials"), &at)?;
            if let Some(prev) = seen.insert((a.min(b), a.max(b)), k) {
                return Err(self.err(
                    entry,
                    &at,
                    format!(
                        "materials ({}, {}) already have a law in contacts[{prev}]",
                        c.materials.0, c.materials.1
                    ),
                ));
            }
            let (name, spec) = c.spec().map_err(|e| {
                let field = if c.model.is_some() { "model" } else { "law" };
                let mut needles = at.clone();
                needles.push(field);
                self.err(format!("{entry}.{field}"), &needles, e)
            })?;
            let given =
                law_params(&c.params).map_err(|e| self.err(format!("{entry}.params"), &at, e))?;
            let law = talus_core::model::build_model(&spec, &given).map_err(|e| {
                // Point at the parameter named in the message, when there is one (a qualified
                // `slot.name` at its name inside the slot).
                let mut needles = at.clone();
                let named: Option<&str> = given
                    .keys()
                    .find(|p| e.contains(&format!("`{p}`")))
                    .map(|p| p.as_str());
                match named {
                    Some(p) => {
                        needles.push("params");
                        needles.extend(p.split('.'));
                    }
                    // An unknown part, or a refusal of the whole model: at `model` or `law`.
                    None => needles.push(if c.model.is_some() { "model" } else { "law" }),
                }
                let what = match &c.law {
                    Some(l) => format!("law `{l}`"),
                    None => format!("model `{name}`"),
                };
                self.err(
                    format!(
                        "{entry}{}",
                        named.map(|p| format!(".params.{p}")).unwrap_or_default()
                    ),
                    &needles,
                    format!("{what}: {e}"),
                )
            })?;
            sim.set_law(a, b, &name, law, c.share_stiffness);
        }
        Ok(())
    }

    /// Checks that every pair of materials that can meet has a law: free-free and free-support
    /// (a material of a single free body needs none with itself). `free_materials` and
    /// `support_materials` hold the material of each body and support.
    pub(super) fn check_coverage(
        &self,
        sim: &Simulation,
        mut free_materials: Vec<u16>,
        mut support_materials: Vec<u16>,
    ) -> Result<(), ScenarioError> {
        let s = &self.scenario;
        free_materials.sort_unstable();
        let lone = |m: u16| free_materials.iter().filter(|&&x| x == m).count() == 1;
        let lone: Vec<u16> = free_materials
            .iter()
            .copied()
            .filter(|&m| lone(m))
            .collect();
        free_materials.dedup();
        support_materials.sort_unstable();
        support_materials.dedup();
        for &a in &free_materials {
            for &b in free_materials.iter().chain(&support_materials) {
                let single_body = a == b && lone.contains(&a);
                if sim.law_name(a, b).is_none() && !single_body {
                    let (na, nb) = (&s.materials[a as usize].name, &s.materials[b as usize].name);
                    return Err(self.err(
                        "contacts".into(),
                        &["contacts"],
                        format!(
                            "no contact law for materials ({na}, {nb}): add an entry to `contacts`"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}
