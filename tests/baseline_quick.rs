//! The baseline pipeline end to end on a reduced copy of the quick scenario (one layer of 135
//! bricks, short pour and run): `talus run` prepares the packing in the closed box, releases it
//! by removing the gate, measures, and writes the report; the files are there and complete, and
//! the energy budget closes.

mod common;
use std::process::Command;

#[test]
fn quick_baseline_prepares_releases_measures_and_reports() {
    let text = std::fs::read_to_string(common::scenario_path("manzella-2009-quick.ron")).unwrap();
    let mut reduced = text.clone();
    for (from, to) in [
        ("limit: 630", "limit: 135"),
        ("duration: 1.5,", "duration: 0.35,"),
        ("        duration: 0.6,", "        duration: 0.15,"),
        (
            "(name: \"vtk\", params: (interval: 0.1))",
            "(name: \"vtk\", params: (interval: 0.2))",
        ),
    ] {
        assert!(reduced.contains(from), "`{from}` not in the quick scenario");
        reduced = reduced.replacen(from, to, 1);
    }
    let dir = std::env::temp_dir().join(format!("talus-baseline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("reduced.ron");
    std::fs::write(&scenario, reduced).unwrap();
    let out = dir.join("run");
    let status = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    for f in [
        "prepared.json",
        "final.json",
        "checkpoint.json",
        "summary.json",
        "energy.csv",
        "slices.csv",
        "front.csv",
        "deposit.json",
        "report.md",
        "report.html",
        "bodies.pvd",
        "assumptions.md",
        "frames/index.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(
        std::fs::read_dir(out.join("vtk")).unwrap().count() >= 2,
        "VTK files"
    );
    let pngs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "png")
        })
        .count();
    assert!(pngs >= 4, "only {pngs} figures");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["bricks"], 135);
    let err = summary["energy_balance_error"].as_f64().unwrap();
    assert!(err < 1e-3, "energy balance error {err}");
    // The gate was removed: the one-brick layer slid down the 45 deg slope as a block does on
    // the brick-support friction (mu = 0.46): its centre of mass moved along X by
    // 0.5 g (sin - mu cos) t^2 cos 45, to 10 % (side walls and brick-brick contacts aside).
    let deposit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("deposit.json")).unwrap()).unwrap();
    let x = |k: &str| deposit[k][0].as_f64().unwrap();
    let dx = x("centre_of_mass_final_m") - x("centre_of_mass_initial_m");
    let t = deposit["last_frame_s"].as_f64().unwrap() - deposit["first_frame_s"].as_f64().unwrap();
    let s45 = std::f64::consts::FRAC_1_SQRT_2;
    let along = |a: f64| 0.5 * a * t * t * s45;
    let (block, frictionless) = (along(9.81 * (s45 - 0.46 * s45)), along(9.81 * s45));
    println!("centre of mass: {dx:.4} m along X in {t} s (block {block:.4}, frictionless {frictionless:.4})");
    assert!(
        (dx / block - 1.0).abs() < 0.1,
        "centre of mass moved {dx} m along X in {t} s: sliding block {block} m, frictionless {frictionless} m"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Table 2") || report.contains("table 2"),
        "report without Table 2"
    );
}
