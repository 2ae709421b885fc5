//! Output files that are always complete: written to a temporary file beside the target, flushed,
//! then renamed over it, so that a crash or Ctrl-C leaves the previous or the new version, never a
//! torn one. The temporary name holds the process id and a counter, so that two processes (or
//! two threads) writing the same file never write into one temporary file.
//!
//! A [`FileMark`] says how far a growing output had got at a checkpoint, so that a resume keeps
//! exactly that much of it.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file, sync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes to `path` atomically what `fill` writes into a buffered writer: large files (a
/// checkpoint of many bodies) are streamed, never held whole in memory.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}-{k}.tmp", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    let written = (|| {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    // Name the file: an observer's error would otherwise say only "permission denied".
    written.map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

/// How far an output that only grows (a CSV an observer appends rows to) had got: its length
/// and the CRC-32 of its text up to there. Kept in checkpoints; a resume keeps that prefix of
/// the file and appends from there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileMark {
    /// Length (bytes).
    pub bytes: u64,
    /// CRC-32 (IEEE) of those bytes.
    pub crc32: u32,
}

impl FileMark {
    /// The mark of `text`, all of it.
    pub fn of(text: &str) -> Self {
        FileMark {
            bytes: text.len() as u64,
            crc32: crc32fast::hash(text.as_bytes()),
        }
    }

    /// The text of the file at `path` up to this mark, if the file holds it (at least as long,
    /// the same bytes up to there); `None` otherwise (missing, cut shorter, or another run's).
    pub fn prefix_of(&self, path: &Path) -> Option<String> {
        let mut text = std::fs::read_to_string(path).ok()?;
        let n = usize::try_from(self.bytes).ok()?;
        if !text.is_char_boundary(n) {
            return None; // shorter than the mark, or cut inside a character
        }
        text.truncate(n);
        (crc32fast::hash(text.as_bytes()) == self.crc32).then_some(text)
    }
}
