//! What observers see of a step: the sub-contacts and the bodies' positions, read from the
//! solver's dense state without copying it. Bodies are named by their [`BodyId`]: the solver's
//! dense indices, which shift when a body or support is removed, are translated through a
//! table kept at each renumbering, only when an observer reads a view.

use crate::components::BodyId;
use crate::solver::bodies::{BodyKind, BodyState};
use crate::solver::store::{Pair, Slot, PAIR_CHUNK};
use crate::solver::table::{ContactTable, Dropped};
use crate::{Real, Vector};
use rayon::prelude::*;

/// One active sub-contact as seen by [`crate::Observer::after_step`], with what it did this step.
#[derive(Clone, Copy, Debug)]
pub struct SubContactView {
    /// Body `i` (the normal points towards it).
    pub body_i: BodyId,
    /// Body `j`.
    pub body_j: BodyId,
    /// Whether body `i` is a support.
    pub support_i: bool,
    /// Whether body `j` is a support.
    pub support_j: bool,
    /// Material class of the pair (see [`crate::EnergyLedger::class`]).
    pub class: usize,
    /// Contact point (m).
    pub point: Vector,
    /// Normal force magnitude (N).
    pub normal_force: Real,
    /// Energy dissipated in the normal direction during this step (J).
    pub dissipated_normal: Real,
    /// Energy dissipated by friction during this step (J).
    pub dissipated_friction: Real,
    /// Energy dissipated by rolling resistance during this step (J).
    pub dissipated_rolling: Real,
    /// Whether the sub-contact ended during this step (its last force is zero), or was dropped
    /// with a removed body (its stored energy is then its dissipation: the ledger books it so).
    pub ended: bool,
}

impl SubContactView {
    /// Whether one of the two bodies is a support.
    pub fn with_support(&self) -> bool {
        self.support_i || self.support_j
    }
}

/// The dense index -> identity table of the solver's bodies, kept at each renumbering.
pub(crate) struct Identities<'a> {
    /// Id of each body, in dense order.
    pub ids: &'a [BodyId],
    /// Dense index of each id (`u32::MAX` for an id not in the solver).
    pub dense_of: &'a [u32],
    /// Dense state, for the kind (support or not) and the position.
    pub bodies: &'a [BodyState],
    /// What bodies share, indexed by [`BodyState::kind`].
    pub kinds: &'a [BodyKind],
}

impl Identities<'_> {
    /// Id and support flag of the body with dense index `i`.
    #[inline]
    fn of(&self, i: u32) -> (BodyId, bool) {
        let b = &self.bodies[i as usize];
        (self.ids[i as usize], b.kind_in(self.kinds).support)
    }

    /// The view of a sub-contact dropped with its pair, numbered as the bodies are now.
    pub fn dropped_view(&self, d: &Dropped) -> SubContactView {
        let ((body_i, support_i), (body_j, support_j)) = (self.of(d.i), self.of(d.j));
        SubContactView {
            body_i,
            body_j,
            support_i,
            support_j,
            class: d.class as usize,
            point: d.point,
            normal_force: d.normal_force,
            dissipated_normal: d.stored[0],
            dissipated_friction: d.stored[1],
            dissipated_rolling: d.stored[2],
            ended: true,
        }
    }
}

/// What an observer sees after each step.
pub struct StepView<'a> {
    /// Simulated time after the step (s).
    pub time: Real,
    /// Time step (s).
    pub dt: Real,
    /// The solver's contact table after the step.
    pub(crate) table: &'a ContactTable,
    /// Ids of the solver's bodies after the step.
    pub(crate) identities: Identities<'a>,
    /// Sub-contacts dropped since the previous step's views (a body or support removed), as
    /// views: they come first in [`StepView::sub_contacts`].
    pub(crate) dropped: &'a [SubContactView],
}

impl StepView<'_> {
    /// Every sub-contact that was active at this step or ended in it, in the solver's fixed
    /// order; first those dropped since the previous step with a removed body or support
    /// (`ended`, their stored energy as dissipation). Together they carry every joule the
    /// ledger books.
    pub fn sub_contacts(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.dropped
            .iter()
            .copied()
            .chain(self.table.views(&self.identities))
    }
    /// The sub-contacts of [`StepView::sub_contacts`] folded in parallel: `fold` adds one to an
    /// accumulator started by `init`; one accumulator per fixed block of the solver's order is
    /// returned, in that order (preceded, at a step after a removal, by one for the dropped
    /// sub-contacts). Merged in that order, the result does not depend on the number of
    /// threads. For observers that look at every sub-contact at every step.
    pub fn fold_sub_contacts<T: Send>(
        &self,
        init: impl Fn() -> T + Sync,
        fold: impl Fn(&mut T, SubContactView) + Sync,
    ) -> Vec<T> {
        let mut first = Vec::new();
        if !self.dropped.is_empty() {
            let mut acc = init();
            for &v in self.dropped {
                fold(&mut acc, v);
            }
            first.push(acc);
        }
        let rest = self.table.fold_views(&self.identities, init, fold);
        if first.is_empty() {
            rest
        } else {
            first.extend(rest);
            first
        }
    }
    /// Position of the centre of mass of body `id` (m), if it is in the simulation.
    pub fn position(&self, id: BodyId) -> Option<Vector> {
        let k = *self.identities.dense_of.get(id.0 as usize)?;
        self.identities.bodies.get(k as usize).map(|b| b.pos)
    }
}
impl ContactTable {
    /// Views of the sub-contacts active at, or ended in, the last step.
    pub(crate) fn views<'a>(
        &'a self,
        ids: &'a Identities<'a>,
    ) -> impl Iterator<Item = SubContactView> + 'a {
        self.pairs_slots().flat_map(move |(p, slots)| {
            slots
                .iter()
                .filter(|s| s.active() || s.ended())
                .map(move |s| view_of(p, s, ids))
        })
    }

    /// `fold` applied to the views of [`ContactTable::views`], in parallel over fixed groups of
    /// four blocks: one accumulator per group (started by `init`), returned in order, so that
    /// merging them in that order gives the same result whatever the number of threads.
    pub(crate) fn fold_views<T: Send>(
        &self,
        ids: &Identities<'_>,
        init: impl Fn() -> T + Sync,
        fold: impl Fn(&mut T, SubContactView) + Sync,
    ) -> Vec<T> {
        self.pairs
            .par_chunks(4 * PAIR_CHUNK)
            .zip(self.blocks.par_chunks(4))
            .map(|(pairs, blocks)| {
                let mut acc = init();
                for (ps, b) in pairs.chunks(PAIR_CHUNK).zip(blocks) {
                    for p in ps {
                        for s in b.slots(p).iter().filter(|s| s.active() || s.ended()) {
                            fold(&mut acc, view_of(p, s, ids));
                        }
                    }
                }
                acc
            })
            .collect()
    }
}

/// What an observer sees of one sub-contact.
#[inline]
fn view_of(p: &Pair, s: &Slot, ids: &Identities<'_>) -> SubContactView {
    let ((body_i, support_i), (body_j, support_j)) = (ids.of(p.i), ids.of(p.j));
    debug_assert_eq!(p.with_support, support_i || support_j);
    SubContactView {
        body_i,
        body_j,
        support_i,
        support_j,
        class: p.class as usize,
        point: s.point,
        normal_force: s.state.normal_force,
        dissipated_normal: s.dissipated[0],
        dissipated_friction: s.dissipated[1],
        dissipated_rolling: s.dissipated[2],
        ended: s.ended(),
    }
}
