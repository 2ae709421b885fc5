//! The elasto-plastic normal law of Walton and Braun (1986, J. Rheol. 30:949), with the paper's
//! tangential spring: the comparison law that physics.md asks for.
//!
//! Normal: on first loading the force follows `f = kn h`. When the overlap shrinks the force
//! leaves that line along the stiffer unloading line `f = k2 (h - h0)`, `k2 = kn / en2`, through
//! the plastic overlap `h0` where it vanishes; `h0 = (1 - en2) h_max` keeps the force continuous
//! at the turning point `h_max` (no force jump, unlike the paper's bilinear law). Reloading climbs
//! back along the same unloading line until it meets the loading line, which it then follows
//! (and `h0` grows with the new maximum). `f >= 0`: below `h0` the point carries no force.
//!
//! Loading to `h_m` takes `kn h_m^2 / 2`; the unloading line returns `f_m^2 / (2 k2) = en2 kn
//! h_m^2 / 2`: the same energy ratio `en2` as the bilinear law, hence the same rebound speed
//! `sqrt(en2) v0`, but a shorter unloading: a single-point impact of mass `m` lasts
//! `(pi/2) sqrt(m / kn) (1 + sqrt(en2))` instead of `(pi/2) sqrt(m / kn) (1 + 1/sqrt(en2))`.
//!
//! Tangential: the core's incremental spring [`talus_core::law::tangential`] with `kt =
//! kt_over_kn kn`, capped by Coulomb at `mu fn` (the `coulomb-spring` part). This crate
//! registers the normal part `walton-braun` and the law `walton-braun`, their composition.
//!
//! Energy: the work of the bodies over a step is the trapezoid `(f_prev + f_new) / 2` times the
//! approach `-n.v dt` ([`talus_core::law::normal_approach`]), the change of overlap when the
//! contact neither starts nor switches identity within the step; the
//! stored energy is what a full unloading would return, `f^2 / (2 k2)`, and the rest is
//! dissipated: `(1 - en2)` of the loading work, nothing along an unloading line.
//!
//! The stiffness share of the kinematics multiplies `kn`, `k2` and `kt` alike; `h0` is an
//! overlap and does not depend on it.

use talus_core::law::{ContactKinematics, ContactLawPlugin, ContactState, NormalStep};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::parts::{NormalPart, NormalPartPlugin, PartInfo, SearchRange};
use talus_core::Real;

/// The Walton-Braun normal part, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaltonBraun {
    /// Loading stiffness (N/m) per sub-contact point.
    pub kn: Real,
    /// Energy restitution (pure number, in (0, 1]): loading over unloading stiffness, the ratio
    /// of returned to stored work; the rebound speed is `sqrt(en2)` times the impact speed.
    pub en2: Real,
}

/// Parameter declarations of the Walton-Braun law.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "kn",
        unit: "N/m",
        meaning: "normal loading stiffness per point",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "en2",
        unit: "1",
        meaning: "energy restitution: loading / unloading stiffness (rebound speed = sqrt(en2) \
                  impact speed)",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
];

impl WaltonBraun {
    /// Builds the law from checked parameters.
    pub fn from_params(p: &Params) -> Self {
        WaltonBraun {
            kn: p.get("kn"),
            en2: p.get("en2"),
        }
    }

    /// Duration (s) of the force of a single-point normal impact of effective mass `m` (kg): a
    /// quarter period at `kn` in, a quarter period at `kn / en2` out. (The overlap lasts longer:
    /// the bodies still cross the plastic overlap `h0` without force on the way out.)
    pub fn impact_duration(&self, m: Real) -> Real {
        std::f64::consts::FRAC_PI_2 * (m / self.kn).sqrt() * (1.0 + self.en2.sqrt())
    }
}

impl NormalPart for WaltonBraun {
    fn step(&self, kin: &ContactKinematics, st: &ContactState) -> NormalStep {
        let k1 = self.kn * kin.stiffness_share;
        let k2 = k1 / self.en2;
        let h = kin.overlap;

        // Normal: on the loading line while the unloading line through h0 lies above it.
        let h0 = st.extra[0];
        let unloading = k2 * (h - h0);
        let (fn_new, h0_new) = if unloading >= k1 * h {
            (k1 * h, h * (1.0 - self.en2))
        } else {
            (unloading.max(0.0), h0)
        };
        NormalStep {
            force: fn_new,
            stored: fn_new * fn_new / (2.0 * k2),
            extra: [h0_new, 0.0],
            stiffness: k1,
        }
    }

    /// The unloading stiffness `kn / en2`, the steepest branch (N/m).
    fn max_stiffness(&self) -> Real {
        self.kn / self.en2
    }

    /// The loading stiffness `kn` (N/m).
    fn reference_stiffness(&self) -> Real {
        self.kn
    }

    /// `sqrt(en2)` whatever the mass and speed: the law is rate-independent and returns `en2` of
    /// the loading work.
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some(self.en2.sqrt())
    }
}

talus_core::inventory::submit! {
    NormalPartPlugin {
        info: PartInfo {
            name: "walton-braun",
            origin: talus_core::origin!(),
            summary: "Walton and Braun (1986): loading kn h, unloading on kn/en2 (h - h0) from \
                      the plastic overlap h0",
            params: PARAMS,
            example: &[("kn", 1e5), ("en2", 0.53)],
            search: &[
                SearchRange { name: "kn", low: 1e4, high: 1e6, log: true },
                SearchRange { name: "en2", low: 0.02, high: 1.0, log: false },
            ],
        },
        build: |p| Ok(Box::new(WaltonBraun::from_params(p))),
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "walton-braun",
        origin: talus_core::origin!(),
        summary: "Walton and Braun (1986): loading kn h, unloading on kn/en2 (h - h0) from the \
                  plastic overlap h0; tangential spring kt = kt_over_kn kn capped by mu fn",
        normal: "walton-braun",
        tangential: "coulomb-spring",
        rolling: None,
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_core::law::tangential::CoulombSpring;
    use talus_core::law::ContactLaw;
    use talus_core::model::ContactModel;

    const LAW: WaltonBraun = WaltonBraun { kn: 1e5, en2: 0.53 };

    /// The law `walton-braun`: this part with the core's Coulomb spring.
    fn model() -> ContactModel {
        let spring = CoulombSpring {
            kt_over_kn: 0.42,
            mu: 0.46,
        };
        ContactModel::new(Box::new(LAW), Box::new(spring), None)
    }

    /// Kinematics at overlap `h` with normal relative velocity `vn` (m/s): the tests pass the
    /// velocity that makes the approach `-vn dt` the change of overlap, as in a simulation.
    fn kin(h: Real, vn: Real) -> ContactKinematics {
        ContactKinematics::head_on(h, vn)
    }

    /// Load to h_m, unload to zero force: the force stays continuous at the turning point, the
    /// plastic overlap is (1 - en2) h_m, the returned work is en2 of the stored one, and the
    /// dissipation booked during loading is the difference.
    #[test]
    fn cycle_returns_en2_of_the_work_without_force_jump() {
        let mut st = ContactState::default();
        let (n, hm) = (1000, 1e-4);
        let (mut work_in, mut dissipated, mut f_prev) = (0.0, 0.0, 0.0);
        for k in 1..=n {
            let h = hm * k as Real / n as Real;
            let r = model().respond(&kin(h, -0.01), &mut st);
            work_in += 0.5 * (f_prev + r.force.y) * hm / n as Real;
            f_prev = r.force.y;
            dissipated += r.dissipated_normal;
        }
        let f_top = f_prev;
        assert!((st.extra[0] - 0.47 * hm).abs() < 1e-15);
        let (mut work_out, mut first) = (0.0, None);
        for k in (0..n).rev() {
            let h = hm * k as Real / n as Real;
            let r = if h > 0.0 {
                let r = model().respond(&kin(h, 0.01), &mut st);
                dissipated += r.dissipated_normal;
                r.force.y
            } else {
                0.0
            };
            first.get_or_insert(r);
            work_out += 0.5 * (f_prev + r) * hm / n as Real;
            f_prev = r;
        }
        // One step down the unloading line: the force fell by k2 dh, not by a jump.
        let step = LAW.kn / LAW.en2 * hm / n as Real;
        assert!((f_top - first.unwrap() - step).abs() < 1e-9 * f_top);
        let stored = 0.5 * LAW.kn * hm * hm;
        assert!((work_in - stored).abs() < 1e-9 * stored);
        assert!(
            (work_out / work_in - LAW.en2).abs() < 1e-9,
            "{}",
            work_out / work_in
        );
        assert!((dissipated - 0.47 * stored).abs() < 1e-9 * stored);
    }

    /// A 1-DOF velocity-Verlet impact driven by the law: the force lasts `impact_duration` and the
    /// rebound is `sqrt(en2)` of the impact speed.
    #[test]
    fn one_point_impact_lasts_the_walton_braun_duration() {
        let (m, v0, dt) = (7.12e-3, 1.0, 1e-7);
        let mut st = ContactState::default();
        // x: overlap (m), v: its rate (m/s), f: normal force (N), which slows the approach.
        let (mut x, mut v, mut f): (Real, Real, Real) = (0.0, v0, 0.0);
        let mut loaded_steps = 0u64;
        loop {
            v -= f / m * 0.5 * dt;
            x += v * dt;
            if x <= 0.0 {
                break;
            }
            let k = ContactKinematics {
                effective_mass: m,
                dt,
                ..kin(x, -v)
            };
            f = model().respond(&k, &mut st).force.y;
            if f > 0.0 {
                loaded_steps += 1;
            }
            v -= f / m * 0.5 * dt;
        }
        let expected = LAW.impact_duration(m);
        let t = loaded_steps as Real * dt;
        // Whole steps of 1e-7 s against 4.5e-4 s: 1e-3 covers the count and the O(dt^2) error.
        assert!(
            (t - expected).abs() < 1e-3 * expected,
            "{t} s, expected {expected} s"
        );
        assert!((-v / v0 - LAW.en2.sqrt()).abs() < 1e-4, "{}", -v / v0);
        // Shorter than the bilinear law's (pi/2) sqrt(m/kn) (1 + 1/sqrt(en2)), by sqrt(en2).
        let bilinear =
            std::f64::consts::FRAC_PI_2 * (m / LAW.kn).sqrt() * (1.0 + 1.0 / LAW.en2.sqrt());
        assert!((t / bilinear - LAW.en2.sqrt()).abs() < 1e-3 * LAW.en2.sqrt());
    }

    /// Partial unloading then reloading: back up the unloading line (no dissipation), then on
    /// the loading line again past the old maximum.
    #[test]
    fn reloading_climbs_the_unloading_line() {
        let mut st = ContactState::default();
        let hm = 1e-4;
        model().respond(&kin(hm, -10.0), &mut st);
        let down = model().respond(&kin(0.9 * hm, 1.0), &mut st);
        let k2 = LAW.kn / LAW.en2;
        assert!((down.force.y - k2 * (0.9 * hm - 0.47 * hm)).abs() < 1e-9);
        let up = model().respond(&kin(0.95 * hm, -0.5), &mut st);
        assert!((up.force.y - k2 * (0.95 * hm - 0.47 * hm)).abs() < 1e-9);
        assert!(up.dissipated_normal.abs() < 1e-15);
        let past = model().respond(&kin(1.1 * hm, -1.5), &mut st);
        assert!((past.force.y - LAW.kn * 1.1 * hm).abs() < 1e-9);
        assert!((st.extra[0] - 0.47 * 1.1 * hm).abs() < 1e-15);
        // Below the plastic overlap the point carries no force.
        let gone = model().respond(&kin(0.4 * hm, 7.0), &mut st);
        assert_eq!(gone.force.y, 0.0);
    }
}
