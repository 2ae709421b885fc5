//! A fuzz harness (proptest) over the scenario reader, the checkpoint reader and the step on
//! small random worlds: whatever the input, no panic, no hang (every case is bounded: few
//! bodies, a fixed number of steps), and no non-finite state that the watchdog does not
//! report. Bounded to a few seconds in CI by the number of cases.

mod common;
use proptest::prelude::*;
use std::sync::OnceLock;
use talus_core::watchdog::{Watchdog, WatchdogSettings};
use talus_core::{Pose, Simulation, Velocity};

/// Cases per property: a few seconds each on a 2-core machine.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Whether every body's state is finite.
fn all_finite(sim: &Simulation) -> bool {
    let world = sim.world();
    let mut q = world.query::<(&Pose, &Velocity)>();
    q.iter().all(|(p, v)| {
        p.position
            .iter()
            .chain(v.linear.iter())
            .chain(v.angular.iter())
            .all(|x| x.is_finite())
    })
}

/// Runs `steps` steps in `chunks` with the watchdog as `talus run` does; true if it tripped.
/// Otherwise the state and the energy budget must be finite.
fn run_watched(sim: &mut Simulation, steps: u64, chunks: u64) -> bool {
    let dog = Watchdog::new(WatchdogSettings::default(), sim);
    if dog.check_start(sim).is_err() {
        return true;
    }
    let e0 = sim.budget().total();
    for _ in 0..chunks {
        sim.advance(steps / chunks, &mut []);
        let b = sim.budget();
        let released = b.dissipated().max(0.0);
        if dog
            .check_sample(sim, ((b.total() - e0).abs(), released))
            .is_err()
        {
            return true;
        }
    }
    assert!(all_finite(sim), "a non-finite state went unreported");
    assert!(
        sim.budget().total().is_finite(),
        "a non-finite energy went unreported"
    );
    false
}

const BASES: [&str; 4] = [
    "brick-drop.ron",
    "heap-50.ron",
    "sphere-impact.ron",
    "torque-free.ron",
];

/// Tokens a mutation inserts: numbers out of their domain, punctuation, names.
const TOKENS: [&str; 16] = [
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-0.0",
    "1e-300",
    ",",
    "(",
    ")",
    ":",
    "\"",
    "\u{feff}",
    "brick",
    "4294967295",
];

#[derive(Clone, Debug)]
enum Edit {
    Delete(f64, usize),
    Insert(f64, usize),
    Duplicate(f64, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0, 1usize..20).prop_map(|(a, n)| Edit::Delete(a, n)),
        (0.0..1.0, 0..TOKENS.len()).prop_map(|(a, t)| Edit::Insert(a, t)),
        (0.0..1.0, 1usize..60).prop_map(|(a, n)| Edit::Duplicate(a, n)),
    ]
}

/// `text` with the edits applied at char boundaries.
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    let at = |t: &str, a: f64| {
        let mut k = (a * t.len() as f64) as usize;
        while !t.is_char_boundary(k) {
            k -= 1;
        }
        k
    };
    let end = |t: &str, mut k: usize| {
        k = k.min(t.len());
        while !t.is_char_boundary(k) {
            k += 1;
        }
        k
    };
    for e in edits {
        match *e {
            Edit::Delete(a, n) => {
                let k = at(&t, a);
                let j = end(&t, k + n);
                t.replace_range(k..j, "");
            }
            Edit::Insert(a, tok) => {
                let k = at(&t, a);
                t.insert_str(k, TOKENS[tok]);
            }
            Edit::Duplicate(a, n) => {
                let k = at(&t, a);
                let j = end(&t, k + n);
                let piece = t[k..j].to_string();
                t.insert_str(j, &piece);
            }
        }
    }
    t
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn the_scenario_reader_refuses_or_builds_a_world_that_steps_soundly(
        base in 0..BASES.len(),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        talus_plugins::link();
        let text = std::fs::read_to_string(common::scenario_path(BASES[base])).unwrap();
        let text = mutate(&text, &edits);
        let path = std::path::Path::new("fuzz.ron");
        if let Ok(loaded) = talus_scenario::parse(&text, path) {
            // Large worlds are refused or left to the size checks: a case stays small.
            if talus_scenario::validate::body_count(&loaded.scenario) <= 100 {
                if let Ok(mut built) = loaded.build() {
                    run_watched(&mut built.sim, 200, 4);
                }
            }
        }
    }
}

/// heap-50 after 1000 steps (contacts active), as checkpoint text without its checksum.
fn checkpoint_text() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| {
        let mut b = common::build("heap-50.ron", &[]);
        b.sim.advance(1000, &mut []);
        let mut v = serde_json::to_value(b.sim.snapshot()).unwrap();
        v.as_object_mut().unwrap().remove("checksum");
        serde_json::to_string(&v).unwrap()
    })
}

proptest! {
    #![proptest_config(config(60))]

    #[test]
    fn the_checkpoint_reader_refuses_or_restores_a_sound_state(
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let text = mutate(checkpoint_text(), &edits);
        let dir = std::env::temp_dir().join(format!("talus-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{:x}.json", text.len() ^ (text.as_ptr() as usize)));
        std::fs::write(&path, &text).unwrap();
        let read = talus_scenario::checkpoint::read(&path);
        let _ = std::fs::remove_file(&path);
        if let Ok(snap) = read {
            let mut b = common::build("heap-50.ron", &[]);
            if b.sim.restore(&snap).is_ok() {
                run_watched(&mut b.sim, 100, 2);
            }
        }
    }
}

proptest! {
    #![proptest_config(config(40))]

    #[test]
    fn small_random_worlds_step_soundly_or_are_stopped(
        bodies in prop::collection::vec(
            (any::<bool>(), prop::array::uniform3(-0.05f64..0.05), prop::array::uniform3(-20.0f64..20.0),
             prop::array::uniform3(-200.0f64..200.0)),
            1..6,
        ),
    ) {
        talus_plugins::link();
        let mut list = String::new();
        for (k, (ball, p, v, w)) in bodies.iter().enumerate() {
            list += &format!(
                "Body(shape: \"{}\", material: \"clay\", position: ({}, {}, {}), \
                 velocity: ({}, {}, {}), angular_velocity: ({}, {}, {}), \
                 orientation: AxisAngle(axis: (1, 2, 3), degrees: {})),\n",
                if *ball { "ball" } else { "brick" },
                p[0], 0.03 + p[1].abs(), p[2], v[0], v[1], v[2], w[0], w[1], w[2], 17 * k
            );
        }
        let text = format!(
            "Scenario(name: \"fuzz\", dt: 1e-5, duration: 0.01, output_interval: 1e-3,
              materials: [(name: \"clay\", density: 1700.0), (name: \"forex\")],
              shapes: {{\"brick\": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
                        \"ball\": Sphere(radius: 0.008),
                        \"board\": Board(length: 1.0, width: 1.0, radius: 0.001)}},
              supports: [(name: \"floor\", shape: \"board\", material: \"forex\", position: (0, 0, 0))],
              bodies: [{list}],
              contacts: [
                (materials: (\"clay\", \"forex\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46)),
                (materials: (\"clay\", \"clay\"), law: \"bilinear\", params: (kn: 1e5, en2: 0.13, kt_over_kn: 0.27, mu: 0.86)),
              ])"
        );
        let loaded = talus_scenario::parse(&text, std::path::Path::new("fuzz.ron")).unwrap();
        let mut built = loaded.build().unwrap();
        run_watched(&mut built.sim, 1000, 10);
    }
}
