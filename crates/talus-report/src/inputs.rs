//! What the report reads, checked before it is used: a missing file is told apart from one that
//! cannot be read, is cut short (a last row without its end of line, a torn JSON object) or
//! holds a number that is not finite; every error names the file and the line.

use std::path::Path;

/// The text of `path`, `None` if there is no such file, an error if it cannot be read.
pub fn optional_text(path: &Path) -> Result<Option<String>, String> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

/// Checks the text of a CSV file the observers write: every row ended by an end of line (a
/// last row without one was cut while being written) and every field after the header a number,
/// finite where `finite_only` (energies; a front velocity not yet known is NaN, the end slices
/// of slices.csv reach to infinity).
pub fn check_csv(text: &str, what: &str, finite_only: bool) -> Result<(), String> {
    let lines = text.lines().count();
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(format!(
            "{what}: line {lines}: the last row is cut short (no end of line): the file was \
             truncated"
        ));
    }
    for (k, line) in text.lines().enumerate().skip(1) {
        for (c, field) in line.split(',').enumerate() {
            match field.trim().parse::<f64>() {
                Ok(x) if x.is_finite() || !finite_only => {}
                Ok(x) => {
                    return Err(format!(
                        "{what}: line {}, field {}: {x} is not a finite number",
                        k + 1,
                        c + 1
                    ))
                }
                Err(_) => {
                    return Err(format!(
                        "{what}: line {}, field {}: `{field}` is not a number",
                        k + 1,
                        c + 1
                    ))
                }
            }
        }
    }
    Ok(())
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

/// A CSV file of the run folder read by `read` after [`check_csv`]: `None` if it is missing.
pub fn optional_csv<T>(
    path: &Path,
    finite_only: bool,
    read: impl FnOnce(&str, &str) -> Result<T, String>,
) -> Result<Option<T>, String> {
    let Some(text) = optional_text(path)? else {
        return Ok(None);
    };
    let what = path.display().to_string();
    check_csv(&text, &what, finite_only)?;
    read(&text, &what).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torn_rows_and_non_finite_numbers_are_named_by_line() {
        let good = "time_s,x\n0,1.5\n0.1,2.5e-3\n";
        check_csv(good, "e.csv", true).unwrap();
        let err = check_csv("time_s,x\n0,1.5\n0.1,2.5e", "e.csv", true).unwrap_err();
        assert!(err.contains("line 3") && err.contains("cut short"), "{err}");
        let err = check_csv("time_s,x\n0,NaN\n", "e.csv", true).unwrap_err();
        assert!(
            err.contains("line 2, field 2") && err.contains("not a finite"),
            "{err}"
        );
        let err = check_csv("time_s,x\n0,abc\n", "e.csv", true).unwrap_err();
        assert!(err.contains("`abc` is not a number"), "{err}");
    }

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
