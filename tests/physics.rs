//! The physics layer (rapier3d) under the future dual-arm backend: parts with their mass
//! properties rest on the table at their kitting poses, an assembled peg stays in its hole, and
//! a part attached with a fixed joint follows its parent and falls when detached. Short runs
//! (a simulated second or two) on our own o2ac-format fixture.

use std::path::Path;

use flexasm::backend::physics::CellWorld;
use flexasm::backend::workcell::Workcell;
use flexasm::import::{self, LoadedDocument};
use nalgebra::Isometry3;

fn board() -> LoadedDocument {
    import::load_document(Path::new("fixtures/o2ac/peg_board")).unwrap()
}

/// The peg board kitted on the default cell with its cap 5 cm above the table instead, and
/// which parts are fixed (the grounded plate).
fn cap_in_the_air() -> (LoadedDocument, Workcell, Vec<Isometry3<f64>>, Vec<bool>) {
    let l = board();
    let cell = Workcell::default();
    let mut start = cell.kitting_poses(&l.assembly, &[]);
    start[2] = Isometry3::translation(0.3, -0.3, 0.05);
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    (l, cell, start, fixed)
}

/// A fixture document and the default cell for it.
fn fixture(path: &str) -> (LoadedDocument, Workcell) {
    let l = import::load_document(Path::new(path)).unwrap();
    let cell = Workcell::for_assembly(&l.assembly);
    (l, cell)
}

/// The index of the part named `name`.
fn part(asm: &flexasm::model::Assembly, name: &str) -> usize {
    asm.parts.iter().position(|p| p.name == name).unwrap()
}

/// Largest translation (m) and rotation (rad) between two poses of each part.
fn drift(a: &[Isometry3<f64>], b: &[Isometry3<f64>]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(t, r), (p, q)| {
        let d = p.inverse() * q;
        (
            t.max(d.translation.vector.norm()),
            r.max(d.rotation.angle()),
        )
    })
}

fn poses(w: &CellWorld, n: usize) -> Vec<Isometry3<f64>> {
    (0..n).map(|k| w.pose(k).unwrap()).collect()
}

#[test]
fn the_kitting_scene_rests_on_the_table() {
    let l = board();
    let cell = Workcell::default();
    let start = cell.kitting_poses(&l.assembly, &[]);
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    w.run(1.5);
    let (t, r) = drift(&start, &poses(&w, start.len()));
    assert!(
        t < 1e-3 && r < 1f64.to_radians(),
        "parts moved {t} m, {r} rad at rest"
    );
    assert!((w.time() - 1.5).abs() < 1e-9);
}

#[test]
fn an_assembled_peg_stays_in_its_hole_and_the_cap_on_it() {
    let l = board();
    let cell = Workcell::default();
    let start: Vec<Isometry3<f64>> = l
        .assembly
        .parts
        .iter()
        .map(|p| cell.final_pose(p))
        .collect();
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    // The peg fits its hole with clearance, the cap sits on the peg: nothing is filtered …
    // unless the plate's convex decomposition fills its hole, which the filter then covers.
    let filtered = w.filtered_pairs();
    assert!(
        !filtered.contains(&(1, 2)),
        "the cap rests on the peg: {filtered:?}"
    );
    w.run(1.5);
    let end = poses(&w, start.len());
    for (k, p) in l.assembly.parts.iter().enumerate() {
        let (t, r) = drift(&start[k..k + 1], &end[k..k + 1]);
        assert!(
            t < 1e-3 && r < 1f64.to_radians(),
            "{} moved {t} m, {r} rad",
            p.name
        );
    }
}

#[test]
fn a_cap_dropped_tilted_on_its_peg_rocks_flat() {
    // The cap (20 mm square) let go 1 mm above the 10 mm peg's top and 3–10° off level, as a
    // hand opening can leave it: it lands on an edge and rocks flat. As polyhedra (the contact
    // search found a 15 mm penetration across the peg's side on an edge landing) it ended up
    // to 3.5° off level, perched on an edge.
    let l = board();
    let cell = Workcell::default();
    let mut start: Vec<Isometry3<f64>> = l
        .assembly
        .parts
        .iter()
        .map(|p| cell.final_pose(p))
        .collect();
    let on_peg = start[2];
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let diagonal = nalgebra::Vector3::new(1.0, 1.0, 0.0);
    for axis in [nalgebra::Vector3::x(), nalgebra::Vector3::y(), diagonal] {
        for degrees in [3.0f64, 6.0, 10.0] {
            let axis = nalgebra::Unit::new_normalize(axis);
            let tilt = nalgebra::UnitQuaternion::from_axis_angle(&axis, degrees.to_radians());
            start[2] = Isometry3::translation(0.0, 0.0, 1e-3) * on_peg * tilt;
            let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
            w.run(1.0);
            let (t, r) = drift(&[on_peg], &[w.pose(2).unwrap()]);
            assert!(
                t < 1e-3 && r < 0.3f64.to_radians(),
                "{degrees}° about {axis:?}: the cap ended {t} m, {} ° off its place",
                r.to_degrees()
            );
        }
    }
}

#[test]
fn a_stack_of_free_discs_ranked_on_each_other_does_not_sink_into_itself() {
    // The outer clutch: a 1 kg inner assembly on an 80 g facing on the fixed base plate, two
    // ring plates and the pressure ring on top, all free. Unranked, the soft contacts let the
    // stack sink 1.02 mm into itself (the inner assembly 0.58 mm into the facing); each part
    // ranked under the one it rests on, it sinks less than 0.1 mm.
    let (l, cell) = fixture("fixtures/thesis/clutch_outer.json");
    let asm = &l.assembly;
    let idx = |n: &str| part(asm, n);
    let stack = [
        "Base Plate:1",
        "Friction Facing:1",
        "Inner assembly:1",
        "Ring Plate:1",
        "Ring Plate:2",
        "Pressure Ring:1",
    ]
    .map(idx);
    let mut start = cell.kitting_poses(asm, &[]);
    for &k in &stack {
        start[k] = cell.final_pose(&asm.parts[k]);
    }
    let fixed: Vec<bool> = asm.parts.iter().map(|p| p.grounded).collect();
    let top = stack[5];
    let mut sunk = Vec::new();
    for ranked in [false, true] {
        let mut w = CellWorld::new(asm, &l.analysis, &cell, &start, &fixed);
        if ranked {
            for pair in stack.windows(2) {
                w.rest_on(pair[1], pair[0]);
            }
        }
        w.run(1.0);
        sunk.push(start[top].translation.z - w.pose(top).unwrap().translation.z);
    }
    assert!(sunk[0] > 5e-4, "unranked, the stack sinks: {sunk:?}");
    assert!(sunk[1] < 1e-4, "ranked, the top sank {} m", sunk[1]);
}

#[test]
fn an_attached_part_follows_and_a_detached_one_falls() {
    // The cap held 5 cm above the table by a fixed joint to the (fixed) plate, then let go.
    let (l, cell, start, fixed) = cap_in_the_air();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    let joint = w.attach(0, 2).expect("both parts have bodies");
    w.run(0.5);
    let held = w.pose(2).unwrap();
    assert!(
        (held.translation.vector - start[2].translation.vector).norm() < 5e-4,
        "{held:?}"
    );
    w.detach(joint);
    w.run(1.0);
    let fallen = w.pose(2).unwrap();
    // On the table: its lowest point (the cap's box starts at z = 0 in its frame) near z = 0.
    assert!(fallen.translation.z.abs() < 2e-3, "{fallen:?}");
}

#[test]
fn the_wrs2020_kitting_scene_rests_on_the_table() {
    let db = std::env::var("FLEXASM_O2AC_DIR").unwrap_or_else(|_| "../shared/data/o2ac".into());
    if !Path::new(&db).join("wrs_assembly_2020").is_dir() {
        println!("skipped: no o2ac data at {db}");
        return;
    }
    let l = import::load_document(Path::new("fixtures/o2ac/wrs2020.yaml")).unwrap();
    let cell = Workcell::default();
    let start = cell.kitting_poses(&l.assembly, &[]);
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    w.run(1.0);
    let end = poses(&w, start.len());
    // Laid out unrotated, the parts settle onto a stable face: nothing may fall off the table
    // or fly away (the Gazebo failure); a part tipping onto its side is a finding, so only
    // runaways are asserted here.
    for (k, p) in l.assembly.parts.iter().enumerate() {
        let moved = (end[k].translation.vector - start[k].translation.vector).norm();
        assert!(moved < 0.05, "{} moved {moved} m", p.name);
        assert!(
            end[k].translation.z > -0.01,
            "{} fell through the table",
            p.name
        );
    }
}

#[test]
fn a_ur5_holds_under_gravity_and_follows_its_motors() {
    use flexasm::kinematics::{pose_error, Ur};
    let l = board();
    let cell = Workcell::default();
    let start = cell.kitting_poses(&l.assembly, &[]);
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    let (name, base) = cell.arm_bases[0].clone();
    let h = std::f64::consts::FRAC_PI_2;
    let home = [0.0, -h, h, -h, -h, 0.0];
    let arm = w.add_arm(&name, base, home);
    w.run(1.0);
    let (t, r) = pose_error(&w.flange(arm).unwrap(), &(base * Ur::UR5.forward(&home)));
    assert!(t < 1e-3 && r < 1f64.to_radians(), "sagged {t} m, {r} rad");
    // A move of every joint by its motor, not by teleporting.
    let target = [0.4, -1.2, 1.3, -1.9, -1.4, 0.5];
    w.drive_arm(arm, &target);
    w.run(0.05);
    let (moving, _) = pose_error(&w.flange(arm).unwrap(), &(base * Ur::UR5.forward(&target)));
    assert!(
        moving > 0.01,
        "the flange jumped to the target ({moving} m away after 50 ms)"
    );
    w.run(3.0);
    let (t, r) = pose_error(&w.flange(arm).unwrap(), &(base * Ur::UR5.forward(&target)));
    assert!(
        t < 1e-3 && r < 1f64.to_radians(),
        "tracking error {t} m, {r} rad"
    );
    // The joints read back (what the collision monitor checks) are where the flange is.
    let q = w.joints(arm).unwrap();
    let (t, r) = pose_error(&w.flange(arm).unwrap(), &(base * Ur::UR5.forward(&q)));
    assert!(
        t < 1e-4 && r < 0.01f64.to_radians(),
        "{q:?}: {t} m, {r} rad"
    );
    assert!((0..6).all(|i| (q[i] - target[i]).abs() < 0.01), "{q:?}");
}

#[test]
fn a_seated_part_leaves_only_the_way_out() {
    // The cap seated 5 cm above the table on the (fixed) plate, free only to leave upwards: it
    // stays; seated to leave downwards, it falls to the table.
    let (l, cell, start, fixed) = cap_in_the_air();
    for (out, stays) in [
        (nalgebra::Vector3::z(), true),
        (-nalgebra::Vector3::z(), false),
    ] {
        let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
        let relative = w.pose(0).unwrap().inverse() * start[2];
        let out = nalgebra::Unit::new_normalize(w.pose(0).unwrap().rotation.inverse() * out);
        let load = w.mass(2).unwrap();
        w.seat(0, 2, &relative, &out, load)
            .expect("both parts have bodies");
        w.run(1.0);
        let z = w.pose(2).unwrap().translation.z;
        if stays {
            assert!(
                (z - 0.05).abs() < 1e-3,
                "seated to leave upwards, it went to z = {z}"
            );
        } else {
            assert!(z < 0.01, "seated to leave downwards, it stayed at z = {z}");
        }
    }
}

#[test]
fn a_pulley_pressed_on_a_shaft_held_by_a_joint_does_not_sag() {
    // The BDU's idler shaft fixed to the base by a joint, its pulley (with the flange and the
    // set screws delivered in it) pressed on it: under gravity alone the pulley stays on the
    // shaft's axis. With the shaft at the 20 g least mass instead of its 46 g of steel, the
    // solver's slack let the pulley hang 1.2° off it.
    let (l, cell) = fixture("fixtures/thesis/bdu.json");
    let asm = &l.assembly;
    let idx = |n: &str| part(asm, n);
    let shaft = idx("SSFHRT10-75-M4-FC55-G20_s:1");
    let pulley = idx("MBRAC60-2-10_p1:1");
    let delivered = [idx("MBRAC60-2-10_p2:1"), idx("M4x10p3:1"), idx("M4x10p3:2")];
    let mut start = cell.kitting_poses(asm, &[]);
    let lift = Isometry3::translation(0.0, 0.0, 0.3);
    for k in [shaft, pulley].into_iter().chain(delivered) {
        start[k] = lift * cell.final_pose(&asm.parts[k]);
    }
    let fixed: Vec<bool> = asm.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(asm, &l.analysis, &cell, &start, &fixed);
    for c in delivered {
        w.attach(pulley, c).expect("bodies");
    }
    w.attach(idx("01-BASE:1"), shaft).expect("bodies");
    let on_shaft = start[shaft].inverse() * start[pulley];
    w.attach_at(shaft, pulley, &on_shaft).expect("bodies");
    w.run(1.0);
    let now = w.pose(shaft).unwrap().inverse() * w.pose(pulley).unwrap();
    let off = (on_shaft.inverse() * now).rotation.angle().to_degrees();
    assert!(off < 0.5, "the pulley hangs {off:.2}° off its shaft");
}

/// Stands part `name` of `path` on its end, its centre `centre_z` above the table at (0.4,
/// −0.3), lets it settle there (within 0.5 mm) for 0.5 s and returns how far (m, rad) it then
/// moves in 5 s with nothing touching it.
fn stood_on_end(path: &str, name: &str, centre_z: f64) -> (f64, f64) {
    let (l, cell) = fixture(path);
    let k = part(&l.assembly, name);
    let mut start = cell.kitting_poses(&l.assembly, &[]);
    let com = l.assembly.parts[k].center_of_mass.coords;
    start[k] = Isometry3::translation(0.4, -0.3, centre_z) * nalgebra::Translation3::from(-com);
    let fixed: Vec<bool> = l.assembly.parts.iter().map(|p| p.grounded).collect();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    w.run(0.5);
    let settled = w.pose(k).unwrap();
    w.run(5.0);
    let d = settled.inverse() * w.pose(k).unwrap();
    let standing = Isometry3::translation(0.4, -0.3, centre_z);
    let from_start = standing.inverse() * settled * nalgebra::Translation3::from(com);
    assert!(
        from_start.translation.vector.norm() < 0.5e-3,
        "{from_start}"
    );
    (d.translation.vector.norm(), d.rotation.angle())
}

#[test]
fn a_hub_stood_up_on_the_table_stays_where_it_stands() {
    // The outer clutch's splined hub (r 12, h 50 mm) stood on its end, as a regrasp leaves it.
    // As a bare 24-sided prism it walked 4.3 mm in 5 s.
    let (moved, turned) = stood_on_end("fixtures/thesis/clutch_outer.json", "Splined Hub:1", 0.025);
    assert!(moved < 0.5e-3, "{moved} m");
    assert!(turned < 0.1f64.to_radians(), "{turned} rad");
}

#[test]
fn a_slender_shaft_stood_on_its_end_stays_standing() {
    // The BDU's shaft BGPSL6 (r 3, h 35 mm), stood on its end in its tray: as a bare 24-sided
    // prism it rocked on its end face and lay on the table within 3 s.
    let (moved, turned) = stood_on_end("fixtures/thesis/bdu.json", "BGPSL6-9-L30-F7:1", 0.0175);
    assert!(moved < 0.5e-3, "{moved} m");
    assert!(turned < 0.2f64.to_radians(), "{turned} rad");
}

#[test]
fn a_hand_taking_a_second_part_lets_go_of_the_first() {
    use flexasm::backend::physics::GripperSpec;
    let (l, cell, start, fixed) = cap_in_the_air();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    let (name, base) = cell.arm_bases[0].clone();
    let h = std::f64::consts::FRAC_PI_2;
    let arm = w.add_arm(&name, base, [0.0, -h, h, -h, -h, 0.0]);
    w.add_gripper(arm, GripperSpec::default());
    // The cap, 5 cm above the table, held where it is; then the peg on the table taken instead.
    assert!(w.hold(arm, 2));
    w.run(0.3);
    assert!(w.pose(2).unwrap().translation.z > 0.045, "held up");
    assert!(w.hold(arm, 1));
    assert_eq!(w.held(arm), Some(1));
    w.run(1.0);
    // No joint left behind carries the cap: it fell onto the table.
    let cap = w.pose(2).unwrap();
    assert!(cap.translation.z.abs() < 2e-3, "{cap:?}");
}

#[test]
fn the_screw_tool_goes_into_the_hand_and_holds_a_part_on_its_tip_exactly() {
    use flexasm::backend::physics::{GripperSpec, ToolSpec};
    let (l, cell, start, fixed) = cap_in_the_air();
    let mut w = CellWorld::new(&l.assembly, &l.analysis, &cell, &start, &fixed);
    let (name, base) = cell.arm_bases[0].clone();
    let h = std::f64::consts::FRAC_PI_2;
    let arm = w.add_arm(&name, base, [0.0, -h, h, -h, -h, 0.0]);
    let spec = GripperSpec::default();
    w.add_gripper(arm, spec);
    let tool = ToolSpec::default();
    let top = Isometry3::translation(-0.3, 0.35, tool.holder[1]);
    w.add_tool(arm, tool, &top);
    // It stands right over the block, its tip just clear of it (flush, the hand taking it
    // touched the block).
    let over = top.inverse() * w.tool_parked_pose(arm).unwrap();
    assert!(!w.tool_mounted(arm));
    assert!(over.translation.vector.xy().norm() < 1e-12 && over.rotation.angle() < 1e-12);
    assert!(
        over.translation.z > 0.0 && over.translation.z <= 0.002,
        "{over}"
    );
    assert!(w.mount_tool(arm) && w.tool_mounted(arm) && !w.mount_tool(arm));
    // Held, the pads stay closed on the handle whatever opening is asked for.
    w.set_opening(arm, spec.stroke);
    w.run(0.5);
    let opening = w.opening(arm).unwrap();
    assert!((opening - tool.grip_width()).abs() < 2e-3, "{opening}");
    // The cap, held on the tip where it is, does not move in the hand (an impulse joint let a
    // 3 g screw sag millimetres on this lever).
    let in_hand = w.flange(arm).unwrap().inverse() * w.pose(2).unwrap();
    assert!(w.hold(arm, 2));
    assert!(matches!(
        w.grip(arm),
        Some(flexasm::backend::physics::Grip::Tip(_))
    ));
    w.run(1.0);
    let now = w.flange(arm).unwrap().inverse() * w.pose(2).unwrap();
    let moved = (in_hand.inverse() * now).translation.vector.norm();
    assert!(moved < 1e-4, "moved {moved} m in the hand");
    assert_eq!(w.let_go(arm), Some(2));
    assert!(w.park_tool(arm) && !w.tool_mounted(arm) && !w.park_tool(arm));
}
