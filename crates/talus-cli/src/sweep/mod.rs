//! `talus sweep`: variants of a base scenario, run side by side and compared.
//!
//! A sweep file (RON, see `docs/sweeps.md`) names a base scenario and lists variants, each a name
//! plus edits: any field of the base by path (`set`), the contact law and parameters of
//! material pairs, the seed of the pour
//! (`random_orientation_seed` of every `Lattice`, `seed` of every `Random` and `Family`), the duration. With `seeds: [...]` every
//! variant runs once per seed, so that the comparison gives a mean and a spread over packings.
//!
//! Runs share their preparation: for each distinct packing (seed, and the edits of pairs whose
//! preparation law is the run's law) the pour is prepared once, into `prepared/<key>.json`, and
//! copied as `prepared.json` into every run folder of that packing, which `talus run` then reuses
//! exactly as it reuses its own (clock restarted at 0, supports removed as the scenario says).
//! Runs go in parallel threads, at most one per core, each run's solver getting its share of
//! the cores. Then `comparison.csv`, `comparison.md` and PNG plots are written.

pub use crate::compare::{compare, mean_spread, RunRow, DEPOSIT_KEYS};
use crate::run::{self, RunOptions};
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use talus_core::output::write_atomic;
use talus_scenario::schema::ContactDef;

mod plan;
pub use plan::plan;

/// A sweep file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "Sweep")]
pub struct SweepFile {
    /// Name of the sweep (default output folder `runs/sweeps/<name>`).
    pub name: String,
    /// The base scenario, relative to the sweep file's folder.
    pub base: String,
    /// Seeds of the pour: every variant runs once per seed. Empty: the base's seeds.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// The variants.
    pub variants: Vec<Variant>,
}

/// One variant: a name and its edits of the base scenario.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name, used in folder names and tables (letters, digits, `-`, `_`).
    pub name: String,
    /// Contact laws replacing those of the same material pair in the base's `contacts`.
    #[serde(default)]
    pub contacts: Vec<ContactDef>,
    /// Seeds of this variant's pour, instead of the sweep's.
    #[serde(default)]
    pub seeds: Option<Vec<u64>>,
    /// Simulated time (s), instead of the base's `duration`.
    #[serde(default)]
    pub duration: Option<f64>,
    /// Slope angle (deg), instead of the base's `slope_deg`: the base's `tilt` (its hinge and
    /// fixed supports) turns the device by the difference. Each angle pours its own packing.
    #[serde(default)]
    pub slope_deg: Option<f64>,
    /// Any value of the base, by field path (see [`crate::ronpath`]), set to the given RON
    /// text: `{"dt": "2e-5", "supports[name=gate].removed_at": "0.05"}`.
    #[serde(default)]
    pub set: std::collections::BTreeMap<String, String>,
    /// The variant's edits leave the pour as it is: it starts from the base's packing of the
    /// same seed even where an edit would otherwise make it pour its own (a time step or a
    /// board's radius studied on the avalanche alone, say).
    #[serde(default)]
    pub same_packing: bool,
}

/// Options of `talus sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Output folder (default `runs/sweeps/<name>`).
    pub out: Option<PathBuf>,
    /// Only write one standalone scenario per run into this folder, and `runs.txt`.
    pub emit: Option<PathBuf>,
    /// Do not run: compare the run folders already in the output folder (those finished, when
    /// some are not).
    pub collect: bool,
    /// Concurrent runs (0: one per core, at most the number of runs).
    pub jobs: usize,
    /// Prepare the packings and run the runs again even if the sweep folder holds them.
    pub fresh: bool,
}

/// One run of the sweep: a variant with one seed.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// Folder and row name: the variant's, with `-s<seed>` when seeds are swept.
    pub name: String,
    /// The variant's name.
    pub variant: String,
    /// Seed of the pour (`None`: the base's).
    pub seed: Option<u64>,
    /// The standalone scenario text.
    pub text: String,
    /// Key of the packing it starts from: runs with the same key share the preparation.
    pub packing: String,
}

/// Reads a sweep file and its base scenario.
pub fn load(path: &Path) -> Result<(SweepFile, String), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let sweep: SweepFile = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(&text)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&sweep.base);
    let base =
        std::fs::read_to_string(&base_path).map_err(|e| format!("{}: {e}", base_path.display()))?;
    Ok((sweep, base))
}

fn parallel<T: Sync>(
    items: &[T],
    jobs: usize,
    f: impl Fn(&T) -> Result<(), String> + Sync,
) -> Vec<String> {
    let next = AtomicUsize::new(0);
    let errors = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(item) = items.get(k) else { break };
                if let Err(e) = f(item) {
                    errors.lock().unwrap_or_else(|p| p.into_inner()).push(e);
                }
            });
        }
    });
    errors.into_inner().unwrap_or_else(|p| p.into_inner())
}

fn prepare(text: &str, name: &str, out: &Path, threads: usize) -> Result<(), String> {
    let loaded = talus_scenario::parse(text, Path::new(name)).map_err(|e| e.to_string())?;
    let mut prep = loaded.build_preparation().map_err(|e| e.to_string())?;
    prep.sim.set_threads(threads).map_err(|e| e.to_string())?;
    let dir = out.parent().unwrap_or(Path::new("."));
    let stats = talus_core::driver::run(&mut prep.sim, &mut [], &prep.plan, dir, |_, _, _| Ok(()))
        .map_err(|e| e.to_string())?;
    talus_scenario::checkpoint::write(out, &prep.sim.snapshot())?;
    // The packing's fabric, in the frame of the slope it lies on, so that pours can be compared.
    let s = &loaded.scenario;
    let slope_deg = s.slope_deg.unwrap_or(0.0) - s.tilt.as_ref().map_or(0.0, |t| t.degrees);
    let f = crate::fabric::measure(
        out,
        &talus_report::fabric::FabricOptions {
            slope_deg,
            ..Default::default()
        },
        None,
    )?;
    eprintln!(
        "talus sweep: prepared {name} in {:.1} s ({} steps, {}at rest): coordination {:.2}, \
         solid fraction {:.3}",
        stats.wall_s,
        stats.steps,
        if stats.at_rest { "" } else { "not " },
        f.coordination,
        f.core_solid_fraction
    );
    Ok(())
}

/// `talus sweep FILE`: runs (or emits, or collects) the sweep.
pub fn sweep(path: &Path, opts: &SweepOptions) -> Result<PathBuf, String> {
    let (file, base) = load(path)?;
    let runs = plan(&file, &base)?;
    // Every generated scenario is checked as `talus check` would, before anything runs.
    // Whether the runs start from a preparation: the first run's, as every variant keeps it.
    let mut has_prep = None;
    for r in &runs {
        let loaded = talus_scenario::parse(&r.text, Path::new(&r.name))
            .and_then(|l| l.build().map(|_| l))
            .map_err(|e| format!("variant `{}`: {e}", r.variant))?;
        has_prep.get_or_insert(loaded.scenario.preparation.is_some());
    }
    let has_prep = has_prep.unwrap_or(false);
    if let Some(dir) = &opts.emit {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut list = String::new();
        for r in &runs {
            write_atomic(&dir.join(format!("{}.ron", r.name)), r.text.as_bytes())
                .map_err(|e| e.to_string())?;
            let _ = writeln!(list, "{}", r.name);
        }
        write_atomic(&dir.join("runs.txt"), list.as_bytes()).map_err(|e| e.to_string())?;
        eprintln!("talus sweep: {} scenarios -> {}", runs.len(), dir.display());
        return Ok(dir.clone());
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/sweeps").join(&file.name));
    std::fs::create_dir_all(out.join("prepared")).map_err(|e| format!("{}: {e}", out.display()))?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if !opts.collect {
        // A sweep resumes: a run whose folder holds a summary is done (`--fresh` runs it again).
        let done = |r: &RunSpec| !opts.fresh && out.join(&r.name).join("summary.json").is_file();
        let todo: Vec<RunSpec> = runs.iter().filter(|r| !done(r)).cloned().collect();
        if todo.len() < runs.len() {
            eprintln!(
                "talus sweep: {} of {} runs already done (--fresh to run them again)",
                runs.len() - todo.len(),
                runs.len()
            );
        }
        if has_prep {
            let mut packings: Vec<&RunSpec> = Vec::new();
            for r in &todo {
                if !packings.iter().any(|p| p.packing == r.packing) {
                    packings.push(r);
                }
            }
            let jobs = if opts.jobs > 0 { opts.jobs } else { cores }.min(packings.len());
            let threads = (cores / jobs.max(1)).max(1);
            let errors = parallel(&packings, jobs, |r| {
                let file = out.join("prepared").join(format!("{}.json", r.packing));
                if opts.fresh || !file.exists() {
                    prepare(&r.text, &r.packing, &file, threads)?;
                }
                Ok(())
            });
            if !errors.is_empty() {
                return Err(errors.join("; "));
            }
        }
        let jobs = if opts.jobs > 0 { opts.jobs } else { cores }.min(todo.len());
        let threads = (cores / jobs.max(1)).max(1);
        eprintln!(
            "talus sweep: {} runs, {jobs} at a time, {threads} solver thread(s) each -> {}",
            todo.len(),
            out.display()
        );
        let errors = parallel(&todo, jobs, |r| {
            let dir = out.join(&r.name);
            std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
            let scenario = dir.join("scenario.ron");
            // A run stopped before its end (the sweep killed, the session over) goes on from its
            // last checkpoint when its folder holds one of the same scenario; any other folder
            // content is overwritten by a run from the start.
            let checkpoint = dir.join("checkpoint.json");
            let same = std::fs::read_to_string(&scenario).is_ok_and(|t| t == r.text);
            if same && !opts.fresh && checkpoint.is_file() {
                eprintln!("talus sweep: `{}` resumes from its checkpoint", r.name);
                let code = run::run(&scenario, &run_options(&dir, Some(checkpoint), threads));
                return if code == std::process::ExitCode::SUCCESS {
                    Ok(())
                } else {
                    Err(format!("run `{}` failed (see above)", r.name))
                };
            }
            write_atomic(&scenario, r.text.as_bytes()).map_err(|e| e.to_string())?;
            if has_prep {
                let from = out.join("prepared").join(format!("{}.json", r.packing));
                std::fs::copy(&from, dir.join("prepared.json"))
                    .map_err(|e| format!("{}: {e}", from.display()))?;
            }
            let code = run::run(&scenario, &run_options(&dir, None, threads));
            if code == std::process::ExitCode::SUCCESS {
                Ok(())
            } else {
                Err(format!("run `{}` failed (see above)", r.name))
            }
        });
        if !errors.is_empty() {
            return Err(errors.join("; "));
        }
    }
    // Collecting a sweep still running (a study across sessions): the finished runs only, the
    // others named, so that partial results can be looked at and kept.
    let finished: Vec<RunSpec> = runs
        .iter()
        .filter(|r| out.join(&r.name).join("summary.json").is_file())
        .cloned()
        .collect();
    if opts.collect && finished.len() < runs.len() {
        let missing: Vec<&str> = runs
            .iter()
            .filter(|r| !finished.iter().any(|f| f.name == r.name))
            .map(|r| r.name.as_str())
            .collect();
        eprintln!(
            "talus sweep: comparing the {} finished runs of {}; not finished: {}",
            finished.len(),
            runs.len(),
            missing.join(", ")
        );
        if finished.is_empty() {
            return Err(format!("no run of {} has finished yet", out.display()));
        }
        compare(&file, &finished, &out)?;
        return Ok(out);
    }
    compare(&file, &runs, &out)?;
    Ok(out)
}

/// The options of one run of a sweep, into its folder, quiet, from a checkpoint or the start.
fn run_options(dir: &Path, from: Option<PathBuf>, threads: usize) -> RunOptions {
    RunOptions {
        out: Some(dir.to_path_buf()),
        quiet: true,
        from,
        fresh: false,
        prepared: None,
        threads,
    }
}
