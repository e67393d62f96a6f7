//! Choosing one inverse-kinematics solution: the branch nearest the current configuration, within
//! the joint limits and, when asked, the shoulder/elbow half ranges of Sec. 7.3.
//!
//! The thesis constrains the first joint (the shoulder) and the third (the elbow) to "half of the
//! available joint range" so that the planner never swings the elbow into the table, and notes
//! that the elbow constraint alone is not enough: turning the shoulder by 180° flips which elbow
//! half is "up". We read the half ranges as half turns of the joint *posture* (the angle modulo
//! 2π): the shoulder within ±π/2 of a centre that faces the workspace, which selects one of the
//! two shoulder branches (they lie about π apart), and the elbow angle on one side of zero, which
//! for that shoulder branch selects elbow up. `docs/kinematics.md` gives the reasoning.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::Isometry3;

use super::{wrap_angle, IkError, Joints, Ur};

/// Which half turn the elbow (joint 3) may take, on its angle wrapped to (−π, π].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElbowHalf {
    /// `θ3 ∈ [0, π]`: elbow up when the shoulder faces the target (the UR's "front" branch,
    /// upper arm reaching towards the target, since `a2 < 0`).
    Positive,
    /// `θ3 ∈ [−π, 0]`: elbow up for the other shoulder branch (reaching over the base).
    Negative,
}

/// The shoulder/elbow half ranges of Sec. 7.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfRanges {
    /// Joint 1 postures allowed: within ±π/2 (modulo 2π) of this angle.
    pub shoulder_center: f64,
    /// Joint 3 postures allowed.
    pub elbow: ElbowHalf,
}

impl HalfRanges {
    /// Half ranges for an arm whose workspace lies in the base-frame direction `azimuth`
    /// (radians about the base Z axis, 0 = +X): the shoulder branch whose upper arm reaches
    /// towards it, elbow up. With UR's negative link lengths the upper arm points along
    /// `−x1`, so that shoulder angle is `azimuth + π`.
    pub fn facing(azimuth: f64) -> HalfRanges {
        HalfRanges {
            shoulder_center: wrap_angle(azimuth + PI),
            elbow: ElbowHalf::Positive,
        }
    }

    /// Whether configuration `q` lies within both half ranges (boundaries included).
    pub fn admits(&self, q: &Joints) -> bool {
        const SLACK: f64 = 1e-12;
        let shoulder = wrap_angle(q[0] - self.shoulder_center).abs() <= FRAC_PI_2 + SLACK;
        let elbow = wrap_angle(q[2]);
        // π and −π are the same posture: the folded arm belongs to both halves.
        let folded = elbow.abs() >= PI - SLACK;
        let elbow = folded
            || match self.elbow {
                ElbowHalf::Positive => elbow >= -SLACK,
                ElbowHalf::Negative => elbow <= SLACK,
            };
        shoulder && elbow
    }
}

/// How [`Ur::nearest`] chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// Per-joint weights of the distance `sqrt(Σ wᵢ (qᵢ − cᵢ)²)` to the current configuration.
    pub weights: [f64; 6],
    /// The shoulder/elbow half ranges, if they apply.
    pub half_ranges: Option<HalfRanges>,
}

impl Default for Selection {
    /// Equal weights, no half ranges.
    fn default() -> Self {
        Selection {
            weights: [1.0; 6],
            half_ranges: None,
        }
    }
}

impl Selection {
    /// The weighted joint distance between two configurations.
    pub fn distance(&self, a: &Joints, b: &Joints) -> f64 {
        (0..6)
            .map(|i| self.weights[i] * (a[i] - b[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

impl Ur {
    /// The configuration reaching `pose` (flange, base frame) nearest `current`: every
    /// solution, each angle moved to its representative within the joint limits nearest the
    /// current angle (so a joint never turns more than it must), filtered by the half ranges,
    /// the one with the smallest weighted distance. A wrist singularity keeps joint 6 at its
    /// current angle ([`Ur::inverse_with_q6`]).
    ///
    /// Errors: as [`Ur::inverse`]; [`IkError::Excluded`] when limits or half ranges exclude
    /// every solution; [`IkError::NonFinite`] for a non-finite `current`.
    pub fn nearest(
        &self,
        pose: &Isometry3<f64>,
        current: &Joints,
        selection: &Selection,
    ) -> Result<Joints, IkError> {
        if !current.iter().all(|v| v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let solutions = match self.inverse(pose) {
            Err(IkError::WristSingular { .. }) => self.inverse_with_q6(pose, current[5])?,
            other => other?,
        };
        let n = solutions.len();
        solutions
            .iter()
            .filter(|q| selection.half_ranges.is_none_or(|h| h.admits(q)))
            .filter_map(|q| self.limits.wrap_near(q, current))
            .map(|q| (selection.distance(&q, current), q))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, q)| q)
            .ok_or(IkError::Excluded {
                solutions: n,
                half_ranges: selection.half_ranges.is_some(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn facing_admits_the_front_elbow_up_branch_only() {
        // A target in front (+X) of the base, below the shoulder: of the 8 solutions exactly
        // the 2 wrist branches of "shoulder towards +X, elbow up" pass the half ranges.
        let ur = Ur::UR5;
        let pose = Isometry3::translation(0.5, -0.1, 0.05)
            * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), PI);
        let sols = ur.inverse(&pose).unwrap();
        assert_eq!(sols.len(), 8);
        let h = HalfRanges::facing(0.0);
        let admitted: Vec<_> = sols.iter().filter(|q| h.admits(q)).collect();
        assert_eq!(admitted.len(), 2, "{admitted:?}");
        for q in admitted {
            // Elbow up: the elbow (frame 2 origin) above the line from shoulder to wrist.
            let f = ur.frames(q);
            let (shoulder, elbow, wrist) = (
                f[0].translation.vector,
                f[1].translation.vector,
                f[2].translation.vector,
            );
            let t = (elbow - shoulder).dot(&(wrist - shoulder)) / (wrist - shoulder).norm_squared();
            let on_line = shoulder + t * (wrist - shoulder);
            assert!(elbow.z > on_line.z, "elbow down in {q:?}");
        }
    }

    #[test]
    fn folded_elbow_is_in_both_halves() {
        let up = HalfRanges {
            shoulder_center: 0.0,
            elbow: ElbowHalf::Positive,
        };
        let down = HalfRanges {
            elbow: ElbowHalf::Negative,
            ..up
        };
        let q = [0.0, 0.0, -PI, 0.0, 0.0, 0.0];
        assert!(up.admits(&q) && down.admits(&q));
        assert!(!up.admits(&[0.0, 0.0, -0.5, 0.0, 0.0, 0.0]));
        assert!(!up.admits(&[2.0, 0.0, 0.5, 0.0, 0.0, 0.0]));
        assert!(up.admits(&[2.0 * PI + 1.5, 0.0, 0.5, 0.0, 0.0, 0.0]));
    }
}
