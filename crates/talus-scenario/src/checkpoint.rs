//! Checkpoint files: a [`Snapshot`] as JSON, written atomically.
//!
//! The format is plain JSON so that a packing can be read by any tool or handed to another DEM
//! code: see `docs/checkpoint.md`. Floats are written with the shortest representation that
//! reads back to the same bits, which makes restarts bit-identical.

use std::path::Path;
use talus_core::output::write_atomic_with;
use talus_core::snapshot::Snapshot;

/// Writes `snap` to `path` (streamed through a temporary file and a rename).
pub fn write(path: &Path, snap: &Snapshot) -> Result<(), String> {
    write_atomic_with(path, |w| {
        serde_json::to_writer(w, snap).map_err(std::io::Error::other)
    })
    .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Reads a checkpoint (streamed: the text is never held whole), with an error naming the file,
/// line and column.
pub fn read(path: &Path) -> Result<Snapshot, String> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_json::from_reader(std::io::BufReader::new(file)).map_err(|e| {
        format!(
            "{}:{}:{}: not a talus checkpoint: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })
}
