//! TEMPLATE contact-law plugin: the linear-hysteretic law, a real law kept short so that it can
//! be copied as the start of a new one (see `docs/plugins.md`).
//!
//! Normal (Walton and Braun 1986, linear form): the force follows the loading line `kn h` while
//! the overlap `h` grows past its largest value, and the steeper unloading line
//! `ku (h - h0)` otherwise, with `ku = kn / e^2` and `h0` the overlap at which that line reaches
//! zero (the plastic overlap): `f = max(0, min(kn h, ku (h - h0)))`. On the loading line `h0` is
//! moved to `h (1 - kn / ku)`, so that the unloading line passes through the current point. A
//! single head-on impact then loads with `kn`, gives back `kn / ku` of the energy on the
//! unloading line, and rebounds at `e = sqrt(kn / ku)` times the impact speed, whatever the
//! mass and the speed: that is [`ContactLaw::predicted_restitution`].
//!
//! Tangential: the core's incremental spring [`talus_core::law::tangential::spring_coulomb`]
//! with `kt = kt_over_kn kn`, capped by Coulomb at `mu f`.
//!
//! Energy: the stored normal energy is what the unloading line would give back, `f^2 / (2 ku)`;
//! the dissipation is the trapezoid work `(f_prev + f_new) / 2` times the normal approach
//! ([`talus_core::law::normal_approach`]) minus the change of stored energy.
//!
//! History: `ContactState::extra[0]` holds `h0` (m); a new sub-contact starts with `h0 = 0`.

use talus_core::law::{
    conclude, tangential, ContactKinematics, ContactLaw, ContactLawPlugin, ContactResponse,
    ContactState, NormalStep,
};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::Real;

/// Parameters of the linear-hysteretic law, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearHysteretic {
    /// Loading stiffness (N/m) of one sub-contact point.
    pub kn: Real,
    /// Unloading stiffness (N/m): `kn / e^2`.
    pub ku: Real,
    /// Tangential stiffness over loading stiffness (pure number).
    pub kt_over_kn: Real,
    /// Coulomb friction coefficient (pure number).
    pub mu: Real,
}

/// Parameter declarations: what `talus plugins` prints and what scenarios are checked against.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "kn",
        unit: "N/m",
        meaning: "loading stiffness per point",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "e",
        unit: "1",
        meaning:
            "coefficient of restitution (rebound / impact speed); unloading stiffness kn / e^2",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
    ParamSpec {
        name: "kt_over_kn",
        unit: "1",
        meaning: "tangential / loading stiffness",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "mu",
        unit: "1",
        meaning: "Coulomb friction coefficient",
        domain: Domain::NON_NEGATIVE,
        default: None,
    },
];

impl LinearHysteretic {
    /// Builds the law from parameters checked against [`PARAMS`].
    pub fn from_params(p: &Params) -> Self {
        let (kn, e) = (p.get("kn"), p.get("e"));
        LinearHysteretic {
            kn,
            ku: kn / (e * e),
            kt_over_kn: p.get("kt_over_kn"),
            mu: p.get("mu"),
        }
    }
}

impl ContactLaw for LinearHysteretic {
    fn respond(&self, kin: &ContactKinematics, st: &mut ContactState) -> ContactResponse {
        let (kn, ku) = (self.kn * kin.stiffness_share, self.ku * kin.stiffness_share);
        let h = kin.overlap;
        let mut h0 = st.extra[0];
        let unloading = ku * (h - h0);
        let f = if unloading >= kn * h {
            // On the loading line: move the unloading line through the current point.
            h0 = h * (1.0 - kn / ku);
            kn * h
        } else {
            unloading.max(0.0)
        };
        // The elastic energy a full unloading returns, and the law's history.
        let normal = NormalStep {
            force: f,
            stored: f * f / (2.0 * ku),
            extra: [h0, 0.0],
        };
        let t = tangential::spring_coulomb(kin, st, self.kt_over_kn * kn, 1.0, self.mu * f);
        // Books the dissipation (trapezoid work minus the change of stored energy), writes the
        // state, returns the force.
        conclude(kin, st, normal, t)
    }

    /// The stiffest line a point shows (N/m): the unloading one, or the tangential spring.
    fn max_stiffness(&self) -> Real {
        self.ku.max(self.kt_over_kn * self.kn)
    }

    /// `sqrt(kn / ku) = e`, whatever the mass and the speed.
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some((self.kn / self.ku).sqrt())
    }

    fn friction_coefficient(&self) -> Option<Real> {
        Some(self.mu)
    }
}

// The registration: the name scenarios use, a one-line summary, the parameters, the builder and
// the example parameters the conformance suite (tests/law_conformance.rs) runs the law with.
talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "linear-hysteretic",
        origin: talus_core::origin!(),
        summary: "TEMPLATE law: linear loading kn, unloading kn / e^2 (constant restitution e, \
                  Walton-Braun linear form); tangential spring kt = kt_over_kn kn capped by mu fn",
        params: PARAMS,
        build: |p| Ok(Box::new(LinearHysteretic::from_params(p))),
        example: &[("kn", 1e5), ("e", 0.728), ("kt_over_kn", 0.42), ("mu", 0.46)],
    }
}

/// Call once from `plugins/talus-plugins` so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(e: Real) -> LinearHysteretic {
        LinearHysteretic {
            kn: 1e5,
            ku: 1e5 / (e * e),
            kt_over_kn: 0.42,
            mu: 0.46,
        }
    }

    fn kin(h: Real, approach_speed: Real) -> ContactKinematics {
        ContactKinematics {
            effective_mass: 6e-3,
            ..ContactKinematics::head_on(h, -approach_speed)
        }
    }

    /// Loading then unloading: the force follows kn h up, ku (h - h0) down, reaches zero at
    /// h0 = h_max (1 - e^2), and the energy given back is e^2 of the work of loading.
    #[test]
    fn loading_and_unloading_lines() {
        let l = law(0.5);
        let mut st = ContactState::default();
        let dh = 1e-6;
        let mut loading_work = 0.0;
        let mut f_prev = 0.0;
        for k in 1..=10 {
            let r = l.respond(&kin(k as Real * dh, dh / 1e-5), &mut st);
            assert!((r.force.y - 1e5 * k as Real * dh).abs() < 1e-9);
            loading_work += 0.5 * (f_prev + r.force.y) * dh;
            f_prev = r.force.y;
        }
        let h0 = 10.0 * dh * (1.0 - 0.25);
        assert!((st.extra[0] - h0).abs() < 1e-15);
        let mut given_back = 0.0;
        let mut h = 10.0 * dh;
        while st.normal_force > 0.0 {
            h -= 0.1 * dh;
            let r = l.respond(&kin(h, -0.1 * dh / 1e-5), &mut st);
            if h > h0 {
                assert!((r.force.y - 4e5 * (h - h0)).abs() < 1e-6);
            }
            given_back += 0.5 * (f_prev + r.force.y) * 0.1 * dh;
            f_prev = r.force.y;
        }
        assert!(
            (given_back / loading_work - 0.25).abs() < 1e-6,
            "{}",
            given_back / loading_work
        );
    }

    #[test]
    fn predicted_restitution_is_e() {
        assert!((law(0.728).predicted_restitution(1.0, 1.0).unwrap() - 0.728).abs() < 1e-12);
    }
}
