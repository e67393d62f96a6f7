//! Arms chosen by reach before a physical run.
//!
//! The interpretation gives a part to the first empty arm (Alg. 5.19 IdentifyArms), blind to
//! where the arms stand. In a cell turned to present its screws to one arm, the first empty arm
//! can be one that cannot hold the part where it goes (the BDU's pulley onto the motor shaft,
//! 0.9 m from the left shoulder, beyond a UR5's reach). So, before the cell is built, every
//! stretch of skills in which one arm takes a part, moves it into place and lets go is checked
//! with the backend's own grasp and reach test ([`Reach`]); where the planned arm cannot put
//! the part in place and an arm idle throughout can, the idle arm does the stretch. Where the
//! idle arm has skills of its own later in the stretch (the screws that secure the part), it
//! only puts the part in place, and the planned arm, if it can hold it there, takes it over: a
//! Release and a Grasp in place, logged under the insertion's number. Nothing else changes:
//! the same skills in the same order, each arm holding what it held from the hand-over on.

use std::collections::HashMap;

use crate::interpret::{Skill, SkillKind, SkillSequence};

/// What an arm can do with a part, as the backend's geometry sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// `None` if the arm can put the part in place (a grasp that fits at the final pose, at
    /// the pre-contact pose and on the way in); else why not, for the first grasp tried.
    pub puts_in_place: Option<String>,
    /// Whether the arm can hold the part at its final pose (taking it over there).
    pub holds_in_place: bool,
}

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
    /// The arm that puts the part in place.
    pub chosen: String,
    /// Where the chosen arm only puts the part in place and the planned arm takes it over
    /// there: the skill after which the hand-over (a Release by the chosen arm, a Grasp in
    /// place by the planned one, both logged under that skill's number) comes. `None`: the
    /// chosen arm does it all.
    pub hand_over: Option<usize>,
    /// Why the planned arm cannot put the part in place.
    pub why: String,
}

impl std::fmt::Display for Reassignment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.hand_over {
            None => write!(
                f,
                "skills {}–{} ({}) by the {} arm instead of the {}",
                self.first, self.last, self.part, self.chosen, self.planned
            )?,
            Some(after) => write!(
                f,
                "skills {}–{} ({}) by the {} arm instead of the {}, which takes the part over \
                 in place after skill {after} (a Release and a Grasp logged under it) and holds \
                 it to skill {}",
                self.first, after, self.part, self.chosen, self.planned, self.last
            )?,
        }
        write!(
            f,
            ": the {} arm cannot put it in place ({})",
            self.planned, self.why
        )
    }
}

/// `seq` with its stretches given to the arms that reach them (module doc), and what changed.
/// `reach(arm, part)` is the backend's test (`None` for a part it does not know: kept).
pub fn by_reach(
    seq: &SkillSequence,
    mut reach: impl FnMut(usize, &str) -> Option<Reach>,
) -> (SkillSequence, Vec<Reassignment>) {
    let mut known: HashMap<(usize, String), Option<Reach>> = HashMap::new();
    let mut test = |arm: usize, part: &str| -> Option<Reach> {
        let key = (arm, part.to_string());
        if let Some(r) = known.get(&key) {
            return r.clone();
        }
        let r = reach(arm, part);
        known.insert(key, r.clone());
        r
    };
    let mut skills = seq.skills.clone();
    let arms = seq.cell.arms.len();
    let name = |a: usize| seq.cell.arms.get(a).cloned().unwrap_or_default();
    let mut holding: Vec<Option<String>> = vec![None; arms];
    let mut changes = Vec::new();
    let mut i = 0;
    while i < skills.len() {
        if let Some((planned, part, last)) = stretch(&skills, i) {
            if let Some(change) = choose(&skills, &holding, (i, last), &mut test) {
                let (chosen, end, hand_over, why) = change;
                for s in &mut skills[i..=end] {
                    if s.arm == Some(planned) {
                        s.arm = Some(chosen);
                        s.arm_name = Some(name(chosen));
                    }
                }
                if hand_over {
                    let step = |kind: SkillKind, arm: usize| Skill {
                        kind,
                        arm: Some(arm),
                        arm_name: Some(name(arm)),
                        target: Some(part.clone()),
                        other: None,
                        removal: false,
                        ..skills[end].clone()
                    };
                    let steps = [
                        step(SkillKind::Release, chosen),
                        step(SkillKind::Grasp, planned),
                    ];
                    skills.splice(end + 1..end + 1, steps);
                }
                changes.push(Reassignment {
                    first: skills[i].index,
                    last: skills[if hand_over { last + 2 } else { last }].index,
                    part,
                    planned: name(planned),
                    chosen: name(chosen),
                    hand_over: hand_over.then(|| skills[end].index),
                    why,
                });
            }
        }
        hold(&mut holding, &skills[i]);
        i += 1;
    }
    (
        SkillSequence {
            cell: seq.cell.clone(),
            skills,
        },
        changes,
    )
}

/// The change for the stretch `i..=last` (its Grasp's arm and part), if one is needed and
/// possible: (the chosen arm, the last skill it takes over, whether the planned arm takes the
/// part over after that, why the planned arm cannot do it).
fn choose(
    skills: &[Skill],
    holding: &[Option<String>],
    (i, last): (usize, usize),
    test: &mut impl FnMut(usize, &str) -> Option<Reach>,
) -> Option<(usize, usize, bool, String)> {
    let (planned, part) = (skills[i].arm?, skills[i].target.clone()?);
    let moves = |t: &Skill| t.arm == Some(planned) && t.moved() == Some(part.as_str());
    let first = (i + 1..=last).find(|&j| moves(&skills[j]))?;
    if !matches!(
        skills[first].kind,
        SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
    ) {
        return None;
    }
    let mine = test(planned, &part)?;
    let why = mine.puts_in_place?;
    let idle_until = |b: usize, end: usize| {
        b != planned
            && holding.get(b).is_some_and(Option::is_none)
            && skills[i..=end].iter().all(|t| t.arm != Some(b))
    };
    let mut can = |b: usize| test(b, &part).is_some_and(|r| r.puts_in_place.is_none());
    let others: Vec<usize> = (0..holding.len()).filter(|&b| b != planned).collect();
    if let Some(&b) = others.iter().find(|&&b| idle_until(b, last) && can(b)) {
        return Some((b, last, false, why));
    }
    // Put in place by another arm, taken over there by the planned one.
    let over = skills[first].kind == SkillKind::Insert && first < last;
    if !over || !mine.holds_in_place {
        return None;
    }
    let b = *others.iter().find(|&&b| idle_until(b, first) && can(b))?;
    Some((b, first, true, why))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interpret::Cell;

    /// A skill of `kind` by `arm` (0 left, 1 right) moving `part` (onto `onto`).
    fn skill(index: usize, kind: SkillKind, arm: usize, part: &str, onto: Option<&str>) -> Skill {
        let (target, other) = match onto {
            Some(o) => (Some(o.to_string()), Some(part.to_string())),
            None => (Some(part.to_string()), None),
        };
        Skill {
            index,
            kind,
            arm: Some(arm),
            arm_name: Some(["left", "right"][arm].to_string()),
            target,
            other,
            action: Some(index),
            label: Some(index.to_string()),
            snapshot: None,
            removal: false,
        }
    }

    fn seq(skills: Vec<Skill>) -> SkillSequence {
        SkillSequence {
            cell: Cell::with_arms(2),
            skills,
        }
    }

    /// Left cannot put `far` in place but can hold it there; right can do anything.
    fn reach(arm: usize, part: &str) -> Option<Reach> {
        let blocked = arm == 0 && part == "far";
        Some(Reach {
            puts_in_place: blocked.then(|| "beyond its reach".to_string()),
            holds_in_place: true,
        })
    }

    /// Left puts `far` in place and holds it while right screws it.
    fn held_while_screwed() -> SkillSequence {
        use SkillKind::*;
        seq(vec![
            skill(1, Grasp, 0, "far", None),
            skill(2, Insert, 0, "far", Some("base")),
            skill(3, Grasp, 1, "screw", None),
            skill(4, Screw, 1, "screw", Some("far")),
            skill(5, Release, 0, "far", None),
        ])
    }

    fn arms(s: &SkillSequence) -> Vec<(usize, SkillKind, String)> {
        (s.skills.iter())
            .map(|k| (k.index, k.kind, k.arm_name.clone().unwrap_or_default()))
            .collect()
    }

    #[test]
    fn a_stretch_the_planned_arm_cannot_do_goes_to_the_idle_arm() {
        use SkillKind::*;
        let plan = seq(vec![
            skill(1, Grasp, 0, "near", None),
            skill(2, Insert, 0, "near", Some("base")),
            skill(3, Release, 0, "near", None),
            skill(4, Grasp, 0, "far", None),
            skill(5, Insert, 0, "far", Some("base")),
            skill(6, Release, 0, "far", None),
        ]);
        let (out, changes) = by_reach(&plan, reach);
        let names: Vec<String> = arms(&out).into_iter().map(|a| a.2).collect();
        assert_eq!(names, ["left", "left", "left", "right", "right", "right"]);
        assert_eq!(changes.len(), 1);
        assert_eq!((changes[0].first, changes[0].last), (4, 6));
        assert_eq!(changes[0].hand_over, None);
        assert!(changes[0].to_string().contains("beyond its reach"));
    }

    #[test]
    fn an_arm_busy_later_in_the_stretch_puts_the_part_in_place_and_hands_it_over() {
        use SkillKind::*;
        // Left holds `far` while right screws it: right may only put it in place.
        let plan = held_while_screwed();
        let (out, changes) = by_reach(&plan, reach);
        let got = arms(&out);
        let want: Vec<(usize, SkillKind, String)> = [
            (1, Grasp, "right"),
            (2, Insert, "right"),
            (2, Release, "right"),
            (2, Grasp, "left"),
            (3, Grasp, "right"),
            (4, Screw, "right"),
            (5, Release, "left"),
        ]
        .into_iter()
        .map(|(i, k, a)| (i, k, a.to_string()))
        .collect();
        assert_eq!(got, want);
        assert_eq!(changes[0].hand_over, Some(2));
        assert_eq!(changes[0].last, 5);
        // The hand-over's Grasp takes the part the Release let go of.
        assert_eq!(out.skills[3].target.as_deref(), Some("far"));
    }

    #[test]
    fn nothing_changes_where_the_planned_arm_reaches_or_no_arm_is_free() {
        use SkillKind::*;
        let reachable = seq(vec![
            skill(1, Grasp, 0, "near", None),
            skill(2, Insert, 0, "near", Some("base")),
            skill(3, Release, 0, "near", None),
        ]);
        let (out, changes) = by_reach(&reachable, reach);
        assert_eq!(out, reachable);
        assert!(changes.is_empty());
        // Right holds `plate` throughout, and left cannot hold `far` in place either.
        let busy = seq(vec![
            skill(1, Grasp, 1, "plate", None),
            skill(2, Grasp, 0, "far", None),
            skill(3, Insert, 0, "far", Some("plate")),
            skill(4, Release, 0, "far", None),
            skill(5, Release, 1, "plate", None),
        ]);
        let (out, changes) = by_reach(&busy, reach);
        assert_eq!(out, busy);
        assert!(changes.is_empty());
        let stuck = |arm: usize, part: &str| {
            reach(arm, part).map(|r| Reach {
                holds_in_place: false,
                ..r
            })
        };
        let over = held_while_screwed();
        let (out, _) = by_reach(&over, stuck);
        assert_eq!(out, over);
    }
}
