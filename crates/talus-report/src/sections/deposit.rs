//! The opening of the report and its deposit section: Table 2 of the run against the
//! experiment and the paper's simulation, how the deposit was measured, and its sensitivity to
//! the criterion's link distance.

use crate::deposit::Deposit;
use crate::document::Block;
use crate::frames::RunFrames;
use crate::{f1, signed, ReportOptions, Verdict};
use std::path::Path;

/// The title, the frames the deposit is measured on (with a warning if the first is not at
/// t = 0), and the heading of the deposit section.
pub(crate) fn opening(scenario: &str, run_dir: &Path, frames: &RunFrames) -> Vec<Block> {
    let (first, last) = (frames.first(), frames.last());
    vec![
        Block::Heading(1, format!("Report: {scenario}")),
        Block::Para(format!(
            "Run folder {}. Deposit measured on the frame at t = {:.3} s against the frame at \
             t = {:.3} s; {} frames in all. {}",
            run_dir.display(),
            last.time,
            first.time,
            frames.list.len(),
            if first.time.abs() > 5e-4 {
                "WARNING: the first frame is not at t = 0, so the initial centre of mass is \
                 that of a later state."
            } else {
                ""
            }
        )),
        Block::Heading(2, "Deposit (Table 2)".into()),
    ]
}

/// Table 2 of the run with the verdicts, the measurement's details, and the deposit measured
/// for each link distance of `sensitivity` (m).
pub(crate) fn table2(
    doc: &mut Vec<Block>,
    verdicts: &[Verdict],
    dep: &Deposit,
    opts: &ReportOptions,
    sensitivity: &[(f64, Deposit)],
) {
    let mut rows = Vec::new();
    for v in verdicts {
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
}
