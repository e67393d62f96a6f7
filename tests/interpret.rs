//! The dual-arm interpretation reproduces the thesis's skill tables row by row, every
//! interpreted plan passes the experts' checks, and the N-arm generalisation says what it cannot do.

use std::path::{Path, PathBuf};

use flexasm::backend::SymbolicBackend;
use flexasm::import::import_path;
use flexasm::interpret::{self, cells, checks, Cell};
use flexasm::KnowledgeBase;

const FIXTURES: [&str; 6] = [
    "switch",
    "perfume",
    "clutch_outer",
    "clutch_inner",
    "blockworld",
    "bdu",
];

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis")
}

fn planned(name: &str) -> (KnowledgeBase, oxigraph::model::NamedNode) {
    let kb = KnowledgeBase::new().unwrap();
    let s = import_path(&kb, &dir().join(format!("{name}.json")), false).unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &g).unwrap();
    (kb, g)
}

fn expected(name: &str) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(dir().join(format!("expected/{name}.skills.csv"))).unwrap();
    assert_eq!(
        r.headers().unwrap().iter().collect::<Vec<_>>(),
        interpret::COLUMNS.to_vec()
    );
    r.records()
        .map(|row| row.unwrap().iter().map(str::to_string).collect())
        .collect()
}

fn reproduces(name: &str, rows: usize) {
    let (kb, g) = planned(name);
    let seq = interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
    let want = expected(name);
    let got: Vec<Vec<String>> = seq.skills.iter().map(|s| cells(s).to_vec()).collect();
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "{name}: skill {} differs from the table", i + 1);
    }
    assert_eq!(got.len(), want.len(), "{name}: number of skills");
    assert_eq!(
        want.len(),
        rows,
        "{name}: the transcription has {rows} rows"
    );
}

#[test]
fn switch_fig_7_10() {
    reproduces("switch", 6);
}

#[test]
fn perfume_fig_7_11() {
    reproduces("perfume", 11);
}

#[test]
fn clutch_outer_fig_7_12() {
    reproduces("clutch_outer", 36);
}

#[test]
fn clutch_inner_fig_7_13() {
    reproduces("clutch_inner", 50);
}

#[test]
fn belt_drive_unit_fig_7_14_to_7_16() {
    reproduces("bdu", 89);
}

#[test]
fn block_world_sec_7_2_4_one_arm_add_remove_pattern() {
    reproduces("blockworld", 51);
}

#[test]
fn every_interpreted_plan_passes_the_experts_checks_and_dispatches() {
    for name in FIXTURES {
        for arms in [2, 3] {
            let (kb, g) = planned(name);
            let seq = interpret::interpret(&kb, &g, &Cell::with_arms(arms)).unwrap();
            let view = interpret::load(&kb, &g).unwrap();
            let violations = checks::check(&seq, &view.grounded, &view.delivered());
            assert!(violations.is_empty(), "{name}, {arms} arms: {violations:?}");
            let report =
                flexasm::dispatch::dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
            assert!(
                report.stop.is_none(),
                "{name}, {arms} arms: {}",
                report.stop.unwrap()
            );
            assert_eq!(report.records.len(), seq.skills.len());
        }
    }
}

#[test]
fn one_arm_works_where_no_part_must_be_held_and_says_why_elsewhere() {
    for name in ["switch", "clutch_outer", "clutch_inner", "blockworld"] {
        let (kb, g) = planned(name);
        let seq = interpret::interpret(&kb, &g, &Cell::with_arms(1)).unwrap();
        let view = interpret::load(&kb, &g).unwrap();
        assert!(
            checks::check(&seq, &view.grounded, &view.delivered()).is_empty(),
            "{name}"
        );
        assert!(seq
            .skills
            .iter()
            .all(|s| s.arm_name.as_deref().is_none_or(|a| a == "arm")));
    }
    for (name, action) in [
        ("perfume", "action 1 (Straw:1 → Spring:1)"),
        ("bdu", "action 24 (BGPSL6-9-L30-F7:1 → MBGA30-2:1)"),
    ] {
        let (kb, g) = planned(name);
        let e = interpret::interpret(&kb, &g, &Cell::with_arms(1))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(action) && e.contains("subassembly needs two arms"),
            "{name}: {e}"
        );
    }
}

#[test]
fn the_export_carries_plan_skills_and_log_and_conforms() {
    let (kb, g) = planned("bdu");
    let seq = interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
    flexasm::dispatch::dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
    // Interpreting twice replaces the sequence.
    let before = kb.len().unwrap();
    interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
    assert_eq!(kb.len().unwrap(), before);
    let schema =
        flexasm::ontology::Schema::from_triples(&flexasm::ontology::schema_triples().unwrap());
    let findings = flexasm::ontology::check_graph(&schema, &kb.graph_triples(&g).unwrap());
    assert!(findings.is_empty(), "{findings:?}");
    let owl =
        flexasm::export::export(&kb, &g, flexasm::export::ExportFormat::NTriples, false).unwrap();
    let owl = String::from_utf8(owl).unwrap();
    for class in [
        "Plan>",
        "ScrewSkill>",
        "ShiftSkill>",
        "MultiContactSkill>",
        "ExecutionRecord>",
        "Arm>",
    ] {
        assert!(
            owl.contains(&format!("assembly_base#{class}")),
            "export lacks {class}"
        );
    }
}
