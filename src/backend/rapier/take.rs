//! The Grasp skill as physics: the hand to the part, the pads closed until both touch it, the
//! part held and lifted to the arm's standby pose, checked for slipping on the way.

use nalgebra::{Isometry3, Translation3};
use rand::Rng;

use super::skills::{MARGIN, SLOW};
use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::pose_error;
use crate::kinematics::poses::{self, PartFrames};

/// A held part moving more than this in the hand counts as a slip, metres. The fixed grasp
/// joint on the arm's last link gives a few millimetres under fast moves; fine placement
/// measures the part anyway, so only a part leaving the hand matters.
const SLIP: f64 = 1e-2;
/// How far a grasped part is lifted out of its tray (after the first centimetre), metres:
/// clear of its neighbours' boxes with the planner's margin even if it sits tilted in the hand.
pub(super) const LIFT: f64 = 0.09;
/// How far a part may sit from the grasp chosen for it once the pads closed (metres, radians)
/// and be taken as chosen, without its fit at its place judged again.
const AS_CHOSEN: (f64, f64) = (5e-3, 0.0873);

impl RapierBackend<'_> {
    /// Grasp: open, go to the pre-contact pose, approach, close until both pads touch, hold;
    /// a part lying in its tray is lifted and carried to the arm's standby pose.
    pub(super) fn grasp(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
        if self.tooled.contains(&k) {
            return self.grasp_with_tool(arm, k);
        }
        // The fingers take it: a screw tool in the hand goes back to its holder first.
        self.park_tool(arm)?;
        let name = self.asm.parts[k].name.clone();
        let pose = self
            .world()?
            .pose(k)
            .ok_or_else(|| Failure::Invalid(format!("{name} has no geometry to grasp")))?;
        if pose.translation.z < -self.cell.table_thickness {
            // Off the table or through it: nothing an arm can reach; say so plainly.
            return Err(Failure::Invalid(format!(
                "{name} lies {:.2} m below the table top: it fell off or through the table (a physics failure), no arm can take it from there",
                -pose.translation.z
            )));
        }
        // A grasp that holds it where it ends, first as it lies, then stood up on the table;
        // else one that lets go of it short of its place, to push it home.
        let (pose, mut frames) = match self.held_home(|b| b.choose_grasp(arm, k, &pose)) {
            Ok(frames) => (pose, frames),
            Err(Failure::Unreachable(why)) => {
                match self.held_home(|b| b.regrasp_plan(arm, k, &pose)) {
                    Some(plan) => {
                        let stood = self.stand_up(arm, k, &pose, &plan)?;
                        (stood, self.held_home(|b| b.choose_grasp(arm, k, &stood))?)
                    }
                    None => match self.choose_grasp(arm, k, &pose) {
                        Ok(frames) => (pose, frames),
                        Err(_) => return Err(Failure::Unreachable(why)),
                    },
                }
            }
            Err(f) => return Err(f),
        };
        if self.held_home(|b| b.fits_alone(arm, k, &frames)) {
            self.push_planned.remove(&k);
        } else {
            self.push_planned.insert(k);
        }
        let noise = self.options.grasp_noise;
        if noise > 0.0 {
            let (dx, dy) = (
                self.rng.random_range(-noise..=noise),
                self.rng.random_range(-noise..=noise),
            );
            frames = frames.with_grasp(frames.grasp_about_com * Translation3::new(dx, dy, 0.0));
        }
        self.close_on(arm, k, &pose, &frames)?;
        self.held_as_chosen(arm, k, &pose, &frames)?;
        let held = self.take_up(arm, k, pose);
        if let Err(f) = &held {
            // A failed Grasp holds nothing (the dispatcher may leave the part out): a part
            // taken and then stuck on the way up is let go where it is.
            if !matches!(f, Failure::Slip(_)) && self.world()?.held(arm) == Some(k) {
                self.world()?.let_go(arm);
                let stroke = self.options.gripper.stroke;
                self.world()?.set_opening(arm, stroke);
                self.settle(0.5)?;
            }
        }
        held
    }

    /// The hand to part `k` lying at `pose` as `frames` take it: open, to the pre-contact pose,
    /// straight in, the pads closed until both touch it (else opened again and backed out: a
    /// slip), the part held by the grasp joint.
    pub(super) fn close_on(
        &mut self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        frames: &PartFrames,
    ) -> Result<(), Failure> {
        let name = self.asm.parts[k].name.clone();
        let approach = self.grasp_approach_of(k, pose, frames)?;
        let tcp = self.options.gripper.tcp;
        let stroke = self.options.gripper.stroke;
        let open = super::grasps::open_width(self, frames);
        // Planned with the pads at the opening just commanded: a gripper left wide open by the
        // last release would otherwise hit the tray neighbours the opened one clears.
        self.world()?.set_opening(arm, open);
        self.move_to_opening(
            arm,
            &poses::flange_target(&approach.distant, tcp),
            Some(open),
        )?;
        self.move_straight(arm, &poses::flange_target(&approach.exact, tcp), SLOW)?;
        // Ranked with the pads before they close (re-ranked squeezed, a block was kicked out).
        self.loosen(k)?;
        if !self.close_pads_on(arm, k, 20)? {
            let touching = self.world()?.pad_contacts(arm, k);
            self.world()?.set_opening(arm, stroke);
            // Not taken: a part in place, and what is on it, rank as they did.
            self.rank_in_place(k)?;
            self.settle(0.3)?;
            self.move_straight(arm, &poses::flange_target(&approach.distant, tcp), SLOW)?;
            return Err(Failure::Slip(format!(
                "the pads closed without touching {name} on both sides (pads touching: {touching:?})"
            )));
        }
        self.settle(0.1)?;
        self.closed_on = Some(self.world()?.pad_contacts(arm, k));
        self.world()?.hold(arm, k);
        Ok(())
    }

    /// Whether the pads, closed on part `k` (lying at `pose`) with `frames`, hold it as the
    /// grasp was chosen for, within [`AS_CHOSEN`], or at least so that it still fits at its
    /// place; else it is let go of where it is, the grasp refused for it from now on, and the
    /// Grasp fails as a slip (the dispatcher has it taken again, with another grasp). The WRS
    /// bearing panel, taken by an o2ac grasp whose pads close across its plate's length, tipped
    /// 56° as they closed, and its hand, so holding it, met the base on the way in.
    fn held_as_chosen(
        &mut self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        frames: &PartFrames,
    ) -> Result<(), Failure> {
        let Some(seen) = self.world()?.pose(k) else {
            return Ok(());
        };
        let tcp = self.options.gripper.tcp;
        let hand = poses::end_effector_of(&self.flange_measured(arm), tcp);
        let actual = frames.com_pose(&seen).inverse() * hand * poses::fixed_rotation().inverse();
        let (dp, da) = pose_error(&actual, &frames.grasp_about_com);
        if super::tracing() {
            eprintln!(
                "{} held {:.2} mm, {:.2}° off the chosen grasp",
                self.asm.parts[k].name,
                dp * 1e3,
                da.to_degrees()
            );
        }
        if (dp <= AS_CHOSEN.0 && da <= AS_CHOSEN.1)
            || self.in_place(k)
            || self.fits_alone(arm, k, &frames.with_grasp(actual))
        {
            return Ok(());
        }
        self.refused
            .entry(k)
            .or_default()
            .push(frames.grasp_about_com);
        self.world()?.let_go(arm);
        let stroke = self.options.gripper.stroke;
        self.world()?.set_opening(arm, stroke);
        self.settle(0.3)?;
        let approach = self.grasp_approach_of(k, pose, frames)?;
        self.move_straight(arm, &poses::flange_target(&approach.distant, tcp), SLOW)?;
        Err(Failure::Slip(format!(
            "{} turned {:.0}° and moved {:.0} mm in the hand as the pads closed on it, held so that it no longer fits at its place: let go, to be taken with another grasp",
            self.asm.parts[k].name,
            da.to_degrees(),
            dp * 1e3
        )))
    }

    /// The pre-contact pose and straight approach for taking part `k` lying at `pose` with
    /// `frames` (Eq. 7.4–7.8), or why there is none.
    pub(super) fn grasp_approach_of(
        &self,
        k: usize,
        pose: &Isometry3<f64>,
        frames: &PartFrames,
    ) -> Result<poses::Approach, Failure> {
        poses::grasp_approach(pose, frames, MARGIN)
            .map_err(|e| Failure::Unreachable(format!("{}: {e}", self.asm.parts[k].name)))
    }

    /// After the pads closed on `k` (lying at `pose`): eases the grip and lifts the part to
    /// the standby pose, or holds it where it is if it is in place.
    pub(super) fn take_up(
        &mut self,
        arm: usize,
        k: usize,
        pose: Isometry3<f64>,
    ) -> Result<(), Failure> {
        let stroke = self.options.gripper.stroke;
        // Held by the joint now: pads still squeezing would fight it (a light part then shakes
        // in the hand by degrees).
        self.ease_grip(arm)?;
        self.grasps += 1;
        if self.in_place(k) {
            // Holding a part in place (to screw against it, to shift it, to take it off): do not
            // lift; if closing the pads nudged a free part, put it back where it belongs.
            let parent = self.inserted.iter().find(|(c, _)| *c == k).map(|&(_, p)| p);
            if let (Some(parent), false) = (parent, self.links.contains_key(&k)) {
                if let Some(at) = self.target_in(k, parent, self.snapshot_of(k)) {
                    self.place_precisely(arm, k, &at)?;
                }
            }
            return Ok(());
        }
        self.picked.insert(k, self.flange_commanded(arm));
        // The grasp as it is now: closing the pads centres the part between them.
        let now = self.world()?.pose(k).unwrap_or(pose);
        let in_hand = self.flange_measured(arm).inverse() * now;
        let lift = Translation3::new(0.0, 0.0, 0.01) * self.flange_commanded(arm);
        self.move_straight(arm, &lift, SLOW)?;
        if self.options.forced_slip == Some(self.grasps) {
            // Fault injection: the part slips out of the fingers while lifting.
            self.world()?.let_go(arm);
            self.world()?.set_opening(arm, stroke);
        }
        self.move_straight(arm, &(Translation3::new(0.0, 0.0, LIFT) * lift), SLOW)?;
        self.check_in_hand(arm, k, &in_hand)?;
        self.standby(arm, k)?;
        self.check_in_hand(arm, k, &in_hand)
    }

    /// Fails with a slip if arm `arm` no longer holds `k` where it held it.
    fn check_in_hand(
        &mut self,
        arm: usize,
        k: usize,
        in_hand: &Isometry3<f64>,
    ) -> Result<(), Failure> {
        let name = self.asm.parts[k].name.clone();
        let held = self.world()?.held(arm) == Some(k);
        let seen = self.world()?.pose(k).unwrap_or_else(Isometry3::identity);
        let moved = pose_error(&(self.flange_measured(arm).inverse() * seen), in_hand).0;
        if !held || moved > SLIP {
            if held {
                self.world()?.let_go(arm);
            }
            let stroke = self.options.gripper.stroke;
            self.world()?.set_opening(arm, stroke);
            self.settle(0.5)?;
            return Err(Failure::Slip(format!(
                "{name} is no longer in the {} gripper (moved {:.1} mm in the hand)",
                self.arms[arm].name,
                moved * 1e3
            )));
        }
        Ok(())
    }

    /// Carries a held part to the arm's standby pose: in its assembled orientation, above the
    /// build point on the arm's side, or right above it where the other arm will put a part on
    /// it there (within both arms' reach). Stays where it is if the standby pose is out of reach.
    fn standby(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
        let Some(seen) = self.world()?.pose(k) else {
            return Ok(());
        };
        let target = self.standby_pose(arm, k);
        let in_hand = self.flange_measured(arm).inverse() * seen;
        let flange = target * in_hand.inverse();
        match self.move_to(arm, &flange) {
            // No standby pose, or no way there: the part waits where the grasp lifted it.
            Err(Failure::Unreachable(_) | Failure::Collision(_) | Failure::PathNotFound(_)) => {
                Ok(())
            }
            other => other,
        }
    }
}
