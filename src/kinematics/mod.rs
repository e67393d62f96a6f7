//! Arm kinematics: the motion layer under the execution backends.
//!
//! Pure math, no simulation: what a physics backend needs to turn the end-effector poses of
//! Sec. 7.3 into joint targets for its arms (`docs/kinematics.md`).
//!
//! | item | what it does |
//! |---|---|
//! | [`Ur`], [`Ur::UR5`] | a Universal Robots arm from its standard DH parameters |
//! | [`Ur::forward`], [`Ur::frames`] | forward kinematics: flange pose, every link frame |
//! | [`Ur::inverse`], [`Ur::inverse_with_q6`] | analytic inverse kinematics, all (up to 8) solutions |
//! | [`Ur::nearest`], [`Selection`], [`HalfRanges`] | the solution nearest the current configuration, honouring the shoulder/elbow half ranges of Sec. 7.3 |
//! | [`JointLimits`] | joint ranges; wrapping an angle to its nearest representative in range |
//! | [`poses`] | the transformation chain of Sec. 7.3: Eq. 7.1–7.8, flange targets |
//!
//! Every pose is an `Isometry3<f64>` in metres and radians. The arm's base frame is the DH frame
//! 0 (Z up along the first joint axis); the flange frame is DH frame 6 (Z out of the tool
//! flange). Placing an arm in the cell is the caller's `base * flange` composition.

#![deny(missing_docs)]

mod ik;
pub mod poses;
mod select;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

pub use ik::{IkError, Unreachable, WRIST_SINGULARITY};
pub use select::{ElbowHalf, HalfRanges, Selection};

/// Six joint angles in radians, base joint first.
pub type Joints = [f64; 6];

/// One row of a standard (distal) Denavit–Hartenberg table: the transform from frame `i − 1` to
/// frame `i` is `Rz(θ) · Tz(d) · Tx(a) · Rx(α)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Offset along the previous Z axis, metres.
    pub d: f64,
    /// Length along the new X axis, metres.
    pub a: f64,
    /// Twist about the new X axis, radians.
    pub alpha: f64,
}

impl DhRow {
    /// The transform of this row at joint angle `theta`.
    pub fn transform(&self, theta: f64) -> Isometry3<f64> {
        let (s, c) = theta.sin_cos();
        Isometry3::from_parts(
            Translation3::new(self.a * c, self.a * s, self.d),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha),
        )
    }
}

/// Lower and upper bound of every joint, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower bounds.
    pub lower: Joints,
    /// Upper bounds.
    pub upper: Joints,
}

impl JointLimits {
    /// The UR5 (CB3) data sheet: ±360° on every joint.
    pub const UR5: JointLimits = JointLimits {
        lower: [-TAU; 6],
        upper: [TAU; 6],
    };

    /// Whether every angle of `q` lies within its range.
    pub fn contains(&self, q: &Joints) -> bool {
        self.first_outside(q).is_none()
    }

    /// The first joint (0-based) whose angle in `q` lies outside its range (or is not a
    /// number); `None` if all are within.
    pub fn first_outside(&self, q: &Joints) -> Option<usize> {
        (0..6).find(|&i| !(q[i] >= self.lower[i] && q[i] <= self.upper[i]))
    }

    /// Joint `i`'s representative of `angle` (the angle plus a multiple of 2π) within its range
    /// that is nearest `reference`; `None` if no representative lies in the range.
    pub fn nearest_equivalent(&self, i: usize, angle: f64, reference: f64) -> Option<f64> {
        const SLACK: f64 = 1e-12;
        let (lo, hi) = (self.lower[i], self.upper[i]);
        if !angle.is_finite() || !reference.is_finite() {
            return None;
        }
        let first = ((lo - SLACK - angle) / TAU).ceil() as i64;
        let last = ((hi + SLACK - angle) / TAU).floor() as i64;
        (first..=last)
            .map(|k| (angle + k as f64 * TAU).clamp(lo, hi))
            .min_by(|a, b| (a - reference).abs().total_cmp(&(b - reference).abs()))
    }

    /// `q` with every angle replaced by its representative within the limits nearest
    /// `reference`; `None` if some joint has none.
    pub fn wrap_near(&self, q: &Joints, reference: &Joints) -> Option<Joints> {
        let mut out = [0.0; 6];
        for i in 0..6 {
            out[i] = self.nearest_equivalent(i, q[i], reference[i])?;
        }
        Some(out)
    }
}

/// A Universal Robots arm (UR3/UR5/UR10 share the kinematic structure): standard DH with
/// `a1 = a4 = a5 = a6 = 0`, `d2 = d3 = 0` and twists `(π/2, 0, 0, π/2, −π/2, 0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ur {
    /// Base to shoulder height, metres.
    pub d1: f64,
    /// Upper arm length (negative in UR's convention), metres.
    pub a2: f64,
    /// Forearm length (negative in UR's convention), metres.
    pub a3: f64,
    /// Shoulder offset to wrist 1, metres.
    pub d4: f64,
    /// Wrist 1 to wrist 2, metres.
    pub d5: f64,
    /// Wrist 2 to the flange, metres.
    pub d6: f64,
    /// Joint ranges.
    pub limits: JointLimits,
}

impl Ur {
    /// The UR5 with the DH parameters Universal Robots publishes and its data-sheet limits.
    pub const UR5: Ur = Ur {
        d1: 0.089159,
        a2: -0.425,
        a3: -0.39225,
        d4: 0.10915,
        d5: 0.09465,
        d6: 0.0823,
        limits: JointLimits::UR5,
    };

    /// The DH table, joint 1 first.
    pub fn dh(&self) -> [DhRow; 6] {
        let row = |d, a, alpha| DhRow { d, a, alpha };
        [
            row(self.d1, 0.0, FRAC_PI_2),
            row(0.0, self.a2, 0.0),
            row(0.0, self.a3, 0.0),
            row(self.d4, 0.0, FRAC_PI_2),
            row(self.d5, 0.0, -FRAC_PI_2),
            row(self.d6, 0.0, 0.0),
        ]
    }

    /// The pose of every DH frame 1…6 in the base frame at configuration `q` (frame 6 is the
    /// flange): what a physics backend places its links with.
    pub fn frames(&self, q: &Joints) -> [Isometry3<f64>; 6] {
        let dh = self.dh();
        let mut out = [Isometry3::identity(); 6];
        let mut acc = Isometry3::identity();
        for i in 0..6 {
            acc *= dh[i].transform(q[i]);
            out[i] = acc;
        }
        out
    }

    /// Forward kinematics: the flange pose in the base frame.
    pub fn forward(&self, q: &Joints) -> Isometry3<f64> {
        self.frames(q)[5]
    }

    /// The largest distance between the shoulder (joint 2 axis) and the wrist centre.
    pub fn reach(&self) -> f64 {
        self.a2.abs() + self.a3.abs()
    }
}

/// `angle` wrapped to (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    let x = angle.rem_euclid(TAU);
    if x > PI {
        x - TAU
    } else {
        x
    }
}

/// Position and rotation difference of two poses: (metres, radians). The angle is computed with
/// `atan2`, so it stays accurate for tiny differences (an `acos` of the quaternion's scalar part
/// would bottom out near 1e-8 rad).
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dq = a.rotation.inverse() * b.rotation;
    let angle = 2.0 * dq.imag().norm().atan2(dq.scalar().abs());
    (dp, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_configuration_is_stretched_along_minus_x() {
        // At q = 0 the UR5 lies flat: upper arm and forearm along −X (a2 + a3 < 0), the
        // offsets d4 and d6 along −Y (joint 2's axis, Z of frame 1, is −Y at θ1 = 0) and the
        // flange d5 below the shoulder height d1.
        let p = Ur::UR5.forward(&[0.0; 6]).translation.vector;
        assert!((p.x - (-0.425 - 0.39225)).abs() < 1e-12, "{p}");
        assert!((p.y - (-(0.10915 + 0.0823))).abs() < 1e-12, "{p}");
        assert!((p.z - (0.089159 - 0.09465)).abs() < 1e-12, "{p}");
    }

    #[test]
    fn nearest_equivalent_stays_in_range() {
        let l = JointLimits::UR5;
        assert!((l.nearest_equivalent(0, -3.0, 3.5).unwrap() - (TAU - 3.0)).abs() < 1e-12);
        assert!((l.nearest_equivalent(0, 1.0, -6.0).unwrap() - (1.0 - TAU)).abs() < 1e-12);
        assert_eq!(l.nearest_equivalent(0, f64::NAN, 0.0), None);
        let narrow = JointLimits {
            lower: [-1.0; 6],
            upper: [1.0; 6],
        };
        assert_eq!(narrow.nearest_equivalent(2, 2.0, 0.0), None);
        assert!((narrow.nearest_equivalent(2, TAU + 0.5, 0.0).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn wrap_and_error() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        let a = Isometry3::identity();
        let b = Isometry3::rotation(Vector3::z() * 1e-12);
        let (_, angle) = pose_error(&a, &b);
        assert!((angle - 1e-12).abs() < 1e-20);
    }
}
