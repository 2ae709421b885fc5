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
pub mod document;
pub mod energy;
pub mod fabric;
pub mod figures;
pub mod inputs;
pub mod paper;

use deposit::{Brick, Deposit, DepositCriterion};
use document::Block;
use energy::EnergyTable;
use serde::Serialize;
use std::fmt::Write as _;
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

/// Reports on the run in `run_dir` with the options of [`ReportOptions::for_run`].
pub fn report(run_dir: &Path) -> Result<ReportSummary, String> {
    report_with(run_dir, &ReportOptions::for_run(run_dir))
}

fn read_json(path: &Path) -> Option<serde_json::Value> {
    inputs::optional_json(path).ok().flatten()
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn frame_bricks(path: &Path, shapes: &talus_obs_frames::ShapesFile) -> Result<Vec<Brick>, String> {
    deposit::bricks(&talus_obs_frames::read_frame(path)?, shapes)
}

fn f1(x: f64) -> String {
    format!("{x:.1}")
}

fn signed(x: f64, digits: usize) -> String {
    format!("{x:+.digits$}")
}

/// Reports on the run in `run_dir` with `opts`.
pub fn report_with(run_dir: &Path, opts: &ReportOptions) -> Result<ReportSummary, String> {
    let mut files = Vec::new();
    let put = |name: &str, bytes: &[u8], files: &mut Vec<PathBuf>| -> Result<(), String> {
        let p = run_dir.join(name);
        write_atomic(&p, bytes)?;
        files.push(p);
        Ok(())
    };
    let summary = inputs::optional_json(&run_dir.join("summary.json"))?;

    // The deposit, from the first and the last frame.
    let frames = talus_obs_frames::list_frames(run_dir)?;
    let shapes = talus_obs_frames::read_shapes(run_dir)?;
    let (first, last) = (&frames[0], &frames[frames.len() - 1]);
    let initial = frame_bricks(&first.path, &shapes)?;
    let fin = frame_bricks(&last.path, &shapes)?;
    let kept = deposit::select_bodies(&fin, &opts.criterion);
    let dep = deposit::measure(&initial, &fin, &kept, opts.top_point, opts.slope_deg)?;

    let dep_file = DepositFile {
        deposit: &dep,
        criterion: opts.criterion.describe(),
        link_m: opts.criterion.link_m,
        min_cluster_fraction: opts.criterion.min_cluster_fraction,
        first_frame_s: first.time,
        last_frame_s: last.time,
        top_point_source: &opts.top_point_source,
        slope_deg: opts.slope_deg,
    };
    let json = serde_json::to_string_pretty(&dep_file).map_err(|e| e.to_string())?;
    put("deposit.json", json.as_bytes(), &mut files)?;

    // Outlines and profile.
    let plan = deposit::plan_outline(&fin, &kept, opts.cell_m);
    let side = deposit::side_outline(&fin, &kept, opts.cell_m);
    let profile =
        deposit::thickness_profile(&fin, &kept, opts.cell_m, opts.axis_strip_m, opts.slope_deg);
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
        put(name, s.as_bytes(), &mut files)?;
    }
    let mut s = String::from("x_m,thickness_m\n");
    for (x, t) in &profile {
        let _ = writeln!(s, "{x:.4},{t:.4}");
    }
    put("deposit-profile.csv", s.as_bytes(), &mut files)?;

    let mut figures: Vec<(String, String)> = Vec::new();
    let mut draw = |name: &str,
                    caption: String,
                    f: &dyn Fn(&Path) -> std::io::Result<()>,
                    files: &mut Vec<PathBuf>|
     -> Result<(), String> {
        let p = run_dir.join(name);
        f(&p).map_err(|e| format!("cannot draw {name}: {e}"))?;
        files.push(p);
        figures.push((name.to_string(), caption));
        Ok(())
    };

    // Figure 5: snapshots.
    let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
    let picks = pick_frames(&times, opts.snapshot_interval_s);
    let mut snaps = Vec::new();
    for &k in &picks {
        let b = if k == 0 {
            initial.clone()
        } else if k == frames.len() - 1 {
            fin.clone()
        } else {
            frame_bricks(&frames[k].path, &shapes)?
        };
        snaps.push((frames[k].time, b));
    }
    let speed_max = snaps
        .iter()
        .flat_map(|(_, b)| b.iter().map(Brick::speed))
        .fold(0.0, f64::max);
    let all: Vec<&[Brick]> = snaps.iter().map(|(_, b)| b.as_slice()).collect();
    for view in [figures::View::Side, figures::View::Plan] {
        let ranges = figures::view_ranges(&all, view);
        let tag = if view == figures::View::Side {
            "side"
        } else {
            "plan"
        };
        for (t, b) in &snaps {
            let name = format!("fig5-{tag}-{:05}.png", (t * 1000.0).round() as u64);
            let title = format!("{} view at t = {t:.3} s (Figure 5)", capitalise(tag));
            draw(
                &name,
                format!(
                    "{} view at t = {t:.3} s, bricks coloured by speed (0 to {speed_max:.2} m/s)",
                    capitalise(tag)
                ),
                &|p| figures::snapshot(p, &title, b, view, ranges, speed_max, opts.slope_deg),
                &mut files,
            )?;
        }
    }

    // Figure 6a.
    draw(
        "fig6a-plan.png",
        "Deposit outline seen from above against the extents L, R, W of Table 2 (dashed)".into(),
        &|p| figures::contour_plan(p, &plan),
        &mut files,
    )?;
    draw(
        "fig6a-side.png",
        format!(
            "Deposit outline seen from the side, its top along the axis (|Z| < {:.2} m), the \
             ground, and the experiment's L, R, H (dashed)",
            opts.axis_strip_m / 2.0
        ),
        &|p| figures::contour_side(p, &side, &profile, opts.slope_deg),
        &mut files,
    )?;

    // Figure 6b.
    let front = inputs::optional_csv(&run_dir.join("front.csv"), talus_obs_front::parse)?;
    if let Some(f) = &front {
        draw(
            "fig6b-front.png",
            format!(
                "Front velocity against front position (front.csv); the paper: {}",
                paper::FRONT_SHAPE
            ),
            &|p| figures::front_velocity(p, f, opts.front_window_s),
            &mut files,
        )?;
    }

    // Figure 8.
    let energy = inputs::optional_csv(&run_dir.join("energy.csv"), EnergyTable::parse)?;
    if let Some(e) = &energy {
        draw(
            "fig8-energy.png",
            "Energy repartition over time, in % of the energy released by the fall (energy.csv)"
                .into(),
            &|p| figures::energy_repartition(p, e),
            &mut files,
        )?;
    }

    // Figure 9.
    let slices = inputs::optional_csv(&run_dir.join("slices.csv"), talus_obs_slices::parse)?;
    if let Some(s) = &slices {
        draw(
            "fig9-slices.png",
            "Energy dissipated in each slice along X over the run, by kind (slices.csv)".into(),
            &|p| figures::slices(p, s),
            &mut files,
        )?;
    }

    // Sensitivity of the deposit to the criterion's link distance.
    let mut sensitivity = Vec::new();
    let mut links = vec![0.036, 0.05, 0.07, opts.criterion.link_m];
    links.sort_by(f64::total_cmp);
    links.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    for link in links {
        let c = DepositCriterion {
            link_m: link,
            ..opts.criterion
        };
        let k = deposit::select_bodies(&fin, &c);
        if let Ok(d) = deposit::measure(&initial, &fin, &k, opts.top_point, opts.slope_deg) {
            sensitivity.push((link, d));
        }
    }

    // Comparison with Table 2.
    let (e, p) = (paper::EXPERIMENT, paper::PAPER_SIMULATION);
    let length = |q: &str, ex: f64, pa: f64, run: f64| {
        let tol = paper::LENGTH_TOLERANCE;
        Verdict {
            quantity: q.into(),
            experiment: ex,
            paper_simulation: pa,
            run,
            target: format!(
                "within {:.0} % of the experiment ({:.1} to {:.1})",
                100.0 * tol,
                ex * (1.0 - tol),
                ex * (1.0 + tol)
            ),
            pass: Some((run - ex).abs() <= tol * ex),
        }
    };
    let angle = |q: &str, ex: f64, pa: f64, run: f64| Verdict {
        quantity: q.into(),
        experiment: ex,
        paper_simulation: pa,
        run,
        target: format!(
            "within {} deg of the experiment",
            paper::ANGLE_TOLERANCE_DEG
        ),
        pass: Some((run - ex).abs() <= paper::ANGLE_TOLERANCE_DEG),
    };
    let reported = |q: &str, ex: f64, pa: f64, run: f64, why: &str| Verdict {
        quantity: q.into(),
        experiment: ex,
        paper_simulation: pa,
        run,
        target: why.into(),
        pass: None,
    };
    let verdicts = vec![
        length("L (cm)", e.l_cm, p.l_cm, dep.l_cm),
        length("R (cm)", e.r_cm, p.r_cm, dep.r_cm),
        length("W (cm)", e.w_cm, p.w_cm, dep.w_cm),
        reported("H (cm)", e.h_cm, p.h_cm, dep.h_cm, "reported only"),
        reported(
            "X_CM (cm)",
            paper::X_CM_CM.0,
            paper::X_CM_CM.1,
            dep.x_cm_cm,
            "reported only (paper's values read off a figure)",
        ),
        angle("phi_CM (deg)", e.phi_cm_deg, p.phi_cm_deg, dep.phi_cm_deg),
        angle("phi_ap (deg)", e.phi_ap_deg, p.phi_ap_deg, dep.phi_ap_deg),
    ];
    let targets_met = verdicts.iter().all(|v| v.pass != Some(false));

    // The document.
    let scenario = summary
        .as_ref()
        .and_then(|s| s.get("scenario"))
        .and_then(|v| v.as_str())
        .unwrap_or("(unnamed run)")
        .to_string();
    let mut doc = vec![
        Block::Heading(1, format!("Report: {scenario}")),
        Block::Para(format!(
            "Run folder {}. Deposit measured on the frame at t = {:.3} s against the frame at \
             t = {:.3} s; {} frames in all. {}",
            run_dir.display(),
            last.time,
            first.time,
            frames.len(),
            if first.time.abs() > 5e-4 {
                "WARNING: the first frame is not at t = 0, so the initial centre of mass is \
                 that of a later state."
            } else {
                ""
            }
        )),
        Block::Heading(2, "Deposit (Table 2)".into()),
    ];
    let mut rows = Vec::new();
    for v in &verdicts {
        let d = v.run - v.experiment;
        let diff = if v.quantity.contains("deg") {
            signed(d, 2)
        } else {
            format!("{} ({:+.1} %)", signed(d, 1), 100.0 * d / v.experiment)
        };
        rows.push(vec![
            v.quantity.clone(),
            f1(v.experiment),
            f1(v.paper_simulation),
            if v.quantity.contains("deg") {
                format!("{:.2}", v.run)
            } else {
                f1(v.run)
            },
            diff,
            v.target.clone(),
            match v.pass {
                Some(true) => "pass".into(),
                Some(false) => "MISS".into(),
                None => "-".into(),
            },
        ]);
    }
    doc.push(Block::Table(
        [
            "quantity",
            "experiment",
            "paper's simulation",
            "this run",
            "this run - experiment",
            "target",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    doc.push(Block::Para(format!(
        "{} target(s) of {} met. Deposit: {} (link distance {} m); {} bricks kept, {} excluded. \
         Extents from the bricks' rounded outlines: tail at X = {:.3} m, tip at X = {:.3} m, Z \
         from {:.3} to {:.3} m. H is the largest height of a brick's top above the ground under \
         its centre. phi_ap from the top point ({:.3}, {:.3}) m: {}. Centre of mass of the \
         deposit's bricks from ({:.3}, {:.3}, {:.3}) to ({:.3}, {:.3}, {:.3}) m.",
        verdicts.iter().filter(|v| v.pass == Some(true)).count(),
        verdicts.iter().filter(|v| v.pass.is_some()).count(),
        opts.criterion.describe(),
        opts.criterion.link_m,
        dep.bricks_kept,
        dep.bricks_excluded,
        dep.tail_x_m,
        dep.tip_x_m,
        dep.z_min_m,
        dep.z_max_m,
        dep.top_point_m[0],
        dep.top_point_m[1],
        opts.top_point_source,
        dep.centre_of_mass_initial_m[0],
        dep.centre_of_mass_initial_m[1],
        dep.centre_of_mass_initial_m[2],
        dep.centre_of_mass_final_m[0],
        dep.centre_of_mass_final_m[1],
        dep.centre_of_mass_final_m[2],
    )));
    doc.push(Block::Para(
        "Sensitivity to the deposit criterion's link distance:".into(),
    ));
    doc.push(Block::Table(
        [
            "link (m)",
            "kept",
            "excluded",
            "L (cm)",
            "R (cm)",
            "W (cm)",
            "H (cm)",
            "phi_ap (deg)",
        ]
        .map(String::from)
        .to_vec(),
        sensitivity
            .iter()
            .map(|(l, d)| {
                vec![
                    format!("{l:.3}"),
                    d.bricks_kept.to_string(),
                    d.bricks_excluded.to_string(),
                    f1(d.l_cm),
                    f1(d.r_cm),
                    f1(d.w_cm),
                    f1(d.h_cm),
                    format!("{:.2}", d.phi_ap_deg),
                ]
            })
            .collect(),
    ));

    // Energy.
    doc.push(Block::Heading(2, "Energy".into()));
    let mut shares = None;
    let mut balance = None;
    let mut motion_end = None;
    match &energy {
        Some(en) => {
            let k = en.len() - 1;
            shares = en.shares_percent();
            let names = [
                "brick-support friction",
                "brick-brick friction",
                "brick-brick normal",
                "brick-support normal",
            ];
            let total = en.dissipated_total(k);
            let rows: Vec<Vec<String>> = (0..4)
                .map(|d| {
                    let run = shares.map_or(f64::NAN, |s| s[d]);
                    vec![
                        names[d].to_string(),
                        f1(paper::DISSIPATION_PERCENT[d]),
                        f1(run),
                        signed(run - paper::DISSIPATION_PERCENT[d], 1),
                        format!("{:.4}", en.dissipated[d][k]),
                    ]
                })
                .collect();
            let mut rows = rows;
            if let Some(r) = en.rolling.get(k) {
                // Rolling resistance is not one of the paper's kinds.
                let run = if total > 0.0 {
                    100.0 * r / total
                } else {
                    f64::NAN
                };
                rows.push(vec![
                    "rolling resistance".into(),
                    "-".into(),
                    f1(run),
                    "-".into(),
                    format!("{r:.4}"),
                ]);
            }
            doc.push(Block::Para(format!(
                "Shares of the total dissipated energy at t = {:.3} s ({total:.4} J in all; the \
                 paper's event dissipated about {} J). Pairs read from energy.csv: {}.",
                en.time[k],
                paper::DISSIPATED_TOTAL_J,
                en.pairs
                    .iter()
                    .map(|(p, bb)| format!(
                        "{p} as {}",
                        if *bb { "brick-brick" } else { "brick-support" }
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
            doc.push(Block::Table(
                [
                    "kind",
                    "paper (%)",
                    "this run (%)",
                    "difference (points)",
                    "this run (J)",
                ]
                .map(String::from)
                .to_vec(),
                rows,
            ));
            let released = en.released();
            let worst = en.worst_balance_error();
            balance = (released > 0.0).then(|| worst / released);
            motion_end = en.motion_end(0.01);
            let (tp, kp) = en.kinetic_peak();
            doc.push(Block::List(vec![
                format!(
                    "Energy balance: largest |potential + kinetic + stored + dissipated - \
                     initial| = {worst:.3e} J, {} of the {released:.4} J released by the fall{}.",
                    balance.map_or("n/a".into(), |b| format!("{:.2e}", b)),
                    summary
                        .as_ref()
                        .and_then(|s| s.get("energy_balance_error"))
                        .and_then(|v| v.as_f64())
                        .map_or(String::new(), |b| format!(
                            " (summary.json, every output time: {b:.2e})"
                        ))
                ),
                format!(
                    "Kinetic energy peaks at t = {tp:.3} s ({kp:.4} J); the paper's flow on the \
                     slope lasts until about {} s.",
                    paper::FLOW_ON_SLOPE_UNTIL_S
                ),
                format!(
                    "Motion end (kinetic energy below 1 % of its peak): {}; the paper: {} s.",
                    en.motion_end(0.01)
                        .map_or("not reached in this run".into(), |t| format!(
                            "t = {t:.3} s"
                        )),
                    paper::MOTION_ENDS_S
                ),
            ]));
            if let Some(sl) = &slices {
                let t = talus_obs_slices::totals(sl);
                let ledger: f64 = (0..4).map(|d| en.dissipated[d][k]).sum();
                let sum: f64 = t.iter().sum();
                doc.push(Block::Para(format!(
                    "Cross-check: the slices hold {sum:.4} J against {ledger:.4} J in the \
                     ledger ({:+.2} %); the difference is the elastic energy stored in \
                     contacts with a support at the moment it is removed, booked by the ledger \
                     but not at a contact point, and any dissipation after the last sample.",
                    if ledger > 0.0 {
                        100.0 * (sum - ledger) / ledger
                    } else {
                        0.0
                    }
                )));
            }
        }
        None => doc.push(Block::Para(
            "No energy.csv in the run folder (add the `energy` observer).".into(),
        )),
    }

    // Front.
    let mut front_at_hinge = None;
    doc.push(Block::Heading(2, "Front".into()));
    match &front {
        Some(f) => {
            let smooth = figures::smoothed_front_velocity(f, opts.front_window_s);
            front_at_hinge = smooth.iter().find(|p| p.1 >= 0.0).map(|p| p.2);
            let mut items = Vec::new();
            for x in [0.0, 0.2, 0.4, 0.6, 0.8] {
                let at = smooth.iter().find(|p| p.1 >= x);
                items.push(match at {
                    Some(p) => format!("front at X = {x:.1} m: t = {:.3} s, {:.2} m/s", p.0, p.2),
                    None => format!("front at X = {x:.1} m: not reached"),
                });
            }
            let reach = f.iter().map(|s| s.x).fold(f64::NEG_INFINITY, f64::max);
            items.push(format!("farthest front position: X = {reach:.3} m"));
            doc.push(Block::Para(format!(
                "Front criterion: see docs/measurements.md (observer `front`); velocity by least \
                 squares over {} s. The paper: {}.",
                opts.front_window_s,
                paper::FRONT_SHAPE
            )));
            doc.push(Block::List(items));
        }
        None => doc.push(Block::Para(
            "No front.csv in the run folder (add the `front` observer).".into(),
        )),
    }
    if slices.is_none() {
        doc.push(Block::Para(
            "No slices.csv in the run folder (add the `slices` observer): no Figure 9.".into(),
        ));
    }

    // Figures.
    doc.push(Block::Heading(2, "Figures".into()));
    for (name, caption) in &figures {
        doc.push(Block::Image(name.clone(), caption.clone()));
    }

    // The 3D replay (crate talus-view), written beside the report when this talus has the
    // viewer's script.
    doc.push(Block::Heading(2, "Replay in 3D".into()));
    let replay = run_dir.join(talus_view::PAGE_FILE);
    match talus_view::write(run_dir, &replay) {
        Ok(p) => {
            files.push(replay);
            doc.push(Block::Link(
                talus_view::PAGE_FILE.into(),
                format!(
                    "Replay of the run in 3D ({} bricks, {} frames, {:.1} MB; self-contained, \
                     opens in a browser without network; docs/viewer.md)",
                    p.bricks,
                    p.frames,
                    p.html.len() as f64 / 1e6
                ),
            ));
        }
        Err(e) => doc.push(Block::Para(format!("No 3D replay page: {e}."))),
    }

    // Assumptions.
    doc.push(Block::Heading(2, "Assumptions".into()));
    match std::fs::read_to_string(run_dir.join("assumptions.md")) {
        Ok(text) => doc.push(Block::Verbatim(text)),
        Err(_) => doc.push(Block::Para("No assumptions.md in the run folder.".into())),
    }
    doc.push(Block::Para(format!(
        "Measurement choices of this report: {}; outlines from cells of {} m closed by one \
         cell; thickness profile in |Z| < {} m; ground Y = -X tan({} deg) for X < 0, Y = 0 \
         beyond.",
        opts.criterion.describe(),
        opts.cell_m,
        opts.axis_strip_m / 2.0,
        opts.slope_deg
    )));

    // Cost.
    doc.push(Block::Heading(2, "Cost".into()));
    match &summary {
        Some(s) => {
            let num = |k: &str| s.get(k).and_then(|v| v.as_f64());
            let bodies = num("bodies").or_else(|| num("bricks"));
            let (steps, wall) = (num("steps"), num("wall_s"));
            let rate = match (bodies, steps, wall) {
                (Some(b), Some(n), Some(w)) if w > 0.0 => format!("{:.3e}", b * n / w),
                _ => "n/a".into(),
            };
            let show = |v: Option<f64>| v.map_or("n/a".into(), |x| format!("{x}"));
            doc.push(Block::Table(
                [
                    "bodies",
                    "dt (s)",
                    "steps",
                    "wall (s)",
                    "threads",
                    "body-steps/s",
                ]
                .map(String::from)
                .to_vec(),
                vec![vec![
                    show(bodies),
                    show(num("dt")),
                    show(steps),
                    wall.map_or("n/a".into(), |w| format!("{w:.1}")),
                    show(num("threads")),
                    rate,
                ]],
            ));
        }
        None => doc.push(Block::Para("No summary.json in the run folder.".into())),
    }

    put("report.md", document::markdown(&doc).as_bytes(), &mut files)?;
    let html = document::html(&format!("Report: {scenario}"), &doc, run_dir)?;
    put("report.html", html.as_bytes(), &mut files)?;

    Ok(ReportSummary {
        deposit: dep,
        criterion: opts.criterion,
        verdicts,
        targets_met,
        dissipation_percent: shares,
        balance_error_fraction: balance,
        front_speed_at_hinge_m_s: front_at_hinge,
        motion_end_s: motion_end,
        first_frame_s: first.time,
        last_frame_s: last.time,
        files,
    })
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// Indices of the frames (at `times`, increasing, s) nearest each multiple of `interval` (s)
/// from the first frame's time, and of the last frame; every frame if `interval` is not
/// positive.
fn pick_frames(times: &[f64], interval: f64) -> Vec<usize> {
    let n = times.len();
    if !(interval > 0.0) || n == 0 {
        return (0..n).collect();
    }
    let (t0, t1) = (times[0], times[n - 1]);
    let mut v = Vec::new();
    let mut k = 0;
    while t0 + k as f64 * interval <= t1 + 0.5 * interval {
        let target = t0 + k as f64 * interval;
        let best = (0..n)
            .min_by(|&a, &b| {
                (times[a] - target)
                    .abs()
                    .total_cmp(&(times[b] - target).abs())
            })
            .unwrap_or(0);
        if (times[best] - target).abs() <= 0.5 * interval && v.last() != Some(&best) {
            v.push(best);
        }
        k += 1;
    }
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

#[cfg(test)]
mod deposit_weights;
#[cfg(test)]
mod tests;
