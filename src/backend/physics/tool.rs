//! The screw tool: a screwdriver each arm's gripper can take from its holder on the table, for
//! the screws no finger grasp puts in place (O2AC's cell drove the WRS unit's screws so). The
//! pads close on its handle; its shaft stands out beyond the pads' tips, and its tip holds a
//! screw by the head (suction, as O2AC's tools did: a fixed joint made only once the tip
//! touches the head). The hand is then far behind the screw, clear of the plate beside it.
//!
//! Taking and putting back the tool moves its colliders between its holder and the flange: the
//! tool sits in the holder as a fixed body and in the hand as part of the flange link, so the
//! arm carries it exactly where the pads closed on it.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::{to_pose, CellWorld};

/// The screw tool's dimensions, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolSpec {
    /// How far the tip stands out beyond the pads' tips (along the flange's Z).
    pub reach: f64,
    /// Radius of the shaft (an M4 screw's head is 7 mm across).
    pub shaft_radius: f64,
    /// Radius of the handle the pads close on.
    pub handle_radius: f64,
    /// Length of the handle, behind the pads' tips: 2 mm short of the pads, so that the palm
    /// does not press on its end as the hand comes down around it (flush with the palm, the
    /// monitor saw the hand collide with the tool in its holder for a second at every fetch).
    pub handle_length: f64,
    /// Edge of the square holder block the tool stands in, and its height.
    pub holder: [f64; 2],
}

impl Default for ToolSpec {
    fn default() -> Self {
        ToolSpec {
            reach: 0.09,
            shaft_radius: 0.003,
            handle_radius: 0.01,
            handle_length: 0.028,
            holder: [0.04, 0.04],
        }
    }
}

impl ToolSpec {
    /// The tool's shapes in its own frame (origin at the tip, +Z along the shaft towards the
    /// handle): the shaft, then the handle.
    pub fn shapes(&self) -> Vec<(Isometry3<f64>, SharedShape)> {
        // parry's cylinders run along Y.
        let up = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let cylinder = |from: f64, len: f64, radius: f64| {
            (
                Isometry3::from_parts(Vector3::new(0.0, 0.0, from + len / 2.0).into(), up),
                SharedShape::cylinder((len / 2.0) as f32, radius as f32),
            )
        };
        vec![
            cylinder(0.0, self.reach, self.shaft_radius),
            cylinder(self.reach, self.handle_length, self.handle_radius),
        ]
    }

    /// The tool frame in the flange frame while the gripper whose pads' tips are `tcp` out of
    /// the flange holds it: the tip `reach` beyond them, the shaft pointing away from the
    /// flange.
    pub fn in_flange(&self, tcp: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Vector3::new(0.0, 0.0, tcp + self.reach).into(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    /// The pads' opening when closed on the handle.
    pub fn grip_width(&self) -> f64 {
        2.0 * self.handle_radius
    }
}

/// How far above its holder block the tip of a tool standing there is, metres.
const TIP_CLEARANCE: f64 = 0.001;

/// One arm's screw tool in the cell.
pub struct ToolBodies {
    /// The spec it was built with.
    pub spec: ToolSpec,
    /// The fixed body of its holder (the tool's colliders hang on it while it stands there).
    pub(super) holder: RigidBodyHandle,
    /// Where the tool frame is while it stands in the holder (world): over the holder's top
    /// centre, the tip [`TIP_CLEARANCE`] above it.
    parked: Isometry3<f64>,
    /// The tool's colliders (shaft, handle).
    colliders: Vec<ColliderHandle>,
    /// Whether the gripper holds it (its colliders on the flange link).
    pub mounted: bool,
}

impl CellWorld {
    /// Sets up arm `arm`'s screw tool standing in a holder block on the table whose top centre
    /// is at `top` (world, Z up).
    pub fn add_tool(&mut self, arm: usize, spec: ToolSpec, top: &Isometry3<f64>) {
        let w = &mut self.world;
        let [edge, height] = spec.holder;
        let block_centre = top * Isometry3::translation(0.0, 0.0, -height / 2.0);
        // The tool stands in a bore of the block (not modelled), its tip just clear of the
        // block: resting on it, the tip taken out or put back touched the block, and the
        // monitor saw the hand's tool collide with the cell.
        let stand = top * Isometry3::translation(0.0, 0.0, TIP_CLEARANCE);
        let holder = w
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(to_pose(&stand)));
        let block = ColliderBuilder::cuboid(
            (edge / 2.0) as f32,
            (edge / 2.0) as f32,
            (height / 2.0) as f32,
        )
        .position(to_pose(&(stand.inverse() * block_centre)))
        .friction(0.8);
        w.colliders.insert_with_parent(block, holder, &mut w.bodies);
        let parked = stand;
        let colliders = (spec.shapes().into_iter())
            .map(|(at, shape)| {
                let c = ColliderBuilder::new(shape)
                    .position(to_pose(&at))
                    .density(0.0)
                    .friction(0.8);
                w.colliders.insert_with_parent(c, holder, &mut w.bodies)
            })
            .collect();
        self.arms[arm].tool = Some(ToolBodies {
            spec,
            holder,
            parked,
            colliders,
            mounted: false,
        });
    }

    /// Whether arm `arm`'s gripper holds its screw tool.
    pub fn tool_mounted(&self, arm: usize) -> bool {
        self.arms[arm].tool.as_ref().is_some_and(|t| t.mounted)
    }

    /// Where arm `arm`'s screw tool stands when in its holder (world), if it has one.
    pub fn tool_parked_pose(&self, arm: usize) -> Option<Isometry3<f64>> {
        self.arms[arm].tool.as_ref().map(|t| t.parked)
    }

    /// The gripper of arm `arm` takes its screw tool (the pads closed on the handle): the
    /// tool's colliders move onto the flange link, as the gripper holds it. False if the arm
    /// has no tool or no gripper, or holds the tool already.
    pub fn mount_tool(&mut self, arm: usize) -> bool {
        let flange = self.arms[arm].links[5];
        let (Some(t), Some(g)) = (&self.arms[arm].tool, &self.arms[arm].gripper) else {
            return false;
        };
        if t.mounted {
            return false;
        }
        let in_flange = t.spec.in_flange(g.spec.tcp);
        let shapes = t.spec.shapes();
        let w = &mut self.world;
        for (c, (at, _)) in t.colliders.iter().zip(shapes) {
            w.colliders.set_parent(*c, Some(flange), &mut w.bodies);
            if let Some(collider) = w.colliders.get_mut(*c) {
                collider.set_position_wrt_parent(to_pose(&(in_flange * at)));
            }
        }
        let width = t.spec.grip_width();
        if let Some(t) = &mut self.arms[arm].tool {
            t.mounted = true;
        }
        self.set_opening(arm, width);
        true
    }

    /// The gripper of arm `arm` leaves its screw tool standing in its holder (where the hand
    /// put it back: its colliders move back to the holder). False if it does not hold it.
    pub fn park_tool(&mut self, arm: usize) -> bool {
        let Some(t) = &mut self.arms[arm].tool else {
            return false;
        };
        if !t.mounted {
            return false;
        }
        t.mounted = false;
        let t = self.arms[arm].tool.as_ref().expect("checked above");
        let w = &mut self.world;
        for (c, (at, _)) in t.colliders.iter().zip(t.spec.shapes()) {
            w.colliders.set_parent(*c, Some(t.holder), &mut w.bodies);
            if let Some(collider) = w.colliders.get_mut(*c) {
                collider.set_position_wrt_parent(to_pose(&at));
            }
        }
        true
    }

    /// Whether arm `arm`'s screw tool, in its hand, touches `part` (active contacts): the tip
    /// on a screw's head.
    pub fn tool_touches(&self, arm: usize, part: usize) -> bool {
        let (Some(t), Some(collider)) = (&self.arms[arm].tool, self.part_collider(part)) else {
            return false;
        };
        t.mounted
            && t.colliders.iter().any(|c| {
                self.world
                    .contact_pair(*c, collider)
                    .is_some_and(|p| p.has_any_active_contact())
            })
    }

    /// Holds `part` where it stands (`true`: a screw standing in a hole of its tray, as a
    /// screw feeder presents it, upright for the tool's tip), or lets it move again (`false`,
    /// once taken).
    pub fn stand_in_tray(&mut self, part: usize, held: bool) {
        let Some(h) = self.bodies.get(part).copied().flatten() else {
            return;
        };
        if let Some(b) = self.world.bodies.get_mut(h) {
            let kind = if held {
                RigidBodyType::Fixed
            } else {
                RigidBodyType::Dynamic
            };
            b.set_body_type(kind, true);
        }
    }

    /// Arm `arm`'s screw tool colliders while its hand holds it (none otherwise): they belong
    /// to the hand.
    pub(super) fn tool_colliders(&self, arm: usize) -> &[ColliderHandle] {
        match &self.arms[arm].tool {
            Some(t) if t.mounted => &t.colliders,
            _ => &[],
        }
    }
}
