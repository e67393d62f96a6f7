//! Moving the arms: inverse kinematics for flange targets, joint-space and straight moves
//! followed by the joint motors at the velocity and acceleration limits (the fine placement of
//! a held part: [`super::place`]).

use nalgebra::{Isometry3, Translation3};

use super::RapierBackend;
use crate::backend::motion::{self, Limits, Trajectory};
use crate::backend::physics::DT;
use crate::backend::Failure;
use crate::kinematics::{pose_error, Joints, Ur};

/// Largest joint step between two IK solutions of a straight move before it counts as a
/// branch flip (the straight line passes a singularity), radians.
pub(super) const FLIP: f64 = 0.6;
/// How many of the free postures reaching a pose a move tries to plan a path to, best first.
pub(super) const GOAL_BRANCHES: usize = 3;
/// A straight-move step with a larger joint jump is resampled 2^this times finer.
const SINGULAR_DEPTH: u32 = 8;
/// Straight moves are cut into steps of at most this length (m) and angle (rad).
const STRAIGHT_STEP: (f64, f64) = (0.005, 0.05);
/// Samples of a straight move whose joint directions turn by less than this (rad) are passed
/// without stopping.
const BEND: f64 = 0.35;

/// The largest joint change between two configurations, radians.
pub(super) fn joint_step(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

impl RapierBackend<'_> {
    /// Runs the physics for `seconds` with every arm holding its command.
    pub(super) fn settle(&mut self, seconds: f64) -> Result<(), Failure> {
        let steps = (seconds / DT).round() as usize;
        for _ in 0..steps {
            self.step(None)?;
        }
        Ok(())
    }

    /// Lets the cell settle 50 ms at a time, at most `times` times, until `done` holds for it
    /// (pads closing on a part, a tool's tip coming onto a head); whether it did.
    pub(super) fn settle_until(
        &mut self,
        times: usize,
        done: impl Fn(&crate::backend::physics::CellWorld) -> bool,
    ) -> Result<bool, Failure> {
        for _ in 0..times {
            self.settle(0.05)?;
            if done(self.world()?) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Closes arm `arm`'s pads on part `k`, letting the cell settle at most `times` × 50 ms
    /// until both touch it; whether they do.
    pub(super) fn close_pads_on(
        &mut self,
        arm: usize,
        k: usize,
        times: usize,
    ) -> Result<bool, Failure> {
        self.world()?.set_opening(arm, 0.0);
        self.settle_until(times, |w| w.pad_contacts(arm, k) == [true, true])
    }

    /// One physics step; `moving` = (arm, q, qd) for the arm on a trajectory.
    fn step(&mut self, moving: Option<(usize, Joints, Joints)>) -> Result<(), Failure> {
        let commands: Vec<Joints> = self.arms.iter().map(|a| a.q).collect();
        let world = self.world()?;
        for (i, q) in commands.iter().enumerate() {
            match moving {
                Some((m, q, qd)) if m == i => world.drive_arm_moving(i, &q, &qd),
                _ => world.drive_arm(i, q),
            }
        }
        world.run(DT);
        let t = world.time();
        if let (Some(m), Some(w)) = (&mut self.monitor, &self.world) {
            let arms = self.arms.len();
            m.step(t, self.skill, || {
                (0..arms).filter_map(|i| w.joints(i)).collect()
            });
        }
        if self.replay.due(t) {
            let poses = self
                .world
                .as_ref()
                .map(|w| w.body_poses())
                .unwrap_or_default();
            self.replay.push(t, &poses);
        }
        Ok(())
    }

    /// The commanded flange pose of `arm` in the world.
    pub(super) fn flange_commanded(&self, arm: usize) -> Isometry3<f64> {
        let a = &self.arms[arm];
        a.base * Ur::UR5.forward(&a.q)
    }

    /// The measured flange pose of `arm` in the world.
    pub(super) fn flange_measured(&self, arm: usize) -> Isometry3<f64> {
        self.world
            .as_ref()
            .and_then(|w| w.flange(arm))
            .unwrap_or_else(|| self.flange_commanded(arm))
    }

    /// The configuration putting `arm`'s flange at `flange` (world), nearest `near`.
    pub(super) fn ik(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        near: &Joints,
    ) -> Result<Joints, Failure> {
        self.ik_with(arm, flange, near, &self.arms[arm].selection)
    }

    /// [`Self::ik`] on whatever branch `near` is on: the next sample of a straight move or a
    /// turn continues the posture the arm has (which a collision-free fallback may have put
    /// outside the half ranges), rather than jumping back into them.
    pub(super) fn ik_tracking(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        near: &Joints,
    ) -> Result<Joints, Failure> {
        let selection = crate::kinematics::Selection {
            half_ranges: None,
            ..self.arms[arm].selection
        };
        self.ik_with(arm, flange, near, &selection)
    }

    fn ik_with(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        near: &Joints,
        selection: &crate::kinematics::Selection,
    ) -> Result<Joints, Failure> {
        let a = &self.arms[arm];
        Ur::UR5
            .nearest(&(a.base.inverse() * flange), near, selection)
            .map_err(|e| {
                let p = flange.translation.vector;
                Failure::Unreachable(format!(
                    "{} arm cannot put its flange at ({:.3}, {:.3}, {:.3}) m: {e}",
                    a.name, p.x, p.y, p.z
                ))
            })
    }

    /// Follows the joint path `path` (starting at the arm's command) with `arm`, at `scale` of
    /// the limits, then lets the motors settle briefly.
    pub(super) fn follow(
        &mut self,
        arm: usize,
        path: &[Joints],
        scale: f64,
    ) -> Result<(), Failure> {
        self.follow_trajectory(
            arm,
            path,
            Trajectory::with_scale(path, &Limits::UR5, scale),
            scale,
        )
    }

    /// Follows a dense path sampled from a smooth motion without stopping at its samples.
    pub(super) fn follow_smooth(
        &mut self,
        arm: usize,
        path: &[Joints],
        scale: f64,
    ) -> Result<(), Failure> {
        let trajectory = Trajectory::through(path, &Limits::UR5, scale, BEND);
        self.follow_trajectory(arm, path, trajectory, scale)
    }

    fn follow_trajectory(
        &mut self,
        arm: usize,
        path: &[Joints],
        trajectory: Trajectory,
        scale: f64,
    ) -> Result<(), Failure> {
        let duration = trajectory.duration();
        if super::tracing() {
            eprintln!(
                "t={:.2} {} arm: {} waypoints, {duration:.2} s at {scale}",
                self.sim_time(),
                self.arms[arm].name,
                path.len()
            );
        }
        let mut t = 0.0;
        while t < duration {
            t = (t + DT).min(duration);
            let q = trajectory.sample(t);
            let ahead = trajectory.sample((t + DT).min(duration));
            let qd: Joints = std::array::from_fn(|i| (ahead[i] - q[i]) / DT);
            self.arms[arm].q = q;
            self.step(Some((arm, q, qd)))?;
        }
        if let Some(last) = path.last() {
            self.arms[arm].q = *last;
        }
        self.settle(0.15)
    }

    /// A joint-space move of `arm` to the configuration reaching `flange`, around obstacles
    /// when the straight joint path collides.
    pub(super) fn move_to(&mut self, arm: usize, flange: &Isometry3<f64>) -> Result<(), Failure> {
        if super::tracing() {
            let (p, z) = (
                flange.translation.vector,
                flange.rotation * nalgebra::Vector3::z(),
            );
            eprintln!(
                "move_to {} flange ({:.3} {:.3} {:.3}) z ({:.2} {:.2} {:.2})",
                self.arms[arm].name, p.x, p.y, p.z, z.x, z.y, z.z
            );
        }
        self.move_to_opening(arm, flange, None)
    }

    /// [`Self::move_to`] planned with `arm`'s gripper at `opening` (m; `None`: as it is now):
    /// the opening just commanded, which the pads reach while the arm sets off.
    pub(super) fn move_to_opening(
        &mut self,
        arm: usize,
        flange: &Isometry3<f64>,
        opening: Option<f64>,
    ) -> Result<(), Failure> {
        let path = self.plan_to(arm, flange, opening, |_, q| q)?;
        self.follow(arm, &path, 1.0)
    }

    /// The collision-free configuration reaching `flange` nearest the arm's command: the
    /// nearest branch within the half ranges if it is free, else the nearest free one of all
    /// branches (a folded or reaching-over posture is better than none).
    pub(super) fn ik_free(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        ignore: &[&str],
    ) -> Result<Joints, Failure> {
        self.ik_free_opening(arm, flange, ignore, None)
    }

    /// [`Self::ik_free`] with `arm`'s gripper at `opening` (m) instead of its current one.
    pub(super) fn ik_free_opening(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        ignore: &[&str],
        opening: Option<f64>,
    ) -> Result<Joints, Failure> {
        self.free_postures(arm, flange, ignore, opening, 1)
            .map(|mut q| q.remove(0))
    }

    /// Up to `most` collision-free configurations reaching `flange`, best first: the nearest
    /// branch within the half ranges if it is free, then the free ones of all branches by
    /// distance from the arm's command. Never empty: none free is an error saying what the
    /// preferred posture hits.
    pub(super) fn free_postures(
        &self,
        arm: usize,
        flange: &Isometry3<f64>,
        ignore: &[&str],
        opening: Option<f64>,
        most: usize,
    ) -> Result<Vec<Joints>, Failure> {
        let preferred = self.ik(arm, flange, &self.arms[arm].q);
        if let Err(e) = &preferred {
            // Not even outside the half ranges: unreachable.
            if self.ik_tracking(arm, flange, &self.arms[arm].q).is_err() {
                return Err(e.clone());
            }
        }
        let scene = self.collision_scene(arm, opening);
        let mut others: Vec<Joints> = self.arms.iter().map(|a| a.q).collect();
        if let Some((i, q)) = self.hypothesis.posture.get() {
            if let Some(o) = others.get_mut(i).filter(|_| i != arm) {
                *o = q;
            }
        }
        let free = |q: &Joints| scene.world.check(arm, q, &others, &scene.held, ignore);
        let mut found = Vec::new();
        // Out of the half ranges only: any free branch will do, as where the preferred collides.
        let first_hit = match preferred.map(|q| (free(&q), q)) {
            Ok((Ok(()), q)) => {
                found.push(q);
                String::new()
            }
            Ok((Err(hit), _)) => hit.to_string(),
            Err(_) => "none within the half ranges".to_string(),
        };
        let a = &self.arms[arm];
        if found.len() < most {
            let local = a.base.inverse() * flange;
            let solutions = match Ur::UR5.inverse(&local) {
                Ok(s) => s,
                Err(_) => Ur::UR5.inverse_with_q6(&local, a.q[5]).unwrap_or_default(),
            };
            let mut candidates: Vec<(f64, Joints)> = solutions
                .iter()
                .filter_map(|q| Ur::UR5.limits.wrap_near(q, &a.q))
                .map(|q| (a.selection.distance(&q, &a.q), q))
                .collect();
            candidates.sort_by(|x, y| x.0.total_cmp(&y.0));
            let new = |q: &Joints, found: &[Joints]| {
                (found.iter()).all(|f| f.iter().zip(q).any(|(a, b)| (a - b).abs() > 1e-6))
            };
            for (_, q) in candidates {
                if found.len() >= most {
                    break;
                }
                if new(&q, &found) && free(&q).is_ok() {
                    found.push(q);
                }
            }
        }
        if found.is_empty() {
            return Err(Failure::Collision(format!(
                "{} arm: every posture reaching the pose collides ({first_hit} in the preferred one)",
                a.name
            )));
        }
        Ok(found)
    }

    /// A path for `arm` from where it is to one of the free postures reaching `flange` (at most
    /// [`GOAL_BRANCHES`] of them, best first; `fit` adjusts each, e.g. the wrist turn a screw
    /// needs): where the sampling planner finds no way to the best posture, another branch can
    /// have one (a screw hole next to a plate is reached with the elbow up, not down).
    pub(super) fn plan_to(
        &mut self,
        arm: usize,
        flange: &Isometry3<f64>,
        opening: Option<f64>,
        fit: impl Fn(&Self, Joints) -> Joints,
    ) -> Result<Vec<Joints>, Failure> {
        let goals = self.free_postures(arm, flange, &[], opening, GOAL_BRANCHES)?;
        let goals = goals.into_iter().map(|q| fit(self, q)).collect();
        self.plan_to_any(arm, goals, opening)
    }

    /// A path for `arm` from where it is to the first of `goals` the sampling planner finds
    /// a way to, `arm`'s gripper at `opening`.
    pub(super) fn plan_to_any(
        &mut self,
        arm: usize,
        goals: Vec<Joints>,
        opening: Option<f64>,
    ) -> Result<Vec<Joints>, Failure> {
        let start = self.arms[arm].q;
        let mut first = None;
        for q in goals {
            match self.plan_path(arm, &start, &q, opening) {
                Err(f @ Failure::PathNotFound(_)) => {
                    first.get_or_insert(f);
                }
                other => return other,
            }
        }
        Err(first.unwrap_or_else(|| Failure::PathNotFound("no posture".into())))
    }

    /// A joint-space move of `arm` to `goal`.
    pub(super) fn move_joints(&mut self, arm: usize, goal: &Joints) -> Result<(), Failure> {
        let start = self.arms[arm].q;
        let path = self.plan_path(arm, &start, goal, None)?;
        self.follow(arm, &path, 1.0)
    }

    /// The collision-checked joint path from `start` to `goal`, `arm`'s gripper at `opening`.
    pub(super) fn plan_path(
        &mut self,
        arm: usize,
        start: &Joints,
        goal: &Joints,
        opening: Option<f64>,
    ) -> Result<Vec<Joints>, Failure> {
        let scene = self.collision_scene(arm, opening);
        let others: Vec<Joints> = self.arms.iter().map(|a| a.q).collect();
        let options = motion::PlanOptions {
            rrt: motion::RrtOptions {
                seed: self.options.seed ^ ((self.outcomes.len() as u64) << 8),
                ..motion::RrtOptions::default()
            },
            ..motion::PlanOptions::default()
        };
        motion::plan(
            &scene.world,
            arm,
            start,
            goal,
            &others,
            &scene.held,
            &[],
            &options,
        )
        .map_err(|e| match e {
            motion::PlanError::NotFound { .. } => {
                Failure::PathNotFound(format!("{} arm: {e}", self.arms[arm].name))
            }
            _ => Failure::Collision(format!("{} arm: {e}", self.arms[arm].name)),
        })
    }

    /// A straight move of `arm`'s flange to `flange` with constant-rate orientation change, at
    /// `scale` of the limits.
    pub(super) fn move_straight(
        &mut self,
        arm: usize,
        flange: &Isometry3<f64>,
        scale: f64,
    ) -> Result<(), Failure> {
        let from = self.flange_commanded(arm);
        let (dp, da) = pose_error(&from, flange);
        let n = ((dp / STRAIGHT_STEP.0).max(da / STRAIGHT_STEP.1).ceil() as usize).max(1);
        let at = |s: f64| {
            let p = from.translation.vector.lerp(&flange.translation.vector, s);
            let r = from.rotation.slerp(&flange.rotation, s);
            Isometry3::from_parts(Translation3::from(p), r)
        };
        let mut path = vec![self.arms[arm].q];
        for k in 1..=n {
            let (s0, s1) = ((k - 1) as f64 / n as f64, k as f64 / n as f64);
            let last = *path.last().expect("starts with the current command");
            let q = self.ik_tracking(arm, &at(s1), &last)?;
            if joint_step(&q, &last) <= FLIP {
                path.push(q);
                continue;
            }
            // Close to a wrist singularity the wrist turns fast for a short way: finer samples
            // show whether it turns continuously (then the timing slows it down) or jumps
            // branches (the line passes through the singularity).
            let fine = 1 << SINGULAR_DEPTH;
            for j in 1..=fine {
                let last = *path.last().expect("starts with the current command");
                let q =
                    self.ik_tracking(arm, &at(s0 + (s1 - s0) * j as f64 / fine as f64), &last)?;
                let jump = joint_step(&q, &last);
                if jump > FLIP / 4.0 {
                    return Err(Failure::Unreachable(format!(
                        "{} arm: the straight move passes a singularity (a {jump:.2} rad joint jump)",
                        self.arms[arm].name
                    )));
                }
                path.push(q);
            }
        }
        self.follow_smooth(arm, &path, scale)
    }
}
