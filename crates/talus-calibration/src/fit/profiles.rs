//! Around the optimum: the residual along each free parameter (the others held), which says
//! whether the data constrain it, and maps of the residual over pairs of parameters.

use super::{ErrorMap, Objective, Options, Profile};
use talus_core::Real;

/// The profile of each free parameter through the optimum `u` (joint error `e`, m^2), on
/// `options.profile_points` values of its range, with its rise and flatness interval.
pub(super) fn profiles(obj: &Objective, u: &[Real], e: Real, options: &Options) -> Vec<Profile> {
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

/// The map of the residual over free parameters `ix` and `iy` through the optimum `u`, on `n`
/// values of each range.
pub(super) fn error_map(obj: &Objective, u: &[Real], ix: usize, iy: usize, n: usize) -> ErrorMap {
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
