//! `talus fabric PACKING`: the fabric of a packing (orientations, coordination, solid fraction
//! profile; see `talus_report::fabric`), printed and written as JSON and Markdown beside it.

use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use talus_core::output::write_atomic;
use talus_report::fabric::{fabric, Fabric, FabricOptions};

/// Arguments of `talus fabric`.
#[derive(Args, Debug, Clone)]
pub struct FabricArgs {
    /// A checkpoint: `prepared.json` of a run folder, or any `checkpoint.json`.
    pub packing: PathBuf,
    /// Slope angle (deg) of the plane the packing lies on: the frame of the measures.
    #[arg(long, default_value_t = 0.0)]
    pub slope_deg: f64,
    /// Thickness (m) of the slices of the solid-fraction profile.
    #[arg(long, default_value_t = 0.01)]
    pub slice: f64,
    /// Output file stem (default: the packing's, with `-fabric.json` and `-fabric.md`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Measures the packing `path` and writes `<stem>-fabric.json` and `<stem>-fabric.md`.
pub fn measure(path: &Path, opts: &FabricOptions, stem: Option<&Path>) -> Result<Fabric, String> {
    let snap = talus_scenario::checkpoint::read(path)?;
    let f = fabric(&snap, opts).map_err(|e| format!("{}: {e}", path.display()))?;
    let stem = stem.map_or_else(|| path.with_extension(""), Path::to_path_buf);
    let with = |ext: &str| {
        let mut s = stem.clone().into_os_string();
        s.push(ext);
        PathBuf::from(s)
    };
    let json = serde_json::to_string_pretty(&f).map_err(|e| e.to_string())?;
    for (file, text) in [
        (with("-fabric.json"), json),
        (
            with("-fabric.md"),
            format!(
                "# Fabric of {}\n\nSlope frame of {} deg (s down the slope line, n its normal, \
                 z across).\n\n{}",
                path.file_name().map_or("".into(), |n| n.to_string_lossy()),
                opts.slope_deg,
                f.markdown()
            ),
        ),
    ] {
        write_atomic(&file, text.as_bytes()).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    Ok(f)
}

/// `talus fabric`.
pub fn run(a: &FabricArgs) -> ExitCode {
    let opts = FabricOptions {
        slope_deg: a.slope_deg,
        slice_m: a.slice,
        ..Default::default()
    };
    match measure(&a.packing, &opts, a.out.as_deref()) {
        Ok(f) => {
            print!("{}", f.markdown());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
