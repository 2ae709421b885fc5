//! Contact laws: the force of one sub-contact from its kinematics and history.
//!
//! A law sees one sub-contact at a time. The solver hands it the current overlap, normal and
//! relative velocity with the sub-contact's [`ContactState`] (zero when the identity is new); the
//! law updates the state and returns the force and the energy it moved in this step. The solver
//! itself books the energy of sub-contacts that end (see [`crate::energy`]).
//!
//! Laws are usually compositions of parts (normal, tangential, rolling, twisting), see
//! [`crate::parts`] and [`crate::model`].

use crate::{Real, Vector};
use serde::{Deserialize, Serialize};

pub use crate::model::{build_law, contact_laws, find_law, ContactLawPlugin};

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
    /// Radii of curvature of the two features at the point (m): the sweeping radius of the
    /// shape for a vertex or an edge of a sphero-polyhedron, `Real::INFINITY` for a face (flat).
    /// See [`ContactKinematics::effective_radius`].
    pub radii: [Real; 2],
    /// Factor on the stiffnesses: 1 (the paper's model, full stiffness at every point) or
    /// 1/N to share it among the N active points of this body pair at the previous step.
    pub stiffness_share: Real,
    /// Angular velocity of body `i` minus that of body `j` (rad/s, world frame), at mid-step
    /// like `relative_velocity`: the relative rotation over this step is this times `dt`.
    pub relative_angular_velocity: Vector,
    /// Branch vectors (m): the contact point minus the centre of mass of body `i`, of body `j`.
    pub branches: [Vector; 2],
    /// Effective rotational inertia of the pair (kg m^2): `1 / (1/I_i + 1/I_j)` with each body's
    /// smallest principal moment (a support counts as infinitely heavy). What a rolling part
    /// needs to keep a moment from reversing the relative rotation within one step; 0 when the
    /// solver does not compute it (the pair's model has no rolling or twisting part).
    pub rotational_inertia: Real,
}

impl ContactKinematics {
    /// A head-on sub-contact along +y, for driving a law by hand in its unit tests: overlap `h`
    /// (m), normal relative velocity `vn` of body `i` (m/s, negative while approaching),
    /// dt = 1e-5 s, unit effective mass (kg), 1 mm radii, full stiffness, no rotation, branch
    /// vectors of 1 mm along the normal, unit rotational inertia (kg m^2).
    pub fn head_on(overlap: Real, normal_velocity: Real) -> Self {
        ContactKinematics {
            overlap,
            normal: Vector::y(),
            relative_velocity: Vector::new(0.0, normal_velocity, 0.0),
            dt: 1e-5,
            effective_mass: 1.0,
            radii: [0.001, 0.001],
            stiffness_share: 1.0,
            relative_angular_velocity: Vector::zeros(),
            branches: [Vector::y() * -0.001, Vector::y() * 0.001],
            rotational_inertia: 1.0,
        }
    }

    /// The reduced radius of curvature `R* = 1 / (1/r_i + 1/r_j)` (m) of the two features: a
    /// face (infinite radius) adds no curvature, so a vertex or an edge of radius `r` on a face
    /// gives `R* = r`, two vertices or edges `r_i r_j / (r_i + r_j)`, two faces infinity. A zero
    /// radius (an unrounded feature) counts as flat too, as an infinite one: a law caps the
    /// result (`radius_max` of Hertz).
    #[inline]
    pub fn effective_radius(&self) -> Real {
        let curvature = |r: Real| if r > 0.0 { 1.0 / r } else { 0.0 };
        1.0 / (curvature(self.radii[0]) + curvature(self.radii[1]))
    }

    /// The relative rolling angular velocity (rad/s): the part of
    /// `relative_angular_velocity` in the tangent plane (Iwashita and Oda 1998). It vanishes
    /// when the two bodies turn together, whatever their radii.
    #[inline]
    pub fn rolling_angular_velocity(&self) -> Vector {
        let w = self.relative_angular_velocity;
        w - self.normal * self.normal.dot(&w)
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
    /// Moment on body `i` (N m) of the rolling part, about the contact point; zero without
    /// one (and then not written: checkpoints of laws without rolling keep their format).
    #[serde(default, skip_serializing_if = "is_zero_vector")]
    pub rolling_moment: Vector,
    /// Elastic energy stored in the rolling spring (J).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stored_rolling: Real,
}

fn is_zero_vector(v: &Vector) -> bool {
    v.iter().all(|x| x.to_bits() == 0)
}

fn is_zero(x: &Real) -> bool {
    x.to_bits() == 0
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
    /// Moment on body `i` (N m) about the contact point, beyond that of `force`; body `j` gets
    /// the opposite. Zero for a law without rolling or twisting resistance.
    pub moment: Vector,
    /// Energy dissipated by rolling and twisting resistance during this step (J).
    pub dissipated_rolling: Real,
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

    /// Whether the law returns moments (a rolling or twisting part): the solver then gives it
    /// [`ContactKinematics::rotational_inertia`] and adds its moments to the torques.
    fn has_moment(&self) -> bool {
        false
    }

    /// The rolling resistance coefficient `mu_r` (pure number): the ratio of the rolling moment
    /// to `R* fn` while a point rolls; `None` without one. The conformance suite uses it.
    fn rolling_coefficient(&self) -> Option<Real> {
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
    /// The normal stiffness of the point now (N/m, share applied): what a tangential part of
    /// stiffness `kt_over_kn` times the normal one multiplies.
    pub stiffness: Real,
}

/// Ends one step of a law the way every law must for the energy budget to close: books as
/// normal dissipation the trapezoid work of the normal force on the mid-step approach minus the
/// change of stored energy, writes the sub-contact's new state and returns the force on body `i`
/// (normal plus tangential, N) with the energies dissipated in the step (J). The rolling history
/// is kept as it was: a rolling part writes its own.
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
        ..*st
    };
    ContactResponse {
        force: kin.normal * normal.force + t.force,
        dissipated_normal,
        dissipated_friction: t.dissipated,
        moment: Vector::zeros(),
        dissipated_rolling: 0.0,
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

/// The incremental tangential spring with a Coulomb cap shared by the laws (Cundall and Strack
/// 1979; the paper's tangential law): the force accumulates `-kt` times the relative tangential
/// displacement since the onset, turned with the contact frame as the normal turns (Hart et al.
/// 1988), and is capped at `mu fn`.
pub mod tangential {
    use super::{ContactKinematics, ContactState, NormalStep};
    use crate::params::{Domain, ParamSpec, Params};
    use crate::parts::{PartInfo, TangentialPart, TangentialPartPlugin};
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

    /// The tangential part `coulomb-spring`: [`spring_coulomb`] with a stiffness proportional to
    /// the normal part's, `kt = kt_over_kn` times [`NormalStep::stiffness`], capped at `mu fn`.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct CoulombSpring {
        /// Tangential over normal stiffness (pure number).
        pub kt_over_kn: Real,
        /// Coulomb friction coefficient (pure number).
        pub mu: Real,
    }

    /// The friction coefficient as every tangential part declares it (one shared parameter).
    pub const MU: ParamSpec = ParamSpec {
        name: "mu",
        unit: "1",
        meaning: "Coulomb friction coefficient",
        domain: Domain::NON_NEGATIVE,
        default: None,
    };

    impl TangentialPart for CoulombSpring {
        #[inline]
        fn step(
            &self,
            kin: &ContactKinematics,
            st: &ContactState,
            n: &NormalStep,
        ) -> TangentialStep {
            spring_coulomb(
                kin,
                st,
                self.kt_over_kn * n.stiffness,
                1.0,
                self.mu * n.force,
            )
        }

        fn max_stiffness(&self, normal_reference: Real) -> Real {
            self.kt_over_kn * normal_reference
        }

        fn friction_coefficient(&self) -> Option<Real> {
            Some(self.mu)
        }
    }

    inventory::submit! {
        TangentialPartPlugin {
            info: PartInfo {
                name: "coulomb-spring",
                origin: crate::origin!(),
                summary: "incremental tangential spring kt = kt_over_kn kn (kn the normal part's \
                          stiffness now), turned with the contact frame, capped by mu fn \
                          (Cundall and Strack 1979)",
                params: &[
                    ParamSpec {
                        name: "kt_over_kn",
                        unit: "1",
                        meaning: "tangential / normal stiffness",
                        domain: Domain::POSITIVE,
                        default: None,
                    },
                    MU,
                ],
                example: &[("kt_over_kn", 0.42), ("mu", 0.46)],
                search: &[
                    crate::parts::SearchRange { name: "kt_over_kn", low: 0.05, high: 1.2, log: false },
                    crate::parts::SearchRange { name: "mu", low: 0.05, high: 1.5, log: false },
                ],
            },
            build: |p: &Params| {
                Ok(Box::new(CoulombSpring { kt_over_kn: p.get("kt_over_kn"), mu: p.get("mu") }))
            },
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
