//! Choosing a grasp among the candidates ([`super::candidates`]: the document's grasp poses,
//! the synthesised ones and their symmetric equivalents), judged by whether the arm can take
//! the part from where it lies *and* put it in place afterwards.
//!
//! A grasp fixes the gripper's approach in the part frame, so it also fixes how the arm must
//! hold the part at its final pose: a grasp that is easy in the tray can need a posture that
//! collides with the other arm at the assembly. A parallel gripper is symmetric about its
//! approach axis (half a turn about it is the same grasp), and a box or cylinder is symmetric
//! about its centre, so every grasp has equivalents; the first one that is reachable and
//! collision-free both now and at the final pose is used.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::synth::{rolled_down, stands_slender, waits_in_tray};
use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::poses::{self, PartFrames};

/// Spacing of the hand poses checked along an insertion ([`CollisionWorld::hand_sweep`]),
/// metres: under the thinnest plate a pad could slip through between two of them.
///
/// [`CollisionWorld::hand_sweep`]: crate::backend::motion::CollisionWorld::hand_sweep
const SWEEP_STEP: f64 = 0.002;

/// The gripper's opening when closed on a part held with `f`: the part's width along the
/// grasp's X axis (a cylinder's own, anything else its bounding box's).
pub(super) fn closed_width(f: &PartFrames) -> f64 {
    let x = f.grasp_about_com.rotation * Vector3::x();
    if let Some((axis, radius, half)) = f.cylinder {
        let c = x.dot(&axis).abs().min(1.0);
        return 2.0 * (radius * (1.0 - c * c).sqrt() + half * c);
    }
    f.bbox_about_com.map_or(0.0, |b| {
        let half = (b.max - b.min) / 2.0;
        2.0 * (x.x.abs() * half.x + x.y.abs() * half.y + x.z.abs() * half.z)
    })
}

/// How naturally an arm standing at `base` holds a part at `pose` with grasp `f`: the approach
/// (the end effector's X) pointing down most (a part set down from above is pressed onto its
/// seat, and the wrist stays clear of the parts beside it), then away from the base (reaching
/// out, not back towards itself), then the narrower grip (closed width in metres: it holds
/// steadier).
fn naturalness(pose: &Isometry3<f64>, f: &PartFrames, base: &Vector3<f64>) -> f64 {
    let e = poses::grasp_target(pose, f);
    let approach = e.rotation * Vector3::x();
    let towards = (e.translation.vector - base).normalize();
    approach.dot(&towards) + 1.5 * approach.dot(&-Vector3::z()) - closed_width(f)
}

/// What leaving the other arm room adds to a grasp's score: more than any naturalness.
const ROOM_BONUS: f64 = 10.0;

/// Why a grasp does not fit ([`RapierBackend::fits_alone`]).
struct Misfit {
    /// Already at the final pose (else it holds the part there, and fails on the way in).
    at_final: bool,
    /// In words, for the trace and the reach report.
    why: String,
}

/// How wide the pads open to take a part with `f`.
pub(super) fn open_width(backend: &RapierBackend<'_>, f: &PartFrames) -> f64 {
    let stroke = backend.options.gripper.stroke;
    (closed_width(f) + 2.0 * super::skills::GRASP_CLEARANCE).min(stroke)
}

/// The turn that points grasp `g` (about the centre of mass, part axes) straight up: the part
/// lies in its tray so that the gripper comes from above.
fn upright(g: &Isometry3<f64>) -> UnitQuaternion<f64> {
    let z = g.rotation * Vector3::z();
    UnitQuaternion::rotation_between(&z, &Vector3::z())
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI))
}

/// Whether grasp `g` (about the centre of mass) of a part lying at `pose` comes at it from
/// above, within 60° of straight down: the hand reaches a part on the table only so.
pub(super) fn from_above(pose: &Isometry3<f64>, g: &Isometry3<f64>) -> bool {
    let approach = pose.rotation * g.rotation * -Vector3::z();
    approach.dot(&-Vector3::z()) >= 0.5
}

/// How far above the table the pads' tips must end for a grasp from straight above to leave
/// the table out of its collision check, metres.
pub(super) const TIPS_OVER_TABLE: f64 = 0.0005;

/// Within how many degrees of straight down a grasp's approach counts as coming straight down
/// (for the table under its tips).
const STRAIGHT_DOWN: f64 = 10.0;

/// Whether a grasp approaching along `approach` (world) comes straight down.
pub(super) fn straight_down(approach: &Vector3<f64>) -> bool {
    approach.dot(&-Vector3::z()) > STRAIGHT_DOWN.to_radians().cos()
}

impl RapierBackend<'_> {
    /// What grasp `f` of part `k` by arm `arm` scores for the room it leaves the other arm
    /// ([`ROOM_BONUS`] each): room to put its part on `k` held in place, and the way in for
    /// the parts put on `k` in the air. The second counts also where no grasp leaves the first:
    /// the BDU's shaft BGPSL6, held in the air by its last 3 mm while its gear goes on, was
    /// taken by its last 15 mm (no grasp leaves room for its nut once it is in its plate), and
    /// the gear stuck on the pads. Returns the score and whether it leaves room.
    pub(super) fn room_score(&self, arm: usize, k: usize, f: &PartFrames) -> (f64, bool) {
        let room = self.leaves_room(arm, k, f);
        // Without a part put on it held in place, the first is the second.
        let held = self.partner.held.get(k).is_some_and(Option::is_some);
        let path = if held {
            self.leaves_path(arm, k, f)
        } else {
            room
        };
        let bonus = |b: bool| if b { ROOM_BONUS } else { 0.0 };
        (bonus(room) + bonus(path), room)
    }

    /// Whether arm `arm` holding `k` with `f` reaches the final pose (gripper closed on the part,
    /// clear of everything but the part) and the insertion's pre-contact pose. (Whether it also
    /// leaves the other arm room is [`Self::leaves_room`], a preference among these.)
    pub(super) fn fits_alone(&self, arm: usize, k: usize, f: &PartFrames) -> bool {
        self.misfit(arm, k, f).is_none()
    }

    /// What arm `arm` can do with part `k` where its first insertion puts it, with the parts
    /// in place by then ([`first_insertions`]): put it in place with some grasp
    /// ([`Self::fits_alone`]), or at least hold it there. For [`crate::backend::reach`].
    pub(super) fn reach(&mut self, arm: usize, k: usize) -> crate::backend::reach::Reach {
        let saved = self.snapshot;
        if let Some((s, before)) = self.ahead.get(k).cloned().flatten() {
            self.snapshot = s;
            self.in_place = before;
        }
        let frames = PartFrames::new(&self.asm.parts[k], &self.analysis.parts[k]);
        let (mut why, mut holds) = (None, false);
        let mut puts = false;
        // With the fingers, then (a screw) with the screw tool.
        let screw = self.tool_for(arm, k);
        for tool in [false, true].into_iter().filter(|&t| !t || screw) {
            let judge = |b: &Self| {
                let (mut puts, mut holds, mut why) = (false, false, None);
                for g in b.grasp_candidates(k) {
                    match b.misfit(arm, k, &frames.with_grasp(g)) {
                        None => {
                            (puts, holds) = (true, true);
                            break;
                        }
                        Some(m) => {
                            holds = holds || !m.at_final;
                            why.get_or_insert(m.why);
                        }
                    }
                }
                (puts, holds, why)
            };
            let (p, h, w) = if tool {
                self.with_tool(arm, k, judge)
            } else {
                judge(self)
            };
            (puts, holds) = (puts || p, holds || h);
            if why.is_none() {
                why = w;
            }
            if puts {
                break;
            }
        }
        self.in_place.clear();
        self.snapshot = saved;
        crate::backend::reach::Reach {
            puts_in_place: (!puts).then(|| why.unwrap_or_else(|| "no grasp".into())),
            holds_in_place: holds,
        }
    }

    /// Why [`Self::fits_alone`] is false; `None` if it fits.
    fn misfit(&self, arm: usize, k: usize, f: &PartFrames) -> Option<Misfit> {
        let tcp = self.options.gripper.tcp;
        // The part and what moves with it (a shaft in its motor goes through the plate too).
        let names: Vec<&str> = (self.moving_with(k).into_iter())
            .map(|j| self.asm.parts[j].name.as_str())
            .collect();
        let flange =
            |pose: &Isometry3<f64>| poses::flange_target(&poses::grasp_target(pose, f), tcp);
        let width = Some(closed_width(f));
        let at = |pose: &Isometry3<f64>, what: &str| {
            (self
                .ik_free_opening(arm, &flange(pose), &names, width)
                .err())
            .map(|e| format!("at the {what}: {e}"))
        };
        let misfit = |at_final: bool, why: String| Misfit { at_final, why };
        let goal = self.insertion_goal(k);
        let in_air = self.partner.onto_in_air.get(k).copied().flatten();
        let place = match in_air {
            Some(p) => format!("place on {} held in the air", self.asm.parts[p].name),
            None => "final pose".into(),
        };
        // Onto a part held in the air: past the hand that holds it, that arm standing there.
        let mut assumed = false;
        if in_air.is_some() {
            if let Some(why) = self.holder_in_the_path(k, None) {
                return Some(misfit(true, why));
            }
            if let Some(why) = self.hand_meets_held_parent(arm, k, f) {
                return Some(misfit(true, why));
            }
            let hand = in_air.and_then(|p| self.holder_hand(p));
            if let (Some((holder, flange, _)), None) = (hand, self.hypothesis.posture.get()) {
                if let Ok(q) = self.ik(holder, &flange, &self.arms[holder].q) {
                    self.hypothesis.posture.set(Some((holder, q)));
                    assumed = true;
                }
            }
        }
        let checks = || {
            if let Some(why) = at(&goal, &place) {
                return Some(misfit(true, why));
            }
            let distant = self.insertion_distant(k)?;
            at(&distant, "pre-contact pose").map(|why| misfit(false, why))
        };
        let failed = checks();
        if assumed {
            self.hypothesis.posture.set(None);
        }
        // Where the hand cannot hold it at its place, it may let go short of it and push it
        // home ([`super::push`]).
        let push = !self.hypothesis.held_home.get() && self.pushable(k);
        if push && failed.as_ref().is_some_and(|m| m.at_final) {
            let (distant, scene) = (self.insertion_distant(k), self.collision_scene(arm, width));
            let fits_short = |short: &Isometry3<f64>| {
                at(short, "place").is_none()
                    && distant.is_none_or(|d| at(&d, "pre-contact pose").is_none())
                    && distant.is_none_or(|d| {
                        (scene.world)
                            .hand_sweep(arm, &flange(&d), &flange(short), &names, SWEEP_STEP)
                            .is_ok()
                    })
            };
            if self.push_distance(arm, k, &goal, fits_short).is_some() {
                return None;
            }
        }
        if failed.is_some() {
            return failed;
        }
        let distant = self.insertion_distant(k)?;
        // The hand on the way in, too: pads across the axis pass through what the part goes
        // into.
        let scene = self.collision_scene(arm, width);
        (scene.world)
            .hand_sweep(arm, &flange(&distant), &flange(&goal), &names, SWEEP_STEP)
            .err()
            .map(|e| misfit(false, format!("on the way in: {e}")))
    }

    /// Per part, the kitting orientation for the grasp its picker arm will use: the candidate
    /// that holds the part most naturally at the pose its first insertion puts it (pointing away
    /// from the arm's base) with the arm reaching that pose past the parts in place by then
    /// ([`first_insertions`]), turned upright. `None` where there is no picker or no candidate is
    /// reachable (the document's or the default orientation is kept).
    pub(super) fn kitting_turns(&mut self) -> Vec<Option<UnitQuaternion<f64>>> {
        let saved = self.snapshot;
        self.crowded.clear();
        let n = self.asm.parts.len();
        self.kitted = vec![None; n];
        self.tooled.clear();
        let mut turns = vec![None; n];
        // A part put on one held in the air is judged with the hand that holds that one, as
        // its own kitting turn has it hold it: those parts last.
        let (onto_air, first): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&k| self.partner.onto_in_air[k].is_some());
        for k in first.into_iter().chain(onto_air) {
            let Some(arm) = self.pickers.get(k).copied().flatten() else {
                continue;
            };
            if let Some((s, before)) = self.ahead.get(k).cloned().flatten() {
                self.snapshot = s;
                self.in_place = before;
            }
            let mut turn = self.kitting_turn(arm, k);
            if turn.is_none() && self.tool_for(arm, k) {
                // No finger grasp puts the screw in: the screw tool, if it does, the screw
                // standing head up in its tray.
                turn = self.with_tool(arm, k, |b| b.kitting_turn(arm, k));
                if turn.is_some() {
                    self.tooled.insert(k);
                }
            }
            self.in_place.clear();
            if let (Some((_, _, false)), Some(&Some((other, part)))) =
                (turn, self.partner.held.get(k))
            {
                self.crowded.push(format!(
                    "look-ahead: no grasp of {} by the {} arm leaves the {} arm room to put {} on it while it holds it (the plan holds it until secured; blocked there, the dispatcher has it let go of first)",
                    self.asm.parts[k].name,
                    self.arms[arm].name,
                    self.arms[other].name,
                    self.asm.parts[part].name
                ));
            }
            if let Some((t, g, _)) = turn {
                (turns[k], self.kitted[k]) = (Some(t), Some(g));
            }
        }
        self.snapshot = saved;
        turns
    }

    /// The kitting turn of part `k` for arm `arm`, the grasp it is for, and whether that grasp
    /// leaves the other arm room ([`Self::leaves_room`]; true where no other arm comes).
    fn kitting_turn(
        &self,
        arm: usize,
        k: usize,
    ) -> Option<(UnitQuaternion<f64>, Isometry3<f64>, bool)> {
        let a = self.arms.get(arm)?;
        let p = &self.asm.parts[k];
        let frames = PartFrames::new(p, &self.analysis.parts[k]);
        let final_pose = self.insertion_goal(k);
        let base = a.base.translation.vector;
        // The best so far: score, grasp, whether it leaves room, whether it stands the part tall.
        let mut best: Option<(f64, Isometry3<f64>, bool, bool)> = None;
        // A slender part stood on its end in its tray only if nothing else fits
        // ([`super::synth::slender`]).
        let (tall, others): (Vec<_>, Vec<_>) = (self.grasp_candidates(k).into_iter())
            .filter(|g| waits_in_tray(p.shape.as_ref(), &upright(g)))
            .partition(|g| stands_slender(p.shape.as_ref(), &upright(g)));
        for (pass, g) in
            (others.into_iter().map(|g| (false, g))).chain(tall.into_iter().map(|g| (true, g)))
        {
            if pass && best.as_ref().is_some_and(|b| !b.3) {
                break; // found among the others
            }
            let f = frames.with_grasp(g);
            if !self.fits_alone(arm, k, &f) {
                if super::tracing() {
                    let e = poses::grasp_target(&final_pose, &f);
                    let tcp = self.options.gripper.tcp;
                    let flange = poses::flange_target(&e, tcp);
                    let (a, x) = (e.rotation * Vector3::x(), flange.rotation * Vector3::x());
                    let why = self.misfit(arm, k, &f).map(|m| m.why).unwrap_or_default();
                    eprintln!(
                        "kitting candidate for {}: approach ({:.2} {:.2} {:.2}), pads along ({:.2} {:.2} {:.2}), grasp point {:.4?}: {why}",
                        p.name, a.x, a.y, a.z, x.x, x.y, x.z, g.translation.vector.as_slice()
                    );
                }
                continue;
            }
            let (bonus, room) = self.room_score(arm, k, &f);
            let score = naturalness(&final_pose, &f, &base) + bonus;
            if best.as_ref().is_none_or(|(s, ..)| score > *s + 1e-9) {
                best = Some((score, g, room, pass));
            }
        }
        if let (Some((_, g, room, tall)), true) = (&best, super::tracing()) {
            eprintln!(
                "kitting grasp for {}: grasp point {:.4?}, leaves room {room}, stood on end {tall}",
                p.name,
                g.translation.vector.as_slice()
            );
        }
        best.map(|(_, g, room, _)| (upright(&g), g, room))
    }

    /// Whether arm `arm` reaches part `k` lying at `pose` with `f` now, collision-free: the
    /// pre-contact pose, and the grasp pose with the pads open around the part (the straight
    /// approach between them is the grasp's own sweep; open pads must not land on the part's
    /// neighbours in the tray). Coming straight down, the pads end at the grasp point, above
    /// the table, so the table is left out there (a thin part's grasp point is within the
    /// planner's margin of it) if that point is at least [`TIPS_OVER_TABLE`] above it (an o2ac
    /// grasp of the WRS idler spacer has the fingertips at its far end face, which stands on
    /// the table: the pads ground on it and the hand pressed on the table); tilted, their lower
    /// edges reach below it (a screw dropped on its side, taken at a slant, had the pads dig
    /// into the table and kick the arm).
    pub(super) fn reaches_at(
        &self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        f: &PartFrames,
    ) -> bool {
        let p = &self.asm.parts[k];
        let tcp = self.options.gripper.tcp;
        poses::grasp_approach(pose, f, super::skills::MARGIN).is_ok_and(|a| {
            let distant = poses::flange_target(&a.distant, tcp);
            let exact = poses::flange_target(&a.exact, tcp);
            let down = straight_down(&(exact.rotation * Vector3::z()));
            let tips_clear = a.exact.translation.vector.z >= TIPS_OVER_TABLE;
            let ignored: &[&str] = if down && tips_clear {
                &[p.name.as_str(), "table"]
            } else {
                &[p.name.as_str()]
            };
            // Both with the pads as the grasp opens them (a gripper left wide open by the
            // last release would hit the tray neighbours where the opened one does not).
            let open = Some(open_width(self, f));
            self.ik_free_opening(arm, &distant, &[p.name.as_str()], open)
                .is_ok()
                && self.ik_free_opening(arm, &exact, ignored, open).is_ok()
        })
    }

    /// The grasp frames for arm `arm` to take part `k` lying at `pose`: of the candidates that
    /// approach from above (within 60° of straight down) and are reachable without collision
    /// now, the most natural one that also puts the part in place ([`Self::fits_alone`]; with
    /// the other arm gone home if it is in the way), preferring those that leave the other arm
    /// room. An error where none puts it in place: the part is not taken (the dispatcher leaves
    /// it out and says why), as where none is even reachable now. A part in place is taken from
    /// any side the hand reaches.
    pub(super) fn choose_grasp(
        &self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
    ) -> Result<PartFrames, Failure> {
        let p = &self.asm.parts[k];
        let frames = PartFrames::new(p, &self.analysis.parts[k]);
        let tcp = self.options.gripper.tcp;
        let final_pose = self.insertion_goal(k);
        let mut all = self.grasp_candidates(k);
        // Not one that did not hold it as chosen before.
        if let Some(refused) = self.refused.get(&k) {
            let same = |r: &Isometry3<f64>, g: &Isometry3<f64>| {
                let (dp, da) = crate::kinematics::pose_error(r, g);
                dp < 1e-6 && da < 1e-6
            };
            all.retain(|g| !refused.iter().any(|r| same(r, g)));
        }
        let tried = all.len();
        if all.is_empty() {
            return Err(Failure::Unreachable(self.no_grasp_why(k)));
        }
        // A part in place (held for a screw, taken over from the arm that put it there) is
        // taken from wherever the hand fits: no table under it, and it goes nowhere.
        let in_place = self.in_place(k);
        if !in_place {
            // A round part that rolled where it lies: its grasps turned to come straight down
            // first ([`rolled_down`]).
            let com = Translation3::from(p.center_of_mass.coords);
            let rolled =
                (all.iter()).filter_map(|g| rolled_down(p.shape.as_ref(), &pose.rotation, &com, g));
            all = rolled.collect::<Vec<_>>().into_iter().chain(all).collect();
        }
        let from_above = |g: &Isometry3<f64>| in_place || from_above(pose, g);
        let now = |f: &PartFrames| self.reaches_at(arm, k, pose, f);
        // How naturally the arm holds the part at its final pose: the gripper pointing away
        // from the arm's base (reaching out, not back towards itself).
        let base = self.arms[arm].base.translation.vector;
        let outward = |f: &PartFrames| naturalness(&final_pose, f, &base);
        let mut candidates: Vec<PartFrames> = (all.iter().copied())
            .filter(from_above)
            .map(|g| frames.with_grasp(g))
            .filter(now)
            .collect();
        if candidates.is_empty() && !in_place {
            // Taken by its full length, the tips at the end face it stands on (an o2ac grasp
            // of the WRS idler spacer): the same grasps with the tips raised off the table.
            candidates = (all.iter())
                .filter(|g| from_above(g))
                .filter_map(|g| self.tips_raised(k, pose, &frames, g))
                .filter(now)
                .collect();
        }
        if super::tracing() {
            for f in &candidates {
                let e = poses::grasp_target(&final_pose, f);
                let flange = poses::flange_target(&e, tcp);
                let (a, x) = (e.rotation * Vector3::x(), flange.rotation * Vector3::x());
                eprintln!(
                    "grasp candidate for {}: approach ({:.2} {:.2} {:.2}), pads along ({:.2} {:.2} {:.2}), grasp point {:.4?}: {}",
                    p.name,
                    a.x,
                    a.y,
                    a.z,
                    x.x,
                    x.y,
                    x.z,
                    f.grasp_about_com.translation.vector.as_slice(),
                    self.misfit(arm, k, f).map_or_else(|| "fits".into(), |m| m.why)
                );
            }
        }
        let best = |b: &Self| {
            let mut best: Option<(f64, &PartFrames)> = None;
            // At the final pose: the hand around the part, clear of everything else there (its
            // parent included: pads that would touch the parent's edge push it off its seat).
            for f in candidates
                .iter()
                .filter(|f| in_place || b.fits_alone(arm, k, f))
            {
                let score = outward(f) + b.room_score(arm, k, f).0;
                if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
                    best = Some((score, f));
                }
            }
            best.map(|(_, f)| *f)
        };
        // None fits with the other arm where it is: with it gone home, having let go of what it
        // holds in place (the dispatcher has it let go first when it is in the way).
        let chosen = best(self).or_else(|| self.with_other_arm_gone(arm, best));
        match (chosen, candidates.first()) {
            (Some(f), _) => Ok(f),
            // None even reachable where it lies; say so only where some grasp would put it in
            // place (the BDU's set screws have none that keeps the hand off the plate next to
            // their hub, however they lie).
            (None, None) => {
                let mut frames_of = all.iter().map(|g| frames.with_grasp(*g));
                if frames_of.any(|f| self.fits_alone(arm, k, &f)) {
                    return Err(Failure::Unreachable(format!(
                        "no grasp of {} ({} tried) reaches it where it lies from above, collision-free",
                        p.name, tried
                    )));
                }
                let why = (all.first())
                    .and_then(|g| self.misfit(arm, k, &frames.with_grasp(*g)))
                    .map_or_else(String::new, |m| m.why);
                Err(Failure::Unreachable(format!(
                    "no grasp of {} ({} tried) lets the {} arm put it in place, however it lies (the first: {why})",
                    p.name, tried, self.arms[arm].name
                )))
            }
            (None, Some(f)) => {
                // Why the first fails with the other arm gone: what no letting go mends.
                let why = self.with_other_arm_gone(arm, |b| {
                    b.misfit(arm, k, f).map_or_else(String::new, |m| m.why)
                });
                Err(Failure::Unreachable(format!(
                    "no grasp of {} lets the {} arm put it in place ({} grasps reach it where it lies; the first: {why})",
                    p.name,
                    self.arms[arm].name,
                    candidates.len(),
                )))
            }
        }
    }
}

/// Per part, the snapshot of its first insertion (Insert, Screw or Shift) in `seq` and the
/// parts in place just before it (grounded, delivered or inserted earlier, and not taken off
/// again): what the arm holding it will meet there. `None` for a part never inserted.
pub(super) fn first_insertions(
    asm: &crate::model::Assembly,
    seq: &crate::interpret::SkillSequence,
) -> Vec<Option<(usize, Vec<usize>)>> {
    use crate::interpret::SkillKind;
    let index = |name: Option<&str>| name.and_then(|n| asm.parts.iter().position(|p| p.name == n));
    let last = asm.snapshots.len().saturating_sub(1);
    let mut in_place: Vec<usize> = (0..asm.parts.len())
        .filter(|&k| asm.parts[k].grounded)
        .chain(
            asm.relations
                .iter()
                .filter(|r| r.presatisfied)
                .map(|r| r.child),
        )
        .collect();
    let mut out = vec![None; asm.parts.len()];
    for s in &seq.skills {
        let Some(k) = index(s.moved()) else { continue };
        match s.kind {
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift => {
                let snapshot = s
                    .snapshot
                    .as_deref()
                    .and_then(|n| asm.snapshots.iter().position(|x| x.name == n))
                    .unwrap_or(last);
                out[k].get_or_insert_with(|| (snapshot, in_place.clone()));
                if !in_place.contains(&k) {
                    in_place.push(k);
                }
            }
            SkillKind::Release if s.removal => in_place.retain(|&j| j != k),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cylinder_closes_the_gripper_to_its_diameter_in_any_direction() {
        let frames = |x: Vector3<f64>| PartFrames {
            center_of_mass: nalgebra::Point3::origin(),
            grasp_about_com: Isometry3::from_parts(
                nalgebra::Translation3::identity(),
                UnitQuaternion::rotation_between(&Vector3::x(), &x).unwrap(),
            ),
            bbox_about_com: None,
            cylinder: Some((Vector3::z(), 0.00275, 0.0065)),
        };
        // Across the axis at 45°: the diameter, not the 7.8 mm diagonal of its box.
        let w = closed_width(&frames(Vector3::new(1.0, 1.0, 0.0).normalize()));
        assert!((w - 0.0055).abs() < 1e-12, "{w}");
        // Along the axis: its length.
        assert!((closed_width(&frames(Vector3::z())) - 0.013).abs() < 1e-12);
    }
}
