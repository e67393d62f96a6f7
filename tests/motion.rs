//! The motion module end to end: trajectory timing, collision checks, planning around a wall.

use std::f64::consts::{FRAC_PI_2, PI};

use flexasm::backend::motion::*;
use flexasm::kinematics::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d::shape::SharedShape;

/// The usual "home" posture: upper arm up, forearm forward, flange pointing down.
const HOME: Joints = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];

fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}

fn cuboid(label: &str, pose: Isometry3<f64>, half: [f64; 3]) -> Obstacle {
    Obstacle {
        label: label.to_string(),
        pose,
        shape: SharedShape::cuboid(half[0] as f32, half[1] as f32, half[2] as f32),
    }
}

fn one_arm(obstacles: Vec<Obstacle>) -> CollisionWorld {
    CollisionWorld {
        arms: vec![ArmModel::new("left", Ur::UR5, Isometry3::identity())],
        obstacles,
        margin: 0.01,
    }
}

fn flange(world: &CollisionWorld, arm: usize, q: &Joints) -> Isometry3<f64> {
    world.arms[arm].base * world.arms[arm].ur.forward(q)
}

/// A flange pose at `(x, y, z)` with the flange's Z axis along `axis`.
fn flange_at(x: f64, y: f64, z: f64, axis: &Vector3<f64>) -> Isometry3<f64> {
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI));
    Isometry3::from_parts(Translation3::new(x, y, z), rotation)
}

fn ik(pose: &Isometry3<f64>, near: &Joints) -> Joints {
    Ur::UR5
        .nearest(pose, near, &Selection::default())
        .expect("reachable")
}

// ---------------------------------------------------------------------------------------------
// Trajectory

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn trajectory_respects_limits_and_passes_every_waypoint() {
    let path = [
        HOME,
        [0.8, -1.2, 1.2, -1.6, -1.5, 0.3],
        [0.8, -1.2, 1.2, -1.6, -1.5, 0.3], // repeated waypoint
        [-0.4, -1.9, 2.0, -1.0, -1.2, 5.0],
        [-0.45, -1.9, 2.0, -1.0, -1.2, 5.0], // short: triangular profile
    ];
    let limits = Limits::UR5;
    let tr = Trajectory::new(&path, &limits);
    assert_eq!(tr.waypoints(), &path[..]);
    assert_eq!(tr.sample(0.0), path[0]);
    assert_eq!(tr.sample(-1.0), path[0]);
    assert_eq!(tr.sample(tr.duration()), path[4]);
    assert_eq!(tr.sample(tr.duration() + 5.0), path[4]);
    let times = tr.waypoint_times();
    assert_eq!(times.len(), path.len());
    for (k, (t, q)) in times.iter().zip(&path).enumerate() {
        let s = tr.sample(*t);
        assert!(
            max_abs((0..6).map(|i| s[i] - q[i])) < 1e-9,
            "waypoint {k}: {s:?}"
        );
    }
    assert!(times.windows(2).all(|w| w[0] <= w[1]));

    let dt = 1e-3;
    let n = (tr.duration() / dt).ceil() as usize;
    let q: Vec<Joints> = (0..=n).map(|k| tr.sample(k as f64 * dt)).collect();
    let mut peak = [0.0f64; 6];
    for k in 1..q.len() {
        for i in 0..6 {
            let v = (q[k][i] - q[k - 1][i]) / dt;
            assert!(
                v.abs() <= limits.velocity[i] * (1.0 + 1e-9),
                "v{i} = {v} at {k}"
            );
            peak[i] = peak[i].max(v.abs());
        }
    }
    for (k, w) in q.windows(3).enumerate() {
        for (i, amax) in limits.acceleration.iter().enumerate() {
            let a = (w[2][i] - 2.0 * w[1][i] + w[0][i]) / (dt * dt);
            assert!(a.abs() <= amax * (1.0 + 1e-6) + 1e-6, "a{i} = {a} at {k}");
        }
    }
    // Not trivially slow: on the third segment (joint 6 moves 4.7 rad, the largest share of
    // the third segment) some joint reaches its velocity limit.
    assert!(max_abs(peak.iter().copied()) > 0.99 * PI, "{peak:?}");
}

#[test]
fn trajectory_edge_cases() {
    let single = Trajectory::new(&[HOME], &Limits::UR5);
    assert_eq!(single.duration(), 0.0);
    assert_eq!(single.sample(3.0), HOME);
    let path = [HOME, [1.0, -1.0, 1.0, -1.0, -1.0, 1.0]];
    let full = Trajectory::new(&path, &Limits::UR5);
    let half = Trajectory::with_scale(&path, &Limits::UR5, 0.5);
    assert!(full.duration() > 0.0);
    assert!((half.duration() - 2.0 * full.duration()).abs() < 1e-9);
    let mid = full.sample(0.5 * full.duration());
    let mid_half = half.sample(0.5 * half.duration());
    assert!(max_abs((0..6).map(|i| mid[i] - mid_half[i])) < 1e-9);
    // Non-finite input never panics.
    let nan = Trajectory::new(&[HOME, [f64::NAN; 6]], &Limits::UR5);
    assert_eq!(nan.waypoints().len(), 1);
    assert_eq!(nan.sample(f64::NAN), HOME);
}

// ---------------------------------------------------------------------------------------------
// Collision

#[test]
fn flange_in_a_box_hits_the_box_unless_ignored() {
    let free = one_arm(vec![]);
    assert_eq!(free.check(0, &HOME, &[], &[], &[]), Ok(()));
    let f = flange(&free, 0, &HOME);
    // A 10 cm box whose centre is 3 cm beyond the flange: the flange is inside it.
    let inside = f * Translation3::new(0.0, 0.0, 0.03);
    let world = one_arm(vec![cuboid("box", inside, [0.05; 3])]);
    let hit = world.check(0, &HOME, &[], &[], &[]).unwrap_err();
    assert!(hit.what.starts_with("left "), "{hit}");
    assert!(hit.what.ends_with(" and box"), "{hit}");
    assert_eq!(hit.to_string(), hit.what);
    assert_eq!(world.check(0, &HOME, &[], &[], &["box"]), Ok(()));
    // The same box 10 cm beyond the flange is clear of it.
    let below = f * Translation3::new(0.0, 0.0, 0.16);
    let clear = one_arm(vec![cuboid("box", below, [0.05; 3])]);
    assert_eq!(clear.check(0, &HOME, &[], &[], &[]), Ok(()));
    // A held part reaching into that box is a hit naming the part.
    let part = Held {
        arm: 0,
        shape: SharedShape::ball(0.02),
        in_flange: Translation3::new(0.0, 0.0, 0.1).into(),
        label: "peg".to_string(),
    };
    let hit = clear
        .check(0, &HOME, &[], std::slice::from_ref(&part), &[])
        .unwrap_err();
    assert_eq!(hit.what, "left peg and box");
    assert_eq!(
        clear.check(0, &HOME, &[], std::slice::from_ref(&part), &["box"]),
        Ok(())
    );
    // So is a gripper reaching into it.
    let mut gripper = clear.clone();
    gripper.arms[0].tool = vec![(
        Translation3::new(0.0, 0.0, 0.06).into(),
        SharedShape::cuboid(0.02, 0.04, 0.06),
    )];
    let hit = gripper.check(0, &HOME, &[], &[], &[]).unwrap_err();
    assert_eq!(hit.what, "left hand and box");
    // A part held by an arm that does not exist is an error, not a panic.
    let stray = Held {
        arm: 5,
        ..part.clone()
    };
    assert!(clear.check(0, &HOME, &[], &[stray], &["box"]).is_err());
}

#[test]
fn table_invalid_and_self_collision() {
    let table = cuboid("table", at(0.0, 0.0, -0.025), [1.0, 1.0, 0.025]);
    let world = one_arm(vec![table]);
    // The base column stands on the table.
    assert_eq!(world.check(0, &HOME, &[], &[], &[]), Ok(()));
    // Stretched flat at q = 0 the wrist dips to z = −5 mm: into the table.
    let hit = world.check(0, &[0.0; 6], &[], &[], &[]).unwrap_err();
    assert!(
        hit.what.starts_with("left link") && hit.what.ends_with("table"),
        "{hit}"
    );
    // Invalid configurations are hits, not panics.
    let mut nan = HOME;
    nan[3] = f64::NAN;
    assert!(world.check(0, &nan, &[], &[], &[]).is_err());
    let mut far = HOME;
    far[0] = 7.0;
    assert!(world.check(0, &far, &[], &[], &[]).is_err());
    assert!(world.check(3, &HOME, &[], &[], &[]).is_err());
    // Elbow folded all the way back: the wrist lands on the upper arm or shoulder.
    let folded = [0.0, -FRAC_PI_2, 3.1, -FRAC_PI_2, -FRAC_PI_2, 0.0];
    let hit = world.check(0, &folded, &[], &[], &[]).unwrap_err();
    assert!(hit.what.matches("left link").count() == 2, "{hit}");
}

#[test]
fn two_arms_facing_each_other() {
    let right_base = Isometry3::from_parts(
        Translation3::new(0.9, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
    );
    let world = CollisionWorld {
        arms: vec![
            ArmModel::new("left", Ur::UR5, Isometry3::identity()),
            ArmModel::new("right", Ur::UR5, right_base),
        ],
        obstacles: vec![],
        margin: 0.01,
    };
    let mut facing = HOME;
    facing[0] = PI;
    // The right arm's upper arm stands upright at x = 0.9, 0.136 m along world +y.
    let x = Vector3::x();
    let near = ik(&flange_at(0.6, 0.136, 0.3, &x), &facing);
    let reach = ik(&flange_at(0.86, 0.136, 0.3, &x), &near);
    assert_eq!(world.check(0, &near, &[near, HOME], &[], &[]), Ok(()));
    let hit = world
        .check(0, &reach, &[reach, HOME], &[], &[])
        .unwrap_err();
    assert!(
        hit.what.starts_with("left ") && hit.what.contains(" and right "),
        "{hit}"
    );
    // Seen from the right arm, the left one is in the way.
    let hit = world.check(1, &HOME, &[reach, HOME], &[], &[]).unwrap_err();
    assert!(
        hit.what.starts_with("right ") && hit.what.contains(" and left "),
        "{hit}"
    );
    // Every other arm needs a configuration.
    assert!(world.check(0, &near, &[near], &[], &[]).is_err());
}

// ---------------------------------------------------------------------------------------------
// Planning

fn walled() -> (CollisionWorld, Joints, Joints) {
    let table = cuboid("table", at(0.0, 0.0, -0.025), [1.2, 1.2, 0.025]);
    // A 40 cm tall fin across the arm's sweep in front of it.
    let wall = cuboid("wall", at(-0.6, 0.0, 0.2), [0.2, 0.03, 0.2]);
    let world = CollisionWorld {
        margin: 0.02,
        ..one_arm(vec![table, wall])
    };
    let down = -Vector3::z();
    let start = ik(&flange_at(-0.6, -0.3, 0.15, &down), &HOME);
    let goal = ik(&flange_at(-0.6, 0.3, 0.15, &down), &HOME);
    (world, start, goal)
}

#[test]
fn rrt_goes_around_a_wall() {
    let (world, start, goal) = walled();
    let step = 0.01;
    let blocked = world
        .segment(0, &start, &goal, &[], &[], &[], step)
        .unwrap_err();
    assert!(blocked.what.ends_with("wall"), "{blocked}");
    let options = PlanOptions::default();
    let path = plan(&world, 0, &start, &goal, &[], &[], &[], &options).expect("a path");
    assert!(path.len() > 2, "{path:?}");
    assert_eq!(path.first(), Some(&start));
    assert_eq!(path.last(), Some(&goal));
    // Every edge is clear, checked finer than the planner did and without the margin.
    let exact = CollisionWorld {
        margin: 0.0,
        ..world.clone()
    };
    for (k, w) in path.windows(2).enumerate() {
        let r = exact.segment(0, &w[0], &w[1], &[], &[], &[], step / 5.0);
        assert_eq!(r, Ok(()), "edge {k}");
    }
    // Deterministic.
    let again = plan(&world, 0, &start, &goal, &[], &[], &[], &options).unwrap();
    assert_eq!(path, again);
    // The straight move is returned as is when nothing is in the way.
    let open = CollisionWorld {
        obstacles: vec![],
        ..world.clone()
    };
    let straight = plan(&open, 0, &start, &goal, &[], &[], &[], &options).unwrap();
    assert_eq!(straight, vec![start, goal]);
}

#[test]
fn plan_rejects_bad_ends() {
    let (world, start, goal) = walled();
    let options = PlanOptions::default();
    let nan = [f64::NAN; 6];
    let r = plan(&world, 0, &nan, &goal, &[], &[], &[], &options);
    assert!(matches!(r, Err(PlanError::StartInCollision(_))), "{r:?}");
    let r = plan(&world, 0, &start, &[0.0; 6], &[], &[], &[], &options);
    assert!(matches!(r, Err(PlanError::GoalInCollision(ref h)) if h.what.contains("table")));
    // A goal boxed in on every side: no path within the iterations.
    let f = flange(&world, 0, &goal);
    let mut boxed = world.clone();
    boxed.obstacles.push(cuboid(
        "cage",
        f * Translation3::new(0.0, 0.0, -0.25),
        [0.2, 0.2, 0.02],
    ));
    let few = PlanOptions {
        rrt: RrtOptions {
            max_iterations: 50,
            ..options.rrt
        },
        ..options
    };
    let r = plan(&boxed, 0, &start, &goal, &[], &[], &["table"], &few);
    assert!(r.is_err(), "{r:?}");
}

#[test]
fn a_hand_sweep_finds_a_plate_between_its_two_clear_ends() {
    // A 10 mm pad 50 mm below the flange; a 6 mm plate across the line from z 0.40 to 0.30.
    let mut world = one_arm(vec![cuboid("plate", at(0.5, 0.0, 0.3), [0.1, 0.1, 0.003])]);
    world.arms[0].pads = vec![(at(0.0, 0.0, 0.05), SharedShape::cuboid(0.005, 0.005, 0.005))];
    let (from, to) = (at(0.5, 0.0, 0.30), at(0.5, 0.0, 0.18));
    // Both ends leave the pad clear of the plate (above it at 0.35, below it at 0.23).
    for end in [&from, &to] {
        let pad = end * world.arms[0].pads[0].0;
        assert!((pad.translation.z - 0.3).abs() > 0.02, "{pad}");
    }
    let hit = world
        .hand_sweep(0, &from, &to, &[], 0.002)
        .expect_err("the pad passes through the plate on the way");
    assert!(hit.what.contains("plate"), "{hit}");
    // Ignored, or beside the plate, the same sweep is clear.
    world.hand_sweep(0, &from, &to, &["plate"], 0.002).unwrap();
    let (beside_from, beside_to) = (at(0.8, 0.0, 0.30), at(0.8, 0.0, 0.18));
    world
        .hand_sweep(0, &beside_from, &beside_to, &[], 0.002)
        .unwrap();
}
