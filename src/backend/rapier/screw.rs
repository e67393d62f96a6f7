//! Screwing: the turn about the insertion axis that advances a screw by its pitch, and the
//! move that readies the wrist for it (a UR5's last joint turns ±2π, so where it starts
//! decides whether a whole turn fits).

use std::f64::consts::TAU;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::drive::{joint_step, FLIP};
use super::skills::SLOW;
use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::{Joints, Ur};

/// Screw turns are cut into this many steps per turn.
const TURN_STEPS: usize = 24;

/// Whether `flange` holds its part along the world axis through `point` along `axis`: its Z
/// axis within 5° of it and the tool centre point `tcp` ahead of the flange within 2 mm of
/// the line (a screw held by its head's last millimetres tilts a little in the hand; fine
/// placement corrects the screw, not the hand). The sign of the last joint's turn that turns
/// the part forward about the axis, `None` otherwise.
fn coaxial(
    flange: &Isometry3<f64>,
    point: &Point3<f64>,
    axis: &Unit<Vector3<f64>>,
    tcp: f64,
) -> Option<f64> {
    let z = flange.rotation * Vector3::z();
    let along = z.dot(axis);
    let offset = flange.translation.vector + z * tcp - point.coords;
    let off_line = (offset - axis.into_inner() * offset.dot(axis)).norm();
    (along.abs() > 5f64.to_radians().cos() && off_line < 2e-3).then(|| along.signum())
}

impl RapierBackend<'_> {
    /// Unscrew: release the screw's joint and turn it back one turn, rising one pitch; it stays
    /// in the hand and is seated loosely on its parent.
    pub(super) fn unscrew(&mut self, arm: usize, k: usize, onto: usize) -> Result<(), Failure> {
        if let Some((_, joint)) = self.links.remove(&k) {
            self.world()?.detach(joint);
        }
        let axis = self.insertion_axis(k, onto);
        let point = Point3::from(
            self.world()?
                .pose(k)
                .unwrap_or_else(Isometry3::identity)
                .translation
                .vector,
        );
        self.turn(arm, &point, &axis, -1.0)?;
        self.loosened.insert(k);
        Ok(())
    }

    /// One turn of the held part about the world axis through `point` along `axis`, advancing
    /// one pitch along it (`direction` 1: screwing in; −1: back out).
    pub(super) fn turn(
        &mut self,
        arm: usize,
        point: &Point3<f64>,
        axis: &Unit<Vector3<f64>>,
        direction: f64,
    ) -> Result<(), Failure> {
        let begin = self.flange_commanded(arm);
        let pitch = self.options.pitch;
        let coaxial = coaxial(&begin, point, axis, self.options.gripper.tcp);
        let mut path = vec![self.arms[arm].q];
        // Held along the axis, the turn is the last joint's alone (about the flange's axis,
        // within 5° of the screw's): the arm only advances (near a wrist singularity the
        // inverse kinematics would share the turn out between the wrist joints and jump).
        let mut untwisted = self.arms[arm].q;
        for step in 1..=TURN_STEPS {
            let s = direction * step as f64 / TURN_STEPS as f64;
            let last = *path.last().expect("starts with the command");
            let q = match coaxial {
                Some(sign) => {
                    let advanced = Translation3::from(axis.into_inner() * s * pitch) * begin;
                    untwisted = self.ik_tracking(arm, &advanced, &untwisted)?;
                    let mut q = untwisted;
                    q[5] += sign * s * TAU;
                    q
                }
                None => {
                    let pose = Self::screwed(&begin, point, axis, s * TAU, s * pitch);
                    self.ik_tracking(arm, &pose, &last)?
                }
            };
            let jump = joint_step(&q, &last);
            if jump > FLIP || !Ur::UR5.limits.contains(&q) {
                return Err(Failure::Unreachable(format!(
                    "{} arm: the turn passes a joint limit or a singularity (a {jump:.2} rad joint step)",
                    self.arms[arm].name
                )));
            }
            path.push(q);
        }
        self.follow_smooth(arm, &path, SLOW)
    }

    /// [`Self::move_to`] before a screw's turn about the world axis through `point` along
    /// `axis`: with the wrist's last joint where the whole turn fits in its ±2π range (the
    /// same flange pose, one of the joint's two representatives).
    pub(super) fn move_to_turn(
        &mut self,
        arm: usize,
        flange: &Isometry3<f64>,
        point: &Point3<f64>,
        axis: &Unit<Vector3<f64>>,
    ) -> Result<(), Failure> {
        if super::tracing() {
            let p = flange.translation.vector;
            let name = &self.arms[arm].name;
            eprintln!(
                "move_to_turn {name} flange ({:.3} {:.3} {:.3})",
                p.x, p.y, p.z
            );
        }
        let tcp = self.options.gripper.tcp;
        // The wrist turned so that the whole turn stays within the last joint's limits.
        let fit = |b: &Self, mut q: Joints| {
            // How far the last joint turns over the whole turn: exactly one turn where the part
            // is held along the axis, else roughly, from a tenth of a radian.
            let need = match coaxial(flange, point, axis, tcp) {
                Some(sign) => Some(sign * TAU),
                None => {
                    let a_little = Self::screwed(flange, point, axis, 0.1, 0.0);
                    let t = b.ik_tracking(arm, &a_little, &q).ok();
                    t.map(|t| (t[5] - q[5]) * TAU / 0.1)
                }
            };
            if let Some(need) = need {
                let limits = Ur::UR5.limits;
                let inside = |v: f64| v >= limits.lower[5] && v <= limits.upper[5];
                let fits = |v: &f64| inside(*v) && inside(v + need);
                if let Some(v) = [q[5], q[5] - TAU, q[5] + TAU].into_iter().find(fits) {
                    q[5] = v;
                }
            }
            q
        };
        let path = self.plan_to(arm, flange, None, fit)?;
        self.follow(arm, &path, 1.0)
    }

    /// The pose of `flange` turned about the world axis through `point` along `axis` by
    /// `angle` and moved by `advance` (a screw motion).
    pub(super) fn screwed(
        pose: &Isometry3<f64>,
        point: &nalgebra::Point3<f64>,
        axis: &nalgebra::Unit<nalgebra::Vector3<f64>>,
        angle: f64,
        advance: f64,
    ) -> Isometry3<f64> {
        let turn = UnitQuaternion::from_axis_angle(axis, angle);
        let about = Translation3::from(point.coords) * turn * Translation3::from(-point.coords);
        Translation3::from(axis.into_inner() * advance) * about * pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flange_along_the_axis_turns_its_last_joint_alone() {
        let axis = Vector3::x_axis();
        let point = Point3::new(0.3, 0.0, 0.2);
        // The flange 0.2 m behind the screw, its Z along the axis: coaxial, turning +.
        let flange = Isometry3::from_parts(
            Translation3::new(0.1, 0.0, 0.2),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        );
        assert_eq!(coaxial(&flange, &point, &axis, 0.2), Some(1.0));
        // Facing the other way along the axis: the last joint turns the other way.
        let back = Isometry3::from_parts(
            Translation3::new(0.5, 0.0, 0.2),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
        );
        assert_eq!(coaxial(&back, &point, &axis, 0.2), Some(-1.0));
        // 3 mm off the line, or tilted 10°: not coaxial.
        let off = Translation3::new(0.0, 0.003, 0.0) * flange;
        assert_eq!(coaxial(&off, &point, &axis, 0.2), None);
        let tilted = flange * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.17);
        assert_eq!(coaxial(&tilted, &point, &axis, 0.2), None);
    }
}
