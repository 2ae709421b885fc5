//! The deposit's own files: `deposit.json` (Table 2 of the run with its criterion and frames),
//! the outlines seen from above and from the side, and the thickness profile, as CSV.

use crate::deposit::{self, Brick, Deposit};
use crate::output::Output;
use crate::ReportOptions;
use serde::Serialize;
use std::fmt::Write as _;

/// The keys of `deposit.json`.
#[derive(Serialize)]
struct DepositFile<'a> {
    #[serde(flatten)]
    deposit: &'a Deposit,
    criterion: String,
    link_m: f64,
    min_cluster_fraction: f64,
    first_frame_s: f64,
    last_frame_s: f64,
    top_point_source: &'a str,
    slope_deg: f64,
}

/// Writes `deposit.json`: `dep` measured between the frames at `first_frame_s` and
/// `last_frame_s` (s) with the options `opts`.
pub(crate) fn write_deposit(
    out: &mut Output,
    dep: &Deposit,
    opts: &ReportOptions,
    first_frame_s: f64,
    last_frame_s: f64,
) -> Result<(), String> {
    let dep_file = DepositFile {
        deposit: dep,
        criterion: opts.criterion.describe(),
        link_m: opts.criterion.link_m,
        min_cluster_fraction: opts.criterion.min_cluster_fraction,
        first_frame_s,
        last_frame_s,
        top_point_source: &opts.top_point_source,
        slope_deg: opts.slope_deg,
    };
    let json = serde_json::to_string_pretty(&dep_file).map_err(|e| e.to_string())?;
    out.put("deposit.json", json.as_bytes())
}

/// The deposit's outlines and thickness profile (m).
pub(crate) struct Outlines {
    /// Closed loops of the outline seen from above, points (X, Z) (m).
    pub(crate) plan: Vec<Vec<(f64, f64)>>,
    /// Closed loops of the outline seen from the side, points (X, Y) (m).
    pub(crate) side: Vec<Vec<(f64, f64)>>,
    /// Thickness (m) against X (m) in the strip about the axis.
    pub(crate) profile: Vec<(f64, f64)>,
}

/// The outlines and profile of the bricks `kept` of the last frame `fin`, on cells and bins of
/// the options' size, written as CSV files.
pub(crate) fn write_outlines(
    out: &mut Output,
    fin: &[Brick],
    kept: &[bool],
    opts: &ReportOptions,
) -> Result<Outlines, String> {
    let plan = deposit::plan_outline(fin, kept, opts.cell_m);
    let side = deposit::side_outline(fin, kept, opts.cell_m);
    let profile =
        deposit::thickness_profile(fin, kept, opts.cell_m, opts.axis_strip_m, opts.slope_deg);
    for (name, loops, axis) in [
        ("deposit-outline-plan.csv", &plan, "z_m"),
        ("deposit-outline-side.csv", &side, "y_m"),
    ] {
        let mut s = format!("loop,x_m,{axis}\n");
        for (k, l) in loops.iter().enumerate() {
            for p in l {
                let _ = writeln!(s, "{k},{:.4},{:.4}", p.0, p.1);
            }
        }
        out.put(name, s.as_bytes())?;
    }
    let mut s = String::from("x_m,thickness_m\n");
    for (x, t) in &profile {
        let _ = writeln!(s, "{x:.4},{t:.4}");
    }
    out.put("deposit-profile.csv", s.as_bytes())?;
    Ok(Outlines {
        plan,
        side,
        profile,
    })
}
