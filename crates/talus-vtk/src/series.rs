//! A `.pvd` collection: the files of a time series with their simulated times. vtkio has no
//! collection type, so this module writes the few lines itself and reads them with quick-xml.

use quick_xml::events::Event;
use std::fmt::Write;
use std::path::Path;
use talus_core::output::write_atomic;
use talus_core::Real;

/// The files of a time series, in the order written, each with its time (s) and its path
/// relative to the folder of the `.pvd` file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    entries: Vec<(Real, String)>,
}

impl Series {
    /// Adds the file `file` (relative to the `.pvd` file's folder) at time `time` (s).
    pub fn push(&mut self, time: Real, file: String) {
        self.entries.push((time, file));
    }

    /// The entries: time (s) and relative file name.
    pub fn entries(&self) -> &[(Real, String)] {
        &self.entries
    }

    /// The collection as `.pvd` XML text. Times are written in Rust's shortest round-trip form,
    /// so they read back as the same binary64 value.
    pub fn pvd_text(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(s, "<DataSet timestep=\"{t}\" file=\"{f}\"/>");
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }

    /// Keeps the entries up to time `time` (s) and drops the later ones (a resumed run drops
    /// what the interrupted run wrote after its checkpoint).
    pub fn truncate_after(&mut self, time: Real) {
        self.entries.retain(|(t, _)| *t <= time);
    }

    /// Reads the `.pvd` file at `path`: every `DataSet` element's `timestep` and `file`, in
    /// order. A malformed file or entry is an error that names the file and the entry.
    pub fn read(path: &Path) -> std::io::Result<Series> {
        let fail = |what: String| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("{}: {what}", path.display()),
            )
        };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        let mut reader = quick_xml::Reader::from_str(&text);
        let mut series = Series::default();
        loop {
            let at = reader.buffer_position();
            match reader.read_event() {
                Ok(Event::Eof) => return Ok(series),
                Ok(Event::Empty(e) | Event::Start(e)) if e.name().as_ref() == b"DataSet" => {
                    let k = series.entries.len() + 1;
                    let attr = |name: &str| -> std::io::Result<String> {
                        match e.try_get_attribute(name) {
                            Ok(Some(a)) => a
                                .unescape_value()
                                .map(|v| v.into_owned())
                                .map_err(|err| fail(format!("DataSet {k}: `{name}`: {err}"))),
                            Ok(None) => Err(fail(format!(
                                "DataSet {k} (byte {at}) has no `{name}` attribute"
                            ))),
                            Err(err) => Err(fail(format!("DataSet {k} (byte {at}): {err}"))),
                        }
                    };
                    let t = attr("timestep")?;
                    let time: Real = t.trim().parse().map_err(|_| {
                        fail(format!(
                            "DataSet {k}: timestep `{t}` is not a number (expected a time in s)"
                        ))
                    })?;
                    series.entries.push((time, attr("file")?));
                }
                Ok(_) => {}
                Err(e) => return Err(fail(format!("byte {at}: {e}"))),
            }
        }
    }

    /// The series of a resumed run: the `.pvd` at `path` cut to its first `frames` entries
    /// (what the interrupted run had listed at its checkpoint), the files of the later entries
    /// removed and the `.pvd` rewritten; `None` if it is missing, unreadable or lists fewer
    /// (not that run's series).
    pub fn resume(path: &Path, frames: usize) -> std::io::Result<Option<Series>> {
        let Ok(mut series) = Series::read(path) else {
            return Ok(None);
        };
        if series.entries.len() < frames {
            return Ok(None);
        }
        let dir = path.parent().unwrap_or(Path::new(""));
        for (_, file) in series.entries.drain(frames..) {
            let _ = std::fs::remove_file(dir.join(file));
        }
        series.write(path)?;
        Ok(Some(series))
    }

    /// What a checkpoint keeps of an observer writing this series every interval: its next
    /// writing time `next` (s) and how many files the series lists ([`Series::resume_saved`]
    /// reads it back).
    pub fn save(&self, next: Real) -> Option<talus_core::serde_json::Value> {
        talus_core::serde_json::to_value((next, self.entries.len())).ok()
    }

    /// The series at `pvd` and the next writing time (s) of a resumed run, from what
    /// [`Series::save`] kept; `None` if nothing was kept or the files are not that run's
    /// (see [`Series::resume`]).
    pub fn resume_saved(
        pvd: &Path,
        saved: Option<&talus_core::serde_json::Value>,
    ) -> std::io::Result<Option<(Series, Real)>> {
        let Some((next, frames)) = talus_core::observer::read_saved::<(Real, usize)>(saved) else {
            return Ok(None);
        };
        Ok(Series::resume(pvd, frames)?.map(|s| (s, next)))
    }

    /// Writes the collection to `path` (atomically: a reader never sees a torn list).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.pvd_text().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A written series reads back entry for entry, times bit for bit (shortest round-trip
    /// printing), and a malformed entry is refused with its number.
    #[test]
    fn series_reads_back_and_refuses_bad_entries() {
        let dir = std::env::temp_dir().join(format!("talus-vtk-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.pvd");
        let mut s = Series::default();
        for (k, t) in [0.0, 0.1, 0.30000000000000004, 1.0 / 3.0]
            .iter()
            .enumerate()
        {
            s.push(*t, format!("vtk/f-{k}.vtu"));
        }
        s.write(&path).unwrap();
        let back = Series::read(&path).unwrap();
        assert_eq!(back, s);
        let mut cut = back.clone();
        cut.truncate_after(0.1);
        assert_eq!(cut.entries().len(), 2);
        std::fs::write(
            &path,
            s.pvd_text().replace("timestep=\"0.1\"", "timestep=\"x\""),
        )
        .unwrap();
        let e = Series::read(&path).unwrap_err().to_string();
        assert!(
            e.contains("s.pvd") && e.contains("DataSet 2") && e.contains("`x`"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
