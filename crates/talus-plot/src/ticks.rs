//! Tick positions at round numbers, and their labels.

/// A step of the form {1, 2, 2.5, 5} × 10^k at least `raw`, as (step, mantissa, exponent k).
fn nice_step(raw: f64) -> (f64, f64, i32) {
    let e = raw.log10().floor() as i32;
    let base = 10f64.powi(e);
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * base >= raw * (1.0 - 1e-9) {
            if m == 10.0 {
                return (base * 10.0, 1.0, e + 1);
            }
            return (m * base, m, e);
        }
    }
    (base * 10.0, 1.0, e + 1)
}

/// Ticks at round numbers inside [`lo`, `hi`], at most `max_count` of them (at least two when
/// the range allows), with their labels.
pub(crate) fn linear(lo: f64, hi: f64, max_count: usize) -> Vec<(f64, String)> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let max_count = max_count.max(2);
    let mut raw = (hi - lo) / max_count as f64;
    loop {
        let (step, m, e) = nice_step(raw);
        let first = (lo / step - 1e-9).ceil();
        let last = (hi / step + 1e-9).floor();
        let count = (last - first + 1.0).max(0.0) as usize;
        if count <= max_count {
            let values: Vec<f64> = (0..count)
                .map(|i| {
                    let v = (first + i as f64) * step;
                    if v.abs() < step * 1e-9 {
                        0.0
                    } else {
                        v
                    }
                })
                .collect();
            let labels = labels(&values, m, e);
            return values.into_iter().zip(labels).collect();
        }
        raw = step * 1.0001;
    }
}

/// Labels for ticks `step = m × 10^e` apart: fixed notation with just enough decimals, or
/// mantissa-and-exponent notation for very large or very small numbers.
fn labels(values: &[f64], m: f64, e: i32) -> Vec<String> {
    let max_abs = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let extra = usize::from(m == 2.5);
    if max_abs >= 1e6 || (max_abs > 0.0 && max_abs < 1e-3) {
        // Each label with its own exponent and the digits down to the step's, less trailing zeros.
        values
            .iter()
            .map(|&v| {
                if v == 0.0 {
                    return "0".to_string();
                }
                let own = format!("{v:e}");
                let ev: i32 = own
                    .split_once('e')
                    .and_then(|(_, x)| x.parse().ok())
                    .unwrap_or(0);
                let digits = (ev - e).max(0) as usize + extra;
                let s = format!("{v:.digits$e}");
                let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
                let mant = if mant.contains('.') {
                    mant.trim_end_matches('0').trim_end_matches('.')
                } else {
                    mant
                };
                minus(format!("{mant}e{exp}"))
            })
            .collect()
    } else {
        let decimals = (-e).max(0) as usize + extra;
        values
            .iter()
            .map(|&v| minus(format!("{v:.decimals$}")))
            .collect()
    }
}

/// A typographic minus sign instead of the hyphen.
fn minus(s: String) -> String {
    s.replace('-', "\u{2212}")
}

/// A short label for a single number: up to four significant digits, trailing zeros dropped.
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    let s = if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.trim_end_matches('0').trim_end_matches('.')
        } else {
            mant
        };
        format!("{mant}e{exp}")
    };
    minus(s)
}

/// Ticks for a logarithmic scale over [`lo`, `hi`] (both positive): powers of ten, every few
/// decades when there are many; with 2 and 5 times them over short ranges; round numbers of a
/// linear scale over very short ones.
pub(crate) fn log(lo: f64, hi: f64, max_count: usize) -> Vec<(f64, String)> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let max_count = max_count.max(2);
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let d0 = lo.log10().floor() as i32;
    let d1 = hi.log10().ceil() as i32;
    let decades: Vec<i32> = (d0..=d1).filter(|&d| inside(10f64.powi(d))).collect();
    if decades.len() >= 3 {
        let stride = decades.len().div_ceil(max_count);
        return decades
            .iter()
            .filter(|&&d| d.rem_euclid(stride as i32) == 0)
            .map(|&d| {
                let v = 10f64.powi(d);
                (v, short(v))
            })
            .collect();
    }
    let mut ticks: Vec<f64> = Vec::new();
    for d in d0..=d1 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(d);
            if inside(v) {
                ticks.push(v);
            }
        }
    }
    if ticks.len() >= 2 && ticks.len() <= max_count {
        return ticks.into_iter().map(|v| (v, short(v))).collect();
    }
    linear(lo, hi, max_count.min(6))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(t: &[(f64, String)]) -> Vec<f64> {
        t.iter().map(|p| p.0).collect()
    }

    fn names(t: &[(f64, String)]) -> Vec<&str> {
        t.iter().map(|p| p.1.as_str()).collect()
    }

    #[test]
    fn round_ticks() {
        let t = linear(0.0, 10.0, 6);
        assert_eq!(values(&t), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(names(&t), vec!["0", "2", "4", "6", "8", "10"]);
        let t = linear(-0.013, 0.047, 7);
        assert_eq!(
            names(&t),
            vec!["\u{2212}0.01", "0.00", "0.01", "0.02", "0.03", "0.04"]
        );
        let t = linear(0.0, 1.0, 5);
        assert_eq!(names(&t), vec!["0.00", "0.25", "0.50", "0.75", "1.00"]);
    }

    #[test]
    fn big_and_small_numbers_use_exponents() {
        let t = linear(0.0, 3.0e6, 4);
        assert_eq!(names(&t), vec!["0", "1e6", "2e6", "3e6"]);
        let t = linear(2.0e7, 1.0e8, 5);
        assert_eq!(names(&t), vec!["2e7", "4e7", "6e7", "8e7", "1e8"]);
        let t = linear(1.0e6, 1.5e6, 6);
        assert_eq!(
            names(&t),
            vec!["1e6", "1.1e6", "1.2e6", "1.3e6", "1.4e6", "1.5e6"]
        );
        let t = linear(0.0, 1.2e5, 7);
        assert_eq!(
            names(&t),
            vec!["0", "20000", "40000", "60000", "80000", "100000", "120000"]
        );
        let t = linear(1.0e-5, 4.0e-5, 4);
        assert_eq!(
            names(&t),
            vec!["1e\u{2212}5", "2e\u{2212}5", "3e\u{2212}5", "4e\u{2212}5"]
        );
    }

    #[test]
    fn tick_count_is_bounded() {
        for (lo, hi) in [(0.0, 1.0), (-3.7, 12.1), (1e-9, 1e-8), (100.0, 100.001)] {
            for n in 2..12 {
                let t = linear(lo, hi, n);
                assert!(t.len() <= n && t.len() >= 2, "{lo} {hi} {n}: {t:?}");
                assert!(t.iter().all(|p| p.0 >= lo - 1e-12 && p.0 <= hi + 1e-12));
            }
        }
    }

    #[test]
    fn log_ticks() {
        let t = log(1e-4, 10.0, 8);
        assert_eq!(
            names(&t),
            vec!["1e\u{2212}4", "0.001", "0.01", "0.1", "1", "10"]
        );
        let t = log(1e-8, 1e8, 6);
        assert!(t.len() <= 6 && t.len() >= 3, "{t:?}");
        let t = log(0.3, 4.0, 8);
        assert_eq!(names(&t), vec!["0.5", "1", "2"]);
        let t = log(1.1, 1.6, 8);
        assert!(t.len() >= 2);
    }

    #[test]
    fn short_labels() {
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(1234.5678), "1235");
        assert_eq!(short(0.012346), "0.01235");
        assert_eq!(short(2.0e-7), "2e\u{2212}7");
        assert_eq!(short(-3.5e9), "\u{2212}3.5e9");
    }
}
