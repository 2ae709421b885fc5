//! The fabric of a packing: how its blocks are oriented, how many neighbours each touches, and
//! how dense it is from the floor up. What tells two pours of the same 40 litres apart.
//!
//! Measured on a checkpoint (`prepared.json`, any `checkpoint.json`) in the slope's frame:
//! `s` down the slope line (in the XY plane, `(cos a, -sin a, 0)` for a slope of `a` deg),
//! `n` its upward normal `(sin a, cos a, 0)`, `z` across.
//!
//! - Orientation: each block's long axis (its largest extent, core plus radius, along its
//!   principal axes) and short axis (the smallest), as the fabric tensors `<l l>` and `<c c>` in
//!   `(s, n, z)` and as histograms: the angle of the long axis to the slope line within the slope
//!   plane, the tilt of the short axis from the normal (0 deg: a block lying flat).
//! - Contacts: the coordination number `Z = 2 N_c / N` over the free bodies (`N_c` body pairs with
//!   at least one active sub-contact), the mean number of supports each block touches, and the
//!   fraction of blocks that touch nothing (rattlers).
//! - Density: the solid fraction in slices parallel to the slope plane, over the footprint of the
//!   packing (the bounding rectangle of its blocks in `(s, z)`: a pour in a box is measured on
//!   the box's floor, exactly for blocks whose outer extent is their core's plus the radius),
//!   each block's volume spread over sample points inside it.

use serde::Serialize;
use talus_core::geometry::contact::point_core_distance;
use talus_core::geometry::math::Quaternion;
use talus_core::geometry::posed::PosedBuffers;
use talus_core::geometry::{MassProperties, Rotation, SpheroPolyhedron, Vector};
use talus_core::snapshot::Snapshot;

/// How the fabric is measured.
#[derive(Clone, Copy, Debug)]
pub struct FabricOptions {
    /// Slope angle (deg) of the plane the packing lies on (0: a horizontal floor).
    pub slope_deg: f64,
    /// Thickness (m) of the slices of the solid-fraction profile.
    pub slice_m: f64,
    /// Sample points per axis of a block's bounding box, for its volume in the slices.
    pub samples: usize,
}

impl Default for FabricOptions {
    fn default() -> Self {
        FabricOptions {
            slope_deg: 0.0,
            slice_m: 0.01,
            samples: 10,
        }
    }
}

/// The fabric of a packing (see the module's doc).
#[derive(Clone, Debug, Serialize)]
pub struct Fabric {
    /// Slope angle (deg) of the frame `(s, n, z)`.
    pub slope_deg: f64,
    /// Free bodies measured.
    pub bodies: usize,
    /// Fabric tensor `<l l>` of the long axes in `(s, n, z)` (pure numbers, trace 1).
    pub long_axis_tensor: [[f64; 3]; 3],
    /// Fabric tensor `<c c>` of the short axes in `(s, n, z)`.
    pub short_axis_tensor: [[f64; 3]; 3],
    /// Lower edges (deg) of the histogram bins, 10 deg wide, 0 to 80.
    pub angle_bins_deg: Vec<f64>,
    /// Fraction of blocks per bin of the angle between the long axis, projected on the slope
    /// plane, and the slope line (0: along the slope, 90: across).
    pub long_axis_azimuth: Vec<f64>,
    /// Fraction of blocks per bin of the tilt of the short axis from the slope normal (0: flat).
    pub short_axis_tilt: Vec<f64>,
    /// Coordination number `2 N_c / N` among the free bodies.
    pub coordination: f64,
    /// Mean number of supports a free body touches.
    pub support_contacts: f64,
    /// Fraction of free bodies without any active contact.
    pub rattlers: f64,
    /// Footprint (m^2) over which the solid fraction is measured.
    pub footprint_m2: f64,
    /// Total volume of the blocks (m^3).
    pub solid_volume_m3: f64,
    /// Height (m) along `n` of the slices' lower edges, from the lowest point of the packing.
    pub profile_height_m: Vec<f64>,
    /// Solid fraction of each slice (pure number).
    pub profile_solid_fraction: Vec<f64>,
    /// Mean solid fraction of the slices between 10 % and 90 % of the packing's height, away
    /// from the floor and the free surface.
    pub core_solid_fraction: f64,
}

/// The slope frame `[s, n, z]` for a slope of `deg` degrees.
fn frame(deg: f64) -> [Vector; 3] {
    let a = deg.to_radians();
    [
        Vector::new(a.cos(), -a.sin(), 0.0),
        Vector::new(a.sin(), a.cos(), 0.0),
        Vector::z(),
    ]
}

/// A shape's long and short axes (unit, its own frame), its exact volume (m^3) and sample
/// points inside it (its own frame, m).
struct ShapeSample {
    vertices: Vec<Vector>,
    radius: f64,
    long: Vector,
    short: Vector,
    volume: f64,
    points: Vec<Vector>,
}

fn sample_shape(shape: &SpheroPolyhedron, samples: usize) -> ShapeSample {
    let r = shape.radius();
    let (mut lo, mut hi) = (
        Vector::repeat(f64::INFINITY),
        Vector::repeat(-f64::INFINITY),
    );
    for v in shape.vertices() {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let (lo, hi) = (lo - Vector::repeat(r), hi + Vector::repeat(r));
    let ext = hi - lo;
    let axis = |k: usize| {
        let mut e = Vector::zeros();
        e[k] = 1.0;
        e
    };
    let long = axis(ext.imax());
    let short = axis(ext.imin());
    let posed = PosedBuffers::new(shape, Vector::zeros(), Rotation::identity());
    let view = posed.view(shape);
    let n = samples.max(2);
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let f = Vector::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) / n as f64;
                let p = lo + ext.component_mul(&f);
                if point_core_distance(&p, &view) <= r {
                    points.push(p);
                }
            }
        }
    }
    let volume = MassProperties::integrate(shape, 1.0, 256).volume;
    ShapeSample {
        vertices: shape.vertices().to_vec(),
        radius: r,
        long,
        short,
        volume,
        points,
    }
}

fn outer(a: &Vector) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = a[r] * a[c];
        }
    }
    m
}

fn bin(angle_deg: f64, hist: &mut [f64]) {
    // A hair above the edge, so that an angle of exactly 30 deg computed as 29.999... counts
    // in the bin [30, 40).
    let k = ((angle_deg / 10.0 + 1e-9).floor().max(0.0) as usize).min(hist.len() - 1);
    hist[k] += 1.0;
}

/// Measures the fabric of the free bodies of `snap`.
pub fn fabric(snap: &Snapshot, opts: &FabricOptions) -> Result<Fabric, String> {
    if !(opts.slice_m > 0.0 && opts.slice_m.is_finite()) {
        return Err(format!(
            "slice thickness must be > 0 m, got {}",
            opts.slice_m
        ));
    }
    let [s, n, z] = frame(opts.slope_deg);
    let in_frame = |v: &Vector| Vector::new(v.dot(&s), v.dot(&n), v.dot(&z));
    let mut samples: Vec<Option<ShapeSample>> = (0..snap.shapes.len()).map(|_| None).collect();
    let free: Vec<usize> = (0..snap.bodies.len())
        .filter(|&b| snap.bodies[b].support.is_none())
        .collect();
    if free.is_empty() {
        return Err("the packing has no free bodies".into());
    }
    let (mut long_t, mut short_t) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
    let (mut azimuth, mut tilt) = (vec![0.0; 9], vec![0.0; 9]);
    // Every sample point in the slope frame, with the volume it stands for.
    let mut points: Vec<(Vector, f64)> = Vec::new();
    let mut solid_volume = 0.0;
    // The blocks' outer extent in the slope frame: the footprint, and the floor of the profile.
    let (mut lo, mut hi) = (
        Vector::repeat(f64::INFINITY),
        Vector::repeat(-f64::INFINITY),
    );
    for &b in &free {
        let rec = &snap.bodies[b];
        let k = rec.shape as usize;
        let slot = samples
            .get_mut(k)
            .ok_or_else(|| format!("body {b}: shape index {k} out of range"))?;
        if slot.is_none() {
            let shape = snap.shapes[k]
                .shape()
                .map_err(|e| format!("shape {k}: {e}"))?;
            *slot = Some(sample_shape(&shape, opts.samples));
        }
        let sh = slot.as_ref().expect("sampled above");
        let [w, i, j, kk] = rec.orientation;
        let q = Rotation::from_quaternion(Quaternion::new(w, i, j, kk));
        let long = in_frame(&(q * sh.long));
        let short = in_frame(&(q * sh.short));
        for (t, a) in [(&mut long_t, &long), (&mut short_t, &short)] {
            let o = outer(a);
            for r in 0..3 {
                for c in 0..3 {
                    t[r][c] += o[r][c];
                }
            }
        }
        // Angle to the slope line within the slope plane (axes have no sign: 0 to 90 deg).
        bin(long.z.abs().atan2(long.x.abs()).to_degrees(), &mut azimuth);
        bin(short.y.abs().clamp(0.0, 1.0).acos().to_degrees(), &mut tilt);
        let centre = Vector::from(rec.position);
        for v in &sh.vertices {
            let p = in_frame(&(centre + q * v));
            lo = lo.inf(&(p - Vector::repeat(sh.radius)));
            hi = hi.sup(&(p + Vector::repeat(sh.radius)));
        }
        if !sh.points.is_empty() {
            let dv = sh.volume / sh.points.len() as f64;
            points.extend(sh.points.iter().map(|p| (in_frame(&(centre + q * p)), dv)));
        }
        solid_volume += sh.volume;
    }
    let count = free.len() as f64;
    for t in [&mut long_t, &mut short_t] {
        t.iter_mut().flatten().for_each(|x| *x /= count);
    }
    for h in [&mut azimuth, &mut tilt] {
        h.iter_mut().for_each(|x| *x /= count);
    }

    // Contacts: body pairs with at least one active sub-contact.
    let mut pairs: Vec<(u32, u32)> = snap.contacts.iter().map(|c| (c.i, c.j)).collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut touches = vec![0usize; snap.bodies.len()];
    let (mut free_pairs, mut support_pairs) = (0usize, 0usize);
    for &(i, j) in &pairs {
        let (i, j) = (i as usize, j as usize);
        let (Some(bi), Some(bj)) = (snap.bodies.get(i), snap.bodies.get(j)) else {
            return Err(format!("contact ({i}, {j}) names a body out of range"));
        };
        match (bi.support.is_some(), bj.support.is_some()) {
            (false, false) => free_pairs += 1,
            (true, true) => continue,
            _ => support_pairs += 1,
        }
        touches[i] += 1;
        touches[j] += 1;
    }
    let rattlers = free.iter().filter(|&&b| touches[b] == 0).count() as f64 / count;

    // Solid fraction in slices along n, over the footprint in (s, z).
    let footprint = (hi.x - lo.x) * (hi.z - lo.z);
    let slices = (((hi.y - lo.y) / opts.slice_m).ceil() as usize).max(1);
    let mut profile = vec![0.0; slices];
    for (p, dv) in &points {
        let k = (((p.y - lo.y) / opts.slice_m) as usize).min(slices - 1);
        profile[k] += dv;
    }
    let slab = footprint * opts.slice_m;
    profile.iter_mut().for_each(|v| *v /= slab);
    let core: Vec<f64> = (0..slices)
        .filter(|&k| {
            let mid = (k as f64 + 0.5) / slices as f64;
            (0.1..=0.9).contains(&mid)
        })
        .map(|k| profile[k])
        .collect();
    let core_solid_fraction = if core.is_empty() {
        profile.iter().sum::<f64>() / slices as f64
    } else {
        core.iter().sum::<f64>() / core.len() as f64
    };
    Ok(Fabric {
        slope_deg: opts.slope_deg,
        bodies: free.len(),
        long_axis_tensor: long_t,
        short_axis_tensor: short_t,
        angle_bins_deg: (0..9).map(|k| 10.0 * k as f64).collect(),
        long_axis_azimuth: azimuth,
        short_axis_tilt: tilt,
        coordination: 2.0 * free_pairs as f64 / count,
        support_contacts: support_pairs as f64 / count,
        rattlers,
        footprint_m2: footprint,
        solid_volume_m3: solid_volume,
        profile_height_m: (0..slices).map(|k| k as f64 * opts.slice_m).collect(),
        profile_solid_fraction: profile,
        core_solid_fraction,
    })
}

impl Fabric {
    /// A short Markdown summary: the numbers one compares between pours.
    pub fn markdown(&self) -> String {
        let t = |m: &[[f64; 3]; 3]| format!("{:.3} / {:.3} / {:.3}", m[0][0], m[1][1], m[2][2]);
        let flat: f64 = self.short_axis_tilt.iter().take(2).sum();
        format!(
            "| measure | value |\n|---|---|\n\
             | free bodies | {} |\n\
             | long axes `<l l>` along s / n / z | {} |\n\
             | short axes `<c c>` along s / n / z | {} |\n\
             | blocks lying flat (short axis within 20 deg of the normal) | {:.1} % |\n\
             | coordination number (block-block) | {:.2} |\n\
             | supports touched per block | {:.2} |\n\
             | rattlers | {:.1} % |\n\
             | solid fraction, 10-90 % of the height | {:.3} |\n",
            self.bodies,
            t(&self.long_axis_tensor),
            t(&self.short_axis_tensor),
            100.0 * flat,
            self.coordination,
            self.support_contacts,
            100.0 * self.rattlers,
            self.core_solid_fraction,
        )
    }
}
