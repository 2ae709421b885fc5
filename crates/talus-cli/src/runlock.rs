//! The lock of a run folder: `talus.lock` holds the process id of the run writing into the
//! folder, so that a second run into it is refused instead of mixing its files with the first
//! one's. A lock left by a process that no longer runs (killed) is taken over with a warning,
//! and the files that process was still writing (`NAME.PID-K.tmp`, the temporaries of
//! `talus_core::output::write_atomic`, never renamed) are removed.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file's name in a run folder.
pub const LOCK_FILE: &str = "talus.lock";

/// A held lock; dropping it removes the file.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
}

/// Whether process `pid` runs on this machine (Linux: its /proc entry; elsewhere it is assumed
/// to run, and the message says how to remove a stale lock).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if !proc.is_dir() {
        return true;
    }
    proc.join(pid.to_string()).exists()
}

/// Removes, below `dir`, the temporaries that process `pid` left unfinished (named
/// `NAME.PID-K.tmp` by `write_atomic`); how many.
fn remove_temporaries(dir: &Path, pid: u32) -> usize {
    let mark = format!(".{pid}-");
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            removed += remove_temporaries(&path, pid);
        } else if name.ends_with(".tmp")
            && name.contains(&mark)
            && std::fs::remove_file(&path).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

impl RunLock {
    /// Takes the lock of `dir`, or says which process holds it.
    pub fn take(dir: &Path) -> Result<RunLock, String> {
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    writeln!(f, "{me}").map_err(|e| format!("{}: {e}", path.display()))?;
                    return Ok(RunLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder: Option<u32> = text.trim().parse().ok();
                    match holder {
                        Some(pid) if alive(pid) => {
                            return Err(format!(
                                "{} is in use by the talus run of process {pid} (lock {}); \
                                 wait for it, or write into another folder with --out",
                                dir.display(),
                                path.display()
                            ))
                        }
                        _ => {
                            // What it was writing when it stopped: never renamed into place.
                            let left = holder.map_or(0, |pid| remove_temporaries(dir, pid));
                            eprintln!(
                                "talus: warning: {} was left by process {} that no longer \
                                 runs: taking the folder over{}",
                                path.display(),
                                holder.map_or("?".into(), |p| p.to_string()),
                                if left > 0 {
                                    format!(" ({left} unfinished file(s) it left removed)")
                                } else {
                                    String::new()
                                }
                            );
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => return Err(format!("cannot lock {}: {e}", path.display())),
            }
        }
        Err(format!(
            "cannot lock {}: it keeps being taken",
            path.display()
        ))
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_refuses_a_second_run_and_a_dead_ones_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("talus-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lock = RunLock::take(&dir).unwrap();
        let err = RunLock::take(&dir).unwrap_err();
        assert!(err.contains(&std::process::id().to_string()), "{err}");
        drop(lock);
        assert!(!dir.join(LOCK_FILE).exists());
        // No process has a pid above the kernel's maximum (2^22). Its unfinished writes go
        // with its lock; another process's stay.
        std::fs::write(dir.join(LOCK_FILE), "4294967\n").unwrap();
        std::fs::create_dir_all(dir.join("frames")).unwrap();
        let (dead, other) = (
            dir.join("frames/frame-00060.csv.4294967-47.tmp"),
            dir.join("frames/frame-00060.csv.4294968-1.tmp"),
        );
        std::fs::write(&dead, "half a frame").unwrap();
        std::fs::write(&other, "another's").unwrap();
        let lock = RunLock::take(&dir).unwrap();
        assert!(!dead.exists() && other.exists());
        drop(lock);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
