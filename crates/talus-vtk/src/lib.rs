//! The VTK writer shared by the observers that write files for ParaView (`vtk`, `fields`).
//!
//! By default a data set is written as a VTK XML file with binary arrays compressed by zlib
//! (`.vtu` for the bodies' cells, `.vti` for a grid of points), which ParaView reads several
//! times faster than text and which takes a fraction of the disk; on request
//! ([`Format::LegacyAscii`]) it is written as a legacy ASCII `.vtk` file that a person can read.
//! Both go through the `vtkio` crate. A [`Series`] lists the files of a run with their times in
//! a `.pvd` collection, so that ParaView opens them as one time series.

mod format;
mod grid;
mod mesh;
mod series;

pub use format::{Format, FORMAT_PARAM};
pub use grid::PointGrid;
pub use mesh::CellMesh;
pub use series::Series;

/// The `vtkio` crate, for readers of the files (tests).
pub use vtkio;

/// An I/O error that says which file `vtkio` failed to write and why.
fn vtk_error(path: &std::path::Path, e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(format!("{}: {e}", path.display()))
}
