//! What a family asked for and what it drew, for the run's `summary.json`.

use super::{BlockKind, Drawn, FamilyDef, Law};
use serde::Serialize;

/// The spread of a drawn quantity over the blocks (each block counts once).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Smallest value.
    pub min: f64,
    /// 10th percentile (linear between order statistics).
    pub p10: f64,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest value.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Spread {
    /// The spread of `values` (not empty).
    pub fn of(values: &[f64]) -> Spread {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (k, t) = (x.floor() as usize, x - x.floor());
            v[k] + t * (v[(k + 1).min(v.len() - 1)] - v[k])
        };
        Spread {
            min: v[0],
            p10: at(0.1),
            p50: at(0.5),
            p90: at(0.9),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// The realised statistics of a drawn family.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Realised {
    /// Number of blocks.
    pub count: usize,
    /// Number of distinct forms.
    pub forms: usize,
    /// Total solid volume (m^3).
    pub volume_m3: f64,
    /// Total mass (kg).
    pub mass_kg: f64,
    /// Volume-equivalent diameters, by count (m).
    pub size_m: Spread,
    /// Mean of `ln d` (d in m): the log-normal's `ln median` estimate.
    pub ln_size_mean: f64,
    /// Standard deviation of `ln d` (n - 1 in the denominator): the log-normal's sigma estimate.
    pub ln_size_std: f64,
    /// The diameter below which half the volume lies (m).
    pub size_d50_by_volume_m: f64,
    /// Elongation ratios `I / L` of the blocks.
    pub elongation: Spread,
    /// Flatness ratios `S / I` of the blocks.
    pub flatness: Spread,
    /// Largest bounding diameter of a block (m): the lattice spacing's lower bound.
    pub largest_bounding_diameter_m: f64,
}

impl Realised {
    /// The statistics of `drawn` at `density` (kg/m^3).
    pub fn of(drawn: &Drawn, density: f64) -> Realised {
        let n = drawn.blocks.len();
        let sizes: Vec<f64> = drawn.blocks.iter().map(|b| b.size).collect();
        let ln: Vec<f64> = sizes.iter().map(|d| d.ln()).collect();
        let ln_mean = ln.iter().sum::<f64>() / n as f64;
        let ln_var = if n > 1 {
            ln.iter().map(|x| (x - ln_mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        let volumes: Vec<f64> = (0..n).map(|k| drawn.volume(k)).collect();
        let volume: f64 = volumes.iter().sum();
        // The volume-weighted median: sizes in order, volumes added up to half the total.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| sizes[a].total_cmp(&sizes[b]));
        let mut acc = 0.0;
        let mut d50 = sizes[order[n - 1]];
        for &k in &order {
            acc += volumes[k];
            if acc >= 0.5 * volume {
                d50 = sizes[k];
                break;
            }
        }
        let of_form = |f: &dyn Fn(&super::Form) -> f64| -> Vec<f64> {
            drawn
                .blocks
                .iter()
                .map(|b| f(&drawn.forms[b.form as usize]))
                .collect()
        };
        Realised {
            count: n,
            forms: drawn.forms.len(),
            volume_m3: volume,
            mass_kg: volume * density,
            size_m: Spread::of(&sizes),
            ln_size_mean: ln_mean,
            ln_size_std: ln_var.sqrt(),
            size_d50_by_volume_m: d50,
            elongation: Spread::of(&of_form(&|f| f.elongation)),
            flatness: Spread::of(&of_form(&|f| f.flatness)),
            largest_bounding_diameter_m: (0..n).map(|k| 2.0 * drawn.reach(k)).fold(0.0, f64::max),
        }
    }
}

/// A family in the run's `summary.json`: the laws as asked and the blocks as drawn.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FamilySummary {
    /// The scenario's entry (`bodies[2]`).
    pub entry: String,
    /// Material of the blocks.
    pub material: String,
    /// The seed of every draw.
    pub seed: u64,
    /// The kind of block.
    pub kind: BlockKind,
    /// Law of the volume-equivalent diameter (m).
    pub size: Law,
    /// Law of the elongation ratio `I / L`.
    pub elongation: Law,
    /// Law of the flatness ratio `S / I`.
    pub flatness: Law,
    /// Sweeping radius as a fraction of the short dimension.
    pub rounding: f64,
    /// What was drawn.
    pub realised: Realised,
}

impl FamilySummary {
    /// The summary of family `def` (entry `entry`) drawn as `drawn`, at `density` (kg/m^3).
    pub fn new(entry: String, def: &FamilyDef, drawn: &Drawn, density: f64) -> Self {
        FamilySummary {
            entry,
            material: def.material.clone(),
            seed: def.seed,
            kind: def.kind.clone(),
            size: def.size.clone(),
            elongation: def.elongation.clone(),
            flatness: def.flatness.clone(),
            rounding: def.rounding,
            realised: Realised::of(drawn, density),
        }
    }
}
