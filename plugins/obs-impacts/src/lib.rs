//! A per-contact event log: one CSV row for every sub-contact that ends.
//!
//! After every step the observer adds, per body pair, the energy its sub-contacts dissipated in
//! that step (normal and friction, J). When one of the pair's sub-contacts ends, it logs a row
//! with the time, the point where the sub-contact was last active, the pair (by
//! [`talus_core::BodyId`], the same through a run and across restarts), whether each body is a
//! support, and the energy **the pair** dissipated since the pair's previous logged event (or
//! since its first touch), then restarts the pair's sum. A pair that touches on one point and
//! parts logs exactly the energy of that impact; a brick resting on several points logs, as each
//! point ends, the energy of all its points since the last one ended. The logged energies plus
//! what is still pending in pairs that have not yet ended a sub-contact
//! ([`ImpactsObserver::pending_dissipation`]) sum to all the energy the contacts dissipated
//! since the start (the ledger's total), which is what the tests check. The sub-contacts of a
//! removed body or support end with it: their stored energy, which the ledger books as
//! dissipated at the removal, is logged at the next step.
//!
//! Writes `impacts.csv` (columns `time_s, x_m, y_m, z_m, body_i, body_j, support_i, support_j,
//! dissipated_normal_J, dissipated_friction_J`; `support_*` is 1 for a support, 0 for a free
//! body) in the run folder, rewritten atomically at every output time and at the end. Events
//! whose energy is below `min_energy` (J) are not logged (their energy is counted in
//! [`ImpactsObserver::dropped_dissipation`]), to keep the log of a long rest short; with the
//! default 0 every event is logged. A resumed run keeps the rows up to its checkpoint and the
//! pairs' pending sums saved in it, and logs on as the uninterrupted run.

use std::collections::HashMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin, StepView};
use talus_core::output::{write_atomic, FileMark};
use talus_core::params::{Domain, ParamSpec};
use talus_core::{BodyId, Real, Simulation};

/// Parameter declarations of the `impacts` observer.
pub const PARAMS: &[ParamSpec] = &[ParamSpec {
    name: "min_energy",
    unit: "J",
    meaning: "events whose pair dissipated less than this since its previous event are not logged",
    domain: Domain::NON_NEGATIVE,
    default: Some(0.0),
}];

/// Header of `impacts.csv`.
pub const HEADER: &str =
    "time_s,x_m,y_m,z_m,body_i,body_j,support_i,support_j,dissipated_normal_J,dissipated_friction_J\n";

/// Energy a body pair dissipated since its previous logged event (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Pending {
    normal: Real,
    friction: Real,
}

/// The event log of a run.
#[derive(Debug, Default)]
pub struct ImpactsObserver {
    min_energy: Real,
    path: Option<PathBuf>,
    csv: String,
    pending: HashMap<(BodyId, BodyId), Pending>,
    events: u64,
    logged: Real,
    dropped: Real,
}

impl ImpactsObserver {
    /// An observer that logs events of at least `min_energy` (J).
    pub fn new(min_energy: Real) -> Self {
        ImpactsObserver {
            min_energy,
            csv: String::from(HEADER),
            pending: HashMap::with_capacity(1024),
            ..Default::default()
        }
    }

    /// Number of events logged so far.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// Total energy of the logged events (J).
    pub fn logged_dissipation(&self) -> Real {
        self.logged
    }

    /// Energy of the events below `min_energy`, not logged (J).
    pub fn dropped_dissipation(&self) -> Real {
        self.dropped
    }

    /// Energy dissipated by pairs since their last event, not yet logged (J).
    pub fn pending_dissipation(&self) -> Real {
        self.pending.values().map(|p| p.normal + p.friction).sum()
    }

    /// The CSV text so far.
    pub fn csv(&self) -> &str {
        &self.csv
    }

    fn flush(&self) -> std::io::Result<()> {
        match &self.path {
            Some(p) => write_atomic(p, self.csv.as_bytes()),
            None => Ok(()),
        }
    }
}

/// What a checkpoint keeps of the observer: how far `impacts.csv` had got, the counters, and
/// the pending sums (J) of the pairs that hold any, ordered by pair.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    csv: FileMark,
    events: u64,
    logged: Real,
    dropped: Real,
    pending: Vec<(u32, u32, Real, Real)>,
}

impl Observer for ImpactsObserver {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        let mut pending: Vec<_> = (self.pending.iter())
            .filter(|(_, p)| **p != Pending::default())
            .map(|((a, b), p)| (a.0, b.0, p.normal, p.friction))
            .collect();
        pending.sort_by_key(|p| (p.0, p.1));
        let saved = Saved {
            csv: FileMark::of(&self.csv),
            events: self.events,
            logged: self.logged,
            dropped: self.dropped,
            pending,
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
        let path = out_dir.join("impacts.csv");
        let Some(csv) = saved.csv.prefix_of(&path) else {
            return Ok(false);
        };
        self.csv = csv;
        (self.events, self.logged, self.dropped) = (saved.events, saved.logged, saved.dropped);
        self.pending = (saved.pending.into_iter())
            .map(|(a, b, normal, friction)| ((BodyId(a), BodyId(b)), Pending { normal, friction }))
            .collect();
        self.path = Some(path);
        self.flush()?;
        Ok(true)
    }

    fn start(&mut self, _sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.path = Some(out_dir.join("impacts.csv"));
        self.flush()
    }

    fn every_step(&self) -> bool {
        true
    }

    fn after_step(&mut self, view: &StepView<'_>) {
        for c in view.sub_contacts() {
            let key = (c.body_i.min(c.body_j), c.body_i.max(c.body_j));
            let p = self.pending.entry(key).or_default();
            p.normal += c.dissipated_normal;
            p.friction += c.dissipated_friction;
            if !c.ended {
                continue;
            }
            let done = std::mem::take(p);
            let total = done.normal + done.friction;
            if total < self.min_energy {
                self.dropped += total;
                continue;
            }
            self.events += 1;
            self.logged += total;
            let _ = writeln!(
                self.csv,
                "{:.6},{:.6e},{:.6e},{:.6e},{},{},{},{},{:.6e},{:.6e}",
                view.time,
                c.point.x,
                c.point.y,
                c.point.z,
                c.body_i,
                c.body_j,
                u8::from(c.support_i),
                u8::from(c.support_j),
                done.normal,
                done.friction
            );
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
        name: "impacts",
        origin: talus_core::origin!(),
        summary: "event log: every sub-contact that ends, with time, point, body pair (ids), support flags \
                  and the energy its pair dissipated since the pair's previous event -> impacts.csv",
        params: PARAMS,
        build: |p| Ok(Box::new(ImpactsObserver::new(p.get("min_energy")))),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}
