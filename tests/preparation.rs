//! The preparation (the pour) runs on its own plan and gravity, not the run's: the baseline's
//! pour with the box flat must not inherit the run's vertical gravity, duration or rest
//! criterion.

mod common;
use talus_core::Vector;

#[test]
fn preparation_has_its_own_plan_and_gravity() {
    let loaded = common::load("manzella-2009-quick.ron", &[]);
    let prep_def = loaded.scenario.preparation.clone().expect("a preparation");
    let g = prep_def
        .gravity
        .expect("the quick baseline pours with the box flat");
    let prep = loaded.build_preparation().unwrap();
    let run = loaded.build().unwrap();

    assert_eq!(prep.plan.duration, prep_def.duration);
    assert_ne!(prep.plan.duration, run.plan.duration);
    let rest = prep_def.stop_at_rest.expect("a rest criterion");
    assert_eq!(
        prep.plan.rest_threshold,
        Some((rest.kinetic_energy, rest.after_s))
    );
    assert_ne!(prep.plan.rest_threshold, run.plan.rest_threshold);

    assert_eq!(prep.sim.settings().gravity, Vector::from(g));
    assert_eq!(
        run.sim.settings().gravity,
        Vector::from(loaded.scenario.gravity)
    );
    // Normal to the 45 deg slope, 9.81 m/s^2.
    let n = Vector::new(1.0, 1.0, 0.0).normalize();
    assert!((prep.sim.settings().gravity + 9.81 * n).norm() < 1e-5);
}
