//! Rolling resistance: the core's two rolling parts and the capped rolling spring they share.
//!
//! Relative rolling: the angular velocity of body `i` minus that of body `j`, its part in the
//! tangent plane ([`ContactKinematics::rolling_angular_velocity`], the definition of Iwashita and
//! Oda 1998). It vanishes when the two bodies turn together whatever their radii, so that a
//! pair turning as one rigid body feels no moment; for a sphere rolling on a board it is the
//! sphere's own rolling rate. (Ai et al. 2011 scale it by `R*` into a rolling velocity; with
//! the moment capped at `mu_r R* fn` the two definitions give the same moments.)
//!
//! The moment `M` acts on body `i` about the contact point, `-M` on body `j`. Its work on the
//! bodies over one velocity-Verlet step is the trapezoid `(M_prev + M_new) / 2 . omega_r dt`,
//! with the mid-step relative angular velocity; the part books the opposite of that work minus
//! the change of its stored energy as rolling dissipation, as the tangential spring does for its
//! force, so that the energy budget closes.
//!
//! The arm `R*` is the reduced radius of curvature of the two features
//! ([`ContactKinematics::effective_radius`]): a sphere of radius `R` on a face gives `R`; a
//! brick's vertex or edge its sweeping radius.

use crate::law::tangential::rotate_into_plane;
use crate::law::{ContactKinematics, ContactState, NormalStep};
use crate::params::{Domain, ParamSpec, Params};
use crate::parts::{MomentStep, PartInfo, RollingPart, RollingPartPlugin};
use crate::{Real, Vector};

/// The lever arm (m) of rolling resistance: `R*`, or zero where it is not finite (two
/// unrounded features).
#[inline]
pub fn rolling_arm(kin: &ContactKinematics) -> Real {
    let r = kin.effective_radius();
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Advances the rolling spring of `state` (its `rolling_moment` and `stored_rolling` as of the
/// previous step) by one step of `kin`: the moment turned into the new tangent plane (its
/// magnitude kept), incremented by `-kr` times the relative rolling rotation of the step
/// `omega_r dt`, capped at `cap` (N m). `kr` in N m/rad.
pub fn rolling_spring(
    kin: &ContactKinematics,
    state: &ContactState,
    kr: Real,
    cap: Real,
) -> MomentStep {
    let acted = rotate_into_plane(state.rolling_moment, &kin.normal);
    let turn: Vector = kin.rolling_angular_velocity() * kin.dt;
    let trial = acted - turn * kr;
    let t = trial.norm();
    let moment = if t > cap { trial * (cap / t) } else { trial };
    let stored = if kr > 0.0 {
        moment.norm_squared() / (2.0 * kr)
    } else {
        0.0
    };
    let work = -0.5 * (acted + moment).dot(&turn);
    MomentStep {
        moment,
        stored,
        dissipated: work - (stored - state.stored_rolling),
    }
}

/// The rolling resistance coefficient, as both rolling parts declare it.
const MU_R: ParamSpec = ParamSpec {
    name: "mu_r",
    unit: "1",
    meaning: "rolling resistance coefficient: the rolling moment is at most mu_r R* fn",
    domain: Domain::NON_NEGATIVE,
    default: None,
};

/// Fraction of `I / dt^2` (`I` the pair's rotational inertia) that the constant-torque part
/// takes as the stiffness of its rigid-plastic element: one step's increment then changes the
/// relative rolling rate by at most a quarter of itself, and the element's own oscillation stays
/// at `omega dt = 1/2`, far from velocity-Verlet's limit of 2 even with 16 points in phase.
pub const RIGID_FRACTION: Real = 0.25;

/// Constant rolling torque (Ai, Chen, Rotter and Ooi 2011, Powder Technol. 206:269, model A):
/// `|M| = mu_r R* fn`, against the relative rolling, while the pair rolls.
///
/// Bare, that moment flips with the sign of a rolling rate that passes zero and makes a body at
/// rest chatter. Here it is the rigid-plastic limit of the rolling spring instead: a spring of
/// stiffness `K = RIGID_FRACTION I / dt^2` (times the stiffness share) on the relative rolling
/// rotation, capped at `mu_r R* fn`. While the pair rolls the spring sits on its cap, opposite
/// to the rolling rate after the first step: the constant torque. It cannot reverse the rolling
/// within a step (its increment changes the rate by a quarter at most), and below the cap it
/// holds the moment a body at rest needs: a sphere on an incline of `tan theta < mu_r` stops
/// and stays. Its elastic energy `|M|^2 / (2 K)` is tiny and is booked as stored rolling energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantTorque {
    /// Rolling resistance coefficient (pure number).
    pub mu_r: Real,
}

impl RollingPart for ConstantTorque {
    #[inline]
    fn step(&self, kin: &ContactKinematics, st: &ContactState, n: &NormalStep) -> MomentStep {
        let k = RIGID_FRACTION * kin.rotational_inertia / (kin.dt * kin.dt) * kin.stiffness_share;
        rolling_spring(kin, st, k, self.mu_r * rolling_arm(kin) * n.force)
    }

    fn rolling_coefficient(&self) -> Option<Real> {
        Some(self.mu_r)
    }
}

/// Elastic-plastic rolling spring (Iwashita and Oda 1998, Int. J. Solids Struct.; the rolling
/// law of Rockable, Richefeu's code): `M` accumulates `-kr` times the relative rolling rotation,
/// turned with the contact frame, capped at `mu_r R* fn`. No rolling dashpot.
///
/// Stability: the spring adds a rotational mode of frequency `sqrt(kr / I)`; velocity-Verlet
/// needs `kr dt^2 / I` well below 4 divided by the number of points in phase (it is not in the
/// law's `max_stiffness`, which bounds translational stiffnesses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticPlastic {
    /// Rolling stiffness (N m/rad) per point.
    pub kr: Real,
    /// Rolling resistance coefficient (pure number).
    pub mu_r: Real,
}

impl RollingPart for ElasticPlastic {
    #[inline]
    fn step(&self, kin: &ContactKinematics, st: &ContactState, n: &NormalStep) -> MomentStep {
        let k = self.kr * kin.stiffness_share;
        rolling_spring(kin, st, k, self.mu_r * rolling_arm(kin) * n.force)
    }

    fn rolling_coefficient(&self) -> Option<Real> {
        Some(self.mu_r)
    }
}

inventory::submit! {
    RollingPartPlugin {
        info: PartInfo {
            name: "constant-torque",
            origin: crate::origin!(),
            summary: "constant rolling torque mu_r R* fn against the relative rolling (Ai et al. \
                      2011, model A), as a rigid-plastic element so that a body at rest stays",
            params: &[MU_R],
            example: &[("mu_r", 0.1)],
            search: &[],
        },
        build: |p: &Params| Ok(Box::new(ConstantTorque { mu_r: p.get("mu_r") })),
    }
}

inventory::submit! {
    RollingPartPlugin {
        info: PartInfo {
            name: "elastic-plastic",
            origin: crate::origin!(),
            summary: "rolling spring kr on the relative rolling rotation capped at mu_r R* fn \
                      (Iwashita and Oda 1998; Rockable)",
            params: &[
                ParamSpec {
                    name: "kr",
                    unit: "N m/rad",
                    meaning: "rolling stiffness per point",
                    domain: Domain::POSITIVE,
                    default: None,
                },
                MU_R,
            ],
            // A 6 g brick (smallest moment of inertia about 1.5e-7 kg m^2) at dt = 1e-5 s:
            // kr dt^2 / I = 7e-3, stable with any number of points.
            example: &[("kr", 0.1), ("mu_r", 0.1)],
            search: &[],
        },
        build: |p: &Params| Ok(Box::new(ElasticPlastic { kr: p.get("kr"), mu_r: p.get("mu_r") })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rolling(w: Real) -> ContactKinematics {
        ContactKinematics {
            relative_angular_velocity: Vector::new(0.0, 0.0, w),
            radii: [0.01, Real::INFINITY],
            rotational_inertia: 4e-7,
            ..ContactKinematics::head_on(1e-5, 0.0)
        }
    }

    fn normal(f: Real) -> NormalStep {
        NormalStep {
            force: f,
            stored: 0.0,
            extra: [0.0; 2],
            stiffness: 1e5,
        }
    }

    /// A steady roll: the constant-torque part sits at mu_r R* fn against the rolling from the
    /// first step, and dissipates exactly that moment times the rotation once at its cap.
    #[test]
    fn constant_torque_opposes_rolling_at_its_cap() {
        let part = ConstantTorque { mu_r: 0.2 };
        let kin = rolling(50.0);
        let mut st = ContactState::default();
        let cap = 0.2 * 0.01 * 1.0;
        let first = part.step(&kin, &st, &normal(1.0));
        assert!(
            (first.moment.z + cap).abs() < 1e-15 * cap,
            "{:?}",
            first.moment
        );
        st.rolling_moment = first.moment;
        st.stored_rolling = first.stored;
        let second = part.step(&kin, &st, &normal(1.0));
        let expected = cap * 50.0 * kin.dt; // |M| |omega| dt, nothing more stored
        assert!((second.dissipated - expected).abs() < 1e-12 * expected);
    }

    /// A pair that turns as one body feels no rolling moment.
    #[test]
    fn no_moment_without_relative_rotation() {
        let part = ElasticPlastic { kr: 1.0, mu_r: 0.2 };
        let kin = ContactKinematics {
            relative_angular_velocity: Vector::zeros(),
            ..rolling(0.0)
        };
        let m = part.step(&kin, &ContactState::default(), &normal(1.0));
        assert_eq!(m.moment, Vector::zeros());
    }

    /// Below its cap the elastic-plastic spring is elastic: rolling forth and back by the same
    /// angle returns every joule it took.
    #[test]
    fn elastic_spring_returns_its_energy() {
        let part = ElasticPlastic {
            kr: 0.1,
            mu_r: 10.0,
        };
        let mut st = ContactState::default();
        let mut dissipated = 0.0;
        for w in [1.0, 1.0, 1.0, -1.0, -1.0, -1.0] {
            let m = part.step(&rolling(w), &st, &normal(1.0));
            dissipated += m.dissipated;
            st.rolling_moment = m.moment;
            st.stored_rolling = m.stored;
        }
        assert!(st.rolling_moment.norm() < 1e-18);
        assert!(dissipated.abs() < 1e-20, "{dissipated}");
    }
}
