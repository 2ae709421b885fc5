//! The front observer (the paper's Figure 6b): the position of the mass front along the flow
//! axis X at every output time, and its velocity.
//!
//! Criterion (a linear-density threshold): the front is the largest brick-centre abscissa
//! `X_f` such that the window `[X_f - window, X_f]` holds the centres of at least `min_bricks`
//! free bodies (all Y and Z together). The front is thus where the number of bricks per metre
//! of X first reaches `min_bricks / window` coming from downstream (400 per m with the defaults,
//! 20 bricks in 0.05 m, against about 7000 per m on average in the paper's deposit): a few
//! bricks that bounced ahead of the mass do not move it, the leading edge of the dense mass
//! does. With fewer free bodies than `min_bricks` the threshold is all of them.
//!
//! Front velocity: `v = (X_f(t_k) - X_f(t_{k-1})) / (t_k - t_{k-1})` between consecutive samples
//! (m/s), NaN on the first row.
//!
//! Writes `front.csv` in the run folder at every output time, atomically:
//! `time_s,x_front_m,v_front_m_per_s`. A resumed run keeps the rows up to its checkpoint and
//! goes on from the exact last front (kept in the checkpoint, not read back from 6 decimals).

use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::{write_atomic, FileMark};
use talus_core::params::{Domain, ParamSpec};
use talus_core::{Inertia, Pose, Real, Simulation};

/// File name in the run folder.
pub const FILE: &str = "front.csv";
/// Header line of `front.csv`.
pub const HEADER: &str = "time_s,x_front_m,v_front_m_per_s";
/// Default window along X (m).
pub const DEFAULT_WINDOW: Real = 0.05;
/// Default number of brick centres the window must hold.
pub const DEFAULT_MIN_BRICKS: Real = 20.0;

/// One row of `front.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontSample {
    /// Simulated time (s).
    pub time: Real,
    /// Front position along X (m); NaN without free bodies.
    pub x: Real,
    /// Front velocity dX/dt since the previous sample (m/s); NaN on the first.
    pub v: Real,
}

/// The front position (m) of brick-centre abscissas `xs`: the largest `x` in `xs` such that
/// `[x - window, x]` holds at least `min(min_bricks, xs.len())` of them; `None` if `xs` is empty.
pub fn front_position(xs: &[Real], window: Real, min_bricks: usize) -> Option<Real> {
    let mut v: Vec<Real> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| b.total_cmp(a));
    let need = min_bricks.clamp(1, v.len());
    let mut end = 0; // first index past the window of v[i]
    for i in 0..v.len() {
        end = end.max(i);
        while end < v.len() && v[end] >= v[i] - window {
            end += 1;
        }
        if end - i >= need {
            return Some(v[i]);
        }
    }
    Some(v[v.len() - 1])
}

/// A row of `front.csv` as written, columns by name.
#[derive(serde::Deserialize)]
struct FrontRow {
    time_s: Real,
    x_front_m: Real,
    v_front_m_per_s: Real,
}

/// Parses the text of `front.csv`; `what` names it in errors. The front and its velocity are
/// NaN while not known, so NaN is a value here.
pub fn parse(text: &str, what: &str) -> Result<Vec<FrontSample>, String> {
    let expect = talus_csv::Expect {
        header: Some(HEADER),
        finite: false,
    };
    let table = talus_csv::parse::<FrontRow>(text, what, expect)?;
    Ok(table
        .rows
        .into_iter()
        .map(|r| FrontSample {
            time: r.time_s,
            x: r.x_front_m,
            v: r.v_front_m_per_s,
        })
        .collect())
}

/// Reads `front.csv` of a run folder.
pub fn read(run_dir: &Path) -> Result<Vec<FrontSample>, String> {
    let path = run_dir.join(FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&text, &path.display().to_string())
}

/// Tracks the mass front; writes `front.csv` at every sample.
pub struct FrontObserver {
    window: Real,
    min_bricks: usize,
    path: Option<PathBuf>,
    csv: String,
    last: Option<(Real, Real)>,
}

impl FrontObserver {
    /// A front observer with the window (m) and the brick count that define the front.
    pub fn new(window: Real, min_bricks: usize) -> Self {
        FrontObserver {
            window,
            min_bricks,
            path: None,
            csv: format!("{HEADER}\n"),
            last: None,
        }
    }

    fn row(&mut self, sim: &Simulation) -> FrontSample {
        let xs: Vec<Real> = sim
            .world()
            .query::<(&Pose, &Inertia)>()
            .iter()
            .map(|(p, _)| p.position.x)
            .collect();
        let t = sim.time();
        let x = front_position(&xs, self.window, self.min_bricks).unwrap_or(Real::NAN);
        let v = match self.last {
            Some((t0, x0)) if t > t0 => (x - x0) / (t - t0),
            _ => Real::NAN,
        };
        self.last = Some((t, x));
        let s = FrontSample { time: t, x, v };
        let _ = writeln!(self.csv, "{:.6},{:.6},{:.6}", s.time, s.x, s.v);
        s
    }

    fn flush(&self) -> std::io::Result<()> {
        match &self.path {
            Some(p) => write_atomic(p, self.csv.as_bytes()),
            None => Ok(()),
        }
    }
}

/// What a checkpoint keeps of the observer: how far `front.csv` had got and the last front
/// (time in s, position in m; `None` where no front was found).
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    csv: FileMark,
    last: Option<(Real, Option<Real>)>,
}

impl Observer for FrontObserver {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        let last = self
            .last
            .map(|(t, x)| (t, Some(x).filter(|x| x.is_finite())));
        let saved = Saved {
            csv: FileMark::of(&self.csv),
            last,
        };
        talus_core::serde_json::to_value(saved).ok()
    }

    fn resume(
        &mut self,
        _sim: &Simulation,
        out_dir: &Path,
        _run: &talus_core::snapshot::RunRecord,
        saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<bool> {
        let Some(saved) = talus_core::observer::read_saved::<Saved>(saved) else {
            return Ok(false);
        };
        let path = out_dir.join(FILE);
        let Some(csv) = saved.csv.prefix_of(&path) else {
            return Ok(false);
        };
        self.csv = csv;
        self.last = saved.last.map(|(t, x)| (t, x.unwrap_or(Real::NAN)));
        self.path = Some(path);
        self.flush()?;
        Ok(true)
    }

    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.path = Some(out_dir.join(FILE));
        self.row(sim);
        self.flush()
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        self.row(sim);
        self.flush()
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "front",
        origin: talus_core::origin!(),
        summary: "position of the mass front along X (largest brick-centre X whose trailing \
                  window holds `min_bricks` centres) and its velocity at every output time -> \
                  front.csv",
        params: &[
            ParamSpec {
                name: "window",
                unit: "m",
                meaning: "length along X of the window that must hold min_bricks brick centres",
                domain: Domain::POSITIVE,
                default: Some(DEFAULT_WINDOW),
            },
            ParamSpec {
                name: "min_bricks",
                unit: "1",
                meaning: "number of brick centres the window behind the front must hold",
                domain: Domain {
                    min: 1.0,
                    min_inclusive: true,
                    max: 1e9,
                    max_inclusive: true,
                },
                default: Some(DEFAULT_MIN_BRICKS),
            },
        ],
        build: |p| {
            let n = p.get("min_bricks");
            if n.fract() != 0.0 {
                return Err(format!("min_bricks must be a whole number, got {n}"));
            }
            Ok(Box::new(FrontObserver::new(p.get("window"), n as usize)))
        },
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bricks_ahead_of_the_dense_mass_do_not_move_the_front() {
        // A dense block of 100 centres evenly in [0, 0.5] (one per 5 mm), and three fliers.
        let mut xs: Vec<Real> = (0..100).map(|k| k as Real * 0.005).collect();
        xs.extend([0.8, 0.9, 1.3]);
        let f = front_position(&xs, 0.05, 10).unwrap();
        // The window [f - 0.05, f] holds 11 centres at f = 0.495 (0.445..0.495), 10 or fewer
        // beyond: the front is the dense block's last centre.
        assert!((f - 0.495).abs() < 1e-12, "front {f}");
        // A brick count above the population takes them all: the last one.
        let f = front_position(&xs[..5], 0.05, 10).unwrap();
        assert!((f - 0.02).abs() < 1e-12, "front {f}");
        assert_eq!(front_position(&[], 0.05, 10), None);
    }

    #[test]
    fn a_cluster_of_fliers_that_is_dense_enough_is_the_front() {
        let mut xs: Vec<Real> = (0..50).map(|k| k as Real * 0.01).collect();
        xs.extend((0..12).map(|k| 1.0 + k as Real * 0.001));
        let f = front_position(&xs, 0.05, 12).unwrap();
        assert!((f - 1.011).abs() < 1e-12, "front {f}");
    }

    #[test]
    fn front_csv_reads_back() {
        let text = format!("{HEADER}\n0.000000,-0.9,NaN\n0.010000,-0.89,1.0\n");
        let s = parse(&text, "t").unwrap();
        assert_eq!(s.len(), 2);
        assert!(s[0].v.is_nan());
        assert_eq!(s[1].v, 1.0);
    }
}
