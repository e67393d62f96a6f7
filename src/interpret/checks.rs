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

/// Runs every check. `grounded` parts are in place from the start; `delivered` pairs
/// (part, other) arrive already attached (pre-satisfied relations).
pub fn check(
    seq: &SkillSequence,
    grounded: &[String],
    delivered: &[(String, String)],
) -> Vec<Violation> {
    let mut holding: Vec<Option<String>> = vec![None; seq.cell.arms.len()];
    // Parts stand on what they are attached to: a part is supported when its attachments lead to
    // a grounded part or to a part an arm holds (a subassembly on a held parent).
    let mut attached: BTreeSet<(String, String)> = delivered.iter().cloned().collect();
    let mut out = Vec::new();
    for s in &seq.skills {
        let mut fail = |check, message: String| {
            out.push(Violation {
                skill: s.index,
                check,
                message,
            })
        };
        let Some(arm_index) = s.arm else { continue };
        let arm = &seq.cell.arms[arm_index];
        let target = s.moved().unwrap_or_default().to_string();
        match s.kind {
            SkillKind::Grasp => {
                if grounded.contains(&target) {
                    fail(
                        GROUNDED_MOVED,
                        format!("{arm} grasps the grounded part {target}"),
                    );
                }
                if let Some(held) = &holding[arm_index] {
                    fail(
                        ARM_NOT_EMPTY,
                        format!("{arm} grasps {target} while holding {held}"),
                    );
                }
                if let Some(other) = holding
                    .iter()
                    .position(|h| h.as_deref() == Some(target.as_str()))
                {
                    if other != arm_index {
                        fail(
                            DOUBLE_HOLD,
                            format!("{target} is already held by {}", seq.cell.arms[other]),
                        );
                    }
                }
                holding[arm_index] = Some(target);
            }
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift | SkillKind::Unscrew => {
                if holding[arm_index].as_deref() != Some(target.as_str()) {
                    fail(
                        NOT_GRASPED,
                        format!(
                            "{arm} {}s {target} without holding it",
                            s.kind.name().to_lowercase()
                        ),
                    );
                }
                if let Some(other) = s.onto() {
                    if !supported(other, grounded, &attached, &holding, Some(arm_index)) {
                        fail(
                            NOTHING_TO_PLACE_ON,
                            format!(
                                "{other} is neither placed nor held when {target} goes onto it"
                            ),
                        );
                    }
                    if matches!(s.kind, SkillKind::Insert | SkillKind::Screw) {
                        attached.insert((target.clone(), other.to_string()));
                    }
                }
                if s.kind == SkillKind::Screw {
                    holding[arm_index] = None; // the screw skill lets go of the screw itself
                }
            }
            SkillKind::Release => {
                if let Some(held) = holding[arm_index].take() {
                    if !supported(&held, grounded, &attached, &holding, None) {
                        fail(
                            RELEASED_TOO_EARLY,
                            format!(
                                "{arm} lets go of {held}, which rests on nothing placed or held"
                            ),
                        );
                    }
                }
            }
            SkillKind::MultiContact => {}
        }
    }
    out
}

/// Whether `part` is connected through attachments to a grounded part or to a part held by an
/// arm other than `except`.
fn supported(
    part: &str,
    grounded: &[String],
    attached: &BTreeSet<(String, String)>,
    holding: &[Option<String>],
    except: Option<usize>,
) -> bool {
    let held = |p: &str| {
        holding
            .iter()
            .enumerate()
            .any(|(i, h)| Some(i) != except && h.as_deref() == Some(p))
    };
    let mut seen: BTreeSet<&str> = BTreeSet::from([part]);
    let mut todo = vec![part];
    while let Some(p) = todo.pop() {
        if grounded.iter().any(|g| g == p) || held(p) {
            return true;
        }
        for (a, b) in attached {
            let next = if a == p {
                b.as_str()
            } else if b == p {
                a.as_str()
            } else {
                continue;
            };
            if seen.insert(next) {
                todo.push(next);
            }
        }
    }
    false
}
