//! The CSV files that talus writes (energy, front, slices, frames and their index, sweep
//! tables, calibration trajectories), read back as typed rows: each file kind declares a serde
//! `Deserialize` struct whose fields are named as its columns, and [`parse`] or [`read`] turn
//! the text into those rows on the `csv` crate.
//!
//! A file is refused with an error that names it, the line and, where it applies, the field
//! (1-based, as an editor shows them) and what was expected: a header other than the file
//! kind's, a row with too few or too many fields, a field that is not a number, a NaN or an
//! infinity where only finite values make sense, and a last row without its end of line (the
//! file was cut while being written: every writer of talus ends each row with one).
//!
//! This is a crate of its own, below the report, the calibration and the observers alike
//! (it depends only on `csv` and `serde`), so that each of them reads with it and none has to
//! depend on another for it.

pub use csv;
use serde::de::DeserializeOwned;
use std::path::Path;

/// What a file must satisfy besides the shape of its rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Expect<'a> {
    /// The exact header (column names joined by commas), where the file kind has a fixed one.
    pub header: Option<&'a str>,
    /// Refuse NaN and infinities in any field (energies; a front velocity not yet known is NaN
    /// and the end slices of `slices.csv` reach to infinity, so those files allow them).
    pub finite: bool,
}

/// The rows of a file, with the header and the line of each row (1-based, the header is 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Table<T> {
    /// The column names, trimmed.
    pub header: Vec<String>,
    /// The rows, in file order.
    pub rows: Vec<T>,
    /// The line of each row in the file.
    pub lines: Vec<u64>,
}

/// Parses `text`, the contents of the CSV file `what` (a path, for the errors), into rows of
/// type `T`, matched to the columns by name (fields are trimmed; empty lines are skipped).
pub fn parse<T: DeserializeOwned>(
    text: &str,
    what: &str,
    expect: Expect,
) -> Result<Table<T>, String> {
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(format!(
            "{what}: line {}: the last row is cut short (no end of line): the file was truncated",
            text.lines().count()
        ));
    }
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    // The csv crate does not count the empty lines it skips: lines are counted here from the
    // byte offsets, in one pass over the text.
    let mut lines = LineCounter::new(text);
    let header = reader
        .headers()
        .map_err(|e| describe(what, &e, None, &mut lines))?
        .clone();
    if let Some(want) = expect.header {
        let got = header.iter().collect::<Vec<_>>().join(",");
        if got != want {
            return Err(format!("{what}: header `{got}`, expected `{want}`"));
        }
    }
    let mut table = Table {
        header: header.iter().map(str::to_string).collect(),
        rows: Vec::new(),
        lines: Vec::new(),
    };
    for record in reader.records() {
        let record = record.map_err(|e| describe(what, &e, None, &mut lines))?;
        let line = lines.line_at(record.position().map_or(0, |p| p.byte()));
        if expect.finite {
            for (k, field) in record.iter().enumerate() {
                if let Ok(x) = field.parse::<f64>() {
                    if !x.is_finite() {
                        return Err(format!(
                            "{what}: line {line}, field {}: {x} is not a finite number",
                            k + 1
                        ));
                    }
                }
            }
        }
        let row = record
            .deserialize(Some(&header))
            .map_err(|e| describe(what, &e, Some(&record), &mut lines))?;
        table.rows.push(row);
        table.lines.push(line);
    }
    Ok(table)
}

/// The records of a CSV text without a fixed header (files made by other programs, such as
/// tracked trajectories), each with its line: fields trimmed, any number of fields per record
/// (the caller says what it expects), empty lines and, with `comment`, the lines that begin
/// with that byte skipped. Deserialize each with `record.deserialize::<T>(None)` (by position).
pub fn records(
    text: &str,
    what: &str,
    comment: Option<u8>,
) -> Result<Vec<(u64, csv::StringRecord)>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(comment)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut lines = LineCounter::new(text);
    lines.comment = comment;
    let mut out = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| describe(what, &e, None, &mut lines))?;
        let line = lines.line_at(record.position().map_or(0, |p| p.byte()));
        out.push((line, record));
    }
    Ok(out)
}

/// Reads the CSV file at `path` into rows of type `T` (see [`parse`]).
pub fn read<T: DeserializeOwned>(path: &Path, expect: Expect) -> Result<Table<T>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse(&text, &path.display().to_string(), expect)
}

/// The 1-based line of byte offsets of a text, asked in increasing order.
struct LineCounter<'a> {
    text: &'a [u8],
    byte: usize,
    line: u64,
    /// The byte that begins a comment line, if the reader skips them.
    comment: Option<u8>,
}

impl<'a> LineCounter<'a> {
    fn new(text: &'a str) -> Self {
        LineCounter {
            text: text.as_bytes(),
            byte: 0,
            line: 1,
            comment: None,
        }
    }

    fn line_at(&mut self, byte: u64) -> u64 {
        let mut end = (byte as usize).min(self.text.len());
        // A record's offset is where the reader began, before the empty (and comment) lines it
        // skipped.
        loop {
            while end < self.text.len() && matches!(self.text[end], b'\n' | b'\r') {
                end += 1;
            }
            if end < self.text.len() && Some(self.text[end]) == self.comment {
                end += self.text[end..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .unwrap_or(self.text.len() - end);
                continue;
            }
            break;
        }
        if end < self.byte {
            self.byte = 0;
            self.line = 1;
        }
        self.line += self.text[self.byte..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        self.byte = end;
        self.line
    }
}

/// The message of a csv error in the words of the file: line, field, what was expected.
fn describe(
    what: &str,
    e: &csv::Error,
    record: Option<&csv::StringRecord>,
    lines: &mut LineCounter,
) -> String {
    let line = lines.line_at(e.position().map_or(0, |p| p.byte()));
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{what}: line {line}: {len} fields, expected {expected_len}"),
        csv::ErrorKind::Deserialize { err, .. } => {
            let field = err.field().map(|f| f as usize);
            let text = field.and_then(|f| record.and_then(|r| r.get(f)));
            match (field, text, err.kind()) {
                (
                    Some(f),
                    Some(t),
                    csv::DeserializeErrorKind::ParseFloat(_)
                    | csv::DeserializeErrorKind::ParseInt(_),
                ) => {
                    let what_kind = match err.kind() {
                        csv::DeserializeErrorKind::ParseInt(_) => "a whole number",
                        _ => "a number",
                    };
                    format!(
                        "{what}: line {line}, field {}: `{t}` is not {what_kind}",
                        f + 1
                    )
                }
                (Some(f), _, k) => format!("{what}: line {line}, field {}: {k}", f + 1),
                (None, _, k) => format!("{what}: line {line}: {k}"),
            }
        }
        _ => format!("{what}: line {line}: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(serde::Deserialize, Debug, PartialEq)]
    struct Row {
        time_s: f64,
        id: u32,
    }

    #[derive(serde::Deserialize, Debug, PartialEq)]
    struct Open {
        time_s: f64,
        #[serde(flatten)]
        rest: BTreeMap<String, f64>,
    }

    #[test]
    fn rows_are_typed_and_errors_name_the_line_and_field() {
        let t: Table<Row> =
            parse("time_s,id\n0.5, 3\n\n1e-3,4\n", "f.csv", Expect::default()).unwrap();
        assert_eq!(
            t.rows,
            vec![
                Row { time_s: 0.5, id: 3 },
                Row {
                    time_s: 1e-3,
                    id: 4
                }
            ]
        );
        assert_eq!(t.lines, vec![2, 4]);
        let e = parse::<Row>("time_s,id\n0.5,3\n0.1,x\n", "f.csv", Expect::default()).unwrap_err();
        assert_eq!(e, "f.csv: line 3, field 2: `x` is not a whole number");
        let e = parse::<Row>("time_s,id\nabc,3\n", "f.csv", Expect::default()).unwrap_err();
        assert_eq!(e, "f.csv: line 2, field 1: `abc` is not a number");
        let e = parse::<Row>("time_s,id\n0.5\n", "f.csv", Expect::default()).unwrap_err();
        assert_eq!(e, "f.csv: line 2: 1 fields, expected 2");
        let e = parse::<Row>("time_s,id\n0.5,3\n0.6,", "f.csv", Expect::default()).unwrap_err();
        assert!(e.contains("line 3") && e.contains("cut short"), "{e}");
        let strict = Expect {
            header: Some("time_s,id"),
            finite: true,
        };
        let e = parse::<Row>("time_s,ids\n0.5,3\n", "f.csv", strict).unwrap_err();
        assert_eq!(e, "f.csv: header `time_s,ids`, expected `time_s,id`");
        let e = parse::<Row>("time_s,id\nNaN,3\n", "f.csv", strict).unwrap_err();
        assert_eq!(e, "f.csv: line 2, field 1: NaN is not a finite number");
        // Without `finite`, a NaN is a value.
        let t: Table<Row> = parse("time_s,id\nNaN,3\n", "f.csv", Expect::default()).unwrap();
        assert!(t.rows[0].time_s.is_nan());
    }

    #[test]
    fn records_skip_comments_and_keep_their_lines() {
        let text = "# made by hand\ntime,point\n\n0.1, 3\n# a note\n0.2,4,5\n";
        let r = records(text, "t.csv", Some(b'#')).unwrap();
        let lines: Vec<u64> = r.iter().map(|(l, _)| *l).collect();
        assert_eq!(lines, vec![2, 4, 6]);
        assert_eq!(r[1].1.get(1), Some("3"));
        assert_eq!(r[2].1.len(), 3);
        let (t, p): (f64, u32) = r[1].1.deserialize(None).unwrap();
        assert_eq!((t, p), (0.1, 3));
    }

    #[test]
    fn columns_beyond_the_fixed_ones_are_read_by_name() {
        let t: Table<Open> =
            parse("time_s,a_J,b_J\n0,1.5,-2\n", "e.csv", Expect::default()).unwrap();
        assert_eq!(t.rows[0].rest["a_J"], 1.5);
        assert_eq!(t.rows[0].rest["b_J"], -2.0);
        let e = parse::<Open>("time_s,a_J\n0,zz\n", "e.csv", Expect::default()).unwrap_err();
        assert!(e.contains("e.csv: line 2"), "{e}");
    }
}
