//! Line and point charts, and stacked area charts.

use crate::canvas::{disk, Canvas, P};
use crate::chart::{self, Entry, Frame, Spec, Swatch, XTicks};
use crate::color::{self, Rgb};
use crate::{range, Axes, Series, Style, FIGURE_SIZE};
use std::collections::HashSet;
use std::io;

/// Width of data lines, pixels.
pub(crate) const LINE_WIDTH: f64 = 2.0;
/// Radius of point markers, pixels.
pub(crate) const MARKER_RADIUS: f64 = 3.2;
/// Width of the upper edge of each layer of a stacked chart, pixels.
const EDGE_WIDTH: f64 = 1.6;
/// Opacity of the layers of a stacked chart.
const FILL_ALPHA: f32 = 0.78;

fn finite(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + '_ {
    points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
}

/// Renders [`crate::lines`].
pub(crate) fn lines(axes: &Axes, series: &[Series]) -> io::Result<Canvas> {
    let x = match range::given(axes.x_range, "x_range")? {
        Some(r) => r,
        None => range::widen(range::span(
            series.iter().flat_map(|s| finite(&s.points).map(|p| p.0)),
        )),
    };
    let y = match range::given(axes.y_range, "y_range")? {
        Some(r) => r,
        None => {
            // Fitted to what is visible over the x range.
            let visible = series.iter().flat_map(|s| {
                finite(&s.points)
                    .filter(|p| p.0 >= x.0 && p.0 <= x.1)
                    .map(|p| p.1)
            });
            range::pad(range::widen(range::span(visible)), 0.05, 0.05)
        }
    };
    let entries: Vec<Entry> = series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| Entry {
            label: s.label.clone(),
            color: color::series(i),
            swatch: Swatch::Line(s.style),
        })
        .collect();
    let spec = Spec {
        width: FIGURE_SIZE.0 as usize,
        height: FIGURE_SIZE.1 as usize,
        axes,
        x,
        y,
        right: 0.0,
        x_ticks: XTicks::Numbers,
        y_names: None,
    };
    Ok(chart::with_legend(spec, &entries, |c, f| {
        for (i, s) in series.iter().enumerate() {
            draw_series(c, f, &s.points, s.style, color::series(i), LINE_WIDTH);
        }
    }))
}

/// Pieces of a series between non-finite points, in pixel coordinates.
fn runs(frame: &Frame, points: &[(f64, f64)]) -> Vec<Vec<P>> {
    let mut out = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((frame.x.map(x), frame.y.map(y)));
        } else if !cur.is_empty() {
            out.push(decimate(&cur));
            cur.clear();
        }
    }
    if !cur.is_empty() {
        out.push(decimate(&cur));
    }
    out
}

/// Of each stretch of consecutive points within one pixel column, keeps the first, the
/// lowest, the highest and the last: the drawn line looks the same, and a long record costs
/// a few points per column.
fn decimate(run: &[P]) -> Vec<P> {
    if run.len() < 256 {
        return run.to_vec();
    }
    let mut out = Vec::with_capacity(4096);
    let mut i = 0;
    while i < run.len() {
        let col = run[i].0.floor();
        let (mut j, mut lo, mut hi) = (i, i, i);
        while j + 1 < run.len() && run[j + 1].0.floor() == col {
            j += 1;
            if run[j].1 < run[lo].1 {
                lo = j;
            }
            if run[j].1 > run[hi].1 {
                hi = j;
            }
        }
        let mut keep = [i, lo, hi, j];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(run[k]);
                last = k;
            }
        }
        i = j + 1;
    }
    out
}

/// Draws one series as a line, dashed line or markers.
fn draw_series(
    c: &mut Canvas,
    frame: &Frame,
    points: &[(f64, f64)],
    style: Style,
    col: Rgb,
    width: f64,
) {
    let plot = frame.plot;
    match style {
        Style::Line | Style::Dashed => {
            let runs = runs(frame, points);
            c.stroke(&runs, width, style == Style::Dashed, plot, col);
        }
        Style::Points => {
            let near = plot.inflate(MARKER_RADIUS + 1.0);
            let mut seen = HashSet::new();
            let mut disks = Vec::new();
            for (x, y) in finite(points) {
                let p = (frame.x.map(x), frame.y.map(y));
                // Markers on the same half pixel would be painted over one another anyway.
                if near.contains(p)
                    && seen.insert(((p.0 * 2.0).round() as i64, (p.1 * 2.0).round() as i64))
                {
                    disks.push(disk(p, MARKER_RADIUS));
                }
            }
            c.fill_shapes(&disks, plot, col, 1.0);
        }
    }
}

/// A series as a function of x: its finite points sorted by x; zero outside its x span,
/// linear between its points.
struct Layer {
    points: Vec<(f64, f64)>,
}

impl Layer {
    fn new(s: &Series) -> Self {
        let mut points: Vec<(f64, f64)> = finite(&s.points).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Layer { points }
    }

    fn covers(&self, x: f64) -> bool {
        match (self.points.first(), self.points.last()) {
            (Some(a), Some(b)) => x >= a.0 && x <= b.0,
            _ => false,
        }
    }

    fn at(&self, x: f64) -> f64 {
        if !self.covers(x) {
            return 0.0;
        }
        let p = &self.points;
        let i = p.partition_point(|q| q.0 < x);
        if i == 0 || p[i].0 == x {
            return p[i].1;
        }
        let (a, b) = (p[i - 1], p[i]);
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    }
}

/// Renders [`crate::stacked`].
pub(crate) fn stacked(axes: &Axes, series: &[Series]) -> io::Result<Canvas> {
    let layers: Vec<Layer> = series.iter().map(Layer::new).collect();
    let mut xs: Vec<f64> = layers
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0))
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    // tops[k][j]: the upper edge of layer k at xs[j].
    let mut tops: Vec<Vec<f64>> = Vec::with_capacity(layers.len());
    for (k, layer) in layers.iter().enumerate() {
        let row: Vec<f64> = xs
            .iter()
            .enumerate()
            .map(|(j, &x)| layer.at(x) + if k == 0 { 0.0 } else { tops[k - 1][j] })
            .collect();
        tops.push(row);
    }
    let x = match range::given(axes.x_range, "x_range")? {
        Some(r) => r,
        None => range::widen(range::span(xs.iter().copied())),
    };
    let y = match range::given(axes.y_range, "y_range")? {
        Some(r) => r,
        None => {
            let all = tops.iter().flatten().copied().chain([0.0]);
            let (lo, hi) = range::widen(range::span(all));
            range::pad(
                (lo, hi),
                if lo < 0.0 { 0.05 } else { 0.0 },
                if hi > 0.0 { 0.05 } else { 0.0 },
            )
        }
    };
    let entries: Vec<Entry> = series
        .iter()
        .enumerate()
        .rev()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| Entry {
            label: s.label.clone(),
            color: color::series(i),
            swatch: Swatch::Fill(FILL_ALPHA),
        })
        .collect();
    let spec = Spec {
        width: FIGURE_SIZE.0 as usize,
        height: FIGURE_SIZE.1 as usize,
        axes,
        x,
        y,
        right: 0.0,
        x_ticks: XTicks::Numbers,
        y_names: None,
    };
    Ok(chart::with_legend(spec, &entries, |c, f| {
        let px = |x: f64, y: f64| (f.x.map(x), f.y.map(y));
        for k in 0..tops.len() {
            let mut band: Vec<P> = xs.iter().zip(&tops[k]).map(|(&x, &y)| px(x, y)).collect();
            for j in (0..xs.len()).rev() {
                let below = if k == 0 { 0.0 } else { tops[k - 1][j] };
                band.push(px(xs[j], below));
            }
            c.fill_shapes(&[band], f.plot, color::series(k), FILL_ALPHA);
        }
        for (k, s) in series.iter().enumerate() {
            // The upper edge, over the span of the series itself.
            let edge: Vec<(f64, f64)> = xs
                .iter()
                .zip(&tops[k])
                .filter(|(x, _)| layers[k].covers(**x))
                .map(|(&x, &y)| (x, y))
                .collect();
            let col = color::darken(color::series(k), 0.15);
            draw_series(c, f, &edge, s.style, col, EDGE_WIDTH);
        }
    }))
}
