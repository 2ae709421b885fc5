//! Drawing a family: its forms at unit length (shape, mass properties), then each block's
//! form, size and orientation; every draw from the family's seed, in separate streams so that
//! changing the number of forms does not change the sizes.

use super::{BlockKind, FamilyDef, Law};
use crate::rng::SplitMix64;
use rayon::prelude::*;
use talus_core::{Real, Rotation, Vector};
use talus_geometry::{MassProperties, SpheroPolyhedron};

/// Finest cells across a form for its mass properties: a relative error of a few 1e-5 on the
/// volume (checked against the rounded box's closed form), at a quarter of the cost of the
/// 256 other free shapes get; a form of radius 0 is integrated exactly.
const RESOLUTION: u32 = 128;

/// Draws before a truncated log-normal gives up (the law's check keeps the window within 3
/// sigma of the median, where about one draw in a thousand falls at worst).
const MAX_TRIES: u32 = 1_000_000;

/// One form of a family at unit length (outer `L = 1`), in its principal frame.
#[derive(Clone, Debug)]
pub struct Form {
    /// The block at unit length, centred on its centre of mass, its axes principal (m per m
    /// of `L`).
    pub shape: SpheroPolyhedron,
    /// Volume at unit length (m^3 per m^3 of `L^3`).
    pub volume: Real,
    /// Principal moments of inertia at unit length and unit density (kg m^2 per kg/m^3 and
    /// per m^5 of `L^5`).
    pub inertia: Vector,
    /// Rotation from the form's own axes (`L` along x, `I` along y, `S` along z) to its
    /// principal frame.
    pub axes: Rotation,
    /// Its elongation ratio `I / L`.
    pub elongation: Real,
    /// Its flatness ratio `S / I`.
    pub flatness: Real,
    /// Radius of its bounding sphere about the centre of mass (m per m of `L`).
    pub reach: Real,
}

impl Form {
    /// Volume-equivalent diameter at unit length, `(6 V / pi)^(1/3)`.
    pub fn diameter(&self) -> Real {
        (6.0 * self.volume / std::f64::consts::PI).cbrt()
    }
}

/// One block of a family.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Index of its form.
    pub form: u32,
    /// Its volume-equivalent diameter (m).
    pub size: Real,
    /// The factor its form is scaled by (its `L`, m).
    pub scale: Real,
    /// Its random turn, before the lattice frame.
    pub rotation: Rotation,
}

/// A drawn family.
#[derive(Clone, Debug)]
pub struct Drawn {
    /// The distinct forms.
    pub forms: Vec<Form>,
    /// The blocks, in placing order.
    pub blocks: Vec<Block>,
}

impl Drawn {
    /// The shape of block `k` (m), in its principal frame.
    pub fn shape(&self, k: usize) -> SpheroPolyhedron {
        let b = &self.blocks[k];
        self.forms[b.form as usize].shape.scaled(b.scale)
    }

    /// Volume of block `k` (m^3).
    pub fn volume(&self, k: usize) -> Real {
        let b = &self.blocks[k];
        self.forms[b.form as usize].volume * b.scale.powi(3)
    }

    /// Principal inertia of block `k` at `density` (kg m^2).
    pub fn inertia(&self, k: usize, density: Real) -> Vector {
        let b = &self.blocks[k];
        self.forms[b.form as usize].inertia * (density * b.scale.powi(5))
    }

    /// Bounding radius of block `k` about its centre of mass (m).
    pub fn reach(&self, k: usize) -> Real {
        let b = &self.blocks[k];
        self.forms[b.form as usize].reach * b.scale
    }
}

/// A number drawn from `law` (its parameters checked before).
pub fn sample(law: &Law, rng: &mut SplitMix64) -> Result<Real, String> {
    Ok(match law {
        Law::Fixed(x) => *x,
        Law::Uniform { min, max } => min + (max - min) * rng.uniform(),
        Law::LogNormal {
            median,
            sigma,
            min,
            max,
        } => {
            let (lo, hi) = (min.unwrap_or(0.0), max.unwrap_or(Real::INFINITY));
            let mut tries = 0;
            loop {
                let x = median * (sigma * rng.normal()).exp();
                if (lo..=hi).contains(&x) {
                    break x;
                }
                tries += 1;
                if tries == MAX_TRIES {
                    return Err(format!(
                        "no size in the truncation [{lo}, {hi}] m after {MAX_TRIES} draws: \
                         widen it"
                    ));
                }
            }
        }
        Law::List(v) => v[((rng.uniform() * v.len() as Real) as usize).min(v.len() - 1)],
    })
}

/// The block at unit length of outer dimensions `1 x e x e f` along x, y, z, in its own axes.
fn unit_block(
    def: &FamilyDef,
    e: Real,
    f: Real,
    rng: &mut SplitMix64,
) -> Result<SpheroPolyhedron, String> {
    let outer = Vector::new(1.0, e, e * f);
    let r = def.rounding * outer.z;
    let core = outer - Vector::repeat(2.0 * r);
    match def.kind {
        BlockKind::Box => SpheroPolyhedron::rounded_box(outer, r).map_err(|e| e.to_string()),
        BlockKind::Hull { points } => {
            // Points uniform on the sphere, then stretched so that their box is the core's: the
            // hull's extents are the cloud's, so the block's outer dimensions are exactly
            // `outer`. A cloud that fails (points on one plane: probability 0) is drawn again.
            let mut last = String::new();
            for _ in 0..10 {
                let p: Vec<Vector> = (0..points).map(|_| rng.unit_vector()).collect();
                let (mut lo, mut hi) = (
                    Vector::repeat(Real::INFINITY),
                    Vector::repeat(-Real::INFINITY),
                );
                for q in &p {
                    lo = lo.inf(q);
                    hi = hi.sup(q);
                }
                let (mid, ext) = ((lo + hi) * 0.5, hi - lo);
                if ext.min() <= 0.0 {
                    continue;
                }
                let p: Vec<Vector> = p
                    .iter()
                    .map(|q| (q - mid).component_div(&ext).component_mul(&core))
                    .collect();
                match talus_geometry::convex_hull(&p, r) {
                    Ok(s) => return Ok(s),
                    Err(e) => last = e.to_string(),
                }
            }
            Err(format!(
                "no convex hull from 10 draws of {points} points: {last}"
            ))
        }
    }
}

/// One form: its block at unit length, integrated once and moved to its principal frame.
fn form(def: &FamilyDef, rng: &mut SplitMix64) -> Result<Form, String> {
    let e = sample(&def.elongation, rng)?;
    let f = sample(&def.flatness, rng)?;
    let block = unit_block(def, e, f, rng)?;
    let mp = MassProperties::integrate(&block, 1.0, RESOLUTION);
    let i = mp.principal_inertia;
    if !(mp.volume > 0.0 && i.min() > 0.0 && i.max().is_finite()) {
        return Err(format!(
            "a form of elongation {e} and flatness {f} has no volume ({:e}): too flat a block",
            mp.volume
        ));
    }
    let axes = mp.principal_frame.inverse();
    let com = mp.centre_of_mass;
    let shape = block.transformed(|v| axes * (v - com));
    let reach = shape
        .vertices()
        .iter()
        .map(|v| v.norm())
        .fold(0.0, Real::max)
        + shape.radius();
    Ok(Form {
        shape,
        volume: mp.volume,
        inertia: i,
        axes,
        elongation: e,
        flatness: f,
        reach,
    })
}

/// Families drawn last in this process, by their definition (`Debug` writes every number to
/// the last bit): a run builds its preparation and then itself from one scenario, and the two
/// draws are the same.
static RECENT: std::sync::Mutex<Vec<(String, std::sync::Arc<Drawn>)>> =
    std::sync::Mutex::new(Vec::new());

/// How many drawn families [`draw_shared`] keeps.
const RECENT_KEPT: usize = 4;

/// As [`draw`], reusing the draw of an identical definition made recently in this process.
pub fn draw_shared(def: &FamilyDef) -> Result<std::sync::Arc<Drawn>, String> {
    let key = format!("{def:?}");
    if let Ok(recent) = RECENT.lock() {
        if let Some((_, d)) = recent.iter().find(|(k, _)| *k == key) {
            return Ok(d.clone());
        }
    }
    let d = std::sync::Arc::new(draw(def)?);
    if let Ok(mut recent) = RECENT.lock() {
        if recent.len() == RECENT_KEPT {
            recent.remove(0);
        }
        recent.push((key, d.clone()));
    }
    Ok(d)
}

/// Draws the family: its forms, then every block's form, size and turn (the laws checked
/// before, by [`FamilyDef::check`]).
pub fn draw(def: &FamilyDef) -> Result<Drawn, String> {
    let mut master = SplitMix64::new(def.seed);
    let mut streams: Vec<SplitMix64> = (0..4).map(|_| SplitMix64::new(master.next_u64())).collect();
    let [forms_rng, sizes_rng, picks_rng, turns_rng] = &mut streams[..] else {
        unreachable!("four streams")
    };
    // Each form from its own seed, drawn in order: the forms are integrated in parallel and
    // come out the same whatever the number of threads.
    let seeds: Vec<u64> = (0..def.form_count())
        .map(|_| forms_rng.next_u64())
        .collect();
    let forms = seeds
        .par_iter()
        .map(|&s| form(def, &mut SplitMix64::new(s)))
        .collect::<Result<Vec<_>, _>>()?;
    let one_each = forms.len() == def.count as usize;
    let mut blocks = Vec::with_capacity(def.count as usize);
    for k in 0..def.count {
        let size = sample(&def.size, sizes_rng)?;
        let form = if one_each {
            k
        } else {
            ((picks_rng.uniform() * forms.len() as Real) as u32).min(forms.len() as u32 - 1)
        };
        let rotation = match def.max_tilt_deg {
            None => turns_rng.rotation(),
            Some(t) => turns_rng.yaw_tilt(None, t.to_radians()),
        };
        blocks.push(Block {
            form,
            size,
            scale: size / forms[form as usize].diameter(),
            rotation,
        });
    }
    Ok(Drawn { forms, blocks })
}
