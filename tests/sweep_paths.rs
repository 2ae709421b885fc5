//! Sweep variants that set any field of the base by path: each generated scenario is the base
//! byte for byte but for the values set (and its name), and a variant pours its own packing
//! exactly when an edit changes what the pour reads.

mod common;
use std::collections::BTreeMap;
use talus::sweep::{plan, RunSpec, SweepFile, Variant};

fn variant(name: &str, set: &[(&str, &str)], same_packing: bool) -> Variant {
    Variant {
        name: name.into(),
        set: set
            .iter()
            .map(|(p, v)| (p.to_string(), v.to_string()))
            .collect::<BTreeMap<_, _>>(),
        same_packing,
        ..Default::default()
    }
}

fn planned(variants: Vec<Variant>) -> (String, Vec<RunSpec>) {
    let base = std::fs::read_to_string(common::scenario_path("sweeps/base-quick-100.ron")).unwrap();
    let sweep = SweepFile {
        name: "paths".into(),
        base: "base-quick-100.ron".into(),
        seeds: vec![],
        variants,
    };
    let runs = plan(&sweep, &base).expect("plans");
    (base, runs)
}

/// The generated text without its first line (the generator's comment) and with the base's
/// name restored.
fn body(run: &RunSpec) -> String {
    let text = run.text.split_once('\n').unwrap().1;
    text.replace(
        &format!("\"sweep-base-100-{}\"", run.name),
        "\"sweep-base-100\"",
    )
}

#[test]
fn a_variant_sets_values_by_path_and_leaves_the_rest_byte_for_byte() {
    let (base, runs) = planned(vec![
        variant("dt", &[("dt", "2e-5")], false),
        variant("dt-same", &[("dt", "2e-5")], true),
        variant("gate", &[("supports[name=gate].removed_at", "0.02")], false),
        variant(
            "trap",
            &[("supports[name=gate].velocity", "(0.35, 0.35, 0.0)")],
            false,
        ),
        variant(
            "share",
            &[("contacts[materials=forex,brick].share_stiffness", "true")],
            false,
        ),
        variant("radius", &[("shapes.board.radius", "0.005")], false),
        variant(
            "prep-g",
            &[
                ("preparation.gravity", "(0.0, -9.81, 0.0)"),
                ("duration", "0.1"),
            ],
            false,
        ),
    ]);
    let by = |n: &str| runs.iter().find(|r| r.name == n).unwrap();
    assert_eq!(body(by("dt")), base.replacen("dt: 1e-5,", "dt: 2e-5,", 1));
    assert_eq!(body(by("dt-same")), body(by("dt")));
    assert_eq!(
        body(by("gate")),
        base.replacen(
            "degrees: 45.0), removed_at: 0.0)",
            "degrees: 45.0), removed_at: 0.02)",
            1
        )
    );
    assert_eq!(
        body(by("share")),
        base.replacen(
            "kt_over_kn: 0.42, mu: 0.46)),\n        (materials: (\"brick\", \"brick\")",
            "kt_over_kn: 0.42, mu: 0.46), share_stiffness: true),\n        (materials: (\"brick\", \"brick\")",
            1
        )
    );
    assert_eq!(
        body(by("radius")),
        base.replacen(
            "\"board\": Board(length: 3.0, width: 4.0, radius: 0.001)",
            "\"board\": Board(length: 3.0, width: 4.0, radius: 0.005)",
            1
        )
    );
    // The pour reads the time step, the shapes and the preparation, but not the gate's removal
    // time nor a pair the preparation gives a law of its own; `same_packing` overrides.
    let base_packing = &by("gate").packing;
    assert_eq!(&by("share").packing, base_packing);
    assert_eq!(&by("trap").packing, base_packing);
    assert_eq!(&by("dt-same").packing, base_packing);
    for own in ["dt", "radius", "prep-g"] {
        assert_ne!(
            &by(own).packing,
            base_packing,
            "{own} pours its own packing"
        );
    }
}

#[test]
fn a_bad_path_or_value_is_refused_with_the_variant_named() {
    let base = std::fs::read_to_string(common::scenario_path("sweeps/base-quick-100.ron")).unwrap();
    let refused = |set: &[(&str, &str)]| {
        let sweep = SweepFile {
            name: "bad".into(),
            base: "base-quick-100.ron".into(),
            seeds: vec![],
            variants: vec![variant("v", set, false)],
        };
        plan(&sweep, &base).unwrap_err()
    };
    let e = refused(&[("supports[name=door].removed_at", "0.1")]);
    assert!(e.contains("variant `v`") && e.contains("door"), "{e}");
    let e = refused(&[("shapes.stone.radius", "0.1")]);
    assert!(e.contains("\"brick\""), "{e}");
    // The generated scenario is read like any other: a time step that is not a number is
    // refused, with the line of the generated text (its first line is the generator's comment).
    let e = refused(&[("dt", "\"fast\"")]);
    assert!(e.contains("variant `v`") && e.contains(":12:"), "{e}");
}
