//! The watchdog: checks that a run is still physical, before its first step, after every step
//! and at every output time, and says which bodies went wrong and when.
//!
//! It watches what precedes or marks a blow-up: a number of the state that is not finite, a
//! free body moving more than the level-1 Verlet margin in one step (the lists can then miss
//! its contacts: it passes through a board), two bodies overlapping by more than a fraction of
//! the sum of their sweeping radii (at the full sum their cores touch: the contact geometry of
//! the sphero-bodies no longer holds), a free
//! body leaving the domain, and the energy balance error growing beyond a fraction of the
//! energy released. After every step, a [`StepGuard`] reads what the step's own drift pass
//! gathered (every number finite, the fastest free body, the box of the free bodies: a few
//! flops per body in a loop that already reads them) and, when it fails, stops the step loop at
//! that step; at output times the full checks read the world as synchronised (one pass over the
//! bodies and the sub-contact mirrors per output) and name the bodies. Neither changes a result:
//! the results are bit-identical with or without them.

use crate::components::*;
use crate::simulation::Simulation;
use crate::{Real, Vector};
use talus_geometry::posed::PosedBuffers;

/// What to do when a check fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Action {
    /// Stop the run with the diagnostic (the default).
    #[default]
    Stop,
    /// Print the diagnostic (once per check) and go on.
    Warn,
}

/// The watchdog's thresholds (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct WatchdogSettings {
    /// What a failed check does.
    pub action: Action,
    /// What a failed overlap check does (`None`: as `action`). A study of a law that crushes a
    /// contact at times (the paper's soft unloading line under a pile-up) warns on the overlap
    /// while the other checks still stop, and reads the overlap's [`OverlapRecord`] instead.
    pub overlap_action: Option<Action>,
    /// Largest overlap of two bodies, as a fraction of the sum of their sweeping radii, the
    /// overlap at which their cores touch (dimensionless; the default 0.98 stops 0.04 mm before
    /// two 1 mm-rounded cores meet, where the contact would be lost: a gap no contact under
    /// 4 m/s of normal approach crosses in one step of 1e-5 s).
    pub overlap_fraction: Real,
    /// Largest |balance error| as a fraction of the energy released (J/J).
    pub energy_error: Real,
    /// Box (m) free bodies must stay in; `None`: the box of the bodies and supports at the
    /// start, widened on every side by ten times its diagonal and at least 10 m.
    pub domain: Option<(Vector, Vector)>,
}

impl Default for WatchdogSettings {
    fn default() -> Self {
        WatchdogSettings {
            action: Action::Stop,
            overlap_action: None,
            overlap_fraction: 0.98,
            energy_error: 0.1,
            domain: None,
        }
    }
}

/// A failed check: which, when, and what was found (bodies by their index in the solver's
/// order, as in checkpoints).
#[derive(Clone, Debug, PartialEq)]
pub struct Trip {
    /// Short name of the check (`non-finite`, `step`, `overlap`, `domain`, `energy`).
    pub check: &'static str,
    /// Simulated time (s).
    pub time: Real,
    /// The diagnostic.
    pub message: String,
    /// Whether the state is still finite (a checkpoint of it can be written and read back).
    pub finite: bool,
}

impl std::fmt::Display for Trip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "watchdog ({}) at t = {} s: {}",
            self.check, self.time, self.message
        )
    }
}

/// The checks made after every step, on what the step's drift pass gathered: every body's
/// state finite, no free body faster than `max_speed`, every free body in `domain`. Set on a
/// simulation with [`Simulation::set_step_guard`]; a failure is kept as a [`StepAlarm`] until
/// [`Simulation::take_step_alarm`] reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepGuard {
    /// Box (m) the free bodies must stay in.
    pub domain: (Vector, Vector),
    /// Largest speed of a free body (m/s): the Verlet margin per step.
    pub max_speed: Real,
    /// Largest overlap of two bodies as a fraction of the sum of their sweeping radii.
    pub overlap_fraction: Real,
    /// Whether a failure ends [`Simulation::advance`] at the step where it happened (a stopping
    /// watchdog), or only is kept for the next output time (a warning one).
    pub stop: bool,
    /// The same for a failure of the overlap check.
    pub stop_on_overlap: bool,
}

/// The deepest overlaps of a run, watched at every step (the step guard's pass, no extra
/// cost): what a run whose overlap check only warns tells of its contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OverlapRecord {
    /// Deepest overlap of two bodies as a fraction of the sum of their sweeping radii (at 1
    /// their cores meet and the contact is lost; it cannot be seen beyond).
    pub deepest: Real,
    /// Simulated time of the deepest overlap (s).
    pub deepest_at: Real,
    /// Steps after which some overlap exceeded the watchdog's `overlap_fraction`.
    pub steps_beyond: u64,
    /// Simulated time of the first of those steps (s).
    pub first_beyond_at: Option<Real>,
    /// Steps in which a contact ended with its last overlap beyond the threshold: a contact
    /// lost as its cores met, not separated (or, it may be, one handed at that depth from a
    /// face to an edge of the same pair): at most as many contacts were lost.
    #[serde(default)]
    pub ended_beyond: u64,
    /// Simulated time of the first of those steps (s).
    #[serde(default)]
    pub first_ended_beyond_at: Option<Real>,
}

impl OverlapRecord {
    /// Adds a step's deepest overlaps (`watch`, fractions of the sum of the radii) at `time`
    /// (s), against the threshold `fraction`.
    pub(crate) fn add(
        &mut self,
        watch: &crate::solver::bodies::StepWatch,
        time: Real,
        fraction: Real,
    ) {
        let d = watch.depths;
        if d.touching > self.deepest {
            self.deepest = d.touching;
            self.deepest_at = time;
        }
        if d.touching > fraction {
            self.steps_beyond += 1;
            self.first_beyond_at.get_or_insert(time);
        }
        if d.ended > fraction {
            self.ended_beyond += 1;
            self.first_ended_beyond_at.get_or_insert(time);
        }
    }
}

/// A failed [`StepGuard`] check: which and when (the bodies are named by the full checks of
/// the synchronised world that follow it).
#[derive(Clone, Debug, PartialEq)]
pub struct StepAlarm {
    /// Short name of the check (`non-finite`, `step`, `domain`, `overlap`).
    pub check: &'static str,
    /// Simulated time (s) at the end of the step that failed.
    pub time: Real,
    /// Step count at the end of that step.
    pub step: u64,
    /// What the step's pass found.
    pub message: String,
}

impl StepGuard {
    /// Whether `alarm` ends the step loop at its step.
    pub fn stops(&self, alarm: &StepAlarm) -> bool {
        self.stops_check(alarm.check)
    }

    /// Whether a failure of the check of this name ends the step loop at its step.
    fn stops_check(&self, check: &str) -> bool {
        if check == OVERLAP {
            self.stop_on_overlap
        } else {
            self.stop
        }
    }

    /// The check `watch` fails, at `time` after `step` steps: the first that stops, else (with
    /// `warnings`) the first that warns; a warning never hides a stop. Only the alarm returned
    /// formats its message: a step that passes, or fails a check that is not wanted, allocates
    /// nothing.
    pub(crate) fn test(
        &self,
        watch: &crate::solver::bodies::StepWatch,
        time: Real,
        step: u64,
        warnings: bool,
    ) -> Option<StepAlarm> {
        let (lo, hi) = self.domain;
        // No free body: the box is empty (lo > hi) and inside any domain.
        let outside = (0..3)
            .any(|k| watch.lo[k] <= watch.hi[k] && (watch.lo[k] < lo[k] || watch.hi[k] > hi[k]));
        let failed = [
            ("non-finite", !watch.finite),
            ("domain", outside),
            ("step", watch.fastest_sq > self.max_speed * self.max_speed),
            (OVERLAP, watch.depths.touching > self.overlap_fraction),
        ];
        let stops = |check: &str| self.stops_check(check);
        let (check, _) = failed
            .iter()
            .find(|&&(c, f)| f && stops(c))
            .or_else(|| failed.iter().find(|&&(_, f)| f && warnings))?;
        let message = match *check {
            "non-finite" => "a position, velocity or angular velocity is not finite".to_string(),
            "domain" => format!(
                "the free bodies span {:?} to {:?} m, beyond the domain {:?} to {:?} m",
                watch.lo.as_slice(),
                watch.hi.as_slice(),
                lo.as_slice(),
                hi.as_slice()
            ),
            "step" => format!(
                "a free body moved at {:.3e} m/s, faster than the Verlet margin per step \
                 ({:.3e} m/s): its contacts could be missed",
                watch.fastest_sq.sqrt(),
                self.max_speed
            ),
            _ => format!(
                "two bodies overlap by {:.3} of the sum of their sweeping radii, more than {}: \
                 their cores are about to meet",
                watch.depths.touching, self.overlap_fraction
            ),
        };
        Some(StepAlarm {
            check,
            time,
            step,
            message,
        })
    }
}

/// The name of the overlap check, the one whose action may differ from the others'.
pub const OVERLAP: &str = "overlap";

/// A watchdog for one run.
#[derive(Clone, Debug)]
pub struct Watchdog {
    settings: WatchdogSettings,
    domain: (Vector, Vector),
    /// Checks that already warned (each warns once).
    warned: Vec<&'static str>,
}

fn finite(v: &Vector) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Dense index of each entity, in the solver's order.
fn index_of(sim: &Simulation) -> std::collections::HashMap<hecs::Entity, usize> {
    sim.dense_order()
        .into_iter()
        .enumerate()
        .map(|(i, e)| (e, i))
        .collect()
}

impl Watchdog {
    /// A watchdog for the run about to start from the state of `sim`.
    pub fn new(settings: WatchdogSettings, sim: &Simulation) -> Self {
        let domain = settings.domain.unwrap_or_else(|| {
            let (mut lo, mut hi) = (Vector::repeat(Real::MAX), Vector::repeat(Real::MIN));
            for (pose, shape) in sim.world().query::<(&Pose, &ShapeRef)>().iter() {
                let r = sim.shape(*shape).bounding_radius();
                lo = lo.inf(&(pose.position - Vector::repeat(r)));
                hi = hi.sup(&(pose.position + Vector::repeat(r)));
            }
            let pad = (10.0 * (hi - lo).norm()).max(10.0);
            (lo - Vector::repeat(pad), hi + Vector::repeat(pad))
        });
        Watchdog {
            settings,
            domain,
            warned: Vec::new(),
        }
    }

    /// The domain free bodies must stay in (m).
    pub fn domain(&self) -> (Vector, Vector) {
        self.domain
    }

    /// The guard of every step that goes with this watchdog, for `sim`'s settings.
    pub fn step_guard(&self, sim: &Simulation) -> StepGuard {
        StepGuard {
            domain: self.domain,
            max_speed: sim.settings().pair_margin / sim.settings().dt,
            overlap_fraction: self.settings.overlap_fraction,
            stop: self.settings.action == Action::Stop,
            stop_on_overlap: self.action_of(OVERLAP) == Action::Stop,
        }
    }

    /// The trip of a step alarm: the full checks of the state at the step that failed, which
    /// name the bodies, or the alarm itself when the synchronised state passes them (the
    /// fastest body's drift speed is a half-step velocity, a little above the synchronised one).
    pub fn check_alarm(&self, sim: &Simulation, alarm: &StepAlarm) -> Trip {
        let step = format!(" (after step {})", alarm.step);
        match self
            .check_bodies(sim)
            .and_then(|()| self.check_contacts(sim))
        {
            // The full checks name the bodies, unless they find a check that only warns where
            // the alarm's stops (a speed alarm whose synchronised speed passes, beside a
            // crushed contact): the alarm's own action stands.
            Err(mut t)
                if self.action_of(t.check) == Action::Stop
                    || self.action_of(alarm.check) == Action::Warn =>
            {
                t.message += &step;
                t
            }
            _ => Trip {
                check: alarm.check,
                time: alarm.time,
                message: alarm.message.clone() + &step,
                finite: alarm.check != "non-finite",
            },
        }
    }

    /// What a failed check of this name (a [`Trip`]'s `check`) does.
    pub fn action_of(&self, check: &str) -> Action {
        match self.settings.overlap_action {
            Some(a) if check == OVERLAP => a,
            _ => self.settings.action,
        }
    }

    /// Whether a trip of this check should be reported now: always when stopping, once when
    /// warning.
    pub fn report(&mut self, trip: &Trip) -> bool {
        if self.action_of(trip.check) == Action::Stop {
            return true;
        }
        if self.warned.contains(&trip.check) {
            return false;
        }
        self.warned.push(trip.check);
        true
    }

    /// The checks before the first step: the state finite and in the domain, no body faster
    /// than the Verlet margin per step, and no two bodies overlapping beyond the fraction
    /// (tested on every pair whose bounding spheres meet).
    pub fn check_start(&self, sim: &Simulation) -> Result<(), Trip> {
        self.check_bodies(sim)?;
        self.check_start_overlaps(sim)
    }

    /// The checks at an output time; `balance` is the largest |balance error| so far and the
    /// energy released so far (J).
    pub fn check_sample(&self, sim: &Simulation, balance: (Real, Real)) -> Result<(), Trip> {
        self.check_bodies(sim)?;
        // A contact check that only warns does not keep the energy check from stopping.
        let contacts = self.check_contacts(sim);
        if contacts
            .as_ref()
            .is_err_and(|t| self.action_of(t.check) == Action::Stop)
        {
            return contacts;
        }
        let (error, released) = balance;
        if !error.is_finite() || (released > 0.0 && error > self.settings.energy_error * released) {
            return Err(Trip {
                check: "energy",
                time: sim.time(),
                message: format!(
                    "the energy balance error {error:.3e} J is {:.1} % of the {released:.3e} J \
                     released, above the threshold of {} %",
                    100.0 * error / released,
                    100.0 * self.settings.energy_error
                ),
                finite: true,
            });
        }
        contacts
    }

    fn check_bodies(&self, sim: &Simulation) -> Result<(), Trip> {
        let dt = sim.settings().dt;
        let margin = sim.settings().pair_margin;
        let (lo, hi) = self.domain;
        let time = sim.time();
        let mut fast: Option<(hecs::Entity, Real)> = None;
        let index = |e: hecs::Entity| index_of(sim).get(&e).copied().unwrap_or(usize::MAX);
        let world = sim.world();
        for (e, pose, vel, support) in world
            .query::<(hecs::Entity, &Pose, &Velocity, Option<&Support>)>()
            .iter()
        {
            let q = pose.orientation.quaternion();
            if !(finite(&pose.position)
                && finite(&vel.linear)
                && finite(&vel.angular)
                && q.coords.iter().all(|x| x.is_finite()))
            {
                return Err(Trip {
                    check: "non-finite",
                    time,
                    message: format!(
                        "body {} has a state that is not finite (position {:?}, velocity {:?}, \
                         angular velocity {:?})",
                        index(e),
                        pose.position.as_slice(),
                        vel.linear.as_slice(),
                        vel.angular.as_slice()
                    ),
                    finite: false,
                });
            }
            if support.is_some() {
                continue;
            }
            let p = pose.position;
            if (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]) {
                return Err(Trip {
                    check: "domain",
                    time,
                    message: format!(
                        "body {} at {:?} m left the domain {:?} to {:?} m",
                        index(e),
                        p.as_slice(),
                        lo.as_slice(),
                        hi.as_slice()
                    ),
                    finite: true,
                });
            }
            let step = vel.linear.norm() * dt;
            if step > margin && fast.is_none_or(|(_, s)| step > s) {
                fast = Some((e, step));
            }
        }
        if let Some((e, step)) = fast {
            let i = index(e);
            return Err(Trip {
                check: "step",
                time,
                message: format!(
                    "body {i} moves {step:.3e} m per step ({:.3e} m/s), more than the Verlet \
                     margin of {margin:e} m: its contacts would be missed",
                    step / dt
                ),
                finite: true,
            });
        }
        Ok(())
    }

    /// Sum of the two bodies' sweeping radii (m): the overlap at which their cores touch.
    fn radius(sim: &Simulation, a: hecs::Entity, b: hecs::Entity) -> Real {
        let r = |e| {
            sim.world()
                .get::<&ShapeRef>(e)
                .map_or(0.0, |s| sim.shape(*s).radius())
        };
        r(a) + r(b)
    }

    fn overlap_trip(&self, sim: &Simulation, pair: (usize, usize), overlap: Real, r: Real) -> Trip {
        Trip {
            check: OVERLAP,
            time: sim.time(),
            message: format!(
                "bodies {} and {} overlap by {overlap:.3e} m, more than {} of the sum of their \
                 sweeping radii {r:e} m: their cores are about to meet",
                pair.0, pair.1, self.settings.overlap_fraction
            ),
            finite: true,
        }
    }

    fn check_contacts(&self, sim: &Simulation) -> Result<(), Trip> {
        let world = sim.world();
        let mut worst: Option<(hecs::Entity, hecs::Entity, Real, Real)> = None;
        for c in world.query::<&SubContact>().iter() {
            if c.overlap.is_nan() || !finite(&c.normal) {
                let index = index_of(sim);
                return Err(Trip {
                    check: "non-finite",
                    time: sim.time(),
                    message: format!(
                        "the contact of bodies {} and {} is not finite",
                        index.get(&c.body_i).copied().unwrap_or(usize::MAX),
                        index.get(&c.body_j).copied().unwrap_or(usize::MAX)
                    ),
                    finite: false,
                });
            }
            let r = Self::radius(sim, c.body_i, c.body_j);
            let excess = c.overlap - self.settings.overlap_fraction * r;
            if excess > 0.0
                && worst.is_none_or(|w| excess > w.2 - self.settings.overlap_fraction * w.3)
            {
                worst = Some((c.body_i, c.body_j, c.overlap, r));
            }
        }
        if let Some((a, b, overlap, r)) = worst {
            let index = index_of(sim);
            let i = |e| index.get(&e).copied().unwrap_or(usize::MAX);
            return Err(self.overlap_trip(sim, (i(a), i(b)), overlap, r));
        }
        Ok(())
    }

    fn check_start_overlaps(&self, sim: &Simulation) -> Result<(), Trip> {
        use talus_geometry::contact::{all_contacts_brute_force, point_core_distance};
        let world = sim.world();
        struct Item {
            e: hecs::Entity,
            support: bool,
            centre: Vector,
            reach: Real,
            posed: PosedBuffers,
            shape: ShapeRef,
        }
        let items: Vec<Item> = world
            .query::<(hecs::Entity, &Pose, &ShapeRef, Option<&Support>)>()
            .iter()
            .map(|(e, pose, s, sup)| {
                let shape = sim.shape(*s);
                Item {
                    e,
                    support: sup.is_some(),
                    centre: pose.position,
                    reach: shape.bounding_radius(),
                    posed: PosedBuffers::new(shape, pose.position, pose.orientation),
                    shape: *s,
                }
            })
            .collect();
        let test = |a: &Item, b: &Item| -> Result<(), Trip> {
            if (a.centre - b.centre).norm() > a.reach + b.reach {
                return Ok(());
            }
            let (sa, sb) = (sim.shape(a.shape), sim.shape(b.shape));
            let (pa, pb) = (a.posed.view(sa), b.posed.view(sb));
            // A terrain is searched through its hierarchy, near the other body only (every
            // feature pair of 80 000 triangles against each of 20 000 blocks takes hours).
            let (ta, tb) = (sim.terrain(a.shape), sim.terrain(b.shape));
            let found = match (ta, tb) {
                (_, Some(t)) => t.contacts_with(&pb, &pa),
                (Some(t), None) => t.contacts_with(&pa, &pb),
                (None, None) => all_contacts_brute_force(&pa, &pb),
            };
            let deepest = found.iter().map(|(_, g)| g.overlap).fold(0.0, Real::max);
            // A core cut through by another (a board through a brick) has no overlapping
            // features: the centre of a free body within the other body is the sign.
            for (x, y, other, sother, t) in [(a, b, &pb, sb, tb), (b, a, &pa, sa, ta)] {
                let r = sother.radius();
                let within = |x: &Item| match t {
                    // The distance to the nearest triangle, from those within 2 r only.
                    Some(t) => {
                        t.distance_bound(other, &x.centre, r, 2.0 * r + 1e-9, &mut Vec::new()) <= r
                    }
                    None => point_core_distance(&x.centre, other) <= r,
                };
                if !x.support && within(x) {
                    let index = index_of(sim);
                    let i = |e| index.get(&e).copied().unwrap_or(usize::MAX);
                    return Err(Trip {
                        check: OVERLAP,
                        time: sim.time(),
                        message: format!(
                            "the centre of body {} at {:?} m lies inside body {} at the start \
                             (before the first step)",
                            i(x.e),
                            x.centre.as_slice(),
                            i(y.e)
                        ),
                        finite: true,
                    });
                }
            }
            let r = Self::radius(sim, a.e, b.e);
            if deepest > self.settings.overlap_fraction * r {
                let index = index_of(sim);
                let i = |e| index.get(&e).copied().unwrap_or(usize::MAX);
                let mut t = self.overlap_trip(sim, (i(a.e), i(b.e)), deepest, r);
                t.message += " at the start (before the first step)";
                return Err(t);
            }
            Ok(())
        };
        // Free bodies on a grid of cells as large as the largest free body; each support
        // against every free body.
        let free: Vec<&Item> = items.iter().filter(|x| !x.support).collect();
        let cell = 2.0
            * free
                .iter()
                .map(|x| x.reach)
                .fold(Real::MIN_POSITIVE, Real::max);
        let key = |p: &Vector| -> [i64; 3] { [0, 1, 2].map(|k| (p[k] / cell).floor() as i64) };
        let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
        for (k, x) in free.iter().enumerate() {
            grid.entry(key(&x.centre)).or_default().push(k);
        }
        for (k, x) in free.iter().enumerate() {
            let c = key(&x.centre);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                            continue;
                        };
                        for &m in list.iter().filter(|&&m| m > k) {
                            test(x, free[m])?;
                        }
                    }
                }
            }
        }
        for s in items.iter().filter(|x| x.support) {
            for x in &free {
                test(x, s)?;
            }
        }
        Ok(())
    }
}
