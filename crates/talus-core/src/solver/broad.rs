//! Level 1 of the Verlet list, the broad phase: the body pairs closer than the pair margin,
//! by bounding spheres then core boxes, on a uniform grid for free bodies and by direct tests
//! against supports.

use super::bodies::{BodyKind, BodyState, Features, ShapeEntry};
use super::store::f32_below;
use crate::energy::EnergyLedger;
use crate::{Real, Vector};
use rayon::prelude::*;
use talus_geometry::contact::point_core_distance;
use talus_geometry::math::Matrix3;

/// Bodies per parallel work item of the level-1 search.
const FIND_CHUNK: usize = 512;
/// Bits of each cell coordinate in the level-1 grid's key (three in 64 bits).
const CELL_BITS: u32 = 21;
/// A lower bound (m) of the gap between the rounded shapes of two bodies: the largest separation
/// of their core bounding boxes along the 15 axes of the separating-axis test (the boxes' axes
/// and their cross products), minus both radii. The true gap is at least the separation along
/// any one axis; for flat bricks it is far tighter than the bounding spheres.
fn box_gap(a: &BodyState, b: &BodyState, shapes: &[ShapeEntry]) -> Real {
    let (sa, sb) = (
        &shapes[a.shape as usize].shape,
        &shapes[b.shape as usize].shape,
    );
    let ((ca, ha), (cb, hb)) = (sa.core_box(), sb.core_box());
    let (ra, rb) = (a.rmat(), b.rmat());
    let d = (b.pos + rb * cb) - (a.pos + ra * ca);
    let extent = |r: &Matrix3, h: &Vector, axis: &Vector| {
        (0..3)
            .map(|k| h[k] * r.column(k).dot(axis).abs())
            .sum::<Real>()
    };
    let mut sep = Real::NEG_INFINITY;
    let mut test = |axis: Vector| {
        let len = axis.norm();
        if len > 1e-9 {
            let u = axis / len;
            sep = sep.max(d.dot(&u).abs() - extent(&ra, &ha, &u) - extent(&rb, &hb, &u));
        }
    };
    for k in 0..3 {
        test(ra.column(k).into_owned());
        test(rb.column(k).into_owned());
        for m in 0..3 {
            test(ra.column(k).cross(&rb.column(m)));
        }
    }
    sep - sa.radius() - sb.radius()
}

/// Keys `(i, j)` of the body pairs closer than `margin`, by bounding spheres then core boxes, and
/// only of material classes that have a law: a uniform grid for free bodies,
/// and a direct test of each free body against each support. Sorted by `(i, j)`. Also sets each
/// free body's slack to the supports it is not paired with.
pub(crate) fn find_pairs(
    bodies: &mut [BodyState],
    feats: &Features,
    shapes: &[ShapeEntry],
    kinds: &[BodyKind],
    class_law: &[Option<u16>],
    ledger: &EnergyLedger,
    margin: Real,
) -> Keys {
    let reach = |b: &BodyState| shapes[b.shape as usize].reach();
    let free: Vec<u32> = (0..bodies.len() as u32)
        .filter(|&b| !bodies[b as usize].kind_in(kinds).support)
        .collect();
    let supports: Vec<usize> = (0..bodies.len())
        .filter(|&b| bodies[b].kind_in(kinds).support)
        .collect();
    let max_reach = (free.iter())
        .map(|&b| reach(&bodies[b as usize]))
        .fold(0.0, Real::max);
    let cell = 2.0 * max_reach + margin;
    // Cell coordinates, each wrapped modulo 2^21 into one 64-bit key: neighbouring cells stay
    // neighbours under the wrap, so no pair is missed; far cells that alias only add pairs
    // that the distance tests below reject.
    let coords = |p: &Vector| (p / cell).map(|c| c.floor() as i64);
    let key = |c: [i64; 3]| {
        const MASK: i64 = (1 << CELL_BITS) - 1;
        c.iter()
            .fold(0u64, |k, &x| (k << CELL_BITS) | (x & MASK) as u64)
    };
    let mut keyed: Vec<(u64, u32)> = (free.iter())
        .map(|&b| (key(coords(&bodies[b as usize].pos).into()), b))
        .collect();
    keyed.par_sort_unstable();
    // Only pairs of material classes that have a law.
    let make = |i: usize, j: usize| -> Option<(u32, u32)> {
        let (a, b) = (i.min(j), i.max(j));
        let material = |b: usize| bodies[b].kind_in(kinds).material;
        class_law[ledger.class(material(a), material(b))]?;
        Some((a as u32, b as u32))
    };
    // The pairs of free body `i`, appended to `out` (those whose first body is a support of
    // lower index to `below`), and its slack to the supports (m).
    let find_for = |i: usize,
                    out: &mut Vec<(u32, u32)>,
                    below: &mut Vec<(u32, u32)>,
                    near: &mut Vec<u32>|
     -> Real {
        let bi = &bodies[i];
        let c = coords(&bi.pos);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    // Wrapping: the key is modulo 2^21 anyway (saturated coordinates of a body
                    // sent to infinity must not overflow).
                    let k = key([
                        c.x.wrapping_add(dx),
                        c.y.wrapping_add(dy),
                        c.z.wrapping_add(dz),
                    ]);
                    let lo = keyed.partition_point(|e| e.0 < k);
                    for &(kk, j) in &keyed[lo..] {
                        if kk != k {
                            break;
                        }
                        let j = j as usize;
                        let bj = &bodies[j];
                        if j > i
                            && (bi.pos - bj.pos).norm() < reach(bi) + reach(bj) + margin
                            && box_gap(bi, bj, shapes) < margin
                        {
                            out.extend(make(i, j));
                        }
                    }
                }
            }
        }
        let mut slack = Real::INFINITY;
        for &s in &supports {
            let entry = &shapes[bodies[s].shape as usize];
            let ss = &entry.shape;
            let posed = feats.view(s, &bodies[s], ss);
            let distance = match &entry.terrain {
                // Looked for among the triangles within two margins (beyond, the slack is
                // taken as what that leaves: a lower bound), and only until one is near enough
                // to pair.
                Some(t) => {
                    let pairs = reach(bi) + ss.radius() + margin;
                    t.distance_bound(&posed, &bi.pos, pairs, pairs + margin, near)
                }
                None => point_core_distance(&bi.pos, &posed),
            };
            let gap = distance - reach(bi) - ss.radius();
            if gap < margin {
                if s < i {
                    below.extend(make(i, s));
                } else {
                    out.extend(make(i, s));
                }
            } else {
                slack = slack.min(gap);
            }
        }
        slack
    };
    // One list per task of bodies, not one per body: a rebuild leaves few holes in the heap.
    // A task's pairs, its pairs with a support first, its bodies' slacks:
    type Found = (Vec<(u32, u32)>, Vec<(u32, u32)>, Vec<Real>);
    let found: Vec<Found> = free
        .par_chunks(FIND_CHUNK)
        .map(|task| {
            let (mut out, mut below, mut near) = (Vec::new(), Vec::new(), Vec::new());
            let slacks = task
                .iter()
                .map(|&i| find_for(i as usize, &mut out, &mut below, &mut near))
                .collect();
            out.sort_unstable();
            out.shrink_to_fit(); // every task's list is held until the rebuild is done
            (out, below, slacks)
        })
        .collect();
    let mut keys = Keys {
        tasks: Vec::with_capacity(found.len()),
        below: Vec::new(),
    };
    for (task, (out, below, slacks)) in free.chunks(FIND_CHUNK).zip(found) {
        keys.tasks.push(out);
        keys.below.extend(below);
        for (&i, slack) in task.iter().zip(slacks) {
            bodies[i as usize].support_slack = f32_below(slack);
        }
    }
    keys.below.sort_unstable();
    debug_assert!(
        keys.iter().is_sorted_by(|a, b| a < b),
        "sorted, no key twice"
    );
    keys
}

/// The keys `(i, j)` of the level-1 pairs as [`find_pairs`] finds them, without one list that
/// holds them all (that copy was the rebuild's largest temporary): each task's pairs whose first
/// body is one of its own, sorted (the tasks follow the bodies' order, so these lists follow one
/// another), and apart the few whose first body is a support of lower index.
pub(crate) struct Keys {
    tasks: Vec<Vec<(u32, u32)>>,
    below: Vec<(u32, u32)>,
}

impl Keys {
    pub(crate) fn len(&self) -> usize {
        self.tasks.iter().map(Vec::len).sum::<usize>() + self.below.len()
    }

    /// All the keys, sorted: the tasks' lists merged with `below`.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let mut own = self.tasks.iter().flatten().copied().peekable();
        let mut below = self.below.iter().copied().peekable();
        std::iter::from_fn(move || match (own.peek(), below.peek()) {
            (Some(a), Some(b)) if b < a => below.next(),
            (Some(_), _) => own.next(),
            (None, _) => below.next(),
        })
    }
}
