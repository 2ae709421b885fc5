//! The energy budget observer: one CSV row per output time with the potential energy, the kinetic
//! energy along x, y, z and in rotation, the elastic energy stored in the contacts, the cumulative
//! dissipation per material pair and mechanism, and the balance error (all in J).
//!
//! Writes `energy.csv` in the run folder, rewritten atomically at every sample so that the file
//! is complete whenever the run stops.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::write_atomic;
use talus_core::{EnergyBudget, Real, Simulation};

/// Accumulates the budget rows of a run.
#[derive(Debug, Default)]
pub struct EnergyObserver {
    path: Option<PathBuf>,
    csv: String,
    initial_total: Option<Real>,
    initial_potential: Real,
    /// The largest |balance error| seen, as a fraction of the initial potential energy
    /// measured from the lowest body position reached (the energy available to dissipate).
    worst: Real,
}

/// Column names of the CSV for a budget (the dissipation columns depend on the materials).
pub fn header(b: &EnergyBudget) -> String {
    let mut h = String::from(
        "time_s,potential_J,kinetic_x_J,kinetic_y_J,kinetic_z_J,kinetic_rotation_J,stored_elastic_J",
    );
    for d in &b.dissipation {
        let _ = write!(
            h,
            ",dissipated_normal_{0}_{1}_J,dissipated_friction_{0}_{1}_J",
            d.materials[0], d.materials[1]
        );
        // Only pairs whose model has a rolling part (older files keep their columns).
        if d.rolling.is_some() {
            let _ = write!(
                h,
                ",dissipated_rolling_{0}_{1}_J",
                d.materials[0], d.materials[1]
            );
        }
    }
    h.push_str(",dissipated_total_J,balance_error_J\n");
    h
}

impl EnergyObserver {
    fn row(&mut self, b: &EnergyBudget) {
        let total = b.total();
        let initial = *self.initial_total.get_or_insert(total);
        let _ = write!(
            self.csv,
            "{:.6},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            b.time,
            b.potential,
            b.kinetic[0],
            b.kinetic[1],
            b.kinetic[2],
            b.kinetic_rotation,
            b.stored_elastic
        );
        for d in &b.dissipation {
            let _ = write!(self.csv, ",{:.9e},{:.9e}", d.normal, d.friction);
            if let Some(r) = d.rolling {
                let _ = write!(self.csv, ",{r:.9e}");
            }
        }
        let _ = writeln!(self.csv, ",{:.9e},{:.9e}", b.dissipated(), total - initial);
        let _ = self.initial_potential;
        self.worst = self.worst.max((total - initial).abs());
    }

    /// Largest |total - initial total| seen so far (J).
    pub fn worst_balance_error(&self) -> Real {
        self.worst
    }
}

impl Observer for EnergyObserver {
    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        let b = sim.budget();
        self.csv = header(&b);
        self.initial_potential = b.potential;
        self.path = Some(out_dir.join("energy.csv"));
        self.row(&b);
        self.flush()
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        self.row(&sim.budget());
        self.flush()
    }

    fn resume(
        &mut self,
        sim: &Simulation,
        out_dir: &Path,
        run: &talus_core::snapshot::RunRecord,
        _saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<bool> {
        let path = out_dir.join("energy.csv");
        let Ok(text) = std::fs::read_to_string(&path) else {
            return Ok(false);
        };
        let b = sim.budget();
        let head = header(&b);
        if !text.starts_with(&head) {
            return Ok(false);
        }
        // Rows up to the checkpoint's time (written with 6 decimals); the row of that time must
        // be there, and the rows after it (the interrupted run's last ones) are dropped, as is
        // a torn last row (no end of line).
        let complete = &text[..text.rfind('\n').map_or(0, |k| k + 1)];
        let expect = talus_csv::Expect {
            header: None,
            finite: false,
        };
        let Ok(table) =
            talus_csv::parse::<ResumeRow>(complete, &path.display().to_string(), expect)
        else {
            return Ok(false);
        };
        let slack = (0.5 * sim.settings().dt).max(1e-6);
        let lines: Vec<&str> = complete.lines().collect();
        let (mut kept, mut last) = (head.clone(), None);
        for (row, &line) in table.rows.iter().zip(&table.lines) {
            if row.time_s > sim.time() + slack {
                break;
            }
            self.worst = self.worst.max(row.balance_error_J.abs());
            kept.push_str(lines[line as usize - 1]);
            kept.push('\n');
            last = Some(row.time_s);
        }
        if last.is_none_or(|t| (t - sim.time()).abs() > slack) {
            return Ok(false);
        }
        self.csv = kept;
        self.initial_total = Some(run.initial_total);
        self.initial_potential = run.initial_potential;
        self.path = Some(path);
        self.flush()?;
        Ok(true)
    }
}

impl EnergyObserver {
    fn flush(&self) -> std::io::Result<()> {
        match &self.path {
            Some(p) => write_atomic(p, self.csv.as_bytes()),
            None => Ok(()),
        }
    }
}

/// What a resume reads of a row of `energy.csv`: its time (s) and the balance error (J).
#[derive(serde::Deserialize)]
#[allow(non_snake_case)] // the fields are named as the columns, units included
struct ResumeRow {
    time_s: Real,
    balance_error_J: Real,
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "energy",
        origin: talus_core::origin!(),
        summary: "energy budget over time (potential, kinetic x/y/z/rotation, stored elastic, \
                  dissipation per mechanism and material pair, balance error) -> energy.csv",
        params: &[],
        build: |_| Ok(Box::new(EnergyObserver::default())),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
