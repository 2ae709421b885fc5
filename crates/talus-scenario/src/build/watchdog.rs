//! The watchdog's settings of a scenario, checked against their domains.

use crate::schema::WatchdogAction;
use crate::{v3, Loaded, ScenarioError};
use talus_core::watchdog::{Action, WatchdogSettings};

/// The solver's action for a scenario's.
fn action(a: WatchdogAction) -> Action {
    match a {
        WatchdogAction::Stop => Action::Stop,
        WatchdogAction::Warn => Action::Warn,
    }
}

impl Loaded {
    /// The watchdog's settings, checked: the scenario's, or the defaults.
    pub(super) fn watchdog(&self) -> Result<WatchdogSettings, ScenarioError> {
        let mut w = WatchdogSettings::default();
        let Some(d) = &self.scenario.watchdog else {
            return Ok(w);
        };
        w.action = action(d.action);
        w.overlap_action = d.overlap_action.map(action);
        for (field, value, slot) in [
            (
                "overlap_fraction",
                d.overlap_fraction,
                &mut w.overlap_fraction,
            ),
            ("energy_error", d.energy_error, &mut w.energy_error),
        ] {
            // An overlap never reaches the sum of the radii (the contact is lost where the cores
            // meet): a fraction of 1 or more could never trip.
            if field == "overlap_fraction" && value.is_some_and(|x| x >= 1.0) {
                return Err(self.err(
                    format!("watchdog.{field}"),
                    &["watchdog", field],
                    format!(
                        "must be below 1 (of the sum of the two sweeping radii, where the cores \
                         meet and the contact is lost), got {}",
                        value.unwrap_or_default()
                    ),
                ));
            }
            if let Some(x) = value {
                if !(x > 0.0 && x.is_finite()) {
                    return Err(self.err(
                        format!("watchdog.{field}"),
                        &["watchdog", field],
                        format!("must be a positive fraction, got {x}"),
                    ));
                }
                *slot = x;
            }
        }
        if let Some((lo, hi)) = d.domain {
            if !(0..3).all(|k| lo[k].is_finite() && hi[k].is_finite() && lo[k] < hi[k]) {
                return Err(self.err(
                    "watchdog.domain".into(),
                    &["watchdog", "domain"],
                    format!("must be (min corner, max corner) with min < max, finite (m), got {lo:?} to {hi:?}"),
                ));
            }
            w.domain = Some((v3(lo), v3(hi)));
        }
        Ok(w)
    }
}
