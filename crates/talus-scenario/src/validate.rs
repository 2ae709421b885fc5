//! Checks of a parsed scenario that need no building: every physical number finite and in its
//! range, observer names unique, and the number of bodies and the memory they need within what
//! the machine holds, estimated before anything is allocated.

use crate::schema::*;

/// What is wrong with one entry: its path (`bodies[2].velocity`), the words to look for in the
/// text to locate it, and the message.
pub type Problem = (String, Vec<String>, String);

/// Most free bodies a scenario may hold (dense indices are 32-bit, and 1e8 bricks already need
/// about 200 GB).
pub const MAX_BODIES: u64 = 100_000_000;

/// Memory a free brick takes while running (bytes): its state, its world entity, its share of
/// the contact lists and sub-contacts; docs/performance.md measures 1.9 to 2.0 KB per brick.
pub const BYTES_PER_BODY: u64 = 2048;

fn q(s: &str) -> String {
    format!("\"{s}\"")
}

fn finite3(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Checks the numbers of the scenario that the build does not check itself.
pub fn check_numbers(s: &Scenario) -> Result<(), Problem> {
    let err = |entry: String, at: &[&str], msg: String| -> Result<(), Problem> {
        Err((entry, at.iter().map(|x| x.to_string()).collect(), msg))
    };
    if !finite3(&s.gravity) {
        return err(
            "gravity".into(),
            &["gravity"],
            format!(
                "gravity must be three finite numbers (m/s^2), got {:?}",
                s.gravity
            ),
        );
    }
    if let Some(c) = s.checkpoint_interval {
        if !(c > 0.0 && c.is_finite()) {
            return err(
                "checkpoint_interval".into(),
                &["checkpoint_interval"],
                format!("must be a positive number of seconds, got {c}"),
            );
        }
    }
    let rest = |r: &RestCriterion, entry: &str, at: &[&str]| -> Result<(), Problem> {
        if !(r.kinetic_energy >= 0.0 && r.kinetic_energy.is_finite()) {
            return err(
                format!("{entry}.kinetic_energy"),
                at,
                format!("must be a finite energy >= 0 J, got {}", r.kinetic_energy),
            );
        }
        if !(r.after_s >= 0.0 && r.after_s.is_finite()) {
            return err(
                format!("{entry}.after_s"),
                at,
                format!("must be a finite time >= 0 s, got {}", r.after_s),
            );
        }
        Ok(())
    };
    if let Some(r) = &s.stop_at_rest {
        rest(r, "stop_at_rest", &["stop_at_rest"])?;
    }
    if let Some(p) = &s.preparation {
        if !(p.duration > 0.0 && p.duration.is_finite()) {
            return err(
                "preparation.duration".into(),
                &["preparation", "duration"],
                format!("must be a positive number of seconds, got {}", p.duration),
            );
        }
        if let Some(g) = &p.gravity {
            if !finite3(g) {
                return err(
                    "preparation.gravity".into(),
                    &["preparation", "gravity"],
                    format!("gravity must be three finite numbers (m/s^2), got {g:?}"),
                );
            }
        }
        if let Some(r) = &p.stop_at_rest {
            rest(
                r,
                "preparation.stop_at_rest",
                &["preparation", "stop_at_rest"],
            )?;
        }
    }
    if let Some(a) = s.slope_deg {
        if !a.is_finite() {
            return err(
                "slope_deg".into(),
                &["slope_deg"],
                format!("must be finite, got {a}"),
            );
        }
    }
    if let Some(p) = s.top_point {
        if !p.iter().all(|x| x.is_finite()) {
            return err(
                "top_point".into(),
                &["top_point"],
                format!("must be two finite coordinates (m), got {p:?}"),
            );
        }
    }
    for (k, d) in s.supports.iter().enumerate() {
        let at = ["supports", &q(&d.name)];
        for (field, v) in [
            ("position", &d.position),
            ("velocity", &d.velocity),
            ("angular_velocity", &d.angular_velocity),
        ] {
            if !finite3(v) {
                return err(
                    format!("supports[{k}].{field}"),
                    &at,
                    format!(
                        "`{field}` of support `{}` must be finite, got {v:?}",
                        d.name
                    ),
                );
            }
        }
    }
    let mut any = false;
    for (k, def) in s.bodies.iter().enumerate() {
        let entry = format!("bodies[{k}]");
        match def {
            BodiesDef::Body {
                shape,
                position,
                velocity,
                angular_velocity,
                ..
            } => {
                any = true;
                for (field, v) in [
                    ("position", position),
                    ("velocity", velocity),
                    ("angular_velocity", angular_velocity),
                ] {
                    if !finite3(v) {
                        return err(
                            format!("{entry}.{field}"),
                            &["bodies", &q(shape)],
                            format!("`{field}` must be three finite numbers, got {v:?}"),
                        );
                    }
                }
            }
            BodiesDef::Lattice {
                shape,
                origin,
                spacing,
                counts,
                velocity,
                limit,
                ..
            } => {
                any |= counts.iter().all(|&c| c > 0) && limit.is_none_or(|l| l > 0);
                let at = ["bodies", &q(shape)];
                for (field, v) in [
                    ("origin", origin),
                    ("spacing", spacing),
                    ("velocity", velocity),
                ] {
                    if !finite3(v) {
                        return err(
                            format!("{entry}.{field}"),
                            &at,
                            format!("`{field}` must be three finite numbers, got {v:?}"),
                        );
                    }
                }
                for a in 0..3 {
                    if counts[a] > 1 && spacing[a] == 0.0 {
                        return err(
                            format!("{entry}.spacing"),
                            &at,
                            format!(
                                "spacing along the lattice axis {} is 0 with {} sites on it: the bodies \
                                 would all start at one place",
                                ["x", "y", "z"][a],
                                counts[a]
                            ),
                        );
                    }
                }
            }
            BodiesDef::Random {
                shape,
                count,
                velocity,
                ..
            } => {
                any |= *count > 0;
                if !finite3(velocity) {
                    return err(
                        format!("{entry}.velocity"),
                        &["bodies", &q(shape)],
                        format!("`velocity` must be three finite numbers, got {velocity:?}"),
                    );
                }
            }
            BodiesDef::Family(_) => {}
        }
    }
    let mut nth = 0;
    for (k, def) in s.bodies.iter().enumerate() {
        if let BodiesDef::Family(f) = def {
            nth += 1;
            if let Err((field, msg)) = f.check() {
                let mut at = vec!["bodies"];
                at.extend(std::iter::repeat_n("Family(", nth));
                at.push(&field);
                return err(format!("bodies[{k}].{field}"), &at, msg);
            }
            any = true;
        }
    }
    if !any {
        return err(
            "bodies".into(),
            &["bodies"],
            "the scenario has no free body: `bodies` must place at least one".into(),
        );
    }
    let mut names = std::collections::HashMap::new();
    for (k, o) in s.observers.iter().enumerate() {
        if let Some(first) = names.insert(o.name.as_str(), k) {
            return err(
                format!("observers[{k}]"),
                &["observers", &q(&o.name), &q(&o.name)],
                format!(
                    "observer `{}` is given twice (observers[{first}] and observers[{k}]): both \
                     would write the same files",
                    o.name
                ),
            );
        }
    }
    Ok(())
}

/// Number of free bodies the scenario places (lattice sites up to their limit).
pub fn body_count(s: &Scenario) -> u64 {
    s.bodies
        .iter()
        .map(|d| match d {
            BodiesDef::Body { .. } => 1u64,
            BodiesDef::Random { count, .. } => *count as u64,
            BodiesDef::Lattice { counts, limit, .. } => {
                let sites = counts.iter().fold(1u64, |n, &c| n.saturating_mul(c as u64));
                limit.map_or(sites, |l| sites.min(l as u64))
            }
            BodiesDef::Family(f) => f.count as u64,
        })
        .fold(0u64, u64::saturating_add)
}

/// The machine's memory (bytes), from /proc/meminfo where there is one.
pub fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses a scenario with more bodies than [`MAX_BODIES`] or needing more memory than the
/// machine has, with the estimate; called before any body is allocated.
pub fn check_size(s: &Scenario) -> Result<(), Problem> {
    let n = body_count(s);
    // A family's block has its own shape on top of its state.
    let shapes = s
        .bodies
        .iter()
        .map(|d| match d {
            BodiesDef::Family(f) => (f.count as u64).saturating_mul(f.bytes_per_block()),
            _ => 0,
        })
        .fold(0u64, u64::saturating_add);
    let need = n.saturating_mul(BYTES_PER_BODY).saturating_add(shapes);
    let gb = |b: u64| b as f64 / 1e9;
    let msg = |why: String| {
        (
            "bodies".to_string(),
            vec!["bodies".to_string()],
            format!(
                "{n} free bodies need about {:.1} GB ({BYTES_PER_BODY} bytes each, and the shapes of families), {why}",
                gb(need)
            ),
        )
    };
    if n > MAX_BODIES {
        return Err(msg(format!("more than the limit of {MAX_BODIES} bodies")));
    }
    if let Some(m) = machine_memory() {
        if need > m {
            return Err(msg(format!("more than this machine's {:.1} GB", gb(m))));
        }
    }
    Ok(())
}
