//! Families of blocks (docs/geometry.md): the draws are seeded, the realised sizes follow the
//! asked law within its sampling error, the blocks' mass properties are those of their shapes
//! (against parry's for radius 0, the rounded box's closed form otherwise), their Zingg ratios
//! are the asked ones (bad input: tests/families.rs, which links the contact laws).

use parry3d_f64::mass_properties::MassProperties as ParryMass;
use talus_core::Vector;
use talus_geometry::MassProperties;
use talus_scenario::family::{draw, FamilyDef, Realised};

fn family(text: &str) -> FamilyDef {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .unwrap()
}

/// A family of `count` blocks on a lattice big enough for all of them, `extra` fields added.
fn def(count: u32, extra: &str) -> FamilyDef {
    family(&format!(
        "(material: \"rock\", count: {count}, seed: 7, origin: (0, 0, 0), spacing: (1, 1, 1), \
         counts: (100, 100, 100), {extra})"
    ))
}

fn sorted(v: Vector) -> [f64; 3] {
    let mut a = [v.x, v.y, v.z];
    a.sort_by(f64::total_cmp);
    a
}

#[test]
fn a_seed_draws_the_same_blocks_and_another_seed_others() {
    let d = def(
        30,
        "kind: Hull(points: 10), size: LogNormal(median: 0.02, sigma: 0.4), \
         elongation: Uniform(min: 0.5, max: 1.0), flatness: Fixed(0.6), forms: 5",
    );
    let (a, b) = (draw(&d).unwrap(), draw(&d).unwrap());
    assert_eq!(a.blocks, b.blocks);
    for (f, g) in a.forms.iter().zip(&b.forms) {
        assert_eq!(f.shape, g.shape);
    }
    let mut other = d.clone();
    other.seed = 8;
    let c = draw(&other).unwrap();
    // Continuous draws: no size of one seed is any size of the other.
    assert!(a
        .blocks
        .iter()
        .all(|x| c.blocks.iter().all(|y| x.size != y.size)));
    assert_ne!(a.forms[0].shape, c.forms[0].shape);
    // The number of forms draws from its own stream: the sizes stay.
    let mut more = d.clone();
    more.forms = Some(9);
    let m = draw(&more).unwrap();
    assert!(a
        .blocks
        .iter()
        .zip(&m.blocks)
        .all(|(x, y)| x.size == y.size));
}

#[test]
fn log_normal_sizes_have_the_asked_median_and_sigma() {
    // Boxes at radius 0: exact volumes, no integration, so that N can be large.
    let n = 4000;
    let (median, sigma): (f64, f64) = (0.03, 0.35);
    let d = def(
        n,
        &format!("kind: Box, size: LogNormal(median: {median}, sigma: {sigma}), forms: 3"),
    );
    let drawn = draw(&d).unwrap();
    let r = Realised::of(&drawn, 2600.0);
    // Sampling errors of N independent draws: the mean of ln d has standard error
    // sigma / sqrt(N), its standard deviation sigma / sqrt(2 (N - 1)); 4 of them bound a
    // correct sampler's deviation but for one chance in 15000.
    let se_mu = sigma / (n as f64).sqrt();
    let se_sigma = sigma / (2.0 * (n - 1) as f64).sqrt();
    assert!(
        (r.ln_size_mean - median.ln()).abs() < 4.0 * se_mu,
        "mean ln d {} against {}",
        r.ln_size_mean,
        median.ln()
    );
    assert!(
        (r.ln_size_std - sigma).abs() < 4.0 * se_sigma,
        "sigma {} against {sigma}",
        r.ln_size_std
    );
    // The sample median of a log-normal: ln of it has standard error sqrt(pi / 2) sigma / sqrt(N).
    let se_med = (std::f64::consts::PI / 2.0).sqrt() * se_mu;
    assert!(
        (r.size_m.p50.ln() - median.ln()).abs() < 4.0 * se_med,
        "{:?}",
        r.size_m
    );
    // Every block's volume is that of its diameter, pi d^3 / 6: the size is the
    // volume-equivalent diameter through the scaling of its form.
    for (k, b) in drawn.blocks.iter().enumerate() {
        let v = std::f64::consts::PI * b.size.powi(3) / 6.0;
        assert!((drawn.volume(k) - v).abs() < 1e-12 * v);
    }
    assert!((r.mass_kg - 2600.0 * r.volume_m3).abs() < 1e-12 * r.mass_kg);
}

#[test]
fn uniform_truncated_and_listed_sizes_keep_to_their_law() {
    let n = 3000;
    let (a, b) = (0.01, 0.05);
    let d = def(
        n,
        &format!("kind: Box, size: Uniform(min: {a}, max: {b}), forms: 2"),
    );
    let r = Realised::of(&draw(&d).unwrap(), 1.0);
    // Uniform: mean (a + b) / 2 with standard error (b - a) / sqrt(12 N).
    let se = (b - a) / (12.0 * n as f64).sqrt();
    assert!(
        (r.size_m.mean - 0.5 * (a + b)).abs() < 4.0 * se,
        "{:?}",
        r.size_m
    );
    assert!(r.size_m.min >= a && r.size_m.max <= b);
    let d = def(
        n,
        "kind: Box, size: LogNormal(median: 0.02, sigma: 0.5, min: 0.015, max: 0.03), forms: 2",
    );
    let r = Realised::of(&draw(&d).unwrap(), 1.0);
    assert!(
        r.size_m.min >= 0.015 && r.size_m.max <= 0.03,
        "{:?}",
        r.size_m
    );
    let d = def(n, "kind: Box, size: List([0.01, 0.02, 0.04]), forms: 2");
    let drawn = draw(&d).unwrap();
    // Each value with probability 1/3: its count has standard error sqrt(N p (1 - p)).
    for x in [0.01, 0.02, 0.04] {
        let c = drawn.blocks.iter().filter(|b| b.size == x).count() as f64;
        let sd = (n as f64 * (1.0 / 3.0) * (2.0 / 3.0)).sqrt();
        assert!((c - n as f64 / 3.0).abs() < 4.0 * sd, "{x}: {c} of {n}");
    }
    assert!(drawn
        .blocks
        .iter()
        .all(|b| [0.01, 0.02, 0.04].contains(&b.size)));
}

#[test]
fn drawn_hulls_have_the_mass_properties_of_their_shapes() {
    // Radius 0: the block's volume, centre and principal inertia (from its form's, scaled)
    // against parry's exact ones for the block's own vertices.
    let d = def(
        6,
        "kind: Hull(points: 20), size: Uniform(min: 0.01, max: 0.1), \
         elongation: Uniform(min: 0.4, max: 1.0), flatness: Uniform(min: 0.4, max: 1.0)",
    );
    let drawn = draw(&d).unwrap();
    let density = 2600.0;
    for k in 0..drawn.blocks.len() {
        let shape = drawn.shape(k);
        let cloud: Vec<_> = shape.vertices().iter().map(|v| (*v).into()).collect();
        let (v, t) = parry3d_f64::transformation::convex_hull(&cloud);
        let theirs = ParryMass::from_convex_polyhedron(density, &v, &t);
        let size = drawn.blocks[k].size;
        let volume = drawn.volume(k);
        // parry's volume is its mass over the density; both integrate the same polyhedron
        // exactly, so only rounding (1e-9 relative) separates them.
        assert!((theirs.mass() / density - volume).abs() < 1e-9 * volume);
        // The shape is centred on its centre of mass, in its principal frame.
        assert!(theirs.local_com.coords.norm() < 1e-9 * size);
        let (ours, th) = (
            sorted(drawn.inertia(k, density)),
            sorted(theirs.principal_inertia()),
        );
        for i in 0..3 {
            assert!((ours[i] - th[i]).abs() < 1e-8 * th[2], "{ours:?} {th:?}");
        }
    }
}

#[test]
fn a_rounded_box_block_has_the_closed_form_volume() {
    // Rounded boxes: the form integrated at its resolution, scaled by s^3, against the closed
    // form of a rounded box of the block's outer size and radius.
    let d = def(
        5,
        "kind: Box, size: Uniform(min: 0.01, max: 0.05), elongation: Fixed(0.5), \
         flatness: Fixed(0.5), rounding: 0.2, forms: 1",
    );
    let drawn = draw(&d).unwrap();
    for k in 0..5 {
        let s = drawn.blocks[k].scale;
        let (l, i, sh) = (s, 0.5 * s, 0.25 * s);
        let r = 0.2 * sh;
        let exact =
            talus_geometry::mass::rounded_box_volume(l - 2.0 * r, i - 2.0 * r, sh - 2.0 * r, r);
        // The resolution of the forms' integration: a few 1e-5 of the volume.
        assert!(
            (drawn.volume(k) - exact).abs() < 1e-4 * exact,
            "{} against {exact}",
            drawn.volume(k)
        );
        // The same shape integrated directly at the finer resolution of single shapes.
        let direct = MassProperties::integrate(&drawn.shape(k), 1.0, 256).volume;
        assert!((direct - exact).abs() < 1e-4 * exact);
    }
}

#[test]
fn blocks_have_the_asked_elongation_and_flatness() {
    let (e, f, rounding) = (0.7, 0.5, 0.1);
    let d = def(
        8,
        &format!(
            "kind: Hull(points: 16), size: Uniform(min: 0.02, max: 0.04), \
             elongation: Fixed({e}), flatness: Fixed({f}), rounding: {rounding}"
        ),
    );
    let drawn = draw(&d).unwrap();
    for k in 0..8 {
        let form = &drawn.forms[drawn.blocks[k].form as usize];
        let shape = drawn.shape(k);
        // Outer dimensions along the form's own axes: the core's extents plus twice the radius.
        let own: Vec<Vector> = shape
            .vertices()
            .iter()
            .map(|v| form.axes.inverse() * v)
            .collect();
        let ext = |a: usize| {
            let (lo, hi) = own
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v[a]), h.max(v[a])));
            hi - lo + 2.0 * shape.radius()
        };
        let (l, i, s) = (ext(0), ext(1), ext(2));
        assert!(
            (i / l - e).abs() < 1e-9 && (s / i - f).abs() < 1e-9,
            "{l} {i} {s}"
        );
        assert!((shape.radius() - rounding * s).abs() < 1e-12);
    }
}
