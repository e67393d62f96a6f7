//! The planner reproduces the thesis's plan tables row by row, and stores its plan properly.

use std::path::{Path, PathBuf};

use flexasm::import::import_path;
use flexasm::ontology::{self, Schema};
use flexasm::plan::{self, cells};
use flexasm::KnowledgeBase;
use oxigraph::model::Term;
use oxigraph::sparql::QueryResults;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{name}.json"))
}

/// The thesis's table for `name`, transcribed in `fixtures/thesis/expected/`.
fn expected(name: &str) -> Vec<Vec<String>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("fixtures/thesis/expected/{name}.plan.csv"));
    let mut r = csv::Reader::from_path(&path).unwrap();
    assert_eq!(
        r.headers().unwrap().iter().collect::<Vec<_>>(),
        plan::COLUMNS.to_vec(),
        "{} has the thesis's columns",
        path.display()
    );
    r.records()
        .map(|row| row.unwrap().iter().map(str::to_string).collect())
        .collect()
}

fn planned(name: &str) -> (KnowledgeBase, plan::Plan) {
    let kb = KnowledgeBase::new().unwrap();
    let s = import_path(&kb, &fixture(name), false).unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    let p = plan::plan_assembly(&kb, &g).unwrap();
    (kb, p)
}

fn reproduces(name: &str) {
    let (_, p) = planned(name);
    let want = expected(name);
    let got: Vec<Vec<String>> = p.actions.iter().map(|a| cells(a).to_vec()).collect();
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "{name}: row {} differs from the thesis", i + 1);
    }
    assert_eq!(
        got.len(),
        want.len(),
        "{name}: {} actions, the thesis has {}",
        got.len(),
        want.len()
    );
}

#[test]
fn switch_fig_7_1c() {
    reproduces("switch");
}

#[test]
fn perfume_bottle_7_1_2() {
    reproduces("perfume");
}

#[test]
fn clutch_outer_fig_7_3c() {
    reproduces("clutch_outer");
}

#[test]
fn clutch_inner_fig_7_4c() {
    reproduces("clutch_inner");
}

#[test]
fn block_world_fig_7_5e() {
    reproduces("blockworld");
}

#[test]
fn belt_drive_unit_fig_7_9() {
    reproduces("bdu");
    assert_eq!(expected("bdu").len(), 46);
}

fn count(kb: &KnowledgeBase, q: &str) -> usize {
    let q = format!("PREFIX fa: <https://flexasm.org/ontology/assembly_base#>\n{q}");
    match kb.query(&q).unwrap() {
        QueryResults::Solutions(mut rows) => match rows.next().unwrap().unwrap().get("n") {
            Some(Term::Literal(l)) => l.value().parse().unwrap(),
            other => panic!("{other:?}"),
        },
        _ => panic!("not a SELECT"),
    }
}

#[test]
fn the_plan_is_in_the_store_and_replanning_replaces_it() {
    let (kb, p) = planned("bdu");
    let actions = "SELECT (COUNT(?a) AS ?n) { GRAPH ?g { ?p a fa:Plan ; fa:hasAction ?a . ?a fa:actionIndex ?i ; fa:actionConnection ?c ; fa:originSnapshot ?s } }";
    assert_eq!(count(&kb, actions), 46);
    let undos = "SELECT (COUNT(?a) AS ?n) { GRAPH ?g { ?a a fa:Action ; fa:isUndo true } }";
    assert_eq!(
        count(&kb, undos),
        p.actions.iter().filter(|a| a.undo).count()
    );
    assert_eq!(count(&kb, undos), 5, "BDU undo rows 22, 39, 40, 43, 45");
    let before = kb.len().unwrap();
    let again = plan::plan_assembly(&kb, &p.graph).unwrap();
    assert_eq!(again.actions, p.actions);
    assert_eq!(
        kb.len().unwrap(),
        before,
        "planning twice must not duplicate the plan"
    );
    assert_eq!(
        count(
            &kb,
            "SELECT (COUNT(?p) AS ?n) { GRAPH ?g { ?p a fa:Plan } }"
        ),
        1
    );
    // FindDifferences marks: snapshot 2 changes exactly the tightened set screw's connection.
    let changed = "SELECT (COUNT(?c) AS ?n) { GRAPH ?g { ?s fa:snapshotIndex 2 ; fa:hasConnection ?c . ?c fa:isChanged true } }";
    assert_eq!(count(&kb, changed), 1);
}

#[test]
fn the_graph_with_its_plan_still_conforms_to_the_schema() {
    let schema = Schema::from_triples(&ontology::schema_triples().unwrap());
    for name in [
        "switch",
        "perfume",
        "clutch_outer",
        "clutch_inner",
        "blockworld",
        "bdu",
    ] {
        let (kb, p) = planned(name);
        let findings = ontology::check_graph(&schema, &kb.graph_triples(&p.graph).unwrap());
        assert!(findings.is_empty(), "{name}: {findings:?}");
        let owl =
            flexasm::export::export(&kb, &p.graph, flexasm::export::ExportFormat::RdfXml, false)
                .unwrap();
        let file =
            std::env::temp_dir().join(format!("flexasm-plan-{}-{name}.owl", std::process::id()));
        std::fs::write(&file, owl).unwrap();
        let back = KnowledgeBase::new().unwrap();
        import_path(&back, &file, false).unwrap();
        let n = count(
            &back,
            "SELECT (COUNT(?a) AS ?n) { GRAPH ?g { ?p a fa:Plan ; fa:hasAction ?a } }",
        );
        assert_eq!(
            n,
            p.actions.len(),
            "{name}: the exported OWL carries the plan"
        );
    }
}
