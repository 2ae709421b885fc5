//! Output files that are always complete: written to a temporary file beside the target, flushed,
//! then renamed over it, so that a crash or Ctrl-C leaves the previous or the new version, never a
//! torn one.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file, sync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}
