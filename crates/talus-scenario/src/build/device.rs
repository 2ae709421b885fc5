//! The device's geometry: its tilt about a hinge line (a rigid rotation of the supports it moves
//! and of every free body), the gravity of the preparation, and the slope and top point the
//! report measures from.

use crate::{quoted, v3, Loaded, ScenarioError};
use talus_core::{Pose, Rotation, Vector};

/// The device's tilt, checked, as the building applies it.
pub(super) struct Tilt<'a> {
    /// The rotation and a point of its hinge line (m); `None` without a tilt.
    pub(super) turn: Option<(Rotation, Vector)>,
    /// The supports that stay as they are; `None` without a tilt (then nothing moves).
    fixed: Option<&'a [String]>,
}

impl Tilt<'_> {
    /// A pose (m, rotation) turned about the hinge line.
    pub(super) fn pose(&self, p: Pose) -> Pose {
        match &self.turn {
            Some((r, o)) => Pose {
                position: o + r * (p.position - o),
                orientation: r * p.orientation,
            },
            None => p,
        }
    }

    /// A vector (a velocity in m/s or rad/s, an amplitude in m) turned with the tilt.
    pub(super) fn vector(&self, v: Vector) -> Vector {
        self.turn.as_ref().map_or(v, |(r, _)| r * v)
    }

    /// Whether the support `name` stays as it is: listed as fixed, or there is no tilt.
    pub(super) fn keeps(&self, name: &str) -> bool {
        self.fixed.is_none_or(|f| f.iter().any(|x| x == name))
    }
}

impl Loaded {
    /// The tilt as a rotation and a point of its hinge line, checked: `None` without one.
    fn tilt(&self) -> Result<Option<(Rotation, Vector)>, ScenarioError> {
        let Some(t) = &self.scenario.tilt else {
            return Ok(None);
        };
        if !t.degrees.is_finite() || !t.hinge.iter().all(|x| x.is_finite()) {
            return Err(self.err(
                "tilt".into(),
                &["tilt"],
                "a tilt needs a finite hinge (m) and angle (deg)",
            ));
        }
        for f in &t.fixed {
            if !self.scenario.supports.iter().any(|d| &d.name == f) {
                return Err(self.unknown_support("tilt.fixed", &["tilt", &quoted(f)], f));
            }
        }
        let r = Rotation::from_axis_angle(&Vector::z_axis(), t.degrees.to_radians());
        Ok(Some((r, Vector::new(t.hinge[0], t.hinge[1], 0.0))))
    }

    /// The tilt, checked, with the supports it leaves in place.
    pub(super) fn device_tilt(&self) -> Result<Tilt<'_>, ScenarioError> {
        Ok(Tilt {
            turn: self.tilt()?,
            fixed: self.scenario.tilt.as_ref().map(|t| t.fixed.as_slice()),
        })
    }

    /// Gravity (m/s^2) the packing settles under: the preparation's own, turned with the tilt,
    /// or the run's.
    pub fn preparation_gravity(&self) -> Result<Vector, ScenarioError> {
        Ok(self.preparation_gravity_turned(&self.tilt()?))
    }

    /// [`Self::preparation_gravity`] under a tilt already checked (`turn`, as `tilt` gives it).
    pub(super) fn preparation_gravity_turned(&self, turn: &Option<(Rotation, Vector)>) -> Vector {
        let s = &self.scenario;
        match s.preparation.as_ref().and_then(|p| p.gravity) {
            Some(g) => turn.map_or(v3(g), |(r, _)| r * v3(g)),
            None => v3(s.gravity),
        }
    }

    /// The device's slope angle (deg) and phi_ap top point (m) for the report, the tilt applied;
    /// `None` for what the scenario does not state.
    pub fn report_geometry(&self) -> (Option<f64>, Option<[f64; 2]>) {
        let s = &self.scenario;
        let (deg, hinge) = s
            .tilt
            .as_ref()
            .map_or((0.0, [0.0; 2]), |t| (t.degrees, t.hinge));
        let top = s.top_point.map(|[x, y]| {
            let (sin, cos) = deg.to_radians().sin_cos();
            let (dx, dy) = (x - hinge[0], y - hinge[1]);
            [
                hinge[0] + cos * dx - sin * dy,
                hinge[1] + sin * dx + cos * dy,
            ]
        });
        (s.slope_deg.map(|a| a - deg), top)
    }
}
