//! A mesh of polygons and isolated vertices with data per cell: an unstructured grid, written
//! as `.vtu` (XML) or legacy `.vtk`.

use crate::format::ZLIB_LEVEL;
use crate::{vtk_error, Format};
use std::path::{Path, PathBuf};
use talus_core::output::write_atomic_with;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version,
    VertexNumbers, Vtk,
};
use vtkio::xml::Compressor;

/// Points (m, world frame), cells that join them (polygons, or single vertices) and named
/// scalars with one value per cell.
///
/// Points are stored in single precision: at the scale of the device (|x| < 4 m) that resolves
/// 0.5 um or better, a thousandth of the bricks' rounding radius and finer than the 1 um of the
/// `frames` files, which are the record to measure from; in double precision the coordinates,
/// which hardly compress, would be four fifths of a file. The cell data stay double.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellMesh {
    points: Vec<f32>,
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<CellType>,
    cell_data: Vec<(String, Vec<f64>)>,
}

impl CellMesh {
    /// Adds the point `p` (m), rounded to single precision; returns its index.
    pub fn add_point(&mut self, p: [f64; 3]) -> usize {
        self.points.extend(p.map(|x| x as f32));
        self.points.len() / 3 - 1
    }

    /// Adds a cell through the points `ids` (indices returned by [`CellMesh::add_point`]): a
    /// polygon for three or more in order around it, a vertex for one.
    pub fn add_cell(&mut self, ids: impl IntoIterator<Item = usize>) {
        let before = self.connectivity.len();
        self.connectivity.extend(ids.into_iter().map(|i| i as u64));
        let n = self.connectivity.len() - before;
        self.types.push(match n {
            1 => CellType::Vertex,
            2 => CellType::Line,
            _ => CellType::Polygon,
        });
        self.offsets.push(self.connectivity.len() as u64);
    }

    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.points.len() / 3
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.types.len()
    }

    /// Sets the scalar `name` of every cell, in the order the cells were added (its unit is
    /// the caller's; say it in the observer's documentation).
    pub fn set_cell_scalar(&mut self, name: &str, values: Vec<f64>) {
        assert_eq!(
            values.len(),
            self.cell_count(),
            "one value of `{name}` per cell"
        );
        self.cell_data.push((name.to_string(), values));
    }

    fn into_vtk(self, title: &str) -> Vtk {
        let cell = self
            .cell_data
            .into_iter()
            .map(|(name, v)| Attribute::scalars(name, 1).with_data(v))
            .collect();
        Vtk {
            version: Version::Auto,
            title: title.to_string(),
            byte_order: ByteOrder::LittleEndian,
            file_path: None,
            data: DataSet::inline(UnstructuredGridPiece {
                points: self.points.into(),
                cells: Cells {
                    cell_verts: VertexNumbers::XML {
                        connectivity: self.connectivity,
                        offsets: self.offsets,
                    },
                    types: self.types,
                },
                data: Attributes {
                    point: Vec::new(),
                    cell,
                },
            }),
        }
    }

    /// Writes the mesh to `stem` with the extension of `format` (`.vtu` or `.vtk`), atomically;
    /// returns the path written. `title` is the legacy header's title line.
    pub fn write(self, stem: &Path, title: &str, format: Format) -> std::io::Result<PathBuf> {
        let path = stem.with_extension(format.extension("vtu"));
        write_vtk(self.into_vtk(title), &path, format)?;
        Ok(path)
    }
}

/// Writes `vtk` to `path` in `format`, atomically.
pub(crate) fn write_vtk(vtk: Vtk, path: &Path, format: Format) -> std::io::Result<()> {
    match format {
        Format::Xml => {
            let xml = vtk
                .try_into_xml_format(Compressor::ZLib, ZLIB_LEVEL)
                .map_err(|e| vtk_error(path, e))?;
            write_atomic_with(path, |w| xml.write(w).map_err(|e| vtk_error(path, e)))
        }
        Format::LegacyAscii => {
            let mut text = String::new();
            vtk.write_legacy_ascii(&mut text)
                .map_err(|e| vtk_error(path, e))?;
            talus_core::output::write_atomic(path, text.as_bytes())
        }
    }
}
