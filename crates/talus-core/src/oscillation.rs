//! A support shaken back and forth: a sinusoidal velocity along one direction for a given
//! time (a vibrated box compacting its fill).
//!
//! The velocity is `v(t) = A sin(2 pi f (t - t0))` for `t0 <= t <= t1`, zero outside, so the
//! displacement from `t0` is `A / (2 pi f) (1 - cos(2 pi f (t - t0)))`: over a whole number of
//! cycles the support starts and ends at rest and where it was. Each step moves the support by
//! the exact displacement over the step (its velocity for that step is the mean over it, as the
//! free bodies' is their mid-step velocity), so that its position never drifts from the closed
//! form by more than rounding.

use crate::{Real, Vector};

/// The oscillating motion of a support, a component of its entity: its velocity is this
/// motion's alone (a constant velocity it was spawned with is replaced).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillation {
    /// Peak velocity (m/s): its direction is the axis of the motion.
    pub amplitude: Vector,
    /// Frequency (Hz).
    pub frequency: Real,
    /// Simulated time (s) at which the shaking starts.
    pub start: Real,
    /// Simulated time (s) at which it stops.
    pub end: Real,
}

impl Oscillation {
    /// Angular frequency (rad/s).
    fn omega(&self) -> Real {
        std::f64::consts::TAU * self.frequency
    }

    /// Velocity (m/s) at time `t` (s).
    pub fn velocity(&self, t: Real) -> Vector {
        if t < self.start || t > self.end {
            return Vector::zeros();
        }
        self.amplitude * (self.omega() * (t - self.start)).sin()
    }

    /// Displacement (m) at time `t` (s) from where the support was at `start`.
    pub fn displacement(&self, t: Real) -> Vector {
        let t = t.clamp(self.start, self.end);
        let w = self.omega();
        self.amplitude * ((1.0 - (w * (t - self.start)).cos()) / w)
    }

    /// Mean velocity (m/s) over `[t0, t1]`: the displacement over the step divided by its
    /// length.
    pub fn mean_velocity(&self, t0: Real, t1: Real) -> Vector {
        (self.displacement(t1) - self.displacement(t0)) / (t1 - t0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_velocity_integrates_to_the_closed_form() {
        // 3 m/s peak at 25 Hz from 0.1 s for 2 cycles: summing the mean velocities of 1e-5 s
        // steps gives the closed-form displacement within rounding (1e-15 m per step).
        let o = Oscillation {
            amplitude: Vector::new(0.0, 3.0, 0.0),
            frequency: 25.0,
            start: 0.1,
            end: 0.18,
        };
        let dt = 1e-5;
        let mut x = Vector::zeros();
        for k in 0..20_000 {
            let t = k as Real * dt;
            x += o.mean_velocity(t, t + dt) * dt;
            let exact = o.displacement(t + dt);
            assert!(
                (x - exact).norm() < 1e-12,
                "step {k}: {x:?} against {exact:?}"
            );
        }
        // Peak displacement 2 A / omega at half a cycle, back to zero after whole cycles.
        let w = std::f64::consts::TAU * 25.0;
        assert!((o.displacement(0.12).y - 6.0 / w).abs() < 1e-15);
        assert!(o.displacement(0.2).norm() < 1e-15);
        assert_eq!(o.velocity(0.05), Vector::zeros());
    }
}
