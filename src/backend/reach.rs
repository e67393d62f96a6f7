//! Arms chosen by reach before a physical run.
//!
//! The interpretation gives a part to the first empty arm (Alg. 5.19 IdentifyArms), blind to
//! where the arms stand. In a cell turned to present its screws to one arm, the first empty arm
//! can be the one a part's insertion points back at: it would have to reach round the
//! assembly (the BDU's pulley onto the motor shaft, 0.9 m from the left shoulder, beyond a
//! UR5's 0.85 m). So, before the cell is built, every stretch of skills in which one arm takes
//! a part, moves it into place and lets go, while another arm stands idle throughout, is given
//! to the idle arm where the part's motions point clearly away from it and back at the planned
//! arm. Nothing else changes: the same skills in the same order, each arm holding what it held.

use nalgebra::Vector3;

use super::workcell::Workcell;
use crate::analyze::Analysis;
use crate::interpret::{Skill, SkillKind, SkillSequence};
use crate::model::Assembly;

/// A planned arm keeps its stretch unless its motions point back at it at least this much
/// (mean [`Workcell::pointing_away`]; −1 is straight back).
const BACK: f64 = -0.5;

/// …and the idle arm's score beats the planned arm's by more than this (straight back to
/// across the build point is not enough: across is where a UR5's wrist is singular).
const GAIN: f64 = 1.0;

/// A stretch of skills given to another arm than the interpretation's.
#[derive(Debug, Clone, PartialEq)]
pub struct Reassignment {
    /// The first skill of the stretch (the Grasp), 1-based.
    pub first: usize,
    /// Its last skill (the Release, or the Screw that lets go), 1-based.
    pub last: usize,
    /// The part the stretch moves.
    pub part: String,
    /// The interpretation's arm.
    pub planned: String,
    /// The arm that does it.
    pub chosen: String,
    /// Mean [`Workcell::pointing_away`] of the part's motions for the planned arm.
    pub planned_score: f64,
    /// The same for the chosen arm.
    pub chosen_score: f64,
}

impl std::fmt::Display for Reassignment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "skills {}–{} ({}) by the {} arm instead of the {}: the part moves back towards \
             the {} arm ({:+.2}) and away from the {} ({:+.2})",
            self.first,
            self.last,
            self.part,
            self.chosen,
            self.planned,
            self.planned,
            self.planned_score,
            self.chosen,
            self.chosen_score
        )
    }
}

/// `seq` with its stretches given to the arms that reach them (module doc), and what changed.
pub fn by_reach(
    asm: &Assembly,
    analysis: &Analysis,
    seq: &SkillSequence,
    cell: &Workcell,
) -> (SkillSequence, Vec<Reassignment>) {
    let mut skills = seq.skills.clone();
    let arms = seq.cell.arms.len();
    let mut holding: Vec<Option<String>> = vec![None; arms];
    let mut changes = Vec::new();
    for i in 0..skills.len() {
        let found = stretch(&skills, i).and_then(|(arm, part, last)| {
            let (chosen, scores) = better_arm(asm, analysis, cell, &skills, &holding, (i, last))?;
            Some((arm, part, last, chosen, scores))
        });
        if let Some((planned, part, last, chosen, (planned_score, chosen_score))) = found {
            let name = |a: usize| seq.cell.arms.get(a).cloned().unwrap_or_default();
            for s in &mut skills[i..=last] {
                if s.arm == Some(planned) {
                    s.arm = Some(chosen);
                    s.arm_name = Some(name(chosen));
                }
            }
            changes.push(Reassignment {
                first: skills[i].index,
                last: skills[last].index,
                part,
                planned: name(planned),
                chosen: name(chosen),
                planned_score,
                chosen_score,
            });
        }
        hold(&mut holding, &skills[i]);
    }
    (
        SkillSequence {
            cell: seq.cell.clone(),
            skills,
        },
        changes,
    )
}

/// What each arm holds after `s`: a Grasp takes its part, a Release or Screw lets go.
fn hold(holding: &mut [Option<String>], s: &Skill) {
    let Some(slot) = s.arm.and_then(|a| holding.get_mut(a)) else {
        return;
    };
    match s.kind {
        SkillKind::Grasp => *slot = s.target.clone(),
        SkillKind::Release | SkillKind::Screw => *slot = None,
        _ => {}
    }
}

/// The stretch that starts at skill `i` if it is a Grasp: (its arm, the part, the index of the
/// skill that lets go). `None` if the arm does anything else with another part meanwhile.
fn stretch(skills: &[Skill], i: usize) -> Option<(usize, String, usize)> {
    let s = &skills[i];
    let (SkillKind::Grasp, Some(arm), Some(part)) = (s.kind, s.arm, s.target.clone()) else {
        return None;
    };
    for (k, t) in skills.iter().enumerate().skip(i + 1) {
        if t.arm != Some(arm) {
            continue;
        }
        if t.kind == SkillKind::Grasp || t.moved() != Some(part.as_str()) {
            return None;
        }
        if matches!(t.kind, SkillKind::Release | SkillKind::Screw) {
            return Some((arm, part, k));
        }
    }
    None
}

/// The idle arm that should do the stretch `i..=last` (its Grasp's arm moving its part)
/// instead, with the mean scores of the planned and that arm; `None` to keep the plan.
fn better_arm(
    asm: &Assembly,
    analysis: &Analysis,
    cell: &Workcell,
    skills: &[Skill],
    holding: &[Option<String>],
    (i, last): (usize, usize),
) -> Option<(usize, (f64, f64))> {
    let (arm, part) = (skills[i].arm?, skills[i].target.as_deref()?);
    let motions: Vec<Vector3<f64>> = skills[i..=last]
        .iter()
        .filter(|t| t.arm == Some(arm) && t.moved() == Some(part))
        .filter(|t| {
            matches!(
                t.kind,
                SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
            )
        })
        .filter_map(|t| direction(asm, analysis, cell, part, t.onto()?))
        .collect();
    if motions.is_empty() {
        return None;
    }
    let score = |a: usize| -> f64 {
        let s: f64 = motions
            .iter()
            .filter_map(|d| cell.pointing_away(d, a))
            .sum();
        s / motions.len() as f64
    };
    let planned = score(arm);
    if planned >= BACK {
        return None;
    }
    let idle = |b: usize| {
        b != arm
            && holding.get(b).is_some_and(Option::is_none)
            && skills[i..=last].iter().all(|t| t.arm != Some(b))
    };
    let (chosen, chosen_score) = (0..holding.len())
        .filter(|&b| idle(b))
        .map(|b| (b, score(b)))
        .max_by(|x, y| x.1.total_cmp(&y.1))?;
    (chosen_score > planned + GAIN).then_some((chosen, (planned, chosen_score)))
}

/// The way `part` moves into place on `onto`, in the world: along the insertion axis of their
/// relation (child onto parent; the reverse where `part` is the parent), turned with the
/// assembly into the cell. `None` if no relation joins them.
fn direction(
    asm: &Assembly,
    analysis: &Analysis,
    cell: &Workcell,
    part: &str,
    onto: &str,
) -> Option<Vector3<f64>> {
    let index = |n: &str| asm.parts.iter().position(|p| p.name == n);
    let (p, q) = (index(part)?, index(onto)?);
    let (r, g) = asm
        .relations
        .iter()
        .zip(&analysis.relations)
        .find(|(r, _)| (r.child, r.parent) == (p, q) || (r.child, r.parent) == (q, p))?;
    let along = asm.parts[r.parent].pose.rotation * g.insertion_axis.into_inner();
    let along = if r.child == p { along } else { -along };
    Some(cell.assembly_location.rotation * along)
}
