//! Tornado charts (effects of variants as horizontal bars with error bars), and figures of
//! several line charts one above the other.

use crate::canvas::Canvas;
use crate::chart::{self, Entry, Spec, Swatch, XTicks};
use crate::color::{self, FRAME, INK};
use crate::{range, xy, Axes, Series, FIGURE_SIZE};
use std::io;

/// Share of each row's height taken by its bars.
const CLUSTER: f64 = 0.8;

/// Renders [`crate::tornado`].
pub(crate) fn tornado(
    axes: &Axes,
    rows: &[String],
    groups: &[(String, Vec<(f64, f64)>)],
) -> io::Result<Canvas> {
    for (name, values) in groups {
        if values.len() != rows.len() {
            return Err(range::invalid(format!(
                "tornado group {name:?} has {} values for {} rows",
                values.len(),
                rows.len()
            )));
        }
    }
    let (n, m) = (rows.len(), groups.len());
    let x = match range::given(axes.x_range, "x_range")? {
        Some(r) => r,
        None => {
            let ends = groups.iter().flat_map(|g| {
                g.1.iter()
                    .filter(|(v, _)| v.is_finite())
                    .flat_map(|&(v, e)| {
                        let e = if e.is_finite() { e.abs() } else { 0.0 };
                        [v - e, v + e]
                    })
            });
            range::pad(range::widen(range::span(ends.chain([0.0]))), 0.05, 0.05)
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
        // Room for every row: at least 30 pixels each.
        height: (FIGURE_SIZE.1 as usize).max(160 + 30 * n),
        axes,
        x,
        y: (0.0, n.max(1) as f64),
        right: 0.0,
        x_ticks: XTicks::Numbers,
        y_names: Some(rows),
    };
    Ok(chart::with_legend(spec, &entries, |c, f| {
        let p = f.plot;
        let bar_h = CLUSTER / m.max(1) as f64;
        let zero = f.x.map(0.0f64.clamp(f.x.lo, f.x.hi)).round() as i64;
        for (j, (_, values)) in groups.iter().enumerate() {
            let col = color::series(j);
            for (i, &(v, e)) in values.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                // Row i from the top: its band is [n - i - 1, n - i] in y.
                let top = (n - i) as f64 - (1.0 - CLUSTER) / 2.0 - j as f64 * bar_h;
                let (t, b) = (f.y.map(top), f.y.map(top - bar_h));
                let (t, b) = (
                    t.round() as i64,
                    (b.round() as i64 - 1).max(t.round() as i64 + 1),
                );
                let end = f.x.map(v.clamp(f.x.lo, f.x.hi)).round() as i64;
                let (l, r) = (
                    end.min(zero).max(p.x0 as i64 + 1),
                    end.max(zero).min(p.x1 as i64 - 1),
                );
                c.fill_rect_px(l, t, r.max(l + 1), b, col, 0.85);
                if e.is_finite() && e > 0.0 {
                    // The error bar: a line across v - e .. v + e with end ticks, mid-bar.
                    let mid = (t + b) / 2;
                    let lo = f.x.map((v - e).clamp(f.x.lo, f.x.hi)).round() as i64;
                    let hi = f.x.map((v + e).clamp(f.x.lo, f.x.hi)).round() as i64;
                    c.fill_rect_px(lo, mid - 1, hi + 1, mid + 1, INK, 1.0);
                    let half = ((b - t) / 3).max(2);
                    for x in [lo, hi] {
                        c.fill_rect_px(x - 1, mid - half, x + 1, mid + half, INK, 1.0);
                    }
                }
            }
        }
        // The zero line.
        c.fill_rect_px(zero, p.y0 as i64, zero + 1, p.y1 as i64, FRAME, 1.0);
    }))
}

/// Renders [`crate::lines_panels`]: each panel a line chart of the full width, one above the
/// other.
pub(crate) fn panels(panels: &[(Axes, Vec<Series>)]) -> io::Result<Canvas> {
    let drawn: Vec<Canvas> = panels
        .iter()
        .map(|(axes, series)| xy::lines(axes, series))
        .collect::<io::Result<_>>()?;
    let width = drawn
        .iter()
        .map(|c| c.width)
        .max()
        .unwrap_or(FIGURE_SIZE.0 as usize);
    let height: usize = drawn.iter().map(|c| c.height).sum::<usize>().max(1);
    let mut out = Canvas::new(width, height);
    let mut top = 0;
    for c in &drawn {
        for y in 0..c.height {
            for x in 0..c.width {
                out.blend(x as i64, (top + y) as i64, c.get(x, y), 1.0);
            }
        }
        top += c.height;
    }
    Ok(out)
}
