//! What the page replays, read from a run folder and packed compactly: the frames (positions
//! quantised to 16 bits over the bricks' extent, orientations to 16 bits per component, speeds
//! and dissipated energies as 32-bit floats, all little-endian and base64), the brick shapes and
//! the supports.

use crate::supports::{read_supports, SupportView};
use base64::Engine as _;
use serde::Serialize;
use std::path::Path;
use talus_core::snapshot::ShapeRecord;
use talus_obs_frames::{list_frames, read_frame, read_shapes};

/// Format name of the page's data.
pub const FORMAT: &str = "talus-view";
/// Format version of the page's data.
pub const VERSION: u32 = 1;
/// Largest magnitude of a quantised value: positions and quaternion components map onto
/// `[-QMAX, QMAX]`.
pub const QMAX: f64 = 32767.0;
/// Name of the per-body dissipation file (observer `body-dissipation`) in the run folder.
pub const DISSIPATION_FILE: &str = "body-dissipation.csv";
/// Decades of dissipated energy the colour scale spans below the largest value.
pub const DISSIPATION_DECADES: f64 = 3.0;

/// Positions of every body in every frame, quantised: `x = offset + (q + QMAX) * step`.
#[derive(Clone, Debug, Serialize)]
pub struct QuantisedPositions {
    /// Smallest coordinate of each axis over the run (m).
    pub offset: [f64; 3],
    /// Quantisation step of each axis (m): the resolution of the page.
    pub step: [f64; 3],
    /// `i16` per coordinate, frame-major then body then axis, base64.
    pub data: String,
}

/// Speeds of the centres of mass, frame-major (`f32`, m/s, base64), and the top of the scale.
#[derive(Clone, Debug, Serialize)]
pub struct Speeds {
    /// Speed at the top of the colour scale (m/s): the 99th percentile over bodies and frames,
    /// so that a few ejected bricks do not wash the scale out.
    pub range: f64,
    /// `f32` per body and frame, base64.
    pub data: String,
}

/// Energy each brick dissipated since the start of the run (normal and friction, J).
#[derive(Clone, Debug, Serialize)]
pub struct Dissipation {
    /// The file it comes from, relative to the run folder, and how frames are matched.
    pub source: String,
    /// Bottom of the (log) colour scale (J).
    pub low: f64,
    /// Largest value over bodies and frames (J), the top of the scale.
    pub max: f64,
    /// `f32` per body and frame, base64.
    pub data: String,
}

/// The page's data (serialised as JSON into the page).
#[derive(Clone, Debug, Serialize)]
pub struct ViewData {
    /// Always [`FORMAT`].
    pub format: &'static str,
    /// Always [`VERSION`].
    pub version: u32,
    /// The scenario's name (from `summary.json`) or the run folder's.
    pub name: String,
    /// Body ids ([`talus_core::BodyId`]) of the free bodies, ascending.
    pub ids: Vec<u32>,
    /// Index in `shapes` of each body's shape.
    pub body_shape: Vec<u32>,
    /// The free bodies' shapes (principal frame, m).
    pub shapes: Vec<ShapeRecord>,
    /// Simulated time of each frame (s).
    pub times: Vec<f64>,
    /// Centres of mass (m).
    pub position: QuantisedPositions,
    /// Orientation quaternions `[w, i, j, k]` times [`QMAX`], `i16`, base64.
    pub orientation: String,
    /// `u8` per body and frame (1: the body is in the frame), base64; absent when every body is
    /// in every frame.
    pub present: Option<String>,
    /// Speeds.
    pub speed: Speeds,
    /// Dissipated energy per brick, when the run wrote it.
    pub dissipation: Option<Dissipation>,
    /// The supports, with their motion.
    pub supports: Vec<SupportView>,
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Reads the run folder `run_dir`: frames and shapes (required), supports from its checkpoints,
/// dissipation from [`DISSIPATION_FILE`] when present.
pub fn read_run(run_dir: &Path) -> Result<ViewData, String> {
    let shapes = read_shapes(run_dir)?;
    let ids: Vec<u32> = if shapes.body_id.is_empty() {
        (0..shapes.body_shape.len() as u32).collect()
    } else {
        shapes.body_id.clone()
    };
    let n = ids.len();
    let entries = list_frames(run_dir)?;
    let times: Vec<f64> = entries.iter().map(|e| e.time).collect();
    // rows[f][b]: the state of body b in frame f, if it is there.
    let mut rows = Vec::with_capacity(entries.len());
    for e in &entries {
        let mut frame = vec![None; n];
        for r in read_frame(&e.path)? {
            let b = shapes.index_of(r.id).ok_or_else(|| {
                format!(
                    "{}: body id {} is not listed in frames/shapes.json",
                    e.path.display(),
                    r.id
                )
            })?;
            frame[b] = Some(r);
        }
        rows.push(frame);
    }
    let present_rows = || rows.iter().flatten().flatten();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for r in present_rows() {
        for k in 0..3 {
            lo[k] = lo[k].min(r.position[k]);
            hi[k] = hi[k].max(r.position[k]);
        }
    }
    if !lo[0].is_finite() {
        return Err(format!(
            "{}: no body in any frame: nothing to replay",
            run_dir.join("frames").display()
        ));
    }
    let step: [f64; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / (2.0 * QMAX)).max(1e-12));
    let mut pos = Vec::with_capacity(rows.len() * n * 6);
    let mut quat = Vec::with_capacity(rows.len() * n * 8);
    let mut present = Vec::with_capacity(rows.len() * n);
    let mut speed = Vec::with_capacity(rows.len() * n * 4);
    let mut speeds = Vec::new();
    for r in rows.iter().flatten() {
        present.push(r.is_some() as u8);
        let (p, q, v) = r.map_or(([0.0; 3], [1.0, 0.0, 0.0, 0.0], 0.0), |r| {
            (r.position, r.orientation, r.speed())
        });
        for k in 0..3 {
            let x = if r.is_some() {
                ((p[k] - lo[k]) / step[k]).round() - QMAX
            } else {
                0.0
            };
            pos.extend_from_slice(&(x.clamp(-QMAX, QMAX) as i16).to_le_bytes());
        }
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt().max(1e-300);
        for c in q {
            quat.extend_from_slice(&((c / norm * QMAX).round() as i16).to_le_bytes());
        }
        speed.extend_from_slice(&(v as f32).to_le_bytes());
        if r.is_some() {
            speeds.push(v);
        }
    }
    speeds.sort_by(f64::total_cmp);
    let p99 = speeds[((speeds.len() - 1) as f64 * 0.99).round() as usize];
    let name = std::fs::read_to_string(run_dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("scenario")?.as_str().map(str::to_string))
        .unwrap_or_else(|| {
            run_dir
                .file_name()
                .map_or("run".into(), |f| f.to_string_lossy().into())
        });
    Ok(ViewData {
        format: FORMAT,
        version: VERSION,
        name,
        body_shape: ids
            .iter()
            .map(|&id| shapes.shape_of(id).unwrap_or(0))
            .collect(),
        ids: ids.clone(),
        shapes: shapes.shapes.clone(),
        position: QuantisedPositions {
            offset: lo,
            step,
            data: b64(&pos),
        },
        orientation: b64(&quat),
        present: present.contains(&0).then(|| b64(&present)),
        speed: Speeds {
            // A still run still gets a scale (1 mm/s).
            range: p99.max(1e-3),
            data: b64(&speed),
        },
        dissipation: read_dissipation(run_dir, &ids, &times)?,
        supports: read_supports(run_dir, times[0])?,
        times,
    })
}

/// The cumulated dissipation (J) of each body at each frame time: the last sample of
/// [`DISSIPATION_FILE`] at or before the frame (0 before the first); `None` without the file.
fn read_dissipation(
    run_dir: &Path,
    ids: &[u32],
    times: &[f64],
) -> Result<Option<Dissipation>, String> {
    let path = run_dir.join(DISSIPATION_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    /// A row of the file: time (s), body id, energies (J).
    #[derive(serde::Deserialize)]
    struct Row {
        time_s: f64,
        body: u32,
        #[serde(rename = "normal_J")]
        normal: f64,
        #[serde(rename = "friction_J")]
        friction: f64,
    }
    let expect = talus_csv::Expect {
        header: Some("time_s,body,normal_J,friction_J"),
        finite: true,
    };
    let table = talus_csv::parse::<Row>(&text, &path.display().to_string(), expect)?;
    // samples: (time, [energy per body]) in file order, which is time order.
    let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
    let index: std::collections::HashMap<u32, usize> =
        ids.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    for (row, line) in table.rows.iter().zip(&table.lines) {
        if samples.last().is_none_or(|s| s.0 != row.time_s) {
            if samples.last().is_some_and(|s| s.0 > row.time_s) {
                return Err(format!(
                    "{}: line {line}: time goes backwards",
                    path.display()
                ));
            }
            samples.push((row.time_s, vec![0.0; ids.len()]));
        }
        // Supports (and bodies the frames never had) have no brick to colour.
        if let Some(&b) = index.get(&row.body) {
            samples.last_mut().expect("pushed above").1[b] = row.normal + row.friction;
        }
    }
    let mut data = Vec::with_capacity(times.len() * ids.len() * 4);
    let mut max = 0.0f64;
    for &t in times {
        // Times in the two files are printed to different digits: match within 1 us.
        let sample = samples.iter().rev().find(|s| s.0 <= t + 1e-6);
        for b in 0..ids.len() {
            let e = sample.map_or(0.0, |s| s.1[b]);
            max = max.max(e);
            data.extend_from_slice(&(e as f32).to_le_bytes());
        }
    }
    let max = max.max(1e-12);
    Ok(Some(Dissipation {
        source: format!("{DISSIPATION_FILE}, last sample at or before each frame"),
        low: max * 10f64.powf(-DISSIPATION_DECADES),
        max,
        data: b64(&data),
    }))
}
