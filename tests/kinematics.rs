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

// ---- The transformation chain of Sec. 7.3, against poses computed by hand ----

mod chain {
    use super::*;
    use flexasm::analyze::RelationGeometry;
    use flexasm::kinematics::poses::{
        bounding_radius, distant_pose, end_effector_of, flange_target, grasp_approach,
        grasp_target, insert_approach, insert_target, retreat_direction, PartFrames,
    };
    use flexasm::model::Aabb;
    use nalgebra::{Point3, Quaternion, Translation3};

    const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

    fn quat(w: f64, x: f64, y: f64, z: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z))
    }

    fn pose(p: [f64; 3], q: UnitQuaternion<f64>) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), q)
    }

    fn aabb(half: [f64; 3]) -> Aabb {
        Aabb {
            min: Point3::new(-half[0], -half[1], -half[2]),
            max: Point3::new(half[0], half[1], half[2]),
        }
    }

    /// A part with its centre of mass at its origin, a grasp about it and a box of half sizes.
    fn centred(grasp_about_com: Isometry3<f64>, half: [f64; 3]) -> PartFrames {
        PartFrames {
            center_of_mass: Point3::origin(),
            grasp_about_com,
            bbox_about_com: Some(aabb(half)),
            cylinder: None,
        }
    }

    fn assert_pose(got: &Isometry3<f64>, p: [f64; 3], q: UnitQuaternion<f64>) {
        let (dp, dr) = pose_error(got, &pose(p, q));
        assert!(dp < 1e-12 && dr < 1e-12, "{got:?} vs {p:?} {q:?}");
    }

    /// Rz(90°) as (w, x, y, z) = (√½, 0, 0, √½).
    fn rz90() -> UnitQuaternion<f64> {
        quat(H, 0.0, 0.0, H)
    }

    #[test]
    fn top_grasp_of_a_turned_part_eq_7_1() {
        // The part frame at (0.4, 0.1, 0) turned 90° about Z; centre of mass 1 cm above the
        // part origin; grasp 5 mm above the centre of mass, axes as the part's (approach from
        // above). By hand: T = part · Tz(0.01) puts the COM at (0.4, 0.1, 0.01), the grasp at
        // (0.4, 0.1, 0.015). Orientation Rz90 · T_G(identity) · F(Ry90):
        // (√½, 0, 0, √½) ⊗ (√½, 0, √½, 0) = (½, −½, ½, ½). Its X axis is −Z: pointing down.
        let part = PartFrames {
            center_of_mass: Point3::new(0.0, 0.0, 0.01),
            grasp_about_com: Isometry3::translation(0.0, 0.0, 0.005),
            bbox_about_com: Some(aabb([0.02, 0.01, 0.01])),
            cylinder: None,
        };
        let part_pose = pose([0.4, 0.1, 0.0], rz90());
        let e = grasp_target(&part_pose, &part);
        assert_pose(&e, [0.4, 0.1, 0.015], quat(0.5, -0.5, 0.5, 0.5));
        assert!((e.rotation * Vector3::x() + Vector3::z()).norm() < 1e-15);

        // The flange, 15 cm of gripper above the grasp point, is the grasp frame flipped about
        // X: Rz90 ⊗ Rx180 = (√½, 0, 0, √½) ⊗ (0, 1, 0, 0) = (0, √½, √½, 0), at z = 0.165.
        // Its X (the gripper's opening direction) is the grasp X turned by Rz90: world +Y.
        let flange = flange_target(&e, 0.15);
        assert_pose(&flange, [0.4, 0.1, 0.165], quat(0.0, H, H, 0.0));
        assert!((flange.rotation * Vector3::x() - Vector3::y()).norm() < 1e-15);

        // The UR5 at the origin reaches it; the end effector of the solution is E again.
        let q = Ur::UR5
            .nearest(
                &flange,
                &HOME,
                &Selection {
                    half_ranges: Some(HalfRanges::facing(0.1f64.atan2(0.4))),
                    ..Selection::default()
                },
            )
            .unwrap();
        let (dp, dr) = pose_error(&end_effector_of(&Ur::UR5.forward(&q), 0.15), &e);
        assert!(dp < 1e-9 && dr < 1e-9);

        // Eq. 7.5–7.8: D̂ = O_E ⊗ (0, −1, 0, 0) ⊗ O_E* = −X_E = world +Z.
        assert!((retreat_direction(&e).into_inner() - Vector3::z()).norm() < 1e-15);
        // The distant pose: the box grown by 5 mm reaches z = 0.01 + 0.01 + 0.005 = 0.025; the
        // grasp point is at 0.015, so the gripper retreats 1 cm, orientation unchanged.
        let a = grasp_approach(&part_pose, &part, 0.005).unwrap();
        assert!((a.distance - 0.01).abs() < 1e-12);
        assert_pose(&a.distant, [0.4, 0.1, 0.025], quat(0.5, -0.5, 0.5, 0.5));
        assert_eq!(a.exact, e);
        // Eq. 7.4 literally: m_B of the grown box, half-diagonal of (0.025, 0.015, 0.015),
        // √0.001075 = 0.032787…, from P_E: z = 0.015 + 0.032787 = 0.047787.
        let m_b = bounding_radius(&part.bbox_about_com.unwrap(), 0.005);
        assert!((m_b - 0.001075f64.sqrt()).abs() < 1e-15);
        let literal = distant_pose(&e, &retreat_direction(&e), m_b);
        assert_pose(
            &literal,
            [0.4, 0.1, 0.015 + 0.001075f64.sqrt()],
            quat(0.5, -0.5, 0.5, 0.5),
        );
    }

    #[test]
    fn insertion_with_a_turned_child_eq_7_2() {
        // Parent (centre of mass at its origin) at (0.5, 0, 0.1), unturned. The child sits
        // 3 cm above the parent's origin, turned 180° about Z: R = (Tz 0.03, Rz180). The
        // child's grasp is 1 cm along its own X from its centre of mass (at its origin).
        // By hand: E position = (0.5, 0, 0.1) + (0, 0, 0.03) + Rz180 · (0.01, 0, 0)
        // = (0.49, 0, 0.13); orientation Rz180 ⊗ F = (0, 0, 0, 1) ⊗ (√½, 0, √½, 0)
        // = (0, −√½, 0, √½).
        let parent_pose = Isometry3::translation(0.5, 0.0, 0.1);
        let relation = RelationGeometry {
            transform: pose([0.0, 0.0, 0.03], quat(0.0, 0.0, 0.0, 1.0)),
            offset: 0.0,
            insertion_axis: -Vector3::z_axis(),
        };
        let parent = centred(Isometry3::identity(), [0.05, 0.05, 0.03]);
        let child = centred(Isometry3::translation(0.01, 0.0, 0.0), [0.01, 0.01, 0.02]);
        let e = insert_target(&parent_pose, &relation, &child);
        assert_pose(&e, [0.49, 0.0, 0.13], quat(0.0, -H, 0.0, H));
        // Inserting puts the gripper where grasping the child at its assembled pose would.
        assert_eq!(e, grasp_target(&(parent_pose * relation.transform), &child));

        // Pre-contact: insertion along −Z, so the retreat is +Z. The parent's box grown by
        // 5 mm tops at 0.1 + 0.03 + 0.005 = 0.135; the child's box bottom is at
        // 0.13 − 0.02 = 0.11 (a peg half in its hole). Retreat 0.135 − 0.11 = 0.025:
        // distant position (0.49, 0, 0.155), orientation unchanged.
        let a = insert_approach(&parent_pose, &parent, &relation, &child, 0.005).unwrap();
        assert!((a.distance - 0.025).abs() < 1e-12, "{}", a.distance);
        assert!((a.direction.into_inner() - Vector3::z()).norm() < 1e-15);
        assert_pose(&a.distant, [0.49, 0.0, 0.155], quat(0.0, -H, 0.0, H));
    }

    #[test]
    fn sideways_insertion_into_a_turned_parent() {
        // Parent at (0.3, 0.2, 0.05) turned +90° about X, so its Z axis is world −Y and the
        // insertion axis −Z (parent frame) is world +Y. The child sits 2 cm along the parent's
        // Z: at (0.3, 0.2 − 0.02, 0.05) = (0.3, 0.18, 0.05), same axes; grasped at its centre.
        // By hand: E orientation Rx90 ⊗ F = (√½, √½, 0, 0) ⊗ (√½, 0, √½, 0) = (½, ½, ½, ½),
        // whose X axis (the approach) is world +Y, the insertion direction.
        let parent_pose = pose([0.3, 0.2, 0.05], quat(H, H, 0.0, 0.0));
        let relation = RelationGeometry {
            transform: Isometry3::translation(0.0, 0.0, 0.02),
            offset: 0.0,
            insertion_axis: -Vector3::z_axis(),
        };
        let parent = centred(Isometry3::identity(), [0.04, 0.04, 0.01]);
        let child = centred(Isometry3::identity(), [0.005, 0.005, 0.015]);
        let e = insert_target(&parent_pose, &relation, &child);
        assert_pose(&e, [0.3, 0.18, 0.05], quat(0.5, 0.5, 0.5, 0.5));
        assert!((e.rotation * Vector3::x() - Vector3::y()).norm() < 1e-15);
        // Retreat along −Y. Parent's box spans y ∈ [0.19, 0.21] (its Z half-size 1 cm), the
        // child's y ∈ [0.165, 0.195]: 5 mm of overlap plus the 5 mm margin = 1 cm, to
        // (0.3, 0.17, 0.05).
        let a = insert_approach(&parent_pose, &parent, &relation, &child, 0.005).unwrap();
        assert!((a.direction.into_inner() + Vector3::y()).norm() < 1e-15);
        assert!((a.distance - 0.01).abs() < 1e-12, "{}", a.distance);
        assert_pose(&a.distant, [0.3, 0.17, 0.05], quat(0.5, 0.5, 0.5, 0.5));
        // Without a bounding box there is no pre-contact pose, and the error says which.
        let bare = PartFrames {
            bbox_about_com: None,
            ..child
        };
        let err = insert_approach(&parent_pose, &parent, &relation, &bare, 0.005).unwrap_err();
        assert!(err.to_string().contains("inserted child"), "{err}");
        assert!(grasp_approach(&parent_pose, &parent, -1.0).is_err());
    }

    #[test]
    fn the_toggle_switch_fixture_chain_matches_its_cad_poses() {
        // switch.json: the baton (Baton:1) is inserted into the case (Case:1). Inserting it at
        // the case's final pose must put the gripper where grasping the baton at its own final
        // pose does, and the grasp through the centre of mass (grasp_about_com) must agree with
        // the part-frame grasp (Part::grasp).
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/switch.json");
        let loaded = flexasm::import::load_document(&path).unwrap();
        let (asm, an) = (&loaded.assembly, &loaded.analysis);
        for (p, g) in asm.parts.iter().zip(&an.parts) {
            let frames = PartFrames::new(p, g);
            let via_com = grasp_target(&p.pose, &frames);
            let via_part = p.pose * p.grasp * flexasm::kinematics::poses::fixed_rotation();
            let (dp, dr) = pose_error(&via_com, &via_part);
            assert!(dp < 1e-12 && dr < 1e-12, "{}", p.name);
        }
        let r = asm
            .relations
            .iter()
            .position(|r| r.name == "Insert:1")
            .unwrap();
        let (child, parent) = (asm.relations[r].child, asm.relations[r].parent);
        let cf = PartFrames::new(&asm.parts[child], &an.parts[child]);
        let pf = PartFrames::new(&asm.parts[parent], &an.parts[parent]);
        let e = insert_target(&asm.parts[parent].pose, &an.relations[r], &cf);
        let (dp, dr) = pose_error(&e, &grasp_target(&asm.parts[child].pose, &cf));
        assert!(dp < 1e-12 && dr < 1e-12);
        // The pre-contact pose lifts the baton clear of the case, gripper orientation kept.
        let a =
            insert_approach(&asm.parts[parent].pose, &pf, &an.relations[r], &cf, 0.002).unwrap();
        assert_eq!(a.distant.rotation, a.exact.rotation);
        assert!(a.distance > 0.002, "{}", a.distance);
    }
}

#[test]
fn poses_just_off_the_wrist_singularity_stay_accurate() {
    // θ5 a hair from 0: the regular branches are used (|sin θ5| above the 1e-9 threshold), and
    // every solution still reproduces the pose.
    let ur = Ur::UR5;
    for theta5 in [1e-8, 1e-6, 1e-4, PI - 1e-7] {
        let q = [0.4, -1.1, 1.3, -0.7, theta5, 0.9];
        let pose = ur.forward(&q);
        let sols = ur
            .inverse(&pose)
            .unwrap_or_else(|e| panic!("{theta5}: {e}"));
        for s in &sols {
            let (dp, dr) = pose_error(&ur.forward(s), &pose);
            assert!(dp < 1e-9 && dr < 1e-9, "θ5 {theta5}: {s:?} {dp:e} {dr:e}");
        }
        // And the original configuration is among them.
        assert!(
            sols.iter().any(|s| same_posture(s, &q, 1e-7)),
            "{theta5}: {sols:?}"
        );
    }
}
