//! Colour-coded figures: heat maps and polygon maps, with their colour bar.

use crate::canvas::{Canvas, Rect, P};
use crate::chart::{self, Frame, Spec, XTicks, LABEL_SIZE, TICK_SIZE};
use crate::color::{self, Rgb, FRAME, INK, INK_SOFT, NO_VALUE};
use crate::text::{self, HAlign, VAlign};
use crate::{range, ticks, Axes, ColorScale, FIGURE_SIZE, POLYGONS_WIDTH};
use std::io;

const BAR_GAP: f64 = 18.0;
const BAR_WIDTH: f64 = 18.0;
const BAR_TICK: f64 = 5.0;
/// Height kept below the colour bar for the no-value swatch, when some value is missing.
const NO_VALUE_ROOM: f64 = 36.0;
/// Tallest plot area of a polygon map, pixels (wider data get a narrower figure instead).
const POLYGONS_MAX_PLOT_H: f64 = 1100.0;
/// Narrowest plot area of a polygon map, pixels (narrower data get empty room on the sides).
const POLYGONS_MIN_PLOT_W: f64 = 360.0;
/// Flattest plot area of a polygon map, pixels (flatter data get empty room above and below).
const POLYGONS_MIN_PLOT_H: f64 = 260.0;

/// Values to colours, linearly or logarithmically over [lo, hi].
struct ColorMap {
    lo: f64,
    hi: f64,
    log: bool,
}

impl ColorMap {
    /// Over `scale.range` if given, else over the finite (and, for a log scale, positive)
    /// values.
    fn new(scale: &ColorScale, values: impl Iterator<Item = f64>) -> io::Result<Self> {
        let log = scale.log;
        if let Some((lo, hi)) = range::given(scale.range, "colour range")? {
            if log && !(lo > 0.0) {
                return Err(range::invalid(format!(
                    "a log colour range must be positive, not ({lo}, {hi})"
                )));
            }
            return Ok(ColorMap { lo, hi, log });
        }
        let usable = values.filter(|v| v.is_finite() && (!log || *v > 0.0));
        let (lo, hi) = match (range::span(usable), log) {
            (None, false) => (0.0, 1.0),
            (None, true) => (1.0, 10.0),
            (Some((lo, hi)), true) if hi <= lo => (lo / 2.0, hi * 2.0),
            (Some(r), true) => r,
            (Some(r), false) => range::widen(Some(r)),
        };
        Ok(ColorMap { lo, hi, log })
    }

    /// Position of `v` on the scale, 0 at `lo` and 1 at `hi`; NaN for a missing value.
    fn t(&self, v: f64) -> f64 {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return f64::NAN;
        }
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    fn color(&self, v: f64) -> Rgb {
        color::scale(self.t(v))
    }

    fn ticks(&self, bar_h: f64) -> Vec<(f64, String)> {
        if self.log {
            ticks::log(
                self.lo,
                self.hi,
                ((bar_h / 45.0).floor() as usize).min(chart::MAX_TICKS),
            )
        } else {
            ticks::linear(
                self.lo,
                self.hi,
                ((bar_h / 55.0).floor() as usize).min(chart::MAX_TICKS),
            )
        }
    }
}

/// A colour bar right of the plot area: its ticks and the room it takes.
struct ColorBar<'a> {
    map: ColorMap,
    label: &'a str,
    ticks: Vec<(f64, String)>,
    missing: bool,
}

impl<'a> ColorBar<'a> {
    fn new(map: ColorMap, label: &'a str, missing: bool, plot_h: f64) -> Self {
        let ticks = map.ticks(plot_h - if missing { NO_VALUE_ROOM } else { 0.0 });
        ColorBar {
            map,
            label,
            ticks,
            missing,
        }
    }

    fn tick_width(&self) -> f64 {
        let w = chart::widest(&self.ticks, TICK_SIZE);
        if self.missing {
            w.max(text::width(NO_VALUE_LABEL, TICK_SIZE))
        } else {
            w
        }
    }

    /// Room right of the plot area.
    fn room(&self) -> f64 {
        let label = if self.label.is_empty() {
            0.0
        } else {
            10.0 + text::line_height(LABEL_SIZE)
        };
        BAR_GAP + BAR_WIDTH + BAR_TICK + 6.0 + self.tick_width() + label + 16.0
    }

    fn draw(&self, c: &mut Canvas, plot: Rect) {
        let x0 = (plot.x1 + BAR_GAP) as i64;
        let x1 = x0 + BAR_WIDTH as i64;
        let y0 = plot.y0 as i64;
        let y1 = (plot.y1 - if self.missing { NO_VALUE_ROOM } else { 0.0 }) as i64;
        let h = (y1 - y0) as f64;
        for y in y0..y1 {
            let t = (y1 as f64 - y as f64 - 0.5) / h;
            c.fill_rect_px(x0, y, x1, y + 1, color::scale(t), 1.0);
        }
        outline(c, x0, y0, x1, y1);
        let tx = x1 as f64 + BAR_TICK + 6.0;
        for (v, label) in &self.ticks {
            let t = self.map.t(*v);
            let row = ((y1 as f64 - t * h - 0.5).round() as i64).clamp(y0, y1 - 1);
            c.fill_rect_px(x1, row, x1 + BAR_TICK as i64, row + 1, FRAME, 1.0);
            text::draw(
                c,
                tx,
                row as f64 + 0.5,
                label,
                TICK_SIZE,
                INK_SOFT,
                HAlign::Left,
                VAlign::Middle,
            );
        }
        if self.missing {
            let (s0, s1) = (y1 + 14, plot.y1 as i64);
            c.fill_rect_px(x0, s0, x1, s1, NO_VALUE, 1.0);
            outline(c, x0, s0, x1, s1);
            let mid = (s0 + s1) as f64 / 2.0;
            text::draw(
                c,
                tx,
                mid,
                NO_VALUE_LABEL,
                TICK_SIZE,
                INK_SOFT,
                HAlign::Left,
                VAlign::Middle,
            );
        }
        if !self.label.is_empty() {
            let x = tx + self.tick_width() + 10.0;
            let mid = (plot.y0 + plot.y1) / 2.0;
            text::draw_vertical(
                c,
                x,
                mid,
                self.label,
                LABEL_SIZE,
                INK,
                HAlign::Center,
                VAlign::Top,
            );
        }
    }
}

/// Name of the grey swatch of missing values under a colour bar.
const NO_VALUE_LABEL: &str = "no value";

fn outline(c: &mut Canvas, x0: i64, y0: i64, x1: i64, y1: i64) {
    c.fill_rect_px(x0, y0, x1, y0 + 1, FRAME, 1.0);
    c.fill_rect_px(x0, y1 - 1, x1, y1, FRAME, 1.0);
    c.fill_rect_px(x0, y0, x0 + 1, y1, FRAME, 1.0);
    c.fill_rect_px(x1 - 1, y0, x1, y1, FRAME, 1.0);
}

/// Cell edges around strictly monotonic cell centres: half-way between neighbours, and half
/// a spacing beyond the end ones.
fn edges(centres: &[f64], name: &str) -> io::Result<Vec<f64>> {
    if centres.is_empty() || centres.iter().any(|v| !v.is_finite()) {
        return Err(range::invalid(format!(
            "{name} must be finite and not empty"
        )));
    }
    let n = centres.len();
    if n == 1 {
        let d = if centres[0] == 0.0 {
            0.5
        } else {
            centres[0].abs() * 0.1
        };
        return Ok(vec![centres[0] - d, centres[0] + d]);
    }
    let up = centres[1] > centres[0];
    if centres
        .windows(2)
        .any(|w| if up { !(w[1] > w[0]) } else { !(w[1] < w[0]) })
    {
        return Err(range::invalid(format!(
            "{name} must be strictly increasing or decreasing"
        )));
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
    for w in centres.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
    Ok(e)
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Renders [`crate::heatmap_with`].
pub(crate) fn heatmap(
    axes: &Axes,
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    scale: &ColorScale,
) -> io::Result<Canvas> {
    if values.len() != ys.len() {
        return Err(range::invalid(format!(
            "{} rows of values for {} ys",
            values.len(),
            ys.len()
        )));
    }
    if let Some((iy, row)) = values.iter().enumerate().find(|(_, r)| r.len() != xs.len()) {
        return Err(range::invalid(format!(
            "row {iy} has {} values for {} xs",
            row.len(),
            xs.len()
        )));
    }
    let xe = edges(xs, "xs")?;
    let ye = edges(ys, "ys")?;
    let x = range::given(axes.x_range, "x_range")?.unwrap_or_else(|| min_max(&xe));
    let y = range::given(axes.y_range, "y_range")?.unwrap_or_else(|| min_max(&ye));
    let map = ColorMap::new(scale, values.iter().flatten().copied())?;
    let missing = values.iter().flatten().any(|v| map.t(*v).is_nan());
    let (w, h) = (FIGURE_SIZE.0 as usize, FIGURE_SIZE.1 as usize);
    let plot_h = h as f64 - chart::top_margin(axes) - chart::bottom_margin(axes);
    let bar = ColorBar::new(map, &scale.label, missing, plot_h);
    let spec = Spec {
        width: w,
        height: h,
        axes,
        x,
        y,
        right: bar.room(),
        x_ticks: XTicks::Numbers,
        y_names: None,
    };
    let frame = chart::layout(&spec);
    let mut c = Canvas::new(w, h);
    let p = frame.plot;
    let (px0, py0, px1, py1) = (p.x0 as i64, p.y0 as i64, p.x1 as i64, p.y1 as i64);
    // Cells on whole pixels, each edge rounded once, so that neighbours tile without seams.
    let cols: Vec<i64> = xe.iter().map(|&v| frame.x.map(v).round() as i64).collect();
    let rows: Vec<i64> = ye.iter().map(|&v| frame.y.map(v).round() as i64).collect();
    for (iy, row) in values.iter().enumerate() {
        let (t, b) = (
            rows[iy].min(rows[iy + 1]).max(py0),
            rows[iy].max(rows[iy + 1]).min(py1),
        );
        for (ix, &v) in row.iter().enumerate() {
            let (l, r) = (
                cols[ix].min(cols[ix + 1]).max(px0),
                cols[ix].max(cols[ix + 1]).min(px1),
            );
            c.fill_rect_px(l, t, r, b, bar.map.color(v), 1.0);
        }
    }
    frame.draw_decor(&mut c, axes);
    bar.draw(&mut c, p);
    Ok(c)
}

/// Renders [`crate::polygons_with`].
pub(crate) fn polygons(
    axes: &Axes,
    polygons: &[Vec<(f64, f64)>],
    values: &[f64],
    scale: &ColorScale,
) -> io::Result<Canvas> {
    if polygons.len() != values.len() {
        return Err(range::invalid(format!(
            "{} values for {} polygons",
            values.len(),
            polygons.len()
        )));
    }
    let given_x = range::given(axes.x_range, "x_range")?;
    let given_y = range::given(axes.y_range, "y_range")?;
    let vertices = || {
        polygons
            .iter()
            .flatten()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let mut x = given_x.unwrap_or_else(|| range::widen(range::span(vertices().map(|p| p.0))));
    let mut y = given_y.unwrap_or_else(|| range::widen(range::span(vertices().map(|p| p.1))));
    // A margin around the data, the same on all sides (none along a range the caller gave).
    let d = 0.03 * (x.1 - x.0).max(y.1 - y.0);
    if given_x.is_none() {
        x = (x.0 - d, x.1 + d);
    }
    if given_y.is_none() {
        y = (y.0 - d, y.1 + d);
    }
    let map = ColorMap::new(scale, values.iter().copied())?;
    let missing = values.iter().any(|v| map.t(*v).is_nan());
    let top = chart::top_margin(axes).round();
    let bottom = chart::bottom_margin(axes);
    // The plot area's height, from a first guess of its width; then the figure's size.
    let bar = ColorBar::new(map, &scale.label, missing, 600.0);
    let guess_left = chart::left_margin(axes, chart::widest(&chart::y_ticks(y, 600.0), TICK_SIZE));
    let mut plot_w = (POLYGONS_WIDTH as f64 - guess_left - bar.room()).max(200.0);
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    let mut plot_h = (plot_w * dy / dx).round();
    let too_tall = plot_h > POLYGONS_MAX_PLOT_H;
    if too_tall {
        plot_h = POLYGONS_MAX_PLOT_H;
        plot_w = (plot_h * dx / dy).max(POLYGONS_MIN_PLOT_W);
    }
    let plot_h = plot_h.max(POLYGONS_MIN_PLOT_H);
    let (x, y) = equal_aspect(x, y, plot_w, plot_h);
    let bar = ColorBar::new(bar.map, &scale.label, missing, plot_h);
    let left =
        chart::left_margin(axes, chart::widest(&chart::y_ticks(y, plot_h), TICK_SIZE)).round();
    if !too_tall {
        // The full width after all, now that the margins are known (the ranges follow below).
        plot_w = (POLYGONS_WIDTH as f64 - left - bar.room()).max(200.0);
    }
    let width = (left + plot_w + bar.room()).round() as usize;
    let height = (top + plot_h + bottom).round() as usize;
    let spec = Spec {
        width,
        height,
        axes,
        x,
        y,
        right: bar.room(),
        x_ticks: XTicks::Numbers,
        y_names: None,
    };
    let mut frame = chart::layout(&spec);
    // Whole pixels may have shifted the plot area a little: make the scales exactly equal.
    let (x, y) = equal_aspect(x, y, frame.plot.width(), frame.plot.height());
    frame.set_ranges(x, y);
    let mut c = Canvas::new(width, height);
    frame.draw_grid(&mut c);
    draw_polygons(&mut c, &frame, polygons, values, &bar.map);
    frame.draw_decor(&mut c, axes);
    bar.draw(&mut c, frame.plot);
    Ok(c)
}

/// The ranges grown (about their middles) so that one data unit is as many pixels along x
/// as along y in a plot area of `w` × `h` pixels.
fn equal_aspect(x: (f64, f64), y: (f64, f64), w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    let s = (w / dx).min(h / dy);
    let grow = |r: (f64, f64), len: f64| {
        let mid = (r.0 + r.1) / 2.0;
        (mid - len / 2.0, mid + len / 2.0)
    };
    (grow(x, w / s), grow(y, h / s))
}

fn draw_polygons(
    c: &mut Canvas,
    frame: &Frame,
    polygons: &[Vec<(f64, f64)>],
    values: &[f64],
    map: &ColorMap,
) {
    let plot = frame.plot;
    for (poly, &v) in polygons.iter().zip(values) {
        let pts: Vec<P> = poly
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|&(x, y)| (frame.x.map(x), frame.y.map(y)))
            .collect();
        if pts.len() < 3 {
            continue;
        }
        let col = map.color(v);
        c.fill_shapes(std::slice::from_ref(&pts), plot, col, 1.0);
        // An edge, where the polygon is big enough on screen for it to help.
        let (lo, hi) = pts.iter().fold(
            (
                (f64::INFINITY, f64::INFINITY),
                (f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), p| {
                (
                    (lo.0.min(p.0), lo.1.min(p.1)),
                    (hi.0.max(p.0), hi.1.max(p.1)),
                )
            },
        );
        if (hi.0 - lo.0).min(hi.1 - lo.1) >= 7.0 {
            let mut ring = pts.clone();
            ring.push(pts[0]);
            c.stroke(&[ring], 1.0, false, plot, color::darken(col, 0.35));
        }
    }
}
