//! Level 2 and the narrow phase: a pair's candidates listed anew when its bodies have moved
//! relative to each other by the margin, then each candidate evaluated and its law called,
//! histories kept in candidate order.

use super::block::{Block, SlotList};
use super::bodies::{turn_reach, BodyKind, BodyState, Features, ShapeEntry};
use super::store::{candidate_of, f32_below, gap_step, Entry, Near, Pair, Slot, Wrench};
use crate::law::{ContactKinematics, ContactLaw, ContactState};
use crate::{Real, Vector};
use talus_geometry::contact::{candidates, evaluate};
use talus_geometry::listing::candidates_among;
use talus_geometry::{
    Candidate, CandidateScratch, Listed, PosedShape, SubContactKind, TerrainIndex, TerrainScratch,
};

/// A contact law with how it is applied to a material pair.
#[derive(Debug)]
pub(crate) struct LawEntry {
    pub law: Box<dyn ContactLaw>,
    pub name: String,
    /// Share the stiffness among the active points of a body pair.
    pub share_stiffness: bool,
    /// The law returns moments ([`ContactLaw::has_moment`]).
    pub moment: bool,
}
/// Everything the contact evaluation reads.
pub(crate) struct EvalContext<'a> {
    pub bodies: &'a [BodyState],
    pub feats: &'a Features,
    pub shapes: &'a [ShapeEntry],
    pub kinds: &'a [BodyKind],
    pub laws: &'a [LawEntry],
    pub dt: Real,
    pub margin: Real,
}

/// Per-thread buffers of the evaluation, kept from step to step by each worker thread: after
/// the first steps the evaluation allocates only when a block's lists outgrow their room, and
/// the threads do not contend for the allocator.
#[derive(Default)]
pub(crate) struct Scratch {
    geometry: CandidateScratch,
    /// A terrain's near features.
    terrain: TerrainScratch,
    /// A refresh's new candidates, before they are stored, and packed.
    listed: Vec<Listed>,
    entries: Vec<Entry>,
    /// A block being compacted, laid out anew before it is copied back.
    fresh: Block,
    refreshes: u64,
}

thread_local! {
    pub(crate) static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::default();
}
/// Asks the processor to bring the cache line at `p` closer (a hint: it never faults).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch has no effect on memory or registers and does not fault on any address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// A bound (m) on how far any core point of one body of `pair` has moved relative to the other
/// since its candidates were listed (infinite if they must be listed anew): relative translation
/// plus each body's accumulated rotation times its core radius.
#[inline]
fn relative_motion(pair: &Pair, ctx: &EvalContext) -> Real {
    if pair.stale {
        return Real::INFINITY;
    }
    let (bi, bj) = (&ctx.bodies[pair.i as usize], &ctx.bodies[pair.j as usize]);
    let rel0 = Vector::from(pair.rel0.map(Real::from));
    // Rounding to f32 moved each component by at most 2^-24 of itself (in the normal range):
    // 2^-23 of the norm covers the offset's error.
    (bi.pos - bj.pos - rel0).norm()
        + rel0.norm() * Real::from(f32::EPSILON)
        + (turn_reach(bi, bj, ctx.shapes) - Real::from(pair.turn0))
}
/// The deepest overlaps of an evaluation, as fractions of the sum of the two sweeping radii
/// (the overlap at which the cores meet).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Depths {
    /// Of the sub-contacts touching after the step.
    pub touching: Real,
    /// Of those that ended in the step, at their last overlap: one ended near 1 was lost as its
    /// cores met rather than separated.
    pub ended: Real,
}

impl Depths {
    /// The deeper of each (a max: the same in any order, for any thread count).
    #[inline]
    pub fn max(self, o: Depths) -> Depths {
        Depths {
            touching: self.touching.max(o.touching),
            ended: self.ended.max(o.ended),
        }
    }
}

/// Evaluates one chunk of pairs with its block, booking energies per class in `energy`;
/// returns the number of level-2 refreshes and the chunk's deepest overlaps.
pub(crate) fn evaluate_chunk(
    pairs: &mut [Pair],
    block: &mut Block,
    energy: &mut [[Real; 3]],
    ctx: &EvalContext,
    scratch: &mut Scratch,
) -> (u64, Depths) {
    scratch.refreshes = 0;
    let mut deepest = Depths::default();
    for k in 0..pairs.len() {
        // The second bodies of the coming pairs are read out of order: ask for them before they
        // are needed (the pairs and their block are read in order).
        if let Some(p) = pairs.get(k + 8) {
            prefetch(&ctx.bodies[p.j as usize]);
        }
        let pair = &mut pairs[k];
        let mut moved = relative_motion(pair, ctx);
        if moved >= ctx.margin {
            refresh(pair, block, ctx, scratch);
            moved = 0.0;
        }
        let (d, depth) = eval_pair(pair, block, ctx, moved);
        deepest = deepest.max(depth);
        let e = &mut energy[pair.class as usize];
        e[0] += d[0];
        e[1] += d[1];
        e[2] += d[2];
    }
    if block.wants_compaction() {
        block.compact(pairs, &mut scratch.fresh);
    }
    (scratch.refreshes, deepest)
}

/// Lists the pair's candidates anew.
fn refresh(pair: &mut Pair, block: &mut Block, ctx: &EvalContext, scratch: &mut Scratch) {
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&ctx.bodies[i], &ctx.bodies[j]);
    let (shi, shj) = (
        &ctx.shapes[bi.shape as usize].shape,
        &ctx.shapes[bj.shape as usize].shape,
    );
    // Active sub-contacts are within the margin, hence always among the new candidates; the
    // histories in `slots` are untouched.
    scratch.listed.clear();
    let (si, sj) = (ctx.feats.view(i, bi, shi), ctx.feats.view(j, bj, shj));
    let terrain = |b: &BodyState| ctx.shapes[b.shape as usize].terrain.as_ref();
    let reach = shi.radius() + shj.radius() + ctx.margin;
    // A terrain lists only its live features near the other body (at most one of two bodies
    // is a terrain: supports are not paired with each other).
    match (terrain(bi), terrain(bj)) {
        (Some(t), _) => {
            let near = t.near(&si, &sj, reach, &mut scratch.terrain);
            let (out, geometry) = (&mut scratch.listed, &mut scratch.geometry);
            candidates_among(&si, Some(near), &sj, None, ctx.margin, out, geometry);
        }
        (None, Some(t)) => {
            let near = t.near(&sj, &si, reach, &mut scratch.terrain);
            let (out, geometry) = (&mut scratch.listed, &mut scratch.geometry);
            candidates_among(&si, None, &sj, Some(near), ctx.margin, out, geometry);
        }
        (None, None) => candidates(
            &si,
            &sj,
            ctx.margin,
            &mut scratch.listed,
            &mut scratch.geometry,
        ),
    }
    let step = gap_step(ctx.margin);
    scratch.entries.clear();
    (scratch.entries).extend(scratch.listed.iter().map(|l| Entry::new(l, step)));
    block.set_cands(pair, &scratch.entries);
    pair.rel0 = (bi.pos - bj.pos).map(|x| x as f32).into();
    pair.turn0 = f32_below(turn_reach(bi, bj, ctx.shapes));
    pair.stale = false;
    scratch.refreshes += 1;
}
/// Hands each active vertex-face history of a terrain pair whose vertex has crossed a smooth
/// edge on to the triangle it is now over ([`TerrainIndex::successor`]), before the walk: the
/// contact goes on with its history (a bilinear law's unloading branch, the tangential spring)
/// instead of ending on one triangle and starting afresh on the next. `terrain_i`: the terrain
/// is body `i`.
fn hand_over(
    slots: &mut SlotList,
    terrain: &TerrainIndex,
    si: &PosedShape,
    sj: &PosedShape,
    terrain_i: bool,
) {
    let (kind, st, sv) = if terrain_i {
        (SubContactKind::FaceVertex, si, sj)
    } else {
        (SubContactKind::VertexFace, sj, si)
    };
    let mut k = 0;
    while k < slots.len() {
        let h = slots.get(k).expect("k < len");
        let c = h.cand();
        k += 1;
        if !(h.active() && c.kind == kind) {
            continue;
        }
        let (face, vertex) = if terrain_i {
            (c.feature_i, c.feature_j)
        } else {
            (c.feature_j, c.feature_i)
        };
        let Some(next) = terrain.successor(st, &sv.vertices[vertex as usize], face) else {
            continue;
        };
        let to = if terrain_i {
            Candidate {
                feature_i: next,
                ..c
            }
        } else {
            Candidate {
                feature_j: next,
                ..c
            }
        };
        // A history of the new pair already there (ended in the last step) keeps its place.
        if (0..slots.len()).any(|m| slots.get(m).is_some_and(|s| s.cand() == to)) {
            continue;
        }
        slots.rekey(k - 1, to);
        // A history moved forward is met again (and left alone: its vertex is over its face).
        k -= 1;
    }
}

/// Clears what an inactive history reported for the last step, its mirror entity left in
/// `orphans`: the history can go.
#[inline]
fn quiet(slot: &mut Slot, orphans: &mut Vec<hecs::Entity>) {
    slot.set_flags(slot.active(), false);
    slot.dissipated = [0.0; 3];
    orphans.extend(slot.entity.take());
}

/// Evaluates the sub-contacts of one pair whose bodies have moved, relative to each other, by at
/// most `moved` (m) since the listing; returns the energy dissipated in this step (J): normal,
/// friction, rolling; and the deepest overlaps. A candidate whose gap at listing exceeds `moved`
/// cannot touch and is not evaluated.
#[inline]
fn eval_pair(
    pair: &mut Pair,
    block: &mut Block,
    ctx: &EvalContext,
    moved: Real,
) -> ([Real; 3], Depths) {
    let mut dissipated = [0.0; 3];
    let mut deepest: Real = 0.0;
    let mut ended: Real = 0.0;
    if pair.is_far() {
        // No candidate, no history, no force: half the pairs of a dense packing.
        debug_assert!(pair.active == 0);
        return (dissipated, Depths::default());
    }
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&ctx.bodies[i], &ctx.bodies[j]);
    let (shi, shj) = (
        &ctx.shapes[bi.shape as usize].shape,
        &ctx.shapes[bj.shape as usize].shape,
    );
    let (si, sj) = (ctx.feats.view(i, bi, shi), ctx.feats.view(j, bj, shj));
    let entry = &ctx.laws[pair.law as usize];
    let share = if entry.share_stiffness {
        1.0 / Real::from(pair.active.max(1))
    } else {
        1.0
    };
    let (ki, kj) = (bi.kind_in(ctx.kinds), bj.kind_in(ctx.kinds));
    let effective_mass = match (ki.support, kj.support) {
        (true, _) => kj.mass,
        (_, true) => ki.mass,
        _ => ki.mass * kj.mass / (ki.mass + kj.mass),
    };
    // Curvature radii of the features: the sweeping radius for a vertex or an edge, none
    // (infinite) for a face.
    let swept = [shi.radius(), shj.radius()];
    let rel_angvel = bi.angvel - bj.angvel;
    // The pair's rotational inertia, for a law with moments only (smallest principal moments).
    let rotational_inertia = if entry.moment {
        let inv = |k: &BodyKind| k.inv_inertia.max();
        1.0 / (inv(ki) + inv(kj))
    } else {
        0.0
    };
    let rel_vel = |p: &Vector| {
        (bi.vel + bi.angvel.cross(&(p - bi.pos))) - (bj.vel + bj.angvel.cross(&(p - bj.pos)))
    };
    let (mut force, mut moment) = (Vector::zeros(), Vector::zeros());
    let mut active = 0u16;
    // Walk the candidates and the (sorted) histories together: `k` is the first history whose
    // candidate is not below the current one. An active history is always among the candidates
    // (it is within the margin); should one not be, it is evaluated all the same.
    let Block {
        near,
        cands,
        slots,
        dead,
        orphans,
        ..
    } = block;
    let Near {
        cands: cand_span,
        slots: slot_span,
        ..
    } = &mut near[pair.near as usize];
    let cands = &cands[cand_span.range()];
    let step = gap_step(ctx.margin);
    let mut slots = SlotList {
        buf: slots,
        span: slot_span,
        dead: &mut dead[2],
    };
    if let Some(t) = ctx.shapes[bi.shape as usize].terrain.as_ref() {
        hand_over(&mut slots, t, &si, &sj, true);
    } else if let Some(t) = ctx.shapes[bj.shape as usize].terrain.as_ref() {
        hand_over(&mut slots, t, &si, &sj, false);
    }
    let (mut a, mut k) = (0, 0);
    let mut spent = false;
    loop {
        let (c, far) = match (cands.get(a), slots.get(k)) {
            (Some(l), h) if h.is_none_or(|h| h.key() >= l.key()) => {
                a += 1;
                (l.key(), l.gap(step) > moved)
            }
            (_, Some(h)) if h.active() => (h.key(), false),
            (_, Some(_)) => {
                quiet(slots.at(k), orphans);
                spent = true;
                k += 1;
                continue;
            }
            _ => break, // neither a candidate nor a history left
        };
        let cand = candidate_of(c);
        let (has, was_active) = match slots.get(k) {
            Some(h) if h.key() == c => (true, h.active()),
            _ => (false, false),
        };
        // An active one is always evaluated: it may end in this step.
        let touching = if far && !was_active {
            None
        } else {
            evaluate(&si, &sj, cand)
        };
        match touching {
            Some(g) => {
                if !has {
                    slots.insert(k, Slot::new(cand));
                }
                let slot = slots.at(k);
                k += 1;
                let curved = cand.kind.curved();
                let kin = ContactKinematics {
                    overlap: g.overlap,
                    normal: g.normal,
                    relative_velocity: rel_vel(&g.point),
                    dt: ctx.dt,
                    effective_mass,
                    radii: [0, 1].map(|s| if curved[s] { swept[s] } else { Real::INFINITY }),
                    stiffness_share: share,
                    relative_angular_velocity: rel_angvel,
                    branches: [g.point - bi.pos, g.point - bj.pos],
                    rotational_inertia,
                };
                // A plain comparison (no NaN handling: a NaN overlap is the watchdog's too).
                if g.overlap > deepest {
                    deepest = g.overlap;
                }
                let r = entry.law.respond(&kin, &mut slot.state);
                slot.set_flags(true, false);
                slot.point = g.point;
                slot.dissipated = [
                    r.dissipated_normal,
                    r.dissipated_friction,
                    r.dissipated_rolling,
                ];
                force += r.force;
                moment += g.point.cross(&r.force);
                if entry.moment {
                    moment += r.moment; // a couple: the same about any point
                }
                active += 1;
                dissipated[0] += slot.dissipated[0];
                dissipated[1] += slot.dissipated[1];
                dissipated[2] += slot.dissipated[2];
            }
            None if was_active => {
                // The identity ended during this step. Its last force acted over the first half of
                // the step (velocity-Verlet), doing work -1/2 F.v dt on the contact; what it
                // stored is lost with it.
                let slot = slots.at(k);
                k += 1;
                let st = &slot.state;
                if st.overlap > ended {
                    ended = st.overlap;
                }
                let v = rel_vel(&slot.point);
                let wn = -0.5 * st.normal_force * st.normal.dot(&v) * ctx.dt;
                let wt = -0.5 * st.tangential_force.dot(&v) * ctx.dt;
                let wr = -0.5 * st.rolling_moment.dot(&rel_angvel) * ctx.dt;
                slot.dissipated = [
                    wn + st.stored_normal,
                    wt + st.stored_tangential,
                    wr + st.stored_rolling,
                ];
                slot.state = ContactState::default();
                slot.set_flags(false, true);
                dissipated[0] += slot.dissipated[0];
                dissipated[1] += slot.dissipated[1];
                dissipated[2] += slot.dissipated[2];
            }
            None if has => {
                quiet(slots.at(k), orphans);
                spent = true;
                k += 1;
            }
            None => {}
        }
    }
    if spent {
        slots.retain(|s| s.active() || s.ended());
    }
    let wrench = Wrench { force, moment };
    block.set_wrench(pair.near as usize, (active > 0).then_some(wrench));
    pair.active = active;
    block.release_if_empty(pair); // a far pair again if nothing is left
                                  // As fractions of the overlap at which the cores meet, the sum of the radii (an overlap is
                                  // at most that sum, so it is not zero where an overlap is positive).
    let of_sum = |h: Real| {
        if h > 0.0 {
            h / (swept[0] + swept[1])
        } else {
            0.0
        }
    };
    let depths = Depths {
        touching: of_sum(deepest),
        ended: of_sum(ended),
    };
    (dissipated, depths)
}
