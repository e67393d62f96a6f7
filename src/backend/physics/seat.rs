//! Slip fits: a part seated on its parent where their contact is filtered, free only to leave
//! along the insertion axis, held there by friction.

use nalgebra::{Isometry3, UnitQuaternion};
use rapier3d::prelude::*;

use super::{to_pose, CellWorld};

/// The friction coefficient of a slip fit ([`CellWorld::seat`]), steel on steel, dry: a part
/// on a level shaft stays where it is let go, one on a vertical shaft still slides down onto
/// its seat (its weight exceeds the friction it has).
const SLIP_FIT_FRICTION: f32 = 0.3;

/// The gains of the motor that models that friction: it holds the part at its seat up to the
/// friction force, so what the solver's slack lets creep (the loaded idler shaft walked out of
/// its bearing at 0.4 mm/s with only a velocity damper) is pulled back. Per step they stay
/// below one (stiffness × dt² 0.17, damping × dt 0.83): a damper of 1000 (4 per step)
/// overshot every step.
const SLIP_FIT_STIFFNESS: f32 = 1.0e4;
/// See [`SLIP_FIT_STIFFNESS`].
const SLIP_FIT_DAMPING: f32 = 200.0;

impl CellWorld {
    /// Seats `child` on `parent` at `child_in_parent`, free only to leave along `out` (a unit
    /// vector in the parent frame): a prismatic joint with its lower limit at the seat. Used
    /// where the contact between the two is filtered (a filled hole), so gravity cannot pull
    /// the child through its parent, yet it is not held where nothing would hold it. The fit
    /// carries `load` kilograms (the child and what is fixed to it): its friction.
    pub fn seat(
        &mut self,
        parent: usize,
        child: usize,
        child_in_parent: &Isometry3<f64>,
        out: &nalgebra::Unit<nalgebra::Vector3<f64>>,
        load: f64,
    ) -> Option<ImpulseJointHandle> {
        let (a, b) = (self.bodies[parent]?, self.bodies[child]?);
        // A frame at the seat whose X axis is `out`, in both bodies' frames.
        let turn =
            UnitQuaternion::rotation_between(&nalgebra::Vector3::x(), out).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI)
            });
        let frame1 = Isometry3::from_parts(child_in_parent.translation, turn);
        let frame2 = child_in_parent.inverse() * frame1;
        // The fit's friction: a motor holding the part at its seat, up to the load's weight
        // times [`SLIP_FIT_FRICTION`] (frictionless, the BDU's idler shaft with its pulley slid
        // out of its bearing when the hand let go).
        let friction = SLIP_FIT_FRICTION * load as f32 * self.world.gravity.length();
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
            .local_frame1(to_pose(&frame1))
            .local_frame2(to_pose(&frame2))
            .limits(JointAxis::LinX, [0.0, 1.0])
            .motor_position(JointAxis::LinX, 0.0, SLIP_FIT_STIFFNESS, SLIP_FIT_DAMPING)
            .motor_max_force(JointAxis::LinX, friction)
            .build();
        Some(self.world.impulse_joints.insert(a, b, joint, true))
    }

    /// Moves the seat of `joint` ([`Self::seat`]) to `out` metres out of the assembled pose
    /// along its axis: the friction then holds the part there. A part let go short of its
    /// place, to be pushed home, is held where it is let go; pushed home, its seat is put back
    /// at 0.
    pub fn move_seat(&mut self, joint: ImpulseJointHandle, out: f64) {
        if let Some(j) = self.world.impulse_joints.get_mut(joint, true) {
            j.data.set_motor_position(
                JointAxis::LinX,
                out as f32,
                SLIP_FIT_STIFFNESS,
                SLIP_FIT_DAMPING,
            );
        }
    }
}
