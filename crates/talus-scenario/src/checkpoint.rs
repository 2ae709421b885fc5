//! Checkpoint files: a [`Snapshot`] as JSON, written atomically.
//!
//! The format is plain JSON so that a packing can be read by any tool or handed to another DEM
//! code: see `docs/checkpoint.md`. Floats are written with the shortest representation that
//! reads back to the same bits, which makes restarts bit-identical.

use std::path::Path;
use talus_core::output::write_atomic;
use talus_core::snapshot::Snapshot;

/// Writes `snap` to `path` (through a temporary file and a rename).
pub fn write(path: &Path, snap: &Snapshot) -> Result<(), String> {
    let text = serde_json::to_string(snap)
        .map_err(|e| format!("{}: cannot encode: {e}", path.display()))?;
    write_atomic(path, text.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Reads a checkpoint, with an error naming the file, line and column.
pub fn read(path: &Path) -> Result<Snapshot, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}:{}:{}: not a talus checkpoint: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })
}
