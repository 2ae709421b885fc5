//! `talus run`: build a scenario, run it with a progress bar, write the run folder.

use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use talus_core::driver::{run as drive, Progress};
use talus_core::output::write_atomic;

/// What `summary.json` holds for any run.
#[derive(Serialize)]
struct Summary {
    scenario: String,
    bodies: usize,
    dt: f64,
    critical_dt: Option<f64>,
    steps: u64,
    simulated_s: f64,
    wall_s: f64,
    at_rest: bool,
    threads: usize,
    list_rebuilds: u64,
    /// Wall-clock seconds per phase: rebuild, contacts, integration, observers.
    phase_s: [f64; 4],
    /// Candidate and active sub-contacts at the end.
    subcontacts: (usize, usize),
    /// Largest |potential + kinetic + stored + dissipated - initial| over the samples, as a
    /// fraction of the initial potential energy drop available (J/J); null without gravity work.
    energy_balance_error: Option<f64>,
    final_budget: talus_core::EnergyBudget,
}

pub fn run(path: &Path, out: Option<&Path>, quiet: bool) -> ExitCode {
    let loaded = match talus_scenario::load(path) {
        Ok(l) => l,
        Err(e) => return fail(&e.to_string()),
    };
    let mut built = match loaded.build() {
        Ok(b) => b,
        Err(e) => return fail(&e.to_string()),
    };
    let out_dir: PathBuf = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("runs").join(&loaded.scenario.name));
    if let Err(e) = std::fs::create_dir_all(&out_dir) {
        return fail(&format!("cannot create {}: {e}", out_dir.display()));
    }
    let bodies = built
        .sim
        .world()
        .query::<&talus_core::Inertia>()
        .iter()
        .count();
    eprintln!(
        "talus: {} - {} bodies, dt = {:e} s (critical {}), {} s simulated, {} threads -> {}",
        loaded.scenario.name,
        bodies,
        loaded.scenario.dt,
        built
            .critical_dt
            .map_or("n/a".into(), |c| format!("{c:.2e} s")),
        loaded.scenario.duration,
        rayon_threads(),
        out_dir.display()
    );
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let initial = built.sim.budget();
    let mut worst: f64 = 0.0;
    let mut peak_drop: f64 = 0.0;
    let start_total = initial.total();
    let result = drive(
        &mut built.sim,
        &mut built.observers,
        &built.plan,
        &out_dir,
        |sim, p: &Progress| {
            let b = sim.budget();
            worst = worst.max((b.total() - start_total).abs());
            peak_drop = peak_drop
                .max(initial.potential - b.potential)
                .max(b.dissipated());
            let frac = (p.time / p.end_time).clamp(0.0, 1.0);
            bar.set_position((frac * 1000.0) as u64);
            let rate = p.steps as f64 / p.wall_s.max(1e-9);
            let left = (p.end_time - p.time) / sim.settings().dt / rate.max(1e-9);
            bar.set_message(format!(
                "t = {:.4} / {:.4} s, {:.0} steps/s, {:.0} s left",
                p.time, p.end_time, rate, left
            ));
            Ok(())
        },
    );
    bar.finish_and_clear();
    let stats = match result {
        Ok(s) => s,
        Err(e) => return fail(&e.to_string()),
    };
    let summary = Summary {
        scenario: loaded.scenario.name.clone(),
        bodies,
        dt: loaded.scenario.dt,
        critical_dt: built.critical_dt,
        steps: stats.steps,
        simulated_s: built.sim.time(),
        wall_s: stats.wall_s,
        at_rest: stats.at_rest,
        threads: rayon_threads(),
        list_rebuilds: built.sim.list_rebuilds(),
        phase_s: {
            let t = built.sim.phase_times();
            [t.rebuild, t.contacts, t.integration, t.observers].map(|d| d.as_secs_f64())
        },
        subcontacts: built.sim.subcontact_counts(),
        energy_balance_error: (peak_drop > 0.0).then(|| worst / peak_drop),
        final_budget: built.sim.budget(),
    };
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    if let Err(e) = write_atomic(&out_dir.join("summary.json"), json.as_bytes()) {
        return fail(&format!("cannot write summary.json: {e}"));
    }
    eprintln!(
        "talus: done, {} steps in {:.1} s ({:.0} steps/s){}",
        stats.steps,
        stats.wall_s,
        stats.steps as f64 / stats.wall_s.max(1e-9),
        if stats.at_rest { ", mass at rest" } else { "" }
    );
    ExitCode::SUCCESS
}

fn rayon_threads() -> usize {
    rayon::current_num_threads()
}

fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}
