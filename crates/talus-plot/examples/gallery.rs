//! Writes one figure of each kind into a folder, to look at:
//! `cargo run --release -p talus-plot --example gallery -- DIR` (default: `gallery`).

use std::f64::consts::PI;
use std::path::PathBuf;
use talus_plot::{bars, heatmap, lines, polygons_with, stacked, Axes, ColorScale, Series, Style};

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "gallery".into()));
    std::fs::create_dir_all(&dir)?;
    let t: Vec<f64> = (0..=500).map(|i| i as f64 * 0.01).collect();

    // A heap collapsing: potential energy turned into kinetic energy, then dissipated.
    let potential: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, 1.2e5 * (1.0 - 0.6 * (1.0 - (-t).exp()))))
        .collect();
    let kinetic: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, 6.0e4 * t * (-t).exp() * (1.0 + 0.1 * (8.0 * t).sin())))
        .collect();
    let measured: Vec<(f64, f64)> = (0..=20)
        .map(|i| (i as f64 * 0.25, 4.0e4 + 2.0e3 * (i as f64).sin()))
        .collect();
    let axes = Axes::new("Energy of the heap", "Time (s)", "Energy (J)");
    let series = [
        Series::new("potential", potential, Style::Line),
        Series::new("kinetic", kinetic.clone(), Style::Dashed),
        Series::new("measured", measured, Style::Points),
    ];
    lines(&dir.join("lines.png"), &axes, &series)?;

    let layers = [
        Series::new("kinetic", kinetic, Style::Line),
        Series::new(
            "elastic",
            t.iter()
                .map(|&t| (t, 5.0e3 * (1.0 - (-3.0 * t).exp())))
                .collect(),
            Style::Line,
        ),
        Series::new(
            "friction",
            t.iter().map(|&t| (t, 4.0e4 * (1.0 - (-t).exp()))).collect(),
            Style::Line,
        ),
        Series::new(
            "damping",
            t.iter()
                .map(|&t| (t, 1.5e4 * (1.0 - (-0.7 * t).exp())))
                .collect(),
            Style::Dashed,
        ),
    ];
    stacked(
        &dir.join("stacked.png"),
        &Axes::new("Energy repartition", "Time (s)", "Energy (J)"),
        &layers,
    )?;

    let categories: Vec<String> = (0..15).map(|i| format!("{:.1}", i as f64 * 0.1)).collect();
    let groups: Vec<(String, Vec<f64>)> = [("friction", 1.0), ("damping", 0.45), ("rolling", 0.2)]
        .iter()
        .map(|&(name, k)| {
            (
                name.to_string(),
                (0..15)
                    .map(|i| k * 900.0 * (-(i as f64) / 5.0).exp())
                    .collect(),
            )
        })
        .collect();
    bars(
        &dir.join("bars.png"),
        &Axes::new(
            "Dissipation per slice",
            "Height of slice (m)",
            "Dissipated energy (J)",
        ),
        &categories,
        &groups,
    )?;

    let xs: Vec<f64> = (0..40).map(|i| 0.2 + i as f64 * 0.015).collect();
    let ys: Vec<f64> = (0..30).map(|i| 2.0e6 + i as f64 * 5.0e5).collect();
    let values: Vec<Vec<f64>> = ys
        .iter()
        .map(|&k| {
            xs.iter()
                .map(|&mu| {
                    let e = ((mu - 0.5) / 0.1).powi(2)
                        + ((k - 8.0e6) / 3.0e6).powi(2)
                        + 0.5 * (mu - 0.5) * (k - 8.0e6) / 1.0e6;
                    if e > 12.0 {
                        f64::NAN
                    } else {
                        1e-3 + 0.05 * e.abs()
                    }
                })
                .collect()
        })
        .collect();
    let heat_axes = Axes::new(
        "Calibration error",
        "Friction coefficient (-)",
        "Normal stiffness (N/m)",
    );
    heatmap(
        &dir.join("heatmap.png"),
        &heat_axes,
        &xs,
        &ys,
        &values,
        false,
    )?;
    heatmap(
        &dir.join("heatmap-log.png"),
        &heat_axes,
        &xs,
        &ys,
        &values,
        true,
    )?;

    // A side view of a brick heap sliding down a 45° slope (grey: no value), coloured by speed.
    let mut bricks: Vec<Vec<(f64, f64)>> = vec![vec![
        (0.0, 0.0),
        (6.0, 0.0),
        (6.0, 0.3),
        (3.0, 0.3),
        (0.0, 3.3),
    ]];
    let mut speed = vec![f64::NAN];
    let (l, h) = (0.22, 0.065);
    let (c45, s45) = ((PI / 4.0).cos(), (PI / 4.0).sin());
    for row in 0..10 {
        for col in 0..(14 - row) {
            // Along the slope from its foot, and up from its surface.
            let along = 0.6 + (col as f64 + 0.5 * (row % 2) as f64) * 0.235;
            let up = 0.035 + row as f64 * 0.068;
            let tilt = 0.06 * (((row * 31 + col * 7) % 11) as f64 - 5.0) / 5.0;
            let (cx, cy) = (3.0 - along * c45 + up * s45, 0.3 + along * s45 + up * c45);
            let a = -PI / 4.0 + tilt;
            let (c, sn) = (a.cos(), a.sin());
            let corners = [
                (-l / 2.0, -h / 2.0),
                (l / 2.0, -h / 2.0),
                (l / 2.0, h / 2.0),
                (-l / 2.0, h / 2.0),
            ];
            bricks.push(
                corners
                    .iter()
                    .map(|&(u, v)| (cx + u * c - v * sn, cy + u * sn + v * c))
                    .collect(),
            );
            speed.push(0.3 + 0.25 * row as f64 + 0.05 * col as f64);
        }
    }
    let scale = ColorScale {
        label: "Speed (m/s)".into(),
        ..ColorScale::default()
    };
    polygons_with(
        &dir.join("polygons.png"),
        &Axes::new("Side view at t = 1.2 s", "x (m)", "z (m)"),
        &bricks,
        &speed,
        &scale,
    )?;
    println!("figures written to {}", dir.display());
    Ok(())
}
