//! The parameter space of a calibration: each searched parameter an axis of the unit cube
//! (linear or logarithmic over its range), the others held fixed.

use super::Options;
use crate::model::LawChoice;
use serde::Serialize;
use std::collections::BTreeMap;
use talus_core::Real;

/// One searched parameter and its range.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Axis {
    /// Parameter name, as the law declares it.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Lower end of the search range (parameter's unit).
    pub low: Real,
    /// Upper end.
    pub high: Real,
    /// Searched and mapped on a logarithmic scale.
    pub log: bool,
}

impl Axis {
    /// The parameter value at coordinate `u` in [0, 1] of the range.
    pub fn value(&self, u: Real) -> Real {
        let u = u.clamp(0.0, 1.0);
        if u == 0.0 || u == 1.0 {
            return if u == 0.0 { self.low } else { self.high };
        }
        if self.log {
            (self.low.ln() + u * (self.high.ln() - self.low.ln())).exp()
        } else {
            self.low + u * (self.high - self.low)
        }
    }

    /// The coordinate in [0, 1] of value `x` (clamped to the range).
    pub fn coord(&self, x: Real) -> Real {
        let u = if self.log {
            (x.ln() - self.low.ln()) / (self.high.ln() - self.low.ln())
        } else {
            (x - self.low) / (self.high - self.low)
        };
        u.clamp(0.0, 1.0)
    }

    /// `n` values evenly spread over the range (on its scale), ends included.
    pub fn grid(&self, n: usize) -> Vec<Real> {
        (0..n)
            .map(|k| self.value(k as Real / (n.max(2) - 1) as Real))
            .collect()
    }
}

/// The parameter space of one calibration: the law, its searched and fixed parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Space {
    /// Registered law name.
    pub law: String,
    /// Searched parameters.
    pub free: Vec<Axis>,
    /// Parameters held fixed, by name (SI units).
    pub fixed: BTreeMap<String, Real>,
}

impl Space {
    /// The space of `options.law`: the parameters its parts declare a search range for
    /// ([`talus_core::parts::PartInfo::search`]) are searched over it, those given a range
    /// over that one; the others are held, at the given value, else at their default, else at
    /// the part's example value. No law needs code of its own here.
    pub fn new(options: &Options) -> Result<Space, String> {
        let spec = talus_core::model::ModelSpec::named(&options.law)?;
        let params = spec.params()?;
        let search = spec.search()?;
        let example = spec.example_params()?;
        let names: Vec<&str> = params.iter().map(|(p, _)| p.name).collect();
        for n in options
            .fixed
            .keys()
            .chain(options.ranges.keys())
            .chain(options.start.keys())
        {
            if !names.contains(&n.as_str()) {
                return Err(format!(
                    "law `{}` has no parameter `{n}`; its parameters: {}",
                    options.law,
                    names.join(", ")
                ));
            }
        }
        let mut free = Vec::new();
        let mut fixed = BTreeMap::new();
        for (p, _) in &params {
            let declared = search.iter().find(|r| r.name == p.name);
            let held = options.fixed.get(p.name).copied().or_else(|| {
                let searched = declared.is_some() || options.ranges.contains_key(p.name);
                (!searched)
                    .then(|| p.default.or_else(|| example.get(p.name).copied()))
                    .flatten()
            });
            if let Some(v) = held {
                if !p.domain.contains(v) {
                    return Err(format!(
                        "fixed `{}` = {v} is outside its domain {}",
                        p.name, p.domain
                    ));
                }
                fixed.insert(p.name.to_string(), v);
                continue;
            }
            let given = options.ranges.get(p.name).copied();
            let (low, high, log) = match (given, declared) {
                (Some((lo, hi)), d) => (lo, hi, d.map_or(lo > 0.0 && hi / lo >= 100.0, |d| d.log)),
                (None, Some(d)) => (d.low, d.high, d.log),
                (None, None) => {
                    return Err(format!(
                        "parameter `{}` ({}) of law `{}` has no search range, default or \
                         example value: give --range {}=LOW:HIGH or --fix {}=VALUE",
                        p.name, p.meaning, options.law, p.name, p.name
                    ))
                }
            };
            if !(low < high) || !p.domain.contains(low) || !p.domain.contains(high) {
                return Err(format!(
                    "search range {low} .. {high} of `{}` must be increasing and inside its \
                     domain {}",
                    p.name, p.domain
                ));
            }
            if log && !(low > 0.0) {
                return Err(format!(
                    "a logarithmic range of `{}` must be positive",
                    p.name
                ));
            }
            free.push(Axis {
                name: p.name.to_string(),
                unit: p.unit.to_string(),
                low,
                high,
                log,
            });
        }
        if free.is_empty() {
            return Err("every parameter is fixed: nothing to calibrate".into());
        }
        Ok(Space {
            law: options.law.clone(),
            free,
            fixed,
        })
    }

    /// The law with the free parameters at coordinates `u` (clamped to the unit cube).
    pub fn law_at(&self, u: &[Real]) -> LawChoice {
        let mut params = self.fixed.clone();
        for (a, &x) in self.free.iter().zip(u) {
            params.insert(a.name.clone(), a.value(x));
        }
        LawChoice {
            name: self.law.clone(),
            params,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_map_the_unit_interval_onto_the_range() {
        let a = Axis {
            name: "kn".into(),
            unit: "N/m".into(),
            low: 1e4,
            high: 1e6,
            log: true,
        };
        assert!((a.value(0.5) - 1e5).abs() < 1e-6);
        assert!((a.coord(1e5) - 0.5).abs() < 1e-12);
        assert_eq!(a.value(2.0), 1e6);
        let b = Axis {
            log: false,
            low: 0.0,
            high: 2.0,
            ..a
        };
        assert_eq!(b.grid(3), vec![0.0, 1.0, 2.0]);
    }
}
