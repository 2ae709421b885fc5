//! The figures of the report, drawn into the run folder: Figure 5 (snapshots from the side and
//! from above), 6a (the deposit's outlines), 6b (the front's velocity), 8 (the energy's
//! repartition) and 9 (the dissipation by slice).

use crate::deposit::Brick;
use crate::energy::EnergyTable;
use crate::frames::RunFrames;
use crate::output::Output;
use crate::{deposit_files::Outlines, figures, paper, ReportOptions};
use talus_obs_front::FrontSample;
use talus_obs_slices::Slice;

/// `s` with its first letter in capitals.
fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// Indices of the frames (at `times`, increasing, s) nearest each multiple of `interval` (s)
/// from the first frame's time, and of the last frame; every frame if `interval` is not
/// positive.
pub(crate) fn pick_frames(times: &[f64], interval: f64) -> Vec<usize> {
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

/// Figure 5: the frames picked every snapshot interval, from the side and from above, bricks
/// coloured by speed on one scale (m/s) and every view on the same ranges (m).
pub(crate) fn snapshots(
    out: &mut Output,
    frames: &RunFrames,
    opts: &ReportOptions,
) -> Result<(), String> {
    let times: Vec<f64> = frames.list.iter().map(|f| f.time).collect();
    let picks = pick_frames(&times, opts.snapshot_interval_s);
    let mut snaps = Vec::new();
    for &k in &picks {
        snaps.push((frames.list[k].time, frames.bricks(k)?));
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
            out.draw(
                &name,
                format!(
                    "{} view at t = {t:.3} s, bricks coloured by speed (0 to {speed_max:.2} m/s)",
                    capitalise(tag)
                ),
                &|p| figures::snapshot(p, &title, b, view, ranges, speed_max, opts.slope_deg),
            )?;
        }
    }
    Ok(())
}

/// Figure 6a: the deposit's outlines from above and from the side.
pub(crate) fn outlines(
    out: &mut Output,
    outlines: &Outlines,
    opts: &ReportOptions,
) -> Result<(), String> {
    out.draw(
        "fig6a-plan.png",
        "Deposit outline seen from above against the extents L, R, W of Table 2 (dashed)".into(),
        &|p| figures::contour_plan(p, &outlines.plan),
    )?;
    out.draw(
        "fig6a-side.png",
        format!(
            "Deposit outline seen from the side, its top along the axis (|Z| < {:.2} m), the \
             ground, and the experiment's L, R, H (dashed)",
            opts.axis_strip_m / 2.0
        ),
        &|p| figures::contour_side(p, &outlines.side, &outlines.profile, opts.slope_deg),
    )
}

/// Figure 6b: the front's velocity against its position (`front.csv`).
pub(crate) fn front(
    out: &mut Output,
    front: &[FrontSample],
    opts: &ReportOptions,
) -> Result<(), String> {
    out.draw(
        "fig6b-front.png",
        format!(
            "Front velocity against front position (front.csv); the paper: {}",
            paper::FRONT_SHAPE
        ),
        &|p| figures::front_velocity(p, front, opts.front_window_s),
    )
}

/// Figure 8: the energy's repartition over time (`energy.csv`).
pub(crate) fn energy(out: &mut Output, energy: &EnergyTable) -> Result<(), String> {
    out.draw(
        "fig8-energy.png",
        "Energy repartition over time, in % of the energy released by the fall (energy.csv)".into(),
        &|p| figures::energy_repartition(p, energy),
    )
}

/// Figure 9: the energy dissipated in each slice along X, by kind (`slices.csv`).
pub(crate) fn slices(out: &mut Output, slices: &[Slice]) -> Result<(), String> {
    out.draw(
        "fig9-slices.png",
        "Energy dissipated in each slice along X over the run, by kind (slices.csv)".into(),
        &|p| figures::slices(p, slices),
    )
}
