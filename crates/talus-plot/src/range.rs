//! Data ranges of axes and colour scales.

use std::io;

/// A range given by the caller, checked: finite, low end first.
pub(crate) fn given(r: Option<(f64, f64)>, name: &str) -> io::Result<Option<(f64, f64)>> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(invalid(format!(
            "{name} ({lo}, {hi}) must be finite with its low end first"
        ))),
        r => Ok(r),
    }
}

/// An `InvalidInput` error with message `msg`.
pub(crate) fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Smallest and largest of the finite `values`, if any.
pub(crate) fn span(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A range of positive length: (0, 1) for no data, a little around a single value.
pub(crate) fn widen(r: Option<(f64, f64)>) -> (f64, f64) {
    match r {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((v, _)) => {
            let d = if v == 0.0 { 0.5 } else { v.abs() * 0.1 };
            (v - d, v + d)
        }
    }
}

/// `r` grown by fractions of its length below and above.
pub(crate) fn pad(r: (f64, f64), below: f64, above: f64) -> (f64, f64) {
    let d = r.1 - r.0;
    (r.0 - below * d, r.1 + above * d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(
            span([3.0, f64::NAN, -1.0, 2.0].into_iter()),
            Some((-1.0, 3.0))
        );
        assert_eq!(span([f64::INFINITY].into_iter()), None);
        assert_eq!(widen(None), (0.0, 1.0));
        assert_eq!(widen(Some((0.0, 0.0))), (-0.5, 0.5));
        assert_eq!(widen(Some((10.0, 10.0))), (9.0, 11.0));
        assert_eq!(pad((0.0, 10.0), 0.1, 0.0), (-1.0, 10.0));
        assert!(given(Some((1.0, 0.0)), "x_range").is_err());
        assert!(given(Some((0.0, f64::NAN)), "x_range").is_err());
        assert_eq!(
            given(Some((0.0, 1.0)), "x_range").unwrap(),
            Some((0.0, 1.0))
        );
    }
}
