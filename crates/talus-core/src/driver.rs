//! Running a simulation for a duration, sampling observers at a fixed output interval.

use crate::observer::Observer;
use crate::simulation::{Simulation, SimulationError};
use crate::Real;
use std::path::Path;
use std::time::Instant;

/// How long to run and how often to sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunPlan {
    /// Simulated time to run for (s), from the current time.
    pub duration: Real,
    /// Simulated time between two samples of the observers (s).
    pub output_interval: Real,
    /// Stop early once the total kinetic energy stays below this (J) at a sample after
    /// `min_time` (s); `None` never stops early.
    pub rest_threshold: Option<(Real, Real)>,
}

/// What happened during a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStats {
    /// Steps done.
    pub steps: u64,
    /// Wall-clock time (s).
    pub wall_s: Real,
    /// Whether the run stopped because the mass came to rest.
    pub at_rest: bool,
}

/// Progress of a run, passed to the caller's callback after each sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated time now (s).
    pub time: Real,
    /// Simulated time at the end of the run (s).
    pub end_time: Real,
    /// Steps done in this run.
    pub steps: u64,
    /// Wall-clock seconds since the start of this run.
    pub wall_s: Real,
}

/// Runs `sim` as `plan` says: observers start, sample at every output time, finish at the end.
/// `on_sample` is called after each sample with the observers (progress bars, checkpoints: it
/// may take snapshots, with what the observers save).
pub fn run(
    sim: &mut Simulation,
    observers: &mut [Box<dyn Observer>],
    plan: &RunPlan,
    out_dir: &Path,
    on_sample: impl FnMut(
        &mut Simulation,
        &[Box<dyn Observer>],
        &Progress,
    ) -> Result<(), SimulationError>,
) -> Result<RunStats, SimulationError> {
    for o in observers.iter_mut() {
        o.start(sim, out_dir).map_err(out)?;
    }
    run_started(sim, observers, plan, on_sample)
}

fn out(e: std::io::Error) -> SimulationError {
    SimulationError::Output(e.to_string())
}

/// [`run`] for observers already started (or resumed, see [`Observer::resume`]).
pub fn run_started(
    sim: &mut Simulation,
    observers: &mut [Box<dyn Observer>],
    plan: &RunPlan,
    on_sample: impl FnMut(
        &mut Simulation,
        &[Box<dyn Observer>],
        &Progress,
    ) -> Result<(), SimulationError>,
) -> Result<RunStats, SimulationError> {
    run_checked(sim, observers, plan, |_| Ok(()), on_sample)
}

/// [`run_started`] with `check` called at every output time before the observers sample: an
/// error there (the watchdog's) stops the run before anything of that state is written.
pub fn run_checked(
    sim: &mut Simulation,
    observers: &mut [Box<dyn Observer>],
    plan: &RunPlan,
    mut check: impl FnMut(&mut Simulation) -> Result<(), SimulationError>,
    mut on_sample: impl FnMut(
        &mut Simulation,
        &[Box<dyn Observer>],
        &Progress,
    ) -> Result<(), SimulationError>,
) -> Result<RunStats, SimulationError> {
    let dt = sim.settings().dt;
    let start_step = sim.steps();
    let total = (plan.duration / dt).round() as u64;
    let per_sample = ((plan.output_interval / dt).round() as u64).max(1);
    let t0 = Instant::now();
    let mut done = 0;
    let mut at_rest = false;
    while done < total {
        let n = per_sample.min(total - done);
        sim.advance(n, observers);
        // A stopping step guard may end the advance early: `check` then reports it.
        done = sim.steps() - start_step;
        check(sim)?;
        for o in observers.iter_mut() {
            o.sample(sim).map_err(out)?;
        }
        let progress = Progress {
            time: sim.time(),
            end_time: (start_step + total) as Real * dt,
            steps: done,
            wall_s: t0.elapsed().as_secs_f64(),
        };
        on_sample(sim, observers, &progress)?;
        if let Some((threshold, min_time)) = plan.rest_threshold {
            if sim.time() >= min_time && sim.budget().kinetic_total() < threshold {
                at_rest = true;
                break;
            }
        }
    }
    for o in observers.iter_mut() {
        o.finish(sim).map_err(out)?;
    }
    Ok(RunStats {
        steps: done,
        wall_s: t0.elapsed().as_secs_f64(),
        at_rest,
    })
}
