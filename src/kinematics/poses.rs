//! The transformation chain of Sec. 7.3: end-effector poses for grasping (Eq. 7.1) and inserting
//! (Eq. 7.2) with the fixed rotation F (Eq. 7.3), the pre-contact ("distant") pose (Eq. 7.4–7.8),
//! and the flange pose the inverse kinematics needs.
//!
//! Composition is nalgebra's: `a * b` is "b expressed in a", applied right to left to points.
//! The thesis prints its products in another order (`E = T_G · T · F`); `docs/kinematics.md`
//! explains the reading chosen here. The end-effector frame `E` is the thesis's (ROS `ee_link`
//! style): its X axis points along the gripper's approach, into the part. [`flange_target`]
//! turns it into the DH flange frame of [`super::Ur`] (Z out of the flange).
//!
//! The model-level functions take the model's types: a part frame pose (`Part::pose`, a kitting
//! pose or an observed one), [`PartFrames`] built from `Part` and `PartGeometry`, and
//! [`RelationGeometry`] for the child-in-parent transform and the insertion axis.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

use crate::analyze::{PartGeometry, RelationGeometry};
use crate::model::{Aabb, Part};

/// Eq. 7.3: the fixed rotation `F = (w, x, y, z) = (√½, 0, √½, 0)`, +90° about Y. Applied in the
/// grasp frame it turns the grasp's approach (−Z, Sec. 5.1.1.1: the gripper comes from `Z → ∞`)
/// into the end effector's X axis.
pub fn fixed_rotation() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2, 0.0))
}

/// Eq. 7.1, grasping: `E = T · T_G · F` for a part whose (centre-of-mass) frame is at `t` in the
/// world and whose grasp pose relative to it is `t_g`.
pub fn grasp_end_effector(t: &Isometry3<f64>, t_g: &Isometry3<f64>) -> Isometry3<f64> {
    t * t_g * fixed_rotation()
}

/// Eq. 7.2, inserting: `E = O · R · T_G · F` for a parent at `o` in the world, the child's pose
/// `r` in the parent's frame and the child's grasp `t_g` relative to the child: the gripper pose
/// that holds the child at its assembled pose. (Eq. 7.1 at the child's target pose `O · R`.)
pub fn insert_end_effector(
    o: &Isometry3<f64>,
    r: &Isometry3<f64>,
    t_g: &Isometry3<f64>,
) -> Isometry3<f64> {
    grasp_end_effector(&(o * r), t_g)
}

/// Eq. 7.5–7.8: the unit direction `D̂ = D / ‖D‖`, `D = k(O_E ⊗ Q ⊗ O_E*)` with the pure
/// quaternion `Q = (0, −1, 0, 0)`: the end effector's −X axis, pointing back out of the part
/// (the grasp's +Z). The thesis prints `Q* · O_E · Q`; rotating the vector `Q` by `O_E` is the
/// sandwich `O_E · Q · O_E*`, which is what we compute.
pub fn retreat_direction(e: &Isometry3<f64>) -> Unit<Vector3<f64>> {
    let o = e.rotation.quaternion();
    let q = Quaternion::new(0.0, -1.0, 0.0, 0.0);
    let d = o * q * o.conjugate();
    // k: drop the scalar part (zero up to rounding).
    Unit::new_normalize(d.imag())
}

/// Eq. 7.4: `P_D = P_E + m · D̂` with the orientation `O_E` unchanged.
pub fn distant_pose(
    e: &Isometry3<f64>,
    direction: &Unit<Vector3<f64>>,
    distance: f64,
) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(e.translation.vector + distance * direction.into_inner()),
        e.rotation,
    )
}

/// `m_B` of Eq. 7.4: the largest distance from the centre of `bbox`, grown by `margin` on every
/// side, to one of its corners.
pub fn bounding_radius(bbox: &Aabb, margin: f64) -> f64 {
    ((bbox.max - bbox.min) / 2.0).add_scalar(margin).norm()
}

/// The end-effector → flange rotation: `F⁻¹ · Rx(π)`. With it the flange frame is the grasp frame
/// turned half a turn about its X axis: flange Z along the approach (into the part), flange X
/// along the grasp's X, the direction a parallel gripper opens (Sec. 5.1.1.1).
pub fn end_effector_to_flange() -> UnitQuaternion<f64> {
    fixed_rotation().inverse() * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

/// The flange pose (DH frame 6) that puts the gripper's tool centre point, `tcp` metres out of
/// the flange along its Z axis, at the end-effector pose `e`.
pub fn flange_target(e: &Isometry3<f64>, tcp: f64) -> Isometry3<f64> {
    e * end_effector_to_flange() * Translation3::new(0.0, 0.0, -tcp)
}

/// The inverse of [`flange_target`]: the end-effector pose of a flange at `flange`.
pub fn end_effector_of(flange: &Isometry3<f64>, tcp: f64) -> Isometry3<f64> {
    flange * Translation3::new(0.0, 0.0, tcp) * end_effector_to_flange().inverse()
}

/// What the chain needs about one part, from the model and the analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartFrames {
    /// Centre of mass in the part frame (`Part::center_of_mass`).
    pub center_of_mass: Point3<f64>,
    /// The grasp in use, relative to the centre of mass in part axes
    /// (`PartGeometry::grasp_about_com` or one of the alternatives).
    pub grasp_about_com: Isometry3<f64>,
    /// Bounding box about the centre of mass in part axes (`PartGeometry::bbox_about_com`).
    pub bbox_about_com: Option<Aabb>,
    /// A cylinder primitive's axis (part axes), radius and half length: its width across any
    /// direction is known exactly (its box's diagonal would open a gripper too wide).
    pub cylinder: Option<(Vector3<f64>, f64, f64)>,
}

impl PartFrames {
    /// The frames of `part` with its preferred grasp.
    pub fn new(part: &Part, geometry: &PartGeometry) -> PartFrames {
        PartFrames {
            center_of_mass: part.center_of_mass,
            grasp_about_com: geometry.grasp_about_com,
            bbox_about_com: geometry.bbox_about_com,
            cylinder: match &part.shape {
                Some(crate::model::Shape::Cylinder {
                    radius,
                    height,
                    pose,
                }) => Some((pose.rotation * Vector3::z(), *radius, height / 2.0)),
                _ => None,
            },
        }
    }

    /// The same part with another grasp (relative to the centre of mass).
    pub fn with_grasp(self, grasp_about_com: Isometry3<f64>) -> PartFrames {
        PartFrames {
            grasp_about_com,
            ..self
        }
    }

    /// The centre-of-mass frame (part axes) of a part whose part frame is at `part_pose`: the
    /// frame `T` of Eq. 7.1 (Sec. 5.1: relative transforms refer to the centre of mass).
    pub fn com_pose(&self, part_pose: &Isometry3<f64>) -> Isometry3<f64> {
        part_pose * Translation3::from(self.center_of_mass.coords)
    }

    /// The grasp in the part frame (`Part::grasp` for the preferred grasp).
    pub fn grasp_in_part(&self) -> Isometry3<f64> {
        Translation3::from(self.center_of_mass.coords) * self.grasp_about_com
    }

    /// The world corners of the bounding box grown by `margin`, for a part at `part_pose`.
    fn corners(&self, part_pose: &Isometry3<f64>, margin: f64) -> Option<[Point3<f64>; 8]> {
        let b = self.bbox_about_com?;
        let (lo, hi) = (
            b.min.coords.add_scalar(-margin),
            b.max.coords.add_scalar(margin),
        );
        let com = self.com_pose(part_pose);
        Some(std::array::from_fn(|k| {
            let pick = |axis: usize| {
                if k >> axis & 1 == 0 {
                    lo[axis]
                } else {
                    hi[axis]
                }
            };
            com * Point3::new(pick(0), pick(1), pick(2))
        }))
    }
}

/// Why an approach could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// A part the distance depends on has no bounding box.
    #[error("the {0} has no bounding box, so no pre-contact pose outside it can be computed")]
    NoBoundingBox(&'static str),
    /// A pose, margin or axis is not finite, or the margin is negative.
    #[error("non-finite pose or axis, or negative margin")]
    Invalid,
}

/// A pre-contact pose and the straight, constant-orientation move from it to the exact pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// The pre-contact ("distant") end-effector pose: outside the grown bounding box.
    pub distant: Isometry3<f64>,
    /// The exact end-effector pose (Eq. 7.1 or 7.2).
    pub exact: Isometry3<f64>,
    /// Unit direction from the exact to the distant pose (the retreat); approach is its inverse.
    pub direction: Unit<Vector3<f64>>,
    /// Length of the move, metres.
    pub distance: f64,
}

/// Eq. 7.1 for a part whose part frame is at `part_pose`, with its grasp from `part`.
pub fn grasp_target(part_pose: &Isometry3<f64>, part: &PartFrames) -> Isometry3<f64> {
    grasp_end_effector(&part.com_pose(part_pose), &part.grasp_about_com)
}

/// Eq. 7.2 for `relation` (child-in-parent transform between part frames) with the parent's part
/// frame at `parent_pose` and the child's grasp from `child`. The centre-of-mass offsets of
/// Sec. 5.1 cancel: `O_com · R_com · T_G = parent_pose · R · grasp_in_part`.
pub fn insert_target(
    parent_pose: &Isometry3<f64>,
    relation: &RelationGeometry,
    child: &PartFrames,
) -> Isometry3<f64> {
    insert_end_effector(parent_pose, &relation.transform, &child.grasp_in_part())
}

/// Grasping with a pre-contact pose (Eq. 7.4–7.8): the gripper retreats along the grasp's
/// approach axis (`D̂` of Eq. 7.5) until its tool centre point lies on the far side of the plane,
/// normal to `D̂`, that bounds the part's box grown by `margin`; at least `margin`.
pub fn grasp_approach(
    part_pose: &Isometry3<f64>,
    part: &PartFrames,
    margin: f64,
) -> Result<Approach, PoseError> {
    check(part_pose, margin)?;
    let exact = grasp_target(part_pose, part);
    let direction = retreat_direction(&exact);
    let corners = part
        .corners(part_pose, margin)
        .ok_or(PoseError::NoBoundingBox("grasped part"))?;
    let p = exact.translation.vector;
    let beyond = corners
        .iter()
        .map(|c| (c.coords - p).dot(&direction))
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(approach(exact, direction, beyond.max(margin)))
}

/// Inserting with a pre-contact pose: the gripper, holding the child at its assembled pose,
/// retreats against the insertion axis (`RelationGeometry::insertion_axis`, turned into the
/// world by the parent's pose) until the child's box is separated from the parent's box grown by
/// `margin` by a plane normal to the axis; at least `margin`.
pub fn insert_approach(
    parent_pose: &Isometry3<f64>,
    parent: &PartFrames,
    relation: &RelationGeometry,
    child: &PartFrames,
    margin: f64,
) -> Result<Approach, PoseError> {
    check(parent_pose, margin)?;
    let exact = insert_target(parent_pose, relation, child);
    let axis = parent_pose.rotation * relation.insertion_axis.into_inner();
    if !axis.iter().all(|v| v.is_finite()) || axis.norm() < 0.5 {
        return Err(PoseError::Invalid);
    }
    let direction = Unit::new_normalize(-axis);
    let along = |c: &Point3<f64>| c.coords.dot(&direction);
    let parent_top = parent
        .corners(parent_pose, margin)
        .ok_or(PoseError::NoBoundingBox("parent"))?
        .iter()
        .map(along)
        .fold(f64::NEG_INFINITY, f64::max);
    let child_bottom = child
        .corners(&(parent_pose * relation.transform), 0.0)
        .ok_or(PoseError::NoBoundingBox("inserted child"))?
        .iter()
        .map(along)
        .fold(f64::INFINITY, f64::min);
    Ok(approach(
        exact,
        direction,
        (parent_top - child_bottom).max(margin),
    ))
}

fn check(pose: &Isometry3<f64>, margin: f64) -> Result<(), PoseError> {
    let finite = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite());
    if finite && margin.is_finite() && margin >= 0.0 {
        Ok(())
    } else {
        Err(PoseError::Invalid)
    }
}

fn approach(exact: Isometry3<f64>, direction: Unit<Vector3<f64>>, distance: f64) -> Approach {
    Approach {
        distant: distant_pose(&exact, &direction, distance),
        exact,
        direction,
        distance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f_is_a_quarter_turn_about_y() {
        let f = fixed_rotation();
        let expected = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI / 2.0);
        assert!(f.angle_to(&expected) < 1e-12);
        // The grasp approach −Z becomes the end effector's X.
        assert!((f * Vector3::x() - (-Vector3::z())).norm() < 1e-15);
    }

    #[test]
    fn flange_is_the_grasp_frame_flipped_about_x() {
        let m = fixed_rotation() * end_effector_to_flange();
        let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        assert!(m.angle_to(&flip) < 1e-12);
        let e = Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.3, -0.2, 0.9));
        let back = end_effector_of(&flange_target(&e, 0.2), 0.2);
        assert!((back.translation.vector - e.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&e.rotation) < 1e-12);
    }

    #[test]
    fn bounding_radius_is_the_half_diagonal() {
        let b = Aabb {
            min: Point3::new(-1.0, -2.0, -2.0),
            max: Point3::new(1.0, 2.0, 2.0),
        };
        assert!((bounding_radius(&b, 0.0) - 3.0).abs() < 1e-15);
        assert!((bounding_radius(&b, 1.0) - (4.0f64 + 9.0 + 9.0).sqrt()).abs() < 1e-15);
    }
}
