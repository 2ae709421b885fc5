//! The search of the optimum in the unit cube: a quasi-random scan (Halton points) picks the
//! starts, Nelder-Mead (argmin) descends from them (value by value of a stratified parameter
//! first, when there is one), and a second Nelder-Mead with a smaller simplex polishes.

use super::{par_map, param_line, sig, Log, Objective, Options, StratifiedProfile};
use argmin::core::{CostFunction, Executor, State as _};
use argmin::solver::neldermead::NelderMead;
use talus_core::Real;

/// Squared distance between two points of the unit cube.
fn distance2(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// Largest number of Nelder-Mead iterations of the descent at one value of a stratified parameter.
const STRATUM_ITERATIONS: u64 = 80;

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

/// The optimum the search found.
pub(super) struct Found {
    /// Its coordinates in the unit cube.
    pub(super) u: Vec<Real>,
    /// Its joint error (m^2).
    pub(super) e: Real,
    /// The best error at each value of the stratified parameter, if there is one.
    pub(super) stratified: Option<StratifiedProfile>,
}

/// Searches the optimum of `obj` as `options` say, logging each stage.
pub(super) fn search(obj: &Objective, options: &Options, log: Log) -> Result<Found, String> {
    let space = obj.space;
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
            nelder_mead(obj, &at[best], Some(j), 0.15, coarse, 1e-4 * errs[best])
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
        nelder_mead(obj, p, None, size, options.max_iterations, tol)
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
    let (u2, e2) = nelder_mead(obj, &u1, None, 0.03, options.max_iterations, tol)?;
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
    Ok(Found {
        u,
        e,
        stratified: strata,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
