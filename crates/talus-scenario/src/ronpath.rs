//! Field paths into a scenario's RON text: how a sweep variant names any value of its base.
//!
//! A path is a chain of steps separated by `.`, each a field name optionally followed by one
//! selector in brackets:
//!
//! - `dt`, `preparation.gravity`: fields of (nested) structs;
//! - `shapes.brick.radius`: a map entry by its key (the shape `"brick"`), then a field;
//! - `bodies[0].counts`: a list item by index;
//! - `supports[name=gate].removed_at`: the one list item whose field `name` is `gate`;
//! - `contacts[materials=brick,forex].share_stiffness`: the item whose `materials` are these
//!   two, in either order;
//! - `bodies[Lattice].spacing`: the one item written `Lattice(...)`.
//!
//! - `supports[+]`: after the last item of a list (the value may hold several items, separated
//!   by commas).
//!
//! A path resolves to the span of one value, which the sweep replaces, to a struct or a map
//! lacking its last field or key, to which the sweep adds it, or to the end of a list, to which
//! it appends: everything else of the text stays byte for byte.

use crate::ronedit::{Edits, Kind, Node};

/// Where a path leads in a parsed text.
#[derive(Debug)]
pub enum Target<'a> {
    /// An existing value.
    Value(&'a Node),
    /// A struct without this field (added by the edit).
    Missing(&'a Node, String),
    /// A map without this key (added by the edit).
    MissingKey(&'a Node, String),
    /// The end of a list (items appended by the edit).
    Append(&'a Node),
}

/// One step of a path: a field name and an optional selector.
struct Step<'p> {
    field: &'p str,
    select: Option<&'p str>,
}

fn steps(path: &str) -> Result<Vec<Step<'_>>, String> {
    let mut out = Vec::new();
    let mut rest = path;
    while !rest.is_empty() {
        // A selector may contain dots (`[x=1.5]`): split at the first `.` outside brackets.
        let mut depth = 0;
        let end = rest
            .char_indices()
            .find(|&(_, c)| {
                match c {
                    '[' => depth += 1,
                    ']' => depth -= 1,
                    _ => {}
                }
                c == '.' && depth == 0
            })
            .map_or(rest.len(), |(i, _)| i);
        let seg = &rest[..end];
        rest = rest.get(end + 1..).unwrap_or("");
        let (field, select) = match seg.find('[') {
            Some(k) if seg.ends_with(']') => (&seg[..k], Some(&seg[k + 1..seg.len() - 1])),
            None => (seg, None),
            _ => return Err(format!("`{seg}`: a selector is written `field[...]`")),
        };
        if field.is_empty() || select.is_some_and(|s| s.trim().is_empty()) {
            return Err(format!("`{seg}`: empty field name or selector"));
        }
        out.push(Step { field, select });
    }
    if out.is_empty() {
        return Err("empty path".into());
    }
    Ok(out)
}

/// The fields (or keys) a node offers, for error messages.
fn offered(node: &Node) -> String {
    let names: Vec<String> = match &node.kind {
        Kind::Struct(_, f) => f.iter().map(|(k, _)| k.clone()).collect(),
        Kind::Map(m) => m
            .iter()
            .filter_map(|(k, _)| k.str().map(|s| format!("{s:?}")))
            .collect(),
        _ => return "it is not a struct or a map".into(),
    };
    if names.is_empty() {
        "it has none".into()
    } else {
        format!("it has {}", names.join(", "))
    }
}

/// The text of a scalar node as a selector compares it: a string unquoted, an atom as written.
fn scalar(node: &Node) -> Option<String> {
    match &node.kind {
        Kind::Str(s) => Some(s.clone()),
        Kind::Atom(a) => Some(a.clone()),
        _ => None,
    }
}

/// Whether list item `item` matches the selector `key=value` (`value` may list several values,
/// comma-separated, matched against a tuple or list field in any order).
fn matches(item: &Node, key: &str, value: &str) -> bool {
    let Some(f) = item.field(key) else {
        return false;
    };
    let wanted: Vec<&str> = value.split(',').map(str::trim).collect();
    if wanted.len() == 1 {
        if let Some(s) = scalar(f) {
            return s == wanted[0];
        }
    }
    let mut have: Vec<String> = f.items().iter().filter_map(scalar).collect();
    let mut want: Vec<String> = wanted.iter().map(|s| s.to_string()).collect();
    have.sort();
    want.sort();
    !have.is_empty() && have == want
}

fn select<'a>(list: &'a Node, sel: &str, at: &str) -> Result<&'a Node, String> {
    let items = match &list.kind {
        Kind::List(v) => v,
        _ => return Err(format!("`{at}` is not a list: `[...]` selects list items")),
    };
    if let Ok(k) = sel.trim().parse::<usize>() {
        return items
            .get(k)
            .ok_or_else(|| format!("`{at}[{k}]`: the list has {} items", items.len()));
    }
    let found: Vec<&Node> = match sel.split_once('=') {
        Some((key, value)) => items
            .iter()
            .filter(|n| matches(n, key.trim(), value.trim()))
            .collect(),
        None => items
            .iter()
            .filter(|n| n.name() == Some(sel.trim()))
            .collect(),
    };
    match found.as_slice() {
        [one] => Ok(one),
        [] => Err(format!("`{at}[{sel}]`: no item of the list matches")),
        many => Err(format!(
            "`{at}[{sel}]`: {} items match, the selector must pick one",
            many.len()
        )),
    }
}

/// Resolves `path` in the parsed text `root`.
pub fn resolve<'a>(root: &'a Node, path: &str) -> Result<Target<'a>, String> {
    let steps = steps(path)?;
    let mut node = root;
    let mut at = String::new();
    for (k, s) in steps.iter().enumerate() {
        let last = k + 1 == steps.len();
        let parent = node;
        let child = match &node.kind {
            Kind::Struct(_, f) => f.iter().find(|(n, _)| n == s.field).map(|(_, v)| v),
            Kind::Map(m) => m
                .iter()
                .find(|(key, _)| key.str() == Some(s.field))
                .map(|(_, v)| v),
            _ => None,
        };
        if !at.is_empty() {
            at.push('.');
        }
        at.push_str(s.field);
        node = match child {
            Some(c) => c,
            None if last && s.select.is_none() && matches!(parent.kind, Kind::Struct(..)) => {
                return Ok(Target::Missing(parent, s.field.to_string()));
            }
            None if last && s.select.is_none() && matches!(parent.kind, Kind::Map(..)) => {
                return Ok(Target::MissingKey(parent, s.field.to_string()));
            }
            None => {
                return Err(format!(
                    "`{at}`: no such field or key ({})",
                    offered(parent)
                ));
            }
        };
        if s.select == Some("+") {
            if !last || !matches!(node.kind, Kind::List(_)) {
                return Err(format!(
                    "`{at}[+]`: appends to a list, as the last step of a path"
                ));
            }
            return Ok(Target::Append(node));
        }
        if let Some(sel) = s.select {
            node = select(node, sel, &at)?;
            at.push_str(&format!("[{sel}]"));
        }
    }
    Ok(Target::Value(node))
}

/// Adds to `edits` the setting of `path` to the RON text `value`. A string value given without
/// quotes for a string field is quoted (`law: walton-braun` reads as `"walton-braun"`).
pub fn set(
    src: &str,
    root: &Node,
    edits: &mut Edits,
    path: &str,
    value: &str,
) -> Result<(), String> {
    let value = value.trim();
    if value.is_empty() {
        return Err(format!("`{path}`: empty value"));
    }
    match resolve(root, path)? {
        Target::Value(n) => {
            let text = match n.kind {
                Kind::Str(_) if !value.starts_with('"') => format!("{value:?}"),
                _ => value.to_string(),
            };
            edits.replace(n, text);
        }
        Target::Missing(parent, field) => edits.add_field(src, parent, &field, value),
        Target::MissingKey(map, key) => edits.add_item(src, map, &format!("{key:?}: {value}")),
        Target::Append(list) => edits.add_item(src, list, value),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ronedit::parse;

    const SRC: &str = "Scenario(\n  dt: 1e-5, // step\n  shapes: {\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001)},\n  supports: [(name: \"slope\", removed_at: 1.0), (name: \"gate\", removed_at: 0.0)],\n  bodies: [Body(shape: \"brick\"), Lattice(shape: \"brick\", spacing: 0.02)],\n  contacts: [(materials: (\"brick\", \"forex\"), law: \"bilinear\"), (materials: (\"brick\", \"brick\"), law: \"bilinear\")],\n  preparation: (duration: 1.0),\n)\n";

    fn edited(pairs: &[(&str, &str)]) -> Result<String, String> {
        let root = parse(SRC).unwrap();
        let mut e = Edits::default();
        for (p, v) in pairs {
            set(SRC, &root, &mut e, p, v)?;
        }
        e.apply(SRC)
    }

    #[test]
    fn every_kind_of_step_reaches_its_value_and_nothing_else_changes() {
        let out = edited(&[
            ("dt", "2e-5"),
            ("shapes.brick.radius", "0.005"),
            ("supports[name=gate].removed_at", "0.1"),
            ("bodies[Lattice].spacing", "0.03"),
            ("bodies[0].shape", "brick2"),
            ("contacts[materials=forex,brick].share_stiffness", "true"),
            ("contacts[materials=brick,brick].law", "walton-braun"),
            ("preparation.gravity", "(0.0, -9.81, 0.0)"),
            ("shapes.ball", "Sphere(radius: 0.01)"),
            ("shapes.cube", "Box(size: (1.0, 1.0, 1.0))"),
            ("supports[+]", "(name: \"a\"), (name: \"b\")"),
        ])
        .unwrap();
        let want = SRC
            .replace("dt: 1e-5", "dt: 2e-5")
            .replace("radius: 0.001)", "radius: 0.005)")
            .replace(
                "(name: \"gate\", removed_at: 0.0)",
                "(name: \"gate\", removed_at: 0.1)",
            )
            .replace("spacing: 0.02", "spacing: 0.03")
            .replace("Body(shape: \"brick\")", "Body(shape: \"brick2\")")
            .replace(
                "\"forex\"), law: \"bilinear\")",
                "\"forex\"), law: \"bilinear\", share_stiffness: true)",
            )
            .replace(
                "(\"brick\", \"brick\"), law: \"bilinear\"",
                "(\"brick\", \"brick\"), law: \"walton-braun\"",
            )
            .replace(
                "(duration: 1.0)",
                "(duration: 1.0, gravity: (0.0, -9.81, 0.0))",
            )
            .replace(
                "radius: 0.005)}",
                "radius: 0.005), \"ball\": Sphere(radius: 0.01), \"cube\": Box(size: (1.0, 1.0, 1.0))}",
            )
            .replace(
                "removed_at: 0.1)]",
                "removed_at: 0.1), (name: \"a\"), (name: \"b\")]",
            );
        assert_eq!(out, want);
    }

    #[test]
    fn bad_paths_say_what_exists() {
        let err = |p: &str| edited(&[(p, "1")]).unwrap_err();
        assert!(err("shapes.stone.radius").contains("\"brick\""));
        assert!(err("supports[name=door].removed_at").contains("no item"));
        assert!(err("supports[7].removed_at").contains("2 items"));
        assert!(err("contacts[law=bilinear].law").contains("2 items match"));
        assert!(err("dt[0]").contains("not a list"));
        assert!(err("preparation.stop.x").contains("no such field"));
        assert!(err("").contains("empty"));
        assert!(err("supports[+].name").contains("last step"));
        // Two edits of one value are refused when applied.
        assert!(edited(&[("dt", "1"), ("dt", "2")]).is_err());
    }
}
