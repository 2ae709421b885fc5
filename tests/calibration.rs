//! Calibration of contact parameters from single impacts (docs/calibration.md): the shipped
//! synthetic impacts of scenarios/calibration/, made with Table 1's values and 0.2 mm of tracking
//! noise, give those values back; bad impact files are refused with one line naming the file and
//! the line; the result pastes into a scenario's `contacts`.

mod common;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn talus(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .output()
        .expect("talus runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/calibration")
        .join(name)
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-calibration-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Table 1 of the paper: (en2, mu, kt/kn) of the brick-support and brick-brick contacts.
const BRICK_SUPPORT: (f64, f64, f64) = (0.53, 0.46, 0.42);
const BRICK_BRICK: (f64, f64, f64) = (0.13, 0.86, 0.27);

fn check_recovery(pair: &Value, truth: (f64, f64, f64)) {
    let opt = &pair["optimum"];
    let got = |k: &str| opt[k].as_f64().unwrap();
    let m = &pair["materials"];
    let (en2, mu, kt) = (got("en2"), got("mu"), got("kt_over_kn"));
    eprintln!(
        "{m}: en2 {en2:.4}, mu {mu:.4}, kt/kn {kt:.4}, kn {:.3e}",
        got("kn")
    );
    assert!(
        (en2 - truth.0).abs() <= 0.03,
        "{m}: en2 = {en2}, made with {}",
        truth.0
    );
    assert!(
        (mu - truth.1).abs() <= 0.03,
        "{m}: mu = {mu}, made with {}",
        truth.1
    );
    assert!(
        (kt - truth.2).abs() <= 0.05,
        "{m}: kt/kn = {kt}, made with {}",
        truth.2
    );
    // The residual is that of the tracking noise, amplified by the impact: 0.2 mm per
    // coordinate is 0.35 mm in 3D; above 1 mm the optimum would be a wrong one.
    let rms = pair["rms_mm"].as_f64().unwrap();
    assert!(rms > 0.3 && rms < 1.0, "{m}: residual {rms} mm");
    // The data constrain en2, mu and kt/kn sharply: each profile rises far above the noise.
    for p in pair["profiles"].as_array().unwrap() {
        let name = p["param"].as_str().unwrap();
        if name != "kn" {
            assert_eq!(p["flat"], Value::Bool(false), "{m}: {name} flat");
            assert!(p["rise"].as_f64().unwrap() > 1.0, "{m}: {name}");
        }
    }
    assert!(pair["stratified"]["rms_mm"].as_array().unwrap().len() >= 3);
}

/// The CI check: all six shipped impacts, both pairs, with the default search and fewer profile
/// points and map cells than the defaults (about 45 s of CPU in release mode).
#[test]
fn shipped_impacts_give_table_1_back() {
    let out = temp_dir("recovery");
    let files: Vec<String> = [
        "support-1",
        "support-2",
        "support-3",
        "support-4",
        "brick-1",
        "brick-2",
    ]
    .iter()
    .map(|n| shipped(&format!("{n}.ron")).display().to_string())
    .collect();
    let mut args: Vec<&str> = vec!["calibrate"];
    args.extend(files.iter().map(String::as_str));
    let out_s = out.display().to_string();
    args.extend([
        "--out",
        &out_s,
        "--profile-points",
        "5",
        "--map-points",
        "3",
        "--quiet",
    ]);
    let t0 = std::time::Instant::now();
    let (code, stdout, stderr) = talus(&args);
    assert_eq!(code, 0, "{stderr}");
    eprintln!(
        "{stdout}calibration of the six impacts: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
            .unwrap();
    let pairs = report["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 2);
    for pair in pairs {
        let truth = if pair["materials"][1] == "forex" {
            BRICK_SUPPORT
        } else {
            BRICK_BRICK
        };
        check_recovery(pair, truth);
        for f in pair["map_files"].as_array().unwrap() {
            let png = std::fs::read(out.join(f.as_str().unwrap())).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        }
    }
    // The printed entries paste into a scenario's `contacts` and build.
    let contacts = std::fs::read_to_string(out.join("contacts.ron")).unwrap();
    let entries: Vec<&str> = contacts.lines().filter(|l| l.starts_with('(')).collect();
    assert_eq!(entries.len(), 2);
    pastes_and_builds(&entries);
}

/// heap-50 with its `contacts` replaced by `entries` parses and builds.
fn pastes_and_builds(entries: &[&str]) {
    let text = std::fs::read_to_string(common::scenario_path("heap-50.ron")).unwrap();
    let start = text.find("    contacts: [\n").unwrap() + "    contacts: [\n".len();
    let end = start + text[start..].find("    ],\n").unwrap();
    let pasted = format!(
        "{}{}\n{}",
        &text[..start],
        entries
            .iter()
            .map(|e| format!("        {e}"))
            .collect::<Vec<_>>()
            .join("\n"),
        &text[end..]
    );
    talus_plugins::link();
    let loaded = talus_scenario::parse(&pasted, Path::new("pasted.ron")).expect("parses");
    loaded.build().expect("builds");
}

/// Copies support-1 (RON and CSV) into a temporary folder with edits: `ron` and `csv` map the
/// original texts to the edited ones.
fn edited(
    tag: &str,
    ron: impl Fn(&str) -> String,
    csv: impl Fn(&str) -> String,
) -> (PathBuf, PathBuf) {
    let d = temp_dir(tag);
    let r = std::fs::read_to_string(shipped("support-1.ron")).unwrap();
    let c = std::fs::read_to_string(shipped("support-1.csv")).unwrap();
    let (rp, cp) = (d.join("support-1.ron"), d.join("support-1.csv"));
    std::fs::write(&rp, ron(&r)).unwrap();
    std::fs::write(&cp, csv(&c)).unwrap();
    (rp, cp)
}

/// `talus calibrate` on one edited impact: exit code 2 and one line that names the file and
/// line and says `what`.
fn refused(ron_path: &Path, file: &Path, line: usize, what: &str) {
    let (code, _, err) = talus(&["calibrate", ron_path.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let at = format!("{}:{line}: ", file.display());
    assert!(err.contains(&at), "expected `{at}` in: {err}");
    assert!(err.contains(what), "expected `{what}` in: {err}");
}

fn line_count(text: &str) -> usize {
    text.lines().count()
}

/// 1-based line of the first data row whose time is at least `t` (s).
fn first_row_at(csv: &str, t: f64) -> usize {
    talus_csv::records(csv, "trajectory", Some(b'#'))
        .unwrap()
        .iter()
        .find(|(_, r)| {
            r.get(0)
                .and_then(|x| x.parse::<f64>().ok())
                .is_some_and(|x| x >= t - 1e-9)
        })
        .unwrap()
        .0 as usize
}

#[test]
fn truncated_file_is_refused_at_its_last_line() {
    // Cut in the middle of a row, as an interrupted copy leaves it.
    let (r, c) = edited("truncated", str::to_string, |c| {
        let keep = c.len() / 2;
        let cut = c[..keep].rfind(',').unwrap();
        c[..cut].to_string()
    });
    let n = line_count(&std::fs::read_to_string(&c).unwrap());
    refused(&r, &c, n, "truncated");
    // Cut at a row's end, half a window after the contact: the window cannot be filled.
    let (r, c) = edited("short", str::to_string, |c| {
        let n = first_row_at(c, 0.06);
        c.lines().take(n - 1).collect::<Vec<_>>().join("\n") + "\n"
    });
    let n = line_count(&std::fs::read_to_string(&c).unwrap());
    refused(&r, &c, n, "the data end at");
}

#[test]
fn point_id_that_is_not_a_vertex_is_refused() {
    let (r, c) = edited("id", str::to_string, |c| c.replacen(",3,", ",9,", 1));
    let text = std::fs::read_to_string(&c).unwrap();
    let line = text.lines().position(|l| l.contains(",9,")).unwrap() + 1;
    refused(
        &r,
        &c,
        line,
        "point id 9 is not one of the tracked vertices",
    );
    let (r, _) = edited(
        "vertex",
        |r| r.replace("vertex: 5)", "vertex: 11)"),
        str::to_string,
    );
    let text = std::fs::read_to_string(&r).unwrap();
    let line = text.lines().position(|l| l.contains("vertex: 11")).unwrap() + 1;
    refused(&r, &r, line, "vertex 11 is not a vertex of the shape");
}

#[test]
fn frame_rate_that_does_not_match_the_times_is_refused() {
    // 1200 frames/s declared for a 1000 frames/s film: the second frame is off the grid.
    let (r, c) = edited(
        "fps",
        |r| r.replace("frame_rate: 1000.0", "frame_rate: 1200.0"),
        str::to_string,
    );
    let line = first_row_at(&std::fs::read_to_string(&c).unwrap(), 0.001);
    refused(&r, &c, line, "does not match the times");
    // 2000 frames/s declared: every time is on the grid, but no two frames are consecutive.
    let (r, _) = edited(
        "fps2",
        |r| r.replace("frame_rate: 1000.0", "frame_rate: 2000.0"),
        str::to_string,
    );
    let line = std::fs::read_to_string(&r)
        .unwrap()
        .lines()
        .position(|l| l.contains("frame_rate"))
        .unwrap()
        + 1;
    refused(&r, &r, line, "does not match the times");
}

#[test]
fn impact_without_a_frame_before_contact_is_refused() {
    // The film starts after the brick has touched the board (contact near 0.0385 s).
    let (r, c) = edited("late", str::to_string, |c| {
        let from = first_row_at(c, 0.039);
        let head: Vec<&str> = c.lines().take_while(|l| !l.starts_with("0.")).collect();
        let rows: Vec<&str> = c.lines().skip(from - 1).collect();
        head.join("\n") + "\n" + &rows.join("\n") + "\n"
    });
    let first = first_row_at(&std::fs::read_to_string(&c).unwrap(), 0.0);
    refused(&r, &c, first, "no frame before contact");
}

/// `talus synth-impact` makes the shipped files again from their specifications: the same rows,
/// times and ids exactly, positions within 1 um (round-off of a changed summation order in the
/// engine may move the last digits; a change of the physics moves them by far more).
#[test]
fn synthetic_impacts_are_reproducible() {
    let out = temp_dir("synth");
    for name in ["support-1", "brick-1"] {
        let spec = shipped(&format!("specs/{name}.ron"));
        let stem = out.join(name);
        let (code, _, err) = talus(&[
            "synth-impact",
            spec.to_str().unwrap(),
            "--out",
            stem.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let made = std::fs::read_to_string(stem.with_extension("csv")).unwrap();
        let kept = std::fs::read_to_string(shipped(&format!("{name}.csv"))).unwrap();
        let rows = |t: &str| -> Vec<Vec<String>> {
            talus_csv::records(t, name, Some(b'#'))
                .unwrap()
                .into_iter()
                .map(|(_, r)| r.iter().map(str::to_string).collect())
                .collect()
        };
        let (made, kept) = (rows(&made), rows(&kept));
        assert_eq!(made.len(), kept.len(), "{name}");
        for (m, k) in made.iter().zip(&kept).skip(1) {
            assert_eq!(m[..2], k[..2], "{name}: time and id");
            for c in 2..5 {
                let (a, b): (f64, f64) = (m[c].parse().unwrap(), k[c].parse().unwrap());
                assert!((a - b).abs() < 1e-6, "{name}: {m:?} against {k:?}");
            }
        }
    }
}

/// The time shift is a nuisance the search may use, not a bias: on noise-free data made with
/// the true law it stays at zero and the error vanishes with or without it.
#[test]
fn time_shift_finds_zero_on_exact_data() {
    use talus_calibration::fit::{case_error, prepare, DEFAULT_WINDOW};
    use talus_calibration::model::LawChoice;
    use talus_calibration::synth::{synthesise, SynthOverrides};
    talus_plugins::link();
    let out = temp_dir("shift").join("exact");
    let o = SynthOverrides {
        noise: Some(0.0),
        ..SynthOverrides::default()
    };
    let w = synthesise(&shipped("specs/support-1.ron"), &out, &o).unwrap();
    let impact = talus_calibration::format::load_impact(&w.ron).unwrap();
    let case = prepare(impact, DEFAULT_WINDOW).unwrap();
    let law = LawChoice {
        name: "bilinear".into(),
        params: [
            ("kn", 1e5),
            ("en2", 0.53),
            ("kt_over_kn", 0.42),
            ("mu", 0.46),
        ]
        .map(|(k, v)| (k.to_string(), v))
        .into(),
    };
    let (e0, d0) = case_error(&case, &law, 0.0).unwrap();
    let (e1, d1) = case_error(&case, &law, 0.002).unwrap();
    let rms = |e: f64| (e / case.observations as f64).sqrt();
    // 1e-7 m: the CSV's last digit.
    assert!(rms(e0) < 2e-7 && rms(e1) <= rms(e0) + 1e-12, "{e0} {e1}");
    assert_eq!(d0, 0.0);
    assert!(d1.abs() < 2e-6, "shift {d1} s");
    // A wrong law is not rescued by the shift.
    let mut wrong = law.clone();
    wrong.params.insert("en2".into(), 0.4);
    let (e2, _) = case_error(&case, &wrong, 0.002).unwrap();
    assert!(rms(e2) > 1e-3, "{}", rms(e2));
}

/// A composition no code was written for is calibrated from what its parts declare: a bilinear
/// normal part with Mindlin's tangential part (`bilinear+mindlin`) fits kn, en2 and mu (the
/// parts' search ranges) and holds Young's modulus, Poisson's ratio and the caps at the
/// example values; on a noise-free impact made with that composition it finds the values back.
#[test]
fn a_composition_is_calibrated_from_its_parts_declarations() {
    let out = temp_dir("composition");
    let spec = std::fs::read_to_string(shipped("specs/support-1.ron")).unwrap();
    let law = r#"law: "bilinear+mindlin",
    params: (kn: 1e5, en2: 0.53, mu: 0.46, young: 1e9, poisson: 0.3, radius_max: 1e-3, h_max: 5e-4),"#;
    let edited = spec
        .replacen(
            r#"law: "bilinear",
    params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46),"#,
            law,
            1,
        )
        .replacen("noise: 0.0002,", "noise: 0.0,", 1);
    assert!(edited.contains("bilinear+mindlin") && edited.contains("noise: 0.0,"));
    let spec_path = out.join("spec.ron");
    std::fs::write(&spec_path, edited).unwrap();
    let stem = out.join("impact");
    let (code, _, err) = talus(&[
        "synth-impact",
        spec_path.to_str().unwrap(),
        "--out",
        stem.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let result = out.join("fit");
    let (code, _, err) = talus(&[
        "calibrate",
        stem.with_extension("ron").to_str().unwrap(),
        "--law",
        "bilinear+mindlin",
        "--out",
        result.to_str().unwrap(),
        "--profile-points",
        "0",
        "--map-points",
        "0",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(result.join("calibration.json")).unwrap())
            .unwrap();
    let pair = &report["pairs"][0];
    let free: Vec<&str> = (pair["space"]["free"].as_array().unwrap().iter())
        .map(|a| a["name"].as_str().unwrap())
        .collect();
    assert_eq!(free, ["kn", "en2", "mu"], "the parts' search ranges");
    assert_eq!(pair["space"]["fixed"]["young"], 1e9, "held at the example");
    let got = |k: &str| pair["optimum"][k].as_f64().unwrap();
    eprintln!(
        "bilinear+mindlin: kn {:.4e}, en2 {:.4}, mu {:.4}, residual {} mm",
        got("kn"),
        got("en2"),
        got("mu"),
        pair["rms_mm"]
    );
    // Noise-free data: what is left is the search's convergence, a tenth of the tolerances of
    // the recovery of Table 1 from noisy data (0.03); kn to 2 % (a decade is 1e4 .. 1e5 N/m).
    assert!((got("en2") - 0.53).abs() <= 0.003, "en2 {}", got("en2"));
    assert!((got("mu") - 0.46).abs() <= 0.003, "mu {}", got("mu"));
    assert!((got("kn") / 1e5 - 1.0).abs() <= 0.02, "kn {}", got("kn"));
    // Against the 0.35 mm of the noisy impacts' residual.
    assert!(
        pair["rms_mm"].as_f64().unwrap() < 0.05,
        "a residual of noise-free data"
    );
    // The entry it writes pastes into a scenario and builds.
    let contacts = std::fs::read_to_string(result.join("contacts.ron")).unwrap();
    let entries: Vec<&str> = contacts.lines().filter(|l| l.starts_with('(')).collect();
    assert!(
        entries[0].contains(r#"law: "bilinear+mindlin""#),
        "{contacts}"
    );
    // heap-50 needs a clay-clay law too: the same one.
    let clay = entries[0].replace(r#""forex""#, r#""clay""#);
    pastes_and_builds(&[entries[0], &clay]);
}
