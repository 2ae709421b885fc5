//! The page's data read back: what the browser decodes must be the run's state to the stated
//! resolution. (The page itself is tested in a browser by `viewer/test.sh`.)

use super::*;
use base64::Engine as _;
use data::{read_run, QMAX};
use std::path::PathBuf;
use talus_obs_frames::{format_frame, FrameRow, ShapesFile, SHAPES_FORMAT};

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-view-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("frames")).unwrap();
    d
}

fn row(id: u32, x: f64, q: [f64; 4], vx: f64) -> FrameRow {
    FrameRow {
        id,
        position: [x, 0.5 * x + 0.01, -0.2 * x],
        orientation: q,
        velocity: [vx, 0.0, -2.0 * vx],
        angular_velocity: [0.0; 3],
    }
}

/// A run of two bricks (ids 4 and 9) in three frames; body 9 has left by the last one.
fn write_run(dir: &Path) -> Vec<Vec<FrameRow>> {
    let brick = talus_core::snapshot::ShapeRecord {
        vertices: vec![
            [-0.01, -0.005, -0.003],
            [0.01, 0.005, 0.003],
            [0.01, -0.005, 0.003],
        ],
        faces: vec![vec![0, 1, 2]],
        free_edges: vec![],
        radius: 0.001,
        terrain_smooth_angle: None,
    };
    let shapes = ShapesFile {
        format: SHAPES_FORMAT.into(),
        version: 2,
        shapes: vec![brick],
        body_id: vec![4, 9],
        body_shape: vec![0, 0],
        body_mass: vec![0.006, 0.006],
    };
    let f = dir.join("frames");
    std::fs::write(
        f.join("shapes.json"),
        serde_json::to_string(&shapes).unwrap(),
    )
    .unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let frames = vec![
        vec![
            row(4, -1.0, [1.0, 0.0, 0.0, 0.0], 0.0),
            row(9, -0.9, [h, 0.0, h, 0.0], 0.0),
        ],
        vec![
            row(4, -0.5, [0.6, 0.8, 0.0, 0.0], 1.5),
            row(9, -0.3, [0.0, 0.0, 0.0, 1.0], 2.0),
        ],
        vec![row(4, 0.25, [0.5, 0.5, 0.5, 0.5], 0.25)],
    ];
    let mut index = String::from("time_s,file\n");
    for (k, rows) in frames.iter().enumerate() {
        let name = format!("frame-{:05}.csv", 100 * k);
        std::fs::write(f.join(&name), format_frame(rows)).unwrap();
        index += &format!("{:.9},{name}\n", 0.1 * k as f64);
    }
    std::fs::write(f.join("index.csv"), index).unwrap();
    frames
}

fn bytes(b64: &str) -> Vec<u8> {
    base64::engine::general_purpose::STANDARD
        .decode(b64)
        .unwrap()
}

fn i16s(b64: &str) -> Vec<i16> {
    bytes(b64)
        .chunks(2)
        .map(|c| i16::from_le_bytes([c[0], c[1]]))
        .collect()
}

fn f32s(b64: &str) -> Vec<f32> {
    bytes(b64)
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn decoded_states_are_the_frames_to_the_quantisation_step() {
    let dir = folder("roundtrip");
    let frames = write_run(&dir);
    let d = read_run(&dir).unwrap();
    assert_eq!((d.ids.clone(), d.times.len()), (vec![4, 9], 3));
    let (pos, quat) = (i16s(&d.position.data), i16s(&d.orientation));
    let speed = f32s(&d.speed.data);
    let present = bytes(
        d.present
            .as_deref()
            .expect("body 9 is missing from frame 2"),
    );
    assert_eq!(present, [1, 1, 1, 1, 1, 0]);
    for (f, rows) in frames.iter().enumerate() {
        for r in rows {
            let b = d.ids.iter().position(|&id| id == r.id).unwrap();
            let k = f * 2 + b;
            for a in 0..3 {
                let x = d.position.offset[a] + (pos[3 * k + a] as f64 + QMAX) * d.position.step[a];
                // Rounding to the nearest level: half a step, plus the file's 1 um printing.
                assert!(
                    (x - r.position[a]).abs() <= 0.5 * d.position.step[a] + 1e-6,
                    "frame {f} body {} axis {a}: {x} against {}",
                    r.id,
                    r.position[a]
                );
            }
            for c in 0..4 {
                let q = quat[4 * k + c] as f64 / QMAX;
                // Half a level of 1/32767, plus the file's 1e-8 printing.
                assert!((q - r.orientation[c]).abs() <= 0.5 / QMAX + 1e-8);
            }
            // f32 keeps 7 digits of the speed (m/s).
            assert!((speed[k] as f64 - r.speed()).abs() <= 1e-6 * r.speed().max(1.0));
        }
    }
    // Two bricks spread over 1.25 m along X: 1.25 m / 65534 levels.
    assert!((d.position.step[0] - 1.25 / (2.0 * QMAX)).abs() < 1e-12);
    assert!(d.dissipation.is_none() && d.supports.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dissipation_at_a_frame_is_the_last_sample_at_or_before_it() {
    let dir = folder("dissipation");
    write_run(&dir);
    // Samples at 0.05 s and 0.1 s (frames at 0, 0.1, 0.2 s); id 1 is a support, ignored.
    std::fs::write(
        dir.join(data::DISSIPATION_FILE),
        "time_s,body,normal_J,friction_J\n0.050000,4,1e-3,2e-3\n0.050000,1,5,5\n\
         0.100000,4,2e-3,3e-3\n0.100000,9,1e-4,0\n",
    )
    .unwrap();
    let d = read_run(&dir).unwrap();
    let diss = d.dissipation.expect("the file is there");
    let e = f32s(&diss.data);
    // Body 9 has left by frame 2 (not drawn), but its energy stays what it was at 0.1 s.
    let want = [0.0, 0.0, 5e-3, 1e-4, 5e-3, 1e-4];
    for (got, want) in e.iter().zip(want) {
        assert!((*got as f64 - want).abs() <= 1e-7 * want, "{e:?}");
    }
    assert!((diss.max - 5e-3).abs() < 1e-15 && (diss.low - 5e-6).abs() < 1e-15);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_dissipation_line_is_named() {
    let dir = folder("bad");
    write_run(&dir);
    std::fs::write(
        dir.join(data::DISSIPATION_FILE),
        "time_s,body,normal_J,friction_J\n0.1,4,1e-3\n",
    )
    .unwrap();
    let e = read_run(&dir).unwrap_err();
    assert!(e.contains("body-dissipation.csv: line 2: 3 fields"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn script_text_cannot_close_the_page_elements_early() {
    let html = assemble(
        "a</script>b",
        r#"{"name":"x</SCRIPT>"}"#,
        "let s = '</script>';",
    );
    // The two script elements the page has, and no other end tag of one.
    assert_eq!(html.matches("</script>").count(), 2, "{html}");
    assert!(html.contains(r#"x<\/SCRIPT>"#) && html.contains(r"'<\/script>'"));
    assert!(html.contains("<title>a&lt;/script&gt;b: replay</title>"));
}

#[test]
fn without_the_script_the_page_says_how_to_build_it() {
    let dir = folder("nobundle");
    write_run(&dir);
    match bundle() {
        None => assert_eq!(page(&dir).unwrap_err(), BUILD_HINT),
        Some(_) => {
            let p = page(&dir).unwrap();
            assert_eq!((p.bricks, p.frames), (2, 3));
            assert!(p.html.contains("id=\"talus-run\""));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
