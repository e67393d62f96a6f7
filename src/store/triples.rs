//! Turning a resolved, analysed assembly into the triples of its named graph.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use oxigraph::model::vocab::{rdf, rdfs, xsd};
use oxigraph::model::{Literal, NamedNode, NamedNodeRef, QuadRef, Term};

use super::iri::{child_of, AssemblyIris};
use crate::analyze::Analysis;
use crate::model::{Aabb, Assembly, Shape};
use crate::vocab as fa;

const OWL_NAMED_INDIVIDUAL: NamedNodeRef<'static> =
    NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#NamedIndividual");
const OWL_ONTOLOGY: NamedNodeRef<'static> =
    NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#Ontology");
const OWL_IMPORTS: NamedNodeRef<'static> =
    NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#imports");

/// Hands the quads of one graph to a sink (a store transaction), without collecting them:
/// a 10 000-part assembly has millions of triples.
struct Writer<'a> {
    graph: NamedNode,
    sink: &'a mut dyn FnMut(QuadRef<'_>),
    count: usize,
}

impl Writer<'_> {
    fn add(&mut self, s: &NamedNode, p: NamedNodeRef<'_>, o: impl Into<Term>) {
        let o: Term = o.into();
        (self.sink)(QuadRef::new(s, p, &o, &self.graph));
        self.count += 1;
    }

    /// Declares `s` a named individual of `class`.
    fn individual(&mut self, s: &NamedNode, class: NamedNodeRef<'_>) {
        self.add(s, rdf::TYPE, OWL_NAMED_INDIVIDUAL.into_owned());
        self.add(s, rdf::TYPE, class.into_owned());
    }

    fn label(&mut self, s: &NamedNode, label: &str) {
        self.add(s, rdfs::LABEL, Literal::new_simple_literal(label));
    }

    fn double(&mut self, s: &NamedNode, p: NamedNodeRef<'_>, v: f64) {
        // Normalise -0 so that equal geometry always writes equal literals.
        let v = if v == 0.0 { 0.0 } else { v };
        self.add(s, p, Literal::from(v));
    }

    fn boolean(&mut self, s: &NamedNode, p: NamedNodeRef<'_>, v: bool) {
        self.add(s, p, Literal::from(v));
    }

    fn integer(&mut self, s: &NamedNode, p: NamedNodeRef<'_>, v: i64) {
        self.add(
            s,
            p,
            Literal::new_typed_literal(v.to_string(), xsd::INTEGER),
        );
    }

    fn string(&mut self, s: &NamedNode, p: NamedNodeRef<'_>, v: &str) {
        self.add(s, p, Literal::new_simple_literal(v));
    }

    fn vector(&mut self, s: &NamedNode, class: NamedNodeRef<'_>, v: &Vector3<f64>) {
        self.individual(s, class);
        self.double(s, fa::X, v.x);
        self.double(s, fa::Y, v.y);
        self.double(s, fa::Z, v.z);
    }

    fn position(&mut self, s: &NamedNode, p: &Point3<f64>) {
        self.vector(s, fa::POSITION, &p.coords);
    }

    fn direction(&mut self, s: &NamedNode, d: &Unit<Vector3<f64>>) {
        self.vector(s, fa::DIRECTION, d);
    }

    /// A pose individual with its position and orientation individuals.
    fn pose(&mut self, s: &NamedNode, pose: &Isometry3<f64>) {
        self.individual(s, fa::POSE);
        let pos = child_of(s, "position");
        let ori = child_of(s, "orientation");
        self.add(s, fa::HAS_POSITION, pos.clone());
        self.add(s, fa::HAS_ORIENTATION, ori.clone());
        self.position(&pos, &Point3::from(pose.translation.vector));
        self.individual(&ori, fa::ORIENTATION);
        let q = pose.rotation.quaternion();
        self.double(&ori, fa::QX, q.i);
        self.double(&ori, fa::QY, q.j);
        self.double(&ori, fa::QZ, q.k);
        self.double(&ori, fa::QW, q.w);
    }

    fn linked_pose(
        &mut self,
        owner: &NamedNode,
        p: NamedNodeRef<'_>,
        suffix: &str,
        pose: &Isometry3<f64>,
    ) {
        let node = child_of(owner, suffix);
        self.add(owner, p, node.clone());
        self.pose(&node, pose);
    }
}

/// Writes every quad of `asm`'s named graph, ontology header included, to `sink`; returns how
/// many were written.
pub fn write_assembly(
    asm: &Assembly,
    analysis: &Analysis,
    sink: &mut dyn FnMut(QuadRef<'_>),
) -> usize {
    let iris = AssemblyIris::new(&asm.name);
    let mut w = Writer {
        graph: iris.graph(),
        sink,
        count: 0,
    };
    // The graph is an OWL ontology of individuals importing the schema by IRI.
    let onto = iris.graph();
    w.add(&onto, rdf::TYPE, OWL_ONTOLOGY.into_owned());
    w.add(&onto, OWL_IMPORTS, NamedNode::new_unchecked(fa::ONTOLOGY));
    let title = asm.label.clone().unwrap_or_else(|| asm.name.clone());
    w.label(&onto, &format!("{title} (flexasm knowledge base)"));

    let a = iris.assembly();
    w.individual(&a, fa::ASSEMBLY);
    w.label(&a, &title);
    w.string(&a, fa::PLAN_STRATEGY, asm.strategy.as_str());
    let part_iris: Vec<NamedNode> = asm.parts.iter().map(|p| iris.part(&p.name)).collect();
    for (i, p) in asm.parts.iter().enumerate() {
        let s = &part_iris[i];
        let g = &analysis.parts[i];
        w.add(&a, fa::HAS_PART, s.clone());
        w.individual(s, fa::PART);
        w.label(s, &p.name);
        w.string(s, fa::COMPONENT_NAME, &p.component);
        w.integer(s, fa::INSTANCE_INDEX, p.index.into());
        w.integer(s, fa::DECLARATION_INDEX, i as i64 + 1);
        w.boolean(s, fa::IS_GROUNDED, p.grounded);
        w.linked_pose(s, fa::HAS_FINAL_POSE, "final-pose", &p.pose);
        if let Some(ip) = &p.initial_pose {
            w.linked_pose(s, fa::HAS_INITIAL_POSE, "initial-pose", ip);
        }
        w.linked_pose(s, fa::HAS_GRASP_POSE, "grasp", &g.grasp_about_com);
        for (k, alt) in g.alternative_grasps_about_com.iter().enumerate() {
            w.linked_pose(
                s,
                fa::HAS_ALTERNATIVE_GRASP_POSE,
                &format!("grasp-{}", k + 2),
                alt,
            );
        }
        let com = child_of(s, "center-of-mass");
        w.add(s, fa::HAS_CENTER_OF_MASS, com.clone());
        w.position(&com, &p.center_of_mass);
        if let Some(m) = g.mass {
            w.double(s, fa::MASS, m);
        }
        if let Some(t) = g.inertia {
            let n = child_of(s, "inertia");
            w.add(s, fa::HAS_INERTIA, n.clone());
            w.individual(&n, fa::INERTIA_TENSOR);
            for (prop, v) in [fa::IXX, fa::IYY, fa::IZZ, fa::IXY, fa::IXZ, fa::IYZ]
                .into_iter()
                .zip(t)
            {
                w.double(&n, prop, v);
            }
        }
        if let Some(b) = &g.bbox_about_com {
            bounding_box(&mut w, s, b);
        }
        if let Some(shape) = &p.shape {
            let n = child_of(s, "shape");
            w.add(s, fa::HAS_SHAPE, n.clone());
            shape_quads(&mut w, &n, shape);
        }
        for (k, shape) in p.primitives.iter().enumerate() {
            let n = child_of(s, &format!("primitive-{}", k + 1));
            w.add(s, fa::HAS_PRIMITIVE, n.clone());
            shape_quads(&mut w, &n, shape);
        }
    }
    let relation_iris: Vec<NamedNode> = asm
        .relations
        .iter()
        .map(|r| iris.relation(&r.name))
        .collect();
    for (i, r) in asm.relations.iter().enumerate() {
        let s = &relation_iris[i];
        let g = &analysis.relations[i];
        w.add(&a, fa::DECLARES_RELATION, s.clone());
        w.individual(s, r.kind.class());
        w.label(s, &r.name);
        w.integer(s, fa::DECLARATION_INDEX, i as i64 + 1);
        w.add(s, fa::HAS_PARENT, part_iris[r.parent].clone());
        w.add(s, fa::HAS_CHILD, part_iris[r.child].clone());
        w.double(s, fa::OFFSET, g.offset);
        w.boolean(s, fa::IS_SCREW, r.screw);
        w.boolean(s, fa::IS_PRESATISFIED, r.presatisfied);
        if let Some(n) = r.group {
            w.integer(s, fa::MULTI_CONTACT_GROUP, n.into());
        }
        w.linked_pose(s, fa::HAS_TRANSFORM, "transform", &g.transform);
        for (prop, suffix, surf) in [
            (fa::PARENT_SURFACE, "parent-surface", &r.parent_surface),
            (fa::CHILD_SURFACE, "child-surface", &r.child_surface),
        ] {
            let n = child_of(s, suffix);
            w.add(s, prop, n.clone());
            w.individual(&n, fa::SURFACE);
            let (pt, nm) = (child_of(&n, "point"), child_of(&n, "normal"));
            w.add(&n, fa::SURFACE_POINT, pt.clone());
            w.add(&n, fa::SURFACE_NORMAL, nm.clone());
            w.position(&pt, &surf.point);
            w.direction(&nm, &surf.normal);
        }
        let axis = child_of(s, "insertion-axis");
        w.add(s, fa::INSERTION_AXIS, axis.clone());
        w.direction(&axis, &g.insertion_axis);
    }
    for (k, (snap, sa)) in asm.snapshots.iter().zip(&analysis.snapshots).enumerate() {
        let index = k + 1;
        let s = iris.snapshot(index);
        w.add(&a, fa::HAS_SNAPSHOT, s.clone());
        w.individual(&s, fa::SNAPSHOT);
        w.label(&s, &snap.name);
        w.integer(&s, fa::SNAPSHOT_INDEX, index as i64);
        w.string(&s, fa::CONTACT_METHOD, asm.contact_method.as_str());
        w.double(&s, fa::CONTACT_TOLERANCE, asm.contact_tolerance);
        for &p in &snap.parts {
            w.add(&s, fa::INCLUDES_PART, part_iris[p].clone());
        }
        for &g in &sa.grounded {
            w.add(&s, fa::GROUNDED_PART, part_iris[g].clone());
        }
        let conn_iris: Vec<NamedNode> = sa
            .connections
            .iter()
            .map(|c| iris.connection(index, &asm.parts[c.parent].name, &asm.parts[c.child].name))
            .collect();
        for (c, n) in sa.connections.iter().zip(&conn_iris) {
            w.add(&s, fa::HAS_CONNECTION, n.clone());
            w.individual(n, fa::CONNECTION);
            w.label(
                n,
                &format!(
                    "{} → {} ({})",
                    asm.parts[c.parent].name, asm.parts[c.child].name, snap.name
                ),
            );
            w.add(n, fa::HAS_PARENT, part_iris[c.parent].clone());
            w.add(n, fa::HAS_CHILD, part_iris[c.child].clone());
            for &r in &c.relations {
                w.add(n, fa::HAS_RELATION, relation_iris[r].clone());
            }
            for &j in &c.related {
                w.add(n, fa::RELATED_CONNECTION, conn_iris[j].clone());
            }
            if let Some(inside) = c.inside {
                w.boolean(n, fa::IS_INSIDE, inside);
            }
        }
        for &(i, j) in &sa.contacts {
            let (pi, pj) = (&asm.parts[i].name, &asm.parts[j].name);
            let n = iris.contact(index, pi, pj);
            w.add(&s, fa::HAS_CONTACT, n.clone());
            w.individual(&n, fa::CONTACT);
            w.add(&n, fa::CONTACT_PART, part_iris[i].clone());
            w.add(&n, fa::CONTACT_PART, part_iris[j].clone());
        }
    }
    w.count
}

fn bounding_box(w: &mut Writer, part: &NamedNode, b: &Aabb) {
    let n = child_of(part, "bounding-box");
    w.add(part, fa::HAS_BOUNDING_BOX, n.clone());
    w.individual(&n, fa::BOUNDING_BOX);
    for (prop, v) in [
        (fa::MIN_X, b.min.x),
        (fa::MAX_X, b.max.x),
        (fa::MIN_Y, b.min.y),
        (fa::MAX_Y, b.max.y),
        (fa::MIN_Z, b.min.z),
        (fa::MAX_Z, b.max.z),
    ] {
        w.double(&n, prop, v);
    }
}

/// The individual `n` describing `shape`.
fn shape_quads(w: &mut Writer, n: &NamedNode, shape: &Shape) {
    let n = n.clone();
    match shape {
        Shape::Box { size, pose } => {
            w.individual(&n, fa::BOX_SHAPE);
            w.double(&n, fa::SIZE_X, size.x);
            w.double(&n, fa::SIZE_Y, size.y);
            w.double(&n, fa::SIZE_Z, size.z);
            shape_pose(w, &n, pose);
        }
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            w.individual(&n, fa::CYLINDER_SHAPE);
            w.double(&n, fa::RADIUS, *radius);
            w.double(&n, fa::HEIGHT, *height);
            shape_pose(w, &n, pose);
        }
        Shape::Mesh {
            path, scale, pose, ..
        } => {
            w.individual(&n, fa::MESH_SHAPE);
            w.string(&n, fa::MESH_PATH, path);
            w.double(&n, fa::MESH_UNIT_SCALE, *scale);
            shape_pose(w, &n, pose);
        }
    }
}

fn shape_pose(w: &mut Writer, shape: &NamedNode, pose: &Isometry3<f64>) {
    if *pose != Isometry3::identity() {
        w.linked_pose(shape, fa::SHAPE_POSE, "pose", pose);
    }
}
