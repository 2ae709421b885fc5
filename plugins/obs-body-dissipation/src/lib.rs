//! Energy the contacts dissipated, per body and by mechanism (J), cumulated from the start of the
//! run and written to `body-dissipation.csv` (`time_s,body,normal_J,friction_J`: one row per body
//! that has dissipated, by [`BodyId`]) every `interval` s of simulated time and at the end.
//! Each step's dissipation of a sub-contact goes half to each of its bodies, or all of it to
//! the free body when the other is a support: summed over the bodies, it is the ledger's total.
use std::{fmt::Write, path::Path};
use talus_core::observer::{Observer, ObserverPlugin, StepView};
use talus_core::{output::write_atomic, params::*, BodyId, Real, Simulation};

/// The observer: `[normal, friction]` dissipation (J) of each body, indexed by its id.
pub struct BodyDissipation {
    interval: Real,
    next: Real,
    per_body: Vec<[Real; 2]>,
    csv: String,
    path: std::path::PathBuf,
}

impl BodyDissipation {
    /// `[normal, friction]` energy (J) dissipated so far at the contacts of body `id`.
    pub fn of(&self, id: BodyId) -> [Real; 2] {
        self.per_body.get(id.0 as usize).copied().unwrap_or_default()
    }
    fn credit(&mut self, id: BodyId, share: Real, joules: [Real; 2]) {
        let k = id.0 as usize;
        if k >= self.per_body.len() {
            self.per_body.resize(k + 1, [0.0; 2]);
        }
        self.per_body[k][0] += share * joules[0];
        self.per_body[k][1] += share * joules[1];
    }
    fn write_rows(&mut self, time: Real) -> std::io::Result<()> {
        for (id, e) in self.per_body.iter().enumerate().filter(|(_, e)| **e != [0.0; 2]) {
            let _ = writeln!(self.csv, "{time:.6},{id},{:.9e},{:.9e}", e[0], e[1]);
        }
        write_atomic(&self.path, self.csv.as_bytes())
    }
}

impl Observer for BodyDissipation {
    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        (self.path, self.next) = (out_dir.join("body-dissipation.csv"), sim.time() + self.interval);
        write_atomic(&self.path, self.csv.as_bytes())
    }
    fn every_step(&self) -> bool {
        true
    }
    fn after_step(&mut self, view: &StepView<'_>) {
        for c in view.sub_contacts() {
            let joules = [c.dissipated_normal, c.dissipated_friction];
            let (to_i, to_j) = match (c.support_i, c.support_j) {
                (false, true) => (1.0, 0.0),
                (true, false) => (0.0, 1.0),
                _ => (0.5, 0.5),
            };
            self.credit(c.body_i, to_i, joules);
            self.credit(c.body_j, to_j, joules);
        }
    }
    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        if sim.time() < self.next - 0.5 * sim.settings().dt {
            return Ok(());
        }
        self.next += self.interval;
        self.write_rows(sim.time())
    }
    fn finish(&mut self, sim: &Simulation) -> std::io::Result<()> {
        self.write_rows(sim.time())
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "body-dissipation",
        origin: talus_core::origin!(),
        summary: "energy dissipated per body (stable id) by mechanism, half to each body of a \
                  contact, all to the free one against a support -> body-dissipation.csv",
        params: &[ParamSpec { name: "interval", unit: "s", meaning: "time between rows",
                              domain: Domain::POSITIVE, default: Some(0.1) }],
        build: |p| Ok(Box::new(BodyDissipation { interval: p.get("interval"), next: 0.0,
            per_body: Vec::new(), csv: "time_s,body,normal_J,friction_J\n".into(),
            path: Default::default() })),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
