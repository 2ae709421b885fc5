//! What a calibration found, as it is reported: the optimum, its residual per impact, the
//! profiles and maps; and its text (parameter lines, significant digits, a scenario entry).

use super::Space;
use serde::Serialize;
use std::collections::BTreeMap;
use talus_core::Real;

/// The residual along one parameter, the others at the optimum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profile {
    /// Parameter name.
    pub param: String,
    /// Its values (parameter's unit).
    pub values: Vec<Real>,
    /// RMS point distance (mm) at each value.
    pub rms_mm: Vec<Real>,
    /// Largest relative rise of the RMS residual over the range: `max rms / optimum rms - 1`.
    pub rise: Real,
    /// Whether the rise stays below the flatness threshold: the data hardly constrain it.
    pub flat: bool,
    /// The range of values around the optimum where the RMS residual stays within the flatness
    /// threshold of the optimum's (interpolated between profile points; a range end if reached).
    pub interval: (Real, Real),
}

/// The residual along one parameter with the others re-optimised at each of its values (a
/// profile in the statistical sense): flat where the others can make up for it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StratifiedProfile {
    /// Parameter name.
    pub param: String,
    /// Its values (parameter's unit).
    pub values: Vec<Real>,
    /// Smallest RMS point distance (mm) found at each value.
    pub rms_mm: Vec<Real>,
    /// The parameters (SI units) where it was found.
    pub best: Vec<BTreeMap<String, Real>>,
}

/// A map of the residual over two parameters, the others at the optimum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorMap {
    /// Parameter on the horizontal axis.
    pub x: String,
    /// Parameter on the vertical axis.
    pub y: String,
    /// Its values (parameter's unit).
    pub xs: Vec<Real>,
    /// Values of the vertical parameter.
    pub ys: Vec<Real>,
    /// RMS point distance (mm), `rms_mm[iy][ix]`.
    pub rms_mm: Vec<Vec<Real>>,
}

/// What the calibration of one pair of materials found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairCalibration {
    /// The two materials (block, support).
    pub materials: (String, String),
    /// The law and its searched and fixed parameters.
    pub space: Space,
    /// Window after contact compared (s).
    pub window_s: Real,
    /// Largest time shift allowed per impact (s); 0 when trajectories are compared at equal
    /// times.
    pub max_time_shift_s: Real,
    /// The optimum: every parameter of the law (SI units).
    pub optimum: BTreeMap<String, Real>,
    /// RMS distance (mm) between measured and simulated points at the optimum, all impacts.
    pub rms_mm: Real,
    /// Number of point positions compared.
    pub observations: usize,
    /// Evaluations of the joint error (each simulates every impact once).
    pub evaluations: usize,
    /// Per impact: its free flight and residual.
    pub impacts: Vec<ImpactReport>,
    /// Residual along each parameter.
    pub profiles: Vec<Profile>,
    /// The residual along the stratified parameter with the others re-optimised at each of its
    /// values (none without stratification).
    pub stratified: Option<StratifiedProfile>,
    /// Relative rise of the RMS residual below which a profile is called flat, and which bounds
    /// the profiles' intervals.
    pub flat_threshold: Real,
    /// Residual over pairs of parameters.
    pub maps: Vec<ErrorMap>,
}

/// Per-impact part of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImpactReport {
    /// The impact's RON file.
    pub file: String,
    /// Frames of free flight used for the initial state.
    pub free_frames: usize,
    /// RMS distance (mm) of the free-flight fit: the tracking noise as the data show it.
    pub flight_rms_mm: Real,
    /// Time (s) of the last free frame, where the simulations start.
    pub reference_time: Real,
    /// Contact time (s) of the fitted flight.
    pub contact_time: Real,
    /// Fitted velocity of the centre of mass at the reference time (m/s).
    pub velocity: [Real; 3],
    /// Fitted angular velocity at the reference time (rad/s, world frame).
    pub angular_velocity: [Real; 3],
    /// Frames compared after the contact.
    pub compared_frames: usize,
    /// RMS distance (mm) between measured and simulated points at the optimum.
    pub rms_mm: Real,
    /// Time shift of the simulated trajectory at the optimum (s, positive when the simulation
    /// is late); 0 without `max_time_shift`.
    pub time_shift_s: Real,
}

/// `name = value, ...` with 4 significant digits.
pub fn param_line(p: &BTreeMap<String, Real>) -> String {
    p.iter()
        .map(|(k, v)| format!("{k} = {}", sig(*v, 4)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `x` with `digits` significant digits, in plain or exponent notation as fits.
pub fn sig(x: Real, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if !(-3..=4).contains(&e) {
        let m = x / 10f64.powi(e);
        let m = format!("{:.*}", digits.saturating_sub(1), m);
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return format!("{m}e{e}");
    }
    let dec = (digits as i32 - 1 - e).max(0) as usize;
    let s = format!("{x:.dec$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The `contacts` entry of a scenario with the calibrated parameters, ready to paste.
pub fn scenario_entry(c: &PairCalibration) -> String {
    let params = c
        .optimum
        .iter()
        .map(|(k, v)| format!("{k}: {}", sig(*v, 3)))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "(materials: ({:?}, {:?}), law: {:?}, params: ({params})),",
        c.materials.0, c.materials.1, c.space.law
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(1e5, 3), "1e5");
        assert_eq!(sig(123456.0, 3), "1.23e5");
        assert_eq!(sig(0.5312, 3), "0.531");
        assert_eq!(sig(0.46, 3), "0.46");
        assert_eq!(sig(12.0, 3), "12");
    }
}
