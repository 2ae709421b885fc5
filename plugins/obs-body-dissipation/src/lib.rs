//! Energy the contacts dissipated, per body and by mechanism, cumulated from the start of the run:
//! `body-dissipation.csv`, `time_s,body,normal_J,friction_J`, one row per body (its `BodyId`)
//! that has dissipated, every `interval` s of simulated time and at the end (energies in J,
//! written to the last bit). Rule: each step's dissipation of a sub-contact goes half to each of
//! its bodies, all of it to the free body when the other is a support; summed over the bodies
//! it is the ledger's total, the energy left in the contacts of a removed support included.
use std::{fmt::Write, path::Path, path::PathBuf};
use talus_core::observer::{Observer, ObserverPlugin, StepView};
use talus_core::output::{write_atomic, FileMark};
use talus_core::{params::*, Real, Simulation};

/// The observer: `[normal, friction]` dissipation (J) of each body, indexed by its `BodyId`.
#[derive(Default)]
pub struct BodyDissipation {
    interval: Real,
    next: Real,
    per_body: Vec<[Real; 2]>,
    csv: String,
    path: PathBuf,
    written_at: Option<Real>,
}

/// What a checkpoint keeps of the observer: how far the file had got, the next writing time
/// (s), the last one, and every body's energies so far (J).
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    csv: FileMark,
    next: Real,
    written_at: Option<Real>,
    per_body: Vec<[Real; 2]>,
}

impl Observer for BodyDissipation {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        let saved = Saved {
            csv: FileMark::of(&self.csv),
            next: self.next,
            written_at: self.written_at,
            per_body: self.per_body.clone(),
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
        let path = out_dir.join("body-dissipation.csv");
        let Some(csv) = saved.csv.prefix_of(&path) else {
            return Ok(false);
        };
        (self.csv, self.next, self.written_at) = (csv, saved.next, saved.written_at);
        self.per_body = saved.per_body;
        self.path = path;
        write_atomic(&self.path, self.csv.as_bytes())?;
        Ok(true)
    }

    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        (self.path, self.next) = (
            out_dir.join("body-dissipation.csv"),
            sim.time() + self.interval,
        );
        self.csv = "time_s,body,normal_J,friction_J\n".into();
        write_atomic(&self.path, self.csv.as_bytes())
    }
    fn every_step(&self) -> bool {
        true
    }
    fn after_step(&mut self, view: &StepView<'_>) {
        for c in view.sub_contacts() {
            let shares = match (c.support_i, c.support_j) {
                (false, true) => [1.0, 0.0],
                (true, false) => [0.0, 1.0],
                _ => [0.5, 0.5],
            };
            for (id, share) in [c.body_i, c.body_j].into_iter().zip(shares) {
                let k = id.0 as usize;
                if k >= self.per_body.len() {
                    self.per_body.resize(k + 1, [0.0; 2]);
                }
                self.per_body[k][0] += share * c.dissipated_normal;
                self.per_body[k][1] += share * c.dissipated_friction;
            }
        }
    }
    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        if sim.time() < self.next - 0.5 * sim.settings().dt {
            return Ok(());
        }
        self.next += self.interval;
        self.finish(sim)
    }
    fn finish(&mut self, sim: &Simulation) -> std::io::Result<()> {
        if self.written_at.replace(sim.time()) == Some(sim.time()) {
            return Ok(()); // the last sample was at the end
        }
        for (id, e) in self
            .per_body
            .iter()
            .enumerate()
            .filter(|(_, e)| **e != [0.0; 2])
        {
            let _ = writeln!(self.csv, "{:.6},{id},{:e},{:e}", sim.time(), e[0], e[1]);
        }
        write_atomic(&self.path, self.csv.as_bytes())
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "body-dissipation",
        origin: talus_core::origin!(),
        summary: "energy dissipated per body by mechanism, half to each body of a contact, all to \
                  the free body against a support -> body-dissipation.csv",
        params: &[ParamSpec {
            name: "interval",
            unit: "s",
            meaning: "simulated time between two sets of rows",
            domain: Domain::POSITIVE,
            default: Some(0.1),
        }],
        build: |p| {
            let interval = p.get("interval");
            Ok(Box::new(BodyDissipation { interval, ..Default::default() }))
        },
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
