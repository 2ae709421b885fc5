//! `talus calibrate` and `talus synth-impact`: contact parameters from filmed single impacts, and
//! synthetic impacts to test the procedure or plan an experiment (see `docs/calibration.md`).

use clap::Args;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use talus_calibration::fit::{
    calibrate as fit_pair, prepare, scenario_entry, sig, Case, Options, PairCalibration,
};
use talus_calibration::format::load_impact;
use talus_calibration::synth::{synthesise, SynthOverrides};
use talus_core::output::write_atomic;

/// Arguments of `talus calibrate`.
#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// Impact files (RON, each naming its CSV of tracked points; or the CSV with the RON beside
    /// it). Impacts of different pairs of materials are calibrated separately.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Contact law from the registry (`talus plugins` lists them).
    #[arg(long, default_value = "bilinear")]
    pub law: String,
    /// Time window after contact over which trajectories are compared (s).
    #[arg(long, default_value_t = talus_calibration::fit::DEFAULT_WINDOW)]
    pub window: f64,
    /// Let each impact's simulated trajectory shift in time by up to this much (s) either way,
    /// so that the comparison ignores when the block leaves the support (the contact duration)
    /// and keeps how it leaves. 0: compare at equal times.
    #[arg(long, default_value_t = 0.0)]
    pub time_shift: f64,
    /// Output folder for calibration.json, contacts.ron and the maps.
    #[arg(long, default_value = "calibration")]
    pub out: PathBuf,
    /// Hold a parameter at a value instead of searching it: NAME=VALUE (repeatable).
    #[arg(long = "fix", value_name = "NAME=VALUE")]
    pub fix: Vec<String>,
    /// Search range of a parameter: NAME=LOW:HIGH (repeatable).
    #[arg(long = "range", value_name = "NAME=LOW:HIGH")]
    pub range: Vec<String>,
    /// Starting value of a parameter: NAME=VALUE (repeatable).
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub start: Vec<String>,
    /// Pair of parameters to map: X:Y (repeatable; default en2:mu, kt_over_kn:mu, kn:kt_over_kn).
    #[arg(long = "map", value_name = "X:Y")]
    pub map: Vec<String>,
    /// Points per side of each map (0: no maps).
    #[arg(long, default_value_t = 21)]
    pub map_points: usize,
    /// Points of each parameter's profile (0: none).
    #[arg(long, default_value_t = 17)]
    pub profile_points: usize,
    /// Points of the quasi-random scan that picks the starting points.
    #[arg(long, default_value_t = 64)]
    pub scan_points: usize,
    /// Nelder-Mead descents, from the best scan points that lie apart (without --stratify).
    #[arg(long, default_value_t = 4)]
    pub starts: usize,
    /// Parameter searched value by value over a grid of its range, the others re-optimised at
    /// each value ("none" to search all at once).
    #[arg(long, default_value = "kn")]
    pub stratify: String,
    /// Values of the --stratify grid.
    #[arg(long, default_value_t = 7)]
    pub strata: usize,
    /// Largest number of Nelder-Mead iterations per descent.
    #[arg(long, default_value_t = 300)]
    pub max_iterations: u64,
    /// A parameter whose RMS residual rises by less than this fraction over its whole search
    /// range is reported as flat.
    #[arg(long, default_value_t = 0.1)]
    pub flat_threshold: f64,
    /// Print only the results.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `talus synth-impact`.
#[derive(Args, Debug, Clone)]
pub struct SynthArgs {
    /// Specification (RON `SynthImpact(...)`): impact description, law and parameters, initial
    /// state, film duration, noise.
    pub spec: PathBuf,
    /// Output path without extension: writes OUT.ron and OUT.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Measurement noise, standard deviation of each coordinate (m), replacing the spec's.
    #[arg(long)]
    pub noise: Option<f64>,
    /// Seed of the noise, replacing the spec's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Frame rate (frames per second), replacing the spec's.
    #[arg(long)]
    pub frame_rate: Option<f64>,
}

fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

/// `NAME=VALUE` pairs.
fn name_values(list: &[String], what: &str) -> Result<BTreeMap<String, f64>, String> {
    let mut out = BTreeMap::new();
    for s in list {
        let (n, v) = s
            .split_once('=')
            .ok_or_else(|| format!("--{what} `{s}`: expected NAME=VALUE"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("--{what} `{s}`: `{v}` is not a number"))?;
        out.insert(n.trim().to_string(), v);
    }
    Ok(out)
}

fn options(a: &CalibrateArgs) -> Result<Options, String> {
    let mut ranges = BTreeMap::new();
    for s in &a.range {
        let parsed = s.split_once('=').and_then(|(n, r)| {
            let (lo, hi) = r.split_once(':')?;
            Some((
                n.trim().to_string(),
                lo.trim().parse().ok()?,
                hi.trim().parse().ok()?,
            ))
        });
        let (n, lo, hi) = parsed.ok_or_else(|| format!("--range `{s}`: expected NAME=LOW:HIGH"))?;
        ranges.insert(n, (lo, hi));
    }
    let mut maps = Vec::new();
    for s in &a.map {
        let (x, y) = s
            .split_once(':')
            .ok_or_else(|| format!("--map `{s}`: expected X:Y"))?;
        maps.push((x.trim().to_string(), y.trim().to_string()));
    }
    if !(a.window > 0.0 && a.window.is_finite()) {
        return Err(format!("--window must be > 0 s, got {}", a.window));
    }
    if !(a.time_shift >= 0.0 && a.time_shift.is_finite()) {
        return Err(format!("--time-shift must be >= 0 s, got {}", a.time_shift));
    }
    Ok(Options {
        law: a.law.clone(),
        window: a.window,
        max_time_shift: a.time_shift,
        fixed: name_values(&a.fix, "fix")?,
        ranges,
        start: name_values(&a.start, "start")?,
        scan_points: a.scan_points,
        starts: a.starts,
        stratify: (a.stratify != "none").then(|| a.stratify.clone()),
        strata: a.strata,
        max_iterations: a.max_iterations,
        profile_points: a.profile_points,
        map_points: a.map_points,
        maps,
        flat_threshold: a.flat_threshold,
    })
}

/// What calibration.json holds.
#[derive(Serialize)]
struct Report<'a> {
    law: &'a str,
    window_s: f64,
    wall_s: f64,
    pairs: Vec<PairReport<'a>>,
}

#[derive(Serialize)]
struct PairReport<'a> {
    #[serde(flatten)]
    result: &'a PairCalibration,
    /// The scenario `contacts` entry with the optimum.
    scenario_entry: String,
    /// The PNG files of the maps, in the order of `maps`.
    map_files: Vec<String>,
}

/// `talus calibrate`.
pub fn calibrate(args: &CalibrateArgs) -> ExitCode {
    let t0 = Instant::now();
    let opts = match options(args) {
        Ok(o) => o,
        Err(e) => return fail(&e),
    };
    match talus_calibration::fit::Space::new(&opts) {
        Err(e) => return fail(&e),
        // The default `kn` is skipped quietly for a law without it; a name given is checked.
        Ok(space) => {
            if let Some(n) = opts.stratify.as_ref().filter(|n| n.as_str() != "kn") {
                if !space.free.iter().any(|a| &a.name == n) {
                    return fail(&format!(
                        "--stratify {n}: not a searched parameter of law `{}`",
                        opts.law
                    ));
                }
            }
        }
    }
    let quiet = args.quiet;
    let log = move |s: &str| {
        if !quiet {
            eprintln!("{s}");
        }
    };
    // Read and prepare every impact first: a bad file stops everything before any simulation.
    let mut groups: BTreeMap<(String, String), Vec<Case>> = BTreeMap::new();
    for f in &args.files {
        let case = match load_impact(f).and_then(|i| prepare(i, opts.window)) {
            Ok(c) => c,
            Err(e) => return fail(&e.to_string()),
        };
        log(&format!(
            "{}: {} frames, {} free before the contact at {:.4} s (flight fit {:.3} mm RMS), {} \
             compared over {} ms",
            f.display(),
            case.impact.frames.len(),
            case.flight.free_frames,
            case.flight.contact_time,
            case.flight.rms * 1e3,
            case.compared.len(),
            opts.window * 1e3
        ));
        let (a, b) = case.impact.setup.materials.clone();
        let key = if a <= b { (a, b) } else { (b, a) };
        groups.entry(key).or_default().push(case);
    }
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(&format!("cannot create {}: {e}", args.out.display()));
    }
    let mut results = Vec::new();
    for ((a, b), cases) in &groups {
        log(&format!(
            "calibrating {a}-{b} on {} impact{} with law `{}`",
            cases.len(),
            if cases.len() == 1 { "" } else { "s" },
            opts.law
        ));
        match fit_pair(cases, &opts, &log) {
            Ok(r) => results.push(r),
            Err(e) => return fail(&format!("{a}-{b}: {e}")),
        }
    }
    let mut pairs = Vec::new();
    let mut contacts = String::from(
        "// Contact laws calibrated by `talus calibrate`: paste into a scenario's `contacts`.\n",
    );
    for r in &results {
        let mut map_files = Vec::new();
        for m in &r.maps {
            let name = format!(
                "map-{}-{}-{}-{}.png",
                r.materials.0, r.materials.1, m.x, m.y
            );
            let path = args.out.join(&name);
            if let Err(e) = talus_calibration::plot::draw_map(&path, r, m) {
                return fail(&format!("cannot write {}: {e}", path.display()));
            }
            map_files.push(name);
        }
        let entry = scenario_entry(r);
        contacts += &entry;
        contacts += "\n";
        print!("{}", summary(r, &entry, &map_files, &args.out));
        pairs.push(PairReport {
            result: r,
            scenario_entry: entry,
            map_files,
        });
    }
    let report = Report {
        law: &opts.law,
        window_s: opts.window,
        wall_s: t0.elapsed().as_secs_f64(),
        pairs,
    };
    let json = serde_json::to_string_pretty(&report).expect("serialisable") + "\n";
    for (name, text) in [("calibration.json", json), ("contacts.ron", contacts)] {
        let path = args.out.join(name);
        if let Err(e) = write_atomic(&path, text.as_bytes()) {
            return fail(&format!("cannot write {}: {e}", path.display()));
        }
    }
    println!(
        "wrote {} and contacts.ron in {:.1} s",
        args.out.join("calibration.json").display(),
        t0.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}

/// The text printed for one pair.
fn summary(r: &PairCalibration, entry: &str, maps: &[String], out: &Path) -> String {
    let mut s = format!(
        "{}-{}: {} impacts, {} point positions over {} ms after contact, {} evaluations\n",
        r.materials.0,
        r.materials.1,
        r.impacts.len(),
        r.observations,
        sig(r.window_s * 1e3, 3),
        r.evaluations
    );
    s += &format!(
        "  optimum: {}\n",
        talus_calibration::fit::param_line(&r.optimum)
    );
    s += &format!("  residual: {:.3} mm RMS (", r.rms_mm);
    s += &r
        .impacts
        .iter()
        .map(|i| {
            let name = Path::new(&i.file)
                .file_stem()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            format!("{name} {:.3}", i.rms_mm)
        })
        .collect::<Vec<_>>()
        .join(", ");
    s += &format!(
        "; free-flight fits {:.3} mm)\n",
        r.impacts
            .iter()
            .map(|i| i.flight_rms_mm)
            .fold(0.0, f64::max)
    );
    if !r.profiles.is_empty() {
        s += "  profiles (RMS residual along each parameter, the others at the optimum):\n";
        for p in &r.profiles {
            let a = r
                .space
                .free
                .iter()
                .find(|a| a.name == p.param)
                .expect("profiled axes are free");
            let verdict = if p.flat {
                "flat: the data hardly constrain it".to_string()
            } else {
                format!(
                    "sharp: within +{}% RMS for {} .. {}",
                    sig(r.flat_threshold * 100.0, 2),
                    sig(p.interval.0, 3),
                    sig(p.interval.1, 3)
                )
            };
            s += &format!(
                "    {:<11} {:>6} .. {:<6} {:<4} rises by {:>7}%  {verdict}\n",
                p.param,
                sig(a.low, 3),
                sig(a.high, 3),
                a.unit,
                sig(p.rise * 100.0, 3),
            );
        }
    }
    if let Some(st) = &r.stratified {
        let min = st.rms_mm.iter().copied().fold(f64::INFINITY, f64::min);
        let max = st.rms_mm.iter().copied().fold(0.0, f64::max);
        s += &format!(
            "  {} with the others re-optimised at each value (RMS mm): {}\n    rises by {}% over \
             its range: {}\n",
            st.param,
            st.values
                .iter()
                .zip(&st.rms_mm)
                .map(|(v, e)| format!("{} {:.3}", sig(*v, 3), e))
                .collect::<Vec<_>>()
                .join(", "),
            sig((max / min - 1.0) * 100.0, 3),
            if max / min - 1.0 < r.flat_threshold {
                "flat: the others make up for it"
            } else {
                "constrained even when the others adapt"
            }
        );
    }
    if r.max_time_shift_s > 0.0 {
        s += &format!(
            "  time shifts (ms, simulation late if > 0): {}\n",
            r.impacts
                .iter()
                .map(|i| format!("{:.3}", i.time_shift_s * 1e3))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for m in maps {
        s += &format!("  map: {}\n", out.join(m).display());
    }
    s += &format!("  scenario entry:\n    {entry}\n");
    s
}

/// `talus synth-impact`.
pub fn synth_impact(args: &SynthArgs) -> ExitCode {
    let o = SynthOverrides {
        noise: args.noise,
        seed: args.seed,
        frame_rate: args.frame_rate,
    };
    match synthesise(&args.spec, &args.out, &o) {
        Ok(w) => {
            println!(
                "wrote {} and {}: {} frames, first contact at {}",
                w.ron.display(),
                w.csv.display(),
                w.frames,
                w.contact_time
                    .map_or("none (the block never touches)".into(), |t| format!(
                        "{t:.4} s"
                    ))
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e.to_string()),
    }
}
