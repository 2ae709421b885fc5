//! Text from the embedded DejaVu Sans font (fonts/LICENSE-DejaVu.txt): measuring, and drawing
//! horizontally or turned a quarter anticlockwise (for y-axis labels).

use crate::canvas::Canvas;
use crate::color::Rgb;
use ab_glyph::{point, Font, FontRef, GlyphId, PxScale, ScaleFont};
use std::sync::OnceLock;

static FONT_DATA: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        FontRef::try_from_slice(FONT_DATA).expect("the embedded DejaVu Sans font parses")
    })
}

/// Horizontal placement of a text relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical placement of a text relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum VAlign {
    /// The top of capitals and digits at the anchor.
    Top,
    /// The middle of capitals and digits at the anchor.
    Middle,
}

/// The font scale that makes the em square `size` pixels tall.
fn scale(size: f64) -> PxScale {
    let f = font();
    let upem = f.units_per_em().unwrap_or(2048.0);
    PxScale::from(size as f32 * f.height_unscaled() / upem)
}

/// Height of capitals and digits, in pixels, at em size `size`.
pub(crate) fn cap_height(size: f64) -> f64 {
    // DejaVu Sans: capitals are 1493 units of 2048 tall.
    size * 1493.0 / 2048.0
}

/// Depth of descenders below the baseline, in pixels, at em size `size`.
pub(crate) fn descent(size: f64) -> f64 {
    -(font().as_scaled(scale(size)).descent() as f64)
}

/// Height a line of text takes, from the top of capitals to the bottom of descenders.
pub(crate) fn line_height(size: f64) -> f64 {
    cap_height(size) + descent(size)
}

/// Glyphs of `text` with their pen positions along the baseline, and the advance width.
fn layout(text: &str, size: f64) -> (Vec<(GlyphId, f32)>, f32) {
    let f = font().as_scaled(scale(size));
    let mut pen = 0.0f32;
    let mut prev: Option<GlyphId> = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for ch in text.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            pen += f.kern(p, id);
        }
        glyphs.push((id, pen));
        pen += f.h_advance(id);
        prev = Some(id);
    }
    (glyphs, pen)
}

/// Width of `text` in pixels at em size `size`.
pub(crate) fn width(text: &str, size: f64) -> f64 {
    layout(text, size).1 as f64
}

/// Coverage of a line of text: `w` × `h` values, the baseline at row `baseline`, the pen
/// starting at column 1.
struct Bitmap {
    w: usize,
    h: usize,
    baseline: f64,
    advance: f64,
    cov: Vec<f32>,
}

fn render(text: &str, size: f64) -> Bitmap {
    let f = font().as_scaled(scale(size));
    let (glyphs, advance) = layout(text, size);
    let ascent = f.ascent().ceil() as usize;
    let descent = (-f.descent()).ceil() as usize;
    let w = advance.ceil() as usize + 4;
    let h = ascent + descent + 4;
    let baseline = ascent as f32 + 2.0;
    let mut cov = vec![0.0f32; w * h];
    for (id, x) in glyphs {
        let glyph = id.with_scale_and_position(scale(size), point(1.0 + x, baseline));
        if let Some(outline) = font().outline_glyph(glyph) {
            let b = outline.px_bounds();
            outline.draw(|gx, gy, c| {
                let x = b.min.x as i64 + gx as i64;
                let y = b.min.y as i64 + gy as i64;
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    let v = &mut cov[y as usize * w + x as usize];
                    *v = (*v + c).min(1.0);
                }
            });
        }
    }
    Bitmap {
        w,
        h,
        baseline: baseline as f64,
        advance: advance as f64,
        cov,
    }
}

/// The baseline offset below the anchor for a vertical alignment.
fn baseline_offset(v: VAlign, size: f64) -> f64 {
    match v {
        VAlign::Top => cap_height(size),
        VAlign::Middle => cap_height(size) / 2.0,
    }
}

fn along_offset(h: HAlign, advance: f64) -> f64 {
    match h {
        HAlign::Left => 0.0,
        HAlign::Center => -advance / 2.0,
        HAlign::Right => -advance,
    }
}

/// Draws `text` at em size `size` with its anchor at (`x`, `y`).
pub(crate) fn draw(
    canvas: &mut Canvas,
    x: f64,
    y: f64,
    text: &str,
    size: f64,
    color: Rgb,
    h: HAlign,
    v: VAlign,
) {
    if text.is_empty() {
        return;
    }
    let bm = render(text, size);
    // Whole pixels, so that glyph stems stay as crisp as the rasteriser drew them.
    let left = (x + along_offset(h, bm.advance)).round() as i64 - 1;
    let top = (y + baseline_offset(v, size) - bm.baseline).round() as i64;
    for by in 0..bm.h {
        for bx in 0..bm.w {
            let c = bm.cov[by * bm.w + bx];
            if c > 0.0 {
                canvas.blend(left + bx as i64, top + by as i64, color, c);
            }
        }
    }
}

/// Draws `text` turned a quarter anticlockwise (reading upwards). `h` places it along its own
/// direction relative to `y`, `v` across it relative to `x` (`Top` puts the tops of the
/// letters at `x`).
pub(crate) fn draw_vertical(
    canvas: &mut Canvas,
    x: f64,
    y: f64,
    text: &str,
    size: f64,
    color: Rgb,
    h: HAlign,
    v: VAlign,
) {
    if text.is_empty() {
        return;
    }
    let bm = render(text, size);
    // Bitmap column bx goes up from the start; bitmap row by goes right (top of letters left).
    let start = (y - along_offset(h, bm.advance)).round() as i64 + 1;
    let left = (x + baseline_offset(v, size) - bm.baseline).round() as i64;
    for by in 0..bm.h {
        for bx in 0..bm.w {
            let c = bm.cov[by * bm.w + bx];
            if c > 0.0 {
                canvas.blend(left + by as i64, start - bx as i64, color, c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::WHITE;

    #[test]
    fn the_embedded_font_has_the_glyphs_of_unit_labels() {
        for ch in "Energy (J) E_k θ ° m² µs −0.5 ×10³ Δt"
            .chars()
            .filter(|c| !c.is_whitespace())
        {
            assert_ne!(font().glyph_id(ch).0, 0, "no glyph for {ch:?}");
        }
    }

    #[test]
    fn text_is_drawn_and_measured() {
        let mut c = Canvas::new(200, 40);
        draw(
            &mut c,
            10.0,
            20.0,
            "Time (s)",
            16.0,
            [0, 0, 0],
            HAlign::Left,
            VAlign::Middle,
        );
        let inked: Vec<(usize, usize)> = (0..40)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) != WHITE)
            .collect();
        assert!(inked.len() > 100);
        let xmax = inked.iter().map(|p| p.0).max().unwrap() as f64;
        let w = width("Time (s)", 16.0);
        assert!((xmax - 10.0 - w).abs() < 3.0, "{xmax} {w}");
        let ymin = inked.iter().map(|p| p.1).min().unwrap() as f64;
        assert!(
            (ymin - (20.0 - cap_height(16.0) / 2.0)).abs() < 2.5,
            "{ymin}"
        );
    }

    #[test]
    fn vertical_text_reads_upwards() {
        let mut c = Canvas::new(40, 200);
        draw_vertical(
            &mut c,
            20.0,
            100.0,
            "Height (m)",
            16.0,
            [0, 0, 0],
            HAlign::Center,
            VAlign::Middle,
        );
        let rows: Vec<usize> = (0..200)
            .filter(|&y| (0..40).any(|x| c.get(x, y) != WHITE))
            .collect();
        let extent = (rows.last().unwrap() - rows[0]) as f64;
        let w = width("Height (m)", 16.0);
        assert!((extent - w).abs() < 4.0, "{extent} {w}");
        let mid = (rows.last().unwrap() + rows[0]) as f64 / 2.0;
        assert!((mid - 100.0).abs() < 3.0, "{mid}");
    }
}
