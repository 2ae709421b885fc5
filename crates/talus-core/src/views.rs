//! What observers see of a step: the sub-contacts and the bodies' positions, read from the
//! solver's dense state without copying it.

use crate::solver::bodies::BodyState;
use crate::solver::store::{Pair, Slot, PAIR_CHUNK};
use crate::solver::table::ContactTable;
use crate::{Real, Vector};
use rayon::prelude::*;

/// One active sub-contact as seen by [`crate::Observer::after_step`], with what it did this step.
#[derive(Clone, Copy, Debug)]
pub struct SubContactView {
    /// Dense index of body `i` (see [`crate::Simulation::entity_of`]).
    pub body_i: u32,
    /// Dense index of body `j`.
    pub body_j: u32,
    /// Material class of the pair (see [`crate::EnergyLedger::class`]).
    pub class: usize,
    /// Whether one of the two bodies is a support.
    pub with_support: bool,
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
    /// Whether the sub-contact ended during this step (its last force is zero).
    pub ended: bool,
}

/// What an observer sees after each step.
pub struct StepView<'a> {
    /// Simulated time after the step (s).
    pub time: Real,
    /// Time step (s).
    pub dt: Real,
    /// The solver's contact table after the step.
    pub(crate) table: &'a ContactTable,
    /// The solver's bodies after the step, in dense order.
    pub(crate) bodies: &'a [BodyState],
}

impl StepView<'_> {
    /// Every sub-contact that was active at this step or ended in it, in the solver's fixed order.
    pub fn sub_contacts(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.table.views()
    }
    /// The sub-contacts of [`StepView::sub_contacts`] folded in parallel: `fold` adds one to an
    /// accumulator started by `init`; one accumulator per fixed block of the solver's order is
    /// returned, in that order. Merged in that order, the result does not depend on the number
    /// of threads. For observers that look at every sub-contact at every step.
    pub fn fold_sub_contacts<T: Send>(
        &self,
        init: impl Fn() -> T + Sync,
        fold: impl Fn(&mut T, SubContactView) + Sync,
    ) -> Vec<T> {
        self.table.fold_views(init, fold)
    }
    /// Position of the centre of mass of the body with dense index `i` (m).
    pub fn position(&self, i: u32) -> Vector {
        self.bodies[i as usize].pos
    }
}
impl ContactTable {
    /// Views of the sub-contacts active at, or ended in, the last step.
    pub fn views(&self) -> impl Iterator<Item = SubContactView> + '_ {
        self.pairs_slots().flat_map(move |(p, slots)| {
            slots
                .iter()
                .filter(|s| s.active() || s.ended())
                .map(move |s| view_of(p, s))
        })
    }

    /// `fold` applied to the views of [`ContactTable::views`], in parallel over fixed groups of
    /// four blocks: one accumulator per group (started by `init`), returned in order, so that
    /// merging them in that order gives the same result whatever the number of threads.
    pub fn fold_views<T: Send>(
        &self,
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
                            fold(&mut acc, view_of(p, s));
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
fn view_of(p: &Pair, s: &Slot) -> SubContactView {
    SubContactView {
        body_i: p.i,
        body_j: p.j,
        class: p.class as usize,
        with_support: p.with_support,
        point: s.point,
        normal_force: s.state.normal_force,
        dissipated_normal: s.dissipated[0],
        dissipated_friction: s.dissipated[1],
        dissipated_rolling: s.dissipated[2],
        ended: s.ended(),
    }
}
