//! Calibration of contact parameters from filmed single impacts, as in the paper's "Assessment of
//! the contact parameters": one brick thrown on the support (or on a fixed brick) is filmed, a few
//! of its vertices are tracked, and the parameters of the contact law are those whose simulated
//! trajectories come closest to the measured ones, jointly over several impacts.
//!
//! The procedure, module by module:
//! 1. [`format`]: an impact is a RON file naming the shape, which vertex each point id is, the
//!    support and the frame rate, and a CSV of tracked points ([`trajectory`]: time, point id,
//!    x, y, z in the support's frame, SI units). Every error names the file and the line.
//! 2. [`flight`]: the frames before contact fix the initial state: a rigid pose per frame, then a
//!    least-squares fit of a ballistic translation and a torque-free rotation (Euler's equations
//!    with the brick's principal inertia) to every tracked point, and the contact time where the
//!    fitted flight first touches the support. What is left unknown is the contact law.
//! 3. [`model`]: the impact simulated by `talus_core` from that state with candidate parameters,
//!    sampled at the frame times.
//! 4. [`fit`]: the summed squared distance between measured and simulated points over a window
//!    after contact, minimised over the law's parameters by Nelder-Mead (argmin), then profiled
//!    parameter by parameter and mapped over pairs, so that one sees which parameters the data
//!    constrain.
//! 5. [`synth`]: synthetic impacts in the same format, from chosen parameters, initial state,
//!    frame rate and measurement noise, to test the procedure and plan an experiment.

pub mod fit;
pub mod flight;
pub mod format;
pub mod model;
pub mod plot;
pub mod rigid;
pub mod synth;
pub mod trajectory;

use std::fmt;
use std::path::{Path, PathBuf};

/// An input that cannot be used, with the file and line where the problem is, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationError {
    /// The file concerned (an impact's RON or CSV file, a synthetic-impact specification).
    pub file: PathBuf,
    /// Line (1-based) in that file, when the place is known.
    pub line: Option<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl CalibrationError {
    /// An error at `line` (1-based) of `file`.
    pub fn at(file: &Path, line: usize, message: impl Into<String>) -> Self {
        CalibrationError {
            file: file.to_path_buf(),
            line: Some(line),
            message: message.into(),
        }
    }

    /// An error about `file` as a whole.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        CalibrationError {
            file: file.to_path_buf(),
            line: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for CalibrationError {}
