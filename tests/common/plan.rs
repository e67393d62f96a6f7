//! Shared by the planner's property test files (tests/plan_order.rs, tests/plan_snapshots.rs,
//! tests/plan_errors.rs): the thesis fixtures, a small deterministic PRNG, and the whole pipeline
//! (document → import → store → SPARQL → planner) from a JSON document to the plan's rows.
//! Generated assemblies are in common/plan_gen.rs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use flexasm::import::import_path;
use flexasm::plan;
use flexasm::KnowledgeBase;
use oxigraph::model::NamedNode;
use serde_json::{json, Value};

pub const FIXTURES: [&str; 6] = [
    "switch",
    "perfume",
    "clutch_inner",
    "clutch_outer",
    "blockworld",
    "bdu",
];

// ---------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------

/// SplitMix64: tiny, deterministic, good enough to shuffle.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    pub fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }

    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
}

/// One plan row as the thesis's tables show it: parent, child, undo, presat, screw, snapshot.
pub type Row = (String, String, bool, bool, bool, String);

pub fn rows(p: &plan::Plan) -> Vec<Row> {
    p.actions
        .iter()
        .map(|a| {
            (
                a.parent.clone(),
                a.child.clone(),
                a.undo,
                a.presat,
                a.screw,
                a.snapshot.clone(),
            )
        })
        .collect()
}

pub fn fixture(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

pub fn temp_file(ext: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    std::env::temp_dir().join(format!(
        "flexasm-plan-props-{}-{}.{ext}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Imports `doc` into a fresh knowledge base; returns it with the assembly's graph.
pub fn import(doc: &Value) -> Result<(KnowledgeBase, NamedNode), String> {
    let file = temp_file("json");
    std::fs::write(&file, serde_json::to_string_pretty(doc).unwrap()).unwrap();
    let kb = KnowledgeBase::new().unwrap();
    let imported = import_path(&kb, &file, false);
    std::fs::remove_file(&file).ok();
    let summary = imported.map_err(|e| format!("import: {e}"))?;
    let graph = kb
        .resolve_assembly(&summary.graph)
        .map_err(|e| e.to_string())?;
    Ok((kb, graph))
}

/// The plan rows of `doc`, through a temp file, a fresh store and `plan::derive`.
pub fn plan_doc(doc: &Value) -> Result<Vec<Row>, String> {
    let (kb, graph) = import(doc)?;
    let p = plan::derive(&kb, &graph).map_err(|e| format!("plan: {e}"))?;
    Ok(rows(&p))
}

pub fn plan_ok(doc: &Value, what: &str) -> Vec<Row> {
    plan_doc(doc).unwrap_or_else(|e| panic!("{what}: {e}"))
}

pub fn show(rows: &[Row]) -> String {
    rows.iter()
        .enumerate()
        .map(|(i, (p, c, u, ps, s, snap))| {
            let yn = |b: &bool| if *b { "yes" } else { "no" };
            format!(
                "{:>3} | {p} | {c} | {} | {} | {} | {snap}",
                i + 1,
                yn(u),
                yn(ps),
                yn(s)
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

pub fn assert_same_plan(what: &str, got: &[Row], want: &[Row]) {
    if got == want {
        return;
    }
    let first = got
        .iter()
        .zip(want)
        .position(|(g, w)| g != w)
        .unwrap_or(got.len().min(want.len()));
    panic!(
        "{what}: the plan differs from row {} on ({} vs {} rows)\n--- got\n{}\n--- want\n{}",
        first + 1,
        got.len(),
        want.len(),
        show(got),
        show(want)
    );
}

pub fn names(v: &Value) -> Vec<String> {
    v.as_array()
        .map(|a| a.iter().map(|s| s.as_str().unwrap().to_string()).collect())
        .unwrap_or_default()
}

pub fn is_grounded(part: &Value) -> bool {
    part.get("grounded").and_then(Value::as_bool) == Some(true)
}

/// Applies `f` to every part name in the document (parts, relation ends, snapshot lists).
pub fn rename_parts(doc: &mut Value, f: &dyn Fn(&str) -> String) {
    for p in doc["parts"].as_array_mut().unwrap() {
        let n = f(p["name"].as_str().unwrap());
        p["name"] = json!(n);
    }
    if let Some(rels) = doc.get_mut("relations").and_then(Value::as_array_mut) {
        for r in rels {
            for end in ["parent", "child"] {
                let n = f(r[end].as_str().unwrap());
                r[end] = json!(n);
            }
        }
    }
    if let Some(snaps) = doc.get_mut("snapshots").and_then(Value::as_array_mut) {
        for s in snaps {
            for key in ["parts", "add_parts", "remove_parts"] {
                if let Some(list) = s.get_mut(key).and_then(Value::as_array_mut) {
                    for n in list {
                        *n = json!(f(n.as_str().unwrap()));
                    }
                }
            }
        }
    }
}

pub fn split_name(name: &str) -> (&str, usize) {
    let (component, index) = name.rsplit_once(':').expect("component:index");
    (component, index.parse().expect("a numeric instance index"))
}

// ---------------------------------------------------------------------------------------------
// Two blocks on a base
// ---------------------------------------------------------------------------------------------

/// Two blocks on the base, `Mate:1` (A) and `Mate:2` (B), listed in that order or swapped.
pub fn two_blocks(touching: bool, offsets: [f64; 2], swap: bool) -> Value {
    let gap = if touching { 0.0 } else { 10.0 };
    let mut parts = vec![json!({"name": "Base:1", "grounded": true,
        "pose": {"position": [0, 0, 5]}, "shape": {"box": {"size": [100, 100, 10]}}})];
    let mut relations = Vec::new();
    for (i, block) in ["A:1", "B:1"].into_iter().enumerate() {
        let x = if i == 0 {
            -10.0 - gap / 2.0
        } else {
            10.0 + gap / 2.0
        };
        parts.push(json!({"name": block, "pose": {"position": [x, 0, 20]},
            "shape": {"box": {"size": [20, 20, 20]}}}));
        relations.push(json!({"name": format!("Mate:{}", i + 1), "type": "mate",
            "parent": "Base:1", "child": block, "distance": offsets[i],
            "parent_surface": {"point": [x, 0, 5], "normal": [0, 0, 1]},
            "child_surface": {"point": [0, 0, -10], "normal": [0, 0, -1]}}));
    }
    if swap {
        relations.swap(0, 1);
    }
    json!({"flexasm": "assembly/1", "name": "two-blocks", "length_unit": "mm",
        "parts": parts, "relations": relations})
}
