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
use crate::ronedit::{self, Edits, Node};
use crate::ronpath;
use crate::run::{self, RunOptions};
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use talus_core::output::write_atomic;
use talus_scenario::schema::ContactDef;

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

fn pair_matches(node: &Node, a: &str, b: &str) -> bool {
    let m: Vec<_> = node
        .field("materials")
        .map(|m| m.items().iter().filter_map(|x| x.str()).collect())
        .unwrap_or_default();
    m.len() == 2 && ((m[0] == a && m[1] == b) || (m[0] == b && m[1] == a))
}

fn render_contact(c: &ContactDef) -> Result<String, String> {
    let bad = || {
        format!(
            "contact ({}, {}): parameters must be numbers",
            c.materials.0, c.materials.1
        )
    };
    let render = |v: &ron::Value| -> Result<String, String> {
        let ron::Value::Map(m) = v else {
            return Err(format!(
                "contact ({}, {}): params must be `(name: value, ...)`",
                c.materials.0, c.materials.1
            ));
        };
        let mut params = Vec::new();
        for (k, v) in m.iter() {
            let ron::Value::String(k) = k else {
                return Err(bad());
            };
            match v {
                ron::Value::Number(n) => params.push(format!("{k}: {:?}", n.into_f64())),
                // A part's own parameters, `rolling: (mu: 0.1)`: numbers only.
                ron::Value::Map(inner) => {
                    let mut p = Vec::new();
                    for (ik, iv) in inner.iter() {
                        let (ron::Value::String(ik), ron::Value::Number(n)) = (ik, iv) else {
                            return Err(bad());
                        };
                        p.push(format!("{ik}: {:?}", n.into_f64()));
                    }
                    params.push(format!("{k}: ({})", p.join(", ")));
                }
                _ => return Err(bad()),
            }
        }
        Ok(params.join(", "))
    };
    let which = match (&c.law, &c.model) {
        (Some(l), None) => format!("law: {l:?}"),
        (None, Some(m)) => {
            let mut parts = vec![
                format!("normal: {:?}", m.normal),
                format!("tangential: {:?}", m.tangential),
            ];
            if let Some(r) = &m.rolling {
                parts.push(format!("rolling: {r:?}"));
            }
            if let Some(t) = &m.twisting {
                parts.push(format!("twisting: {t:?}"));
            }
            format!("model: ({})", parts.join(", "))
        }
        _ => {
            return Err(format!(
                "contact ({}, {}): give either `law` or `model`",
                c.materials.0, c.materials.1
            ))
        }
    };
    Ok(format!(
        "(materials: ({:?}, {:?}), {which}, params: ({}){})",
        c.materials.0,
        c.materials.1,
        render(&c.params)?,
        if c.share_stiffness {
            ", share_stiffness: true"
        } else {
            ""
        }
    ))
}

/// The fields of a scenario that the preparation (the pour) does not read.
const RUN_ONLY: &[&str] = &[
    "name",
    "description",
    "duration",
    "output_interval",
    "stop_at_rest",
    "observers",
    "checkpoint_interval",
    "assumptions",
    "slope_deg",
    "top_point",
    // It never changes a result, of the pour or of the run.
    "watchdog",
];

/// Whether setting `path` changes the packing a preparation pours: not for the fields the pour
/// does not read, a support's motion or removal time (the pour keeps the gate closed), or a contact pair
/// the preparation gives a law of its own; yes for everything else.
fn changes_packing(root: &Node, path: &str, prep_contacts: &[&Node]) -> bool {
    if root.field("preparation").is_none() {
        return false;
    }
    let head = path.split(['.', '[']).next().unwrap_or("");
    if RUN_ONLY.contains(&head) {
        return false;
    }
    // The pour holds every support still and in place: their motion and removal are the run's.
    if head == "supports"
        && [".removed_at", ".velocity", ".angular_velocity"]
            .iter()
            .any(|f| path.ends_with(f))
    {
        return false;
    }
    if head == "contacts" {
        let item = path.find(']').map_or(path, |k| &path[..=k]);
        if let Ok(ronpath::Target::Value(node)) = ronpath::resolve(root, item) {
            let m: Vec<&str> = node
                .field("materials")
                .map(|m| m.items().iter().filter_map(|x| x.str()).collect())
                .unwrap_or_default();
            if m.len() == 2 && prep_contacts.iter().any(|n| pair_matches(n, m[0], m[1])) {
                return false;
            }
        }
    }
    true
}

/// The scenario `text` with its pour seeded by `seed`, after the variant's other edits (which
/// may replace the base's generators): the k-th generator of `bodies` (a `Lattice`'s
/// `random_orientation_seed`, a `Random`'s or a `Family`'s `seed`) gets seed + k 2^32, so that two generators
/// of one pour (the courses of a pile, say) draw apart, and no generator of one run draws
/// another run's (seeds below 2^32). An error when there is no generator to seed.
fn seeded(text: &str, seed: u64) -> Result<String, String> {
    let root = ronedit::parse(text).map_err(|e| format!("generated scenario: {e}"))?;
    let generators: Vec<(&Node, &str)> = root
        .field("bodies")
        .map(|b| {
            b.items()
                .iter()
                .filter_map(|n| match n.name() {
                    Some("Lattice") => Some((n, "random_orientation_seed")),
                    Some("Random") | Some("Family") => Some((n, "seed")),
                    _ => None,
                })
                .collect()
        })
        .unwrap_or_default();
    if generators.is_empty() {
        return Err(
            "seeds are given but the scenario has no `Lattice`, `Random` or `Family` bodies".into(),
        );
    }
    let mut e = Edits::default();
    for (k, (g, field)) in generators.iter().enumerate() {
        let s = seed.wrapping_add((k as u64) << 32).to_string();
        match g.field(field) {
            Some(n) => e.replace(n, s),
            None => e.add_field(text, g, field, &s),
        }
    }
    e.apply(text)
}

/// The runs of a sweep: every variant with every seed, as standalone scenario texts.
pub fn plan(sweep: &SweepFile, base: &str) -> Result<Vec<RunSpec>, String> {
    let root = ronedit::parse(base).map_err(|e| format!("base scenario: {e}"))?;
    let base_name = root
        .field("name")
        .and_then(|n| n.str())
        .unwrap_or("base")
        .to_string();
    let contacts = root
        .field("contacts")
        .ok_or("base scenario: no `contacts`")?
        .items();
    let prep_contacts: Vec<&Node> = root
        .field("preparation")
        .and_then(|p| p.field("contacts"))
        .map(|c| c.items().iter().collect())
        .unwrap_or_default();
    let mut names = std::collections::BTreeSet::new();
    let mut runs = Vec::new();
    for v in &sweep.variants {
        if v.name.is_empty()
            || !v
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            || !names.insert(v.name.clone())
        {
            return Err(format!(
                "variant name `{}`: must be unique, of letters, digits, `-` and `_`",
                v.name
            ));
        }
        let seeds: Vec<Option<u64>> = match (&v.seeds, sweep.seeds.is_empty()) {
            (Some(s), _) if !s.is_empty() => s.iter().map(|&s| Some(s)).collect(),
            (_, false) => sweep.seeds.iter().map(|&s| Some(s)).collect(),
            _ => vec![None],
        };
        for seed in seeds {
            let name = match seed {
                Some(s)
                    if sweep.seeds.len() > 1 || v.seeds.as_ref().is_some_and(|s| s.len() > 1) =>
                {
                    format!("{}-s{s}", v.name)
                }
                _ => v.name.clone(),
            };
            let mut e = Edits::default();
            e.replace(
                root.field("name").ok_or("base scenario: no `name`")?,
                format!("{:?}", format!("{base_name}-{name}")),
            );
            let mut packing = format!("seed-{}", seed.map_or("base".into(), |s| s.to_string()));
            // Whether an edit changes the pour, so that the variant needs a packing of its own.
            let mut changed = false;
            for c in &v.contacts {
                let (a, b) = (&c.materials.0, &c.materials.1);
                let node = contacts
                    .iter()
                    .find(|n| pair_matches(n, a, b))
                    .ok_or_else(|| {
                        format!(
                            "variant `{}`: the base has no contact ({a}, {b}) to replace",
                            v.name
                        )
                    })?;
                let text = render_contact(c)?;
                // The preparation uses the run's law for the pairs it does not list: then the
                // edit changes the packing too.
                if !prep_contacts.iter().any(|n| pair_matches(n, a, b))
                    && root.field("preparation").is_some()
                {
                    changed = true;
                }
                e.replace(node, text);
            }
            if let Some(a) = v.slope_deg {
                let base_slope = root.field("slope_deg").and_then(|n| n.number());
                let degrees = root
                    .field("tilt")
                    .and_then(|t| t.field("degrees"))
                    .filter(|n| n.number().is_some());
                let (Some(base_slope), Some(degrees)) = (base_slope, degrees) else {
                    return Err(format!(
                        "variant `{}`: a slope angle needs the base's `slope_deg` and a `tilt` \
                         with its `degrees` (e.g. `tilt: (hinge: (0.0, 0.0), degrees: 0.0, \
                         fixed: [\"floor\"])`)",
                        v.name
                    ));
                };
                if !(a > 0.0 && a < 90.0) {
                    return Err(format!(
                        "variant `{}`: slope_deg must be in (0, 90) degrees, got {a}",
                        v.name
                    ));
                }
                // The tilt is measured from the base's geometry, whose slope is base_slope at a
                // tilt of 0.
                e.replace(degrees, format!("{:?}", base_slope - a));
                packing.push_str(&format!("-slope{a}"));
            }
            if let Some(d) = v.duration {
                if !(d > 0.0) {
                    return Err(format!("variant `{}`: duration must be > 0 s", v.name));
                }
                e.replace(
                    root.field("duration")
                        .ok_or("base scenario: no `duration`")?,
                    format!("{d:?}"),
                );
            }
            for (path, value) in &v.set {
                ronpath::set(base, &root, &mut e, path, value)
                    .map_err(|err| format!("variant `{}`: set {err}", v.name))?;
                if changes_packing(&root, path, &prep_contacts) {
                    changed = true;
                }
            }
            if changed && !v.same_packing {
                packing.push_str(&format!("-{}", v.name));
            }
            let mut text = e
                .apply(base)
                .map_err(|err| format!("variant `{}`: {err}", v.name))?;
            if let Some(s) = seed {
                text = seeded(&text, s).map_err(|err| format!("variant `{}`: {err}", v.name))?;
            }
            text.insert_str(
                0,
                &format!(
                    "// Generated by `talus sweep` ({}): variant `{}` of {}.\n",
                    sweep.name, v.name, sweep.base
                ),
            );
            talus_scenario::parse(&text, Path::new(&name))
                .map_err(|e| format!("variant `{name}`: {e}"))?;
            runs.push(RunSpec {
                name,
                variant: v.name.clone(),
                seed,
                text,
                packing,
            });
        }
    }
    Ok(runs)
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
