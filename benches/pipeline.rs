//! The whole pipeline, `cargo bench --bench pipeline`: the BDU end to end (import → plan →
//! interpret → dispatch on the symbolic backend), and interpretation plus dispatch of generated
//! plans of growing size. Medians of several rounds; each line says what it measured.

use std::path::Path;
use std::time::{Duration, Instant};

use flexasm::backend::SymbolicBackend;
use flexasm::import::import_path;
use flexasm::interpret::{self, Cell};
use flexasm::KnowledgeBase;
use serde_json::json;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Stacks of three blocks on a base, each block mated on the one below: `n` parts.
fn stacks(n: usize) -> serde_json::Value {
    let blocks = n - 1;
    let side = ((blocks.div_ceil(3)) as f64).sqrt().ceil() as usize;
    let extent = side as f64 * 30.0;
    let mut parts = vec![
        json!({"name": "Base:1", "grounded": true, "pose": {"position": [extent / 2.0, extent / 2.0, 5.0]},
        "shape": {"box": {"size": [extent, extent, 10.0]}}}),
    ];
    let mut relations = Vec::new();
    for b in 0..blocks {
        let (stack, level) = (b / 3, b % 3);
        let (x, y) = (
            (stack % side) as f64 * 30.0 + 15.0,
            (stack / side) as f64 * 30.0 + 15.0,
        );
        parts.push(json!({"name": format!("Block:{}", b + 1), "pose": {"position": [x, y, 20.0 + level as f64 * 20.0]},
            "shape": {"box": {"size": [20.0, 20.0, 20.0]}}}));
        let (parent, point) = if level == 0 {
            (
                "Base:1".to_string(),
                [x - extent / 2.0, y - extent / 2.0, 5.0],
            )
        } else {
            (format!("Block:{b}"), [0.0, 0.0, 10.0])
        };
        relations.push(json!({"name": format!("Mate:{}", b + 1), "type": "mate", "child": format!("Block:{}", b + 1), "parent": parent,
            "child_surface": {"point": [0, 0, -10], "normal": [0, 0, -1]}, "parent_surface": {"point": point, "normal": [0, 0, 1]}}));
    }
    json!({"flexasm": "assembly/1", "name": format!("stacks-{n}"), "length_unit": "mm", "parts": parts, "relations": relations})
}

fn main() {
    let only: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let bdu = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/bdu.json");
    let mut stages: [Vec<Duration>; 5] = Default::default();
    for _ in 0..9 {
        let t = Instant::now();
        let kb = KnowledgeBase::new().unwrap();
        let s = import_path(&kb, &bdu, false).unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        let t_import = t.elapsed();
        flexasm::plan::plan_assembly(&kb, &g).unwrap();
        let t_plan = t.elapsed();
        let seq = interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
        let t_interpret = t.elapsed();
        let report =
            flexasm::dispatch::dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
        assert!(report.stop.is_none());
        let t_all = t.elapsed();
        for (k, d) in [
            t_import,
            t_plan - t_import,
            t_interpret - t_plan,
            t_all - t_interpret,
            t_all,
        ]
        .into_iter()
        .enumerate()
        {
            stages[k].push(d);
        }
    }
    let ms: Vec<f64> = stages
        .into_iter()
        .map(|v| median(v).as_secs_f64() * 1e3)
        .collect();
    println!(
        "BDU end to end: median {:.1} ms of 9 (import {:.1}, plan {:.1}, interpret {:.1}, dispatch of 89 skills {:.1})",
        ms[4], ms[0], ms[1], ms[2], ms[3]
    );

    println!("| parts | actions | skills | interpret ms | dispatch ms | dispatch ms/skill |");
    println!("|---:|---:|---:|---:|---:|---:|");
    let dir = std::env::temp_dir().join(format!("flexasm-pipeline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for n in [100usize, 1_000, 10_000]
        .into_iter()
        .filter(|n| only.is_empty() || only.contains(n))
    {
        let file = dir.join(format!("stacks-{n}.json"));
        std::fs::write(&file, stacks(n).to_string()).unwrap();
        let kb = KnowledgeBase::new().unwrap();
        let s = import_path(&kb, &file, false).unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        let plan = flexasm::plan::plan_assembly(&kb, &g).unwrap();
        let t = Instant::now();
        let seq = interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
        let interpret_time = t.elapsed();
        let t = Instant::now();
        let report =
            flexasm::dispatch::dispatch(&kb, &g, &seq, &mut SymbolicBackend::new()).unwrap();
        let dispatch_time = t.elapsed();
        assert!(report.stop.is_none(), "{}", report.stop.unwrap());
        println!(
            "| {n} | {} | {} | {:.1} | {:.1} | {:.2} |",
            plan.actions.len(),
            seq.skills.len(),
            interpret_time.as_secs_f64() * 1e3,
            dispatch_time.as_secs_f64() * 1e3,
            dispatch_time.as_secs_f64() * 1e3 / seq.skills.len() as f64
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
