//! The synthetic valley (scenarios/valley-20000.ron, docs/geometry.md "The valley") reduced to
//! 48 blocks of the same law, released 0.9 to 2.8 m above the lower valley (x = -28 m, where
//! the thalweg's gradient is 0.2): the same raster file, laws, time step and observers. `talus
//! run` takes them to rest; the energy budget closes, every block rests on the raster inside
//! its extent, and the ground's (block-support) dissipation is booked.

mod common;

use talus_scenario::terrainfile::{read_ascii_grid, Grid};

/// Height (m) of the raster's triangles under (x, z): the grid's square cut into its two
/// triangles as `Grid::triangles` cuts it, (p00, p01, p10) and (p10, p01, p11).
fn ground(g: &Grid, x: f64, z: f64) -> f64 {
    let (fx, fz) = ((x - g.origin.0) / g.cell, (z - g.origin.1) / g.cell);
    let (c, r) = (fx.floor() as usize, fz.floor() as usize);
    let (u, v) = (fx - c as f64, fz - r as f64);
    let h = |dr: usize, dc: usize| g.values[(r + dr) * g.cols + c + dc].expect("data");
    let (h00, h10, h01, h11) = (h(0, 0), h(0, 1), h(1, 0), h(1, 1));
    if u + v <= 1.0 {
        h00 + u * (h10 - h00) + v * (h01 - h00)
    } else {
        h11 + (1.0 - u) * (h01 - h11) + (1.0 - v) * (h10 - h11)
    }
}

#[test]
fn a_reduced_valley_comes_to_rest_on_the_raster_with_its_budget_closed() {
    talus_plugins::link();
    let raster = common::scenario_path("terrain/valley-200x100.asc");
    let file = format!("file: {:?}", raster.display().to_string());
    let edits = [
        ("count: 20000", "count: 48"),
        ("forms: 64", "forms: 8"),
        (
            "origin: (-135.0, 67.029286, -11.4), spacing: (0.95, 0.95, 0.95),\n               \
             counts: (50, 16, 25), frame: AxisAngle(axis: (0.0, 0.0, 1.0), degrees: -39.922110)",
            "origin: (-28.0, 3.7, -1.425), spacing: (0.95, 0.95, 0.95), counts: (4, 3, 4)",
        ),
        ("duration: 60.0", "duration: 5.0"),
        // 48 blocks of about 50 kg: a mean speed of 2 cm/s is about 0.5 J.
        (
            "stop_at_rest: (kinetic_energy: 200.0, after_s: 10.0)",
            "stop_at_rest: (kinetic_energy: 0.5, after_s: 1.0)",
        ),
        ("file: \"terrain/valley-200x100.asc\"", file.as_str()),
    ];
    let path = common::scenario_path("valley-20000.ron");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "`{from}` not in valley-20000.ron");
        text = text.replace(from, to);
    }
    let dir = std::env::temp_dir().join(format!("talus-valley-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("valley-48.ron");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let code = talus::run::run(
        &scenario,
        &talus::run::RunOptions {
            out: Some(out.clone()),
            quiet: true,
            ..Default::default()
        },
    );
    // The watchdog (overlaps, energy, speeds) stops a run that fails a check.
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["at_rest"], true, "{summary}");

    // The budget: the largest |potential + kinetic + stored + dissipated - initial| over the
    // run, over the energy released. Measured 2.1e-4 (docs/geometry.md), the same on any thread
    // count; the tolerance is five times that: a change of the integration or of the ledger
    // that costs more is caught.
    let err = summary["energy_balance_error"].as_f64().unwrap();
    assert!(err < 1e-3, "energy balance error {err}");

    // The ground's dissipation is booked: the granite-ground pair holds normal and friction
    // losses, and most of the total (the blocks fall onto the ground; few touch each other).
    let (mut ground_j, mut total_j) = (0.0, 0.0);
    for d in summary["final_budget"]["dissipation"].as_array().unwrap() {
        let (n, f) = (
            d["normal"].as_f64().unwrap(),
            d["friction"].as_f64().unwrap(),
        );
        total_j += n + f + d.get("rolling").and_then(|r| r.as_f64()).unwrap_or(0.0);
        let pair: Vec<&str> = d["materials"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_str().unwrap())
            .collect();
        if pair.contains(&"ground") {
            assert!(n > 0.0 && f > 0.0, "ground losses {n} J, {f} J");
            ground_j += n + f;
        }
    }
    assert!(
        ground_j > 0.5 * total_j,
        "ground {ground_j} J of {total_j} J dissipated"
    );

    // Every block rests on the raster, inside its extent: its centre above the triangles by
    // more than the terrain's 0.02 m rounding (nothing went through) and by less than 2 m (two
    // bounding diameters of the largest block: on the ground or on a block that is).
    let grid = read_ascii_grid(&std::fs::read_to_string(&raster).unwrap()).unwrap();
    let (x0, z0) = grid.origin;
    let (x1, z1) = (
        x0 + (grid.cols - 1) as f64 * grid.cell,
        z0 + (grid.rows - 1) as f64 * grid.cell,
    );
    let frames = talus_obs_frames::list_frames(&out).unwrap();
    let shapes = talus_obs_frames::read_shapes(&out).unwrap();
    let last = talus_obs_frames::read_frame(&frames[frames.len() - 1].path).unwrap();
    let blocks = talus_report::deposit::bricks(&last, &shapes).unwrap();
    assert_eq!(blocks.len(), 48);
    for b in &blocks {
        let [x, y, z] = b.centre;
        assert!(
            x > x0 && x < x1 && z > z0 && z < z1,
            "block {} at ({x}, {z}) outside the raster",
            b.id
        );
        let above = y - ground(&grid, x, z);
        assert!(
            above > 0.02 && above < 2.0,
            "block {} rests {above} m above the ground",
            b.id
        );
    }
}
