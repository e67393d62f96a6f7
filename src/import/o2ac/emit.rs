//! The document an o2ac assembly becomes: parts with their meshes, poses and grasps, and one
//! relation per mating, its surfaces taken from the mating's frames.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Vector3};

use super::sidecar::Sidecar;
use super::{Builder, Mating};
use crate::import::document::*;

fn surface(point: Point3<f64>, normal: Vector3<f64>) -> SurfaceDoc {
    SurfaceDoc {
        point: point.coords.into(),
        normal: normal.into(),
    }
}

fn capitalised(kind: &str) -> String {
    let mut c = kind.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

pub(super) fn to_document(
    b: &Builder,
    side: &Sidecar,
    matings: &[Mating],
    poses: &[Option<Isometry3<f64>>],
) -> Document {
    let grounded = poses
        .iter()
        .enumerate()
        .find(|(i, _)| !matings.iter().any(|m| m.child.part == *i))
        .map(|(i, _)| i);
    let parts = b
        .parts
        .iter()
        .enumerate()
        .map(|(i, (name, k))| {
            let c = &b.catalog[*k];
            let grasp = c
                .grasps
                .iter()
                .position(|(n, _)| n == "default_grasp")
                .unwrap_or(0);
            PartDoc {
                name: name.clone(),
                grounded: Some(i) == grounded,
                pose: PoseDoc::from_isometry(&poses[i].unwrap_or_else(Isometry3::identity)),
                initial_pose: side.initial_poses.get(name).cloned(),
                grasp: c.grasps.get(grasp).map(|g| PoseDoc::from_isometry(&g.1)),
                alternative_grasps: c
                    .grasps
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != grasp)
                    .map(|(_, g)| PoseDoc::from_isometry(&g.1))
                    .collect(),
                shape: c.mesh.as_ref().map(|m| ShapeDoc {
                    r#box: None,
                    cylinder: None,
                    mesh: Some(MeshShapeDoc {
                        path: m.clone(),
                        unit: LengthUnit::Mm,
                    }),
                    pose: (c.mesh_pose != Isometry3::identity())
                        .then(|| PoseDoc::from_isometry(&c.mesh_pose)),
                }),
                primitives: (c.primitives.iter())
                    .chain(side.primitives.get(&c.name).into_iter().flatten())
                    .cloned()
                    .collect(),
                mass: side.masses.get(name).copied(),
                center_of_mass: None,
                inertia: None,
                bounding_box: None,
            }
        })
        .collect();
    let mut used: HashMap<String, usize> = HashMap::new();
    let relations = matings
        .iter()
        .map(|m| {
            let component = b.parts[m.child.part].0.replace(':', "-");
            let component = component
                .strip_suffix("-1")
                .unwrap_or(&component)
                .to_string();
            let name = m.name.clone().unwrap_or_else(|| {
                let base = format!("{}:{component}", capitalised(&m.kind));
                let k = used.entry(base.clone()).or_default();
                *k += 1;
                if *k == 1 {
                    base
                } else {
                    format!("{base}-{k}")
                }
            });
            // The child moves along its frame's X axis (o2ac convention: hole frames point into
            // the hole, tip frames out of the tip, and mating flips one onto the other).
            let axis_parent = (m.parent.pose * m.offset).rotation * Vector3::x();
            let axis_child = m.child.pose.rotation * Vector3::x();
            let shift = m
                .original
                .map_or(Isometry3::identity(), |o| m.offset * o.inverse());
            let mut parent_point = Point3::from((m.parent.pose * shift).translation.vector);
            let mut parent_normal = -axis_parent;
            let mut parent = m.parent.part;
            if let Some(q) = m.relation_parent {
                // Express the placing frame's surface in the relation parent's frame.
                let id = Isometry3::identity();
                let to_q = poses[q].unwrap_or(id).inverse() * poses[parent].unwrap_or(id);
                parent_point = to_q * parent_point;
                parent_normal = to_q.rotation * parent_normal;
                parent = q;
            }
            RelationDoc {
                name,
                kind: m.kind.clone(),
                child: b.parts[m.child.part].0.clone(),
                parent: b.parts[parent].0.clone(),
                child_surface: surface(Point3::from(m.child.pose.translation.vector), axis_child),
                parent_surface: surface(parent_point, parent_normal),
                distance: None,
                inside: m.inside,
            }
        })
        .collect();
    Document {
        flexasm: FORMAT_TAG.into(),
        name: side.name.clone(),
        label: side.label.clone(),
        length_unit: LengthUnit::M,
        contact_tolerance: side.contact_tolerance,
        contacts: side.contacts,
        plan_strategy: PlanStrategy::General,
        density: side.density,
        parts,
        relations,
        snapshots: side.snapshots.clone(),
    }
}
