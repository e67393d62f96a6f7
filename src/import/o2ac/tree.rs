//! The o2ac mating file, `frames_to_mate.csv`: one mating per line,
//! `parent_frame, child_frame, roll, pitch, yaw, x, y, z, notes`, the child frame placed at the
//! offset expressed in the parent frame (notes are for people and not kept). `#` starts a comment line; cells may be expressions.

use std::path::Path;

use nalgebra::Isometry3;

use super::catalog::xyzrpy;
use super::expr;
use crate::error::{Error, Problem, Result};

/// One line of the mating file, frames still unresolved.
#[derive(Debug, Clone)]
pub struct RawMating {
    /// Where it was written (`frames_to_mate.csv:12`).
    pub place: String,
    /// Parent frame as written, e.g. `part_03_front_hole`.
    pub parent: String,
    /// Child frame as written.
    pub child: String,
    /// Pose of the child frame in the parent frame.
    pub offset: Isometry3<f64>,
}

/// Reads every mating; all malformed lines are reported at once with their line numbers.
pub fn read_matings(path: &Path) -> Result<Vec<RawMating>> {
    let file_name = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .has_headers(true)
        .from_path(path)
        .map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
    let mut out = Vec::new();
    let mut problems = Vec::new();
    for record in reader.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map(|p| p.line()).unwrap_or(0);
                problems.push(Problem::new(
                    format!("{file_name}:{line}"),
                    e.to_string(),
                    "write one mating per line: parent_frame, child_frame, roll, pitch, yaw, x, y, z, notes",
                ));
                continue;
            }
        };
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        let place = format!("{file_name}:{line}");
        if record.iter().all(|c| c.is_empty()) {
            continue;
        }
        if record.len() < 8 {
            problems.push(Problem::new(
                &place,
                format!("has {} cells, not at least 8", record.len()),
                "write parent_frame, child_frame, roll, pitch, yaw, x, y, z (and notes)",
            ));
            continue;
        }
        let mut v = [0.0; 6];
        let columns = ["roll", "pitch", "yaw", "x", "y", "z"];
        let mut ok = true;
        for k in 0..6 {
            match expr::eval(&record[k + 2]) {
                Ok(x) => v[k] = x,
                Err(e) => {
                    ok = false;
                    problems.push(Problem::new(
                        format!("{place} ({})", columns[k]),
                        e,
                        "write a number or an expression of numbers, `pi`, + - * / and parentheses",
                    ));
                }
            }
        }
        let (parent, child) = (record[0].to_string(), record[1].to_string());
        if parent.is_empty() || child.is_empty() {
            problems.push(Problem::new(
                &place,
                "a frame name is empty",
                "name both frames, e.g. part_03_front_hole",
            ));
            continue;
        }
        if ok {
            out.push(RawMating {
                place,
                parent,
                child,
                offset: xyzrpy([v[3], v[4], v[5]], [v[0], v[1], v[2]]),
            });
        }
    }
    if !problems.is_empty() {
        return Err(Error::Document {
            file: path.to_path_buf(),
            problems,
        });
    }
    Ok(out)
}
