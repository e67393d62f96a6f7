//! Import and export of generated assemblies of 100, 1 000 and 10 000 parts.
//!
//! `cargo bench --bench import_export` prints, per size, the median wall time of import
//! (parse → resolve → analyze → one store transaction) and of export (RDF/XML of the assembly
//! graph), and the peak resident memory of a process that did only that size: each size runs in
//! a child process of this bench (`FLEXASM_BENCH_SIZE`), so the peaks do not mask each other.
//!
//! The generated assembly is a grid of blocks on a grounded base plate, each block mated to the
//! base or to the block below it and held by a screw: relations, contacts and snapshots scale
//! with the part count like a real assembly's do.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use flexasm::export::{export, ExportFormat};
use flexasm::import::import_path;
use flexasm::KnowledgeBase;
use serde_json::{json, Value};

const SIZES: [usize; 3] = [100, 1_000, 10_000];

/// A grid of `n - 1` blocks (stacks of three) on one base plate, with two snapshots.
fn generate(n: usize) -> Value {
    let blocks = n - 1;
    let stacks = blocks.div_ceil(3);
    let side = (stacks as f64).sqrt().ceil() as usize;
    let pitch = 30.0;
    let extent = side as f64 * pitch;
    let mut parts = vec![json!({
        "name": "Base:1", "grounded": true,
        "pose": {"position": [extent / 2.0, extent / 2.0, 5.0]},
        "shape": {"box": {"size": [extent, extent, 10.0]}},
        "initial_pose": {"position": [extent / 2.0, extent / 2.0, 5.0]}
    })];
    let mut relations = Vec::new();
    let mut first_snapshot_relations = Vec::new();
    for b in 0..blocks {
        let (stack, level) = (b / 3, b % 3);
        let (x, y) = (
            (stack % side) as f64 * pitch + 15.0,
            (stack / side) as f64 * pitch + 15.0,
        );
        let z = 10.0 + level as f64 * 20.0 + 10.0;
        let name = format!("Block:{}", b + 1);
        parts.push(json!({
            "name": name,
            "pose": {"position": [x, y, z]},
            "grasp": {"position": [0, 0, 10]},
            "shape": {"box": {"size": [20.0, 20.0, 20.0]}},
            "initial_pose": {"position": [extent + 50.0 + (b % 100) as f64 * 25.0, (b / 100) as f64 * 25.0, 10.0]}
        }));
        let (parent, parent_point) = if level == 0 {
            (
                "Base:1".to_string(),
                [x - extent / 2.0, y - extent / 2.0, 5.0],
            )
        } else {
            (format!("Block:{b}"), [0.0, 0.0, 10.0])
        };
        let rel = format!("Mate:{}", b + 1);
        relations.push(json!({
            "name": rel, "type": "mate", "child": name, "parent": parent,
            "child_surface": {"point": [0, 0, -10], "normal": [0, 0, -1]},
            "parent_surface": {"point": parent_point, "normal": [0, 0, 1]}
        }));
        let pin = format!("Rigid:{}_NS", b + 1);
        relations.push(json!({
            "name": pin, "type": "rigid", "child": name, "parent": parent,
            "child_surface": {"point": [0, 0, -10], "normal": [0, 0, -1]},
            "parent_surface": {"point": parent_point, "normal": [0, 0, 1]}
        }));
        first_snapshot_relations.push(rel);
    }
    let all_parts: Vec<&str> = parts.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let pins: Vec<String> = (1..=blocks).map(|b| format!("Rigid:{b}_NS")).collect();
    json!({
        "flexasm": "assembly/1",
        "name": format!("grid-{n}"),
        "length_unit": "mm",
        "parts": parts,
        "relations": relations,
        "snapshots": [
            {"name": "placed", "parts": all_parts, "relations": first_snapshot_relations},
            {"name": "pinned", "extends": "placed", "add_relations": pins}
        ]
    })
}

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Runs one size in this process and prints one result line.
fn run_size(n: usize) {
    let dir = std::env::temp_dir().join(format!("flexasm-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("grid-{n}.json"));
    std::fs::write(&file, generate(n).to_string()).unwrap();
    let rounds = if n >= 10_000 { 3 } else { 5 };
    let (mut imports, mut exports) = (Vec::new(), Vec::new());
    let mut triples = 0;
    let mut bytes = 0;
    for _ in 0..rounds {
        let kb = KnowledgeBase::new().unwrap();
        let t = Instant::now();
        let s = import_path(&kb, Path::new(&file), false).unwrap();
        imports.push(t.elapsed());
        triples = s.triples;
        let g = kb.resolve_assembly(&s.graph).unwrap();
        let t = Instant::now();
        let out = export(&kb, &g, ExportFormat::RdfXml, false).unwrap();
        exports.push(t.elapsed());
        bytes = out.len();
    }
    std::fs::remove_dir_all(&dir).ok();
    println!(
        "| {n} | {triples} | {:.1} | {:.3} | {:.3} | {:.0} |",
        bytes as f64 / 1e6,
        median(imports).as_secs_f64(),
        median(exports).as_secs_f64(),
        peak_rss_mib()
    );
}

fn main() {
    if let Ok(n) = std::env::var("FLEXASM_BENCH_SIZE") {
        run_size(n.parse().expect("FLEXASM_BENCH_SIZE is a number"));
        return;
    }
    // `cargo bench` passes `--bench`; any other argument filters sizes.
    let only: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    println!(
        "| parts | triples | RDF/XML MB | import s (median) | export s (median) | peak RSS MiB |"
    );
    println!("|---:|---:|---:|---:|---:|---:|");
    let me = std::env::current_exe().unwrap();
    for n in SIZES
        .into_iter()
        .filter(|n| only.is_empty() || only.contains(n))
    {
        let status = Command::new(&me)
            .env("FLEXASM_BENCH_SIZE", n.to_string())
            .status()
            .expect("the bench re-runs itself");
        assert!(status.success(), "size {n} failed");
    }
}
