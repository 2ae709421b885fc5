//! The sections of the report document, in their order: the opening and the deposit
//! ([`deposit`]), the energy ([`energy`]), the front, the figures, the 3D replay, the
//! assumptions and the cost of the run.

pub(crate) mod deposit;
pub(crate) mod energy;

use crate::document::Block;
use crate::output::Output;
use crate::{figures, paper, ReportOptions};
use talus_obs_front::FrontSample;

/// The front section from `front.csv`, or says it is missing; with `slices.csv` missing, says
/// so too. Returns the front velocity (m/s) where it passes the hinge (X = 0).
pub(crate) fn front(
    doc: &mut Vec<Block>,
    front: Option<&[FrontSample]>,
    has_slices: bool,
    opts: &ReportOptions,
) -> Option<f64> {
    let mut front_at_hinge = None;
    doc.push(Block::Heading(2, "Front".into()));
    match front {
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
    if !has_slices {
        doc.push(Block::Para(
            "No slices.csv in the run folder (add the `slices` observer): no Figure 9.".into(),
        ));
    }
    front_at_hinge
}

/// The figures drawn so far, each with its caption.
pub(crate) fn figures(doc: &mut Vec<Block>, out: &Output) {
    doc.push(Block::Heading(2, "Figures".into()));
    for (name, caption) in &out.figures {
        doc.push(Block::Image(name.clone(), caption.clone()));
    }
}

/// The 3D replay (crate talus-view), written beside the report when this talus has the
/// viewer's script, and a link to it; or why there is none.
pub(crate) fn replay(doc: &mut Vec<Block>, out: &mut Output) {
    doc.push(Block::Heading(2, "Replay in 3D".into()));
    let replay = out.dir.join(talus_view::PAGE_FILE);
    match talus_view::write(out.dir, &replay) {
        Ok(p) => {
            out.files.push(replay);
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
}

/// The run's `assumptions.md`, verbatim, and the report's own measurement choices.
pub(crate) fn assumptions(doc: &mut Vec<Block>, out: &Output, opts: &ReportOptions) {
    doc.push(Block::Heading(2, "Assumptions".into()));
    match std::fs::read_to_string(out.dir.join("assumptions.md")) {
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
}

/// The run's cost from `summary.json`: bodies, time step (s), steps, wall time (s), threads and
/// body-steps per second; or says it is missing.
pub(crate) fn cost(doc: &mut Vec<Block>, summary: Option<&serde_json::Value>) {
    doc.push(Block::Heading(2, "Cost".into()));
    match summary {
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
}
