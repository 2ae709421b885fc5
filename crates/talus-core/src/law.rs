//! Contact laws: the force of one sub-contact from its kinematics and history.
//!
//! A law sees one sub-contact at a time. The solver hands it the current overlap, normal and
//! relative velocity with the sub-contact's [`ContactState`] (zero when the identity is new); the
//! law updates the state and returns the force and the energy it moved in this step. The solver
//! itself books the energy of sub-contacts that end (see [`crate::energy`]).

use crate::params::{ParamSpec, Params};
use crate::{Real, Vector};
use serde::{Deserialize, Serialize};

/// The kinematics of one sub-contact at the current step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Overlap of the swept spheres (m), > 0.
    pub overlap: Real,
    /// Unit normal, from body `j` towards body `i`.
    pub normal: Vector,
    /// Velocity of body `i` relative to body `j` at the contact point (m/s), at mid-step: the
    /// relative displacement over this step is `relative_velocity * dt`.
    pub relative_velocity: Vector,
    /// Time step (s).
    pub dt: Real,
    /// Effective mass `m_i m_j / (m_i + m_j)` of the pair (kg); a support counts as infinitely heavy.
    pub effective_mass: Real,
    /// Sweeping radii of the two features (m): the local radii of curvature at the point.
    pub radii: [Real; 2],
    /// Factor on the stiffnesses: 1 (the paper's model, full stiffness at every point) or
    /// 1/N to share it among the N active points of this body pair at the previous step.
    pub stiffness_share: Real,
}

impl ContactKinematics {
    /// Relative normal displacement of the step (m), positive when the bodies approach:
    /// `-(v . n) dt`. The work of the normal force over the step is the trapezoid of the forces
    /// times this (not times the change of overlap, which differs for a sub-contact born with
    /// some overlap when another one ends, e.g. a vertex passing from an edge to a face).
    #[inline]
    pub fn normal_approach(&self) -> Real {
        -self.relative_velocity.dot(&self.normal) * self.dt
    }

    /// Relative tangential displacement of the step (m), of body `i` with respect to `j`.
    #[inline]
    pub fn tangential_displacement(&self) -> Vector {
        let v = self.relative_velocity;
        (v - self.normal * self.normal.dot(&v)) * self.dt
    }
}

/// The history of one sub-contact, owned by the solver and handed to its law at every step.
/// A new identity starts from `ContactState::default()` (zero force, zero previous overlap).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactState {
    /// Overlap at the previous step (m); 0 for a new sub-contact.
    pub overlap: Real,
    /// Normal at the previous step; zero for a new sub-contact.
    pub normal: Vector,
    /// Normal force magnitude (N).
    pub normal_force: Real,
    /// Tangential force on body `i` (N), in the tangent plane of `normal`.
    pub tangential_force: Vector,
    /// Two slots for law-specific history (a plastic overlap, a maximal force...).
    pub extra: [Real; 2],
    /// Elastic energy stored in the normal direction (J), as last returned by the law.
    pub stored_normal: Real,
    /// Elastic energy stored in the tangential spring (J), as last returned by the law.
    pub stored_tangential: Real,
}

/// What a law returns for one sub-contact and one step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactResponse {
    /// Force on body `i` (N); body `j` gets the opposite, both at the contact point.
    pub force: Vector,
    /// Energy dissipated in the normal direction during this step (J).
    pub dissipated_normal: Real,
    /// Energy dissipated by friction during this step (J).
    pub dissipated_friction: Real,
}

/// A contact law. Implementations must be deterministic functions of their inputs (results then
/// do not depend on the number of threads) and must write into `state` everything they need at
/// the next step, including `stored_normal` and `stored_tangential`.
///
/// Energy convention: the work done on the sub-contact by the bodies over the step equals the
/// change of stored energy plus the dissipation returned. With velocity-Verlet that work is the
/// trapezoid `(f_prev + f_new) / 2` times the relative displacement, see [`trapezoid_work`].
pub trait ContactLaw: Send + Sync + std::fmt::Debug {
    /// Updates `state` and returns the force and the energy moved in this step.
    fn respond(&self, kin: &ContactKinematics, state: &mut ContactState) -> ContactResponse;

    /// The largest normal stiffness (N/m) one point can show, at full share: sets the critical step.
    fn max_stiffness(&self) -> Real;
}

/// Work (J) done on a sub-contact over one step by a force going from `f_prev` to `f_new` along a
/// displacement `d`: the velocity-Verlet consistent trapezoid rule.
#[inline]
pub fn trapezoid_work(f_prev: Real, f_new: Real, d: Real) -> Real {
    0.5 * (f_prev + f_new) * d
}

/// A contact law as registered by a plugin.
pub struct ContactLawPlugin {
    /// Name used in scenarios (`law: "bilinear"`).
    pub name: &'static str,
    /// One line on what the law is, with its reference.
    pub summary: &'static str,
    /// Its parameters, in SI units.
    pub params: &'static [ParamSpec],
    /// Builds the law from checked parameters; may refuse combinations (with the reason).
    pub build: fn(&Params) -> Result<Box<dyn ContactLaw>, String>,
}

inventory::collect!(ContactLawPlugin);

/// Every registered contact law, sorted by name.
pub fn contact_laws() -> Vec<&'static ContactLawPlugin> {
    let mut v: Vec<_> = inventory::iter::<ContactLawPlugin>.into_iter().collect();
    v.sort_by_key(|p| p.name);
    v
}

/// The registered law called `name`, or an error that lists the known ones.
pub fn find_law(name: &str) -> Result<&'static ContactLawPlugin, String> {
    let laws = contact_laws();
    laws.iter()
        .find(|p| p.name == name)
        .copied()
        .ok_or_else(|| {
            let known: Vec<_> = laws.iter().map(|p| p.name).collect();
            format!(
                "unknown contact law `{name}`; known laws: {}",
                known.join(", ")
            )
        })
}

/// Builds the law `name` from raw parameter values: looks it up, checks the values, builds.
pub fn build_law(
    name: &str,
    given: &std::collections::BTreeMap<String, Real>,
) -> Result<Box<dyn ContactLaw>, String> {
    let plugin = find_law(name)?;
    let params = Params::check(plugin.params, given).map_err(|e| format!("law `{name}`: {e}"))?;
    (plugin.build)(&params).map_err(|e| format!("law `{name}`: {e}"))
}
