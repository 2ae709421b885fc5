//! The report of a run: reads a run folder, measures what the paper measures, compares it with
//! the paper, and writes the result back into the folder.
//!
//! Reads (what is missing is said in the report, except the frames, which are required):
//! - `frames/` (observer `frames`): the first frame (t = 0) and the last one, `shapes.json`;
//! - `energy.csv` (observer `energy`), `slices.csv` (observer `slices`), `front.csv`
//!   (observer `front`);
//! - `summary.json` (the run's cost: bodies or bricks, dt, steps, wall_s, threads; optional
//!   `top_point_m: [X, Y]` and `slope_deg` override the baseline's geometry);
//! - `assumptions.md`, included verbatim.
//!
//! Writes: `deposit.json` (Table 2 of this run: `L_cm, R_cm, W_cm, H_cm, X_CM_cm, phi_cm_deg,
//! phi_ap_deg`, the deposit criterion, bricks kept and excluded), the deposit's outlines and
//! thickness profile as CSV, the figures as PNG (`fig5-*`, `fig6a-*`, `fig6b-front.png`,
//! `fig8-energy.png`, `fig9-slices.png`), `report.md` and the self-contained `report.html`.
//! Definitions: `docs/measurements.md` and [`deposit`].

#![warn(missing_docs)]

pub mod deposit;
mod deposit_files;
pub mod document;
pub mod energy;
pub mod fabric;
pub mod figures;
mod frames;
mod gallery;
pub mod inputs;
mod output;
pub mod paper;
mod sections;
mod verdicts;

use deposit::{Deposit, DepositCriterion};
use energy::EnergyTable;
#[cfg(test)]
use gallery::pick_frames;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// How the report measures (lengths in m, angles in degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Which bricks form the deposit.
    pub criterion: DepositCriterion,
    /// Cell side of the outlines and bin width of the thickness profile (m).
    pub cell_m: f64,
    /// Width of the strip about Z = 0 in which the thickness profile is taken (m).
    pub axis_strip_m: f64,
    /// Slope angle (deg): the ground is Y = -X tan(slope) for X < 0, Y = 0 beyond.
    pub slope_deg: f64,
    /// Top point (X, Y) of phi_ap (m).
    pub top_point: [f64; 2],
    /// Where `top_point` comes from, for the report.
    pub top_point_source: String,
    /// Time window of the least-squares front velocity (s).
    pub front_window_s: f64,
    /// Simulated time between two snapshots (s): the frame nearest each multiple is drawn, and
    /// the last frame; 0 draws every frame.
    pub snapshot_interval_s: f64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            criterion: DepositCriterion::default(),
            cell_m: 0.02,
            axis_strip_m: 0.1,
            slope_deg: 45.0,
            top_point: paper::BASELINE_TOP_POINT,
            top_point_source: "the baseline box's rear bottom edge (physics.md)".into(),
            front_window_s: 0.05,
            snapshot_interval_s: paper::SNAPSHOT_INTERVAL_S,
        }
    }
}

impl ReportOptions {
    /// The defaults, with `top_point_m` and `slope_deg` taken from the run's `summary.json`
    /// where it has them.
    pub fn for_run(run_dir: &Path) -> Self {
        let mut o = ReportOptions::default();
        if let Some(s) = read_json(&run_dir.join("summary.json")) {
            if let Some(p) = s.get("top_point_m").and_then(|v| v.as_array()) {
                if let (Some(x), Some(y)) = (
                    p.first().and_then(|v| v.as_f64()),
                    p.get(1).and_then(|v| v.as_f64()),
                ) {
                    o.top_point = [x, y];
                    o.top_point_source = "summary.json (top_point_m)".into();
                }
            }
            if let Some(a) = s.get("slope_deg").and_then(|v| v.as_f64()) {
                o.slope_deg = a;
            }
        }
        o
    }
}

/// One line of the comparison with Table 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// Quantity and unit, e.g. "L (cm)".
    pub quantity: String,
    /// The experiment's value.
    pub experiment: f64,
    /// The paper's simulation.
    pub paper_simulation: f64,
    /// This run.
    pub run: f64,
    /// The target, in words ("reported only" if none).
    pub target: String,
    /// Whether the target is met; `None` if there is no target.
    pub pass: Option<bool>,
}

/// What [`report`] measured and wrote.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReportSummary {
    /// Table 2 of this run.
    pub deposit: Deposit,
    /// The deposit criterion used.
    pub criterion: DepositCriterion,
    /// Comparison with Table 2, quantity by quantity.
    pub verdicts: Vec<Verdict>,
    /// Whether every quantity with a target meets it.
    pub targets_met: bool,
    /// Shares of the total dissipation (%), by kind (brick-support friction, brick-brick
    /// friction, brick-brick normal, brick-support normal); `None` without `energy.csv`.
    pub dissipation_percent: Option<[f64; 4]>,
    /// Largest |energy balance error| as a fraction of the energy released by the fall.
    pub balance_error_fraction: Option<f64>,
    /// Front velocity (m/s) when the front passes the hinge (X = 0), least-squares over the
    /// report's window; `None` without `front.csv` or if it never got there.
    pub front_speed_at_hinge_m_s: Option<f64>,
    /// End of motion (s): the kinetic energy below 1 % of its peak; `None` without
    /// `energy.csv` or if not reached.
    pub motion_end_s: Option<f64>,
    /// Time of the first frame (s).
    pub first_frame_s: f64,
    /// Time of the last frame (s).
    pub last_frame_s: f64,
    /// The files written, in the run folder.
    pub files: Vec<PathBuf>,
}

/// Reports on the run in `run_dir` with the options of [`ReportOptions::for_run`].
pub fn report(run_dir: &Path) -> Result<ReportSummary, String> {
    report_with(run_dir, &ReportOptions::for_run(run_dir))
}

fn read_json(path: &Path) -> Option<serde_json::Value> {
    inputs::optional_json(path).ok().flatten()
}

/// `x` with one decimal.
fn f1(x: f64) -> String {
    format!("{x:.1}")
}

/// `x` with its sign and `digits` decimals.
fn signed(x: f64, digits: usize) -> String {
    format!("{x:+.digits$}")
}

/// Reports on the run in `run_dir` with `opts`: reads the frames, measures and writes the
/// deposit, draws the figures (reading `front.csv`, `energy.csv` and `slices.csv` as it goes),
/// compares with Table 2, and writes `report.md` and `report.html`.
pub fn report_with(run_dir: &Path, opts: &ReportOptions) -> Result<ReportSummary, String> {
    let mut out = output::Output::new(run_dir);
    let summary = inputs::optional_json(&run_dir.join("summary.json"))?;

    // The deposit, from the first and the last frame.
    let frames = frames::RunFrames::read(run_dir)?;
    let (initial, fin) = (&frames.initial, &frames.fin);
    let kept = deposit::select_bodies(fin, &opts.criterion);
    let dep = deposit::measure(initial, fin, &kept, opts.top_point, opts.slope_deg)?;
    let (first_s, last_s) = (frames.first().time, frames.last().time);
    deposit_files::write_deposit(&mut out, &dep, opts, first_s, last_s)?;
    let outlines = deposit_files::write_outlines(&mut out, fin, &kept, opts)?;

    // The figures, each optional input read where its figure is drawn.
    gallery::snapshots(&mut out, &frames, opts)?;
    gallery::outlines(&mut out, &outlines, opts)?;
    let front = inputs::optional_csv(&run_dir.join("front.csv"), talus_obs_front::parse)?;
    if let Some(f) = &front {
        gallery::front(&mut out, f, opts)?;
    }
    let energy = inputs::optional_csv(&run_dir.join("energy.csv"), EnergyTable::parse)?;
    if let Some(e) = &energy {
        gallery::energy(&mut out, e)?;
    }
    let slices = inputs::optional_csv(&run_dir.join("slices.csv"), talus_obs_slices::parse)?;
    if let Some(s) = &slices {
        gallery::slices(&mut out, s)?;
    }

    // Comparison with Table 2.
    let sensitivity = verdicts::sensitivity(initial, fin, opts);
    let verdicts = verdicts::table2(&dep);
    let targets_met = verdicts.iter().all(|v| v.pass != Some(false));

    // The document.
    let scenario = summary
        .as_ref()
        .and_then(|s| s.get("scenario"))
        .and_then(|v| v.as_str())
        .unwrap_or("(unnamed run)")
        .to_string();
    let mut doc = sections::deposit::opening(&scenario, run_dir, &frames);
    sections::deposit::table2(&mut doc, &verdicts, &dep, opts, &sensitivity);
    let found = sections::energy::section(
        &mut doc,
        energy.as_ref(),
        slices.as_deref(),
        summary.as_ref(),
    );
    let front_at_hinge = sections::front(&mut doc, front.as_deref(), slices.is_some(), opts);
    sections::figures(&mut doc, &out);
    sections::replay(&mut doc, &mut out);
    sections::assumptions(&mut doc, &out, opts);
    sections::cost(&mut doc, summary.as_ref());

    out.put("report.md", document::markdown(&doc).as_bytes())?;
    let html = document::html(&format!("Report: {scenario}"), &doc, run_dir)?;
    out.put("report.html", html.as_bytes())?;

    Ok(ReportSummary {
        deposit: dep,
        criterion: opts.criterion,
        verdicts,
        targets_met,
        dissipation_percent: found.shares,
        balance_error_fraction: found.balance,
        front_speed_at_hinge_m_s: front_at_hinge,
        motion_end_s: found.motion_end,
        first_frame_s: first_s,
        last_frame_s: last_s,
        files: out.files,
    })
}

#[cfg(test)]
mod deposit_weights;
#[cfg(test)]
mod tests;
