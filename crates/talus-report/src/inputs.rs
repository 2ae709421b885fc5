//! What the report reads, checked before it is used: a missing file is told apart from one that
//! cannot be read, is cut short (a last row without its end of line, a torn JSON object) or
//! holds a number that is not finite; every error names the file and the line. CSV files are
//! read by the typed readers on `talus_csv`, which make those checks.

use std::path::Path;

/// The text of `path`, `None` if there is no such file, an error if it cannot be read.
pub fn optional_text(path: &Path) -> Result<Option<String>, String> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

/// The JSON value of `path`, `None` if there is no such file, an error naming the line and
/// column if it is not valid JSON (truncated or garbage).
pub fn optional_json(path: &Path) -> Result<Option<serde_json::Value>, String> {
    let Some(text) = optional_text(path)? else {
        return Ok(None);
    };
    serde_json::from_str(&text).map(Some).map_err(|e| {
        format!(
            "{}:{}:{}: not valid JSON ({e}){}",
            path.display(),
            e.line(),
            e.column(),
            if e.is_eof() {
                ": the file is cut short"
            } else {
                ""
            }
        )
    })
}

/// A CSV file of the run folder read by `read` (one of the typed readers on `talus_csv`, which
/// refuse torn rows, fields that are not numbers and, in energy.csv, values that are not
/// finite): `None` if it is missing.
pub fn optional_csv<T>(
    path: &Path,
    read: impl FnOnce(&str, &str) -> Result<T, String>,
) -> Result<Option<T>, String> {
    let Some(text) = optional_text(path)? else {
        return Ok(None);
    };
    read(&text, &path.display().to_string()).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_json_file_is_not_taken_for_a_missing_one() {
        let dir = std::env::temp_dir().join(format!("talus-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("summary.json");
        assert_eq!(optional_json(&p).unwrap(), None);
        std::fs::write(&p, "{\"bricks\": 5, \"dt\": 1e-").unwrap();
        let err = optional_json(&p).unwrap_err();
        assert!(
            err.contains("summary.json:1:") && err.contains("cut short"),
            "{err}"
        );
        std::fs::write(&p, "garbage").unwrap();
        assert!(optional_json(&p).unwrap_err().contains("not valid JSON"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
