//! Rigid-body kinematics for the free flight: the pose that best fits tracked points (Kabsch), and
//! the torque-free rotation of an asymmetric body (Euler's equations in the principal frame).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion};
use talus_core::{Real, Rotation, Vector};

/// The rigid motion `(R, p)` minimising `sum |R b_k + p - m_k|^2` over body-frame points `b_k`
/// (m) and measured points `m_k` (m): Kabsch's solution by SVD. `None` for fewer than three
/// points or collinear ones.
pub fn fit_pose(body: &[Vector], measured: &[Vector]) -> Option<(Rotation, Vector)> {
    let n = body.len();
    if n < 3 || measured.len() != n {
        return None;
    }
    let cb = body.iter().sum::<Vector>() / n as Real;
    let cm = measured.iter().sum::<Vector>() / n as Real;
    let mut h = Matrix3::zeros();
    for (b, m) in body.iter().zip(measured) {
        h += (b - cb) * (m - cm).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let s = svd.singular_values;
    // Collinear points leave the rotation about their line undetermined.
    if s[1] <= 1e-12 * s[0].max(Real::MIN_POSITIVE) {
        return None;
    }
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector::new(1.0, 1.0, d)) * u.transpose();
    let rot = Rotation::from_matrix(&r);
    Some((rot, cm - rot * cb))
}

/// Angular velocity (rad/s, world frame) of a body of principal moments `inertia` (kg m^2) at
/// orientation `q` (principal frame to world) with angular momentum `l` (kg m^2/s, world frame).
pub fn angular_velocity(q: &Rotation, inertia: &Vector, l: &Vector) -> Vector {
    let body = q.inverse() * l;
    q * body.component_div(inertia)
}

/// Angular momentum (kg m^2/s, world frame) of a body of principal moments `inertia` at
/// orientation `q` spinning at `w` (rad/s, world frame).
pub fn angular_momentum(q: &Rotation, inertia: &Vector, w: &Vector) -> Vector {
    q * inertia.component_mul(&(q.inverse() * w))
}

/// Time derivative of the unit quaternion `q` under the world-frame angular velocity `w`:
/// `dq/dt = (0, w) q / 2`.
fn quaternion_rate(q: &Quaternion<Real>, inertia: &Vector, l: &Vector) -> Quaternion<Real> {
    let uq = UnitQuaternion::new_normalize(*q);
    let w = angular_velocity(&uq, inertia, l);
    Quaternion::new(0.0, w.x, w.y, w.z) * q * 0.5
}

/// Torque-free rotation: the orientation after time `tau` (s, may be negative) of a body that
/// starts at `q` with world-frame angular momentum `l` (conserved), integrated by classical
/// Runge-Kutta with steps of at most `max_step` (s). Angular momentum and kinetic energy are
/// conserved by the exact motion; RK4 keeps them to `O((w h)^4)` per unit time.
pub fn torque_free(
    q: &Rotation,
    inertia: &Vector,
    l: &Vector,
    tau: Real,
    max_step: Real,
) -> Rotation {
    if tau == 0.0 {
        return *q;
    }
    let n = (tau.abs() / max_step).ceil().max(1.0) as usize;
    let h = tau / n as Real;
    let mut x = q.into_inner();
    for _ in 0..n {
        let k1 = quaternion_rate(&x, inertia, l);
        let k2 = quaternion_rate(&(x + k1 * (0.5 * h)), inertia, l);
        let k3 = quaternion_rate(&(x + k2 * (0.5 * h)), inertia, l);
        let k4 = quaternion_rate(&(x + k3 * h), inertia, l);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        x = x.normalize();
    }
    UnitQuaternion::new_normalize(x)
}

/// Orientations at each of the times `taus` (s, relative to the reference, any sign, any order)
/// of a torque-free body that is at `q` with angular momentum `l` at time 0. Integrates once in
/// each direction through the sorted times.
pub fn torque_free_at(
    q: &Rotation,
    inertia: &Vector,
    l: &Vector,
    taus: &[Real],
    max_step: Real,
) -> Vec<Rotation> {
    let mut out = vec![*q; taus.len()];
    let mut order: Vec<usize> = (0..taus.len()).collect();
    order.sort_by(|&a, &b| taus[a].total_cmp(&taus[b]));
    // Forward through the non-negative times, backward through the negative ones.
    let (mut cur, mut at) = (*q, 0.0);
    for &k in order.iter().filter(|&&k| taus[k] >= 0.0) {
        cur = torque_free(&cur, inertia, l, taus[k] - at, max_step);
        at = taus[k];
        out[k] = cur;
    }
    let (mut cur, mut at) = (*q, 0.0);
    for &k in order.iter().rev().filter(|&&k| taus[k] < 0.0) {
        cur = torque_free(&cur, inertia, l, taus[k] - at, max_step);
        at = taus[k];
        out[k] = cur;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kabsch_recovers_a_rigid_motion_exactly() {
        let body = [
            Vector::new(0.0145, 0.0065, 0.003),
            Vector::new(-0.0145, 0.0065, -0.003),
            Vector::new(0.0145, -0.0065, -0.003),
            Vector::new(-0.0145, -0.0065, 0.003),
        ];
        let r = Rotation::from_scaled_axis(Vector::new(0.3, -1.2, 2.0));
        let p = Vector::new(0.1, 0.05, -0.02);
        let m: Vec<Vector> = body.iter().map(|b| r * b + p).collect();
        let (r2, p2) = fit_pose(&body, &m).unwrap();
        assert!(r2.angle_to(&r) < 1e-12);
        assert!((p2 - p).norm() < 1e-15);
        assert!(fit_pose(&body[..2], &m[..2]).is_none());
    }

    /// Kinetic energy and angular momentum of the torque-free motion are conserved, and the
    /// motion is reversible: forward then backward comes back to the start.
    #[test]
    fn torque_free_conserves_energy_and_is_reversible() {
        let inertia = Vector::new(1.50e-7, 5.34e-7, 6.17e-7);
        let q = Rotation::from_scaled_axis(Vector::new(0.2, 0.4, -0.1));
        // Near the intermediate axis: the unstable, most demanding case.
        let w = q * Vector::new(1.0, 40.0, 1.0);
        let l = angular_momentum(&q, &inertia, &w);
        let energy = |q: &Rotation| {
            let wb = q.inverse() * angular_velocity(q, &inertia, &l);
            0.5 * wb.dot(&inertia.component_mul(&wb))
        };
        let q1 = torque_free(&q, &inertia, &l, 0.3, 1e-4);
        assert!((energy(&q1) - energy(&q)).abs() < 1e-9 * energy(&q));
        // The body has turned a lot (the spin flips about the intermediate axis).
        assert!(q1.angle_to(&q) > 0.5);
        let back = torque_free(&q1, &inertia, &l, -0.3, 1e-4);
        assert!(back.angle_to(&q) < 1e-9);
        let at = torque_free_at(&q, &inertia, &l, &[0.3, -0.1, 0.1], 1e-4);
        assert!(at[0].angle_to(&q1) < 1e-9);
        let qm = torque_free(&q, &inertia, &l, -0.1, 1e-4);
        assert!(at[1].angle_to(&qm) < 1e-9);
    }
}
