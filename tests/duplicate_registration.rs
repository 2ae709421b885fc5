//! A copy of a plugin that keeps its name is refused, naming both crates: this test binary
//! registers a second `linear-hysteretic` law (the template's name) and a second `energy`
//! observer next to every built-in plugin, as a copied template crate would, and a second
//! `constant-torque` rolling part.

use talus_core::law::{contact_laws, find_law, ContactLawPlugin};
use talus_core::observer::{build_observer, observers, ObserverPlugin};

talus_core::inventory::submit! {
    ContactLawPlugin {
        name: "linear-hysteretic",
        origin: talus_core::origin!(),
        summary: "a copy of the template that kept its name",
        normal: "linear-hysteretic",
        tangential: "coulomb-spring",
        rolling: None,
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "energy",
        origin: talus_core::origin!(),
        summary: "a copy of the energy observer that kept its name",
        params: &[],
        build: |_| Err("never built: the registry refuses it first".into()),
    }
}

talus_core::inventory::submit! {
    talus_core::parts::RollingPartPlugin {
        info: talus_core::parts::PartInfo {
            name: "constant-torque",
            origin: talus_core::origin!(),
            summary: "a copy of the core's rolling part that kept its name",
            params: &[],
            example: &[],
            search: &[],
        },
        build: |_| Err("never built: the registry refuses it first".into()),
    }
}

#[test]
fn a_second_law_of_one_name_is_refused_with_both_crates() {
    talus_plugins::link();
    let e = find_law("linear-hysteretic").err().expect("refused");
    assert!(
        e.contains("contact law `linear-hysteretic` is registered 2 times"),
        "{e}"
    );
    // The template's crate and this test's crate (package `talus`, module of this file).
    assert!(e.contains("crate `talus-law-template`"), "{e}");
    assert!(e.contains("module `duplicate_registration`"), "{e}");
    // Every lookup is refused, not only the clashing name's: the run must not start.
    assert_eq!(find_law("bilinear").err().expect("refused"), e);
    assert_eq!(contact_laws().err().expect("refused"), e);
}

#[test]
fn a_second_observer_of_one_name_is_refused_with_both_crates() {
    talus_plugins::link();
    let e = build_observer("energy", &Default::default())
        .err()
        .expect("refused");
    assert!(e.contains("observer `energy` is registered 2 times"), "{e}");
    assert!(e.contains("crate `talus-obs-energy`"), "{e}");
    assert!(e.contains("module `duplicate_registration`"), "{e}");
    assert_eq!(observers().err().expect("refused"), e);
}

#[test]
fn the_start_up_check_reports_both_registries() {
    talus_plugins::link();
    let e = talus_core::check_registries().unwrap_err();
    assert!(
        e.contains("linear-hysteretic") && e.contains("observer `energy`"),
        "{e}"
    );
    // The parts too: the core's `constant-torque` and this file's.
    assert!(
        e.contains("rolling part `constant-torque` is registered 2 times")
            && e.contains("crate `talus-core`")
            && e.contains("module `duplicate_registration`"),
        "{e}"
    );
}
