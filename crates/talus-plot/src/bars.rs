//! Grouped bar charts.

use crate::canvas::Canvas;
use crate::chart::{self, Entry, Spec, Swatch, XTicks};
use crate::color::{self, FRAME};
use crate::{range, Axes, FIGURE_SIZE};
use std::io;

/// Share of each category's width taken by its bars.
const CLUSTER: f64 = 0.8;

/// Renders [`crate::bars`].
pub(crate) fn bars(
    axes: &Axes,
    categories: &[String],
    groups: &[(String, Vec<f64>)],
) -> io::Result<Canvas> {
    for (name, values) in groups {
        if values.len() != categories.len() {
            return Err(range::invalid(format!(
                "bar group {name:?} has {} values for {} categories",
                values.len(),
                categories.len()
            )));
        }
    }
    let n = categories.len();
    let m = groups.len();
    let y = match range::given(axes.y_range, "y_range")? {
        Some(r) => r,
        None => {
            let all = groups.iter().flat_map(|g| g.1.iter().copied()).chain([0.0]);
            let (lo, hi) = range::widen(range::span(all));
            range::pad(
                (lo, hi),
                if lo < 0.0 { 0.05 } else { 0.0 },
                if hi > 0.0 { 0.05 } else { 0.0 },
            )
        }
    };
    let entries: Vec<Entry> = groups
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
        x: (0.0, n.max(1) as f64),
        y,
        right: 0.0,
        x_ticks: XTicks::Categories(categories),
        y_names: None,
    };
    Ok(chart::with_legend(spec, &entries, |c, f| {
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
        f.draw_hline(c, 0.0, FRAME);
    }))
}
