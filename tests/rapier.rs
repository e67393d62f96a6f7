//! The rapier dual-arm backend: short physics runs of each fixture's first skills through the
//! dispatcher (arms on joint motors, grasps that hold only when both pads touch), a measured
//! insertion, a forced slip recovered by grasping again, the execution log in the store, and
//! the CLI's refusals. The whole-assembly runs are what `flexasm run --backend rapier` and the
//! `execution` benchmark do (docs/execution.md records how far each fixture gets).

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use flexasm::backend::rapier::{RapierBackend, RapierOptions, SkillOutcome};
use flexasm::dispatch::{dispatch, Record, Report};
use flexasm::import::{self, LoadedDocument};
use flexasm::interpret::{Cell, SkillSequence};
use flexasm::KnowledgeBase;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

/// Imports, plans and interprets `name`; keeps the first `skills` skills (and the whole
/// sequence, which the backend is built for: the kitting scene looks ahead to every insertion).
fn prepared(
    name: &str,
    skills: usize,
) -> (
    KnowledgeBase,
    oxigraph::model::NamedNode,
    LoadedDocument,
    SkillSequence,
    SkillSequence,
) {
    let kb = KnowledgeBase::new().unwrap();
    let path = fixture(name);
    let loaded = import::load_document(&path).unwrap();
    let summary = kb
        .insert_assembly(&loaded.assembly, &loaded.analysis, false)
        .unwrap();
    let graph = kb.resolve_assembly(&summary.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &graph).unwrap();
    let (full, _) =
        flexasm::interpret::interpret_checked(&kb, &graph, &Cell::with_arms(2)).unwrap();
    let mut seq = full.clone();
    seq.skills.truncate(skills);
    (kb, graph, loaded, seq, full)
}

/// The rapier backend for a prepared fixture.
fn backend<'a>(
    loaded: &'a LoadedDocument,
    seq: &SkillSequence,
    options: RapierOptions,
) -> RapierBackend<'a> {
    RapierBackend::for_sequence(&loaded.assembly, &loaded.analysis, seq, options)
}

/// The skills `backend` runs (arms chosen by reach), as many as `seq` has.
fn runs(backend: &RapierBackend<'_>, seq: &SkillSequence) -> SkillSequence {
    let mut out = backend.sequence().clone();
    out.skills.truncate(seq.skills.len());
    out
}

/// Runs the first `skills` skills of `name` in physics.
fn run(name: &str, skills: usize, options: RapierOptions) -> (Report, Vec<String>, f64) {
    let (kb, graph, loaded, seq, full) = prepared(name, skills);
    let mut backend = backend(&loaded, &full, options);
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    let outcomes = backend.outcomes.iter().map(|o| o.outcome.clone()).collect();
    (report, outcomes, backend.sim_time())
}

#[test]
fn each_fixture_s_first_grasp_holds_its_part_in_physics() {
    for name in [
        "thesis/switch.json",
        "thesis/blockworld.json",
        "thesis/bdu.json",
        "thesis/clutch_outer.json",
        "o2ac/peg_board",
    ] {
        let (kb, graph, loaded, seq, full) = prepared(name, 1);
        let mut backend = backend(&loaded, &full, RapierOptions::default());
        let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
        assert!(report.stop.is_none(), "{name}: {:?}", report.stop);
        let first = &backend.outcomes[0];
        assert_eq!(first.kind, "Grasp");
        assert_eq!(first.outcome, "ok", "{name}");
        assert_eq!(
            first.pad_contacts,
            Some([true, true]),
            "{name}: both pads touch"
        );
        // The motors, not teleporting, moved the arm: the grasp took simulated seconds, and
        // the flange follows its command within a few millimetres.
        assert!(first.end - first.start > 2.0, "{name}: {first:?}");
        assert!(first.tracking_error_mm < 5.0, "{name}: {first:?}");
    }
}

/// The last Insert of `report` that succeeded, asserted within 1 mm and 1° of its place.
fn last_insert_within_tolerance<'r>(report: &'r Report, what: &str) -> &'r Record {
    let insert = (report.records.iter())
        .rfind(|r| r.kind.name() == "Insert" && r.outcome == "ok")
        .unwrap_or_else(|| panic!("{what}: no insertion succeeded"));
    let (m, rad) = insert.pose_error.unwrap();
    assert!(
        m < 1e-3 && rad.to_degrees() < 1.0,
        "{what}: {m} m, {rad} rad"
    );
    insert
}

/// The switch (6 skills, ≈ 52 simulated seconds): its pin ends flush inside the case, so no
/// grasp can hold it there (the pads around it would be in the case). It is inserted 15 mm
/// short, let go in its hole and pushed home by the closed pads; the plan's Release of it is
/// done with that insertion.
#[test]
fn the_switch_pin_is_let_go_short_of_its_place_and_pushed_home() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/switch.json", 6);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert!(report.left_out.is_empty(), "{:?}", report.left_out);
    assert!(
        (backend.findings.iter())
            .any(|f| f.starts_with("Pin:1 let go") && f.contains("pushed home")),
        "{:?}",
        backend.findings
    );
    let insert = last_insert_within_tolerance(&report, "seed 1");
    // The pin's Release (skill 6) is done with its insertion (skill 4), which let go of it.
    let release = report.records.iter().find(|r| r.index == 6).unwrap();
    assert_eq!(
        (release.kind.name(), release.outcome.as_str()),
        ("Release", "ok")
    );
    assert_eq!(release.start, insert.end);
    for part in backend.part_outcomes() {
        assert!(part.position_error_mm.unwrap() < 1.0, "{part:?}");
    }
}

/// The switch under ±2 mm kitting noise. At seed 2 its 2 mm pin settles a few degrees round in
/// its tray, and its side grasps, 15° apart, all came at it tilted, the pads in the table: it
/// was left out until a rolled part's grasps were turned to come straight down. At seed 11 it
/// sits 5.6° askew in the pads at its first fine placement: called stuck, put back and left out
/// until fine placement straightened a part that touches nothing but the hand.
#[test]
fn the_switch_under_kitting_noise_takes_its_rolled_pin_and_straightens_it_in_the_hand() {
    for seed in [2, 11] {
        let options = RapierOptions {
            part_noise: 2e-3,
            seed,
            ..RapierOptions::default()
        };
        let (report, outcomes, _) = run("thesis/switch.json", 6, options);
        assert!(report.stop.is_none(), "seed {seed}: {:?}", report.stop);
        assert!(
            report.left_out.is_empty(),
            "seed {seed}: {:?} {outcomes:?}",
            report.left_out
        );
        last_insert_within_tolerance(&report, &format!("seed {seed}"));
    }
}

#[test]
fn a_washer_too_thin_for_the_pads_is_left_out_with_the_reason() {
    // The inner clutch's 1 mm plate washer gives the pads too little to hold.
    let (report, _, _) = run("thesis/clutch_inner.json", 1, RapierOptions::default());
    let washer = &report.left_out[0];
    assert_eq!(washer.part, "Plate Washer:1");
    assert!(washer.why.contains("to hold steadily"), "{}", washer.why);
}

#[test]
fn the_perfume_spring_goes_onto_the_straw_held_in_the_air_by_its_end() {
    // The spring slides onto the straw's end from below; the right hand, holding the straw by
    // only its last 3 mm, leaves it the way (judged where the straw is held, past that hand).
    let (report, outcomes, _) = run("thesis/perfume.json", 3, RapierOptions::default());
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert!(report.left_out.is_empty(), "{:?}", report.left_out);
    assert_eq!(outcomes, ["ok", "ok", "ok"]);
    // Against the straw as it is held (metres and radians).
    let (m, rad) = report.records[2].pose_error.unwrap();
    assert!(m < 1e-3 && rad.to_degrees() < 1.0, "{m} m, {rad} rad");
}

/// The whole outer clutch (36 skills, ≈ 166 simulated seconds). Lying in its tray the hub can
/// only be taken by its side, and so held the palm meets the discs it goes through; the right
/// arm stands it up on the table, takes it again by its top end and puts it in within
/// tolerance. The end piece, a 190 mm solid envelope, is wider than the stroke: it is left out
/// with that reason, and the six bolts through it with it; the run goes on to its end.
#[test]
fn the_outer_clutch_hub_is_stood_up_and_the_end_piece_left_out_as_too_wide() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/clutch_outer.json", 100);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    let stood: Vec<&String> = (backend.findings.iter())
        .filter(|f| f.contains("stood up on the table"))
        .collect();
    assert_eq!(stood.len(), 1, "{:?}", backend.findings);
    assert!(
        stood[0].starts_with("Splined Hub:1 stood up"),
        "{}",
        stood[0]
    );
    let hub = |o: &&SkillOutcome| o.part.as_deref() == Some("Splined Hub:1");
    let grasp = backend.outcomes.iter().find(hub).unwrap();
    assert_eq!(
        (grasp.kind.as_str(), grasp.outcome.as_str()),
        ("Grasp", "ok")
    );
    let insert = backend
        .outcomes
        .iter()
        .rfind(|o| hub(o) && o.kind == "Insert")
        .unwrap();
    assert_eq!(insert.outcome, "ok");
    assert!(insert.position_error_mm.unwrap() < 1.0, "{insert:?}");
    assert!(insert.angle_error_deg.unwrap() < 1.0, "{insert:?}");
    let out: Vec<&str> = report.left_out.iter().map(|l| l.part.as_str()).collect();
    assert_eq!(out.len(), 7, "{out:?}");
    assert_eq!(out[0], "End Piece:1");
    assert!(
        report.left_out[0].why.contains("190 mm across"),
        "{}",
        report.left_out[0].why
    );
    for bolt in &report.left_out[1..] {
        assert!(bolt.part.starts_with("M5 Allen Bolt"), "{bolt:?}");
        assert!(
            bolt.why.contains("goes through End Piece:1"),
            "{}",
            bolt.why
        );
    }
    let within = (backend.part_outcomes().iter())
        .filter(|p| p.position_error_mm.is_some_and(|e| e < 1.0))
        .count();
    assert_eq!(within, 8);
}

/// The whole perfume (11 skills, ≈ 57 simulated seconds): the spring, with the straw let go of
/// (in the way of the spring's arm) hanging from it, sticks on its way into the bottle; it is taken out the way
/// it was going in, set down where it was kitted, and left out with what goes onto it; the run
/// goes on to its end.
#[test]
fn a_part_stuck_on_its_way_in_is_put_back_on_the_table_and_the_run_goes_on() {
    let (report, outcomes, _) = run("thesis/perfume.json", 11, RapierOptions::default());
    assert!(report.stop.is_none(), "{:?} {outcomes:?}", report.stop);
    let spring = report.left_out.iter().find(|l| l.part == "Spring:1");
    let spring = spring.unwrap_or_else(|| panic!("{:?}", report.left_out));
    assert_eq!(spring.at, 4);
    assert!(
        spring
            .why
            .starts_with("its Insert skill failed (collision: Spring:1 is stuck"),
        "{}",
        spring.why
    );
    // Held by its side, the hand meets the bottle's neck (the assertion of the five-skill test
    // folded into this one).
    assert!(
        spring.why.contains("the hand touches Bottle:1"),
        "{}",
        spring.why
    );
    // The put-back: a removal Release under the insertion's number, right after it.
    let at = (report.records.iter())
        .position(|r| r.index == 4 && r.kind.name() == "Release")
        .expect("the put-back is logged under the insertion's number");
    assert!(report.records[at - 1].outcome.contains("is stuck"));
    assert_eq!(report.records[at].outcome, "ok");
    // Set down where it was kitted (metres and radians).
    let (m, rad) = report.records[at].pose_error.unwrap();
    assert!(m < 5e-3 && rad.to_degrees() < 2.0, "{m} m, {rad} rad");
    // Before that, the straw: let go of in the air so the spring's insertion had room, it
    // hung from the spring pressed onto it (a subassembly: it used to drop out of it) and rode
    // along; the spring is put back without it, and it is left out with the spring.
    let straw = report.records.iter().find(|r| r.index == 5).unwrap();
    assert_eq!(straw.outcome, "ok", "{:?}", report.records);
    let out: Vec<&str> = report.left_out.iter().map(|l| l.part.as_str()).collect();
    assert_eq!(out, ["Straw:1", "Spring:1", "Top:1", "Brace:1"]);
    let straw = &report.left_out[0].why;
    assert!(
        straw.starts_with("it was to go in with Spring:1, which was left out"),
        "{straw}"
    );
}

#[test]
fn an_insertion_lands_within_a_millimetre_and_a_degree() {
    let (report, outcomes, _) = run("thesis/blockworld.json", 2, RapierOptions::default());
    assert!(report.stop.is_none(), "{:?} {outcomes:?}", report.stop);
    let insert = &report.records[1];
    assert_eq!(insert.kind.name(), "Insert");
    let (position, angle) = insert
        .pose_error
        .expect("the backend measures the insertion");
    assert!(position < 1e-3, "{position} m");
    assert!(angle < 1f64.to_radians(), "{angle} rad");
}

/// The BDU's first plate screwed to its base (skills 1–7, ≈ 115 simulated seconds): two
/// screws taken standing from their tray by their heads' last millimetres, driven through the
/// plate (a primitive without holes: their contacts with it are filtered) into the base, and
/// the plate, clamped by them, stays where it is when the arm holding it lets go.
#[test]
fn the_bdu_plate_is_screwed_to_its_base_and_stays_when_let_go() {
    let (report, outcomes, _) = run("thesis/bdu.json", 7, RapierOptions::default());
    assert!(report.stop.is_none(), "{:?} {outcomes:?}", report.stop);
    let kinds: Vec<&str> = report.records.iter().map(|r| r.kind.name()).collect();
    assert_eq!(
        kinds,
        ["Grasp", "Insert", "Grasp", "Screw", "Grasp", "Screw", "Release"]
    );
    for r in &report.records[1..] {
        if let Some((position, angle)) = r.pose_error {
            assert!(position < 1e-3, "{}: {position} m", r.kind.name());
            assert!(angle < 1f64.to_radians(), "{}: {angle} rad", r.kind.name());
        }
    }
}

/// The block world's first tower in physics and its top block taken off again (skills 1–23):
/// every insertion within tolerance, the removed block back on the table, off the assembly
/// (≈ 185 simulated seconds, a quarter of a minute in a debug build).
#[test]
fn the_block_world_tower_is_built_and_its_top_block_taken_off() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/blockworld.json", 23);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    let outcomes: Vec<&str> = backend
        .outcomes
        .iter()
        .map(|o| o.outcome.as_str())
        .collect();
    assert!(report.stop.is_none(), "{:?} {outcomes:?}", report.stop);
    assert_eq!(report.records.len(), 23);
    let asm = &loaded.assembly;
    let i = asm.parts.iter().position(|p| p.name == "I:1").unwrap();
    let parts = backend.part_outcomes();
    // I rests on the table (its centre half its 40 mm height above it), far from its place.
    let replay = backend.replay();
    let last = replay.frames.last().expect("frames recorded");
    let at = replay.bodies.iter().position(|b| b == "I:1").unwrap();
    let z = last.poses[at][2];
    assert!((z - 0.02).abs() < 2e-3, "I:1 at z = {z} m");
    assert!(
        parts[i].position_error_mm.unwrap() > 100.0,
        "{:?}",
        parts[i]
    );
    for s in backend.outcomes.iter().filter(|o| o.kind == "Insert") {
        let (p, a) = (s.position_error_mm.unwrap(), s.angle_error_deg.unwrap());
        assert!(p < 1.0 && a < 1.0, "{s:?}");
    }
}

/// The whole block world in physics: the first tower built, taken apart onto the table and
/// the second built, every block within 1 mm and 1° of its CAD pose relative to the grounded
/// part, none moving after it was let go (≈ 400 simulated seconds).
#[test]
fn the_block_world_assembles_completely_in_physics() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/blockworld.json", usize::MAX);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert_eq!(report.records.len(), 51);
    let run = backend.report(&report, 1.0);
    assert!(run.complete && run.assembled, "{:?}", run.parts);
    assert_eq!(run.parts_within_tolerance, 9);
    assert!(
        !run.findings.iter().any(|f| f.contains("after the")),
        "{:?}",
        run.findings
    );
}

/// The peg board's plan holds the peg (left arm) while the right arm puts the cap on it; the
/// look-ahead finds that no grasp of the peg leaves the right arm room and says so; the cap's
/// insertion is blocked by the left arm, which lets go of the seated peg first; the board is
/// then assembled (the real o2ac meshes, a 2 g cap).
#[test]
fn a_held_part_in_the_way_is_let_go_of_first_and_the_cap_goes_on() {
    let (kb, graph, loaded, seq, full) = prepared("o2ac/peg_board", usize::MAX);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    assert!(
        backend.findings.iter().any(|f| f.starts_with(
            "look-ahead: no grasp of peg:1 by the left arm leaves the right arm room to put cap:1"
        )),
        "{:?}",
        backend.findings
    );
    assert!(report.stop.is_none(), "{:?}", report.stop);
    let order: Vec<(usize, &str)> = report
        .records
        .iter()
        .map(|r| (r.index, r.outcome.split(':').next().unwrap_or("")))
        .collect();
    assert_eq!(
        order[3..6],
        [(4, "blocked"), (5, "ok"), (4, "ok")],
        "{order:?}"
    );
    // The cap's insertion puts it in place; whether it stays there as the hand opens is the
    // next test's.
    let cap = report.records.iter().rfind(|r| r.index == 4).unwrap();
    assert!(cap.pose_error.is_some_and(|(e, _)| e < 1e-3), "{cap:?}");
}

#[test]
fn the_peg_board_assembles() {
    let (kb, graph, loaded, seq, full) = prepared("o2ac/peg_board", usize::MAX);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    let run = backend.report(&report, 1.0);
    assert!(run.complete && run.assembled, "{:?}", run.parts);
    assert!(
        !run.findings.iter().any(|f| f.contains("after the")),
        "{:?}",
        run.findings
    );
}

#[test]
fn a_forced_slip_is_recovered_by_grasping_again() {
    let options = RapierOptions {
        forced_slip: Some(1),
        ..RapierOptions::default()
    };
    let (report, outcomes, _) = run("thesis/blockworld.json", 2, options);
    assert!(report.stop.is_none(), "{:?}", report.stop);
    assert!(outcomes[0].starts_with("slip"), "{outcomes:?}");
    assert_eq!(&outcomes[1..], ["ok", "ok"], "grasped again, then inserted");
    assert_eq!(report.records.len(), 3);
}

#[test]
fn kitting_noise_moves_parts_and_the_grasp_follows_them() {
    let options = RapierOptions {
        part_noise: 2e-3,
        seed: 7,
        ..RapierOptions::default()
    };
    let (report, outcomes, _) = run("thesis/blockworld.json", 2, options);
    assert!(report.stop.is_none(), "{:?} {outcomes:?}", report.stop);
    let (position, _) = report.records[1].pose_error.unwrap();
    assert!(position < 1e-3, "{position} m");
}

#[test]
fn the_execution_log_with_pose_errors_reaches_the_store() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/blockworld.json", 2);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    let q = "PREFIX fa: <https://flexasm.org/ontology/assembly_base#>
        SELECT ?e ?b WHERE { ?r a fa:ExecutionRecord ; fa:backendName ?b ; fa:positionError ?e }";
    let oxigraph::sparql::QueryResults::Solutions(rows) = kb.query_graph(q, &graph).unwrap() else {
        panic!("a SELECT query");
    };
    let rows: Vec<_> = rows.map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1, "the insertion's error: {rows:?}");
    let backend_name = match rows[0].get("b") {
        Some(oxigraph::model::Term::Literal(l)) => l.value().to_string(),
        other => panic!("{other:?}"),
    };
    assert_eq!(backend_name, "rapier");
    let replay = backend.replay();
    assert!(replay.frames.len() > 100, "{} frames", replay.frames.len());
    assert!(replay
        .frames
        .iter()
        .all(|f| f.poses.len() == replay.bodies.len()));
}

#[test]
fn a_cell_too_small_for_the_kitting_scene_is_refused_with_the_parts_named() {
    let (kb, graph, loaded, seq, full) = prepared("thesis/switch.json", 1);
    let cell = flexasm::backend::workcell::Workcell {
        table: [0.3, 0.3],
        ..flexasm::backend::workcell::Workcell::for_assembly(&loaded.assembly)
    };
    let options = RapierOptions {
        workcell: Some(cell),
        ..RapierOptions::default()
    };
    let mut backend = backend(&loaded, &full, options);
    let err = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("run off the table") && err.contains("Pin:1"),
        "{err}"
    );
}

fn flexasm(args: &[&str]) -> (bool, String) {
    let out = Process::new(env!("CARGO_BIN_EXE_flexasm"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn the_cli_refuses_bad_backend_options_with_the_fix() {
    let dir = std::env::temp_dir().join(format!("flexasm-rapier-cli-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let switch = fixture("thesis/switch.json");
    let switch = switch.to_str().unwrap();
    let (ok, err) = flexasm(&[
        "run",
        switch,
        "--backend",
        "rapier",
        "--slip",
        "0",
        "-o",
        out,
    ]);
    assert!(!ok && err.contains("--slip 1 is the first grasp"), "{err}");
    let (ok, err) = flexasm(&[
        "run",
        switch,
        "--backend",
        "rapier",
        "--part-noise=-1",
        "-o",
        out,
    ]);
    assert!(!ok && err.contains("between 0 and 50 mm"), "{err}");
    let (ok, err) = flexasm(&["run", switch, "--backend", "newton", "-o", out]);
    assert!(!ok && err.contains("rapier"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The WRS unit's motor panel stands on the base plate (o2ac's Y up), the right arm takes its
/// screw tool and drives both M4 screws down through the panel's foot (no finger grasp can: the
/// palm meets the base beside the head), and the panel is where it belongs, secured by them.
#[test]
fn the_wrs_motor_panel_is_screwed_onto_the_base_with_the_screw_tool() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/o2ac/wrs_assembly_2020/frames_to_mate.csv");
    if std::env::var_os("FLEXASM_O2AC_DIR").is_none() && !data.is_file() {
        eprintln!("skipped: no o2ac data at {}", data.display());
        return;
    }
    let (kb, graph, loaded, seq, full) = prepared("o2ac/wrs2020.yaml", 7);
    let mut backend = backend(&loaded, &full, RapierOptions::default());
    let report = dispatch(&kb, &graph, &runs(&backend, &seq), &mut backend).unwrap();
    assert!(report.stop.is_none(), "{:?}", report.stop);
    let tool = (backend.findings.iter())
        .find(|f| f.starts_with("screw tool:"))
        .unwrap_or_else(|| panic!("no screw tool finding: {:?}", backend.findings));
    assert!(
        tool.contains("m4_screw:1") && tool.contains("m4_screw:2"),
        "{tool}"
    );
    // A screw blocked by the left arm still holding the panel is driven once it let go.
    let (screws, blocked): (Vec<_>, Vec<_>) = (report.records.iter())
        .filter(|r| r.kind.name() == "Screw")
        .partition(|r| r.outcome == "ok");
    assert_eq!(screws.len(), 2, "{:?}", backend.outcomes);
    assert!(
        blocked.iter().all(|r| r.outcome.starts_with("blocked")),
        "{blocked:?}"
    );
    for r in &screws {
        let (m, rad) = r.pose_error.unwrap();
        assert!(m < 1e-3 && rad.to_degrees() < 1.0, "{m} m, {rad} rad");
    }
    // The tool's tip, not the pads, held the screws.
    let grasps = (backend.outcomes.iter()).filter(|o| {
        o.kind == "Grasp" && o.part.as_deref().is_some_and(|p| p.starts_with("m4_screw"))
    });
    assert!(grasps.clone().count() == 2 && grasps.clone().all(|o| o.pad_contacts.is_none()));
    assert!(report.left_out.is_empty(), "{:?}", report.left_out);
    let outcomes = backend.part_outcomes();
    for name in ["panel_motor:1", "m4_screw:1", "m4_screw:2"] {
        let o = outcomes.iter().find(|o| o.name == name).unwrap();
        assert!(o.within_tolerance && o.secured, "{name}: {o:?}");
    }
}
