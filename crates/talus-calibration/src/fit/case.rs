//! One impact as the calibration compares it: its fitted free flight, the frames compared
//! after contact, and the summed squared distance between its measured and simulated points.

use crate::flight::{fit_free_flight, FlightFit};
use crate::format::Impact;
use crate::model::LawChoice;
use crate::CalibrationError;
use talus_core::{Real, Vector};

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
