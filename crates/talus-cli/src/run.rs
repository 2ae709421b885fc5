//! `talus run`: prepare the packing if the scenario says so (or restart from a checkpoint), run
//! with a progress bar, and write the run folder: `summary.json`, the observers' files,
//! `checkpoint.json` (periodic) and `final.json` (the end state), `assumptions.md`.

use crate::drive::drive_with_bar;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use talus_core::observer::Observer;
use talus_core::output::write_atomic;
use talus_core::{Name, Simulation, SimulationError, Support, Velocity};
use talus_scenario::checkpoint;

/// Options of `talus run`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (default `runs/<scenario name>`).
    pub out: Option<PathBuf>,
    /// No progress bar.
    pub quiet: bool,
    /// Start from this checkpoint instead of the scenario's bodies (and skip the preparation).
    pub from: Option<PathBuf>,
    /// Prepare again even if the run folder holds a prepared packing.
    pub fresh: bool,
    /// Use this prepared packing (a `prepared.json` of another run) instead of pouring: the
    /// run starts from it at t = 0, as after its own preparation.
    pub prepared: Option<PathBuf>,
    /// Solver threads (0: one per core).
    pub threads: usize,
}

/// What `summary.json` holds for any run.
#[derive(Serialize)]
struct Summary {
    scenario: String,
    bricks: usize,
    dt: f64,
    critical_dt: Option<f64>,
    steps: u64,
    simulated_s: f64,
    wall_s: f64,
    preparation_wall_s: f64,
    at_rest: bool,
    threads: usize,
    list_rebuilds: u64,
    subcontact_refreshes: u64,
    /// Wall-clock seconds per phase: rebuild, contacts, integration, observers.
    phase_s: [f64; 4],
    /// Candidate and active sub-contacts at the end.
    subcontacts: (usize, usize),
    /// Wall-clock seconds the watchdog's checks took (docs/robustness.md).
    watchdog_s: f64,
    /// The deepest overlaps of the run, watched at every step (fractions of the sum of the two
    /// sweeping radii; times in s).
    deepest_overlap: talus_core::watchdog::OverlapRecord,
    /// The watchdog's overlap threshold they are counted against (fraction of the sum).
    overlap_threshold: f64,
    /// Largest |potential + kinetic + stored + dissipated - initial| over the samples, as a
    /// fraction of the initial potential energy relative to the lowest point reached (J/J).
    energy_balance_error: Option<f64>,
    final_budget: talus_core::EnergyBudget,
    /// The prepared packing's fill, if the run started from one.
    packing: Option<PackingSummary>,
    /// The device's slope angle (deg) and phi_ap top point (m), tilt applied, for the report.
    #[serde(skip_serializing_if = "Option::is_none")]
    slope_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    top_point_m: Option<[f64; 2]>,
    /// The families of blocks: the laws asked for and what was drawn (docs/geometry.md).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    families: Vec<talus_scenario::family::FamilySummary>,
}

/// The fill of the prepared packing (see `talus_core::packing`), under the preparation's gravity.
#[derive(Serialize)]
struct PackingSummary {
    /// Bulk volume under the free surface (l).
    bulk_l: f64,
    /// Mean height of the free surface above the floor (m).
    level_m: f64,
    /// Solid volume / bulk volume.
    solid_fraction: f64,
    /// Solid fraction away from walls, floor and surface.
    core_solid_fraction: Option<f64>,
    /// Total mass of the free bodies / bulk volume (kg/m^3).
    apparent_density: f64,
}

/// `talus run SCENARIO`: reads the scenario and runs it (see [`run_loaded`]); errors are printed.
pub fn run(path: &Path, opts: &RunOptions) -> ExitCode {
    let loaded = match talus_scenario::load(path) {
        Ok(l) => l,
        Err(e) => return fail(&e.to_string()),
    };
    match run_loaded(&loaded, opts, Vec::new()) {
        Ok(_) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// `talus run` of a scenario already read (the Python package's `talus.run`), with `extra`
/// observers beside the scenario's (they sample at its output times); returns the run folder.
pub fn run_loaded(
    loaded: &talus_scenario::Loaded,
    opts: &RunOptions,
    extra: Vec<Box<dyn Observer>>,
) -> Result<PathBuf, Failure> {
    let out_dir: PathBuf = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&loaded.scenario.name));
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let _lock = crate::runlock::RunLock::take(&out_dir)?;
    run_in(loaded, &out_dir, opts, extra)?;
    Ok(out_dir)
}

/// Why a run failed, with its exit code: 2 for bad input, 3 for a run the watchdog stopped.
#[derive(Clone, Debug)]
pub struct Failure {
    /// What went wrong, as `talus run` prints it after `error: `.
    pub message: String,
    /// The exit code of `talus run`.
    pub code: u8,
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure { message, code: 2 }
    }
}

/// The exit code of `talus run` when the watchdog stopped the run.
pub const WATCHDOG_EXIT: u8 = 3;

fn failure(e: SimulationError) -> Failure {
    let code = match e {
        SimulationError::Watchdog(_) => WATCHDOG_EXIT,
        _ => 2,
    };
    Failure {
        message: e.to_string(),
        code,
    }
}

fn run_in(
    loaded: &talus_scenario::Loaded,
    out_dir: &Path,
    opts: &RunOptions,
    extra: Vec<Box<dyn Observer>>,
) -> Result<(), Failure> {
    let s = &loaded.scenario;
    let mut built = loaded.build().map_err(|e| e.to_string())?;
    // After the scenario's own, so that a resume pairs those with their definitions.
    built.observers.extend(extra);
    built
        .sim
        .set_threads(opts.threads)
        .map_err(|e| e.to_string())?;
    let bricks = built.sim.free_body_count();
    if !s.assumptions.is_empty() {
        let text: String = s.assumptions.iter().map(|a| format!("- {a}\n")).collect();
        write_atomic(
            &out_dir.join("assumptions.md"),
            format!("# Assumptions of `{}`\n\n{text}", s.name).as_bytes(),
        )
        .map_err(|e| e.to_string())?;
    }
    eprintln!(
        "talus: {} - {} bricks, dt = {:e} s (critical {}), {} s simulated, {} threads -> {}",
        s.name,
        bricks,
        s.dt,
        built
            .critical_dt
            .map_or("n/a".into(), |c| format!("{c:.2e} s")),
        s.duration,
        built.sim.threads(),
        out_dir.display()
    );

    // The starting state: a checkpoint, a prepared packing, or the scenario's bodies.
    let mut preparation_wall_s = 0.0;
    let mut packing = None;
    let mut resumed = None;
    if let Some(from) = &opts.from {
        let snap = checkpoint::read(from)?;
        built
            .sim
            .restore(&snap)
            .map_err(|e| format!("{}: {e}", from.display()))?;
        // A checkpoint of a run goes on to that run's end; a packing without a run record
        // (a prepared.json, another tool's file) runs the scenario's duration from its time.
        if let Some(r) = snap.run {
            let end = r.start_time + s.duration;
            built.plan.duration = end - snap.time;
            if built.plan.duration < 0.5 * s.dt {
                return Err(format!(
                    "{}: the checkpoint is at t = {} s, the end of the run it was taken in \
                     (started at {} s, duration {} s): nothing left to run",
                    from.display(),
                    snap.time,
                    r.start_time,
                    s.duration
                )
                .into());
            }
        }
        let own_folder = from
            .parent()
            .and_then(|p| p.canonicalize().ok())
            .zip(out_dir.canonicalize().ok())
            .is_some_and(|(a, b)| a == b);
        match snap.run {
            Some(r) if own_folder => {
                for (o, def) in built.observers.iter_mut().zip(&s.observers) {
                    if !o
                        .resume(&built.sim, out_dir, &r, snap.observers.get(&def.name))
                        .map_err(|e| e.to_string())?
                    {
                        return Err(format!(
                            "observer `{}` cannot continue its outputs in {} from t = {} s \
                             (missing, or ending before the checkpoint): resume into another \
                             folder with --out",
                            def.name,
                            out_dir.display(),
                            snap.time
                        )
                        .into());
                    }
                }
                resumed = Some(r);
                eprintln!(
                    "talus: resuming from {} at t = {} s, appending to the outputs of {} \
                     (rows after t dropped) until t = {} s",
                    from.display(),
                    snap.time,
                    out_dir.display(),
                    snap.time + built.plan.duration
                );
            }
            _ => eprintln!(
                "talus: restarted from {} at t = {} s, until t = {} s",
                from.display(),
                snap.time,
                snap.time + built.plan.duration
            ),
        }
    } else if s.preparation.is_some() || opts.prepared.is_some() {
        let prepared = opts
            .prepared
            .clone()
            .unwrap_or_else(|| out_dir.join("prepared.json"));
        if opts.prepared.is_none() && (opts.fresh || !prepared.exists()) {
            let mut prep = loaded.build_preparation().map_err(|e| e.to_string())?;
            prep.sim
                .set_threads(opts.threads)
                .map_err(|e| e.to_string())?;
            let (stats, _, _, _) = drive_with_bar(
                &mut prep.sim,
                &mut [],
                &[],
                &prep.plan,
                out_dir,
                opts.quiet,
                "preparing",
                None,
                None,
                &prep.watchdog,
            )
            .map_err(failure)?;
            preparation_wall_s = stats.wall_s;
            let snap = prep.sim.snapshot();
            checkpoint::write(&prepared, &snap)?;
            eprintln!(
                "talus: prepared in {:.1} s ({} steps, {}at rest) -> {}",
                stats.wall_s,
                stats.steps,
                if stats.at_rest { "" } else { "not " },
                prepared.display()
            );
        } else {
            eprintln!(
                "talus: reusing the prepared packing {} (--fresh to pour again)",
                prepared.display()
            );
        }
        // The supports' motion of the run (the pour kept them still), to set again once the
        // packing is restored.
        let motions: Vec<(String, Velocity)> = built
            .sim
            .world()
            .query::<(&Name, &Velocity, &Support)>()
            .iter()
            .map(|(n, v, _)| (n.0.clone(), *v))
            .collect();
        let snap = checkpoint::read(&prepared)?;
        built
            .sim
            .restore(&snap)
            .map_err(|e| format!("{}: {e}", prepared.display()))?;
        for (n, v, _) in built
            .sim
            .world_mut()
            .query_mut::<(&Name, &mut Velocity, &Support)>()
        {
            if let Some((_, run)) = motions.iter().find(|(name, _)| *name == n.0) {
                *v = *run;
            }
        }
        built.sim.restart_clock();
        let gravity = loaded.preparation_gravity().map_err(|e| e.to_string())?;
        let densities: Vec<Option<f64>> = s.materials.iter().map(|m| m.density).collect();
        packing = measure_packing(&built.sim, gravity, &densities);
        // The preparation kept every support; the run removes them as the scenario says.
        for sup in &s.supports {
            built.sim.set_removal_time(&sup.name, sup.removed_at);
        }
    }

    talus_core::heap::release_free_heap(); // what the loading or the pour freed
    let (stats, worst, drop, watchdog_s) = drive_with_bar(
        &mut built.sim,
        &mut built.observers,
        &s.observers
            .iter()
            .map(|o| o.name.as_str())
            .collect::<Vec<_>>(),
        &built.plan,
        out_dir,
        opts.quiet,
        "running",
        s.checkpoint_interval,
        resumed,
        &built.watchdog,
    )
    .map_err(failure)?;
    let (slope_deg, top_point_m) = loaded.report_geometry();
    let summary = Summary {
        scenario: s.name.clone(),
        bricks,
        dt: s.dt,
        critical_dt: built.critical_dt,
        steps: resumed.map_or(stats.steps, |r| built.sim.steps() - r.start_steps),
        simulated_s: built.sim.time(),
        wall_s: stats.wall_s,
        preparation_wall_s,
        at_rest: stats.at_rest,
        threads: built.sim.threads(),
        list_rebuilds: built.sim.list_rebuilds(),
        subcontact_refreshes: built.sim.subcontact_refreshes(),
        phase_s: {
            let t = built.sim.phase_times();
            [t.rebuild, t.contacts, t.integration, t.observers].map(|d| d.as_secs_f64())
        },
        subcontacts: built.sim.subcontact_counts(),
        watchdog_s,
        deepest_overlap: built.sim.overlap_record(),
        overlap_threshold: built.watchdog.overlap_fraction,
        energy_balance_error: (drop > 0.0).then(|| worst / drop),
        final_budget: built.sim.budget(),
        packing,
        slope_deg,
        top_point_m,
        families: std::mem::take(&mut built.families),
    };
    checkpoint::write(&out_dir.join("final.json"), &built.sim.snapshot())?;
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    write_atomic(&out_dir.join("summary.json"), json.as_bytes())
        .map_err(|e| format!("cannot write summary.json: {e}"))?;
    // A run with frames gets its report (deposit, figures, comparison with the paper).
    if out_dir.join("frames").is_dir() {
        match talus_report::report(out_dir) {
            Ok(r) => eprintln!(
                "talus: report {} (L = {:.1} cm, R = {:.1} cm, W = {:.1} cm, phi_CM = {:.1} deg, phi_ap = {:.1} deg)",
                out_dir.join("report.html").display(),
                r.deposit.l_cm,
                r.deposit.r_cm,
                r.deposit.w_cm,
                r.deposit.phi_cm_deg,
                r.deposit.phi_ap_deg
            ),
            Err(e) => eprintln!("talus: no report: {e}"),
        }
    }
    eprintln!(
        "talus: done, {} steps in {:.1} s ({:.0} steps/s, {:.2e} body-steps/s){}",
        stats.steps,
        stats.wall_s,
        stats.steps as f64 / stats.wall_s.max(1e-9),
        stats.steps as f64 * bricks as f64 / stats.wall_s.max(1e-9),
        if stats.at_rest { ", mass at rest" } else { "" }
    );
    Ok(())
}

/// Measures and prints the fill of the packing in `sim`, settled under `gravity` (m/s^2).
/// `densities`: each material's density (kg/m^3), by index: a body's volume is its mass over it.
fn measure_packing(
    sim: &Simulation,
    g: talus_core::Vector,
    densities: &[Option<f64>],
) -> Option<PackingSummary> {
    let world = sim.world();
    let mut q = world.query::<(&talus_core::ShapeRef, &talus_core::Inertia)>();
    // Columns as wide as the largest body (bodies of a family differ in size).
    let (reach, mass) = q.iter().fold((None::<f64>, 0.0), |(r, m), (s, i)| {
        let b = sim.shape(*s).bounding_radius();
        (Some(r.map_or(b, |r| r.max(b))), m + i.mass)
    });
    let column = 2.0 * reach?;
    let density = |m: u16| densities.get(m as usize).copied().flatten();
    let fill = talus_core::packing::measure_with(sim, g, column, Some(&density))?;
    let p = PackingSummary {
        bulk_l: fill.bulk_volume * 1e3,
        level_m: fill.level,
        solid_fraction: fill.solid_fraction,
        core_solid_fraction: fill.core_solid_fraction,
        apparent_density: mass / fill.bulk_volume,
    };
    eprintln!(
        "talus: packing of {} bodies: level {:.3} m, bulk {:.1} l, solid fraction {:.3} (core {}), apparent density {:.0} kg/m3",
        fill.bodies,
        p.level_m,
        p.bulk_l,
        p.solid_fraction,
        p.core_solid_fraction
            .map_or("n/a".into(), |c| format!("{c:.3}")),
        mass / fill.bulk_volume
    );
    Some(p)
}

fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}
