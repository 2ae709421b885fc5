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
    /// A head-on sub-contact along +y, for driving a law by hand in its unit tests: overlap `h`
    /// (m), normal relative velocity `vn` of body `i` (m/s, negative while approaching),
    /// dt = 1e-5 s, unit effective mass (kg), 1 mm radii, full stiffness.
    pub fn head_on(overlap: Real, normal_velocity: Real) -> Self {
        ContactKinematics {
            overlap,
            normal: Vector::y(),
            relative_velocity: Vector::new(0.0, normal_velocity, 0.0),
            dt: 1e-5,
            effective_mass: 1.0,
            radii: [0.001, 0.001],
            stiffness_share: 1.0,
        }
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
/// trapezoid `(f_prev + f_new) / 2` times the relative displacement, see [`trapezoid_work`]: along
/// the normal the approach [`normal_approach`], along the tangent plane the tangential part of
/// `relative_velocity * dt` (see [`tangential::spring_coulomb`]). Then the kinetic energy plus the
/// work booked telescopes exactly for one body on one point, and the budget closes.
pub trait ContactLaw: Send + Sync + std::fmt::Debug {
    /// Updates `state` and returns the force and the energy moved in this step.
    fn respond(&self, kin: &ContactKinematics, state: &mut ContactState) -> ContactResponse;

    /// The largest normal stiffness (N/m) one point can show, at full share: sets the critical step.
    fn max_stiffness(&self) -> Real;

    /// The law's own prediction of the normal coefficient of restitution (rebound speed over
    /// impact speed, a pure number) for a single-point, head-on impact of effective mass
    /// `effective_mass` (kg) at `impact_speed` (m/s), gravity off, full stiffness share; `None` if
    /// the law cannot predict it. The conformance suite checks the solver against it.
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        None
    }

    /// The Coulomb coefficient (pure number): the ratio of tangential to normal force of a point
    /// in steady sliding; `None` for a law without one. The conformance suite uses it to choose
    /// the inclines on which a block must slide or stick.
    fn friction_coefficient(&self) -> Option<Real> {
        None
    }
}

/// The normal side of one step of a law: what [`conclude`] needs besides the tangential step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalStep {
    /// New normal force magnitude (N), >= 0.
    pub force: Real,
    /// Elastic energy (J) that a full unloading from the new state would return.
    pub stored: Real,
    /// The law's own history for the next step (`ContactState::extra`).
    pub extra: [Real; 2],
}

/// Ends one step of a law the way every law must for the energy budget to close: books as
/// normal dissipation the trapezoid work of the normal force on the mid-step approach minus the
/// change of stored energy, writes the sub-contact's new state and returns the force on body `i`
/// (normal plus tangential, N) with the energies dissipated in the step (J).
pub fn conclude(
    kin: &ContactKinematics,
    st: &mut ContactState,
    normal: NormalStep,
    t: tangential::TangentialStep,
) -> ContactResponse {
    let dissipated_normal = trapezoid_work(st.normal_force, normal.force, normal_approach(kin))
        - (normal.stored - st.stored_normal);
    *st = ContactState {
        overlap: kin.overlap,
        normal: kin.normal,
        normal_force: normal.force,
        tangential_force: t.force,
        extra: normal.extra,
        stored_normal: normal.stored,
        stored_tangential: t.stored,
    };
    ContactResponse {
        force: kin.normal * normal.force + t.force,
        dissipated_normal,
        dissipated_friction: t.dissipated,
    }
}

/// Work (J) done on a sub-contact over one step by a force going from `f_prev` to `f_new` along a
/// displacement `d`: the velocity-Verlet consistent trapezoid rule.
#[inline]
pub fn trapezoid_work(f_prev: Real, f_new: Real, d: Real) -> Real {
    0.5 * (f_prev + f_new) * d
}

/// The approach of the two bodies along the normal over this step (m): `-n.v dt` with the
/// mid-step relative velocity at the contact point, which is the displacement the forces of
/// velocity-Verlet actually work along. It differs from the change of overlap `h - h_prev` when a
/// sub-contact is born inside the step (its previous overlap is recorded as zero) or takes over
/// the overlap of another identity, and at second order when the bodies turn.
#[inline]
pub fn normal_approach(kin: &ContactKinematics) -> Real {
    -kin.normal.dot(&kin.relative_velocity) * kin.dt
}

/// A contact law as registered by a plugin.
pub struct ContactLawPlugin {
    /// Name used in scenarios (`law: "bilinear"`).
    pub name: &'static str,
    /// The crate that registers it: `origin: talus_core::origin!()`.
    pub origin: crate::registry::Origin,
    /// One line on what the law is, with its reference.
    pub summary: &'static str,
    /// Its parameters, in SI units.
    pub params: &'static [ParamSpec],
    /// Builds the law from checked parameters; may refuse combinations (with the reason).
    pub build: fn(&Params) -> Result<Box<dyn ContactLaw>, String>,
    /// A representative parameter set, in the units of `params`, for brick-like blocks (6 g,
    /// 31 x 15 x 8 mm) at dt = 1e-5 s: what the conformance suite (`tests/law_conformance.rs`)
    /// runs every registered law with. Parameters with a default may be left out.
    pub example: &'static [(&'static str, Real)],
}

impl ContactLawPlugin {
    /// The example parameters as a map, ready for [`build_law`].
    pub fn example_params(&self) -> std::collections::BTreeMap<String, Real> {
        self.example
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect()
    }
}

inventory::collect!(ContactLawPlugin);

/// Every registered contact law, sorted by name, or the error that names the crates of a name
/// registered twice. Read once and cached.
pub fn contact_laws() -> Result<&'static [&'static ContactLawPlugin], String> {
    static LAWS: std::sync::OnceLock<Result<Vec<&'static ContactLawPlugin>, String>> =
        std::sync::OnceLock::new();
    LAWS.get_or_init(|| {
        crate::registry::sorted_unique(
            "contact law",
            inventory::iter::<ContactLawPlugin>,
            |p| p.name,
            |p| p.origin,
        )
    })
    .as_deref()
    .map_err(Clone::clone)
}

/// The registered law called `name`, or an error that lists the known ones.
pub fn find_law(name: &str) -> Result<&'static ContactLawPlugin, String> {
    let laws = contact_laws()?;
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

/// The incremental tangential spring with a Coulomb cap shared by the laws (Cundall and Strack
/// 1979; the paper's tangential law): the force accumulates `-kt` times the relative tangential
/// displacement since the onset, turned with the contact frame as the normal turns (Hart et al.
/// 1988), and is capped at `mu fn`.
pub mod tangential {
    use super::{ContactKinematics, ContactState};
    use crate::{Real, Vector};

    /// One step of the tangential spring.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct TangentialStep {
        /// New tangential force on body `i` (N), in the tangent plane of the current normal.
        pub force: Vector,
        /// Elastic energy left in the spring (J): `|ft|^2 / (2 kt)`.
        pub stored: Real,
        /// Energy dissipated during the step (J): the trapezoid work of the bodies on the spring
        /// minus the change of stored energy (Coulomb sliding, and any energy the caller dropped
        /// by shrinking the spring with `spring_scale`).
        pub dissipated: Real,
    }

    /// Turns a stored tangential force into the tangent plane of the unit `normal`, keeping its
    /// magnitude (N); a force along the normal has no defined direction there and is dropped.
    pub fn rotate_into_plane(ft: Vector, normal: &Vector) -> Vector {
        let mag = ft.norm();
        if mag == 0.0 {
            return ft;
        }
        let projected = ft - normal * normal.dot(&ft);
        let pn = projected.norm();
        if pn > 0.0 {
            projected * (mag / pn)
        } else {
            Vector::zeros()
        }
    }

    /// Advances the spring of `state` (its `tangential_force` and `stored_tangential` as of the
    /// previous step) by one step of `kin`, with tangential stiffness `kt` (N/m, share already
    /// applied) and Coulomb cap `cap` (N, `mu fn` with the new normal force).
    ///
    /// `spring_scale` (in [0, 1]) multiplies the stored force before the increment: 1 for a
    /// constant stiffness; `kt_new / kt_old` when a stiffness that depends on the overlap has
    /// dropped, so that the spring's elastic energy `|ft|^2 / (2 kt)` cannot grow without work
    /// (Mindlin-type laws). The work of the step is the trapezoid of the force that acted over the
    /// first half of the step (the previous one, turned into the new plane) and the new one.
    pub fn spring_coulomb(
        kin: &ContactKinematics,
        state: &ContactState,
        kt: Real,
        spring_scale: Real,
        cap: Real,
    ) -> TangentialStep {
        let n = kin.normal;
        let acted = rotate_into_plane(state.tangential_force, &n);
        let start = if spring_scale == 1.0 {
            acted
        } else {
            acted * spring_scale
        };
        let v = kin.relative_velocity;
        let ds = (v - n * n.dot(&v)) * kin.dt;
        let trial = start - ds * kt;
        let t = trial.norm();
        let force = if t > cap { trial * (cap / t) } else { trial };
        let stored = if kt > 0.0 {
            force.norm_squared() / (2.0 * kt)
        } else {
            0.0
        };
        let work = -0.5 * (acted + force).dot(&ds);
        TangentialStep {
            force,
            stored,
            dissipated: work - (stored - state.stored_tangential),
        }
    }
}

/// Helpers for viscous (dashpot) normal forces `c dh/dt`, which velocity-Verlet samples at whole
/// steps although the relative velocity is known at mid-step.
pub mod damping {
    use super::ContactKinematics;
    use crate::Real;

    /// Rate of growth of the overlap (m/s) at the current time, from the mid-step normal relative
    /// velocity `-n.v` of this step and, when the sub-contact existed at the previous step, that
    /// of the previous step (`previous_mid_rate`), extrapolated by half a step:
    /// `r + (r - r_prev) / 2`. The backward value alone lags half a step, which biases the
    /// restitution at first order in `omega dt`. Returns (rate now, mid-step rate to keep).
    pub fn overlap_rate(kin: &ContactKinematics, previous_mid_rate: Option<Real>) -> (Real, Real) {
        let mid = -kin.normal.dot(&kin.relative_velocity);
        let now = match previous_mid_rate {
            Some(prev) => mid + 0.5 * (mid - prev),
            None => mid,
        };
        (now, mid)
    }

    /// Weight (pure number) of a damping force on the first step of a sub-contact, so that the
    /// impulse velocity-Verlet gives it (the force times dt, spread over the half steps around
    /// the current time) equals that of a force growing as `(t - t_touch)^exponent` from the
    /// instant of first touch inside the step: `(phi + 1/2)^(p+1) / ((p+1) phi^p)`, with `phi`
    /// the fraction of the step since the touch, `overlap / (rate dt)`, at most 1 (a sub-contact
    /// born with more overlap, from another identity, counts as touching since the last step).
    /// `exponent` is 0 for a linear dashpot (a force that jumps on at the touch), 1/4 for
    /// Hertzian damping `~ h^(1/4) dh/dt`. Without it the restitution would depend on where the
    /// touch falls within the step, at first order in dt. 1 when the overlap does not grow.
    pub fn onset_weight(kin: &ContactKinematics, mid_rate: Real, exponent: Real) -> Real {
        if !(mid_rate > 0.0) || !(kin.overlap > 0.0) {
            return 1.0;
        }
        let phi = (kin.overlap / (mid_rate * kin.dt)).min(1.0);
        let p1 = exponent + 1.0;
        (phi + 0.5).powf(p1) / (p1 * phi.powf(exponent))
    }

    /// The factor (pure number, >= 1) by which a law inflates its largest stiffness in
    /// [`super::ContactLaw::max_stiffness`] to account for viscous damping of ratio `zeta` on one
    /// point: the central-difference (velocity-Verlet) stability limit of a damped oscillator is
    /// `dt < (2 / omega) (sqrt(1 + zeta^2) - zeta)` (Belytschko, Liu and Moran 2000, sec. 6.3), so
    /// the stiffness that gives the same limit undamped is `k / (sqrt(1 + zeta^2) - zeta)^2`.
    /// The solver's bound puts four points in phase on a body: their damping ratio is `2 zeta`,
    /// which is what this factor uses.
    pub fn stability_factor(zeta: Real) -> Real {
        let z = 2.0 * zeta.max(0.0);
        let s = (1.0 + z * z).sqrt() - z;
        1.0 / (s * s)
    }
}
