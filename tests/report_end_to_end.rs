//! End to end, the measurement chain: a 108-brick avalanche (scenarios/test-slope-small.ron) is
//! run by `talus run` with the observers `energy`, `frames`, `slices` and `front`, then
//! `talus_report::report` reads the run folder. Each observer's output is checked against an
//! independent route: the frames against the end state the run saves (`final.json`), the
//! deposit's extents against the bricks posed from `final.json` with talus-geometry, the
//! potential energy against the frames, the slices against the ledger, the front against the
//! frames.

mod common;

use std::path::PathBuf;
use talus_geometry::math::Quaternion;
use talus_geometry::{Rotation, Vector};

fn run_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-e2e-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_small_avalanche_is_measured_and_reported() {
    talus_plugins::link();
    let dir = run_dir();
    let code = talus::run::run(
        &common::scenario_path("test-slope-small.ron"),
        &talus::run::RunOptions {
            out: Some(dir.clone()),
            quiet: true,
            ..Default::default()
        },
    );
    assert_eq!(code, std::process::ExitCode::SUCCESS);

    // Frames: one every 0.1 s from 0 to the end (0.8 s), 108 bodies each.
    let frames = talus_obs_frames::list_frames(&dir).unwrap();
    let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
    assert_eq!(times.len(), 9, "{times:?}");
    for (k, t) in times.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-9, "{times:?}");
    }
    let first = talus_obs_frames::read_frame(&frames[0].path).unwrap();
    let last = talus_obs_frames::read_frame(&frames[8].path).unwrap();
    assert_eq!(first.len(), 108);
    // Ids in spawn order: the scenario's two supports (slope 0, floor 1), then the bricks.
    assert!(first.iter().enumerate().all(|(k, r)| r.id == 2 + k as u32));
    // The first frame is the lattice at rest: the first site at the scenario's origin.
    assert!(
        (first[0].position[0] + 0.196576).abs() < 1e-6,
        "{:?}",
        first[0]
    );
    assert!(first.iter().all(|r| r.speed() == 0.0));

    // The last frame is the end state of the run, body for body.
    let snap = talus_scenario::checkpoint::read(&dir.join("final.json")).unwrap();
    let free: Vec<_> = snap.bodies.iter().filter(|b| b.support.is_none()).collect();
    assert_eq!(free.len(), 108);
    for (r, b) in last.iter().zip(&free) {
        for d in 0..3 {
            assert!(
                (r.position[d] - b.position[d]).abs() <= 6e-7,
                "{r:?} vs {b:?}"
            );
            assert!((r.velocity[d] - b.velocity[d]).abs() <= 6e-7);
        }
        // Quaternions printed to 1e-8; q and -q are the same orientation.
        let sign = if (0..4)
            .map(|d| r.orientation[d] * b.orientation[d])
            .sum::<f64>()
            < 0.0
        {
            -1.0
        } else {
            1.0
        };
        for d in 0..4 {
            let e = (r.orientation[d] - sign * b.orientation[d]).abs();
            assert!(e <= 6e-9, "orientation of body {}: {r:?} vs {b:?}", r.id);
        }
    }

    // The report.
    let summary = talus_report::report(&dir).unwrap();
    let d = &summary.deposit;
    eprintln!(
        "test-slope-small: L = {:.2} cm, R = {:.2} cm, W = {:.2} cm, H = {:.2} cm, X_CM = {:.2} \
         cm, phi_CM = {:.2} deg, phi_ap = {:.2} deg, {} kept, {} excluded; shares {:?} %; \
         balance error {:?}",
        d.l_cm,
        d.r_cm,
        d.w_cm,
        d.h_cm,
        d.x_cm_cm,
        d.phi_cm_deg,
        d.phi_ap_deg,
        d.bricks_kept,
        d.bricks_excluded,
        summary.dissipation_percent,
        summary.balance_error_fraction
    );
    for f in [
        "deposit.json",
        "report.md",
        "report.html",
        "fig5-side-00000.png",
        "fig5-plan-00800.png",
        "fig6a-plan.png",
        "fig6a-side.png",
        "fig6b-front.png",
        "fig8-energy.png",
        "fig9-slices.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.matches("data:image/png;base64,").count() >= 13);
    assert!(html.contains("no box and no pour"), "assumptions included");

    // The deposit's extents from final.json, posed with talus-geometry: the same numbers to the
    // frames' printing precision (1 um, i.e. 1e-4 cm).
    let centres: Vec<[f64; 3]> = free.iter().map(|b| b.position).collect();
    let kept = talus_report::deposit::select(&centres, &summary.criterion);
    assert_eq!(kept.iter().filter(|&&k| k).count(), d.bricks_kept);
    let (mut lo, mut hi, mut h) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0.0f64);
    for (b, _) in free.iter().zip(&kept).filter(|(_, &k)| k) {
        let shape = snap.shapes[b.shape as usize].shape().unwrap();
        let q = b.orientation;
        let rot = Rotation::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
        let p = Vector::from(b.position);
        let mut top = f64::NEG_INFINITY;
        for v in shape.vertices() {
            let w = rot * v + p;
            for k in 0..3 {
                lo[k] = lo[k].min(w[k] - shape.radius());
                hi[k] = hi[k].max(w[k] + shape.radius());
            }
            top = top.max(w[1] + shape.radius());
        }
        h = h.max(top - (-b.position[0]).max(0.0));
    }
    let tol = 2e-4;
    assert!(
        (d.r_cm - 100.0 * hi[0]).abs() < tol,
        "R {} vs {}",
        d.r_cm,
        100.0 * hi[0]
    );
    assert!((d.l_cm - 100.0 * (hi[0] - lo[0])).abs() < tol, "L");
    assert!((d.w_cm - 100.0 * (hi[2] - lo[2])).abs() < tol, "W");
    assert!(
        (d.h_cm - 100.0 * h).abs() < tol,
        "H {} vs {}",
        d.h_cm,
        100.0 * h
    );

    // The potential energy of energy.csv is M g Y_cm of the frames, first and last.
    let energy = talus_report::energy::EnergyTable::parse(
        &std::fs::read_to_string(dir.join("energy.csv")).unwrap(),
        "energy.csv",
    )
    .unwrap();
    let shapes = talus_obs_frames::read_shapes(&dir).unwrap();
    let pe = |rows: &[talus_obs_frames::FrameRow]| -> f64 {
        rows.iter()
            .map(|r| {
                shapes
                    .mass_of(r.id)
                    .expect("every body of a frame has a mass")
                    * 9.81
                    * r.position[1]
            })
            .sum()
    };
    let n = energy.len() - 1;
    assert!((energy.time[n] - 0.8).abs() < 1e-9);
    for (got, want) in [
        (pe(&first), energy.potential[0]),
        (pe(&last), energy.potential[n]),
    ] {
        assert!((got - want).abs() < 1e-5 * want.abs(), "{got} vs {want} J");
    }

    // The slices hold what the ledger holds, kind by kind (no support is removed in this run).
    let slices = talus_obs_slices::read(&dir).unwrap();
    let totals = talus_obs_slices::totals(&slices);
    for k in 0..4 {
        let ledger = energy.dissipated[k][n];
        assert!(ledger > 0.0, "kind {k} dissipated nothing");
        assert!(
            (totals[k] - ledger).abs() <= 1e-6 * ledger,
            "{}: slices {} J, ledger {ledger} J",
            talus_obs_slices::KINDS[k],
            totals[k]
        );
    }

    // The front of front.csv is the criterion applied to the frames' brick centres.
    let front = talus_obs_front::read(&dir).unwrap();
    for f in &frames {
        let xs: Vec<f64> = talus_obs_frames::read_frame(&f.path)
            .unwrap()
            .iter()
            .map(|r| r.position[0])
            .collect();
        let want = talus_obs_front::front_position(&xs, 0.05, 5).unwrap();
        let row = front
            .iter()
            .find(|s| (s.time - f.time).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no front row at t = {}", f.time));
        assert!(
            (row.x - want).abs() < 2e-6,
            "t = {}: {} vs {want}",
            f.time,
            row.x
        );
    }

    // What the run must show physically: the mass reached the board and stopped there as one
    // deposit; the budget closed; every kind of dissipation took part.
    assert!(
        d.r_cm > 5.0,
        "the front never got 5 cm past the hinge: R = {} cm",
        d.r_cm
    );
    assert!(d.bricks_kept >= 100, "{} bricks kept", d.bricks_kept);
    assert!(
        energy.motion_end(0.01).is_some(),
        "the kinetic energy never fell below 1 % of its peak"
    );
    assert!(summary.balance_error_fraction.unwrap() < 1e-3);
    let shares = summary.dissipation_percent.unwrap();
    assert!((shares.iter().sum::<f64>() - 100.0).abs() < 1e-9);
    let _ = std::fs::remove_dir_all(&dir);
}
