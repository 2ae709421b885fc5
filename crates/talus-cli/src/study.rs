//! The study figures of a sweep, beside the comparison's tables: the tornado chart of every
//! variant's effects on L and R against the base (`comparison-tornado.png`, its numbers in
//! `comparison-tornado.csv`), the deposits' outlines of every variant in plan and side view
//! (`comparison-outlines.png`), and the front speed against the front position per variant
//! (`comparison-front.png`). The energy shares as stacked bars are drawn with the other
//! comparison plots ([`crate::compare`]).

use crate::compare::effect_value;
use std::fmt::Write as _;
use std::path::Path;
use talus_core::output::write_atomic;

/// The measures of the tornado chart: the runout L and the deposit's length R (cm).
pub const TORNADO_KEYS: [&str; 2] = ["L_cm", "R_cm"];

/// One bar of the tornado chart: a variant's effect on a measure against the base.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// The variant.
    pub variant: String,
    /// The measure (`L_cm`, `R_cm`).
    pub measure: String,
    /// Its mean minus the base's mean (cm).
    pub effect: f64,
    /// The standard error of that difference over the seeds, `sqrt(s_v^2/n_v + s_b^2/n_b)`
    /// (cm); `None` with fewer than two runs on either side.
    pub standard_error: Option<f64>,
}

/// The tornado's bars: for every variant after the first (the base) and every measure of
/// [`TORNADO_KEYS`], the effect of the comparison's "Effects against base" table; `values`
/// gives a variant's runs' values of a measure. A variant without a finite value is left out.
pub fn tornado_effects(variants: &[&str], values: &dyn Fn(&str, &str) -> Vec<f64>) -> Vec<Effect> {
    let Some((base, rest)) = variants.split_first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for v in rest {
        for key in TORNADO_KEYS {
            if let Some((d, se)) = effect_value(&values(v, key), &values(base, key)) {
                out.push(Effect {
                    variant: v.to_string(),
                    measure: key.to_string(),
                    effect: d,
                    standard_error: se,
                });
            }
        }
    }
    out
}

/// Writes `comparison-tornado.csv` and `comparison-tornado.png`: one row per variant (the
/// first on top), bars of the effects on L and R with error bars of twice the standard error.
pub fn write_tornado(out: &Path, base: &str, effects: &[Effect]) -> Result<(), String> {
    let mut csv = String::from("variant,measure,effect_cm,standard_error_cm\n");
    for e in effects {
        let _ = writeln!(
            csv,
            "{},{},{:.6},{}",
            e.variant,
            e.measure,
            e.effect,
            e.standard_error
                .map_or(String::new(), |s| format!("{s:.6}"))
        );
    }
    write_atomic(&out.join("comparison-tornado.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;
    let mut rows: Vec<String> = Vec::new();
    for e in effects {
        if !rows.contains(&e.variant) {
            rows.push(e.variant.clone());
        }
    }
    let groups: Vec<(String, Vec<(f64, f64)>)> = TORNADO_KEYS
        .iter()
        .map(|k| {
            let bars = rows
                .iter()
                .map(|v| {
                    effects
                        .iter()
                        .find(|e| &e.variant == v && e.measure == *k)
                        .map_or((f64::NAN, f64::NAN), |e| {
                            (e.effect, e.standard_error.map_or(f64::NAN, |s| 2.0 * s))
                        })
                })
                .collect();
            (k.trim_end_matches("_cm").to_string(), bars)
        })
        .collect();
    talus_plot::tornado(
        &out.join("comparison-tornado.png"),
        &talus_plot::Axes::new(
            format!("Effects against `{base}`, +- 2 standard errors over the seeds"),
            "Variant minus base (cm)",
            "",
        ),
        &rows,
        &groups,
    )
    .map_err(|e| e.to_string())
}

/// One outline file of a run's report (`deposit-outline-plan.csv`: `loop,x_m,z_m`; the side
/// view's `loop,x_m,y_m`) as one polyline, its loops closed and separated by a break.
fn outline(dir: &Path, file: &str) -> Result<Vec<(f64, f64)>, String> {
    let table = talus_csv::read::<(usize, f64, f64)>(&dir.join(file), Default::default())?;
    let mut line: Vec<(f64, f64)> = Vec::new();
    let mut current: Option<(usize, (f64, f64))> = None;
    for &(k, x, y) in &table.rows {
        match current {
            Some((c, first)) if c == k => {
                let _ = first;
            }
            Some((_, first)) => {
                line.push(first);
                line.push((f64::NAN, f64::NAN));
                current = Some((k, (x, y)));
            }
            None => current = Some((k, (x, y))),
        }
        line.push((x, y));
    }
    if let Some((_, first)) = current {
        line.push(first);
    }
    Ok(line)
}

/// Writes `comparison-outlines.png`: the deposit outline of each variant's first run (its
/// report's `deposit-outline-*.csv`), the plan view (X, Z) above the side view (X, Y). Variants
/// whose first run has no report are left out; nothing is written when none has one.
pub fn write_outlines(out: &Path, firsts: &[(String, &Path)]) -> Result<bool, String> {
    let mut plan = Vec::new();
    let mut side = Vec::new();
    for (variant, dir) in firsts {
        let (Ok(p), Ok(s)) = (
            outline(dir, "deposit-outline-plan.csv"),
            outline(dir, "deposit-outline-side.csv"),
        ) else {
            continue;
        };
        plan.push(talus_plot::Series::new(
            variant.clone(),
            p,
            talus_plot::Style::Line,
        ));
        side.push(talus_plot::Series::new(
            variant.clone(),
            s,
            talus_plot::Style::Line,
        ));
    }
    if plan.is_empty() {
        return Ok(false);
    }
    talus_plot::lines_panels(
        &out.join("comparison-outlines.png"),
        &[
            (
                talus_plot::Axes::new(
                    "Deposit outlines, plan view (first seed of each variant)",
                    "X (m)",
                    "Z (m)",
                ),
                plan,
            ),
            (
                talus_plot::Axes::new("Deposit outlines, side view", "X (m)", "Y (m)"),
                side,
            ),
        ],
    )
    .map_err(|e| e.to_string())?;
    Ok(true)
}

/// Writes `comparison-front.png`: the front velocity against the front position of each
/// variant's first run (its `front.csv`). Variants without one are left out; nothing is written
/// when none has one.
pub fn write_front(out: &Path, firsts: &[(String, &Path)]) -> Result<bool, String> {
    let series: Vec<talus_plot::Series> = firsts
        .iter()
        .filter_map(|(variant, dir)| {
            let samples = talus_obs_front::read(dir).ok()?;
            let pts = samples
                .iter()
                .filter(|s| s.x.is_finite() && s.v.is_finite())
                .map(|s| (s.x, s.v))
                .collect();
            Some(talus_plot::Series::new(
                variant.clone(),
                pts,
                talus_plot::Style::Line,
            ))
        })
        .collect();
    if series.is_empty() {
        return Ok(false);
    }
    talus_plot::lines(
        &out.join("comparison-front.png"),
        &talus_plot::Axes::new(
            "Front velocity against front position (first seed of each variant)",
            "Front position X (m)",
            "Front velocity (m/s)",
        ),
        &series,
    )
    .map_err(|e| e.to_string())?;
    Ok(true)
}
