//! OWL round trip: every fixture, exported and imported back, gives an isomorphic graph; and
//! exports are byte-identical on rerun.

use std::path::{Path, PathBuf};

use flexasm::export::{export, ExportFormat};
use flexasm::import::import_path;
use flexasm::KnowledgeBase;
use oxigraph::model::dataset::CanonicalizationAlgorithm;
use oxigraph::model::Graph;

fn fixtures() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("fixtures/thesis exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    out.sort();
    out
}

fn canonical(kb: &KnowledgeBase, graph: &str) -> Graph {
    let g = kb.resolve_assembly(graph).unwrap();
    let mut graph: Graph = kb.graph_triples(&g).unwrap().into_iter().collect();
    graph.canonicalize(CanonicalizationAlgorithm::Unstable);
    graph
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexasm-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn all_thesis_examples_are_present() {
    let names: Vec<String> = fixtures()
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "switch",
        "perfume",
        "clutch_outer",
        "clutch_inner",
        "blockworld",
        "bdu",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "fixtures/thesis/{expected}.json is missing"
        );
    }
}

#[test]
fn export_then_import_is_isomorphic_for_every_fixture_and_format() {
    for fixture in fixtures() {
        let kb = KnowledgeBase::new().unwrap();
        let summary = import_path(&kb, &fixture, false).unwrap();
        let original = canonical(&kb, &summary.graph);
        assert!(
            original.len() > 100,
            "{}: suspiciously small graph",
            fixture.display()
        );
        let graph = kb.resolve_assembly(&summary.graph).unwrap();
        for (format, standalone) in [
            (ExportFormat::RdfXml, false),
            (ExportFormat::RdfXml, true),
            (ExportFormat::Turtle, false),
            (ExportFormat::NTriples, true),
        ] {
            let bytes = export(&kb, &graph, format, standalone).unwrap();
            let name = format!(
                "{}-{}.{}",
                summary.name,
                if standalone {
                    "standalone"
                } else {
                    "individuals"
                },
                format.extension()
            );
            let file = tmp(&name);
            std::fs::write(&file, &bytes).unwrap();
            let kb2 = KnowledgeBase::new().unwrap();
            let back = import_path(&kb2, &file, false)
                .unwrap_or_else(|e| panic!("re-import of {name} failed: {e}"));
            assert_eq!(back.graph, summary.graph);
            let reread = canonical(&kb2, &back.graph);
            let missing: Vec<String> = original
                .iter()
                .filter(|t| !reread.contains(*t))
                .map(|t| t.to_string())
                .take(3)
                .collect();
            let extra: Vec<String> = reread
                .iter()
                .filter(|t| !original.contains(*t))
                .map(|t| t.to_string())
                .take(3)
                .collect();
            assert!(
                missing.is_empty() && extra.is_empty(),
                "{name}: not isomorphic; missing {missing:?}, extra {extra:?}"
            );
            assert_eq!(
                (back.parts, back.relations, back.snapshots),
                (summary.parts, summary.relations, summary.snapshots)
            );
        }
    }
}

#[test]
fn exports_are_byte_identical_across_runs() {
    for fixture in fixtures() {
        let run = || {
            let kb = KnowledgeBase::new().unwrap();
            let s = import_path(&kb, &fixture, false).unwrap();
            let g = kb.resolve_assembly(&s.graph).unwrap();
            (
                export(&kb, &g, ExportFormat::RdfXml, false).unwrap(),
                export(&kb, &g, ExportFormat::Turtle, true).unwrap(),
            )
        };
        assert!(
            run() == run(),
            "{}: export differs between runs",
            fixture.display()
        );
    }
}

#[test]
fn several_assemblies_live_side_by_side() {
    let kb = KnowledgeBase::new().unwrap();
    let imported: Vec<_> = fixtures()
        .into_iter()
        .map(|f| {
            let s = import_path(&kb, &f, false).unwrap();
            (f, s)
        })
        .collect();
    assert_eq!(kb.assemblies().unwrap().len(), imported.len());
    for (fixture, s) in &imported {
        let alone = KnowledgeBase::new().unwrap();
        import_path(&alone, fixture, false).unwrap();
        assert_eq!(
            canonical(&kb, &s.graph),
            canonical(&alone, &s.graph),
            "{}: graphs interfere",
            s.name
        );
    }
}
