//! A UR5 arm in the cell: six links as a rapier multibody on a fixed base, each joint a
//! revolute multibody joint driven by a position motor (the arm moves by its motors, it is not
//! teleported). Link bodies sit at the DH frames of [`crate::kinematics::Ur`], so the flange is
//! read back with the same kinematics the planner uses.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::{from_pose, to_pose, CellWorld};
use crate::kinematics::{Joints, Ur};

/// Link masses of the UR5 (kg, Universal Robots' published values), joint 1 first.
const UR5_MASSES: [f64; 6] = [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879];

/// Motor gains: 2e4 / 2e3 (`../shared/STACK.md`) let this arm sag 1.6 mm at its home pose
/// under gravity; ten times stiffer keeps it within 1 mm without gravity compensation.
const STIFFNESS: f32 = 2.0e5;
const DAMPING: f32 = 2.0e4;

/// One arm's bodies and joints.
pub struct ArmBodies {
    /// Name (`left`, `right`).
    pub name: String,
    /// The base pose in the world.
    pub base: Isometry3<f64>,
    /// Link bodies, joint 1 first.
    pub(super) links: [RigidBodyHandle; 6],
    /// The multibody joints, joint 1 first.
    joints: [MultibodyJointHandle; 6],
    /// The configuration the links were built at (motor angle 0).
    q0: Joints,
    /// The gripper, once mounted.
    pub(super) gripper: Option<super::gripper::GripperBodies>,
    /// The screw tool, once set up in its holder.
    pub(super) tool: Option<super::tool::ToolBodies>,
}

/// The joint frame of joint `i` (X along the joint axis, the z axis of DH frame `i - 1`).
fn joint_frame(frame_before: &Isometry3<f64>) -> Isometry3<f64> {
    frame_before * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2)
}

impl CellWorld {
    /// Adds a UR5 at `base` (world) in configuration `q`; returns its index.
    pub fn add_arm(&mut self, name: &str, base: Isometry3<f64>, q: Joints) -> usize {
        let ur = Ur::UR5;
        let frames = ur.frames(&q);
        let w = &mut self.world;
        let base_body = w
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(to_pose(&base)));
        let mut links = [base_body; 6];
        let mut joints = Vec::with_capacity(6);
        let mut parent = base_body;
        let mut parent_pose = base;
        for i in 0..6 {
            let pose = base * frames[i];
            let m = UR5_MASSES[i] as f32;
            let body = w.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&pose))
                    .can_sleep(false)
                    .dominance_group(super::rank::LOOSE_DOMINANCE)
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        m,
                        Vector::splat(0.01 * m),
                    )),
            );
            let before = if i == 0 { base } else { base * frames[i - 1] };
            let j = joint_frame(&before);
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(to_pose(&(parent_pose.inverse() * j)))
                .local_frame2(to_pose(&(pose.inverse() * j)))
                .contacts_enabled(false)
                .motor_position(JointAxis::AngX, 0.0, STIFFNESS, DAMPING)
                .build();
            let handle = w
                .multibody_joints
                .insert(parent, body, joint, true)
                .expect("a new link joins the arm's tree");
            joints.push(handle);
            links[i] = body;
            parent = body;
            parent_pose = pose;
        }
        self.arms.push(ArmBodies {
            name: name.to_string(),
            base,
            links,
            joints: joints.try_into().expect("six joints"),
            q0: q,
            gripper: None,
            tool: None,
        });
        self.arms.len() - 1
    }

    /// Sets the motor targets of arm `arm` to configuration `q`.
    pub fn drive_arm(&mut self, arm: usize, q: &Joints) {
        let a = &self.arms[arm];
        for (i, joint) in a.joints.iter().enumerate() {
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(*joint) {
                if let Some(l) = mb.link_mut(link) {
                    let target = (q[i] - a.q0[i]) as f32;
                    l.joint
                        .data
                        .set_motor_position(JointAxis::AngX, target, STIFFNESS, DAMPING);
                }
            }
        }
    }

    /// Sets the motor targets of arm `arm` to configuration `q` moving at velocity `qd` (rad/s):
    /// the damping term then follows the trajectory's velocity instead of braking against it.
    pub fn drive_arm_moving(&mut self, arm: usize, q: &Joints, qd: &Joints) {
        let a = &self.arms[arm];
        for (i, joint) in a.joints.iter().enumerate() {
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(*joint) {
                if let Some(l) = mb.link_mut(link) {
                    let target = (q[i] - a.q0[i]) as f32;
                    l.joint.data.set_motor(
                        JointAxis::AngX,
                        target,
                        qd[i] as f32,
                        STIFFNESS,
                        DAMPING,
                    );
                }
            }
        }
    }

    /// The flange pose of arm `arm` in the world, read from its last link.
    pub fn flange(&self, arm: usize) -> Option<Isometry3<f64>> {
        let a = &self.arms[arm];
        Some(from_pose(self.world.bodies.get(a.links[5])?.position()))
    }

    /// The configuration of arm `arm` as the physics has it (its joints' angles, which trail
    /// the motor targets): what the collision monitor checks.
    pub fn joints(&self, arm: usize) -> Option<Joints> {
        let a = self.arms.get(arm)?;
        let mut q = a.q0;
        for (i, joint) in a.joints.iter().enumerate() {
            let (mb, link) = self.world.multibody_joints.get(*joint)?;
            q[i] += f64::from(mb.link(link)?.joint.coords()[3]);
        }
        Some(q)
    }

    /// The arms added so far.
    pub fn arms(&self) -> &[ArmBodies] {
        &self.arms
    }
}
