//! Bar charts over categories: grouped (side by side) and stacked.

use crate::canvas::Canvas;
use crate::chart::{self, Entry, Frame, Spec, Swatch, XTicks};
use crate::color::{self, FRAME};
use crate::{range, Axes, FIGURE_SIZE};
use std::io;

/// Share of each category's width taken by its bars.
const CLUSTER: f64 = 0.8;

/// A chart of one value per category in each of `series` (`what` names a series in errors),
/// on the y range of the axes or else `auto_y`, with a legend of the named series, the bars
/// drawn by `draw` and the zero line over them.
fn category_chart(
    axes: &Axes,
    categories: &[String],
    series: &[(String, Vec<f64>)],
    what: &str,
    auto_y: impl FnOnce() -> (f64, f64),
    draw: impl Fn(&mut Canvas, &Frame),
) -> io::Result<Canvas> {
    for (name, values) in series {
        if values.len() != categories.len() {
            return Err(range::invalid(format!(
                "{what} {name:?} has {} values for {} categories",
                values.len(),
                categories.len()
            )));
        }
    }
    let y = match range::given(axes.y_range, "y_range")? {
        Some(r) => r,
        None => auto_y(),
    };
    let entries: Vec<Entry> = series
        .iter()
        .enumerate()
        .filter(|(_, g)| !g.0.is_empty())
        .map(|(j, g)| Entry {
            label: g.0.clone(),
            color: color::series(j),
            swatch: Swatch::Fill(1.0),
        })
        .collect();
    let spec = Spec {
        width: FIGURE_SIZE.0 as usize,
        height: FIGURE_SIZE.1 as usize,
        axes,
        x: (0.0, categories.len().max(1) as f64),
        y,
        right: 0.0,
        x_ticks: XTicks::Categories(categories),
        y_names: None,
    };
    Ok(chart::with_legend(spec, &entries, |c, f| {
        draw(c, f);
        f.draw_hline(c, 0.0, FRAME);
    }))
}

/// Renders [`crate::bars`].
pub(crate) fn bars(
    axes: &Axes,
    categories: &[String],
    groups: &[(String, Vec<f64>)],
) -> io::Result<Canvas> {
    let m = groups.len();
    let auto_y = || {
        let all = groups.iter().flat_map(|g| g.1.iter().copied()).chain([0.0]);
        let (lo, hi) = range::widen(range::span(all));
        range::pad(
            (lo, hi),
            if lo < 0.0 { 0.05 } else { 0.0 },
            if hi > 0.0 { 0.05 } else { 0.0 },
        )
    };
    category_chart(axes, categories, groups, "bar group", auto_y, |c, f| {
        let p = f.plot;
        let (px0, py0, px1, py1) = (
            p.x0 as i64 + 1,
            p.y0 as i64 + 1,
            p.x1 as i64 - 1,
            p.y1 as i64 - 1,
        );
        let (ylo, yhi) = (f.y.lo, f.y.hi);
        let base = f.y.map(0.0f64.clamp(ylo, yhi)).round() as i64;
        let bar_w = CLUSTER / m.max(1) as f64;
        for (j, (_, values)) in groups.iter().enumerate() {
            let col = color::series(j);
            for (i, &v) in values.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let left = i as f64 + (1.0 - CLUSTER) / 2.0 + j as f64 * bar_w;
                let l = f.x.map(left).round() as i64;
                let mut r = f.x.map(left + bar_w).round() as i64;
                // A one-pixel gap between neighbouring bars of a category, where there is room.
                if m > 1 && r - l >= 5 {
                    r -= 1;
                }
                let r = r.max(l + 1);
                let top = f.y.map(v.clamp(ylo, yhi)).round() as i64;
                let (t, b) = (top.min(base), top.max(base));
                let (l, r) = (l.max(px0), r.min(px1));
                let (t, b) = (t.max(py0), b.min(py1));
                c.fill_rect_px(l, t, r, b, col, 1.0);
            }
        }
    })
}

/// Renders [`crate::stacked_bars`].
pub(crate) fn stacked_bars(
    axes: &Axes,
    categories: &[String],
    layers: &[(String, Vec<f64>)],
) -> io::Result<Canvas> {
    let n = categories.len();
    // Negative or missing values are left out of a stack.
    let kept = |v: f64| v.is_finite() && v > 0.0;
    let total = |i: usize| -> f64 { layers.iter().map(|l| l.1[i]).filter(|&v| kept(v)).sum() };
    let auto_y = || {
        range::pad(
            range::widen(range::span((0..n).map(total).chain([0.0]))),
            0.0,
            0.05,
        )
    };
    category_chart(axes, categories, layers, "bar layer", auto_y, |c, f| {
        let p = f.plot;
        for i in 0..n {
            let l = f.x.map(i as f64 + (1.0 - CLUSTER) / 2.0).round() as i64;
            let r = f.x.map(i as f64 + (1.0 + CLUSTER) / 2.0).round() as i64;
            let mut below = 0.0f64;
            // Layers from the bottom up.
            for (j, (_, values)) in layers.iter().enumerate() {
                let v = values[i];
                if !kept(v) {
                    continue;
                }
                let lo = f.y.map(below.clamp(f.y.lo, f.y.hi)).round() as i64;
                let hi = f.y.map((below + v).clamp(f.y.lo, f.y.hi)).round() as i64;
                let (t, b) = (hi.max(p.y0 as i64 + 1), lo.min(p.y1 as i64 - 1));
                c.fill_rect_px(l, t, r, b, color::series(j), 1.0);
                below += v;
            }
        }
    })
}
