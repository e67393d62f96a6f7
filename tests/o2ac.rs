//! The o2ac importer's errors: every malformed mating file, metadata or sidecar is refused
//! with the file and the place named, and the store is unchanged.

use std::path::{Path, PathBuf};

use flexasm::import;
use flexasm::KnowledgeBase;

/// A copy of our own o2ac-format fixture with `frames_to_mate.csv` replaced, in a folder of
/// its own: `name` must be unique across this file's tests, which run in parallel (two tests
/// once both wrote `expr` and one read the other's peg metadata).
fn board(name: &str, mating: &str) -> PathBuf {
    let src = Path::new("fixtures/o2ac/peg_board");
    let d = std::env::temp_dir().join(format!("flexasm-o2ac-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    for sub in ["meshes", "object_metadata"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
        for e in std::fs::read_dir(src.join(sub)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, d.join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
    std::fs::copy(src.join("parts_list.yaml"), d.join("parts_list.yaml")).unwrap();
    std::fs::write(d.join("frames_to_mate.csv"), mating).unwrap();
    d
}

/// A sidecar `name` in the board copy `d`, naming it as its o2ac assembly, with `body` added.
fn sidecar(d: &Path, name: &str, body: &str) -> PathBuf {
    let f = d.join(name);
    let text = format!(
        "flexasm: o2ac-sidecar/1\no2ac_database: ..\no2ac_assembly: {}\nname: s\n{body}",
        d.file_name().unwrap().to_string_lossy()
    );
    std::fs::write(&f, text).unwrap();
    f
}

const HEADER: &str = "parent_frame, child_frame, roll, pitch, yaw, x, y, z, notes\n";

fn refused(path: &Path, expect: &[&str]) {
    let kb = KnowledgeBase::new().unwrap();
    let before = kb.len().unwrap();
    let e = import::import_path(&kb, path, false)
        .unwrap_err()
        .to_string();
    for x in expect {
        assert!(e.contains(x), "{}: `{x}` not in: {e}", path.display());
    }
    assert_eq!(kb.len().unwrap(), before, "store changed");
}

#[test]
fn malformed_mating_files_are_refused_with_line_numbers() {
    let ok = "part_01_hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n";
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "expr",
            format!("{HEADER}# c\n\npart_01_hole_top, part_02_inserted, pi/, 0, 0, 0, 0, 0, x\n"),
            vec!["frames_to_mate.csv:4 (roll)", "found the end"],
        ),
        (
            "name",
            format!("{HEADER}part_01_hole_top, part_02_inserted, tau, 0, 0, 0, 0, 0, x\n"),
            vec!["unknown name"],
        ),
        (
            "cells",
            format!("{HEADER}part_01_hole_top, part_02_inserted, 0, 0\n"),
            vec!["frames_to_mate.csv:2", "not at least 8"],
        ),
        (
            "subframe",
            format!("{HEADER}part_01_hole_bottom, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
            vec!["no subframe `hole_bottom`", "hole_top"],
        ),
        (
            "id",
            format!("{HEADER}part_09_hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
            vec!["no part with id 9"],
        ),
        (
            "frame",
            format!("{HEADER}hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
            vec!["neither `part_<id>_<subframe>`"],
        ),
        (
            "empty",
            HEADER.to_string(),
            vec!["has no matings", "sidecar"],
        ),
        (
            "forest",
            format!("{HEADER}{ok}part_03_bottom, part_03_bottom, 0, 0, 0, 0, 0, 0, x\n"),
            vec!["not connected"],
        ),
        (
            "disagree",
            format!("{HEADER}{ok}part_01_hole_top, part_02_inserted, 0, 0, 0, 0.01, 0, 0, x\n"),
            vec!["away from where its other mating puts it"],
        ),
    ];
    for (name, text, expect) in &cases {
        refused(&board(name, text), expect);
    }
}

#[test]
fn sidecar_problems_are_refused() {
    let d = board(
        "sidecar",
        &format!("{HEADER}part_01_hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
    );
    let write = |name: &str, body: &str| sidecar(&d, name, body);
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "reason.yaml",
            "relations:\n  part_02_inserted: {xyz: [0.001, 0, 0]}\n",
            &["relations.part_02_inserted.reason", "without saying why"],
        ),
        (
            "unknown.yaml",
            "parts:\n  - name: washer:1\n",
            &["parts[0].name", "no part `washer`"],
        ),
        (
            "key.yaml",
            "relations:\n  part_07_x: {type: rigid}\n",
            &["relations.part_07_x", "no mating"],
        ),
        ("field.yaml", "colour: red\n", &["unknown field `colour`"]),
        ("up.yaml", "up: [0, 0, 0]\n", &["up", "is no direction"]),
        (
            "up_expr.yaml",
            "up: [0, \"1/\", 0]\n",
            &["up[1]", "write a number or an expression"],
        ),
    ];
    for (name, body, expect) in cases {
        refused(&write(name, body), expect);
    }
    std::env::remove_var("FLEXASM_O2AC_DIR");
    let f = d.join("missing.yaml");
    std::fs::write(
        &f,
        "flexasm: o2ac-sidecar/1\no2ac_assembly: nowhere\nname: s\n",
    )
    .unwrap();
    refused(&f, &["not an o2ac assembly folder", "FLEXASM_O2AC_DIR"]);
    // A part placed by `at` and by a mating that disagree is refused.
    refused(
        &write(
            "disagree.yaml",
            "parts:\n  - name: cap:2\n    at: {frame: \"peg:1/top\", xyz: [\"-0.005\", 0, 0], rpy: [0, \"pi/2\", 0]}\nmatings:\n  - {type: mate, parent: \"peg:1/top\", child: \"cap:2/origin\", xyz: [\"-0.005\", 0, 0]}\n",
        ),
        &["matings[0]", "90.00°"],
    );
    // A well-formed sidecar adds a part placed relative to a frame.
    let f = write(
        "good.yaml",
        "parts:\n  - name: cap:2\n    at: {frame: \"peg:1/top\", xyz: [\"-0.005\", 0, 0]}\nmatings:\n  - {type: mate, parent: \"peg:1/top\", child: \"cap:2/origin\", xyz: [\"-0.005\", 0, 0]}\n",
    );
    let loaded = import::load_document(&f).unwrap();
    assert_eq!(loaded.assembly.parts.len(), 3);
    // Primitives for a component o2ac gives none, for every instance; an unknown component
    // and a mesh among them are refused.
    let peg_head = "primitives:\n  peg:\n    - {cylinder: {radius: 0.004, height: 0.005}, pose: {position: [0, 0, 0.0275]}}\n";
    let f = write("primitives.yaml", peg_head);
    let loaded = import::load_document(&f).unwrap();
    let peg = (loaded.assembly.parts.iter()).find(|p| p.name == "peg:1");
    assert!(
        matches!(peg.unwrap().primitives[..], [flexasm::model::Shape::Cylinder { radius, .. }] if radius == 0.004)
    );
    refused(
        &write(
            "primitives-unknown.yaml",
            &peg_head.replace("  peg:", "  washer:"),
        ),
        &["primitives.washer", "no part `washer` in parts_list.yaml"],
    );
    refused(
        &write(
            "primitives-mesh.yaml",
            "primitives:\n  peg:\n    - {mesh: {path: meshes/peg.stl, unit: mm}}\n",
        ),
        &["primitives[0].mesh", "a primitive cannot be a mesh"],
    );
}

/// The board with `extra` appended to the peg's metadata.
fn board_with_peg_metadata(name: &str, extra: &str) -> PathBuf {
    let d = board(
        &format!("peg-{name}"),
        &format!("{HEADER}part_01_hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
    );
    let peg = d.join("object_metadata/peg.yaml");
    let text = std::fs::read_to_string(&peg).unwrap() + extra;
    std::fs::write(&peg, text).unwrap();
    d
}

#[test]
fn collision_primitives_become_the_parts_primitives_and_reach_the_store() {
    let d = board_with_peg_metadata(
        "primitives",
        "collision_primitives:\n\
         - type: BOX \n  dimensions: [0.01, 0.01, 0.03]\n  pose: [0, 0, 0.015, 0, 0, 0]\n\
         - type: CYLINDER\n  dimensions: [0.03, 0.004]\n  pose: [0, 0, 0.015, 0, pi/2, 0]\n\
         - type: SPHERE\n  dimensions: [0.01]\n  pose: [0, 0, 0, 0, 0, 0]\n",
    );
    let loaded = import::load_document(&d).unwrap();
    let peg = (loaded.assembly.parts.iter())
        .find(|p| p.name == "peg:1")
        .unwrap();
    // The sphere is not used for grasps, so it is not kept.
    assert_eq!(peg.primitives.len(), 2, "{:?}", peg.primitives);
    match &peg.primitives[0] {
        flexasm::model::Shape::Box { size, pose } => {
            assert!((size - nalgebra::Vector3::new(0.01, 0.01, 0.03)).norm() < 1e-12);
            assert!((pose.translation.vector.z - 0.015).abs() < 1e-12);
        }
        other => panic!("not a box: {other:?}"),
    }
    match &peg.primitives[1] {
        flexasm::model::Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            // ROS order: height, radius; the axis is the pose's Z, here turned onto X.
            assert_eq!((*radius, *height), (0.004, 0.03));
            let axis = pose.rotation * nalgebra::Vector3::z();
            assert!((axis - nalgebra::Vector3::x()).norm() < 1e-9, "{axis}");
        }
        other => panic!("not a cylinder: {other:?}"),
    }
    let kb = KnowledgeBase::new().unwrap();
    import::import_path(&kb, &d, false).unwrap();
    let n = kb
        .query(&format!(
            "SELECT (COUNT(DISTINCT ?s) AS ?n) WHERE {{ GRAPH ?g {{ ?p <{}> ?s . ?s a ?t }} }}",
            flexasm::vocab::HAS_PRIMITIVE.as_str()
        ))
        .unwrap();
    let rows = flexasm::store::rows::solutions(n).unwrap();
    let count: u32 = flexasm::store::rows::number(&rows[0], "n").unwrap();
    assert_eq!(count, 2);
}

#[test]
fn malformed_collision_primitives_are_refused() {
    let cases = [
        (
            "kind",
            "collision_primitives:\n- {type: PYRAMID, dimensions: [0.01], pose: [0, 0, 0, 0, 0, 0]}\n",
            vec!["peg.yaml: collision_primitives[0].type", "unknown primitive type `PYRAMID`"],
        ),
        (
            "dims",
            "collision_primitives:\n- {type: BOX, dimensions: [0.01, 0.02], pose: [0, 0, 0, 0, 0, 0]}\n",
            vec!["collision_primitives[0].dimensions", "3 positive dimensions"],
        ),
        (
            "expr",
            "collision_primitives:\n- {type: BOX, dimensions: [0.01, \"0.02*\", 0.01], pose: [0, 0, 0, 0, 0, 0]}\n",
            vec!["collision_primitives[0].dimensions[1]", "write a number or an expression"],
        ),
        (
            "pose",
            "collision_primitives:\n- {type: CYLINDER, dimensions: [0.01, 0.002], pose: [0, 0, 0]}\n",
            vec!["collision_primitives[0].pose", "write `pose: [x, y, z, roll, pitch, yaw]`"],
        ),
    ];
    for (name, extra, expect) in cases {
        refused(&board_with_peg_metadata(name, extra), &expect);
    }
}

#[test]
fn a_sidecar_up_turns_the_assembly_so_that_direction_points_up() {
    let d = board(
        "up",
        &format!("{HEADER}part_01_hole_top, part_02_inserted, 0, 0, 0, 0, 0, 0, x\n"),
    );
    let pose_of = |file: &Path, name: &str| {
        let loaded = import::load_document(file).unwrap();
        let p = loaded.assembly.parts.iter().find(|p| p.name == name);
        p.unwrap().pose
    };
    let plain = sidecar(&d, "plain.yaml", "");
    let turned = sidecar(&d, "turned.yaml", "up: [0, 1, 0]\n");
    let y_up = pose_of(&turned, "plate:1").rotation * nalgebra::Vector3::y();
    assert!((y_up - nalgebra::Vector3::z()).norm() < 1e-12, "{y_up}");
    // The parts keep their places relative to each other.
    let relative = |f: &Path| pose_of(f, "plate:1").inverse() * pose_of(f, "peg:1");
    let (a, b) = (relative(&plain), relative(&turned));
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
}
