//! Real geometry, `cargo bench --bench geometry`: the WRS 2020 unit with its sidecar — import
//! with mesh analysis (reading and welding 30+ meshes, mass properties, the exact contact
//! matrix), planning, and the feasibility check of the whole plan (one sweep per insertion).
//! Medians of several rounds. Needs the o2ac data (../shared/data/o2ac or $FLEXASM_O2AC_DIR).

use std::path::Path;
use std::time::{Duration, Instant};

use flexasm::analyze::{contacts_bbox, contacts_exact};
use flexasm::check::check_plan;
use flexasm::import;
use flexasm::KnowledgeBase;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let db = std::env::var_os("FLEXASM_O2AC_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/data/o2ac"));
    if !db.join("wrs_assembly_2020/frames_to_mate.csv").is_file() {
        eprintln!("no o2ac data at {}: nothing to measure", db.display());
        return;
    }
    let side = root.join("fixtures/o2ac/wrs2020.yaml");
    let mut import_t = Vec::new();
    let mut contacts_t = Vec::new();
    let mut bbox_t = Vec::new();
    let mut plan_t = Vec::new();
    let mut check_t = Vec::new();
    let mut sizes = (0, 0, 0);
    for _ in 0..7 {
        let t = Instant::now();
        let loaded = import::load_document(&side).expect("the sidecar imports");
        import_t.push(t.elapsed());
        let a = &loaded.assembly;
        let parts = &a.snapshots[0].parts;
        let t = Instant::now();
        let exact = contacts_exact(a, parts, a.contact_tolerance);
        contacts_t.push(t.elapsed());
        let t = Instant::now();
        let bbox = contacts_bbox(a, parts, a.contact_tolerance);
        bbox_t.push(t.elapsed());
        let kb = KnowledgeBase::new().unwrap();
        let s = kb.insert_assembly(a, &loaded.analysis, false).unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        let t = Instant::now();
        let plan = flexasm::plan::plan_assembly(&kb, &g).unwrap();
        plan_t.push(t.elapsed());
        let t = Instant::now();
        let report = check_plan(a, &plan.actions, a.contact_tolerance);
        check_t.push(t.elapsed());
        assert!(report.feasible());
        sizes = (a.parts.len(), exact.len(), bbox.len());
        let _ = plan;
    }
    let (import_m, check_m) = (median(import_t), median(check_t));
    println!(
        "wrs2020: {} parts; import with mesh analysis (meshes, mass properties, exact contacts) {:.1} ms",
        sizes.0,
        ms(import_m)
    );
    println!(
        "  of which the exact contact matrix alone {:.1} ms ({} pairs; bounding-box heuristic {:.3} ms, {} pairs)",
        ms(median(contacts_t)),
        sizes.1,
        ms(median(bbox_t)),
        sizes.2
    );
    println!("  plan {:.1} ms", ms(median(plan_t)));
    println!(
        "  feasibility check of the whole plan {:.1} ms",
        ms(check_m)
    );
    println!(
        "  import + check {:.1} ms (goal < 1000 ms)",
        ms(import_m + check_m)
    );
}
