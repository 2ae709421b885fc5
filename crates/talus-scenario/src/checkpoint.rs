//! Checkpoint files: a [`Snapshot`] as JSON, written atomically, with a checksum.
//!
//! The format is plain JSON so that a packing can be read by any tool or handed to another DEM
//! code: see `docs/checkpoint.md`. Floats are written with the shortest representation that
//! reads back to the same bits, which makes restarts bit-identical. The last member,
//! `"checksum"`, is the CRC-32 of every byte before it (the object without it, closed by `}`):
//! a damaged file is refused; a file without one (from another tool) is read as it is.

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;
use talus_core::output::write_atomic_with;
use talus_core::snapshot::Snapshot;

/// The member that closes every checkpoint written here.
const MEMBER: &[u8] = b",\"checksum\":\"";

/// A writer that passes everything on but its last byte, and hashes everything.
struct HoldBack<'a> {
    inner: &'a mut dyn Write,
    last: Option<u8>,
    crc: crc32fast::Hasher,
}

impl Write for HoldBack<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let Some((&tail, head)) = buf.split_last() else {
            return Ok(0);
        };
        if let Some(b) = self.last.take() {
            self.inner.write_all(&[b])?;
        }
        self.inner.write_all(head)?;
        self.last = Some(tail);
        self.crc.update(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `snap` to `path` (streamed through a temporary file and a rename), its checksum last.
pub fn write(path: &Path, snap: &Snapshot) -> Result<(), String> {
    write_atomic_with(path, |w| {
        let mut h = HoldBack {
            inner: w,
            last: None,
            crc: crc32fast::Hasher::new(),
        };
        serde_json::to_writer(&mut h, snap).map_err(std::io::Error::other)?;
        // The object's closing brace is held back: the checksum member goes before it.
        let crc = h.crc.finalize();
        w.write_all(MEMBER)?;
        write!(w, "{crc:08x}\"}}")
    })
    .map_err(|e| format!("cannot write the checkpoint {e}"))
}

/// The checksum a file states and the CRC-32 of what it covers; `None` without a checksum.
/// The checksum a checkpoint states (`None` if its member is not 8 hexadecimal digits) and the
/// one of its content; `None` for a checkpoint without one.
fn checksums(path: &Path) -> std::io::Result<Option<(Option<u32>, u32)>> {
    let mut f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    // `,"checksum":"xxxxxxxx"}` and maybe a newline or two.
    let tail_len = len.min(MEMBER.len() as u64 + 12);
    f.seek(SeekFrom::Start(len - tail_len))?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail)?;
    let Some(at) = tail.windows(MEMBER.len()).rposition(|w| w == MEMBER) else {
        return Ok(None);
    };
    let rest = &tail[at + MEMBER.len()..];
    let hex = std::str::from_utf8(rest.get(..8).unwrap_or_default()).unwrap_or_default();
    let stated = u32::from_str_radix(hex, 16).ok();
    let covered = len - tail_len + at as u64;
    f.seek(SeekFrom::Start(0))?;
    let mut crc = crc32fast::Hasher::new();
    let mut left = covered;
    let mut buf = vec![0u8; 1 << 16];
    while left > 0 {
        let n = (buf.len() as u64).min(left) as usize;
        f.read_exact(&mut buf[..n])?;
        crc.update(&buf[..n]);
        left -= n as u64;
    }
    crc.update(b"}");
    Ok(Some((stated, crc.finalize())))
}

/// Reads a checkpoint (streamed: the text is never held whole), with an error naming the file,
/// line and column; a checkpoint whose checksum does not match its content is refused, and so
/// is one whose numbers or indices are out of their domain (see `talus_core::snapcheck`).
pub fn read(path: &Path) -> Result<Snapshot, String> {
    let cannot = |e: std::io::Error| format!("{}: cannot read: {e}", path.display());
    if let Some((stated, found)) = checksums(path).map_err(cannot)? {
        let Some(stated) = stated else {
            return Err(format!(
                "{}: damaged checkpoint: its `checksum` member is not 8 hexadecimal digits",
                path.display()
            ));
        };
        if stated != found {
            return Err(format!(
                "{}: damaged checkpoint: its checksum does not match its content (stated \
                 {stated:08x}, computed {found:08x}); an edited file is read once its \
                 `checksum` member is removed",
                path.display()
            ));
        }
    }
    let file = std::fs::File::open(path).map_err(cannot)?;
    let snap: Snapshot = serde_json::from_reader(std::io::BufReader::new(file)).map_err(|e| {
        format!(
            "{}:{}:{}: not a talus checkpoint: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    talus_core::snapcheck::check_snapshot(&snap).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(snap)
}
