//! Inferred connections as relations, so that an assembly given without relations becomes
//! plannable: one relation per connection, the inferred grounded part grounded, one snapshot.

use nalgebra::{Point3, Unit, Vector3};

use super::Inference;
use crate::analyze::world_aabb;
use crate::model::{Assembly, Relation, RelationKind, Snapshot, Surface};

/// A copy of `asm` whose relations are the inferred connections.
///
/// Each relation's surfaces share one world point (the centre of the child's box) with
/// opposite normals, the parent's pointing against the insertion axis, so the analysis gives
/// back the inferred axis; the offset is explicit. The only grounded part is the inferred one,
/// and a single snapshot `inferred` holds every part and relation.
pub fn with_relations(asm: &Assembly, inference: &Inference) -> Assembly {
    let mut out = asm.clone();
    for (i, p) in out.parts.iter_mut().enumerate() {
        p.grounded = i == inference.grounded;
    }
    let mut counts = [0usize; RelationKind::ALL.len()];
    out.relations = inference
        .connections
        .iter()
        .map(|c| {
            let slot = RelationKind::ALL
                .iter()
                .position(|k| *k == c.kind)
                .unwrap_or(0);
            counts[slot] += 1;
            let name = format!("{}:{}", capitalised(c.kind.name()), counts[slot]);
            let (parent, child) = (&asm.parts[c.parent].pose, &asm.parts[c.child].pose);
            let point = world_aabb(&asm.parts[c.child])
                .map(|b| nalgebra::center(&b.min, &b.max))
                .unwrap_or(Point3::from(child.translation.vector));
            let axis = Vector3::from(c.axis);
            Relation {
                name,
                kind: c.kind,
                child: c.child,
                parent: c.parent,
                child_surface: Surface {
                    point: child.inverse_transform_point(&point),
                    normal: Unit::new_normalize(child.inverse_transform_vector(&axis)),
                },
                parent_surface: Surface {
                    point: parent.inverse_transform_point(&point),
                    normal: Unit::new_normalize(parent.inverse_transform_vector(&-axis)),
                },
                distance: Some(c.offset),
                inside: None,
                presatisfied: false,
                screw: c.kind == RelationKind::Rigid,
                group: None,
            }
        })
        .collect();
    out.snapshots = vec![Snapshot {
        name: "inferred".into(),
        parts: (0..out.parts.len()).collect(),
        relations: (0..out.relations.len()).collect(),
    }];
    out
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}
