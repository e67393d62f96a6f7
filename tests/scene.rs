//! `flexasm export --scene sdf|urdf`: the kitting scene for a simulator, from our o2ac fixture
//! (meshes), a thesis fixture (primitives, given kitting poses) and the WRS 2020 unit if present.

use std::collections::BTreeMap;
use std::process::Command;

use flexasm::backend::scene::{write_scene, SceneFormat};
use flexasm::backend::workcell::Workcell;
use flexasm::import;
use quick_xml::events::Event;
use quick_xml::Reader;

/// Element counts and every `uri`/`filename` of a well-formed XML document.
fn read_xml(text: &str) -> (BTreeMap<String, usize>, Vec<String>) {
    let mut r = Reader::from_str(text);
    let mut counts = BTreeMap::new();
    let mut files = Vec::new();
    let mut in_uri = false;
    loop {
        match r.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                in_uri = name == "uri";
                for a in e.attributes() {
                    let a = a.unwrap();
                    if a.key.as_ref() == b"filename" {
                        files.push(String::from_utf8_lossy(&a.value).into_owned());
                    }
                }
                *counts.entry(name).or_insert(0) += 1;
            }
            Event::Text(t) if in_uri => {
                files.push(t.unescape().unwrap().into_owned());
                in_uri = false;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    (counts, files)
}

fn scene(path: &str, format: SceneFormat) -> String {
    let loaded = import::load_document(std::path::Path::new(path)).unwrap();
    let cell = Workcell::for_assembly(&loaded.assembly);
    let poses = cell.kitting_poses(&loaded.assembly, &[]);
    write_scene(&loaded.assembly, &loaded.analysis, &cell, &poses, format).unwrap()
}

#[test]
fn sdf_and_urdf_hold_every_part_with_its_mesh_and_mass() {
    for (path, parts, meshes) in [
        ("fixtures/o2ac/peg_board", 3, 3),
        ("fixtures/thesis/bdu.json", 37, 0),
    ] {
        let (sdf, files) = read_xml(&scene(path, SceneFormat::Sdf));
        assert_eq!(
            sdf["model"],
            parts + 1,
            "{path}: a model per part and the table"
        );
        assert_eq!(sdf["frame"], 2, "{path}: the two arm bases");
        assert_eq!(sdf.get("inertial").copied().unwrap_or(0), parts, "{path}");
        assert_eq!(
            files.len(),
            2 * meshes,
            "{path}: visual and collision mesh per mesh part"
        );
        for f in &files {
            let file = f.strip_prefix("file://").expect("file URI");
            assert!(std::path::Path::new(file).is_file(), "{f} does not exist");
        }
        let (urdf, files) = read_xml(&scene(path, SceneFormat::Urdf));
        assert_eq!(
            urdf["link"],
            parts + 4,
            "{path}: world, table, two arm bases, parts"
        );
        assert_eq!(
            urdf["joint"],
            parts + 3,
            "{path}: every link but the world is fixed to it"
        );
        assert_eq!(files.len(), 2 * meshes);
    }
}

#[test]
fn parts_without_kitting_poses_are_laid_out_apart_on_the_table() {
    let loaded = import::load_document(std::path::Path::new("fixtures/o2ac/peg_board")).unwrap();
    let a = &loaded.assembly;
    let cell = Workcell::for_assembly(a);
    let poses = cell.kitting_poses(a, &[]);
    assert!(cell.off_table(a, &poses).is_empty());
    let boxes: Vec<_> = a
        .parts
        .iter()
        .zip(&poses)
        .map(|(p, pose)| {
            let mut q = p.clone();
            q.pose = *pose;
            flexasm::analyze::world_aabb(&q).unwrap()
        })
        .collect();
    for (i, b) in boxes.iter().enumerate() {
        // Resting on the table top (z = 0), the grounded part on the pedestal, none
        // overlapping another.
        let floor = if a.parts[i].grounded {
            cell.pedestal
        } else {
            0.0
        };
        assert!(
            (b.min.z - floor).abs() < 1e-9,
            "{}: {:?}",
            a.parts[i].name,
            b.min
        );
        for c in &boxes[i + 1..] {
            let apart = (0..2).any(|k| b.max[k] <= c.min[k] || c.max[k] <= b.min[k]);
            assert!(apart, "kitting boxes overlap");
        }
    }
    // The grounded part stands at the assembly location.
    assert_eq!(poses[0], cell.assembly_location * a.parts[0].pose);
}

#[test]
fn the_cli_writes_a_scene_and_refuses_graphs() {
    let bin = env!("CARGO_BIN_EXE_flexasm");
    let out = std::env::temp_dir().join(format!("flexasm-scene-{}.sdf", std::process::id()));
    let o = Command::new(bin)
        .args(["export", "fixtures/o2ac/peg_board", "--scene", "sdf", "-o"])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("<sdf version=\"1.7\">"));
    let o = Command::new(bin)
        .args(["export", "--scene", "urdf"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--scene needs the meshes"));
}

#[test]
fn wrs2020_scene_when_the_data_is_there() {
    let db = std::env::var("FLEXASM_O2AC_DIR").unwrap_or_else(|_| "../shared/data/o2ac".into());
    if !std::path::Path::new(&db).join("wrs_assembly_2020").is_dir() {
        println!("skipped: no o2ac data at {db}");
        return;
    }
    let (sdf, files) = read_xml(&scene("fixtures/o2ac/wrs2020.yaml", SceneFormat::Sdf));
    assert_eq!(sdf["model"], 35);
    assert_eq!(files.len(), 68);
}
