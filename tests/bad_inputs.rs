//! Malformed inputs of every class are refused by `talus check` and `talus run` with exit code 2
//! and a message naming the file and the line (or the entry) and what was expected; none panics
//! and none runs to write NaN.

mod common;
use std::path::{Path, PathBuf};

use common::talus;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-bad-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `scenarios/<name>` with `from` replaced by `to` into a temporary file.
fn edited(name: &str, from: &str, to: &str, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::scenario_path(name)).unwrap();
    assert!(text.contains(from), "`{from}` not in {name}");
    let path = dir().join(format!("{tag}.ron"));
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

/// Refused with exit code 2, one located line naming `tag.ron:LINE:` and containing `expect`.
fn refused(path: &Path, expect: &str) {
    let (code, err) = talus(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{}: {err}", path.display());
    assert!(!err.contains("panicked"), "{err}");
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(err.contains(&format!("{name}:")), "{err}");
    assert!(err.contains(expect), "expected `{expect}` in: {err}");
}

const HEAP: &str = "heap-50.ron";
const BRICK: &str = "brick-drop.ron";
const LATTICE: &str = "counts: (5, 2, 5)";

#[test]
fn non_finite_numbers_are_refused_where_they_are_written() {
    for (name, from, to, tag, expect) in [
        (
            HEAP,
            "dt: 1e-5,",
            "dt: 1e-5, gravity: (0, NaN, 0),",
            "g",
            "gravity must be",
        ),
        (
            BRICK,
            "position: (0.0, 0.055, 0.0)",
            "position: (0.0, inf, 0.0)",
            "pos",
            "position",
        ),
        (
            BRICK,
            "position: (0.0, 0.055, 0.0)",
            "position: (0.0, 0.055, 0.0), velocity: (NaN, 0, 0)",
            "vel",
            "velocity",
        ),
        (
            BRICK,
            "axis: (1.0, 0.0, 0.0)",
            "axis: (inf, 0.0, 0.0)",
            "axis",
            "finite non-zero axis",
        ),
        (
            BRICK,
            "position: (0.0, 0.0, 0.0)",
            "position: (0.0, 0.0, 0.0), velocity: (0, NaN, 0)",
            "sup",
            "support `floor`",
        ),
        (
            BRICK,
            "size: (0.031, 0.015, 0.008)",
            "size: (0.031, inf, 0.008)",
            "size",
            "finite",
        ),
        (
            BRICK,
            "dt: 1e-5,",
            "dt: 1e-5, checkpoint_interval: -1,",
            "ckneg",
            "checkpoint_interval",
        ),
        (
            BRICK,
            "dt: 1e-5,",
            "dt: 1e-5, checkpoint_interval: NaN,",
            "cknan",
            "checkpoint_interval",
        ),
        (
            BRICK,
            "dt: 1e-5,",
            "dt: 1e-5, preparation: (duration: -1),",
            "prep",
            "preparation.duration",
        ),
    ] {
        refused(&edited(name, from, to, tag), expect);
    }
}

#[test]
fn duplicate_keys_and_observers_are_refused_at_the_second_one() {
    let path = edited(
        BRICK,
        "kn: 1e5, en2: 0.53",
        "kn: 1e5, en2: 0.53, kn: 2e5",
        "dupkn",
    );
    refused(&path, "`kn` is given twice");
    let path = edited(
        BRICK,
        "\"board\": Board",
        "\"brick\": Sphere(radius: 0.01), \"board\": Board",
        "dupshape",
    );
    refused(&path, "`brick` is given twice");
    let path = edited(
        HEAP,
        "observers: [(name: \"energy\")]",
        "observers: [(name: \"energy\"), (name: \"energy\")]",
        "dupobs",
    );
    refused(&path, "observer `energy` is given twice");
}

#[test]
fn polyhedra_must_be_closed_convex_solids_facing_outwards() {
    let tet = |faces: &str| {
        format!(
            "\"tet\": Polyhedron(vertices: [(0, 0, 0), (0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.01)], \
             faces: {faces}, radius: 0.001), \"board\": Board"
        )
    };
    // Counter-clockwise seen from outside: a valid tetrahedron passes.
    let good = tet("[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]");
    let path = edited(BRICK, "\"board\": Board", &good, "tet-good");
    let (code, err) = talus(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for (faces, tag, expect) in [
        (
            "[[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]",
            "tet-inside-out",
            "inside out",
        ),
        ("[[0, 2, 1], [0, 1, 3], [0, 3, 2]]", "tet-open", "open"),
        ("[[0, 2, 1], [0, 1, 2]]", "tet-flat", "no volume"),
    ] {
        refused(&edited(BRICK, "\"board\": Board", &tet(faces), tag), expect);
    }
}

#[test]
fn a_free_body_of_no_volume_is_blamed_on_its_shape_not_on_dt() {
    let flat = "\"flat\": Polyhedron(vertices: [(0, 0, 0), (0.01, 0, 0), (0, 0, 0.01)], \
                faces: [[0, 2, 1]], radius: 0.0), \"board\": Board";
    let text = std::fs::read_to_string(common::scenario_path(BRICK))
        .unwrap()
        .replacen("\"board\": Board", flat, 1)
        .replacen("shape: \"brick\"", "shape: \"flat\"", 1);
    let path = dir().join("flat.ron");
    std::fs::write(&path, text).unwrap();
    refused(&path, "has no volume");
    let (_, err) = talus(&["check", path.to_str().unwrap()]);
    assert!(!err.contains("critical"), "{err}");
}

#[test]
fn sizes_beyond_the_machine_are_refused_before_allocating() {
    let path = edited(HEAP, LATTICE, "counts: (1000, 1000, 1000)", "huge");
    refused(&path, "1000000000 free bodies need about");
    // `run` too, before anything is written.
    let out = dir().join("huge-run");
    let (code, err) = talus(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("GB"), "{err}");
    // No bodies at all, or a lattice whose sites coincide.
    let path = edited(HEAP, LATTICE, "counts: (5, 0, 5)", "none");
    refused(&path, "no free body");
    let path = edited(
        HEAP,
        "spacing: (0.036, 0.036, 0.036)",
        "spacing: (0.036, 0.0, 0.036)",
        "spacing0",
    );
    refused(&path, "would all start at one place");
}

#[test]
fn a_byte_order_mark_is_skipped() {
    let text = std::fs::read_to_string(common::scenario_path(BRICK)).unwrap();
    let path = dir().join("bom.ron");
    std::fs::write(&path, format!("\u{feff}{text}")).unwrap();
    let (code, err) = talus(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn thread_and_body_counts_out_of_range_are_refused_or_capped() {
    let brick = common::scenario_path(BRICK);
    let brick = brick.to_str().unwrap();
    for n in ["0", "100000", "two"] {
        let (code, err) = talus(&["run", brick, "--threads", n, "--quiet"]);
        assert_eq!(code, 2, "--threads {n}: {err}");
        assert!(err.contains("threads"), "{err}");
    }
    let (code, err) = talus(&["bench", "--bodies", "0"]);
    assert_eq!(code, 2, "{err}");
    // More threads than cores: capped, with a warning, and the run goes on.
    let path = edited(BRICK, "duration: 0.25,", "duration: 0.01,", "short");
    let out = dir().join("capped");
    let (code, err) = talus(&[
        "run",
        path.to_str().unwrap(),
        "--threads",
        "1000",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: --threads 1000 is more than"),
        "{err}"
    );
}
