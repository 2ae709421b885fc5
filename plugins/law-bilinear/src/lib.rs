//! The contact law of Richefeu et al. (2012) and Mollon et al. (2012), used in the paper.
//!
//! Normal: while the overlap `h` grows the force grows by `kn dh` (incremental loading); while it
//! shrinks the force is `en2 kn h`, a line through the origin, so that at the turning point the
//! force drops. Loading to `h_m` stores `kn h_m^2 / 2` and unloading returns `en2 kn h_m^2 / 2`:
//! `en2` is the ratio of returned to stored work and the rebound speed is `sqrt(en2)` times the
//! impact speed. No viscosity, no global damping.
//!
//! Tangential: an incremental elastic spring `kt` on the relative tangential displacement since
//! the onset, capped by Coulomb at `mu fn`; the stored force is turned with the contact frame as the
//! normal turns (its magnitude kept). That is the core's `coulomb-spring` tangential part: this
//! crate registers the normal part `bilinear` and the law `bilinear`, their composition.
//!
//! Energy: the work of the bodies on the contact over a step is the trapezoid of the forces times
//! the relative displacement, along the normal the approach `-n.v dt`
//! ([`talus_core::law::normal_approach`]: what the kicks of velocity-Verlet work along, also in
//! the step where a sub-contact is born with less, or more, overlap than the approach); the
//! stored energy is what a full unloading would return, `(en2 kn h)^2 /
//! (2 en2 kn)` in the normal direction and `|ft|^2 / (2 kt)` in the spring; the rest is dissipated.

use talus_core::law::{ContactKinematics, ContactLawPlugin, ContactState, NormalStep};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::parts::{NormalPart, NormalPartPlugin, PartInfo, SearchRange};
use talus_core::Real;

/// The bilinear normal part, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bilinear {
    /// Normal loading stiffness (N/m), per sub-contact point.
    pub kn: Real,
    /// Energy restitution: unloading stiffness over loading stiffness, in (0, 1].
    pub en2: Real,
}

/// Parameter declarations of the bilinear normal part.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec { name: "kn", unit: "N/m", meaning: "normal loading stiffness per point", domain: Domain::POSITIVE, default: None },
    ParamSpec {
        name: "en2",
        unit: "1",
        meaning: "energy restitution: unloading / loading stiffness (rebound speed = sqrt(en2) impact speed)",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
];

impl Bilinear {
    /// Builds the part from checked parameters.
    pub fn from_params(p: &Params) -> Self {
        Bilinear {
            kn: p.get("kn"),
            en2: p.get("en2"),
        }
    }
}

/// Turns a stored tangential force into the tangent plane of the new normal, keeping its size
/// (N); the shared helper of the core, kept here under its old name.
pub use talus_core::law::tangential::rotate_into_plane;

impl NormalPart for Bilinear {
    fn step(&self, kin: &ContactKinematics, st: &ContactState) -> NormalStep {
        let kn = self.kn * kin.stiffness_share;
        let h = kin.overlap;

        // Normal: incremental loading, unloading on the line en2 kn h. Whether the overlap grows
        // *now* is judged from its rate extrapolated to the current time, dh + (dh - dh_prev)/2:
        // the backward difference alone lags half a step, which switches branches late and
        // biases the restitution by about (1 - en2) (omega dt)^2 / 2.
        let dh = h - st.overlap;
        let fn_prev = st.normal_force;
        let seen = st.extra[1] > 0.0;
        let rate = if seen {
            dh + 0.5 * (dh - st.extra[0])
        } else {
            dh
        };
        let fn_new = if rate >= 0.0 {
            fn_prev + kn * dh
        } else {
            (fn_prev + kn * dh.max(0.0)).min(self.en2 * kn * h)
        };
        // What a full unloading from (h, fn) returns: along the line en2 kn h if the force is on
        // or above it; from below it (after a change of law or of stiffness share) the force
        // stays at fn down to the line, then follows it.
        let line = self.en2 * kn * h;
        let stored_n = if fn_new >= line {
            0.5 * line * h
        } else {
            fn_new * h - fn_new * fn_new / (2.0 * self.en2 * kn)
        };
        NormalStep {
            force: fn_new,
            stored: stored_n,
            extra: [dh, 1.0],
            stiffness: kn,
        }
    }

    fn max_stiffness(&self) -> Real {
        self.kn
    }

    fn reference_stiffness(&self) -> Real {
        self.kn
    }

    /// `sqrt(en2)`, whatever the mass and speed: the law is rate-independent and returns `en2`
    /// of the work stored on loading.
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some(self.en2.sqrt())
    }
}

talus_core::inventory::submit! {
    NormalPartPlugin {
        info: PartInfo {
            name: "bilinear",
            origin: talus_core::origin!(),
            summary: "Richefeu et al. (2012): incremental loading kn, unloading on the line en2 kn h",
            params: PARAMS,
            example: &[("kn", 1e5), ("en2", 0.53)],
            search: &[
                SearchRange { name: "kn", low: 1e4, high: 1e6, log: true },
                SearchRange { name: "en2", low: 0.02, high: 1.0, log: false },
            ],
        },
        build: |p| Ok(Box::new(Bilinear::from_params(p))),
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "bilinear",
        origin: talus_core::origin!(),
        summary: "the paper's law (Richefeu et al. 2012): loading kn, unloading on en2 kn h, \
                  tangential spring kt = kt_over_kn kn capped by mu fn",
        normal: "bilinear",
        tangential: "coulomb-spring",
        rolling: None,
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;

    fn kin(h: Real, vn: Real) -> ContactKinematics {
        ContactKinematics::head_on(h, vn)
    }

    /// The part's force along +y after one step, its state written back as the model does.
    fn respond(law: &Bilinear, kin: &ContactKinematics, st: &mut ContactState) -> (Real, Real) {
        let n = law.step(kin, st);
        let dissipated = talus_core::law::trapezoid_work(
            st.normal_force,
            n.force,
            talus_core::law::normal_approach(kin),
        ) - (n.stored - st.stored_normal);
        st.overlap = kin.overlap;
        st.normal_force = n.force;
        st.extra = n.extra;
        st.stored_normal = n.stored;
        (n.force, dissipated)
    }

    /// A load-unload cycle driven by hand: returned / stored work is en2, and the dissipated
    /// energy is the difference, (1 - en2) kn h_m^2 / 2.
    #[test]
    fn cycle_returns_en2_of_the_work() {
        let law = Bilinear { kn: 1e5, en2: 0.53 };
        let mut st = ContactState::default();
        let (n, hm) = (1000, 1e-4);
        let (mut work_in, mut dissipated) = (0.0, 0.0);
        let mut f_prev = 0.0;
        for k in 1..=n {
            let h = hm * k as Real / n as Real;
            let (f, d) = respond(&law, &kin(h, -0.01), &mut st);
            work_in += 0.5 * (f_prev + f) * hm / n as Real;
            f_prev = f;
            dissipated += d;
        }
        let mut work_out = 0.0;
        for k in (0..n).rev() {
            let h = hm * k as Real / n as Real;
            let r = if h > 0.0 {
                respond(&law, &kin(h, 0.01), &mut st).0
            } else {
                0.0
            };
            work_out += 0.5 * (f_prev + r) * hm / n as Real;
            f_prev = r;
        }
        let stored = 0.5 * 1e5 * hm * hm;
        assert!((work_in - stored).abs() < 1e-9 * stored);
        assert!(
            (work_out / work_in - 0.53).abs() < 2e-3,
            "{}",
            work_out / work_in
        );
        assert!((dissipated - 0.47 * stored).abs() < 1e-9 * stored);
    }
}
