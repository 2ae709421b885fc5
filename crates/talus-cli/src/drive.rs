//! The step loop of `talus run`: the progress bar (or a line a minute in a batch log), the
//! energy balance tracked at every output, the periodic checkpoints with the run's record, and
//! the watchdog's checks with what a failed one writes (`watchdog.json`, `last-good.json`).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use talus_core::driver::{run_checked, Progress, RunPlan, RunStats};
use talus_core::observer::Observer;
use talus_core::snapshot::RunRecord;
use talus_core::watchdog::{Action, Trip, Watchdog, WatchdogSettings};
use talus_core::{Real, Simulation, SimulationError};
use talus_scenario::checkpoint;

/// Runs `plan` with a progress bar; tracks the worst energy balance error; writes periodic
/// checkpoints, each with the record of the run's start. `resumed`: the record of the run this
/// one continues, its observers already resumed.
#[allow(clippy::too_many_arguments)]
pub(crate) fn drive_with_bar(
    sim: &mut Simulation,
    observers: &mut [Box<dyn Observer>],
    names: &[&str],
    plan: &RunPlan,
    out_dir: &Path,
    quiet: bool,
    label: &str,
    checkpoint_every: Option<Real>,
    resumed: Option<RunRecord>,
    watchdog: &WatchdogSettings,
) -> Result<(RunStats, f64, f64, f64), SimulationError> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} {bar:40} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(label.to_string());
    let now = sim.budget();
    let record = resumed.unwrap_or(RunRecord {
        start_time: sim.time(),
        start_steps: sim.steps(),
        initial_total: now.total(),
        initial_potential: now.potential,
        worst_balance: 0.0,
        energy_drop: 0.0,
        overlaps: Default::default(),
    });
    sim.set_overlap_record(record.overlaps);
    let start_total = record.initial_total;
    let (mut worst, mut drop): (f64, f64) = (record.worst_balance, record.energy_drop);
    let released = std::cell::Cell::new(drop);
    let mut dog = Watchdog::new(watchdog.clone(), sim);
    // The last state that passed the checks, kept in memory to be written if a later one fails.
    if let Err(t) = dog.check_start(sim) {
        if dog.report(&t) {
            trip(&t, &dog, sim, out_dir, None)?;
        }
    }
    let mut start = sim.snapshot();
    start.run = Some(record);
    let last_good = std::cell::RefCell::new(start);
    sim.set_step_guard(Some(dog.step_guard(sim)));
    let dog = std::cell::RefCell::new(dog);
    let watch_s = std::cell::Cell::new(0.0);
    let check = |sim: &mut Simulation| {
        let t0 = std::time::Instant::now();
        let _timed = Timed(&watch_s, t0);
        if let Some(alarm) = sim.take_step_alarm() {
            let mut dog = dog.borrow_mut();
            let t = dog.check_alarm(sim, &alarm);
            if dog.report(&t) {
                trip(&t, &dog, sim, out_dir, Some(&*last_good.borrow()))?;
            }
        }
        let b = sim.budget();
        let error = (b.total() - start_total).abs();
        let r = released
            .get()
            .max(record.initial_potential - b.potential)
            .max(b.dissipated());
        let mut dog = dog.borrow_mut();
        match dog.check_sample(sim, (error, r)) {
            Err(t) if dog.report(&t) => trip(&t, &dog, sim, out_dir, Some(&*last_good.borrow())),
            _ => Ok(()),
        }
    };
    let mut next_checkpoint = checkpoint_every.map(|c| sim.time() + c);
    let start_time = record.start_time;
    // Without a terminal (a batch job's log) the bar is invisible: a line a minute instead.
    let log_lines = !quiet && !std::io::stderr().is_terminal();
    let mut next_line = 60.0;
    let on_sample = |sim: &mut Simulation, observers: &[Box<dyn Observer>], p: &Progress| {
        let b = sim.budget();
        worst = worst.max((b.total() - start_total).abs());
        drop = drop
            .max(record.initial_potential - b.potential)
            .max(b.dissipated());
        released.set(drop);
        let mut snap = sim.snapshot();
        snap.run = Some(RunRecord {
            worst_balance: worst,
            energy_drop: drop,
            overlaps: sim.overlap_record(),
            ..record
        });
        snap.observers = names
            .iter()
            .zip(observers)
            .filter_map(|(name, o)| Some((name.to_string(), o.save()?)))
            .collect();
        if let (Some(next), Some(every)) = (next_checkpoint, checkpoint_every) {
            if sim.time() >= next - 0.5 * sim.settings().dt {
                checkpoint::write(&out_dir.join("checkpoint.json"), &snap)
                    .map_err(SimulationError::Output)?;
                next_checkpoint = Some(next + every);
            }
        }
        *last_good.borrow_mut() = snap;
        let frac = ((p.time - start_time) / (p.end_time - start_time)).clamp(0.0, 1.0);
        bar.set_position((frac * 1000.0) as u64);
        let rate = p.steps as f64 / p.wall_s.max(1e-9);
        let left = (p.end_time - p.time) / sim.settings().dt / rate.max(1e-9);
        let status = format!(
            "t = {:.3} / {:.3} s, {:.0} steps/s, {:.0} s left",
            p.time, p.end_time, rate, left
        );
        if log_lines && p.wall_s >= next_line {
            next_line += 60.0;
            eprintln!(
                "talus: {label} {status}, kinetic {:.3e} J, balance error {:.1e} J",
                b.kinetic_total(),
                (b.total() - start_total).abs()
            );
        }
        bar.set_message(status);
        Ok(())
    };
    if resumed.is_none() {
        for o in observers.iter_mut() {
            o.start(sim, out_dir)
                .map_err(|e| SimulationError::Output(e.to_string()))?;
        }
    }
    let result = run_checked(sim, observers, plan, check, on_sample);
    bar.finish_and_clear();
    let stats = result?;
    Ok((stats, worst, drop, watch_s.get()))
}

/// Adds the time since its start to a total when dropped.
struct Timed<'a>(&'a std::cell::Cell<f64>, std::time::Instant);

impl Drop for Timed<'_> {
    fn drop(&mut self) {
        self.0.set(self.0.get() + self.1.elapsed().as_secs_f64());
    }
}

/// Reports a failed watchdog check: a warning, or (stopping) the error with a checkpoint of
/// the state at the trip where it is finite (`watchdog.json`) and one of the last state that
/// passed the checks (`last-good.json`: the previous output time, or the start; it carries the
/// run record, so `--from` resumes from it). `last_good` is `None` before the first step.
fn trip(
    t: &Trip,
    dog: &Watchdog,
    sim: &mut Simulation,
    out_dir: &Path,
    last_good: Option<&talus_core::snapshot::Snapshot>,
) -> Result<(), SimulationError> {
    if dog.action_of(t.check) == Action::Warn {
        eprintln!("talus: warning: {t} (the scenario's watchdog warns only)");
        return Ok(());
    }
    let Some(last_good) = last_good else {
        return Err(SimulationError::Watchdog(format!(
            "{t} (refused before the first step; nothing was run)"
        )));
    };
    let mut kept = String::new();
    if t.finite {
        let path = out_dir.join("watchdog.json");
        kept += &match checkpoint::write(&path, &sim.snapshot()) {
            Ok(()) => format!("; the state at the trip is in {}", path.display()),
            Err(e) => format!("; its state could not be written: {e}"),
        };
    }
    let path = out_dir.join("last-good.json");
    kept += &match checkpoint::write(&path, last_good) {
        Ok(()) => format!(
            "; the last good state (t = {} s) is in {}",
            last_good.time,
            path.display()
        ),
        Err(e) => format!("; the last good state could not be written: {e}"),
    };
    Err(SimulationError::Watchdog(format!("{t}{kept}")))
}
