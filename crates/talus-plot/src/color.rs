//! Colours: the per-series palette, the sequential colour scale and small helpers.

/// An sRGB colour, one byte a channel.
pub(crate) type Rgb = [u8; 3];

pub(crate) const WHITE: Rgb = [255, 255, 255];
/// Text of titles and axis labels.
pub(crate) const INK: Rgb = [25, 25, 25];
/// Tick labels.
pub(crate) const INK_SOFT: Rgb = [55, 55, 55];
/// Plot frame and tick marks.
pub(crate) const FRAME: Rgb = [90, 90, 90];
/// Grid lines behind the data.
pub(crate) const GRID: Rgb = [228, 228, 228];
/// Cells and polygons whose value is missing (NaN, or not positive on a log scale).
pub(crate) const NO_VALUE: Rgb = [168, 168, 168];

/// Ten hand-picked colours that stay apart on white: blue, red, green, orange, purple, brown,
/// pink, teal, olive, dark grey.
const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
    [188, 189, 34],
    [100, 100, 100],
];

/// The colour of series (or bar group) number `index`.
pub(crate) fn series(index: usize) -> Rgb {
    if let Some(c) = PALETTE.get(index) {
        return *c;
    }
    // Past the palette: hues a golden angle apart, alternating two saturation/value levels,
    // so that every further series still gets a colour of its own.
    let k = index - PALETTE.len();
    let hue = (k as f64 * 137.507_764 + 15.0).rem_euclid(360.0);
    let (s, v) = if k % 2 == 1 {
        (0.55, 0.50)
    } else {
        (0.75, 0.70)
    };
    hsv(hue, s, v)
}

fn hsv(hue: f64, s: f64, v: f64) -> Rgb {
    let c = v * s;
    let h = hue / 60.0;
    let x = c * (1.0 - (h.rem_euclid(2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [to_byte(r + m), to_byte(g + m), to_byte(b + m)]
}

fn to_byte(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Nine stops of a perceptually ordered dark-violet → teal → yellow scale (the values of the
/// "viridis" map at t = 0, 1/8, …, 1), interpolated linearly in between.
const SCALE: [Rgb; 9] = [
    [68, 1, 84],
    [71, 45, 123],
    [59, 82, 139],
    [44, 114, 142],
    [33, 145, 140],
    [40, 174, 128],
    [94, 201, 98],
    [173, 220, 48],
    [253, 231, 37],
];

/// The colour at `t` in [0, 1] of the sequential colour scale (clamped outside; NaN gives the
/// no-value grey).
pub(crate) fn scale(t: f64) -> Rgb {
    if t.is_nan() {
        return NO_VALUE;
    }
    let t = t.clamp(0.0, 1.0) * (SCALE.len() - 1) as f64;
    let i = (t.floor() as usize).min(SCALE.len() - 2);
    let f = t - i as f64;
    let (a, b) = (SCALE[i], SCALE[i + 1]);
    let mix = |k: usize| to_byte((a[k] as f64 * (1.0 - f) + b[k] as f64 * f) / 255.0);
    [mix(0), mix(1), mix(2)]
}

/// `c` moved towards black by `amount` in [0, 1].
pub(crate) fn darken(c: Rgb, amount: f64) -> Rgb {
    let k = 1.0 - amount.clamp(0.0, 1.0);
    c.map(|v| (v as f64 * k).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_colours_are_distinct() {
        let colours: Vec<Rgb> = (0..60).map(series).collect();
        for i in 0..colours.len() {
            assert_ne!(colours[i], WHITE);
            assert_ne!(colours[i], NO_VALUE);
            for j in 0..i {
                assert_ne!(colours[i], colours[j], "series {i} and {j}");
            }
        }
    }

    #[test]
    fn scale_ends_and_nan() {
        assert_eq!(scale(0.0), SCALE[0]);
        assert_eq!(scale(1.0), SCALE[8]);
        assert_eq!(scale(-3.0), SCALE[0]);
        assert_eq!(scale(0.5), SCALE[4]);
        assert_eq!(scale(f64::NAN), NO_VALUE);
    }
}
