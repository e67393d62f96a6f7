//! Independent OWL checks with horned-owl 4 (an RDF/XML → OWL 2 structural parser, no reasoner)
//! of flexasm's standalone RDF/XML exports: the format's own example, the thesis fixtures and
//! the o2ac assemblies are imported, planned, interpreted, dispatched and exported, and the
//! export must parse completely, with every term declared, no illegal punning, no imports and
//! the whole schema in it, and with as many individuals of each kind as the importer counted.
//! The checks are in tests/common/owl_horned.rs; the schema and fixtures/invalid are checked in
//! tests/owl_horned.rs.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use horned_owl::model::{AnnotatedComponent, Component, NamedOWLEntityKind, RcStr};

#[path = "common/owl_horned.rs"]
mod owl_common;

use owl_common::*;

/// The complete example of docs/assembly-format.md, kept here so the export path is tested even
/// while `fixtures/thesis/` is empty.
const EXAMPLE_DOCUMENT: &str = r#"{
  "flexasm": "assembly/1",
  "name": "switch",
  "label": "Toggle switch (thesis 7.1.1)",
  "length_unit": "mm",
  "parts": [
    {"name": "Case:1", "grounded": true, "pose": {"position": [0, 0, 10]},
     "shape": {"box": {"size": [30, 20, 20]}}},
    {"name": "Baton:1", "pose": {"position": [0, 0, 25]},
     "shape": {"box": {"size": [8, 8, 30]}}},
    {"name": "Pin:1", "pose": {"position": [0, 0, 25], "rpy": [1.5707963, 0, 0]},
     "shape": {"cylinder": {"radius": 1, "height": 20}}}
  ],
  "relations": [
    {"name": "Insert:1", "type": "insert", "child": "Baton:1", "parent": "Case:1",
     "child_surface": {"point": [0, 0, -5], "normal": [0, 0, -1]},
     "parent_surface": {"point": [0, 0, 10], "normal": [0, 0, 1]}},
    {"name": "Insert:2", "type": "insert", "child": "Pin:1", "parent": "Baton:1",
     "child_surface": {"point": [0, 0, 4], "normal": [0, 0, -1]},
     "parent_surface": {"point": [0, -4, 0], "normal": [0, -1, 0]}}
  ]
}
"#;

// ---------------------------------------------------------------------------------------------
// (b) standalone exports of the thesis fixtures (and of the format's own example)
// ---------------------------------------------------------------------------------------------

/// Imports `path`, exports it standalone as RDF/XML and checks the result with horned-owl.
fn check_standalone_export(path: &Path, schema: &Parsed) -> String {
    let kb = flexasm::KnowledgeBase::new().expect("knowledge base");
    let summary = flexasm::import::import_path(&kb, path, false)
        .unwrap_or_else(|e| panic!("{}: import failed: {e}", path.display()));
    let graph = kb
        .resolve_assembly(&summary.graph)
        .expect("imported graph resolves");
    // Export with the plan, as `flexasm run` does: Plan and Action individuals must parse too.
    let plan = flexasm::plan::plan_assembly(&kb, &graph).expect("the fixture plans");
    assert!(!plan.actions.is_empty(), "{}: empty plan", path.display());
    // … and with the skill sequence and the execution log, as `flexasm run` exports it.
    let cell = flexasm::interpret::Cell::with_arms(2);
    let seq = flexasm::interpret::interpret(&kb, &graph, &cell).expect("the plan interprets");
    let report = flexasm::dispatch::dispatch(
        &kb,
        &graph,
        &seq,
        &mut flexasm::backend::SymbolicBackend::new(),
    )
    .expect("the skills dispatch");
    assert!(
        report.stop.is_none(),
        "{}: dispatch stopped",
        path.display()
    );
    let bytes = flexasm::export::export(&kb, &graph, flexasm::export::ExportFormat::RdfXml, true)
        .expect("standalone RDF/XML export");
    let what = format!("standalone export of {}", path.display());
    let p = parse_rdfxml(&bytes).unwrap_or_else(|e| panic!("horned-owl rejects the {what}: {e}"));

    let problems = structural_problems(&p);
    assert!(
        problems.is_empty(),
        "horned-owl finds {} problem(s) in the {what}:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
    assert_eq!(
        imports(&p.ontology),
        Vec::<String>::new(),
        "{what}: standalone means no owl:imports"
    );

    // Standalone means the whole schema is in the file: every schema axiom except the schema's
    // own ontology header.
    let exported: BTreeSet<&AnnotatedComponent<RcStr>> = p.ontology.iter().collect();
    let missing: Vec<String> = schema
        .ontology
        .iter()
        .filter(|ac| {
            !matches!(
                ac.component,
                Component::OntologyID(_) | Component::DocIRI(_) | Component::OntologyAnnotation(_)
            )
        })
        .filter(|ac| !exported.contains(ac))
        .take(5)
        .map(|ac| format!("{:?}", ac.component))
        .collect();
    assert!(
        missing.is_empty(),
        "{what}: schema axioms missing, e.g. {missing:?}"
    );

    // Counts that can fail for a real reason: what horned-owl sees against the importer's summary.
    let parts = individuals_of(&p.ontology, &one(format!("{FA}Part")));
    assert_eq!(
        parts.len(),
        summary.parts,
        "{what}: individuals asserted fa:Part"
    );
    let actions = individuals_of(&p.ontology, &one(format!("{FA}Action")));
    assert_eq!(
        actions.len(),
        plan.actions.len(),
        "{what}: individuals asserted fa:Action"
    );
    let records = individuals_of(&p.ontology, &one(format!("{FA}ExecutionRecord")));
    assert_eq!(
        records.len(),
        report.records.len(),
        "{what}: individuals asserted fa:ExecutionRecord"
    );
    let snapshots = individuals_of(&p.ontology, &one(format!("{FA}Snapshot")));
    assert_eq!(
        snapshots.len(),
        summary.snapshots,
        "{what}: individuals asserted fa:Snapshot"
    );
    let mut relation_kinds: BTreeSet<String> = [
        format!("{FA}Relation"),
        format!("{FA}Joint"),
        format!("{FA}Constraint"),
    ]
    .into();
    relation_kinds.extend(direct_subclasses(&schema.ontology, &format!("{FA}Joint")));
    relation_kinds.extend(direct_subclasses(
        &schema.ontology,
        &format!("{FA}Constraint"),
    ));
    let relations = individuals_of(&p.ontology, &relation_kinds);
    assert_eq!(
        relations.len(),
        summary.relations,
        "{what}: individuals of a relation kind"
    );
    let assemblies = individuals_of(&p.ontology, &one(format!("{FA}Assembly")));
    assert_eq!(
        assemblies.len(),
        1,
        "{what}: one fa:Assembly individual, got {assemblies:?}"
    );
    let assembly = assemblies.iter().next().unwrap();
    let has_part = object_values(&p.ontology, assembly, &format!("{FA}hasPart"));
    assert_eq!(
        has_part, parts,
        "{what}: fa:hasPart of the assembly = the fa:Part individuals"
    );
    let has_snapshot = object_values(&p.ontology, assembly, &format!("{FA}hasSnapshot"));
    assert_eq!(
        has_snapshot, snapshots,
        "{what}: fa:hasSnapshot = the fa:Snapshot individuals"
    );
    // Every part is a declared named individual (flexasm writes owl:NamedIndividual for each).
    let declared = declarations(&p.ontology);
    for part in &parts {
        assert!(
            declared
                .get(part)
                .is_some_and(|k| k.contains(&NamedOWLEntityKind::NamedIndividual)),
            "{what}: part <{part}> is not declared owl:NamedIndividual"
        );
    }
    format!(
        "{}: {} parts, {} relations, {} snapshots, {} OWL components",
        summary.name,
        parts.len(),
        relations.len(),
        snapshots.len(),
        p.ontology.iter().count()
    )
}

#[test]
fn format_example_exports_standalone_cleanly() {
    let dir = std::env::temp_dir().join(format!("flexasm-owl-horned-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("switch.json");
    std::fs::write(&path, EXAMPLE_DOCUMENT).unwrap();
    let line = check_standalone_export(&path, &schema());
    let _ = std::fs::remove_dir_all(&dir);
    println!("{line}");
}

#[test]
fn thesis_fixtures_export_standalone_cleanly() {
    let fixtures = files_with_extension(&repo("fixtures/thesis"), "json");
    if fixtures.is_empty() {
        // Not a silent skip: the schema, the format example and fixtures/invalid are still
        // checked by tests/owl_horned.rs.
        println!("fixtures/thesis has no .json yet: nothing to export (schema and example still checked)");
        return;
    }
    let schema = schema();
    for f in &fixtures {
        println!("{}", check_standalone_export(f, &schema));
    }
    println!("{} thesis fixture(s) exported and checked", fixtures.len());
}

#[test]
fn o2ac_assemblies_export_standalone_cleanly() {
    let schema = schema();
    // Our own o2ac-format fixture always; the WRS 2020 unit with its sidecar when the o2ac data
    // is beside the repository (or at $FLEXASM_O2AC_DIR).
    println!(
        "{}",
        check_standalone_export(&repo("fixtures/o2ac/peg_board"), &schema)
    );
    let db = std::env::var_os("FLEXASM_O2AC_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo("../shared/data/o2ac"));
    if !db.join("wrs_assembly_2020/frames_to_mate.csv").is_file() {
        println!("skipped WRS 2020: no o2ac data at {}", db.display());
        return;
    }
    println!(
        "{}",
        check_standalone_export(&repo("fixtures/o2ac/wrs2020.yaml"), &schema)
    );
}
