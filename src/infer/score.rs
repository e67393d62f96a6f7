//! Precision and recall of inferred connections against an assembly's own relations.
//!
//! A connection matches a true one when the unordered part pair matches; the stricter figures
//! also require the same parent → child direction, and the axis figure counts matches whose
//! insertion axis lies within [`AXIS_TOLERANCE_DEG`] of a true relation's (flipped when the
//! direction is reversed, since the child's motion then is the parent's).

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Vector3;
use serde::Serialize;

use super::Inference;
use crate::model::Assembly;

/// Axis agreement threshold, degrees.
pub const AXIS_TOLERANCE_DEG: f64 = 10.0;

/// How well an inference matches the relations of an assembly.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// Distinct true part pairs (unordered).
    pub truth: usize,
    /// Inferred connections.
    pub inferred: usize,
    /// Inferred connections whose unordered pair is true.
    pub matched: usize,
    /// Of those, with the true parent → child direction.
    pub directed: usize,
    /// Of the matched, with the insertion axis within [`AXIS_TOLERANCE_DEG`].
    pub axis_agrees: usize,
    /// Whether the inferred grounded part is grounded in the assembly.
    pub grounded_agrees: bool,
    /// True pairs not inferred (`parent → child` names).
    pub missed: Vec<String>,
    /// Inferred pairs that are not true.
    pub extra: Vec<String>,
}

impl Score {
    /// matched / inferred (1 when nothing was inferred).
    pub fn precision(&self) -> f64 {
        ratio(self.matched, self.inferred)
    }

    /// matched / truth (1 when there is nothing to find).
    pub fn recall(&self) -> f64 {
        ratio(self.matched, self.truth)
    }

    /// directed / inferred.
    pub fn directed_precision(&self) -> f64 {
        ratio(self.directed, self.inferred)
    }

    /// directed / truth.
    pub fn directed_recall(&self) -> f64 {
        ratio(self.directed, self.truth)
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        1.0
    } else {
        a as f64 / b as f64
    }
}

/// Scores `inference` against the relations of `truth`'s last snapshot (the same parts, by
/// index): the final poses are that snapshot's.
pub fn score(truth: &Assembly, inference: &Inference) -> Score {
    let name = |i: usize| truth.parts[i].name.as_str();
    // Directed true pair → insertion axes (world) of its relations.
    let mut axes: BTreeMap<(usize, usize), Vec<Vector3<f64>>> = BTreeMap::new();
    // The final poses are those of the last snapshot: its relations are the truth.
    let last: Vec<usize> = match truth.snapshots.last() {
        Some(s) => s.relations.clone(),
        None => (0..truth.relations.len()).collect(),
    };
    for r in last.iter().map(|&i| &truth.relations[i]) {
        let axis = truth.parts[r.parent].pose.rotation * -r.parent_surface.normal.into_inner();
        axes.entry((r.parent, r.child)).or_default().push(axis);
    }
    let unordered: BTreeSet<(usize, usize)> =
        axes.keys().map(|&(p, c)| (p.min(c), p.max(c))).collect();
    let cos = AXIS_TOLERANCE_DEG.to_radians().cos();
    let mut found = BTreeSet::new();
    let (mut matched, mut directed, mut axis_agrees) = (0, 0, 0);
    let mut extra = Vec::new();
    for c in &inference.connections {
        let key = (c.parent.min(c.child), c.parent.max(c.child));
        if !unordered.contains(&key) {
            extra.push(format!("{} → {}", name(c.parent), name(c.child)));
            continue;
        }
        matched += 1;
        found.insert(key);
        let axis = Vector3::from(c.axis);
        let same = axes.get(&(c.parent, c.child));
        if same.is_some() {
            directed += 1;
        }
        let candidates = same.into_iter().flatten().copied().chain(
            axes.get(&(c.child, c.parent))
                .into_iter()
                .flatten()
                .map(|a| -a),
        );
        if candidates
            .into_iter()
            .any(|a| a.normalize().dot(&axis) >= cos)
        {
            axis_agrees += 1;
        }
    }
    let missed = axes
        .keys()
        .filter(|&&(p, c)| !found.contains(&(p.min(c), p.max(c))))
        .map(|&(p, c)| format!("{} → {}", name(p), name(c)))
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    Score {
        truth: unordered.len(),
        inferred: inference.connections.len(),
        matched,
        directed,
        axis_agrees,
        grounded_agrees: truth.parts[inference.grounded].grounded,
        missed,
        extra,
    }
}
