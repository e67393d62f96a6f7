//! Real geometry: mesh files (binary STL with a `solid` header, ASCII STL, OBJ, bad meshes),
//! mass properties against analytic values, insertion feasibility of a peg in a hole, and the
//! o2ac importer on our own o2ac-format fixture and (when present) the WRS 2020 unit.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use flexasm::analyze::{load_mesh, mass_properties, Mesh};
use flexasm::check::{check_plan, Verdict};
use flexasm::import;
use flexasm::model::Shape;
use flexasm::KnowledgeBase;
use nalgebra::{Isometry3, Point3};

type Tri = [[f64; 3]; 3];

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexasm-geometry-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn normal(t: &Tri) -> [f32; 3] {
    let u = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
    let w = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
    let n = [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-30);
    [(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]
}

fn binary_stl(header: &str, tris: &[Tri]) -> Vec<u8> {
    let mut b = header.as_bytes().to_vec();
    b.resize(80, b' ');
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        for c in normal(t) {
            b.extend(c.to_le_bytes());
        }
        for p in t {
            for c in p {
                b.extend((*c as f32).to_le_bytes());
            }
        }
        b.extend([0, 0]);
    }
    b
}

fn ascii_stl(tris: &[Tri]) -> String {
    let mut s = String::from("solid test\n");
    for t in tris {
        let n = normal(t);
        s += &format!("facet normal {} {} {}\n outer loop\n", n[0], n[1], n[2]);
        for p in t {
            s += &format!("  vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        s += " endloop\nendfacet\n";
    }
    s + "endsolid test\n"
}

/// An axis-aligned box, outward-facing triangles.
fn cuboid(min: [f64; 3], max: [f64; 3]) -> Vec<Tri> {
    let v = |i: usize| {
        [
            if i & 1 == 0 { min[0] } else { max[0] },
            if i & 2 == 0 { min[1] } else { max[1] },
            if i & 4 == 0 { min[2] } else { max[2] },
        ]
    };
    let faces = [
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    faces.iter().map(|f| [v(f[0]), v(f[1]), v(f[2])]).collect()
}

/// A prism of `n` sides approximating a cylinder along Z, base at z = 0.
fn prism(r: f64, h: f64, n: usize) -> Vec<Tri> {
    let p = |k: usize, z: f64| {
        let a = 2.0 * PI * (k % n) as f64 / n as f64;
        [r * a.cos(), r * a.sin(), z]
    };
    let mut t = Vec::new();
    for k in 0..n {
        t.push([[0.0, 0.0, h], p(k, h), p(k + 1, h)]);
        t.push([[0.0, 0.0, 0.0], p(k + 1, 0.0), p(k, 0.0)]);
        t.push([p(k, 0.0), p(k + 1, 0.0), p(k + 1, h)]);
        t.push([p(k, 0.0), p(k + 1, h), p(k, h)]);
    }
    t
}

/// A square plate `[0,s]² × [0,t]` with a centred square through-hole of side `hole`.
fn plate_with_hole(s: f64, hole: f64, t: f64) -> Vec<Tri> {
    let (a, b) = ((s - hole) / 2.0, (s + hole) / 2.0);
    let mut out = Vec::new();
    let mut quad = |p: [f64; 3], q: [f64; 3], r: [f64; 3], w: [f64; 3]| {
        out.push([p, q, r]);
        out.push([p, r, w]);
    };
    let outer = [[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]];
    let inner = [[a, a], [b, a], [b, b], [a, b]];
    for k in 0..4 {
        let (o0, o1, i0, i1) = (outer[k], outer[(k + 1) % 4], inner[k], inner[(k + 1) % 4]);
        let at = |p: [f64; 2], z: f64| [p[0], p[1], z];
        quad(at(o0, t), at(o1, t), at(i1, t), at(i0, t));
        quad(at(o0, 0.0), at(i0, 0.0), at(i1, 0.0), at(o1, 0.0));
        quad(at(o0, 0.0), at(o1, 0.0), at(o1, t), at(o0, t));
        quad(at(i0, 0.0), at(i0, t), at(i1, t), at(i1, 0.0));
    }
    out
}

#[test]
fn binary_stl_with_solid_header_is_read_as_binary() {
    let d = dir("solid-header");
    let f = d.join("box.stl");
    std::fs::write(
        &f,
        binary_stl("solid but binary", &cuboid([0.0; 3], [10.0, 20.0, 30.0])),
    )
    .unwrap();
    let m = load_mesh(&f, 0.001, &Isometry3::identity()).unwrap();
    assert_eq!(m.triangles.len(), 12);
    assert_eq!(m.vertices.len(), 8);
    assert!((m.volume - 6.0e-6).abs() < 1e-12, "{}", m.volume);
    let b = m.aabb();
    assert!((b.max - Point3::new(0.01, 0.02, 0.03)).norm() < 1e-9);
}

#[test]
fn ascii_stl_and_obj_agree_with_binary() {
    let d = dir("ascii");
    let tris = cuboid([-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]);
    std::fs::write(d.join("a.stl"), ascii_stl(&tris)).unwrap();
    let mut obj = String::new();
    for t in &tris {
        for p in t {
            obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
    }
    for k in 0..tris.len() {
        obj += &format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3);
    }
    std::fs::write(d.join("a.obj"), obj).unwrap();
    for name in ["a.stl", "a.obj"] {
        let m = load_mesh(&d.join(name), 1.0, &Isometry3::identity()).unwrap();
        assert!((m.volume - 48.0).abs() < 1e-9, "{name}: {}", m.volume);
        assert!(m.centroid.coords.norm() < 1e-9, "{name}");
    }
}

#[test]
fn bad_meshes_are_refused_with_the_file_named() {
    let d = dir("bad");
    let mut open = cuboid([0.0; 3], [1.0; 3]);
    open.truncate(9);
    let inverted: Vec<Tri> = cuboid([0.0; 3], [1.0; 3])
        .into_iter()
        .map(|t| [t[0], t[2], t[1]])
        .collect();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.stl", Vec::new(), "neither binary STL"),
        (
            "garbage.stl",
            b"hello, this is not a mesh".to_vec(),
            "neither binary STL",
        ),
        (
            "truncated.stl",
            binary_stl("x", &cuboid([0.0; 3], [1.0; 3]))[..300].to_vec(),
            "neither binary STL",
        ),
        ("zero.stl", binary_stl("x", &[]), "has no triangles"),
        ("open.stl", binary_stl("x", &open), "not a closed surface"),
        (
            "inverted.stl",
            binary_stl("x", &inverted),
            "encloses no volume",
        ),
        ("broken.obj", b"v 0 0 0\nf 1 2 3\n".to_vec(), "OBJ"),
        ("mesh.ply", b"ply\n".to_vec(), "neither .stl nor .obj"),
    ];
    for (name, bytes, expect) in &cases {
        let f = d.join(name);
        std::fs::write(&f, bytes).unwrap();
        let e = load_mesh(&f, 1.0, &Isometry3::identity()).unwrap_err();
        assert!(
            e.message.contains(name),
            "{name}: message does not name the file: {}",
            e.message
        );
        assert!(e.message.contains(expect), "{name}: {}", e.message);
        assert!(!e.fix.is_empty());
    }
    let missing = load_mesh(&d.join("nope.stl"), 1.0, &Isometry3::identity()).unwrap_err();
    assert!(missing.message.contains("cannot read mesh file"));
    // Through import: the document is refused, the store unchanged.
    let doc = serde_json::json!({
        "flexasm": "assembly/1", "name": "badmesh",
        "parts": [
            {"name": "base:1", "grounded": true, "pose": {}, "shape": {"box": {"size": [1, 1, 1]}}},
            {"name": "p:1", "pose": {}, "shape": {"mesh": {"path": "open.stl"}}}
        ]
    });
    let f = d.join("badmesh.json");
    std::fs::write(&f, doc.to_string()).unwrap();
    let kb = KnowledgeBase::new().unwrap();
    let before = kb.len().unwrap();
    let e = import::import_path(&kb, &f, false).unwrap_err().to_string();
    assert!(
        e.contains("parts[1].shape.mesh.path") && e.contains("open.stl"),
        "{e}"
    );
    assert_eq!(kb.len().unwrap(), before);
}

fn mesh_shape(tris: &[Tri], name: &str) -> Shape {
    let d = dir("mass");
    let f = d.join(name);
    std::fs::write(&f, binary_stl("", tris)).unwrap();
    let mesh: std::sync::Arc<Mesh> = load_mesh(&f, 1.0, &Isometry3::identity()).unwrap();
    Shape::Mesh {
        path: name.into(),
        file: f.clone(),
        scale: 1.0,
        pose: Isometry3::identity(),
        mesh,
    }
}

#[test]
fn mesh_mass_properties_match_analytic_values() {
    // Box a × b × c m at an offset, density 1000 (sizes exact in the STL's single precision).
    let (a, b, c) = (0.125, 0.25, 0.375);
    let s = mesh_shape(
        &cuboid([1.0, 2.0, 3.0], [1.0 + a, 2.0 + b, 3.0 + c]),
        "box.stl",
    );
    let com = Point3::new(1.0 + a / 2.0, 2.0 + b / 2.0, 3.0 + c / 2.0);
    let p = mass_properties(&s, None, 1000.0, com);
    let m = 1000.0 * a * b * c;
    assert!((p.mass - m).abs() < 1e-9, "{} vs {m}", p.mass);
    let expect = [
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    ];
    for (k, e) in expect.iter().enumerate() {
        assert!(
            (p.inertia[k] - e).abs() < 1e-9,
            "I{k}: {} vs {e}",
            p.inertia[k]
        );
        assert!(p.inertia[3 + k].abs() < 1e-9);
    }
    // Cylinder r = 0.05, h = 0.2 as a 512-sided prism, given mass 2 kg.
    let (r, h) = (0.05, 0.2);
    let s = mesh_shape(&prism(r, h, 512), "cyl.stl");
    let Shape::Mesh { mesh, .. } = &s else {
        unreachable!()
    };
    let vol = PI * r * r * h;
    assert!(
        (mesh.volume - vol).abs() / vol < 1e-4,
        "{} vs {vol}",
        mesh.volume
    );
    assert!(
        (mesh.centroid - Point3::new(0.0, 0.0, h / 2.0)).norm() < 1e-7,
        "{:?}",
        mesh.centroid
    );
    let p = mass_properties(&s, Some(2.0), 0.0, mesh.centroid);
    let side = 2.0 * (3.0 * r * r + h * h) / 12.0;
    let axial = 2.0 * r * r / 2.0;
    assert!(
        (p.inertia[0] - side).abs() / side < 1e-3,
        "{} vs {side}",
        p.inertia[0]
    );
    assert!((p.inertia[1] - side).abs() / side < 1e-3);
    assert!(
        (p.inertia[2] - axial).abs() / axial < 1e-3,
        "{} vs {axial}",
        p.inertia[2]
    );
}

/// A plate with a 10 mm hole and a square peg of side `peg` mm inserted from above.
fn peg_document(d: &Path, peg: f64) -> PathBuf {
    std::fs::write(
        d.join("plate.stl"),
        binary_stl("solid plate", &plate_with_hole(60.0, 10.0, 10.0)),
    )
    .unwrap();
    let h = peg / 2.0;
    std::fs::write(
        d.join("peg.stl"),
        ascii_stl(&cuboid([-h, -h, 0.0], [h, h, 30.0])),
    )
    .unwrap();
    let doc = serde_json::json!({
        "flexasm": "assembly/1", "name": format!("peg{}", (peg * 10.0) as i64), "length_unit": "mm",
        "parts": [
            {"name": "plate:1", "grounded": true, "pose": {}, "shape": {"mesh": {"path": "plate.stl", "unit": "mm"}}},
            {"name": "peg:1", "pose": {"position": [30, 30, 0]}, "shape": {"mesh": {"path": "peg.stl", "unit": "mm"}}}
        ],
        "relations": [{
            "name": "Insert:1", "type": "insert", "child": "peg:1", "parent": "plate:1",
            "child_surface": {"point": [0, 0, 10], "normal": [0, 0, -1]},
            "parent_surface": {"point": [30, 30, 10], "normal": [0, 0, 1]}
        }]
    });
    let f = d.join(format!("peg-{peg}.json"));
    std::fs::write(&f, doc.to_string()).unwrap();
    f
}

fn check(path: &Path) -> flexasm::check::Report {
    let loaded = import::load_document(path).unwrap();
    let kb = KnowledgeBase::new().unwrap();
    let s = kb
        .insert_assembly(&loaded.assembly, &loaded.analysis, false)
        .unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    let plan = flexasm::plan::plan_assembly(&kb, &g).unwrap();
    check_plan(
        &loaded.assembly,
        &plan.actions,
        loaded.assembly.contact_tolerance,
    )
}

#[test]
fn a_peg_that_fits_is_feasible_and_one_a_millimetre_too_wide_is_blocked() {
    let d = dir("peg");
    let fits = check(&peg_document(&d, 10.0));
    assert!(fits.feasible(), "{:?}", fits.actions);
    assert_eq!(fits.actions[0].verdict, Verdict::Free);
    let wide = check(&peg_document(&d, 11.0));
    match &wide.actions[0].verdict {
        Verdict::Blocked {
            by,
            mover,
            travelled,
            remedy,
        } => {
            assert_eq!((by.as_str(), mover.as_str()), ("plate:1", "peg:1"));
            // The peg starts 10 mm above the plate (the margin) and stops on its top face.
            assert!((travelled - 0.01).abs() < 5e-4, "{travelled}");
            assert!(
                remedy.as_deref().is_some_and(|r| r.contains("overlaps")),
                "{remedy:?}"
            );
        }
        v => panic!("an 11 mm peg in a 10 mm hole should be blocked, got {v:?}"),
    }
}

#[test]
fn our_o2ac_fixture_imports_plans_and_is_feasible() {
    let dir = Path::new("fixtures/o2ac/peg_board");
    let loaded = import::load_document(dir).unwrap();
    let a = &loaded.assembly;
    let names: Vec<&str> = a.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["plate:1", "peg:1", "cap:1"]);
    assert!(a.parts[0].grounded && !a.parts[1].grounded);
    // The peg's bottom is flush with the plate's underside; the cap sits on the peg's top.
    let peg = a.parts[1].pose.translation.vector;
    assert!(
        (peg - nalgebra::Vector3::new(0.03, 0.03, 0.0)).norm() < 1e-9,
        "{peg:?}"
    );
    let cap = a.parts[2].pose.translation.vector;
    assert!(
        (cap - nalgebra::Vector3::new(0.03, 0.03, 0.03)).norm() < 1e-9,
        "{cap:?}"
    );
    // The insertion axis is the child frame's X axis: downwards.
    let axis = a.parts[0].pose.rotation * -a.relations[0].parent_surface.normal.into_inner();
    assert!(
        (axis - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9,
        "{axis:?}"
    );
    // Grasp points: one preferred, the rest alternatives.
    assert_eq!(a.parts[1].alternative_grasps.len(), 1);
    // Mass from the meshes (density 1000): the peg is 10 × 10 × 30 mm.
    assert!((loaded.analysis.parts[1].mass.unwrap() - 0.003).abs() < 1e-9);
    let report = check(dir);
    assert!(report.feasible(), "{:?}", report.actions);
    assert_eq!(report.actions.len(), 2);
}

fn wrs_dir() -> Option<PathBuf> {
    let base = std::env::var_os("FLEXASM_O2AC_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/data/o2ac"));
    let d = base.join("wrs_assembly_2020");
    if d.join("frames_to_mate.csv").is_file() {
        Some(d)
    } else {
        eprintln!(
            "skipped: no o2ac data at {} (set FLEXASM_O2AC_DIR)",
            d.display()
        );
        None
    }
}

#[test]
fn wrs2020_tree_alone_imports_and_its_data_findings_are_reported() {
    let Some(d) = wrs_dir() else { return };
    let loaded = import::load_document(&d).unwrap();
    assert_eq!(loaded.assembly.parts.len(), 15);
    assert_eq!(loaded.assembly.relations.len(), 14);
    let report = check(&d);
    let blocked: Vec<&str> = report.blocked().map(|a| a.child.as_str()).collect();
    // The mating file's own poses interfere (docs/o2ac.md, "Data findings").
    for part in ["idler_spacer:1", "m6_washer:1", "shaft:1", "m6_nut:1"] {
        assert!(blocked.contains(&part), "{part} not reported: {blocked:?}");
    }
}

#[test]
fn wrs2020_with_its_sidecar_is_feasible() {
    if wrs_dir().is_none() {
        return;
    }
    let side = Path::new("fixtures/o2ac/wrs2020.yaml");
    let loaded = import::load_document(side).unwrap();
    assert!(loaded.assembly.parts.len() > 30);
    let report = check(side);
    assert!(
        report.feasible(),
        "{:?}",
        report.blocked().collect::<Vec<_>>()
    );
    // Screws thread into their parents; the belt is mounted, not swept.
    assert!(report.actions.iter().any(|a| a.threads_into == ["base:1"]));
    assert!(report
        .actions
        .iter()
        .any(|a| a.child == "belt:1" && matches!(a.verdict, Verdict::Skipped { .. })));
}

#[test]
fn a_washer_under_a_bolt_head_is_feasible_only_as_a_subassembly() {
    // Base plate 60 × 60 × 10 mm with a 4.4 mm hole; a bolt (4 mm shank 11 mm long, 12 mm
    // head 4 mm high) through it from above; a 1 mm washer under the head. The plan puts the
    // bolt in, then the washer on it from the shank's tip: the base is in the way.
    let d = dir("washer");
    std::fs::write(
        d.join("base.stl"),
        binary_stl("", &plate_with_hole(60.0, 4.4, 10.0)),
    )
    .unwrap();
    let mut bolt = cuboid([-2.0, -2.0, 0.0], [2.0, 2.0, 11.0]);
    bolt.extend(cuboid([-6.0, -6.0, 11.0], [6.0, 6.0, 15.0]));
    std::fs::write(d.join("bolt.stl"), binary_stl("", &bolt)).unwrap();
    let mut washer = plate_with_hole(12.0, 4.4, 1.0);
    for t in &mut washer {
        for p in t.iter_mut() {
            p[0] -= 6.0;
            p[1] -= 6.0;
            p[2] += 10.0;
        }
    }
    std::fs::write(d.join("washer.stl"), binary_stl("", &washer)).unwrap();
    let mesh = |f: &str| serde_json::json!({"mesh": {"path": f, "unit": "mm"}});
    let doc = serde_json::json!({
        "flexasm": "assembly/1", "name": "washer", "length_unit": "mm",
        "parts": [
            {"name": "base:1", "grounded": true, "pose": {}, "shape": mesh("base.stl")},
            {"name": "bolt:1", "pose": {"position": [30, 30, 0]}, "shape": mesh("bolt.stl")},
            {"name": "washer:1", "pose": {"position": [30, 30, 0]}, "shape": mesh("washer.stl")}
        ],
        "relations": [
            {"name": "Insert:1", "type": "insert", "child": "bolt:1", "parent": "base:1",
             "child_surface": {"point": [0, 0, 0], "normal": [0, 0, -1]},
             "parent_surface": {"point": [30, 30, 10], "normal": [0, 0, 1]}},
            {"name": "Insert:2", "type": "insert", "child": "washer:1", "parent": "bolt:1",
             "child_surface": {"point": [0, 0, 11], "normal": [0, 0, 1]},
             "parent_surface": {"point": [0, 0, 11], "normal": [0, 0, -1]}}
        ]
    });
    let f = d.join("washer.json");
    std::fs::write(&f, doc.to_string()).unwrap();
    let report = check(&f);
    assert_eq!(
        report.actions[0].verdict,
        Verdict::Free,
        "{:?}",
        report.actions
    );
    match &report.actions[1].verdict {
        Verdict::Blocked { by, remedy, .. } => {
            assert_eq!(by, "base:1");
            let r = remedy.as_deref().unwrap_or("");
            assert!(
                r.contains("subassembly") && r.contains("put washer:1 on bolt:1"),
                "{r}"
            );
        }
        v => panic!("the washer cannot pass the base: {v:?}"),
    }
}
