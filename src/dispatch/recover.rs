//! What the dispatcher does when a skill does not go as planned: recover from a slip, have a
//! holding arm let go first, put a part back on the table, put a displaced part in again, and
//! judge whether a mismatch leaves a part out or stops the run.

use std::collections::{BTreeSet, VecDeque};

use super::{LeftOut, Predicted, Record};
use crate::backend::Observation;
use crate::interpret::{Skill, SkillKind, SkillSequence};

/// The skills that recover from a slip in `failed`: for a skill that moves a held part, a
/// Release to apply in the world model (not executed: the part already fell), then a Grasp of
/// the part from where it lies and `failed` itself, to run. A failed Grasp is just tried again.
pub(super) fn recovery(failed: &Skill) -> (Option<Skill>, Vec<Skill>) {
    let Some(part) = failed.moved() else {
        return (None, vec![failed.clone()]);
    };
    if failed.kind == SkillKind::Grasp {
        return (None, vec![failed.clone()]);
    }
    // Plain ones, also after a put-back (a removal Release) that found the part gone.
    let with = |kind: SkillKind| Skill {
        kind,
        target: Some(part.to_string()),
        other: None,
        removal: false,
        ..failed.clone()
    };
    (
        Some(with(SkillKind::Release)),
        vec![with(SkillKind::Grasp), failed.clone()],
    )
}

/// The plan's Release of `part` by `arm`, taken out of `queue` to be done now: that arm,
/// holding the part in place, is in another skill's way ([`Failure::Blocked`]). Only where that
/// Release is the arm's next skill (it does nothing else meanwhile), so the rest of the plan
/// stands.
pub(super) fn let_go_first(arm: &str, part: &str, queue: &mut VecDeque<Skill>) -> Option<Skill> {
    let next = queue
        .iter()
        .position(|s| s.arm_name.as_deref() == Some(arm))?;
    let s = &queue[next];
    (s.kind == SkillKind::Release && !s.removal && s.moved() == Some(part))
        .then(|| queue.remove(next))
        .flatten()
}

/// Where the part `grasp` takes goes: the part its arm next inserts, screws or shifts it onto
/// (in `queue`, the skills after it).
pub(super) fn destination<'q>(grasp: &Skill, queue: &'q VecDeque<Skill>) -> Option<&'q str> {
    let part = grasp.moved()?;
    queue
        .iter()
        .filter(|s| s.arm_name == grasp.arm_name && s.moved() == Some(part))
        .find(|s| s.kind != SkillKind::Release)
        .filter(|s| {
            matches!(
                s.kind,
                SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
            )
        })?
        .onto()
}

/// The Release that puts the part `insertion` moves back on the table, for an insertion onto a
/// part left out after the arm took its part (the BDU's idler pulley, held when its shaft could
/// not be taken) or an insertion that failed (a screw stuck on its way in): the part is then
/// left out too.
pub(super) fn put_back(insertion: &Skill) -> Option<Skill> {
    matches!(
        insertion.kind,
        SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
    )
    .then(|| Skill {
        kind: SkillKind::Release,
        target: insertion.moved().map(str::to_string),
        other: None,
        removal: true,
        ..insertion.clone()
    })
}

/// For an insertion `skill` whose part is still held but which left the part it went onto,
/// held by another arm, out of its place: the put-back of its part, and the last insertion of
/// that other part that ran (in `records`), to run again by the arm holding it.
pub(super) fn reseat(
    skill: &Skill,
    seq: &SkillSequence,
    records: &[Record],
    predicted: &Predicted,
    observed: &Observation,
) -> Option<(Skill, Skill)> {
    let (part, onto) = (skill.moved()?, skill.onto()?);
    let holds = |arm: Option<&str>, p: &str| {
        arm.and_then(|a| observed.holding.get(a).cloned().flatten())
            .as_deref()
            == Some(p)
    };
    let off = predicted.placed.contains(onto) && !observed.placed.contains(onto);
    if !off || !holds(skill.arm_name.as_deref(), part) {
        return None;
    }
    let insertion = |s: &&Skill| {
        !s.removal
            && s.moved() == Some(onto)
            && matches!(
                s.kind,
                SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
            )
    };
    let again = (records.iter().rev())
        .filter(|r| r.outcome == "ok")
        .find_map(|r| {
            (seq.skills.iter())
                .filter(|s| s.index == r.index && s.kind == r.kind)
                .find(insertion)
        })?;
    holds(again.arm_name.as_deref(), onto).then_some(())?;
    Some((put_back(skill)?, again.clone()))
}

/// Whether `part` stays where an arm lets go of it, as `now` predicts: it is in place, or
/// attached to a part (in place, or held).
pub(super) fn rests(now: &Predicted, part: &str) -> bool {
    now.placed.contains(part) || now.attached.iter().any(|(a, _)| a == part)
}

/// The part left out that was to be put onto `part` in `seq` (and so carry it in with it, as
/// the perfume's spring carries its straw into the bottle).
pub(super) fn carrier<'a>(
    seq: &SkillSequence,
    part: &str,
    left_out: &'a [LeftOut],
) -> Option<&'a str> {
    left_out
        .iter()
        .find(|l| {
            seq.skills
                .iter()
                .any(|s| s.moved() == Some(l.part.as_str()) && s.onto() == Some(part))
        })
        .map(|l| l.part.as_str())
}

/// The parts `part` carries in `seq`: those it is inserted onto that an arm takes but no skill
/// inserts (held in the air, they go into the assembly with it: the perfume's straw, onto
/// which its spring is pressed before the spring goes into the bottle), once per skill putting
/// `part` onto one (the caller skips a part already left out).
pub(super) fn carried_by<'a>(seq: &'a SkillSequence, part: &str) -> Vec<&'a str> {
    let inserted = |p: &str| {
        (seq.skills.iter()).any(|s| s.moved() == Some(p) && s.onto().is_some() && !s.removal)
    };
    let taken =
        |p: &str| (seq.skills.iter()).any(|s| s.kind == SkillKind::Grasp && s.moved() == Some(p));
    (seq.skills.iter())
        .filter(|s| s.moved() == Some(part) && !s.removal)
        .filter_map(|s| s.onto())
        .filter(|&q| taken(q) && !inserted(q))
        .collect()
}

/// What becomes of the part of a skill whose effect the backend did not confirm.
pub(super) enum Missed {
    /// It is no longer where the plan has it, and no arm holds it: left out, saying why.
    Lost(String),
    /// Still held away from its place: put back on the table by this Release, then left out.
    PutBack(Skill, String),
}

/// Whether the mismatch `seen` after `skill` leaves its part out rather than stopping the run:
/// a part let go of that did not stay (nothing secures it yet, as the plan lets go before its
/// screw), or that dropped out of a part on it (let go of in the air), is lost; one an
/// insertion did not bring to its place, or did not seat on what it went onto (the BDU's idler
/// pulley on its shaft held in the air, 1.4 mm off), is put back on the table where the arm
/// still holds it (the BDU's end cap on a shaft the part-pose noise had off its line), else (a
/// screw let go of) lost.
pub(super) fn missed(
    skill: &Skill,
    predicted: &Predicted,
    observed: &Observation,
    seen: &str,
) -> Option<Missed> {
    let part = skill.moved().filter(|_| !skill.removal)?;
    let placed_not = predicted.placed.contains(part) && !observed.placed.contains(part);
    let attached = |pairs: &BTreeSet<(String, String)>| pairs.iter().any(|(a, _)| a == part);
    // Or come off a part it hung from (compared only for a part let go of in the air).
    let came_off = (predicted.attached.iter())
        .find(|pair| pair.1 == part && !observed.attached.contains(*pair))
        .map(|pair| pair.0.as_str());
    let off = placed_not
        || came_off.is_some()
        || (attached(&predicted.attached) && !attached(&observed.attached));
    let arm = skill.arm_name.as_deref().unwrap_or_default();
    match skill.kind {
        SkillKind::Release if off => Some(Missed::Lost(match came_off {
            Some(c) => format!(
                "let go of in the air, it dropped out of {c}, which was on it, nothing securing the two ({seen})"
            ),
            None => format!("it did not stay where it was let go, nothing securing it yet ({seen})"),
        })),
        SkillKind::Insert | SkillKind::Screw | SkillKind::Shift if off => {
            let why = format!("it did not reach its place ({seen})");
            let held = observed.holding.get(arm).cloned().flatten().as_deref() == Some(part);
            match put_back(skill).filter(|_| held) {
                Some(release) => Some(Missed::PutBack(
                    release,
                    format!("{why}; it was put back on the table"),
                )),
                None => Some(Missed::Lost(why)),
            }
        }
        _ => None,
    }
}
