//! `talus`: the command line of the talus DEM framework.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use talus::run;

/// Discrete-element simulation of rock avalanches with sphero-polyhedral blocks.
#[derive(Parser)]
#[command(name = "talus", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file; outputs go to the run folder.
    Run {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Output folder (default: runs/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not draw a progress bar.
        #[arg(long)]
        quiet: bool,
        /// Start from this checkpoint (a `prepared.json`, `checkpoint.json` or `final.json`)
        /// instead of the scenario's bodies; no preparation is run.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Prepare the packing again even if the run folder already holds one.
        #[arg(long)]
        fresh: bool,
        /// Start from this prepared packing (another run's `prepared.json`) at t = 0, with the
        /// scenario's laws and gate: a variant of the model on the same packing.
        #[arg(long, conflicts_with = "from")]
        prepared: Option<PathBuf>,
        /// Solver threads (default: one per core; more than the cores are capped to them).
        /// Results do not depend on it.
        #[arg(long, value_parser = talus::threads::parse)]
        threads: Option<usize>,
    },
    /// Check a scenario file without running it.
    Check {
        /// Scenario file (RON).
        scenario: PathBuf,
    },
    /// List the registered contact laws and observers with their parameters.
    Plugins,
    /// Run the variants of a sweep file side by side and compare them (docs/sweeps.md).
    Sweep {
        /// Sweep file (RON).
        sweep: PathBuf,
        /// Output folder (default: runs/sweeps/<sweep name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only write one standalone scenario per run into this folder (for a cluster).
        #[arg(long)]
        emit: Option<PathBuf>,
        /// Do not run: compare the run folders already in the output folder.
        #[arg(long)]
        collect: bool,
        /// Concurrent runs (default: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Prepare the packings and run every run again, even those the sweep folder holds
        /// (by default a sweep resumes: finished runs and prepared packings are kept).
        #[arg(long)]
        fresh: bool,
    },
    /// Measure a run folder (deposit, front, energy, dissipation by slice) against the paper;
    /// writes deposit.json, the figures, report.md and report.html into it.
    Report {
        /// Run folder (as written by `talus run`, with the frames observer at least).
        run_dir: PathBuf,
    },
    /// Write the run's replay page (3D, in a browser; docs/viewer.md): view.html in the run
    /// folder, self-contained; `--serve` also serves it on localhost.
    View(talus::view::ViewArgs),
    /// Time steps of a prepared pour of bricks flowing on a 45 deg board; prints one JSON object.
    Bench {
        /// Number of bricks.
        #[arg(long, default_value_t = 6300, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
        bodies: u32,
        /// Steps to time.
        #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..))]
        steps: u64,
        /// Solver threads (default: one per core; more than the cores are capped to them).
        #[arg(long, value_parser = talus::threads::parse)]
        threads: Option<usize>,
        /// Folder of the cached prepared states.
        #[arg(long, default_value = "runs/bench")]
        cache: PathBuf,
        /// Time the flow on the board and on the same plane as a terrain of about this many
        /// triangles (a flat raster), side by side; prints both and the terrain's memory per
        /// triangle.
        #[arg(long, value_parser = clap::value_parser!(u64).range(2..=50_000_000))]
        terrain: Option<u64>,
        /// With --terrain: the raster's cell (m), the terrain grown beyond the 8 x 8 m board to
        /// hold the triangles (default: the board's area, the cell shrinking as they grow).
        #[arg(long, requires = "terrain")]
        terrain_cell: Option<f64>,
        /// Level-1 Verlet margin (m).
        #[arg(long, default_value_t = 5e-3)]
        pair_margin: f64,
        /// Level-2 Verlet margin (m).
        #[arg(long, default_value_t = 5e-4)]
        subcontact_margin: f64,
        /// Add this rolling part to both laws for the timed steps (`constant-torque`,
        /// `elastic-plastic`), to measure what rolling resistance costs.
        #[arg(long)]
        rolling: Option<String>,
    },
    /// Measure the fabric of a packing (orientations, coordination number, solid fraction
    /// profile); writes <packing>-fabric.json and -fabric.md beside it.
    Fabric(talus::fabric::FabricArgs),
    /// Calibrate contact parameters from filmed single impacts (see docs/calibration.md).
    Calibrate(talus::calibrate::CalibrateArgs),
    /// Write a synthetic impact (RON + CSV) from chosen parameters, initial state and noise.
    SynthImpact(talus::calibrate::SynthArgs),
}

fn main() -> ExitCode {
    talus_core::heap::single_heap();
    talus_plugins::link();
    let cli = Cli::parse();
    // Two plugins of one name stop every command, naming both crates.
    if let Err(e) = talus_core::check_registries() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    match cli.command {
        Command::Run {
            scenario,
            out,
            quiet,
            from,
            fresh,
            prepared,
            threads,
        } => run::run(
            &scenario,
            &run::RunOptions {
                out,
                quiet,
                from,
                fresh,
                prepared,
                threads: talus::threads::resolve(threads),
            },
        ),
        Command::Check { scenario } => check(&scenario),
        Command::Bench {
            bodies,
            steps,
            threads,
            cache,
            pair_margin,
            subcontact_margin,
            rolling,
            terrain,
            terrain_cell,
        } => {
            let opts = talus::bench::BenchOptions {
                bodies: bodies as usize,
                steps,
                threads: talus::threads::resolve(threads),
                cache,
                pair_margin,
                subcontact_margin,
                rolling,
                terrain: terrain.map(|t| t as usize),
                terrain_cell,
            };
            match talus::bench::bench(&opts) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Sweep {
            sweep,
            out,
            emit,
            collect,
            jobs,
            fresh,
        } => {
            match talus::sweep::sweep(
                &sweep,
                &talus::sweep::SweepOptions {
                    out,
                    emit,
                    collect,
                    jobs,
                    fresh,
                },
            ) {
                Ok(dir) => {
                    println!("{}", dir.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Plugins => {
            print!("{}", plugins_text());
            ExitCode::SUCCESS
        }
        Command::Calibrate(args) => talus::calibrate::calibrate(&args),
        Command::Fabric(args) => talus::fabric::run(&args),
        Command::SynthImpact(args) => talus::calibrate::synth_impact(&args),
        Command::Report { run_dir } => report(&run_dir),
        Command::View(args) => talus::view::run(&args),
    }
}

fn report(run_dir: &Path) -> ExitCode {
    match talus_report::report(run_dir) {
        Ok(s) => {
            let d = &s.deposit;
            println!(
                "{}: L = {:.1} cm, R = {:.1} cm, W = {:.1} cm, H = {:.1} cm, X_CM = {:.1} cm, \
                 phi_CM = {:.2} deg, phi_ap = {:.2} deg ({} bricks kept, {} excluded); targets {}",
                run_dir.display(),
                d.l_cm,
                d.r_cm,
                d.w_cm,
                d.h_cm,
                d.x_cm_cm,
                d.phi_cm_deg,
                d.phi_ap_deg,
                d.bricks_kept,
                d.bricks_excluded,
                if s.targets_met { "met" } else { "missed" }
            );
            println!("{}", run_dir.join("report.html").display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn check(path: &Path) -> ExitCode {
    match talus_scenario::load(path).and_then(|l| l.build().map(|b| (l, b))) {
        Ok((l, b)) => {
            println!(
                "{}: ok: {} bodies, dt = {:e} s, critical dt = {}",
                path.display(),
                b.sim.free_body_count(),
                l.scenario.dt,
                b.critical_dt
                    .map_or("none".into(), |c| format!("{c:.3e} s"))
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The text of `talus plugins`.
fn plugins_text() -> String {
    use talus_core::params::describe;
    use talus_core::parts::{parts, Slot};
    let one_line = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut s = String::from("Contact laws (named compositions of parts; `law: \"name\"`):\n");
    // `main` checked the registries before any command ran.
    let laws = talus_core::law::contact_laws().unwrap_or_default();
    let observers = talus_core::observer::observers().unwrap_or_default();
    for p in laws {
        let spec = p.spec();
        let composed: Vec<String> = spec
            .slots()
            .iter()
            .map(|(slot, name)| format!("{} `{name}`", slot.name()))
            .collect();
        s += &format!(
            "  {} - {}\n    parts: {}\n{}",
            p.name,
            one_line(p.summary),
            composed.join(", "),
            describe(
                &p.params()
                    .unwrap_or_else(|e| panic!("law `{}`: {e}", p.name))
            )
        );
    }
    s += "Contact-model parts (`model: (normal: \"...\", tangential: \"...\", rolling: \"...\")`, \
          one flat `params` map: a name declared by several parts with the same meaning feeds \
          them all, an ambiguous one goes inside `slot: (...)`):\n";
    s += "  R* (the reduced radius of curvature of hertz, mindlin and the rolling parts): a \
          vertex or an edge has the shape's sweeping radius, a face none (flat); vertex-face \
          R* = r, vertex-vertex, vertex-edge and edge-edge r_i r_j / (r_i + r_j)\n";
    for slot in Slot::ALL {
        let list = parts(slot);
        s += &format!(
            "  {} parts:{}\n",
            slot.name(),
            if list.is_empty() { " none yet" } else { "" }
        );
        for p in list {
            s += &format!(
                "    {} - {}\n{}",
                p.name,
                one_line(p.summary),
                describe(p.params)
            );
        }
    }
    s += "Observers:\n";
    for p in observers {
        s += &format!(
            "  {} - {}\n{}",
            p.name,
            p.summary.split_whitespace().collect::<Vec<_>>().join(" "),
            describe(p.params)
        );
    }
    s
}
