//! Hertz-Mindlin: the non-linear elastic law of two curved surfaces, with viscous damping set by
//! a coefficient of restitution (Tsuji, Tanaka and Ishida 1992, Powder Technol. 71:239; the
//! damping of Antypov and Elliott 2011, EPL 94:50004, and LIGGGHTS' `hertz` model).
//!
//! Geometry: the two features touch as spheres of the kinematics' sweep radii `r_i`, `r_j` (the
//! local radii of curvature the law is told: a flat board face counts with its own sweep radius),
//! combined into `1/R* = 1/r_i + 1/r_j`; a zero radius counts as flat (no curvature). `R*` is
//! capped at `radius_max`, which also covers two flat features and keeps the stiffness bound of
//! [`ContactLaw::max_stiffness`] true.
//!
//! Material: the same on both sides, of Young's modulus `E` and Poisson's ratio `nu`, so that the
//! contact moduli are `E* = E / (2 (1 - nu^2))` and `G* = G / (2 (2 - nu))` with `G = E / (2 (1 +
//! nu))`. (A pair of different materials is described by the `E`, `nu` that give its `E*`; the
//! tangential stiffness then follows from that single `nu`.)
//!
//! Normal: `fn = max(0, 4/3 E* sqrt(R*) h^(3/2) + c dh/dt)`, never attractive, with the damping
//! coefficient `c = 2 beta sqrt(m_eff S_n)` taken from the pair's effective mass and the current
//! normal stiffness `S_n = dF/dh = 2 E* sqrt(R* h)`: the dashpot scales as `h^(1/4)`, which makes
//! the restitution of an impact independent of its speed and of the mass (Tsuji 1992). The
//! dimensionless damping `beta` is solved for at build time so that a single-point head-on impact
//! with this clamped law rebounds at exactly `e` times its speed ([`damping_for_restitution`]),
//! rather than taken from the linear-oscillator formula `beta = -ln e / sqrt(pi^2 + ln^2 e)`,
//! which for this law rebounds at 0.724 instead of 0.728, and at 0.37 instead of 0.3.
//!
//! Tangential: Mindlin's no-slip stiffness `kt = 8 G* sqrt(R* h)`, applied incrementally by the
//! core's spring [`talus_core::law::tangential`] and capped by Coulomb at `mu fn`. When `kt`
//! drops with the overlap, the stored force is scaled by `kt_new / kt_old` first (as in LIGGGHTS'
//! `tangential history`), so that the spring's energy `|ft|^2 / (2 kt)` never grows without work.
//! No tangential dashpot.
//!
//! Multi-point contacts: every point uses the pair's effective mass and its own (shared or not)
//! stiffness; N points in phase act as a damping ratio `sqrt(N) beta` for the pair, so that a
//! brick falling flat on four points rebounds slower than `e`.
//!
//! Energy: the normal stored energy is Hertz's `8/15 E* sqrt(R*) h^(5/2)`, the tangential one
//! `|ft|^2 / (2 kt)`; dissipation is the trapezoid work `(f_prev + f_new) / 2` times the approach
//! `-n.v dt` ([`talus_core::law::normal_approach`]) minus their change.
//!
//! The stiffness share of the kinematics multiplies the elastic force, `S_n` and `kt`.

use talus_core::law::{
    conclude, damping, tangential, ContactKinematics, ContactLaw, ContactLawPlugin,
    ContactResponse, ContactState, NormalStep,
};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::Real;

/// Parameters of the Hertz-Mindlin law, SI units, and the constants derived from them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzMindlin {
    /// Young's modulus of the material (Pa).
    pub young: Real,
    /// Poisson's ratio of the material (pure number).
    pub poisson: Real,
    /// Coefficient of restitution of a single-point head-on impact (pure number, in (0, 1]).
    pub e: Real,
    /// Coulomb friction coefficient (pure number).
    pub mu: Real,
    /// Cap on the reduced radius `R*` (m).
    pub radius_max: Real,
    /// Overlap (m) at which the stiffness bound for the critical time step is taken.
    pub h_max: Real,
    /// Contact Young's modulus `E*` (Pa).
    pub e_star: Real,
    /// Contact shear modulus `G*` (Pa).
    pub g_star: Real,
    /// Dimensionless damping `beta` (damping ratio relative to the current normal stiffness).
    pub beta: Real,
    /// Rebound over impact speed that `beta` gives, from the same integration as the solve.
    pub restitution: Real,
}

/// Parameter declarations of the Hertz-Mindlin law.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "young",
        unit: "Pa",
        meaning: "Young's modulus of the material (the same on both sides)",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "poisson",
        unit: "1",
        meaning: "Poisson's ratio of the material",
        domain: Domain::POISSON,
        default: None,
    },
    ParamSpec {
        name: "e",
        unit: "1",
        meaning: "coefficient of restitution (rebound / impact speed) of a single-point head-on \
                  impact, whatever its speed: sets the viscous damping",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
    ParamSpec {
        name: "mu",
        unit: "1",
        meaning: "Coulomb friction coefficient",
        domain: Domain::NON_NEGATIVE,
        default: None,
    },
    ParamSpec {
        name: "radius_max",
        unit: "m",
        meaning: "cap on the reduced radius R* of a point (and its value between two flat \
                  features); bounds the stiffness for the critical time step",
        domain: Domain::POSITIVE,
        default: None,
    },
    ParamSpec {
        name: "h_max",
        unit: "m",
        meaning: "largest overlap expected; the critical time step is computed with the \
                  stiffness at h_max and radius_max",
        domain: Domain::POSITIVE,
        default: None,
    },
];

/// Rebound over impact speed (pure number) of the clamped, damped Hertz oscillator in natural
/// units: `x'' = -max(0, x^(3/2) + 2 sqrt(3/2) beta x^(1/4) x')`, `x(0) = 0`, `x'(0) = 1`, where
/// `x` is the overlap over `(m v^2 / K)^(2/5)` (`K = 4/3 E* sqrt(R*)`) and `beta` the damping
/// ratio relative to the current stiffness `S_n = 3/2 K x^(1/2)`. Every impact of this law reduces
/// to it, hence a restitution independent of mass and speed. Integrated by classical Runge-Kutta
/// steps of at most 1e-4 (a relative accuracy of about 1e-7); the contact ends when the force
/// vanishes on the way out, after which the bodies part at constant speed.
pub fn clamped_hertz_restitution(beta: Real) -> Real {
    let c = 2.0 * (1.5 as Real).sqrt() * beta.max(0.0);
    let acc = |x: Real, u: Real| {
        if x <= 0.0 {
            0.0
        } else {
            -(x * x.sqrt() + c * x.sqrt().sqrt() * u).max(0.0)
        }
    };
    let d = (1e-4 as Real).min(0.2 / (1.0 + 2.5 * beta));
    let (mut x, mut u) = (0.0, 1.0);
    // The undamped contact lasts 3.2 natural time units; damping only shortens the way out.
    for _ in 0..(100.0 / d) as u64 {
        let (k1x, k1u) = (u, acc(x, u));
        let (k2x, k2u) = (u + 0.5 * d * k1u, acc(x + 0.5 * d * k1x, u + 0.5 * d * k1u));
        let (k3x, k3u) = (u + 0.5 * d * k2u, acc(x + 0.5 * d * k2x, u + 0.5 * d * k2u));
        let (k4x, k4u) = (u + d * k3u, acc(x + d * k3x, u + d * k3u));
        x += d / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        u += d / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
        if u < 0.0 && (x <= 0.0 || acc(x, u) == 0.0) {
            return -u;
        }
    }
    0.0
}

/// The damping `beta` (pure number) whose clamped Hertz impact rebounds at `e` times its speed,
/// by bisection on [`clamped_hertz_restitution`] (which decreases with `beta`), to 1e-9 in
/// `beta`; refused when `e` is below what `beta` = 1000 gives (about 2e-7).
pub fn damping_for_restitution(e: Real) -> Result<Real, String> {
    if e >= 1.0 {
        return Ok(0.0);
    }
    let (mut lo, mut hi): (Real, Real) = (0.0, 1.0);
    while clamped_hertz_restitution(hi) > e {
        lo = hi;
        hi *= 2.0;
        if hi > 1000.0 {
            return Err(format!(
                "restitution e = {e} is below what any damping gives (beta = 1000: {})",
                clamped_hertz_restitution(1000.0)
            ));
        }
    }
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if clamped_hertz_restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

impl HertzMindlin {
    /// Builds the law from checked parameters, solving for the damping.
    pub fn from_params(p: &Params) -> Result<Self, String> {
        let (young, nu, e) = (p.get("young"), p.get("poisson"), p.get("e"));
        let beta = damping_for_restitution(e)?;
        let shear = young / (2.0 * (1.0 + nu));
        Ok(HertzMindlin {
            young,
            poisson: nu,
            e,
            mu: p.get("mu"),
            radius_max: p.get("radius_max"),
            h_max: p.get("h_max"),
            e_star: young / (2.0 * (1.0 - nu * nu)),
            g_star: shear / (2.0 * (2.0 - nu)),
            beta,
            restitution: clamped_hertz_restitution(beta),
        })
    }

    /// Reduced radius `R*` (m) of two features of sweep radii `radii`: zero radii count as flat,
    /// and the result is capped at `radius_max`.
    pub fn reduced_radius(&self, radii: [Real; 2]) -> Real {
        let curvature: Real = radii.iter().filter(|r| **r > 0.0).map(|r| 1.0 / r).sum();
        if curvature * self.radius_max > 1.0 {
            1.0 / curvature
        } else {
            self.radius_max
        }
    }
}

impl ContactLaw for HertzMindlin {
    fn respond(&self, kin: &ContactKinematics, st: &mut ContactState) -> ContactResponse {
        let h = kin.overlap;
        let share = kin.stiffness_share;
        let a = (self.reduced_radius(kin.radii) * h).sqrt(); // contact radius (m)
        let f_elastic = share * 4.0 / 3.0 * self.e_star * a * h;
        let s_n = share * 2.0 * self.e_star * a;
        let kt = share * 8.0 * self.g_star * a;

        // extra[0]: kt of the previous step (> 0 once the sub-contact exists); extra[1]: the
        // mid-step overlap rate of the previous step.
        let seen = st.extra[0] > 0.0;
        let (rate, mid_rate) = damping::overlap_rate(kin, seen.then_some(st.extra[1]));
        let weight = if seen {
            1.0
        } else {
            damping::onset_weight(kin, mid_rate, 0.25)
        };
        let c = 2.0 * self.beta * (kin.effective_mass * s_n).sqrt();
        let fn_new = (f_elastic + weight * c * rate).max(0.0);
        let normal = NormalStep {
            force: fn_new,
            stored: 0.4 * f_elastic * h,
            extra: [kt, mid_rate],
        };

        let scale = if seen && kt < st.extra[0] {
            kt / st.extra[0]
        } else {
            1.0
        };
        let t = tangential::spring_coulomb(kin, st, kt, scale, self.mu * fn_new);
        conclude(kin, st, normal, t)
    }

    /// The larger of the normal and Mindlin stiffnesses, `2 E* a` and `8 G* a`, at the contact
    /// radius `a = sqrt(radius_max h_max)`, inflated by the damping's effect on the stability
    /// limit ([`damping::stability_factor`]) (N/m). Exceeded only by overlaps beyond `h_max`,
    /// as `sqrt(h / h_max)`.
    fn max_stiffness(&self) -> Real {
        let a = (self.radius_max * self.h_max).sqrt();
        (2.0 * self.e_star).max(8.0 * self.g_star) * a * damping::stability_factor(self.beta)
    }

    /// `e`, whatever the mass and speed (up to the 1e-7 of the integration that set `beta`).
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some(self.restitution)
    }

    fn friction_coefficient(&self) -> Option<Real> {
        Some(self.mu)
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "hertz-mindlin",
        origin: talus_core::origin!(),
        summary: "Hertz 4/3 E* sqrt(R*) h^1.5 with damping 2 beta sqrt(m S_n) (beta from the \
                  restitution e), Mindlin tangential stiffness 8 G* sqrt(R* h) capped by mu fn",
        params: PARAMS,
        build: |p| Ok(Box::new(HertzMindlin::from_params(p)?)),
        // A forex-like plastic (E about 1 GPa) against itself; a 10 mm sphere at 1 m/s reaches
        // an overlap of 0.17 mm, a 6 g brick edge at 2 m/s about 0.3 mm: h_max 0.5 mm.
        example: &[
            ("young", 1e9),
            ("poisson", 0.3),
            ("e", 0.728),
            ("mu", 0.46),
            ("radius_max", 1e-3),
            ("h_max", 5e-4),
        ],
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_core::Vector;

    fn law(e: Real) -> HertzMindlin {
        let given = [
            ("young", 1e9),
            ("poisson", 0.3),
            ("e", e),
            ("mu", 0.46),
            ("radius_max", 1e-3),
            ("h_max", 5e-4),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
        HertzMindlin::from_params(&Params::check(PARAMS, &given).unwrap()).unwrap()
    }

    #[test]
    fn damping_is_solved_for_the_restitution() {
        assert!((clamped_hertz_restitution(0.0) - 1.0).abs() < 1e-9);
        let mut last = 1.0;
        for beta in [0.01, 0.1, 0.3, 1.0, 3.0] {
            let e = clamped_hertz_restitution(beta);
            assert!(e < last, "not decreasing at beta {beta}");
            last = e;
        }
        for e in [0.1, 0.5, 0.728, 0.95] {
            let l = law(e);
            assert!((l.restitution - e).abs() < 1e-8, "{e}: {}", l.restitution);
        }
        assert!(damping_for_restitution(1e-9).is_err());
    }

    /// Without damping, a slow load-unload cycle is elastic: the stored energy is the Hertz
    /// energy, and the booked dissipation of the cycle is nothing but the trapezoid error.
    #[test]
    fn undamped_cycle_is_elastic() {
        let l = law(1.0);
        assert_eq!(l.beta, 0.0);
        let mut st = ContactState::default();
        let kin = |h: Real, vn: Real| ContactKinematics {
            overlap: h,
            normal: Vector::y(),
            relative_velocity: Vector::new(0.0, vn, 0.0),
            dt: 1e-5,
            effective_mass: 1e-2,
            radii: [0.01, 0.001],
            stiffness_share: 1.0,
        };
        let (n, hm) = (2000, 1e-4);
        let mut dissipated = 0.0;
        let v = hm / n as Real / 1e-5;
        for k in 1..=n {
            let h = hm * k as Real / n as Real;
            dissipated += l.respond(&kin(h, -v), &mut st).dissipated_normal;
        }
        for k in (1..n).rev() {
            let h = hm * k as Real / n as Real;
            dissipated += l.respond(&kin(h, v), &mut st).dissipated_normal;
        }
        let r = l.reduced_radius([0.01, 0.001]);
        let e_top = 8.0 / 15.0 * l.e_star * r.sqrt() * hm.powf(2.5);
        assert!(dissipated.abs() < 1e-5 * e_top, "{dissipated} of {e_top}");
        let h = hm / n as Real;
        assert!((st.stored_normal - 8.0 / 15.0 * l.e_star * r.sqrt() * h.powf(2.5)).abs() < 1e-20);
    }

    #[test]
    fn reduced_radius_counts_zero_as_flat_and_is_capped() {
        let l = law(0.5);
        assert!((l.reduced_radius([0.01, 0.001]) - 1.0 / 1100.0).abs() < 1e-15);
        assert_eq!(l.reduced_radius([0.0, 0.0]), 1e-3);
        assert_eq!(l.reduced_radius([0.0, 5e-4]), 5e-4);
        assert_eq!(l.reduced_radius([0.1, 0.1]), 1e-3);
    }

    /// A shrinking Mindlin stiffness scales the stored tangential force down with it: the
    /// spring's energy never grows without work.
    #[test]
    fn tangential_energy_does_not_grow_when_the_overlap_shrinks() {
        let l = law(0.5);
        let mut st = ContactState::default();
        let kin = |h: Real, vt: Real| ContactKinematics {
            overlap: h,
            normal: Vector::y(),
            relative_velocity: Vector::new(vt, 0.0, 0.0),
            dt: 1e-5,
            effective_mass: 1e-2,
            radii: [0.001, 0.001],
            stiffness_share: 1.0,
        };
        l.respond(&kin(1e-4, 0.0), &mut st);
        // 1 nm of sliding: far below the Coulomb cap.
        l.respond(&kin(1e-4, 1e-4), &mut st);
        let before = st.stored_tangential;
        assert!(before > 0.0 && st.tangential_force.norm() < 0.1 * l.mu * st.normal_force);
        // Half the overlap: kt drops by sqrt(2), the force with it, the energy by sqrt(2) too.
        let r = l.respond(&kin(0.5e-4, 0.0), &mut st);
        let expected = before / (2.0 as Real).sqrt();
        assert!((st.stored_tangential - expected).abs() < 1e-9 * expected);
        assert!((r.dissipated_friction - (before - expected)).abs() < 1e-9 * before);
    }
}
