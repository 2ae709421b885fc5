//! The frames observer: the state of every free body (a brick) at a fixed interval of simulated
//! time, for snapshots of the flow and for measuring the deposit afterwards.
//!
//! Files, in the run folder's `frames/` (each written atomically):
//! - `frame-<ms>.csv`, `<ms>` the simulated time in milliseconds on 5 digits (`frame-00300.csv`
//!   at t = 0.3 s): one row per free body, `id,x,y,z,qw,qi,qj,qk,vx,vy,vz,wx,wy,wz`: centre of
//!   mass (m), orientation quaternion from the body's principal frame to the world, velocity of
//!   the centre of mass (m/s) and angular velocity (rad/s), world frame. Printed to 1 um,
//!   1e-8, 1 um/s and 1e-5 rad/s.
//! - `index.csv`: `time_s,file`, one row per frame written, with the exact simulated time.
//! - `shapes.json` ([`ShapesFile`]): the free bodies' shapes (core vertices in the body frame,
//!   faces, sweeping radius), which shape each body has and its mass, so that outlines can be
//!   drawn and centres of mass weighted.
//!
//! `id` is the body's [`talus_core::BodyId`]: it names the same body through a run, whatever is
//! removed, and after a restart from a checkpoint (ids are numbered over supports and free
//! bodies together, so the free bodies' ids need not start at 0). Rows are in id order. The
//! first frame is the state at the start of the run (t = 0 for a run proper), written at the
//! start; a frame is written whenever the time reaches the next multiple of `interval`, and a
//! last one at the end of the run.
//!
//! The reading side ([`list_frames`], [`read_frame`], [`read_shapes`]) is here too, so that the
//! format has one definition.

use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::write_atomic;
use talus_core::params::{Domain, ParamSpec};
/// The shape format of `shapes.json` (core vertices, faces, free edges, radius).
pub use talus_core::snapshot::ShapeRecord;
use talus_core::{BodyId, Inertia, Pose, Real, ShapeRef, Simulation, Velocity};

/// Name of the folder of frames inside the run folder.
pub const FRAMES_DIR: &str = "frames";
/// Header line of every frame file.
pub const HEADER: &str = "id,x,y,z,qw,qi,qj,qk,vx,vy,vz,wx,wy,wz";
/// Name of the shapes file inside [`FRAMES_DIR`].
pub const SHAPES_FILE: &str = "shapes.json";
/// Name of the index file inside [`FRAMES_DIR`].
pub const INDEX_FILE: &str = "index.csv";
/// Format name written in `shapes.json`.
pub const SHAPES_FORMAT: &str = "talus-frames-shapes";
/// Default interval between frames (s).
pub const DEFAULT_INTERVAL: Real = 0.1;

/// The state of one free body in a frame (SI units, world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRow {
    /// The body's [`talus_core::BodyId`] (see the crate documentation).
    pub id: u32,
    /// Centre of mass (m).
    pub position: [Real; 3],
    /// Unit quaternion `[w, i, j, k]` from the body's principal frame to the world.
    pub orientation: [Real; 4],
    /// Velocity of the centre of mass (m/s).
    pub velocity: [Real; 3],
    /// Angular velocity (rad/s).
    pub angular_velocity: [Real; 3],
}

impl FrameRow {
    /// Speed of the centre of mass (m/s).
    pub fn speed(&self) -> Real {
        let v = self.velocity;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }

    /// A point given in the body frame (m), in the world frame (m).
    pub fn to_world(&self, p: &[Real; 3]) -> [Real; 3] {
        let r = rotate(&self.orientation, p);
        [
            r[0] + self.position[0],
            r[1] + self.position[1],
            r[2] + self.position[2],
        ]
    }
}

/// Rotates `p` by the quaternion `q = [w, i, j, k]` (normalised here, so that rounding in the
/// file does not scale the body).
pub fn rotate(q: &[Real; 4], p: &[Real; 3]) -> [Real; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = if n > 0.0 {
        (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
    } else {
        (1.0, 0.0, 0.0, 0.0)
    };
    // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z).
    let u = [x, y, z];
    let c1 = cross(&u, p);
    let c2 = cross(&u, &c1);
    [
        p[0] + 2.0 * (w * c1[0] + c2[0]),
        p[1] + 2.0 * (w * c1[1] + c2[1]),
        p[2] + 2.0 * (w * c1[2] + c2[2]),
    ]
}

fn cross(a: &[Real; 3], b: &[Real; 3]) -> [Real; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `frames/shapes.json`: the free bodies' shapes, and for each body its id, shape and mass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapesFile {
    /// Always [`SHAPES_FORMAT`].
    pub format: String,
    /// Format version: 2 (1 had no `body_id`: body `k` had id `k`).
    pub version: u32,
    /// The distinct shapes of the free bodies: core vertices in the body's principal frame (m),
    /// faces, sweeping radius (m).
    pub shapes: Vec<ShapeRecord>,
    /// The free bodies' ids ([`talus_core::BodyId`]), ascending; `body_shape` and `body_mass`
    /// are in this order. Empty in version 1.
    #[serde(default)]
    pub body_id: Vec<u32>,
    /// Index in `shapes` of each body's shape, in the order of `body_id`.
    pub body_shape: Vec<u32>,
    /// Mass of each body (kg), in the order of `body_id`.
    pub body_mass: Vec<Real>,
}

impl ShapesFile {
    /// Position of body `id` in `body_shape` and `body_mass`, if it is listed.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        if self.body_id.is_empty() {
            return ((id as usize) < self.body_shape.len()).then_some(id as usize);
        }
        self.body_id.binary_search(&id).ok()
    }
    /// Index in `shapes` of the shape of body `id`.
    pub fn shape_of(&self, id: u32) -> Option<u32> {
        self.index_of(id)
            .and_then(|k| self.body_shape.get(k).copied())
    }
    /// Mass of body `id` (kg).
    pub fn mass_of(&self, id: u32) -> Option<Real> {
        self.index_of(id)
            .and_then(|k| self.body_mass.get(k).copied())
    }
}

/// One frame on disk: its simulated time (s) and file.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameEntry {
    /// Simulated time of the frame (s).
    pub time: Real,
    /// Path of the frame file.
    pub path: PathBuf,
}

/// The file name of the frame at simulated time `time` (s): `frame-<ms, 5 digits>.csv`.
pub fn frame_file_name(time: Real) -> String {
    format!("frame-{:05}.csv", (time * 1000.0).round().max(0.0) as u64)
}

/// The text of a frame file for `rows`, in the order given.
pub fn format_frame(rows: &[FrameRow]) -> String {
    let mut s = String::with_capacity(rows.len() * 120 + HEADER.len() + 1);
    s.push_str(HEADER);
    s.push('\n');
    for r in rows {
        let (p, q, v, w) = (r.position, r.orientation, r.velocity, r.angular_velocity);
        let _ = writeln!(
            s,
            "{},{:.6},{:.6},{:.6},{:.8},{:.8},{:.8},{:.8},{:.6},{:.6},{:.6},{:.5},{:.5},{:.5}",
            r.id, p[0], p[1], p[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2]
        );
    }
    s
}

/// A row of a frame file as written, columns by name.
#[derive(serde::Deserialize)]
struct FrameCsvRow {
    id: u32,
    x: Real,
    y: Real,
    z: Real,
    qw: Real,
    qi: Real,
    qj: Real,
    qk: Real,
    vx: Real,
    vy: Real,
    vz: Real,
    wx: Real,
    wy: Real,
    wz: Real,
}

/// A row of `index.csv`: the time of a frame (s) and its file, relative to `frames/`.
#[derive(serde::Deserialize)]
struct IndexRow {
    time_s: Real,
    file: String,
}

/// Parses the text of a frame file; `what` names it in errors.
pub fn parse_frame(text: &str, what: &str) -> Result<Vec<FrameRow>, String> {
    let expect = talus_csv::Expect {
        header: Some(HEADER),
        finite: false,
    };
    let table = talus_csv::parse::<FrameCsvRow>(text, what, expect)?;
    Ok(table
        .rows
        .into_iter()
        .map(|r| FrameRow {
            id: r.id,
            position: [r.x, r.y, r.z],
            orientation: [r.qw, r.qi, r.qj, r.qk],
            velocity: [r.vx, r.vy, r.vz],
            angular_velocity: [r.wx, r.wy, r.wz],
        })
        .collect())
}

/// Reads a frame file.
pub fn read_frame(path: &Path) -> Result<Vec<FrameRow>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_frame(&text, &path.display().to_string())
}

/// The frames of a run folder in time order: from `frames/index.csv`, or, without it, from the
/// file names (time to the millisecond).
pub fn list_frames(run_dir: &Path) -> Result<Vec<FrameEntry>, String> {
    let dir = run_dir.join(FRAMES_DIR);
    let mut out = Vec::new();
    let index = dir.join(INDEX_FILE);
    if let Ok(text) = std::fs::read_to_string(&index) {
        let expect = talus_csv::Expect {
            header: Some("time_s,file"),
            finite: false,
        };
        let table = talus_csv::parse::<IndexRow>(&text, &index.display().to_string(), expect)?;
        for r in table.rows {
            out.push(FrameEntry {
                time: r.time_s,
                path: dir.join(&r.file),
            });
        }
    } else {
        let entries =
            std::fs::read_dir(&dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if let Some(ms) = name
                .strip_prefix("frame-")
                .and_then(|s| s.strip_suffix(".csv"))
                .and_then(|s| s.parse::<u64>().ok())
            {
                out.push(FrameEntry {
                    time: ms as Real / 1000.0,
                    path: e.path(),
                });
            }
        }
    }
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    if out.is_empty() {
        return Err(format!("no frame in {}", dir.display()));
    }
    Ok(out)
}

/// Reads `frames/shapes.json` of a run folder.
pub fn read_shapes(run_dir: &Path) -> Result<ShapesFile, String> {
    let path = run_dir.join(FRAMES_DIR).join(SHAPES_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let s: ShapesFile =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if s.format != SHAPES_FORMAT {
        return Err(format!(
            "{}: format `{}`, expected `{SHAPES_FORMAT}`",
            path.display(),
            s.format
        ));
    }
    if s.body_shape.len() != s.body_mass.len()
        || s.body_shape.iter().any(|&k| k as usize >= s.shapes.len())
    {
        return Err(format!(
            "{}: body_shape and body_mass disagree with the shapes",
            path.display()
        ));
    }
    let listed = s.body_id.len() == s.body_shape.len() && s.body_id.windows(2).all(|w| w[0] < w[1]);
    if !(listed || (s.version == 1 && s.body_id.is_empty())) {
        return Err(format!(
            "{}: body_id must list one id per body, ascending",
            path.display()
        ));
    }
    Ok(s)
}

/// Writes frames at a fixed interval of simulated time.
pub struct FramesObserver {
    interval: Real,
    dir: Option<PathBuf>,
    /// Index of the next multiple of `interval` at which a frame is due.
    next_k: u64,
    index: String,
    last_name: Option<String>,
    last_time: Option<Real>,
}

impl FramesObserver {
    /// A frames observer writing every `interval` s (>= 1 ms: file names carry milliseconds).
    pub fn new(interval: Real) -> Result<Self, String> {
        if !(interval >= 1e-3 && interval.is_finite()) {
            return Err(format!(
                "interval must be at least 0.001 s (frame files are named by the millisecond), \
                 got {interval}"
            ));
        }
        Ok(FramesObserver {
            interval,
            dir: None,
            next_k: 0,
            index: String::from("time_s,file\n"),
            last_name: None,
            last_time: None,
        })
    }

    /// Every free body now, in id order, with its shape and mass.
    fn record(sim: &Simulation) -> Vec<(FrameRow, ShapeRef, Real)> {
        let world = sim.world();
        let mut q = world.query::<(&BodyId, &Pose, &Velocity, &Inertia, &ShapeRef)>();
        let mut rows: Vec<_> = q
            .iter()
            .map(|(id, pose, vel, inertia, shape)| {
                let o = pose.orientation.quaternion();
                let p = pose.position;
                let row = FrameRow {
                    id: id.0,
                    position: [p.x, p.y, p.z],
                    orientation: [o.w, o.i, o.j, o.k],
                    velocity: [vel.linear.x, vel.linear.y, vel.linear.z],
                    angular_velocity: [vel.angular.x, vel.angular.y, vel.angular.z],
                };
                (row, *shape, inertia.mass)
            })
            .collect();
        rows.sort_by_key(|r| r.0.id);
        rows
    }

    /// Writes `shapes.json` for the free bodies of `recorded`.
    fn write_shapes(
        &self,
        sim: &Simulation,
        recorded: &[(FrameRow, ShapeRef, Real)],
    ) -> std::io::Result<()> {
        let mut shape_index: Vec<ShapeRef> = Vec::new();
        let mut body_shape = Vec::with_capacity(recorded.len());
        for (_, shape, _) in recorded {
            let k = match shape_index.iter().position(|s| s == shape) {
                Some(k) => k,
                None => {
                    shape_index.push(*shape);
                    shape_index.len() - 1
                }
            };
            body_shape.push(k as u32);
        }
        let file = ShapesFile {
            format: SHAPES_FORMAT.into(),
            version: 2,
            shapes: shape_index
                .iter()
                .map(|&s| ShapeRecord::of(sim.shape(s), sim.terrain(s)))
                .collect(),
            body_id: recorded.iter().map(|r| r.0.id).collect(),
            body_shape,
            body_mass: recorded.iter().map(|r| r.2).collect(),
        };
        let json = serde_json::to_string(&file).map_err(std::io::Error::other)?;
        let dir = self.dir.clone().unwrap_or_default();
        write_atomic(&dir.join(SHAPES_FILE), json.as_bytes())
    }

    /// Writes the frame of the current state.
    fn write_now(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let rows: Vec<FrameRow> = Self::record(sim).into_iter().map(|r| r.0).collect();
        self.write(sim.time(), &rows)
    }

    fn write(&mut self, time: Real, rows: &[FrameRow]) -> std::io::Result<()> {
        let name = frame_file_name(time);
        let dir = self.dir.clone().unwrap_or_default();
        write_atomic(&dir.join(&name), format_frame(rows).as_bytes())?;
        if self.last_name.as_deref() != Some(name.as_str()) {
            let _ = writeln!(self.index, "{time:.9},{name}");
            write_atomic(&dir.join(INDEX_FILE), self.index.as_bytes())?;
        }
        self.last_name = Some(name);
        self.last_time = Some(time);
        Ok(())
    }

    /// Index of the first multiple of the interval strictly after `time` (half a step of slack).
    fn next_after(&self, time: Real, dt: Real) -> u64 {
        ((time + 0.5 * dt) / self.interval).floor().max(0.0) as u64 + 1
    }
}

/// What a checkpoint keeps of the observer: the index so far (a line per frame: small), the
/// next frame due and the last one written (its file name and time in s).
#[derive(Serialize, Deserialize)]
struct Saved {
    index: String,
    next_k: u64,
    last_name: Option<String>,
    last_time: Option<Real>,
}

impl Observer for FramesObserver {
    fn save(&self) -> Option<serde_json::Value> {
        let saved = Saved {
            index: self.index.clone(),
            next_k: self.next_k,
            last_name: self.last_name.clone(),
            last_time: self.last_time,
        };
        serde_json::to_value(saved).ok()
    }

    fn resume(
        &mut self,
        _sim: &Simulation,
        out_dir: &Path,
        _run: &talus_core::snapshot::RunRecord,
        saved: Option<&serde_json::Value>,
    ) -> std::io::Result<bool> {
        let Some(saved) = talus_core::observer::read_saved::<Saved>(saved) else {
            return Ok(false);
        };
        let dir = out_dir.join(FRAMES_DIR);
        let on_disk = std::fs::read_to_string(dir.join(INDEX_FILE)).unwrap_or_default();
        if !dir.join(SHAPES_FILE).exists() || !on_disk.starts_with(&saved.index) {
            return Ok(false); // not this run's frames, or fewer than the checkpoint knew
        }
        // Frames the interrupted run wrote after the checkpoint go: the resumed run writes the
        // same ones again, and a last frame written at a kill would otherwise stay.
        let after = talus_csv::records(
            &on_disk[saved.index.len()..],
            &dir.join(INDEX_FILE).display().to_string(),
            None,
        )
        .unwrap_or_default();
        for (_, row) in after {
            if let Some(name) = row.get(1) {
                let _ = std::fs::remove_file(dir.join(name));
            }
        }
        write_atomic(&dir.join(INDEX_FILE), saved.index.as_bytes())?;
        (self.index, self.next_k) = (saved.index, saved.next_k);
        (self.last_name, self.last_time) = (saved.last_name, saved.last_time);
        self.dir = Some(dir);
        Ok(true)
    }

    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        let dir = out_dir.join(FRAMES_DIR);
        std::fs::create_dir_all(&dir)?;
        self.dir = Some(dir);
        let recorded = Self::record(sim);
        self.write_shapes(sim, &recorded)?;
        let rows: Vec<FrameRow> = recorded.into_iter().map(|r| r.0).collect();
        self.write(sim.time(), &rows)?;
        self.next_k = self.next_after(sim.time(), sim.settings().dt);
        Ok(())
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let dt = sim.settings().dt;
        let t = sim.time();
        if t >= self.next_k as Real * self.interval - 0.5 * dt {
            self.write_now(sim)?;
            self.next_k = self.next_after(t, dt);
        }
        Ok(())
    }

    fn finish(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let half = 0.5 * sim.settings().dt;
        if self.last_time.is_none_or(|t| (t - sim.time()).abs() > half) {
            self.write_now(sim)?;
        }
        Ok(())
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "frames",
        origin: talus_core::origin!(),
        summary: "state of every free body (position, orientation quaternion, velocity, angular \
                  velocity) every `interval` s of simulated time and at the end -> \
                  frames/frame-<ms>.csv, frames/index.csv, frames/shapes.json",
        params: &[ParamSpec {
            name: "interval",
            unit: "s",
            meaning: "simulated time between two frames",
            domain: Domain::POSITIVE,
            default: Some(DEFAULT_INTERVAL),
        }],
        build: |p| Ok(Box::new(FramesObserver::new(p.get("interval"))?)),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_carry_milliseconds_on_five_digits() {
        assert_eq!(frame_file_name(0.0), "frame-00000.csv");
        assert_eq!(frame_file_name(0.3), "frame-00300.csv");
        assert_eq!(frame_file_name(1.4999999), "frame-01500.csv");
        assert_eq!(frame_file_name(12.345), "frame-12345.csv");
    }

    #[test]
    fn a_frame_reads_back_what_was_written() {
        let rows = vec![
            FrameRow {
                id: 0,
                position: [-1.25, 1.3, 0.01],
                orientation: [0.5, 0.5, -0.5, 0.5],
                velocity: [1.0, -2.0, 0.125],
                angular_velocity: [3.0, 0.0, -7.5],
            },
            FrameRow {
                id: 1,
                position: [0.5, 0.004, -0.2],
                orientation: [1.0, 0.0, 0.0, 0.0],
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
            },
        ];
        let back = parse_frame(&format_frame(&rows), "test").unwrap();
        assert_eq!(back, rows);
        assert!(parse_frame("id,x\n0,1\n", "bad").is_err());
        assert!(parse_frame(&format!("{HEADER}\n0,1,2\n"), "short").is_err());
    }

    #[test]
    fn rotation_by_a_quaternion_turns_x_into_y_for_90_degrees_about_z() {
        let h = (0.5 as Real).sqrt();
        let q = [h, 0.0, 0.0, h];
        let r = rotate(&q, &[1.0, 0.0, 0.0]);
        assert!((r[0]).abs() < 1e-12 && (r[1] - 1.0).abs() < 1e-12 && r[2].abs() < 1e-12);
        // Not normalised on purpose: the length of the vector must not change.
        let r = rotate(&[2.0 * h, 0.0, 0.0, 2.0 * h], &[0.0, 2.0, 0.0]);
        assert!((r[0] + 2.0).abs() < 1e-12 && r[1].abs() < 1e-12);
    }

    #[test]
    fn bodies_are_found_by_id_in_either_version() {
        let mut f = ShapesFile {
            format: SHAPES_FORMAT.into(),
            version: 2,
            shapes: Vec::new(),
            // Ids 0 and 1 are supports: the free bodies' ids start at 2, with a gap at 4.
            body_id: vec![2, 3, 5],
            body_shape: vec![0, 1, 0],
            body_mass: vec![6e-3, 7e-3, 8e-3],
        };
        assert_eq!(f.mass_of(5), Some(8e-3));
        assert_eq!(f.shape_of(3), Some(1));
        assert_eq!(f.index_of(4), None);
        assert_eq!(f.index_of(0), None);
        // Version 1: body k has id k.
        (f.version, f.body_id) = (1, Vec::new());
        assert_eq!(f.mass_of(2), Some(8e-3));
        assert_eq!(f.index_of(3), None);
    }

    #[test]
    fn too_short_an_interval_is_refused() {
        assert!(FramesObserver::new(1e-4).is_err());
        assert!(FramesObserver::new(0.1).is_ok());
    }
}
