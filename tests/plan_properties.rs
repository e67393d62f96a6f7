//! Robustness properties of the planner: what must *not* change the plan, what changes it in a
//! predictable way, and that it fails with an error instead of a panic.
//!
//! Every property runs the whole pipeline (document → import → store → SPARQL → planner) on the
//! thesis fixtures and on assemblies generated here, with a small deterministic PRNG (seeded, so
//! a failure is reproducible: the message names the seed).
//!
//! What the planner promises about the *order* of a document, and what it does not:
//!
//! - **Parts.** The order of the `parts` array does not matter, with one documented exception:
//!   with several grounded parts (block world only) the walk starts from each in CAD order
//!   (docs/thesis-reproduction.md, reading 5). The permutations below keep the relative order of
//!   grounded parts and nothing else; [`the_block_worlds_grounded_part_order_is_its_cad_order`]
//!   pins the exception.
//! - **Snapshot lists.** The order of the names in a snapshot's `parts`, `relations`,
//!   `add_*`/`remove_*` lists never matters: only `fa:declarationIndex` orders.
//! - **Relations.** The CAD order of the `relations` array *is* an input (reading 1): it orders the
//!   pool of Group (Alg. 5.4), so it decides the order of contact groups, the stable sort keeps
//!   it between offsets that tie, and it is the order in which HandleParents and `topmost` look at
//!   a part's connections. Promised, and tested:
//!   1. only the order *at each part* matters: permuting `relations` while keeping the relative
//!      order of every two relations that share a part (parent or child) leaves the plan unchanged,
//!      for every fixture ([`relation_order_matters_only_between_relations_sharing_a_part`]);
//!   2. when at every part the far ends of its connections are one contact group, no two of its
//!      connections tie on offset, and every subassembly root has exactly one connection back into
//!      the assembly, *any* permutation of `relations` leaves the plan unchanged (generated
//!      assemblies, [`any_relation_order_gives_the_same_plan_when_offsets_decide`]).
//!
//!   Not promised (pinned by [`cad_order_breaks_offset_ties`] and
//!   [`cad_order_orders_contact_groups`], so that a change is deliberate): with a tie, or with
//!   far ends that do not touch, swapping two relations at one part swaps their actions, whatever
//!   the offsets. Within a group, ties follow the order Group collected the group in, which is
//!   not always CAD order ([`offset_ties_keep_cad_order_within_a_group`], ignored: a known
//!   discrepancy with docs/thesis-reproduction.md).
//!
//! Ignored tests record known limitations, each with a minimal reproduction and what happens
//! today: IdentifyAffected redoing untouched neighbours, the tie order above, and the walk's
//! recursion overflowing the stack on deep chains. `cargo test --test plan_properties --
//! --ignored` shows them failing.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use flexasm::import::import_path;
use flexasm::plan;
use flexasm::KnowledgeBase;
use oxigraph::model::{GraphName, NamedNode, Quad, Triple};
use serde_json::{json, Value};

const FIXTURES: [&str; 6] = [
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
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }

    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            v.swap(i, self.below(i + 1));
        }
    }
}

/// One plan row as the thesis's tables show it: parent, child, undo, presat, screw, snapshot.
type Row = (String, String, bool, bool, bool, String);

fn rows(p: &plan::Plan) -> Vec<Row> {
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

fn fixture(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn temp_file(ext: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    std::env::temp_dir().join(format!(
        "flexasm-plan-props-{}-{}.{ext}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Imports `doc` into a fresh knowledge base; returns it with the assembly's graph.
fn import(doc: &Value) -> Result<(KnowledgeBase, NamedNode), String> {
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
fn plan_doc(doc: &Value) -> Result<Vec<Row>, String> {
    let (kb, graph) = import(doc)?;
    let p = plan::derive(&kb, &graph).map_err(|e| format!("plan: {e}"))?;
    Ok(rows(&p))
}

fn plan_ok(doc: &Value, what: &str) -> Vec<Row> {
    plan_doc(doc).unwrap_or_else(|e| panic!("{what}: {e}"))
}

fn show(rows: &[Row]) -> String {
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

fn assert_same_plan(what: &str, got: &[Row], want: &[Row]) {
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

fn names(v: &Value) -> Vec<String> {
    v.as_array()
        .map(|a| a.iter().map(|s| s.as_str().unwrap().to_string()).collect())
        .unwrap_or_default()
}

fn is_grounded(part: &Value) -> bool {
    part.get("grounded").and_then(Value::as_bool) == Some(true)
}

/// Applies `f` to every part name in the document (parts, relation ends, snapshot lists).
fn rename_parts(doc: &mut Value, f: &dyn Fn(&str) -> String) {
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

fn split_name(name: &str) -> (&str, usize) {
    let (component, index) = name.rsplit_once(':').expect("component:index");
    (component, index.parse().expect("a numeric instance index"))
}

// ---------------------------------------------------------------------------------------------
// a. Order of the parts array, and of the snapshot lists
// ---------------------------------------------------------------------------------------------

/// Shuffles `parts`, keeping the relative order of the grounded parts (block world: reading 5).
fn shuffle_parts(doc: &mut Value, rng: &mut Rng) {
    let parts = doc["parts"].as_array_mut().unwrap();
    let grounded: Vec<Value> = parts.iter().filter(|p| is_grounded(p)).cloned().collect();
    rng.shuffle(parts);
    let mut g = grounded.into_iter();
    for p in parts.iter_mut() {
        if is_grounded(p) {
            *p = g.next().unwrap();
        }
    }
}

#[test]
fn permuting_parts_keeps_the_plan() {
    for name in FIXTURES {
        let doc = fixture(name);
        let want = plan_ok(&doc, name);
        assert!(!want.is_empty());
        for seed in 1..=6 {
            let mut rng = Rng::new(seed);
            let mut d = doc.clone();
            while d["parts"] == doc["parts"] {
                shuffle_parts(&mut d, &mut rng);
            }
            let got = plan_ok(&d, name);
            assert_same_plan(
                &format!("{name}, parts permuted (seed {seed})"),
                &got,
                &want,
            );
        }
    }
}

#[test]
fn the_block_worlds_grounded_part_order_is_its_cad_order() {
    // Reading 5: with several grounded parts the walk starts from each in CAD order. The block
    // world stands on A:1 and F:1; listing F:1 first starts the walk at F:1.
    let doc = fixture("blockworld");
    let want = plan_ok(&doc, "blockworld");
    let mut d = doc.clone();
    let parts = d["parts"].as_array_mut().unwrap();
    let a = parts.iter().position(|p| p["name"] == "A:1").unwrap();
    let f = parts.iter().position(|p| p["name"] == "F:1").unwrap();
    parts.swap(a, f);
    let got = plan_ok(&d, "blockworld, F:1 listed before A:1");
    assert_ne!(
        got, want,
        "the grounded parts' CAD order is an input of the block world"
    );
    assert_eq!(
        got[0].0, "F:1",
        "the walk starts at the first grounded part"
    );
    let as_set = |r: &[Row]| r.iter().cloned().collect::<BTreeSet<_>>();
    assert_eq!(
        as_set(&got),
        as_set(&want),
        "the same actions, in another order"
    );
}

#[test]
fn permuting_snapshot_lists_keeps_the_plan() {
    for name in FIXTURES {
        let doc = fixture(name);
        if doc.get("snapshots").is_none() {
            continue;
        }
        let want = plan_ok(&doc, name);
        for seed in 1..=4 {
            let mut rng = Rng::new(seed);
            let mut d = doc.clone();
            for s in d["snapshots"].as_array_mut().unwrap() {
                for key in [
                    "parts",
                    "relations",
                    "add_parts",
                    "add_relations",
                    "remove_parts",
                    "remove_relations",
                ] {
                    if let Some(list) = s.get_mut(key).and_then(Value::as_array_mut) {
                        rng.shuffle(list);
                    }
                }
            }
            let got = plan_ok(&d, name);
            assert_same_plan(
                &format!("{name}, snapshot lists permuted (seed {seed})"),
                &got,
                &want,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// b. Order of the relations array
// ---------------------------------------------------------------------------------------------

/// A random permutation of `relations` that keeps the relative order of every two relations
/// sharing a part: a random linear extension of that partial order.
fn shuffle_relations_per_part(doc: &mut Value, rng: &mut Rng) -> bool {
    let rels = doc["relations"].as_array().unwrap().clone();
    let ends: Vec<[&str; 2]> = rels
        .iter()
        .map(|r| [r["parent"].as_str().unwrap(), r["child"].as_str().unwrap()])
        .collect();
    let shares = |i: usize, j: usize| ends[i].iter().any(|p| ends[j].contains(p));
    let mut placed = vec![false; rels.len()];
    let mut order = Vec::new();
    while order.len() < rels.len() {
        // Free: not placed, and every earlier relation sharing a part is placed.
        let free: Vec<usize> = (0..rels.len())
            .filter(|&i| !placed[i] && (0..i).all(|j| placed[j] || !shares(i, j)))
            .collect();
        let pick = free[rng.below(free.len())];
        placed[pick] = true;
        order.push(pick);
    }
    let moved = order.iter().enumerate().any(|(k, &i)| k != i);
    doc["relations"] = Value::Array(order.into_iter().map(|i| rels[i].clone()).collect());
    moved
}

#[test]
fn relation_order_matters_only_between_relations_sharing_a_part() {
    for name in FIXTURES {
        let doc = fixture(name);
        let want = plan_ok(&doc, name);
        let mut moved = 0;
        for seed in 1..=8 {
            let mut d = doc.clone();
            if !shuffle_relations_per_part(&mut d, &mut Rng::new(seed)) {
                continue;
            }
            moved += 1;
            let got = plan_ok(&d, name);
            assert_same_plan(
                &format!("{name}, relations permuted within the per-part order (seed {seed})"),
                &got,
                &want,
            );
        }
        // The switch's and the perfume bottle's relations form a chain of shared parts: nothing
        // may move there. Everywhere else something must have moved.
        assert!(
            ["switch", "perfume"].contains(&name) || moved > 0,
            "{name}: no permutation was tried"
        );
        eprintln!("{name}: {moved} of 8 relation permutations moved something");
    }
}

#[test]
fn any_relation_order_gives_the_same_plan_when_offsets_decide() {
    for seed in 1..=6 {
        let mut rng = Rng::new(seed);
        let spec = Spec::random(&mut rng, 3, false);
        let doc = Gen::new(Layout::Touching, true).build(&format!("offsets-{seed}"), &spec);
        let want = plan_ok(&doc, &format!("generated seed {seed}"));
        assert!(want.len() > 10);
        for round in 0..4 {
            let mut d = doc.clone();
            rng.shuffle(d["relations"].as_array_mut().unwrap());
            let got = plan_ok(&d, &format!("generated seed {seed}"));
            assert_same_plan(
                &format!("generated seed {seed}, relations shuffled (round {round})"),
                &got,
                &want,
            );
        }
        // Control: each condition matters. Without distinct offsets (ties), or with features
        // that do not touch (several groups at the base), the same kind of shuffle does change
        // the plan, so the property above is not vacuous.
        for (layout, distinct) in [(Layout::Touching, false), (Layout::Apart, true)] {
            let doc = Gen::new(layout, distinct).build(&format!("control-{seed}"), &spec);
            let want = plan_ok(&doc, "control");
            let changed = (0..4).any(|_| {
                let mut d = doc.clone();
                rng.shuffle(d["relations"].as_array_mut().unwrap());
                plan_ok(&d, "control") != want
            });
            assert!(
                changed,
                "seed {seed}, {layout:?}, distinct {distinct}: order never mattered"
            );
        }
    }
}

/// Two blocks on the base, `Mate:1` (A) and `Mate:2` (B), listed in that order or swapped.
fn two_blocks(touching: bool, offsets: [f64; 2], swap: bool) -> Value {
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

fn children(rows: &[Row]) -> Vec<&str> {
    rows.iter().map(|r| r.1.as_str()).collect()
}

#[test]
fn cad_order_breaks_offset_ties() {
    // Touching, equal offsets: the stable sort keeps CAD order (the block world relies on it).
    let straight = plan_ok(&two_blocks(true, [0.0, 0.0], false), "tie");
    let swapped = plan_ok(&two_blocks(true, [0.0, 0.0], true), "tie, swapped");
    assert_eq!(children(&straight), ["A:1", "B:1"]);
    assert_eq!(children(&swapped), ["B:1", "A:1"]);
    // Touching, different offsets: the offset decides, whatever the CAD order.
    for swap in [false, true] {
        let p = plan_ok(&two_blocks(true, [5.0, 1.0], swap), "offsets");
        assert_eq!(children(&p), ["B:1", "A:1"], "swap {swap}");
    }
}

#[test]
fn cad_order_orders_contact_groups() {
    // Far ends not touching: two groups, concatenated in pool (CAD) order; the offsets only sort
    // within a group (BDU rows 1-6 depend on this).
    let straight = plan_ok(&two_blocks(false, [5.0, 1.0], false), "groups");
    let swapped = plan_ok(&two_blocks(false, [5.0, 1.0], true), "groups, swapped");
    assert_eq!(children(&straight), ["A:1", "B:1"]);
    assert_eq!(children(&swapped), ["B:1", "A:1"]);
}

#[test]
fn offset_ties_keep_cad_order_in_a_large_group() {
    // Alg. 5.5 sorts stably: 40 touching screws on one plate, every other one delivered
    // pre-satisfied (offset 3) and the rest at 6, collected in one sweep. The delivered ones
    // come first, each half in CAD order. (A small or presorted group would not notice an
    // unstable sort: it is stable on such inputs by accident.)
    let screws: Vec<(usize, Option<usize>)> =
        (0..40).map(|k| (0, (k % 2 == 0).then_some(1))).collect();
    let spec = Spec {
        features: vec![Feature::Fan { at: 0, screws }],
        snapshots: 2,
    };
    let got = plan_ok(
        &Gen::new(Layout::Touching, false).build("ties", &spec),
        "ties",
    );
    let first: Vec<&str> = got
        .iter()
        .filter(|r| r.5 == "1" && r.0 == "Plate:1")
        .map(|r| r.1.as_str())
        .collect();
    let want: Vec<String> = (1..=40)
        .step_by(2)
        .chain((2..=40).step_by(2))
        .map(|k| format!("Screw:{k}"))
        .collect();
    assert_eq!(first, want, "\n{}", show(&got));
}

/// docs/thesis-reproduction.md (reading 1) says offset ties keep CAD order. They keep the order
/// in which Group (src/plan/order.rs `group`) *collected* the group, which is CAD order only when
/// the group closes in one sweep of the pool. Three blocks in a row, A | C | B (A touches C, C
/// touches B, A does not touch B), declared A, B, C, all at offset 0: the first sweep collects
/// A, C, the second B, and the plan is A, C, B.
#[test]
#[ignore = "docs say ties keep CAD order; the order Group collects a group in decides"]
fn offset_ties_keep_cad_order_within_a_group() {
    let mut parts = vec![json!({"name": "Base:1", "grounded": true,
        "pose": {"position": [30, 0, 5]}, "shape": {"box": {"size": [100, 40, 10]}}})];
    let mut relations = Vec::new();
    for (i, (block, x)) in [("A:1", 10.0), ("B:1", 50.0), ("C:1", 30.0)]
        .into_iter()
        .enumerate()
    {
        parts.push(json!({"name": block, "pose": {"position": [x, 0, 20]},
            "shape": {"box": {"size": [20, 20, 20]}}}));
        relations.push(json!({"name": format!("Mate:{}", i + 1), "type": "mate",
            "parent": "Base:1", "child": block,
            "parent_surface": {"point": [x - 30.0, 0, 5], "normal": [0, 0, 1]},
            "child_surface": {"point": [0, 0, -10], "normal": [0, 0, -1]}}));
    }
    let doc = json!({"flexasm": "assembly/1", "name": "three-blocks", "length_unit": "mm",
        "parts": parts, "relations": relations});
    let got = plan_ok(&doc, "three blocks");
    // Today: A:1, C:1, B:1.
    assert_eq!(children(&got), ["A:1", "B:1", "C:1"], "\n{}", show(&got));
}

// ---------------------------------------------------------------------------------------------
// c. Consistent renaming of instances
// ---------------------------------------------------------------------------------------------

fn renamed_rows(rows: &[Row], f: &dyn Fn(&str) -> String) -> Vec<Row> {
    rows.iter()
        .map(|(p, c, u, ps, s, snap)| (f(p), f(c), *u, *ps, *s, snap.clone()))
        .collect()
}

fn check_renaming(name: &str, doc: &Value, want: &[Row], what: &str, f: &dyn Fn(&str) -> String) {
    let mut d = doc.clone();
    rename_parts(&mut d, f);
    let got = plan_ok(&d, &format!("{name}, {what}"));
    assert_same_plan(&format!("{name}, {what}"), &got, &renamed_rows(want, f));
}

#[test]
fn renaming_instances_renames_the_plan() {
    for name in FIXTURES {
        let doc = fixture(name);
        let want = plan_ok(&doc, name);
        let all: Vec<String> = doc["parts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_string())
            .collect();

        // X:n → X:(n+10): also moves `:1` … `:9` past `:10` … in lexical order.
        let shift = |n: &str| {
            let (c, i) = split_name(n);
            format!("{c}:{}", i + 10)
        };
        check_renaming(name, &doc, &want, "instances shifted by 10", &shift);

        // A random permutation of the instance numbers within each component.
        for seed in 1..=3 {
            let mut rng = Rng::new(seed);
            let mut by_component: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
            for n in &all {
                let (c, i) = split_name(n);
                by_component.entry(c).or_default().push(i);
            }
            let mut map: HashMap<String, String> = HashMap::new();
            for (c, idx) in &by_component {
                let mut perm = idx.clone();
                rng.shuffle(&mut perm);
                for (a, b) in idx.iter().zip(&perm) {
                    map.insert(format!("{c}:{a}"), format!("{c}:{b}"));
                }
            }
            let f = |n: &str| map[n].clone();
            check_renaming(
                name,
                &doc,
                &want,
                &format!("instances permuted (seed {seed})"),
                &f,
            );
        }

        // Component names prefixed so that their lexical order is reversed.
        let mut components: Vec<&str> = all.iter().map(|n| split_name(n).0).collect();
        components.sort();
        components.dedup();
        let rank: HashMap<&str, usize> = components
            .iter()
            .enumerate()
            .map(|(i, c)| (*c, components.len() - i))
            .collect();
        let prefix = |n: &str| {
            let (c, i) = split_name(n);
            format!("Z{:03}-{c}:{i}", rank[c])
        };
        check_renaming(
            name,
            &doc,
            &want,
            "components renamed, reversed order",
            &prefix,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Generated assemblies
// ---------------------------------------------------------------------------------------------

/// One feature on the base, with the snapshot each piece is added in.
#[derive(Debug, Clone)]
enum Feature {
    /// A column of blocks, each mated on the one below; `blocks[i]` = snapshot of block `i`.
    Stack { blocks: Vec<usize> },
    /// A plate on the base with screws in it; per screw the snapshot it is added in, and the
    /// snapshot in which it is tightened if it is delivered pre-satisfied (`_PRESAT`).
    Fan {
        at: usize,
        screws: Vec<(usize, Option<usize>)>,
    },
    /// Sec. 5.1.1.5: a vertical plate on the base and a bolt with two washers, the plate, a
    /// washer and a nut stacked on the bolt's head surface with increasing offsets, so the bolt
    /// is an extra parent of the plate (as BDU's idler bolt).
    Sub { at: usize },
}

/// What to generate: features and the number of snapshots.
#[derive(Debug, Clone)]
struct Spec {
    features: Vec<Feature>,
    snapshots: usize,
}

impl Spec {
    /// Random features over `snapshots` snapshots. `presat`: fan screws may be delivered
    /// pre-satisfied and tightened later (a replaced relation); otherwise snapshots only add.
    fn random(rng: &mut Rng, snapshots: usize, presat: bool) -> Spec {
        let mut features = Vec::new();
        let n = 3 + rng.below(4);
        for _ in 0..n {
            let at = rng.below(snapshots);
            let later = |rng: &mut Rng, from: usize| from + rng.below(snapshots - from);
            features.push(match rng.below(3) {
                0 => {
                    let mut blocks = vec![at];
                    for _ in 0..rng.below(4) {
                        let prev = *blocks.last().unwrap();
                        blocks.push(later(rng, prev));
                    }
                    Feature::Stack { blocks }
                }
                1 => {
                    let screws = (0..1 + rng.below(6))
                        .map(|_| {
                            let s = later(rng, at);
                            let tighten = (presat && s + 1 < snapshots && rng.chance(50))
                                .then(|| s + 1 + rng.below(snapshots - s - 1));
                            (s, tighten)
                        })
                        .collect();
                    Feature::Fan { at, screws }
                }
                _ => Feature::Sub { at },
            });
        }
        // Every snapshot adds something: put a new stack in any that would be empty.
        for s in 0..snapshots {
            let adds = features.iter().any(|f| match f {
                Feature::Stack { blocks } => blocks.contains(&s),
                Feature::Fan { at, screws } => {
                    *at == s || screws.iter().any(|(a, t)| *a == s || *t == Some(s))
                }
                Feature::Sub { at } => *at == s,
            });
            if !adds {
                features.push(Feature::Stack { blocks: vec![s] });
            }
        }
        Spec {
            features,
            snapshots,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    /// Features in cells far apart: nothing touches across features.
    Apart,
    /// Every feature stands on its own pad; the pads tile the base, so all pads touch
    /// (transitively) and the fan screws touch their neighbours.
    Touching,
}

/// Builds an `assembly/1` document from a [`Spec`]. All parts are axis-aligned boxes, so a
/// surface point in a part frame is its world point minus the part's centre.
struct Gen {
    layout: Layout,
    /// Give every relation an explicit, distinct offset (geometric + k·1e-4 mm).
    distinct: bool,
    parts: Vec<(Value, usize)>,
    relations: Vec<(Value, usize, Option<usize>)>,
    centres: HashMap<String, [f64; 3]>,
    counters: HashMap<String, usize>,
    relation_count: usize,
}

const BASE: &str = "Base:1";
const CELL: f64 = 70.0;

impl Gen {
    fn new(layout: Layout, distinct: bool) -> Gen {
        let mut centres = HashMap::new();
        centres.insert(BASE.to_string(), [0.0, 0.0, 5.0]);
        Gen {
            layout,
            distinct,
            parts: Vec::new(),
            relations: Vec::new(),
            centres,
            counters: HashMap::new(),
            relation_count: 0,
        }
    }

    fn count(&mut self, key: &str) -> usize {
        let c = self.counters.entry(key.to_string()).or_insert(0);
        *c += 1;
        *c
    }

    fn part(
        &mut self,
        component: &str,
        centre: [f64; 3],
        size: [f64; 3],
        snapshot: usize,
    ) -> String {
        let name = format!("{component}:{}", self.count(component));
        self.parts.push((
            json!({"name": name, "pose": {"position": centre},
                   "shape": {"box": {"size": size}}}),
            snapshot,
        ));
        self.centres.insert(name.clone(), centre);
        name
    }

    fn local(&self, part: &str, world: [f64; 3]) -> [f64; 3] {
        let c = self.centres[part];
        [world[0] - c[0], world[1] - c[1], world[2] - c[2]]
    }

    /// A relation; surfaces in world coordinates. `offset` is what the geometry gives (checked
    /// by nothing but the plans), `distance` an explicit offset that overrides it.
    #[allow(clippy::too_many_arguments)]
    fn relation(
        &mut self,
        kind: &str,
        suffix: &str,
        parent: &str,
        child: &str,
        parent_surface: ([f64; 3], [f64; 3]),
        child_surface: ([f64; 3], [f64; 3]),
        distance: Option<f64>,
        added: usize,
        removed: Option<usize>,
    ) -> String {
        let type_name = match kind {
            "mate" => "Mate",
            "insert" => "Insert",
            _ => "Rigid",
        };
        let name = format!("{type_name}:{}{suffix}", self.count(type_name));
        let mut r = json!({"name": name, "type": kind, "parent": parent, "child": child,
            "parent_surface": {"point": self.local(parent, parent_surface.0), "normal": parent_surface.1},
            "child_surface": {"point": self.local(child, child_surface.0), "normal": child_surface.1}});
        self.relation_count += 1;
        let geometric = {
            let (a, b) = (parent_surface.0, child_surface.0);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        if let Some(d) = distance {
            r["distance"] = json!(d);
        } else if self.distinct {
            r["distance"] = json!(geometric + self.relation_count as f64 * 1e-4);
        }
        self.relations.push((r, added, removed));
        name
    }

    /// A face-to-face mate of `child` (bottom face) on `parent` (top face at `z`).
    fn mate_on(&mut self, parent: &str, child: &str, x: f64, y: f64, z: f64, added: usize) {
        let up = [0.0, 0.0, 1.0];
        let down = [0.0, 0.0, -1.0];
        self.relation(
            "mate",
            "",
            parent,
            child,
            ([x, y, z], up),
            ([x, y, z], down),
            None,
            added,
            None,
        );
    }

    fn build(mut self, name: &str, spec: &Spec) -> Value {
        let n = spec.features.len();
        let side = (n as f64).sqrt().ceil() as usize;
        let extent = side as f64 * CELL;
        for (i, f) in spec.features.iter().enumerate() {
            let cx = (i % side) as f64 * CELL - extent / 2.0 + CELL / 2.0;
            let cy = (i / side) as f64 * CELL - extent / 2.0 + CELL / 2.0;
            let first = match f {
                Feature::Stack { blocks } => blocks[0],
                Feature::Fan { at, .. } | Feature::Sub { at } => *at,
            };
            // The part the feature stands on, and its top.
            let (ground, z0) = match self.layout {
                Layout::Apart => (BASE.to_string(), 10.0),
                Layout::Touching => {
                    let pad = self.part("Pad", [cx, cy, 11.0], [CELL, CELL, 2.0], first);
                    self.mate_on(BASE, &pad, cx, cy, 10.0, first);
                    (pad, 12.0)
                }
            };
            match f {
                Feature::Stack { blocks } => {
                    let mut below = ground.clone();
                    for (level, &s) in blocks.iter().enumerate() {
                        let z = z0 + level as f64 * 20.0;
                        let b = self.part("Block", [cx, cy, z + 10.0], [20.0, 20.0, 20.0], s);
                        self.mate_on(&below, &b, cx, cy, z, s);
                        below = b;
                    }
                }
                Feature::Fan { at, screws } => self.fan(&ground, cx, cy, z0, *at, screws),
                Feature::Sub { at } => self.sub(&ground, cx, cy, z0, *at),
            }
        }
        self.document(name, extent, spec.snapshots)
    }

    fn fan(
        &mut self,
        ground: &str,
        cx: f64,
        cy: f64,
        z0: f64,
        at: usize,
        screws: &[(usize, Option<usize>)],
    ) {
        // Screws of radius 2 on a grid: pitch 4 touches the neighbours, 8 leaves 4 mm.
        let pitch = if self.layout == Layout::Touching {
            4.0
        } else {
            8.0
        };
        let g = (screws.len() as f64).sqrt().ceil() as usize;
        let size = g as f64 * pitch + 8.0;
        let top = z0 + 6.0;
        let plate = self.part("Plate", [cx, cy, z0 + 3.0], [size, size, 6.0], at);
        self.mate_on(ground, &plate, cx, cy, z0, at);
        for (k, &(added, tighten)) in screws.iter().enumerate() {
            let x = cx + (k % g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            let y = cy + (k / g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            // Tip 6 mm deep in the plate when tightened (the offset), head 4 mm above it.
            let s = self.part("Screw", [x, y, top - 1.0], [4.0, 4.0, 10.0], added);
            let hole = ([x, y, top], [0.0, 0.0, 1.0]);
            let tip = ([x, y, top - 6.0], [0.0, 0.0, -1.0]);
            match tighten {
                None => {
                    self.relation("rigid", "", &plate, &s, hole, tip, None, added, None);
                }
                Some(t) => {
                    // Delivered 3 mm deep (explicit, the final pose no longer shows it), then
                    // tightened: the BDU's set screws.
                    self.relation(
                        "rigid",
                        "_PRESAT",
                        &plate,
                        &s,
                        hole,
                        tip,
                        Some(3.0),
                        added,
                        Some(t),
                    );
                    self.relation("rigid", "", &plate, &s, hole, tip, None, t, None);
                }
            }
        }
    }

    fn sub(&mut self, ground: &str, cx: f64, cy: f64, z0: f64, at: usize) {
        let zc = z0 + 15.0;
        let plate = self.part("Upright", [cx, cy, zc], [6.0, 30.0, 30.0], at);
        self.mate_on(ground, &plate, cx, cy, z0, at);
        // Bolt along +x: head [r-4, r], shank [r, r+26]; its reference surface is the head's
        // underside at x = r, normal +x (along the stack).
        let r = cx - 5.0;
        let bolt = self.part("Bolt", [r + 11.0, cy, zc], [30.0, 6.0, 6.0], at);
        // Stack on the shank from the head: washer, washer, plate, washer, nut.
        let stack: [(&str, f64, f64); 5] = [
            ("Washer", 0.0, 1.0),
            ("Washer", 1.0, 1.0),
            ("", 2.0, 6.0),
            ("Washer", 8.0, 1.0),
            ("Nut", 9.0, 4.0),
        ];
        let reference = ([r, cy, zc], [1.0, 0.0, 0.0]);
        for (component, from, width) in stack {
            let far = r + from + width;
            let child = if component.is_empty() {
                plate.clone()
            } else {
                let size = if component == "Nut" {
                    [4.0, 10.0, 10.0]
                } else {
                    [1.0, 12.0, 12.0]
                };
                self.part(component, [far - width / 2.0, cy, zc], size, at)
            };
            let kind = if component == "Nut" {
                "rigid"
            } else {
                "insert"
            };
            self.relation(
                kind,
                "",
                &bolt,
                &child,
                reference,
                ([far, cy, zc], [1.0, 0.0, 0.0]),
                None,
                at,
                None,
            );
        }
    }

    fn document(mut self, name: &str, extent: f64, snapshots: usize) -> Value {
        let size = extent + 20.0;
        self.parts.insert(
            0,
            (
                json!({"name": BASE, "grounded": true, "pose": {"position": [0.0, 0.0, 5.0]},
                       "shape": {"box": {"size": [size, size, 10.0]}}}),
                0,
            ),
        );
        let mut snaps = Vec::new();
        for s in 0..snapshots {
            let parts_at = |s: usize| -> Vec<Value> {
                self.parts
                    .iter()
                    .filter(|(_, a)| *a == s)
                    .map(|(p, _)| p["name"].clone())
                    .collect()
            };
            let rels = |f: &dyn Fn(usize, Option<usize>) -> bool| -> Vec<Value> {
                self.relations
                    .iter()
                    .filter(|(_, a, r)| f(*a, *r))
                    .map(|(r, _, _)| r["name"].clone())
                    .collect()
            };
            snaps.push(if s == 0 {
                json!({"name": "1", "parts": parts_at(0),
                       "relations": rels(&|a, _| a == 0)})
            } else {
                json!({"name": (s + 1).to_string(), "extends": s.to_string(),
                       "add_parts": parts_at(s),
                       "add_relations": rels(&|a, _| a == s),
                       "remove_relations": rels(&|_, r| r == Some(s))})
            });
        }
        json!({
            "flexasm": "assembly/1",
            "name": name,
            "length_unit": "mm",
            "parts": self.parts.into_iter().map(|(p, _)| p).collect::<Vec<_>>(),
            "relations": self.relations.into_iter().map(|(r, _, _)| r).collect::<Vec<_>>(),
            "snapshots": snaps,
        })
    }
}

/// Per relation of the document: (parent, child) and the snapshot names it is in.
fn relation_pairs(doc: &Value) -> Vec<(String, String, String)> {
    doc["relations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["name"].as_str().unwrap().to_string(),
                r["parent"].as_str().unwrap().to_string(),
                r["child"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// The snapshot (name) in which each relation first appears.
fn added_in(doc: &Value) -> HashMap<String, String> {
    let mut out = HashMap::new();
    for s in doc["snapshots"].as_array().unwrap() {
        let label = s["name"].as_str().unwrap().to_string();
        for key in ["relations", "add_relations"] {
            for r in names(&s[key]) {
                out.entry(r).or_insert_with(|| label.clone());
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// d. Snapshots that only add
// ---------------------------------------------------------------------------------------------

#[test]
fn snapshots_that_only_add_give_no_undo_and_each_connection_once() {
    for layout in [Layout::Apart, Layout::Touching] {
        for snapshots in 1..=5 {
            for seed in 1..=4 {
                let what = format!("{layout:?}, {snapshots} snapshots, seed {seed}");
                let mut rng = Rng::new(seed * 100 + snapshots as u64);
                let spec = Spec::random(&mut rng, snapshots, false);
                let doc = Gen::new(layout, false).build("adding", &spec);
                let got = plan_ok(&doc, &what);
                assert!(
                    got.iter().all(|r| !r.2),
                    "{what}: undo actions in a plan that only adds\n{}\n{spec:?}",
                    show(&got)
                );
                // Every relation is its own connection here: each appears exactly once, as an
                // action of the snapshot that added it, and nothing else does.
                let added = added_in(&doc);
                let mut want: Vec<(String, String, String)> = relation_pairs(&doc)
                    .into_iter()
                    .map(|(r, p, c)| (p, c, added[&r].clone()))
                    .collect();
                let mut have: Vec<(String, String, String)> = got
                    .iter()
                    .map(|(p, c, _, _, _, s)| (p.clone(), c.clone(), s.clone()))
                    .collect();
                want.sort();
                have.sort();
                assert_eq!(have, want, "{what}: actions vs relations\n{}", show(&got));
                // And snapshot by snapshot: actions of snapshot k come after those of k-1.
                let order: Vec<usize> = got.iter().map(|r| r.5.parse().unwrap()).collect();
                assert!(order.windows(2).all(|w| w[0] <= w[1]), "{what}: {order:?}");
            }
        }
    }
}

#[test]
fn the_plan_of_the_first_snapshots_is_a_prefix_of_the_plan() {
    // Alg. 5.2 plans snapshot k from snapshots k-1 and k only: dropping the later snapshots
    // must cut the plan, not change it. Fixtures and generated assemblies with replacements.
    let mut docs: Vec<(String, Value)> = FIXTURES
        .iter()
        .map(|n| (n.to_string(), fixture(n)))
        .filter(|(_, d)| d.get("snapshots").is_some())
        .collect();
    for seed in 1..=3 {
        let spec = Spec::random(&mut Rng::new(seed), 4, true);
        docs.push((
            format!("generated seed {seed}"),
            Gen::new(Layout::Apart, false).build("prefix", &spec),
        ));
    }
    for (name, doc) in docs {
        let full = plan_ok(&doc, &name);
        let count = doc["snapshots"].as_array().unwrap().len();
        for k in 1..count {
            let mut d = doc.clone();
            d["snapshots"].as_array_mut().unwrap().truncate(k);
            let labels: HashSet<String> = d["snapshots"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["name"].as_str().unwrap().to_string())
                .collect();
            let got = plan_ok(&d, &format!("{name}, first {k} snapshots"));
            let want: Vec<Row> = full
                .iter()
                .filter(|r| labels.contains(&r.5))
                .cloned()
                .collect();
            assert_same_plan(&format!("{name}, first {k} snapshots"), &got, &want);
            assert_eq!(&full[..got.len()], &got[..], "{name}: a prefix");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// e. Errors, not panics
// ---------------------------------------------------------------------------------------------

fn derive_no_panic(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    what: &str,
) -> Result<plan::Plan, String> {
    catch_unwind(AssertUnwindSafe(|| plan::derive(kb, graph)))
        .unwrap_or_else(|e| {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{what}: the planner panicked: {msg}")
        })
        .map_err(|e| e.to_string())
}

#[test]
fn planning_a_graph_without_snapshots_is_an_error() {
    let kb = KnowledgeBase::new().unwrap();
    let nowhere = NamedNode::new("https://flexasm.org/kb/no-such-assembly").unwrap();
    let e = derive_no_panic(&kb, &nowhere, "unknown graph").unwrap_err();
    assert!(e.contains("no assembly with snapshots"), "{e}");

    // A stored assembly whose fa:hasSnapshot triples are gone.
    let (kb, graph) = import(&fixture("bdu")).unwrap();
    let kept: Vec<Quad> = kb
        .graph_triples(&graph)
        .unwrap()
        .into_iter()
        .filter(|t| !t.predicate.as_str().ends_with("#hasSnapshot"))
        .map(|t| t.in_graph(GraphName::NamedNode(graph.clone())))
        .collect();
    kb.write_graph(&graph, &kept, true).unwrap();
    let e = derive_no_panic(&kb, &graph, "no fa:hasSnapshot").unwrap_err();
    assert!(e.contains("no assembly with snapshots"), "{e}");
}

/// Plans `triples`, stored as `graph` in a fresh store (no schema check: any damage goes).
fn plan_triples(graph: &NamedNode, triples: &[Triple], what: &str) -> Result<plan::Plan, String> {
    let kb = KnowledgeBase::new().unwrap();
    let quads: Vec<Quad> = triples
        .iter()
        .map(|t| t.clone().in_graph(GraphName::NamedNode(graph.clone())))
        .collect();
    kb.write_graph(graph, &quads, false).unwrap();
    derive_no_panic(&kb, graph, what)
}

#[test]
fn planning_damaged_graphs_returns_errors_not_panics() {
    // Take every fixture's stored graph apart: drop every triple of one predicate, or a random
    // tenth of all triples, or retype literals. The planner must return Ok or Err, never panic.
    for name in FIXTURES {
        let (kb, graph) = import(&fixture(name)).unwrap();
        let triples = kb.graph_triples(&graph).unwrap();
        let predicates: BTreeSet<String> = triples
            .iter()
            .map(|t| t.predicate.as_str().to_string())
            .collect();
        let mut errors = 0;
        for p in &predicates {
            let kept: Vec<Triple> = triples
                .iter()
                .filter(|t| t.predicate.as_str() != p)
                .cloned()
                .collect();
            errors +=
                plan_triples(&graph, &kept, &format!("{name} without <{p}>")).is_err() as usize;
        }
        for seed in 1..=10 {
            let mut rng = Rng::new(seed);
            let kept: Vec<Triple> = triples
                .iter()
                .filter(|_| !rng.chance(10))
                .cloned()
                .collect();
            let _ = plan_triples(
                &graph,
                &kept,
                &format!("{name}, random tenth dropped (seed {seed})"),
            );
        }
        // Offsets and orders as strings that are not numbers.
        let garbled: Vec<Triple> = triples
            .iter()
            .map(|t| {
                let p = t.predicate.as_str();
                if p.ends_with("#offset") || p.ends_with("#declarationIndex") {
                    Triple::new(
                        t.subject.clone(),
                        t.predicate.clone(),
                        oxigraph::model::Literal::new_simple_literal("not a number"),
                    )
                } else {
                    t.clone()
                }
            })
            .collect();
        let e = plan_triples(&graph, &garbled, &format!("{name}, garbled numbers")).unwrap_err();
        assert!(e.contains("not a number"), "{name}: {e}");
        // Dropping the snapshots, parts, labels or the strategy cannot give a plan.
        assert!(errors > 0, "{name}: no dropped predicate was an error");
    }
}

#[test]
fn an_unknown_strategy_is_an_error() {
    let mut doc = fixture("switch");
    doc["plan_strategy"] = json!("general");
    assert!(plan_doc(&doc).is_ok());
    let (kb, graph) = import(&doc).unwrap();
    let triples: Vec<Triple> = kb
        .graph_triples(&graph)
        .unwrap()
        .into_iter()
        .map(|t| {
            if t.predicate.as_str().ends_with("#planStrategy") {
                Triple::new(
                    t.subject,
                    t.predicate,
                    oxigraph::model::Literal::new_simple_literal("alphabetical"),
                )
            } else {
                t
            }
        })
        .collect();
    let e = plan_triples(&graph, &triples, "strategy `alphabetical`").unwrap_err();
    assert!(e.contains("alphabetical"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Changes between snapshots: what counts as a change, and how far it reaches
// ---------------------------------------------------------------------------------------------

/// Two blocks on the base (see [`two_blocks`]) in two snapshots given as JSON.
fn two_blocks_in(touching: bool, offsets: [f64; 2], snapshots: Value) -> Value {
    let mut doc = two_blocks(touching, offsets, false);
    doc["snapshots"] = snapshots;
    doc
}

#[test]
fn a_relation_added_to_an_existing_connection_redoes_that_connection() {
    // Alg. 5.10: a connection is changed when its set of relations differs. Pinning a placed
    // block (adding `Rigid:1_NS` to Base→A) therefore takes A off and puts it back, and touches
    // nothing else. (benches/import_export.rs's "pinned" snapshot is this case for every block.)
    let mut doc = two_blocks_in(
        true,
        [0.0, 0.0],
        json!([{"name": "1", "parts": ["Base:1", "A:1", "B:1"], "relations": ["Mate:1", "Mate:2"]},
               {"name": "2", "extends": "1", "add_relations": ["Rigid:1_NS"]}]),
    );
    let mut pin = doc["relations"][0].clone();
    pin["name"] = json!("Rigid:1_NS");
    pin["type"] = json!("rigid");
    doc["relations"].as_array_mut().unwrap().push(pin);
    let got = plan_ok(&doc, "pin");
    let base = || "Base:1".to_string();
    let row =
        |c: &str, undo, snap: &str| (base(), c.to_string(), undo, false, false, snap.to_string());
    assert_same_plan(
        "a pin added to Base→A",
        &got,
        &[
            row("A:1", false, "1"),
            row("B:1", false, "1"),
            row("A:1", true, "2"),
            row("A:1", false, "2"),
        ],
    );
}

#[test]
fn replacing_a_presat_screw_undoes_and_redoes_it() {
    // The BDU's set screws: a `_PRESAT` relation replaced by the tightened one. Here the screw is
    // the last one on its plate, so nothing follows it and only it is undone and redone.
    let spec = Spec {
        features: vec![Feature::Fan {
            at: 0,
            screws: vec![(0, None), (0, None), (0, Some(1))],
        }],
        snapshots: 2,
    };
    let got = plan_ok(
        &Gen::new(Layout::Apart, false).build("tighten", &spec),
        "tighten",
    );
    let later: Vec<(&str, bool, bool)> = got
        .iter()
        .filter(|r| r.5 == "2")
        .map(|r| (r.1.as_str(), r.2, r.3))
        .collect();
    assert_eq!(
        later,
        [("Screw:3", true, true), ("Screw:3", false, false)],
        "\n{}",
        show(&got)
    );
}

/// Known limitation, recorded as an ignored test until it is decided: IdentifyAffected
/// (src/plan/changes.rs, `affected`) lets an unchanged connection join an undo/redo group when
/// it shares *any* part with the last changed one and its offset exceeds the *old* counterpart's,
/// without looking at contacts or axes. Tightening one screw of a fan then loosens and retightens
/// the screw beside it (offset 6 > the delivered 3), though they do not touch.
#[test]
#[ignore = "known limitation of the IdentifyAffected reading: the neighbouring screw is redone"]
fn tightening_one_screw_of_a_fan_leaves_its_neighbours() {
    let spec = Spec {
        features: vec![Feature::Fan {
            at: 0,
            screws: vec![(0, None), (0, Some(1)), (0, None), (0, None)],
        }],
        snapshots: 2,
    };
    let got = plan_ok(&Gen::new(Layout::Apart, false).build("fan", &spec), "fan");
    let later: Vec<(&str, bool)> = got
        .iter()
        .filter(|r| r.5 == "2")
        .map(|r| (r.1.as_str(), r.2))
        .collect();
    // Today: [Screw:3 undo, Screw:2 undo, Screw:2, Screw:3].
    assert_eq!(
        later,
        [("Screw:2", true), ("Screw:2", false)],
        "\n{}",
        show(&got)
    );
}

/// Known limitation, same cause: a block added to the base beside an older one that does not
/// touch it (another contact group) undoes and redoes the older one when the older one's offset
/// is larger and it comes next in the execution order.
#[test]
#[ignore = "known limitation of the IdentifyAffected reading: an untouched neighbour is redone"]
fn adding_a_part_beside_another_undoes_nothing() {
    let doc = two_blocks_in(
        false,
        [0.0, 5.0],
        json!([{"name": "1", "parts": ["Base:1", "B:1"], "relations": ["Mate:2"]},
               {"name": "2", "extends": "1", "add_parts": ["A:1"], "add_relations": ["Mate:1"]}]),
    );
    let got = plan_ok(&doc, "beside");
    // Today: B:1, then in snapshot 2: undo B:1, A:1, B:1.
    assert!(got.iter().all(|r| !r.2), "\n{}", show(&got));
}

/// A column of `FLEXASM_PLAN_DEPTH` blocks (default 10 000) planned on a test thread (2 MiB
/// stack). The walk (src/plan/order.rs `geo`) recurses once per level, so a deep chain aborts
/// the process with a stack overflow, which no `catch_unwind` can stop: the check runs in a
/// child process. In a debug build 2 000 levels pass and 4 000 overflow.
#[test]
fn a_tall_stack_does_not_overflow_the_stack() {
    let depth: usize = std::env::var("FLEXASM_PLAN_DEPTH")
        .ok()
        .and_then(|d| d.parse().ok())
        .unwrap_or(5_000); // beyond the ~4 000 levels that overflowed a 2 MiB test-thread stack
    if std::env::var("FLEXASM_PLAN_DEPTH_CHILD").is_ok() {
        let spec = Spec {
            features: vec![Feature::Stack {
                blocks: vec![0; depth],
            }],
            snapshots: 1,
        };
        let doc = Gen::new(Layout::Apart, false).build("tall", &spec);
        assert_eq!(plan_ok(&doc, "tall").len(), depth);
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_tall_stack_does_not_overflow_the_stack",
            "--test-threads=1",
        ])
        .env("FLEXASM_PLAN_DEPTH_CHILD", "1")
        .env("FLEXASM_PLAN_DEPTH", depth.to_string())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "planning a {depth}-block column failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("1 passed"),
        "the child run did not run the test"
    );
}
