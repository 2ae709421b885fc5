//! The deposit: which bricks belong to it, its Table 2 measurements and its contours.
//!
//! Geometry (physics.md): X along the flow with X = 0 at the hinge, Y up, Z lateral; the
//! horizontal board is Y = 0 for X >= 0, the slope Y = -X tan(slope) for X <= 0.
//!
//! Deposit criterion: two bricks are linked when their centres are closer than `link_m`, or
//! than the sum of their bounding radii (blocks of a family larger than a brick touch with
//! centres farther apart than `link_m`); the deposit is the largest connected set of linked
//! bricks by mass, together with any other connected set holding at least
//! `min_cluster_fraction` of the total mass (a second large lobe is deposit too). Every measure
//! weighs bodies by their mass (their volume, for one material), never by their count.
//! Every other brick bounced away from the continuous mass and is left out. With the default
//! 0.05 m (a brick is 31 mm long; two touching bricks have centres at most 35.4 mm apart, twice
//! the half-diagonal), a brick is part of the deposit when it lies within about half a brick
//! length of the deposit's outline.

use serde::Serialize;
use std::collections::HashMap;
use talus_obs_frames::{FrameRow, ShapesFile};

/// One brick at one instant, in the world frame (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Brick {
    /// Body id (see `talus_obs_frames`).
    pub id: u32,
    /// Centre of mass (m).
    pub centre: [f64; 3],
    /// Velocity of the centre of mass (m/s).
    pub velocity: [f64; 3],
    /// Smallest coordinate of the rounded outline along X, Y, Z (m).
    pub min: [f64; 3],
    /// Largest coordinate of the rounded outline along X, Y, Z (m).
    pub max: [f64; 3],
    /// Core vertices (m), world frame: without the rounding radius.
    pub core: Vec<[f64; 3]>,
    /// Mass (kg).
    pub mass: f64,
    /// Radius of the bounding sphere about the centre (m): the farthest core vertex plus the
    /// rounding radius.
    pub reach: f64,
}

impl Brick {
    /// Speed (m/s).
    pub fn speed(&self) -> f64 {
        let v = self.velocity;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

/// The bricks of a frame, posed, in id order. Errors: an id without a shape in `shapes`, or an
/// id given twice.
pub fn bricks(rows: &[FrameRow], shapes: &ShapesFile) -> Result<Vec<Brick>, String> {
    let mut out = Vec::with_capacity(rows.len());
    for r in rows {
        let (Some(k), Some(mass)) = (shapes.shape_of(r.id), shapes.mass_of(r.id)) else {
            return Err(format!("body {} has no shape in shapes.json", r.id));
        };
        let shape = &shapes.shapes[k as usize];
        let core: Vec<[f64; 3]> = shape.vertices.iter().map(|v| r.to_world(v)).collect();
        let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for v in &core {
            for d in 0..3 {
                min[d] = min[d].min(v[d] - shape.radius);
                max[d] = max[d].max(v[d] + shape.radius);
            }
        }
        let reach = core
            .iter()
            .map(|v| {
                (0..3)
                    .map(|d| (v[d] - r.position[d]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
            + shape.radius;
        out.push(Brick {
            id: r.id,
            centre: r.position,
            velocity: r.velocity,
            min,
            max,
            core,
            mass,
            reach,
        });
    }
    out.sort_by_key(|b| b.id);
    if out.windows(2).any(|w| w[0].id == w[1].id) {
        return Err("a body id appears twice in a frame".into());
    }
    Ok(out)
}

/// Height of the ground (m) under abscissa `x` (m): 0 on the board, `-x tan(slope)` on the slope.
pub fn ground(x: f64, slope_deg: f64) -> f64 {
    if x < 0.0 {
        -x * slope_deg.to_radians().tan()
    } else {
        0.0
    }
}

/// Which bricks form the continuous deposit (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DepositCriterion {
    /// Centres closer than this are linked (m).
    pub link_m: f64,
    /// A connected set other than the largest is kept if it holds at least this fraction of
    /// all bricks.
    pub min_cluster_fraction: f64,
}

impl Default for DepositCriterion {
    fn default() -> Self {
        DepositCriterion {
            link_m: 0.05,
            min_cluster_fraction: 0.05,
        }
    }
}

impl DepositCriterion {
    /// One sentence saying what the criterion is, with its numbers.
    pub fn describe(&self) -> String {
        format!(
            "connected sets of bricks whose centres are closer than {:.3} m to one another; the \
             largest set is the deposit, with any other set holding at least {:.1} % of the \
             bricks; the other bricks bounced away and are excluded",
            self.link_m,
            100.0 * self.min_cluster_fraction
        )
    }
}

/// Connected-set label of each point, two points being linked when closer than `link` (m);
/// labels are 0, 1, ... in the order of each set's first point.
pub fn components(points: &[[f64; 3]], link: f64) -> Vec<usize> {
    components_of(points, &vec![0.0; points.len()], link)
}

/// As [`components`], two points `i` and `j` being linked also when closer than
/// `reach[i] + reach[j]` (m): bodies whose bounding spheres overlap.
pub fn components_of(points: &[[f64; 3]], reach: &[f64], link: f64) -> Vec<usize> {
    let n = points.len();
    let widest = reach.iter().copied().fold(0.0, f64::max);
    // Grid cells as wide as the longest possible link, so that neighbours are one cell apart.
    let cell = link.max(2.0 * widest);
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let key = |p: &[f64; 3]| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        cells.entry(key(p)).or_default().push(i);
    }
    for (i, p) in points.iter().enumerate() {
        let c = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in list {
                        if j <= i {
                            continue;
                        }
                        let q = &points[j];
                        let d2 =
                            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                        let l = link.max(reach[i] + reach[j]);
                        if d2 < l * l {
                            let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                            if a != b {
                                parent[a.max(b)] = a.min(b);
                            }
                        }
                    }
                }
            }
        }
    }
    let mut label = vec![usize::MAX; n];
    let mut names: HashMap<usize, usize> = HashMap::new();
    for i in 0..n {
        let r = find(&mut parent, i);
        let next = names.len();
        label[i] = *names.entry(r).or_insert(next);
    }
    label
}

/// Whether each brick (by its centre) belongs to the deposit under `criterion`, every brick
/// of the same mass and size (see [`select_bodies`]).
pub fn select(centres: &[[f64; 3]], criterion: &DepositCriterion) -> Vec<bool> {
    let n = centres.len();
    select_weighted(centres, &vec![1.0; n], &vec![0.0; n], criterion)
}

/// Whether each body belongs to the deposit under `criterion`: sets weighed by mass, bodies
/// linked by their bounding spheres too.
pub fn select_bodies(bricks: &[Brick], criterion: &DepositCriterion) -> Vec<bool> {
    let centres: Vec<[f64; 3]> = bricks.iter().map(|b| b.centre).collect();
    let masses: Vec<f64> = bricks.iter().map(|b| b.mass).collect();
    let reach: Vec<f64> = bricks.iter().map(|b| b.reach).collect();
    select_weighted(&centres, &masses, &reach, criterion)
}

/// Whether each body (centre, mass in kg, bounding radius in m) belongs to the deposit under
/// `criterion`: the connected set of the largest mass, and every set holding at least
/// `min_cluster_fraction` of the total mass.
pub fn select_weighted(
    centres: &[[f64; 3]],
    masses: &[f64],
    reach: &[f64],
    criterion: &DepositCriterion,
) -> Vec<bool> {
    if centres.is_empty() {
        return Vec::new();
    }
    let label = components_of(centres, reach, criterion.link_m);
    let sets = label.iter().max().map_or(0, |m| m + 1);
    let mut mass = vec![0.0; sets];
    for (&l, &m) in label.iter().zip(masses) {
        mass[l] += m;
    }
    // The first set of the largest mass (ties: the one met first).
    let heaviest = (0..sets).fold(0, |best, k| if mass[k] > mass[best] { k } else { best });
    let floor = criterion.min_cluster_fraction * mass.iter().sum::<f64>();
    label
        .iter()
        .map(|&l| l == heaviest || mass[l] >= floor)
        .collect()
}

/// Table 2 of one run, with what it was measured from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Deposit {
    /// Length: from the tail's rearmost point to the tip along X (cm).
    #[serde(rename = "L_cm")]
    pub l_cm: f64,
    /// Runout: hinge (X = 0) to the deposit's farthest downstream point (cm).
    #[serde(rename = "R_cm")]
    pub r_cm: f64,
    /// Width: extent along Z (cm).
    #[serde(rename = "W_cm")]
    pub w_cm: f64,
    /// Largest thickness: top of a brick above the ground under its centre, largest over the
    /// deposit (cm).
    #[serde(rename = "H_cm")]
    pub h_cm: f64,
    /// Hinge to the deposit's centre of mass along X (cm).
    #[serde(rename = "X_CM_cm")]
    pub x_cm_cm: f64,
    /// Travel angle of the centre of mass, atan((Y_cm0 - Y_cmf) / (X_cmf - X_cm0)) (deg).
    pub phi_cm_deg: f64,
    /// Fahrboeschung, atan((Y_top - Y_tip) / (R - X_top)), Y_tip the ground at the tip
    /// (0 on the board) (deg).
    pub phi_ap_deg: f64,
    /// Rearmost X of the deposit (m).
    pub tail_x_m: f64,
    /// Farthest downstream X of the deposit (m).
    pub tip_x_m: f64,
    /// Smallest Z of the deposit (m).
    pub z_min_m: f64,
    /// Largest Z of the deposit (m).
    pub z_max_m: f64,
    /// Centre of mass of the deposit's bricks in the first frame (m).
    pub centre_of_mass_initial_m: [f64; 3],
    /// Centre of mass of the deposit's bricks in the last frame (m).
    pub centre_of_mass_final_m: [f64; 3],
    /// The top point (X, Y) of phi_ap (m).
    pub top_point_m: [f64; 2],
    /// Bricks in the deposit.
    pub bricks_kept: usize,
    /// Bricks left out: bounced away from the continuous mass.
    pub bricks_excluded: usize,
    /// Mass of the deposit (kg).
    pub mass_kept_kg: f64,
    /// Mass left out (kg).
    pub mass_excluded_kg: f64,
}

/// The keys of Table 2's measures, in the table's order (the names in `deposit.json`).
pub const TABLE2_KEYS: [&str; 7] = [
    "L_cm",
    "R_cm",
    "W_cm",
    "H_cm",
    "X_CM_cm",
    "phi_cm_deg",
    "phi_ap_deg",
];

impl Deposit {
    /// Table 2's measures by key (cm and deg), in the table's order.
    pub fn table2(&self) -> [(&'static str, f64); 7] {
        let v = [
            self.l_cm,
            self.r_cm,
            self.w_cm,
            self.h_cm,
            self.x_cm_cm,
            self.phi_cm_deg,
            self.phi_ap_deg,
        ];
        std::array::from_fn(|k| (TABLE2_KEYS[k], v[k]))
    }
}

/// Measures the deposit: `initial` and `last` are the bricks of the first and last frames, in
/// the same id order, `kept` says which belong to the deposit (in the last frame), `top` is
/// the top point of phi_ap (m), `slope_deg` the slope's angle.
pub fn measure(
    initial: &[Brick],
    last: &[Brick],
    kept: &[bool],
    top: [f64; 2],
    slope_deg: f64,
) -> Result<Deposit, String> {
    if initial.len() != last.len()
        || kept.len() != last.len()
        || initial.iter().zip(last).any(|(a, b)| a.id != b.id)
    {
        return Err("the first and last frames do not hold the same bodies".into());
    }
    let n_kept = kept.iter().filter(|&&k| k).count();
    if n_kept == 0 {
        return Err("no brick in the deposit".into());
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut h: f64 = f64::NEG_INFINITY;
    let (mut m, mut c0, mut cf) = (0.0, [0.0; 3], [0.0; 3]);
    for ((b0, b), _) in initial.iter().zip(last).zip(kept).filter(|(_, &k)| k) {
        for d in 0..3 {
            lo[d] = lo[d].min(b.min[d]);
            hi[d] = hi[d].max(b.max[d]);
            c0[d] += b0.mass * b0.centre[d];
            cf[d] += b.mass * b.centre[d];
        }
        m += b.mass;
        h = h.max(b.max[1] - ground(b.centre[0], slope_deg));
    }
    if !(m > 0.0) {
        return Err("the deposit's bricks have no mass".into());
    }
    for d in 0..3 {
        c0[d] /= m;
        cf[d] /= m;
    }
    let tip = hi[0];
    let phi_cm = (c0[1] - cf[1]).atan2(cf[0] - c0[0]).to_degrees();
    let phi_ap = (top[1] - ground(tip, slope_deg))
        .atan2(tip - top[0])
        .to_degrees();
    Ok(Deposit {
        l_cm: 100.0 * (hi[0] - lo[0]),
        r_cm: 100.0 * tip,
        w_cm: 100.0 * (hi[2] - lo[2]),
        h_cm: 100.0 * h,
        x_cm_cm: 100.0 * cf[0],
        phi_cm_deg: phi_cm,
        phi_ap_deg: phi_ap,
        tail_x_m: lo[0],
        tip_x_m: tip,
        z_min_m: lo[2],
        z_max_m: hi[2],
        centre_of_mass_initial_m: c0,
        centre_of_mass_final_m: cf,
        top_point_m: top,
        bricks_kept: n_kept,
        bricks_excluded: kept.len() - n_kept,
        mass_kept_kg: m,
        mass_excluded_kg: last.iter().map(|b| b.mass).sum::<f64>() - m,
    })
}

/// Occupied square cells of a plane, for outlines.
#[derive(Clone, Debug, PartialEq)]
pub struct CellGrid {
    /// Lower-left corner of cell (0, 0) (m).
    pub origin: (f64, f64),
    /// Side of a cell (m).
    pub cell: f64,
    /// Cells along the first axis.
    pub nx: usize,
    /// Cells along the second axis.
    pub ny: usize,
    /// Occupancy, row-major: `occupied[j * nx + i]`.
    pub occupied: Vec<bool>,
}

impl CellGrid {
    /// The cells holding at least one of `points` (m), with two empty cells around.
    pub fn from_points(points: &[(f64, f64)], cell: f64) -> Self {
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in points {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        if points.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let origin = (
            ((x0 / cell).floor() - 2.0) * cell,
            ((y0 / cell).floor() - 2.0) * cell,
        );
        let nx = ((x1 - origin.0) / cell).floor() as usize + 3;
        let ny = ((y1 - origin.1) / cell).floor() as usize + 3;
        let mut g = CellGrid {
            origin,
            cell,
            nx,
            ny,
            occupied: vec![false; nx * ny],
        };
        for &(x, y) in points {
            let i = ((x - origin.0) / cell).floor() as usize;
            let j = ((y - origin.1) / cell).floor() as usize;
            g.occupied[j.min(ny - 1) * nx + i.min(nx - 1)] = true;
        }
        g
    }

    /// Whether cell (i, j) is occupied; cells outside the grid are empty.
    pub fn at(&self, i: isize, j: isize) -> bool {
        i >= 0
            && j >= 0
            && (i as usize) < self.nx
            && (j as usize) < self.ny
            && self.occupied[j as usize * self.nx + i as usize]
    }

    fn map(&self, f: impl Fn(isize, isize) -> bool) -> Self {
        let mut g = self.clone();
        for j in 0..self.ny {
            for i in 0..self.nx {
                g.occupied[j * self.nx + i] = f(i as isize, j as isize);
            }
        }
        g
    }

    /// Morphological closing by one cell (3 x 3 dilation, then erosion): fills gaps and
    /// notches one cell wide, so that a mass of touching bricks gives one outline.
    pub fn closed(&self) -> Self {
        let near = |g: &CellGrid, i: isize, j: isize, want: bool| {
            (-1..=1).any(|a| (-1..=1).any(|b| g.at(i + a, j + b) == want))
        };
        let dilated = self.map(|i, j| near(self, i, j, true));
        dilated.map(|i, j| !near(&dilated, i, j, false))
    }

    /// Number of occupied cells.
    pub fn count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }

    /// The outlines of the occupied cells: closed polygons (m), each listed once with its
    /// first point repeated at the end, outer boundaries counter-clockwise and holes clockwise;
    /// collinear points removed.
    pub fn loops(&self) -> Vec<Vec<(f64, f64)>> {
        // Directed boundary edges between cell corners, occupied cell on the left.
        let mut edges: Vec<((isize, isize), (isize, isize))> = Vec::new();
        for j in 0..self.ny as isize {
            for i in 0..self.nx as isize {
                if !self.at(i, j) {
                    continue;
                }
                if !self.at(i, j - 1) {
                    edges.push(((i, j), (i + 1, j)));
                }
                if !self.at(i + 1, j) {
                    edges.push(((i + 1, j), (i + 1, j + 1)));
                }
                if !self.at(i, j + 1) {
                    edges.push(((i + 1, j + 1), (i, j + 1)));
                }
                if !self.at(i - 1, j) {
                    edges.push(((i, j + 1), (i, j)));
                }
            }
        }
        let mut from: HashMap<(isize, isize), Vec<usize>> = HashMap::new();
        for (k, e) in edges.iter().enumerate() {
            from.entry(e.0).or_default().push(k);
        }
        let mut used = vec![false; edges.len()];
        let mut out = Vec::new();
        for start in 0..edges.len() {
            if used[start] {
                continue;
            }
            let mut corners = vec![edges[start].0];
            let mut k = start;
            loop {
                used[k] = true;
                let end = edges[k].1;
                corners.push(end);
                match from
                    .get(&end)
                    .and_then(|list| list.iter().copied().find(|&e| !used[e]))
                {
                    Some(next) => k = next,
                    None => break,
                }
            }
            out.push(self.simplify(&corners));
        }
        out
    }

    /// World points of a closed corner chain, collinear corners dropped.
    fn simplify(&self, corners: &[(isize, isize)]) -> Vec<(f64, f64)> {
        let n = corners.len() - 1; // the last repeats the first
        let mut keep = Vec::new();
        for k in 0..n {
            let a = corners[(k + n - 1) % n];
            let b = corners[k];
            let c = corners[(k + 1) % n];
            let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
            if cross != 0 {
                keep.push(b);
            }
        }
        if keep.is_empty() {
            keep.push(corners[0]);
        }
        keep.push(keep[0]);
        keep.iter()
            .map(|&(i, j)| {
                (
                    self.origin.0 + i as f64 * self.cell,
                    self.origin.1 + j as f64 * self.cell,
                )
            })
            .collect()
    }
}

/// Outline of the deposit seen from above: closed polygons in (X, Z) (m), from the cells of
/// side `cell` holding a core vertex or the centre of a deposit brick, closed by one cell.
pub fn plan_outline(bricks: &[Brick], kept: &[bool], cell: f64) -> Vec<Vec<(f64, f64)>> {
    outline(bricks, kept, cell, 2)
}

/// Outline of the deposit seen from the side: closed polygons in (X, Y) (m), as
/// [`plan_outline`].
pub fn side_outline(bricks: &[Brick], kept: &[bool], cell: f64) -> Vec<Vec<(f64, f64)>> {
    outline(bricks, kept, cell, 1)
}

fn outline(bricks: &[Brick], kept: &[bool], cell: f64, axis: usize) -> Vec<Vec<(f64, f64)>> {
    let mut pts = Vec::new();
    for (b, _) in bricks.iter().zip(kept).filter(|(_, &k)| k) {
        pts.push((b.centre[0], b.centre[axis]));
        pts.extend(b.core.iter().map(|v| (v[0], v[axis])));
    }
    if pts.is_empty() {
        return Vec::new();
    }
    CellGrid::from_points(&pts, cell).closed().loops()
}

/// Thickness profile along the flow axis: for each bin of width `cell` along X (its centre,
/// m), the largest thickness (top of a brick above the ground under its centre, m) among the
/// deposit bricks whose centre lies within `strip / 2` of Z = 0; NaN in empty bins.
pub fn thickness_profile(
    bricks: &[Brick],
    kept: &[bool],
    cell: f64,
    strip: f64,
    slope_deg: f64,
) -> Vec<(f64, f64)> {
    let sel: Vec<&Brick> = bricks
        .iter()
        .zip(kept)
        .filter(|(b, &k)| k && b.centre[2].abs() <= 0.5 * strip)
        .map(|(b, _)| b)
        .collect();
    if sel.is_empty() {
        return Vec::new();
    }
    let x0 = sel
        .iter()
        .map(|b| b.centre[0])
        .fold(f64::INFINITY, f64::min);
    let x1 = sel
        .iter()
        .map(|b| b.centre[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let start = (x0 / cell).floor() * cell;
    let n = ((x1 - start) / cell).floor() as usize + 1;
    let mut h = vec![f64::NAN; n];
    for b in sel {
        let k = (((b.centre[0] - start) / cell).floor() as usize).min(n - 1);
        let t = b.max[1] - ground(b.centre[0], slope_deg);
        if !(h[k] >= t) {
            h[k] = t;
        }
    }
    h.iter()
        .enumerate()
        .map(|(k, &t)| (start + (k as f64 + 0.5) * cell, t))
        .collect()
}
