//! The joint error of several impacts at a point of the parameter space, each impact
//! simulated on its own thread, with the count of evaluations.

use super::{case_error, Case, Space};
use crate::model::LawChoice;
use std::sync::atomic::{AtomicUsize, Ordering};
use talus_core::Real;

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
