//! Hertz-Mindlin: the non-linear elastic law of two curved surfaces, with viscous damping set by
//! a coefficient of restitution (Tsuji, Tanaka and Ishida 1992, Powder Technol. 71:239; the
//! damping of Antypov and Elliott 2011, EPL 94:50004, and LIGGGHTS' `hertz` model).
//!
//! Geometry: the two features touch as spheres of their radii of curvature `r_i`, `r_j`
//! ([`ContactKinematics::effective_radius`]), `1/R* = 1/r_i + 1/r_j`: a vertex or an edge of a
//! sphero-polyhedron has the shape's sweeping radius, a face none (infinite radius). So a sphere
//! of radius `R` (or a brick's vertex or edge of sweeping radius `R`) on a face gets `R* = R`,
//! whatever the face's own sweeping radius; vertex-vertex, vertex-edge and edge-edge get
//! `r_i r_j / (r_i + r_j)` of the two sweeping radii (an edge counts as a sphere of its radius,
//! not as a cylinder). A zero radius counts as flat. `R*` is capped at `radius_max`, which keeps
//! the stiffness bound of [`NormalPart::max_stiffness`] true.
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
//! `tangential history`), so that the spring's energy `|ft|^2 / (2 kt)` never grows without work;
//! `kt_old` is read back from the spring's state as `|ft|^2 / (2 E_t)`. No tangential dashpot.
//!
//! Parts: this crate registers the normal part `hertz`, the tangential part `mindlin` (which
//! composes with any normal part: it reads only the new normal force) and the law
//! `hertz-mindlin`, their composition. The two parts share `young`, `poisson`, `radius_max` and
//! `h_max`.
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

use talus_core::law::tangential::{self, TangentialStep, MU};
use talus_core::law::{damping, ContactKinematics, ContactLawPlugin, ContactState, NormalStep};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::parts::{
    NormalPart, NormalPartPlugin, PartInfo, SearchRange, TangentialPart, TangentialPartPlugin,
};
use talus_core::Real;

/// The elastic constants both parts derive from their shared parameters (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    /// Young's modulus of the material (Pa).
    pub young: Real,
    /// Poisson's ratio of the material (pure number).
    pub poisson: Real,
    /// Cap on the reduced radius `R*` (m).
    pub radius_max: Real,
    /// Overlap (m) at which the stiffness bound for the critical time step is taken.
    pub h_max: Real,
    /// Contact Young's modulus `E*` (Pa).
    pub e_star: Real,
    /// Contact shear modulus `G*` (Pa).
    pub g_star: Real,
}

impl Elastic {
    fn from_params(p: &Params) -> Self {
        let (young, nu) = (p.get("young"), p.get("poisson"));
        let shear = young / (2.0 * (1.0 + nu));
        Elastic {
            young,
            poisson: nu,
            radius_max: p.get("radius_max"),
            h_max: p.get("h_max"),
            e_star: young / (2.0 * (1.0 - nu * nu)),
            g_star: shear / (2.0 * (2.0 - nu)),
        }
    }

    /// Reduced radius `R*` (m) of the point: that of its features, capped at `radius_max`.
    #[inline]
    pub fn reduced_radius(&self, kin: &ContactKinematics) -> Real {
        kin.effective_radius().min(self.radius_max)
    }

    /// The contact radius `a = sqrt(R* h)` (m) of the point.
    #[inline]
    pub fn contact_radius(&self, kin: &ContactKinematics) -> Real {
        (self.reduced_radius(kin) * kin.overlap).sqrt()
    }

    /// The contact radius at `radius_max` and `h_max` (m): where the stiffness bounds are taken.
    pub fn largest_contact_radius(&self) -> Real {
        (self.radius_max * self.h_max).sqrt()
    }
}

/// The Hertz normal part (with its damping), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// Elastic constants.
    pub elastic: Elastic,
    /// Coefficient of restitution of a single-point head-on impact (pure number, in (0, 1]).
    pub e: Real,
    /// Dimensionless damping `beta` (damping ratio relative to the current normal stiffness).
    pub beta: Real,
    /// Rebound over impact speed that `beta` gives, from the same integration as the solve.
    pub restitution: Real,
}

/// The Mindlin tangential part, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mindlin {
    /// Elastic constants.
    pub elastic: Elastic,
    /// Coulomb friction coefficient (pure number).
    pub mu: Real,
}

const YOUNG: ParamSpec = ParamSpec {
    name: "young",
    unit: "Pa",
    meaning: "Young's modulus of the material (the same on both sides)",
    domain: Domain::POSITIVE,
    default: None,
};
const POISSON: ParamSpec = ParamSpec {
    name: "poisson",
    unit: "1",
    meaning: "Poisson's ratio of the material",
    domain: Domain::POISSON,
    default: None,
};
const RADIUS_MAX: ParamSpec = ParamSpec {
    name: "radius_max",
    unit: "m",
    meaning: "cap on the reduced radius R* of a point (1/R* = 1/r_i + 1/r_j: a vertex or an \
              edge has the sweeping radius, a face an infinite one); bounds the stiffness for \
              the critical time step",
    domain: Domain::POSITIVE,
    default: None,
};
const H_MAX: ParamSpec = ParamSpec {
    name: "h_max",
    unit: "m",
    meaning: "largest overlap expected; the critical time step is computed with the \
              stiffness at h_max and radius_max",
    domain: Domain::POSITIVE,
    default: None,
};

/// Parameter declarations of the Hertz normal part.
pub const PARAMS: &[ParamSpec] = &[
    YOUNG,
    POISSON,
    ParamSpec {
        name: "e",
        unit: "1",
        meaning: "coefficient of restitution (rebound / impact speed) of a single-point head-on \
                  impact, whatever its speed: sets the viscous damping",
        domain: Domain::UNIT_OPEN_CLOSED,
        default: None,
    },
    RADIUS_MAX,
    H_MAX,
];

/// Parameter declarations of the Mindlin tangential part.
pub const MINDLIN_PARAMS: &[ParamSpec] = &[YOUNG, POISSON, MU, RADIUS_MAX, H_MAX];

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

impl Hertz {
    /// Builds the part from checked parameters, solving for the damping.
    pub fn from_params(p: &Params) -> Result<Self, String> {
        let e = p.get("e");
        let beta = damping_for_restitution(e)?;
        Ok(Hertz {
            elastic: Elastic::from_params(p),
            e,
            beta,
            restitution: clamped_hertz_restitution(beta),
        })
    }
}

impl NormalPart for Hertz {
    fn step(&self, kin: &ContactKinematics, st: &ContactState) -> NormalStep {
        let h = kin.overlap;
        let share = kin.stiffness_share;
        let e_star = self.elastic.e_star;
        let a = self.elastic.contact_radius(kin);
        let f_elastic = share * 4.0 / 3.0 * e_star * a * h;
        let s_n = share * 2.0 * e_star * a;

        // extra[0]: S_n of the previous step (> 0 once the sub-contact exists); extra[1]: the
        // mid-step overlap rate of the previous step.
        let seen = st.extra[0] > 0.0;
        let (rate, mid_rate) = damping::overlap_rate(kin, seen.then_some(st.extra[1]));
        let weight = if seen {
            1.0
        } else {
            damping::onset_weight(kin, mid_rate, 0.25)
        };
        let c = 2.0 * self.beta * (kin.effective_mass * s_n).sqrt();
        NormalStep {
            force: (f_elastic + weight * c * rate).max(0.0),
            stored: 0.4 * f_elastic * h,
            extra: [s_n, mid_rate],
            stiffness: s_n,
        }
    }

    /// The normal stiffness `2 E* a` at the contact radius `a = sqrt(radius_max h_max)`,
    /// inflated by the damping's effect on the stability limit ([`damping::stability_factor`])
    /// (N/m). Exceeded only by overlaps beyond `h_max`, as `sqrt(h / h_max)`.
    fn max_stiffness(&self) -> Real {
        2.0 * self.elastic.e_star * self.elastic.largest_contact_radius() * self.damping_factor()
    }

    /// `2 E* a` at `radius_max` and `h_max` (N/m).
    fn reference_stiffness(&self) -> Real {
        2.0 * self.elastic.e_star * self.elastic.largest_contact_radius()
    }

    fn damping_factor(&self) -> Real {
        damping::stability_factor(self.beta)
    }

    /// `e`, whatever the mass and speed (up to the 1e-7 of the integration that set `beta`).
    fn predicted_restitution(&self, _effective_mass: Real, _impact_speed: Real) -> Option<Real> {
        Some(self.restitution)
    }
}

impl TangentialPart for Mindlin {
    fn step(&self, kin: &ContactKinematics, st: &ContactState, n: &NormalStep) -> TangentialStep {
        let kt = kin.stiffness_share * 8.0 * self.elastic.g_star * self.elastic.contact_radius(kin);
        // The previous stiffness, from the spring's state: its energy is |ft|^2 / (2 kt).
        let previous = if st.stored_tangential > 0.0 {
            st.tangential_force.norm_squared() / (2.0 * st.stored_tangential)
        } else {
            0.0
        };
        let scale = if kt < previous { kt / previous } else { 1.0 };
        tangential::spring_coulomb(kin, st, kt, scale, self.mu * n.force)
    }

    /// Mindlin's `8 G* a` at `radius_max` and `h_max` (N/m), whatever the normal part.
    fn max_stiffness(&self, _normal_reference: Real) -> Real {
        8.0 * self.elastic.g_star * self.elastic.largest_contact_radius()
    }

    fn friction_coefficient(&self) -> Option<Real> {
        Some(self.mu)
    }
}

talus_core::inventory::submit! {
    NormalPartPlugin {
        info: PartInfo {
            name: "hertz",
            origin: talus_core::origin!(),
            summary: "Hertz 4/3 E* sqrt(R*) h^1.5 with damping 2 beta sqrt(m S_n) (beta from the \
                      restitution e); R* from the features (face: flat), capped at radius_max",
            params: PARAMS,
            // A forex-like plastic (E about 1 GPa) against itself; a 10 mm sphere at 1 m/s
            // reaches an overlap of 0.17 mm, a 6 g brick edge at 2 m/s about 0.3 mm: h_max 0.5 mm.
            example: &[
                ("young", 1e9),
                ("poisson", 0.3),
                ("e", 0.728),
                ("radius_max", 1e-3),
                ("h_max", 5e-4),
            ],
            // Young's modulus and Poisson's ratio are the material's, not fitted.
            search: &[SearchRange { name: "e", low: 0.05, high: 1.0, log: false }],
        },
        build: |p| Ok(Box::new(Hertz::from_params(p)?)),
    }
}

talus_core::inventory::submit! {
    TangentialPartPlugin {
        info: PartInfo {
            name: "mindlin",
            origin: talus_core::origin!(),
            summary: "Mindlin's no-slip stiffness 8 G* sqrt(R* h), incremental, scaled down with \
                      it, capped by mu fn",
            params: MINDLIN_PARAMS,
            example: &[
                ("young", 1e9),
                ("poisson", 0.3),
                ("mu", 0.46),
                ("radius_max", 1e-3),
                ("h_max", 5e-4),
            ],
            search: &[SearchRange { name: "mu", low: 0.05, high: 1.5, log: false }],
        },
        build: |p| Ok(Box::new(Mindlin { elastic: Elastic::from_params(p), mu: p.get("mu") })),
    }
}

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "hertz-mindlin",
        origin: talus_core::origin!(),
        summary: "Hertz 4/3 E* sqrt(R*) h^1.5 with damping 2 beta sqrt(m S_n) (beta from the \
                  restitution e), Mindlin tangential stiffness 8 G* sqrt(R* h) capped by mu fn; \
                  R*: a face is flat, a vertex or edge has the sweeping radius",
        normal: "hertz",
        tangential: "mindlin",
        rolling: None,
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_core::law::ContactLaw;
    use talus_core::model::ContactModel;
    use talus_core::Vector;

    fn given(e: Real) -> std::collections::BTreeMap<String, Real> {
        [
            ("young", 1e9),
            ("poisson", 0.3),
            ("e", e),
            ("mu", 0.46),
            ("radius_max", 1e-3),
            ("h_max", 5e-4),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect()
    }

    fn hertz(e: Real) -> Hertz {
        let mut g = given(e);
        g.remove("mu");
        Hertz::from_params(&Params::check(PARAMS, &g).unwrap()).unwrap()
    }

    /// The composition `hertz-mindlin`, built from its parts.
    fn law(e: Real) -> ContactModel {
        let h = hertz(e);
        let mindlin = Mindlin {
            elastic: h.elastic,
            mu: 0.46,
        };
        ContactModel::new(Box::new(h), Box::new(mindlin), None)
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
            let l = hertz(e);
            assert!((l.restitution - e).abs() < 1e-8, "{e}: {}", l.restitution);
        }
        assert!(damping_for_restitution(1e-9).is_err());
    }

    fn kin(h: Real, v: Vector, radii: [Real; 2]) -> ContactKinematics {
        ContactKinematics {
            relative_velocity: v,
            effective_mass: 1e-2,
            radii,
            ..ContactKinematics::head_on(h, 0.0)
        }
    }

    /// Without damping, a slow load-unload cycle is elastic: the stored energy is the Hertz
    /// energy, and the booked dissipation of the cycle is nothing but the trapezoid error.
    #[test]
    fn undamped_cycle_is_elastic() {
        let part = hertz(1.0);
        assert_eq!(part.beta, 0.0);
        let l = law(1.0);
        let mut st = ContactState::default();
        let radii = [0.01, 0.001];
        let (n, hm) = (2000, 1e-4);
        let mut dissipated = 0.0;
        let v = hm / n as Real / 1e-5;
        for k in 1..=n {
            let h = hm * k as Real / n as Real;
            dissipated += l
                .respond(&kin(h, Vector::y() * -v, radii), &mut st)
                .dissipated_normal;
        }
        for k in (1..n).rev() {
            let h = hm * k as Real / n as Real;
            dissipated += l
                .respond(&kin(h, Vector::y() * v, radii), &mut st)
                .dissipated_normal;
        }
        let r = part
            .elastic
            .reduced_radius(&kin(hm, Vector::zeros(), radii));
        let e_star = part.elastic.e_star;
        let e_top = 8.0 / 15.0 * e_star * r.sqrt() * hm.powf(2.5);
        assert!(dissipated.abs() < 1e-5 * e_top, "{dissipated} of {e_top}");
        let h = hm / n as Real;
        assert!((st.stored_normal - 8.0 / 15.0 * e_star * r.sqrt() * h.powf(2.5)).abs() < 1e-20);
    }

    /// R* of the features: two curved ones combine, a face adds no curvature (a sphere on a
    /// board gets its own radius), zero counts as flat, and radius_max caps it.
    #[test]
    fn reduced_radius_of_the_features() {
        let el = hertz(0.5).elastic;
        let at = |radii| el.reduced_radius(&kin(1e-5, Vector::zeros(), radii));
        assert!((at([0.01, 0.001]) - 1.0 / 1100.0).abs() < 1e-15);
        assert_eq!(at([5e-4, Real::INFINITY]), 5e-4);
        assert_eq!(at([Real::INFINITY, 5e-4]), 5e-4);
        assert_eq!(at([0.0, 0.0]), 1e-3);
        assert_eq!(at([0.0, 5e-4]), 5e-4);
        assert_eq!(at([0.1, 0.1]), 1e-3);
        assert_eq!(at([0.1, Real::INFINITY]), 1e-3);
    }

    /// A shrinking Mindlin stiffness scales the stored tangential force down with it: the
    /// spring's energy never grows without work.
    #[test]
    fn tangential_energy_does_not_grow_when_the_overlap_shrinks() {
        let l = law(0.5);
        let mut st = ContactState::default();
        let radii = [0.001, 0.001];
        l.respond(&kin(1e-4, Vector::zeros(), radii), &mut st);
        // 1 nm of sliding: far below the Coulomb cap.
        l.respond(&kin(1e-4, Vector::x() * 1e-4, radii), &mut st);
        let before = st.stored_tangential;
        assert!(before > 0.0 && st.tangential_force.norm() < 0.1 * 0.46 * st.normal_force);
        // Half the overlap: kt drops by sqrt(2), the force with it, the energy by sqrt(2) too.
        let r = l.respond(&kin(0.5e-4, Vector::zeros(), radii), &mut st);
        let expected = before / (2.0 as Real).sqrt();
        assert!((st.stored_tangential - expected).abs() < 1e-9 * expected);
        assert!((r.dissipated_friction - (before - expected)).abs() < 1e-9 * before);
    }
}
