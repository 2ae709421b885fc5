//! What the plugin registries share: where each registration comes from, and the refusal of two
//! registrations of one name.
//!
//! Every registration (`ContactLawPlugin`, `ObserverPlugin`, ...) carries an [`Origin`], written
//! `origin: talus_core::origin!()` in its `inventory::submit!`; the macro fills in the crate that
//! expands it. A registry is read once, checked for duplicate names, and cached: a name two
//! crates register is an error that names both crates, never a silent choice of one. This file
//! imports nothing of the crate: every registry uses it.

use std::collections::BTreeMap;

/// The crate and module that submitted a registration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Origin {
    /// Cargo package name of the crate (`talus-law-bilinear`).
    pub crate_name: &'static str,
    /// Rust module path of the registration (`talus_law_bilinear`).
    pub module: &'static str,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "crate `{}` (module `{}`)", self.crate_name, self.module)
    }
}

/// The [`Origin`] of the registration being written: the crate and module that expand it.
#[macro_export]
macro_rules! origin {
    () => {
        $crate::registry::Origin {
            crate_name: env!("CARGO_PKG_NAME"),
            module: module_path!(),
        }
    };
}

/// The registrations `all` of one registry (`kind`: "contact law", "observer", ...) sorted by
/// the name `name_of` gives, or an error naming every name registered more than once together
/// with the crates that register it.
pub fn sorted_unique<T>(
    kind: &str,
    all: impl IntoIterator<Item = &'static T>,
    name_of: impl Fn(&T) -> &'static str,
    origin_of: impl Fn(&T) -> Origin,
) -> Result<Vec<&'static T>, String> {
    let mut by_name: BTreeMap<&'static str, Vec<&'static T>> = BTreeMap::new();
    for p in all {
        by_name.entry(name_of(p)).or_default().push(p);
    }
    let clashes: Vec<String> = by_name
        .iter()
        .filter(|(_, ps)| ps.len() > 1)
        .map(|(name, ps)| {
            let mut from: Vec<String> = ps.iter().map(|p| origin_of(p).to_string()).collect();
            // inventory's order is the linker's: sort so that the message is reproducible.
            from.sort();
            format!(
                "the {kind} `{name}` is registered {} times, by {}; rename one of them",
                ps.len(),
                from.join(" and by ")
            )
        })
        .collect();
    if clashes.is_empty() {
        Ok(by_name.into_values().flatten().collect())
    } else {
        Err(clashes.join("\n"))
    }
}

/// The errors of several registries' checks joined into one, line by line; `Ok` when none
/// failed.
pub fn all_checked(errors: impl IntoIterator<Item = Option<String>>) -> Result<(), String> {
    let errors: Vec<String> = errors.into_iter().flatten().collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Entry {
        name: &'static str,
        origin: Origin,
    }

    static A: Entry = Entry {
        name: "bilinear",
        origin: Origin {
            crate_name: "talus-law-bilinear",
            module: "talus_law_bilinear",
        },
    };
    static B: Entry = Entry {
        name: "hertz",
        origin: Origin {
            crate_name: "talus-law-hertz",
            module: "talus_law_hertz",
        },
    };
    static COPY: Entry = Entry {
        name: "bilinear",
        origin: Origin {
            crate_name: "talus-law-mylaw",
            module: "talus_law_mylaw",
        },
    };

    #[test]
    fn distinct_names_come_back_sorted() {
        let v = sorted_unique("contact law", [&B, &A], |e| e.name, |e| e.origin).unwrap();
        let names: Vec<_> = v.iter().map(|e| e.name).collect();
        assert_eq!(names, ["bilinear", "hertz"]);
    }

    #[test]
    fn a_duplicate_name_is_refused_with_both_crates() {
        let e =
            sorted_unique("contact law", [&A, &B, &COPY], |e| e.name, |e| e.origin).unwrap_err();
        assert!(
            e.contains("contact law `bilinear` is registered 2 times"),
            "{e}"
        );
        assert!(e.contains("`talus-law-bilinear`"), "{e}");
        assert!(e.contains("`talus-law-mylaw`"), "{e}");
        assert!(!e.contains("hertz"), "{e}");
    }

    #[test]
    fn the_macro_names_the_expanding_crate() {
        let o = crate::origin!();
        assert_eq!(o.crate_name, "talus-core");
        assert_eq!(o.module, "talus_core::registry::tests");
    }
}
