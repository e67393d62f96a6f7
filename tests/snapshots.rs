//! Snapshots that put parts elsewhere than the finished assembly (the block world builds one
//! tower, takes it apart and builds another): the poses each snapshot gives, the removal the
//! interpretation asks for, and the world model taking a removed part off the assembly.

use std::path::{Path, PathBuf};

use flexasm::analyze::{relative_in, snapshot_poses};
use flexasm::backend::SymbolicBackend;
use flexasm::dispatch::dispatch;
use flexasm::import;
use flexasm::interpret::{Cell, Skill, SkillKind, SkillSequence};
use flexasm::KnowledgeBase;
use nalgebra::Vector3;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{name}.json"))
}

fn index(asm: &flexasm::model::Assembly, name: &str) -> usize {
    asm.parts.iter().position(|p| p.name == name).unwrap()
}

#[test]
fn an_earlier_snapshot_puts_a_part_where_its_relations_say() {
    let loaded = import::load_document(&fixture("blockworld")).unwrap();
    let asm = &loaded.assembly;
    let poses = snapshot_poses(asm);
    assert_eq!(poses.len(), 2);
    let (a, c, d, g) = (
        index(asm, "A:1"),
        index(asm, "C:1"),
        index(asm, "D:1"),
        index(asm, "G:1"),
    );
    let mm = |v: Vector3<f64>| v * 1e3;
    // Snapshot 1 (Mate:1): C's bottom centre on A's top at (-20, 0, 20) mm from A's centre, A
    // at (70, 30, 20) mm: C's centre at (50, 30, 60) mm. D (Mate:4) on C at (-20, 0, 20): (30,
    // 30, 100) mm, which is also its final pose (on G in snapshot 2).
    let c1 = mm(poses[0][c].translation.vector);
    assert!((c1 - Vector3::new(50.0, 30.0, 60.0)).norm() < 1e-9, "{c1}");
    let d1 = mm(poses[0][d].translation.vector);
    assert!((d1 - Vector3::new(30.0, 30.0, 100.0)).norm() < 1e-9, "{d1}");
    // The grounded part stays; the last snapshot is the CAD assembly.
    assert_eq!(poses[0][a], asm.parts[a].pose);
    for (k, p) in asm.parts.iter().enumerate() {
        assert!((poses[1][k].translation.vector - p.pose.translation.vector).norm() < 1e-12);
    }
    // A pair the last snapshot relates keeps its CAD relative pose in every snapshot.
    let cad = asm.parts[g].pose.inverse() * asm.parts[d].pose;
    assert_eq!(relative_in(asm, 0, d, g), cad);
}

#[test]
fn a_pair_related_in_the_last_snapshot_keeps_its_cad_pose_in_earlier_ones() {
    // The BDU's snapshots differ in loosened and shifted states of the same pairs: those are
    // not modelled, so every snapshot gives the CAD poses.
    let loaded = import::load_document(&fixture("bdu")).unwrap();
    let asm = &loaded.assembly;
    for (s, poses) in snapshot_poses(asm).iter().enumerate() {
        for (k, p) in asm.parts.iter().enumerate() {
            let off = (poses[k].translation.vector - p.pose.translation.vector).norm();
            assert!(off < 1e-9, "snapshot {s}: {} off by {off} m", p.name);
        }
    }
}

/// Imports, plans and interprets the block world.
fn blockworld() -> (KnowledgeBase, oxigraph::model::NamedNode, SkillSequence) {
    let kb = KnowledgeBase::new().unwrap();
    let loaded = import::load_document(&fixture("blockworld")).unwrap();
    let summary = kb
        .insert_assembly(&loaded.assembly, &loaded.analysis, false)
        .unwrap();
    let graph = kb.resolve_assembly(&summary.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &graph).unwrap();
    let (seq, _) = flexasm::interpret::interpret_checked(&kb, &graph, &Cell::with_arms(2)).unwrap();
    (kb, graph, seq)
}

#[test]
fn the_undo_releases_of_the_block_world_are_removals() {
    let (_, _, seq) = blockworld();
    let removals: Vec<usize> = seq
        .skills
        .iter()
        .filter(|s| s.removal)
        .map(|s| s.index)
        .collect();
    // Actions 8–13 take I, H, G, E, D and C off (skills 22–33, a Grasp and a Release each).
    assert_eq!(removals, vec![23, 25, 27, 29, 31, 33]);
    assert!(seq
        .skills
        .iter()
        .filter(|s| s.removal)
        .all(|s| s.kind == SkillKind::Release));
}

#[test]
fn a_removed_part_is_off_the_assembly_in_the_world_model() {
    let (kb, graph, mut seq) = blockworld();
    // Up to the removal of I (skill 23), then a grasp of the grounded part, which must stop the
    // run and show the state.
    seq.skills.truncate(23);
    let stopper = Skill {
        index: 24,
        kind: SkillKind::Grasp,
        target: Some("A:1".into()),
        other: None,
        removal: false,
        ..seq.skills[21].clone()
    };
    seq.skills.push(stopper);
    let report = dispatch(&kb, &graph, &seq, &mut SymbolicBackend::new()).unwrap();
    let stop = report
        .stop
        .expect("the grasp of the grounded part stops the run");
    assert_eq!(stop.index, 24, "{stop:?}");
    let state = &stop.state;
    assert!(!state.iter().any(|f| f.starts_with("I:1 is")), "{state:?}");
    assert!(state.iter().any(|f| f == "H:1 is placed"), "{state:?}");
}

#[test]
fn a_part_with_another_on_it_cannot_be_taken_off() {
    let (kb, graph, mut seq) = blockworld();
    // After snapshot 1 (skill 21), take G off while I still rests on it.
    seq.skills.truncate(21);
    let base = seq.skills[20].clone();
    seq.skills.push(Skill {
        index: 22,
        kind: SkillKind::Grasp,
        target: Some("G:1".into()),
        other: None,
        removal: false,
        ..base.clone()
    });
    seq.skills.push(Skill {
        index: 23,
        kind: SkillKind::Release,
        target: Some("G:1".into()),
        other: None,
        removal: true,
        ..base
    });
    let report = dispatch(&kb, &graph, &seq, &mut SymbolicBackend::new()).unwrap();
    let stop = report.stop.expect("must stop");
    assert_eq!(stop.index, 23);
    assert!(stop.reason.contains("remove.pre.rq"), "{}", stop.reason);
    assert!(
        stop.state.iter().any(|f| f == "I:1 is attached to G:1"),
        "{:?}",
        stop.state
    );
}

#[test]
fn the_whole_block_world_runs_symbolically_with_its_removals() {
    let (kb, graph, seq) = blockworld();
    let report = dispatch(&kb, &graph, &seq, &mut SymbolicBackend::new()).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert_eq!(report.records.len(), 51);
}
