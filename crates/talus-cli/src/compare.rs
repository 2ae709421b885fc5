//! The comparison of a sweep's runs: `comparison.csv`, `comparison.md` (mean +- spread over
//! the seeds of each variant, and each variant's effect against the first one with its standard
//! error) and the comparison plots.

use crate::sweep::{RunSpec, SweepFile};
use std::fmt::Write as _;
use std::path::Path;
use talus_core::output::write_atomic;

/// A measurement of one run by column name.
type Metric = dyn Fn(&RunRow, &str) -> f64;

/// What the comparison reads of one run folder.
#[derive(Clone, Debug)]
pub struct RunRow {
    /// The run's variant.
    pub variant: String,
    /// Its seed, if swept.
    pub seed: Option<u64>,
    /// Steps run.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Whether the mass came to rest.
    pub at_rest: bool,
    /// Energy balance error (fraction of the energy released).
    pub balance_error: Option<f64>,
    /// Deepest overlap of the run as a fraction of the sum of the two sweeping radii, the steps
    /// beyond the watchdog's threshold and those in which a contact ended beyond it (lost as
    /// its cores met); `None` in summaries written before they were kept.
    pub overlaps: [Option<f64>; 3],
    /// Dissipated energy per material pair and mechanism (J): (`a-b normal`, J)...
    pub dissipation: Vec<(String, f64)>,
    /// Deposit metrics of `talus-report` (`L_cm`...), or why there are none.
    pub deposit: Result<Vec<(String, f64)>, String>,
}

/// The deposit columns, in the order of Table 2.
pub const DEPOSIT_KEYS: [&str; 7] = talus_report::deposit::TABLE2_KEYS;

/// The measures of the flow after Table 2's: the front velocity at the hinge (m/s) and the end
/// of motion (s).
pub const FLOW_KEYS: [&str; 2] = ["front_hinge_m_s", "motion_end_s"];

/// Every measure of a run's report in the tables: Table 2's, then the flow's.
fn measure_keys() -> impl Iterator<Item = &'static str> {
    DEPOSIT_KEYS.into_iter().chain(FLOW_KEYS)
}

fn read_row(r: &RunSpec, dir: &Path) -> Result<RunRow, String> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}/summary.json: {e}", dir.display()))?;
    let mut dissipation = Vec::new();
    for d in s["final_budget"]["dissipation"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let pair = format!(
            "{}-{}",
            d["materials"][0].as_str().unwrap_or("?"),
            d["materials"][1].as_str().unwrap_or("?")
        );
        for mech in ["normal", "friction", "rolling"] {
            // `rolling` only where the pair's model has a rolling part.
            if mech == "rolling" && d.get(mech).is_none() {
                continue;
            }
            dissipation.push((
                format!("{pair} {mech}"),
                d[mech].as_f64().unwrap_or(f64::NAN),
            ));
        }
    }
    let deposit = if dir.join("frames").is_dir() {
        talus_report::report(dir).map(|rep| {
            let flow = [rep.front_speed_at_hinge_m_s, rep.motion_end_s];
            rep.deposit
                .table2()
                .into_iter()
                .chain(
                    FLOW_KEYS
                        .into_iter()
                        .zip(flow.map(|v| v.unwrap_or(f64::NAN))),
                )
                .map(|(k, v)| (k.to_string(), v))
                .collect()
        })
    } else {
        Err("no frames/ in the run folder (add the `frames` observer to the base)".into())
    };
    Ok(RunRow {
        variant: r.variant.clone(),
        seed: r.seed,
        steps: s["steps"].as_u64().unwrap_or(0),
        simulated_s: s["simulated_s"].as_f64().unwrap_or(f64::NAN),
        wall_s: s["wall_s"].as_f64().unwrap_or(f64::NAN),
        at_rest: s["at_rest"].as_bool().unwrap_or(false),
        balance_error: s["energy_balance_error"].as_f64(),
        overlaps: ["deepest", "steps_beyond", "ended_beyond"]
            .map(|k| s["deepest_overlap"][k].as_f64()),
        dissipation,
        deposit,
    })
}

/// Mean and sample standard deviation (0 for one value) of the finite values.
pub fn mean_spread(v: &[f64]) -> (f64, f64, usize) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = f.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let m = f.iter().sum::<f64>() / n as f64;
    let s = if n > 1 {
        (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    (m, s, n)
}

/// The difference of the means of the finite values of `a` and `b`, with its standard error
/// `sqrt(s_a^2/n_a + s_b^2/n_b)` where both have two values or more; `None` where either has
/// none.
pub fn effect_value(a: &[f64], b: &[f64]) -> Option<(f64, Option<f64>)> {
    let ((ma, sa, na), (mb, sb, nb)) = (mean_spread(a), mean_spread(b));
    if na == 0 || nb == 0 {
        return None;
    }
    let se = (na >= 2 && nb >= 2).then(|| (sa * sa / na as f64 + sb * sb / nb as f64).sqrt());
    Some((ma - mb, se))
}

/// The difference of the means of `a` and `b` with its standard error, as a table cell.
fn effect(a: &[f64], b: &[f64]) -> String {
    match effect_value(a, b) {
        None => "-".into(),
        Some((d, None)) => format!("{d:+.3}"),
        Some((d, Some(se))) => {
            let mark = if d.abs() > 2.0 * se { " *" } else { "" };
            format!("{d:+.3} +- {se:.3}{mark}")
        }
    }
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        String::new()
    }
}

/// Writes `comparison.csv`, `comparison.md` and the plots into `out`.
pub fn compare(file: &SweepFile, runs: &[RunSpec], out: &Path) -> Result<(), String> {
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| read_row(r, &out.join(&r.name)))
        .collect::<Result<_, _>>()?;
    let mechs: Vec<String> = rows[0].dissipation.iter().map(|(k, _)| k.clone()).collect();
    let share = |row: &RunRow, k: &str| -> f64 {
        let total: f64 = row.dissipation.iter().map(|(_, v)| v).sum();
        let v = row
            .dissipation
            .iter()
            .find(|(m, _)| m == k)
            .map_or(f64::NAN, |(_, v)| *v);
        100.0 * v / total
    };
    let dep = |row: &RunRow, k: &str| -> f64 {
        row.deposit
            .as_ref()
            .ok()
            .and_then(|d| d.iter().find(|(m, _)| m == k))
            .map_or(f64::NAN, |(_, v)| *v)
    };

    let mut csv = String::from(
        "run,variant,seed,steps,simulated_s,wall_s,at_rest,energy_balance_error,\
         deepest_overlap,overlap_steps_beyond,overlap_ended_beyond,dissipated_J",
    );
    for m in &mechs {
        let _ = write!(csv, ",share_{}_percent", m.replace(' ', "_"));
    }
    for k in measure_keys() {
        let _ = write!(csv, ",{k}");
    }
    csv.push('\n');
    for (r, row) in runs.iter().zip(&rows) {
        let total: f64 = row.dissipation.iter().map(|(_, v)| v).sum();
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{:.6e}",
            r.name,
            row.variant,
            row.seed.map_or(String::new(), |s| s.to_string()),
            row.steps,
            row.simulated_s,
            fmt(row.wall_s),
            row.at_rest,
            row.balance_error
                .map_or(String::new(), |e| format!("{e:.3e}")),
            row.overlaps[0].map_or(String::new(), |d| format!("{d:.4}")),
            row.overlaps[1].map_or(String::new(), |n| n.to_string()),
            row.overlaps[2].map_or(String::new(), |n| n.to_string()),
            total
        );
        for m in &mechs {
            let _ = write!(csv, ",{}", fmt(share(row, m)));
        }
        for k in measure_keys() {
            let _ = write!(csv, ",{}", fmt(dep(row, k)));
        }
        csv.push('\n');
    }
    write_atomic(&out.join("comparison.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;

    let any_deposit = rows.iter().any(|r| r.deposit.is_ok());
    // Per variant: mean and spread over its seeds.
    let variants: Vec<&str> = file.variants.iter().map(|v| v.name.as_str()).collect();
    let of = |v: &str| -> Vec<&RunRow> { rows.iter().filter(|r| r.variant == v).collect() };
    let mut md = format!(
        "# Sweep `{}`\n\nBase scenario `{}`; {} runs. Mean +- sample standard deviation over the \
         seeds of each variant (n runs). Dissipation shares in % of the energy dissipated by the \
         end of the run; deposit metrics of `talus-report` (Table 2 of the paper).\n\n",
        file.name,
        file.base,
        runs.len()
    );
    let cols: Vec<String> = ["n".to_string(), "dissipated (J)".to_string()]
        .into_iter()
        .chain(mechs.iter().map(|m| format!("{m} (%)")))
        .chain(measure_keys().map(str::to_string))
        .collect();
    let _ = writeln!(md, "| variant | {} |", cols.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(cols.len()));
    let cell = |v: Vec<f64>| {
        let (m, s, n) = mean_spread(&v);
        if n == 0 {
            "-".to_string()
        } else if n == 1 {
            format!("{m:.3}")
        } else {
            format!("{m:.3} +- {s:.3}")
        }
    };
    let mut notes = Vec::new();
    for v in &variants {
        let n = of(v).len();
        let mut line = format!(
            "| {v} | {n} | {}",
            cell(
                of(v)
                    .into_iter()
                    .map(|r| r.dissipation.iter().map(|(_, x)| x).sum())
                    .collect()
            )
        );
        for m in &mechs {
            line += &format!(
                " | {}",
                cell(of(v).into_iter().map(|r| share(r, m)).collect())
            );
        }
        for k in measure_keys() {
            line += &format!(
                " | {}",
                cell(of(v).into_iter().map(|r| dep(r, k)).collect())
            );
        }
        let _ = writeln!(md, "{line} |");
    }
    // Each variant's effect against the first one (the base): the difference of the means with
    // its standard error sqrt(s_a^2/n_a + s_b^2/n_b), marked where it exceeds twice that.
    if variants.len() > 1 {
        let base = variants[0];
        let measures: Vec<(String, Box<Metric>)> = measure_keys()
            .map(|k| (k.to_string(), Box::new(dep) as Box<Metric>))
            .chain(
                mechs
                    .iter()
                    .map(|m| (format!("{m} (%)"), Box::new(share) as Box<Metric>)),
            )
            .collect();
        let _ = write!(
            md,
            "\n## Effects against `{base}`\n\nDifference of the means, variant minus `{base}`, \
             +- its standard error over the seeds; `*` where it exceeds twice the standard \
             error. With one run per variant there is no spread and no standard error.\n\n\
             | variant | {} |\n|---|{}\n",
            measures
                .iter()
                .map(|(k, _)| k.as_str())
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(measures.len())
        );
        for v in &variants[1..] {
            let mut line = format!("| {v}");
            for (key, metric) in &measures {
                let key = key.trim_end_matches(" (%)");
                let values = |name: &str| -> Vec<f64> {
                    of(name).into_iter().map(|r| metric(r, key)).collect()
                };
                line += &format!(" | {}", effect(&values(v), &values(base)));
            }
            let _ = writeln!(md, "{line} |");
        }
    }
    for (r, row) in runs.iter().zip(&rows) {
        if let Err(e) = &row.deposit {
            notes.push(format!("- `{}`: no deposit metrics: {e}", r.name));
        }
        if !row.at_rest {
            notes.push(format!(
                "- `{}`: not at rest at the end ({} s simulated): the deposit is provisional",
                r.name, row.simulated_s
            ));
        }
    }
    if !notes.is_empty() {
        md += &format!("\n## Notes\n\n{}\n", notes.join("\n"));
    }
    md += "\n## Figures\n\n![deposit](comparison-deposit.png)\n![angles](comparison-angles.png)\n\
           ![dissipation](comparison-dissipation.png)\n![spread](comparison-spread.png)\n\
           ![shares](comparison-shares.png)\n";
    if any_deposit && variants.len() > 1 {
        md += "![tornado](comparison-tornado.png)\n";
    }
    if any_deposit {
        md += "![outlines](comparison-outlines.png)\n";
    }
    if runs
        .iter()
        .any(|r| out.join(&r.name).join("front.csv").is_file())
    {
        md += "![front](comparison-front.png)\n";
    }
    write_atomic(&out.join("comparison.md"), md.as_bytes()).map_err(|e| e.to_string())?;

    // Plots: means as bars, every run as points.
    let cats: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
    let groups = |keys: &[&str], f: &dyn Fn(&RunRow, &str) -> f64| -> Vec<(String, Vec<f64>)> {
        keys.iter()
            .map(|k| {
                (
                    k.to_string(),
                    variants
                        .iter()
                        .map(|v| {
                            mean_spread(&of(v).into_iter().map(|r| f(r, k)).collect::<Vec<_>>()).0
                        })
                        .collect(),
                )
            })
            .collect()
    };
    let io = |e: std::io::Error| e.to_string();
    if any_deposit {
        talus_plot::bars(
            &out.join("comparison-deposit.png"),
            &talus_plot::Axes::new("Deposit, mean over seeds", "Variant", "Length (cm)"),
            &cats,
            &groups(&DEPOSIT_KEYS[..5], &dep),
        )
        .map_err(io)?;
        talus_plot::bars(
            &out.join("comparison-angles.png"),
            &talus_plot::Axes::new("Deposit angles, mean over seeds", "Variant", "Angle (deg)"),
            &cats,
            &groups(&DEPOSIT_KEYS[5..], &dep),
        )
        .map_err(io)?;
    }
    let mech_refs: Vec<&str> = mechs.iter().map(|s| s.as_str()).collect();
    talus_plot::bars(
        &out.join("comparison-dissipation.png"),
        &talus_plot::Axes::new(
            "Dissipation shares, mean over seeds",
            "Variant",
            "Share of the dissipation (%)",
        ),
        &cats,
        &groups(&mech_refs, &share),
    )
    .map_err(io)?;
    talus_plot::stacked_bars(
        &out.join("comparison-shares.png"),
        &talus_plot::Axes::new(
            "Energy shares, mean over seeds",
            "Variant",
            "Share of the dissipation (%)",
        ),
        &cats,
        &groups(&mech_refs, &share),
    )
    .map_err(io)?;
    // The study figures: effects on L and R, outlines and front of each variant's first run.
    if any_deposit && variants.len() > 1 {
        let values =
            |v: &str, k: &str| -> Vec<f64> { of(v).into_iter().map(|r| dep(r, k)).collect() };
        let effects = crate::study::tornado_effects(&variants, &values);
        crate::study::write_tornado(out, variants[0], &effects)?;
    }
    let firsts: Vec<(String, std::path::PathBuf)> = variants
        .iter()
        .filter_map(|v| {
            let r = runs.iter().find(|r| r.variant == *v)?;
            Some((v.to_string(), out.join(&r.name)))
        })
        .collect();
    let firsts: Vec<(String, &Path)> = firsts
        .iter()
        .map(|(v, d)| (v.clone(), d.as_path()))
        .collect();
    if any_deposit {
        crate::study::write_outlines(out, &firsts)?;
    }
    crate::study::write_front(out, &firsts)?;
    // Spread: every run's value, at x = variant index (+ a small offset per seed).
    let (keys, f, label): (Vec<&str>, &Metric, &str) = if any_deposit {
        (DEPOSIT_KEYS[..5].to_vec(), &dep, "Length (cm)")
    } else {
        (mech_refs.clone(), &share, "Share of the dissipation (%)")
    };
    let series: Vec<talus_plot::Series> = keys
        .iter()
        .map(|k| {
            let pts = variants
                .iter()
                .enumerate()
                .flat_map(|(i, v)| {
                    let n = of(v).len().max(1) as f64;
                    of(v)
                        .into_iter()
                        .enumerate()
                        .map(move |(j, r)| (i as f64 + 0.25 * (j as f64 / n - 0.5), f(r, k)))
                        .collect::<Vec<_>>()
                })
                .collect();
            talus_plot::Series::new(*k, pts, talus_plot::Style::Points)
        })
        .collect();
    talus_plot::lines(
        &out.join("comparison-spread.png"),
        &talus_plot::Axes::new(
            format!("Every run (variants: {})", variants.join(", ")),
            "Variant index (points of one variant: its seeds)",
            label,
        ),
        &series,
    )
    .map_err(io)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_effect_is_the_difference_of_means_with_its_standard_error() {
        // a: mean 2, sample sd 1 (n 3); b: mean 0.5, sample sd sqrt(0.5) (n 2):
        // se = sqrt(1/3 + 0.5/2) = 0.764, and 1.5 is within twice that.
        assert_eq!(effect(&[1.0, 2.0, 3.0], &[0.0, 1.0]), "+1.500 +- 0.764");
        // b without spread: se = sqrt(1/3) = 0.577, and 2 exceeds twice that.
        assert_eq!(effect(&[1.0, 2.0, 3.0], &[0.0, 0.0]), "+2.000 +- 0.577 *");
        // One run: no error; no run: a dash.
        assert_eq!(effect(&[2.0], &[1.0, 2.0]), "+0.500");
        assert_eq!(effect(&[f64::NAN], &[1.0]), "-");
    }
}
