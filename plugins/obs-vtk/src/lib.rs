//! VTK output for ParaView. Every `interval` of simulated time, `vtk/bodies-<step>.vtk` (legacy
//! ASCII polydata) holds every free body's core polyhedron in world coordinates (faces as
//! polygons; a sphere as a vertex) with cell data `id` (the body's [`talus_core::BodyId`]),
//! `speed` (m/s) and `radius` (m, the sweeping radius the core is rounded by), bodies in id
//! order; `vtk/supports.vtk` holds the supports once; and
//! `bodies.pvd` lists the files with their times, so ParaView opens the whole series at once.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::write_atomic;
use talus_core::params::{Domain, ParamSpec};
use talus_core::{BodyId, Inertia, Pose, Real, ShapeRef, Simulation, Support, Velocity};

/// Writes VTK files at a fixed interval of simulated time.
#[derive(Debug)]
pub struct VtkObserver {
    interval: Real,
    next: Real,
    dir: PathBuf,
    series: Vec<(Real, String)>,
}

/// One VTK polydata: points, polygons, and per-polygon scalars.
#[derive(Default)]
struct Poly {
    points: Vec<[Real; 3]>,
    cells: Vec<Vec<usize>>,
    scalars: Vec<(&'static str, Vec<Real>)>,
}

impl Poly {
    fn text(&self, title: &str) -> String {
        let mut s = format!(
            "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\nPOINTS {} double\n",
            self.points.len()
        );
        for p in &self.points {
            let _ = writeln!(s, "{:.9e} {:.9e} {:.9e}", p[0], p[1], p[2]);
        }
        let (verts, polys): (Vec<&Vec<usize>>, Vec<&Vec<usize>>) =
            self.cells.iter().partition(|c| c.len() == 1);
        // VTK orders cell data as VERTICES then POLYGONS: keep the scalars in that order.
        let order: Vec<usize> = (0..self.cells.len())
            .filter(|&k| self.cells[k].len() == 1)
            .chain((0..self.cells.len()).filter(|&k| self.cells[k].len() != 1))
            .collect();
        for (name, cells) in [("VERTICES", &verts), ("POLYGONS", &polys)] {
            if !cells.is_empty() {
                let size: usize = cells.iter().map(|c| c.len() + 1).sum();
                let _ = writeln!(s, "{name} {} {size}", cells.len());
                for c in cells.iter() {
                    let ids: Vec<String> = c.iter().map(|i| i.to_string()).collect();
                    let _ = writeln!(s, "{} {}", c.len(), ids.join(" "));
                }
            }
        }
        if !self.scalars.is_empty() {
            let _ = writeln!(s, "CELL_DATA {}", self.cells.len());
            for (name, values) in &self.scalars {
                let _ = writeln!(s, "SCALARS {name} double 1\nLOOKUP_TABLE default");
                for &k in &order {
                    let _ = writeln!(s, "{:.6e}", values[k]);
                }
            }
        }
        s
    }

    /// Adds the core of `shape` placed at `pose`: its faces, or its vertices if it has none.
    fn add_shape(&mut self, shape: &talus_core::geometry::SpheroPolyhedron, pose: &Pose) -> usize {
        let base = self.points.len();
        for v in shape.vertices() {
            let w = pose.position + pose.orientation * v;
            self.points.push([w.x, w.y, w.z]);
        }
        let before = self.cells.len();
        if shape.face_count() == 0 {
            for k in 0..shape.vertices().len() {
                self.cells.push(vec![base + k]);
            }
        }
        for f in 0..shape.face_count() {
            self.cells
                .push(shape.face(f).iter().map(|&i| base + i as usize).collect());
        }
        self.cells.len() - before
    }
}

impl VtkObserver {
    fn write_bodies(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let mut poly = Poly::default();
        let (mut id, mut speed, mut radius) = (Vec::new(), Vec::new(), Vec::new());
        let mut q = sim
            .world()
            .query::<(&BodyId, &Pose, &Velocity, &ShapeRef, &Inertia)>();
        // In id order, so that the files of two runs compare line by line.
        let mut bodies: Vec<_> = q.iter().collect();
        bodies.sort_by_key(|b| *b.0);
        for (body, pose, vel, shape, _) in bodies {
            let s = sim.shape(*shape);
            let n = poly.add_shape(s, pose);
            for _ in 0..n {
                id.push(Real::from(body.0));
                speed.push(vel.linear.norm());
                radius.push(s.radius());
            }
        }
        poly.scalars = vec![("id", id), ("speed", speed), ("radius", radius)];
        let name = format!("bodies-{:09}.vtk", sim.steps());
        write_atomic(
            &self.dir.join("vtk").join(&name),
            poly.text("talus bodies").as_bytes(),
        )?;
        self.series.push((sim.time(), format!("vtk/{name}")));
        let mut pvd = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.series {
            let _ = writeln!(pvd, "<DataSet timestep=\"{t}\" file=\"{f}\"/>");
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        write_atomic(&self.dir.join("bodies.pvd"), pvd.as_bytes())
    }
}

impl Observer for VtkObserver {
    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.dir = out_dir.to_path_buf();
        std::fs::create_dir_all(out_dir.join("vtk"))?;
        let mut poly = Poly::default();
        let mut q = sim.world().query::<(&Pose, &ShapeRef, &Support)>();
        for (pose, shape, _) in q.iter() {
            poly.add_shape(sim.shape(*shape), pose);
        }
        write_atomic(
            &out_dir.join("vtk").join("supports.vtk"),
            poly.text("talus supports").as_bytes(),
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
                  -> vtk/bodies-<step>.vtk, bodies.pvd (ParaView series), vtk/supports.vtk",
        params: &[ParamSpec {
            name: "interval",
            unit: "s",
            meaning: "simulated time between two files",
            domain: Domain::POSITIVE,
            default: Some(0.1),
        }],
        build: |p| Ok(Box::new(VtkObserver { interval: p.get("interval"), next: 0.0, dir: PathBuf::new(), series: Vec::new() })),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
