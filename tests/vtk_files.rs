//! The VTK files of the `vtk` and `fields` observers, read back by vtkio's own readers, hold the
//! state of the bodies they were written from, in both formats (compressed VTK XML, the
//! default, and legacy ASCII on request), and each `.pvd` series lists every file written with
//! its simulated time. On `scenarios/gate-release.ron` (12 bricks against a gate removed at
//! t = 0.2 s, so the bricks move), in-process, so that each file is compared with the world
//! at the instant it was written.

mod common;

use std::collections::BTreeSet;
use std::path::Path;
use talus_core::{BodyId, Inertia, Pose, ShapeRef, Simulation, Velocity};
use talus_vtk::vtkio::model::{Attribute, DataSet, Extent, Piece};
use talus_vtk::vtkio::Vtk;
use talus_vtk::Series;

/// The observers block of the gate scenario.
const OBSERVERS: &str = "    observers: [
        (name: \"energy\"),
        (name: \"frames\", params: (interval: 0.05)),
        (name: \"impacts\"),
        (name: \"body-dissipation\", params: (interval: 0.05)),
    ],";

/// The fields grid of the test: X in [-0.3, 0.5), Y in [0, 0.1), cells of 0.02 m, |Z| < 0.1 m.
const GRID: [f64; 6] = [-0.3, 0.5, 0.0, 0.1, 0.02, 0.1];

/// One of the data arrays of a data set, by name, as f64.
fn array(attrs: &[Attribute], name: &str) -> Vec<f64> {
    attrs
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name => d.data.cast_into::<f64>(),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no array `{name}`"))
}

/// The free bodies of `sim` in id order: id, pose, speed (m/s), mass (kg), core vertices and
/// faces.
fn bodies(sim: &Simulation) -> Vec<(u32, Pose, f64, f64, usize, usize)> {
    let mut q = sim
        .world()
        .query::<(&BodyId, &Pose, &Velocity, &ShapeRef, &Inertia)>();
    let mut all: Vec<_> = q
        .iter()
        .map(|(id, pose, v, s, i)| {
            let shape = sim.shape(*s);
            (
                id.0,
                *pose,
                v.linear.norm(),
                i.mass,
                shape.vertices().len(),
                shape.face_count(),
            )
        })
        .collect();
    all.sort_by_key(|b| b.0);
    all
}

/// Checks the bodies file `path` against the world of `sim`.
fn check_bodies(path: &Path, sim: &Simulation) {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{path:?}: not an unstructured grid")
    };
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("{path:?}: piece not inline")
    };
    let bodies = bodies(sim);
    let points: usize = bodies.iter().map(|b| b.4).sum();
    let cells: usize = bodies.iter().map(|b| b.5).sum();
    assert_eq!(
        piece.num_points(),
        points,
        "{path:?}: one point per core vertex"
    );
    assert_eq!(
        piece.cells.num_cells(),
        cells,
        "{path:?}: one cell per face"
    );
    let xyz = piece.points.cast_into::<f64>().expect("points");
    let (id, speed) = (
        array(&piece.data.cell, "id"),
        array(&piece.data.cell, "speed"),
    );
    let (mut p0, mut c0) = (0, 0);
    for (body, pose, v, _, nv, nf) in &bodies {
        // Every face cell of a body carries its id and its speed, bit for bit: the XML arrays
        // hold binary64 values and the ASCII ones their shortest round-trip decimal form.
        for c in c0..c0 + nf {
            assert_eq!(id[c], f64::from(*body), "{path:?}: cell {c}");
            assert_eq!(speed[c], *v, "{path:?}: speed of body {body}");
        }
        // The core vertices of a brick are symmetric about its centre of mass, so their mean is
        // the body's position; points are single precision, whose rounding at |x| < 1 m is
        // below 6e-8 m: 2e-7 m bounds it with room.
        for d in 0..3 {
            let mean = (p0..p0 + nv).map(|k| xyz[3 * k + d]).sum::<f64>() / *nv as f64;
            assert!(
                (mean - pose.position[d]).abs() < 2e-7,
                "{path:?}: body {body} centre {mean} against {}",
                pose.position[d]
            );
        }
        p0 += nv;
        c0 += nf;
    }
}

/// Checks the fields file `path`: the grid, and the mass map sums to the mass of the free bodies
/// whose centre is in the grid's slab (each body's mass goes to one cell).
fn check_fields(path: &Path, sim: &Simulation) {
    let [x0, x1, y0, y1, cell, half] = GRID;
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let DataSet::ImageData { extent, pieces, .. } = vtk.data else {
        panic!("{path:?}: not image data")
    };
    let dims = match extent {
        Extent::Dims(d) => d,
        Extent::Ranges(r) => r.map(|r| (r.end() - r.start() + 1) as u32),
    };
    let (nx, ny) = (((x1 - x0) / cell).ceil(), ((y1 - y0) / cell).ceil());
    assert_eq!(dims, [nx as u32, ny as u32, 1], "{path:?}");
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("{path:?}: piece not inline")
    };
    let mass: f64 = array(&piece.data.point, "mass").iter().sum();
    let want: f64 = bodies(sim)
        .iter()
        .filter(|b| {
            let p = b.1.position;
            p.x >= x0 && p.x < x1 && p.y >= y0 && p.y < y1 && p.z.abs() < half
        })
        .map(|b| b.3)
        .sum();
    assert!(want > 0.0, "{path:?}: the grid should hold bricks");
    // The same masses summed in another order: a few ulps.
    assert!(
        (mass - want).abs() <= 1e-12 * want,
        "{path:?}: {mass} kg mapped, {want} kg in the slab"
    );
}

/// Runs the gate scenario with the two observers in the format of `legacy_ascii`, checking each
/// file as it is written; returns the size of the last bodies file (bytes).
fn run(legacy_ascii: u8, ext: (&str, &str)) -> u64 {
    let [x0, x1, y0, y1, cell, half] = GRID;
    let observers = format!(
        "    observers: [
        (name: \"vtk\", params: (interval: 0.05, legacy_ascii: {legacy_ascii})),
        (name: \"fields\", params: (interval: 0.05, x_min: {x0}, x_max: {x1}, y_min: {y0},
            y_max: {y1}, cell: {cell}, half_width: {half}, legacy_ascii: {legacy_ascii})),
    ],"
    );
    let mut built = common::build("gate-release.ron", &[(OBSERVERS, &observers)]);
    let dir = std::env::temp_dir().join(format!(
        "talus-vtk-files-{}-{legacy_ascii}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sim = &mut built.sim;
    let mut written = Vec::new();
    let every = (0.05 / sim.settings().dt).round() as u64;
    for k in 0..8 {
        if k == 0 {
            for o in built.observers.iter_mut() {
                o.start(sim, &dir).unwrap();
            }
        } else {
            sim.advance(every, &mut built.observers);
            for o in built.observers.iter_mut() {
                o.sample(sim).unwrap();
            }
        }
        let steps = sim.steps();
        check_bodies(&dir.join(format!("vtk/bodies-{steps:09}.{}", ext.0)), sim);
        check_fields(&dir.join(format!("fields/fields-{k:04}.{}", ext.1)), sim);
        written.push((sim.time(), steps, k));
    }
    // Each series lists every file written, with the time it was written at, bit for bit.
    let bodies = Series::read(&dir.join("bodies.pvd")).unwrap();
    let want: Vec<(f64, String)> = written
        .iter()
        .map(|&(t, steps, _)| (t, format!("vtk/bodies-{steps:09}.{}", ext.0)))
        .collect();
    assert_eq!(bodies.entries(), want.as_slice());
    let fields = Series::read(&dir.join("fields/fields.pvd")).unwrap();
    let want: Vec<(f64, String)> = written
        .iter()
        .map(|&(t, _, k)| (t, format!("fields-{k:04}.{}", ext.1)))
        .collect();
    assert_eq!(fields.entries(), want.as_slice());
    // And nothing else was written: the 8 frames and the supports.
    let files: BTreeSet<String> = std::fs::read_dir(dir.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files.len(), 9, "{files:?}");
    assert!(files.contains(&format!("supports.{}", ext.0)));
    let (_, steps, _) = written.last().copied().expect("frames written");
    let last = std::fs::metadata(dir.join(format!("vtk/bodies-{steps:09}.{}", ext.0)))
        .unwrap()
        .len();
    let _ = std::fs::remove_dir_all(&dir);
    last
}

#[test]
fn vtk_files_hold_the_bodies_state_and_the_series_lists_every_frame() {
    let xml = run(0, ("vtu", "vti"));
    let ascii = run(1, ("vtk", "vtk"));
    eprintln!("last bodies frame: {xml} B compressed XML, {ascii} B legacy ASCII");
    assert!(xml < ascii, "{xml} B of XML against {ascii} B of ASCII");
}
