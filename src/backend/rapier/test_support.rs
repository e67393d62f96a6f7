//! Test set-up shared by the backend's unit tests.

use super::{RapierBackend, RapierOptions};
use crate::model::Assembly;

/// Runs `then` on the backend for a thesis fixture (imported, planned, interpreted for two
/// arms; no cell built), with a lookup of part indices by name.
pub fn with_backend<T>(
    fixture: &str,
    then: impl FnOnce(&RapierBackend<'_>, &dyn Fn(&str) -> usize) -> T,
) -> T {
    with_backend_mut(fixture, |b, part| then(b, part))
}

/// [`with_backend`], the backend mutable (to build its cell and drive it).
pub fn with_backend_mut<T>(
    fixture: &str,
    then: impl FnOnce(&mut RapierBackend<'_>, &dyn Fn(&str) -> usize) -> T,
) -> T {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(fixture);
    let loaded = crate::import::load_document(&path).unwrap();
    let kb = crate::KnowledgeBase::new().unwrap();
    let s = (kb.insert_assembly(&loaded.assembly, &loaded.analysis, false)).unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    crate::plan::plan_assembly(&kb, &g).unwrap();
    let cell = crate::interpret::Cell::with_arms(2);
    let seq = crate::interpret::interpret(&kb, &g, &cell).unwrap();
    let options = RapierOptions::default();
    let mut b = RapierBackend::for_sequence(&loaded.assembly, &loaded.analysis, &seq, options);
    let asm: &Assembly = &loaded.assembly;
    let part = |n: &str| (asm.parts.iter().position(|p| p.name == n)).unwrap();
    then(&mut b, &part)
}

/// Builds `b`'s cell: the kitting scene with both arms, nothing placed yet.
pub fn build_cell(b: &mut RapierBackend<'_>) {
    let scene = crate::backend::Scene {
        arms: b.arms.iter().map(|a| a.name.clone()).collect(),
        parts: Vec::new(),
        placed: Default::default(),
        attached: Default::default(),
    };
    b.build(&scene).unwrap();
}
