//! Coarse-grained fields on the symmetry plane Z = 0 (the maps of Figure 7 of Mollon et al.):
//! every `interval` of simulated time, on a regular grid of square cells of side `cell` covering
//! `[x_min, x_max] x [y_min, y_max]` (m) in the X-Y plane, restricted to the slab
//! `|Z| < half_width` (m), the observer averages
//!
//! - the **speed** `|v|` (m/s) and the **angular speed** `|omega|` (rad/s) of the free bodies whose
//!   centre of mass lies in the cell's volume `cell x cell x 2 half_width`, weighted by mass;
//! - the **mean stress** `p = -tr(sigma) / 3` (Pa, compression positive) from the contact forces,
//!   by the Love-Weber formula written per body: `sigma = (1/V) sum_c sum_k (x_k - x_c) (x) f_k`,
//!   over the sub-contacts `c` whose point `x_c` lies in the cell's volume `V`, and the free
//!   bodies `k` of each (centre `x_k`, force `f_k` on it). For two free bodies this is exactly
//!   the classical branch-vector form `f_i (x) (x_i - x_j)`; for a body on a support only the
//!   body's half of the branch counts, since a support has no meaningful centre. Its trace needs
//!   only `f_k . (x_k - x_c)`, which the observer sums; a sign flip makes compression positive.
//!
//! Files, in `fields/` of the run folder: `fields-NNNN.vti` (VTK XML image data, binary arrays
//! compressed by zlib, through [`talus_vtk`]; legacy ASCII `STRUCTURED_POINTS` in
//! `fields-NNNN.vtk` with `legacy_ascii: 1`): point data `speed`, `angular_speed`,
//! `mean_stress`, `mass` at the cell centres, zero where a cell holds no body or no contact;
//! `mass` (kg) tells the empty cells, `fields.pvd`
//! (the series with its times, for ParaView), and three PNG maps per time, `speed-NNNN.png`,
//! `angular_speed-NNNN.png`, `mean_stress-NNNN.png` (empty cells grey, stress on a log scale).

use std::path::{Path, PathBuf};
use talus_core::observer::{Observer, ObserverPlugin};
use talus_core::params::{Domain, ParamSpec, Params};
use talus_core::{Inertia, Pose, Real, Simulation, SubContact, Vector, Velocity};
use talus_vtk::{Format, PointGrid, Series};

/// Parameter declarations of the `fields` observer.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "interval",
        unit: "s",
        meaning: "simulated time between two field maps",
        domain: Domain::POSITIVE,
        default: Some(0.1),
    },
    ParamSpec {
        name: "x_min",
        unit: "m",
        meaning: "lower X edge of the grid",
        domain: Domain {
            min: Real::NEG_INFINITY,
            min_inclusive: false,
            max: Real::INFINITY,
            max_inclusive: false,
        },
        default: Some(-1.6),
    },
    ParamSpec {
        name: "x_max",
        unit: "m",
        meaning: "upper X edge of the grid",
        domain: Domain {
            min: Real::NEG_INFINITY,
            min_inclusive: false,
            max: Real::INFINITY,
            max_inclusive: false,
        },
        default: Some(1.4),
    },
    ParamSpec {
        name: "y_min",
        unit: "m",
        meaning: "lower Y edge of the grid",
        domain: Domain {
            min: Real::NEG_INFINITY,
            min_inclusive: false,
            max: Real::INFINITY,
            max_inclusive: false,
        },
        default: Some(-0.02),
    },
    ParamSpec {
        name: "y_max",
        unit: "m",
        meaning: "upper Y edge of the grid",
        domain: Domain {
            min: Real::NEG_INFINITY,
            min_inclusive: false,
            max: Real::INFINITY,
            max_inclusive: false,
        },
        default: Some(1.8),
    },
    ParamSpec {
        name: "cell",
        unit: "m",
        meaning: "side of the square grid cells",
        domain: Domain::POSITIVE,
        default: Some(0.02),
    },
    ParamSpec {
        name: "half_width",
        unit: "m",
        meaning: "half thickness of the slab |Z| < half_width around the symmetry plane",
        domain: Domain::POSITIVE,
        default: Some(0.05),
    },
    talus_vtk::FORMAT_PARAM,
];

/// The grid of the maps: `nx x ny` square cells of side `cell` (m) from `(x0, y0)` (m), in a slab
/// of half thickness `half_width` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Lower X edge (m).
    pub x0: Real,
    /// Lower Y edge (m).
    pub y0: Real,
    /// Cell side (m).
    pub cell: Real,
    /// Cells along X.
    pub nx: usize,
    /// Cells along Y.
    pub ny: usize,
    /// Half thickness of the slab (m).
    pub half_width: Real,
}

impl Grid {
    /// The grid of checked parameters; refuses an empty or absurdly fine extent.
    pub fn from_params(p: &Params) -> Result<Grid, String> {
        let (x0, x1, y0, y1, cell) = (
            p.get("x_min"),
            p.get("x_max"),
            p.get("y_min"),
            p.get("y_max"),
            p.get("cell"),
        );
        if !(x1 > x0 && y1 > y0) {
            return Err(format!(
                "the grid [{x0}, {x1}] x [{y0}, {y1}] m is empty: x_max > x_min and y_max > y_min are needed"
            ));
        }
        let nx = ((x1 - x0) / cell).ceil() as usize;
        let ny = ((y1 - y0) / cell).ceil() as usize;
        if nx * ny > 4_000_000 {
            return Err(format!(
                "{nx} x {ny} cells of {cell} m: more than 4 million, choose a larger `cell`"
            ));
        }
        Ok(Grid {
            x0,
            y0,
            cell,
            nx,
            ny,
            half_width: p.get("half_width"),
        })
    }

    /// Volume of one cell's part of the slab (m^3).
    pub fn cell_volume(&self) -> Real {
        self.cell * self.cell * 2.0 * self.half_width
    }

    /// The flat index `iy * nx + ix` of the cell holding point `p`, if it is inside the grid and
    /// the slab.
    pub fn index(&self, p: &Vector) -> Option<usize> {
        if !(p.z.abs() < self.half_width) {
            return None;
        }
        let fx = (p.x - self.x0) / self.cell;
        let fy = (p.y - self.y0) / self.cell;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then_some(iy * self.nx + ix)
    }

    /// X of the centres of the columns (m).
    pub fn xs(&self) -> Vec<Real> {
        (0..self.nx)
            .map(|i| self.x0 + (i as Real + 0.5) * self.cell)
            .collect()
    }

    /// Y of the centres of the rows (m).
    pub fn ys(&self) -> Vec<Real> {
        (0..self.ny)
            .map(|i| self.y0 + (i as Real + 0.5) * self.cell)
            .collect()
    }
}

/// The fields of one instant on a [`Grid`], flat arrays indexed `iy * nx + ix`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fields {
    /// Mass of the free bodies whose centre is in the cell (kg).
    pub mass: Vec<Real>,
    /// Mass-weighted mean speed of those bodies (m/s); 0 for an empty cell.
    pub speed: Vec<Real>,
    /// Mass-weighted mean angular speed of those bodies (rad/s); 0 for an empty cell.
    pub angular_speed: Vec<Real>,
    /// Mean stress `-tr(sigma)/3` from the sub-contacts whose point is in the cell (Pa,
    /// compression positive); 0 where there is none.
    pub mean_stress: Vec<Real>,
    /// Number of sub-contacts whose point is in the cell.
    pub contacts: Vec<u32>,
}

/// Measures the fields of `sim` on `grid`, reusing the arrays of `out`.
pub fn measure(sim: &Simulation, grid: &Grid, out: &mut Fields) {
    let n = grid.nx * grid.ny;
    for v in [
        &mut out.mass,
        &mut out.speed,
        &mut out.angular_speed,
        &mut out.mean_stress,
    ] {
        v.clear();
        v.resize(n, 0.0);
    }
    out.contacts.clear();
    out.contacts.resize(n, 0);
    let world = sim.world();
    for (pose, vel, inertia) in world.query::<(&Pose, &Velocity, &Inertia)>().iter() {
        if let Some(k) = grid.index(&pose.position) {
            out.mass[k] += inertia.mass;
            out.speed[k] += inertia.mass * vel.linear.norm();
            out.angular_speed[k] += inertia.mass * vel.angular.norm();
        }
    }
    for k in 0..n {
        if out.mass[k] > 0.0 {
            out.speed[k] /= out.mass[k];
            out.angular_speed[k] /= out.mass[k];
        }
    }
    // Sum of f_k . (x_k - x_c) over the free bodies of each sub-contact: 3 V times the mean
    // stress, compression positive.
    for c in world.query::<&SubContact>().iter() {
        let Some(k) = grid.index(&c.point) else {
            continue;
        };
        let f_i = c.normal * c.normal_force + c.tangential_force;
        let mut trace = 0.0;
        for (e, f) in [(c.body_i, f_i), (c.body_j, -f_i)] {
            if world.get::<&Inertia>(e).is_err() {
                continue;
            }
            if let Ok(pose) = world.get::<&Pose>(e) {
                trace += f.dot(&(pose.position - c.point));
            }
        }
        out.mean_stress[k] += trace;
        out.contacts[k] += 1;
    }
    let v3 = 3.0 * grid.cell_volume();
    for s in &mut out.mean_stress {
        *s /= v3;
    }
}

/// The fields of `fields` on `grid` as a VTK grid of points at the cell centres (point data
/// `speed`, `angular_speed`, `mean_stress`, `mass`), ready to be written.
pub fn vtk_grid(grid: &Grid, fields: &Fields) -> PointGrid {
    let mut g = PointGrid::new(
        [grid.nx as u32, grid.ny as u32, 1],
        [grid.x0 + 0.5 * grid.cell, grid.y0 + 0.5 * grid.cell, 0.0],
        [grid.cell, grid.cell, 1.0],
    );
    for (name, values) in [
        ("speed", &fields.speed),
        ("angular_speed", &fields.angular_speed),
        ("mean_stress", &fields.mean_stress),
        ("mass", &fields.mass),
    ] {
        g.set_point_scalar(name, values.clone());
    }
    g
}

/// Writes field maps at a fixed interval of simulated time.
#[derive(Debug)]
pub struct FieldsObserver {
    grid: Grid,
    interval: Real,
    next: Real,
    dir: PathBuf,
    fields: Fields,
    format: Format,
    series: Series,
}

impl FieldsObserver {
    /// An observer on `grid` writing every `interval` (s), VTK files in `format`.
    pub fn new(grid: Grid, interval: Real, format: Format) -> Self {
        FieldsObserver {
            grid,
            interval,
            next: Real::NEG_INFINITY,
            dir: PathBuf::new(),
            fields: Fields::default(),
            format,
            series: Series::default(),
        }
    }

    /// The fields of the last map written.
    pub fn last(&self) -> &Fields {
        &self.fields
    }

    fn rows(&self, values: &[Real], keep: impl Fn(usize) -> bool) -> Vec<Vec<Real>> {
        (0..self.grid.ny)
            .map(|iy| {
                (0..self.grid.nx)
                    .map(|ix| {
                        let k = iy * self.grid.nx + ix;
                        if keep(k) {
                            values[k]
                        } else {
                            Real::NAN
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn write(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let time = sim.time();
        measure(sim, &self.grid, &mut self.fields);
        let k = self.series.entries().len();
        let title = format!(
            "talus fields on |Z| < {} m at t = {time} s",
            self.grid.half_width
        );
        let path = vtk_grid(&self.grid, &self.fields).write(
            &self.dir.join(format!("fields-{k:04}")),
            &title,
            self.format,
        )?;
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        self.series.push(time, name.into_owned());
        self.series.write(&self.dir.join("fields.pvd"))?;

        let (xs, ys) = (self.grid.xs(), self.grid.ys());
        let f = &self.fields;
        let maps = [
            (
                "speed",
                "Speed (m/s)",
                self.rows(&f.speed, |k| f.mass[k] > 0.0),
                false,
            ),
            (
                "angular_speed",
                "Angular speed (rad/s)",
                self.rows(&f.angular_speed, |k| f.mass[k] > 0.0),
                false,
            ),
            (
                "mean_stress",
                "Mean stress (Pa), log scale",
                self.rows(&f.mean_stress, |k| f.contacts[k] > 0),
                true,
            ),
        ];
        for (file, label, values, log) in maps {
            let axes = talus_plot::Axes::new(
                format!(
                    "{label} at t = {time:.2} s, |Z| < {} m",
                    self.grid.half_width
                ),
                "X (m)",
                "Y (m)",
            );
            let scale = talus_plot::ColorScale {
                label: label.to_string(),
                log,
                range: None,
            };
            talus_plot::heatmap_with(
                &self.dir.join(format!("{file}-{k:04}.png")),
                &axes,
                &xs,
                &ys,
                &values,
                &scale,
            )?;
        }
        Ok(())
    }
}

impl Observer for FieldsObserver {
    fn save(&self) -> Option<talus_core::serde_json::Value> {
        self.series.save(self.next)
    }

    fn resume(
        &mut self,
        _sim: &Simulation,
        out_dir: &Path,
        _run: &talus_core::snapshot::RunRecord,
        saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<bool> {
        let Some((series, next)) =
            Series::resume_saved(&out_dir.join("fields").join("fields.pvd"), saved)?
        else {
            return Ok(false);
        };
        (self.series, self.next, self.dir) = (series, next, out_dir.join("fields"));
        Ok(true)
    }

    fn start(&mut self, sim: &Simulation, out_dir: &Path) -> std::io::Result<()> {
        self.dir = out_dir.join("fields");
        std::fs::create_dir_all(&self.dir)?;
        self.next = sim.time();
        self.sample(sim)
    }

    fn sample(&mut self, sim: &Simulation) -> std::io::Result<()> {
        if sim.time() >= self.next - 0.5 * sim.settings().dt {
            self.write(sim)?;
            while self.next <= sim.time() + 0.5 * sim.settings().dt {
                self.next += self.interval;
            }
        }
        Ok(())
    }
}

talus_core::inventory::submit! {
    ObserverPlugin {
        name: "fields",
        origin: talus_core::origin!(),
        summary: "coarse-grained fields on the symmetry plane (slab |Z| < half_width): mass-weighted \
                  speed and angular speed, Love-Weber mean stress, on an X-Y grid every interval \
                  -> fields/fields-NNNN.vti (compressed VTK XML; .vtk legacy ASCII with legacy_ascii: 1), fields.pvd, speed/angular_speed/mean_stress-NNNN.png",
        params: PARAMS,
        build: |p| Ok(Box::new(FieldsObserver::new(
            Grid::from_params(p)?,
            p.get("interval"),
            Format::from_flag(p.get("legacy_ascii"))?,
        ))),
    }
}

/// Call once from the aggregator so that the linker keeps this crate's registration.
pub fn link() {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn grid() -> Grid {
        let given: BTreeMap<String, Real> = [
            ("x_min", 0.0),
            ("x_max", 1.0),
            ("y_min", 0.0),
            ("y_max", 0.5),
            ("cell", 0.1),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
        Grid::from_params(&Params::check(PARAMS, &given).unwrap()).unwrap()
    }

    #[test]
    fn grid_indexes_points_in_the_slab_only() {
        let g = grid();
        assert_eq!((g.nx, g.ny), (10, 5));
        assert_eq!(g.index(&Vector::new(0.05, 0.05, 0.0)), Some(0));
        assert_eq!(g.index(&Vector::new(0.95, 0.45, 0.01)), Some(49));
        assert_eq!(g.index(&Vector::new(0.35, 0.25, 0.0)), Some(2 * 10 + 3));
        assert_eq!(g.index(&Vector::new(0.35, 0.25, 0.06)), None);
        assert_eq!(g.index(&Vector::new(-0.01, 0.25, 0.0)), None);
        assert_eq!(g.index(&Vector::new(0.5, 0.51, 0.0)), None);
        assert!((g.cell_volume() - 0.1 * 0.1 * 0.1).abs() < 1e-15);
    }

    #[test]
    fn empty_grid_is_refused() {
        let given: BTreeMap<String, Real> = [("x_min", 1.0), ("x_max", 0.0)]
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect();
        assert!(Grid::from_params(&Params::check(PARAMS, &given).unwrap()).is_err());
    }

    /// Both formats read back by vtkio's readers give the grid and the values written: exactly,
    /// since binary arrays hold the binary64 values and vtkio prints ASCII values in their
    /// shortest round-trip form.
    #[test]
    fn vtk_files_read_back_as_the_grid() {
        use talus_vtk::vtkio::model::{Attribute, DataSet, Extent, Piece};
        let g = grid();
        let n = g.nx * g.ny;
        let f = Fields {
            mass: (0..n).map(|k| 0.1 * k as Real).collect(),
            speed: (0..n).map(|k| (k as Real).sqrt()).collect(),
            angular_speed: vec![0.0; n],
            mean_stress: vec![2.0e3; n],
            contacts: vec![0; n],
        };
        let dir = std::env::temp_dir().join(format!("talus-fields-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for format in [Format::Xml, Format::LegacyAscii] {
            let path = vtk_grid(&g, &f)
                .write(&dir.join("grid"), "test grid", format)
                .unwrap();
            let vtk = talus_vtk::vtkio::Vtk::import(&path).unwrap();
            let DataSet::ImageData {
                extent,
                origin,
                spacing,
                pieces,
                ..
            } = vtk.data
            else {
                panic!("{path:?} is not image data")
            };
            let dims = match extent {
                Extent::Dims(d) => d,
                Extent::Ranges(r) => r.map(|r| (r.end() - r.start() + 1) as u32),
            };
            assert_eq!(dims, [10, 5, 1], "{path:?}");
            // Origin and spacing are single precision in VTK image data.
            assert!((origin[0] as Real - 0.05).abs() < 1e-7, "{origin:?}");
            assert!((spacing[1] as Real - 0.1).abs() < 1e-7, "{spacing:?}");
            let Piece::Inline(piece) = &pieces[0] else {
                panic!("inline piece")
            };
            let speed = piece
                .data
                .point
                .iter()
                .find_map(|a| match a {
                    Attribute::DataArray(d) if d.name == "speed" => d.data.cast_into::<f64>(),
                    _ => None,
                })
                .expect("a `speed` array");
            assert_eq!(speed, f.speed, "{path:?}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
