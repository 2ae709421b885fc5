//! End to end: the shipped sweep `scenarios/sweeps/laws-quick.ron` (four contact laws, two pours
//! each, 100 bricks) runs, shares one preparation per seed, and writes a consistent comparison.
//! Run in release: `cargo test --release --test sweep_laws -- --nocapture` (prints the table).

use std::path::{Path, PathBuf};
use talus::sweep::{sweep, SweepOptions};

#[test]
fn laws_quick_sweep_runs_end_to_end() {
    talus_plugins::link();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sweeps/laws-quick.ron");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep-laws-quick");
    let _ = std::fs::remove_dir_all(&out);
    let t0 = std::time::Instant::now();
    let opts = SweepOptions {
        out: Some(out.clone()),
        fresh: true,
        ..Default::default()
    };
    sweep(&file, &opts).expect("the sweep runs");
    println!("sweep wall time: {:.1} s", t0.elapsed().as_secs_f64());

    // One prepared packing per seed, copied unchanged into every run of that seed.
    let mut packings: Vec<_> = std::fs::read_dir(out.join("prepared"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    packings.sort();
    assert_eq!(
        packings,
        [
            "seed-2009-fabric.json",
            "seed-2009-fabric.md",
            "seed-2009.json",
            "seed-7-fabric.json",
            "seed-7-fabric.md",
            "seed-7.json"
        ]
    );
    // Each packing's fabric: 100 bricks in one layer, 36.5 mm apart, each resting on the box's
    // floor (some on a wall too), few touching another.
    for seed in [2009, 7] {
        let f: serde_json::Value = serde_json::from_slice(
            &std::fs::read(out.join(format!("prepared/seed-{seed}-fabric.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(f["bodies"], 100);
        let (z, on_supports) = (
            f["coordination"].as_f64().unwrap(),
            f["support_contacts"].as_f64().unwrap(),
        );
        assert!(z < 1.0, "seed {seed}: coordination {z}");
        assert!(
            (1.0..2.0).contains(&on_supports),
            "seed {seed}: {on_supports}"
        );
        assert_eq!(f["rattlers"], 0.0);
    }
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    for law in [
        "bilinear",
        "walton-braun",
        "spring-dashpot",
        "hertz-mindlin",
    ] {
        for seed in [2009, 7] {
            assert_eq!(
                read(out.join(format!("{law}-s{seed}/prepared.json"))),
                read(out.join(format!("prepared/seed-{seed}.json")))
            );
        }
    }
    assert_ne!(
        read(out.join("prepared/seed-2009.json")),
        read(out.join("prepared/seed-7.json"))
    );

    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    println!("{csv}\n{md}");
    // comparison.csv: the first column names the variant, the others are numbers whose
    // columns depend on the sweep, so a row is its fields by column name.
    type Row = std::collections::BTreeMap<String, String>;
    let table = talus_csv::parse::<Row>(&csv, "comparison.csv", Default::default()).unwrap();
    let name = &table.header[0];
    let rows: Vec<&Row> = table.rows.iter().collect();
    assert_eq!(rows.len(), 8);
    let num = |r: &Row, col: &str| -> f64 {
        r.get(col)
            .unwrap_or_else(|| panic!("no column {col}"))
            .parse()
            .unwrap_or_else(|e| panic!("{col}: {e}"))
    };
    for r in &rows {
        let variant = &r[name];
        // The shares of the four pair/mechanism columns sum to 100 %.
        let shares: f64 = table
            .header
            .iter()
            .filter(|h| h.starts_with("share_"))
            .map(|h| num(r, h))
            .sum();
        assert!(
            (shares - 100.0).abs() < 1e-2,
            "{variant}: shares sum to {shares}"
        );
        let dissipated = num(r, "dissipated_J");
        assert!(dissipated > 0.0, "{variant}");
        // Energy closes in every run.
        let err = num(r, "energy_balance_error");
        assert!(err < 1e-3, "{variant}: balance error {err}");
        // Deposit metrics from talus-report: finite, the spread W positive and of the box's
        // order (the box is 0.4 m wide), the mass still on the 45 deg slope at 0.15 s.
        let w = num(r, "W_cm");
        let x_cm = num(r, "X_CM_cm");
        assert!(w > 20.0 && w < 80.0, "{variant}: W = {w} cm");
        assert!(x_cm < 0.0, "{variant}: X_CM = {x_cm} cm");
    }
    // Same law, different seeds: different runs (the packings differ).
    assert_ne!(rows[0]["dissipated_J"], rows[1]["dissipated_J"]);
    for law in [
        "bilinear",
        "walton-braun",
        "spring-dashpot",
        "hertz-mindlin",
    ] {
        assert!(
            md.contains(&format!("| {law} | 2 |")),
            "{law} missing from comparison.md"
        );
    }
    // The effects of the other laws against the first variant, with their standard errors.
    assert!(md.contains("## Effects against `bilinear`"), "{md}");
    assert!(md.contains("| walton-braun | "), "{md}");
    for png in [
        "comparison-deposit.png",
        "comparison-angles.png",
        "comparison-dissipation.png",
        "comparison-spread.png",
    ] {
        let bytes = read(out.join(png));
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 2000, "{png}");
    }
    // The study figures: written, and readable (each decodes to an image of the figure size).
    for png in [
        "comparison-tornado.png",
        "comparison-outlines.png",
        "comparison-shares.png",
        "comparison-front.png",
    ] {
        let decoder = png::Decoder::new(std::io::Cursor::new(read(out.join(png))));
        let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{png}: {e}"));
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let frame = reader
            .next_frame(&mut pixels)
            .unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(
            frame.width >= 900 && frame.height >= 600,
            "{png}: {frame:?}"
        );
        // Not blank: some pixels are neither white nor grey (the data's colours).
        let coloured = pixels
            .chunks(3)
            .filter(|p| p.len() == 3 && (p[0] != p[1] || p[1] != p[2]))
            .count();
        assert!(coloured > 1000, "{png}: {coloured} coloured pixels");
    }
    // The tornado's numbers are the comparison's effects on L and R: each variant's mean minus
    // the first one's, with the standard error sqrt(s_v^2/n_v + s_b^2/n_b), recomputed here
    // from comparison.csv (whose values have 4 decimals: within 1e-3 cm), and the same as the
    // cells of comparison.md's table of effects (3 decimals).
    type Bar = std::collections::BTreeMap<String, String>;
    let tornado = std::fs::read_to_string(out.join("comparison-tornado.csv")).unwrap();
    let bars = talus_csv::parse::<Bar>(&tornado, "comparison-tornado.csv", Default::default())
        .unwrap()
        .rows;
    assert_eq!(
        bars.len(),
        3 * 2,
        "three laws against the base, L and R each"
    );
    let stats = |variant: &str, key: &str| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r["variant"] == variant)
            .map(|r| num(r, key))
            .collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var / n)
    };
    let effects_table = md.split("## Effects against").nth(1).unwrap();
    let header: Vec<&str> = effects_table
        .lines()
        .find(|l| l.starts_with("| variant"))
        .unwrap()
        .split('|')
        .map(str::trim)
        .collect();
    for b in &bars {
        let (variant, key) = (&b["variant"], &b["measure"]);
        let (effect, se): (f64, f64) = (
            b["effect_cm"].parse().unwrap(),
            b["standard_error_cm"].parse().unwrap(),
        );
        let ((mv, qv), (mb, qb)) = (stats(variant, key), stats("bilinear", key));
        assert!(
            (effect - (mv - mb)).abs() < 1e-3,
            "{variant} {key}: {effect}"
        );
        assert!(
            (se - (qv + qb).sqrt()).abs() < 1e-3,
            "{variant} {key}: se {se}"
        );
        let line = effects_table
            .lines()
            .find(|l| l.starts_with(&format!("| {variant} |")))
            .unwrap();
        let col = header.iter().position(|h| h == key).unwrap();
        let cell = line.split('|').map(str::trim).nth(col).unwrap();
        let mut parts = cell.trim_end_matches(" *").split(" +- ");
        let (d, s): (f64, f64) = (
            parts.next().unwrap().parse().unwrap(),
            parts.next().unwrap().parse().unwrap(),
        );
        assert!(
            (d - effect).abs() <= 5e-4 + 1e-9 && (s - se).abs() <= 5e-4 + 1e-9,
            "{cell}"
        );
    }

    // --emit: one standalone scenario per run, each valid, and the list for a job array.
    let emit = out.join("emitted");
    sweep(
        &file,
        &SweepOptions {
            emit: Some(emit.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let list = std::fs::read_to_string(emit.join("runs.txt")).unwrap();
    assert_eq!(list.lines().count(), 8);
    for name in list.lines() {
        let loaded = talus_scenario::load(&emit.join(format!("{name}.ron"))).unwrap();
        loaded.build().unwrap();
    }
    let hm = std::fs::read_to_string(emit.join("hertz-mindlin-s7.ron")).unwrap();
    assert!(
        hm.contains("law: \"hertz-mindlin\"")
            && hm.contains("random_orientation_seed: 7")
            && !hm.contains("law: \"bilinear\", params: (kn: 1e5, en2: 0.53")
    );
}
