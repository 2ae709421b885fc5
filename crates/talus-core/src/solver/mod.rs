//! The contact table: a two-level Verlet list and the per-step evaluation of contact forces.
//!
//! Level 1 lists body pairs whose bounding spheres (centred on the centres of mass, so that
//! rotation does not move them) are closer than `pair_margin`; it is rebuilt only when two
//! bodies may have approached by that much: free bodies are compared with a Galilean-invariant
//! bound (twice the largest deviation of a displacement from the centre of all displacements),
//! free bodies and supports with each body's own slack to the supports it is not paired with.
//!
//! Level 2 lists, inside each pair, the candidate feature pairs (vertex-face, edge-edge, ...)
//! closer than the sum of radii plus `subcontact_margin`. A pair refreshes its own candidates when
//! its bodies may have moved *relative to each other* by that margin since its last refresh:
//! relative translation plus each body's accumulated rotation angle times its core radius. A
//! flow moving as a block therefore refreshes little, and no refresh is global.
//!
//! Both bounds are rigorous: the distance between two features changes by at most the relative
//! displacement of any two points of the two bodies, so no unlisted pair can touch. Histories
//! carry over every refresh by merging sorted lists (no hashing). Candidates, histories and
//! pair forces live in one [`Block`] per chunk of pairs, laid out in pair order at every level-1
//! rebuild, so that the evaluation reads them forward. Pairs are sorted by `(i, j)`,
//! evaluated in parallel over fixed chunks, and their forces reduced onto each body in pair
//! order: results do not depend on the number of threads.
//!
//! One job per module, in dependency order: [`bodies`] (dense body state, posing), [`broad`]
//! (level 1), [`store`] (packed records), [`block`] (their per-chunk buffers), [`narrow`]
//! (level 2 and the law call), [`table`] (rebuild, renumbering, parallel evaluation,
//! reduction).

pub(crate) mod block;
pub(crate) mod bodies;
pub(crate) mod broad;
pub(crate) mod narrow;
pub(crate) mod store;
pub(crate) mod table;

pub(crate) use bodies::{matrix, BodyKind, BodyState, Features, ShapeEntry};
pub(crate) use narrow::{EvalContext, LawEntry};
pub(crate) use store::{bytes, candidate_fits, f32_above};
pub(crate) use table::{ContactTable, Margins};
