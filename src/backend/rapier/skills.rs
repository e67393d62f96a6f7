//! The skills as physics: Grasp, Insert, Screw, Unscrew, Shift and Release as arm motions,
//! finger closing and joints made or removed, each checked against what the cell then shows.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use rand::Rng;
use rapier3d::prelude::SharedShape;

use super::report::SkillOutcome;
use super::RapierBackend;
use crate::backend::motion::{ArmModel, CollisionWorld, Held, Obstacle};
use crate::backend::{Command, Failure};
use crate::interpret::SkillKind;
use crate::kinematics::poses;
use crate::kinematics::{pose_error, Ur};

/// Margin of the pre-contact poses around the bounding boxes, metres.
pub(super) const MARGIN: f64 = 0.03;
/// Speed (fraction of the limits) of moves in contact or close to it.
pub(super) const SLOW: f64 = 0.15;
/// A held part moving more than this in the hand counts as a slip, metres. The fixed grasp
/// joint on the arm's last link gives a few millimetres under fast moves; fine placement
/// measures the part anyway, so only a part leaving the hand matters.
const SLIP: f64 = 1e-2;
/// How far a grasped part is lifted out of its tray (after the first centimetre), metres:
/// clear of its neighbours' boxes with the planner's margin even if it sits tilted in the hand.
const LIFT: f64 = 0.09;
/// How much wider than the part the pads open to let go, metres.
pub(super) const RELEASE_CLEARANCE: f64 = 0.03;
/// How far the open pads stand off each side of the part they close on, metres: more than the
/// kitting and grasp noise, less than the gap to the neighbours in the tray.
pub(super) const GRASP_CLEARANCE: f64 = 0.012;

/// What a collision query needs for one arm's move.
pub(super) struct CollisionScene {
    pub world: CollisionWorld,
    pub held: Vec<Held>,
}

/// A part's shape for the planner, posed in the part frame: a cylinder primitive as itself
/// (its box's corners would keep a gripper's pads off a neighbouring screw head they clear),
/// anything else as its bounding box.
pub(super) fn planner_shape(part: &crate::model::Part) -> Option<(Isometry3<f64>, SharedShape)> {
    if let Some(crate::model::Shape::Cylinder {
        radius,
        height,
        pose,
    }) = &part.shape
    {
        // parry's cylinders run along Y.
        let up = nalgebra::UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            std::f64::consts::FRAC_PI_2,
        );
        let shape = SharedShape::cylinder((height / 2.0) as f32, *radius as f32);
        return Some((pose * up, shape));
    }
    let b = part.bounding_box?;
    let half = (b.max - b.min) / 2.0;
    let centre = nalgebra::center(&b.min, &b.max);
    Some((
        Isometry3::translation(centre.x, centre.y, centre.z),
        SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32),
    ))
}

/// How far the planner keeps the arms and what they carry from everything else, metres (the
/// pads, which touch what they take, only [`crate::backend::motion`]'s pad margin).
pub(super) const PLANNER_MARGIN: f64 = 0.005;

impl RapierBackend<'_> {
    /// Every arm's kinematic model with its gripper as it is now: the palm and the two pads at
    /// their current opening (`arm`'s at `opening` if given; the moving arm opens fully before a
    /// grasp and is closed on its part while carrying).
    pub(super) fn arm_models(&self, arm: usize, opening: Option<f64>) -> Vec<ArmModel> {
        let spec = self.options.gripper;
        let palm_len = (spec.tcp - spec.pad[2]).max(0.02);
        let tool = |opening: f64| {
            let pad = |side: f64| {
                (
                    Isometry3::translation(
                        side * (opening / 2.0 + spec.pad[0] / 2.0),
                        0.0,
                        spec.tcp - spec.pad[2] / 2.0,
                    ),
                    SharedShape::cuboid(
                        (spec.pad[0] / 2.0) as f32,
                        (spec.pad[1] / 2.0) as f32,
                        (spec.pad[2] / 2.0) as f32,
                    ),
                )
            };
            let palm = (
                Isometry3::translation(0.0, 0.0, palm_len / 2.0),
                SharedShape::cuboid(
                    crate::backend::physics::PALM_HALF[0] as f32,
                    crate::backend::physics::PALM_HALF[1] as f32,
                    (palm_len / 2.0) as f32,
                ),
            );
            (vec![palm], vec![pad(1.0), pad(-1.0)])
        };
        self.arms
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let opening = opening
                    .filter(|_| i == arm)
                    .or_else(|| self.world.as_ref().and_then(|w| w.opening(i)))
                    .unwrap_or(spec.stroke)
                    .clamp(0.0, spec.stroke);
                let (tool, pads) = tool(opening);
                ArmModel {
                    tool,
                    pads,
                    ..ArmModel::new(&a.name, Ur::UR5, a.base)
                }
            })
            .collect()
    }

    /// The kinematic collision scene for a move of `arm`: the table, both arms with their
    /// grippers (`arm`'s at `opening` if given, else as they are), every part not carried as its
    /// bounding box where it is, and the carried parts.
    pub(super) fn collision_scene(&self, arm: usize, opening: Option<f64>) -> CollisionScene {
        let arms = self.arm_models(arm, opening);
        let mut obstacles = self.cell_obstacles();
        let mut held = Vec::new();
        let Some(w) = &self.world else {
            // Before the cell is built (choosing kitting turns): the grounded parts, and those
            // taken as in place, where the current snapshot puts them.
            for (k, p) in self.asm.parts.iter().enumerate() {
                if !p.grounded && !self.in_place.contains(&k) {
                    continue;
                }
                if let Some((local, shape)) = planner_shape(p) {
                    obstacles.push(Obstacle {
                        label: p.name.clone(),
                        pose: self.goal_pose(k) * local,
                        shape,
                    });
                }
            }
            return CollisionScene {
                world: CollisionWorld {
                    arms,
                    obstacles,
                    margin: PLANNER_MARGIN,
                },
                held,
            };
        };
        let carriers: Vec<Option<usize>> =
            (0..self.asm.parts.len()).map(|k| self.carrier(k)).collect();
        for (k, p) in self.asm.parts.iter().enumerate() {
            let (Some((local, shape)), Some(pose)) = (planner_shape(p), w.pose(k)) else {
                continue;
            };
            match carriers[k].filter(|&a| Some(a) != self.hypothesis.let_go.get()) {
                Some(arm) => held.push(Held {
                    arm,
                    shape,
                    in_flange: self.flange_commanded(arm).inverse() * pose * local,
                    label: p.name.clone(),
                }),
                None => obstacles.push(Obstacle {
                    label: p.name.clone(),
                    pose: pose * local,
                    shape,
                }),
            }
        }
        CollisionScene {
            world: CollisionWorld {
                arms,
                obstacles,
                margin: PLANNER_MARGIN,
            },
            held,
        }
    }

    /// The arm carrying part `k`: holding it, or holding a part it is linked to (its parent, or
    /// a part linked onto it: a straw hanging from the spring seated on it).
    pub(super) fn carrier(&self, k: usize) -> Option<usize> {
        let w = self.world.as_ref()?;
        let holder = |j: usize| (0..self.arms.len()).find(|&a| w.held(a) == Some(j));
        if holder(k).is_none() {
            let child = self
                .links
                .iter()
                .find(|(c, (p, _))| *p == k && holder(**c).is_some());
            if let Some((&c, _)) = child {
                return holder(c);
            }
        }
        let mut part = k;
        for _ in 0..self.asm.parts.len() {
            if let Some(arm) = (0..self.arms.len()).find(|&a| w.held(a) == Some(part)) {
                return Some(arm);
            }
            if self.asm.parts[part].grounded {
                return None;
            }
            part = match self.links.get(&part) {
                Some((parent, _)) => *parent,
                None => return None,
            };
        }
        None
    }

    /// Runs one command.
    pub(super) fn run_skill(&mut self, c: &Command) -> Result<(), Failure> {
        let arm = self.arm(&c.arm)?;
        match c.kind {
            SkillKind::Grasp => {
                let k = self.part(c.part.as_deref())?;
                self.goes_through_missing(k, c.index)?;
                self.grasp(arm, k)
            }
            SkillKind::Release => self.release(arm, c.removal),
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift | SkillKind::Unscrew => {
                let part = self.part(c.part.as_deref())?;
                let onto = self.part(c.onto.as_deref())?;
                if self.world()?.held(arm) != Some(part) {
                    return Err(Failure::Invalid(format!(
                        "{} does not hold {}",
                        c.arm, self.asm.parts[part].name
                    )));
                }
                match c.kind {
                    SkillKind::Unscrew => self.unscrew(arm, part, onto),
                    kind => self.insert(arm, part, onto, kind),
                }
            }
            SkillKind::MultiContact => Err(Failure::Invalid(
                "no skill performs multi-contact actions yet".into(),
            )),
        }
    }

    /// The measured outcome of command `c`.
    pub(super) fn outcome(
        &self,
        c: &Command,
        start: f64,
        end: f64,
        result: &Result<(), Failure>,
    ) -> SkillOutcome {
        let arm = self.arm(&c.arm).ok();
        let part = self.part(c.part.as_deref()).ok();
        let predicted = part.and_then(|k| self.predicted_pose(c, k));
        let seen = part.and_then(|k| self.world.as_ref()?.pose(k));
        let error = predicted.zip(seen).map(|(p, s)| pose_error(&p, &s));
        let tracking = arm.map_or(0.0, |a| {
            pose_error(&self.flange_measured(a), &self.flange_commanded(a)).0 * 1e3
        });
        SkillOutcome {
            index: c.index,
            kind: c.kind.name().to_string(),
            arm: c.arm.clone(),
            part: c.part.clone(),
            onto: c.onto.clone(),
            start,
            end,
            outcome: match result {
                Ok(()) => "ok".into(),
                Err(f) => f.to_string(),
            },
            position_error_mm: error.map(|e| e.0 * 1e3),
            angle_error_deg: error.map(|e| e.1.to_degrees()),
            pad_contacts: self
                .closed_on
                .filter(|_| c.kind == SkillKind::Grasp && result.is_ok()),
            tracking_error_mm: tracking,
        }
    }

    /// Where the skill's effect puts part `k`: at its assembled pose on `onto` after Insert,
    /// Screw and Shift; where the hand holds it after Grasp (in hand, so as observed at the
    /// grasp: no prediction); unchanged after Release.
    fn predicted_pose(&self, c: &Command, k: usize) -> Option<Isometry3<f64>> {
        match c.kind {
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift => {
                let onto = self.part(c.onto.as_deref()).ok()?;
                Some(self.target(k, onto)?)
            }
            SkillKind::Release => self.released_at.map(|(_, p)| p),
            _ => None,
        }
    }

    /// Grasp: open, go to the pre-contact pose, approach, close until both pads touch, hold;
    /// a part lying in its tray is lifted and carried to the arm's standby pose.
    fn grasp(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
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
        let mut frames = self.choose_grasp(arm, k, &pose)?;
        let noise = self.options.grasp_noise;
        if noise > 0.0 {
            let (dx, dy) = (
                self.rng.random_range(-noise..=noise),
                self.rng.random_range(-noise..=noise),
            );
            frames = frames.with_grasp(frames.grasp_about_com * Translation3::new(dx, dy, 0.0));
        }
        let approach = poses::grasp_approach(&pose, &frames, MARGIN)
            .map_err(|e| Failure::Unreachable(format!("{name}: {e}")))?;
        let tcp = self.options.gripper.tcp;
        let stroke = self.options.gripper.stroke;
        let open = super::grasps::open_width(self, &frames);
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
        self.world()?.set_opening(arm, 0.0);
        let mut touching = [false; 2];
        for _ in 0..20 {
            self.settle(0.05)?;
            touching = self.world()?.pad_contacts(arm, k);
            if touching == [true, true] {
                break;
            }
        }
        if touching != [true, true] {
            self.world()?.set_opening(arm, stroke);
            self.settle(0.3)?;
            self.move_straight(arm, &poses::flange_target(&approach.distant, tcp), SLOW)?;
            return Err(Failure::Slip(format!(
                "the pads closed without touching {name} on both sides (pads touching: {touching:?})"
            )));
        }
        self.settle(0.1)?;
        self.closed_on = Some(self.world()?.pad_contacts(arm, k));
        self.world()?.hold(arm, k);
        let held = self.take_up(arm, k, pose);
        if let Err(f) = &held {
            // A failed Grasp holds nothing (the dispatcher may leave the part out): a part
            // taken and then stuck on the way up is let go where it is.
            if !matches!(f, Failure::Slip(_)) && self.world()?.held(arm) == Some(k) {
                self.world()?.let_go(arm);
                self.world()?.set_opening(arm, stroke);
                self.settle(0.5)?;
            }
        }
        held
    }

    /// After the pads closed on `k` (lying at `pose`): eases the grip and lifts the part to
    /// the standby pose, or holds it where it is if it is in place.
    fn take_up(&mut self, arm: usize, k: usize, pose: Isometry3<f64>) -> Result<(), Failure> {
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

    /// Insert, Screw and Shift: bring held `k` to the pre-contact pose on `onto`, along the
    /// insertion axis into place (turning the last pitch for a screw), measure and correct, and
    /// secure or seat it as its relation says.
    fn insert(
        &mut self,
        arm: usize,
        k: usize,
        onto: usize,
        kind: SkillKind,
    ) -> Result<(), Failure> {
        let target = self
            .target(k, onto)
            .ok_or_else(|| Failure::Invalid("a part without geometry".into()))?;
        let axis = self.insertion_axis(k, onto);
        // A screw turns about the axis through its place.
        let point = Point3::from(target.translation.vector);
        // A part moved now (loosened, delivered partly screwed, seated) leaves its old joint.
        if let Some((_, joint)) = self.links.remove(&k) {
            self.world()?.detach(joint);
        }
        self.inserting = Some((k, onto));
        let seen = self.world()?.pose(k).unwrap_or(target);
        let in_hand = self.flange_measured(arm).inverse() * seen;
        let flange_for = |part: &Isometry3<f64>| part * in_hand.inverse();
        // Put in again where something pushed it a little out of its place (the idler shaft
        // by its end cap): from where it is, not backed out past what is around it.
        let (dp, da) = pose_error(&seen, &target);
        let again = kind == SkillKind::Insert && self.inserted.contains(&(k, onto));
        if kind != SkillKind::Shift && !(again && dp < 5e-3 && da < 5f64.to_radians()) {
            let distance = self.approach_distance(k, onto);
            let distant = flange_for(&(Translation3::from(-axis.into_inner() * distance) * target));
            let ready = match kind {
                SkillKind::Screw => self.move_to_turn(arm, &distant, &point, &axis),
                _ => self.move_to(arm, &distant),
            };
            match ready {
                Err(f @ (Failure::Collision(_) | Failure::PathNotFound(_))) => {
                    let clear = |b: &Self| b.ik_free(arm, &distant, &[]).is_ok();
                    return Err(match self.holder_in_the_way(arm, clear) {
                        Some((h, held)) => Failure::Blocked {
                            holder: self.arms[h].name.clone(),
                            part: self.asm.parts[held].name.clone(),
                            why: f.to_string(),
                        },
                        None => f,
                    });
                }
                done => done?,
            }
        }
        let pitch = self.options.pitch;
        if kind == SkillKind::Screw {
            let start = Translation3::from(-axis.into_inner() * pitch) * target;
            self.move_straight(arm, &flange_for(&start), SLOW)?;
            self.place_precisely(arm, k, &start)?;
            self.turn(arm, &point, &axis, 1.0)?;
        } else {
            self.move_straight(arm, &flange_for(&target), SLOW)?;
        }
        self.place_precisely(arm, k, &target)?;
        self.inserted.insert((k, onto));
        self.inserting = None;
        self.placed_in.insert(k, self.snapshot);
        self.loosened.remove(&k);
        self.secure(k, onto, kind == SkillKind::Screw)?;
        if kind == SkillKind::Screw {
            // Tight: the screw skill lets go and backs off along the gripper's approach.
            let stroke = self.options.gripper.stroke;
            self.world()?.set_opening(arm, stroke);
            self.settle(0.3)?;
            self.world()?.let_go(arm);
            self.world()?.rest_on(k, onto);
            self.back_off(arm)?;
            // Home, as after a Release: an arm left beside the assembly is hemmed in by what
            // the other arm puts there next.
            let home = self.arms[arm].home;
            self.move_joints(arm, &home)?;
        }
        Ok(())
    }

    /// Links `k` to `onto` where the relation holds it: a screw tightened, a pre-satisfied
    /// relation or a press fit get a fixed joint at the exact assembled pose; a part whose
    /// contacts with its parent are filtered is seated (free only to leave along its axis);
    /// anything else stays a free body resting on its contacts.
    fn secure(&mut self, k: usize, onto: usize, screwed: bool) -> Result<(), Failure> {
        let relative = self.relative(k, onto);
        let r = self.relation_either(k, onto);
        let fixed = screwed
            || r.is_some_and(|r| self.asm.relations[r].presatisfied)
            || self.world()?.is_press_fit(onto, k);
        // Out of the seat: against the insertion axis (parent frame); up without a relation.
        let axis = self.insertion_axis_local(k, onto, self.snapshot);
        let out = -axis.unwrap_or(-Vector3::z_axis());
        let seated = !fixed && self.world()?.is_filtered(onto, k);
        // The fit carries the part and what is fixed to it (only a seat needs it).
        let group = if seated { self.group(k) } else { Vec::new() };
        let world = self.world()?;
        let joint = if fixed {
            world.attach_at(onto, k, &relative)
        } else if seated {
            let load = (group.iter()).filter_map(|&j| world.mass(j)).sum();
            world.seat(onto, k, &relative, &out, load)
        } else {
            None
        };
        if super::tracing() {
            let how = match (fixed, joint.is_some()) {
                (true, _) => "fixed",
                (false, true) => "seated",
                (false, false) => "free",
            };
            let (child, parent) = (&self.asm.parts[k].name, &self.asm.parts[onto].name);
            eprintln!("secure {child} on {parent}: {how}");
        }
        if let Some(j) = joint {
            self.links.insert(k, (onto, j));
        }
        if screwed {
            self.clamp(k, onto)?;
        }
        Ok(())
    }

    /// A screw tightened into `onto` clamps what it passes through on the way (a plate between
    /// its head and the part below; their contacts are filtered, so nothing else would hold
    /// them together): each such part in its place is fixed where it is to `onto`, or, where
    /// it is held already (the plate screwed to the base before), `onto` to it (the motor
    /// screwed through that plate).
    fn clamp(&mut self, screw: usize, onto: usize) -> Result<(), Failure> {
        let through: Vec<usize> = (0..self.asm.parts.len())
            .filter(|&j| j != screw && j != onto)
            .filter(|&j| self.world.as_ref().is_some_and(|w| w.is_filtered(screw, j)))
            .filter(|&j| self.asm.parts[j].grounded || self.at_final(j))
            .collect();
        for j in through {
            let free = |b: &Self, k: usize| !b.asm.parts[k].grounded && !b.links.contains_key(&k);
            let (parent, child) = if free(self, j) {
                (onto, j)
            } else if free(self, onto) && self.at_final(onto) {
                (j, onto)
            } else {
                continue;
            };
            // At the exact assembled pose (within tolerance already): fixed where it is, a
            // motor the screw's push tilted by under a degree in the other hand stays tilted.
            let relative = self.relative(child, parent);
            let world = self.world()?;
            if let Some(joint) = world.attach_at(parent, child, &relative) {
                self.links.insert(child, (parent, joint));
            }
        }
        Ok(())
    }
}
