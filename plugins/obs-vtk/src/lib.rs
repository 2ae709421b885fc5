//! VTK output for ParaView. Every `interval` of simulated time, `vtk/bodies-<step>.vtu` holds
//! every free body's core polyhedron in world coordinates (an unstructured grid: one polygon
//! cell per face; a sphere as one vertex cell) with cell data `id` (the body's
//! [`talus_core::BodyId`]), `speed` (m/s) and `radius` (m, the sweeping radius the core is
//! rounded by), bodies in id order; `vtk/supports.vtu` holds the supports once; and `bodies.pvd`
//! lists the files with their times, so ParaView opens the whole series at once. The files are
//! VTK XML with zlib-compressed binary arrays (through [`talus_vtk`]); with `legacy_ascii: 1`
//! they are legacy ASCII `.vtk` files instead, several times larger.

use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::params::{Domain, ParamSpec};
use talus_core::{BodyId, Inertia, Pose, Real, ShapeRef, Simulation, Support, Velocity};
use talus_vtk::{CellMesh, Format, Series};

/// Parameter declarations of the `vtk` observer.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "interval",
        unit: "s",
        meaning: "simulated time between two files",
        domain: Domain::POSITIVE,
        default: Some(0.1),
    },
    talus_vtk::FORMAT_PARAM,
];

/// Writes VTK files at a fixed interval of simulated time.
#[derive(Debug)]
pub struct VtkObserver {
    interval: Real,
    next: Real,
    dir: PathBuf,
    format: Format,
    series: Series,
}

impl VtkObserver {
    /// An observer writing every `interval` (s) in `format`.
    pub fn new(interval: Real, format: Format) -> Self {
        VtkObserver {
            interval,
            next: 0.0,
            dir: PathBuf::new(),
            format,
            series: Series::default(),
        }
    }
}

/// Adds the core of `shape` placed at `pose` to `mesh`: its faces, or its vertices if it has
/// none; returns the number of cells added.
fn add_shape(
    mesh: &mut CellMesh,
    shape: &talus_core::geometry::SpheroPolyhedron,
    pose: &Pose,
) -> usize {
    let base = mesh.point_count();
    for v in shape.vertices() {
        let w = pose.position + pose.orientation * v;
        mesh.add_point([w.x, w.y, w.z]);
    }
    if shape.face_count() == 0 {
        for k in 0..shape.vertices().len() {
            mesh.add_cell([base + k]);
        }
        return shape.vertices().len();
    }
    for f in 0..shape.face_count() {
        mesh.add_cell(shape.face(f).iter().map(|&i| base + i as usize));
    }
    shape.face_count()
}

impl VtkObserver {
    fn write_bodies(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let mut mesh = CellMesh::default();
        let (mut id, mut speed, mut radius) = (Vec::new(), Vec::new(), Vec::new());
        let mut q = sim
            .world()
            .query::<(&BodyId, &Pose, &Velocity, &ShapeRef, &Inertia)>();
        // In id order, so that the files of two runs compare array by array.
        let mut bodies: Vec<_> = q.iter().collect();
        bodies.sort_by_key(|b| *b.0);
        for (body, pose, vel, shape, _) in bodies {
            let s = sim.shape(*shape);
            let n = add_shape(&mut mesh, s, pose);
            for _ in 0..n {
                id.push(Real::from(body.0));
                speed.push(vel.linear.norm());
                radius.push(s.radius());
            }
        }
        mesh.set_cell_scalar("id", id);
        mesh.set_cell_scalar("speed", speed);
        mesh.set_cell_scalar("radius", radius);
        let stem = self
            .dir
            .join("vtk")
            .join(format!("bodies-{:09}", sim.steps()));
        let path = mesh.write(&stem, "talus bodies", self.format)?;
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        self.series.push(sim.time(), format!("vtk/{name}"));
        self.series.write(&self.dir.join("bodies.pvd"))
    }
}

impl Observer for VtkObserver {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        self.series.save(self.next)
    }

    fn resume(
        &mut self,
        _sim: &Simulation,
        out_dir: &Path,
        _run: &talus_core::snapshot::RunRecord,
        saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<bool> {
        let Some((series, next)) = Series::resume_saved(&out_dir.join("bodies.pvd"), saved)? else {
            return Ok(false);
        };
        (self.series, self.next, self.dir) = (series, next, out_dir.to_path_buf());
        Ok(true)
    }

    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.dir = out_dir.to_path_buf();
        std::fs::create_dir_all(out_dir.join("vtk"))?;
        let mut mesh = CellMesh::default();
        let mut q = sim.world().query::<(&Pose, &ShapeRef, &Support)>();
        for (pose, shape, _) in q.iter() {
            add_shape(&mut mesh, sim.shape(*shape), pose);
        }
        mesh.write(
            &out_dir.join("vtk").join("supports"),
            "talus supports",
            self.format,
        )?;
        self.next = sim.time();
        self.sample(sim)
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        if sim.time() + 0.5 * sim.settings().dt >= self.next {
            self.write_bodies(sim)?;
            self.next += self.interval;
        }
        Ok(())
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "vtk",
        origin: talus_core::origin!(),
        summary: "bodies' core polyhedra (world frame, cell data id, speed, radius) every `interval` \
                  -> vtk/bodies-<step>.vtu (compressed VTK XML; .vtk legacy ASCII with \
                  legacy_ascii: 1), bodies.pvd (ParaView series), vtk/supports.vtu",
        params: PARAMS,
        build: |p| Ok(Box::new(VtkObserver::new(p.get("interval"), Format::from_flag(p.get("legacy_ascii"))?))),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
