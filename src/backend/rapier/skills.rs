//! The skills as physics: Insert, Screw, Unscrew, Shift and Release as arm motions, joints
//! made or removed, each checked against what the cell then shows (Grasp: [`super::take`]).

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use rapier3d::prelude::SharedShape;

use super::report::SkillOutcome;
use super::RapierBackend;
use crate::backend::motion::{to_parry, ArmModel, CollisionWorld, Held, Obstacle};
use crate::backend::{Command, Failure};
use crate::interpret::SkillKind;
use crate::kinematics::{pose_error, Ur};

/// Margin of the pre-contact poses around the bounding boxes, metres.
pub(super) const MARGIN: f64 = 0.03;
/// Speed (fraction of the limits) of moves in contact or close to it.
pub(super) const SLOW: f64 = 0.15;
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
/// anything else as its bounding box. How a carried part moves is planned with this shape;
/// where it stands in the way, [`RapierBackend::obstacle_shape`].
pub(super) fn planner_shape(part: &crate::model::Part) -> Option<(Isometry3<f64>, SharedShape)> {
    if let Some(crate::model::Shape::Cylinder { .. }) = &part.shape {
        return part.shape.as_ref().and_then(primitive_shape);
    }
    let b = part.bounding_box?;
    let half = (b.max - b.min) / 2.0;
    let centre = nalgebra::center(&b.min, &b.max);
    Some((
        Isometry3::translation(centre.x, centre.y, centre.z),
        SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32),
    ))
}

/// A box or cylinder as a parry shape posed in the part frame; `None` for a mesh.
fn primitive_shape(shape: &crate::model::Shape) -> Option<(Isometry3<f64>, SharedShape)> {
    match shape {
        crate::model::Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            // parry's cylinders run along Y.
            let up = nalgebra::UnitQuaternion::from_axis_angle(
                &Vector3::x_axis(),
                std::f64::consts::FRAC_PI_2,
            );
            let shape = SharedShape::cylinder((height / 2.0) as f32, *radius as f32);
            Some((pose * up, shape))
        }
        crate::model::Shape::Box { size, pose } => {
            let h = size / 2.0;
            Some((
                *pose,
                SharedShape::cuboid(h.x as f32, h.y as f32, h.z as f32),
            ))
        }
        crate::model::Shape::Mesh { .. } => None,
    }
}

/// How far the planner keeps the arms and what they carry from everything else, metres (the
/// pads, which touch what they take, only [`crate::backend::motion`]'s pad margin).
pub(super) const PLANNER_MARGIN: f64 = 0.005;

impl RapierBackend<'_> {
    /// Part `k`'s shape for the planner where it stands in the way of others: a mesh as the
    /// physics has it (its convex pieces), before the cell is built as the union of its
    /// primitives, else [`planner_shape`]. An L-shaped panel's box fills the room above its
    /// plate where its screws' heads and the screw tool are, the WRS base's the room in front of
    /// its plate (three times the plate's thickness for a boss on one end); the primitives are
    /// a few millimetres short of the physics' pieces where a decomposition bridges a notch
    /// (beside that boss), which a hand then meets. A carried part keeps its box: a grasp
    /// judged with it stays clear of more than the part.
    pub(super) fn obstacle_shape(&self, k: usize) -> Option<(Isometry3<f64>, SharedShape)> {
        let part = &self.asm.parts[k];
        if matches!(part.shape, Some(crate::model::Shape::Mesh { .. })) {
            if let Some(shape) = self.world.as_ref().and_then(|w| w.part_shape(k)) {
                return Some(shape);
            }
            let pieces: Vec<_> = (part.primitives.iter())
                .filter_map(primitive_shape)
                .map(|(pose, shape)| (to_parry(&pose), shape))
                .collect();
            if !pieces.is_empty() {
                return Some((Isometry3::identity(), SharedShape::compound(pieces)));
            }
        }
        planner_shape(part)
    }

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
                // A hand holding the screw tool: the pads closed on its handle, the tool with it.
                let held_tool = self.holds_tool(i);
                let opening = if held_tool {
                    self.options.tool.grip_width()
                } else {
                    opening
                };
                let (tool, mut pads) = tool(opening);
                if held_tool {
                    // Kept as close to what it works on as the pads: its tip is on the screw's
                    // head, its shaft a head's height off the plate under it.
                    pads.extend(self.tool_in_flange());
                }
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
        // The screw tools standing in their holders.
        for i in (0..self.arms.len()).filter(|&i| !self.holds_tool(i)) {
            let Some(parked) = self.tool_holder(i) else {
                continue;
            };
            for (at, shape) in self.options.tool.shapes() {
                obstacles.push(Obstacle {
                    label: self.tool_label(i),
                    pose: parked * at,
                    shape,
                });
            }
        }
        let mut held = Vec::new();
        let Some(w) = &self.world else {
            // Before the cell is built (choosing kitting turns): the grounded parts, and those
            // taken as in place, where the current snapshot puts them.
            for (k, p) in self.asm.parts.iter().enumerate() {
                if !p.grounded && !self.in_place.contains(&k) {
                    continue;
                }
                if let Some((local, shape)) = self.obstacle_shape(k) {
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
            let Some(pose) = w.pose(k) else {
                continue;
            };
            match carriers[k].filter(|&a| Some(a) != self.hypothesis.let_go.get()) {
                Some(carrier) => {
                    // Its box for the arm carrying it; for the others, in their way.
                    let shape = if carrier == arm {
                        planner_shape(p)
                    } else {
                        self.obstacle_shape(k)
                    };
                    if let Some((local, shape)) = shape {
                        held.push(Held {
                            arm: carrier,
                            shape,
                            in_flange: self.flange_commanded(carrier).inverse() * pose * local,
                            label: p.name.clone(),
                        });
                    }
                }
                None => {
                    if let Some((local, shape)) = self.obstacle_shape(k) {
                        obstacles.push(Obstacle {
                            label: p.name.clone(),
                            pose: pose * local,
                            shape,
                        });
                    }
                }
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
        // A part moved now (loosened, delivered partly screwed, seated) leaves its old joint —
        // not one to another part in the air: that is a subassembly, carried along (the
        // perfume's spring, pressed onto the straw held in the air, takes it into the bottle).
        let carried = self.in_air_parent(k).is_some_and(|p| p != onto);
        if !carried {
            if let Some((_, joint)) = self.links.remove(&k) {
                self.world()?.detach(joint);
            }
        }
        self.inserting = Some((k, onto));
        let seen = self.world()?.pose(k).unwrap_or(target);
        let in_hand = self.flange_measured(arm).inverse() * seen;
        let flange_for = |part: &Isometry3<f64>| part * in_hand.inverse();
        // Put in again where something pushed it a little out of its place (the idler shaft
        // by its end cap): from where it is, not backed out past what is around it.
        let (dp, da) = pose_error(&seen, &target);
        let again = kind == SkillKind::Insert && self.inserted.contains(&(k, onto));
        // Not held where it ends (the switch's pin, flush in its case): let go short of its
        // place, then pushed home.
        let push = (kind == SkillKind::Insert && self.push_planned.contains(&k))
            .then(|| self.push_short(arm, k, &target, &flange_for))
            .flatten();
        let place = push.map_or(target, |d| {
            Translation3::from(-axis.into_inner() * d) * target
        });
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
            self.move_straight(arm, &flange_for(&place), SLOW)?;
        }
        self.place_precisely(arm, k, &place)?;
        self.inserted.insert((k, onto));
        self.inserting = None;
        self.placed_in.insert(k, self.snapshot);
        self.loosened.remove(&k);
        if let Some(d) = push {
            return self.push_home(arm, k, onto, &target, d);
        }
        self.secure(k, onto, kind == SkillKind::Screw)?;
        if kind == SkillKind::Screw {
            // Tight: the screw skill lets go and backs off along the gripper's approach, the
            // pads opened only a little wider than the part (opened fully, beside the BDU's
            // nut on the shaft BGPSL6 they met the gear motor and the arm could not back off).
            let stroke = self.options.gripper.stroke;
            let opening = self.world()?.opening(arm).unwrap_or(0.0);
            self.world()?
                .set_opening(arm, (opening + RELEASE_CLEARANCE).min(stroke));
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
    pub(super) fn secure(&mut self, k: usize, onto: usize, screwed: bool) -> Result<(), Failure> {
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
