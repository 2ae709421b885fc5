//! Terrain supports from the scenario: a triangle mesh file (OBJ or STL), an elevation raster
//! (ESRI ASCII grid) or a generated undulated raster, turned into a [`Terrain`].
//!
//! A raster lies in the terrain's frame as a board does: x east (along the board's length), y
//! up (the elevation), z south (along its width), so that the triangles face +y; the support's
//! pose places it. Each value is the elevation of its cell's centre, and each square of four
//! neighbouring centres is cut into two triangles; a square with a no-data corner is left out.

use crate::meshfile::read_mesh;
use crate::schema::{ShapeDef, UndulationAxis};
use std::path::Path;
use talus_geometry::terrain::DEFAULT_SMOOTH_ANGLE;
use talus_geometry::{Terrain, Vector};

/// Whether a shape definition is a terrain's (a support shape only).
pub fn is_terrain(def: &ShapeDef) -> bool {
    matches!(
        def,
        ShapeDef::TriangleMesh { .. }
            | ShapeDef::ElevationRaster { .. }
            | ShapeDef::UndulatedRaster { .. }
    )
}

/// The terrain of a terrain shape definition, files found relative to `dir`; every error names
/// the file (and the line of a raster) and what was expected.
pub fn make_terrain(def: &ShapeDef, dir: &Path) -> Result<Terrain, String> {
    let smooth = |deg: &Option<f64>| match deg {
        None => Ok(DEFAULT_SMOOTH_ANGLE),
        Some(d) if d.is_finite() && (0.0..180.0).contains(d) => Ok(d.to_radians()),
        Some(d) => Err(format!("smooth_deg must be in [0, 180) deg, got {d}")),
    };
    let (vertices, triangles, radius, angle, name) = match def {
        ShapeDef::TriangleMesh {
            file,
            radius,
            smooth_deg,
        } => {
            let path = dir.join(file);
            let name = path.display().to_string();
            let (v, faces) = read_mesh(&path).map_err(|e| format!("{name}: {e}"))?;
            let mut t = Vec::with_capacity(faces.len());
            for (k, f) in faces.iter().enumerate() {
                if f.len() < 3 {
                    return Err(format!(
                        "{name}: face {k} has {} corners, fewer than 3",
                        f.len()
                    ));
                }
                // A polygon is cut into a fan of triangles from its first corner.
                t.extend((1..f.len() - 1).map(|j| [f[0], f[j], f[j + 1]]));
            }
            (v, t, *radius, smooth(smooth_deg)?, name)
        }
        ShapeDef::ElevationRaster {
            file,
            radius,
            smooth_deg,
        } => {
            let path = dir.join(file);
            let name = path.display().to_string();
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{name}: cannot read: {e}"))?;
            let grid = read_ascii_grid(&text).map_err(|e| format!("{name}: {e}"))?;
            let (v, t) = grid.triangles();
            (v, t, *radius, smooth(smooth_deg)?, name)
        }
        ShapeDef::UndulatedRaster {
            length,
            width,
            cell,
            amplitude,
            wavelength,
            along,
            radius,
            smooth_deg,
        } => {
            let grid = undulated(*length, *width, *cell, *amplitude, *wavelength, *along)?;
            let (v, t) = grid.triangles();
            (v, t, *radius, smooth(smooth_deg)?, "UndulatedRaster".into())
        }
        _ => return Err("not a terrain shape".into()),
    };
    Terrain::new(vertices, &triangles, radius, angle).map_err(|e| format!("{name}: {e}"))
}

/// A regular grid of elevations: `values[row * cols + col]` (m; `None`: no data), row 0 at the
/// smallest z (the north edge of a raster file), column 0 at the smallest x.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Columns and rows.
    pub cols: usize,
    /// See `cols`.
    pub rows: usize,
    /// x and z (m) of the centre of cell (0, 0).
    pub origin: (f64, f64),
    /// Spacing of the cell centres (m).
    pub cell: f64,
    /// Elevations (m).
    pub values: Vec<Option<f64>>,
}

impl Grid {
    /// The grid's nodes as vertices (x, elevation, z) and its squares as two triangles each,
    /// counter-clockwise seen from +y; no-data nodes are left out.
    pub fn triangles(&self) -> (Vec<Vector>, Vec<[u32; 3]>) {
        let mut index = vec![u32::MAX; self.values.len()];
        let mut vertices = Vec::new();
        for (k, v) in self.values.iter().enumerate() {
            if let Some(h) = v {
                let (r, c) = (k / self.cols, k % self.cols);
                index[k] = vertices.len() as u32;
                vertices.push(Vector::new(
                    self.origin.0 + c as f64 * self.cell,
                    *h,
                    self.origin.1 + r as f64 * self.cell,
                ));
            }
        }
        let mut triangles = Vec::new();
        for r in 0..self.rows.saturating_sub(1) {
            for c in 0..self.cols.saturating_sub(1) {
                let at = |dr: usize, dc: usize| index[(r + dr) * self.cols + c + dc];
                let (p00, p10, p01, p11) = (at(0, 0), at(0, 1), at(1, 0), at(1, 1));
                if [p00, p10, p01, p11].contains(&u32::MAX) {
                    continue;
                }
                // x along the columns, z along the rows: (p00, p01, p10) faces +y.
                triangles.push([p00, p01, p10]);
                triangles.push([p10, p01, p11]);
            }
        }
        (vertices, triangles)
    }
}

/// The generated undulated raster: a `length` x `width` board (m, along x and z, centred on the
/// origin, each rounded to whole cells) of square cells of `cell` (m), its elevation `amplitude sin(2 pi s / wavelength)` (m) where
/// `s` is x or z (`along`).
pub fn undulated(
    length: f64,
    width: f64,
    cell: f64,
    amplitude: f64,
    wavelength: f64,
    along: UndulationAxis,
) -> Result<Grid, String> {
    for (name, v) in [
        ("length", length),
        ("width", width),
        ("cell", cell),
        ("wavelength", wavelength),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("UndulatedRaster: {name} must be > 0 m, got {v}"));
        }
    }
    if !amplitude.is_finite() {
        return Err(format!(
            "UndulatedRaster: amplitude must be finite, got {amplitude}"
        ));
    }
    let (cols, rows) = (
        (length / cell).round() as usize + 1,
        (width / cell).round() as usize + 1,
    );
    if cols < 2 || rows < 2 || cols.saturating_mul(rows) > 50_000_000 {
        return Err(format!(
            "UndulatedRaster: {cols} x {rows} nodes; the cell must fit at least once in the \
             length and the width, and the grid hold at most 5e7 nodes"
        ));
    }
    // Square cells of `cell`: the length and width are rounded to whole cells.
    let (l, w) = ((cols - 1) as f64 * cell, (rows - 1) as f64 * cell);
    let k = 2.0 * std::f64::consts::PI / wavelength;
    let mut values = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let s = match along {
                UndulationAxis::X => -0.5 * l + c as f64 * cell,
                UndulationAxis::Z => -0.5 * w + r as f64 * cell,
            };
            values.push(Some(amplitude * (k * s).sin()));
        }
    }
    Ok(Grid {
        cols,
        rows,
        origin: (-0.5 * l, -0.5 * w),
        cell,
        values,
    })
}

/// Reads an ESRI ASCII grid: the header (`ncols`, `nrows`, `xllcorner` or `xllcenter`,
/// `yllcorner` or `yllcenter`, `cellsize`, optionally `NODATA_value`, in any case) and `nrows`
/// rows of `ncols` elevations (m), the first row northmost. North is -z in the terrain's frame.
pub fn read_ascii_grid(text: &str) -> Result<Grid, String> {
    let mut lines = text.lines().enumerate().peekable();
    let (mut ncols, mut nrows, mut x, mut y, mut cell, mut nodata) =
        (None, None, None, None, None, None);
    let mut corner = (true, true);
    while let Some(&(n, line)) = lines.peek() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else {
            lines.next();
            continue;
        };
        let key = key.to_ascii_lowercase();
        if key.parse::<f64>().is_ok() || key == "nan" {
            break; // the first row of values
        }
        let value = words
            .next()
            .ok_or(format!("line {}: `{key}` has no value", n + 1))?;
        let number = value
            .parse::<f64>()
            .map_err(|_| format!("line {}: `{key}` must be a number, got `{value}`", n + 1))?;
        let count = || -> Result<usize, String> {
            if number >= 1.0 && number.fract() == 0.0 {
                Ok(number as usize)
            } else {
                Err(format!(
                    "line {}: `{key}` must be a whole number >= 1, got {value}",
                    n + 1
                ))
            }
        };
        match key.as_str() {
            "ncols" => ncols = Some(count()?),
            "nrows" => nrows = Some(count()?),
            "xllcorner" | "xllcenter" => {
                corner.0 = key == "xllcorner";
                x = Some(number);
            }
            "yllcorner" | "yllcenter" => {
                corner.1 = key == "yllcorner";
                y = Some(number);
            }
            "cellsize" => cell = Some(number),
            "nodata_value" => nodata = Some(number),
            _ => {
                return Err(format!(
                    "line {}: unknown header `{key}`; expected ncols, nrows, xllcorner, \
                     yllcorner, cellsize, NODATA_value",
                    n + 1
                ))
            }
        }
        lines.next();
    }
    let missing = |what: &str| format!("the header has no `{what}`");
    let (cols, rows) = (
        ncols.ok_or(missing("ncols"))?,
        nrows.ok_or(missing("nrows"))?,
    );
    let (x, y) = (
        x.ok_or(missing("xllcorner"))?,
        y.ok_or(missing("yllcorner"))?,
    );
    let cell = cell.ok_or(missing("cellsize"))?;
    if !(cell.is_finite() && cell > 0.0 && x.is_finite() && y.is_finite()) {
        return Err(format!(
            "cellsize must be > 0 m and the corner finite, got {cell} at ({x}, {y})"
        ));
    }
    if cols < 2 || rows < 2 || cols.saturating_mul(rows) > 50_000_000 {
        return Err(format!(
            "{cols} x {rows} cells: at least 2 x 2 and at most 5e7 are read"
        ));
    }
    let mut values = Vec::with_capacity(cols * rows);
    let mut last = 0;
    for (n, line) in lines {
        last = n + 1;
        for word in line.split_whitespace() {
            let v: f64 = word.parse().map_err(|_| {
                format!(
                    "line {}: an elevation must be a number, got `{word}`",
                    n + 1
                )
            })?;
            if nodata == Some(v) {
                values.push(None);
            } else if !v.is_finite() {
                return Err(format!("line {}: elevation `{word}` is not finite", n + 1));
            } else {
                values.push(Some(v));
            }
        }
    }
    if values.len() != cols * rows {
        return Err(format!(
            "line {last}: {} elevations read, the header announces {rows} rows of {cols}",
            values.len()
        ));
    }
    // Cell centres: east along x; the first row is the northmost, at the smallest z (z south).
    let x0 = x + if corner.0 { 0.5 * cell } else { 0.0 };
    let y0 = y + if corner.1 { 0.5 * cell } else { 0.0 };
    let north = y0 + (rows - 1) as f64 * cell;
    Ok(Grid {
        cols,
        rows,
        origin: (x0, -north),
        cell,
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: &str = "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\n\
                        NODATA_value -9999\n1 2 3\n4 5 -9999\n";

    #[test]
    fn an_ascii_grid_becomes_triangles_facing_up() {
        let g = read_ascii_grid(GRID).unwrap();
        assert_eq!((g.cols, g.rows, g.cell), (3, 2, 0.5));
        // Cell centres: x east from 10.25; the first row is the north one, at z = -(20.75).
        assert_eq!(g.origin, (10.25, -20.75));
        let (v, t) = g.triangles();
        assert_eq!(v.len(), 5); // one no-data node left out
        assert_eq!(t.len(), 2); // the square with it left out
        for tri in &t {
            let [a, b, c] = tri.map(|i| v[i as usize]);
            assert!((b - a).cross(&(c - a)).y > 0.0, "faces +y");
        }
        // The northmost row's first value at the smallest z.
        assert_eq!(v[0], Vector::new(10.25, 1.0, -20.75));
    }

    #[test]
    fn bad_grids_are_refused_with_their_line() {
        let short = GRID.replace("4 5 -9999", "4 5");
        assert!(read_ascii_grid(&short)
            .unwrap_err()
            .contains("5 elevations read"));
        let word = GRID.replace("4 5", "4 x");
        assert!(read_ascii_grid(&word).unwrap_err().starts_with("line 8:"));
        let header = GRID.replace("cellsize", "cellsise");
        assert!(read_ascii_grid(&header)
            .unwrap_err()
            .contains("line 5: unknown header"));
        let inf = GRID.replace("4 5", "4 inf");
        assert!(read_ascii_grid(&inf).unwrap_err().contains("not finite"));
    }
}
