//! The rapier backend's speed, `cargo bench --bench execution`: the real-time factor
//! (simulated seconds per wall-clock second) of the switch, the block world, the BDU and the WRS
//! 2020 unit run in physics as far as they get, one thread, with the set-up (convex decompositions) apart.
//! `cargo bench --bench execution -- faults [FIXTURE]` instead runs the fault-injection
//! experiment: 20 seeded runs of `fixtures/thesis/FIXTURE.json` (default `bdu`; a FIXTURE with a
//! `/` is a path under `fixtures/`, e.g. `o2ac/peg_board`) with ±2 mm
//! kitting pose noise and one forced slip each, counting the runs that complete.

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexasm::backend::rapier::{ExecutionReport, RapierBackend, RapierOptions};
use flexasm::dispatch::dispatch;
use flexasm::import;
use flexasm::interpret::Cell;
use flexasm::KnowledgeBase;

fn run(path: &Path, options: RapierOptions) -> ExecutionReport {
    let kb = KnowledgeBase::new().expect("an in-memory store");
    let loaded = import::load_document(path).expect("a valid fixture");
    let summary = kb
        .insert_assembly(&loaded.assembly, &loaded.analysis, false)
        .expect("imports");
    let graph = kb.resolve_assembly(&summary.graph).expect("stored");
    flexasm::plan::plan_assembly(&kb, &graph).expect("plans");
    let (seq, _) = flexasm::interpret::interpret_checked(&kb, &graph, &Cell::with_arms(2))
        .expect("interprets");
    let mut backend =
        RapierBackend::for_sequence(&loaded.assembly, &loaded.analysis, &seq, options);
    let seq = backend.sequence().clone();
    let start = Instant::now();
    let report = dispatch(&kb, &graph, &seq, &mut backend).expect("dispatches");
    backend.report(&report, start.elapsed().as_secs_f64())
}

fn o2ac_dir() -> PathBuf {
    std::env::var_os("FLEXASM_O2AC_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/o2ac"))
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "faults") {
        let fixture = args
            .get(at + 1)
            .filter(|a| !a.starts_with('-'))
            .map_or("bdu", String::as_str);
        let mut complete = 0;
        for seed in 1..=20u64 {
            let r = run(
                &if fixture.contains('/') {
                    root.join("fixtures").join(fixture)
                } else {
                    root.join(format!("fixtures/thesis/{fixture}.json"))
                },
                RapierOptions {
                    seed,
                    part_noise: 2e-3,
                    // One slip per run, on a grasp chosen by the seed among the first ten.
                    forced_slip: Some(1 + (seed as usize * 7) % 10),
                    frame_rate: 0.0,
                    ..RapierOptions::default()
                },
            );
            let done = r.complete && r.assembled;
            complete += usize::from(done);
            println!(
                "seed {seed:2}: {} ({} of {} skills ok, {} not done, {} retries, {} parts within tolerance){}",
                if done { "complete" } else { "incomplete" },
                r.skills.iter().filter(|s| s.outcome == "ok").count(),
                r.skills.len(),
                r.not_done.len(),
                r.retries,
                r.parts_within_tolerance,
                r.stop
                    .map(|s| format!(": {}", s.lines().next().unwrap_or("")))
                    .unwrap_or_default()
            );
        }
        println!("{fixture} fault injection: {complete} of 20 seeded runs complete");
        return;
    }
    let mut inputs = vec![
        ("switch", root.join("fixtures/thesis/switch.json")),
        ("blockworld", root.join("fixtures/thesis/blockworld.json")),
        ("bdu", root.join("fixtures/thesis/bdu.json")),
    ];
    let wrs = root.join("fixtures/o2ac/wrs2020.yaml");
    if o2ac_dir().join("wrs_assembly_2020").is_dir() {
        inputs.push(("wrs2020", wrs));
    }
    for (name, path) in inputs {
        let r = run(
            &path,
            RapierOptions {
                frame_rate: 0.0,
                ..RapierOptions::default()
            },
        );
        println!(
            "{name}: {:.1} s simulated, {:.2} s wall ({:.2} s set-up): real-time factor {:.1} \
             ({:.1} without set-up); {} of {} skills ok{}",
            r.sim_seconds,
            r.wall_seconds,
            r.setup_seconds,
            r.real_time_factor,
            r.stepping_real_time_factor,
            r.skills.iter().filter(|s| s.outcome == "ok").count(),
            r.skills.len(),
            match (&r.stop, r.not_done.len()) {
                (Some(_), _) => ", stopped early".to_string(),
                (None, 0) => String::new(),
                (None, n) => format!(", {n} skills not done (parts left out)"),
            }
        );
    }
}
