//! Bad input: every case gets an error naming the file, the JSON path and a fix, and the store
//! is left exactly as it was.

use std::path::{Path, PathBuf};

use flexasm::import::import_path;
use flexasm::KnowledgeBase;
use oxigraph::model::Quad;
use serde_json::{json, Value};

/// A small valid assembly: a grounded base, a plate mated on it, a screw through both.
fn valid() -> Value {
    json!({
        "flexasm": "assembly/1",
        "name": "probe",
        "length_unit": "mm",
        "parts": [
            {"name": "Base:1", "grounded": true, "pose": {"position": [0, 0, 5]},
             "shape": {"box": {"size": [100, 100, 10]}}},
            {"name": "Plate:1", "pose": {"position": [0, 0, 12.5]},
             "shape": {"box": {"size": [50, 50, 5]}}},
            {"name": "Screw:1", "pose": {"position": [0, 0, 15], "orientation": [1, 0, 0, 0]},
             "shape": {"cylinder": {"radius": 2, "height": 10}, "pose": {"position": [0, 0, 5]}}}
        ],
        "relations": [
            {"name": "Mate:1", "type": "mate", "child": "Plate:1", "parent": "Base:1",
             "child_surface": {"point": [0, 0, -2.5], "normal": [0, 0, -1]},
             "parent_surface": {"point": [0, 0, 5], "normal": [0, 0, 1]}},
            {"name": "Rigid:1", "type": "rigid", "child": "Screw:1", "parent": "Base:1",
             "child_surface": {"point": [0, 0, 0], "normal": [0, 0, 1]},
             "parent_surface": {"point": [0, 0, 5], "normal": [0, 0, 1]}}
        ],
        "snapshots": [
            {"name": "1", "parts": ["Base:1", "Plate:1"], "relations": ["Mate:1"]},
            {"name": "2", "extends": "1", "add_parts": ["Screw:1"], "add_relations": ["Rigid:1"]}
        ]
    })
}

fn all_quads(kb: &KnowledgeBase) -> Vec<Quad> {
    let mut q: Vec<Quad> = kb.store().iter().map(|q| q.unwrap()).collect();
    q.sort_by_key(|q| q.to_string());
    q
}

fn tmp_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexasm-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A store that already holds one assembly, so "unchanged" is not trivially "empty".
fn populated() -> KnowledgeBase {
    let kb = KnowledgeBase::new().unwrap();
    let mut other = valid();
    other["name"] = json!("already-there");
    // Tests run in parallel: each needs its own file, or one reads while another rewrites it.
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let p = tmp_dir().join(format!("already-there-{n}.json"));
    std::fs::write(&p, other.to_string()).unwrap();
    import_path(&kb, &p, false).expect("the base document is valid");
    kb
}

/// Imports `text` as `file_name`; asserts failure, the store unchanged, and every `needle` in
/// the message.
fn rejects(file_name: &str, text: &str, needles: &[&str]) {
    let kb = populated();
    let before = all_quads(&kb);
    let path = tmp_dir().join(file_name);
    std::fs::write(&path, text).unwrap();
    let err = import_path(&kb, &path, false).expect_err(&format!("{file_name} must be rejected"));
    let msg = err.to_string();
    assert!(
        msg.contains(file_name),
        "error does not name the file: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "error for {file_name} lacks `{n}`: {msg}");
    }
    assert_eq!(
        all_quads(&kb),
        before,
        "store changed after a failed import of {file_name}"
    );
}

/// Applies `edit` to the valid document and expects rejection.
fn case(name: &str, edit: impl FnOnce(&mut Value), needles: &[&str]) {
    let mut doc = valid();
    edit(&mut doc);
    rejects(&format!("{name}.json"), &doc.to_string(), needles);
}

#[test]
fn the_base_document_is_valid() {
    let kb = populated();
    assert_eq!(kb.assemblies().unwrap().len(), 1);
}

#[test]
fn syntax_errors() {
    rejects(
        "truncated.json",
        r#"{"flexasm": "assembly/1", "parts": ["#,
        &["line 1", "syntax"],
    );
    rejects(
        "yaml-syntax.yaml",
        "flexasm: assembly/1\nparts: [\n  - {",
        &["line"],
    );
    rejects("not-an-object.json", "[1, 2, 3]", &["invalid type"]);
}

#[test]
fn structural_errors_name_the_json_path() {
    case(
        "unknown-key",
        |d| d["partz"] = json!([]),
        &["unknown field `partz`", "remove or correct"],
    );
    case(
        "missing-parts",
        |d| {
            d.as_object_mut().unwrap().remove("parts");
        },
        &["missing field `parts`", "add the key"],
    );
    case(
        "quaternion-arity",
        |d| d["parts"][0]["pose"]["orientation"] = json!([0, 0, 1]),
        &["parts[0].pose.orientation"],
    );
    case(
        "number-as-string",
        |d| d["parts"][1]["mass"] = json!("heavy"),
        &["parts[1].mass"],
    );
    case(
        "unknown-unit",
        |d| d["length_unit"] = json!("inch"),
        &["length_unit", "unknown variant"],
    );
    case(
        "unknown-part-key",
        |d| d["parts"][2]["colour"] = json!("red"),
        &["parts[2]", "colour"],
    );
}

#[test]
fn top_level_rules() {
    case(
        "format-tag",
        |d| d["flexasm"] = json!("assembly/2"),
        &["flexasm", "assembly/1"],
    );
    case(
        "iri-unsafe-name",
        |d| d["name"] = json!("my assembly"),
        &["name", "IRI"],
    );
    case(
        "no-parts",
        |d| {
            d["parts"] = json!([]);
            d["relations"] = json!([]);
            d["snapshots"] = json!([]);
        },
        &["parts", "at least one"],
    );
    case(
        "negative-tolerance",
        |d| d["contact_tolerance"] = json!(-1),
        &["contact_tolerance", "≥ 0"],
    );
    case(
        "zero-density",
        |d| d["density"] = json!(0),
        &["density", "positive"],
    );
}

#[test]
fn part_rules() {
    case(
        "part-name-no-index",
        |d| d["parts"][1]["name"] = json!("Plate"),
        &["parts[1].name", "component:index"],
    );
    case(
        "part-index-zero",
        |d| d["parts"][1]["name"] = json!("Plate:0"),
        &["parts[1].name"],
    );
    case(
        "duplicate-part",
        |d| d["parts"][2]["name"] = json!("Plate:1"),
        &["parts[2].name", "duplicate part name `Plate:1`", "parts[1]"],
    );
    case(
        "non-unit-quaternion",
        |d| d["parts"][1]["pose"]["orientation"] = json!([0, 0, 0.5, 0.5]),
        &[
            "parts[1].pose.orientation",
            "norm 0.707107",
            "unit quaternion",
        ],
    );
    case(
        "orientation-and-rpy",
        |d| d["parts"][2]["pose"]["rpy"] = json!([0, 0, 1]),
        &["parts[2].pose", "both"],
    );
    case(
        "huge-position",
        |d| d["parts"][1]["pose"]["position"] = json!([0, 1e308, 0]),
        &["parts[1].pose.position", "length_unit"],
    );
    rejects(
        "overflow.json",
        &valid().to_string().replace("12.5", "1e400"),
        &["parts[1].pose.position", "number out of range"],
    );
    case(
        "negative-mass",
        |d| d["parts"][1]["mass"] = json!(-2),
        &["parts[1].mass", "positive"],
    );
    case(
        "impossible-inertia",
        |d| d["parts"][1]["inertia"] = json!({"ixx": 1, "iyy": 1, "izz": 5}),
        &["parts[1].inertia", "not physically possible"],
    );
    case(
        "negative-box",
        |d| d["parts"][1]["shape"] = json!({"box": {"size": [1, -1, 1]}}),
        &["parts[1].shape.box.size", "positive"],
    );
    case(
        "zero-radius",
        |d| d["parts"][2]["shape"]["cylinder"]["radius"] = json!(0),
        &["parts[2].shape.cylinder.radius"],
    );
    case(
        "two-shapes",
        |d| d["parts"][1]["shape"]["cylinder"] = json!({"radius": 1, "height": 1}),
        &["parts[1].shape", "exactly one"],
    );
    case(
        "mesh-file-missing",
        |d| d["parts"][1]["shape"] = json!({"mesh": {"path": "plate.stl"}}),
        &[
            "parts[1].shape.mesh.path",
            "cannot read mesh file",
            "plate.stl",
        ],
    );
    case(
        "inverted-bbox",
        |d| d["parts"][1]["bounding_box"] = json!({"min": [1, 0, 0], "max": [0, 1, 1]}),
        &["parts[1].bounding_box", "min"],
    );
}

#[test]
fn relation_rules() {
    case(
        "unknown-type",
        |d| d["relations"][0]["type"] = json!("glue"),
        &["relations[0].type", "glue", "rigid"],
    );
    case(
        "unknown-suffix",
        |d| d["relations"][0]["name"] = json!("Mate:1_PRESET"),
        &["relations[0].name", "_PRESET", "_PRESAT"],
    );
    case(
        "group-without-number",
        |d| d["relations"][0]["name"] = json!("Mate:1_G"),
        &["relations[0].name", "_G"],
    );
    case(
        "group-zero",
        |d| d["relations"][0]["name"] = json!("Mate:1_G0"),
        &["relations[0].name", "n ≥ 1"],
    );
    case(
        "repeated-suffix",
        |d| d["relations"][1]["name"] = json!("Rigid:1_NS_NS"),
        &["relations[1].name", "repeats"],
    );
    case(
        "ns-on-constraint",
        |d| d["relations"][0]["name"] = json!("Mate:1_NS"),
        &["relations[0].name", "only rigid joints"],
    );
    case(
        "unknown-child",
        |d| d["relations"][0]["child"] = json!("Plate:9"),
        &["relations[0].child", "Plate:9"],
    );
    case(
        "unknown-parent",
        |d| d["relations"][1]["parent"] = json!("Floor:1"),
        &["relations[1].parent", "Floor:1"],
    );
    case(
        "self-relation",
        |d| d["relations"][0]["parent"] = json!("Plate:1"),
        &["relations[0]", "itself"],
    );
    case(
        "duplicate-relation",
        |d| d["relations"][1]["name"] = json!("Mate:1"),
        &["relations[1].name", "duplicate relation"],
    );
    case(
        "zero-normal",
        |d| d["relations"][0]["parent_surface"]["normal"] = json!([0, 0, 0]),
        &["relations[0].parent_surface.normal", "zero"],
    );
    case(
        "negative-distance",
        |d| d["relations"][0]["distance"] = json!(-3),
        &["relations[0].distance"],
    );
    case(
        "inside-without-group",
        |d| d["relations"][0]["inside"] = json!(true),
        &["relations[0].inside", "_G<n>"],
    );
}

#[test]
fn snapshot_rules() {
    case(
        "no-grounded",
        |d| d["parts"][0]["grounded"] = json!(false),
        &["snapshots[0]", "no grounded part"],
    );
    case(
        "two-grounded",
        |d| d["parts"][1]["grounded"] = json!(true),
        &["snapshots[0]", "2 grounded parts", "block-world"],
    );
    case(
        "unknown-snapshot-part",
        |d| d["snapshots"][0]["parts"][1] = json!("Lid:1"),
        &["snapshots[0].parts[1]", "Lid:1"],
    );
    case(
        "unknown-base",
        |d| d["snapshots"][1]["extends"] = json!("0"),
        &["snapshots[1].extends", "earlier snapshot"],
    );
    case(
        "extends-and-lists",
        |d| d["snapshots"][1]["parts"] = json!(["Base:1"]),
        &["snapshots[1]", "either list everything"],
    );
    case(
        "changes-without-extends",
        |d| d["snapshots"][0]["add_parts"] = json!(["Screw:1"]),
        &["snapshots[0]", "without `extends`"],
    );
    case(
        "add-present",
        |d| d["snapshots"][1]["add_parts"] = json!(["Screw:1", "Plate:1"]),
        &["snapshots[1].add_parts", "already has"],
    );
    case(
        "remove-absent",
        |d| d["snapshots"][1]["remove_relations"] = json!(["Rigid:1"]),
        &["snapshots[1].remove_relations", "lacks"],
    );
    case(
        "duplicate-snapshot",
        |d| d["snapshots"][1]["name"] = json!("1"),
        &["snapshots[1].name", "duplicate snapshot"],
    );
    case(
        "relation-part-missing",
        |d| d["snapshots"][0]["relations"] = json!(["Mate:1", "Rigid:1"]),
        &["snapshots[0]", "Screw:1", "not in snapshot"],
    );
    case(
        "listed-twice",
        |d| d["snapshots"][0]["parts"] = json!(["Base:1", "Plate:1", "Base:1"]),
        &["snapshots[0].parts[2]", "twice"],
    );
}

#[test]
fn yaml_non_finite_numbers_are_rejected() {
    let mut doc = valid();
    doc["parts"][1]["mass"] = json!(1.0);
    let yaml = serde_yaml_ng::to_string(&doc)
        .unwrap()
        .replace("mass: 1.0", "mass: .nan");
    assert!(yaml.contains(".nan"));
    rejects("nan-mass.yaml", &yaml, &["parts[1].mass"]);
}

#[test]
fn file_level_errors() {
    let kb = populated();
    let before = all_quads(&kb);
    let missing = Path::new("/nonexistent/flexasm/missing.json");
    let e = import_path(&kb, missing, false).unwrap_err().to_string();
    assert!(e.contains("missing.json"), "{e}");
    let txt = tmp_dir().join("assembly.txt");
    std::fs::write(&txt, "hello").unwrap();
    let e = import_path(&kb, &txt, false).unwrap_err().to_string();
    assert!(e.contains("assembly.txt") && e.contains(".json"), "{e}");
    assert_eq!(all_quads(&kb), before);
}

#[test]
fn importing_the_same_assembly_twice_is_refused_unless_replacing() {
    let kb = populated();
    let before = all_quads(&kb);
    let mut again = valid();
    again["name"] = json!("already-there");
    again["parts"][1]["pose"]["position"] = json!([0, 0, 99]);
    let p = tmp_dir().join("again.json");
    std::fs::write(&p, again.to_string()).unwrap();
    let e = import_path(&kb, &p, false).unwrap_err().to_string();
    assert!(
        e.contains("already in the store") && e.contains("--replace"),
        "{e}"
    );
    assert_eq!(all_quads(&kb), before);
    import_path(&kb, &p, true).unwrap();
    assert_ne!(all_quads(&kb), before, "replace must rewrite the graph");
    assert_eq!(
        kb.assemblies().unwrap().len(),
        1,
        "replace must not duplicate the assembly"
    );
}

#[test]
fn bad_owl_is_rejected_before_writing() {
    let good = {
        let kb = KnowledgeBase::new().unwrap();
        let p = tmp_dir().join("for-owl.json");
        std::fs::write(&p, valid().to_string()).unwrap();
        let s = import_path(&kb, &p, false).unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        String::from_utf8(
            flexasm::export::export(&kb, &g, flexasm::export::ExportFormat::Turtle, false).unwrap(),
        )
        .unwrap()
    };
    let ill_typed = good.replacen("\"0.05\"^^xsd:double", "\"abc\"^^xsd:double", 1);
    assert_ne!(ill_typed, good);
    rejects("ill-typed.ttl", &ill_typed, &["abc", "not a valid"]);
    let undeclared = good.replacen("fa:sizeX", "fa:sizeW", 1);
    rejects(
        "undeclared.ttl",
        &undeclared,
        &["sizeW", "does not declare"],
    );
    let two_kinds = good.replacen(
        "a fa:MateConstraint , owl:NamedIndividual",
        "a fa:MateConstraint , fa:RigidJoint , owl:NamedIndividual",
        1,
    );
    assert_ne!(two_kinds, good);
    rejects("disjoint.ttl", &two_kinds, &["disjoint classes"]);
    rejects(
        "broken.ttl",
        "@prefix fa: <x> .\n fa:a fa:b",
        &["broken.ttl"],
    );
    rejects("no-ontology.ttl", "<https://flexasm.org/kb/x/assembly> a <https://flexasm.org/ontology/assembly_base#Assembly> .", &["no owl:Ontology"]);
}
