//! Tests on hand-made frames whose deposit measurements are known exactly.

use super::*;
use deposit::CellGrid;
use talus_obs_frames::{format_frame, FrameRow, ShapeRecord, ShapesFile};

/// Half sizes of the test brick's core (m): 31 x 8 x 15 mm outer with the 1 mm radius, its long
/// side along X, its thin side along Y (lying flat), its width along Z.
const CORE: [f64; 3] = [0.0145, 0.003, 0.0065];
const RADIUS: f64 = 0.001;
const MASS: f64 = 0.00625;

fn brick_shape() -> ShapeRecord {
    let mut vertices = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                vertices.push([sx * CORE[0], sy * CORE[1], sz * CORE[2]]);
            }
        }
    }
    // Vertex index = 4 ix + 2 iy + iz; faces counter-clockwise from outside.
    let faces = vec![
        vec![0, 1, 3, 2], // -x
        vec![4, 6, 7, 5], // +x
        vec![0, 4, 5, 1], // -y
        vec![2, 3, 7, 6], // +y
        vec![0, 2, 6, 4], // -z
        vec![1, 5, 7, 3], // +z
    ];
    ShapeRecord {
        vertices,
        faces,
        free_edges: Vec::new(),
        radius: RADIUS,
        terrain_smooth_angle: None,
    }
}

fn row(id: u32, p: [f64; 3], v: [f64; 3]) -> FrameRow {
    FrameRow {
        id,
        position: p,
        orientation: [1.0, 0.0, 0.0, 0.0],
        velocity: v,
        angular_velocity: [0.0; 3],
    }
}

/// The final state: a block of 10 x 3 x 20 bricks lying flat and touching on the board (X from
/// 0.0845 to 0.3945 m, Y from 0 to 0.024 m, Z from -0.15 to 0.15 m), then one brick far ahead.
fn final_rows() -> Vec<FrameRow> {
    let mut rows = Vec::new();
    for i in 0..10 {
        for j in 0..3 {
            for k in 0..20 {
                let id = rows.len() as u32;
                rows.push(row(
                    id,
                    [
                        0.1 + i as f64 * 0.031,
                        0.004 + j as f64 * 0.008,
                        -0.1425 + k as f64 * 0.015,
                    ],
                    [0.0; 3],
                ));
            }
        }
    }
    let id = rows.len() as u32;
    rows.push(row(id, [1.0, 0.004, 0.0], [0.0; 3]));
    rows
}

/// The initial state: every brick 1.2 m back along X and 1.3 m up, moving at 0.5 m/s.
fn initial_rows() -> Vec<FrameRow> {
    final_rows()
        .into_iter()
        .map(|r| {
            let p = r.position;
            row(r.id, [p[0] - 1.2, p[1] + 1.3, p[2]], [0.5, 0.0, 0.0])
        })
        .collect()
}

fn shapes(n: usize) -> ShapesFile {
    ShapesFile {
        format: talus_obs_frames::SHAPES_FORMAT.into(),
        version: 1,
        shapes: vec![brick_shape()],
        body_id: Vec::new(),
        body_shape: vec![0; n],
        body_mass: vec![MASS; n],
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn a_known_block_gives_its_table_2_numbers_and_the_far_brick_is_excluded() {
    let fr = final_rows();
    let sh = shapes(fr.len());
    let fin = deposit::bricks(&fr, &sh).unwrap();
    let ini = deposit::bricks(&initial_rows(), &sh).unwrap();
    let centres: Vec<[f64; 3]> = fin.iter().map(|b| b.centre).collect();
    let kept = deposit::select(&centres, &DepositCriterion::default());
    assert_eq!(kept.iter().filter(|&&k| !k).count(), 1);
    assert!(
        !kept[600],
        "the brick 0.6 m ahead of the block is not deposit"
    );
    let d = deposit::measure(&ini, &fin, &kept, paper::BASELINE_TOP_POINT, 45.0).unwrap();
    // Exact up to rounding: the outline extremes are core vertex + radius.
    let tol = 1e-9;
    assert!(close(d.l_cm, 31.0, tol), "L {}", d.l_cm);
    assert!(close(d.r_cm, 39.45, tol), "R {}", d.r_cm);
    assert!(close(d.w_cm, 30.0, tol), "W {}", d.w_cm);
    assert!(close(d.h_cm, 2.4, tol), "H {}", d.h_cm);
    assert!(close(d.x_cm_cm, 23.95, tol), "X_CM {}", d.x_cm_cm);
    let phi_cm = (1.3f64 / 1.2).atan().to_degrees();
    assert!(close(d.phi_cm_deg, phi_cm, 1e-9), "phi_CM {}", d.phi_cm_deg);
    let phi_ap = (1.424f64 / (0.3945 + 1.424)).atan().to_degrees();
    assert!(close(d.phi_ap_deg, phi_ap, 1e-9), "phi_ap {}", d.phi_ap_deg);
    assert_eq!((d.bricks_kept, d.bricks_excluded), (600, 1));

    // With everything kept, the far brick sets R and L.
    let all = vec![true; fin.len()];
    let d = deposit::measure(&ini, &fin, &all, paper::BASELINE_TOP_POINT, 45.0).unwrap();
    assert!(close(d.r_cm, 101.55, tol) && close(d.l_cm, 101.55 - 8.45, tol));
}

#[test]
fn the_paper_s_runout_gives_the_paper_s_fahrboeschung() {
    // physics.md: R = 0.824 m from the rear bottom edge gives 32.35 deg.
    let one = vec![row(0, [0.824 - 0.0155, 0.004, 0.0], [0.0; 3])];
    let sh = shapes(1);
    let b = deposit::bricks(&one, &sh).unwrap();
    let d = deposit::measure(&b, &b, &[true], paper::BASELINE_TOP_POINT, 45.0).unwrap();
    assert!(close(d.r_cm, 82.4, 1e-9));
    assert!(close(d.phi_ap_deg, 32.35, 0.01), "phi_ap {}", d.phi_ap_deg);
}

#[test]
fn a_second_large_lobe_is_kept_and_small_groups_are_not() {
    // Lobe A: 50 points in a line 1 cm apart; lobe B: 20 points 2 m away; 3 isolated points.
    let mut p: Vec<[f64; 3]> = (0..50).map(|k| [k as f64 * 0.01, 0.0, 0.0]).collect();
    p.extend((0..20).map(|k| [2.0 + k as f64 * 0.01, 0.0, 0.0]));
    p.extend([[5.0, 0.0, 0.0], [5.2, 0.0, 0.0], [5.4, 0.0, 0.0]]);
    let labels = deposit::components(&p, 0.02);
    assert_eq!(labels.iter().max(), Some(&4), "two lobes and three singles");
    let c = DepositCriterion {
        link_m: 0.02,
        min_cluster_fraction: 0.2,
    };
    let kept = deposit::select(&p, &c);
    assert_eq!(kept.iter().filter(|&&k| k).count(), 70);
    let c = DepositCriterion {
        link_m: 0.02,
        min_cluster_fraction: 0.5,
    };
    assert_eq!(
        deposit::select(&p, &c).iter().filter(|&&k| k).count(),
        50,
        "only the largest lobe when the second is below the fraction"
    );
    // Links are strict: points exactly link_m apart are not linked.
    let q = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]];
    assert_ne!(deposit::components(&q, 0.5)[1], 0);
}

#[test]
fn outlines_of_cells_are_closed_loops_with_holes_reversed() {
    // A 3 x 2 block of cells of 0.1 m.
    let pts: Vec<(f64, f64)> = (0..3)
        .flat_map(|i| (0..2).map(move |j| (0.05 + 0.1 * i as f64, 0.05 + 0.1 * j as f64)))
        .collect();
    let g = CellGrid::from_points(&pts, 0.1);
    assert_eq!(g.count(), 6);
    let loops = g.loops();
    assert_eq!(loops.len(), 1);
    let l = &loops[0];
    assert_eq!(l.len(), 5, "four corners and the first again: {l:?}");
    let area = |l: &[(f64, f64)]| {
        l.windows(2)
            .map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1)
            .sum::<f64>()
            / 2.0
    };
    assert!(close(area(l), 0.06, 1e-12), "counter-clockwise 0.3 x 0.2");
    // A ring of 8 cells around an empty one: an outer loop and a hole.
    let ring: Vec<(f64, f64)> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .filter(|&(i, j)| (i, j) != (1, 1))
        .map(|(i, j)| (0.05 + 0.1 * i as f64, 0.05 + 0.1 * j as f64))
        .collect();
    let loops = CellGrid::from_points(&ring, 0.1).loops();
    assert_eq!(loops.len(), 2);
    let mut areas: Vec<f64> = loops.iter().map(|l| area(l)).collect();
    areas.sort_by(f64::total_cmp);
    assert!(close(areas[0], -0.01, 1e-12) && close(areas[1], 0.09, 1e-12));
    // Closing fills the hole.
    let closed = CellGrid::from_points(&ring, 0.1).closed();
    assert_eq!(closed.count(), 9);
    assert_eq!(closed.loops().len(), 1);
}

#[test]
fn the_thickness_profile_follows_the_block() {
    let fr = final_rows();
    let sh = shapes(fr.len());
    let fin = deposit::bricks(&fr, &sh).unwrap();
    let centres: Vec<[f64; 3]> = fin.iter().map(|b| b.centre).collect();
    let kept = deposit::select(&centres, &DepositCriterion::default());
    let prof = deposit::thickness_profile(&fin, &kept, 0.02, 0.1, 45.0);
    let full: Vec<&(f64, f64)> = prof.iter().filter(|p| p.1.is_finite()).collect();
    assert!(full.len() >= 10);
    assert!(full.iter().all(|p| close(p.1, 0.024, 1e-9)), "{prof:?}");
    // Bins of 2 cm from X = 0.10 m: the first centred at 0.11 m, the last at 0.37 m.
    assert!(close(prof[0].0, 0.11, 1e-9) && close(prof[prof.len() - 1].0, 0.37, 1e-9));
}

/// A run folder with every file the observers write, for a 0.2 s run of the block above.
fn synthetic_run(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("talus-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("frames")).unwrap();
    let ini = initial_rows();
    let fin = final_rows();
    let mid: Vec<FrameRow> = ini
        .iter()
        .zip(&fin)
        .map(|(a, b)| {
            let p: [f64; 3] = std::array::from_fn(|d| 0.5 * (a.position[d] + b.position[d]));
            row(a.id, p, [2.0, -1.0, 0.1])
        })
        .collect();
    let mut index = String::from("time_s,file\n");
    for (t, rows) in [(0.0, &ini), (0.1, &mid), (0.2, &fin)] {
        let name = talus_obs_frames::frame_file_name(t);
        std::fs::write(dir.join("frames").join(&name), format_frame(rows)).unwrap();
        index += &format!("{t},{name}\n");
    }
    std::fs::write(dir.join("frames/index.csv"), index).unwrap();
    std::fs::write(
        dir.join("frames/shapes.json"),
        serde_json::to_string(&shapes(fin.len())).unwrap(),
    )
    .unwrap();
    let mut energy = String::from(
        "time_s,potential_J,kinetic_x_J,kinetic_y_J,kinetic_z_J,kinetic_rotation_J,\
         stored_elastic_J,dissipated_normal_brick_brick_J,dissipated_friction_brick_brick_J,\
         dissipated_normal_brick_forex_J,dissipated_friction_brick_forex_J,dissipated_total_J,\
         balance_error_J\n",
    );
    for k in 0..=20 {
        let t = k as f64 * 0.01;
        let s = t / 0.2;
        // 10 J fall: kinetic up then down, dissipation shares 60/25/10/5 %.
        let kin = 4.0 * s * (1.0 - s);
        let diss = 10.0 * s - kin;
        energy += &format!(
            "{t},{},{},{},0,0,0,{},{},{},{},{},{}\n",
            10.0 * (1.0 - s),
            0.8 * kin,
            0.2 * kin,
            0.10 * diss,
            0.25 * diss,
            0.05 * diss,
            0.60 * diss,
            diss,
            1e-4 * s
        );
    }
    std::fs::write(dir.join("energy.csv"), energy).unwrap();
    let mut table = talus_obs_slices::SliceTable::new(-1.6, 1.2, 0.1).unwrap();
    table.add(-0.55, true, 0.5, 5.0);
    table.add(0.05, false, 1.0, 2.5);
    std::fs::write(dir.join("slices.csv"), table.to_csv()).unwrap();
    let mut front = format!("{}\n", talus_obs_front::HEADER);
    for k in 0..=20 {
        let t = k as f64 * 0.01;
        front += &format!(
            "{t},{},{}\n",
            -0.2 + 3.0 * t,
            if k == 0 { f64::NAN } else { 3.0 }
        );
    }
    std::fs::write(dir.join("front.csv"), front).unwrap();
    std::fs::write(
        dir.join("summary.json"),
        r#"{"scenario": "synthetic-block", "bodies": 601, "dt": 1e-5, "steps": 20000,
            "wall_s": 12.5, "threads": 2, "energy_balance_error": 1e-5}"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("assumptions.md"),
        "# Assumptions of `synthetic-block`\n\n- A block laid by hand, nothing poured.\n",
    )
    .unwrap();
    dir
}

#[test]
fn report_on_a_synthetic_run_writes_every_file() {
    let dir = synthetic_run("all");
    let s = report(&dir).unwrap();
    for f in [
        "deposit.json",
        "deposit-outline-plan.csv",
        "deposit-outline-side.csv",
        "deposit-profile.csv",
        "fig5-side-00000.png",
        "fig5-plan-00200.png",
        "fig5-side-00200.png",
        "fig6a-plan.png",
        "fig6a-side.png",
        "fig6b-front.png",
        "fig8-energy.png",
        "fig9-slices.png",
        "report.md",
        "report.html",
    ] {
        let p = dir.join(f);
        assert!(p.is_file(), "{f} missing");
        assert!(s.files.contains(&p), "{f} not listed");
        if f.ends_with(".png") {
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{f} is not a PNG");
        }
    }
    let dep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("deposit.json")).unwrap()).unwrap();
    for key in [
        "L_cm",
        "R_cm",
        "W_cm",
        "H_cm",
        "X_CM_cm",
        "phi_cm_deg",
        "phi_ap_deg",
        "criterion",
        "bricks_kept",
        "bricks_excluded",
    ] {
        assert!(dep.get(key).is_some(), "deposit.json lacks {key}");
    }
    assert!(close(dep["R_cm"].as_f64().unwrap(), 39.45, 1e-9));
    assert_eq!(dep["bricks_excluded"].as_u64(), Some(1));
    // The block is far from the experiment's deposit: L, R, W miss; phi_CM misses too.
    assert!(!s.targets_met);
    assert_eq!(s.verdicts[0].pass, Some(false));
    let shares = s.dissipation_percent.unwrap();
    for (got, want) in shares.iter().zip([60.0, 25.0, 10.0, 5.0]) {
        assert!(close(*got, want, 1e-6), "{shares:?}");
    }
    assert!(close(s.balance_error_fraction.unwrap(), 1e-5, 1e-9));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("- A block laid by hand, nothing poured."),
        "assumptions verbatim"
    );
    assert!(md.contains("| L (cm) | 93.0 | 88.2 | 31.0 |"), "{md}");
    assert!(md.contains("![") && md.contains("fig9-slices.png"));
    assert!(
        md.contains("| 601 | 0.00001 | 20000 | 12.5 | 2 |"),
        "cost table"
    );
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("data:image/png;base64,iVBORw0KGgo"),
        "embedded PNG"
    );
    assert!(!html.contains("src=\"fig"), "no image left as a file link");
    assert!(html.contains("A block laid by hand"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_without_the_optional_files_says_so_and_without_frames_fails() {
    let dir = synthetic_run("bare");
    for f in ["energy.csv", "slices.csv", "front.csv", "assumptions.md"] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    let s = report(&dir).unwrap();
    assert!(s.dissipation_percent.is_none());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("No energy.csv") && md.contains("No front.csv"));
    assert!(md.contains("No assumptions.md"));
    std::fs::remove_dir_all(dir.join("frames")).unwrap();
    assert!(report(&dir).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn summary_json_may_move_the_top_point() {
    let dir = synthetic_run("top");
    std::fs::write(
        dir.join("summary.json"),
        r#"{"scenario": "x", "top_point_m": [-0.5, 0.5], "slope_deg": 45.0}"#,
    )
    .unwrap();
    let s = report(&dir).unwrap();
    let want = (0.5f64 / (0.3945 + 0.5)).atan().to_degrees();
    assert!(close(s.deposit.phi_ap_deg, want, 1e-9));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn snapshots_are_the_frames_nearest_each_multiple_of_the_interval_and_the_last() {
    let t: Vec<f64> = (0..=15).map(|k| k as f64 * 0.1).collect();
    assert_eq!(pick_frames(&t, 0.3), vec![0, 3, 6, 9, 12, 15]);
    let t: Vec<f64> = (0..=8).map(|k| k as f64 * 0.1).collect();
    assert_eq!(pick_frames(&t, 0.3), vec![0, 3, 6, 8]);
    assert_eq!(pick_frames(&t[..3], 0.0), vec![0, 1, 2]);
    // Frames sparser than the interval: each frame once.
    assert_eq!(pick_frames(&[0.0, 1.0, 2.0], 0.3), vec![0, 1, 2]);
}

#[test]
fn damaged_inputs_are_reported_with_their_file_and_line_not_taken_for_missing_ones() {
    let dir = synthetic_run("damaged");
    let energy = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
    // Cut in the middle of the last number: the torn row is named, not read as a value.
    std::fs::write(dir.join("energy.csv"), &energy[..energy.len() - 4]).unwrap();
    let err = report(&dir).unwrap_err();
    let rows = energy.lines().count();
    assert!(
        err.contains("energy.csv") && err.contains(&format!("line {rows}")),
        "{err}"
    );
    // A NaN in a row.
    let mut lines: Vec<String> = energy.lines().map(String::from).collect();
    let mut fields: Vec<&str> = lines[2].split(',').collect();
    fields[1] = "NaN";
    lines[2] = fields.join(",");
    std::fs::write(dir.join("energy.csv"), lines.join("\n") + "\n").unwrap();
    let err = report(&dir).unwrap_err();
    assert!(err.contains("line 3, field 2: NaN"), "{err}");
    std::fs::write(dir.join("energy.csv"), &energy).unwrap();
    // A summary cut short.
    std::fs::write(
        dir.join("summary.json"),
        "{\"scenario\": \"synthetic-block\", \"dt\": 1e-",
    )
    .unwrap();
    let err = report(&dir).unwrap_err();
    assert!(
        err.contains("summary.json:1:") && err.contains("cut short"),
        "{err}"
    );
}
