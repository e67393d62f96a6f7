//! Regrasping on the table: a part that no grasp where it lies lets the arm put in place is
//! stood up on the table, turned as it will be assembled, and taken again from above.
//!
//! The outer clutch's splined hub lies in its tray (standing there, it is in the way of the
//! right arm's shoulder). Taken lying, by its side, it cannot go in: the palm meets the discs
//! it goes through. Taken standing, by its top end, it can; so the arm takes it by its side,
//! stands it on its end beside where it lay, lets go and takes it again by its top.

use std::f64::consts::TAU;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::grasps::{closed_width, from_above};
use super::release::{ABOVE, SET_DOWN};
use super::skills::SLOW;
use super::synth::rests_steadily;
use super::take::LIFT;
use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::pose_error;
use crate::kinematics::poses::{self, PartFrames};

/// Turns about the vertical tried for the standing pose: stood up turned about the vertical,
/// the part is as upright, and the hand that stands it up may need the turn.
const YAWS: usize = 4;

/// Distances from the arm's base within which a part is stood up, metres: the tool held level
/// to set a part down reaches 0.2 m back towards the base (nearer, the wrist is inside the
/// shoulder offset, as for the hub's tray spot 0.22 m from it), and the arm is stretched
/// beyond the outer one.
const SPOT_RANGE: [f64; 2] = [0.38, 0.62];

/// Spacing of the spots tried, metres; the nearest [`SPOTS`] to where the part lies are tried.
const SPOT_STEP: f64 = 0.05;
const SPOTS: usize = 12;

/// Room kept free around a part stood up, metres: the pads and palm beside it.
const SPOT_ROOM: f64 = 0.05;

/// How far from the build point a part is stood up, metres: the other arm works there.
const AWAY_FROM_BUILD: f64 = 0.25;

/// A part stood up this far off its standing pose fell over, radians.
const FELL: f64 = 0.17;

/// How an arm stands a part up to take it again.
pub(super) struct Regrasp {
    /// How the hand takes the part where it lies.
    first: PartFrames,
    /// Where the part stands on the table then (world).
    stand: Isometry3<f64>,
}

impl RapierBackend<'_> {
    /// How arm `arm` can stand part `k`, lying at `pose`, up on the table so that a grasp from
    /// above then puts it in place: the part turned as it is assembled (about the vertical as
    /// needed) and resting steadily so, over the footprint it lies on now (free: it lies
    /// there), with a grasp that takes it where it lies and sets it down there, and one that
    /// takes it there and puts it in place ([`Self::fits_alone`]). `None` for a part in place
    /// or where there is no such pair.
    pub(super) fn regrasp_plan(
        &self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
    ) -> Option<Regrasp> {
        if self.in_place(k) {
            return None;
        }
        let p = &self.asm.parts[k];
        // Stood up turned as it is assembled: about the vertical that changes nothing here.
        let assembled = self.insertion_goal(k).rotation;
        if !rests_steadily(p.shape.as_ref(), &assembled) {
            return None;
        }
        let frames = PartFrames::new(p, &self.analysis.parts[k]);
        let all: Vec<PartFrames> = (self.grasp_candidates(k).into_iter())
            .map(|g| frames.with_grasp(g))
            .collect();
        // With the other arm gone home if need be, as in choosing a grasp.
        let fits = |f: &&PartFrames| {
            self.fits_alone(arm, k, f) || self.with_other_arm_gone(arm, |b| b.fits_alone(arm, k, f))
        };
        let puts: Vec<&PartFrames> = all.iter().filter(fits).collect();
        if puts.is_empty() {
            return None;
        }
        let takes: Vec<&PartFrames> = (all.iter())
            .filter(|f| from_above(pose, &f.grasp_about_com) && self.reaches_at(arm, k, pose, f))
            .collect();
        if super::tracing() {
            eprintln!(
                "regrasp {}: {} grasps put it in place, {} take it where it lies",
                p.name,
                puts.len(),
                takes.len()
            );
        }
        for spot in self.standing_spots(arm, k, pose) {
            for i in 0..YAWS {
                let yaw = UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    i as f64 * TAU / YAWS as f64,
                );
                let turn = yaw * assembled;
                let slot = Isometry3::from_parts(Translation3::from(spot), turn);
                let stand = self.cell.put_back(p, &slot, &turn, SET_DOWN);
                if !self.free_for(k, &stand) {
                    continue;
                }
                let then = |f: &&PartFrames| {
                    from_above(&stand, &f.grasp_about_com) && self.reaches_at(arm, k, &stand, f)
                };
                if !puts.iter().any(then) {
                    continue;
                }
                if let Some(first) = takes.iter().find(|f| self.sets_down(arm, k, &stand, f)) {
                    return Some(Regrasp {
                        first: **first,
                        stand,
                    });
                }
                if super::tracing() {
                    let at = stand.translation.vector;
                    eprintln!(
                        "regrasp {} at ({:.3}, {:.3}) turned {i}: no grasp where it lies sets it down there",
                        p.name, at.x, at.y
                    );
                }
            }
        }
        None
    }

    /// Where on the table arm `arm` may stand part `k` (lying at `pose`) up: points every
    /// [`SPOT_STEP`] within [`SPOT_RANGE`] of the arm's base, on the table, away from the build
    /// point, the nearest [`SPOTS`] to where the part lies first.
    fn standing_spots(&self, arm: usize, k: usize, pose: &Isometry3<f64>) -> Vec<Vector3<f64>> {
        let base = self.arms[arm].base.translation.vector;
        let build = self.cell.assembly_location.translation.vector;
        let here = self
            .world_box(k, pose)
            .map_or(pose.translation.vector, |(lo, hi)| {
                (lo.coords + hi.coords) / 2.0
            });
        let [w, d] = self.cell.table.map(|t| t / 2.0 - SPOT_ROOM);
        let n = (SPOT_RANGE[1] / SPOT_STEP).ceil() as i32;
        let mut spots: Vec<Vector3<f64>> = (-n..=n)
            .flat_map(|i| (-n..=n).map(move |j| (i, j)))
            .map(|(i, j)| {
                Vector3::new(
                    base.x + i as f64 * SPOT_STEP,
                    base.y + j as f64 * SPOT_STEP,
                    0.0,
                )
            })
            .filter(|p| {
                let r = (p.xy() - base.xy()).norm();
                let from_build = (p.xy() - build.xy()).norm();
                (SPOT_RANGE[0]..=SPOT_RANGE[1]).contains(&r)
                    && p.x.abs() <= w
                    && p.y.abs() <= d
                    && from_build >= AWAY_FROM_BUILD
            })
            .collect();
        let from_here = |p: &Vector3<f64>| (p.xy() - here.xy()).norm();
        spots.sort_by(|a, b| from_here(a).total_cmp(&from_here(b)));
        spots.truncate(SPOTS);
        spots
    }

    /// Whether part `k` standing at `stand` keeps [`SPOT_ROOM`] from every other part's box.
    fn free_for(&self, k: usize, stand: &Isometry3<f64>) -> bool {
        let (Some((lo, hi)), Some(world)) = (self.world_box(k, stand), self.world.as_ref()) else {
            return true;
        };
        (0..self.asm.parts.len()).filter(|&j| j != k).all(|j| {
            let Some((a, b)) = world.pose(j).and_then(|at| self.world_box(j, &at)) else {
                return true;
            };
            a.x > hi.x + SPOT_ROOM
                || b.x < lo.x - SPOT_ROOM
                || a.y > hi.y + SPOT_ROOM
                || b.y < lo.y - SPOT_ROOM
        })
    }

    /// Part `k`'s bounding box at `pose`, in world axes.
    fn world_box(&self, k: usize, pose: &Isometry3<f64>) -> Option<(Point3<f64>, Point3<f64>)> {
        let b = self.asm.parts[k].bounding_box?.transformed(pose);
        Some((b.min, b.max))
    }

    /// Whether arm `arm` holding `k` with `f` reaches `stand` on the table and the pose
    /// [`ABOVE`] it it is lowered from, collision-free (the part itself left out: it is in the
    /// hand, and lies on that spot now).
    fn sets_down(&self, arm: usize, k: usize, stand: &Isometry3<f64>, f: &PartFrames) -> bool {
        let tcp = self.options.gripper.tcp;
        let down = poses::flange_target(&poses::grasp_target(stand, f), tcp);
        let above = Translation3::new(0.0, 0.0, ABOVE) * down;
        let (ignore, width) = ([self.asm.parts[k].name.as_str()], Some(closed_width(f)));
        self.ik_free_opening(arm, &down, &ignore, width).is_ok()
            && self.ik_free_opening(arm, &above, &ignore, width).is_ok()
    }

    /// Stands part `k`, lying at `pose`, up as `plan` says: taken, lifted, carried over its
    /// standing pose and lowered onto it, let go, the hand backed off. Returns where it then
    /// stands; a slip if it fell over (it is picked up again from where it lies).
    pub(super) fn stand_up(
        &mut self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        plan: &Regrasp,
    ) -> Result<Isometry3<f64>, Failure> {
        self.close_on(arm, k, pose, &plan.first)?;
        let set_down = self.set_down_standing(arm, k, pose, plan);
        if set_down.is_err() && self.world()?.held(arm) == Some(k) {
            // Stuck on the way: let go where it is, as a failed Grasp does.
            self.world()?.let_go(arm);
            let stroke = self.options.gripper.stroke;
            self.world()?.set_opening(arm, stroke);
            self.settle(0.5)?;
        }
        set_down?;
        let name = &self.asm.parts[k].name;
        let stood = self.world()?.pose(k).unwrap_or(plan.stand);
        let (moved, turned) = pose_error(&plan.stand, &stood);
        if turned > FELL {
            return Err(Failure::Slip(format!(
                "{name} fell over when the {} arm stood it up on the table to take it by another side ({:.0}° off standing)",
                self.arms[arm].name,
                turned.to_degrees()
            )));
        }
        let at = stood.translation.vector;
        self.findings.push(format!(
            "{name} stood up on the table by the {} arm at ({:.3}, {:.3}) m and taken again from above ({:.1} mm, {:.1}° off where it was set down): no grasp where it lay puts it in place",
            self.arms[arm].name,
            at.x,
            at.y,
            moved * 1e3,
            turned.to_degrees()
        ));
        Ok(stood)
    }

    /// With `k` in the hand: up out of its tray, over its standing pose, down onto it, let go
    /// gently and backed off straight up, the way it came down.
    fn set_down_standing(
        &mut self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        plan: &Regrasp,
    ) -> Result<(), Failure> {
        self.ease_grip(arm)?;
        let lift = Translation3::new(0.0, 0.0, 0.01 + LIFT) * self.flange_commanded(arm);
        self.move_straight(arm, &lift, SLOW)?;
        let seen = self.world()?.pose(k).unwrap_or(*pose);
        let in_hand = self.flange_measured(arm).inverse() * seen;
        let down = plan.stand * in_hand.inverse();
        let above = Translation3::new(0.0, 0.0, ABOVE) * down;
        self.over_and_down(arm, &above, &down)?;
        self.ease_grip(arm)?;
        self.world()?.let_go(arm);
        self.open_gently(arm)?;
        self.settle(0.3)?;
        self.back_off_along(arm, &Vector3::z())?;
        Ok(())
    }
}
