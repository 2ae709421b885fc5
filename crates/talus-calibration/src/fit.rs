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

use crate::flight::{fit_free_flight, FlightFit};
use crate::format::Impact;
use crate::model::LawChoice;
use crate::CalibrationError;
use argmin::core::{CostFunction, Executor, State as _};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use talus_core::{Real, Vector};

/// Default time window after contact over which trajectories are compared (s).
pub const DEFAULT_WINDOW: Real = 0.04;

/// One searched parameter and its range.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Axis {
    /// Parameter name, as the law declares it.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Lower end of the search range (parameter's unit).
    pub low: Real,
    /// Upper end.
    pub high: Real,
    /// Searched and mapped on a logarithmic scale.
    pub log: bool,
}

impl Axis {
    /// The parameter value at coordinate `u` in [0, 1] of the range.
    pub fn value(&self, u: Real) -> Real {
        let u = u.clamp(0.0, 1.0);
        if u == 0.0 || u == 1.0 {
            return if u == 0.0 { self.low } else { self.high };
        }
        if self.log {
            (self.low.ln() + u * (self.high.ln() - self.low.ln())).exp()
        } else {
            self.low + u * (self.high - self.low)
        }
    }

    /// The coordinate in [0, 1] of value `x` (clamped to the range).
    pub fn coord(&self, x: Real) -> Real {
        let u = if self.log {
            (x.ln() - self.low.ln()) / (self.high.ln() - self.low.ln())
        } else {
            (x - self.low) / (self.high - self.low)
        };
        u.clamp(0.0, 1.0)
    }

    /// `n` values evenly spread over the range (on its scale), ends included.
    pub fn grid(&self, n: usize) -> Vec<Real> {
        (0..n)
            .map(|k| self.value(k as Real / (n.max(2) - 1) as Real))
            .collect()
    }
}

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

/// One impact ready to be compared: its data, its fitted free flight, the frames compared.
#[derive(Clone, Debug)]
pub struct Case {
    /// The impact.
    pub impact: Impact,
    /// Its free flight and contact time.
    pub flight: FlightFit,
    /// Indices (in the impact's frames) of the frames compared: after the reference frame, up
    /// to the contact time plus the window.
    pub compared: Vec<usize>,
    /// Frame periods simulated from the reference frame to the last compared one.
    pub periods: usize,
    /// Number of point positions compared.
    pub observations: usize,
}

/// Fits the free flight of `impact` and selects the frames compared over `window` (s) after its
/// contact; errors if the data stop before the window ends.
pub fn prepare(impact: Impact, window: Real) -> Result<Case, CalibrationError> {
    let flight = fit_free_flight(&impact)?;
    let end = flight.contact_time + window;
    let last = impact.frames.last().expect("frames");
    if last.time < end - 0.5 * impact.period {
        let line = last.points.last().map_or(last.line, |o| o.line);
        return Err(CalibrationError::at(
            &impact.csv_file,
            line,
            format!(
                "the data end at {} s, {:.1} ms after the contact at {:.4} s: the window of {:.1} \
                 ms needs frames up to {:.4} s (the file is truncated, or give a shorter window)",
                last.time,
                (last.time - flight.contact_time) * 1e3,
                flight.contact_time,
                window * 1e3,
                end
            ),
        ));
    }
    let r = flight.reference_frame;
    let compared: Vec<usize> = (r + 1..impact.frames.len())
        .filter(|&k| impact.frames[k].time <= end + 0.5 * impact.period)
        .collect();
    let periods = compared.last().map_or(0, |&k| {
        (impact.frames[k].index - impact.frames[r].index) as usize
    });
    let observations = compared
        .iter()
        .map(|&k| impact.frames[k].points.len())
        .sum();
    Ok(Case {
        impact,
        flight,
        compared,
        periods,
        observations,
    })
}

/// Summed squared distance (m^2) between the measured and simulated points of `case` with `law`,
/// or the reason the simulation failed. With `max_shift` > 0 (s), the simulated trajectory may be
/// shifted in time by up to that much either way, as a nuisance: the error is the smallest over
/// the shifts, returned with the shift (s, positive when the simulation is late).
pub fn case_error(case: &Case, law: &LawChoice, max_shift: Real) -> Result<(Real, Real), String> {
    let setup = &case.impact.setup;
    let period = case.impact.period;
    let extra = if max_shift > 0.0 {
        (max_shift / period).ceil() as usize + 2
    } else {
        0
    };
    let poses = setup.simulate(law, &case.flight.state, period, case.periods + extra)?;
    let r = case.impact.frames[case.flight.reference_frame].index;
    // (frame offset from the reference, marker, measured position) of each compared point.
    let obs: Vec<(usize, usize, Vector)> = case
        .compared
        .iter()
        .flat_map(|&k| {
            let f = &case.impact.frames[k];
            f.points
                .iter()
                .map(move |o| ((f.index - r) as usize, o.marker, o.position))
        })
        .collect();
    let at = |n: usize, m: usize| poses[n].position + poses[n].orientation * setup.markers[m];
    if max_shift <= 0.0 {
        let e = obs
            .iter()
            .map(|(n, m, x)| (at(*n, *m) - x).norm_squared())
            .sum();
        return Ok((e, 0.0));
    }
    // The simulated point at a fractional frame offset, by 4-point Lagrange interpolation
    // between frames (smooth in free flight: the error is ~ r (w P)^4 / 100).
    let last = poses.len() - 1;
    let interp = |s: Real, m: usize| -> Vector {
        let s = s.clamp(0.0, last as Real);
        let i = (s.floor() as usize).clamp(1, last.saturating_sub(2).max(1));
        let t = s - i as Real;
        let idx = [i - 1, i, (i + 1).min(last), (i + 2).min(last)];
        let w = [
            -t * (t - 1.0) * (t - 2.0) / 6.0,
            (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0,
            (t + 1.0) * t * (t - 1.0) / 6.0,
        ];
        idx.iter().zip(w).map(|(&j, w)| at(j, m) * w).sum()
    };
    let error = |delta: Real| -> Real {
        obs.iter()
            .map(|(n, m, x)| (interp(*n as Real - delta / period, *m) - x).norm_squared())
            .sum()
    };
    // A grid of quarter periods, then golden-section search around its best point.
    let steps = ((4.0 * max_shift / period).ceil() as i64).max(1);
    let h = max_shift / steps as Real;
    let (mut best, mut e_best) = (0.0, error(0.0));
    for k in -steps..=steps {
        let d = k as Real * h;
        let e = error(d);
        if e < e_best {
            (best, e_best) = (d, e);
        }
    }
    let (mut a, mut b) = ((best - h).max(-max_shift), (best + h).min(max_shift));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut ec, mut ed) = (error(c), error(d));
    while b - a > 1e-7 {
        if ec < ed {
            (b, d, ed) = (d, c, ec);
            c = b - g * (b - a);
            ec = error(c);
        } else {
            (a, c, ec) = (c, d, ed);
            d = a + g * (b - a);
            ed = error(d);
        }
    }
    let (d_opt, e_opt) = if ec < ed { (c, ec) } else { (d, ed) };
    Ok(if e_opt < e_best {
        (e_opt, d_opt)
    } else {
        (e_best, best)
    })
}

/// The parameter space of one calibration: the law, its searched and fixed parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Space {
    /// Registered law name.
    pub law: String,
    /// Searched parameters.
    pub free: Vec<Axis>,
    /// Parameters held fixed, by name (SI units).
    pub fixed: BTreeMap<String, Real>,
}

impl Space {
    /// The space of `options.law`: the parameters its parts declare a search range for
    /// ([`talus_core::parts::PartInfo::search`]) are searched over it, those given a range
    /// over that one; the others are held, at the given value, else at their default, else at
    /// the part's example value. No law needs code of its own here.
    pub fn new(options: &Options) -> Result<Space, String> {
        let spec = talus_core::model::ModelSpec::named(&options.law)?;
        let params = spec.params()?;
        let search = spec.search()?;
        let example = spec.example_params()?;
        let names: Vec<&str> = params.iter().map(|(p, _)| p.name).collect();
        for n in options
            .fixed
            .keys()
            .chain(options.ranges.keys())
            .chain(options.start.keys())
        {
            if !names.contains(&n.as_str()) {
                return Err(format!(
                    "law `{}` has no parameter `{n}`; its parameters: {}",
                    options.law,
                    names.join(", ")
                ));
            }
        }
        let mut free = Vec::new();
        let mut fixed = BTreeMap::new();
        for (p, _) in &params {
            let declared = search.iter().find(|r| r.name == p.name);
            let held = options.fixed.get(p.name).copied().or_else(|| {
                let searched = declared.is_some() || options.ranges.contains_key(p.name);
                (!searched)
                    .then(|| p.default.or_else(|| example.get(p.name).copied()))
                    .flatten()
            });
            if let Some(v) = held {
                if !p.domain.contains(v) {
                    return Err(format!(
                        "fixed `{}` = {v} is outside its domain {}",
                        p.name, p.domain
                    ));
                }
                fixed.insert(p.name.to_string(), v);
                continue;
            }
            let given = options.ranges.get(p.name).copied();
            let (low, high, log) = match (given, declared) {
                (Some((lo, hi)), d) => (lo, hi, d.map_or(lo > 0.0 && hi / lo >= 100.0, |d| d.log)),
                (None, Some(d)) => (d.low, d.high, d.log),
                (None, None) => {
                    return Err(format!(
                        "parameter `{}` ({}) of law `{}` has no search range, default or \
                         example value: give --range {}=LOW:HIGH or --fix {}=VALUE",
                        p.name, p.meaning, options.law, p.name, p.name
                    ))
                }
            };
            if !(low < high) || !p.domain.contains(low) || !p.domain.contains(high) {
                return Err(format!(
                    "search range {low} .. {high} of `{}` must be increasing and inside its \
                     domain {}",
                    p.name, p.domain
                ));
            }
            if log && !(low > 0.0) {
                return Err(format!(
                    "a logarithmic range of `{}` must be positive",
                    p.name
                ));
            }
            free.push(Axis {
                name: p.name.to_string(),
                unit: p.unit.to_string(),
                low,
                high,
                log,
            });
        }
        if free.is_empty() {
            return Err("every parameter is fixed: nothing to calibrate".into());
        }
        Ok(Space {
            law: options.law.clone(),
            free,
            fixed,
        })
    }

    /// The law with the free parameters at coordinates `u` (clamped to the unit cube).
    pub fn law_at(&self, u: &[Real]) -> LawChoice {
        let mut params = self.fixed.clone();
        for (a, &x) in self.free.iter().zip(u) {
            params.insert(a.name.clone(), a.value(x));
        }
        LawChoice {
            name: self.law.clone(),
            params,
        }
    }
}

/// The joint error of several cases, counting its evaluations.
pub struct Objective<'a> {
    /// The impacts.
    pub cases: &'a [Case],
    /// The parameter space.
    pub space: &'a Space,
    /// Evaluations of the error so far.
    pub evaluations: AtomicUsize,
    /// Total number of point positions compared.
    pub observations: usize,
    /// Largest time shift allowed per impact (s), 0 for none.
    pub max_time_shift: Real,
}

/// Squared distance between two points of the unit cube.
fn distance2(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// Largest number of Nelder-Mead iterations of the descent at one value of a stratified parameter.
const STRATUM_ITERATIONS: u64 = 80;

/// Error returned for a parameter set whose simulation fails (m^2): far above any real one.
const FAILED: Real = 1e6;

impl<'a> Objective<'a> {
    /// The objective over `cases` in `space`, with time shifts up to `max_time_shift` (s).
    pub fn new(cases: &'a [Case], space: &'a Space, max_time_shift: Real) -> Self {
        Objective {
            cases,
            space,
            evaluations: AtomicUsize::new(0),
            observations: cases.iter().map(|c| c.observations).sum(),
            max_time_shift,
        }
    }

    /// The error (m^2) of each case for the law at coordinates `u`, with its time shift (s), in
    /// parallel.
    pub fn per_case(&self, u: &[Real]) -> Vec<(Real, Real)> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let law = self.space.law_at(u);
        par_map(self.cases, |c| {
            case_error(c, &law, self.max_time_shift).unwrap_or((FAILED, 0.0))
        })
    }

    /// The joint error (m^2) at coordinates `u` (clamped to the unit cube).
    pub fn error(&self, u: &[Real]) -> Real {
        self.per_case(u).iter().map(|e| e.0).sum()
    }

    /// Root-mean-square point distance (mm) of a joint error `e` (m^2).
    pub fn rms_mm(&self, e: Real) -> Real {
        (e / self.observations.max(1) as Real).sqrt() * 1e3
    }

    /// Joint errors at many coordinate points, every simulation in parallel.
    pub fn errors(&self, points: &[Vec<Real>]) -> Vec<Real> {
        self.evaluations.fetch_add(points.len(), Ordering::Relaxed);
        let laws: Vec<LawChoice> = points.iter().map(|u| self.space.law_at(u)).collect();
        let n = self.cases.len();
        let jobs: Vec<usize> = (0..points.len() * n).collect();
        let all: Vec<Real> = par_map(&jobs, |&k| {
            case_error(&self.cases[k % n], &laws[k / n], self.max_time_shift)
                .map_or(FAILED, |e| e.0)
        });
        all.chunks(n).map(|c| c.iter().sum()).collect()
    }
}

/// `f` over `items` on as many threads as the machine has cores (plain threads: each simulation
/// runs inside its own one-thread pool, which a rayon worker would wait for by stealing other
/// work, nesting simulations on its stack). Results in the order of `items`.
pub fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if workers <= 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut out: Vec<(usize, R)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= items.len() {
                            break mine;
                        }
                        mine.push((k, f(&items[k])));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a worker panicked"))
            .collect()
    });
    out.sort_by_key(|p| p.0);
    out.into_iter().map(|p| p.1).collect()
}

/// Nelder-Mead works on the unit cube; outside it the error of the clamped point is raised by a
/// penalty growing with the squared distance to the cube, so that the simplex comes back. The
/// coordinate `held`, if any, stays at its value in `base`; the others are searched.
struct Bounded<'a, 'b> {
    obj: &'b Objective<'a>,
    base: Vec<Real>,
    held: Option<usize>,
}

impl Bounded<'_, '_> {
    /// The full coordinates of a searched point.
    fn full(&self, u: &[Real]) -> Vec<Real> {
        let mut x = self.base.clone();
        let mut it = u.iter();
        for (j, xj) in x.iter_mut().enumerate() {
            if Some(j) != self.held {
                *xj = *it.next().expect("one searched coordinate each");
            }
        }
        x
    }

    /// The searched coordinates of a full point.
    fn searched(&self, x: &[Real]) -> Vec<Real> {
        (0..x.len())
            .filter(|&j| Some(j) != self.held)
            .map(|j| x[j])
            .collect()
    }
}

impl CostFunction for Bounded<'_, '_> {
    type Param = Vec<Real>;
    type Output = Real;
    fn cost(&self, u: &Vec<Real>) -> Result<Real, argmin::core::Error> {
        let out: Real = u.iter().map(|&x| (x - x.clamp(0.0, 1.0)).powi(2)).sum();
        let clamped: Vec<Real> = self.full(u).iter().map(|x| x.clamp(0.0, 1.0)).collect();
        Ok(self.obj.error(&clamped) * (1.0 + 100.0 * out))
    }
}

/// Nelder-Mead from `start` (full coordinates) with an initial simplex of `size` along each
/// searched axis (turned inward at the cube's faces), coordinate `held` fixed: the best point
/// (full coordinates) and its error.
fn nelder_mead(
    obj: &Objective,
    start: &[Real],
    held: Option<usize>,
    size: Real,
    max_iterations: u64,
    tolerance: Real,
) -> Result<(Vec<Real>, Real), String> {
    let problem = Bounded {
        obj,
        base: start.to_vec(),
        held,
    };
    let s0 = problem.searched(start);
    if s0.is_empty() {
        return Ok((start.to_vec(), obj.error(start)));
    }
    let mut simplex = vec![s0.clone()];
    for j in 0..s0.len() {
        let mut p = s0.clone();
        p[j] += if p[j] + size <= 1.0 { size } else { -size };
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(tolerance)
        .map_err(|e| e.to_string())?;
    let map = Bounded {
        obj,
        base: start.to_vec(),
        held,
    };
    let res = Executor::new(problem, solver)
        .configure(|s| s.max_iters(max_iterations))
        .run()
        .map_err(|e| e.to_string())?;
    let best = res.state().get_best_param().cloned().unwrap_or(s0);
    let best: Vec<Real> = map.full(&best).iter().map(|x| x.clamp(0.0, 1.0)).collect();
    let e = obj.error(&best);
    Ok((best, e))
}

/// The `k`-th point (from 1) of the Halton sequence in `d` dimensions, in the unit cube.
fn halton(k: usize, d: usize) -> Vec<Real> {
    const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    (0..d)
        .map(|j| {
            let b = PRIMES[j % PRIMES.len()];
            let (mut f, mut r, mut i) = (1.0, 0.0, k);
            while i > 0 {
                f /= b as Real;
                r += f * (i % b) as Real;
                i /= b;
            }
            r
        })
        .collect()
}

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

/// Progress messages (one line each) while calibrating.
pub type Log<'a> = &'a (dyn Fn(&str) + Sync);

/// Calibrates the law of `options` on the impacts `cases` (one pair of materials).
pub fn calibrate(cases: &[Case], options: &Options, log: Log) -> Result<PairCalibration, String> {
    let space = Space::new(options)?;
    let obj = Objective::new(cases, &space, options.max_time_shift);
    let d = space.free.len();
    // Start: the given values (or the range middles), then the scan.
    let first: Vec<Real> = space
        .free
        .iter()
        .map(|a| options.start.get(&a.name).map_or(0.5, |&x| a.coord(x)))
        .collect();
    let mut points = vec![first];
    points.extend((1..=options.scan_points).map(|k| halton(k, d)));
    let errs = obj.errors(&points);
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| errs[a].total_cmp(&errs[b]));
    let e0 = errs[order[0]];
    log(&format!(
        "  scan of {} points: best {:.3} mm at {}",
        points.len(),
        obj.rms_mm(e0),
        param_line(&space.law_at(&points[order[0]]).params)
    ));
    let tol = 1e-6 * e0;
    let held = options
        .stratify
        .as_ref()
        .and_then(|n| space.free.iter().position(|a| &a.name == n))
        .filter(|_| d > 1 && options.strata >= 2);
    // Descents: with a stratified parameter, one per value of its grid with that parameter held
    // (the error surface is rough along it, where the sequence of contacts changes), then the two
    // best freed; otherwise from the best scan points that lie apart. Run side by side.
    let mut strata = Vec::new();
    let mut starts: Vec<Vec<Real>> = Vec::new();
    if let Some(j) = held {
        let n = options.strata;
        let values: Vec<usize> = (0..n).collect();
        let runs: Vec<Result<(Vec<Real>, Real), String>> = par_map(&values, |&k| {
            let uj = k as Real / (n - 1) as Real;
            // The best scan point, moved onto this value of the held parameter.
            let at: Vec<Vec<Real>> = points
                .iter()
                .map(|p| {
                    let mut q = p.clone();
                    q[j] = uj;
                    q
                })
                .collect();
            let errs = obj.errors(&at);
            let best = (0..at.len())
                .min_by(|&a, &b| errs[a].total_cmp(&errs[b]))
                .expect("points");
            // A coarse descent: its job is to find the basin at this value, the free
            // descents after it refine.
            let coarse = options.max_iterations.min(STRATUM_ITERATIONS);
            nelder_mead(&obj, &at[best], Some(j), 0.15, coarse, 1e-4 * errs[best])
        });
        for r in runs {
            let (u, e) = r?;
            log(&format!(
                "  {} held at {}: {:.4} mm at {}",
                space.free[j].name,
                sig(space.free[j].value(u[j]), 3),
                obj.rms_mm(e),
                param_line(&space.law_at(&u).params)
            ));
            strata.push((u, e));
        }
        let mut order: Vec<usize> = (0..strata.len()).collect();
        order.sort_by(|&a, &b| strata[a].1.total_cmp(&strata[b].1));
        starts.extend(order.iter().take(2).map(|&k| strata[k].0.clone()));
    } else {
        for &k in &order {
            let p = &points[k];
            let apart = starts.iter().all(|q| distance2(p, q) > 0.04);
            if apart && starts.len() < options.starts.max(1) {
                starts.push(p.clone());
            }
        }
    }
    let size = if held.is_some() { 0.05 } else { 0.15 };
    let descents: Vec<Result<(Vec<Real>, Real), String>> = par_map(&starts, |p| {
        nelder_mead(&obj, p, None, size, options.max_iterations, tol)
    });
    let mut best: Option<(Vec<Real>, Real)> = None;
    for d in descents {
        let (u, e) = d?;
        log(&format!(
            "  Nelder-Mead: {:.4} mm at {}",
            obj.rms_mm(e),
            param_line(&space.law_at(&u).params)
        ));
        if best.as_ref().is_none_or(|b| e < b.1) {
            best = Some((u, e));
        }
    }
    let (u1, e1) = best.expect("one descent at least");
    let (u2, e2) = nelder_mead(&obj, &u1, None, 0.03, options.max_iterations, tol)?;
    let (u, e) = if e2 <= e1 { (u2, e2) } else { (u1, e1) };
    log(&format!(
        "  polished: {:.4} mm at {}",
        obj.rms_mm(e),
        param_line(&space.law_at(&u).params)
    ));
    let strata = held.map(|j| {
        let a = &space.free[j];
        StratifiedProfile {
            param: a.name.clone(),
            values: strata.iter().map(|(u, _)| a.value(u[j])).collect(),
            rms_mm: strata.iter().map(|(_, e)| obj.rms_mm(*e)).collect(),
            best: strata.iter().map(|(u, _)| space.law_at(u).params).collect(),
        }
    });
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
        profiles(&obj, &u, e, options)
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
            maps.push(error_map(&obj, &u, ix, iy, options.map_points));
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
        stratified: strata,
        flat_threshold: options.flat_threshold,
        maps,
        space,
    })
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

fn profiles(obj: &Objective, u: &[Real], e: Real, options: &Options) -> Vec<Profile> {
    let n = options.profile_points.max(3);
    let space = obj.space;
    let mut points = Vec::new();
    for j in 0..u.len() {
        for k in 0..n {
            let mut p = u.to_vec();
            p[j] = k as Real / (n - 1) as Real;
            points.push(p);
        }
    }
    let errs = obj.errors(&points);
    let rms0 = obj.rms_mm(e);
    let limit = rms0 * (1.0 + options.flat_threshold);
    (0..u.len())
        .map(|j| {
            let a = &space.free[j];
            // The profile's points with the optimum inserted in order.
            let mut pts: Vec<(Real, Real)> = (0..n)
                .map(|k| (k as Real / (n - 1) as Real, obj.rms_mm(errs[j * n + k])))
                .collect();
            pts.push((u[j], rms0));
            pts.sort_by(|p, q| p.0.total_cmp(&q.0));
            let rise = pts.iter().map(|p| p.1).fold(0.0, Real::max) / rms0 - 1.0;
            let at = pts
                .iter()
                .position(|p| p.0 == u[j] && p.1 == rms0)
                .expect("optimum inserted");
            // Walk out from the optimum to where the residual crosses the limit.
            let cross = |i: usize, o: usize| {
                let (p, q) = (pts[i], pts[o]);
                let f = ((limit - p.1) / (q.1 - p.1)).clamp(0.0, 1.0);
                p.0 + f * (q.0 - p.0)
            };
            let mut lo = 0.0;
            for i in (0..at).rev() {
                if pts[i].1 > limit {
                    lo = cross(i + 1, i);
                    break;
                }
            }
            let mut hi = 1.0;
            for i in at + 1..pts.len() {
                if pts[i].1 > limit {
                    hi = cross(i - 1, i);
                    break;
                }
            }
            Profile {
                param: a.name.clone(),
                values: (0..n)
                    .map(|k| a.value(k as Real / (n - 1) as Real))
                    .collect(),
                rms_mm: (0..n).map(|k| obj.rms_mm(errs[j * n + k])).collect(),
                rise,
                flat: rise < options.flat_threshold,
                interval: (a.value(lo), a.value(hi)),
            }
        })
        .collect()
}

fn error_map(obj: &Objective, u: &[Real], ix: usize, iy: usize, n: usize) -> ErrorMap {
    let n = n.max(2);
    let c = |k: usize| k as Real / (n - 1) as Real;
    let mut points = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let mut p = u.to_vec();
            p[ix] = c(i);
            p[iy] = c(j);
            points.push(p);
        }
    }
    let errs = obj.errors(&points);
    let (ax, ay) = (&obj.space.free[ix], &obj.space.free[iy]);
    ErrorMap {
        x: ax.name.clone(),
        y: ay.name.clone(),
        xs: (0..n).map(|i| ax.value(c(i))).collect(),
        ys: (0..n).map(|j| ay.value(c(j))).collect(),
        rms_mm: errs
            .chunks(n)
            .map(|row| row.iter().map(|&e| obj.rms_mm(e)).collect())
            .collect(),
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
    fn axes_map_the_unit_interval_onto_the_range() {
        let a = Axis {
            name: "kn".into(),
            unit: "N/m".into(),
            low: 1e4,
            high: 1e6,
            log: true,
        };
        assert!((a.value(0.5) - 1e5).abs() < 1e-6);
        assert!((a.coord(1e5) - 0.5).abs() < 1e-12);
        assert_eq!(a.value(2.0), 1e6);
        let b = Axis {
            log: false,
            low: 0.0,
            high: 2.0,
            ..a
        };
        assert_eq!(b.grid(3), vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(1e5, 3), "1e5");
        assert_eq!(sig(123456.0, 3), "1.23e5");
        assert_eq!(sig(0.5312, 3), "0.531");
        assert_eq!(sig(0.46, 3), "0.46");
        assert_eq!(sig(12.0, 3), "12");
    }

    #[test]
    fn halton_points_fill_the_cube() {
        let p: Vec<Vec<Real>> = (1..=64).map(|k| halton(k, 4)).collect();
        for j in 0..4 {
            let mean = p.iter().map(|x| x[j]).sum::<Real>() / 64.0;
            assert!((mean - 0.5).abs() < 0.05, "{mean}");
            assert!(p.iter().all(|x| (0.0..1.0).contains(&x[j])));
        }
    }
}
