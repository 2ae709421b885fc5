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
    },
    /// Check a scenario file without running it.
    Check {
        /// Scenario file (RON).
        scenario: PathBuf,
    },
    /// List the registered contact laws and observers with their parameters.
    Plugins,
    /// Calibrate contact parameters from filmed single impacts (see docs/calibration.md).
    Calibrate(talus::calibrate::CalibrateArgs),
    /// Write a synthetic impact (RON + CSV) from chosen parameters, initial state and noise.
    SynthImpact(talus::calibrate::SynthArgs),
}

fn main() -> ExitCode {
    talus_plugins::link();
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scenario,
            out,
            quiet,
        } => run::run(&scenario, out.as_deref(), quiet),
        Command::Check { scenario } => check(&scenario),
        Command::Plugins => {
            print!("{}", plugins_text());
            ExitCode::SUCCESS
        }
        Command::Calibrate(args) => talus::calibrate::calibrate(&args),
        Command::SynthImpact(args) => talus::calibrate::synth_impact(&args),
    }
}

fn check(path: &Path) -> ExitCode {
    match talus_scenario::load(path).and_then(|l| l.build().map(|b| (l, b))) {
        Ok((l, b)) => {
            println!(
                "{}: ok: {} bodies, dt = {:e} s, critical dt = {}",
                path.display(),
                b.sim.world().query::<&talus_core::Inertia>().iter().count(),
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
    let mut s = String::from("Contact laws:\n");
    for p in talus_core::law::contact_laws() {
        s += &format!(
            "  {} - {}\n{}",
            p.name,
            p.summary.split_whitespace().collect::<Vec<_>>().join(" "),
            describe(p.params)
        );
    }
    s += "Observers:\n";
    for p in talus_core::observer::observers() {
        s += &format!(
            "  {} - {}\n{}",
            p.name,
            p.summary.split_whitespace().collect::<Vec<_>>().join(" "),
            describe(p.params)
        );
    }
    s
}
