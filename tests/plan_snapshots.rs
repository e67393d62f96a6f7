//! Snapshots, undo and redo in the planner: snapshots that only add give no undo and each
//! connection once, the plan of the first snapshots is a prefix of the whole plan (Alg. 5.2), and
//! what counts as a change between snapshots (Alg. 5.10) and how far it reaches.
//!
//! As in tests/plan_order.rs, every property runs the whole pipeline (document → import → store
//! → SPARQL → planner) on the thesis fixtures and on generated assemblies (tests/common/plan.rs,
//! tests/common/plan_gen.rs), with a seeded PRNG: a failure names its seed.
//!
//! Ignored tests record known limitations, each with a minimal reproduction and what happens
//! today: IdentifyAffected redoing untouched neighbours
//! ([`tightening_one_screw_of_a_fan_leaves_its_neighbours`],
//! [`adding_a_part_beside_another_undoes_nothing`]). `cargo test --test plan_snapshots --
//! --ignored` shows them failing.

use std::collections::{HashMap, HashSet};

use serde_json::{json, Value};

#[path = "common/plan.rs"]
mod plan_common;
#[path = "common/plan_gen.rs"]
mod plan_gen;

use plan_common::*;
use plan_gen::*;

// ---------------------------------------------------------------------------------------------
// d. Snapshots that only add
// ---------------------------------------------------------------------------------------------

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
