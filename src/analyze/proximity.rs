//! The exact contact matrix: two parts touch when their shapes (triangle meshes or primitives)
//! come within the tolerance of each other at their final poses (parry3d distance queries).
//!
//! parry's tolerances are absolute and tuned for metre-sized bodies; millimetre features (a
//! 0.15 mm gap between a boss and its hole) fall below them in metres, and false contacts
//! appear. Shapes are therefore handed to parry in millimetres ([`PARRY_SCALE`]).
//!
//! The bounding-box heuristic ([`super::contacts_bbox`]) prefilters the pairs, so only parts
//! whose grown boxes overlap are measured; a part with no shape keeps the heuristic's verdict.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Rot3, Vector};
use parry3d::shape::{Cuboid, Cylinder, Shape as ParryShape};

use super::contacts_bbox;
use crate::model::{Assembly, Part, Shape};

/// Parry units per metre: parry works in millimetres here.
pub const PARRY_SCALE: f64 = 1000.0;

/// A part's collision shape and where it sits in the part frame.
pub struct Collider<'a> {
    owned: Option<Box<dyn ParryShape>>,
    borrowed: Option<&'a dyn ParryShape>,
    /// Placement of the shape in the part frame.
    pub local: Isometry3<f64>,
}

impl Collider<'_> {
    /// The parry shape.
    pub fn shape(&self) -> &dyn ParryShape {
        match (&self.owned, self.borrowed) {
            (Some(s), _) => s.as_ref(),
            (None, Some(s)) => s,
            (None, None) => unreachable!("a collider always holds a shape"),
        }
    }

    /// The shape's pose when its part is at `part_pose`.
    pub fn world(&self, part_pose: &Isometry3<f64>) -> Pose {
        to_pose(&(part_pose * self.local))
    }
}

/// The collision shape of a part (`None` when it has no geometry or parry rejects its mesh).
pub fn collider(part: &Part) -> Option<Collider<'_>> {
    match part.shape.as_ref()? {
        Shape::Box { size, pose } => Some(Collider {
            owned: Some(Box::new(Cuboid::new(to_vector(&(size / 2.0))))),
            borrowed: None,
            local: *pose,
        }),
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => Some(Collider {
            owned: Some(Box::new(Cylinder::new(
                (*height / 2.0 * PARRY_SCALE) as f32,
                (*radius * PARRY_SCALE) as f32,
            ))),
            borrowed: None,
            // parry's cylinders run along Y, ours along Z.
            local: pose
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        }),
        Shape::Mesh { mesh, .. } => Some(Collider {
            owned: None,
            borrowed: Some(mesh.collider()? as &dyn ParryShape),
            local: Isometry3::identity(),
        }),
    }
}

/// Part pairs `(i, j)`, `i < j`, of `parts` whose shapes are within `tolerance` at their final
/// poses, sorted.
///
/// A deformable part (the child of a multi-contact `_G` relation, e.g. a belt) has no
/// meaningful rest shape: its contacts are the parents of its group relations.
pub fn contacts_exact(asm: &Assembly, parts: &[usize], tolerance: f64) -> Vec<(usize, usize)> {
    let colliders: Vec<Option<Collider>> = asm.parts.iter().map(collider).collect();
    let deformable: Vec<bool> = (0..asm.parts.len())
        .map(|i| {
            asm.relations
                .iter()
                .any(|r| r.child == i && r.group.is_some())
        })
        .collect();
    let mut out: Vec<(usize, usize)> = asm
        .relations
        .iter()
        .filter(|r| r.group.is_some() && parts.contains(&r.child) && parts.contains(&r.parent))
        .map(|r| (r.child.min(r.parent), r.child.max(r.parent)))
        .collect();
    out.extend(
        contacts_bbox(asm, parts, tolerance)
            .into_iter()
            .filter(|&(i, j)| !deformable[i] && !deformable[j])
            .filter(|&(i, j)| match (&colliders[i], &colliders[j]) {
                (Some(a), Some(b)) => {
                    let pa = a.world(&asm.parts[i].pose);
                    let pb = b.world(&asm.parts[j].pose);
                    match parry3d::query::distance(&pa, a.shape(), &pb, b.shape()) {
                        Ok(d) => d.distance as f64 / PARRY_SCALE <= tolerance,
                        Err(_) => true,
                    }
                }
                _ => true,
            }),
    );
    out.sort_unstable();
    out.dedup();
    out
}

/// A nalgebra pose (metres) as parry's single-precision pose (millimetres).
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        to_vector(&iso.translation.vector),
        Rot3::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A nalgebra vector (metres) as parry's single-precision vector (millimetres).
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    let v = v * PARRY_SCALE;
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}
