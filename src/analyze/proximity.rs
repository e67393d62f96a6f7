//! The exact contact matrix: two parts touch when their shapes (triangle meshes or primitives)
//! come within the tolerance of each other at their final poses (parry3d distance queries).
//!
//! The bounding-box heuristic ([`super::contacts_bbox`]) prefilters the pairs, so only parts
//! whose grown boxes overlap are measured; a part with no shape keeps the heuristic's verdict.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Rot3, Vector};
use parry3d::shape::{Cuboid, Cylinder, Shape as ParryShape};

use super::contacts_bbox;
use crate::model::{Assembly, Part, Shape};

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
                (*height / 2.0) as f32,
                *radius as f32,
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
pub fn contacts_exact(asm: &Assembly, parts: &[usize], tolerance: f64) -> Vec<(usize, usize)> {
    let colliders: Vec<Option<Collider>> = asm.parts.iter().map(collider).collect();
    contacts_bbox(asm, parts, tolerance)
        .into_iter()
        .filter(|&(i, j)| match (&colliders[i], &colliders[j]) {
            (Some(a), Some(b)) => {
                let pa = a.world(&asm.parts[i].pose);
                let pb = b.world(&asm.parts[j].pose);
                match parry3d::query::distance(&pa, a.shape(), &pb, b.shape()) {
                    Ok(d) => (d.distance as f64) <= tolerance,
                    Err(_) => true,
                }
            }
            _ => true,
        })
        .collect()
}

/// A nalgebra pose as parry's single-precision pose.
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        to_vector(&iso.translation.vector),
        Rot3::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A nalgebra vector as parry's single-precision vector.
pub fn to_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}
