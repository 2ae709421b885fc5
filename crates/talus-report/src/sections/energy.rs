//! The energy section of the report: the shares of the dissipation by kind against the
//! paper's, the energy balance, the kinetic peak and the end of motion, and the cross-check of
//! the slices against the ledger.

use crate::document::Block;
use crate::energy::EnergyTable;
use crate::{f1, paper, signed};
use talus_obs_slices::Slice;

/// What the energy section measured, for the summary.
#[derive(Default)]
pub(crate) struct EnergyFindings {
    /// Shares of the total dissipation (%), by kind, as [`crate::ReportSummary`] orders them.
    pub(crate) shares: Option<[f64; 4]>,
    /// Largest |energy balance error| as a fraction of the energy released by the fall.
    pub(crate) balance: Option<f64>,
    /// End of motion (s): the kinetic energy below 1 % of its peak.
    pub(crate) motion_end: Option<f64>,
}

/// Writes the energy section from `energy.csv` (with `slices.csv` for the cross-check and the
/// balance error of `summary.json` where they are), or says it is missing.
pub(crate) fn section(
    doc: &mut Vec<Block>,
    energy: Option<&EnergyTable>,
    slices: Option<&[Slice]>,
    summary: Option<&serde_json::Value>,
) -> EnergyFindings {
    doc.push(Block::Heading(2, "Energy".into()));
    let Some(en) = energy else {
        doc.push(Block::Para(
            "No energy.csv in the run folder (add the `energy` observer).".into(),
        ));
        return EnergyFindings::default();
    };
    let k = en.len() - 1;
    let shares = en.shares_percent();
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
    let balance = (released > 0.0).then(|| worst / released);
    let motion_end = en.motion_end(0.01);
    let (tp, kp) = en.kinetic_peak();
    doc.push(Block::List(vec![
        format!(
            "Energy balance: largest |potential + kinetic + stored + dissipated - \
             initial| = {worst:.3e} J, {} of the {released:.4} J released by the fall{}.",
            balance.map_or("n/a".into(), |b| format!("{:.2e}", b)),
            summary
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
            motion_end.map_or("not reached in this run".into(), |t| format!(
                "t = {t:.3} s"
            )),
            paper::MOTION_ENDS_S
        ),
    ]));
    if let Some(sl) = slices {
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
    EnergyFindings {
        shares,
        balance,
        motion_end,
    }
}
