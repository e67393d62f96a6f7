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
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let mut out = Vec::new();
    let mut problems = Vec::new();
    let mut header_seen = false;
    // Line by line, so that places name the physical line (comments and blanks included).
    for (k, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        let place = format!("{file_name}:{}", k + 1);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(line.as_bytes());
        let record = match reader.records().next() {
            Some(Ok(r)) => r,
            Some(Err(e)) => {
                problems.push(Problem::new(
                    &place,
                    e.to_string(),
                    "write one mating per line: parent_frame, child_frame, roll, pitch, yaw, x, y, z, notes",
                ));
                continue;
            }
            None => continue,
        };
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
        for c in 0..6 {
            match expr::eval(&record[c + 2]) {
                Ok(x) => v[c] = x,
                Err(e) => {
                    ok = false;
                    problems.push(Problem::new(
                        format!("{place} ({})", columns[c]),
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
