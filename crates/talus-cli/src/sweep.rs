//! `talus sweep`: variants of a base scenario, run side by side and compared.
//!
//! A sweep file (RON, see `docs/sweeps.md`) names a base scenario and lists variants, each a name
//! plus edits: the contact law and parameters of material pairs, the seed of the pour
//! (`random_orientation_seed` of every `Lattice`), the duration. With `seeds: [...]` every
//! variant runs once per seed, so that the comparison gives a mean and a spread over packings.
//!
//! Runs share their preparation: for each distinct packing (seed, and the edits of pairs whose
//! preparation law is the run's law) the pour is prepared once, into `prepared/<key>.json`, and
//! copied as `prepared.json` into every run folder of that packing, which `talus run` then reuses
//! exactly as it reuses its own (clock restarted at 0, supports removed as the scenario says).
//! Runs go in parallel threads, at most one per core, each run's solver getting its share of
//! the cores. Then `comparison.csv`, `comparison.md` and PNG plots are written.

use crate::ronedit::{self, Edits, Node};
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
#[derive(Clone, Debug, Deserialize)]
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
}

/// Options of `talus sweep`.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Output folder (default `runs/sweeps/<name>`).
    pub out: Option<PathBuf>,
    /// Only write one standalone scenario per run into this folder, and `runs.txt`.
    pub emit: Option<PathBuf>,
    /// Do not run: compare the run folders already in the output folder.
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
    let bad = || format!("contact ({}, {}): parameters must be numbers", c.materials.0, c.materials.1);
    let render = |v: &ron::Value| -> Result<String, String> {
        let ron::Value::Map(m) = v else {
            return Err(format!(
                "contact ({}, {}): params must be `(name: value, ...)`",
                c.materials.0, c.materials.1
            ));
        };
        let mut params = Vec::new();
        for (k, v) in m.iter() {
            let ron::Value::String(k) = k else { return Err(bad()) };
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
    let lattices: Vec<&Node> = root
        .field("bodies")
        .map(|b| {
            b.items()
                .iter()
                .filter(|n| n.name() == Some("Lattice"))
                .collect()
        })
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
        if seeds[0].is_some() && lattices.is_empty() {
            return Err(format!(
                "variant `{}`: seeds are given but the base has no `Lattice` bodies",
                v.name
            ));
        }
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
                    packing.push_str(&format!("-{}", v.name));
                }
                e.replace(node, text);
            }
            if let Some(s) = seed {
                for l in &lattices {
                    match l.field("random_orientation_seed") {
                        Some(n) => e.replace(n, s.to_string()),
                        None => e.add_field(base, l, "random_orientation_seed", &s.to_string()),
                    }
                }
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
            let mut text = e.apply(base)?;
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
    let stats = talus_core::driver::run(&mut prep.sim, &mut [], &prep.plan, dir, |_, _| Ok(()))
        .map_err(|e| e.to_string())?;
    talus_scenario::checkpoint::write(out, &prep.sim.snapshot())?;
    eprintln!(
        "talus sweep: prepared {name} in {:.1} s ({} steps, {}at rest)",
        stats.wall_s,
        stats.steps,
        if stats.at_rest { "" } else { "not " }
    );
    Ok(())
}

/// `talus sweep FILE`: runs (or emits, or collects) the sweep.
pub fn sweep(path: &Path, opts: &SweepOptions) -> Result<PathBuf, String> {
    let (file, base) = load(path)?;
    let runs = plan(&file, &base)?;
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
        let has_prep = talus_scenario::parse(&runs[0].text, path)
            .map_err(|e| e.to_string())?
            .scenario
            .preparation
            .is_some();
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
            write_atomic(&scenario, r.text.as_bytes()).map_err(|e| e.to_string())?;
            if has_prep {
                let from = out.join("prepared").join(format!("{}.json", r.packing));
                std::fs::copy(&from, dir.join("prepared.json"))
                    .map_err(|e| format!("{}: {e}", from.display()))?;
            }
            let code = run::run(
                &scenario,
                &RunOptions {
                    out: Some(dir.clone()),
                    quiet: true,
                    from: None,
                    fresh: false,
                    prepared: None,
                    threads,
                },
            );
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
    compare(&file, &runs, &out)?;
    Ok(out)
}

/// A measurement of one run by column name.
type Metric = dyn Fn(&RunRow, &str) -> f64;

/// What the comparison reads of one run folder.
#[derive(Clone, Debug)]
pub struct RunRow {
    /// The run's variant.
    pub variant: String,
    /// Its seed, if swept.
    pub seed: Option<u64>,
    /// Steps run.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Whether the mass came to rest.
    pub at_rest: bool,
    /// Energy balance error (fraction of the energy released).
    pub balance_error: Option<f64>,
    /// Dissipated energy per material pair and mechanism (J): (`a-b normal`, J)...
    pub dissipation: Vec<(String, f64)>,
    /// Deposit metrics of `talus-report` (`L_cm`...), or why there are none.
    pub deposit: Result<Vec<(String, f64)>, String>,
}

/// The deposit columns, in the order of Table 2.
pub const DEPOSIT_KEYS: [&str; 7] = [
    "L_cm",
    "R_cm",
    "W_cm",
    "H_cm",
    "X_CM_cm",
    "phi_cm_deg",
    "phi_ap_deg",
];

fn read_row(r: &RunSpec, dir: &Path) -> Result<RunRow, String> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}/summary.json: {e}", dir.display()))?;
    let mut dissipation = Vec::new();
    for d in s["final_budget"]["dissipation"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let pair = format!(
            "{}-{}",
            d["materials"][0].as_str().unwrap_or("?"),
            d["materials"][1].as_str().unwrap_or("?")
        );
        for mech in ["normal", "friction", "rolling"] {
            // `rolling` only where the pair's model has a rolling part.
            if mech == "rolling" && d.get(mech).is_none() {
                continue;
            }
            dissipation.push((
                format!("{pair} {mech}"),
                d[mech].as_f64().unwrap_or(f64::NAN),
            ));
        }
    }
    let deposit = if dir.join("frames").is_dir() {
        talus_report::report(dir).map(|rep| {
            let d = &rep.deposit;
            DEPOSIT_KEYS
                .iter()
                .zip([
                    d.l_cm,
                    d.r_cm,
                    d.w_cm,
                    d.h_cm,
                    d.x_cm_cm,
                    d.phi_cm_deg,
                    d.phi_ap_deg,
                ])
                .map(|(k, v)| (k.to_string(), v))
                .collect()
        })
    } else {
        Err("no frames/ in the run folder (add the `frames` observer to the base)".into())
    };
    Ok(RunRow {
        variant: r.variant.clone(),
        seed: r.seed,
        steps: s["steps"].as_u64().unwrap_or(0),
        simulated_s: s["simulated_s"].as_f64().unwrap_or(f64::NAN),
        wall_s: s["wall_s"].as_f64().unwrap_or(f64::NAN),
        at_rest: s["at_rest"].as_bool().unwrap_or(false),
        balance_error: s["energy_balance_error"].as_f64(),
        dissipation,
        deposit,
    })
}

/// Mean and sample standard deviation (0 for one value) of the finite values.
pub fn mean_spread(v: &[f64]) -> (f64, f64, usize) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = f.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let m = f.iter().sum::<f64>() / n as f64;
    let s = if n > 1 {
        (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    (m, s, n)
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        String::new()
    }
}

/// Writes `comparison.csv`, `comparison.md` and the plots into `out`.
pub fn compare(file: &SweepFile, runs: &[RunSpec], out: &Path) -> Result<(), String> {
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| read_row(r, &out.join(&r.name)))
        .collect::<Result<_, _>>()?;
    let mechs: Vec<String> = rows[0].dissipation.iter().map(|(k, _)| k.clone()).collect();
    let share = |row: &RunRow, k: &str| -> f64 {
        let total: f64 = row.dissipation.iter().map(|(_, v)| v).sum();
        let v = row
            .dissipation
            .iter()
            .find(|(m, _)| m == k)
            .map_or(f64::NAN, |(_, v)| *v);
        100.0 * v / total
    };
    let dep = |row: &RunRow, k: &str| -> f64 {
        row.deposit
            .as_ref()
            .ok()
            .and_then(|d| d.iter().find(|(m, _)| m == k))
            .map_or(f64::NAN, |(_, v)| *v)
    };

    let mut csv = String::from(
        "run,variant,seed,steps,simulated_s,wall_s,at_rest,energy_balance_error,dissipated_J",
    );
    for m in &mechs {
        let _ = write!(csv, ",share_{}_percent", m.replace(' ', "_"));
    }
    for k in DEPOSIT_KEYS {
        let _ = write!(csv, ",{k}");
    }
    csv.push('\n');
    for (r, row) in runs.iter().zip(&rows) {
        let total: f64 = row.dissipation.iter().map(|(_, v)| v).sum();
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{},{},{:.6e}",
            r.name,
            row.variant,
            row.seed.map_or(String::new(), |s| s.to_string()),
            row.steps,
            row.simulated_s,
            fmt(row.wall_s),
            row.at_rest,
            row.balance_error
                .map_or(String::new(), |e| format!("{e:.3e}")),
            total
        );
        for m in &mechs {
            let _ = write!(csv, ",{}", fmt(share(row, m)));
        }
        for k in DEPOSIT_KEYS {
            let _ = write!(csv, ",{}", fmt(dep(row, k)));
        }
        csv.push('\n');
    }
    write_atomic(&out.join("comparison.csv"), csv.as_bytes()).map_err(|e| e.to_string())?;

    // Per variant: mean and spread over its seeds.
    let variants: Vec<&str> = file.variants.iter().map(|v| v.name.as_str()).collect();
    let of = |v: &str| -> Vec<&RunRow> { rows.iter().filter(|r| r.variant == v).collect() };
    let mut md = format!(
        "# Sweep `{}`\n\nBase scenario `{}`; {} runs. Mean +- sample standard deviation over the \
         seeds of each variant (n runs). Dissipation shares in % of the energy dissipated by the \
         end of the run; deposit metrics of `talus-report` (Table 2 of the paper).\n\n",
        file.name,
        file.base,
        runs.len()
    );
    let cols: Vec<String> = ["n".to_string(), "dissipated (J)".to_string()]
        .into_iter()
        .chain(mechs.iter().map(|m| format!("{m} (%)")))
        .chain(DEPOSIT_KEYS.iter().map(|k| k.to_string()))
        .collect();
    let _ = writeln!(md, "| variant | {} |", cols.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(cols.len()));
    let cell = |v: Vec<f64>| {
        let (m, s, n) = mean_spread(&v);
        if n == 0 {
            "-".to_string()
        } else if n == 1 {
            format!("{m:.3}")
        } else {
            format!("{m:.3} +- {s:.3}")
        }
    };
    let mut notes = Vec::new();
    for v in &variants {
        let n = of(v).len();
        let mut line = format!(
            "| {v} | {n} | {}",
            cell(
                of(v)
                    .into_iter()
                    .map(|r| r.dissipation.iter().map(|(_, x)| x).sum())
                    .collect()
            )
        );
        for m in &mechs {
            line += &format!(
                " | {}",
                cell(of(v).into_iter().map(|r| share(r, m)).collect())
            );
        }
        for k in DEPOSIT_KEYS {
            line += &format!(
                " | {}",
                cell(of(v).into_iter().map(|r| dep(r, k)).collect())
            );
        }
        let _ = writeln!(md, "{line} |");
    }
    for (r, row) in runs.iter().zip(&rows) {
        if let Err(e) = &row.deposit {
            notes.push(format!("- `{}`: no deposit metrics: {e}", r.name));
        }
        if !row.at_rest {
            notes.push(format!(
                "- `{}`: not at rest at the end ({} s simulated): the deposit is provisional",
                r.name, row.simulated_s
            ));
        }
    }
    if !notes.is_empty() {
        md += &format!("\n## Notes\n\n{}\n", notes.join("\n"));
    }
    md += "\n## Figures\n\n![deposit](comparison-deposit.png)\n![angles](comparison-angles.png)\n\
           ![dissipation](comparison-dissipation.png)\n![spread](comparison-spread.png)\n";
    write_atomic(&out.join("comparison.md"), md.as_bytes()).map_err(|e| e.to_string())?;

    // Plots: means as bars, every run as points.
    let cats: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
    let groups = |keys: &[&str], f: &dyn Fn(&RunRow, &str) -> f64| -> Vec<(String, Vec<f64>)> {
        keys.iter()
            .map(|k| {
                (
                    k.to_string(),
                    variants
                        .iter()
                        .map(|v| {
                            mean_spread(&of(v).into_iter().map(|r| f(r, k)).collect::<Vec<_>>()).0
                        })
                        .collect(),
                )
            })
            .collect()
    };
    let io = |e: std::io::Error| e.to_string();
    let any_deposit = rows.iter().any(|r| r.deposit.is_ok());
    if any_deposit {
        talus_plot::bars(
            &out.join("comparison-deposit.png"),
            &talus_plot::Axes::new("Deposit, mean over seeds", "Variant", "Length (cm)"),
            &cats,
            &groups(&DEPOSIT_KEYS[..5], &dep),
        )
        .map_err(io)?;
        talus_plot::bars(
            &out.join("comparison-angles.png"),
            &talus_plot::Axes::new("Deposit angles, mean over seeds", "Variant", "Angle (deg)"),
            &cats,
            &groups(&DEPOSIT_KEYS[5..], &dep),
        )
        .map_err(io)?;
    }
    let mech_refs: Vec<&str> = mechs.iter().map(|s| s.as_str()).collect();
    talus_plot::bars(
        &out.join("comparison-dissipation.png"),
        &talus_plot::Axes::new(
            "Dissipation shares, mean over seeds",
            "Variant",
            "Share of the dissipation (%)",
        ),
        &cats,
        &groups(&mech_refs, &share),
    )
    .map_err(io)?;
    // Spread: every run's value, at x = variant index (+ a small offset per seed).
    let (keys, f, label): (Vec<&str>, &Metric, &str) = if any_deposit {
        (DEPOSIT_KEYS[..5].to_vec(), &dep, "Length (cm)")
    } else {
        (mech_refs.clone(), &share, "Share of the dissipation (%)")
    };
    let series: Vec<talus_plot::Series> = keys
        .iter()
        .map(|k| {
            let pts = variants
                .iter()
                .enumerate()
                .flat_map(|(i, v)| {
                    let n = of(v).len().max(1) as f64;
                    of(v)
                        .into_iter()
                        .enumerate()
                        .map(move |(j, r)| (i as f64 + 0.25 * (j as f64 / n - 0.5), f(r, k)))
                        .collect::<Vec<_>>()
                })
                .collect();
            talus_plot::Series::new(*k, pts, talus_plot::Style::Points)
        })
        .collect();
    talus_plot::lines(
        &out.join("comparison-spread.png"),
        &talus_plot::Axes::new(
            format!("Every run (variants: {})", variants.join(", ")),
            "Variant index (points of one variant: its seeds)",
            label,
        ),
        &series,
    )
    .map_err(io)?;
    Ok(())
}
