//! A small, fully specified random generator, so that a seed gives the same packing on every
//! machine and with every version of the dependencies.

use talus_core::{Real, Rotation};

/// SplitMix64 (Steele, Lea, Flood 2014): 64-bit state, one multiply-xorshift chain per draw.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1).
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }

    /// A standard normal number (mean 0, standard deviation 1), by the Box-Muller transform
    /// (one draw of the pair; the other is not kept, so that each call uses two uniforms).
    pub fn normal(&mut self) -> Real {
        use std::f64::consts::TAU;
        // 1 - u is in (0, 1]: its logarithm is finite.
        let (u1, u2) = (1.0 - self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    /// A unit vector uniformly distributed over the sphere (a uniform height and azimuth:
    /// Archimedes' hat-box theorem).
    pub fn unit_vector(&mut self) -> talus_core::Vector {
        use std::f64::consts::TAU;
        let z = 2.0 * self.uniform() - 1.0;
        let phi = TAU * self.uniform();
        let rho = (1.0 - z * z).max(0.0).sqrt();
        talus_core::Vector::new(rho * phi.cos(), rho * phi.sin(), z)
    }

    /// A rotation uniformly distributed over SO(3) (Shoemake 1992).
    pub fn rotation(&mut self) -> Rotation {
        use std::f64::consts::TAU;
        let (u1, u2, u3) = (self.uniform(), self.uniform(), self.uniform());
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        let q = nalgebra::Quaternion::new(
            a * (TAU * u2).sin(),
            a * (TAU * u2).cos(),
            b * (TAU * u3).sin(),
            b * (TAU * u3).cos(),
        );
        Rotation::from_quaternion(q)
    }

    /// A uniformly random turn about y (a full turn, or within [-max_yaw, max_yaw] rad), then a
    /// tilt by an angle uniform in [0, max_tilt] (rad) about a uniformly random axis of the x-z
    /// plane.
    pub fn yaw_tilt(&mut self, max_yaw: Option<Real>, max_tilt: Real) -> Rotation {
        use std::f64::consts::TAU;
        let u = self.uniform();
        let angle = match max_yaw {
            None => TAU * u,
            Some(m) => (2.0 * u - 1.0) * m,
        };
        let yaw = Rotation::from_axis_angle(&nalgebra::Vector3::y_axis(), angle);
        let phi = TAU * self.uniform();
        let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(phi.cos(), 0.0, phi.sin()));
        Rotation::from_axis_angle(&axis, max_tilt * self.uniform()) * yaw
    }
}
