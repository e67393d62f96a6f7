//! The dispatcher checks preconditions in the store, compares effects with the backend, and
//! stops with a report naming the skill, the fact and the state; the experts' checks catch a
//! broken skill list.

use std::path::Path;

use flexasm::backend::{Command, ExecutionBackend, Failure, Observation, Scene, SymbolicBackend};
use flexasm::dispatch::dispatch;
use flexasm::import::import_path;
use flexasm::interpret::{checks, Cell, Skill, SkillKind, SkillSequence};
use flexasm::KnowledgeBase;

fn switch() -> (KnowledgeBase, oxigraph::model::NamedNode) {
    planned("switch")
}

/// A thesis fixture imported and planned.
fn planned(fixture: &str) -> (KnowledgeBase, oxigraph::model::NamedNode) {
    let kb = KnowledgeBase::new().unwrap();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{fixture}.json"));
    let s = import_path(&kb, &path, false).unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &g).unwrap();
    (kb, g)
}

/// A skill moving `moved` (onto `onto`), written in the thesis's Target/Other columns.
fn skill(
    index: usize,
    kind: SkillKind,
    arm: usize,
    moved: Option<&str>,
    onto: Option<&str>,
) -> Skill {
    let cell = Cell::with_arms(2);
    let (target, other) = match onto {
        Some(o) => (Some(o), moved),
        None => (moved, None),
    };
    Skill {
        index,
        kind,
        arm: Some(arm),
        arm_name: Some(cell.arms[arm].clone()),
        target: target.map(str::to_string),
        other: other.map(str::to_string),
        action: Some(1),
        label: Some("1".into()),
        snapshot: Some("1".into()),
        removal: false,
    }
}

fn sequence(skills: Vec<Skill>) -> SkillSequence {
    SkillSequence {
        cell: Cell::with_arms(2),
        skills,
    }
}

fn good() -> SkillSequence {
    sequence(vec![
        skill(1, SkillKind::Grasp, 0, Some("Baton:1"), None),
        skill(2, SkillKind::Insert, 0, Some("Baton:1"), Some("Case:1")),
        skill(3, SkillKind::Grasp, 1, Some("Pin:1"), None),
        skill(4, SkillKind::Insert, 1, Some("Pin:1"), Some("Baton:1")),
        skill(5, SkillKind::Release, 1, Some("Pin:1"), None),
        skill(6, SkillKind::Release, 0, Some("Baton:1"), None),
    ])
}

#[test]
fn a_correct_sequence_runs_and_is_logged() {
    let (kb, g) = switch();
    let seq = good();
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let report = dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert_eq!(report.records.len(), 6);
    assert!(report
        .records
        .windows(2)
        .all(|w| w[0].end <= w[1].start + 1e-12));
    let q = "PREFIX fa: <https://flexasm.org/ontology/assembly_base#> SELECT (COUNT(?r) AS ?n) { GRAPH ?g { ?r a fa:ExecutionRecord ; fa:outcome \"ok\" ; fa:loggedSkill ?s ; fa:actingArm ?a ; fa:startTime ?t0 ; fa:endTime ?t1 } }";
    let n = match kb.query(q).unwrap() {
        oxigraph::sparql::QueryResults::Solutions(mut s) => {
            s.next().unwrap().unwrap().get("n").unwrap().to_string()
        }
        _ => unreachable!(),
    };
    assert!(n.starts_with("\"6\""), "{n}");
}

#[test]
fn a_failed_precondition_stops_with_the_skill_the_fact_and_the_state() {
    let (kb, g) = switch();
    // Inserting the baton without grasping it first.
    let seq = sequence(vec![skill(
        1,
        SkillKind::Insert,
        0,
        Some("Baton:1"),
        Some("Case:1"),
    )]);
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let report = dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
    let stop = report.stop.expect("must stop");
    assert_eq!(stop.index, 1);
    assert!(stop.skill.contains("Insert left Baton:1"), "{}", stop.skill);
    assert!(
        stop.reason.contains("queries/skills/insert.pre.rq"),
        "{}",
        stop.reason
    );
    assert!(
        stop.state.iter().any(|f| f == "Case:1 is placed"),
        "{:?}",
        stop.state
    );
    assert!(report.records.is_empty(), "nothing executed");
    // Grasping the grounded part is refused as well.
    let seq = sequence(vec![skill(1, SkillKind::Grasp, 1, Some("Case:1"), None)]);
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let stop = dispatch(&kb, &g, &seq, &mut SymbolicBackend::new())
        .unwrap()
        .stop
        .unwrap();
    assert!(stop.reason.contains("grasp.pre.rq"), "{}", stop.reason);
}

/// The symbolic backend, each command executed through `hook` (a fault a physics backend
/// would show).
struct Hooked<F>(SymbolicBackend, F);

type Execute = fn(&Command, &mut SymbolicBackend) -> Result<Observation, Failure>;

impl<F: FnMut(&Command, &mut SymbolicBackend) -> Result<Observation, Failure>> ExecutionBackend
    for Hooked<F>
{
    fn name(&self) -> &str {
        "hooked"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.0.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        (self.1)(c, &mut self.0)
    }
}

/// A backend whose right arm drops whatever it grasps.
fn butterfingers() -> Hooked<Execute> {
    Hooked(SymbolicBackend::new(), |c, b| {
        let mut o = b.execute(c)?;
        if c.kind == SkillKind::Grasp && c.arm == "right" {
            o.holding.insert("right".into(), None);
        }
        Ok(o)
    })
}

#[test]
fn an_effect_the_backend_does_not_confirm_stops_the_run() {
    let (kb, g) = switch();
    let seq = good();
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let report = dispatch(&kb, &g, &seq, &mut butterfingers()).unwrap();
    let stop = report.stop.expect("the mismatch must stop the run");
    assert_eq!(stop.index, 3, "the right arm's grasp");
    assert!(
        stop.reason
            .contains("arm right holding nothing, predicted Pin:1"),
        "{}",
        stop.reason
    );
}

#[test]
fn a_part_the_hand_let_go_of_to_push_it_home_has_its_release_done_with_the_insertion() {
    let (kb, g) = switch();
    let seq = good();
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let ran = std::cell::RefCell::new(Vec::new());
    let mut backend = Hooked(
        SymbolicBackend::new(),
        |c: &Command, b: &mut SymbolicBackend| {
            ran.borrow_mut().push(c.index);
            let mut o = b.execute(c)?;
            // The pin's insertion ends with the hand empty, the pin pushed home.
            if c.kind == SkillKind::Insert && c.part.as_deref() == Some("Pin:1") {
                let release = Command {
                    kind: SkillKind::Release,
                    onto: None,
                    ..c.clone()
                };
                o.holding = b.execute(&release)?.holding;
                o.released = Some("Pin:1".into());
            }
            Ok(o)
        },
    );
    let report = dispatch(&kb, &g, &seq, &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert_eq!(
        *ran.borrow(),
        [1, 2, 3, 4, 6],
        "the pin's Release is not run again"
    );
    let indices: Vec<usize> = report.records.iter().map(|r| r.index).collect();
    assert_eq!(indices, [1, 2, 3, 4, 5, 6]);
    let (insert, release) = (&report.records[3], &report.records[4]);
    assert_eq!(
        (release.kind, release.outcome.as_str()),
        (SkillKind::Release, "ok")
    );
    assert_eq!((release.start, release.end), (insert.end, insert.end));
}

#[test]
fn the_experts_checks_catch_a_broken_skill_list() {
    let grounded = vec!["Case:1".to_string()];
    assert!(checks::check(&good(), &grounded, &[]).is_empty());
    let mut broken = good().skills;
    broken.remove(4); // the right arm never lets go of the pin …
    broken.insert(4, skill(5, SkillKind::Grasp, 1, Some("Case:1"), None)); // … and grasps the case
    let v = checks::check(&sequence(broken), &grounded, &[]);
    let names: Vec<&str> = v.iter().map(|v| v.check).collect();
    assert!(
        names.contains(&checks::ARM_NOT_EMPTY) && names.contains(&checks::GROUNDED_MOVED),
        "{v:?}"
    );
    let dropped = sequence(vec![
        skill(1, SkillKind::Grasp, 0, Some("Baton:1"), None),
        skill(2, SkillKind::Release, 0, Some("Baton:1"), None),
        skill(3, SkillKind::Insert, 0, Some("Baton:1"), Some("Case:1")),
    ]);
    let names: Vec<&str> = checks::check(&dropped, &grounded, &[])
        .iter()
        .map(|v| v.check)
        .collect();
    assert_eq!(names, vec![checks::RELEASED_TOO_EARLY, checks::NOT_GRASPED]);
}

/// A backend that keeps the scene it was given.
struct Recorder(SymbolicBackend, Option<Scene>);

impl ExecutionBackend for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.1 = Some(scene.clone());
        self.0.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        self.0.execute(c)
    }
}

#[test]
fn the_scene_gives_each_part_its_grasp_in_the_part_frame() {
    // The store keeps grasps relative to the centre of mass (Sec. 5.1.3.3); a backend composing
    // them with part poses needs them in the part frame: the model's `Part::grasp`.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/bdu.json");
    let loaded = flexasm::import::load_document(&path).unwrap();
    let kb = KnowledgeBase::new().unwrap();
    let s = kb
        .insert_assembly(&loaded.assembly, &loaded.analysis, false)
        .unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &g).unwrap();
    let seq = flexasm::interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
    let mut rec = Recorder(SymbolicBackend::new(), None);
    dispatch(&kb, &g, &seq, &mut rec).unwrap();
    let scene = rec.1.expect("the dispatcher resets the backend");
    assert_eq!(scene.parts.len(), loaded.assembly.parts.len());
    for (r, p) in scene.parts.iter().zip(&loaded.assembly.parts) {
        assert_eq!(r.name, p.name);
        let d = r.grasp_in_part_frame().inverse() * p.grasp;
        assert!(
            d.translation.vector.norm() < 1e-9 && d.rotation.angle() < 1e-9,
            "{}: {:?} vs {:?}",
            p.name,
            r.grasp_in_part_frame(),
            p.grasp
        );
        assert!((r.center_of_mass - p.center_of_mass).norm() < 1e-12);
    }
    // Delivered attached: every pre-satisfied relation's parts, in whichever snapshot brings
    // them in (the hub's set screw in the first, the idler pulley's flange and set screws in
    // the third).
    let pair = |c: &str, p: &str| (c.to_string(), p.to_string());
    let delivered: Vec<(String, String)> = scene.attached.iter().cloned().collect();
    assert_eq!(
        delivered,
        vec![
            pair("37d-gearmotor-50-70Shaft:1", "37d-gearmotor-50-70:1"),
            pair("M4x10p3:1", "MBRAC60-2-10_p1:1"),
            pair("M4x10p3:2", "MBRAC60-2-10_p1:1"),
            pair("MBRAC60-2-10_p2:1", "MBRAC60-2-10_p1:1"),
            pair("MSSFS3-6:1", "MBRFA30-2-P6_35:1"),
        ]
    );
}

/// A backend whose right arm cannot insert while the left arm still holds the part it goes
/// onto (the two wrists meet): the rapier backend's `Failure::Blocked`.
struct Crowded {
    inner: SymbolicBackend,
    left_holds: bool,
}

impl ExecutionBackend for Crowded {
    fn name(&self) -> &str {
        "crowded"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.inner.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        match (c.kind, c.arm.as_str()) {
            (SkillKind::Insert, "right") if self.left_holds => {
                return Err(Failure::Blocked {
                    holder: "left".into(),
                    part: "Baton:1".into(),
                    why: "the wrists meet".into(),
                });
            }
            (SkillKind::Grasp, "left") => self.left_holds = true,
            (SkillKind::Release, "left") => self.left_holds = false,
            _ => {}
        }
        self.inner.execute(c)
    }
}

#[test]
fn a_skill_blocked_by_the_holding_arm_has_that_arm_let_go_first() {
    let (kb, g) = switch();
    let seq = good();
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let mut backend = Crowded {
        inner: SymbolicBackend::new(),
        left_holds: false,
    };
    let report = dispatch(&kb, &g, &seq, &mut backend).unwrap();
    assert_eq!(report.stop, None, "{:?}", report.stop);
    let order: Vec<usize> = report.records.iter().map(|r| r.index).collect();
    // The pin's insertion is tried, the baton let go of (its Release moved forward, not
    // repeated), the insertion done.
    assert_eq!(order, vec![1, 2, 3, 4, 6, 4, 5]);
    assert!(report.records[3].outcome.starts_with("blocked:"));
    assert!(report.records[4..].iter().all(|r| r.outcome == "ok"));
}

#[test]
fn a_blocked_part_is_put_back_where_the_holding_arm_has_other_work_first() {
    let (kb, g) = switch();
    // The left arm would have to let go of the baton out of turn: it grasps the case first. So
    // the pin cannot go in: it is put back on the table and left out, saying why.
    let mut skills = good().skills;
    skills.insert(4, skill(5, SkillKind::Grasp, 0, Some("Case:1"), None));
    let seq = sequence(skills);
    flexasm::interpret::write(&kb, &g, &seq).unwrap();
    let mut backend = Crowded {
        inner: SymbolicBackend::new(),
        left_holds: false,
    };
    let report = dispatch(&kb, &g, &seq, &mut backend).unwrap();
    let order: Vec<(usize, &str)> = (report.records.iter())
        .map(|r| (r.index, r.outcome.as_str()))
        .collect();
    assert_eq!(order[3].0, 4);
    assert!(order[3].1.starts_with("blocked:"), "{order:?}");
    assert_eq!(order[4], (4, "ok"), "the put-back: {order:?}");
    let pin = report.left_out.iter().find(|l| l.part == "Pin:1").unwrap();
    assert_eq!(pin.at, 4);
    assert!(
        pin.why
            .contains("blocked: the wrists meet; the left arm holding Baton:1"),
        "{}",
        pin.why
    );
    // Then the left arm, still holding the baton, is sent to grasp the case: its
    // precondition stops the run there, not at the pin.
    let stop = report.stop.expect("the case's grasp must stop the run");
    assert_eq!(stop.index, 5, "{stop:?}");
}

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

#[test]
fn a_part_held_in_the_air_for_a_part_left_out_is_put_back_not_dropped() {
    let (kb, g) = planned("perfume");
    // The spring sticks on its way onto the straw and is put back: letting go of the straw,
    // which nothing has put in place, would drop it; it is put back on the table too.
    let (report, commands) = recorded(&kb, &g, &spring_on_straw(7), |c, b| {
        if c.kind == SkillKind::Insert && c.onto.as_deref() == Some("Straw:1") {
            return Err(Failure::Collision("Spring:1 is stuck on Straw:1".into()));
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
