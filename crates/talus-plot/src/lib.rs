//! PNG figures for looking at simulation results: time series, stacked areas, bar charts,
//! heat maps and polygon maps.
//!
//! Everything is drawn here, anti-aliased, with the DejaVu Sans font embedded in the crate
//! (`fonts/DejaVuSans.ttf`, licence in `fonts/LICENSE-DejaVu.txt`): no system font, font
//! configuration or graphics library is needed, so figures render the same on a bare machine.
//!
//! Figures are [`FIGURE_SIZE`] pixels (polygon maps: about [`POLYGONS_WIDTH`] wide, as tall as
//! the data's aspect ratio asks), white, with 14 to 18 pixel text. Series get distinct colours
//! in order ([`series_color`]). Each file is written atomically: to `path` + ".tmp", then
//! renamed, so a crash never leaves a partial image at `path`.
//!
//! ```no_run
//! use talus_plot::{lines, Axes, Series, Style};
//! let axes = Axes::new("Energy budget", "Time (s)", "Energy (J)");
//! let kinetic = Series::new("kinetic", vec![(0.0, 0.0), (1.0, 2.5), (2.0, 1.0)], Style::Line);
//! lines(std::path::Path::new("energy.png"), &axes, &[kinetic]).unwrap();
//! ```

#![warn(missing_docs)]

mod bars;
mod canvas;
mod chart;
mod color;
mod map;
mod range;
mod text;
mod ticks;
mod tornado;
mod xy;

use std::io;
use std::path::Path;

/// Width and height in pixels of every figure but polygon maps.
pub const FIGURE_SIZE: (u32, u32) = (900, 600);

/// Width in pixels aimed at by polygon maps (narrower when the data are much taller than wide).
pub const POLYGONS_WIDTH: u32 = 1200;

/// One data series of a line chart or one layer of a stacked chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name shown in the legend; a series with an empty label is left out of the legend.
    pub label: String,
    /// Data points (x, y) in drawing order. A non-finite coordinate breaks the line there.
    pub points: Vec<(f64, f64)>,
    /// How the series is drawn; its colour comes from its position ([`series_color`]).
    pub style: Style,
}

impl Series {
    /// A series from its label, points and style.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Series {
            label: label.into(),
            points,
            style,
        }
    }
}

/// How a series is drawn. Colours are assigned automatically, one per series, all distinct.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A solid line through the points.
    #[default]
    Line,
    /// A dashed line through the points.
    Dashed,
    /// A round marker at each point, no line.
    Points,
}

/// Titles, labels and ranges of a figure's axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axes {
    /// Title above the plot; none when empty.
    pub title: String,
    /// Label under the x axis, with its unit, e.g. "Time (s)"; none when empty.
    pub x_label: String,
    /// Label along the y axis, with its unit, e.g. "Energy (J)"; none when empty.
    pub y_label: String,
    /// Shown x range (low, high); `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Shown y range (low, high); `None` fits the data.
    pub y_range: Option<(f64, f64)>,
}

impl Axes {
    /// Axes with a title and axis labels, ranges fitted to the data.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Axes {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: None,
            y_range: None,
        }
    }
}

/// How values become colours in [`heatmap_with`] and [`polygons_with`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ColorScale {
    /// Label beside the colour bar, with its unit; none when empty.
    pub label: String,
    /// Logarithmic scale; values that are not positive are then drawn as missing (grey).
    pub log: bool,
    /// Values at the two ends of the scale (beyond them colours saturate); `None` spans the
    /// finite values.
    pub range: Option<(f64, f64)>,
}

/// The colour (sRGB) of series number `index` of a line or stacked chart, or of bar group
/// number `index`. The first ten are chosen to stay apart on white; all are distinct.
pub fn series_color(index: usize) -> [u8; 3] {
    color::series(index)
}

/// The colour (sRGB) at `t` in [0, 1] on the colour scale of heat maps and polygon maps,
/// from dark violet (0) through teal to yellow (1); NaN gives the grey of missing values.
pub fn scale_color(t: f64) -> [u8; 3] {
    color::scale(t)
}

/// Line/point chart of several series with legend, axis ticks and labels.
///
/// Without ranges in `axes`, x spans the data and y the data visible over that x span, with a
/// little room above and below. The legend goes in a corner of the plot free of data, or
/// right of the plot when there is none. Errors: a range that is not finite and increasing
/// (`InvalidInput`), and those of writing the file.
pub fn lines(path: &Path, axes: &Axes, series: &[Series]) -> io::Result<()> {
    xy::lines(axes, series)?.write_png(path)
}

/// Stacked area chart (e.g. energy repartition over time): each series on top of the previous.
///
/// Series may be sampled at different x: each is interpolated linearly at all x of all series
/// and counts as zero outside its own x span. The first series is the bottom layer; each
/// layer's upper edge is drawn in the series' style, its legend entry from top to bottom.
/// Errors as for [`lines`].
pub fn stacked(path: &Path, axes: &Axes, series: &[Series]) -> io::Result<()> {
    xy::stacked(axes, series)?.write_png(path)
}

/// Bar chart: groups of bars (e.g. dissipation per 0.1 m slice, one bar per mechanism).
///
/// Each category gets one bar per group, side by side, labelled under the axis (every few
/// categories when they are many). Each group is (name for the legend, one value per
/// category); non-finite values leave their bar out. Bars start at zero; `axes.x_range` is not
/// used. Errors: a group whose number of values differs from the number of categories
/// (`InvalidInput`), a bad y range, and those of writing the file.
pub fn bars(
    path: &Path,
    axes: &Axes,
    categories: &[String],
    groups: &[(String, Vec<f64>)],
) -> io::Result<()> {
    bars::bars(axes, categories, groups)?.write_png(path)
}

/// Tornado chart: one row per name in `rows` (the first on top), each with one horizontal bar
/// per group from zero to its value and an error bar of the given half-width across the
/// bar's end (e.g. the effect of each variant of a study on two measures, +- twice its
/// standard error).
///
/// Each group is (name for the legend, one (value, half-width) per row); a non-finite value
/// leaves its bar out, a non-finite or zero half-width its error bar. The x range spans every
/// bar and error bar and zero unless `axes.x_range` is given; `axes.y_range` is not used.
/// Errors: a group whose number of values differs from the number of rows (`InvalidInput`),
/// a bad x range, and those of writing the file.
pub fn tornado(
    path: &Path,
    axes: &Axes,
    rows: &[String],
    groups: &[(String, Vec<(f64, f64)>)],
) -> io::Result<()> {
    tornado::tornado(axes, rows, groups)?.write_png(path)
}

/// Stacked bar chart: one bar per category, made of one segment per layer stacked from the
/// bottom in order (e.g. the shares of the dissipation per variant, summing to 100 %).
///
/// Each layer is (name for the legend, one value per category); values that are not finite
/// and positive are left out. Errors: a layer whose number of values differs from the number
/// of categories (`InvalidInput`), a bad y range, and those of writing the file.
pub fn stacked_bars(
    path: &Path,
    axes: &Axes,
    categories: &[String],
    layers: &[(String, Vec<f64>)],
) -> io::Result<()> {
    bars::stacked_bars(axes, categories, layers)?.write_png(path)
}

/// Several line charts (as [`lines`]) one above the other in one figure, e.g. the plan view
/// and the side view of deposits. Errors as for [`lines`], for any panel.
pub fn lines_panels(path: &Path, panels: &[(Axes, Vec<Series>)]) -> io::Result<()> {
    tornado::panels(panels)?.write_png(path)
}

/// Heat map of values[iy][ix] at xs[ix], ys[iy] with a colour bar (e.g. an error surface over two parameters; NaN cells drawn grey); `log_color` for a log colour scale.
///
/// Cells reach half-way to their neighbours, so `xs` and `ys` (cell centres) must be
/// strictly monotonic and may be unevenly spaced. On a log scale, cells that are not positive
/// are grey too. The same as [`heatmap_with`] with an unlabelled colour scale fitted to the
/// values.
pub fn heatmap(
    path: &Path,
    axes: &Axes,
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    log_color: bool,
) -> io::Result<()> {
    let scale = ColorScale {
        log: log_color,
        ..ColorScale::default()
    };
    heatmap_with(path, axes, xs, ys, values, &scale)
}

/// [`heatmap`] with a chosen colour scale: its label, its kind and its range.
///
/// Errors: `values` not `ys.len()` rows of `xs.len()` values, `xs` or `ys` empty, non-finite
/// or not strictly monotonic, a bad range (`InvalidInput`), and those of writing the file.
pub fn heatmap_with(
    path: &Path,
    axes: &Axes,
    xs: &[f64],
    ys: &[f64],
    values: &[Vec<f64>],
    scale: &ColorScale,
) -> io::Result<()> {
    map::heatmap(axes, xs, ys, values, scale)?.write_png(path)
}

/// Scatter of polygons in a plane (e.g. side and plan views of bricks at one instant): each polygon a closed list of (x, y), filled with a colour picked from `values` on a colour scale, equal aspect ratio.
///
/// Polygons are drawn in order, later ones on top, with a darker edge where they are large
/// enough on screen; a NaN value is drawn grey. The figure is about [`POLYGONS_WIDTH`] pixels
/// wide and as tall as the data's aspect ratio asks (within limits: very flat data get room
/// above and below, very tall data a narrower figure). Ranges given in `axes` are shown at
/// least; one of them is widened as the equal aspect ratio requires. The same as
/// [`polygons_with`] with an unlabelled linear colour scale fitted to the values.
pub fn polygons(
    path: &Path,
    axes: &Axes,
    polygons: &[Vec<(f64, f64)>],
    values: &[f64],
) -> io::Result<()> {
    polygons_with(path, axes, polygons, values, &ColorScale::default())
}

/// [`polygons`] with a chosen colour scale: its label, its kind and its range.
///
/// Errors: `values` not one per polygon, a bad range (`InvalidInput`), and those of writing
/// the file.
pub fn polygons_with(
    path: &Path,
    axes: &Axes,
    polygons: &[Vec<(f64, f64)>],
    values: &[f64],
    scale: &ColorScale,
) -> io::Result<()> {
    map::polygons(axes, polygons, values, scale)?.write_png(path)
}

#[cfg(test)]
mod tests;
