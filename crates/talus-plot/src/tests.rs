//! Renders every kind of figure to a temporary folder and reads the PNG back.

use super::*;
use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;

/// A folder removed when dropped (kept when TALUS_PLOT_KEEP is set, to look at the figures).
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("talus-plot-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }

    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("TALUS_PLOT_KEEP").is_some() {
            eprintln!("figures kept in {}", self.0.display());
            return;
        }
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A decoded 8-bit RGB image.
struct Image {
    width: usize,
    height: usize,
    pixels: Vec<[u8; 3]>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder = png::Decoder::new(BufReader::new(File::open(path).unwrap()));
        let mut reader = decoder.read_info().expect("a valid PNG header");
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).expect("valid PNG data");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let pixels = buf[..info.buffer_size()]
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Image {
            width: info.width as usize,
            height: info.height as usize,
            pixels,
        }
    }

    fn non_white(&self) -> usize {
        self.pixels
            .iter()
            .filter(|p| **p != [255, 255, 255])
            .count()
    }

    fn count(&self, c: [u8; 3], tol: u8) -> usize {
        self.pixels
            .iter()
            .filter(|p| (0..3).all(|k| p[k].abs_diff(c[k]) <= tol))
            .count()
    }

    /// Bounding box (x0, y0, x1, y1), inclusive, of the pixels of colour `c` left of column
    /// `x_end`.
    fn bbox(&self, c: [u8; 3], x_end: usize) -> (usize, usize, usize, usize) {
        let mut b = (usize::MAX, usize::MAX, 0, 0);
        for (i, p) in self.pixels.iter().enumerate() {
            let (x, y) = (i % self.width, i / self.width);
            if *p == c && x < x_end {
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
            }
        }
        b
    }
}

/// `c` at opacity `a` over white, as the canvas blends it.
fn over_white(c: [u8; 3], a: f32) -> [u8; 3] {
    c.map(|v| (255.0 * (1.0 - a) + v as f32 * a).round() as u8)
}

fn axes(title: &str) -> Axes {
    Axes::new(title, "Time (s)", "Energy (J)")
}

fn wave(n: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64 * 10.0;
            (t, f(t))
        })
        .collect()
}

#[test]
fn lines_render_every_style_in_its_colour() {
    let dir = TempDir::new("lines");
    let path = dir.path("lines.png");
    let series = [
        Series::new(
            "kinetic",
            wave(400, |t| (t * 0.8).sin() * 3.0 + 4.0),
            Style::Line,
        ),
        Series::new("potential", wave(400, |t| 8.0 - 0.5 * t), Style::Dashed),
        Series::new("measured", wave(25, |t| 2.0 + 0.2 * t), Style::Points),
    ];
    lines(&path, &axes("Energy budget"), &series).unwrap();
    let img = Image::read(&path);
    assert_eq!((img.width as u32, img.height as u32), FIGURE_SIZE);
    assert!(img.non_white() > 10_000, "{}", img.non_white());
    for i in 0..3 {
        let n = img.count(series_color(i), 0);
        assert!(n > 60, "series {i}: {n} pixels of its colour");
    }
    assert_eq!(dir.files(), vec!["lines.png"], "no temporary file left");
}

#[test]
fn stacked_layers_are_filled() {
    let dir = TempDir::new("stacked");
    let path = dir.path("stacked.png");
    let series = [
        Series::new("elastic", wave(100, |t| 1.0 + 0.1 * t), Style::Line),
        Series::new("friction", wave(60, |t| 0.5 * t), Style::Line),
        Series::new("damping", vec![(2.0, 0.0), (8.0, 3.0)], Style::Dashed),
    ];
    stacked(&path, &axes("Energy repartition"), &series).unwrap();
    let img = Image::read(&path);
    assert_eq!((img.width as u32, img.height as u32), FIGURE_SIZE);
    for i in 0..3 {
        let fill = over_white(series_color(i), 0.78);
        let n = img.count(fill, 1);
        assert!(n > 2000, "layer {i}: {n} pixels of its fill");
    }
}

#[test]
fn bars_show_each_group() {
    let dir = TempDir::new("bars");
    let path = dir.path("bars.png");
    let categories: Vec<String> = (0..12).map(|i| format!("{:.1}", i as f64 * 0.1)).collect();
    let groups: Vec<(String, Vec<f64>)> = ["friction", "damping", "plastic"]
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let v = (0..12)
                .map(|i| ((i + 1) * (j + 2)) as f64 * if i == 5 { -0.5 } else { 1.0 })
                .collect();
            (name.to_string(), v)
        })
        .collect();
    let a = Axes::new(
        "Dissipation per slice",
        "Height (m)",
        "Dissipated energy (J)",
    );
    bars(&path, &a, &categories, &groups).unwrap();
    let img = Image::read(&path);
    assert_eq!((img.width as u32, img.height as u32), FIGURE_SIZE);
    for j in 0..3 {
        let n = img.count(series_color(j), 0);
        assert!(n > 1000, "group {j}: {n} pixels");
    }
}

#[test]
fn heatmap_spans_the_scale_and_greys_nan() {
    let dir = TempDir::new("heatmap");
    let xs: Vec<f64> = (0..30).map(|i| 0.1 + i as f64 * 0.03).collect();
    let ys: Vec<f64> = (0..20).map(|i| 1e5 * (1.0 + i as f64)).collect();
    let values: Vec<Vec<f64>> = ys
        .iter()
        .enumerate()
        .map(|(iy, _)| {
            (0..xs.len())
                .map(|ix| {
                    if ix == 3 && iy == 4 {
                        f64::NAN
                    } else {
                        1e-3 * (1.0 + ((ix * iy) as f64)).powf(1.5)
                    }
                })
                .collect()
        })
        .collect();
    let a = Axes::new(
        "Calibration error",
        "Friction coefficient (-)",
        "Normal stiffness (N/m)",
    );
    for log in [false, true] {
        let path = dir.path(&format!("heat-{log}.png"));
        heatmap(&path, &a, &xs, &ys, &values, log).unwrap();
        let img = Image::read(&path);
        assert_eq!((img.width as u32, img.height as u32), FIGURE_SIZE);
        assert!(
            img.count(color::NO_VALUE, 0) > 100,
            "the NaN cell and its swatch are grey"
        );
        // The lowest and highest values' colours, in the cells and at the ends of the colour bar.
        assert!(img.count(scale_color(0.0), 2) > 200);
        assert!(img.count(scale_color(1.0), 2) > 30);
    }
}

#[test]
fn polygons_keep_the_aspect_ratio() {
    let dir = TempDir::new("polygons");
    let path = dir.path("polygons.png");
    // A unit square at value 0 and a long flat board at value 1 over a 3 × 1 box.
    let square = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let board = vec![(1.5, 0.0), (3.0, 0.0), (3.0, 0.2), (1.5, 0.2)];
    let mut polys = vec![square, board];
    let mut values = vec![0.0, 1.0];
    // Small bricks in between, all shades, and one without a value.
    for i in 0..20 {
        let x = 1.5 + 0.075 * i as f64;
        polys.push(vec![(x, 0.4), (x + 0.07, 0.4), (x + 0.07, 0.45), (x, 0.45)]);
        values.push(if i == 7 {
            f64::NAN
        } else {
            (i + 1) as f64 / 21.0
        });
    }
    let a = Axes::new("Side view", "x (m)", "z (m)");
    polygons(&path, &a, &polys, &values).unwrap();
    let img = Image::read(&path);
    assert!(
        img.width <= POLYGONS_WIDTH as usize && img.width > 1100,
        "{}",
        img.width
    );
    assert!(img.height > 300 && img.height < 700, "{}", img.height);
    // The square's inside is exactly the low end of the scale; its edge is darker.
    // (Left of the colour bar, whose lower end has that colour too.)
    let (x0, y0, x1, y1) = img.bbox(scale_color(0.0), img.width - 150);
    let (w, h) = ((x1 - x0) as f64, (y1 - y0) as f64);
    assert!(
        w > 200.0 && (w - h).abs() <= 2.0,
        "square drawn {w} × {h} px"
    );
    assert!(img.count(scale_color(1.0), 0) > 1000);
    assert!(img.count(color::NO_VALUE, 0) > 20);
}

#[test]
fn tall_and_flat_data_stay_in_bounds() {
    let dir = TempDir::new("extremes");
    let tall = vec![vec![(0.0, 0.0), (0.1, 0.0), (0.1, 10.0), (0.0, 10.0)]];
    let flat = vec![vec![(0.0, 0.0), (10.0, 0.0), (10.0, 0.05), (0.0, 0.05)]];
    for (name, polys) in [("tall", tall), ("flat", flat)] {
        let path = dir.path(&format!("{name}.png"));
        polygons(&path, &Axes::default(), &polys, &[1.0]).unwrap();
        let img = Image::read(&path);
        assert!(
            img.width <= 1250 && img.height <= 1600,
            "{name}: {} × {}",
            img.width,
            img.height
        );
        assert!(
            img.count(scale_color(0.5), 0) > 50,
            "{name}: the polygon is drawn"
        );
    }
}

#[test]
fn degenerate_data_still_give_a_figure() {
    let dir = TempDir::new("degenerate");
    let a = axes("");
    let cases: Vec<(&str, Vec<Series>)> = vec![
        ("none", vec![]),
        (
            "one-point",
            vec![Series::new("p", vec![(1.0, 1.0)], Style::Line)],
        ),
        (
            "all-nan",
            vec![Series::new(
                "nan",
                vec![(f64::NAN, 1.0), (2.0, f64::NAN)],
                Style::Points,
            )],
        ),
        (
            "huge",
            vec![Series::new(
                "big",
                vec![(0.0, -1e300), (1.0, 1e300), (2.0, f64::INFINITY)],
                Style::Dashed,
            )],
        ),
        (
            "gap",
            vec![Series::new(
                "gap",
                vec![
                    (0.0, 0.0),
                    (1.0, 1.0),
                    (f64::NAN, 0.0),
                    (2.0, 0.0),
                    (3.0, 1.0),
                ],
                Style::Line,
            )],
        ),
    ];
    for (name, series) in &cases {
        for kind in ["lines", "stacked"] {
            let path = dir.path(&format!("{kind}-{name}.png"));
            if kind == "lines" {
                lines(&path, &a, series).unwrap();
            } else {
                stacked(&path, &a, series).unwrap();
            }
            let img = Image::read(&path);
            assert_eq!((img.width as u32, img.height as u32), FIGURE_SIZE);
            assert!(img.non_white() > 1000, "{kind} {name}: axes are drawn");
        }
    }
    bars(&dir.path("bars-empty.png"), &a, &[], &[]).unwrap();
    heatmap(
        &dir.path("heat-1.png"),
        &a,
        &[1.0],
        &[2.0],
        &[vec![f64::NAN]],
        true,
    )
    .unwrap();
    polygons(&dir.path("poly-empty.png"), &a, &[], &[]).unwrap();
    assert!(dir.files().iter().all(|f| f.ends_with(".png")));
}

#[test]
fn many_series_get_distinct_colours_and_a_legend_outside() {
    let dir = TempDir::new("many");
    let path = dir.path("many.png");
    let series: Vec<Series> = (0..14)
        .map(|i| {
            Series::new(
                format!("run {i}"),
                wave(50, |t| i as f64 + (t + i as f64).sin()),
                Style::Line,
            )
        })
        .collect();
    lines(&path, &axes("Fourteen runs"), &series).unwrap();
    let img = Image::read(&path);
    for i in 0..14 {
        assert!(img.count(series_color(i), 0) > 20, "series {i}");
    }
    // The legend sits right of the plot: its swatches are beyond x = 700.
    let swatch_columns = (700..img.width)
        .filter(|&x| (0..img.height).any(|y| img.pixels[y * img.width + x] == series_color(13)))
        .count();
    assert!(swatch_columns > 20, "{swatch_columns}");
}

#[test]
fn long_records_render() {
    let dir = TempDir::new("long");
    let path = dir.path("long.png");
    let n = 400_000;
    let points: Vec<(f64, f64)> = (0..n)
        .map(|i| (i as f64 * 1e-4, ((i * 7919) % 1000) as f64 * 1e-3))
        .collect();
    let start = std::time::Instant::now();
    lines(
        &path,
        &axes("Noise"),
        &[Series::new("noise", points, Style::Line)],
    )
    .unwrap();
    assert!(start.elapsed().as_secs_f64() < 20.0);
    let img = Image::read(&path);
    assert!(img.count(series_color(0), 0) > 50_000);
}

#[test]
fn the_paper_s_brick_count_renders() {
    // 6300 bricks of 0.22 × 0.065 m side by side on a 15 × 6 m plane: the size of the
    // reference case, in plan view.
    let dir = TempDir::new("bricks");
    let path = dir.path("bricks.png");
    let (mut polys, mut values) = (Vec::new(), Vec::new());
    for i in 0..6300 {
        let (x, y) = ((i % 60) as f64 * 0.25, (i / 60) as f64 * 0.1);
        polys.push(vec![
            (x, y),
            (x + 0.22, y),
            (x + 0.22, y + 0.065),
            (x, y + 0.065),
        ]);
        values.push((i % 97) as f64);
    }
    let start = std::time::Instant::now();
    polygons(
        &path,
        &Axes::new("Plan view", "x (m)", "y (m)"),
        &polys,
        &values,
    )
    .unwrap();
    assert!(start.elapsed().as_secs_f64() < 20.0);
    let img = Image::read(&path);
    assert!(img.non_white() > 200_000, "{}", img.non_white());
}

#[test]
fn bad_input_is_refused_and_writes_nothing() {
    let dir = TempDir::new("bad");
    let a = axes("bad");
    let invalid = |r: io::Result<()>| r.unwrap_err().kind() == io::ErrorKind::InvalidInput;
    let mut reversed = a.clone();
    reversed.x_range = Some((1.0, 0.0));
    assert!(invalid(lines(&dir.path("1.png"), &reversed, &[])));
    let cats = vec!["a".to_string(), "b".to_string()];
    assert!(invalid(bars(
        &dir.path("2.png"),
        &a,
        &cats,
        &[("g".into(), vec![1.0])]
    )));
    assert!(invalid(heatmap(
        &dir.path("3.png"),
        &a,
        &[0.0, 1.0],
        &[0.0],
        &[vec![1.0]],
        false
    )));
    assert!(invalid(heatmap(
        &dir.path("4.png"),
        &a,
        &[0.0, 2.0, 1.0],
        &[0.0],
        &[vec![1.0; 3]],
        false
    )));
    assert!(invalid(polygons(
        &dir.path("5.png"),
        &a,
        &[vec![(0.0, 0.0)]],
        &[]
    )));
    let log_range = ColorScale {
        log: true,
        range: Some((0.0, 1.0)),
        ..ColorScale::default()
    };
    assert!(invalid(polygons_with(
        &dir.path("6.png"),
        &a,
        &[],
        &[],
        &log_range
    )));
    assert!(dir.files().is_empty());
}

#[test]
fn files_are_replaced_atomically() {
    let dir = TempDir::new("atomic");
    let path = dir.path("fig.png");
    std::fs::write(&path, b"old").unwrap();
    lines(
        &path,
        &axes("new"),
        &[Series::new("a", wave(10, |t| t), Style::Line)],
    )
    .unwrap();
    assert_eq!(Image::read(&path).width as u32, FIGURE_SIZE.0);
    assert_eq!(dir.files(), vec!["fig.png"]);
    // Into a folder that does not exist: an error, and nothing anywhere.
    let missing = dir.path("nope").join("fig.png");
    assert!(lines(&missing, &axes("x"), &[]).is_err());
    assert_eq!(dir.files(), vec!["fig.png"]);
}
