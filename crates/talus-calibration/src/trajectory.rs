//! The trajectory file of an impact: the CSV of tracked points, `time,point,x,y,z` (s, the point
//! id of the RON file, m in the support's frame), grouped into frames on the film's grid and
//! checked row by row (docs/calibration.md).

use crate::format::line_of;
use crate::model::Setup;
use crate::CalibrationError;
use std::collections::BTreeMap;
use std::path::Path;
use talus_core::{Real, Vector};

/// One frame of the film: the tracked points seen at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame number counted from the first frame of the file (0 for the first).
    pub index: i64,
    /// Time (s), as in the file.
    pub time: Real,
    /// Line of the CSV where the frame starts.
    pub line: usize,
    /// The points seen.
    pub points: Vec<Observation>,
}

/// One tracked point in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Index of the point in [`Setup::markers`] (the order of the RON file's `points`).
    pub marker: usize,
    /// Measured position (m), support's frame.
    pub position: Vector,
    /// Line of the CSV.
    pub line: usize,
}

/// Frames closer than this fraction of a period to the grid count as on it.
const GRID_TOLERANCE: Real = 0.02;

/// A row of a trajectory file, by position: `time,point,x,y,z` (s, id, m).
#[derive(serde::Deserialize)]
struct TrajectoryRow {
    time: Real,
    point: u32,
    x: Real,
    y: Real,
    z: Real,
}

/// Parses and checks the CSV of tracked points. `csv` is its text and `file` its path; the frame
/// rate and the RON file (path and text) are those of the impact, for the errors that concern them.
pub fn parse_trajectory(
    csv: &str,
    file: &Path,
    setup: &Setup,
    frame_rate: Real,
    ron_file: &Path,
    ron_text: &str,
) -> Result<Vec<Frame>, CalibrationError> {
    let slot: BTreeMap<u32, usize> = setup
        .marker_ids
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    let ids = setup
        .marker_ids
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let mut frames: Vec<Frame> = Vec::new();
    let mut t0: Option<(Real, usize)> = None;
    let mut last_line = 0;
    let mut header_seen = false;
    let records = talus_csv::records(csv, &file.display().to_string(), Some(b'#'))
        .map_err(|e| CalibrationError::file(file, e))?;
    for (line, record) in records {
        let line = line as usize;
        let fields: Vec<&str> = record.iter().collect();
        let l = fields.join(",");
        if !header_seen && fields[0].chars().next().is_some_and(|c| c.is_alphabetic()) {
            let want = ["time", "point", "x", "y", "z"];
            let ok = fields.len() == 5
                && fields
                    .iter()
                    .zip(want)
                    .all(|(f, w)| f.eq_ignore_ascii_case(w));
            if !ok {
                return Err(CalibrationError::at(
                    file,
                    line,
                    format!("header `{l}`: expected `time,point,x,y,z`"),
                ));
            }
            header_seen = true;
            continue;
        }
        header_seen = true;
        if fields.len() != 5 {
            return Err(CalibrationError::at(
                file,
                line,
                format!(
                    "{} field{} where 5 are expected (time in s, point id, x, y, z in m): the file \
                     is truncated or malformed",
                    fields.len(),
                    if fields.len() == 1 { "" } else { "s" }
                ),
            ));
        }
        // The row by position; a field that does not parse is named as the old reader named it.
        let row: Result<TrajectoryRow, _> = record.deserialize(None);
        let row = match row {
            Ok(r) => r,
            Err(e) => {
                let f = match e.kind() {
                    talus_csv::csv::ErrorKind::Deserialize { err, .. } => {
                        err.field().unwrap_or(0) as usize
                    }
                    _ => 0,
                };
                let what = ["time", "point id", "x", "y", "z"][f.min(4)];
                let kind = if f == 1 {
                    "a whole number"
                } else {
                    "a finite number"
                };
                return Err(CalibrationError::at(
                    file,
                    line,
                    format!("{what} `{}` is not {kind}", fields[f.min(4)]),
                ));
            }
        };
        for (k, v) in [(0, row.time), (2, row.x), (3, row.y), (4, row.z)] {
            if !v.is_finite() {
                return Err(CalibrationError::at(
                    file,
                    line,
                    format!(
                        "{} `{}` is not a finite number",
                        ["time", "", "x", "y", "z"][k],
                        fields[k]
                    ),
                ));
            }
        }
        let (t, id) = (row.time, row.point);
        let p = Vector::new(row.x, row.y, row.z);
        let Some(&marker) = slot.get(&id) else {
            return Err(CalibrationError::at(
                file,
                line,
                format!(
                    "point id {id} is not one of the tracked vertices named in {} (ids {ids})",
                    ron_file.display()
                ),
            ));
        };
        let (origin, origin_line) = *t0.get_or_insert((t, line));
        let x = (t - origin) * frame_rate;
        let index = x.round();
        if (x - index).abs() > GRID_TOLERANCE {
            return Err(CalibrationError::at(
                file,
                line,
                format!(
                    "time {t} s is {:.3} of a frame period off the {frame_rate} frames/s grid that \
                     starts at {origin} s (line {origin_line}): the frame_rate of {} does not \
                     match the times",
                    (x - index).abs(),
                    ron_file.display()
                ),
            ));
        }
        let index = index as i64;
        match frames.last_mut() {
            Some(f) if f.index == index => {
                if f.points.iter().any(|o| o.marker == marker) {
                    return Err(CalibrationError::at(
                        file,
                        line,
                        format!("point id {id} appears twice at time {t} s"),
                    ));
                }
                f.points.push(Observation {
                    marker,
                    position: p,
                    line,
                });
            }
            Some(f) if f.index > index => {
                return Err(CalibrationError::at(
                    file,
                    line,
                    format!(
                        "time {t} s comes after {} s (line {}): rows must be in time order",
                        f.time, f.line
                    ),
                ));
            }
            _ => frames.push(Frame {
                index,
                time: t,
                line,
                points: vec![Observation {
                    marker,
                    position: p,
                    line,
                }],
            }),
        }
        last_line = line;
    }
    if frames.is_empty() {
        return Err(CalibrationError::file(
            file,
            "no data rows (expected `time,point,x,y,z` rows)",
        ));
    }
    // A file cut short ends without its newline, in a frame with fewer points than the others.
    let most = frames.iter().map(|f| f.points.len()).max().unwrap_or(0);
    let last = frames.last().expect("not empty");
    if !csv.ends_with('\n') && last.points.len() < most && frames.len() > 1 {
        return Err(CalibrationError::at(
            file,
            last_line,
            format!(
                "the file ends without a newline in the frame at {} s, which has {} of the {most} \
                 points of the other frames: it looks truncated",
                last.time,
                last.points.len()
            ),
        ));
    }
    if frames.len() >= 2 {
        let gap = frames
            .windows(2)
            .map(|w| w[1].index - w[0].index)
            .min()
            .expect("two frames");
        if gap >= 2 {
            let dt = (frames[1].time - frames[0].time)
                / (frames[1].index - frames[0].index) as Real
                * gap as Real;
            return Err(CalibrationError::at(
                ron_file,
                line_of(ron_text, &["frame_rate"]),
                format!(
                    "frame_rate {frame_rate} frames/s does not match the times of {}: consecutive \
                     frames are never less than {gap} periods apart (the times suggest {:.6} \
                     frames/s)",
                    file.display(),
                    1.0 / dt
                ),
            ));
        }
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{parse_impact_def, setup_from_def};

    const RON: &str = "Impact(\n    points: [(id: 1, vertex: 0), (id: 2, vertex: 3), (id: 3, vertex: 5)],\n    support: Board(),\n    frame_rate: 1000.0,\n)\n";

    fn parse(csv: &str) -> Result<Vec<Frame>, CalibrationError> {
        let f = Path::new("t.ron");
        let s = setup_from_def(&parse_impact_def(RON, f).unwrap(), f, RON).unwrap();
        parse_trajectory(csv, Path::new("t.csv"), &s, 1000.0, Path::new("t.ron"), RON)
    }

    #[test]
    fn frames_group_rows_and_allow_missing_points() {
        let f = parse(
            "# c\ntime,point,x,y,z\n0.010,1,0,0.1,0\n0.010,2,0,0.1,0\n0.011,3,0,0.1,0\n\
             0.013,1,0,0.1,0\n",
        )
        .unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!((f[0].index, f[0].line, f[0].points.len()), (0, 3, 2));
        assert_eq!((f[2].index, f[2].points[0].line), (3, 6));
    }

    #[test]
    fn bad_rows_name_their_line() {
        let cases = [
            ("time,point,x,y,z\n0,1,0,0,0\n0,2,0,0\n", 3, "truncated"),
            (
                "time,point,x,y,z\n0,7,0,0,0\n",
                2,
                "point id 7 is not one of",
            ),
            (
                "time,point,x,y,z\n0,1,0,0,0\n0.0013,1,0,0,0\n",
                3,
                "does not match",
            ),
            (
                "time,point,x,y,z\n0.001,1,0,0,0\n0,1,0,0,0\n",
                3,
                "time order",
            ),
            ("time,point,x,y,z\n0,1,0,0,0\n0,1,0,0,0\n", 3, "twice"),
            ("time,point,x,y,z\n0,1,a,0,0\n", 2, "not a finite number"),
            ("time,id,x,y,z\n", 1, "expected `time,point,x,y,z`"),
            (
                "time,point,x,y,z\n0,1,0,0,0\n0,2,0,0,0\n0.001,1,0,0,0",
                4,
                "truncated",
            ),
        ];
        for (csv, line, what) in cases {
            let e = parse(csv).unwrap_err();
            assert_eq!(e.line, Some(line), "{e}");
            assert!(e.message.contains(what), "{e}");
            assert!(e.to_string().starts_with(&format!("t.csv:{line}: ")), "{e}");
        }
        // A frame rate twice the film's: the RON file's frame_rate line is named.
        let e = parse("time,point,x,y,z\n0,1,0,0,0\n0.002,1,0,0,0\n0.004,1,0,0,0\n").unwrap_err();
        assert_eq!(
            (e.file.as_path(), e.line),
            (Path::new("t.ron"), Some(4)),
            "{e}"
        );
    }
}
