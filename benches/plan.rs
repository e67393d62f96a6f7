//! The planner on generated assemblies of 100, 1 000 and 10 000 parts.
//!
//! `cargo bench --bench plan` prints, per size, the import time (once, for reference), the median
//! wall time of `flexasm::plan::derive`, the median time of the planner's SPARQL queries alone
//! (the same query files, run by this bench on the same store), the number of actions, and how
//! many SPARQL queries one `derive` issues (the `include_str!` query loads of
//! `src/plan/load.rs`, counted at compile time: one query per kind of fact, whatever the size).
//! Each size runs in a child process of this bench (`FLEXASM_BENCH_SIZE`).
//!
//! `FLEXASM_BENCH_PROFILE=10000 target/release/deps/plan-*` imports once and then only plans, 20
//! times, for a profiler (`perf record -D <ms after the import> …`).
//!
//! `cargo bench --bench plan -- wide` adds one part with 1 000 … 10 000 children (Group's
//! fan-out), apart or as a touching chain in shuffled CAD order.
//!
//! `cargo bench --bench plan -- deep` also plans one column of 10 000 blocks in a child process
//! (main thread, 8 MiB stack): the walk recurses once per level.
//!
//! The generated assembly stands on one grounded base plate and mixes
//! - stacks: columns of five blocks, each mated on the one below (three in snapshot 1, two more
//!   in snapshot 2);
//! - fans: a plate with 16 screws (two delivered `_PRESAT` 3 mm deep, tightened to 6 mm in
//!   snapshot 3, like the BDU's set screws), and one plate with a tenth of all parts as screws;
//! - subassemblies (Sec. 5.1.1.5, as BDU's idler): an upright plate on the base and a bolt with
//!   two washers, the plate, a washer and a nut stacked on the bolt's head surface with
//!   increasing offsets, so the bolt is the plate's second parent (snapshot 2).
//!
//! Snapshot 2 extends 1 (adds), snapshot 3 extends 2 (replaces the `_PRESAT` relations).

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use flexasm::import::import_path;
use flexasm::plan;
use flexasm::store::rows::solutions;
use flexasm::KnowledgeBase;
use serde_json::{json, Value};

const SIZES: [usize; 3] = [100, 1_000, 10_000];

/// The queries `src/plan/load.rs` runs, in its order.
const QUERIES: [(&str, &str); 5] = plan::QUERIES;

/// SPARQL queries per `plan::derive` call: the queries `load.rs` includes.
fn queries_per_plan() -> usize {
    include_str!("../src/plan/load.rs")
        .matches("include_str!(\"../../queries/plan/")
        .count()
}

const CELL: f64 = 70.0;

#[path = "../tests/common/plan_doc.rs"]
mod plan_doc;
use plan_doc::{Doc, BASE};

/// A generated document under construction (common/plan_doc.rs), every part with a grasp.
struct Gen {
    doc: Doc,
}

impl Gen {
    fn new() -> Gen {
        Gen {
            doc: Doc::new(false, true),
        }
    }

    /// Five blocks, three in snapshot 1 and two in snapshot 2.
    fn stack(&mut self, cx: f64, cy: f64, blocks: usize) {
        let mut below = BASE.to_string();
        for level in 0..blocks {
            let s = usize::from(level >= 3);
            let z = 10.0 + level as f64 * 20.0;
            let b = self
                .doc
                .part("Block", [cx, cy, z + 10.0], [20.0, 20.0, 20.0], s);
            self.doc.mate_on(&below, &b, cx, cy, z, s);
            below = b;
        }
    }

    /// A plate with `screws` screws (pitch 8 mm, so they do not touch); every `presat_every`-th
    /// is delivered 3 mm deep and tightened in snapshot 3.
    fn fan(&mut self, cx: f64, cy: f64, screws: usize, presat_every: usize) {
        let g = (screws as f64).sqrt().ceil() as usize;
        let pitch = 8.0;
        let size = g as f64 * pitch + 8.0;
        let top = 16.0;
        let plate = self.doc.part("Plate", [cx, cy, 13.0], [size, size, 6.0], 0);
        self.doc.mate_on(BASE, &plate, cx, cy, 10.0, 0);
        for k in 0..screws {
            let x = cx + (k % g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            let y = cy + (k / g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            let tighten = (k % presat_every == 0).then_some(2);
            self.doc.screw_in(&plate, [x, y, top], 0, tighten);
        }
    }

    /// Upright plate on the base; bolt along +x with washer, washer, plate, washer, nut stacked
    /// on its head surface (offsets 1, 2, 8, 9, 13 mm). Snapshot 2.
    fn sub(&mut self, cx: f64, cy: f64) {
        let (zc, s) = (25.0, 1);
        let upright = self.doc.part("Upright", [cx, cy, zc], [6.0, 30.0, 30.0], s);
        self.doc.mate_on(BASE, &upright, cx, cy, 10.0, s);
        let r = cx - 5.0;
        let bolt = self
            .doc
            .part("Bolt", [r + 11.0, cy, zc], [30.0, 6.0, 6.0], s);
        let reference = ([r, cy, zc], [1.0, 0.0, 0.0]);
        for (component, from, width) in [
            ("Washer", 0.0, 1.0),
            ("Washer", 1.0, 1.0),
            ("", 2.0, 6.0),
            ("Washer", 8.0, 1.0),
            ("Nut", 9.0, 4.0),
        ] {
            let far = r + from + width;
            let child = match component {
                "" => upright.clone(),
                "Nut" => self
                    .doc
                    .part("Nut", [far - width / 2.0, cy, zc], [4.0, 10.0, 10.0], s),
                c => self
                    .doc
                    .part(c, [far - width / 2.0, cy, zc], [1.0, 12.0, 12.0], s),
            };
            let kind = if component == "Nut" {
                "rigid"
            } else {
                "insert"
            };
            let surface = ([far, cy, zc], [1.0, 0.0, 0.0]);
            self.doc
                .relation(kind, "", &bolt, &child, reference, surface, None, s, None);
        }
    }

    fn document(self, name: &str, size: [f64; 2], centre: [f64; 2]) -> Value {
        let base = json!({
            "name": BASE, "grounded": true,
            "pose": {"position": [centre[0], centre[1], 5.0]},
            "shape": {"box": {"size": [size[0], size[1], 10.0]}}
        });
        let d = &self.doc;
        let mut first_parts = vec![json!(BASE)];
        first_parts.extend(d.parts_added(0));
        let snapshots = json!([
            {"name": "1", "parts": first_parts, "relations": d.relations_added(0)},
            {"name": "2", "extends": "1", "add_parts": d.parts_added(1),
             "add_relations": d.relations_added(1)},
            {"name": "3", "extends": "2", "remove_relations": d.relations_removed(2),
             "add_relations": d.relations_added(2)}
        ]);
        self.doc.document(name, base, snapshots)
    }
}

/// A mixed assembly of exactly `n` parts (`n ≥ 30`).
fn generate(n: usize) -> Value {
    // The base's centre is the origin of every base-local point: at (0, 0).
    let mut g = Gen::new();
    let big = n / 10;
    // Features in rotation: stack (5 parts), fan (17), subassembly (6); 28 parts per round.
    let rest = n - 1 - (big + 1);
    let rounds = rest / 28;
    let cells = rounds * 3 + 1;
    let side = (cells as f64).sqrt().ceil() as usize;
    let extent = side as f64 * CELL;
    let cell = |i: usize| {
        (
            (i % side) as f64 * CELL - extent / 2.0 + CELL / 2.0,
            (i / side) as f64 * CELL - extent / 2.0 + CELL / 2.0,
        )
    };
    let mut i = 0;
    for _ in 0..rounds {
        let (x, y) = cell(i);
        g.stack(x, y, 5);
        let (x, y) = cell(i + 1);
        g.fan(x, y, 16, 8);
        let (x, y) = cell(i + 2);
        g.sub(x, y);
        i += 3;
    }
    // Fill up to n with one more stack in the last cell.
    let (x, y) = cell(i);
    g.stack(x, y, rest - rounds * 28);
    // The big fan, beside the grid.
    let big_size = (big as f64).sqrt().ceil() * 8.0 + 8.0;
    let big_x = extent / 2.0 + 20.0 + big_size / 2.0;
    g.fan(big_x, 0.0, big, 10);
    let width = extent + 40.0 + big_size;
    let depth = extent.max(big_size) + 20.0;
    // Base spans x from -extent/2 - 10 to big_x + big_size/2 + 10.
    let x0 = -extent / 2.0 - 10.0;
    let base_centre = [x0 + width / 2.0, 0.0];
    // Rewrite base-local points for the moved base centre.
    let mut doc = g.document(&format!("plan-{n}"), [width, depth], base_centre);
    for r in doc["relations"].as_array_mut().unwrap() {
        if r["parent"] == BASE {
            let p = &mut r["parent_surface"]["point"];
            p[0] = json!(p[0].as_f64().unwrap() - base_centre[0]);
        }
    }
    assert_eq!(doc["parts"].as_array().unwrap().len(), n);
    doc
}

/// One column of `n` blocks on the base.
fn column(n: usize) -> Value {
    let mut g = Gen::new();
    let mut below = BASE.to_string();
    for level in 0..n {
        let z = 10.0 + level as f64 * 20.0;
        let b = g
            .doc
            .part("Block", [0.0, 0.0, z + 10.0], [20.0, 20.0, 20.0], 0);
        g.doc.mate_on(&below, &b, 0.0, 0.0, z, 0);
        below = b;
    }
    let mut doc = g.document(&format!("column-{n}"), [40.0, 40.0], [0.0, 0.0]);
    doc["snapshots"].as_array_mut().unwrap().truncate(1);
    doc
}

/// `k` blocks side by side on the base, declared in a shuffled order: one part with `k`
/// children, the fan-out Group (Alg. 5.4) works on. `touching`: pitch 20, each block touches its
/// neighbours (one contact group, a chain); otherwise pitch 30 (`k` groups).
fn row(k: usize, touching: bool) -> Value {
    let mut g = Gen::new();
    let pitch = if touching { 20.0 } else { 30.0 };
    let mut xs: Vec<usize> = (0..k).collect();
    // Fisher-Yates with SplitMix64, seed 1: deterministic.
    let mut state = 1u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    for i in (1..k).rev() {
        xs.swap(i, (next() % (i as u64 + 1)) as usize);
    }
    for i in xs {
        let x = i as f64 * pitch;
        let b = g.doc.part("Block", [x, 0.0, 20.0], [20.0, 20.0, 20.0], 0);
        g.doc.mate_on(BASE, &b, x, 0.0, 10.0, 0);
    }
    let length = k as f64 * pitch;
    let mut doc = g.document(
        &format!("row-{k}"),
        [length + 40.0, 40.0],
        [length / 2.0, 0.0],
    );
    for r in doc["relations"].as_array_mut().unwrap() {
        let p = &mut r["parent_surface"]["point"];
        p[0] = json!(p[0].as_f64().unwrap() - length / 2.0);
    }
    doc["snapshots"].as_array_mut().unwrap().truncate(1);
    doc
}

/// Median plan time and SPARQL-only time of the assembly in `graph`.
fn time_plan(
    kb: &KnowledgeBase,
    graph: &oxigraph::model::NamedNode,
    rounds: usize,
) -> (f64, f64, usize) {
    let (mut plans, mut sparql) = (Vec::new(), Vec::new());
    let mut actions = 0;
    for _ in 0..rounds {
        let t = Instant::now();
        actions = plan::derive(kb, graph).unwrap().actions.len();
        plans.push(t.elapsed());
        let t = Instant::now();
        for (_, q) in QUERIES {
            solutions(kb.query_graph(q, graph).unwrap()).unwrap();
        }
        sparql.push(t.elapsed());
    }
    (
        median(plans).as_secs_f64(),
        median(sparql).as_secs_f64(),
        actions,
    )
}

fn run_wide() {
    println!();
    println!("| children of one part | far ends | plan s (median) | SPARQL s | rest s | actions |");
    println!("|---:|---|---:|---:|---:|---:|");
    for (k, touching) in [
        (1_000, false),
        (3_000, false),
        (10_000, false),
        (250, true),
        (500, true),
        (1_000, true),
        (2_000, true),
    ] {
        let (kb, graph, _) = import_doc(&row(k, touching), &format!("row-{k}"));
        let (plan_s, sparql_s, actions) = time_plan(&kb, &graph, 3);
        println!(
            "| {k} | {} | {plan_s:.3} | {sparql_s:.3} | {:.3} | {actions} |",
            if touching {
                "a touching chain, shuffled CAD order"
            } else {
                "apart"
            },
            plan_s - sparql_s
        );
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn import_doc(doc: &Value, tag: &str) -> (KnowledgeBase, oxigraph::model::NamedNode, Duration) {
    let dir = std::env::temp_dir().join(format!("flexasm-plan-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{tag}.json"));
    std::fs::write(&file, doc.to_string()).unwrap();
    let kb = KnowledgeBase::new().unwrap();
    let t = Instant::now();
    let s = import_path(&kb, Path::new(&file), false).unwrap();
    let import = t.elapsed();
    std::fs::remove_dir_all(&dir).ok();
    let graph = kb.resolve_assembly(&s.graph).unwrap();
    (kb, graph, import)
}

/// Runs one size in this process; prints a table row and a `#` line for the parent.
fn run_size(n: usize) {
    let doc = generate(n);
    let relations = doc["relations"].as_array().unwrap().len();
    let (kb, graph, import) = import_doc(&doc, &format!("plan-{n}"));
    let rounds = match n {
        n if n >= 10_000 => 5,
        n if n >= 1_000 => 7,
        _ => 11,
    };
    let (mut plans, mut sparql) = (Vec::new(), Vec::new());
    let mut per_query = vec![Vec::new(); QUERIES.len()];
    let mut rows = vec![0; QUERIES.len()];
    let mut p = None;
    for _ in 0..rounds {
        let t = Instant::now();
        p = Some(plan::derive(&kb, &graph).unwrap());
        plans.push(t.elapsed());
        let t = Instant::now();
        for (k, (_, q)) in QUERIES.iter().enumerate() {
            let tq = Instant::now();
            rows[k] = solutions(kb.query_graph(q, &graph).unwrap()).unwrap().len();
            per_query[k].push(tq.elapsed());
        }
        sparql.push(t.elapsed());
    }
    let p = p.unwrap();
    let undo = p.actions.iter().filter(|a| a.undo).count();
    let (plan_s, sparql_s) = (median(plans).as_secs_f64(), median(sparql).as_secs_f64());
    println!(
        "| {n} | {relations} | {:.3} | {plan_s:.3} | {sparql_s:.3} | {:.3} | {} | {undo} | {} |",
        import.as_secs_f64(),
        plan_s - sparql_s,
        p.actions.len(),
        queries_per_plan()
    );
    let detail: Vec<String> = QUERIES
        .iter()
        .zip(per_query)
        .zip(&rows)
        .map(|(((name, _), t), r)| format!("{name} {:.3} s / {r} rows", median(t).as_secs_f64()))
        .collect();
    println!("#detail {n}: {}", detail.join(", "));
    println!("#plan {n} {plan_s}");
}

fn run_column(n: usize) {
    let (kb, graph, _) = import_doc(&column(n), &format!("column-{n}"));
    let t = Instant::now();
    let p = plan::derive(&kb, &graph).unwrap();
    println!(
        "#column {n}: {} actions in {:.3} s",
        p.actions.len(),
        t.elapsed().as_secs_f64()
    );
}

fn main() {
    if let Ok(n) = std::env::var("FLEXASM_BENCH_SIZE") {
        run_size(n.parse().expect("FLEXASM_BENCH_SIZE is a number"));
        return;
    }
    if let Ok(n) = std::env::var("FLEXASM_BENCH_PROFILE") {
        // For a profiler: import (printing when done), then only `derive`, 20 times.
        let n: usize = n.parse().expect("FLEXASM_BENCH_PROFILE is a number");
        let (kb, graph, import) = import_doc(&generate(n), &format!("plan-{n}"));
        eprintln!(
            "imported in {:.3} s; planning 20 times",
            import.as_secs_f64()
        );
        for _ in 0..20 {
            plan::derive(&kb, &graph).unwrap();
        }
        return;
    }
    if let Ok(n) = std::env::var("FLEXASM_BENCH_COLUMN") {
        run_column(n.parse().expect("FLEXASM_BENCH_COLUMN is a number"));
        return;
    }
    // `cargo bench` passes `--bench`; numbers filter sizes, `wide` and `deep` add the probes.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let deep = args.iter().any(|a| a == "deep");
    println!(
        "| parts | relations | import s | plan s (median) | SPARQL s (median) | rest s | actions | undo | SPARQL queries per plan |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let me = std::env::current_exe().unwrap();
    let mut plan_times = HashMap::new();
    let mut details = Vec::new();
    for n in SIZES
        .into_iter()
        .filter(|n| only.is_empty() || only.contains(n))
    {
        let out = Command::new(&me)
            .env("FLEXASM_BENCH_SIZE", n.to_string())
            .output()
            .expect("the bench re-runs itself");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "size {n} failed ({}):\n{stdout}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        for line in stdout.lines() {
            if let Some(rest) = line.strip_prefix("#plan ") {
                let mut it = rest.split(' ');
                let (k, v) = (it.next().unwrap(), it.next().unwrap());
                plan_times.insert(k.parse::<usize>().unwrap(), v.parse::<f64>().unwrap());
            } else if let Some(d) = line.strip_prefix("#detail ") {
                details.push(d.to_string());
            } else {
                println!("{line}");
            }
        }
    }
    println!();
    println!("SPARQL = the {} planner queries alone; rest = plan − SPARQL (rows → model, walk, changes).", QUERIES.len());
    for d in details {
        println!("- {d}");
    }
    if let (Some(a), Some(b)) = (plan_times.get(&1_000), plan_times.get(&10_000)) {
        println!();
        println!(
            "goals: 10 000 parts {b:.3} s (< 2 s: {}), growth 1k→10k {:.1}× (≤ 15×: {})",
            if *b < 2.0 { "met" } else { "MISSED" },
            b / a,
            if b / a <= 15.0 { "met" } else { "MISSED" }
        );
    }
    if args.iter().any(|a| a == "wide") {
        run_wide();
    }
    if deep {
        for n in [1_000, 10_000, 100_000] {
            let out = Command::new(&me)
                .env("FLEXASM_BENCH_COLUMN", n.to_string())
                .output()
                .expect("the bench re-runs itself");
            let stdout = String::from_utf8_lossy(&out.stdout);
            match stdout.lines().find(|l| l.starts_with("#column")) {
                Some(l) if out.status.success() => println!("{}", &l[1..]),
                _ => println!(
                    "column {n}: FAILED ({}): {}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                ),
            }
        }
    }
}
