//! Motion planning for UR5 arms: can this arm get from here to there without hitting anything,
//! along which joint path, and how fast.
//!
//! The kinematics layer (`crate::kinematics`) turns poses into joint targets; this module
//! answers what a physics backend needs next, without running physics:
//!
//! | item | what it answers |
//! |---|---|
//! | [`CollisionWorld::check`] | is arm `k` at `q` clear of obstacles, the other arms and itself? |
//! | [`CollisionWorld::segment`] | is the straight joint-space move `a → b` clear? |
//! | [`rrt_connect`], [`shortcut`] | a collision-free joint path around what is in the way |
//! | [`plan`] | the straight move if it is clear, else a shortcut RRT-Connect path |
//! | [`Trajectory`] | timing of a path within the joints' velocity and acceleration limits (trapezoidal profiles, stopping at every corner) |
//!
//! **The approximation.** Links are capsules around the real UR5's housings ([`ArmModel`]),
//! checked by forward kinematics at discrete configurations along each edge, with a safety
//! margin. It is a kinematic model: fast (about 0.1 ms per configuration of one arm in a debug
//! build), conservative (the capsules enclose the links), and blind between samples — a segment
//! is checked at joint steps of at most `check_step`, so the margin must cover how far a point
//! of the arm moves between two samples (up to `check_step` × the sum of its distances from the
//! joint axes, a few metres for the UR5: 0.01 rad steps want a margin of 1–2 cm). Obstacles
//! and parts are whatever `parry3d` shape the caller supplies, in metres (f32 inside parry).
//!
//! Why kinematic: the skill loop needs a yes/no and a path in milliseconds, deterministic for a
//! seed, and the physics backend then only has to follow it.

#![deny(missing_docs)]

mod collision;
mod rrt;
mod trajectory;

pub use collision::{to_parry, ArmModel, CollisionWorld, Held, Hit, Obstacle, TOOL};
pub use rrt::{rrt_connect, shortcut, RrtOptions};
pub use trajectory::{Limits, Trajectory};

use crate::kinematics::Joints;

/// Settings of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// The RRT-Connect settings (used only if the straight move is blocked).
    pub rrt: RrtOptions,
    /// Largest joint step between checked configurations along an edge, rad.
    pub check_step: f64,
    /// Shortcut attempts on the RRT path.
    pub shortcut_iterations: usize,
}

impl Default for PlanOptions {
    /// [`RrtOptions::default`], 0.01 rad checks (≈ 1 cm at the tool, the order of a margin),
    /// 100 shortcut attempts.
    fn default() -> Self {
        PlanOptions {
            rrt: RrtOptions::default(),
            check_step: 0.01,
            shortcut_iterations: 100,
        }
    }
}

/// Why [`plan`] returned no path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// The start configuration collides (or is invalid): nothing can be planned from it.
    #[error("start in collision: {0}")]
    StartInCollision(Hit),
    /// The goal configuration collides (or is invalid).
    #[error("goal in collision: {0}")]
    GoalInCollision(Hit),
    /// RRT-Connect found no path within its iterations.
    #[error("no collision-free path found in {iterations} iterations")]
    NotFound {
        /// The iterations tried.
        iterations: usize,
    },
}

/// A collision-free joint path for arm `arm` from `from` to `to`, the other arms standing at
/// `others` (indexed like `world.arms`), carrying `held`, ignoring obstacles and held parts
/// labelled in `ignore` (see [`CollisionWorld::check`]). Returns `[from, to]` when the straight
/// joint move is free, else an RRT-Connect path within the arm's joint limits, shortcut; every
/// edge passes [`CollisionWorld::segment`] at `options.check_step`.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    world: &CollisionWorld,
    arm: usize,
    from: &Joints,
    to: &Joints,
    others: &[Joints],
    held: &[Held],
    ignore: &[&str],
    options: &PlanOptions,
) -> Result<Vec<Joints>, PlanError> {
    world
        .check(arm, from, others, held, ignore)
        .map_err(PlanError::StartInCollision)?;
    world
        .check(arm, to, others, held, ignore)
        .map_err(PlanError::GoalInCollision)?;
    let step = options.check_step;
    let edge_free =
        |a: &Joints, b: &Joints| world.segment(arm, a, b, others, held, ignore, step).is_ok();
    if edge_free(from, to) {
        return Ok(vec![*from, *to]);
    }
    let free = |q: &Joints| world.check(arm, q, others, held, ignore).is_ok();
    // The start check passed, so the arm exists.
    let limits = world.arms[arm].ur.limits;
    let not_found = PlanError::NotFound {
        iterations: options.rrt.max_iterations,
    };
    let path = rrt_connect(from, to, &limits, &free, &edge_free, &options.rrt).ok_or(not_found)?;
    Ok(shortcut(
        &path,
        &edge_free,
        options.rrt.seed,
        options.shortcut_iterations,
    ))
}
