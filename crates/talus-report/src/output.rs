//! What the report writes into the run folder: each file written atomically and listed in the
//! order written, each figure with its caption for the document.

use std::path::{Path, PathBuf};

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The files written so far into one run folder.
pub(crate) struct Output<'a> {
    /// The run folder.
    pub(crate) dir: &'a Path,
    /// The files written, in order.
    pub(crate) files: Vec<PathBuf>,
    /// The figures drawn, in order: file name and caption.
    pub(crate) figures: Vec<(String, String)>,
}

impl<'a> Output<'a> {
    /// Nothing written yet into `dir`.
    pub(crate) fn new(dir: &'a Path) -> Self {
        Output {
            dir,
            files: Vec::new(),
            figures: Vec::new(),
        }
    }

    /// Writes the file `name` of the run folder.
    pub(crate) fn put(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let p = self.dir.join(name);
        write_atomic(&p, bytes)?;
        self.files.push(p);
        Ok(())
    }

    /// Draws the figure `name` of the run folder with `f`, and keeps its caption.
    pub(crate) fn draw(
        &mut self,
        name: &str,
        caption: String,
        f: &dyn Fn(&Path) -> std::io::Result<()>,
    ) -> Result<(), String> {
        let p = self.dir.join(name);
        f(&p).map_err(|e| format!("cannot draw {name}: {e}"))?;
        self.files.push(p);
        self.figures.push((name.to_string(), caption));
        Ok(())
    }
}
