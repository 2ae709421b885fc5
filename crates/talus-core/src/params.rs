//! Numeric parameters of plugins: each plugin declares its own, with unit, meaning and domain, and
//! the core checks a scenario's values against the declaration before the plugin sees them.

use crate::Real;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The set of values a parameter may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower bound.
    pub min: Real,
    /// Whether the lower bound itself is allowed.
    pub min_inclusive: bool,
    /// Upper bound.
    pub max: Real,
    /// Whether the upper bound itself is allowed.
    pub max_inclusive: bool,
}

impl Domain {
    /// (0, +inf): stiffnesses, moduli, densities.
    pub const POSITIVE: Domain = Domain {
        min: 0.0,
        min_inclusive: false,
        max: Real::INFINITY,
        max_inclusive: false,
    };
    /// [0, +inf): friction coefficients, ratios that may vanish.
    pub const NON_NEGATIVE: Domain = Domain {
        min: 0.0,
        min_inclusive: true,
        max: Real::INFINITY,
        max_inclusive: false,
    };
    /// (0, 1]: energy restitution, stiffness shares.
    pub const UNIT_OPEN_CLOSED: Domain = Domain {
        min: 0.0,
        min_inclusive: false,
        max: 1.0,
        max_inclusive: true,
    };
    /// [0, 1]: flags and fractions.
    pub const UNIT_CLOSED: Domain = Domain {
        min: 0.0,
        min_inclusive: true,
        max: 1.0,
        max_inclusive: true,
    };
    /// (-1, 0.5): Poisson's ratio.
    pub const POISSON: Domain = Domain {
        min: -1.0,
        min_inclusive: false,
        max: 0.5,
        max_inclusive: false,
    };

    /// Whether `x` is in the domain (a NaN never is).
    pub fn contains(&self, x: Real) -> bool {
        let lo = if self.min_inclusive {
            x >= self.min
        } else {
            x > self.min
        };
        let hi = if self.max_inclusive {
            x <= self.max
        } else {
            x < self.max
        };
        lo && hi
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lb = if self.min_inclusive { '[' } else { '(' };
        let rb = if self.max_inclusive { ']' } else { ')' };
        let hi = if self.max.is_infinite() {
            "+inf".to_string()
        } else {
            format!("{}", self.max)
        };
        write!(f, "{lb}{}, {hi}{rb}", self.min)
    }
}

/// The declaration of one numeric parameter.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// Name as written in the scenario.
    pub name: &'static str,
    /// SI unit ("N/m", "1" for a pure number).
    pub unit: &'static str,
    /// What it means physically.
    pub meaning: &'static str,
    /// Values allowed.
    pub domain: Domain,
    /// Value taken when the scenario does not give one; `None` makes it required.
    pub default: Option<Real>,
}

/// Parameter values checked against their declarations: every declared parameter has a value.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Params {
    values: BTreeMap<String, Real>,
}

impl Params {
    /// Checks `given` against `specs`: unknown names, missing required values and values outside
    /// their domain are refused with a message that says which and why.
    pub fn check(specs: &[ParamSpec], given: &BTreeMap<String, Real>) -> Result<Params, String> {
        for name in given.keys() {
            if !specs.iter().any(|s| s.name == name) {
                let known: Vec<_> = specs.iter().map(|s| s.name).collect();
                return Err(format!(
                    "unknown parameter `{name}`; expected one of: {}",
                    known.join(", ")
                ));
            }
        }
        let mut values = BTreeMap::new();
        for s in specs {
            let v = match (given.get(s.name), s.default) {
                (Some(v), _) => *v,
                (None, Some(d)) => d,
                (None, None) => {
                    return Err(format!(
                        "missing parameter `{}` ({}, in {})",
                        s.name, s.meaning, s.unit
                    ))
                }
            };
            if !s.domain.contains(v) {
                return Err(format!(
                    "parameter `{}` = {v} is outside its domain {} ({}, in {})",
                    s.name, s.domain, s.meaning, s.unit
                ));
            }
            values.insert(s.name.to_string(), v);
        }
        Ok(Params { values })
    }

    /// The value of a declared parameter. Panics on an undeclared name: a plugin bug, not an input
    /// error, since [`Params::check`] guarantees every declared name is present.
    pub fn get(&self, name: &str) -> Real {
        match self.values.get(name) {
            Some(v) => *v,
            None => panic!("parameter `{name}` was not declared by this plugin"),
        }
    }

    /// All values, by name.
    pub fn values(&self) -> &BTreeMap<String, Real> {
        &self.values
    }
}

/// A table of parameter declarations, one per line, for `talus plugins`.
pub fn describe(specs: &[ParamSpec]) -> String {
    let mut s = String::new();
    for p in specs {
        let default = p
            .default
            .map(|d| format!(", default {d}"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "    {:<14} [{}] {} (domain {}{default})",
            p.name, p.unit, p.meaning, p.domain
        );
    }
    s
}
