//! The deposit of bodies of different sizes, measured by mass and not by count: a hand-computed
//! case where the two weightings give different deposits and centres.

use crate::deposit::{self, Brick, DepositCriterion};

/// A cube-like body of half-width `h` (m) and mass `m` (kg) centred at `(x, h, 0)` on the board.
fn body(id: u32, x: f64, h: f64, m: f64) -> Brick {
    Brick {
        id,
        centre: [x, h, 0.0],
        velocity: [0.0; 3],
        min: [x - h, 0.0, -h],
        max: [x + h, 2.0 * h, h],
        core: vec![[x, h, 0.0]],
        mass: m,
        reach: h * 3f64.sqrt(),
    }
}

#[test]
fn sets_are_weighed_by_mass_and_large_bodies_link_by_their_size() {
    // A: three small bodies (1 kg each, 5 mm half-width) 10 mm apart at x = 0 to 0.02 m.
    // B: two large ones (10 kg, 50 mm half-width) whose centres are 0.12 m apart, farther than
    //    the 0.05 m link but closer than their bounding radii's sum (2 x 86.6 mm): one set.
    // C: one small body (0.5 kg) alone at x = 3 m.
    let bodies = vec![
        body(0, 0.0, 0.005, 1.0),
        body(1, 0.01, 0.005, 1.0),
        body(2, 0.02, 0.005, 1.0),
        body(3, 1.0, 0.05, 10.0),
        body(4, 1.12, 0.05, 10.0),
        body(5, 3.0, 0.005, 0.5),
    ];
    let c = DepositCriterion::default();
    let kept = deposit::select_bodies(&bodies, &c);
    // By mass: B (20 kg) is the deposit, A (3 kg) holds 9.2 % of the 23.5 kg and is kept
    // (>= 5 %), C (0.5 kg, 2.1 %) bounced away. By count C would be kept: 1 of 6 bodies is
    // 16.7 %, above 5 %.
    assert_eq!(kept, vec![true, true, true, true, true, false]);
    let centres: Vec<[f64; 3]> = bodies.iter().map(|b| b.centre).collect();
    assert!(deposit::select(&centres, &c).iter().all(|&k| k));
    // Without the link by size, B's two bodies would be two sets.
    assert_ne!(
        deposit::components(&centres, c.link_m)[3],
        deposit::components(&centres, c.link_m)[4]
    );

    let d = deposit::measure(&bodies, &bodies, &kept, [-1.0, 1.0], 45.0).unwrap();
    // X_CM by hand: (1 (0 + 0.01 + 0.02) + 10 (1.0 + 1.12)) / 23 = 21.23 / 23 m; counted by
    // body it would be (0.03 + 2.12) / 5 = 0.43 m.
    let x_cm = (0.03 + 21.2) / 23.0;
    assert!(
        (d.x_cm_cm - 100.0 * x_cm).abs() < 1e-9,
        "X_CM {} cm",
        d.x_cm_cm
    );
    assert!((x_cm - 0.43).abs() > 0.4);
    assert!((d.mass_kept_kg - 23.0).abs() < 1e-12 && (d.mass_excluded_kg - 0.5).abs() < 1e-12);
    // The extents follow the kept bodies' outlines: tail at -5 mm, tip at 1.17 m.
    assert!(
        (d.l_cm - 117.5).abs() < 1e-9 && (d.r_cm - 117.0).abs() < 1e-9,
        "{d:?}"
    );
    // The thickness is the tallest kept body's top: 0.1 m.
    assert!((d.h_cm - 10.0).abs() < 1e-9);
}
