//! The comparison with the paper's Table 2, quantity by quantity, and the sensitivity of the
//! deposit to the criterion's link distance.

use crate::deposit::{self, Brick, Deposit, DepositCriterion};
use crate::{paper, ReportOptions, Verdict};

/// The deposit measured again for link distances (m) of 0.036, 0.05, 0.07 and the criterion's
/// own, each with the deposit it gives (those that cannot be measured left out).
pub(crate) fn sensitivity(
    initial: &[Brick],
    fin: &[Brick],
    opts: &ReportOptions,
) -> Vec<(f64, Deposit)> {
    let mut sensitivity = Vec::new();
    let mut links = vec![0.036, 0.05, 0.07, opts.criterion.link_m];
    links.sort_by(f64::total_cmp);
    links.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    for link in links {
        let c = DepositCriterion {
            link_m: link,
            ..opts.criterion
        };
        let k = deposit::select_bodies(fin, &c);
        if let Ok(d) = deposit::measure(initial, fin, &k, opts.top_point, opts.slope_deg) {
            sensitivity.push((link, d));
        }
    }
    sensitivity
}

/// The verdicts of `dep` against Table 2: lengths (cm) within the paper's tolerance of the
/// experiment, angles (deg) within its tolerance in degrees, H and X_CM reported only.
pub(crate) fn table2(dep: &Deposit) -> Vec<Verdict> {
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
    vec![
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
    ]
}
