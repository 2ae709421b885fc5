//! The dissipation-by-slice observer (the paper's Figure 9): the energy dissipated at the
//! contact points, cumulated from the start of the run, in slices of width `width` along the
//! flow axis X, by kind:
//!
//! - `brick_support_friction`: Coulomb sliding at sub-contacts between a free body and a support;
//! - `brick_brick_friction`: Coulomb sliding at sub-contacts between two free bodies;
//! - `brick_brick_normal`: normal damping (the unloading branch of the law) between free bodies;
//! - `brick_support_normal`: normal damping between a free body and a support.
//!
//! Each step's dissipation of a sub-contact is booked in the slice holding its contact point's
//! X (world frame, m). The slices cover `[x_min, x_max)`; what happens below `x_min` or at and
//! above `x_max` is booked in two extra rows, so that the rows sum to everything the sub-contacts
//! dissipated, which is the ledger's total: the elastic energy still stored in the contacts of a
//! support when it is removed, which the ledger books as dissipated at that instant, comes in
//! the next step's views as sub-contacts that end, at their last point.
//!
//! Writes `slices.csv` in the run folder at every output time, atomically:
//! `x_min_m,x_max_m,brick_support_friction_J,brick_brick_friction_J,brick_brick_normal_J,
//! brick_support_normal_J`; the first row is `-inf,<x_min>,...`, the last `<x_max>,inf,...`.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin, StepView};
use talus_core::output::write_atomic;
use talus_core::params::{Domain, ParamSpec};
use talus_core::{Real, Simulation};

/// File name in the run folder.
pub const FILE: &str = "slices.csv";
/// The four kinds of dissipation, in column order.
pub const KINDS: [&str; 4] = [
    "brick_support_friction",
    "brick_brick_friction",
    "brick_brick_normal",
    "brick_support_normal",
];
/// Header line of `slices.csv`.
pub const HEADER: &str = "x_min_m,x_max_m,brick_support_friction_J,brick_brick_friction_J,\
                          brick_brick_normal_J,brick_support_normal_J";

/// Default slice width (m): the paper's 0.1 m.
pub const DEFAULT_WIDTH: Real = 0.1;
/// Default lower end of the slices (m): behind the box's rear edge at X = -1.424 m.
pub const DEFAULT_X_MIN: Real = -1.6;
/// Default upper end of the slices (m): beyond the deposit's tip near X = 0.84 m.
pub const DEFAULT_X_MAX: Real = 1.2;

/// Any finite real number.
const FINITE: Domain = Domain {
    min: Real::NEG_INFINITY,
    min_inclusive: false,
    max: Real::INFINITY,
    max_inclusive: false,
};

/// One row of the table: a range of X (m) and the energy (J) of each kind, in [`KINDS`] order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// Lower end of the slice (m); `-inf` for the row below the slices.
    pub x_min: Real,
    /// Upper end of the slice (m); `+inf` for the row above them.
    pub x_max: Real,
    /// Energy dissipated (J) by kind, in [`KINDS`] order.
    pub energy: [Real; 4],
}

/// Cumulated dissipation by slice and kind.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceTable {
    x_min: Real,
    x_max: Real,
    width: Real,
    bins: Vec<[Real; 4]>,
    below: [Real; 4],
    above: [Real; 4],
}

impl SliceTable {
    /// Slices of `width` (m) covering `[x_min, x_max)` (the last one narrower if the range is
    /// not a whole number of widths).
    pub fn new(x_min: Real, x_max: Real, width: Real) -> Result<Self, String> {
        if !(x_max > x_min) {
            return Err(format!("x_max ({x_max} m) must exceed x_min ({x_min} m)"));
        }
        if !(width > 0.0) {
            return Err(format!("width must be > 0 m, got {width}"));
        }
        let n = ((x_max - x_min) / width - 1e-9).ceil().max(1.0);
        if n > 1e6 {
            return Err(format!("{n} slices are too many: widen them"));
        }
        Ok(SliceTable {
            x_min,
            x_max,
            width,
            bins: vec![[0.0; 4]; n as usize],
            below: [0.0; 4],
            above: [0.0; 4],
        })
    }

    /// Kind index (in [`KINDS`]) of friction or normal dissipation at a contact with or without
    /// a support.
    pub fn kind(with_support: bool, friction: bool) -> usize {
        match (with_support, friction) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => 3,
        }
    }

    /// Books energy dissipated at a contact point of abscissa `x` (m): `normal` and `friction`
    /// (J).
    pub fn add(&mut self, x: Real, with_support: bool, normal: Real, friction: Real) {
        let row = if x < self.x_min {
            &mut self.below
        } else if x >= self.x_max || x.is_nan() {
            &mut self.above
        } else {
            let k = (((x - self.x_min) / self.width) as usize).min(self.bins.len() - 1);
            &mut self.bins[k]
        };
        row[Self::kind(with_support, false)] += normal;
        row[Self::kind(with_support, true)] += friction;
    }

    /// The same slices, empty.
    pub fn emptied(&self) -> Self {
        let mut t = self.clone();
        t.bins.iter_mut().for_each(|b| *b = [0.0; 4]);
        (t.below, t.above) = ([0.0; 4], [0.0; 4]);
        t
    }

    /// Adds what `other` (the same slices) holds.
    pub fn merge(&mut self, other: &SliceTable) {
        let add = |a: &mut [Real; 4], b: &[Real; 4]| a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            add(a, b);
        }
        add(&mut self.below, &other.below);
        add(&mut self.above, &other.above);
    }

    /// All rows: below the slices, each slice, above the slices.
    pub fn rows(&self) -> Vec<Slice> {
        let mut v = vec![Slice {
            x_min: Real::NEG_INFINITY,
            x_max: self.x_min,
            energy: self.below,
        }];
        // Slice edges rounded to the nanometre, so that -1.6 + 16 x 0.1 reads 0.
        let edge = |k: usize| {
            let x = ((self.x_min + k as Real * self.width) * 1e9).round() / 1e9;
            x.min(self.x_max) + 0.0
        };
        for (k, e) in self.bins.iter().enumerate() {
            v.push(Slice {
                x_min: edge(k),
                x_max: edge(k + 1),
                energy: *e,
            });
        }
        v.push(Slice {
            x_min: self.x_max,
            x_max: Real::INFINITY,
            energy: self.above,
        });
        v
    }

    /// Total energy (J) of each kind over all rows.
    pub fn totals(&self) -> [Real; 4] {
        totals(&self.rows())
    }

    /// The text of `slices.csv`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(HEADER);
        s.push('\n');
        for r in self.rows() {
            let _ = writeln!(
                s,
                "{},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                r.x_min, r.x_max, r.energy[0], r.energy[1], r.energy[2], r.energy[3]
            );
        }
        s
    }
}

/// Total energy (J) of each kind over `rows`.
pub fn totals(rows: &[Slice]) -> [Real; 4] {
    let mut t = [0.0; 4];
    for r in rows {
        for k in 0..4 {
            t[k] += r.energy[k];
        }
    }
    t
}

/// A row of `slices.csv` as written, columns by name.
#[derive(serde::Deserialize)]
#[allow(non_snake_case)] // the fields are named as the columns, units included
struct SliceRow {
    x_min_m: Real,
    x_max_m: Real,
    brick_support_friction_J: Real,
    brick_brick_friction_J: Real,
    brick_brick_normal_J: Real,
    brick_support_normal_J: Real,
}

/// Parses the text of `slices.csv`; `what` names it in errors. The end slices reach to
/// infinity, so infinities are values here.
pub fn parse(text: &str, what: &str) -> Result<Vec<Slice>, String> {
    let expect = talus_csv::Expect {
        header: Some(HEADER),
        finite: false,
    };
    let table = talus_csv::parse::<SliceRow>(text, what, expect)?;
    Ok(table
        .rows
        .into_iter()
        .map(|r| Slice {
            x_min: r.x_min_m,
            x_max: r.x_max_m,
            energy: [
                r.brick_support_friction_J,
                r.brick_brick_friction_J,
                r.brick_brick_normal_J,
                r.brick_support_normal_J,
            ],
        })
        .collect())
}

/// Reads `slices.csv` of a run folder.
pub fn read(run_dir: &Path) -> Result<Vec<Slice>, String> {
    let path = run_dir.join(FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&text, &path.display().to_string())
}

/// Books every step's dissipation by slice; writes `slices.csv` at every sample.
pub struct SlicesObserver {
    table: SliceTable,
    path: Option<PathBuf>,
}

impl SlicesObserver {
    /// An observer with slices of `width` (m) over `[x_min, x_max)`.
    pub fn new(x_min: Real, x_max: Real, width: Real) -> Result<Self, String> {
        Ok(SlicesObserver {
            table: SliceTable::new(x_min, x_max, width)?,
            path: None,
        })
    }

    /// The table so far.
    pub fn table(&self) -> &SliceTable {
        &self.table
    }

    fn flush(&self) -> std::io::Result<()> {
        match &self.path {
            Some(p) => write_atomic(p, self.table.to_csv().as_bytes()),
            None => Ok(()),
        }
    }
}

/// What a checkpoint keeps of the observer: the energies booked so far (J), by slice and kind,
/// and below and above the slices.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    bins: Vec<[Real; 4]>,
    below: [Real; 4],
    above: [Real; 4],
}

impl Observer for SlicesObserver {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        let t = &self.table;
        let saved = Saved {
            bins: t.bins.clone(),
            below: t.below,
            above: t.above,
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
        // The table is rewritten whole at every sample: the saved energies are all it needs.
        let Some(saved) = talus_core::observer::read_saved::<Saved>(saved) else {
            return Ok(false);
        };
        if saved.bins.len() != self.table.bins.len() {
            return Ok(false); // other slices than the scenario's
        }
        (self.table.bins, self.table.below, self.table.above) =
            (saved.bins, saved.below, saved.above);
        self.path = Some(out_dir.join(FILE));
        self.flush()?;
        Ok(true)
    }

    fn start(&mut self, _sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.path = Some(out_dir.join(FILE));
        self.flush()
    }

    fn every_step(&self) -> bool {
        true
    }

    fn after_step(&mut self, view: &StepView<'_>) {
        // Every sub-contact at every step: in parallel, one partial table per block of the
        // solver's order, added in that order (the same sums whatever the number of threads).
        let empty = self.table.emptied();
        let parts = view.fold_sub_contacts(
            || empty.clone(),
            |t, c| {
                if c.dissipated_normal != 0.0 || c.dissipated_friction != 0.0 {
                    t.add(
                        c.point.x,
                        c.with_support(),
                        c.dissipated_normal,
                        c.dissipated_friction,
                    );
                }
            },
        );
        for part in &parts {
            self.table.merge(part);
        }
    }

    fn sample(&mut self, _sim: &Simulation) -> std::io::Result<()> {
        self.flush()
    }

    fn finish(&mut self, _sim: &Simulation) -> std::io::Result<()> {
        self.flush()
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "slices",
        origin: talus_core::origin!(),
        summary: "energy dissipated by brick-support / brick-brick friction and normal damping, \
                  cumulated in slices along X by contact point (the paper's Figure 9) -> \
                  slices.csv",
        params: &[
            ParamSpec {
                name: "width",
                unit: "m",
                meaning: "width of a slice along X",
                domain: Domain::POSITIVE,
                default: Some(DEFAULT_WIDTH),
            },
            ParamSpec {
                name: "x_min",
                unit: "m",
                meaning: "lower end of the slices along X",
                domain: FINITE,
                default: Some(DEFAULT_X_MIN),
            },
            ParamSpec {
                name: "x_max",
                unit: "m",
                meaning: "upper end of the slices along X",
                domain: FINITE,
                default: Some(DEFAULT_X_MAX),
            },
        ],
        build: |p| Ok(Box::new(SlicesObserver::new(p.get("x_min"), p.get("x_max"), p.get("width"))?)),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_lands_in_the_slice_of_its_point_and_kind() {
        let mut t = SliceTable::new(-1.6, 1.2, 0.1).unwrap();
        assert_eq!(t.rows().len(), 28 + 2);
        t.add(-1.55, true, 1.0, 2.0); // first slice, brick-support
        t.add(0.05, false, 3.0, 4.0); // slice [0, 0.1), brick-brick
        t.add(-2.0, true, 0.5, 0.0); // below
        t.add(1.2, false, 0.0, 0.25); // at x_max: above
        let rows = t.rows();
        assert_eq!(rows[1].energy, [2.0, 0.0, 0.0, 1.0]);
        let s = rows.iter().find(|r| r.x_min == 0.0).unwrap();
        assert_eq!(s.x_max, 0.1);
        assert!(t.to_csv().contains("\n0,0.1,"), "edges read as written");
        assert_eq!(s.energy, [0.0, 4.0, 3.0, 0.0]);
        assert_eq!(rows[0].energy, [0.0, 0.0, 0.0, 0.5]);
        assert_eq!(rows.last().unwrap().energy, [0.0, 0.25, 0.0, 0.0]);
        assert_eq!(t.totals(), [2.0, 4.25, 3.0, 1.5]);
    }

    #[test]
    fn partial_tables_merged_hold_what_one_table_holds() {
        // The observer books each block of sub-contacts in its own table, then adds them up.
        let mut whole = SliceTable::new(-1.0, 1.0, 0.25).unwrap();
        let mut parts = [whole.emptied(), whole.emptied()];
        let points = [
            (-1.5, true),
            (-0.9, false),
            (0.1, true),
            (0.3, false),
            (2.0, true),
        ];
        for (k, &(x, support)) in points.iter().enumerate() {
            let (normal, friction) = (0.5 * k as Real, 0.25 + k as Real);
            whole.add(x, support, normal, friction);
            parts[k % 2].add(x, support, normal, friction);
        }
        let mut merged = whole.emptied();
        assert_eq!(merged.totals(), [0.0; 4], "emptied");
        for p in &parts {
            merged.merge(p);
        }
        // Sums of quarter multiples: exact in any order.
        assert_eq!(merged, whole);
    }

    #[test]
    fn the_csv_reads_back_with_its_open_ends() {
        let mut t = SliceTable::new(-0.25, 0.2, 0.1).unwrap();
        assert_eq!(t.rows().len(), 5 + 2, "last slice narrower");
        t.add(0.15, true, 1e-3, 2.5e-2);
        let back = parse(&t.to_csv(), "test").unwrap();
        assert_eq!(back.len(), 7);
        assert_eq!(back[0].x_min, Real::NEG_INFINITY);
        assert_eq!(back[6].x_max, Real::INFINITY);
        assert!((back[5].x_max - 0.2).abs() < 1e-12);
        assert!((back[5].energy[0] - 2.5e-2).abs() < 1e-12);
        assert!((back[5].energy[3] - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn an_empty_range_is_refused() {
        assert!(SliceTable::new(1.0, 1.0, 0.1).is_err());
        assert!(SliceTable::new(0.0, 1.0, 0.0).is_err());
    }
}
