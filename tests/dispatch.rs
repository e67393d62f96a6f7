//! The dispatcher checks preconditions in the store, compares effects with the backend, and
//! stops with a report naming the skill, the fact and the state; the experts' checks catch a
//! broken skill list.

use std::path::Path;

use flexasm::backend::{Command, ExecutionBackend, Failure, Observation, Scene, SymbolicBackend};
use flexasm::dispatch::dispatch;
use flexasm::interpret::{checks, Cell, SkillKind};
use flexasm::KnowledgeBase;

#[path = "common/dispatch.rs"]
mod dispatch_common;

use dispatch_common::*;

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
