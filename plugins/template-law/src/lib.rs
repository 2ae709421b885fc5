//! TEMPLATE contact-law plugin: the linear-hysteretic normal part and the law of that name (the
//! part with the core's `coulomb-spring` tangential part), a real law kept short so that it can
//! be copied as the start of a new one (see `docs/plugins.md` and `docs/contact-models.md`).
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
//! Tangential: not this crate's job. The law composes the part with the core's `coulomb-spring`
//! ([`talus_core::law::tangential::CoulombSpring`]): `kt = kt_over_kn kn`, capped at `mu f`.
//!
//! Energy: the stored normal energy is what the unloading line would give back, `f^2 / (2 ku)`;
//! the dissipation is the trapezoid work `(f_prev + f_new) / 2` times the normal approach
//! ([`talus_core::law::normal_approach`]) minus the change of stored energy.
//!
//! History: `ContactState::extra[0]` holds `h0` (m); a new sub-contact starts with `h0 = 0`.

use talus_core::law::{ContactKinematics, ContactLawPlugin, ContactState, NormalStep};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::parts::{NormalPart, NormalPartPlugin, PartInfo, SearchRange};
use talus_core::Real;

/// The linear-hysteretic normal part, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearHysteretic {
    /// Loading stiffness (N/m) of one sub-contact point.
    pub kn: Real,
    /// Unloading stiffness (N/m): `kn / e^2`.
    pub ku: Real,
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
];

impl LinearHysteretic {
    /// Builds the law from parameters checked against [`PARAMS`].
    pub fn from_params(p: &Params) -> Self {
        let (kn, e) = (p.get("kn"), p.get("e"));
        LinearHysteretic {
            kn,
            ku: kn / (e * e),
        }
    }
}

impl NormalPart for LinearHysteretic {
    fn step(&self, kin: &ContactKinematics, st: &ContactState) -> NormalStep {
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
        // The force, the elastic energy a full unloading returns, the part's history and the
        // stiffness a tangential part scales with. The model books the dissipation (trapezoid
        // work minus the change of stored energy) and writes the state.
        NormalStep {
            force: f,
            stored: f * f / (2.0 * ku),
            extra: [h0, 0.0],
            stiffness: kn,
        }
    }

    /// The stiffest line a point shows (N/m): the unloading one.
    fn max_stiffness(&self) -> Real {
        self.ku
    }

    /// The loading stiffness (N/m), which `kt_over_kn` multiplies.
    fn reference_stiffness(&self) -> Real {
        self.kn
    }

    /// `sqrt(kn / ku) = e`, whatever the mass and the speed.
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some((self.kn / self.ku).sqrt())
    }
}

// The registrations: the part (name, summary, parameters, the example parameters the
// conformance suite runs it with, builder) and the law, a composition of parts by name.
talus_core::inventory::submit! {
    NormalPartPlugin {
        info: PartInfo {
            name: "linear-hysteretic",
            origin: talus_core::origin!(),
            summary: "TEMPLATE part: linear loading kn, unloading kn / e^2 (constant restitution \
                      e, Walton-Braun linear form)",
            params: PARAMS,
            example: &[("kn", 1e5), ("e", 0.728)],
            search: &[
                SearchRange { name: "kn", low: 1e4, high: 1e6, log: true },
                SearchRange { name: "e", low: 0.05, high: 1.0, log: false },
            ],
        },
        build: |p| Ok(Box::new(LinearHysteretic::from_params(p))),
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "linear-hysteretic",
        origin: talus_core::origin!(),
        summary: "TEMPLATE law: linear loading kn, unloading kn / e^2 (constant restitution e, \
                  Walton-Braun linear form); tangential spring kt = kt_over_kn kn capped by mu fn",
        normal: "linear-hysteretic",
        tangential: "coulomb-spring",
        rolling: None,
    }
}

/// Call once from `plugins/talus-plugins` so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_core::law::tangential::CoulombSpring;
    use talus_core::law::ContactLaw;
    use talus_core::model::ContactModel;

    fn law(e: Real) -> ContactModel {
        let part = LinearHysteretic {
            kn: 1e5,
            ku: 1e5 / (e * e),
        };
        let spring = CoulombSpring {
            kt_over_kn: 0.42,
            mu: 0.46,
        };
        ContactModel::new(Box::new(part), Box::new(spring), None)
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
