//! The report's figures, drawn with talus-plot: snapshots of the flow (the paper's Figure 5),
//! deposit contours (6a), front velocity (6b), energy repartition (8), dissipation by slice (9).

use crate::deposit::{ground, Brick};
use crate::energy::EnergyTable;
use crate::paper::{self, Table2};
use std::io;
use std::path::Path;
use talus_obs_front::FrontSample;
use talus_obs_slices::Slice;
use talus_plot::{Axes, ColorScale, Series, Style};

/// Which plane a snapshot shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// X-Y, seen from +Z (bricks nearer the viewer drawn last).
    Side,
    /// X-Z, seen from above (higher bricks drawn last), Z up the page.
    Plan,
}

impl View {
    fn axis(self) -> usize {
        match self {
            View::Side => 1,
            View::Plan => 2,
        }
    }
    fn depth(self) -> usize {
        match self {
            View::Side => 2,
            View::Plan => 1,
        }
    }
}

/// Convex hull (counter-clockwise, Andrew's monotone chain) of `points`.
pub fn convex_hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &q in &p {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &q in p.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The outline of a brick in a view: the convex hull of its projected core vertices (the 1 mm
/// rounding is left out).
pub fn brick_polygon(b: &Brick, view: View) -> Vec<(f64, f64)> {
    let a = view.axis();
    let pts: Vec<(f64, f64)> = b.core.iter().map(|v| (v[0], v[a])).collect();
    convex_hull(&pts)
}

/// Extent (lowest, highest) of the bricks of all `frames` along X and along the view's axis (m).
pub fn view_ranges(frames: &[&[Brick]], view: View) -> ((f64, f64), (f64, f64)) {
    let a = view.axis();
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for f in frames {
        for b in f.iter() {
            x = (x.0.min(b.min[0]), x.1.max(b.max[0]));
            y = (y.0.min(b.min[a]), y.1.max(b.max[a]));
        }
    }
    if !(x.1 > x.0) {
        x = (-1.0, 1.0);
    }
    if !(y.1 > y.0) {
        y = (-1.0, 1.0);
    }
    let pad = 0.03;
    ((x.0 - pad, x.1 + pad), (y.0 - pad, y.1 + pad))
}

/// A snapshot of the bricks in one view, coloured by speed on `[0, speed_max]` (m/s), with the
/// ground (side view) or the hinge line (plan view) in grey.
pub fn snapshot(
    path: &Path,
    title: &str,
    bricks: &[Brick],
    view: View,
    ranges: ((f64, f64), (f64, f64)),
    speed_max: f64,
    slope_deg: f64,
) -> io::Result<()> {
    let ((x0, x1), (y0, y1)) = ranges;
    let mut polys = Vec::with_capacity(bricks.len() + 2);
    let mut values = Vec::with_capacity(bricks.len() + 2);
    match view {
        View::Side => {
            let t = 0.01;
            if x0 < 0.0 {
                let g = ground(x0, slope_deg);
                polys.push(vec![(x0, g), (0.0, 0.0), (0.0, -t), (x0, g - t)]);
                values.push(f64::NAN);
            }
            if x1 > 0.0 {
                polys.push(vec![(0.0, 0.0), (x1, 0.0), (x1, -t), (0.0, -t)]);
                values.push(f64::NAN);
            }
        }
        View::Plan => {
            if x0 < 0.0 && x1 > 0.0 {
                polys.push(vec![(-0.002, y0), (0.002, y0), (0.002, y1), (-0.002, y1)]);
                values.push(f64::NAN);
            }
        }
    }
    let d = view.depth();
    let mut order: Vec<&Brick> = bricks.iter().collect();
    order.sort_by(|a, b| a.centre[d].total_cmp(&b.centre[d]));
    for b in order {
        polys.push(brick_polygon(b, view));
        values.push(b.speed());
    }
    let second = match view {
        View::Side => "Y (m)",
        View::Plan => "Z (m)",
    };
    let axes = Axes {
        title: title.to_string(),
        x_label: "X (m)".into(),
        y_label: second.into(),
        x_range: Some((x0, x1)),
        y_range: Some((y0, y1)),
    };
    let scale = ColorScale {
        label: "speed (m/s)".into(),
        log: false,
        range: Some((0.0, speed_max.max(1e-3))),
    };
    talus_plot::polygons_with(path, &axes, &polys, &values, &scale)
}

/// Closed polygons as one series' points, broken between polygons by a NaN point.
fn joined(loops: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    for l in loops {
        if !pts.is_empty() {
            pts.push((f64::NAN, f64::NAN));
        }
        pts.extend_from_slice(l);
    }
    pts
}

fn rectangle(x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<(f64, f64)> {
    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
}

fn extent_box(t: &Table2) -> Vec<(f64, f64)> {
    let (r, l, w) = (t.r_cm / 100.0, t.l_cm / 100.0, t.w_cm / 100.0);
    rectangle(r - l, r, -w / 2.0, w / 2.0)
}

/// Figure 6a, plan: the deposit's outline in (X, Z) against the extents L, R, W of Table 2.
pub fn contour_plan(path: &Path, outline: &[Vec<(f64, f64)>]) -> io::Result<()> {
    let boxes = [
        extent_box(&paper::EXPERIMENT),
        extent_box(&paper::PAPER_SIMULATION),
    ];
    let all = || outline.iter().flatten().chain(boxes.iter().flatten());
    let x = all()
        .map(|p| p.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |r, v| {
            (r.0.min(v), r.1.max(v))
        });
    let z = all()
        .map(|p| p.1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |r, v| {
            (r.0.min(v), r.1.max(v))
        });
    let series = vec![
        Series::new("this run: deposit outline", joined(outline), Style::Line),
        Series::new(
            "experiment: L, R, W (Table 2)",
            extent_box(&paper::EXPERIMENT),
            Style::Dashed,
        ),
        Series::new(
            "paper's simulation: L, R, W",
            extent_box(&paper::PAPER_SIMULATION),
            Style::Dashed,
        ),
    ];
    let axes = Axes {
        x_range: Some((x.0 - 0.05, x.1 + 0.05)),
        y_range: Some((z.0 - 0.05, z.1 + 0.05)),
        ..Axes::new("Deposit seen from above (Figure 6a)", "X (m)", "Z (m)")
    };
    talus_plot::lines(path, &axes, &series)
}

/// Figure 6a, side: the deposit's outline in (X, Y), its top along the axis, the ground, and
/// the box of Table 2's L, R and H for the experiment.
pub fn contour_side(
    path: &Path,
    outline: &[Vec<(f64, f64)>],
    profile: &[(f64, f64)],
    slope_deg: f64,
) -> io::Result<()> {
    let e = paper::EXPERIMENT;
    let (ex0, ex1) = ((e.r_cm - e.l_cm) / 100.0, e.r_cm / 100.0);
    let x_lo = outline.iter().flatten().map(|p| p.0).fold(ex0, f64::min) - 0.05;
    let x_hi = outline.iter().flatten().map(|p| p.0).fold(ex1, f64::max) + 0.05;
    let top: Vec<(f64, f64)> = profile
        .iter()
        .map(|&(x, t)| (x, ground(x, slope_deg) + t))
        .collect();
    let series = vec![
        Series::new("this run: side outline", joined(outline), Style::Line),
        Series::new("this run: top along the axis", top, Style::Points),
        Series::new(
            "ground",
            vec![(x_lo, ground(x_lo, slope_deg)), (0.0, 0.0), (x_hi, 0.0)],
            Style::Line,
        ),
        Series::new(
            "experiment: L, R, H (Table 2)",
            rectangle(ex0, ex1, 0.0, e.h_cm / 100.0),
            Style::Dashed,
        ),
    ];
    let axes = Axes {
        x_range: Some((x_lo, x_hi)),
        ..Axes::new("Deposit seen from the side (Figure 6a)", "X (m)", "Y (m)")
    };
    talus_plot::lines(path, &axes, &series)
}

/// Front velocity (m/s) at each sample from a least-squares line through the front positions
/// within `window / 2` of it (s), for samples that have at least three points in the window.
pub fn smoothed_front_velocity(front: &[FrontSample], window: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    for s in front {
        let pts: Vec<&FrontSample> = front
            .iter()
            .filter(|p| (p.time - s.time).abs() <= 0.5 * window && p.x.is_finite())
            .collect();
        if pts.len() < 3 {
            continue;
        }
        let n = pts.len() as f64;
        let tm = pts.iter().map(|p| p.time).sum::<f64>() / n;
        let xm = pts.iter().map(|p| p.x).sum::<f64>() / n;
        let stt: f64 = pts.iter().map(|p| (p.time - tm).powi(2)).sum();
        let stx: f64 = pts.iter().map(|p| (p.time - tm) * (p.x - xm)).sum();
        if stt > 0.0 {
            out.push((s.time, s.x, stx / stt));
        }
    }
    out
}

/// The samples of the front's advance: up to the first time it reaches its farthest position.
pub fn advance(front: &[FrontSample]) -> &[FrontSample] {
    let far = front
        .iter()
        .enumerate()
        .filter(|(_, s)| s.x.is_finite())
        .fold(None, |best: Option<(usize, f64)>, (k, s)| match best {
            Some((_, x)) if x >= s.x => best,
            _ => Some((k, s.x)),
        });
    match far {
        Some((k, _)) => &front[..=k],
        None => &front[..0],
    }
}

/// Figure 6b: front velocity against front position during the front's advance ([`advance`]),
/// on the horizontal board (all positions if the front never reached it).
pub fn front_velocity(path: &Path, front: &[FrontSample], window: f64) -> io::Result<()> {
    let adv = advance(front);
    let on_board = adv.iter().filter(|s| s.x >= 0.0).count() >= 2;
    let keep = |x: f64| !on_board || x >= 0.0;
    let raw: Vec<(f64, f64)> = adv
        .iter()
        .filter(|s| keep(s.x) && s.v.is_finite())
        .map(|s| (s.x, s.v))
        .collect();
    let end = adv.last().map_or(f64::NEG_INFINITY, |s| s.time);
    let smooth: Vec<(f64, f64)> = smoothed_front_velocity(front, window)
        .into_iter()
        .filter(|p| p.0 <= end && keep(p.1))
        .map(|p| (p.1, p.2))
        .collect();
    let series = vec![
        Series::new("this run: dX/dt between samples", raw, Style::Points),
        Series::new(
            format!("this run: least squares over {window} s"),
            smooth,
            Style::Line,
        ),
    ];
    let axes = Axes::new(
        "Front velocity on the horizontal board (Figure 6b)",
        "Front position X (m)",
        "Front velocity (m/s)",
    );
    talus_plot::lines(path, &axes, &series)
}

/// Figure 8: the energy repartition over time, in % of the energy released by the fall, stacked
/// from the bottom: the four dissipations, stored elastic, kinetic rotation, z, y, x, and the
/// potential energy above its lowest value.
pub fn energy_repartition(path: &Path, e: &EnergyTable) -> io::Result<()> {
    let released = e.released();
    let scale = if released > 0.0 {
        100.0 / released
    } else {
        1.0
    };
    let lowest = e.potential.iter().copied().fold(f64::INFINITY, f64::min);
    let ser = |label: &str, f: &dyn Fn(usize) -> f64| {
        Series::new(
            label,
            (0..e.len()).map(|k| (e.time[k], f(k) * scale)).collect(),
            Style::Line,
        )
    };
    let series = vec![
        ser("dissipated, brick-support friction", &|k| {
            e.dissipated[0][k]
        }),
        ser("dissipated, brick-brick friction", &|k| e.dissipated[1][k]),
        ser("dissipated, brick-brick normal", &|k| e.dissipated[2][k]),
        ser("dissipated, brick-support normal", &|k| e.dissipated[3][k]),
        ser("stored elastic", &|k| e.stored[k]),
        ser("kinetic, rotation", &|k| e.rotation[k]),
        ser("kinetic, z", &|k| e.kinetic[2][k]),
        ser("kinetic, y", &|k| e.kinetic[1][k]),
        ser("kinetic, x", &|k| e.kinetic[0][k]),
        ser("potential above its lowest", &|k| e.potential[k] - lowest),
    ];
    let axes = Axes::new(
        "Energy repartition (Figure 8)",
        "Time (s)",
        if released > 0.0 {
            "Share of the energy released (%)"
        } else {
            "Energy (J)"
        },
    );
    talus_plot::stacked(path, &axes, &series)
}

/// Figure 9: the energy dissipated in each slice along X, by kind (J).
pub fn slices(path: &Path, rows: &[Slice]) -> io::Result<()> {
    let inner: Vec<&Slice> = rows
        .iter()
        .filter(|r| r.x_min.is_finite() && r.x_max.is_finite())
        .collect();
    let width = inner.first().map_or(0.1, |r| r.x_max - r.x_min);
    let digits = if width >= 0.1 - 1e-9 { 1 } else { 2 };
    let categories: Vec<String> = inner
        .iter()
        .map(|r| {
            // An edge computed as -1.6 + 16 x 0.1 is -1e-16: label it 0.
            let x = if r.x_min.abs() < 1e-9 { 0.0 } else { r.x_min };
            format!("{x:.digits$}")
        })
        .collect();
    let names = [
        "brick-support friction",
        "brick-brick friction",
        "brick-brick normal",
        "brick-support normal",
    ];
    let groups: Vec<(String, Vec<f64>)> = names
        .iter()
        .enumerate()
        .map(|(k, n)| (n.to_string(), inner.iter().map(|r| r.energy[k]).collect()))
        .collect();
    let axes = Axes::new(
        "Dissipation by slice along X (Figure 9)",
        "Slice lower edge X (m)",
        "Energy dissipated (J)",
    );
    talus_plot::bars(path, &axes, &categories, &groups)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_an_inner_point_is_the_square() {
        let h = convex_hull(&[(0.0, 0.0), (1.0, 0.0), (0.5, 0.5), (1.0, 1.0), (0.0, 1.0)]);
        assert_eq!(h.len(), 4);
        let area: f64 = (0..4)
            .map(|k| {
                let (a, b) = (h[k], h[(k + 1) % 4]);
                a.0 * b.1 - a.1 * b.0
            })
            .sum::<f64>()
            / 2.0;
        assert!((area - 1.0).abs() < 1e-12, "counter-clockwise, area {area}");
    }

    #[test]
    fn smoothed_velocity_of_a_uniform_motion_is_exact() {
        let f: Vec<FrontSample> = (0..20)
            .map(|k| FrontSample {
                time: k as f64 * 0.01,
                x: 0.1 + 1.5 * k as f64 * 0.01,
                v: f64::NAN,
            })
            .collect();
        let s = smoothed_front_velocity(&f, 0.05);
        assert_eq!(s.len(), 20);
        assert!(s.iter().all(|p| (p.2 - 1.5).abs() < 1e-9));
    }
}
