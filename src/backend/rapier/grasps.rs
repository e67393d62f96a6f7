//! Choosing a grasp: the document's grasp poses and their symmetric equivalents, judged by
//! whether the arm can take the part from where it lies *and* put it in place afterwards.
//!
//! A grasp fixes the gripper's approach in the part frame, so it also fixes how the arm must
//! hold the part at its final pose: a grasp that is easy in the tray can need a posture that
//! collides with the other arm at the assembly. A parallel gripper is symmetric about its
//! approach axis (half a turn about it is the same grasp), and a box or cylinder is symmetric
//! about its centre, so every grasp has equivalents; the first one that is reachable and
//! collision-free both now and at the final pose is used.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::RapierBackend;
use crate::kinematics::poses::{self, PartFrames};
use crate::model::Shape;

/// The shape's symmetries (part frame): turns about its centre that map it onto itself.
fn symmetries(shape: Option<&Shape>) -> Vec<Isometry3<f64>> {
    let turns: Vec<UnitQuaternion<f64>> = match shape {
        Some(Shape::Box { .. }) => vec![
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
        ],
        Some(Shape::Cylinder { .. }) => vec![
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -FRAC_PI_2),
        ],
        _ => Vec::new(),
    };
    let centre = match shape {
        Some(Shape::Box { pose, .. }) | Some(Shape::Cylinder { pose, .. }) => *pose,
        _ => Isometry3::identity(),
    };
    turns
        .into_iter()
        .map(|t| centre * t * centre.inverse())
        .collect()
}

/// The turn that points grasp `g` (about the centre of mass, part axes) straight up: the part
/// lies in its tray so that the gripper comes from above.
fn upright(g: &Isometry3<f64>) -> UnitQuaternion<f64> {
    let z = g.rotation * Vector3::z();
    UnitQuaternion::rotation_between(&z, &Vector3::z())
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI))
}

impl RapierBackend<'_> {
    /// Per part, the kitting orientation for the grasp its picker arm will use: the candidate
    /// that holds the part most naturally at its final pose (pointing away from the arm's base)
    /// with the arm reaching that pose, turned upright. `None` where there is no picker or no
    /// candidate is reachable (the document's or the default orientation is kept).
    pub(super) fn kitting_turns(
        &self,
        pickers: &[Option<usize>],
    ) -> Vec<Option<UnitQuaternion<f64>>> {
        let tcp = self.options.gripper.tcp;
        (0..self.asm.parts.len())
            .map(|k| {
                let arm = pickers.get(k).copied().flatten()?;
                let a = self.arms.get(arm)?;
                let p = &self.asm.parts[k];
                let frames = PartFrames::new(p, &self.analysis.parts[k]);
                let final_pose = self.cell.final_pose(p);
                let base = a.base.translation.vector;
                self.grasp_candidates(k)
                    .into_iter()
                    .filter_map(|g| {
                        let e = poses::grasp_target(&final_pose, &frames.with_grasp(g));
                        let flange = poses::flange_target(&e, tcp);
                        a.selection.half_ranges?;
                        crate::kinematics::Ur::UR5
                            .nearest(&(a.base.inverse() * flange), &a.home, &a.selection)
                            .ok()?;
                        let approach = e.rotation * Vector3::x();
                        let towards = (e.translation.vector - base).normalize();
                        Some((approach.dot(&towards), g))
                    })
                    .max_by(|x, y| x.0.total_cmp(&y.0))
                    .map(|(_, g)| upright(&g))
            })
            .collect()
    }

    /// Every grasp of part `k` (relative to its centre of mass): the preferred one first, the
    /// alternatives, their symmetric images, each also turned half a turn about its approach.
    fn grasp_candidates(&self, k: usize) -> Vec<Isometry3<f64>> {
        let p = &self.asm.parts[k];
        let g = &self.analysis.parts[k];
        let com = Translation3::from(p.center_of_mass.coords);
        let mut given = vec![g.grasp_about_com];
        given.extend(g.alternative_grasps_about_com.iter().copied());
        let mut out = Vec::new();
        let flip = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI);
        let images: Vec<Isometry3<f64>> = std::iter::once(Isometry3::identity())
            .chain(symmetries(p.shape.as_ref()))
            .collect();
        for grasp in given {
            for s in &images {
                // The grasp in the part frame, mapped by the symmetry, back about the COM.
                let image = com.inverse() * s * com * grasp;
                out.push(image);
                out.push(image * flip);
            }
        }
        out
    }

    /// The grasp frames for arm `arm` to take part `k` lying at `pose`: the first candidate that
    /// approaches from above (within 60° of straight down), is reachable without collision at
    /// the grasp and at the part's final pose; failing that, the first that approaches from
    /// above and is reachable now; failing that, the preferred grasp.
    pub(super) fn choose_grasp(&self, arm: usize, k: usize, pose: &Isometry3<f64>) -> PartFrames {
        let p = &self.asm.parts[k];
        let frames = PartFrames::new(p, &self.analysis.parts[k]);
        let tcp = self.options.gripper.tcp;
        let final_pose = self.cell.final_pose(p);
        let from_above = |g: &Isometry3<f64>| {
            let approach = pose.rotation * g.rotation * -Vector3::z();
            approach.dot(&-Vector3::z()) >= 0.5
        };
        // Now: the pre-contact pose (the straight approach from it is the grasp's own sweep).
        let now = |f: &PartFrames| {
            poses::grasp_approach(pose, f, super::skills::MARGIN).is_ok_and(|a| {
                let flange = poses::flange_target(&a.distant, tcp);
                self.ik_free(arm, &flange, &[p.name.as_str()]).is_ok()
            })
        };
        // At the final pose: the hand around the part, clear of all but the parts it mates.
        let mut mates: Vec<&str> = vec![p.name.as_str()];
        for r in self
            .asm
            .relations
            .iter()
            .filter(|r| r.child == k || r.parent == k)
        {
            mates.push(self.asm.parts[r.parent].name.as_str());
            mates.push(self.asm.parts[r.child].name.as_str());
        }
        let then = |f: &PartFrames| {
            let exact = poses::grasp_target(&final_pose, f);
            self.ik_free(arm, &poses::flange_target(&exact, tcp), &mates)
                .is_ok()
        };
        // How naturally the arm holds the part at its final pose: the gripper pointing away
        // from the arm's base (reaching out, not back towards itself).
        let base = self.arms[arm].base.translation.vector;
        let outward = |f: &PartFrames| {
            let e = poses::grasp_target(&final_pose, f);
            let approach = e.rotation * Vector3::x();
            let towards = (e.translation.vector - base).normalize();
            approach.dot(&towards)
        };
        let mut fallback = None;
        let mut best: Option<(f64, PartFrames)> = None;
        for g in self.grasp_candidates(k) {
            if !from_above(&g) {
                continue;
            }
            let f = frames.with_grasp(g);
            if !now(&f) {
                continue;
            }
            fallback.get_or_insert(f);
            if then(&f) {
                let score = outward(&f);
                if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
                    best = Some((score, f));
                }
            }
        }
        best.map(|(_, f)| f).or(fallback).unwrap_or(frames)
    }
}
