//! The identification: contact parameters that minimise the summed squared distance between the
//! measured and the simulated tracked points over a window after contact, jointly over several
//! impacts of one pair of materials; then how sharply the data constrain each parameter.
//!
//! The error of a parameter set `p` is `E(p) = sum over impacts, frames in (t_ref, t_c + window],
//! tracked points of |x_sim(p) - x_measured|^2` (m^2), each impact simulated from its fitted
//! free-flight state at `t_ref`, its last free frame. Its minimum is searched in the unit cube of
//! the free parameters (linear or logarithmic scale per parameter): a quasi-random scan (Halton
//! points) picks the start, Nelder-Mead (argmin) descends from it, and a second Nelder-Mead with a
//! smaller simplex polishes. The residual reported is the root-mean-square point distance
//! `sqrt(E / N)` in mm, `N` the number of point positions compared.
//!
//! Then, around the optimum: a profile of the residual along each free parameter (the others held
//! at the optimum), which says whether the data constrain it (a "sharp" parameter) or hardly
//! (a "flat" one: its residual rises by less than the flatness threshold over its whole search
//! range), and maps of the residual over pairs of parameters.
//!
//! Module by module: [`space`] (the searched parameters and their unit cube), [`case`] (one
//! impact's error), [`objective`] (the joint error, evaluated in parallel), [`search`] (scan,
//! Nelder-Mead descents and polish), [`profiles`] (profiles and maps around the optimum) and
//! [`results`] (what a calibration found, and its text).

mod case;
mod objective;
mod profiles;
mod results;
mod search;
mod space;

pub use case::{case_error, prepare, Case};
pub use objective::{par_map, Objective};
pub use results::{
    param_line, scenario_entry, sig, ErrorMap, ImpactReport, PairCalibration, Profile,
    StratifiedProfile,
};
pub use space::{Axis, Space};

use std::collections::BTreeMap;
use std::sync::atomic::Ordering;
use talus_core::Real;

/// Default time window after contact over which trajectories are compared (s).
pub const DEFAULT_WINDOW: Real = 0.04;

/// How to calibrate.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Contact law: a registered one (default `bilinear`) or a composition of parts
    /// `normal+tangential[+rolling]`.
    pub law: String,
    /// Window after the contact time over which trajectories are compared (s).
    pub window: Real,
    /// Largest time shift (s) allowed between each impact's simulated and measured trajectories
    /// (0: none, the trajectories are compared at the same times).
    pub max_time_shift: Real,
    /// Parameters held at a given value instead of searched.
    pub fixed: BTreeMap<String, Real>,
    /// Search ranges `(low, high)` replacing the defaults.
    pub ranges: BTreeMap<String, (Real, Real)>,
    /// Starting values, tried before the scan's points.
    pub start: BTreeMap<String, Real>,
    /// Points of the quasi-random scan that picks the starts (0: the range middles only).
    pub scan_points: usize,
    /// Nelder-Mead descents, from the best scan points that lie apart (without stratification).
    pub starts: usize,
    /// A parameter searched value by value on a grid of its range, the others descended for each
    /// (default `kn` when searched): the error is rough along the stiffness.
    pub stratify: Option<String>,
    /// Values of that grid.
    pub strata: usize,
    /// Largest number of Nelder-Mead iterations (each one or two evaluations of the error).
    pub max_iterations: u64,
    /// Points per parameter of the profiles (0: none).
    pub profile_points: usize,
    /// Points per side of the maps (0: no maps).
    pub map_points: usize,
    /// Pairs of parameters to map (empty: the defaults of [`default_maps`]).
    pub maps: Vec<(String, String)>,
    /// A parameter whose residual rises by less than this fraction over its whole range is
    /// reported as flat (not constrained by the data).
    pub flat_threshold: Real,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            law: "bilinear".into(),
            window: DEFAULT_WINDOW,
            max_time_shift: 0.0,
            fixed: BTreeMap::new(),
            ranges: BTreeMap::new(),
            start: BTreeMap::new(),
            scan_points: 64,
            starts: 4,
            stratify: Some("kn".into()),
            strata: 7,
            max_iterations: 300,
            profile_points: 17,
            map_points: 21,
            maps: Vec::new(),
            flat_threshold: 0.1,
        }
    }
}

/// The pairs mapped by default: for the paper's law en2 x mu, kt/kn x mu and kn x kt/kn; for
/// another law its free parameters two by two.
pub fn default_maps(free: &[Axis]) -> Vec<(String, String)> {
    let has = |n: &str| free.iter().any(|a| a.name == n);
    let paper = [("en2", "mu"), ("kt_over_kn", "mu"), ("kn", "kt_over_kn")];
    if paper.iter().all(|(a, b)| has(a) && has(b)) {
        return paper
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
    }
    free.chunks(2)
        .map(|c| {
            let b = c.get(1).unwrap_or(&free[0]);
            (c[0].name.clone(), b.name.clone())
        })
        .filter(|(a, b)| a != b)
        .collect()
}

/// Progress messages (one line each) while calibrating.
pub type Log<'a> = &'a (dyn Fn(&str) + Sync);

/// Calibrates the law of `options` on the impacts `cases` (one pair of materials).
pub fn calibrate(cases: &[Case], options: &Options, log: Log) -> Result<PairCalibration, String> {
    let space = Space::new(options)?;
    let obj = Objective::new(cases, &space, options.max_time_shift);
    let found = search::search(&obj, options, log)?;
    let (u, e) = (found.u, found.e);
    let per_case = obj.per_case(&u);
    let impacts = cases
        .iter()
        .zip(&per_case)
        .map(|(c, &(e, shift))| ImpactReport {
            file: c.impact.ron_file.display().to_string(),
            free_frames: c.flight.free_frames,
            flight_rms_mm: c.flight.rms * 1e3,
            reference_time: c.flight.reference_time,
            contact_time: c.flight.contact_time,
            velocity: c.flight.state.velocity.into(),
            angular_velocity: c.flight.state.angular_velocity.into(),
            compared_frames: c.compared.len(),
            rms_mm: (e / c.observations.max(1) as Real).sqrt() * 1e3,
            time_shift_s: shift,
        })
        .collect();
    let profiles = if options.profile_points > 0 {
        profiles::profiles(&obj, &u, e, options)
    } else {
        Vec::new()
    };
    let pairs = if options.maps.is_empty() {
        default_maps(&space.free)
    } else {
        options.maps.clone()
    };
    let mut maps = Vec::new();
    if options.map_points > 0 {
        for (x, y) in &pairs {
            let ix = space.free.iter().position(|a| &a.name == x);
            let iy = space.free.iter().position(|a| &a.name == y);
            let (Some(ix), Some(iy)) = (ix, iy) else {
                return Err(format!(
                    "cannot map {x} x {y}: both must be searched parameters ({})",
                    space
                        .free
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            };
            log(&format!("  map {x} x {y}"));
            maps.push(profiles::error_map(&obj, &u, ix, iy, options.map_points));
        }
    }
    Ok(PairCalibration {
        materials: cases[0].impact.setup.materials.clone(),
        optimum: space.law_at(&u).params,
        window_s: options.window,
        max_time_shift_s: options.max_time_shift,
        rms_mm: obj.rms_mm(e),
        observations: obj.observations,
        evaluations: obj.evaluations.load(Ordering::Relaxed),
        impacts,
        profiles,
        stratified: found.stratified,
        flat_threshold: options.flat_threshold,
        maps,
        space,
    })
}
