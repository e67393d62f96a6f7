//! The dispatcher leaves out what the backend cannot take and goes on: a part out of reach, a
//! part held for one left out, an insertion that failed or did not arrive, a part dropped in the
//! air; each put back on the table where it is held, with the reason.

use flexasm::backend::{Command, ExecutionBackend, Failure, Observation, SymbolicBackend};
use flexasm::dispatch::dispatch;
use flexasm::interpret::{SkillKind, SkillSequence};
use flexasm::KnowledgeBase;

#[path = "common/dispatch.rs"]
mod dispatch_common;

use dispatch_common::*;

/// A backend whose arms cannot reach the baton where it lies.
fn baton_out_of_reach() -> Hooked<Execute> {
    Hooked(SymbolicBackend::new(), |c, b| {
        if c.kind == SkillKind::Grasp && c.part.as_deref() == Some("Baton:1") {
            return Err(Failure::Unreachable("Baton:1 is out of reach".into()));
        }
        b.execute(c)
    })
}

#[test]
fn a_part_that_cannot_be_taken_is_left_out_and_the_rest_goes_on() {
    let (kb, g) = switch();
    // The baton cannot be taken: the pin, which goes onto it, is left out with it.
    let seq = good();
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let mut backend = baton_out_of_reach();
    let report = dispatch(&kb, &g, &seq, &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    let outcomes: Vec<(usize, &str)> = (report.records.iter())
        .map(|r| (r.index, r.outcome.as_str()))
        .collect();
    assert_eq!(outcomes.len(), 6, "{outcomes:?}");
    assert_eq!(outcomes[0], (1, "unreachable: Baton:1 is out of reach"));
    for i in [1, 5] {
        let o = outcomes[i].1;
        assert!(
            o.starts_with("not done: Baton:1 left out at skill 1: the backend could not take it"),
            "{o}"
        );
    }
    for i in [2, 3, 4] {
        assert_eq!(
            outcomes[i].1,
            "not done: Pin:1 left out at skill 3: it goes onto Baton:1, which was left out"
        );
    }
}

/// Writes `seq` and dispatches it on the symbolic backend with every command run by `hook`;
/// checks that the run did not stop and returns the report with the commands sent (index,
/// kind, removal).
fn recorded(
    kb: &KnowledgeBase,
    g: &oxigraph::model::NamedNode,
    seq: &SkillSequence,
    mut hook: impl FnMut(&Command, &mut SymbolicBackend) -> Result<Observation, Failure>,
) -> (flexasm::dispatch::Report, Vec<(usize, SkillKind, bool)>) {
    flexasm::interpret::write(kb, g, seq).unwrap();
    let mut commands = Vec::new();
    let mut backend = Hooked(
        SymbolicBackend::new(),
        |c: &Command, b: &mut SymbolicBackend| {
            commands.push((c.index, c.kind, c.removal));
            hook(c, b)
        },
    );
    let report = dispatch(kb, g, seq, &mut backend).unwrap();
    drop(backend);
    assert!(report.stop.is_none(), "{:?}", report.stop);
    (report, commands)
}

#[test]
fn a_part_held_for_a_part_left_out_is_put_back_and_left_out_too() {
    let (kb, g) = switch();
    // The pin is taken first; then the baton it goes onto cannot be: the pin goes back on the
    // table (a removal Release, logged under the insertion's number) and is left out.
    let seq = sequence(vec![
        skill(1, SkillKind::Grasp, 1, Some("Pin:1"), None),
        skill(2, SkillKind::Grasp, 0, Some("Baton:1"), None),
        skill(3, SkillKind::Insert, 0, Some("Baton:1"), Some("Case:1")),
        skill(4, SkillKind::Insert, 1, Some("Pin:1"), Some("Baton:1")),
        skill(5, SkillKind::Release, 1, Some("Pin:1"), None),
        skill(6, SkillKind::Release, 0, Some("Baton:1"), None),
    ]);
    let (report, commands) = recorded(&kb, &g, &seq, |c, b| {
        if c.kind == SkillKind::Grasp && c.part.as_deref() == Some("Baton:1") {
            return Err(Failure::Unreachable("Baton:1 is out of reach".into()));
        }
        b.execute(c)
    });
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Grasp, false),
            (4, SkillKind::Release, true),
        ]
    );
    let pin = report.left_out.iter().find(|l| l.part == "Pin:1").unwrap();
    assert_eq!(
        (pin.at, pin.why.as_str()),
        (4, "it goes onto Baton:1, which was left out")
    );
    let outcomes: Vec<(usize, &str)> = (report.records.iter())
        .map(|r| (r.index, r.outcome.as_str()))
        .collect();
    assert_eq!(outcomes[2].0, 3);
    assert_eq!(outcomes[3], (4, "ok"), "the put-back: {outcomes:?}");
    assert_eq!(
        outcomes[4],
        (
            4,
            "not done: Pin:1 left out at skill 4: it goes onto Baton:1, which was left out"
        )
    );
    assert_eq!(outcomes.len(), 7, "{outcomes:?}");
}

/// The switch's good sequence with the pin's insertion run by `insert` (the rest symbolic):
/// checks that the pin went back on the table (a removal Release under the insertion's number)
/// and that the baton was still let go of; returns the report.
fn pin_put_back(insert: Execute) -> flexasm::dispatch::Report {
    let (kb, g) = switch();
    let (report, commands) = recorded(&kb, &g, &good(), |c, b| {
        if c.kind == SkillKind::Insert && c.part.as_deref() == Some("Pin:1") {
            return insert(c, b);
        }
        b.execute(c)
    });
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Insert, false),
            (3, SkillKind::Grasp, false),
            (4, SkillKind::Insert, false),
            (4, SkillKind::Release, true),
            (6, SkillKind::Release, false),
        ]
    );
    report
}

#[test]
fn a_part_whose_insertion_fails_is_put_back_and_left_out() {
    // The pin sticks on its way in: it is put back and left out, saying why.
    let report = pin_put_back(|_, _| {
        Err(Failure::Collision(
            "Pin:1 is stuck 6.7 mm from its place".into(),
        ))
    });
    let pin = report.left_out.iter().find(|l| l.part == "Pin:1").unwrap();
    assert_eq!(pin.at, 4);
    assert!(
        pin.why
            .starts_with("its Insert skill failed (collision: Pin:1 is stuck")
            && pin.why.ends_with("it was put back on the table"),
        "{}",
        pin.why
    );
    let outcomes: Vec<(usize, &str)> = (report.records.iter())
        .map(|r| (r.index, r.outcome.as_str()))
        .collect();
    assert_eq!(outcomes[4], (4, "ok"), "the put-back: {outcomes:?}");
    assert!(
        outcomes[5]
            .1
            .starts_with("not done: Pin:1 left out at skill 4"),
        "{outcomes:?}"
    );
    assert_eq!(outcomes[6], (6, "ok"), "{outcomes:?}");
    assert_eq!(outcomes.len(), 7, "{outcomes:?}");
}

#[test]
fn a_part_an_insertion_did_not_bring_to_its_place_is_put_back_and_left_out() {
    // The pin's insertion runs, but the backend sees the pin short of its place, still held:
    // it is put back and left out, saying what the backend saw.
    let report = pin_put_back(|c, b| {
        let mut seen = b.execute(c)?;
        seen.placed.remove("Pin:1");
        Ok(seen)
    });
    let pin = report.left_out.iter().find(|l| l.part == "Pin:1").unwrap();
    assert_eq!(
        (pin.at, pin.why.as_str()),
        (
            4,
            "it did not reach its place (the hooked backend reports Pin:1 not placed, \
             predicted placed); it was put back on the table"
        )
    );
}

/// The parts a run left out, with the skill at which each was.
fn parts_left_out(report: &flexasm::dispatch::Report) -> Vec<(&str, usize)> {
    (report.left_out.iter())
        .map(|l| (l.part.as_str(), l.at))
        .collect()
}

/// The perfume's spring put onto its straw held in the air by the right arm, then into the
/// bottle with it: skills 1–6 as the plan has them, the straw let go of at `release_at`.
fn spring_on_straw(release_at: usize) -> SkillSequence {
    let mut skills = vec![
        skill(1, SkillKind::Grasp, 0, Some("Spring:1"), None),
        skill(2, SkillKind::Grasp, 1, Some("Straw:1"), None),
        skill(3, SkillKind::Insert, 0, Some("Spring:1"), Some("Straw:1")),
        skill(5, SkillKind::Insert, 0, Some("Spring:1"), Some("Bottle:1")),
        skill(6, SkillKind::Release, 0, Some("Spring:1"), None),
    ];
    let at = (skills.iter().position(|s| s.index > release_at)).unwrap_or(skills.len());
    skills.insert(
        at,
        skill(release_at, SkillKind::Release, 1, Some("Straw:1"), None),
    );
    sequence(skills)
}

/// [`spring_on_straw`] dispatched with the spring's insertion onto `onto` stuck.
fn spring_stuck_on(
    release_at: usize,
    onto: &str,
) -> (flexasm::dispatch::Report, Vec<(usize, SkillKind, bool)>) {
    let (kb, g) = planned("perfume");
    recorded(&kb, &g, &spring_on_straw(release_at), |c, b| {
        if c.kind == SkillKind::Insert && c.onto.as_deref() == Some(onto) {
            return Err(Failure::Collision(format!("Spring:1 is stuck on {onto}")));
        }
        b.execute(c)
    })
}

#[test]
fn a_part_held_in_the_air_for_a_part_left_out_is_put_back_not_dropped() {
    // The spring sticks on its way onto the straw and is put back: letting go of the straw,
    // which nothing has put in place, would drop it; it is put back on the table too.
    let (report, commands) = spring_stuck_on(7, "Straw:1");
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Grasp, false),
            (3, SkillKind::Insert, false),
            (3, SkillKind::Release, true),
            (7, SkillKind::Release, true),
        ]
    );
    assert_eq!(
        parts_left_out(&report),
        vec![("Spring:1", 3), ("Straw:1", 7)]
    );
    assert!(
        report.left_out[1]
            .why
            .starts_with("it was to go in with Spring:1, which was left out;"),
        "{}",
        report.left_out[1].why
    );
}

#[test]
fn a_part_let_go_of_in_the_air_that_drops_out_of_the_part_on_it_is_left_out() {
    let (kb, g) = planned("perfume");
    // The right arm lets go of the straw before the spring goes into the bottle (as a blocked
    // insertion has it do): the backend sees the straw no longer in the spring.
    let off = ("Spring:1".to_string(), "Straw:1".to_string());
    let mut dropped = false;
    let (report, commands) = recorded(&kb, &g, &spring_on_straw(4), |c, b| {
        let mut seen = b.execute(c)?;
        dropped |= c.kind == SkillKind::Release && c.part.as_deref() == Some("Straw:1");
        if dropped {
            seen.attached.remove(&off);
        }
        Ok(seen)
    });
    assert_eq!(commands.len(), 6, "the rest goes on: {commands:?}");
    let straw = report
        .left_out
        .iter()
        .find(|l| l.part == "Straw:1")
        .unwrap();
    assert_eq!(straw.at, 4);
    assert!(
        straw
            .why
            .starts_with("let go of in the air, it dropped out of Spring:1"),
        "{}",
        straw.why
    );
    assert_eq!(report.left_out.len(), 1, "{:?}", report.left_out);
    // Without the drop, the same plan leaves nothing out.
    let (report, _) = recorded(&kb, &g, &spring_on_straw(4), |c, b| b.execute(c));
    assert!(report.left_out.is_empty(), "{:?}", report.left_out);
}

#[test]
fn a_part_carried_by_a_part_put_back_is_left_out_with_it() {
    // The straw, let go of, hangs from the spring; the spring sticks on its way into the bottle
    // and is put back: the straw, which no skill puts in on its own, is left out with it.
    let (report, commands) = spring_stuck_on(4, "Bottle:1");
    assert!(
        commands.contains(&(5, SkillKind::Release, true)),
        "the spring is put back: {commands:?}"
    );
    assert_eq!(
        parts_left_out(&report),
        vec![("Straw:1", 5), ("Spring:1", 5)]
    );
    assert_eq!(
        report.left_out[0].why,
        "it was to go in with Spring:1, which was left out and put back on the table without it"
    );
}

#[test]
fn a_part_lost_from_the_hand_before_its_put_back_is_taken_again_and_put_back() {
    let (kb, g) = switch();
    // The pin sticks on its way in; when the arm is to put it back, it is no longer in the hand
    // (a slip): the dispatcher has it taken again from where it lies, then put back.
    let mut slipped = false;
    let (report, commands) = recorded(&kb, &g, &good(), |c, b| {
        if c.kind == SkillKind::Insert && c.part.as_deref() == Some("Pin:1") {
            return Err(Failure::Collision("Pin:1 is stuck".into()));
        }
        if c.kind == SkillKind::Release && c.removal && !slipped {
            slipped = true;
            b.execute(&Command {
                removal: false,
                ..c.clone()
            })?;
            return Err(Failure::Slip("Pin:1 is no longer in the hand".into()));
        }
        b.execute(c)
    });
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Insert, false),
            (3, SkillKind::Grasp, false),
            (4, SkillKind::Insert, false),
            (4, SkillKind::Release, true),
            (4, SkillKind::Grasp, false),
            (4, SkillKind::Release, true),
            (6, SkillKind::Release, false),
        ]
    );
    assert_eq!(parts_left_out(&report), vec![("Pin:1", 4)]);
}

#[test]
fn a_part_put_back_takes_the_parts_delivered_in_it_along() {
    let (kb, g) = planned("bdu");
    // The idler pulley comes with its flange and two set screws in it (pre-satisfied relations):
    // attached to it, yet they do not keep it from being put back when its insertion fails.
    let (pulley, shaft) = ("MBRAC60-2-10_p1:1", "SSFHRT10-75-M4-FC55-G20_s:1");
    let seq = sequence(vec![
        skill(1, SkillKind::Grasp, 1, Some(shaft), None),
        skill(2, SkillKind::Grasp, 0, Some(pulley), None),
        skill(3, SkillKind::Insert, 0, Some(pulley), Some(shaft)),
        skill(4, SkillKind::Release, 0, Some(pulley), None),
    ]);
    let (report, commands) = recorded(&kb, &g, &seq, |c, b| {
        if c.kind == SkillKind::Insert {
            return Err(Failure::Collision(format!("{pulley} is stuck")));
        }
        b.execute(c)
    });
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Grasp, false),
            (3, SkillKind::Insert, false),
            (3, SkillKind::Release, true),
        ]
    );
    assert_eq!(parts_left_out(&report), vec![(pulley, 3)]);
}

#[test]
fn an_insertion_that_pushes_its_parent_out_of_place_is_undone_and_the_parent_put_in_again() {
    let (kb, g) = switch();
    // The pin's insertion pushes the baton, still held by the left arm, out of its place in the
    // case: the pin is put back and left out, and the left arm puts the baton in again.
    let mut pushed = false;
    let (report, commands) = recorded(&kb, &g, &good(), |c, b| {
        let mut seen = b.execute(c)?;
        if c.kind == SkillKind::Insert && c.part.as_deref() == Some("Pin:1") && !pushed {
            pushed = true;
            seen.placed.remove("Baton:1");
        }
        Ok(seen)
    });
    assert_eq!(
        commands,
        vec![
            (1, SkillKind::Grasp, false),
            (2, SkillKind::Insert, false),
            (3, SkillKind::Grasp, false),
            (4, SkillKind::Insert, false),
            (4, SkillKind::Release, true),
            (2, SkillKind::Insert, false),
            (6, SkillKind::Release, false),
        ]
    );
    let pin = report.left_out.iter().find(|l| l.part == "Pin:1").unwrap();
    assert_eq!(pin.at, 4);
    assert!(
        pin.why
            .starts_with("its Insert skill pushed Baton:1 out of its place")
            && pin
                .why
                .ends_with("it was put back on the table and Baton:1 put in again"),
        "{}",
        pin.why
    );
    assert_eq!(report.left_out.len(), 1, "{:?}", report.left_out);
}
