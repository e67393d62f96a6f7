//! Geometry analysis: what Inventor computed for the thesis (Sec. 5.1.3.3), from our model.
//!
//! Given a resolved [`Assembly`], derive per part the bounding box about the centre of mass, the
//! grasp pose relative to it and primitive mass properties; per relation the child-in-parent
//! transform, the offset and the insertion axis; per snapshot the connections and the contact
//! matrix. Nothing here touches the store.

mod contacts;
mod footprint;
mod mass;
mod mesh;
mod proximity;
mod snapshots;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use nalgebra::{Isometry3, Matrix3, Point3, Unit, Vector3};

use crate::model::{Aabb, Assembly, ContactMethod, Shape};
pub use contacts::{contacts_bbox, world_aabb};
pub use footprint::steadiness;
pub use mass::{mass_properties, MassProperties};
pub use mesh::{load_mesh, Mesh, MeshError, MAX_DEFECT_SHARE};
pub use proximity::{collider, contacts_exact, to_pose, to_vector, Collider, PARRY_SCALE};
pub use snapshots::{relative_in, snapshot_poses};

/// Everything derived from one assembly.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Per part, in model order.
    pub parts: Vec<PartGeometry>,
    /// Per relation, in model order.
    pub relations: Vec<RelationGeometry>,
    /// Per snapshot, in model order.
    pub snapshots: Vec<SnapshotAnalysis>,
}

/// Derived facts about one part.
#[derive(Debug, Clone)]
pub struct PartGeometry {
    /// Bounding box about the centre of mass, in part-frame axes: (min, max) offsets.
    pub bbox_about_com: Option<Aabb>,
    /// Preferred grasp pose relative to the centre of mass.
    pub grasp_about_com: Isometry3<f64>,
    /// Alternative grasp poses relative to the centre of mass.
    pub alternative_grasps_about_com: Vec<Isometry3<f64>>,
    /// Mass (given, or from a primitive shape and the density).
    pub mass: Option<f64>,
    /// Inertia about the centre of mass (given, or from a primitive shape).
    pub inertia: Option<[f64; 6]>,
}

/// Derived facts about one relation.
#[derive(Debug, Clone)]
pub struct RelationGeometry {
    /// Pose of the child frame in the parent frame at the final poses.
    pub transform: Isometry3<f64>,
    /// Offset in metres (explicit, or the distance between the surface centres).
    pub offset: f64,
    /// Insertion direction in the parent frame: the inverse parent surface normal.
    pub insertion_axis: Unit<Vector3<f64>>,
}

/// One connection: all relations of a snapshot between one parent and one child.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Parent part index.
    pub parent: usize,
    /// Child part index.
    pub child: usize,
    /// Relation indices.
    pub relations: Vec<usize>,
    /// Indices (within the snapshot's connections) of connections sharing a multi-contact group.
    pub related: Vec<usize>,
    /// The inside flag of its multi-contact relations, if any gives one.
    pub inside: Option<bool>,
}

/// Derived facts about one snapshot.
#[derive(Debug, Clone)]
pub struct SnapshotAnalysis {
    /// Connections in order of their first relation in the snapshot.
    pub connections: Vec<Connection>,
    /// Unordered part pairs (i < j) in contact.
    pub contacts: Vec<(usize, usize)>,
    /// Grounded parts of the snapshot.
    pub grounded: Vec<usize>,
}

/// Analyses a resolved assembly; `density` (kg/m³) fills in missing primitive masses.
pub fn analyze(asm: &Assembly, density: f64) -> Analysis {
    let parts = asm
        .parts
        .iter()
        .map(|p| {
            let com = p.center_of_mass;
            let about = |g: &Isometry3<f64>| {
                let mut g = *g;
                g.translation.vector -= com.coords;
                g
            };
            let derived = p
                .shape
                .as_ref()
                .map(|s| mass_properties(s, p.mass, density, com));
            PartGeometry {
                bbox_about_com: p.bounding_box.map(|b| Aabb {
                    min: Point3::from(b.min - com),
                    max: Point3::from(b.max - com),
                }),
                grasp_about_com: about(&p.grasp),
                alternative_grasps_about_com: p.alternative_grasps.iter().map(about).collect(),
                mass: p.mass.or(derived.map(|d| d.mass)),
                inertia: p.inertia.or(derived.map(|d| d.inertia)),
            }
        })
        .collect();
    let relations = asm
        .relations
        .iter()
        .map(|r| {
            let parent = &asm.parts[r.parent].pose;
            let child = &asm.parts[r.child].pose;
            let a = parent * r.parent_surface.point;
            let b = child * r.child_surface.point;
            RelationGeometry {
                transform: parent.inverse() * child,
                offset: r.distance.unwrap_or_else(|| (a - b).norm()),
                insertion_axis: -r.parent_surface.normal,
            }
        })
        .collect();
    let snapshots = asm
        .snapshots
        .iter()
        .map(|s| SnapshotAnalysis {
            connections: connections(asm, &s.relations),
            contacts: match asm.contact_method {
                ContactMethod::Exact => contacts_exact(asm, &s.parts, asm.contact_tolerance),
                ContactMethod::BoundingBox => contacts_bbox(asm, &s.parts, asm.contact_tolerance),
            },
            grounded: s
                .parts
                .iter()
                .copied()
                .filter(|&p| asm.parts[p].grounded)
                .collect(),
        })
        .collect();
    Analysis {
        parts,
        relations,
        snapshots,
    }
}

/// Groups a snapshot's relations into connections, one per (parent, child) pair.
fn connections(asm: &Assembly, relations: &[usize]) -> Vec<Connection> {
    let mut out: Vec<Connection> = Vec::new();
    let mut by_pair: HashMap<(usize, usize), usize> = HashMap::new();
    for &ri in relations {
        let r = &asm.relations[ri];
        let next = out.len();
        let k = *by_pair.entry((r.parent, r.child)).or_insert(next);
        if k == next {
            out.push(Connection {
                parent: r.parent,
                child: r.child,
                relations: Vec::new(),
                related: Vec::new(),
                inside: None,
            });
        }
        out[k].relations.push(ri);
    }
    // Multi-contact group → the connections holding a relation of it.
    let mut groups: BTreeMap<u32, BTreeSet<usize>> = BTreeMap::new();
    for (i, c) in out.iter().enumerate() {
        for &r in &c.relations {
            if let Some(g) = asm.relations[r].group {
                groups.entry(g).or_default().insert(i);
            }
        }
    }
    for members in groups.values() {
        for &i in members {
            let mut related: BTreeSet<usize> = out[i].related.iter().copied().collect();
            related.extend(members.iter().copied().filter(|&j| j != i));
            out[i].related = related.into_iter().collect();
        }
    }
    for c in &mut out {
        c.inside = c.relations.iter().find_map(|&r| asm.relations[r].inside);
    }
    out
}

/// The axis-aligned box of a shape in its part frame.
pub fn shape_aabb(shape: &Shape) -> Aabb {
    let (half, pose): (Vector3<f64>, &Isometry3<f64>) = match shape {
        Shape::Box { size, pose } => {
            let r: Matrix3<f64> = pose.rotation.to_rotation_matrix().into_inner();
            (r.abs() * (size / 2.0), pose)
        }
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            let axis = pose.rotation * Vector3::z();
            let half = Vector3::from_fn(|i, _| {
                height / 2.0 * axis[i].abs() + radius * (1.0 - axis[i] * axis[i]).max(0.0).sqrt()
            });
            (half, pose)
        }
        Shape::Mesh { mesh, .. } => return mesh.aabb(),
    };
    let c = Point3::from(pose.translation.vector);
    Aabb {
        min: c - half,
        max: c + half,
    }
}

/// The centre of mass of a shape of uniform density, in its part frame.
pub fn shape_center(shape: &Shape) -> Point3<f64> {
    match shape {
        Shape::Box { pose, .. } | Shape::Cylinder { pose, .. } => {
            Point3::from(pose.translation.vector)
        }
        Shape::Mesh { mesh, .. } => mesh.centroid,
    }
}
