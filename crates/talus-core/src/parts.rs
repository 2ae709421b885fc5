//! The parts a contact model is composed of: a normal part, a tangential part and an optional
//! rolling part, each registered by a plugin with its own parameters. (A fourth slot, twisting,
//! is named in the scenario syntax but has no part yet.)
//!
//! One step of a sub-contact calls each part once, in this order: the normal part gives the new
//! normal force and its stiffness ([`NormalStep`]); the tangential part turns, increments and caps
//! its spring with them ([`TangentialStep`]); a rolling part returns a moment ([`MomentStep`]).
//! Each part reads its own history in [`ContactState`] (the normal part `extra`, `overlap` and
//! `normal_force`; the tangential part `tangential_force` and `stored_tangential`; the rolling
//! part `rolling_moment` and `stored_rolling`) and the composed model ([`crate::model`]) writes
//! them back. Every part books its own energy the same way: the velocity-Verlet trapezoid work
//! of the bodies on it over the step minus the change of its stored energy is its dissipation,
//! so that the budget closes part by part.

use crate::law::tangential::TangentialStep;
use crate::law::{ContactKinematics, ContactState, NormalStep};
use crate::params::{ParamSpec, Params};
use crate::{Real, Vector};

/// The normal part of a contact model: the force along the normal.
pub trait NormalPart: Send + Sync + std::fmt::Debug {
    /// The new normal force, stored energy, history and stiffness of the point; `state` is the
    /// history as of the previous step.
    fn step(&self, kin: &ContactKinematics, state: &ContactState) -> NormalStep;

    /// The largest normal stiffness (N/m) one point can show at full share, inflated by the
    /// part's damping ([`Self::damping_factor`]): sets the critical step.
    fn max_stiffness(&self) -> Real;

    /// The largest stiffness [`NormalStep::stiffness`] can take (N/m, full share, no damping):
    /// what a tangential part proportional to it bounds its own by.
    fn reference_stiffness(&self) -> Real;

    /// Factor (>= 1) by which viscous damping lowers the stability limit of velocity-Verlet,
    /// as a factor on the stiffness ([`crate::law::damping::stability_factor`]); 1 without
    /// damping. It applies to the tangential stiffness too (same points, same mass).
    fn damping_factor(&self) -> Real {
        1.0
    }

    /// The part's prediction of the restitution of a single-point head-on impact (see
    /// [`crate::law::ContactLaw::predicted_restitution`]).
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        None
    }
}

/// The tangential part of a contact model: the force in the tangent plane.
pub trait TangentialPart: Send + Sync + std::fmt::Debug {
    /// The new tangential force, from the history of `state` and the new normal step.
    fn step(
        &self,
        kin: &ContactKinematics,
        state: &ContactState,
        normal: &NormalStep,
    ) -> TangentialStep;

    /// The largest tangential stiffness (N/m, full share) with a normal part of reference
    /// stiffness `normal_reference` (N/m).
    fn max_stiffness(&self, normal_reference: Real) -> Real;

    /// The Coulomb coefficient (pure number) of steady sliding, if the part has one.
    fn friction_coefficient(&self) -> Option<Real> {
        None
    }
}

/// One step of a rolling or twisting part.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MomentStep {
    /// Moment on body `i` (N m) about the contact point; body `j` gets the opposite.
    pub moment: Vector,
    /// Elastic energy left in the part (J).
    pub stored: Real,
    /// Energy dissipated during the step (J): the trapezoid work of the bodies on the part,
    /// `-(M_prev + M_new) / 2 . (omega_i - omega_j) dt`, minus the change of stored energy.
    pub dissipated: Real,
}

/// A rolling part: a moment that resists the relative rolling of the two bodies.
pub trait RollingPart: Send + Sync + std::fmt::Debug {
    /// The new moment from the history of `state` (`rolling_moment`, `stored_rolling`) and the
    /// new normal step.
    fn step(
        &self,
        kin: &ContactKinematics,
        state: &ContactState,
        normal: &NormalStep,
    ) -> MomentStep;

    /// The rolling resistance coefficient `mu_r` (pure number), if the part has one.
    fn rolling_coefficient(&self) -> Option<Real> {
        None
    }
}

/// How a part plugin describes itself: what `talus plugins` prints and what the conformance
/// suite runs it with.
#[derive(Clone, Copy, Debug)]
pub struct PartInfo {
    /// Name used in scenarios (`normal: "bilinear"`).
    pub name: &'static str,
    /// The crate that registers it: `origin: talus_core::origin!()`.
    pub origin: crate::registry::Origin,
    /// One line on what the part is, with its reference.
    pub summary: &'static str,
    /// Its parameters, in SI units. A parameter of the same name, unit and meaning as one of
    /// another part of the model takes the same value in both (Hertz's and Mindlin's `young`).
    pub params: &'static [ParamSpec],
    /// A representative parameter set for brick-like blocks (6 g, 31 x 15 x 8 mm) at dt = 1e-5
    /// s; parameters with a default may be left out.
    pub example: &'static [(&'static str, Real)],
    /// The parameters fitted to impacts by `talus calibrate` unless told otherwise, each with
    /// the range searched. The others (physical constants such as Young's modulus, numerical
    /// caps) are held at their default, else at their example value.
    pub search: &'static [SearchRange],
}

/// A parameter's default search range for calibration, in the parameter's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchRange {
    /// The parameter's name.
    pub name: &'static str,
    /// Lower end of the range.
    pub low: Real,
    /// Upper end of the range.
    pub high: Real,
    /// Searched on a logarithmic scale (a range of decades: stiffnesses).
    pub log: bool,
}

/// A normal part as registered by a plugin.
pub struct NormalPartPlugin {
    /// Name, summary, parameters, example.
    pub info: PartInfo,
    /// Builds the part from checked parameters; may refuse combinations (with the reason).
    pub build: fn(&Params) -> Result<Box<dyn NormalPart>, String>,
}

/// A tangential part as registered by a plugin.
pub struct TangentialPartPlugin {
    /// Name, summary, parameters, example.
    pub info: PartInfo,
    /// Builds the part from checked parameters.
    pub build: fn(&Params) -> Result<Box<dyn TangentialPart>, String>,
}

/// A rolling part as registered by a plugin.
pub struct RollingPartPlugin {
    /// Name, summary, parameters, example.
    pub info: PartInfo,
    /// Builds the part from checked parameters.
    pub build: fn(&Params) -> Result<Box<dyn RollingPart>, String>,
}

inventory::collect!(NormalPartPlugin);
inventory::collect!(TangentialPartPlugin);
inventory::collect!(RollingPartPlugin);

/// The four slots of a contact model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// The normal force.
    Normal,
    /// The tangential force.
    Tangential,
    /// The rolling moment.
    Rolling,
    /// The twisting moment.
    Twisting,
}

impl Slot {
    /// The slot's name in scenarios (`normal`, `tangential`, `rolling`, `twisting`).
    pub fn name(self) -> &'static str {
        match self {
            Slot::Normal => "normal",
            Slot::Tangential => "tangential",
            Slot::Rolling => "rolling",
            Slot::Twisting => "twisting",
        }
    }

    /// Every slot, in the order a step calls them.
    pub const ALL: [Slot; 4] = [
        Slot::Normal,
        Slot::Tangential,
        Slot::Rolling,
        Slot::Twisting,
    ];
}

/// The registered parts of one slot, sorted by name.
pub fn parts(slot: Slot) -> Vec<PartInfo> {
    let mut v: Vec<PartInfo> = match slot {
        Slot::Normal => inventory::iter::<NormalPartPlugin>
            .into_iter()
            .map(|p| p.info)
            .collect(),
        Slot::Tangential => inventory::iter::<TangentialPartPlugin>
            .into_iter()
            .map(|p| p.info)
            .collect(),
        Slot::Rolling => inventory::iter::<RollingPartPlugin>
            .into_iter()
            .map(|p| p.info)
            .collect(),
        // The slot exists in the scenario syntax; no twisting part can be registered yet (it
        // would need a history of its own in `ContactState`).
        Slot::Twisting => Vec::new(),
    };
    v.sort_by_key(|p| p.name);
    v
}

/// Refuses two parts of one name in one slot, naming both crates (run at start-up with the other
/// registries, see [`crate::check_registries`]).
pub fn check_unique() -> Result<(), String> {
    use crate::registry::{all_checked, sorted_unique};
    all_checked([
        sorted_unique(
            "normal part",
            inventory::iter::<NormalPartPlugin>,
            |p| p.info.name,
            |p| p.info.origin,
        )
        .err(),
        sorted_unique(
            "tangential part",
            inventory::iter::<TangentialPartPlugin>,
            |p| p.info.name,
            |p| p.info.origin,
        )
        .err(),
        sorted_unique(
            "rolling part",
            inventory::iter::<RollingPartPlugin>,
            |p| p.info.name,
            |p| p.info.origin,
        )
        .err(),
    ])
}

/// The registered part `name` of `slot`, or an error that lists the known ones.
pub fn find_part(slot: Slot, name: &str) -> Result<PartInfo, String> {
    let all = parts(slot);
    all.iter().find(|p| p.name == name).copied().ok_or_else(|| {
        let known: Vec<_> = all.iter().map(|p| p.name).collect();
        format!(
            "unknown {} part `{name}`; known {} parts: {}",
            slot.name(),
            slot.name(),
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        )
    })
}

/// Builds the normal part `name` from checked parameters.
pub(crate) fn build_normal(name: &str, p: &Params) -> Result<Box<dyn NormalPart>, String> {
    let plugin = inventory::iter::<NormalPartPlugin>
        .into_iter()
        .find(|q| q.info.name == name)
        .ok_or_else(|| format!("unknown normal part `{name}`"))?;
    (plugin.build)(p)
}

/// Builds the tangential part `name` from checked parameters.
pub(crate) fn build_tangential(name: &str, p: &Params) -> Result<Box<dyn TangentialPart>, String> {
    let plugin = inventory::iter::<TangentialPartPlugin>
        .into_iter()
        .find(|q| q.info.name == name)
        .ok_or_else(|| format!("unknown tangential part `{name}`"))?;
    (plugin.build)(p)
}

/// Builds the rolling part `name` from checked parameters.
pub(crate) fn build_rolling(name: &str, p: &Params) -> Result<Box<dyn RollingPart>, String> {
    let plugin = inventory::iter::<RollingPartPlugin>
        .into_iter()
        .find(|q| q.info.name == name)
        .ok_or_else(|| format!("unknown rolling part `{name}`"))?;
    (plugin.build)(p)
}
