//! The free flight before contact: the initial state of an impact from the frames before the
//! block touches the support.
//!
//! 1. A rigid pose per frame (Kabsch) from the tracked points. The candidate free frames end at
//!    the first frame whose pose touches the support (gap <= 0) or, since a contact lasts about
//!    a millisecond and may fall between two frames, at the closest approach before a clear
//!    rebound (the gap grows again by more than 2 mm).
//! 2. A least-squares fit of the free-flight model to every tracked point of those frames:
//!    ballistic translation `x(t) = x0 + v0 (t - t0) + g (t - t0)^2 / 2` and torque-free rotation
//!    (Euler's equations with the block's principal inertia, angular momentum conserved), twelve
//!    unknowns (position, velocity, orientation, angular velocity at the reference time `t0`, the
//!    time of the last free frame), solved by Levenberg-Marquardt.
//! 3. The contact time: where the fitted flight first touches the support. The free frames are
//!    exactly those before it; if that changes the set, the fit is redone until it settles.

use crate::format::{Frame, Impact};
use crate::model::State;
use crate::rigid::{angular_momentum, fit_pose, torque_free_at};
use crate::CalibrationError;
use nalgebra::{DMatrix, DVector};
use talus_core::{Pose, Real, Rotation, Vector};

/// Frames of free flight needed at least: three poses fix a position, a velocity and their change.
pub const MIN_FREE_FRAMES: usize = 3;

/// Largest Runge-Kutta step (s) of the torque-free rotation.
const ROTATION_STEP: Real = 1e-4;

/// The fitted free flight of one impact.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightFit {
    /// Index (in the impact's frames) of the last free frame: the reference frame.
    pub reference_frame: usize,
    /// Its time (s): where the simulations start.
    pub reference_time: Real,
    /// The block's state at the reference time, from the fit.
    pub state: State,
    /// Time (s) at which the fitted flight first touches the support.
    pub contact_time: Real,
    /// Number of free frames the fit used (the first ones of the file, up to the reference).
    pub free_frames: usize,
    /// Root-mean-square distance (m) between the tracked points and the fitted flight.
    pub rms: Real,
}

/// The free-flight model: pose at time offset `tau` (s) from the reference state.
pub struct FreeFlight<'a> {
    /// Principal moments of inertia (kg m^2).
    pub inertia: &'a Vector,
    /// Gravity (m/s^2).
    pub gravity: &'a Vector,
}

impl FreeFlight<'_> {
    /// Poses at the time offsets `taus` (s) of a block in state `s` at offset 0.
    pub fn poses(&self, s: &State, taus: &[Real]) -> Vec<Pose> {
        let l = angular_momentum(&s.orientation, self.inertia, &s.angular_velocity);
        let rots = torque_free_at(&s.orientation, self.inertia, &l, taus, ROTATION_STEP);
        taus.iter()
            .zip(rots)
            .map(|(&t, r)| Pose {
                position: s.position + s.velocity * t + self.gravity * (0.5 * t * t),
                orientation: r,
            })
            .collect()
    }
}

/// A rebound this much (m) above the smallest gap seen so far shows that the contact happened,
/// even when no frame caught the block touching (contacts last about a millisecond).
const REBOUND: Real = 0.002;

/// Fits the free flight of `impact` and finds its contact time.
pub fn fit_free_flight(impact: &Impact) -> Result<FlightFit, CalibrationError> {
    let setup = &impact.setup;
    let frames = &impact.frames;
    let csv = &impact.csv_file;
    let poses: Vec<Option<(Rotation, Vector)>> =
        frames.iter().map(|f| frame_pose(impact, f)).collect();
    // The candidate free frames end at the first frame that touches, or at the closest approach
    // before a clear rebound.
    let mut end = None;
    let mut closest: Option<(Real, usize)> = None;
    for (k, p) in poses.iter().enumerate() {
        let Some((r, x)) = p else { continue };
        let gap = setup.gap(&Pose {
            position: *x,
            orientation: *r,
        });
        if gap <= 0.0 {
            if k == 0 {
                return Err(no_free_frame(impact, -gap));
            }
            end = Some(k);
            break;
        }
        match closest {
            Some((g, m)) if gap > g + REBOUND => {
                end = Some(m);
                break;
            }
            Some((g, _)) if gap >= g => {}
            _ => closest = Some((gap, k)),
        }
    }
    let flight = FreeFlight {
        inertia: &setup.inertia.principal,
        gravity: &setup.gravity,
    };
    let Some(end) = end else {
        let (g, k) = closest.unwrap_or((Real::NAN, 0));
        return Err(CalibrationError::at(
            csv,
            frames[k].line,
            format!(
                "the block never touches the support: its smallest gap is {:.2} mm, at {} s, and \
                 it does not rebound",
                g * 1e3,
                frames[k].time
            ),
        ));
    };
    if end == 0 {
        return Err(no_free_frame(impact, 0.0));
    }
    // Fit, then keep exactly the frames before the fitted contact time, until that settles.
    let mut count = end;
    for _ in 0..8 {
        let posed = (0..count).filter(|&k| poses[k].is_some()).count();
        if posed < MIN_FREE_FRAMES {
            return Err(CalibrationError::at(
                csv,
                frames[0].line,
                format!(
                    "only {posed} frame{} with at least 3 tracked points before the contact at \
                     about {} s (line {}): at least {MIN_FREE_FRAMES} are needed to fit the free \
                     flight",
                    if posed == 1 { "" } else { "s" },
                    frames[count].time,
                    frames[count].line
                ),
            ));
        }
        let last = count - 1;
        let (state, rms) = fit_flight(impact, &frames[..count], &poses[..count], &flight);
        let t_ref = frames[last].time;
        let span = frames.last().expect("frames").time - frames[0].time + 10.0 * impact.period;
        let from = frames[0].time - t_ref;
        let contact = first_contact(setup, &flight, &state, from, span, impact.period / 20.0)
            .ok_or_else(|| {
                CalibrationError::at(
                    csv,
                    frames[end].line,
                    format!(
                        "the free flight fitted to the frames up to line {} never reaches the \
                         support, although the block touches it or rebounds near {} s: the \
                         tracked points do not follow a free flight",
                        frames[last].line, frames[end].time
                    ),
                )
            })?;
        let contact_time = t_ref + contact;
        let free = frames.iter().take_while(|f| f.time < contact_time).count();
        if free == count {
            return Ok(FlightFit {
                reference_frame: last,
                reference_time: t_ref,
                state,
                contact_time,
                free_frames: count,
                rms,
            });
        }
        if free == 0 {
            return Err(no_free_frame(impact, 0.0));
        }
        if free == frames.len() {
            return Err(CalibrationError::at(
                csv,
                frames[end].line,
                format!(
                    "the free flight fitted to the frames before line {} touches the support only \
                     after the film ends, although the block touches it or rebounds near {} s: \
                     the tracked points do not follow a free flight",
                    frames[end].line, frames[end].time
                ),
            ));
        }
        count = free;
    }
    Err(CalibrationError::at(
        csv,
        frames[count].line,
        "the frames before contact do not settle: the free-flight fit and its contact time keep \
         changing each other",
    ))
}

fn no_free_frame(impact: &Impact, overlap: Real) -> CalibrationError {
    let f = &impact.frames[0];
    CalibrationError::at(
        &impact.csv_file,
        f.line,
        format!(
            "no frame before contact: the block already touches the support in the first frame \
             (t = {} s, overlap {:.2} mm); an impact needs at least {MIN_FREE_FRAMES} frames of \
             free flight before the contact",
            f.time,
            overlap * 1e3
        ),
    )
}

/// Time offset (s) from the state `s` at which its free flight first touches the support,
/// searched from offset `from` over `span` (s) in steps of `step`, then bisected to 1e-8 s.
/// `None` if it does not touch in that time, or touches already at `from`.
pub fn first_contact(
    setup: &crate::model::Setup,
    flight: &FreeFlight,
    s: &State,
    from: Real,
    span: Real,
    step: Real,
) -> Option<Real> {
    let n = (span / step).ceil() as usize;
    let taus: Vec<Real> = (0..=n).map(|k| from + k as Real * step).collect();
    let poses = flight.poses(s, &taus);
    let k = poses.iter().position(|p| setup.gap(p) <= 0.0)?;
    if k == 0 {
        return None;
    }
    let (mut lo, mut hi) = (taus[k - 1], taus[k]);
    while hi - lo > 1e-8 {
        let mid = 0.5 * (lo + hi);
        if setup.gap(&flight.poses(s, &[mid])[0]) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The rigid pose of the block in a frame from its tracked points, if at least three are seen.
fn frame_pose(impact: &Impact, f: &Frame) -> Option<(Rotation, Vector)> {
    let body: Vec<Vector> = f
        .points
        .iter()
        .map(|o| impact.setup.markers[o.marker])
        .collect();
    let seen: Vec<Vector> = f.points.iter().map(|o| o.position).collect();
    fit_pose(&body, &seen)
}

/// Least-squares free flight through the frames (the last one is the reference): the state at the
/// reference time and the RMS point distance (m).
fn fit_flight(
    impact: &Impact,
    frames: &[Frame],
    poses: &[Option<(Rotation, Vector)>],
    flight: &FreeFlight,
) -> (State, Real) {
    let t_ref = frames.last().expect("frames").time;
    let taus: Vec<Real> = frames.iter().map(|f| f.time - t_ref).collect();
    let g = flight.gravity;
    // Initial guess: ballistic line through the per-frame centres, orientation of the pose
    // nearest the reference, mean angular velocity between consecutive poses.
    let posed: Vec<(Real, Rotation, Vector)> = taus
        .iter()
        .zip(poses)
        .filter_map(|(&t, p)| p.map(|(r, x)| (t, r, x)))
        .collect();
    let n = posed.len() as Real;
    let mean_t = posed.iter().map(|p| p.0).sum::<Real>() / n;
    let reduced = |p: &(Real, Rotation, Vector)| p.2 - g * (0.5 * p.0 * p.0);
    let mean_x = posed.iter().map(reduced).sum::<Vector>() / n;
    let (mut sxx, mut sxy) = (0.0, Vector::zeros());
    for p in &posed {
        sxx += (p.0 - mean_t) * (p.0 - mean_t);
        sxy += (reduced(p) - mean_x) * (p.0 - mean_t);
    }
    let v0 = sxy / sxx;
    let x0 = mean_x - v0 * mean_t;
    let mut w0 = Vector::zeros();
    for w in posed.windows(2) {
        let d = w[1].1 * w[0].1.inverse();
        w0 += d.scaled_axis() / (w[1].0 - w[0].0);
    }
    w0 /= (posed.len() - 1) as Real;
    let r0 = posed.last().expect("three poses").1;
    let r0 = torque_free_at(
        &r0,
        flight.inertia,
        &angular_momentum(&r0, flight.inertia, &w0),
        &[-posed.last().expect("poses").0],
        ROTATION_STEP,
    )[0];
    let guess = State {
        position: x0,
        orientation: r0,
        velocity: v0,
        angular_velocity: w0,
    };
    let obs: Vec<(usize, Vector, Vector)> = frames
        .iter()
        .enumerate()
        .flat_map(|(k, f)| {
            f.points
                .iter()
                .map(move |o| (k, impact.setup.markers[o.marker], o.position))
        })
        .collect();
    let state_of = |x: &[Real]| State {
        position: guess.position + Vector::new(x[0], x[1], x[2]),
        velocity: guess.velocity + Vector::new(x[3], x[4], x[5]),
        orientation: Rotation::from_scaled_axis(Vector::new(x[6], x[7], x[8])) * guess.orientation,
        angular_velocity: guess.angular_velocity + Vector::new(x[9], x[10], x[11]),
    };
    let residuals = |x: &[Real]| -> DVector<Real> {
        let poses = flight.poses(&state_of(x), &taus);
        let mut r = DVector::zeros(3 * obs.len());
        for (i, (k, b, m)) in obs.iter().enumerate() {
            let p = poses[*k].position + poses[*k].orientation * b - m;
            r.fixed_rows_mut::<3>(3 * i).copy_from(&p);
        }
        r
    };
    // Finite-difference steps: 1 um, 1 um/s... scaled to the unknowns' sizes.
    let steps = [
        1e-7, 1e-7, 1e-7, 1e-6, 1e-6, 1e-6, 1e-7, 1e-7, 1e-7, 1e-5, 1e-5, 1e-5,
    ];
    let x = levenberg_marquardt(&residuals, vec![0.0; 12], &steps, 100);
    let r = residuals(&x);
    let rms = (r.norm_squared() / obs.len() as Real).sqrt();
    (state_of(&x), rms)
}

/// Levenberg-Marquardt on `residuals` from `x0`, central-difference Jacobian with `steps`;
/// stops after `max_iter` iterations or when the cost no longer decreases.
pub fn levenberg_marquardt(
    residuals: &dyn Fn(&[Real]) -> DVector<Real>,
    x0: Vec<Real>,
    steps: &[Real],
    max_iter: usize,
) -> Vec<Real> {
    let n = x0.len();
    let mut x = x0;
    let mut r = residuals(&x);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    for _ in 0..max_iter {
        let mut jac = DMatrix::zeros(r.len(), n);
        for j in 0..n {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[j] += steps[j];
            xm[j] -= steps[j];
            let d = (residuals(&xp) - residuals(&xm)) / (2.0 * steps[j]);
            jac.set_column(j, &d);
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for j in 0..n {
                a[(j, j)] += lambda * jtj[(j, j)].max(1e-30);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let xn: Vec<Real> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let rn = residuals(&xn);
            let cn = rn.norm_squared();
            if cn < cost {
                let rel = (cost - cn) / cost.max(Real::MIN_POSITIVE);
                x = xn;
                r = rn;
                cost = cn;
                lambda = (lambda / 10.0).max(1e-12);
                improved = rel > 1e-13;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{parse_impact_def, parse_trajectory, setup_from_def};
    use std::fmt::Write;
    use std::path::Path;

    /// Noise-free frames of a tumbling brick falling on the board, from the free-flight model
    /// itself: the fit must give the state back, and the contact time where the flight touches.
    #[test]
    fn free_flight_fit_recovers_the_state_and_the_contact_time() {
        let ron = "Impact(points: [(id: 1, vertex: 0), (id: 2, vertex: 3), (id: 3, vertex: 5), \
                   (id: 4, vertex: 6)], support: Board(), frame_rate: 1000.0)";
        let f = Path::new("t.ron");
        let def = parse_impact_def(ron, f).unwrap();
        let setup = setup_from_def(&def, f, ron).unwrap();
        let truth = State {
            position: Vector::new(0.0, 0.06, 0.0),
            orientation: Rotation::from_scaled_axis(Vector::new(0.3, 0.2, 0.5)),
            velocity: Vector::new(0.4, -1.2, 0.1),
            angular_velocity: Vector::new(3.0, 15.0, -6.0),
        };
        let flight = FreeFlight {
            inertia: &setup.inertia.principal,
            gravity: &setup.gravity,
        };
        let taus: Vec<Real> = (0..60).map(|k| k as Real * 1e-3).collect();
        let poses = flight.poses(&truth, &taus);
        // Frames while free; afterwards the brick is "stopped" on the board (any non-free data).
        let mut csv = String::from("time,point,x,y,z\n");
        let mut stop = None;
        for (t, p) in taus.iter().zip(&poses) {
            let p = if setup.gap(p) > 0.0 && stop.is_none() {
                *p
            } else {
                *stop.get_or_insert(*p)
            };
            for (id, x) in setup.marker_ids.iter().zip(setup.marker_positions(&p)) {
                writeln!(csv, "{t},{id},{},{},{}", x.x, x.y, x.z).unwrap();
            }
        }
        let frames = parse_trajectory(&csv, Path::new("t.csv"), &setup, 1000.0, f, ron).unwrap();
        let impact = Impact {
            name: "t".into(),
            ron_file: f.into(),
            csv_file: "t.csv".into(),
            def,
            setup: setup.clone(),
            period: 1e-3,
            frames,
        };
        let fit = fit_free_flight(&impact).unwrap();
        let t_c = first_contact(&setup, &flight, &truth, 0.0, 0.1, 1e-5).unwrap();
        assert!(
            (fit.contact_time - t_c).abs() < 1e-7,
            "{} {t_c}",
            fit.contact_time
        );
        assert_eq!(fit.free_frames, (t_c / 1e-3).ceil() as usize);
        let back = flight.poses(&truth, &[fit.reference_time])[0];
        assert!((fit.state.position - back.position).norm() < 1e-9);
        assert!(fit.state.orientation.angle_to(&back.orientation) < 1e-8);
        let v = truth.velocity + setup.gravity * fit.reference_time;
        assert!((fit.state.velocity - v).norm() < 1e-7);
        assert!(fit.rms < 1e-9, "{}", fit.rms);
    }
}
