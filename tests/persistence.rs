//! The persistent store (`--features rocksdb`): assemblies survive reopening the directory.
//! Built only with the feature (RocksDB adds 11–16 minutes to a clean build), so CI's default
//! `cargo test` does not run it; `cargo test --features rocksdb --test persistence` does.
#![cfg(feature = "rocksdb")]

use std::path::Path;

use flexasm::import::import_path;
use flexasm::KnowledgeBase;

#[test]
fn assemblies_and_plans_survive_reopening() {
    let dir = std::env::temp_dir().join(format!("flexasm-persist-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bdu = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/bdu.json");
    let (graph, len) = {
        let kb = KnowledgeBase::open(&dir).unwrap();
        let s = import_path(&kb, &bdu, false).unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        flexasm::plan::plan_assembly(&kb, &g).unwrap();
        (s.graph, kb.len().unwrap())
    };
    let kb = KnowledgeBase::open(&dir).unwrap();
    assert_eq!(
        kb.len().unwrap(),
        len,
        "same quads after reopening (schema reloaded, not doubled)"
    );
    let g = kb.resolve_assembly(&graph).unwrap();
    assert_eq!(flexasm::plan::derive(&kb, &g).unwrap().actions.len(), 46);
    drop(kb);
    std::fs::remove_dir_all(&dir).unwrap();
}
