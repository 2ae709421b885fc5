//! What every figure shares: margins around the plot area, scales from data to pixels, grid,
//! frame, ticks, axis labels, title, and the legend with its placement.

use crate::canvas::{Canvas, Rect};
use crate::color::{self, Rgb, FRAME, GRID, INK, INK_SOFT, WHITE};
use crate::text::{self, HAlign, VAlign};
use crate::{ticks, Axes, Style};

/// Em size of the title, pixels.
pub(crate) const TITLE_SIZE: f64 = 18.0;
/// Em size of axis labels and of the legend, pixels.
pub(crate) const LABEL_SIZE: f64 = 16.0;
/// Em size of tick labels, pixels.
pub(crate) const TICK_SIZE: f64 = 14.0;
const LEGEND_SIZE: f64 = 15.0;
const TICK_LEN: f64 = 5.0;
/// Most ticks on an axis or a colour bar, however long it is.
pub(crate) const MAX_TICKS: usize = 11;
/// Space between the outer edge of the figure and its outermost text.
const EDGE: f64 = 14.0;

/// A linear (or logarithmic) map from data values to pixel positions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale {
    pub lo: f64,
    pub hi: f64,
    /// Pixel position of `lo`.
    pub p0: f64,
    /// Pixel position of `hi`.
    pub p1: f64,
    pub log: bool,
}

impl Scale {
    /// The pixel position of value `v`.
    pub fn map(&self, v: f64) -> f64 {
        let t = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        self.p0 + t * (self.p1 - self.p0)
    }
}

/// How the x axis is labelled.
pub(crate) enum XTicks<'a> {
    /// Round numbers.
    Numbers,
    /// Category `i` named below position `i + 0.5`.
    Categories(&'a [String]),
}

/// What a figure's layout is computed from.
pub(crate) struct Spec<'a> {
    pub width: usize,
    pub height: usize,
    pub axes: &'a Axes,
    pub x: (f64, f64),
    pub y: (f64, f64),
    /// Room to keep right of the plot area (legend, colour bar), pixels; 0 for none.
    pub right: f64,
    pub x_ticks: XTicks<'a>,
    /// Names along the y axis instead of numbers: name `i` at `n - i - 0.5`, the first on top.
    pub y_names: Option<&'a [String]>,
}

/// A figure's layout: its size, the plot area, the scales and the ticks.
pub(crate) struct Frame {
    pub width: usize,
    /// The plot area, on whole pixels.
    pub plot: Rect,
    pub x: Scale,
    pub y: Scale,
    pub x_ticks: Vec<(f64, String)>,
    pub y_ticks: Vec<(f64, String)>,
    /// Vertical grid lines at the x ticks (not for categories).
    pub x_grid: bool,
}

/// Room above the plot area.
pub(crate) fn top_margin(axes: &Axes) -> f64 {
    if axes.title.is_empty() {
        EDGE + 6.0
    } else {
        EDGE + text::line_height(TITLE_SIZE) + 12.0
    }
}

/// Room below the plot area.
pub(crate) fn bottom_margin(axes: &Axes) -> f64 {
    let label = if axes.x_label.is_empty() {
        0.0
    } else {
        10.0 + text::line_height(LABEL_SIZE)
    };
    TICK_LEN + 5.0 + text::line_height(TICK_SIZE) + label + EDGE
}

/// Room left of the plot area, for y tick labels as wide as `tick_width` and the y label.
pub(crate) fn left_margin(axes: &Axes, tick_width: f64) -> f64 {
    let label = if axes.y_label.is_empty() {
        0.0
    } else {
        text::line_height(LABEL_SIZE) + 12.0
    };
    EDGE + label + tick_width + 6.0 + TICK_LEN
}

/// Ticks of the y axis over `y` for a plot area about `plot_h` pixels tall.
pub(crate) fn y_ticks(y: (f64, f64), plot_h: f64) -> Vec<(f64, String)> {
    ticks::linear(
        y.0,
        y.1,
        ((plot_h / 55.0).floor() as usize).clamp(2, MAX_TICKS),
    )
}

/// Width of the widest label of `ticks`.
pub(crate) fn widest(ticks: &[(f64, String)], size: f64) -> f64 {
    ticks
        .iter()
        .map(|t| text::width(&t.1, size))
        .fold(0.0, f64::max)
}

/// Ticks of the x axis over `x`, as many as fit side by side in `plot_w` pixels.
fn x_number_ticks(x: (f64, f64), plot_w: f64) -> Vec<(f64, String)> {
    let mut n = ((plot_w / 70.0).floor() as usize).clamp(2, MAX_TICKS);
    loop {
        let t = ticks::linear(x.0, x.1, n);
        if t.len() < 2 || n == 2 {
            return t;
        }
        let spacing = (t[1].0 - t[0].0) / (x.1 - x.0) * plot_w;
        if widest(&t, TICK_SIZE) + 18.0 <= spacing {
            return t;
        }
        n -= 1;
    }
}

/// Lays a figure out.
pub(crate) fn layout(spec: &Spec) -> Frame {
    let (w, h) = (spec.width as f64, spec.height as f64);
    let top = top_margin(spec.axes).round();
    let bottom = (h - bottom_margin(spec.axes)).round();
    let y_ticks = match spec.y_names {
        None => y_ticks(spec.y, bottom - top),
        Some(names) => {
            let n = names.len() as f64;
            names
                .iter()
                .enumerate()
                .map(|(i, name)| (n - i as f64 - 0.5, name.clone()))
                .collect()
        }
    };
    let left = left_margin(spec.axes, widest(&y_ticks, TICK_SIZE));
    let right = if spec.right > 0.0 { spec.right } else { 26.0 };
    let plot = Rect::new(left.round(), top, (w - right).round(), bottom);
    let x = Scale {
        lo: spec.x.0,
        hi: spec.x.1,
        p0: plot.x0,
        p1: plot.x1,
        log: false,
    };
    let y = Scale {
        lo: spec.y.0,
        hi: spec.y.1,
        p0: plot.y1,
        p1: plot.y0,
        log: false,
    };
    let (x_ticks, x_grid) = match spec.x_ticks {
        XTicks::Numbers => (x_number_ticks(spec.x, plot.width()), true),
        XTicks::Categories(names) => (category_ticks(names, plot.width()), false),
    };
    Frame {
        width: spec.width,
        plot,
        x,
        y,
        x_ticks,
        y_ticks,
        x_grid,
    }
}

/// Category labels at `i + 0.5`, every k-th one when they would not fit side by side.
fn category_ticks(names: &[String], plot_w: f64) -> Vec<(f64, String)> {
    if names.is_empty() {
        return Vec::new();
    }
    let spacing = plot_w / names.len() as f64;
    let widest = names
        .iter()
        .map(|n| text::width(n, TICK_SIZE))
        .fold(0.0, f64::max);
    let stride = ((widest + 12.0) / spacing).ceil().max(1.0) as usize;
    names
        .iter()
        .enumerate()
        .filter(|(i, _)| i % stride == 0)
        .map(|(i, n)| (i as f64 + 0.5, n.clone()))
        .collect()
}

impl Frame {
    /// Changes the data ranges shown, keeping the plot area; the ticks follow.
    pub fn set_ranges(&mut self, x: (f64, f64), y: (f64, f64)) {
        (self.x.lo, self.x.hi) = x;
        (self.y.lo, self.y.hi) = y;
        self.x_ticks = x_number_ticks(x, self.plot.width());
        self.y_ticks = y_ticks(y, self.plot.height());
    }

    /// The row of pixels nearest to y value `v`, kept inside the plot area.
    fn row(&self, v: f64) -> i64 {
        ((self.y.map(v) - 0.5).round() as i64).clamp(self.plot.y0 as i64, self.plot.y1 as i64 - 1)
    }

    /// The column of pixels nearest to x value `v`, kept inside the plot area.
    fn col(&self, v: f64) -> i64 {
        ((self.x.map(v) - 0.5).round() as i64).clamp(self.plot.x0 as i64, self.plot.x1 as i64 - 1)
    }

    /// Light grid lines at the ticks, under the data.
    pub fn draw_grid(&self, c: &mut Canvas) {
        let p = self.plot;
        for (v, _) in &self.y_ticks {
            let r = self.row(*v);
            c.fill_rect_px(p.x0 as i64, r, p.x1 as i64, r + 1, GRID, 1.0);
        }
        if self.x_grid {
            for (v, _) in &self.x_ticks {
                let col = self.col(*v);
                c.fill_rect_px(col, p.y0 as i64, col + 1, p.y1 as i64, GRID, 1.0);
            }
        }
    }

    /// A horizontal line across the plot area at y value `v` (e.g. zero).
    pub fn draw_hline(&self, c: &mut Canvas, v: f64, color: Rgb) {
        if v > self.y.lo.min(self.y.hi) && v < self.y.lo.max(self.y.hi) {
            let r = self.row(v);
            c.fill_rect_px(
                self.plot.x0 as i64,
                r,
                self.plot.x1 as i64,
                r + 1,
                color,
                1.0,
            );
        }
    }

    /// Frame, ticks, tick labels, axis labels and title, over the data.
    pub fn draw_decor(&self, c: &mut Canvas, axes: &Axes) {
        let p = self.plot;
        let (x0, y0, x1, y1) = (p.x0 as i64, p.y0 as i64, p.x1 as i64, p.y1 as i64);
        c.fill_rect_px(x0, y0, x1, y0 + 1, FRAME, 1.0);
        c.fill_rect_px(x0, y1 - 1, x1, y1, FRAME, 1.0);
        c.fill_rect_px(x0, y0, x0 + 1, y1, FRAME, 1.0);
        c.fill_rect_px(x1 - 1, y0, x1, y1, FRAME, 1.0);
        let tick = TICK_LEN as i64;
        for (v, label) in &self.x_ticks {
            let col = self.col(*v);
            c.fill_rect_px(col, y1, col + 1, y1 + tick, FRAME, 1.0);
            let y = p.y1 + TICK_LEN + 5.0;
            text::draw(
                c,
                col as f64 + 0.5,
                y,
                label,
                TICK_SIZE,
                INK_SOFT,
                HAlign::Center,
                VAlign::Top,
            );
        }
        for (v, label) in &self.y_ticks {
            let r = self.row(*v);
            c.fill_rect_px(x0 - tick, r, x0, r + 1, FRAME, 1.0);
            let x = p.x0 - TICK_LEN - 6.0;
            text::draw(
                c,
                x,
                r as f64 + 0.5,
                label,
                TICK_SIZE,
                INK_SOFT,
                HAlign::Right,
                VAlign::Middle,
            );
        }
        let cx = (p.x0 + p.x1) / 2.0;
        if !axes.x_label.is_empty() {
            let y = p.y1 + TICK_LEN + 5.0 + text::line_height(TICK_SIZE) + 10.0;
            text::draw(
                c,
                cx,
                y,
                &axes.x_label,
                LABEL_SIZE,
                INK,
                HAlign::Center,
                VAlign::Top,
            );
        }
        if !axes.y_label.is_empty() {
            let cy = (p.y0 + p.y1) / 2.0;
            text::draw_vertical(
                c,
                EDGE,
                cy,
                &axes.y_label,
                LABEL_SIZE,
                INK,
                HAlign::Center,
                VAlign::Top,
            );
        }
        if !axes.title.is_empty() {
            // Over the plot area, unless it would run off the figure.
            let half = text::width(&axes.title, TITLE_SIZE) / 2.0;
            let cx = cx.min(self.width as f64 - EDGE - half).max(EDGE + half);
            text::draw(
                c,
                cx,
                EDGE,
                &axes.title,
                TITLE_SIZE,
                INK,
                HAlign::Center,
                VAlign::Top,
            );
        }
    }
}

/// How a legend entry shows its series.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A short piece of line, dashed line or a marker.
    Line(Style),
    /// A filled box, at the given opacity.
    Fill(f32),
}

/// One line of a legend.
pub(crate) struct Entry {
    pub label: String,
    pub color: Rgb,
    pub swatch: Swatch,
}

const LEG_PAD: f64 = 9.0;
const LEG_ROW: f64 = 23.0;
/// Length of a swatch: three dashes and two gaps of a dashed line.
const LEG_SWATCH: f64 = 34.0;
const LEG_GAP: f64 = 8.0;
/// Distance of a legend inside the plot area from the frame.
const LEG_INSET: f64 = 10.0;

/// Width and height of the legend box of `entries`.
pub(crate) fn legend_size(entries: &[Entry]) -> (f64, f64) {
    let widest = entries
        .iter()
        .map(|e| text::width(&e.label, LEGEND_SIZE))
        .fold(0.0, f64::max);
    (
        (2.0 * LEG_PAD + LEG_SWATCH + LEG_GAP + widest).ceil(),
        (2.0 * LEG_PAD + LEG_ROW * entries.len() as f64 - 4.0).ceil(),
    )
}

/// Draws the legend box of `entries` with its top-left corner at (`x`, `y`).
pub(crate) fn draw_legend(c: &mut Canvas, x: f64, y: f64, entries: &[Entry]) {
    let (w, h) = legend_size(entries);
    let (x, y) = (x.round(), y.round());
    let (xi, yi, wi, hi) = (x as i64, y as i64, w as i64, h as i64);
    c.fill_rect_px(xi, yi, xi + wi, yi + hi, WHITE, 0.9);
    let border = [200, 200, 200];
    c.fill_rect_px(xi, yi, xi + wi, yi + 1, border, 1.0);
    c.fill_rect_px(xi, yi + hi - 1, xi + wi, yi + hi, border, 1.0);
    c.fill_rect_px(xi, yi, xi + 1, yi + hi, border, 1.0);
    c.fill_rect_px(xi + wi - 1, yi, xi + wi, yi + hi, border, 1.0);
    let bounds = c.bounds();
    for (i, e) in entries.iter().enumerate() {
        let cy = y + LEG_PAD + LEG_ROW * i as f64 + (LEG_ROW - 4.0) / 2.0;
        let sx = x + LEG_PAD;
        match e.swatch {
            Swatch::Line(Style::Points) => {
                let d = crate::canvas::disk((sx + LEG_SWATCH / 2.0, cy), crate::xy::MARKER_RADIUS);
                c.fill_shapes(&[d], bounds, e.color, 1.0);
            }
            Swatch::Line(style) => {
                let line = vec![vec![(sx, cy), (sx + LEG_SWATCH, cy)]];
                c.stroke(
                    &line,
                    crate::xy::LINE_WIDTH,
                    style == Style::Dashed,
                    bounds,
                    e.color,
                );
            }
            Swatch::Fill(alpha) => {
                let (l, t) = (sx as i64, (cy - 7.0).round() as i64);
                let (r, b) = (l + LEG_SWATCH as i64, t + 14);
                c.fill_rect_px(l, t, r, b, e.color, alpha);
                let edge = color::darken(e.color, 0.25);
                c.fill_rect_px(l, t, r, t + 1, edge, 1.0);
                c.fill_rect_px(l, b - 1, r, b, edge, 1.0);
                c.fill_rect_px(l, t, l + 1, b, edge, 1.0);
                c.fill_rect_px(r - 1, t, r, b, edge, 1.0);
            }
        }
        let tx = sx + LEG_SWATCH + LEG_GAP;
        text::draw(
            c,
            tx,
            cy,
            &e.label,
            LEGEND_SIZE,
            INK,
            HAlign::Left,
            VAlign::Middle,
        );
    }
}

/// The top-left corner for a legend of size `size` in the corner of the plot area that covers
/// the least drawn data (top right, top left, bottom right, bottom left, in this order of
/// preference), or `None` when every corner would hide some of it.
pub(crate) fn free_corner(c: &Canvas, frame: &Frame, size: (f64, f64)) -> Option<(f64, f64)> {
    let p = frame.plot;
    let (w, h) = size;
    if w > p.width() - 2.0 * LEG_INSET || h > p.height() - 2.0 * LEG_INSET {
        return None;
    }
    let (l, r) = (p.x0 + LEG_INSET, p.x1 - LEG_INSET - w);
    let (t, b) = (p.y0 + LEG_INSET, p.y1 - LEG_INSET - h);
    let mut best: Option<((f64, f64), usize)> = None;
    for corner in [(r, t), (l, t), (r, b), (l, b)] {
        let ink = ink_in(c, corner, size);
        if best.is_none_or(|(_, n)| ink < n) {
            best = Some((corner, ink));
        }
    }
    let ((x, y), ink) = best?;
    // A few stray pixels (the tail of a curve) may go under the legend; not more.
    (ink as f64 <= 0.01 * w * h).then_some((x, y))
}

/// Pixels of the box at `corner` of `size` (and a little around it) that show data, i.e.
/// neither background nor grid.
fn ink_in(c: &Canvas, corner: (f64, f64), size: (f64, f64)) -> usize {
    let x0 = (corner.0 - 3.0).max(0.0) as usize;
    let y0 = (corner.1 - 3.0).max(0.0) as usize;
    let x1 = ((corner.0 + size.0 + 3.0) as usize).min(c.width);
    let y1 = ((corner.1 + size.1 + 3.0) as usize).min(c.height);
    let mut n = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let px = c.get(x, y);
            if px != WHITE && px != GRID {
                n += 1;
            }
        }
    }
    n
}

/// Draws a figure with a legend: inside the plot area where a corner is free of data,
/// otherwise right of it. `draw` paints the data for a given layout.
pub(crate) fn with_legend(
    mut spec: Spec,
    entries: &[Entry],
    draw: impl Fn(&mut Canvas, &Frame),
) -> Canvas {
    let paint = |spec: &Spec| {
        let frame = layout(spec);
        let mut c = Canvas::new(spec.width, spec.height);
        frame.draw_grid(&mut c);
        draw(&mut c, &frame);
        (frame, c)
    };
    let (frame, mut c) = paint(&spec);
    if entries.is_empty() {
        frame.draw_decor(&mut c, spec.axes);
        return c;
    }
    let size = legend_size(entries);
    if let Some((x, y)) = free_corner(&c, &frame, size) {
        frame.draw_decor(&mut c, spec.axes);
        draw_legend(&mut c, x, y, entries);
        return c;
    }
    spec.right = size.0 + 2.0 * LEG_INSET + 4.0;
    let (frame, mut c) = paint(&spec);
    frame.draw_decor(&mut c, spec.axes);
    draw_legend(
        &mut c,
        frame.plot.x1 + LEG_INSET + 4.0,
        frame.plot.y0,
        entries,
    );
    c
}
