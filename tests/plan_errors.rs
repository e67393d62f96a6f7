//! The planner fails with an error instead of a panic: a graph without snapshots, every fixture's
//! stored graph taken apart (predicates dropped, triples dropped at random, numbers garbled), an
//! unknown strategy; and a very tall column of blocks plans without overflowing the stack
//! ([`a_tall_stack_does_not_overflow_the_stack`], checked in a child process).
//!
//! As in tests/plan_order.rs, documents go through the whole pipeline (document → import → store
//! → SPARQL → planner), with the harness of tests/common/plan.rs and the generator of
//! tests/common/plan_gen.rs; random damage is seeded, so a failure names its seed.

use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};

use flexasm::plan;
use flexasm::KnowledgeBase;
use oxigraph::model::{GraphName, NamedNode, Quad, Triple};
use serde_json::json;

#[path = "common/plan.rs"]
mod plan_common;
#[path = "common/plan_gen.rs"]
mod plan_gen;

use plan_common::*;
use plan_gen::*;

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
// A tall column: deep walks do not overflow the stack
// ---------------------------------------------------------------------------------------------

/// A column of `FLEXASM_PLAN_DEPTH` blocks (default 5 000) planned on a test thread (2 MiB
/// stack). The walk (src/plan/order.rs `geo`) recurses once per level, so the planner runs it
/// on a large stack of its own; an overflow would abort the process, which no `catch_unwind`
/// can stop: the check runs in a child process. On the test thread's stack, a debug build's
/// walk passed 2 000 levels and overflowed at 4 000.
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
