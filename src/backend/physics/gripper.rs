//! A parallel two-finger gripper (RG6-like) on an arm's flange: a palm fixed to the last link
//! and two finger pads on prismatic multibody joints driven by force-limited position motors.
//!
//! The fingers open along the flange's X axis, which the pose chain aligns with the grasp
//! pose's X axis (Sec. 5.1.1.1: a parallel gripper opens along the grasp's X). A grasp attaches
//! the part to the flange with a fixed joint only once *both* pads touch it (a contact pair with
//! active contacts in rapier's narrow phase), so a missed or one-sided grasp is seen, not
//! assumed.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::{from_pose, to_pose, CellWorld};
use crate::model::Assembly;

/// Half the palm's size across the flange, metres: along the opening axis and across it (the
/// RG6's body is about 90 × 60 mm).
pub const PALM_HALF: [f64; 2] = [0.045, 0.03];

/// The gripper's dimensions (metres) and force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperSpec {
    /// Tool centre point: distance from the flange along its Z axis to the pads' tips, where
    /// the grasp pose is (a part is held between the pads above its grasp point, so a grasp
    /// point near the table keeps the pads off it).
    pub tcp: f64,
    /// Largest opening between the pads (the RG6's 150 mm stroke).
    pub stroke: f64,
    /// Pad size: thickness along the opening axis, width, length along the approach.
    pub pad: [f64; 3],
    /// Largest force of each finger motor, newtons (the RG6 grips with up to 120 N).
    pub force: f64,
}

impl Default for GripperSpec {
    fn default() -> Self {
        GripperSpec {
            tcp: 0.2,
            stroke: 0.15,
            pad: [0.008, 0.02, 0.03],
            force: 120.0,
        }
    }
}

/// Finger motor gains: stiff enough to close within a fraction of a second, damped so the pads
/// do not bounce off a part.
const FINGER_STIFFNESS: f32 = 4.0e3;
const FINGER_DAMPING: f32 = 2.0e2;
/// Mass of one finger, kg.
const FINGER_MASS: f32 = 0.1;

/// One arm's gripper bodies.
pub struct GripperBodies {
    /// The spec it was built with.
    pub spec: GripperSpec,
    /// The palm collider (on the flange link).
    pub palm: ColliderHandle,
    /// The two pads: bodies, colliders and joints; the first opens along +X.
    pads: [(RigidBodyHandle, ColliderHandle, MultibodyJointHandle); 2],
    /// The fixed joint holding a grasped part, with the part index.
    pub held: Option<(usize, Grip)>,
}

/// The fixed joint by which a hand holds a part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grip {
    /// Between the pads: an impulse joint to the flange (the pads' friction holds it too).
    Pads(ImpulseJointHandle),
    /// On the screw tool's tip: the part becomes a link of the arm's multibody, exactly where
    /// the tip took it. An impulse joint alone lets a 3 g screw sag millimetres on its 0.3 m
    /// lever from the flange once it is turned level, nothing else holding it.
    Tip(MultibodyJointHandle),
}

impl GripperBodies {
    /// The two pad bodies.
    pub(super) fn pad_bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.pads.iter().map(|p| p.0)
    }
}

impl GripperSpec {
    /// The pad centre of finger `side` (+1 or −1) at opening `opening`, in the flange frame.
    fn pad_pose(&self, side: f64, opening: f64) -> Isometry3<f64> {
        let x = side * (opening / 2.0 + self.pad[0] / 2.0);
        Isometry3::translation(x, 0.0, self.tcp - self.pad[2] / 2.0)
    }
}

impl CellWorld {
    /// Mounts a gripper on arm `arm`, open.
    pub fn add_gripper(&mut self, arm: usize, spec: GripperSpec) {
        let flange_body = self.arms[arm].links[5];
        let flange = self.flange(arm).unwrap_or_else(Isometry3::identity);
        let w = &mut self.world;
        // The palm: the gripper body between the flange and the pads.
        let palm_len = (spec.tcp - spec.pad[2]).max(0.02);
        let palm = ColliderBuilder::cuboid(
            PALM_HALF[0] as f32,
            PALM_HALF[1] as f32,
            (palm_len / 2.0) as f32,
        )
        .position(to_pose(&Isometry3::translation(0.0, 0.0, palm_len / 2.0)))
        .density(0.0)
        .friction(0.5);
        let palm = w
            .colliders
            .insert_with_parent(palm, flange_body, &mut w.bodies);
        let mut pads = Vec::new();
        for side in [1.0, -1.0] {
            let local = spec.pad_pose(side, spec.stroke);
            let body = w.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&(flange * local)))
                    .can_sleep(false)
                    .dominance_group(super::rank::LOOSE_DOMINANCE)
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        FINGER_MASS,
                        Vector::splat(1e-4),
                    )),
            );
            let collider = ColliderBuilder::cuboid(
                (spec.pad[0] / 2.0) as f32,
                (spec.pad[1] / 2.0) as f32,
                (spec.pad[2] / 2.0) as f32,
            )
            .density(0.0)
            .friction(1.2);
            let collider = w
                .colliders
                .insert_with_parent(collider, body, &mut w.bodies);
            // The joint frame: X along the finger's opening direction, at the pad centre when
            // fully open (motor position 0 = open, positive = closing).
            let frame = local
                * UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    if side > 0.0 {
                        std::f64::consts::PI
                    } else {
                        0.0
                    },
                );
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                .local_frame1(to_pose(&frame))
                .local_frame2(to_pose(&(local.inverse() * frame)))
                .contacts_enabled(false)
                .limits(JointAxis::LinX, [0.0, (spec.stroke / 2.0) as f32])
                .motor_position(JointAxis::LinX, 0.0, FINGER_STIFFNESS, FINGER_DAMPING)
                .motor_max_force(JointAxis::LinX, spec.force as f32)
                .build();
            let Some(handle) = w.multibody_joints.insert(flange_body, body, joint, true) else {
                continue;
            };
            pads.push((body, collider, handle));
        }
        if let Ok(pads) = <[_; 2]>::try_from(pads) {
            self.arms[arm].gripper = Some(GripperBodies {
                spec,
                palm,
                pads,
                held: None,
            });
        }
    }

    /// Drives arm `arm`'s pads towards `opening` (metres between them, clamped to the stroke).
    /// While they hold the screw tool they stay closed on its handle: opening them would drop
    /// it (it is put back in its holder first, [`CellWorld::park_tool`]).
    pub fn set_opening(&mut self, arm: usize, opening: f64) {
        let Some(g) = &self.arms[arm].gripper else {
            return;
        };
        let opening = match &self.arms[arm].tool {
            Some(t) if t.mounted => t.spec.grip_width(),
            _ => opening,
        };
        let travel = ((g.spec.stroke - opening.clamp(0.0, g.spec.stroke)) / 2.0) as f32;
        for (_, _, joint) in &g.pads {
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(*joint) {
                if let Some(l) = mb.link_mut(link) {
                    l.joint.data.set_motor_position(
                        JointAxis::LinX,
                        travel,
                        FINGER_STIFFNESS,
                        FINGER_DAMPING,
                    );
                }
            }
        }
    }

    /// The current opening of arm `arm`'s gripper, metres (from the pads' poses).
    pub fn opening(&self, arm: usize) -> Option<f64> {
        let g = self.arms[arm].gripper.as_ref()?;
        let flange = self.flange(arm)?;
        let x = |k: usize| -> Option<f64> {
            let p = from_pose(self.world.bodies.get(g.pads[k].0)?.position());
            Some((flange.inverse() * p).translation.x)
        };
        Some(x(0)? - x(1)? - g.spec.pad[0])
    }

    /// Whether each pad of arm `arm` touches part `part` (active contacts).
    pub fn pad_contacts(&self, arm: usize, part: usize) -> [bool; 2] {
        let Some(g) = &self.arms[arm].gripper else {
            return [false; 2];
        };
        g.pads.map(|(_, pad, _)| self.collider_touches(pad, part))
    }

    /// Whether arm `arm`'s palm touches part `part` (active contacts).
    pub fn palm_contact(&self, arm: usize, part: usize) -> bool {
        (self.arms[arm].gripper.as_ref()).is_some_and(|g| self.collider_touches(g.palm, part))
    }

    /// Whether collider `c` touches part `part` (active contacts).
    fn collider_touches(&self, c: ColliderHandle, part: usize) -> bool {
        self.part_collider(part).is_some_and(|p| {
            (self.world.contact_pair(c, p)).is_some_and(|pair| pair.has_any_active_contact())
        })
    }

    /// What `part` touches now (active contacts), named for a report of a part that is stuck:
    /// other parts by name, an arm's palm or pads, else the table or pedestal. Sorted, once.
    pub fn touching(&self, asm: &Assembly, part: usize) -> Vec<String> {
        let Some(body) = self.bodies.get(part).copied().flatten() else {
            return Vec::new();
        };
        let colliders = self.world.bodies.get(body).map(|b| b.colliders().to_vec());
        self.touched_by(asm, &colliders.unwrap_or_default())
    }

    /// What arm `arm`'s palm and pads touch now, besides the part they hold (as
    /// [`CellWorld::touching`]): a hand jammed against the assembly.
    pub fn hand_touching(&self, asm: &Assembly, arm: usize) -> Vec<String> {
        let Some(g) = self.arms.get(arm).and_then(|a| a.gripper.as_ref()) else {
            return Vec::new();
        };
        let mut hand = vec![g.palm];
        hand.extend(g.pads.iter().map(|p| p.1));
        hand.extend_from_slice(self.tool_colliders(arm));
        let held = g.held.map(|(k, _)| asm.parts[k].name.clone());
        let mut out = self.touched_by(asm, &hand);
        out.retain(|n| Some(n) != held.as_ref());
        out
    }

    /// Whether `part` touches nothing but arm `arm`'s palm and pads (it sits askew in that
    /// hand, nothing else holding it).
    pub fn touches_only_hand(&self, part: usize, arm: usize) -> bool {
        let body = self.bodies.get(part).copied().flatten();
        let own = body
            .and_then(|b| self.world.bodies.get(b))
            .map(|b| b.colliders().to_vec());
        let Some(g) = self.arms.get(arm).and_then(|a| a.gripper.as_ref()) else {
            return false;
        };
        let own = own.unwrap_or_default();
        let hand: Vec<ColliderHandle> = std::iter::once(g.palm)
            .chain(g.pads.iter().map(|p| p.1))
            .chain(self.tool_colliders(arm).iter().copied())
            .collect();
        let only = self.partners(&own).all(|c| hand.contains(&c));
        only
    }

    /// The colliders the colliders `own` touch now (active contacts), besides each other.
    fn partners<'a>(
        &'a self,
        own: &'a [ColliderHandle],
    ) -> impl Iterator<Item = ColliderHandle> + 'a {
        own.iter()
            .flat_map(|&c| {
                self.world
                    .contact_pairs_with(c)
                    .filter(|pair| pair.has_any_active_contact())
                    .map(move |pair| {
                        if pair.collider1 == c {
                            pair.collider2
                        } else {
                            pair.collider1
                        }
                    })
            })
            .filter(|other| !own.contains(other))
    }

    /// What the colliders `own` touch, besides each other.
    fn touched_by(&self, asm: &Assembly, own: &[ColliderHandle]) -> Vec<String> {
        let name = |other: ColliderHandle| -> String {
            for (i, a) in self.arms.iter().enumerate() {
                if self.tool_colliders(i).contains(&other) {
                    return format!("{} screw tool", a.name);
                }
                if let Some(g) = &a.gripper {
                    if g.palm == other {
                        return format!("{} palm", a.name);
                    }
                    if g.pads.iter().any(|p| p.1 == other) {
                        return format!("{} pad", a.name);
                    }
                }
            }
            let owner = self.world.colliders.get(other).and_then(|c| c.parent());
            let holder = |a: &super::ArmBodies| a.tool.as_ref().map(|t| t.holder);
            if let Some(a) = self
                .arms
                .iter()
                .find(|a| owner.is_some() && holder(a) == owner)
            {
                return format!("{} screw tool holder", a.name);
            }
            let k = owner.and_then(|h| self.bodies.iter().position(|b| *b == Some(h)));
            k.and_then(|k| asm.parts.get(k))
                .map_or_else(|| "the table or pedestal".into(), |p| p.name.clone())
        };
        let mut out: Vec<String> = self.partners(own).map(name).collect();
        out.sort();
        out.dedup();
        out
    }

    /// Attaches `part` to arm `arm`'s flange where it is now (a grasp). A hand holds one part:
    /// whatever it held before is let go of, so no joint is left behind to carry it along
    /// unseen (holding the same part again re-attaches it where it is now).
    ///
    /// A hand holding the screw tool holds the part on its tip: the tool is on the flange link,
    /// so the joint has no contacts between the two (the tip's contact pushing the head off would
    /// fight the joint holding it there).
    pub fn hold(&mut self, arm: usize, part: usize) -> bool {
        let contacts = !self.tool_mounted(arm);
        let flange = self.arms[arm].links[5];
        let Some(part_body) = self.bodies.get(part).copied().flatten() else {
            return false;
        };
        let (Some(a), Some(b)) = (
            self.world.bodies.get(flange),
            self.world.bodies.get(part_body),
        ) else {
            return false;
        };
        let joint = FixedJointBuilder::new()
            .local_frame1(a.position().inv_mul(b.position()))
            .local_frame2(Pose::IDENTITY)
            .contacts_enabled(contacts);
        if self.arms[arm].gripper.is_none() {
            return false;
        }
        // Only once the new grasp can be made: a refused one leaves the hand as it was.
        self.let_go(arm);
        let grip = if contacts {
            Grip::Pads(
                self.world
                    .impulse_joints
                    .insert(flange, part_body, joint, true),
            )
        } else {
            match (self.world.multibody_joints).insert(flange, part_body, joint, true) {
                Some(handle) => Grip::Tip(handle),
                None => return false,
            }
        };
        if let Some(g) = &mut self.arms[arm].gripper {
            g.held = Some((part, grip));
        }
        true
    }

    /// Lets go of whatever arm `arm` holds (the fixed joint only; the pads stay where they are).
    pub fn let_go(&mut self, arm: usize) -> Option<usize> {
        let (part, grip) = self.arms[arm].gripper.as_mut()?.held.take()?;
        match grip {
            Grip::Pads(joint) => {
                self.world.impulse_joints.remove(joint, true);
            }
            Grip::Tip(joint) => self.world.multibody_joints.remove(joint, true),
        }
        Some(part)
    }

    /// How arm `arm` holds what it holds, if anything.
    pub fn grip(&self, arm: usize) -> Option<Grip> {
        self.arms[arm].gripper.as_ref()?.held.map(|(_, g)| g)
    }

    /// The part arm `arm` holds, if any.
    pub fn held(&self, arm: usize) -> Option<usize> {
        self.arms[arm].gripper.as_ref()?.held.map(|(p, _)| p)
    }

    /// The pose of the tool centre point of arm `arm` in the world.
    pub fn tcp(&self, arm: usize) -> Option<Isometry3<f64>> {
        let tcp = self.arms[arm].gripper.as_ref()?.spec.tcp;
        Some(self.flange(arm)? * Translation3::new(0.0, 0.0, tcp))
    }
}
