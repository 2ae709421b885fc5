//! The supports of a run (boards, walls, gates) for the page, from the checkpoints in its folder:
//! frames hold free bodies only.

use serde::Serialize;
use std::path::Path;
use talus_core::snapshot::ShapeRecord;

/// The checkpoints read for supports, latest state first: `final.json` (the end), the periodic
/// `checkpoint.json`, and `prepared.json` (the packing at the start of the run), which alone
/// still has a support that the run removed (a gate).
pub const SNAPSHOTS: [&str; 3] = ["final.json", "checkpoint.json", "prepared.json"];

/// A support as the page draws it: a rigid motion at constant velocity from a known state,
/// drawn until its removal time.
#[derive(Clone, Debug, Serialize)]
pub struct SupportView {
    /// The scenario's name of the support.
    pub name: String,
    /// Its shape (shape frame, m).
    pub shape: ShapeRecord,
    /// Simulated time of the state below (s).
    pub time: f64,
    /// Position of the shape's origin at `time` (m).
    pub position: [f64; 3],
    /// Orientation `[w, i, j, k]` from the shape's frame to the world at `time`.
    pub orientation: [f64; 4],
    /// Prescribed velocity (m/s).
    pub velocity: [f64; 3],
    /// Prescribed angular velocity about the shape's origin (rad/s).
    pub angular_velocity: [f64; 3],
    /// Removal time (s), `None` if it stays.
    pub removed_at: Option<f64>,
}

/// The supports of `run_dir`, each from the first of [`SNAPSHOTS`] that holds it. `start` (s) is
/// the run's first frame time, the time of `prepared.json`'s state in the run's clock (its own
/// time is the preparation's). Empty, not an error, when the folder has no checkpoint.
pub fn read_supports(run_dir: &Path, start: f64) -> Result<Vec<SupportView>, String> {
    let mut out: Vec<SupportView> = Vec::new();
    for file in SNAPSHOTS {
        let path = run_dir.join(file);
        if !path.is_file() {
            continue;
        }
        let snap = talus_scenario::checkpoint::read(&path)?;
        let time = if file == "prepared.json" {
            start
        } else {
            snap.time
        };
        for b in &snap.bodies {
            let Some(name) = &b.support else { continue };
            if out.iter().any(|s| &s.name == name) {
                continue;
            }
            let shape = snap.shapes.get(b.shape as usize).ok_or_else(|| {
                format!(
                    "{}: support `{name}` has shape {}, the file has {}",
                    path.display(),
                    b.shape,
                    snap.shapes.len()
                )
            })?;
            out.push(SupportView {
                name: name.clone(),
                shape: shape.clone(),
                time,
                position: b.position,
                orientation: b.orientation,
                velocity: b.velocity,
                angular_velocity: b.angular_velocity,
                removed_at: b.removed_at,
            });
        }
    }
    Ok(out)
}
