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
//! `id` is the body's rank among the free bodies in the solver's dense order (the dense index
//! of [`talus_core::Simulation::entity_of`] with the supports skipped): it stays the same for a
//! body through a run, including when a support such as the box's gate is removed, as long as
//! no free body is removed. The first frame is the state at the start of the run (t = 0 for a
//! run proper); it is written at the first sample, once the solver has laid its bodies out, with
//! the state recorded at the start. A frame is written whenever the time reaches the next
//! multiple of `interval`, and a last one at the end of the run.
//!
//! The reading side ([`list_frames`], [`read_frame`], [`read_shapes`]) is here too, so that the
//! format has one definition.

use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::write_atomic;
use talus_core::params::{Domain, ParamSpec};
/// The shape format of `shapes.json` (core vertices, faces, free edges, radius).
pub use talus_core::snapshot::ShapeRecord;
use talus_core::{Inertia, Material, Pose, Real, ShapeRef, Simulation, Velocity};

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
    /// Rank of the body among the free bodies (see the crate documentation).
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

/// `frames/shapes.json`: the free bodies' shapes, and for each body (by id) its shape and mass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapesFile {
    /// Always [`SHAPES_FORMAT`].
    pub format: String,
    /// Format version, 1.
    pub version: u32,
    /// The distinct shapes of the free bodies: core vertices in the body's principal frame (m),
    /// faces, sweeping radius (m).
    pub shapes: Vec<ShapeRecord>,
    /// Index in `shapes` of each body's shape, by body id.
    pub body_shape: Vec<u32>,
    /// Mass of each body (kg), by body id.
    pub body_mass: Vec<Real>,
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

/// Parses the text of a frame file; `what` names it in errors.
pub fn parse_frame(text: &str, what: &str) -> Result<Vec<FrameRow>, String> {
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default().trim();
    if head != HEADER {
        return Err(format!("{what}: header `{head}`, expected `{HEADER}`"));
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 14 {
            return Err(format!(
                "{what}: line {}: {} fields, expected 14",
                k + 2,
                f.len()
            ));
        }
        let num = |i: usize| -> Result<Real, String> {
            f[i].trim()
                .parse::<Real>()
                .map_err(|e| format!("{what}: line {}: field {}: {e}", k + 2, i + 1))
        };
        let id = f[0]
            .trim()
            .parse::<u32>()
            .map_err(|e| format!("{what}: line {}: id: {e}", k + 2))?;
        rows.push(FrameRow {
            id,
            position: [num(1)?, num(2)?, num(3)?],
            orientation: [num(4)?, num(5)?, num(6)?, num(7)?],
            velocity: [num(8)?, num(9)?, num(10)?],
            angular_velocity: [num(11)?, num(12)?, num(13)?],
        });
    }
    Ok(rows)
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
        for (k, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let (t, f) = line.split_once(',').ok_or_else(|| {
                format!(
                    "{}: line {}: expected `time_s,file`",
                    index.display(),
                    k + 1
                )
            })?;
            let time = t
                .trim()
                .parse::<Real>()
                .map_err(|e| format!("{}: line {}: {e}", index.display(), k + 1))?;
            out.push(FrameEntry {
                time,
                path: dir.join(f.trim()),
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
    Ok(s)
}

/// The state of one free body before its id is known.
struct Recorded {
    shape: ShapeRef,
    mass: Real,
    row: FrameRow,
}

/// Writes frames at a fixed interval of simulated time.
pub struct FramesObserver {
    interval: Real,
    dir: Option<PathBuf>,
    /// Index of the next multiple of `interval` at which a frame is due.
    next_k: u64,
    /// The state at the start, keyed by entity, until the solver's order is known.
    first: Option<(Real, Vec<(hecs::Entity, Recorded)>)>,
    /// Whether a sample came (so the solver's dense order is laid out).
    sampled: bool,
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
            first: None,
            sampled: false,
            index: String::from("time_s,file\n"),
            last_name: None,
            last_time: None,
        })
    }

    /// Every free body now, keyed by entity.
    fn record(sim: &Simulation) -> Vec<(hecs::Entity, Recorded)> {
        let world = sim.world();
        let mut q = world.query::<(hecs::Entity, &Pose, &Velocity, &Inertia, &ShapeRef)>();
        q.iter()
            .map(|(e, pose, vel, inertia, shape)| {
                let o = pose.orientation.quaternion();
                let p = pose.position;
                (
                    e,
                    Recorded {
                        shape: *shape,
                        mass: inertia.mass,
                        row: FrameRow {
                            id: 0,
                            position: [p.x, p.y, p.z],
                            orientation: [o.w, o.i, o.j, o.k],
                            velocity: [vel.linear.x, vel.linear.y, vel.linear.z],
                            angular_velocity: [vel.angular.x, vel.angular.y, vel.angular.z],
                        },
                    },
                )
            })
            .collect()
    }

    /// The free bodies' entities in id order: the solver's dense order once a sample came,
    /// entity order before (a run of no step).
    fn id_order(&self, sim: &Simulation) -> Vec<hecs::Entity> {
        let world = sim.world();
        if self.sampled {
            // After a synchronisation the solver's order holds exactly the entities with a
            // pose, a shape and a material.
            let n = world
                .query::<(&Pose, &ShapeRef, &Material)>()
                .iter()
                .count();
            (0..n as u32)
                .map(|i| sim.entity_of(i))
                .filter(|&e| world.get::<&Inertia>(e).is_ok())
                .collect()
        } else {
            let mut v: Vec<hecs::Entity> = world
                .query::<(hecs::Entity, &Inertia)>()
                .iter()
                .map(|(e, _)| e)
                .collect();
            v.sort_by_key(|e| e.to_bits());
            v
        }
    }

    /// Writes the recorded start state with ids, and `shapes.json`.
    fn flush_first(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let Some((time, recorded)) = self.first.take() else {
            return Ok(());
        };
        let order = self.id_order(sim);
        let id_of: HashMap<hecs::Entity, u32> = order
            .iter()
            .enumerate()
            .map(|(k, &e)| (e, k as u32))
            .collect();
        let mut rows = Vec::with_capacity(recorded.len());
        let mut shape_index: Vec<(ShapeRef, u32)> = Vec::new();
        let mut shapes = Vec::new();
        let mut body_shape = vec![0; order.len()];
        let mut body_mass = vec![0.0; order.len()];
        for (e, r) in recorded {
            let Some(&id) = id_of.get(&e) else {
                continue; // removed in between: not a body of the run any more
            };
            let k = match shape_index.iter().find(|(s, _)| *s == r.shape) {
                Some(&(_, k)) => k,
                None => {
                    let k = shapes.len() as u32;
                    shapes.push(ShapeRecord::of(sim.shape(r.shape)));
                    shape_index.push((r.shape, k));
                    k
                }
            };
            body_shape[id as usize] = k;
            body_mass[id as usize] = r.mass;
            rows.push(FrameRow { id, ..r.row });
        }
        rows.sort_by_key(|r| r.id);
        let file = ShapesFile {
            format: SHAPES_FORMAT.into(),
            version: 1,
            shapes,
            body_shape,
            body_mass,
        };
        let json = serde_json::to_string(&file).map_err(std::io::Error::other)?;
        let dir = self.dir.clone().unwrap_or_default();
        write_atomic(&dir.join(SHAPES_FILE), json.as_bytes())?;
        self.write(time, &rows)
    }

    /// Writes the frame of the current state.
    fn write_now(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let order = self.id_order(sim);
        let world = sim.world();
        let mut rows = Vec::with_capacity(order.len());
        for (id, &e) in order.iter().enumerate() {
            let (Ok(pose), Ok(vel)) = (world.get::<&Pose>(e), world.get::<&Velocity>(e)) else {
                continue;
            };
            let o = pose.orientation.quaternion();
            let p = pose.position;
            rows.push(FrameRow {
                id: id as u32,
                position: [p.x, p.y, p.z],
                orientation: [o.w, o.i, o.j, o.k],
                velocity: [vel.linear.x, vel.linear.y, vel.linear.z],
                angular_velocity: [vel.angular.x, vel.angular.y, vel.angular.z],
            });
        }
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

impl Observer for FramesObserver {
    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        let dir = out_dir.join(FRAMES_DIR);
        std::fs::create_dir_all(&dir)?;
        self.dir = Some(dir);
        self.first = Some((sim.time(), Self::record(sim)));
        self.next_k = self.next_after(sim.time(), sim.settings().dt);
        Ok(())
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        self.sampled = true;
        self.flush_first(sim)?;
        let dt = sim.settings().dt;
        let t = sim.time();
        if t >= self.next_k as Real * self.interval - 0.5 * dt {
            self.write_now(sim)?;
            self.next_k = self.next_after(t, dt);
        }
        Ok(())
    }

    fn finish(&mut self, sim: &Simulation) -> std::io::Result<()> {
        self.flush_first(sim)?;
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
    fn too_short_an_interval_is_refused() {
        assert!(FramesObserver::new(1e-4).is_err());
        assert!(FramesObserver::new(0.1).is_ok());
    }
}
