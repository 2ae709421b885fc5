//! A regular grid of points with data per point: image data, written as `.vti` (XML) or
//! legacy `.vtk` (`STRUCTURED_POINTS`).

use crate::mesh::write_vtk;
use crate::Format;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, Extent, ImageDataPiece, Piece, Version, Vtk,
};

/// `dims[0] x dims[1] x dims[2]` points from `origin` (m) at steps `spacing` (m), X fastest,
/// and named scalars with one value per point in that order.
#[derive(Clone, Debug, PartialEq)]
pub struct PointGrid {
    /// Number of points along X, Y and Z.
    pub dims: [u32; 3],
    /// The first point (m). VTK image data store it in single precision.
    pub origin: [f64; 3],
    /// Distance between neighbouring points along X, Y and Z (m), single precision in the file.
    pub spacing: [f64; 3],
    point_data: Vec<(String, Vec<f64>)>,
}

impl PointGrid {
    /// A grid with no data yet.
    pub fn new(dims: [u32; 3], origin: [f64; 3], spacing: [f64; 3]) -> PointGrid {
        PointGrid {
            dims,
            origin,
            spacing,
            point_data: Vec::new(),
        }
    }

    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// Sets the scalar `name` at every point, X fastest, then Y, then Z.
    pub fn set_point_scalar(&mut self, name: &str, values: Vec<f64>) {
        assert_eq!(
            values.len(),
            self.point_count(),
            "one value of `{name}` per point"
        );
        self.point_data.push((name.to_string(), values));
    }

    /// Writes the grid to `stem` with the extension of `format` (`.vti` or `.vtk`), atomically;
    /// returns the path written. `title` is the legacy header's title line.
    pub fn write(self, stem: &Path, title: &str, format: Format) -> std::io::Result<PathBuf> {
        let path = stem.with_extension(format.extension("vti"));
        let [nx, ny, nz] = self.dims.map(|d| d as i32 - 1);
        let extent = match format {
            Format::Xml => Extent::Ranges([0..=nx, 0..=ny, 0..=nz]),
            Format::LegacyAscii => Extent::Dims(self.dims),
        };
        let point = self
            .point_data
            .into_iter()
            .map(|(name, v)| Attribute::scalars(name, 1).with_data(v))
            .collect();
        let vtk = Vtk {
            version: Version::Auto,
            title: title.to_string(),
            byte_order: ByteOrder::LittleEndian,
            file_path: None,
            data: DataSet::ImageData {
                extent: extent.clone(),
                origin: self.origin.map(|x| x as f32),
                spacing: self.spacing.map(|x| x as f32),
                meta: None,
                pieces: vec![Piece::Inline(Box::new(ImageDataPiece {
                    extent,
                    data: Attributes {
                        point,
                        cell: Vec::new(),
                    },
                }))],
            },
        };
        write_vtk(vtk, &path, format)?;
        Ok(path)
    }
}
