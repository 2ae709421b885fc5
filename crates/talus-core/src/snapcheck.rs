//! Checks of a [`Snapshot`] before it replaces a simulation's state: every number finite and in
//! its domain, every index in range, the ledger of the right size, and the snapshot's materials,
//! supports, free bodies and shapes those of the simulation it is restored into (a checkpoint of
//! another scenario is refused). Every message names the body, shape, contact or material pair.

use crate::components::{Name, ShapeRef, Support};
use crate::simulation::Simulation;
use crate::snapshot::{ShapeRecord, Snapshot};
use crate::Real;

fn finite<const N: usize>(a: &[Real; N]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// Checks that `snap` is consistent in itself (see the module's documentation).
pub fn check_snapshot(snap: &Snapshot) -> Result<(), String> {
    if !(snap.time >= 0.0 && snap.time.is_finite()) {
        return Err(format!(
            "`time` must be a finite time >= 0 s, got {}",
            snap.time
        ));
    }
    if !(snap.dt > 0.0 && snap.dt.is_finite()) {
        return Err(format!("`dt` must be a positive time (s), got {}", snap.dt));
    }
    if let Some((t, steps)) = snap.origin {
        if !(t >= 0.0 && t <= snap.time && steps <= snap.steps) {
            return Err(format!(
                "`origin` ({t} s, step {steps}) must be a time >= 0 s and a step count no later \
                 than the checkpoint's ({} s, step {})",
                snap.time, snap.steps
            ));
        }
    }
    let n = snap.materials.len();
    snap.ledger.check(n).map_err(|e| format!("ledger: {e}"))?;
    for (k, b) in snap.bodies.iter().enumerate() {
        let what = match &b.support {
            Some(name) => format!("bodies[{k}] (support `{name}`)"),
            None => format!("bodies[{k}]"),
        };
        if b.shape as usize >= snap.shapes.len() {
            return Err(format!(
                "{what}: shape {} does not exist ({} shapes)",
                b.shape,
                snap.shapes.len()
            ));
        }
        if b.material as usize >= n {
            return Err(format!(
                "{what}: material {} does not exist ({n} materials)",
                b.material
            ));
        }
        for (field, ok) in [
            ("position", finite(&b.position)),
            ("velocity", finite(&b.velocity)),
            ("angular_velocity", finite(&b.angular_velocity)),
            ("force", finite(&b.force)),
            ("torque", finite(&b.torque)),
        ] {
            if !ok {
                return Err(format!("{what}: `{field}` is not finite"));
            }
        }
        let q = &b.orientation;
        let norm = q.iter().map(|x| x * x).sum::<Real>().sqrt();
        if !(norm > 1e-6 && norm.is_finite()) {
            return Err(format!(
                "{what}: the orientation quaternion {q:?} is not a rotation (norm {norm:e}, \
                 expected 1)"
            ));
        }
        if let Some(t) = b.removed_at {
            if !(t >= 0.0 && t.is_finite()) {
                return Err(format!("{what}: `removed_at` must be >= 0 s, got {t}"));
            }
        }
        if b.support.is_none() {
            let (Some(m), Some(i)) = (b.mass, b.inertia) else {
                return Err(format!(
                    "{what}: a free body needs a `mass` and an `inertia`"
                ));
            };
            if !(m > 0.0 && m.is_finite()) {
                return Err(format!("{what}: `mass` must be > 0 kg, got {m}"));
            }
            if !i.iter().all(|&x| x > 0.0 && x.is_finite()) {
                return Err(format!(
                    "{what}: `inertia` must be three moments > 0 kg m^2, got {i:?}"
                ));
            }
        }
    }
    for (k, c) in snap.contacts.iter().enumerate() {
        let s = &c.state;
        let ok = finite(&c.point)
            && [
                s.overlap,
                s.normal_force,
                s.stored_normal,
                s.stored_tangential,
                s.stored_rolling,
            ]
            .iter()
            .chain(s.rolling_moment.iter())
            .chain(s.extra.iter())
            .chain(s.normal.iter())
            .chain(s.tangential_force.iter())
            .all(|x| x.is_finite());
        if !ok {
            return Err(format!(
                "contacts[{k}] (bodies {} and {}): a number of its state is not finite",
                c.i, c.j
            ));
        }
    }
    Ok(())
}

/// Whether two shapes are the same (topology and radius equal, vertices within 1e-9 of the
/// size: they went through a text file and a principal-frame transformation).
fn same_shape(a: &ShapeRecord, b: &ShapeRecord) -> bool {
    let scale = a
        .vertices
        .iter()
        .map(|v| v.iter().map(|x| x.abs()).fold(0.0, Real::max))
        .fold(a.radius, Real::max)
        .max(Real::MIN_POSITIVE);
    a.faces == b.faces
        && a.free_edges == b.free_edges
        && a.vertices.len() == b.vertices.len()
        && (a.radius - b.radius).abs() <= 1e-9 * scale
        && a.vertices
            .iter()
            .zip(&b.vertices)
            .all(|(p, q)| p.iter().zip(q).all(|(x, y)| (x - y).abs() <= 1e-9 * scale))
}

/// Checks that `snap` belongs to the scenario `sim` was built from: the same materials, supports
/// the scenario has (by name; some may have been removed), as many free bodies, and shapes the
/// simulation knows. A simulation without
/// any body (built only to receive a snapshot) accepts any.
pub fn check_against(snap: &Snapshot, sim: &Simulation) -> Result<(), String> {
    if snap.materials != sim.materials() {
        return Err(format!(
            "the checkpoint's materials {:?} differ from the scenario's {:?}",
            snap.materials,
            sim.materials()
        ));
    }
    let world = sim.world();
    let free = sim.free_body_count();
    let mut supports: Vec<String> = world
        .query::<(&Name, &Support)>()
        .iter()
        .map(|(n, _)| n.0.clone())
        .collect();
    if free == 0 && supports.is_empty() {
        return Ok(());
    }
    let snap_free = snap.bodies.iter().filter(|b| b.support.is_none()).count();
    if snap_free != free {
        return Err(format!(
            "the checkpoint holds {snap_free} free bodies, the scenario {free}: it is a \
             checkpoint of another scenario"
        ));
    }
    // Supports removed before the checkpoint (a gate) are missing from it; any other is the
    // scenario's.
    let theirs: Vec<String> = snap
        .bodies
        .iter()
        .filter_map(|b| b.support.clone())
        .collect();
    if let Some(unknown) = theirs.iter().find(|n| !supports.contains(n)) {
        supports.sort();
        return Err(format!(
            "the checkpoint's support `{unknown}` is not one of the scenario's {supports:?}"
        ));
    }
    let known: Vec<ShapeRecord> = {
        let mut used: Vec<u32> = world.query::<&ShapeRef>().iter().map(|s| s.0).collect();
        used.sort_unstable();
        used.dedup();
        used.iter()
            .map(|&k| ShapeRecord::of(sim.shape(ShapeRef(k)), sim.terrain(ShapeRef(k))))
            .collect()
    };
    let mut used: Vec<u32> = snap.bodies.iter().map(|b| b.shape).collect();
    used.sort_unstable();
    used.dedup();
    for k in used {
        if !known
            .iter()
            .any(|s| same_shape(s, &snap.shapes[k as usize]))
        {
            return Err(format!(
                "the checkpoint's shape {k} ({} vertices, radius {} m) is none of the \
                 scenario's shapes",
                snap.shapes[k as usize].vertices.len(),
                snap.shapes[k as usize].radius
            ));
        }
    }
    Ok(())
}
