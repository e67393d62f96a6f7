//! Execution backends: what carries out a skill and reports what happened.
//!
//! The dispatcher only talks to [`ExecutionBackend`]: it sends one [`Command`] at a time and
//! compares the [`Observation`] that comes back with the effects it predicted from the skill
//! definitions (the SkiROS idea of Fig. 2.5). The trait is shaped for a physics backend — a
//! command carries the poses and grasp the motion needs, an observation may carry the poses it
//! measured, a failure says why — and [`SymbolicBackend`] implements it exactly, so the whole
//! loop runs without physics.

pub mod motion;
pub mod physics;
pub mod rapier;
pub mod reach;
pub mod scene;
mod symbolic;
pub mod workcell;

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::{Isometry3, Point3, Translation3};

use crate::interpret::SkillKind;
pub use symbolic::SymbolicBackend;

/// A part as a backend needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct PartRef {
    /// `component:index`.
    pub name: String,
    /// Final pose in the assembly frame.
    pub final_pose: Isometry3<f64>,
    /// Pose in the kitting scene (the final pose if none is given).
    pub initial_pose: Isometry3<f64>,
    /// Preferred grasp pose relative to the centre of mass (as the thesis stores it).
    pub grasp: Isometry3<f64>,
    /// Centre of mass in the part frame.
    pub center_of_mass: Point3<f64>,
}

impl PartRef {
    /// The preferred grasp pose in the part frame (the one a pose chain composes with the
    /// part's pose).
    pub fn grasp_in_part_frame(&self) -> Isometry3<f64> {
        Translation3::from(self.center_of_mass.coords) * self.grasp
    }
}

/// The starting scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Arm names.
    pub arms: Vec<String>,
    /// Every part.
    pub parts: Vec<PartRef>,
    /// Parts in place from the start (the grounded part).
    pub placed: BTreeSet<String>,
    /// Parts delivered attached to another (pre-satisfied relations): (part, other).
    pub attached: BTreeSet<(String, String)>,
}

/// One skill to execute.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// 1-based skill index.
    pub index: usize,
    /// What to do.
    pub kind: SkillKind,
    /// Acting arm.
    pub arm: String,
    /// The part the arm grasps, releases or moves.
    pub part: Option<String>,
    /// The part it is moved onto, into or within.
    pub onto: Option<String>,
    /// The snapshot whose relations place the part (a part may sit elsewhere in an earlier
    /// snapshot than in the finished assembly, as in the block world); `None`: the last.
    pub snapshot: Option<String>,
    /// A Release that puts the part back on the table, off the assembly ([`Skill::removal`]).
    ///
    /// [`Skill::removal`]: crate::interpret::Skill::removal
    pub removal: bool,
}

/// What the backend reports after a skill.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observation {
    /// What each arm holds afterwards.
    pub holding: BTreeMap<String, Option<String>>,
    /// Parts at their assembled pose.
    pub placed: BTreeSet<String>,
    /// Attached pairs (part, other).
    pub attached: BTreeSet<(String, String)>,
    /// How long the skill took, in seconds.
    pub duration: f64,
    /// Measured poses of parts, where the backend measures them (physics).
    pub poses: BTreeMap<String, Isometry3<f64>>,
    /// Position (m) and angle (rad) error of the moved part against the skill's predicted
    /// pose, where the backend measures it.
    pub pose_error: Option<(f64, f64)>,
    /// A part the acting arm let go of while doing the skill, as its Release would (an
    /// insertion finished by pushing the part home): the plan's Release of it, the arm's next
    /// skill, is done with it.
    pub released: Option<String>,
}

/// Why a backend could not carry out a skill.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// No joint configuration reaches the pose.
    Unreachable(String),
    /// No collision-free path was found.
    PathNotFound(String),
    /// The part moved in the gripper or fell.
    Slip(String),
    /// Something collided.
    Collision(String),
    /// The command makes no sense for the backend's state.
    Invalid(String),
    /// Another arm, holding a part in place, is in the way: with that arm let go of it and gone
    /// home the skill could run (the plan holds the part until it is secured). The dispatcher
    /// may have the part let go of first.
    Blocked {
        /// The arm in the way.
        holder: String,
        /// The part it holds in place.
        part: String,
        /// What collides.
        why: String,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Unreachable(s) => write!(f, "unreachable: {s}"),
            Failure::PathNotFound(s) => write!(f, "no path: {s}"),
            Failure::Slip(s) => write!(f, "slip: {s}"),
            Failure::Collision(s) => write!(f, "collision: {s}"),
            Failure::Invalid(s) => write!(f, "invalid: {s}"),
            Failure::Blocked { holder, part, why } => write!(
                f,
                "blocked: {why}; the {holder} arm holding {part} in place is in the way"
            ),
        }
    }
}

/// Per part of `asm`, the arm (index into the cell's arms) that grasps it first in `seq`:
/// which kitting tray it waits in.
pub fn pickers(
    asm: &crate::model::Assembly,
    seq: &crate::interpret::SkillSequence,
) -> Vec<Option<usize>> {
    let mut out = vec![None; asm.parts.len()];
    for s in seq.skills.iter().filter(|s| s.kind == SkillKind::Grasp) {
        if let (Some(k), Some(arm)) = (
            s.target
                .as_deref()
                .and_then(|t| asm.parts.iter().position(|p| p.name == t)),
            s.arm,
        ) {
            out[k].get_or_insert(arm);
        }
    }
    out
}

/// Something that executes skills.
pub trait ExecutionBackend {
    /// A short name for logs.
    fn name(&self) -> &str;
    /// Sets up the starting scene.
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure>;
    /// Executes one skill and reports the resulting state.
    fn execute(&mut self, command: &Command) -> Result<Observation, Failure>;
}
