//! The energy budget of a run, read from `energy.csv` (written by the `energy` observer).
//!
//! Columns: `time_s,potential_J,kinetic_x_J,kinetic_y_J,kinetic_z_J,kinetic_rotation_J,
//! stored_elastic_J`, then `dissipated_normal_<a>_<b>_J,dissipated_friction_<a>_<b>_J` for
//! each pair of materials `a <= b` that has a law (with `dissipated_rolling_<a>_<b>_J` after them
//! where the pair's model has a rolling part), then `dissipated_total_J,balance_error_J`.
//! A pair of two equal materials is counted as brick-brick (contacts between free bodies of one
//! material), a pair of two different materials as brick-support (in the baseline, `brick` and
//! `forex`, the boards' and the box's plastic).

/// A row of `energy.csv`: the fixed columns by name, and the columns of the material pairs
/// (their names depend on the scenario) by name in `other`.
#[derive(serde::Deserialize)]
#[allow(non_snake_case)] // the fields are named as the columns, units included
struct EnergyRow {
    time_s: f64,
    potential_J: f64,
    kinetic_x_J: f64,
    kinetic_y_J: f64,
    kinetic_z_J: f64,
    kinetic_rotation_J: f64,
    stored_elastic_J: f64,
    balance_error_J: f64,
    #[serde(flatten)]
    other: std::collections::BTreeMap<String, f64>,
}

/// The budget over time, the dissipation grouped by the four kinds of the paper.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnergyTable {
    /// Simulated time (s).
    pub time: Vec<f64>,
    /// Potential energy (J), zero at Y = 0.
    pub potential: Vec<f64>,
    /// Kinetic energy of translation along X, Y, Z (J).
    pub kinetic: [Vec<f64>; 3],
    /// Kinetic energy of rotation (J).
    pub rotation: Vec<f64>,
    /// Elastic energy stored in the contacts (J).
    pub stored: Vec<f64>,
    /// Cumulative dissipation (J) by kind, in the order of `talus_obs_slices::KINDS`:
    /// brick-support friction, brick-brick friction, brick-brick normal, brick-support normal.
    pub dissipated: [Vec<f64>; 4],
    /// Cumulative rolling dissipation (J), all pairs together; empty when no pair's model has a
    /// rolling part (not one of the paper's kinds: the shares leave it out).
    pub rolling: Vec<f64>,
    /// Total - initial total (J), as written by the observer.
    pub balance_error: Vec<f64>,
    /// The material pairs found, with whether each was counted as brick-brick.
    pub pairs: Vec<(String, bool)>,
}

/// Whether a pair name `<a>_<b>` names two equal materials (material names may hold `_`).
fn same_material(pair: &str) -> bool {
    let n = pair.len();
    n % 2 == 1 && pair.as_bytes()[n / 2] == b'_' && pair[..n / 2] == pair[n / 2 + 1..]
}

impl EnergyTable {
    /// Parses the text of `energy.csv`; `what` names it in errors. Every value must be finite.
    pub fn parse(text: &str, what: &str) -> Result<Self, String> {
        let expect = talus_csv::Expect {
            header: None,
            finite: true,
        };
        let table = talus_csv::parse::<EnergyRow>(text, what, expect)?;
        // (name, kind) of each dissipation column, kinds in the order of `dissipated`.
        let mut diss = Vec::new();
        let mut rolling_cols = Vec::new();
        let mut pairs = Vec::new();
        for h in &table.header {
            for (prefix, friction) in [
                ("dissipated_normal_", false),
                ("dissipated_friction_", true),
            ] {
                if let Some(pair) = h.strip_prefix(prefix).and_then(|p| p.strip_suffix("_J")) {
                    let bb = same_material(pair);
                    let kind = match (bb, friction) {
                        (false, true) => 0,
                        (true, true) => 1,
                        (true, false) => 2,
                        (false, false) => 3,
                    };
                    diss.push((h.as_str(), kind));
                    if !pairs.iter().any(|(p, _)| p == pair) {
                        pairs.push((pair.to_string(), bb));
                    }
                }
            }
            if h.starts_with("dissipated_rolling_") && h.ends_with("_J") {
                rolling_cols.push(h.as_str());
            }
        }
        let mut t = EnergyTable {
            pairs,
            ..Default::default()
        };
        for r in &table.rows {
            t.time.push(r.time_s);
            t.potential.push(r.potential_J);
            t.kinetic[0].push(r.kinetic_x_J);
            t.kinetic[1].push(r.kinetic_y_J);
            t.kinetic[2].push(r.kinetic_z_J);
            t.rotation.push(r.kinetic_rotation_J);
            t.stored.push(r.stored_elastic_J);
            t.balance_error.push(r.balance_error_J);
            let mut by_kind = [0.0; 4];
            for &(name, kind) in &diss {
                by_kind[kind] += r.other[name];
            }
            for d in 0..4 {
                t.dissipated[d].push(by_kind[d]);
            }
            if !rolling_cols.is_empty() {
                t.rolling
                    .push(rolling_cols.iter().map(|&name| r.other[name]).sum());
            }
        }
        if t.time.is_empty() {
            return Err(format!("{what}: no rows"));
        }
        Ok(t)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Total kinetic energy, translation and rotation, at row `k` (J).
    pub fn kinetic_total(&self, k: usize) -> f64 {
        self.kinetic.iter().map(|c| c[k]).sum::<f64>() + self.rotation[k]
    }

    /// Total dissipation at row `k` (J), rolling included.
    pub fn dissipated_total(&self, k: usize) -> f64 {
        self.dissipated.iter().map(|c| c[k]).sum::<f64>() + self.rolling.get(k).unwrap_or(&0.0)
    }

    /// Shares of the total dissipation at the last row, by kind (%); `None` if nothing was
    /// dissipated.
    pub fn shares_percent(&self) -> Option<[f64; 4]> {
        let k = self.len() - 1;
        let total = self.dissipated_total(k);
        (total > 0.0).then(|| std::array::from_fn(|d| 100.0 * self.dissipated[d][k] / total))
    }

    /// The energy released by the fall (J): the initial potential energy minus the lowest
    /// potential energy reached.
    pub fn released(&self) -> f64 {
        let lowest = self.potential.iter().copied().fold(f64::INFINITY, f64::min);
        self.potential[0] - lowest
    }

    /// Largest |balance error| over the rows (J).
    pub fn worst_balance_error(&self) -> f64 {
        self.balance_error
            .iter()
            .fold(0.0, |m: f64, e| m.max(e.abs()))
    }

    /// Time (s) and value (J) of the kinetic energy's peak.
    pub fn kinetic_peak(&self) -> (f64, f64) {
        (0..self.len())
            .map(|k| (self.time[k], self.kinetic_total(k)))
            .fold((self.time[0], f64::NEG_INFINITY), |a, b| {
                if b.1 > a.1 {
                    b
                } else {
                    a
                }
            })
    }

    /// First time (s) after the kinetic energy's peak at which it falls below `fraction` of the
    /// peak, if it does.
    pub fn motion_end(&self, fraction: f64) -> Option<f64> {
        let (tp, peak) = self.kinetic_peak();
        (0..self.len())
            .find(|&k| self.time[k] > tp && self.kinetic_total(k) < fraction * peak)
            .map(|k| self.time[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_of_equal_materials_are_brick_brick_even_with_underscores() {
        assert!(same_material("brick_brick"));
        assert!(same_material("clay_brick_clay_brick"));
        assert!(!same_material("brick_forex"));
        assert!(!same_material("a_b_a"));
    }

    #[test]
    fn dissipation_columns_are_grouped_by_kind() {
        let text = "time_s,potential_J,kinetic_x_J,kinetic_y_J,kinetic_z_J,kinetic_rotation_J,\
                    stored_elastic_J,dissipated_normal_brick_brick_J,dissipated_friction_brick_brick_J,\
                    dissipated_normal_brick_forex_J,dissipated_friction_brick_forex_J,\
                    dissipated_total_J,balance_error_J\n\
                    0.0,10.0,0,0,0,0,0,0,0,0,0,0,0\n\
                    1.0,2.0,0.5,0.25,0,0.25,0,0.5,2.0,0.25,4.0,6.75,-0.25\n";
        let t = EnergyTable::parse(text, "t").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(
            [
                t.dissipated[0][1],
                t.dissipated[1][1],
                t.dissipated[2][1],
                t.dissipated[3][1]
            ],
            [4.0, 2.0, 0.5, 0.25]
        );
        let s = t.shares_percent().unwrap();
        assert!((s[0] - 100.0 * 4.0 / 6.75).abs() < 1e-12);
        assert!((s.iter().sum::<f64>() - 100.0).abs() < 1e-12);
        assert_eq!(t.released(), 8.0);
        assert_eq!(t.worst_balance_error(), 0.25);
        assert_eq!(t.kinetic_total(1), 1.0);
        assert!(EnergyTable::parse("time_s\n0\n", "t").is_err());
    }
}
