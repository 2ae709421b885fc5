//! PNG maps of the error surface.

use crate::fit::{sig, ErrorMap, PairCalibration};
use std::path::Path;

/// The PNG of one map: RMS residual (mm) on a log colour scale; kn (and any logarithmic
/// parameter) on a log10 axis.
pub fn draw_map(path: &Path, r: &PairCalibration, m: &ErrorMap) -> std::io::Result<()> {
    let axis = |name: &str, values: &[f64]| {
        let a = r
            .space
            .free
            .iter()
            .find(|a| a.name == name)
            .expect("mapped axes are free");
        let unit = if a.unit == "1" || a.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", a.unit)
        };
        if a.log {
            (
                format!("log10 {name}{unit}"),
                values.iter().map(|v| v.log10()).collect::<Vec<_>>(),
            )
        } else {
            (format!("{name}{unit}"), values.to_vec())
        }
    };
    let (x_label, xs) = axis(&m.x, &m.xs);
    let (y_label, ys) = axis(&m.y, &m.ys);
    let axes = talus_plot::Axes {
        title: format!(
            "{}-{}: RMS distance (mm), measured - simulated; optimum {} = {}, {} = {}",
            r.materials.0,
            r.materials.1,
            m.x,
            sig(r.optimum[&m.x], 3),
            m.y,
            sig(r.optimum[&m.y], 3)
        ),
        x_label,
        y_label,
        x_range: None,
        y_range: None,
    };
    let scale = talus_plot::ColorScale {
        label: "RMS residual (mm)".into(),
        log: true,
        range: None,
    };
    talus_plot::heatmap_with(path, &axes, &xs, &ys, &m.rms_mm, &scale)
}
