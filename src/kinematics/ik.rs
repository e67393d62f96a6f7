//! Analytic inverse kinematics of the UR arms (the closed form of Hawkins, 2013, derived for the
//! standard DH table of [`Ur`]; outline in `docs/kinematics.md`).
//!
//! 1. Wrist centre `p5 = p6 − d6·z6`. It lies on the plane `p·z1 = d4` of the arm, whose normal
//!    `z1 = (sin θ1, −cos θ1, 0)` gives two shoulder branches `θ1 = ψ + π/2 ± acos(d4/r)`.
//! 2. `cos θ5 = z6·z1`; `sin θ5 = ±|(x6·z1, y6·z1)|` gives two wrist branches (atan2, exact near
//!    0 and π), and `θ6 = atan2(−y6·z1, x6·z1)` with the sign of `sin θ5`.
//! 3. `T14 = A1⁻¹ · T · A6⁻¹ · A5⁻¹` leaves the planar 3R chain of joints 2–4: the law of cosines
//!    gives two elbow branches of `θ3`, then `θ2`, and `θ4 = θ234 − θ2 − θ3`.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Vector3};

use super::{pose_error, wrap_angle, Joints, Ur};

/// Below this `|sin θ5|` the wrist is singular: joints 4 and 6 are (nearly) parallel to 2 and 3,
/// so a continuum of configurations reaches the pose.
pub const WRIST_SINGULARITY: f64 = 1e-9;

/// Slack on the reachability tests (`|cos| ≤ 1`), so that poses on the workspace boundary
/// computed by forward kinematics are not rejected for rounding.
const BOUNDARY_SLACK: f64 = 1e-10;

/// Largest forward-kinematics residual a returned solution may have (metres and radians); a
/// guard that drops numerically degraded branches instead of returning them.
const RESIDUAL: f64 = 1e-7;

/// Why a pose cannot be reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unreachable {
    /// The wrist centre lies within the cylinder of radius `d4` about the base axis.
    InsideShoulderOffset {
        /// Distance of the wrist centre from the base axis, metres.
        radius: f64,
        /// The shoulder offset `d4`, metres.
        offset: f64,
    },
    /// The wrist centre is farther from the shoulder than the stretched arm.
    TooFar {
        /// Shoulder to wrist centre (in the arm plane), metres.
        distance: f64,
        /// `|a2| + |a3|`, metres.
        reach: f64,
    },
    /// The wrist centre is closer to the shoulder than the folded arm.
    TooClose {
        /// Shoulder to wrist centre (in the arm plane), metres.
        distance: f64,
        /// `||a2| − |a3||`, metres.
        minimum: f64,
    },
}

impl std::fmt::Display for Unreachable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unreachable::InsideShoulderOffset { radius, offset } => write!(
                f,
                "the wrist centre is {radius:.4} m from the base axis, inside the shoulder \
                 offset of {offset:.4} m"
            ),
            Unreachable::TooFar { distance, reach } => write!(
                f,
                "the wrist centre is {distance:.4} m from the shoulder, beyond the arm's reach \
                 of {reach:.4} m"
            ),
            Unreachable::TooClose { distance, minimum } => write!(
                f,
                "the wrist centre is {distance:.4} m from the shoulder, closer than the folded \
                 arm's {minimum:.4} m"
            ),
        }
    }
}

/// Why inverse kinematics returned no configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The pose or the current configuration holds NaN or infinity.
    #[error("the pose or the configuration is not finite")]
    NonFinite,
    /// No configuration of the arm reaches the pose.
    #[error("unreachable: {0}")]
    Unreachable(Unreachable),
    /// The wrist is singular (`sin θ5 ≈ 0`): infinitely many configurations reach the pose;
    /// [`Ur::inverse_with_q6`] fixes joint 6 and returns finitely many.
    #[error("wrist singularity: joint 5 at {theta5:.6} rad aligns joints 4 and 6; fix joint 6 to choose")]
    WristSingular {
        /// The joint 5 angle (0 or π).
        theta5: f64,
    },
    /// Solutions exist, but none within the joint limits (and half ranges, when asked).
    #[error("{solutions} solution(s), none within {}", excluded_by(.half_ranges))]
    Excluded {
        /// How many solutions were found before the limits were applied.
        solutions: usize,
        /// Whether half ranges were applied.
        half_ranges: bool,
    },
}

impl Ur {
    /// Every configuration (up to 8: 2 shoulder × 2 wrist × 2 elbow branches) whose flange
    /// pose is `pose` (in the base frame), each angle wrapped to (−π, π] and then to its
    /// representative within the joint limits nearest 0. A solution with a joint that has no
    /// representative within the limits is left out.
    ///
    /// Errors: [`IkError::Unreachable`] with the reason, [`IkError::WristSingular`] when a
    /// shoulder branch reaches the pose in a wrist singularity (use [`Ur::inverse_with_q6`]),
    /// [`IkError::Excluded`] when the limits exclude every solution, [`IkError::NonFinite`].
    pub fn inverse(&self, pose: &Isometry3<f64>) -> Result<Vec<Joints>, IkError> {
        self.within_limits(self.solve(pose, None)?)
    }

    /// Like [`Ur::inverse`], but a wrist singularity is resolved by fixing joint 6 at `q6`
    /// (keeping the wrist-3 angle the arm has): joints 4 and 6 turn about parallel axes there,
    /// so `q6` is free and `θ4` absorbs the rest.
    pub fn inverse_with_q6(&self, pose: &Isometry3<f64>, q6: f64) -> Result<Vec<Joints>, IkError> {
        if !q6.is_finite() {
            return Err(IkError::NonFinite);
        }
        self.within_limits(self.solve(pose, Some(q6))?)
    }

    fn within_limits(&self, solutions: Vec<Joints>) -> Result<Vec<Joints>, IkError> {
        let n = solutions.len();
        let kept: Vec<Joints> = solutions
            .iter()
            .filter_map(|q| self.limits.wrap_near(q, &[0.0; 6]))
            .collect();
        if kept.is_empty() {
            return Err(IkError::Excluded {
                solutions: n,
                half_ranges: false,
            });
        }
        Ok(kept)
    }

    /// The closed form; `q6` resolves wrist singularities when given.
    fn solve(&self, pose: &Isometry3<f64>, q6: Option<f64>) -> Result<Vec<Joints>, IkError> {
        let finite = pose.translation.vector.iter().all(|v| v.is_finite())
            && pose.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(IkError::NonFinite);
        }
        let rot = pose.rotation.to_rotation_matrix();
        let (x6, y6, z6): (Vector3<f64>, Vector3<f64>, Vector3<f64>) = (
            rot.matrix().column(0).into(),
            rot.matrix().column(1).into(),
            rot.matrix().column(2).into(),
        );
        let p5 = pose.translation.vector - self.d6 * z6;
        let radius = p5.x.hypot(p5.y);
        let ratio = self.d4 / radius;
        if ratio.is_nan() || ratio > 1.0 + BOUNDARY_SLACK {
            return Err(IkError::Unreachable(Unreachable::InsideShoulderOffset {
                radius,
                offset: self.d4,
            }));
        }
        let psi = p5.y.atan2(p5.x);
        let phi = ratio.min(1.0).acos();
        let dh = self.dh();
        let mut out: Vec<Joints> = Vec::new();
        // The least-violating reason, if some branch fails the elbow test.
        let mut failure: Option<(f64, Unreachable)> = None;
        for t1 in [psi + FRAC_PI_2 + phi, psi + FRAC_PI_2 - phi] {
            let (s1, c1) = t1.sin_cos();
            let z1 = Vector3::new(s1, -c1, 0.0);
            let (xs, ys, c5) = (x6.dot(&z1), y6.dot(&z1), z6.dot(&z1));
            let s5 = xs.hypot(ys);
            let wrists: Vec<(f64, f64)> = if s5 < WRIST_SINGULARITY {
                let theta5 = if c5 >= 0.0 { 0.0 } else { PI };
                match q6 {
                    None => return Err(IkError::WristSingular { theta5 }),
                    Some(q6) => vec![(theta5, q6)],
                }
            } else {
                [1.0, -1.0]
                    .into_iter()
                    .map(|sign: f64| ((sign * s5).atan2(c5), (-sign * ys).atan2(sign * xs)))
                    .collect()
            };
            for (t5, t6) in wrists {
                let t14 = dh[0].transform(t1).inverse()
                    * pose
                    * dh[5].transform(t6).inverse()
                    * dh[4].transform(t5).inverse();
                let p = t14.translation.vector;
                let x4 = t14.rotation * Vector3::x();
                let t234 = x4.y.atan2(x4.x);
                let planar = p.x.hypot(p.y);
                let c3 = (planar * planar - self.a2 * self.a2 - self.a3 * self.a3)
                    / (2.0 * self.a2 * self.a3);
                if c3.is_nan() || c3.abs() > 1.0 + BOUNDARY_SLACK {
                    let reason = if c3 > 0.0 {
                        Unreachable::TooFar {
                            distance: planar,
                            reach: self.reach(),
                        }
                    } else {
                        Unreachable::TooClose {
                            distance: planar,
                            minimum: (self.a2.abs() - self.a3.abs()).abs(),
                        }
                    };
                    let violation = c3.abs() - 1.0;
                    if failure.is_none_or(|(v, _)| violation < v) {
                        failure = Some((violation, reason));
                    }
                    continue;
                }
                let t3a = c3.clamp(-1.0, 1.0).acos();
                for t3 in [t3a, -t3a] {
                    let (s3, c3) = t3.sin_cos();
                    let t2 = p.y.atan2(p.x) - (self.a3 * s3).atan2(self.a2 + self.a3 * c3);
                    let t4 = t234 - t2 - t3;
                    let q = [t1, t2, t3, t4, t5, t6].map(wrap_angle);
                    push_unique(&mut out, q);
                }
            }
        }
        // Guard: only configurations that really reach the pose leave this function.
        out.retain(|q| {
            let (dp, da) = pose_error(&self.forward(q), pose);
            q.iter().all(|v| v.is_finite()) && dp < RESIDUAL && da < RESIDUAL
        });
        if out.is_empty() {
            return Err(IkError::Unreachable(failure.map(|(_, r)| r).unwrap_or(
                Unreachable::TooFar {
                    distance: f64::INFINITY,
                    reach: self.reach(),
                },
            )));
        }
        Ok(out)
    }
}

fn excluded_by(half_ranges: &bool) -> &'static str {
    if *half_ranges {
        "the joint limits and the shoulder/elbow half ranges"
    } else {
        "the joint limits"
    }
}

/// Adds `q` unless an equal configuration (a boundary case where two branches meet) is there.
fn push_unique(out: &mut Vec<Joints>, q: Joints) {
    let same = |a: &Joints| (0..6).all(|i| wrap_angle(a[i] - q[i]).abs() < 1e-12);
    if !out.iter().any(same) {
        out.push(q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_pose_has_eight_solutions() {
        // A generic pose in front of the arm: all 2 × 2 × 2 branches exist.
        let q = [0.3, -1.2, 1.5, -1.9, -1.5, 0.4];
        let sols = Ur::UR5.inverse(&Ur::UR5.forward(&q)).unwrap();
        assert_eq!(sols.len(), 8);
    }

    #[test]
    fn inside_the_shoulder_offset_is_unreachable() {
        // The flange straight above the base pointing up: the wrist centre on the base axis.
        let pose = Isometry3::translation(0.0, 0.0, 0.5);
        match Ur::UR5.inverse(&pose) {
            Err(IkError::Unreachable(Unreachable::InsideShoulderOffset { radius, .. })) => {
                assert!(radius < 1e-12)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn non_finite_pose_is_an_error() {
        let pose = Isometry3::translation(f64::NAN, 0.0, 0.5);
        assert_eq!(Ur::UR5.inverse(&pose), Err(IkError::NonFinite));
    }

    #[test]
    fn narrow_limits_exclude() {
        let mut ur = Ur::UR5;
        ur.limits.lower = [-0.01; 6];
        ur.limits.upper = [0.01; 6];
        let pose = Ur::UR5.forward(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4]);
        let err = ur.inverse(&pose).unwrap_err();
        assert!(
            matches!(err, IkError::Excluded { solutions: 8, .. }),
            "{err}"
        );
    }
}
