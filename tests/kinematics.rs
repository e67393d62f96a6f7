//! UR5 kinematics: forward ∘ inverse = identity on random configurations, the nearest-branch
//! choice, unreachable and singular poses.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use flexasm::kinematics::{
    pose_error, wrap_angle, ElbowHalf, HalfRanges, IkError, Joints, Selection, Unreachable, Ur,
};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// SplitMix64: a small deterministic generator, so every run sees the same configurations.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn joints(&mut self, half_width: f64) -> Joints {
        std::array::from_fn(|_| self.uniform(-half_width, half_width))
    }
}

/// Whether two configurations are the same posture (equal modulo 2π per joint).
fn same_posture(a: &Joints, b: &Joints, tol: f64) -> bool {
    (0..6).all(|i| wrap_angle(a[i] - b[i]).abs() < tol)
}

const HOME: Joints = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];

#[test]
fn forward_of_every_inverse_solution_is_the_pose_on_2000_random_configurations() {
    let ur = Ur::UR5;
    let mut rng = Rng(7);
    let mut counts = [0usize; 9];
    let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        // Half the samples over ±π, half over the full ±2π range of the data sheet.
        let q = rng.joints(if k % 2 == 0 { PI } else { TAU });
        let pose = ur.forward(&q);
        let sols = ur.inverse(&pose).unwrap_or_else(|e| panic!("{q:?}: {e}"));
        assert!(sols.len() <= 8);
        counts[sols.len()] += 1;
        for s in &sols {
            assert!(ur.limits.contains(s), "{s:?} outside the limits");
            let (dp, dr) = pose_error(&ur.forward(s), &pose);
            worst_p = worst_p.max(dp);
            worst_r = worst_r.max(dr);
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "{q:?} → {s:?}: {dp:e} m, {dr:e} rad"
            );
        }
        assert!(
            sols.iter().any(|s| same_posture(s, &q, 1e-7)),
            "{q:?} not among {sols:?}"
        );
    }
    // Branches come in elbow pairs; most random poses have all eight (the other shoulder
    // branch's wrist centre is often beyond the arm's reach, hence 2, 4 or 6).
    assert!(
        counts.iter().skip(1).step_by(2).all(|&n| n == 0),
        "{counts:?}"
    );
    assert!(counts[8] > 1200, "solution counts {counts:?}");
    eprintln!("solution counts {counts:?}; worst residual {worst_p:e} m, {worst_r:e} rad");
}

#[test]
fn nearest_returns_the_configuration_the_arm_is_close_to() {
    let ur = Ur::UR5;
    let mut rng = Rng(11);
    let selection = Selection::default();
    let mut same = 0;
    for _ in 0..500 {
        let q = rng.joints(PI);
        let current: Joints = std::array::from_fn(|i| q[i] + rng.uniform(-0.02, 0.02));
        let pose = ur.forward(&q);
        let got = ur.nearest(&pose, &current, &selection).unwrap();
        // Never farther than q itself; near a branch boundary (two branches a few hundredths
        // of a radian apart) the other branch may be nearer.
        assert!(selection.distance(&got, &current) <= selection.distance(&q, &current) + 1e-9);
        let (dp, dr) = pose_error(&ur.forward(&got), &pose);
        assert!(dp < 1e-9 && dr < 1e-9);
        // Not just the same posture: the same representatives, since current is near q.
        same += usize::from((0..6).all(|i| (got[i] - q[i]).abs() < 1e-7));
    }
    assert!(
        same >= 490,
        "{same} of 500 returned the configuration itself"
    );
}

#[test]
fn nearest_is_the_weighted_minimum_over_all_wrapped_solutions() {
    // Oracle: brute force over the solutions and their 2π representatives within the limits.
    let ur = Ur::UR5;
    let mut rng = Rng(13);
    for _ in 0..300 {
        let pose = ur.forward(&rng.joints(PI));
        let current = rng.joints(TAU);
        let selection = Selection {
            weights: std::array::from_fn(|_| rng.uniform(0.1, 3.0)),
            half_ranges: None,
        };
        let got = ur.nearest(&pose, &current, &selection).unwrap();
        let best = ur
            .inverse(&pose)
            .unwrap()
            .iter()
            .flat_map(|s| {
                let reps = |i: usize| {
                    [-2.0, -1.0, 0.0, 1.0, 2.0]
                        .map(|k| s[i] + k * TAU)
                        .into_iter()
                        .filter(move |v| v.abs() <= TAU)
                };
                // Per joint the nearest representative minimises the separable distance.
                let mut q = *s;
                for (i, v) in q.iter_mut().enumerate() {
                    *v = reps(i)
                        .min_by(|a, b| (a - current[i]).abs().total_cmp(&(b - current[i]).abs()))
                        .unwrap();
                }
                Some(q)
            })
            .map(|q| selection.distance(&q, &current))
            .fold(f64::INFINITY, f64::min);
        assert!((selection.distance(&got, &current) - best).abs() < 1e-12);
        assert!(ur.limits.contains(&got));
        let (dp, dr) = pose_error(&ur.forward(&got), &pose);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}

#[test]
fn nearest_turns_a_joint_the_short_way_within_the_limits() {
    // The arm's base is at 3.5 rad; the solution −2.7 rad is the same posture as 3.58 rad,
    // 0.08 rad away instead of 6.2: the wrapped representative is returned.
    let ur = Ur::UR5;
    let q = [-2.7, -1.0, 1.2, -1.6, -1.4, 0.3];
    let mut current = q;
    current[0] = 3.5;
    let got = ur
        .nearest(&ur.forward(&q), &current, &Selection::default())
        .unwrap();
    assert!((got[0] - (TAU - 2.7)).abs() < 1e-9, "{got:?}");
    assert!((1..6).all(|i| (got[i] - q[i]).abs() < 1e-9), "{got:?}");
}

#[test]
fn half_ranges_choose_the_front_elbow_up_branch_even_from_elbow_down() {
    let ur = Ur::UR5;
    // Flange 0.5 m in front of the base (+X), 5 cm above it, pointing down.
    let pose = Isometry3::translation(0.5, -0.1, 0.05)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    let sols = ur.inverse(&pose).unwrap();
    let facing = HalfRanges::facing(0.0);
    let elbow_down = sols
        .iter()
        .find(|q| !facing.admits(q) && wrap_angle(q[2]) < 0.0)
        .copied()
        .expect("an elbow-down branch");
    // Without half ranges the arm stays elbow down; with them it must change branch.
    let free = ur
        .nearest(&pose, &elbow_down, &Selection::default())
        .unwrap();
    assert!(same_posture(&free, &elbow_down, 1e-9));
    let constrained = Selection {
        half_ranges: Some(facing),
        ..Selection::default()
    };
    let up = ur.nearest(&pose, &elbow_down, &constrained).unwrap();
    assert!(facing.admits(&up), "{up:?}");
    assert!(wrap_angle(up[2]) > 0.0);
    let (dp, dr) = pose_error(&ur.forward(&up), &pose);
    assert!(dp < 1e-9 && dr < 1e-9);
    // A pose to the arm's side (−Y) is outside both shoulder branches' window about π:
    // excluded, with the reason.
    let side = Isometry3::translation(0.0, -0.5, 0.05)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    let err = ur.nearest(&side, &HOME, &constrained).unwrap_err();
    assert!(
        matches!(
            err,
            IkError::Excluded {
                half_ranges: true,
                solutions: 8
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("half ranges"), "{err}");
    // The other elbow half serves the branch reaching over the base instead.
    let over = HalfRanges {
        elbow: ElbowHalf::Negative,
        ..HalfRanges::facing(PI)
    };
    assert!(sols.iter().any(|q| over.admits(q)));
}

#[test]
fn a_pose_too_far_away_is_unreachable_with_the_distance_named() {
    let ur = Ur::UR5;
    let far = Isometry3::translation(1.5, 0.2, 0.4);
    match ur.inverse(&far) {
        Err(IkError::Unreachable(Unreachable::TooFar { distance, reach })) => {
            assert!(distance > reach && (reach - 0.81725).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let err = ur.nearest(&far, &HOME, &Selection::default()).unwrap_err();
    assert!(err.to_string().contains("beyond the arm's reach"), "{err}");
    // Non-finite input is an error, not a NaN configuration.
    let mut nan = HOME;
    nan[3] = f64::NAN;
    assert_eq!(
        ur.nearest(&ur.forward(&HOME), &nan, &Selection::default()),
        Err(IkError::NonFinite)
    );
}

#[test]
fn a_wrist_singularity_is_reported_and_resolved_by_keeping_joint_6() {
    let ur = Ur::UR5;
    for theta5 in [0.0, PI] {
        let q = [0.4, -1.1, 1.3, -0.7, theta5, 0.9];
        let pose = ur.forward(&q);
        let err = ur.inverse(&pose).unwrap_err();
        assert!(matches!(err, IkError::WristSingular { .. }), "{err:?}");
        assert!(err.to_string().contains("wrist singularity"));
        // Fixing joint 6 at its value gives finitely many solutions, q among them.
        let sols = ur.inverse_with_q6(&pose, q[5]).unwrap();
        assert!(sols.iter().any(|s| same_posture(s, &q, 1e-7)), "{sols:?}");
        for s in &sols {
            assert!(s.iter().all(|v| v.is_finite()));
            let (dp, dr) = pose_error(&ur.forward(s), &pose);
            assert!(dp < 1e-9 && dr < 1e-9, "{s:?}");
        }
        // nearest keeps the current joint 6 and lets joint 4 take up the difference.
        let mut current = q;
        current[5] += 0.05;
        let got = ur.nearest(&pose, &current, &Selection::default()).unwrap();
        assert!((got[5] - current[5]).abs() < 1e-12, "{got:?}");
        let (dp, dr) = pose_error(&ur.forward(&got), &pose);
        assert!(dp < 1e-9 && dr < 1e-9, "{got:?}");
    }
}

#[test]
fn home_configuration_forward_kinematics_by_hand() {
    // HOME = (0, −π/2, π/2, −π/2, −π/2, 0): the upper arm straight up (−a2 along +Z above the
    // shoulder height d1), the forearm horizontal (a3 along −X), the shoulder offset d4 along
    // −Y (joint 2's axis), wrist 2's offset d5 further along −X and the flange d6 pointing down:
    // (a3 − d5, −d4, d1 − a2 − d6), flange Z = −Z.
    let f = Ur::UR5.forward(&HOME);
    let p = f.translation.vector;
    let expected = Vector3::new(-0.39225 - 0.09465, -0.10915, 0.089159 + 0.425 - 0.0823);
    assert!((f.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    assert!((p - expected).norm() < 1e-12, "{p}");
}
