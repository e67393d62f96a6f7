//! The checks the thesis's domain experts did by hand on every skill table (Sec. 7.2), run
//! automatically over an interpreted skill sequence.
//!
//! An independent simulation of who holds what, in plain Rust: it does not use the skill files
//! of the dispatcher, so the two cross-check each other.

use std::collections::BTreeSet;

use super::{SkillKind, SkillSequence};

/// An arm grasps while it still holds a part.
pub const ARM_NOT_EMPTY: &str = "arm-empty-before-grasp";
/// Two arms hold one part, or one arm two parts.
pub const DOUBLE_HOLD: &str = "one-part-one-arm";
/// A part is let go that is neither placed nor grounded, so it would fall.
pub const RELEASED_TOO_EARLY: &str = "no-early-release";
/// A part is placed, screwed or shifted without being held by the acting arm.
pub const NOT_GRASPED: &str = "grasp-before-place";
/// The grounded part is grasped.
pub const GROUNDED_MOVED: &str = "grounded-never-moved";
/// A part is placed into something that is neither placed nor held.
pub const NOTHING_TO_PLACE_ON: &str = "place-on-something";

/// One broken check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// The skill (1-based).
    pub skill: usize,
    /// The check's name.
    pub check: &'static str,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "skill {} [{}]: {}", self.skill, self.check, self.message)
    }
}

/// Runs every check; `grounded` parts are in place from the start.
pub fn check(seq: &SkillSequence, grounded: &[String]) -> Vec<Violation> {
    let mut holding: Vec<Option<String>> = vec![None; seq.cell.arms.len()];
    let mut placed: BTreeSet<String> = grounded.iter().cloned().collect();
    let mut out = Vec::new();
    for s in &seq.skills {
        let mut fail = |check, message: String| {
            out.push(Violation {
                skill: s.index,
                check,
                message,
            })
        };
        let arm = &seq.cell.arms[s.arm];
        let target = s.target.clone().unwrap_or_default();
        match s.kind {
            SkillKind::Grasp => {
                if grounded.contains(&target) {
                    fail(
                        GROUNDED_MOVED,
                        format!("{arm} grasps the grounded part {target}"),
                    );
                }
                if let Some(held) = &holding[s.arm] {
                    fail(
                        ARM_NOT_EMPTY,
                        format!("{arm} grasps {target} while holding {held}"),
                    );
                }
                if let Some(other) = holding
                    .iter()
                    .position(|h| h.as_deref() == Some(target.as_str()))
                {
                    if other != s.arm {
                        fail(
                            DOUBLE_HOLD,
                            format!("{target} is already held by {}", seq.cell.arms[other]),
                        );
                    }
                }
                holding[s.arm] = Some(target);
            }
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift | SkillKind::Unscrew => {
                if holding[s.arm].as_deref() != Some(target.as_str()) {
                    fail(
                        NOT_GRASPED,
                        format!(
                            "{arm} {}s {target} without holding it",
                            s.kind.name().to_lowercase()
                        ),
                    );
                }
                if let Some(other) = &s.other {
                    let held = holding
                        .iter()
                        .enumerate()
                        .any(|(i, h)| i != s.arm && h.as_deref() == Some(other.as_str()));
                    if !placed.contains(other) && !held {
                        fail(
                            NOTHING_TO_PLACE_ON,
                            format!(
                                "{other} is neither placed nor held when {target} goes onto it"
                            ),
                        );
                    }
                }
                if s.kind != SkillKind::Unscrew {
                    placed.insert(target);
                }
            }
            SkillKind::Release => {
                // A part inserted onto a part another arm holds counts as placed: in a subassembly
                // every part is let go right after it is stacked (Sec. 5.1.5).
                if let Some(held) = holding[s.arm].take() {
                    if !placed.contains(&held) {
                        fail(
                            RELEASED_TOO_EARLY,
                            format!("{arm} lets go of {held}, which is not placed"),
                        );
                    }
                }
            }
            SkillKind::MultiContact => {}
        }
    }
    out
}
