//! Screwing: the turn about the insertion axis that advances a screw by its pitch, and the
//! move that readies the wrist for it (a UR5's last joint turns ±2π, so where it starts
//! decides whether a whole turn fits).

use std::f64::consts::TAU;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::drive::{joint_step, FLIP, GOAL_BRANCHES};
use super::skills::SLOW;
use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::{wrap_angle, Joints, Ur};

/// Screw turns are cut into this many steps per turn.
const TURN_STEPS: usize = 24;

/// How far a screw's turn keeps the arm off the table, the pedestal and the other arm, metres
/// (less than the planner's margin: the hand is already down at the part).
const TURN_MARGIN: f64 = 0.002;

/// Room a screw's whole turn should leave the wrist's last joint at its nearer end, radians:
/// more than fine placement turns the wrist before the turn (a few hundredths).
const TURN_ROOM: f64 = 0.15;

/// Free postures looked at for a screw's turn: enough to include the wrist flipped.
const TURN_BRANCHES: usize = 8;

/// Joint-space step at which a turn's path is checked, radians.
const TURN_CHECK_STEP: f64 = 0.02;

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
            let name = &self.arms[arm].name;
            if let Some(j) = Ur::UR5.limits.first_outside(&q) {
                return Err(Failure::Unreachable(format!(
                    "{name} arm: the turn passes joint {}'s limit ({:.3} rad at {:.0}% of the turn)",
                    j + 1,
                    q[j],
                    100.0 * step as f64 / TURN_STEPS as f64
                )));
            }
            let jump = joint_step(&q, &last);
            if jump > FLIP {
                return Err(Failure::Unreachable(format!(
                    "{name} arm: the turn passes a singularity (a {jump:.2} rad joint step)"
                )));
            }
            path.push(q);
        }
        self.turn_clear_of_cell(arm, &path)?;
        self.follow_smooth(arm, &path, SLOW)
    }

    /// Whether arm `arm` along the turn's joint `path` keeps its links and palm clear of the
    /// table, the pedestal and the other arms: a turn not about the flange's own axis swings
    /// the whole wrist round (the BDU's gear-motor screws once took the wrist into the table).
    /// The parts are left out: the hand and its screw are in the assembly by design.
    fn turn_clear_of_cell(&self, arm: usize, path: &[Joints]) -> Result<(), Failure> {
        let world = self.arms_in_cell(TURN_MARGIN);
        let others: Vec<Joints> = self.arms.iter().map(|a| a.q).collect();
        for pair in path.windows(2) {
            (world.segment(arm, &pair[0], &pair[1], &others, &[], &[], TURN_CHECK_STEP)).map_err(
                |hit| {
                    Failure::Collision(format!(
                        "{} arm: the screw's turn swings it into the cell ({})",
                        self.arms[arm].name, hit.what
                    ))
                },
            )?;
        }
        Ok(())
    }

    /// [`Self::move_to`] before a screw's turn about the world axis through `point` along
    /// `axis`: with the wrist's last joint where the whole turn fits in its ±2π range (the
    /// same flange pose, one of the joint's two representatives), in a posture whose turn
    /// leaves the joint [`TURN_ROOM`] at both ends where one is free.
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
        // The wrist turned so that the whole turn stays within the last joint's limits, and
        // how much room that leaves it (`None`: the turn not estimated).
        let fit = |b: &Self, mut q: Joints| -> (Joints, Option<f64>) {
            // How far the last joint turns over the whole turn: exactly one turn where the part
            // is held along the axis, else roughly, from a tenth of a radian.
            let need = match coaxial(flange, point, axis, tcp) {
                Some(sign) => Some(sign * TAU),
                None => {
                    // Unwrapped: near its limit the tracked joint comes back a turn round.
                    let a_little = Self::screwed(flange, point, axis, 0.1, 0.0);
                    let t = b.ik_tracking(arm, &a_little, &q).ok();
                    t.map(|t| wrap_angle(t[5] - q[5]) * TAU / 0.1)
                }
            };
            let Some(need) = need else {
                return (q, None);
            };
            let from = q[5];
            let (start, room) = turn_fit(from, need);
            q[5] = start;
            if super::tracing() {
                eprintln!(
                    "move_to_turn posture: the last joint turns {need:.2} rad, from {start:.3} rad (its IK angle {from:.3}; {room:.3} rad to spare)"
                );
            }
            (q, Some(room))
        };
        // Postures whose turn leaves the joint room first (else the best first, as always): a
        // turn begun a few hundredths of a radian inside the limit fails as soon as fine
        // placement turns the wrist that much the wrong way (the BDU's base screws under
        // kitting noise); the wrist flipped, the same flange pose has the last joint half a
        // turn round.
        let postures = self.free_postures(arm, flange, &[], None, TURN_BRANCHES)?;
        let fitted = postures.into_iter().map(|q| fit(self, q)).collect();
        let path = self.plan_to_any(arm, roomy_first(fitted), None)?;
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

/// How much more than estimated the last joint is taken to turn when its start is chosen.
const TURN_SLACK: f64 = 1.05;

/// Of the postures for a turn (each with the room its turn leaves the last joint, `None`: not
/// estimated), the first [`GOAL_BRANCHES`]: those leaving [`TURN_ROOM`] first, else in the
/// order given (best first).
fn roomy_first(fitted: Vec<(Joints, Option<f64>)>) -> Vec<Joints> {
    let mut goals: Vec<(bool, Joints)> = (fitted.into_iter())
        .map(|(q, room)| (room.is_some_and(|r| r >= TURN_ROOM), q))
        .collect();
    goals.sort_by_key(|(roomy, _)| !roomy);
    goals.truncate(GOAL_BRANCHES);
    goals.into_iter().map(|(_, q)| q).collect()
}

/// Of the last joint's representatives of `q5` (±2π), the one from which a turn of `need`
/// radians (taken [`TURN_SLACK`] times over) keeps farthest inside the joint's limits at both
/// ends: a turn of about 2π fits a 4π range only from one side, so the first that fits by an
/// estimated `need` could leave the exact turn a hair past the limit (the BDU's motor screws,
/// begun at 0.001 and 0.002 rad, ended 0.001 rad past +2π); with the room the turn leaves the joint there at its nearer end (radians; negative: it
/// does not fit, by that much).
fn turn_fit(q5: f64, need: f64) -> (f64, f64) {
    let limits = Ur::UR5.limits;
    // An estimate from a tenth of a radian falls short by a few milliradians over a turn.
    let need = need * TURN_SLACK;
    let room = |v: f64| {
        let (lo, hi) = (v.min(v + need), v.max(v + need));
        (lo - limits.lower[5]).min(limits.upper[5] - hi)
    };
    [q5, q5 - TAU, q5 + TAU]
        .into_iter()
        .filter(|&v| v >= limits.lower[5] && v <= limits.upper[5])
        .map(|v| (v, room(v)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((q5, f64::NEG_INFINITY))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_that_swings_the_arm_into_the_table_is_refused() {
        super::super::test_support::with_backend("fixtures/thesis/bdu.json", |b, _| {
            let home = b.arms[0].q;
            assert!(b.turn_clear_of_cell(0, &[home, home]).is_ok());
            // The shoulder half a radian below the horizontal: the upper arm in the table.
            let down = [0.0, 0.5, 0.0, -1.57, 0.0, 0.0];
            let err = b.turn_clear_of_cell(0, &[home, down]).unwrap_err();
            let err = err.to_string();
            assert!(
                err.contains("swings it into the cell") && err.contains("table"),
                "{err}"
            );
        });
    }

    #[test]
    fn a_whole_turn_starts_where_it_ends_inside_the_limits() {
        // Begun at 0.002 rad, a turn of +2π would end 0.002 rad past the +2π limit: begun a
        // turn lower, it ends at 0.002 rad.
        let v = turn_fit(0.002, TAU).0;
        assert!((v - (0.002 - TAU)).abs() < 1e-12, "{v}");
        // Estimated a little short of a turn, from 0.001 rad: still begun a turn lower.
        let v = turn_fit(0.001, TAU - 0.003).0;
        assert!((v - (0.001 - TAU)).abs() < 1e-12, "{v}");
        // Turning back from 6.2 rad: from there (it ends at −0.08 rad).
        assert!((turn_fit(6.2, -TAU).0 - 6.2).abs() < 1e-12);
        // A quarter turn from the middle stays where it is.
        assert_eq!(turn_fit(0.5, 1.5).0, 0.5);
        // A whole turn from 0.005 rad fits only from −2π + 0.005, with 0.005 rad to spare;
        // from −π there is room at both ends.
        let (start, room) = turn_fit(0.005, TAU);
        assert!((start - (0.005 - TAU)).abs() < 1e-12 && (room - 0.005).abs() < 1e-9);
        let (start, room) = turn_fit(-std::f64::consts::PI, TAU);
        assert_eq!(start, -std::f64::consts::PI);
        assert!(
            (room - (std::f64::consts::PI - 0.05 * TAU)).abs() < 1e-9,
            "{room}"
        );
    }

    #[test]
    fn postures_whose_turn_leaves_the_wrist_room_come_first() {
        let q = |k: f64| [k, 0.0, 0.0, 0.0, 0.0, 0.0];
        let fitted = vec![
            (q(1.0), Some(0.02)),
            (q(2.0), None),
            (q(3.0), Some(2.8)),
            (q(4.0), Some(0.1)),
            (q(5.0), Some(TURN_ROOM)),
        ];
        // The two with room, in their order, then the best of the rest; three at most.
        assert_eq!(roomy_first(fitted), [q(3.0), q(5.0), q(1.0)]);
    }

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
