//! The energy budget observer: one CSV row per output time with the potential energy, the kinetic
//! energy along x, y, z and in rotation, the elastic energy stored in the contacts, the cumulative
//! dissipation per material pair and mechanism, and the balance error (all in J).
//!
//! Writes `energy.csv` in the run folder, rewritten atomically at every sample so that the file
//! is complete whenever the run stops.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::output::{write_atomic, FileMark};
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

    fn save(&self) -> Option<talus_core::serde_json::Value> {
        talus_core::serde_json::to_value((FileMark::of(&self.csv), self.worst)).ok()
    }

    fn resume(
        &mut self,
        _sim: &Simulation,
        out_dir: &Path,
        run: &talus_core::snapshot::RunRecord,
        saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<bool> {
        // The rows up to the checkpoint, exactly (a file of another run is refused), and the
        // largest balance error until then.
        let Some((mark, worst)) = talus_core::observer::read_saved::<(FileMark, Real)>(saved)
        else {
            return Ok(false);
        };
        let path = out_dir.join("energy.csv");
        let Some(csv) = mark.prefix_of(&path) else {
            return Ok(false);
        };
        (self.csv, self.worst) = (csv, worst);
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
