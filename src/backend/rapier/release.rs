//! Letting go: Release as physics, with the part checked for staying put, and the removal of a
//! part from the assembly (the block world's undo) back onto the table.

use nalgebra::{Isometry3, Translation3, Vector3};

use super::skills::{RELEASE_CLEARANCE, SLOW};
use super::RapierBackend;
use crate::backend::motion::CollisionWorld;
use crate::backend::Failure;
use crate::kinematics::{pose_error, Joints};

/// How far above the table a part taken off the assembly is let go, metres.
pub(super) const SET_DOWN: f64 = 5e-4;
/// How much higher than where the hand took it a part never in its place is let go, metres: what
/// turned in the hand since must not be pressed into the table.
const LET_FALL: f64 = 0.003;
/// How high above its place on the table a part is carried before it is lowered, metres.
pub(super) const ABOVE: f64 = 0.06;

impl RapierBackend<'_> {
    /// Release: open, let go, check that an unsecured part stays put, back off and go home. A
    /// removal first takes the part off the assembly and sets it down where it was kitted.
    pub(super) fn release(&mut self, arm: usize, removal: bool) -> Result<(), Failure> {
        let part = self.world()?.held(arm);
        match (removal, part) {
            (true, Some(k)) => self.put_back(arm, k)?,
            // The dispatcher has the arm holding the part (its precondition): it was lost from
            // the hand since, as by a slip (a screw whose turn found no path, knocked out of the
            // pads); it is picked up from where it lies and put back then.
            (true, None) => {
                return Err(Failure::Slip(format!(
                    "the {} arm no longer holds the part it was to put back on the table",
                    self.arms[arm].name
                )))
            }
            _ => {}
        }
        // Where the part is as the hand lets go: the reference for whether it stays put.
        self.released_at = part.and_then(|k| Some((k, self.world.as_ref()?.pose(k)?)));
        self.ease_grip(arm)?;
        self.world()?.let_go(arm);
        if let Some(k) = part {
            self.settle_on_release(arm, k)?;
            self.released_at = self.world.as_ref().and_then(|w| Some((k, w.pose(k)?)));
        }
        self.open_gently(arm)?;
        // In place and out of the pads: ranked under its parent (`CellWorld::rest_on`), and
        // what is on it under it again — once the palm is off it: ranked above a palm still
        // resting on it, the WRS bearing panel tipped 1.1° over at once and stayed so; the palm
        // leaving first, it stood back upright.
        let rank = part.filter(|_| !removal);
        let palm_on =
            rank.is_some_and(|k| (self.world.as_ref()).is_some_and(|w| w.palm_contact(arm, k)));
        if let (Some(k), false) = (rank, palm_on) {
            self.rank_in_place(k)?;
        }
        self.settle(0.3)?;
        if let Some((k, before)) = self.released_at {
            if super::tracing() {
                for j in self.group(k) {
                    let asm = self.asm;
                    let touching = self.world()?.touching(asm, j);
                    eprintln!(
                        "after release {} touches {:?}",
                        self.asm.parts[j].name, touching
                    );
                }
            }
            let after = self.world()?.pose(k).unwrap_or(before);
            let moved = pose_error(&before, &after).0;
            if moved > 1e-3 {
                self.findings.push(format!(
                    "{} moved {:.1} mm after the {} arm let go of it{}",
                    self.asm.parts[k].name,
                    moved * 1e3,
                    self.arms[arm].name,
                    if self.links.contains_key(&k) {
                        ""
                    } else {
                        " (nothing secures it)"
                    }
                ));
            }
        }
        if removal {
            // Off a part set down on the table: straight up, whatever way the hand holds it (the
            // BDU's end cap, taken on its rim from the side, had the wrist by the table).
            self.back_off_along(arm, &Vector3::z())?;
        } else {
            self.back_off(arm)?;
        }
        if let (Some(k), true) = (rank, palm_on) {
            self.rank_in_place(k)?;
        }
        let home = self.arms[arm].home;
        self.move_joints(arm, &home)?;
        // Off its parent once the arm is gone, as the dispatcher sees it: no seat for what
        // goes through it.
        if let Some((k, parent)) = part.and_then(|k| self.inserted.iter().find(|(c, _)| *c == k)) {
            if !self.mated(*k, *parent) {
                self.strayed.insert(*k);
            }
        }
        Ok(())
    }

    /// Opens `arm`'s pads a few millimetres at a time (snapping them open kicks a free part),
    /// only a little wider than the part (a fully open gripper pushes its neighbours away).
    pub(super) fn open_gently(&mut self, arm: usize) -> Result<(), Failure> {
        let stroke = self.options.gripper.stroke;
        let mut opening = self.world()?.opening(arm).unwrap_or(0.0);
        let wide = (opening + RELEASE_CLEARANCE).min(stroke);
        while opening < wide {
            opening = (opening + 0.004).min(wide);
            self.world()?.set_opening(arm, opening);
            self.settle(0.02)?;
        }
        Ok(())
    }

    /// A free part inserted on its parent can shift as the hand lets go (the arm stops pressing
    /// it): with the pads still closed, measure the shift; while it is more than half the
    /// tolerance, grip again, place it that much the other way, and let go again (twice at most).
    fn settle_on_release(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
        let Some(&(_, parent)) = self.inserted.iter().find(|(c, _)| *c == k) else {
            return Ok(());
        };
        if self.links.contains_key(&k) {
            return Ok(());
        }
        let mut aim = Translation3::identity();
        for _ in 0..2 {
            self.settle(0.2)?;
            let (Some(target), Some(seen)) = (self.target(k, parent), self.world()?.pose(k)) else {
                return Ok(());
            };
            let shift = seen.translation.vector - target.translation.vector;
            let (off, turned) = crate::kinematics::pose_error(&seen, &target);
            if super::tracing() {
                let pads = self.world()?.pad_contacts(arm, k);
                eprintln!(
                    "settle on release of {}: {:.2} mm, {:.2}° off its place, pads touching {pads:?}",
                    self.asm.parts[k].name,
                    off * 1e3,
                    turned.to_degrees()
                );
            }
            if off > super::place::JAMMED.0 || turned > super::place::JAMMED.1 {
                // Falling, not shifting (a panel on an upright plate before its screws):
                // no small correction holds it; the release goes on and reports it.
                return Ok(());
            }
            if shift.norm() <= self.options.tolerance.0 / 2.0 {
                return Ok(());
            }
            // Shifted off one eased pad (the WRS motor panel, put 1.1 mm aside to spring back
            // and staying there): the pads close on it again first.
            if self.world()?.pad_contacts(arm, k) != [true, true]
                && !self.close_pads_on(arm, k, 10)?
            {
                return Ok(());
            }
            aim = Translation3::from(-shift) * aim;
            self.world()?.hold(arm, k);
            self.place_precisely(arm, k, &(aim * target))?;
            self.ease_grip(arm)?;
            self.world()?.let_go(arm);
        }
        self.settle(0.2)
    }

    /// Ranks `k` as loose ([`CellWorld::loosen`](crate::backend::physics::CellWorld::loosen)), taken in hand or off the assembly, and what
    /// rests on it with it: ranked above it, that would no longer be held up by it.
    pub(super) fn loosen(&mut self, k: usize) -> Result<(), Failure> {
        let loose = self.stacked_on(k, |_| true);
        let world = self.world()?;
        for j in loose {
            world.loosen(j);
        }
        Ok(())
    }

    /// `k` and what is inserted on it, on that, and so on, parents before children, following
    /// only the children `follow` accepts.
    fn stacked_on(&self, k: usize, follow: impl Fn(usize) -> bool) -> Vec<usize> {
        let mut order = vec![k];
        let mut i = 0;
        while let Some(&j) = order.get(i) {
            for &(c, p) in &self.inserted {
                if p == j && !order.contains(&c) && follow(c) {
                    order.push(c);
                }
            }
            i += 1;
        }
        order
    }

    /// Ranks part `k`, if it is in place, under its parent again, and what was put on it and
    /// is not in a hand under that ([`CellWorld::rest_on`](crate::backend::physics::CellWorld::rest_on)),
    /// parents first: taking `k` in hand ranked them all loose ([`Self::loosen`]), and a stack
    /// left loose sinks into itself under its soft contacts once the hand is gone.
    pub(super) fn rank_in_place(&mut self, k: usize) -> Result<(), Failure> {
        let held: Vec<usize> = (0..self.arms.len())
            .filter_map(|a| self.world.as_ref()?.held(a))
            .collect();
        let order = self.stacked_on(k, |c| !held.contains(&c) && !self.strayed.contains(&c));
        let ranked: Vec<(usize, usize)> = (order.into_iter())
            .filter_map(|j| self.inserted.iter().find(|(c, _)| *c == j).copied())
            .collect();
        let world = self.world()?;
        for (child, parent) in ranked {
            world.rest_on(child, parent);
        }
        Ok(())
    }

    /// Stops the pads squeezing (their motors held where they are) before the grasp joint goes:
    /// a free part let go under the full grip force is levered over by any asymmetry of it.
    pub(super) fn ease_grip(&mut self, arm: usize) -> Result<(), Failure> {
        if let Some(opening) = self.world()?.opening(arm) {
            self.world()?.set_opening(arm, opening);
            self.settle(0.05)?;
        }
        Ok(())
    }

    /// Backs the gripper off along its approach axis (flange −Z) by a few centimetres.
    pub(super) fn back_off(&mut self, arm: usize) -> Result<(), Failure> {
        let back = self.flange_commanded(arm).rotation * -Vector3::z();
        self.back_off_along(arm, &back)
    }

    /// Moves the gripper straight along `back` (world) by a few centimetres.
    pub(super) fn back_off_along(
        &mut self,
        arm: usize,
        back: &Vector3<f64>,
    ) -> Result<(), Failure> {
        // 6 cm, or less where the arm would fold into itself or meet something there (a
        // horizontal screw pulled back towards the arm): the move home is planned from there.
        let Some(back) = self.clear_straight(arm, back, &[0.06, 0.04, 0.02], "back off") else {
            return Ok(());
        };
        match self.move_straight(arm, &back, SLOW) {
            Err(Failure::Unreachable(_)) => Ok(()),
            other => other,
        }
    }

    /// The flange moved straight along `direction` (world) by the first of `distances`
    /// (metres) that the arm reaches with its posture clear of the cell, itself and what it
    /// holds; `None` if none is. `what` names the move in the trace.
    fn clear_straight(
        &self,
        arm: usize,
        direction: &Vector3<f64>,
        distances: &[f64],
        what: &str,
    ) -> Option<Isometry3<f64>> {
        let from = self.flange_commanded(arm);
        let q = self.arms[arm].q;
        let scene = self.collision_scene(arm, None);
        let others: Vec<_> = self.arms.iter().map(|a| a.q).collect();
        let clear = |d: &f64| {
            let to = Translation3::from(direction * *d) * from;
            let end = match self.ik_tracking(arm, &to, &q) {
                Ok(end) => end,
                Err(e) => {
                    if super::tracing() {
                        eprintln!("{what} {d} m: {e}");
                    }
                    return None;
                }
            };
            let free = scene.world.check(arm, &end, &others, &scene.held, &[]);
            if let (Err(hit), true) = (&free, super::tracing()) {
                eprintln!("{what} {d} m: {hit}");
            }
            free.is_ok().then_some(to)
        };
        distances.iter().find_map(clear)
    }

    /// Takes held part `k` off the assembly: out of its parent the way it went in (clear of
    /// the bounding boxes; also where its insertion failed part-way), then over the place it was
    /// kitted and down onto the table, turned as it is in the hand (a part never in its place:
    /// by the hand as it took it). It is no longer inserted, linked or placed.
    fn put_back(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
        if let Some((_, joint)) = self.links.remove(&k) {
            self.world()?.detach(joint);
        }
        self.loosen(k)?;
        let inserted = self.inserted.iter().find(|(c, _)| *c == k).copied();
        let part_way = self.inserting.take().filter(|(c, _)| *c == k);
        // Taken off the assembly from its place (the block world's undo), not one that never got
        // there: an insertion that stuck, or that ended short of the place (the BDU's end cap).
        let from_place = inserted.is_some() && part_way.is_none() && self.at_final(k);
        // The failed insertion is the last way in (the perfume's spring, on the straw in the
        // air, stuck on its way into the bottle).
        if let Some((_, parent)) = part_way.or(inserted) {
            // Out the way it went in: the relation of the snapshot it was placed for (of the
            // current one, for an insertion that failed).
            let placed_for = match part_way {
                None => self.snapshot_of(k),
                Some(_) => self.snapshot,
            };
            let now = std::mem::replace(&mut self.snapshot, placed_for);
            let axis = self.insertion_axis(k, parent).into_inner();
            let here = self.world()?.pose(k).unwrap_or_else(Isometry3::identity);
            let out = self.approach_distance_from(k, parent, &here);
            self.snapshot = now;
            // All the way out where the arm can end there clear of itself and the cell; else as
            // far as it can (the spring pulled out of the perfume bottle towards the arm folds
            // it into itself): the path over to the table is planned from there.
            let fractions = [1.0, 0.8, 0.6, 0.4].map(|f| f * out);
            let flange = self
                .clear_straight(arm, &-axis, &fractions, "out of the assembly")
                .unwrap_or_else(|| Translation3::from(-axis * out) * self.flange_commanded(arm));
            self.move_straight(arm, &flange, SLOW)?;
        }
        self.inserted.retain(|(c, _)| *c != k);
        self.placed_in.remove(&k);
        let name = self.asm.parts[k].name.clone();
        let seen = self
            .world()?
            .pose(k)
            .ok_or_else(|| Failure::Invalid(format!("{name} has no geometry to set down")))?;
        let slot = *self
            .kitting
            .get(k)
            .ok_or_else(|| Failure::Invalid(format!("{name} has no kitting pose")))?;
        let in_hand = self.flange_measured(arm).inverse() * seen;
        // Never put in (left out while held) or never in its place: the hand goes back to where
        // it took the part, a little higher, whatever turned in the hand since (the perfume's
        // spring and the BDU's end cap, stood up as on their parents, had the wrist on the table;
        // the idler shaft, turned 9° in the hand by a stuck insertion, did so set down as kitted).
        let down = match (from_place, self.picked.get(&k)) {
            (false, Some(took)) => Translation3::new(0.0, 0.0, SET_DOWN + LET_FALL) * took,
            // Taken off the assembly from its place: turned as it is in the hand.
            _ => {
                let turn = if from_place {
                    seen.rotation
                } else {
                    slot.rotation
                };
                let rest = self
                    .cell
                    .put_back(&self.asm.parts[k], &slot, &turn, SET_DOWN);
                rest * in_hand.inverse()
            }
        };
        let above = Translation3::new(0.0, 0.0, ABOVE) * down;
        self.over_and_down(arm, &above, &down)
    }

    /// Moves the flange to `above` in a posture from which the straight move down to `down`
    /// ends with the arm clear of the cell (judged 1 cm above `down`, without the part: the part
    /// set down and the pads around it are on the table there), then down: the posture nearest
    /// the arm's own after a long carry can have the wrist below the flange.
    pub(super) fn over_and_down(
        &mut self,
        arm: usize,
        above: &Isometry3<f64>,
        down: &Isometry3<f64>,
    ) -> Result<(), Failure> {
        let over = self.free_postures(arm, above, &[], None, super::drive::GOAL_BRANCHES)?;
        let scene = self.collision_scene(arm, None);
        let others: Vec<_> = self.arms.iter().map(|a| a.q).collect();
        let near = Translation3::new(0.0, 0.0, 0.01) * down;
        // At the set-down itself the arm without its pads (they are around the part on the
        // table) must be clear too: the moves away start there (the BDU's end cap set down
        // with the left wrist within the margin of the table could not be moved off).
        let mut links = scene.world.clone();
        links.arms[arm].pads.clear();
        let clear = |q: &Joints, world: &CollisionWorld, at: &Isometry3<f64>| {
            self.ik_tracking(arm, at, q)
                .is_ok_and(|end| world.check(arm, &end, &others, &[], &[]).is_ok())
        };
        let clear_down = (over.iter().copied())
            .filter(|q| clear(q, &scene.world, &near))
            .min_by_key(|q| !clear(q, &links, down));
        match clear_down {
            Some(q) => self.move_joints(arm, &q)?,
            None => self.move_to(arm, above)?,
        }
        self.move_straight(arm, down, SLOW)
    }
}
