//! Pushing a part home: a part that no grasp can hold at its final pose — it ends flush inside
//! its parent, as the switch's pin inside the case, and pads around it would be in the parent —
//! is inserted as far as the hand can take it, let go there in its seat, and pushed the rest of
//! the way by the tips of the closed pads along the insertion axis.
//!
//! The hand is empty after such an insertion: the plan's Release of the part, which must be the
//! arm's next skill, is done by then ([`crate::backend::Observation::released`]).

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::skills::{PLANNER_MARGIN, SLOW};
use super::RapierBackend;
use crate::backend::Failure;
use crate::interpret::SkillKind;
use crate::kinematics::poses::{self, PartFrames};
use crate::model::RelationKind;

/// Steps of the distance short of its place at which a part may be let go to be pushed home,
/// metres: the least that frees the hand is used.
const PUSH_STEP: f64 = 0.0025;

/// How much of a pushed part stays in its guide where it is let go, at least, metres (the
/// switch's pin let go 15 mm short has 5 mm in the case's side wall).
const PUSH_GUIDED: f64 = 0.004;

/// How far behind the part's trailing face the closed pads start their push, metres.
const PUSH_BACK: f64 = 0.02;

/// Turns of the closed pads about the insertion axis tried for the push.
const PUSH_TURNS: usize = 4;

impl RapierBackend<'_> {
    /// `then` judged with only grasps that hold the part where it ends
    /// ([`super::partners::Hypothesis::held_home`]).
    pub(super) fn held_home<T>(&self, then: impl FnOnce(&Self) -> T) -> T {
        self.hypothesis.held_home.set(true);
        let out = then(self);
        self.hypothesis.held_home.set(false);
        out
    }

    /// Whether part `k`'s first insertion may end with a push: a plain insertion (no screw)
    /// onto a part in its place, of a part nothing is put onto afterwards (the hand lets go of
    /// it early), that the plan lets go of right after.
    pub(super) fn pushable(&self, k: usize) -> bool {
        let Some((parent, _)) = self.first_parent(k) else {
            return false;
        };
        let plain = self.relation_either(k, parent).is_some_and(|r| {
            let r = &self.asm.relations[r];
            r.kind == RelationKind::Insert && !r.screw
        });
        let bears = (self.asm.relations.iter()).any(|r| r.parent == k && r.child != parent);
        plain
            && !bears
            && self.partner.onto_in_air.get(k).copied().flatten().is_none()
            && self.released_next(k)
    }

    /// How far short of `target` (its place) arm `arm` lets go of part `k` to push it home,
    /// holding it as `flange_for` says (part pose to flange): where the hand does not fit at
    /// `target` even with the other arm gone, and a push can finish the insertion.
    pub(super) fn push_short(
        &self,
        arm: usize,
        k: usize,
        target: &Isometry3<f64>,
        flange_for: &impl Fn(&Isometry3<f64>) -> Isometry3<f64>,
    ) -> Option<f64> {
        if !self.pushable(k) {
            return None;
        }
        let names: Vec<&str> = (self.group(k).into_iter())
            .map(|j| self.asm.parts[j].name.as_str())
            .collect();
        let free =
            |b: &Self, pose: &Isometry3<f64>| b.ik_free(arm, &flange_for(pose), &names).is_ok();
        if free(self, target) || self.with_other_arm_gone(arm, |b| free(b, target)) {
            return None;
        }
        self.push_distance(arm, k, target, |short| free(self, short))
    }

    /// Whether the skill after part `k`'s first insertion by the same arm is its Release.
    fn released_next(&self, k: usize) -> bool {
        let name = self.asm.parts[k].name.as_str();
        let skills = &self.sequence.skills;
        let first = skills
            .iter()
            .position(|s| s.kind == SkillKind::Insert && s.moved() == Some(name));
        first.is_some_and(|i| {
            let arm = &skills[i].arm_name;
            (skills[i + 1..].iter())
                .find(|s| &s.arm_name == arm)
                .is_some_and(|s| {
                    s.kind == SkillKind::Release && !s.removal && s.moved() == Some(name)
                })
        })
    }

    /// How far short of `goal` (its place, world) part `k` is let go to be pushed home by arm
    /// `arm`: the least step at which `hand_fits` (whether the hand holding it fits with the
    /// part at a pose) holds and the push is clear, with enough of the part still guided.
    /// `None` where none is.
    pub(super) fn push_distance(
        &self,
        arm: usize,
        k: usize,
        goal: &Isometry3<f64>,
        hand_fits: impl Fn(&Isometry3<f64>) -> bool,
    ) -> Option<f64> {
        let axis = self.push_axis(k)?;
        let most = self.extent_along(k, goal, &axis) - PUSH_GUIDED;
        let steps = (most / PUSH_STEP).floor() as usize;
        (1..=steps).map(|i| i as f64 * PUSH_STEP).find(|&d| {
            let short = Translation3::from(-axis * d) * goal;
            hand_fits(&short) && self.push_turn(arm, k, goal, &axis, d).is_some()
        })
    }

    /// The direction (world) of part `k`'s first insertion, with its parent where it will be
    /// then (the cell may not be built yet: kitting turns are chosen before).
    fn push_axis(&self, k: usize) -> Option<Vector3<f64>> {
        let (parent, at) = self.first_parent(k)?;
        let local = self.insertion_axis_local(k, parent, self.snapshot)?;
        Some(at.rotation * local.into_inner())
    }

    /// The length of part `k` at `pose` along `axis` (world), from its bounding box.
    fn extent_along(&self, k: usize, pose: &Isometry3<f64>, axis: &Vector3<f64>) -> f64 {
        let Some(b) = self.asm.parts[k].bounding_box else {
            return 0.0;
        };
        let local = pose.rotation.inverse() * axis;
        (b.max - b.min).zip_map(&local, |s, a| s * a.abs()).sum()
    }

    /// The flange pose that puts the tips of the closed pads `back` metres behind the trailing
    /// face of part `k` at `pose`, approaching along `axis` (world), the pads turned `turn`
    /// quarter turns about it.
    fn push_flange(
        &self,
        k: usize,
        pose: &Isometry3<f64>,
        axis: &Vector3<f64>,
        turn: usize,
        back: f64,
    ) -> Option<Isometry3<f64>> {
        let p = &self.asm.parts[k];
        let b = p.bounding_box?;
        let local = pose.rotation.inverse() * axis;
        let centre = Point3::from((b.min.coords + b.max.coords) / 2.0);
        let half = self.extent_along(k, pose, axis) / 2.0;
        let face = centre - local * (half + back);
        // The grasp frame: the gripper comes from its +Z, here back along the axis.
        let z = -local;
        let across = if z.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let x = (across - z * across.dot(&z)).normalize();
        let basis = Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]);
        let quarter = std::f64::consts::FRAC_PI_2 * turn as f64;
        let turned = UnitQuaternion::from_rotation_matrix(&basis)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), quarter);
        let frames = PartFrames::new(p, &self.analysis.parts[k]);
        let com = Translation3::from(p.center_of_mass.coords);
        let grasp = com.inverse() * Isometry3::from_parts(Translation3::from(face.coords), turned);
        let e = poses::grasp_target(pose, &frames.with_grasp(grasp));
        Some(poses::flange_target(&e, self.options.gripper.tcp))
    }

    /// The first turn of the closed pads at which arm `arm` pushes part `k` from `d` short of
    /// `goal` home, collision-free: from behind it, along the axis, to just short of touching
    /// the parent (the last planner margin is the push's own contact).
    fn push_turn(
        &self,
        arm: usize,
        k: usize,
        goal: &Isometry3<f64>,
        axis: &Vector3<f64>,
        d: f64,
    ) -> Option<usize> {
        let name = [self.asm.parts[k].name.as_str()];
        let short = Translation3::from(-axis * d) * goal;
        let scene = self.collision_scene(arm, Some(0.0));
        (0..PUSH_TURNS).find(|&turn| {
            let start = self.push_flange(k, &short, axis, turn, PUSH_BACK);
            let end = self.push_flange(k, goal, axis, turn, PLANNER_MARGIN + 1e-3);
            let (Some(start), Some(end)) = (start, end) else {
                return false;
            };
            self.ik_free_opening(arm, &start, &name, Some(0.0)).is_ok()
                && self.ik_free_opening(arm, &end, &name, Some(0.0)).is_ok()
                && (scene.world)
                    .hand_sweep(arm, &start, &end, &name, 2e-3)
                    .is_ok()
        })
    }

    /// With part `k` held `d` short of `goal` (its place on `onto`): seated there, free only
    /// along its axis, the hand lets go, opens and backs off, closes, and pushes it home with the
    /// pads' tips; there it is secured as its relation says, and the hand backs off and goes
    /// home, as after a Release.
    pub(super) fn push_home(
        &mut self,
        arm: usize,
        k: usize,
        onto: usize,
        goal: &Isometry3<f64>,
        d: f64,
    ) -> Result<(), Failure> {
        let axis = self.insertion_axis(k, onto).into_inner();
        let turn = self.push_turn(arm, k, goal, &axis, d).ok_or_else(|| {
            Failure::Collision(format!(
                "no push of {} home from {:.1} mm short is clear of the cell",
                self.asm.parts[k].name,
                d * 1e3
            ))
        })?;
        // Guided by its hole on the way: seated where it is let go, free along the axis.
        let relative = self.relative(k, onto);
        let out =
            -(self.insertion_axis_local(k, onto, self.snapshot)).unwrap_or(-Vector3::z_axis());
        let load = (self.group(k).iter())
            .filter_map(|&j| self.world.as_ref()?.mass(j))
            .sum();
        let guide = self.world()?.seat(onto, k, &relative, &out, load);
        if let Some(g) = guide {
            self.world()?.move_seat(g, d);
        }
        self.ease_grip(arm)?;
        self.world()?.let_go(arm);
        self.open_gently(arm)?;
        self.back_off(arm)?;
        self.world()?.set_opening(arm, 0.0);
        self.settle(0.3)?;
        let short = Translation3::from(-axis * d) * goal;
        let start = self.push_flange(k, &short, &axis, turn, PUSH_BACK);
        let end = self.push_flange(k, goal, &axis, turn, 0.0);
        let (Some(start), Some(end)) = (start, end) else {
            return Err(Failure::Invalid("a part without geometry".into()));
        };
        self.move_to(arm, &start)?;
        self.move_straight(arm, &end, SLOW)?;
        if super::tracing() {
            let seen = self.world()?.pose(k).unwrap_or(short);
            let (moved, turned) = crate::kinematics::pose_error(&seen, goal);
            eprintln!(
                "pushed {} home from {:.1} mm short: {:.2} mm, {:.2}° off before it is secured",
                self.asm.parts[k].name,
                d * 1e3,
                moved * 1e3,
                turned.to_degrees()
            );
        }
        // Home: held as its relation says from here (a press fit fixed, a filled hole seated).
        if let Some(g) = guide {
            self.world()?.detach(g);
        }
        self.secure(k, onto, false)?;
        self.settle(0.2)?;
        self.back_off_along(arm, &-axis)?;
        self.world()?.rest_on(k, onto);
        self.pushed = Some(k);
        self.findings.push(format!(
            "{} let go {:.1} mm short of its place by the {} arm and pushed home with the closed pads: no grasp holds it where it ends",
            self.asm.parts[k].name,
            d * 1e3,
            self.arms[arm].name
        ));
        let home = self.arms[arm].home;
        self.move_joints(arm, &home)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::with_backend;
    use super::*;

    #[test]
    fn the_closed_pads_push_the_switch_pin_by_its_trailing_face_along_its_axis() {
        with_backend("fixtures/thesis/switch.json", |b, part| {
            let (pin, baton) = (part("Pin:1"), part("Baton:1"));
            // The pin goes in last and is let go right after; the baton bears the pin.
            assert!(b.pushable(pin));
            assert!(!b.pushable(baton));
            let goal = b.insertion_goal(pin);
            let axis = b.push_axis(pin).unwrap();
            // Along the pin's own axis (its frame's Z).
            assert!(
                (goal.rotation * Vector3::z() - axis).norm() < 1e-9,
                "{axis}"
            );
            // 20 mm long along its axis, its frame at its middle.
            let length = b.extent_along(pin, &goal, &axis);
            assert!((length - 0.02).abs() < 1e-6, "{length}");
            let tcp = b.options.gripper.tcp;
            for turn in 0..PUSH_TURNS {
                let flange = b.push_flange(pin, &goal, &axis, turn, 0.0).unwrap();
                let e = poses::end_effector_of(&flange, tcp);
                // The tool centre point on the trailing face's centre, approaching along the axis.
                let face = goal.translation.vector - axis * 0.01;
                assert!((e.translation.vector - face).norm() < 1e-9, "{e}");
                assert!((e.rotation * Vector3::x() - axis).norm() < 1e-9, "{e}");
                // Backed off: the same, `back` behind it.
                let back = b.push_flange(pin, &goal, &axis, turn, 0.02).unwrap();
                let e2 = poses::end_effector_of(&back, tcp);
                let behind = face - axis * 0.02;
                assert!((e2.translation.vector - behind).norm() < 1e-9, "{e2}");
            }
        });
    }
}
