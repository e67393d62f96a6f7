//! Connection inference: precision and recall on our own bench fixture (asserted), the
//! inferred relations make a plannable assembly, and the WRS 2020 unit (skipped when the o2ac
//! data is absent).

use std::path::{Path, PathBuf};

use flexasm::analyze::analyze;
use flexasm::import::load_document;
use flexasm::infer::{self, Basis, Options};
use flexasm::model::Assembly;
use flexasm::store::DEFAULT_DENSITY;
use flexasm::KnowledgeBase;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bench() -> Assembly {
    load_document(&root().join("fixtures/infer/bench.json"))
        .unwrap()
        .assembly
}

fn part(asm: &Assembly, name: &str) -> usize {
    asm.parts.iter().position(|p| p.name == name).unwrap()
}

#[test]
fn bench_precision_and_recall() {
    let asm = bench();
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let s = infer::score(&asm, &inference);
    assert!(
        s.precision() >= 0.9,
        "precision {:.3}: {:?}",
        s.precision(),
        s.extra
    );
    assert!(
        s.recall() >= 0.9,
        "recall {:.3}: {:?}",
        s.recall(),
        s.missed
    );
    assert_eq!((s.truth, s.matched, s.directed), (6, 6, 6), "{s:?}");
    assert_eq!(s.axis_agrees, 6, "every insertion axis is −Z: {s:?}");
    assert!(s.grounded_agrees);
    assert_eq!(inference.grounded, part(&asm, "Base:1"));
    // The screw passes through the plate into the base: it threads into the base.
    let screw = inference
        .connections
        .iter()
        .find(|c| c.child == part(&asm, "Screw:1"))
        .unwrap();
    assert_eq!(screw.parent, part(&asm, "Base:1"));
    assert_eq!(screw.basis, Basis::Engaged);
    assert!(screw.screw_kind());
    // The peg sits in the plate, the cap on the peg.
    let parent_of = |c: &str| {
        inference
            .connections
            .iter()
            .find(|k| k.child == part(&asm, c))
            .map(|k| asm.parts[k.parent].name.clone())
    };
    assert_eq!(parent_of("Peg:1").as_deref(), Some("Plate:1"));
    assert_eq!(parent_of("Cap:1").as_deref(), Some("Peg:1"));
    assert_eq!(parent_of("Block:2").as_deref(), Some("Block:1"));
}

#[test]
fn relations_are_ignored() {
    let asm = bench();
    let mut bare = asm.clone();
    bare.relations.clear();
    for p in &mut bare.parts {
        p.grounded = false;
    }
    let a = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let b = infer::infer(&bare, &Options::for_assembly(&bare)).unwrap();
    let pairs = |i: &infer::Inference| -> Vec<(usize, usize)> {
        i.connections.iter().map(|c| (c.parent, c.child)).collect()
    };
    assert_eq!(pairs(&a), pairs(&b));
    assert_eq!(a.grounded, b.grounded);
}

#[test]
fn a_floating_part_is_not_connected_to_what_it_does_not_touch() {
    // Lift the top block 20 mm: nothing holds it any more, and the score must drop.
    let mut asm = bench();
    let b2 = part(&asm, "Block:2");
    asm.parts[b2].pose.translation.vector.z += 0.02;
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    assert!(inference.unconnected.contains(&b2), "{inference:?}");
    let s = infer::score(&asm, &inference);
    assert!(s.recall() < 0.9, "{s:?}");
    assert_eq!(s.missed, vec!["Block:1 → Block:2".to_string()]);
}

#[test]
fn inferred_relations_make_a_plannable_assembly() {
    let mut asm = bench();
    asm.relations.clear();
    asm.snapshots.clear();
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let planned = infer::with_relations(&asm, &inference);
    assert_eq!(planned.relations.len(), 6);
    let analysis = analyze(&planned, DEFAULT_DENSITY);
    for (r, g) in planned.relations.iter().zip(&analysis.relations) {
        let axis = planned.parts[r.parent].pose.rotation * g.insertion_axis.into_inner();
        assert!(axis.z < -0.99, "{}: axis {axis:?}", r.name);
    }
    let kb = KnowledgeBase::new().unwrap();
    let summary = kb.insert_assembly(&planned, &analysis, false).unwrap();
    let graph = kb.resolve_assembly(summary.graph.as_str()).unwrap();
    let plan = flexasm::plan::plan_assembly(&kb, &graph).unwrap();
    assert_eq!(plan.actions.len(), 6, "{:?}", plan.actions);
    assert_eq!(plan.actions[0].parent, "Base:1");
}

#[test]
fn no_parts_is_an_error() {
    let mut asm = bench();
    asm.parts.clear();
    asm.relations.clear();
    assert!(infer::infer(&asm, &Options::for_assembly(&asm)).is_err());
}

fn o2ac_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("FLEXASM_O2AC_DIR") {
        Some(d) => PathBuf::from(d),
        None => root().join("../shared/data/o2ac"),
    }
    .join("wrs_assembly_2020");
    if dir.join("frames_to_mate.csv").is_file() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: no o2ac WRS 2020 data at {} (set FLEXASM_O2AC_DIR)",
            dir.display()
        );
        None
    }
}

#[test]
fn wrs2020_sidecar_against_its_relations() {
    if o2ac_dir().is_none() {
        return;
    }
    let asm = load_document(&root().join("fixtures/o2ac/wrs2020.yaml"))
        .unwrap()
        .assembly;
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let s = infer::score(&asm, &inference);
    eprintln!(
        "WRS 2020 + sidecar: precision {:.3}, recall {:.3}, missed {:?}, extra {:?}",
        s.precision(),
        s.recall(),
        s.missed,
        s.extra
    );
    assert_eq!(asm.parts[inference.grounded].name, "base:1");
    // Measured 31/32 and 31/35 (docs/inference.md); the belt's three pairs are not inferable.
    assert!(s.precision() >= 0.9, "{s:?}");
    assert!(s.recall() >= 0.85, "{s:?}");
    assert!(s.directed >= 30, "{s:?}");
}

#[test]
fn wrs2020_mating_tree_alone() {
    let Some(dir) = o2ac_dir() else {
        return;
    };
    let asm = load_document(&dir).unwrap().assembly;
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let s = infer::score(&asm, &inference);
    assert_eq!(asm.parts[inference.grounded].name, "base:1");
    assert!(inference.unconnected.is_empty(), "{inference:?}");
    // Measured 10/14: the tree's own interferences (docs/o2ac.md) mislead four pairs.
    assert!(s.precision() >= 0.7 && s.recall() >= 0.7, "{s:?}");
}

#[test]
fn cli_prints_connections_and_score() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flexasm"))
        .args(["infer", "fixtures/infer/bench.json", "--format", "json"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["grounded"], "Base:1");
    assert_eq!(v["connections"].as_array().unwrap().len(), 6);
    assert_eq!(v["score"]["matched"], 6);
    let table = std::process::Command::new(env!("CARGO_BIN_EXE_flexasm"))
        .args(["infer", "fixtures/infer/bench.json", "--up", "sideways"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(!table.status.success(), "a bad --up is a usage error");
}
