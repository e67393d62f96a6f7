//! The skill dispatcher: runs an interpreted skill sequence on a backend, checking each skill's
//! preconditions against the world state in the store and its effects against what the backend
//! reports (Sec. 2.5's SkiROS loop, with the store as the world model).
//!
//! Skill semantics live in `queries/skills/`: `<skill>.pre.rq` (ASK: may it run now?) and
//! `<skill>.effect.ru` (UPDATE: what it changes). Derived facts (`fa:isSecured`) come from the
//! rules in `queries/rules/`, re-run after every skill. The world state is the named graph
//! `<assembly>/world`; every executed skill is logged as an `fa:ExecutionRecord` in the assembly
//! graph, so the log is exported with the plan and the skills.

mod recover;
mod world;

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use oxigraph::model::NamedNode;

use crate::backend::{Command, ExecutionBackend, Failure, Observation};
use crate::error::{Error, Result};
use crate::interpret::{Skill, SkillKind, SkillSequence};
use crate::store::KnowledgeBase;
use recover::{
    carried_by, carrier, destination, let_go_first, missed, put_back, recovery, reseat, rests,
    Missed,
};
pub use world::World;

/// One executed skill.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Skill index.
    pub index: usize,
    /// Skill kind.
    pub kind: SkillKind,
    /// Acting arm.
    pub arm: String,
    /// Seconds from the start.
    pub start: f64,
    /// Seconds from the start.
    pub end: f64,
    /// `ok`, `skipped: …` (by design: the multi-contact placeholder), `not done: …` (a part the
    /// backend could not take, [`NOT_DONE`]) or the failure.
    pub outcome: String,
    /// Position (m) and angle (rad) error of the moved part against the predicted effect,
    /// where the backend measured it.
    pub pose_error: Option<(f64, f64)>,
}

/// Why dispatching stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    /// The skill that could not run (1-based).
    pub index: usize,
    /// Its description, e.g. `Insert left 02-PLATE-01:1 → 01-BASE:1`.
    pub skill: String,
    /// The precondition, effect or backend failure that stopped it.
    pub reason: String,
    /// The world state at that moment, one fact per line.
    pub state: Vec<String>,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "skill {} ({}) stopped: {}",
            self.index, self.skill, self.reason
        )?;
        if !self.state.is_empty() {
            write!(f, "\nworld state:\n  {}", self.state.join("\n  "))?;
        }
        Ok(())
    }
}

/// What a dispatch did.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The backend's name.
    pub backend: String,
    /// Executed (and skipped) skills, in order.
    pub records: Vec<Record>,
    /// `None` if dispatching went to the end of the plan; else why it stopped.
    pub stop: Option<Stop>,
    /// Parts left out because the backend could not take them, in the order it happened: the
    /// run went on without them, so it did not do everything even where `stop` is `None`.
    pub left_out: Vec<LeftOut>,
}

/// A part left out of a run ([`NOT_DONE`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    /// The part.
    pub part: String,
    /// The skill at which it was left out (its Grasp).
    pub at: usize,
    /// Why: the backend's failure, or the part left out that it goes onto.
    pub why: String,
}

/// A command in words, e.g. `Insert left 02-PLATE-01:1 → 01-BASE:1` (reports and job status).
pub fn describe(c: &Command) -> String {
    let mut s = format!("{} {}", c.kind.name(), c.arm);
    if let Some(t) = &c.part {
        s.push(' ');
        s.push_str(t);
    }
    if let Some(o) = &c.onto {
        s.push_str(" → ");
        s.push_str(o);
    }
    s
}

/// How the outcome of a skill left out begins: its part could not be taken (a Grasp the
/// backend failed at, not a slip), so that part's skills are not done and the rest of the plan
/// goes on without it.
pub const NOT_DONE: &str = "not done";

/// Slips recovered from per run before dispatching stops.
pub const MAX_RETRIES: usize = 3;

/// Runs `seq` on `backend`, logging every skill into the store. A backend slip (a part lost
/// from the gripper) is recovered from up to [`MAX_RETRIES`] times by re-planning the rest
/// from the observed state (`recovery`); a skill blocked by the arm holding its parent has
/// that arm let go first, once (`let_go_first`); a part the backend cannot take (its Grasp
/// fails, nothing held) is left out: its later skills are recorded as [`NOT_DONE`] and the rest
/// of the plan goes on (a later skill that needed it fails its precondition and stops the run),
/// and so is a part to go onto it (one already held is put back on the table first), a part
/// whose insertion fails otherwise than by a slip (put back on the table, out the way it was
/// going in, `put_back`), a part held in the air that nothing put in place by its Release
/// (put back: letting go would drop it), and a part that does not stay where a Release lets
/// go of it; an insertion that pushes the part it went onto, held by another arm, out of its
/// place has its part put back and that part put in again (`reseat`); any other failure (a
/// put-back or a Release that fails, a slip past the retries) stops the run.
pub fn dispatch(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    seq: &SkillSequence,
    backend: &mut dyn ExecutionBackend,
) -> Result<Report> {
    let world = World::start(kb, graph, seq)?;
    backend.reset(&world.scene).map_err(|f| {
        Error::Store(format!(
            "{} backend could not set up the scene: {f}",
            backend.name()
        ))
    })?;
    let mut records = Vec::new();
    let mut clock = 0.0;
    let mut stop = None;
    let mut queue: VecDeque<Skill> = seq.skills.iter().cloned().collect();
    let mut retries = 0;
    // Skills that were blocked by the arm holding their parent, and had it let go first.
    let mut let_go_of = BTreeSet::new();
    // Parts the backend could not take: the skill that failed, and why.
    let mut left_out: Vec<LeftOut> = Vec::new();
    let out_at = |left_out: &[LeftOut], part: &str| left_out.iter().position(|l| l.part == part);
    // Insertions that pushed the part they went onto out of its place, and had it put in again.
    let mut reseated = BTreeSet::new();
    // A part being put back ([`put_back`]): left out once it is on the table.
    let mut putting_back: Option<(usize, String, String)> = None;
    while let Some(skill) = queue.pop_front() {
        let skill = &skill;
        let command = Command {
            index: skill.index,
            kind: skill.kind,
            arm: skill.arm_name.clone().unwrap_or_default(),
            part: skill.moved().map(str::to_string),
            onto: skill.onto().map(str::to_string),
            snapshot: skill.snapshot.clone(),
            removal: skill.removal,
        };
        let stopped = |reason: String| Stop {
            index: skill.index,
            skill: describe(&command),
            reason,
            state: world.facts(kb).unwrap_or_default(),
        };
        let record = |end: f64, outcome: String| Record {
            index: skill.index,
            kind: skill.kind,
            arm: command.arm.clone(),
            start: clock,
            end,
            outcome,
            pose_error: None,
        };
        if skill.kind == SkillKind::MultiContact {
            records.push(record(
                clock,
                "skipped: no skill performs multi-contact actions yet".into(),
            ));
            continue;
        }
        // A part whose stretch puts it onto a part left out is left out too (before its Grasp).
        if let (SkillKind::Grasp, Some(part)) = (skill.kind, skill.moved()) {
            let onto = destination(skill, &queue).filter(|o| out_at(&left_out, o).is_some());
            if let (Some(onto), None) = (onto, out_at(&left_out, part)) {
                left_out.push(LeftOut {
                    part: part.to_string(),
                    at: skill.index,
                    why: format!("it goes onto {onto}, which was left out"),
                });
            }
        }
        // A part held for an insertion onto a part left out since: back on the table first.
        if let (Some(part), Some(onto)) = (skill.moved(), skill.onto()) {
            if out_at(&left_out, onto).is_some() && out_at(&left_out, part).is_none() {
                if let Some(release) = put_back(skill) {
                    let why = format!("it goes onto {onto}, which was left out");
                    putting_back = Some((release.index, part.to_string(), why));
                    queue.push_front(skill.clone());
                    queue.push_front(release);
                    continue;
                }
            }
        }
        if let Some(l) = skill
            .moved()
            .and_then(|p| out_at(&left_out, p))
            .map(|i| &left_out[i])
        {
            let (part, at, why) = (&l.part, l.at, &l.why);
            // A put-back of a part left out otherwise meanwhile (lost on the way, not taken
            // again) is over.
            if putting_back.as_ref().is_some_and(|(_, p, _)| p == part) {
                putting_back = None;
            }
            records.push(record(
                clock,
                format!("{NOT_DONE}: {part} left out at skill {at}: {why}"),
            ));
            continue;
        }
        // A part about to be let go of that nothing has put in place or onto anything, and
        // nothing is on (the perfume's straw held in the air, had its spring been put back
        // before): the hand would drop it. It goes back on the table instead and is left out.
        if let (SkillKind::Release, false, Some(part), None) =
            (skill.kind, skill.removal, skill.moved(), &putting_back)
        {
            let removal = Skill {
                removal: true,
                ..skill.clone()
            };
            // The removal's precondition: the arm holds it, and nothing is attached to it.
            let here = world.predicted(kb, &[part])?;
            if !rests(&here, part) && world.precondition(kb, &removal)?.is_none() {
                let why = match carrier(seq, part, &left_out) {
                    Some(c) => format!("it was to go in with {c}, which was left out; letting go of it where it is held would drop it, so it was put back on the table"),
                    None => "nothing had put it in place; letting go of it where it is held would drop it, so it was put back on the table".to_string(),
                };
                putting_back = Some((skill.index, part.to_string(), why));
                queue.push_front(removal);
                continue;
            }
        }
        if let Some(failed) = world.precondition(kb, skill)? {
            stop = Some(stopped(failed));
            break;
        }
        let observed = match backend.execute(&command) {
            Ok(o) => o,
            Err(f) => {
                records.push(record(clock, f.to_string()));
                if let (Failure::Slip(_), true) = (&f, retries < MAX_RETRIES) {
                    retries += 1;
                    // Re-plan from the observed state: the part is wherever it fell, the arm is
                    // empty; grasp it again, then do what failed.
                    let (lets_go, redo) = recovery(skill);
                    if let Some(s) = &lets_go {
                        world.apply_effect(kb, s)?;
                    }
                    for s in redo.into_iter().rev() {
                        queue.push_front(s);
                    }
                    continue;
                }
                if let (Failure::Blocked { holder, part, .. }, true) =
                    (&f, let_go_of.insert(skill.index))
                {
                    let holding = world.predicted(kb, &[part.as_str()])?.holding;
                    let holds = holding.get(holder).cloned().flatten().as_ref() == Some(part);
                    if let Some(release) = holds
                        .then(|| let_go_first(holder, part, &mut queue))
                        .flatten()
                    {
                        queue.push_front(skill.clone());
                        queue.push_front(release);
                        continue;
                    }
                }
                // An insertion that failed otherwise (stuck, no path, unreachable): the part goes
                // back on the table, out the way it was going in, and is left out; the rest of the
                // plan goes on. Once only: a part that cannot even be put back stops the run.
                if let (Some(release), None, None, Some(part)) = (
                    put_back(skill).filter(|_| !matches!(f, Failure::Slip(_))),
                    &putting_back,
                    skill.moved().and_then(|p| out_at(&left_out, p)),
                    skill.moved(),
                ) {
                    let why = format!(
                        "its {} skill failed ({f}); it was put back on the table",
                        skill.kind.name()
                    );
                    putting_back = Some((release.index, part.to_string(), why));
                    queue.push_front(release);
                    continue;
                }
                // A Grasp that failed without a slip took nothing (its precondition had the arm
                // empty): the part is left out.
                if let (SkillKind::Grasp, false, Some(part)) =
                    (skill.kind, matches!(f, Failure::Slip(_)), skill.moved())
                {
                    left_out.push(LeftOut {
                        part: part.to_string(),
                        at: skill.index,
                        why: format!("the backend could not take it ({f})"),
                    });
                    continue;
                }
                stop = Some(stopped(format!(
                    "the {} backend failed: {f}",
                    backend.name()
                )));
                break;
            }
        };
        world.apply_effect(kb, skill)?;
        let done = Record {
            pose_error: observed.pose_error,
            ..record(clock + observed.duration, "ok".into())
        };
        clock = done.end;
        records.push(done);
        // The hand let go of the part as it finished (pushed home): the plan's Release of it,
        // the arm's next skill, is done with this one.
        if let Some(part) = &observed.released {
            if let Some(release) = let_go_first(&command.arm, part, &mut queue) {
                world.apply_effect(kb, &release)?;
                records.push(Record {
                    index: release.index,
                    kind: release.kind,
                    arm: command.arm.clone(),
                    start: clock,
                    end: clock,
                    outcome: "ok".into(),
                    pose_error: None,
                });
            }
        }
        if let Some((at, part, why)) = putting_back.take() {
            if skill.removal && skill.moved() == Some(part.as_str()) {
                // What it carried, put onto it in the air to go in with it and let go of (the
                // perfume's straw under its spring), comes off it as it is put back: left out
                // with it. One still held is put back by its own Release.
                for c in carried_by(seq, &part) {
                    let holding = world.predicted(kb, &[c])?.holding;
                    let held = holding.values().any(|h| h.as_deref() == Some(c));
                    if !held && out_at(&left_out, c).is_none() {
                        left_out.push(LeftOut {
                            part: c.to_string(),
                            at,
                            why: format!("it was to go in with {part}, which was left out and put back on the table without it"),
                        });
                    }
                }
                left_out.push(LeftOut { part, at, why });
            } else {
                putting_back = Some((at, part, why));
            }
        }
        // A part let go of in the air, hanging from what was put onto it (the perfume's straw
        // from its spring, once the other arm's insertion needed the room): whether those are
        // still on it says whether it stayed.
        let hanging = match (skill.kind, skill.removal, skill.moved()) {
            (SkillKind::Release, false, Some(p)) if !rests(&world.predicted(kb, &[p])?, p) => {
                world.attached_to(kb, p)?
            }
            _ => Vec::new(),
        };
        let about: Vec<&str> = [skill.moved(), skill.onto()]
            .into_iter()
            .flatten()
            .chain(hanging.iter().map(String::as_str))
            .collect();
        let predicted = world.predicted(kb, &about)?;
        if let Some(mismatch) = compare(&predicted, &observed) {
            let seen = format!("the {} backend reports {mismatch}", backend.name());
            match (missed(skill, &predicted, &observed, &seen), skill.moved()) {
                (Some(Missed::Lost(why)), Some(part)) => {
                    world.lost(kb, skill)?;
                    left_out.push(LeftOut {
                        part: part.to_string(),
                        at: skill.index,
                        why,
                    });
                    continue;
                }
                (Some(Missed::PutBack(release, why)), Some(part)) if putting_back.is_none() => {
                    putting_back = Some((release.index, part.to_string(), why));
                    queue.push_front(release);
                    continue;
                }
                // The part it went onto pushed out of its place (the BDU's idler shaft, held in
                // its bearing by the other arm, by its end cap): this part goes back on the table
                // and is left out, and the arm holding that one puts it in again; once.
                (None, Some(part)) if putting_back.is_none() => {
                    let again = reseat(skill, seq, &records, &predicted, &observed)
                        .filter(|_| reseated.insert(skill.index));
                    if let Some((release, again)) = again {
                        let onto = skill.onto().unwrap_or_default();
                        let why = format!(
                            "its {} skill pushed {onto} out of its place ({seen}); it was put back on the table and {onto} put in again",
                            skill.kind.name()
                        );
                        world.displaced(kb, &again)?;
                        putting_back = Some((release.index, part.to_string(), why));
                        queue.push_front(again);
                        queue.push_front(release);
                        continue;
                    }
                }
                _ => {}
            }
            stop = Some(stopped(seen));
            break;
        }
    }
    world.log(kb, graph, seq, &records, backend.name())?;
    Ok(Report {
        backend: backend.name().to_string(),
        records,
        stop,
        left_out,
    })
}

/// The predicted state of the arms and of the parts a skill touched, as the backend would
/// report it. Limiting the comparison to those parts keeps it constant per skill.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Predicted {
    /// What each arm holds.
    pub holding: BTreeMap<String, Option<String>>,
    /// The parts compared.
    pub about: BTreeSet<String>,
    /// Those of them placed.
    pub placed: BTreeSet<String>,
    /// Attached pairs whose first part is one of them.
    pub attached: BTreeSet<(String, String)>,
}

/// The first difference between prediction and observation, in words.
fn compare(p: &Predicted, o: &Observation) -> Option<String> {
    for (arm, held) in &p.holding {
        let seen = o.holding.get(arm).cloned().flatten();
        if &seen != held {
            return Some(format!(
                "arm {arm} holding {}, predicted {}",
                seen.as_deref().unwrap_or("nothing"),
                held.as_deref().unwrap_or("nothing")
            ));
        }
    }
    let seen_placed: BTreeSet<String> = o
        .placed
        .iter()
        .filter(|x| p.about.contains(*x))
        .cloned()
        .collect();
    let seen_attached: BTreeSet<(String, String)> = o
        .attached
        .iter()
        .filter(|(a, _)| p.about.contains(a))
        .cloned()
        .collect();
    if let Some(x) = p.placed.symmetric_difference(&seen_placed).next() {
        let (said, thought) = if o.placed.contains(x) {
            ("placed", "not")
        } else {
            ("not placed", "placed")
        };
        return Some(format!("{x} {said}, predicted {thought}"));
    }
    if let Some((a, b)) = p.attached.symmetric_difference(&seen_attached).next() {
        return Some(format!("a difference in whether {a} is attached to {b}"));
    }
    None
}
