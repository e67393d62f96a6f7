//! Dual-arm look-ahead: a part one arm holds in place while the other arm puts a part on it (the
//! thesis's "hold until secured") must be held so that the other arm can still get there. The
//! grasp of the held part is chosen with the other arm's insertion in view.

use std::cell::Cell;

use nalgebra::{Isometry3, Translation3};

use super::grasps::closed_width;
use super::RapierBackend;
use crate::backend::motion::{CollisionWorld, Obstacle};
use crate::interpret::{SkillKind, SkillSequence};
use crate::kinematics::poses::{self, PartFrames};
use crate::kinematics::Joints;
use crate::model::Assembly;

/// How close a part going onto a part held in the air may pass the holding hand, metres.
const PATH_MARGIN: f64 = 0.002;
/// Spacing of the hand poses checked along that way, metres.
const PATH_STEP: f64 = 0.002;

/// What collision checks assume instead of the cell as it is: one arm at another posture (the
/// look-ahead's holding arm where it will hold), and one arm having let go of what it holds (its
/// parts stay where they are as obstacles; the arm is at `posture`, its home).
#[derive(Debug, Default)]
pub(super) struct Hypothesis {
    /// One arm's assumed posture.
    pub posture: Cell<Option<(usize, Joints)>>,
    /// An arm assumed to have let go of its part.
    pub let_go: Cell<Option<usize>>,
    /// Only grasps that hold the part where it ends count, none that lets go of it short of its
    /// place to push it home ([`super::push`]): tried first.
    pub held_home: Cell<bool>,
    /// An arm assumed to hold its screw tool for a part ([`super::tool`]): (arm, part). The
    /// arm's hand is modelled with it and the part's grasps are the tool's.
    pub tool: Cell<Option<(usize, usize)>>,
}

/// Where the plan has one arm hold a part while the other arm puts a part on it.
#[derive(Debug, Clone, Default)]
pub(super) struct Partners {
    /// Per part, the (arm, part) that the other arm inserts onto it while the arm that inserted
    /// it still holds it in place, the first time this happens; `None` for every other part.
    pub held: Vec<Option<(usize, usize)>>,
    /// Per part, whether the other arm inserts a part onto it while it is held in the air (a
    /// subassembly built between the arms, e.g. the perfume's spring on its straw).
    pub in_air: Vec<bool>,
    /// Per part, the part it is first inserted onto if the other arm holds that one in the air
    /// then: the insertion happens where that arm holds it, not at the final pose.
    pub onto_in_air: Vec<Option<usize>>,
}

/// The [`Partners`] of `seq`.
pub(super) fn partners(asm: &Assembly, seq: &SkillSequence) -> Partners {
    let index = |name: Option<&str>| name.and_then(|n| asm.parts.iter().position(|p| p.name == n));
    let mut out = vec![None; asm.parts.len()];
    let mut in_air = vec![false; asm.parts.len()];
    let mut onto_in_air = vec![None; asm.parts.len()];
    let mut inserted = vec![false; asm.parts.len()];
    // Per arm: the part it holds and whether that part is inserted yet.
    let mut holding: Vec<Option<(usize, bool)>> = vec![None; seq.cell.arms.len()];
    for s in &seq.skills {
        let (Some(arm), Some(k)) = (s.arm, index(s.moved())) else {
            continue;
        };
        if arm >= holding.len() {
            continue;
        }
        match s.kind {
            SkillKind::Grasp => holding[arm] = Some((k, false)),
            SkillKind::Release => holding[arm] = None,
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift => {
                if let Some(onto) = index(s.onto()) {
                    let held_by = |inserted: bool| {
                        (0..holding.len()).any(|a| a != arm && holding[a] == Some((onto, inserted)))
                    };
                    if held_by(true) {
                        out[onto].get_or_insert((arm, k));
                    }
                    in_air[onto] |= held_by(false);
                    if !inserted[k] && held_by(false) {
                        onto_in_air[k] = Some(onto);
                    }
                }
                inserted[k] = true;
                if holding[arm].is_some_and(|(h, _)| h == k) {
                    holding[arm] = if s.kind == SkillKind::Screw {
                        None // the screw skill lets go of its screw
                    } else {
                        Some((k, true))
                    };
                }
            }
            _ => {}
        }
    }
    Partners {
        held: out,
        in_air,
        onto_in_air,
    }
}

impl RapierBackend<'_> {
    /// Whether arm `arm` holding `k` with `f` at its goal pose leaves the other arm a way to put
    /// its part on `k` ([`partners`]): some grasp of that part reaches its goal and pre-contact
    /// poses with `arm` standing where it holds `k`; held in the air, whether it leaves the
    /// parts put on it their way in ([`Self::leaves_path`]). True where no other arm comes.
    pub(super) fn leaves_room(&self, arm: usize, k: usize, f: &PartFrames) -> bool {
        let Some(&Some((other, part))) = self.partner.held.get(k) else {
            return self.leaves_path(arm, k, f);
        };
        let tcp = self.options.gripper.tcp;
        let e = poses::grasp_target(&self.goal_pose(k), f);
        let name = self.asm.parts[k].name.as_str();
        let Ok(q) = self.ik_free_opening(
            arm,
            &poses::flange_target(&e, tcp),
            &[name],
            Some(closed_width(f)),
        ) else {
            return false;
        };
        self.hypothesis.posture.set(Some((arm, q)));
        let frames = PartFrames::new(&self.asm.parts[part], &self.analysis.parts[part]);
        let fits = |b: &Self| {
            (b.grasp_candidates(part).into_iter())
                .any(|g| b.fits_alone(other, part, &frames.with_grasp(g)))
        };
        // A screw also with the screw tool, as the kitting scene may choose it.
        let room = fits(self) || (self.tool_for(other, part) && self.with_tool(other, part, fits));
        self.hypothesis.posture.set(None);
        room
    }

    /// The hand that will hold `parent` in the air for the other arm's insertions: the arm,
    /// its flange at the standby pose, and the pads' closed width. Taken from the hand as it
    /// holds `parent` now, else from the grasp its kitting turn was chosen for.
    pub(super) fn holder_hand(&self, parent: usize) -> Option<(usize, Isometry3<f64>, f64)> {
        if let Some(w) = &self.world {
            if let Some(arm) = (0..self.arms.len()).find(|&a| w.held(a) == Some(parent)) {
                let in_hand = self.flange_measured(arm).inverse() * w.pose(parent)?;
                let width = w.opening(arm).unwrap_or(0.0);
                return Some((
                    arm,
                    self.standby_pose(arm, parent) * in_hand.inverse(),
                    width,
                ));
            }
        }
        let arm = self.pickers.get(parent).copied().flatten()?;
        let frames = PartFrames::new(&self.asm.parts[parent], &self.analysis.parts[parent]);
        let f = match self.kitted.get(parent).copied().flatten() {
            Some(g) => frames.with_grasp(g),
            None => frames,
        };
        let tcp = self.options.gripper.tcp;
        let at = poses::grasp_target(&self.standby_pose(arm, parent), &f);
        Some((arm, poses::flange_target(&at, tcp), closed_width(&f)))
    }

    /// Why part `k`, put onto a part held in the air, cannot get there past the hand holding
    /// that part (`hand`: arm, flange, closed width; else [`Self::holder_hand`]): the part's
    /// way in (pre-contact pose to its place) must keep clear of that hand's palm and pads.
    /// Checked as the hand swept the other way past the part at its place (the same relative
    /// motion). `None` where it is clear or `k` goes onto nothing held in the air.
    pub(super) fn holder_in_the_path(
        &self,
        k: usize,
        hand: Option<(usize, Isometry3<f64>, f64)>,
    ) -> Option<String> {
        let parent = self.partner.onto_in_air.get(k).copied().flatten()?;
        let (holder, flange, width) = hand.or_else(|| self.holder_hand(parent))?;
        let goal = self.insertion_goal(k);
        let distant = self.insertion_distant(k)?;
        // The part and what comes with it (set screws delivered standing out of a pulley's
        // hub met the pads holding its shaft).
        let to_goal = goal * self.goal_pose(k).inverse();
        let obstacles = self.moved_obstacles(self.group(k), &to_goal);
        // The hands and the parts only; a straight, slow insertion: closer than the planner's
        // margin is still clear.
        let world = CollisionWorld {
            arms: self.arm_models(holder, Some(width)),
            obstacles,
            margin: PATH_MARGIN,
        };
        let back = goal.translation.vector - distant.translation.vector;
        let from = Translation3::from(back) * flange;
        let hit = world
            .hand_sweep(holder, &from, &flange, &[], PATH_STEP)
            .err()?;
        Some(format!(
            "on its way onto {} held in the air: the {} hand holding it is in the way ({})",
            self.asm.parts[parent].name, self.arms[holder].name, hit
        ))
    }

    /// Why arm `arm`'s hand, holding `k` with `f`, meets the part `k` goes onto held in the air
    /// (or a part put on that one before `k`) on its way in or at `k`'s place there: the palm
    /// behind a pulley held by its back face met the end of the shaft it went onto, the other
    /// arm held that shaft stiffly, and the pulley shook loose when the hand let go. Checked
    /// with those parts where the standby pose holds them (the other arm may not hold them
    /// yet when the grasp is chosen). `None` where clear or `k` goes onto nothing in the air.
    pub(super) fn hand_meets_held_parent(
        &self,
        arm: usize,
        k: usize,
        f: &PartFrames,
    ) -> Option<String> {
        let (parent, at) = self.first_parent(k)?;
        self.partner.onto_in_air.get(k).copied().flatten()?;
        let on_it =
            |j: usize| j == parent || self.first_parent(j).is_some_and(|(p, _)| p == parent);
        let before = self.ahead.get(k).cloned().flatten().map(|(_, b)| b);
        let there = std::iter::once(parent).chain(
            before
                .unwrap_or_default()
                .into_iter()
                .filter(|&j| j != k && on_it(j)),
        );
        let obstacles = self.moved_obstacles(there, &(at * self.goal_pose(parent).inverse()));
        let tcp = self.options.gripper.tcp;
        let flange =
            |pose: &Isometry3<f64>| poses::flange_target(&poses::grasp_target(pose, f), tcp);
        let world = CollisionWorld {
            arms: self.arm_models(arm, Some(closed_width(f))),
            obstacles,
            margin: super::skills::PLANNER_MARGIN,
        };
        let (goal, distant) = (self.insertion_goal(k), self.insertion_distant(k)?);
        let hit = world
            .hand_sweep(arm, &flange(&distant), &flange(&goal), &[], PATH_STEP)
            .err()?;
        Some(format!(
            "on its way onto {} held in the air: the {} hand meets it ({hit})",
            self.asm.parts[parent].name, self.arms[arm].name
        ))
    }

    /// The planner shapes of `parts` where `moved` takes them from their goal poses (a part and
    /// what comes with it, carried to where it is put on a part held in the air).
    fn moved_obstacles(
        &self,
        parts: impl IntoIterator<Item = usize>,
        moved: &Isometry3<f64>,
    ) -> Vec<Obstacle> {
        (parts.into_iter())
            .filter_map(|j| {
                let (local, shape) = self.obstacle_shape(j)?;
                Some(Obstacle {
                    label: self.asm.parts[j].name.clone(),
                    pose: moved * self.goal_pose(j) * local,
                    shape,
                })
            })
            .collect()
    }

    /// Whether arm `arm` holding `k` with `f` in the air leaves every part the other arm puts
    /// on it there its way in ([`Self::holder_in_the_path`]). True where none comes.
    pub(super) fn leaves_path(&self, arm: usize, k: usize, f: &PartFrames) -> bool {
        if !self.partner.in_air.get(k).copied().unwrap_or(false) {
            return true;
        }
        let tcp = self.options.gripper.tcp;
        let at = poses::grasp_target(&self.standby_pose(arm, k), f);
        let hand = Some((arm, poses::flange_target(&at, tcp), closed_width(f)));
        (0..self.asm.parts.len())
            .filter(|&j| self.partner.onto_in_air[j] == Some(k))
            .all(|j| self.holder_in_the_path(j, hand).is_none())
    }

    /// The arm other than `arm` holding a part in place (inserted), and that part, if `check`
    /// passes only with that arm having let go of it and gone home: the plan's "hold until
    /// secured" is what stands in the way (the dispatcher can then have it let go of first).
    pub(super) fn holder_in_the_way(
        &self,
        arm: usize,
        check: impl Fn(&Self) -> bool,
    ) -> Option<(usize, usize)> {
        let w = self.world.as_ref()?;
        // Holding a part in place, or the parent of what `arm` holds (a subassembly both hold).
        let mine = w.held(arm);
        let (holder, held) = (0..self.arms.len()).filter(|&h| h != arm).find_map(|h| {
            let k = w.held(h)?;
            let onto_mine = |&(c, p): &(usize, usize)| p == k && Some(c) == mine;
            (self.inserted.iter().any(|(c, _)| *c == k) || self.inserted.iter().any(onto_mine))
                .then_some((h, k))
        })?;
        let free = self.with_arm_gone(holder, check);
        free.then_some((holder, held))
    }

    /// `then` with arm `arm` assumed at home, having let go of what it holds (its parts stay
    /// where they are as obstacles).
    fn with_arm_gone<T>(&self, arm: usize, then: impl FnOnce(&Self) -> T) -> T {
        self.hypothesis
            .posture
            .set(Some((arm, self.arms[arm].home)));
        self.hypothesis.let_go.set(Some(arm));
        let out = then(self);
        self.hypothesis.posture.set(None);
        self.hypothesis.let_go.set(None);
        out
    }

    /// `then` with the arm other than `arm` gone ([`Self::with_arm_gone`]); as it is where
    /// there is no other arm.
    pub(super) fn with_other_arm_gone<T>(&self, arm: usize, then: impl FnOnce(&Self) -> T) -> T {
        match (0..self.arms.len()).find(|&a| a != arm) {
            Some(other) => self.with_arm_gone(other, then),
            None => then(self),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interpret::Cell;
    use crate::store::KnowledgeBase;

    fn partners_of(fixture: &str) -> (Assembly, Partners) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(fixture);
        let loaded = crate::import::load_document(&path).unwrap();
        let kb = KnowledgeBase::new().unwrap();
        let s = kb
            .insert_assembly(&loaded.assembly, &loaded.analysis, false)
            .unwrap();
        let g = kb.resolve_assembly(&s.graph).unwrap();
        crate::plan::plan_assembly(&kb, &g).unwrap();
        let seq = crate::interpret::interpret(&kb, &g, &Cell::with_arms(2)).unwrap();
        let p = partners(&loaded.assembly, &seq);
        (loaded.assembly, p)
    }

    #[test]
    fn a_part_held_in_place_and_one_held_in_the_air_are_told_apart() {
        let index = |asm: &Assembly, n: &str| asm.parts.iter().position(|p| p.name == n).unwrap();
        // The switch: the left arm holds the Baton in its case while the right puts the pin in.
        let (asm, p) = partners_of("fixtures/thesis/switch.json");
        let (baton, pin) = (index(&asm, "Baton:1"), index(&asm, "Pin:1"));
        assert_eq!(p.held[baton], Some((1, pin)));
        assert!(p.in_air.iter().all(|&a| !a));
        // The perfume: the right arm holds the straw in the air while the left puts the spring on.
        let (asm, p) = partners_of("fixtures/thesis/perfume.json");
        let straw = index(&asm, "Straw:1");
        assert!(p.in_air[straw]);
        assert_eq!(p.held[straw], None);
        let spring = index(&asm, "Spring:1");
        assert_eq!(p.onto_in_air[spring], Some(straw));
        assert_eq!(p.onto_in_air[straw], None);
    }
}
