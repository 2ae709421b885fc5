//! Bad scenario files are refused with one line naming the file, the line and what was expected,
//! and exit code 2; impossible values are refused with the reason. No panic.

mod common;

use common::talus;

/// Writes an edited copy of `scenarios/<name>` into a temporary file.
fn broken(name: &str, from: &str, to: &str, tag: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::scenario_path(name)).unwrap();
    assert!(text.contains(from), "`{from}` not in {name}");
    let dir = std::env::temp_dir().join(format!("talus-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}.ron"));
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

fn line_of(path: &std::path::Path, needle: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn syntax_error_gives_one_line_with_its_line_number_and_exit_code_2() {
    let path = broken("heap-50.ron", "duration: 0.4,", "duration: 0.4", "syntax");
    let (code, err) = talus(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // The parser stops at the next field, on the line after `duration`.
    let line = line_of(&path, "duration: 0.4") + 1;
    assert!(err.contains(&format!("syntax.ron:{line}:")), "{err}");
    assert!(err.to_lowercase().contains("expected"), "{err}");
}

#[test]
fn unknown_law_lists_the_known_ones() {
    let path = broken(
        "heap-50.ron",
        "law: \"bilinear\", params: (kn: 1e5, en2: 0.13",
        "law: \"bilinar\", params: (kn: 1e5, en2: 0.13",
        "law",
    );
    let (code, err) = talus(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown contact law `bilinar`") && err.contains("bilinear"),
        "{err}"
    );
    let line = line_of(&path, "bilinar");
    assert!(err.contains(&format!("law.ron:{line}:")), "{err}");
}

#[test]
fn impossible_values_are_refused_with_the_reason() {
    for (from, to, tag, expect) in [
        (
            "kn: 1e5, en2: 0.13",
            "kn: -1e5, en2: 0.13",
            "kn",
            "`kn` = -100000 is outside its domain (0, +inf)",
        ),
        (
            "en2: 0.13",
            "en2: 1.3",
            "en2",
            "`en2` = 1.3 is outside its domain (0, 1]",
        ),
        (
            "en2: 0.13",
            "en2: 0.0",
            "en2zero",
            "`en2` = 0 is outside its domain (0, 1]",
        ),
        (
            "mu: 0.86)",
            "mu: 0.86, muu: 1.0)",
            "unknown",
            "unknown parameter `muu`",
        ),
        ("dt: 1e-5", "dt: 1e-3", "dt", "above the critical step"),
        (
            "dt: 1e-5,",
            "dt: 1e-5, watchdog: (overlap_fraction: 1.0),",
            "overlap",
            "watchdog.overlap_fraction: must be below 1",
        ),
        (
            "density: 1700.0",
            "density: -1700.0",
            "density",
            "density must be > 0",
        ),
        (
            "shape: \"brick\", material: \"clay\", origin",
            "shape: \"bric\", material: \"clay\", origin",
            "shape",
            "unknown shape `bric`",
        ),
    ] {
        let path = broken("heap-50.ron", from, to, tag);
        let (code, err) = talus(&["check", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{tag}: {err}");
        assert!(err.contains(expect), "{tag}: {err}");
        assert!(err.contains(&format!("{tag}.ron:")), "{tag}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{tag}: {err}");
    }
}

#[test]
fn a_good_scenario_checks_ok() {
    let (code, err) = talus(&[
        "check",
        common::scenario_path("heap-50.ron").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn no_panic_on_garbage() {
    for (k, text) in ["", "Scenario(", "(((", "Scenario(name: 3)", "\u{0}\u{1}"]
        .iter()
        .enumerate()
    {
        let dir = std::env::temp_dir().join(format!("talus-garbage-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(format!("g{k}.ron"));
        std::fs::write(&p, text).unwrap();
        let (code, err) = talus(&["check", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{text:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// A composed model: an unknown part and an unknown parameter are refused on one line that
/// names the file and the line of the model or of the parameter.
#[test]
fn composed_model_errors_name_their_line() {
    let name = "sphere-rolling-resistance.ron";
    for (from, to, tag, expect, needle) in [
        (
            "rolling: \"constant-torque\"",
            "rolling: \"constant-torq\"",
            "part",
            "unknown rolling part `constant-torq`; known rolling parts: constant-torque, elastic-plastic",
            "model:",
        ),
        (
            "mu_r: 0.1)",
            "mu_r: 0.1, mu_rr: 1.0)",
            "param",
            "unknown parameter `mu_rr`",
            "mu_rr",
        ),
        (
            "mu_r: 0.1)",
            "mu_r: 0.1, twisting: (mu_t: 1.0))",
            "slot",
            "unknown parameter `twisting.mu_t`",
            "mu_t",
        ),
    ] {
        let path = broken(name, from, to, tag);
        let (code, err) = talus(&["check", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{tag}: {err}");
        assert!(err.contains(expect), "{tag}: {err}");
        let line = line_of(&path, needle);
        assert!(err.contains(&format!("{tag}.ron:{line}:")), "{tag}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{tag}: {err}");
    }
}
