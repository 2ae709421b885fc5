//! The state of a simulation as numpy arrays, read from its synchronised ECS world.
//!
//! One copy is made per call: the bodies' state lives interleaved in the world's components
//! (position and orientation together in `Pose`, linear and angular velocity in `Velocity`) and
//! in the solver's private dense arrays, so no numpy layout can view it in place. Each array
//! is filled once in Rust and its buffer handed to numpy as it is (no second copy).

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use talus_core::{
    BodyId, ContactForce, EnergyBudget, Inertia, Name, Pose, Simulation, SubContact, Support,
    Velocity,
};

/// Rows of `width` numbers as an `(n, width)` float64 array (the buffer moved, not copied).
fn rows<'py>(py: Python<'py>, flat: Vec<f64>, width: usize) -> Bound<'py, PyArray2<f64>> {
    let n = flat.len() / width;
    Array2::from_shape_vec((n, width), flat)
        .expect("the buffer holds n rows of `width` numbers")
        .into_pyarray(py)
}

/// The free bodies (bricks) of a simulation at one moment, in the order of their ids.
///
/// Arrays, one row per free body, world frame, SI units: `ids` (n,) int64, the body ids that
/// observers' files use; `positions` (n, 3) m, centres of mass; `orientations` (n, 4), unit
/// quaternions (w, x, y, z) turning the body's principal frame into the world frame;
/// `velocities` (n, 3) m/s; `angular_velocities` (n, 3) rad/s; `masses` (n,) kg;
/// `inertia` (n, 3) kg m^2, principal moments about the centre of mass; `forces` (n, 3) N and
/// `torques` (n, 3) N m, the net contact force and its moment about the centre of mass at the
/// last step (gravity excluded).
#[pyclass(name = "Bodies", module = "talus", frozen, get_all)]
pub struct Bodies {
    /// Body ids (n,).
    pub ids: Py<PyArray1<i64>>,
    /// Centres of mass (n, 3), m.
    pub positions: Py<PyArray2<f64>>,
    /// Principal-frame orientations as quaternions (w, x, y, z), (n, 4).
    pub orientations: Py<PyArray2<f64>>,
    /// Velocities of the centres of mass (n, 3), m/s.
    pub velocities: Py<PyArray2<f64>>,
    /// Angular velocities (n, 3), rad/s.
    pub angular_velocities: Py<PyArray2<f64>>,
    /// Masses (n,), kg.
    pub masses: Py<PyArray1<f64>>,
    /// Principal moments of inertia (n, 3), kg m^2.
    pub inertia: Py<PyArray2<f64>>,
    /// Net contact forces (n, 3), N.
    pub forces: Py<PyArray2<f64>>,
    /// Net contact torques about the centres of mass (n, 3), N m.
    pub torques: Py<PyArray2<f64>>,
}

/// Reads the free bodies of `sim` (its world synchronised, as after `advance`).
pub fn bodies(py: Python<'_>, sim: &Simulation) -> Bodies {
    let world = sim.world();
    let mut q = world.query::<(&BodyId, &Pose, &Velocity, &Inertia, Option<&ContactForce>)>();
    let mut all: Vec<_> = q.iter().collect();
    all.sort_by_key(|(id, ..)| **id);
    let n = all.len();
    let (mut ids, mut masses) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut flat: [Vec<f64>; 7] = std::array::from_fn(|_| Vec::with_capacity(4 * n));
    for (id, pose, vel, inertia, force) in all {
        ids.push(id.0 as i64);
        masses.push(inertia.mass);
        let q = pose.orientation.quaternion();
        let f = force.copied().unwrap_or_default();
        flat[0].extend(pose.position.iter());
        flat[1].extend([q.w, q.i, q.j, q.k]);
        flat[2].extend(vel.linear.iter());
        flat[3].extend(vel.angular.iter());
        flat[4].extend(inertia.principal.iter());
        flat[5].extend(f.force.iter());
        flat[6].extend(f.torque.iter());
    }
    let [p, o, v, w, i, f, t] = flat;
    Bodies {
        ids: ids.into_pyarray(py).unbind(),
        positions: rows(py, p, 3).unbind(),
        orientations: rows(py, o, 4).unbind(),
        velocities: rows(py, v, 3).unbind(),
        angular_velocities: rows(py, w, 3).unbind(),
        masses: masses.into_pyarray(py).unbind(),
        inertia: rows(py, i, 3).unbind(),
        forces: rows(py, f, 3).unbind(),
        torques: rows(py, t, 3).unbind(),
    }
}

/// The active sub-contacts (contact points) of a simulation at one moment, one row each.
///
/// `body_i`, `body_j` (m,) int64: the two bodies' ids (a support's id too; `support_i`,
/// `support_j` (m,) bool say which are supports); `points` (m, 3) m, the contact points;
/// `normals` (m, 3), unit normals from body j towards body i; `overlaps` (m,) m, the overlap of
/// the swept spheres; `normal_forces` (m,) N, the normal force magnitude (>= 0) pushing body i
/// along the normal; `tangential_forces` (m, 3) N, the tangential force on body i (body j gets
/// the opposite of both).
#[pyclass(name = "Contacts", module = "talus", frozen, get_all)]
pub struct Contacts {
    /// Id of body i (m,).
    pub body_i: Py<PyArray1<i64>>,
    /// Id of body j (m,).
    pub body_j: Py<PyArray1<i64>>,
    /// Whether body i is a support (m,).
    pub support_i: Py<PyArray1<bool>>,
    /// Whether body j is a support (m,).
    pub support_j: Py<PyArray1<bool>>,
    /// Contact points (m, 3), m.
    pub points: Py<PyArray2<f64>>,
    /// Unit normals from body j towards body i (m, 3).
    pub normals: Py<PyArray2<f64>>,
    /// Overlaps (m,), m.
    pub overlaps: Py<PyArray1<f64>>,
    /// Normal force magnitudes (m,), N.
    pub normal_forces: Py<PyArray1<f64>>,
    /// Tangential forces on body i (m, 3), N.
    pub tangential_forces: Py<PyArray2<f64>>,
}

/// Reads the sub-contacts of `sim`'s synchronised world, sorted by (body i, body j).
pub fn contacts(py: Python<'_>, sim: &Simulation) -> Contacts {
    let world = sim.world();
    let id = |e| sim.body_id(e).map_or(-1, |b| b.0 as i64);
    let support = |e| world.get::<&Support>(e).is_ok();
    let mut q = world.query::<&SubContact>();
    let mut all: Vec<(i64, i64, &SubContact)> =
        q.iter().map(|c| (id(c.body_i), id(c.body_j), c)).collect();
    all.sort_by_key(|(i, j, _)| (*i, *j));
    let m = all.len();
    let (mut bi, mut bj) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let (mut si, mut sj) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let (mut overlaps, mut fnorm) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let mut flat: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(3 * m));
    for (i, j, c) in all {
        bi.push(i);
        bj.push(j);
        si.push(support(c.body_i));
        sj.push(support(c.body_j));
        overlaps.push(c.overlap);
        fnorm.push(c.normal_force);
        flat[0].extend(c.point.iter());
        flat[1].extend(c.normal.iter());
        flat[2].extend(c.tangential_force.iter());
    }
    let [p, nrm, t] = flat;
    Contacts {
        body_i: bi.into_pyarray(py).unbind(),
        body_j: bj.into_pyarray(py).unbind(),
        support_i: si.into_pyarray(py).unbind(),
        support_j: sj.into_pyarray(py).unbind(),
        points: rows(py, p, 3).unbind(),
        normals: rows(py, nrm, 3).unbind(),
        overlaps: overlaps.into_pyarray(py).unbind(),
        normal_forces: fnorm.into_pyarray(py).unbind(),
        tangential_forces: rows(py, t, 3).unbind(),
    }
}

/// The supports (boards, walls, gate) still in a simulation, in the order of their ids:
/// `ids` (k,), `names` (list of str), `positions` (k, 3) m, `orientations` (k, 4) quaternions
/// (w, x, y, z), `velocities` (k, 3) m/s, `angular_velocities` (k, 3) rad/s (prescribed).
#[pyclass(name = "Supports", module = "talus", frozen, get_all)]
pub struct Supports {
    /// Support ids (k,).
    pub ids: Py<PyArray1<i64>>,
    /// Names given in the scenario.
    pub names: Vec<String>,
    /// Positions of the shapes' origins (k, 3), m.
    pub positions: Py<PyArray2<f64>>,
    /// Orientations as quaternions (w, x, y, z), (k, 4).
    pub orientations: Py<PyArray2<f64>>,
    /// Prescribed velocities (k, 3), m/s.
    pub velocities: Py<PyArray2<f64>>,
    /// Prescribed angular velocities (k, 3), rad/s.
    pub angular_velocities: Py<PyArray2<f64>>,
}

/// Reads the supports of `sim`'s synchronised world.
pub fn supports(py: Python<'_>, sim: &Simulation) -> Supports {
    let world = sim.world();
    let mut q = world.query::<(&BodyId, &Name, &Pose, &Velocity, &Support)>();
    let mut all: Vec<_> = q.iter().collect();
    all.sort_by_key(|(id, ..)| **id);
    let mut ids = Vec::new();
    let mut names = Vec::new();
    let mut flat: [Vec<f64>; 4] = Default::default();
    for (id, name, pose, vel, _) in all {
        ids.push(id.0 as i64);
        names.push(name.0.clone());
        let q = pose.orientation.quaternion();
        flat[0].extend(pose.position.iter());
        flat[1].extend([q.w, q.i, q.j, q.k]);
        flat[2].extend(vel.linear.iter());
        flat[3].extend(vel.angular.iter());
    }
    let [p, o, v, w] = flat;
    Supports {
        ids: ids.into_pyarray(py).unbind(),
        names,
        positions: rows(py, p, 3).unbind(),
        orientations: rows(py, o, 4).unbind(),
        velocities: rows(py, v, 3).unbind(),
        angular_velocities: rows(py, w, 3).unbind(),
    }
}

/// The energy budget as a dict (J; time in s): `time`, `potential` (-sum m g.x of the free
/// bodies, zero at the origin), `kinetic` (3,) translational along x, y, z, `kinetic_rotation`,
/// `kinetic_total`, `stored_elastic` (in the active contacts), `pairs` (list of material-name
/// pairs), `dissipation` (len(pairs), 3) cumulative per pair and mechanism (normal, friction,
/// rolling), `dissipated` (their sum), `total` (potential + kinetic + stored + dissipated),
/// and, against `initial_total` and `initial_potential`, `balance_error` (total - initial
/// total) and `released` (the larger of the potential energy lost and the energy dissipated:
/// the scale the balance error is judged against).
pub fn budget<'py>(
    py: Python<'py>,
    b: &EnergyBudget,
    initial_total: f64,
    initial_potential: f64,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("time", b.time)?;
    d.set_item("potential", b.potential)?;
    d.set_item("kinetic", b.kinetic.to_vec().into_pyarray(py))?;
    d.set_item("kinetic_rotation", b.kinetic_rotation)?;
    d.set_item("kinetic_total", b.kinetic_total())?;
    d.set_item("stored_elastic", b.stored_elastic)?;
    let pairs: Vec<(String, String)> = b
        .dissipation
        .iter()
        .map(|p| (p.materials[0].clone(), p.materials[1].clone()))
        .collect();
    d.set_item("pairs", pairs)?;
    let flat: Vec<f64> = b
        .dissipation
        .iter()
        .flat_map(|p| [p.normal, p.friction, p.rolling.unwrap_or(0.0)])
        .collect();
    d.set_item("dissipation", rows(py, flat, 3))?;
    d.set_item("dissipated", b.dissipated())?;
    d.set_item("total", b.total())?;
    d.set_item("balance_error", b.total() - initial_total)?;
    d.set_item(
        "released",
        (initial_potential - b.potential).max(b.dissipated()),
    )?;
    Ok(d)
}
