//! `talus bench --terrain N`: the bench's flow on its 45 deg board and on the same plane as a
//! terrain of about N triangles (a flat raster, docs/geometry.md "Terrain"), timed side by side
//! from the same prepared state, alternating, in one process; with the terrain's memory per
//! triangle.

use crate::bench::{prepared, scenario_text, BenchOptions};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use talus_core::snapshot::ShapeRecord;
use talus_core::Simulation;
use talus_scenario::checkpoint;

/// Rounds of timing: each times `steps` steps on the boards, then on the terrain.
const ROUNDS: usize = 3;

/// What `talus bench --terrain` prints.
#[derive(Serialize)]
struct TerrainBench {
    bodies: usize,
    steps: u64,
    threads: usize,
    triangles: usize,
    raster_cell_m: f64,
    /// Side of the square terrain (m): 8, the board's, unless `--terrain-cell` grew it.
    raster_side_m: f64,
    /// Wall time (s) of each round of `steps` steps, boards then terrain, alternating.
    board_wall_s: Vec<f64>,
    terrain_wall_s: Vec<f64>,
    /// Per step, the least over the rounds (s): what the machine's load added least to.
    board_s_per_step: f64,
    terrain_s_per_step: f64,
    /// terrain / board per step, minus one.
    terrain_extra_cost: f64,
    /// Terrain shape and index (bytes per triangle), and its posed vertices in the solver.
    terrain_bytes_per_triangle: f64,
    posed_vertices_bytes_per_triangle: f64,
    /// Building the terrain (triangles, topology, hierarchy), s.
    terrain_build_s: f64,
    /// Share of the wall time in the level-1 rebuilds and in the contacts, boards then terrain.
    share_list_rebuild: (f64, f64),
    share_contacts: (f64, f64),
    /// Candidate and active sub-contacts at the end, boards then terrain.
    board_subcontacts: (usize, usize),
    terrain_subcontacts: (usize, usize),
}

/// The bench's board as a flat raster of about `triangles` triangles, on the same plane and
/// centred where the board is: over the board's 8 x 8 m (the cell shrinking as the triangles
/// grow) or, with a `cell` (m), as large a square as they make at that cell. Returns the shape,
/// its cell and its side (m).
fn raster(triangles: usize, cell: Option<f64>) -> (String, f64, f64) {
    let squares = (triangles.max(2) / 2) as f64;
    let (cell, side) = match cell {
        Some(c) => (c, (squares.sqrt() * c).max(8.0)),
        None => (8.0 / squares.sqrt(), 8.0),
    };
    (
        format!(
            "UndulatedRaster(length: {side:e}, width: {side:e}, cell: {cell:e}, amplitude: 0.0, \
             wavelength: 1.0, radius: 0.001)"
        ),
        cell,
        side,
    )
}

/// Runs the side-by-side bench; prints one JSON object on stdout.
pub fn bench_terrain(opts: &BenchOptions, triangles: usize) -> Result<(), String> {
    let (n, pm, sm) = (opts.bodies, opts.pair_margin, opts.subcontact_margin);
    let board_text = scenario_text(n, pm, sm, None);
    if opts
        .terrain_cell
        .is_some_and(|c| !(c > 0.0 && c.is_finite()))
    {
        return Err("--terrain-cell must be a positive length (m)".into());
    }
    let (shape, cell, side) = raster(triangles, opts.terrain_cell);
    let board = "Board(length: 8.0, width: 8.0, radius: 0.001)";
    assert!(board_text.contains(board), "the bench's board");
    let terrain_text = board_text.replace(board, &shape);
    let file = Path::new("bench.ron");
    let cached = prepared(opts)?;
    let snap = checkpoint::read(&cached)?;
    let build = |text: &str| -> Result<Simulation, String> {
        let mut b = talus_scenario::parse(text, file)
            .map_err(|e| e.to_string())?
            .build()
            .map_err(|e| e.to_string())?;
        b.sim.set_threads(opts.threads).map_err(|e| e.to_string())?;
        Ok(b.sim)
    };
    let mut boards = build(&board_text)?;
    boards.restore(&snap)?;
    let t0 = Instant::now();
    let mut terrain = build(&terrain_text)?;
    let terrain_build_s = t0.elapsed().as_secs_f64();
    // The prepared state with the board's record replaced by the terrain's, and the bricks'
    // contacts with it dropped (their features are the board's): they start afresh.
    let mut snap = snap;
    let support = (snap.bodies.iter())
        .find(|b| b.support.as_deref() == Some("slope"))
        .ok_or("the prepared state has no slope")?;
    let (board_shape, support_index) = (
        support.shape as usize,
        snap.bodies
            .iter()
            .position(|b| b.support.as_deref() == Some("slope")),
    );
    let terrain_ref = (0..terrain.shape_count() as u32)
        .map(talus_core::ShapeRef)
        .find(|&s| terrain.terrain(s).is_some())
        .ok_or("no terrain shape")?;
    let record = ShapeRecord::of(terrain.shape(terrain_ref), terrain.terrain(terrain_ref));
    let (count, nv) = (
        terrain.shape(terrain_ref).face_count(),
        terrain.shape(terrain_ref).vertices().len(),
    );
    let memory =
        (terrain.terrain(terrain_ref)).map_or(0, |t| t.memory_bytes(terrain.shape(terrain_ref)));
    snap.shapes[board_shape] = record;
    let s = support_index.expect("found above") as u32;
    snap.contacts.retain(|c| c.i != s && c.j != s);
    terrain.restore(&snap)?;
    drop(snap);
    // One step each outside the timing: it lays out the arrays and lists every pair.
    boards.advance(1, &mut []);
    terrain.advance(1, &mut []);
    let (b0, t0) = (boards.phase_times(), terrain.phase_times());
    let (mut board_wall, mut terrain_wall) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        for (sim, walls) in [
            (&mut boards, &mut board_wall),
            (&mut terrain, &mut terrain_wall),
        ] {
            let t = Instant::now();
            sim.advance(opts.steps, &mut []);
            walls.push(t.elapsed().as_secs_f64());
        }
    }
    let least = |w: &[f64]| w.iter().copied().fold(f64::INFINITY, f64::min) / opts.steps as f64;
    let (b, t) = (least(&board_wall), least(&terrain_wall));
    let (b1, t1) = (boards.phase_times(), terrain.phase_times());
    let (bw, tw) = (
        board_wall.iter().sum::<f64>(),
        terrain_wall.iter().sum::<f64>(),
    );
    let result = TerrainBench {
        bodies: boards.free_body_count(),
        steps: opts.steps,
        threads: boards.threads(),
        triangles: count,
        raster_cell_m: cell,
        raster_side_m: side,
        board_wall_s: board_wall,
        terrain_wall_s: terrain_wall,
        board_s_per_step: b,
        terrain_s_per_step: t,
        terrain_extra_cost: t / b - 1.0,
        terrain_bytes_per_triangle: memory as f64 / count as f64,
        posed_vertices_bytes_per_triangle: (nv * std::mem::size_of::<talus_core::Vector>()) as f64
            / count as f64,
        terrain_build_s,
        share_list_rebuild: (
            (b1.rebuild - b0.rebuild).as_secs_f64() / bw,
            (t1.rebuild - t0.rebuild).as_secs_f64() / tw,
        ),
        share_contacts: (
            (b1.contacts - b0.contacts).as_secs_f64() / bw,
            (t1.contacts - t0.contacts).as_secs_f64() / tw,
        ),
        board_subcontacts: boards.subcontact_counts(),
        terrain_subcontacts: terrain.subcontact_counts(),
    };
    println!(
        "{}",
        serde_json::to_string(&result).map_err(|e| e.to_string())?
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::raster;

    /// Two triangles per square cell: the side over the cell, squared, times two.
    fn triangles(side: f64, cell: f64) -> f64 {
        2.0 * (side / cell).powi(2)
    }

    #[test]
    fn the_raster_holds_the_triangles_asked_for_over_the_board_or_at_its_cell() {
        let (_, cell, side) = raster(1_000_000, None);
        assert_eq!(side, 8.0);
        assert!((triangles(side, cell) / 1e6 - 1.0).abs() < 1e-9);
        let (text, cell, side) = raster(1_000_000, Some(0.0358));
        assert_eq!(cell, 0.0358);
        assert!((triangles(side, cell) / 1e6 - 1.0).abs() < 1e-9);
        assert!(text.contains(&format!("length: {side:e}")));
        // Never smaller than the board it replaces.
        assert_eq!(raster(100, Some(0.01)).2, 8.0);
    }
}
