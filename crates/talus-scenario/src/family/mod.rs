//! Families of blocks: a `bodies` entry whose blocks draw their shape and size from laws
//! (docs/geometry.md, "Families of blocks").
//!
//! A block's size is its volume-equivalent diameter `d = (6 V / pi)^(1/3)` (m), so that the
//! size law is a law of volumes too: what the deposit measures weigh by. Its form is given by
//! the Zingg ratios of its outer dimensions `L >= I >= S` along its own axes: elongation `I / L`
//! and flatness `S / I`; its edges are rounded by a sweeping radius `rounding * S`.
//!
//! Memory and cost: the expensive part of a block is its mass properties (an integration over
//! the rounded solid), the cheap part its shape (a few KB). A family draws `forms` distinct
//! forms at unit length, integrates each once, and gives every block its own exactly scaled
//! copy of one form: volume times `s^3`, inertia times `s^5`, the same principal frame. So the
//! drawn sizes are exact, one solver shape per block (about `bytes_per_block`), and the
//! integrations are bounded by `forms`.

mod draw;
mod spawn;
mod summary;

pub use draw::{draw, draw_shared, Block, Drawn, Form};
pub use summary::{FamilySummary, Realised, Spread};

use serde::{Deserialize, Serialize};

use crate::schema::{Orientation, Vec3};

/// Most points of a `Hull` block: the solver's feature tables hold at most a few thousand
/// features per shape, and a rock of more than 200 hull points is a mesh file's job.
pub const MAX_HULL_POINTS: u32 = 200;

/// Distinct forms of a family that does not say (each costs an integration of its rounded
/// solid, about 0.1 s; its blocks differ still by size and orientation).
pub const DEFAULT_FORMS: u32 = 64;

/// Most distinct forms of a family (each is integrated once, about a tenth of a second).
pub const MAX_FORMS: u32 = 100_000;

/// A law a family draws a number from. Sizes are in m; ratios are dimensionless, in (0, 1].
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Law {
    /// Always this value.
    Fixed(f64),
    /// Uniform between `min` and `max`.
    Uniform { min: f64, max: f64 },
    /// Log-normal: `ln x` normal with mean `ln median` and standard deviation `sigma`; with
    /// `min` and `max`, truncated to [min, max] (drawn again outside).
    LogNormal {
        median: f64,
        sigma: f64,
        #[serde(default)]
        min: Option<f64>,
        #[serde(default)]
        max: Option<f64>,
    },
    /// One of the values, each with the same probability (repeat a value to weigh it more).
    List(Vec<f64>),
}

impl Law {
    /// What is wrong with the law's parameters, if anything; `ratio`: a Zingg ratio, in (0, 1].
    pub fn check(&self, ratio: bool) -> Result<(), String> {
        let ok = |x: f64| x.is_finite() && x > 0.0 && (!ratio || x <= 1.0);
        let domain = if ratio {
            "a ratio in (0, 1]"
        } else {
            "a positive finite length (m)"
        };
        match self {
            Law::Fixed(x) if !ok(*x) => Err(format!("Fixed({x}): expected {domain}")),
            Law::Uniform { min, max } if !(ok(*min) && ok(*max) && min <= max) => Err(format!(
                "Uniform(min: {min}, max: {max}): expected min <= max, each {domain}"
            )),
            Law::LogNormal { .. } if ratio => Err(
                "a ratio cannot be LogNormal (it would exceed 1): use Fixed, Uniform or List"
                    .into(),
            ),
            Law::LogNormal {
                median,
                sigma,
                min,
                max,
            } => {
                if !(ok(*median) && sigma.is_finite() && *sigma >= 0.0) {
                    return Err(format!(
                        "LogNormal(median: {median}, sigma: {sigma}): expected a positive \
                         finite median (m) and a finite sigma >= 0 (of ln size)"
                    ));
                }
                let (lo, hi) = (min.unwrap_or(f64::MIN_POSITIVE), max.unwrap_or(f64::MAX));
                if !(ok(lo) && ok(hi) && lo < hi) {
                    return Err(format!(
                        "LogNormal truncation min {min:?}, max {max:?}: expected 0 < min < max, \
                         finite (m)"
                    ));
                }
                // Rejection sampling needs the window to hold a fair share of the law.
                let z = |x: f64| (x / median).ln() / sigma.max(f64::MIN_POSITIVE);
                if z(hi) < -3.0 || z(lo) > 3.0 {
                    return Err(format!(
                        "LogNormal truncation [{lo}, {hi}] m lies more than 3 sigma from the \
                         median {median} m: almost no block would fall in it"
                    ));
                }
                Ok(())
            }
            Law::List(v) if v.is_empty() || !v.iter().all(|&x| ok(x)) => Err(format!(
                "List({v:?}): expected one value or more, each {domain}"
            )),
            _ => Ok(()),
        }
    }
}

/// The kind of block a family draws.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum BlockKind {
    /// A box of outer dimensions `L x I x S` with its edges rounded (a brick, a slab).
    Box,
    /// An irregular rock: the convex hull of `points` points drawn uniformly on the unit
    /// sphere, stretched to the outer dimensions `L x I x S`.
    Hull { points: u32 },
}

/// A family of blocks: `count` blocks drawn from laws and placed on a lattice (as
/// `Lattice`), each randomly turned; every draw from `seed`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyDef {
    /// Material of every block (it needs a density).
    pub material: String,
    /// Number of blocks.
    pub count: u32,
    /// Seed of every draw (forms, sizes, orientations): the same seed gives the same blocks.
    pub seed: u64,
    /// The kind of block.
    pub kind: BlockKind,
    /// Law of the volume-equivalent diameter `(6 V / pi)^(1/3)` (m).
    pub size: Law,
    /// Law of the elongation ratio `I / L` (default `Fixed(1.0)`).
    #[serde(default = "unit_ratio")]
    pub elongation: Law,
    /// Law of the flatness ratio `S / I` (default `Fixed(1.0)`).
    #[serde(default = "unit_ratio")]
    pub flatness: Law,
    /// Sweeping radius as a fraction of the block's short dimension `S`, in [0, 0.5).
    #[serde(default)]
    pub rounding: f64,
    /// Number of distinct forms drawn (default: one per block up to [`DEFAULT_FORMS`], at most
    /// `count`); each block is a scaled copy of one of them, drawn uniformly.
    #[serde(default)]
    pub forms: Option<u32>,
    /// Centre of the first lattice site (m).
    pub origin: Vec3,
    /// Site spacing along the lattice axes (m): at least the largest drawn block's bounding
    /// diameter along every axis with more than one site.
    pub spacing: Vec3,
    /// Number of sites along each axis (their product at least `count`), filled layer by
    /// layer along the second axis.
    pub counts: [u32; 3],
    /// Orientation of the lattice axes in the world.
    #[serde(default)]
    pub frame: Orientation,
    /// Orientations uniform over all rotations, unless this is given: a uniformly random turn
    /// about the lattice's second axis then a tilt by at most this angle (deg).
    #[serde(default)]
    pub max_tilt_deg: Option<f64>,
    /// Shift every other layer by half a spacing along the first and third axes.
    #[serde(default)]
    pub stagger: bool,
    /// Initial velocity of every block (m/s).
    #[serde(default)]
    pub velocity: Vec3,
}

fn unit_ratio() -> Law {
    Law::Fixed(1.0)
}

impl FamilyDef {
    /// The number of forms drawn.
    pub fn form_count(&self) -> u32 {
        self.forms.unwrap_or(DEFAULT_FORMS).min(self.count)
    }

    /// What is wrong with the family's numbers, as `(field, message)`: every number finite and
    /// in its range, before anything is drawn.
    pub fn check(&self) -> Result<(), (String, String)> {
        let err = |f: &str, m: String| Err((f.to_string(), m));
        if self.count == 0 {
            return err("count", "a family needs at least one block".into());
        }
        if let BlockKind::Hull { points } = self.kind {
            if !(4..=MAX_HULL_POINTS).contains(&points) {
                return err(
                    "kind",
                    format!(
                        "Hull(points: {points}): expected 4 to {MAX_HULL_POINTS} points \
                         (a convex hull needs 4 points off one plane)"
                    ),
                );
            }
        }
        for (field, law, ratio) in [
            ("size", &self.size, false),
            ("elongation", &self.elongation, true),
            ("flatness", &self.flatness, true),
        ] {
            law.check(ratio).map_err(|m| (field.to_string(), m))?;
        }
        if !(self.rounding >= 0.0 && self.rounding < 0.5) {
            return err(
                "rounding",
                format!(
                    "expected a fraction of the short dimension in [0, 0.5), got {}",
                    self.rounding
                ),
            );
        }
        if let Some(f) = self.forms {
            if !(1..=MAX_FORMS).contains(&f) {
                return err("forms", format!("expected 1 to {MAX_FORMS} forms, got {f}"));
            }
        }
        for (field, v) in [
            ("origin", &self.origin),
            ("spacing", &self.spacing),
            ("velocity", &self.velocity),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return err(
                    field,
                    format!("`{field}` must be three finite numbers, got {v:?}"),
                );
            }
        }
        let sites = self.counts.iter().map(|&c| c as u64).product::<u64>();
        if sites < self.count as u64 {
            return err(
                "counts",
                format!(
                    "the lattice {:?} has {sites} sites, fewer than the {} blocks",
                    self.counts, self.count
                ),
            );
        }
        if let Some(t) = self.max_tilt_deg {
            if !(0.0..=180.0).contains(&t) {
                return err(
                    "max_tilt_deg",
                    format!("must be in [0, 180] degrees, got {t}"),
                );
            }
        }
        Ok(())
    }

    /// Memory one block's own shape takes in the solver (bytes), estimated from its features:
    /// a hull of `n` points has about `n` vertices, `3n` edges and `2n` faces.
    pub fn bytes_per_block(&self) -> u64 {
        let n = match self.kind {
            BlockKind::Box => 8,
            BlockKind::Hull { points } => points as u64,
        };
        // Per vertex: position, neighbour and face starts; per edge: its ends, faces, two face
        // corners, two neighbour and vertex-face entries, two in-plane normals; per face: its
        // start and normal; plus the tables' headers.
        300 + 32 * n + 88 * 3 * n + 28 * 2 * n
    }
}
