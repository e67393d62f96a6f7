//! Connection inference on triangle meshes generated here: a peg through the square hole of a
//! frame onto a base, with a lid on the peg. The free-direction test must see the hole (the
//! peg leaves upwards through it, not sideways), and a hole too small for the peg must change
//! the peg's parent (it is then engaged in the frame).

use std::sync::Arc;

use flexasm::analyze::Mesh;
use flexasm::import::document::PlanStrategy;
use flexasm::infer::{self, Options};
use flexasm::model::{
    Assembly, ContactMethod, Part, Relation, RelationKind, Shape, Snapshot, Surface,
};
use nalgebra::{Isometry3, Point3, Vector3};

type Tris = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// A closed box between two corners, outward faces counter-clockwise.
fn box_mesh(a: [f64; 3], b: [f64; 3]) -> Tris {
    let points = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { a[0] } else { b[0] },
                if i & 2 == 0 { a[1] } else { b[1] },
                if i & 4 == 0 { a[2] } else { b[2] },
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let tris = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (points, tris)
}

/// A square frame: outer square `o`, square hole `h` (x0, y0, x1, y1), between heights `z`.
fn frame_mesh(o: [f64; 4], h: [f64; 4], z: [f64; 2]) -> Tris {
    let square = |s: [f64; 4], z: f64| {
        [
            Point3::new(s[0], s[1], z),
            Point3::new(s[2], s[1], z),
            Point3::new(s[2], s[3], z),
            Point3::new(s[0], s[3], z),
        ]
    };
    let mut points = Vec::new();
    points.extend(square(o, z[0])); // 0..4 outer bottom
    points.extend(square(o, z[1])); // 4..8 outer top
    points.extend(square(h, z[0])); // 8..12 hole bottom
    points.extend(square(h, z[1])); // 12..16 hole top
    let mut tris = Vec::new();
    for k in 0..4u32 {
        let n = (k + 1) % 4;
        let (ob, ot, ib, it) = (k, 4 + k, 8 + k, 12 + k);
        let (obn, otn, ibn, itn) = (n, 4 + n, 8 + n, 12 + n);
        tris.extend([[ot, otn, itn], [ot, itn, it]]); // top ring
        tris.extend([[ob, ibn, obn], [ob, ib, ibn]]); // bottom ring
        tris.extend([[ob, obn, otn], [ob, otn, ot]]); // outer wall
        tris.extend([[ib, itn, ibn], [ib, it, itn]]); // hole wall
    }
    (points, tris)
}

fn part(name: &str, (points, tris): Tris) -> Part {
    let mesh: Arc<Mesh> = Mesh::new(points, tris).unwrap();
    Part {
        name: name.into(),
        component: name.trim_end_matches(":1").into(),
        index: 1,
        grounded: false,
        pose: Isometry3::identity(),
        initial_pose: None,
        grasp: Isometry3::identity(),
        alternative_grasps: Vec::new(),
        bounding_box: Some(mesh.aabb()),
        center_of_mass: mesh.centroid,
        shape: Some(Shape::Mesh {
            path: format!("generated/{name}"),
            file: format!("generated/{name}").into(),
            scale: 1.0,
            pose: Isometry3::identity(),
            mesh,
        }),
        primitives: Vec::new(),
        mass: None,
        inertia: None,
    }
}

fn relation(name: &str, parent: usize, child: usize) -> Relation {
    let up = Surface {
        point: Point3::origin(),
        normal: Vector3::z_axis(),
    };
    Relation {
        name: name.into(),
        kind: RelationKind::Mate,
        child,
        parent,
        child_surface: Surface {
            normal: -Vector3::z_axis(),
            ..up
        },
        parent_surface: up,
        distance: None,
        inside: None,
        presatisfied: false,
        screw: false,
        group: None,
    }
}

/// Base, frame with a `hole` mm square hole, 8 mm peg standing on the base, lid on the peg.
fn assembly(hole: f64) -> Assembly {
    let mm = 1e-3;
    let (c, h) = (30.0 * mm, hole * mm / 2.0);
    let parts = vec![
        part("Base:1", box_mesh([0.0; 3], [0.06, 0.06, 0.01])),
        part(
            "Frame:1",
            frame_mesh(
                [0.01, 0.01, 0.05, 0.05],
                [c - h, c - h, c + h, c + h],
                [0.01, 0.02],
            ),
        ),
        part(
            "Peg:1",
            box_mesh([0.026, 0.026, 0.01], [0.034, 0.034, 0.04]),
        ),
        part(
            "Lid:1",
            box_mesh([0.024, 0.024, 0.04], [0.036, 0.036, 0.045]),
        ),
    ];
    let relations = vec![
        relation("Mate:1", 0, 1),
        relation("Mate:2", 0, 2),
        relation("Mate:3", 2, 3),
    ];
    Assembly {
        name: "peg-frame".into(),
        label: None,
        strategy: PlanStrategy::General,
        contact_tolerance: 0.2 * mm,
        contact_method: ContactMethod::Exact,
        snapshots: vec![Snapshot {
            name: "s".into(),
            parts: (0..parts.len()).collect(),
            relations: (0..relations.len()).collect(),
        }],
        parts,
        relations,
    }
}

fn parent_of(asm: &Assembly, i: &infer::Inference, child: &str) -> Option<String> {
    i.connections
        .iter()
        .find(|c| asm.parts[c.child].name == child)
        .map(|c| asm.parts[c.parent].name.clone())
}

#[test]
fn peg_through_a_hole_onto_the_base() {
    // 8.2 mm hole, 8 mm peg: 0.1 mm each side, within the contact tolerance.
    let asm = assembly(8.2);
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    let s = infer::score(&asm, &inference);
    assert_eq!((s.matched, s.directed, s.axis_agrees), (3, 3, 3), "{s:?}");
    assert!(s.precision() >= 0.9 && s.recall() >= 0.9, "{s:?}");
    assert_eq!(asm.parts[inference.grounded].name, "Base:1");
    let peg = inference
        .connections
        .iter()
        .find(|c| asm.parts[c.child].name == "Peg:1")
        .unwrap();
    assert!(peg.free, "the peg leaves through the hole");
    assert!(peg.axis[2] < -0.99, "inserted downwards: {:?}", peg.axis);
    // Sideways the frame's hole wall stops it at once; upwards nothing does.
    let shapes = flexasm::check::Shapes::new(&asm, asm.contact_tolerance);
    let hit = shapes.escape(2, &Vector3::x_axis(), &[0, 1], &[]).unwrap();
    assert_eq!(hit.obstacle, 1);
    assert!(hit.travelled < 0.001, "{hit:?}");
    assert!(shapes.escape(2, &Vector3::z_axis(), &[0, 1], &[]).is_none());
    // It touches the frame's hole walls, yet its tip stands on the base.
    assert!(inference.contacts.contains(&(1, 2)));
    assert_eq!(
        parent_of(&asm, &inference, "Peg:1").as_deref(),
        Some("Base:1")
    );
}

#[test]
fn a_hole_too_small_engages_the_peg_in_the_frame() {
    // 7 mm hole: the 8 mm peg overlaps the frame by 0.5 mm each side at its final pose.
    let asm = assembly(7.0);
    let inference = infer::infer(&asm, &Options::for_assembly(&asm)).unwrap();
    assert_eq!(
        parent_of(&asm, &inference, "Peg:1").as_deref(),
        Some("Frame:1")
    );
    let s = infer::score(&asm, &inference);
    assert!(s.recall() < 0.9, "{s:?}");
}
