//! An RGB pixel buffer with anti-aliased filling of polygons, strokes of polylines, and an
//! atomic PNG writer.
//!
//! Shapes are filled by exact area coverage (the signed-area accumulation of
//! `ab_glyph_rasterizer`, the rasteriser that also draws the glyphs), each in a small raster
//! over its own bounding box, then blended onto the canvas.

use crate::color::{Rgb, WHITE};
use ab_glyph_rasterizer::{point, Rasterizer};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// A point in pixel coordinates: x to the right, y downwards, (0, 0) the image's top-left corner.
pub(crate) type P = (f64, f64);

/// An axis-aligned rectangle in pixel coordinates, `x0 <= x1`, `y0 <= y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Rect { x0, y0, x1, y1 }
    }

    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// This rectangle grown by `d` on every side (shrunk for negative `d`).
    pub fn inflate(&self, d: f64) -> Rect {
        Rect::new(self.x0 - d, self.y0 - d, self.x1 + d, self.y1 + d)
    }

    pub fn contains(&self, p: P) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Dash pattern of dashed lines, in pixels: drawn, then skipped.
const DASH: (f64, f64) = (8.0, 5.0);

/// An opaque RGB image.
pub(crate) struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Self {
        Canvas {
            width,
            height,
            pixels: vec![WHITE; width * height],
        }
    }

    /// The canvas rectangle.
    pub fn bounds(&self) -> Rect {
        Rect::new(0.0, 0.0, self.width as f64, self.height as f64)
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }

    /// Blends `color` with opacity `alpha` (0 to 1) over the pixel at (`x`, `y`); pixels off the
    /// canvas are ignored.
    pub fn blend(&mut self, x: i64, y: i64, color: Rgb, alpha: f32) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 || alpha <= 0.0 {
            return;
        }
        let px = &mut self.pixels[y as usize * self.width + x as usize];
        if alpha >= 1.0 {
            *px = color;
            return;
        }
        for k in 0..3 {
            let v = px[k] as f32 * (1.0 - alpha) + color[k] as f32 * alpha;
            px[k] = v.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Fills the pixels of columns `x0..x1` and rows `y0..y1` (clamped to the canvas).
    pub fn fill_rect_px(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb, alpha: f32) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.blend(x, y, color, alpha);
            }
        }
    }

    /// Fills the union of `shapes` (closed polygons in pixel coordinates), cut to `clip`, with
    /// `color` at opacity `alpha`. Each shape is filled whatever its winding, and overlaps
    /// between shapes are painted once.
    pub fn fill_shapes(&mut self, shapes: &[Vec<P>], clip: Rect, color: Rgb, alpha: f32) {
        let clip = intersect(clip, self.bounds());
        if clip.width() <= 0.0 || clip.height() <= 0.0 {
            return;
        }
        let mut cut: Vec<Vec<P>> = Vec::with_capacity(shapes.len());
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for shape in shapes {
            let mut c = clip_polygon(shape, clip);
            if c.len() < 3 {
                continue;
            }
            // One winding for all, so that overlapping shapes add up instead of cancelling.
            if signed_area(&c) < 0.0 {
                c.reverse();
            }
            for &(x, y) in &c {
                lo = (lo.0.min(x), lo.1.min(y));
                hi = (hi.0.max(x), hi.1.max(y));
            }
            cut.push(c);
        }
        if cut.is_empty() {
            return;
        }
        let (ox, oy) = (lo.0.floor() as i64, lo.1.floor() as i64);
        let w = (hi.0.ceil() as i64 - ox).max(1) as usize;
        let h = (hi.1.ceil() as i64 - oy).max(1) as usize;
        // One pixel of margin on each side keeps every edge strictly inside the raster, whose
        // rows are stored end to end.
        let mut raster = Rasterizer::new(w + 2, h + 2);
        let local = |p: P| {
            point(
                (p.0 - ox as f64 + 1.0) as f32,
                (p.1 - oy as f64 + 1.0) as f32,
            )
        };
        for c in &cut {
            for i in 0..c.len() {
                raster.draw_line(local(c[i]), local(c[(i + 1) % c.len()]));
            }
        }
        raster.for_each_pixel_2d(|x, y, a| {
            let a = a.min(1.0);
            if a > 1.0 / 512.0 {
                self.blend(ox + x as i64 - 1, oy + y as i64 - 1, color, a * alpha);
            }
        });
    }

    /// Strokes each polyline of `lines` (pixel coordinates) with round joins and caps,
    /// `width` pixels wide, dashed or not, cut to `clip`. All of them are painted as one shape.
    pub fn stroke(&mut self, lines: &[Vec<P>], width: f64, dashed: bool, clip: Rect, color: Rgb) {
        // Cut to a slightly larger rectangle first, so that no far-off vertex produces huge
        // shapes (or endless dashes), and the stroke still reaches the border.
        let near = clip.inflate(width + 2.0);
        let mut pieces = Vec::new();
        for line in lines {
            cut_polyline(line, near, &mut pieces);
        }
        if dashed {
            pieces = dash(&pieces);
        }
        let mut shapes = Vec::new();
        for piece in &pieces {
            polyline_shapes(piece, width, &mut shapes);
        }
        self.fill_shapes(&shapes, clip, color, 1.0);
    }

    /// Writes the canvas as an 8-bit RGB PNG at `path`, atomically: to `path` + ".tmp" first,
    /// flushed to disk, then renamed over `path`.
    pub fn write_png(&self, path: &Path) -> io::Result<()> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = std::path::PathBuf::from(tmp);
        let result = self
            .write_png_to(&tmp)
            .and_then(|()| std::fs::rename(&tmp, path));
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    fn write_png_to(&self, path: &Path) -> io::Result<()> {
        let file = File::create(path)?;
        let mut out = BufWriter::new(file);
        {
            let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Balanced);
            let mut writer = encoder.write_header().map_err(io::Error::other)?;
            let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            writer.write_image_data(&data).map_err(io::Error::other)?;
            writer.finish().map_err(io::Error::other)?;
        }
        out.flush()?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()
    }
}

/// The overlap of two rectangles (possibly empty: then width or height is not positive).
pub(crate) fn intersect(a: Rect, b: Rect) -> Rect {
    Rect::new(
        a.x0.max(b.x0),
        a.y0.max(b.y0),
        a.x1.min(b.x1),
        a.y1.min(b.y1),
    )
}

/// Twice the signed area of a closed polygon (positive when clockwise on screen).
fn signed_area(poly: &[P]) -> f64 {
    let mut s = 0.0;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        s += a.0 * b.1 - b.0 * a.1;
    }
    s
}

/// Cuts a closed polygon to a rectangle, one side of the rectangle at a time (Sutherland and
/// Hodgman). Non-finite vertices are dropped first.
pub(crate) fn clip_polygon(poly: &[P], r: Rect) -> Vec<P> {
    let mut cur: Vec<P> = poly
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    // Each side: a test of being inside, and the crossing point of a segment with it.
    type Inside = fn(P, Rect) -> bool;
    type Cross = fn(P, P, Rect) -> P;
    let sides: [(Inside, Cross); 4] = [
        (|p, r| p.0 >= r.x0, |a, b, r| at_x(a, b, r.x0)),
        (|p, r| p.0 <= r.x1, |a, b, r| at_x(a, b, r.x1)),
        (|p, r| p.1 >= r.y0, |a, b, r| at_y(a, b, r.y0)),
        (|p, r| p.1 <= r.y1, |a, b, r| at_y(a, b, r.y1)),
    ];
    for (inside, cross) in sides {
        if cur.is_empty() {
            break;
        }
        let mut next = Vec::with_capacity(cur.len() + 4);
        for i in 0..cur.len() {
            let a = cur[(i + cur.len() - 1) % cur.len()];
            let b = cur[i];
            match (inside(a, r), inside(b, r)) {
                (true, true) => next.push(b),
                (true, false) => next.push(cross(a, b, r)),
                (false, true) => {
                    next.push(cross(a, b, r));
                    next.push(b);
                }
                (false, false) => {}
            }
        }
        cur = next;
    }
    cur
}

fn at_x(a: P, b: P, x: f64) -> P {
    let t = (x - a.0) / (b.0 - a.0);
    (x, a.1 + t * (b.1 - a.1))
}

fn at_y(a: P, b: P, y: f64) -> P {
    let t = (y - a.1) / (b.1 - a.1);
    (a.0 + t * (b.0 - a.0), y)
}

/// The part of segment `a`–`b` inside `r` (Liang and Barsky), if any.
pub(crate) fn clip_segment(a: P, b: P, r: Rect) -> Option<(P, P)> {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// A regular polygon approximating the disk of centre `c` and radius `r`.
pub(crate) fn disk(c: P, r: f64) -> Vec<P> {
    let n = if r < 2.5 { 12 } else { 24 };
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

/// Adds to `out` the pieces of `line` inside `r`: a new piece wherever the line leaves `r`.
fn cut_polyline(line: &[P], r: Rect, out: &mut Vec<Vec<P>>) {
    if line.len() == 1 {
        if r.contains(line[0]) {
            out.push(vec![line[0]]);
        }
        return;
    }
    let mut cur: Vec<P> = Vec::new();
    for seg in line.windows(2) {
        match clip_segment(seg[0], seg[1], r) {
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            Some((a, b)) => {
                // An uncut start is exactly the previous end.
                if cur.last() != Some(&a) {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.push(a);
                }
                cur.push(b);
                if b != seg[1] {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
}

/// The dashes of `pieces`, as short polylines; the pattern runs on from piece to piece.
fn dash(pieces: &[Vec<P>]) -> Vec<Vec<P>> {
    let (on, off) = DASH;
    let period = on + off;
    let mut out = Vec::new();
    // Distance into the pattern: drawing while below `on`.
    let mut ph = 0.0;
    for piece in pieces {
        let mut cur: Vec<P> = Vec::new();
        if ph < on {
            cur.push(piece[0]);
        }
        for seg in piece.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len <= 0.0 {
                continue;
            }
            let at = |s: f64| (a.0 + dx * s / len, a.1 + dy * s / len);
            let mut s = 0.0;
            while s < len {
                let drawing = ph < on;
                let rest = if drawing { on - ph } else { period - ph };
                let reached = s + rest <= len;
                let e = if reached { s + rest } else { len };
                let pt = if reached { at(e) } else { b };
                if drawing {
                    cur.push(pt);
                }
                if !reached {
                    ph += e - s;
                } else if drawing {
                    ph = on;
                    out.push(std::mem::take(&mut cur));
                } else {
                    ph = 0.0;
                    cur.push(pt);
                }
                s = e;
            }
        }
        if cur.len() >= 2 {
            out.push(cur);
        }
    }
    out
}

/// The shapes of a stroke of polyline `pts`, `width` wide: a rectangle per segment, a pie
/// slice filling the outer side of each bend, and half disks as end caps (none when the
/// polyline closes on itself). They abut instead of overlapping where the outline runs, so
/// their coverages add up exactly along the edges.
fn polyline_shapes(pts: &[P], width: f64, out: &mut Vec<Vec<P>>) {
    let mut p: Vec<P> = Vec::with_capacity(pts.len());
    for &q in pts {
        if p.last()
            .is_none_or(|l: &P| (l.0 - q.0).hypot(l.1 - q.1) > 1e-9)
        {
            p.push(q);
        }
    }
    let h = width / 2.0;
    if p.len() == 1 {
        out.push(disk(p[0], h));
        return;
    }
    if p.is_empty() {
        return;
    }
    // Unit direction and left normal of each segment.
    let dirs: Vec<P> = p
        .windows(2)
        .map(|w| {
            let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            let len = dx.hypot(dy);
            (dx / len, dy / len)
        })
        .collect();
    let normal = |d: P| (-d.1, d.0);
    for (i, w) in p.windows(2).enumerate() {
        let n = normal(dirs[i]);
        let (nx, ny) = (n.0 * h, n.1 * h);
        out.push(vec![
            (w[0].0 + nx, w[0].1 + ny),
            (w[1].0 + nx, w[1].1 + ny),
            (w[1].0 - nx, w[1].1 - ny),
            (w[0].0 - nx, w[0].1 - ny),
        ]);
    }
    for i in 1..p.len() - 1 {
        join(p[i], dirs[i - 1], dirs[i], h, out);
    }
    let last = p.len() - 1;
    let closed = p.len() > 3 && (p[0].0 - p[last].0).hypot(p[0].1 - p[last].1) <= 1e-9;
    if closed {
        join(p[0], dirs[dirs.len() - 1], dirs[0], h, out);
    } else {
        let d0 = dirs[0];
        cap(p[0], (-d0.0, -d0.1), h, out);
        cap(p[last], dirs[dirs.len() - 1], h, out);
    }
}

/// The pie slice of radius `h` at `v` that fills the outer side of a bend from direction
/// `d1` to direction `d2`.
fn join(v: P, d1: P, d2: P, h: f64, out: &mut Vec<Vec<P>>) {
    let cross = d1.0 * d2.1 - d1.1 * d2.0;
    let dot = d1.0 * d2.0 + d1.1 * d2.1;
    if cross.abs() < 1e-9 && dot > 0.0 {
        return;
    }
    // Turning towards the left normal leaves the gap on the right, and the other way round.
    let s = if cross > 0.0 { -1.0 } else { 1.0 };
    let a1 = (s * -d1.1, s * d1.0);
    let a2 = (s * -d2.1, s * d2.0);
    let t1 = a1.1.atan2(a1.0);
    let mut dt = a2.1.atan2(a2.0) - t1;
    while dt > std::f64::consts::PI {
        dt -= std::f64::consts::TAU;
    }
    while dt < -std::f64::consts::PI {
        dt += std::f64::consts::TAU;
    }
    let steps = ((dt.abs() / (std::f64::consts::PI / 8.0)).ceil() as usize).max(1);
    let mut pie = Vec::with_capacity(steps + 2);
    pie.push(v);
    for k in 0..=steps {
        let t = t1 + dt * k as f64 / steps as f64;
        pie.push((v.0 + h * t.cos(), v.1 + h * t.sin()));
    }
    out.push(pie);
}

/// The half disk of radius `h` at `v` on the side of direction `d`.
fn cap(v: P, d: P, h: f64, out: &mut Vec<Vec<P>>) {
    let n = (-d.1, d.0);
    let steps = 8;
    let half = (0..=steps)
        .map(|k| {
            let t = std::f64::consts::PI * k as f64 / steps as f64;
            let (c, s) = (t.cos(), t.sin());
            (v.0 + h * (c * n.0 + s * d.0), v.1 + h * (c * n.1 + s * d.1))
        })
        .collect();
    out.push(half);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filled_square_covers_its_pixels_exactly() {
        let mut c = Canvas::new(20, 20);
        let sq = vec![(5.0, 5.0), (10.0, 5.0), (10.0, 10.0), (5.0, 10.0)];
        c.fill_shapes(&[sq], c.bounds(), [0, 0, 0], 1.0);
        let dark = c.pixels.iter().filter(|p| **p == [0, 0, 0]).count();
        let touched = c.pixels.iter().filter(|p| **p != WHITE).count();
        assert_eq!(dark, 25);
        assert_eq!(touched, 25);
    }

    #[test]
    fn overlapping_shapes_of_opposite_winding_do_not_cancel() {
        let mut c = Canvas::new(20, 20);
        let a = vec![(2.0, 2.0), (12.0, 2.0), (12.0, 12.0), (2.0, 12.0)];
        let b: Vec<P> = a.iter().rev().map(|p| (p.0 + 4.0, p.1 + 4.0)).collect();
        c.fill_shapes(&[a, b], c.bounds(), [0, 0, 0], 1.0);
        assert_eq!(c.get(9, 9), [0, 0, 0]);
        assert_eq!(c.get(3, 3), [0, 0, 0]);
        assert_eq!(c.get(15, 15), [0, 0, 0]);
    }

    #[test]
    fn shapes_are_cut_to_the_clip_rectangle() {
        let mut c = Canvas::new(30, 30);
        let big = vec![
            (-100.0, -100.0),
            (100.0, -100.0),
            (100.0, 100.0),
            (-100.0, 100.0),
        ];
        c.fill_shapes(&[big], Rect::new(10.0, 10.0, 20.0, 20.0), [0, 0, 0], 1.0);
        let dark = c.pixels.iter().filter(|p| **p != WHITE).count();
        assert_eq!(dark, 100);
        assert_eq!(c.get(10, 10), [0, 0, 0]);
        assert_eq!(c.get(9, 10), WHITE);
    }

    #[test]
    fn segment_clipping() {
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        let (a, b) = clip_segment((-5.0, 5.0), (15.0, 5.0), r).unwrap();
        assert_eq!((a, b), ((0.0, 5.0), (10.0, 5.0)));
        assert!(clip_segment((-5.0, -5.0), (-1.0, 20.0), r).is_none());
        assert!(clip_segment((0.0, f64::NAN), (1.0, 1.0), r).is_none());
    }

    #[test]
    fn strokes_have_an_even_edge() {
        // A polyline of many short segments with bends, and a straight line: the pixels along
        // their edges must not be darker at the joints than between them.
        let mut c = Canvas::new(200, 40);
        let zig: Vec<P> = (0..=40)
            .map(|i| {
                (
                    5.0 + i as f64 * 4.5,
                    20.3 + if i % 2 == 0 { 0.0 } else { 0.4 },
                )
            })
            .collect();
        c.stroke(&[zig], 2.0, false, c.bounds(), [0, 0, 0]);
        let (above, below) = (19, 21);
        for y in [above, below] {
            let v: Vec<u8> = (20..180).map(|x| c.get(x, y)[0]).collect();
            let (lo, hi) = (v.iter().min().unwrap(), v.iter().max().unwrap());
            assert!(hi - lo < 120, "row {y}: {lo}..{hi}");
        }
        let mut c = Canvas::new(60, 20);
        c.stroke(
            &[vec![(10.0, 10.25), (50.0, 10.25)]],
            2.0,
            false,
            c.bounds(),
            [0, 0, 0],
        );
        let edge: Vec<u8> = (12..49).map(|x| c.get(x, 11)[0]).collect();
        assert!(edge.iter().all(|v| *v == edge[0]), "{edge:?}");
        // The cap is no darker than the rest of the edge.
        assert!((8..12).all(|x| c.get(x, 11)[0] >= edge[0]));
    }

    #[test]
    fn dashes_leave_gaps() {
        let mut c = Canvas::new(100, 10);
        let line = vec![vec![(0.0, 5.0), (100.0, 5.0)]];
        c.stroke(&line, 2.0, true, c.bounds(), [0, 0, 0]);
        let row: Vec<bool> = (0..100).map(|x| c.get(x, 5) == [0, 0, 0]).collect();
        let on = row.iter().filter(|v| **v).count();
        assert!(on > 40 && on < 80, "{on}");
    }
}
