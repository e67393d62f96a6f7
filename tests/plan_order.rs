//! Order properties of the planner: what must *not* change the plan (the order of a document's
//! arrays, a consistent renaming of its instances), and what changes it in a predictable way.
//! The other robustness properties are in tests/plan_snapshots.rs (snapshots, undo and redo) and
//! tests/plan_errors.rs (errors, not panics).
//!
//! Every property runs the whole pipeline (document → import → store → SPARQL → planner) on the
//! thesis fixtures and on assemblies generated here, with a small deterministic PRNG (seeded, so
//! a failure is reproducible: the message names the seed). The harness is tests/common/plan.rs,
//! the generator tests/common/plan_gen.rs.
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
//! today: here the tie order above; IdentifyAffected redoing untouched neighbours is recorded in
//! tests/plan_snapshots.rs. `cargo test --test plan_order -- --ignored` (and
//! `--test plan_snapshots`) shows them failing.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use serde_json::{json, Value};

#[path = "common/plan.rs"]
mod plan_common;
#[path = "common/plan_gen.rs"]
mod plan_gen;

use plan_common::*;
use plan_gen::*;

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
