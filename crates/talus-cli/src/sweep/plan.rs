//! The runs of a sweep as standalone scenario texts: the base with each variant's edits (paths,
//! contact laws, slope angle, duration) and its pour's seed, and the key of the packing each
//! run starts from (a variant whose edits the pour does not read shares the base's).

use super::{RunSpec, SweepFile};
use crate::ronedit::{self, Edits, Node};
use crate::ronpath;
use std::path::Path;
use talus_scenario::schema::ContactDef;

fn pair_matches(node: &Node, a: &str, b: &str) -> bool {
    let m: Vec<_> = node
        .field("materials")
        .map(|m| m.items().iter().filter_map(|x| x.str()).collect())
        .unwrap_or_default();
    m.len() == 2 && ((m[0] == a && m[1] == b) || (m[0] == b && m[1] == a))
}

fn render_contact(c: &ContactDef) -> Result<String, String> {
    let bad = || {
        format!(
            "contact ({}, {}): parameters must be numbers",
            c.materials.0, c.materials.1
        )
    };
    let render = |v: &ron::Value| -> Result<String, String> {
        let ron::Value::Map(m) = v else {
            return Err(format!(
                "contact ({}, {}): params must be `(name: value, ...)`",
                c.materials.0, c.materials.1
            ));
        };
        let mut params = Vec::new();
        for (k, v) in m.iter() {
            let ron::Value::String(k) = k else {
                return Err(bad());
            };
            match v {
                ron::Value::Number(n) => params.push(format!("{k}: {:?}", n.into_f64())),
                // A part's own parameters, `rolling: (mu: 0.1)`: numbers only.
                ron::Value::Map(inner) => {
                    let mut p = Vec::new();
                    for (ik, iv) in inner.iter() {
                        let (ron::Value::String(ik), ron::Value::Number(n)) = (ik, iv) else {
                            return Err(bad());
                        };
                        p.push(format!("{ik}: {:?}", n.into_f64()));
                    }
                    params.push(format!("{k}: ({})", p.join(", ")));
                }
                _ => return Err(bad()),
            }
        }
        Ok(params.join(", "))
    };
    let which = match (&c.law, &c.model) {
        (Some(l), None) => format!("law: {l:?}"),
        (None, Some(m)) => {
            let mut parts = vec![
                format!("normal: {:?}", m.normal),
                format!("tangential: {:?}", m.tangential),
            ];
            if let Some(r) = &m.rolling {
                parts.push(format!("rolling: {r:?}"));
            }
            if let Some(t) = &m.twisting {
                parts.push(format!("twisting: {t:?}"));
            }
            format!("model: ({})", parts.join(", "))
        }
        _ => {
            return Err(format!(
                "contact ({}, {}): give either `law` or `model`",
                c.materials.0, c.materials.1
            ))
        }
    };
    Ok(format!(
        "(materials: ({:?}, {:?}), {which}, params: ({}){})",
        c.materials.0,
        c.materials.1,
        render(&c.params)?,
        if c.share_stiffness {
            ", share_stiffness: true"
        } else {
            ""
        }
    ))
}

/// The fields of a scenario that the preparation (the pour) does not read.
const RUN_ONLY: &[&str] = &[
    "name",
    "description",
    "duration",
    "output_interval",
    "stop_at_rest",
    "observers",
    "checkpoint_interval",
    "assumptions",
    "slope_deg",
    "top_point",
    // It never changes a result, of the pour or of the run.
    "watchdog",
];

/// Whether setting `path` changes the packing a preparation pours: not for the fields the pour
/// does not read, a support's motion or removal time (the pour keeps the gate closed), or a contact pair
/// the preparation gives a law of its own; yes for everything else.
fn changes_packing(root: &Node, path: &str, prep_contacts: &[&Node]) -> bool {
    if root.field("preparation").is_none() {
        return false;
    }
    let head = path.split(['.', '[']).next().unwrap_or("");
    if RUN_ONLY.contains(&head) {
        return false;
    }
    // The pour holds every support still and in place: their motion and removal are the run's.
    if head == "supports"
        && [".removed_at", ".velocity", ".angular_velocity"]
            .iter()
            .any(|f| path.ends_with(f))
    {
        return false;
    }
    if head == "contacts" {
        let item = path.find(']').map_or(path, |k| &path[..=k]);
        if let Ok(ronpath::Target::Value(node)) = ronpath::resolve(root, item) {
            let m: Vec<&str> = node
                .field("materials")
                .map(|m| m.items().iter().filter_map(|x| x.str()).collect())
                .unwrap_or_default();
            if m.len() == 2 && prep_contacts.iter().any(|n| pair_matches(n, m[0], m[1])) {
                return false;
            }
        }
    }
    true
}

/// The scenario `text` with its pour seeded by `seed`, after the variant's other edits (which
/// may replace the base's generators): the k-th generator of `bodies` (a `Lattice`'s
/// `random_orientation_seed`, a `Random`'s or a `Family`'s `seed`) gets seed + k 2^32, so that two generators
/// of one pour (the courses of a pile, say) draw apart, and no generator of one run draws
/// another run's (seeds below 2^32). An error when there is no generator to seed.
fn seeded(text: &str, seed: u64) -> Result<String, String> {
    let root = ronedit::parse(text).map_err(|e| format!("generated scenario: {e}"))?;
    let generators: Vec<(&Node, &str)> = root
        .field("bodies")
        .map(|b| {
            b.items()
                .iter()
                .filter_map(|n| match n.name() {
                    Some("Lattice") => Some((n, "random_orientation_seed")),
                    Some("Random") | Some("Family") => Some((n, "seed")),
                    _ => None,
                })
                .collect()
        })
        .unwrap_or_default();
    if generators.is_empty() {
        return Err(
            "seeds are given but the scenario has no `Lattice`, `Random` or `Family` bodies".into(),
        );
    }
    let mut e = Edits::default();
    for (k, (g, field)) in generators.iter().enumerate() {
        let s = seed.wrapping_add((k as u64) << 32).to_string();
        match g.field(field) {
            Some(n) => e.replace(n, s),
            None => e.add_field(text, g, field, &s),
        }
    }
    e.apply(text)
}

/// The runs of a sweep: every variant with every seed, as standalone scenario texts.
pub fn plan(sweep: &SweepFile, base: &str) -> Result<Vec<RunSpec>, String> {
    let root = ronedit::parse(base).map_err(|e| format!("base scenario: {e}"))?;
    let base_name = root
        .field("name")
        .and_then(|n| n.str())
        .unwrap_or("base")
        .to_string();
    let contacts = root
        .field("contacts")
        .ok_or("base scenario: no `contacts`")?
        .items();
    let prep_contacts: Vec<&Node> = root
        .field("preparation")
        .and_then(|p| p.field("contacts"))
        .map(|c| c.items().iter().collect())
        .unwrap_or_default();
    let mut names = std::collections::BTreeSet::new();
    let mut runs = Vec::new();
    for v in &sweep.variants {
        if v.name.is_empty()
            || !v
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            || !names.insert(v.name.clone())
        {
            return Err(format!(
                "variant name `{}`: must be unique, of letters, digits, `-` and `_`",
                v.name
            ));
        }
        let seeds: Vec<Option<u64>> = match (&v.seeds, sweep.seeds.is_empty()) {
            (Some(s), _) if !s.is_empty() => s.iter().map(|&s| Some(s)).collect(),
            (_, false) => sweep.seeds.iter().map(|&s| Some(s)).collect(),
            _ => vec![None],
        };
        for seed in seeds {
            let name = match seed {
                Some(s)
                    if sweep.seeds.len() > 1 || v.seeds.as_ref().is_some_and(|s| s.len() > 1) =>
                {
                    format!("{}-s{s}", v.name)
                }
                _ => v.name.clone(),
            };
            let mut e = Edits::default();
            e.replace(
                root.field("name").ok_or("base scenario: no `name`")?,
                format!("{:?}", format!("{base_name}-{name}")),
            );
            let mut packing = format!("seed-{}", seed.map_or("base".into(), |s| s.to_string()));
            // Whether an edit changes the pour, so that the variant needs a packing of its own.
            let mut changed = false;
            for c in &v.contacts {
                let (a, b) = (&c.materials.0, &c.materials.1);
                let node = contacts
                    .iter()
                    .find(|n| pair_matches(n, a, b))
                    .ok_or_else(|| {
                        format!(
                            "variant `{}`: the base has no contact ({a}, {b}) to replace",
                            v.name
                        )
                    })?;
                let text = render_contact(c)?;
                // The preparation uses the run's law for the pairs it does not list: then the
                // edit changes the packing too.
                if !prep_contacts.iter().any(|n| pair_matches(n, a, b))
                    && root.field("preparation").is_some()
                {
                    changed = true;
                }
                e.replace(node, text);
            }
            if let Some(a) = v.slope_deg {
                let base_slope = root.field("slope_deg").and_then(|n| n.number());
                let degrees = root
                    .field("tilt")
                    .and_then(|t| t.field("degrees"))
                    .filter(|n| n.number().is_some());
                let (Some(base_slope), Some(degrees)) = (base_slope, degrees) else {
                    return Err(format!(
                        "variant `{}`: a slope angle needs the base's `slope_deg` and a `tilt` \
                         with its `degrees` (e.g. `tilt: (hinge: (0.0, 0.0), degrees: 0.0, \
                         fixed: [\"floor\"])`)",
                        v.name
                    ));
                };
                if !(a > 0.0 && a < 90.0) {
                    return Err(format!(
                        "variant `{}`: slope_deg must be in (0, 90) degrees, got {a}",
                        v.name
                    ));
                }
                // The tilt is measured from the base's geometry, whose slope is base_slope at a
                // tilt of 0.
                e.replace(degrees, format!("{:?}", base_slope - a));
                packing.push_str(&format!("-slope{a}"));
            }
            if let Some(d) = v.duration {
                if !(d > 0.0) {
                    return Err(format!("variant `{}`: duration must be > 0 s", v.name));
                }
                e.replace(
                    root.field("duration")
                        .ok_or("base scenario: no `duration`")?,
                    format!("{d:?}"),
                );
            }
            for (path, value) in &v.set {
                ronpath::set(base, &root, &mut e, path, value)
                    .map_err(|err| format!("variant `{}`: set {err}", v.name))?;
                if changes_packing(&root, path, &prep_contacts) {
                    changed = true;
                }
            }
            if changed && !v.same_packing {
                packing.push_str(&format!("-{}", v.name));
            }
            let mut text = e
                .apply(base)
                .map_err(|err| format!("variant `{}`: {err}", v.name))?;
            if let Some(s) = seed {
                text = seeded(&text, s).map_err(|err| format!("variant `{}`: {err}", v.name))?;
            }
            text.insert_str(
                0,
                &format!(
                    "// Generated by `talus sweep` ({}): variant `{}` of {}.\n",
                    sweep.name, v.name, sweep.base
                ),
            );
            talus_scenario::parse(&text, Path::new(&name))
                .map_err(|e| format!("variant `{name}`: {e}"))?;
            runs.push(RunSpec {
                name,
                variant: v.name.clone(),
                seed,
                text,
                packing,
            });
        }
    }
    Ok(runs)
}
