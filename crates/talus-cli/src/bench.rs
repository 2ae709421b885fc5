//! `talus bench`: the one place where speed is measured.
//!
//! Prepares once (cached as a checkpoint) a pour of N bricks dropped in a block onto a 45 deg
//! board and flowing down it for 0.25 s, then times K steps from that state and prints one JSON object.
//! The prepared state is an ordinary checkpoint (see `docs/checkpoint.md`): the same packing can
//! be handed to another DEM code for a side-by-side comparison.

use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use talus_scenario::checkpoint;

/// Options of `talus bench`.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Number of bricks.
    pub bodies: usize,
    /// Steps to time.
    pub steps: u64,
    /// Solver threads (0: one per core).
    pub threads: usize,
    /// Folder of the cached prepared states.
    pub cache: PathBuf,
    /// Level-1 and level-2 Verlet margins (m).
    pub pair_margin: f64,
    pub subcontact_margin: f64,
    /// A rolling part added to both laws for the timed steps (`constant-torque`,
    /// `elastic-plastic`, mu_r = 0.1, kr = 0.1 N m/rad), or none: what rolling resistance costs.
    /// The prepared state is the same.
    pub rolling: Option<String>,
    /// With a number of triangles: the boards and a terrain of that many triangles timed side
    /// by side (`talus bench --terrain N`, [`crate::bench_terrain`]).
    pub terrain: Option<usize>,
    /// The terrain's raster cell (m): the terrain then grows to hold its triangles at that
    /// resolution; `None`: it covers the board's 8 x 8 m and its cell shrinks as they grow.
    pub terrain_cell: Option<f64>,
}

/// What `talus bench` prints.
#[derive(Serialize)]
struct BenchResult {
    bodies: usize,
    steps: u64,
    threads: usize,
    dt: f64,
    pair_margin: f64,
    subcontact_margin: f64,
    /// The rolling part of the timed steps, if any.
    rolling: Option<String>,
    wall_s: f64,
    body_steps_per_s: f64,
    /// Candidate sub-contacts (level 2) and active ones, at the end.
    candidate_subcontacts: usize,
    active_subcontacts: usize,
    body_pairs: usize,
    /// Body pairs without any candidate sub-contact or history (level 1 only).
    far_pairs: usize,
    /// Candidate evaluations per second (candidates x steps / wall time, end-of-run candidates).
    subcontact_evals_per_s: f64,
    /// Share of the wall time per phase.
    share_list_rebuild: f64,
    share_contacts: f64,
    share_integration: f64,
    share_observers: f64,
    list_rebuilds: u64,
    subcontact_refreshes: u64,
    /// Peak resident memory of the whole process (MB), loading of the prepared state included.
    peak_rss_mb: f64,
    /// Peak resident memory while the K steps ran (MB): the simulation with its contact lists,
    /// after what the loading freed was handed back to the system.
    peak_rss_stepping_mb: f64,
    /// `peak_rss_stepping_mb` per body (KB).
    kb_per_body: f64,
    /// Resident pages of the program's code and libraries (MB), part of every figure above.
    resident_code_mb: f64,
    /// `peak_rss_stepping_mb` without the code and libraries, per body (KB): the data.
    data_kb_per_body: f64,
    /// What the simulation holds, by part, per body (bytes; see `Simulation::memory_use`).
    bytes_per_body: std::collections::BTreeMap<&'static str, f64>,
    prepared_state: String,
    /// Wall-clock time (s) of one pass of the watchdog over the state at an output time (the
    /// checks and the in-memory snapshot of the last good state).
    watchdog_pass_s: f64,
    /// That pass as a fraction of the time of 1000 steps (one output interval of the
    /// baseline).
    watchdog_share_of_1000_steps: f64,
    /// Whether the pass found a problem (it should not on the bench's flow).
    watchdog_tripped: bool,
}

/// The bench's scenario for `n` bricks: a block of bricks above a 45 deg board, as RON text;
/// with `rolling`, the laws are the same bilinear parts with that rolling part added.
pub fn scenario_text(
    n: usize,
    pair_margin: f64,
    subcontact_margin: f64,
    rolling: Option<&str>,
) -> String {
    let (law, extra) = match rolling {
        None => ("law: \"bilinear\"".to_string(), ""),
        Some(r) => (
            format!(
                "model: (normal: \"bilinear\", tangential: \"coulomb-spring\", rolling: \"{r}\")"
            ),
            if r == "elastic-plastic" {
                ", mu_r: 0.1, kr: 0.1"
            } else {
                ", mu_r: 0.1"
            },
        ),
    };
    let side = ((n as f64 / 10.0).sqrt().ceil() as usize).max(1);
    let layers = n.div_ceil(side * side);
    format!(
        r#"Scenario(
    name: "bench-{n}",
    dt: 1e-5,
    pair_margin: {pair_margin:e},
    subcontact_margin: {subcontact_margin:e},
    duration: 0.25,
    output_interval: 0.01,
    materials: [(name: "brick", density: 1700.0), (name: "forex")],
    shapes: {{
        "brick": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
        "board": Board(length: 8.0, width: 8.0, radius: 0.001),
    }},
    supports: [(name: "slope", shape: "board", material: "forex", position: (0.0, 0.0, 0.0),
                orientation: AxisAngle(axis: (0.0, 0.0, 1.0), degrees: -45.0))],
    bodies: [
        Lattice(shape: "brick", material: "brick", origin: (-1.5, 1.5226, -{half:.4}),
                spacing: (0.0365, 0.017, 0.0365), counts: ({side}, {layers}, {side}), limit: {n},
                frame: AxisAngle(axis: (0.0, 0.0, 1.0), degrees: -45.0),
                orientation: AxisAngle(axis: (1.0, 0.0, 0.0), degrees: -90.0),
                random_orientation_seed: 7, max_tilt_deg: 15.0),
    ],
    contacts: [
        (materials: ("brick", "forex"), {law}, params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46{extra})),
        (materials: ("brick", "brick"), {law}, params: (kn: 1e5, en2: 0.13, kt_over_kn: 0.27, mu: 0.86{extra})),
    ],
)"#,
        half = (side - 1) as f64 * 0.0365 / 2.0
    )
}

/// The cached prepared state of the bench's pour (prepared first if missing).
pub fn prepared(opts: &BenchOptions) -> Result<PathBuf, String> {
    let (n, pm, sm) = (opts.bodies, opts.pair_margin, opts.subcontact_margin);
    let file = Path::new("bench.ron");
    let parse = |rolling: Option<&str>| {
        talus_scenario::parse(&scenario_text(n, pm, sm, rolling), file).map_err(|e| e.to_string())
    };
    std::fs::create_dir_all(&opts.cache).map_err(|e| format!("{}: {e}", opts.cache.display()))?;
    let cached = opts.cache.join(format!("pour-{}.json", opts.bodies));
    if !cached.exists() {
        eprintln!(
            "talus bench: preparing {} bricks (0.25 s of pour and flow), cached in {}",
            opts.bodies,
            cached.display()
        );
        let mut prep = parse(None)?.build().map_err(|e| e.to_string())?;
        prep.sim
            .set_threads(opts.threads)
            .map_err(|e| e.to_string())?;
        let steps = (prep.plan.duration / prep.sim.settings().dt).round() as u64;
        prep.sim.advance(steps, &mut []);
        checkpoint::write(&cached, &prep.sim.snapshot())?;
    }
    Ok(cached)
}

/// Runs the bench; prints the JSON object on stdout.
pub fn bench(opts: &BenchOptions) -> Result<(), String> {
    if let Some(triangles) = opts.terrain {
        return crate::bench_terrain::bench_terrain(opts, triangles);
    }
    let (n, pm, sm) = (opts.bodies, opts.pair_margin, opts.subcontact_margin);
    let loaded = talus_scenario::parse(
        &scenario_text(n, pm, sm, opts.rolling.as_deref()),
        Path::new("bench.ron"),
    )
    .map_err(|e| e.to_string())?;
    let cached = prepared(opts)?;
    let mut built = loaded.build().map_err(|e| e.to_string())?;
    built
        .sim
        .set_threads(opts.threads)
        .map_err(|e| e.to_string())?;
    built.sim.restore(&checkpoint::read(&cached)?)?;
    // One step outside the timing: it lays out the arrays and lists every pair.
    built.sim.advance(1, &mut []);
    let peak_loading = peak_rss_mb();
    reset_peak_rss();
    let before = built.sim.phase_times();
    let (rebuilds0, refreshes0) = (built.sim.list_rebuilds(), built.sim.subcontact_refreshes());
    // The step guard `talus run` sets (its checks run in the timed steps).
    let dog = talus_core::watchdog::Watchdog::new(Default::default(), &built.sim);
    built.sim.set_step_guard(Some(dog.step_guard(&built.sim)));
    let t0 = Instant::now();
    built.sim.advance(opts.steps, &mut []);
    let wall = t0.elapsed().as_secs_f64();
    let after = built.sim.phase_times();
    let share = |a: std::time::Duration, b: std::time::Duration| (a - b).as_secs_f64() / wall;
    let (cands, active) = built.sim.subcontact_counts();
    let bodies = built.sim.free_body_count();
    // One pass of the watchdog as `talus run` makes it at each output time (the energy budget,
    // the checks and the snapshot of the last good state kept in memory), against the time of
    // 1000 steps (the baseline's output interval).
    let t1 = Instant::now();
    let b = built.sim.budget();
    let tripped = built.sim.take_step_alarm().is_some()
        || dog.check_sample(&built.sim, (0.0, b.dissipated())).is_err();
    let kept = built.sim.snapshot();
    let watchdog_pass_s = t1.elapsed().as_secs_f64();
    drop(kept);
    let stepping = peak_rss_mb();
    let code = status_mb("RssFile:");
    let result = BenchResult {
        bodies,
        steps: opts.steps,
        threads: built.sim.threads(),
        dt: built.sim.settings().dt,
        pair_margin: opts.pair_margin,
        subcontact_margin: opts.subcontact_margin,
        rolling: opts.rolling.clone(),
        wall_s: wall,
        body_steps_per_s: bodies as f64 * opts.steps as f64 / wall,
        candidate_subcontacts: cands,
        active_subcontacts: active,
        body_pairs: built.sim.pair_count(),
        far_pairs: built.sim.far_pair_count(),
        subcontact_evals_per_s: cands as f64 * opts.steps as f64 / wall,
        share_list_rebuild: share(after.rebuild, before.rebuild),
        share_contacts: share(after.contacts, before.contacts),
        share_integration: share(after.integration, before.integration),
        share_observers: share(after.observers, before.observers),
        list_rebuilds: built.sim.list_rebuilds() - rebuilds0,
        subcontact_refreshes: built.sim.subcontact_refreshes() - refreshes0,
        peak_rss_mb: peak_loading.max(stepping),
        peak_rss_stepping_mb: stepping,
        kb_per_body: stepping * 1024.0 / bodies as f64,
        resident_code_mb: code,
        data_kb_per_body: (stepping - code) * 1024.0 / bodies as f64,
        bytes_per_body: (built.sim.memory_use().into_iter())
            .map(|(k, b)| (k, (b as f64 / bodies as f64).round()))
            .collect(),
        prepared_state: cached.display().to_string(),
        watchdog_pass_s,
        watchdog_share_of_1000_steps: watchdog_pass_s / (1000.0 * wall / opts.steps as f64),
        watchdog_tripped: tripped,
    };
    println!(
        "{}",
        serde_json::to_string(&result).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// Hands the memory freed by the loading back to the system, then restarts the count of the
/// peak resident memory from the current one (Linux; nothing elsewhere).
fn reset_peak_rss() {
    talus_core::heap::release_free_heap();
    // "5" resets the peak resident set size of the process (proc(5), clear_refs).
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory of this process (MB), from /proc (0 where unavailable).
fn peak_rss_mb() -> f64 {
    status_mb("VmHWM:")
}

/// A memory figure of this process's /proc status (MB; 0 where unavailable).
fn status_mb(key: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with(key)).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|k| k.parse::<f64>().ok())
            })
        })
        .map_or(0.0, |kb| kb / 1024.0)
}
