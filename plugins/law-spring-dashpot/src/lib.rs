//! The linear spring-dashpot law (Cundall and Strack 1979), the common DEM baseline.
//!
//! Normal: `fn = max(0, kn h + c dh/dt)`, a linear spring and a viscous dashpot in parallel,
//! never attractive. The dashpot coefficient is `c = 2 zeta sqrt(m_eff kn)`, with `m_eff` the
//! pair's effective mass (kinematics) and the damping ratio `zeta = -ln e / sqrt(pi^2 + ln^2 e)`
//! from the target coefficient of restitution `e` (rebound over impact speed) of the *unclamped*
//! oscillator, whose contact would end when `h` returns to zero.
//!
//! The clamp `fn >= 0` ends the contact earlier, when the force vanishes, and the rebound is then
//! faster: a single-point impact rebounds at `exp(-2 zeta acos(zeta) / sqrt(1 - zeta^2))` times
//! the impact speed (Schwager and Poeschel 2007, Granular Matter 9:465), 0.743 for `e` = 0.728,
//! 0.25 for `e` = 0.1 (never below `exp(-2)` = 0.135 with this `zeta`). That is what
//! [`ContactLaw::predicted_restitution`] returns. Like `e` it does not depend on mass or speed.
//!
//! Multi-point contacts: every point uses the *pair's* effective mass and the point's own
//! (shared or not) stiffness. N points in phase, with full stiffness (`share_stiffness: false`)
//! or with `kn / N` each (`share_stiffness: true`), sum to a damping ratio `sqrt(N) zeta` for the
//! pair: a brick falling flat on four points rebounds slower than a single point with the same
//! `e` (for `e` = 0.728: `zeta` 0.10 becomes 0.20, rebound 0.57 instead of 0.74).
//!
//! Tangential: the core's incremental spring [`talus_core::law::tangential`] with `kt =
//! kt_over_kn kn`, capped by Coulomb at `mu fn` (the `coulomb-spring` part); no tangential
//! dashpot. This crate registers the normal part `spring-dashpot` and the law
//! `spring-dashpot`, their composition.
//!
//! Energy: the stored energy is the spring's `kn h^2 / 2`; the dissipation is the trapezoid work
//! `(f_prev + f_new) / 2` times the approach `-n.v dt` ([`talus_core::law::normal_approach`])
//! minus its change. It includes the spring energy left when the clamp
//! cuts the force before `h` returns to zero.
//!
//! Time integration: the dashpot needs `dh/dt` now, where velocity-Verlet gives the relative
//! velocity at mid-step; the law extrapolates it by half a step and, on the first step of a
//! contact, weights the dashpot force by the part of the kick interval the contact covers (see
//! [`talus_core::law::damping`]). Both keep the restitution independent of where the touch falls
//! within the step, to second order in dt.

use talus_core::law::{damping, ContactKinematics, ContactLawPlugin, ContactState, NormalStep};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::parts::{NormalPart, NormalPartPlugin, PartInfo, SearchRange};
use talus_core::Real;

/// The spring-dashpot normal part, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringDashpot {
    /// Normal spring stiffness (N/m) per sub-contact point.
    pub kn: Real,
    /// Target coefficient of restitution of the unclamped oscillator (pure number, in (0, 1]):
    /// sets the damping ratio.
    pub e: Real,
    /// Damping ratio (pure number) of one point: `-ln e / sqrt(pi^2 + ln^2 e)`.
    pub zeta: Real,
}

/// Parameter declarations of the spring-dashpot law.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "kn",
        unit: "N/m",
        meaning: "normal spring stiffness per point",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "e",
        unit: "1",
        meaning: "target restitution (rebound / impact speed) of the unclamped spring-dashpot, \
                  sets zeta = -ln e / sqrt(pi^2 + ln^2 e); with fn >= 0 one point rebounds at \
                  exp(-2 zeta acos(zeta) / sqrt(1 - zeta^2)), a little more",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
];

/// Damping ratio (pure number) of a linear spring-dashpot whose unclamped restitution is `e`.
pub fn damping_ratio(e: Real) -> Real {
    let l = e.ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Rebound over impact speed (pure number) of a linear spring-dashpot of damping ratio `zeta`
/// (< 1) whose force is clamped at zero: the contact ends when the force vanishes, at phase
/// `2 acos(zeta)` of the damped oscillation.
pub fn clamped_restitution(zeta: Real) -> Real {
    if zeta <= 0.0 {
        return 1.0;
    }
    (-2.0 * zeta * zeta.acos() / (1.0 - zeta * zeta).sqrt()).exp()
}

impl SpringDashpot {
    /// Builds the law from checked parameters.
    pub fn from_params(p: &Params) -> Self {
        let e = p.get("e");
        SpringDashpot {
            kn: p.get("kn"),
            e,
            zeta: damping_ratio(e),
        }
    }
}

impl NormalPart for SpringDashpot {
    fn step(&self, kin: &ContactKinematics, st: &ContactState) -> NormalStep {
        let k = self.kn * kin.stiffness_share;
        let h = kin.overlap;

        // extra[0]: the mid-step overlap rate of the previous step; extra[1] > 0: it exists.
        let seen = st.extra[1] > 0.0;
        let (rate, mid_rate) = damping::overlap_rate(kin, seen.then_some(st.extra[0]));
        let weight = if seen {
            1.0
        } else {
            damping::onset_weight(kin, mid_rate, 0.0)
        };
        let c = 2.0 * self.zeta * (kin.effective_mass * k).sqrt();
        let fn_new = (k * h + weight * c * rate).max(0.0);
        NormalStep {
            force: fn_new,
            stored: 0.5 * k * h * h,
            extra: [mid_rate, 1.0],
            stiffness: k,
        }
    }

    /// `kn`, inflated by the dashpot's effect on the stability limit
    /// ([`damping::stability_factor`]) (N/m).
    fn max_stiffness(&self) -> Real {
        self.kn * damping::stability_factor(self.zeta)
    }

    /// `kn` (N/m).
    fn reference_stiffness(&self) -> Real {
        self.kn
    }

    fn damping_factor(&self) -> Real {
        damping::stability_factor(self.zeta)
    }

    /// The clamped rebound `exp(-2 zeta acos(zeta) / sqrt(1 - zeta^2))`, whatever the mass and
    /// speed (a linear law has no intrinsic scale).
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some(clamped_restitution(self.zeta))
    }
}

talus_core::inventory::submit! {
    NormalPartPlugin {
        info: PartInfo {
            name: "spring-dashpot",
            origin: talus_core::origin!(),
            summary: "linear spring kn and dashpot 2 zeta sqrt(m kn) (zeta from the restitution \
                      e), never attractive (Cundall and Strack 1979)",
            params: PARAMS,
            example: &[("kn", 1e5), ("e", 0.728)],
            search: &[
                SearchRange { name: "kn", low: 1e4, high: 1e6, log: true },
                SearchRange { name: "e", low: 0.05, high: 1.0, log: false },
            ],
        },
        build: |p| Ok(Box::new(SpringDashpot::from_params(p))),
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "spring-dashpot",
        origin: talus_core::origin!(),
        summary: "linear spring kn and dashpot 2 zeta sqrt(m kn) (zeta from the restitution e), \
                  never attractive; tangential spring kt = kt_over_kn kn capped by mu fn",
        normal: "spring-dashpot",
        tangential: "coulomb-spring",
        rolling: None,
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_core::law::ContactLaw;
    use talus_core::Vector;

    #[test]
    fn damping_ratio_inverts_the_unclamped_restitution() {
        for e in [0.1, 0.5, 0.728, 0.99] {
            let z: Real = damping_ratio(e);
            // Unclamped: e = exp(-zeta pi / sqrt(1 - zeta^2)).
            let back = (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
            assert!((back - e).abs() < 1e-12, "{e}: {back}");
            assert!(clamped_restitution(z) > e);
        }
        assert_eq!(damping_ratio(1.0), 0.0);
        assert!((clamped_restitution(damping_ratio(0.728)) - 0.7430).abs() < 1e-4);
    }

    /// A fine integration of the clamped 1-DOF impact (midpoint steps of 1e-5 of the natural
    /// time) matches the closed form of the rebound.
    #[test]
    fn closed_form_matches_a_fine_integration() {
        let (m, k, zeta): (Real, Real, Real) = (1.0, 1.0, damping_ratio(0.5));
        let c = 2.0 * zeta * (m * k).sqrt();
        let (mut x, mut v, dt): (Real, Real, Real) = (0.0, 1.0, 1e-5);
        loop {
            // x is the overlap, v its rate; RK2 (midpoint) is enough at this resolution.
            let a = |x: Real, v: Real| -((k * x + c * v).max(0.0)) / m;
            let (xm, vm) = (x + 0.5 * dt * v, v + 0.5 * dt * a(x, v));
            x += dt * vm;
            v += dt * a(xm, vm);
            if v < 0.0 && (x <= 0.0 || k * x + c * v <= 0.0) {
                break;
            }
        }
        assert!((-v - clamped_restitution(zeta)).abs() < 1e-4, "{}", -v);
    }

    #[test]
    fn force_is_never_attractive_and_stored_energy_is_the_spring_energy() {
        let part = SpringDashpot {
            kn: 1e5,
            e: 0.3,
            zeta: damping_ratio(0.3),
        };
        let spring = talus_core::law::tangential::CoulombSpring {
            kt_over_kn: 0.42,
            mu: 0.46,
        };
        let law = talus_core::model::ContactModel::new(Box::new(part), Box::new(spring), None);
        let mut st = ContactState::default();
        let kin = |h: Real, vn: Real| ContactKinematics {
            overlap: h,
            normal: Vector::y(),
            relative_velocity: Vector::new(0.0, vn, 0.0),
            dt: 1e-5,
            effective_mass: 1e-2,
            ..ContactKinematics::head_on(h, vn)
        };
        let f0 = law.respond(&kin(1e-5, -1.0), &mut st).force.y;
        let stored0 = st.stored_normal;
        // Separation at small overlap (the velocity makes the approach the change of overlap):
        // the dashpot would pull; the force is clamped.
        let r = law.respond(&kin(0.9e-5, 0.1), &mut st);
        assert_eq!(r.force.y, 0.0);
        assert!((st.stored_normal - 0.5 * 1e5 * 0.81e-10).abs() < 1e-20);
        // Dissipation is the trapezoid work minus the change of stored energy.
        let work = 0.5 * (f0 + 0.0) * (0.9e-5 - 1e-5);
        let expected = work - (st.stored_normal - stored0);
        assert!((r.dissipated_normal - expected).abs() < 1e-15);
    }
}
