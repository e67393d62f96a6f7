//! The rapier3d dual-arm backend: every skill carried out by UR5 multibodies on joint motors
//! with parallel grippers, in a physics cell where parts are dynamic bodies under gravity
//! ([`crate::backend::physics`]), and the outcome measured, not assumed.
//!
//! A command becomes motion through the pose chain of Sec. 7.3 ([`crate::kinematics::poses`]):
//! grasp and insert end-effector poses (Eq. 7.1–7.3), a pre-contact pose outside the grown
//! bounding box (Eq. 7.4–7.8), the nearest inverse-kinematics branch within the half ranges,
//! joint-space moves between pre-contact poses and straight, constant-orientation moves along
//! the approach. Each skill then reports what the cell shows: which arm holds what (a grasp holds
//! only when both pads touch the part), which parts are at their assembled pose relative to the
//! grounded part, pose errors against the predicted effect. Faults can be injected
//! ([`RapierOptions`]): kitting pose noise, grasp pose noise, a forced slip.

mod build;
mod candidates;
mod drive;
mod goals;
mod grasps;
mod monitor;
mod partners;
mod place;
mod push;
mod regrasp;
mod release;
pub mod report;
mod screw;
mod skills;
mod synth;
mod take;
#[cfg(test)]
mod test_support;
mod tool;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rapier3d::prelude::ImpulseJointHandle;

use super::physics::{CellWorld, GripperSpec, ToolSpec};
use super::workcell::Workcell;
use super::{Command, ExecutionBackend, Failure, Observation, Scene};
use crate::analyze::Analysis;
use crate::interpret::SkillSequence;
use crate::kinematics::{HalfRanges, Joints, Selection, Ur};
use crate::model::Assembly;
pub use report::{ExecutionReport, Faults, PartOutcome, Replay, SkillOutcome};

/// Whether `FLEXASM_TRACE` asks for the moves, grasp candidates and fine-placement errors on
/// stderr (read once).
fn tracing() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("FLEXASM_TRACE").is_some())
}

/// How the backend runs, and which faults it injects.
#[derive(Debug, Clone, PartialEq)]
pub struct RapierOptions {
    /// The cell; `None` builds [`Workcell::for_assembly_turned`] with the assembly turned to
    /// present its insertions to the arms ([`Workcell::presenting_yaw`]).
    pub workcell: Option<Workcell>,
    /// The grippers.
    pub gripper: GripperSpec,
    /// The screw tool each arm can take from its holder ([`crate::backend::physics::ToolSpec`]).
    pub tool: ToolSpec,
    /// Seed of every random choice (noise, the slip, the sampling planner).
    pub seed: u64,
    /// Kitting pose noise: each part's x and y offset uniformly within ± this, metres.
    pub part_noise: f64,
    /// Grasp noise: each grasp's position offset along the grasp's X and Y within ± this, m.
    pub grasp_noise: f64,
    /// The grasp (1-based count over the run) whose part slips out of the gripper while lifting.
    pub forced_slip: Option<usize>,
    /// Thread pitch for Screw and Unscrew, metres (one turn advances one pitch).
    pub pitch: f64,
    /// Replay frames per simulated second (0: no replay).
    pub frame_rate: f64,
    /// A part counts as at its pose within this distance (m) and angle (rad).
    pub tolerance: (f64, f64),
}

impl Default for RapierOptions {
    fn default() -> Self {
        RapierOptions {
            workcell: None,
            gripper: GripperSpec::default(),
            tool: ToolSpec::default(),
            seed: 1,
            part_noise: 0.0,
            grasp_noise: 0.0,
            forced_slip: None,
            pitch: 0.001,
            frame_rate: 30.0,
            tolerance: (1e-3, 1f64.to_radians()),
        }
    }
}

/// One arm's controller state.
struct Arm {
    name: String,
    base: Isometry3<f64>,
    /// The commanded configuration.
    q: Joints,
    /// Where it waits between skills.
    home: Joints,
    selection: Selection,
}

/// The rapier3d backend over one assembly's model and analysis.
pub struct RapierBackend<'a> {
    asm: &'a Assembly,
    analysis: &'a Analysis,
    options: RapierOptions,
    cell: Workcell,
    world: Option<CellWorld>,
    names: HashMap<String, usize>,
    arms: Vec<Arm>,
    /// Child → (parent, the joint that secures or seats it).
    links: HashMap<usize, (usize, ImpulseJointHandle)>,
    /// Inserted (child, parent) pairs, and delivered ones.
    inserted: BTreeSet<(usize, usize)>,
    /// Parts whose screw was loosened.
    loosened: BTreeSet<usize>,
    /// Grasps so far (for the forced slip).
    grasps: usize,
    /// Which pads touched the part as the last grasp closed (before the grip was eased).
    closed_on: Option<[bool; 2]>,
    rng: rand::rngs::StdRng,
    /// Per executed skill.
    pub outcomes: Vec<SkillOutcome>,
    /// Things seen that are not failures (a released part that moved, pairs filtered).
    pub findings: Vec<String>,
    replay: Replay,
    /// Which arm picks each part first (kitting trays), set before `reset`.
    pickers: Vec<Option<usize>>,
    /// The part the last Release let go of, and its pose at that moment.
    released_at: Option<(usize, Isometry3<f64>)>,
    /// Wall-clock seconds the last `reset` took (building the cell: convex decompositions).
    setup_seconds: f64,
    /// The snapshot of the command being run (index into `asm.snapshots`).
    snapshot: usize,
    /// Per snapshot, every part's CAD-frame pose ([`crate::analyze::snapshot_poses`]).
    snapshot_poses: Vec<Vec<Isometry3<f64>>>,
    /// The snapshot each inserted part was put in place for (else the last).
    placed_in: HashMap<usize, usize>,
    /// Every part's kitting pose: where a part taken off again is put back.
    kitting: Vec<Isometry3<f64>>,
    /// Per part: first insertion's snapshot, parts in place then ([`grasps::first_insertions`]).
    ahead: Vec<Option<(usize, Vec<usize>)>>,
    /// Before the cell is built (kitting turns): parts taken as in place besides the grounded.
    in_place: Vec<usize>,
    /// Where the other arm puts a part on a held one ([`partners::Partners`]).
    partner: partners::Partners,
    /// What collision checks assume instead of the cell as it is (look-ahead, blocking).
    hypothesis: partners::Hypothesis,
    /// Look-ahead findings of the last kitting scene: held parts that leave no room.
    crowded: Vec<String>,
    /// Per part, the grasp (about the centre of mass) its kitting turn was chosen for.
    kitted: Vec<Option<Isometry3<f64>>>,
    /// Parts a Release let go of that did not stay on their parent (not mated with it any
    /// more): no seat for what goes through them.
    strayed: BTreeSet<usize>,
    /// The part the last skill let go of to push it home ([`Observation::released`]).
    pushed: Option<usize>,
    /// Parts taken with a grasp that lets go of them short of their place, to push them home.
    push_planned: BTreeSet<usize>,
    /// Screws taken with the screw tool ([`tool`]), chosen with the kitting scene.
    tooled: BTreeSet<usize>,
    /// Per part, grasps (about its centre of mass) that did not hold it as chosen when the pads
    /// closed ([`take`]): not tried again.
    refused: HashMap<usize, Vec<Isometry3<f64>>>,
    /// The insertion begun last and not finished (child, parent): a part put back after its
    /// insertion failed part-way comes out the way it was going in.
    inserting: Option<(usize, usize)>,
    /// Where each part was taken from the table, as the flange pose that took it: a part never
    /// in its place is put back by the hand as it took it.
    picked: HashMap<usize, Isometry3<f64>>,
    /// The skills to run, arms chosen by reach ([`RapierBackend::for_sequence`]).
    sequence: SkillSequence,
    /// Where `sequence` differs from the interpretation.
    reassigned: Vec<super::reach::Reassignment>,
    /// Arm collisions checked in the physics (built with the cell).
    monitor: Option<monitor::Monitor>,
    /// The skill running (1-based; 0 before the first), for the monitor's report.
    skill: usize,
}

impl<'a> RapierBackend<'a> {
    /// A backend for `asm` (with its `analysis`) in `cell`, running `sequence`; `pickers[k]` is
    /// the arm that grasps part `k` first ([`super::pickers`]), which decides its kitting tray.
    fn new(
        asm: &'a Assembly,
        analysis: &'a Analysis,
        (cell, sequence): (Workcell, SkillSequence),
        pickers: Vec<Option<usize>>,
        options: RapierOptions,
    ) -> Self {
        RapierBackend {
            asm,
            analysis,
            rng: rand::rngs::StdRng::seed_from_u64(options.seed),
            options,
            cell,
            world: None,
            names: asm
                .parts
                .iter()
                .enumerate()
                .map(|(k, p)| (p.name.clone(), k))
                .collect(),
            arms: Vec::new(),
            links: HashMap::new(),
            inserted: BTreeSet::new(),
            loosened: BTreeSet::new(),
            grasps: 0,
            closed_on: None,
            outcomes: Vec::new(),
            findings: Vec::new(),
            replay: Replay::default(),
            pickers,
            released_at: None,
            setup_seconds: 0.0,
            snapshot: asm.snapshots.len().saturating_sub(1),
            snapshot_poses: crate::analyze::snapshot_poses(asm),
            placed_in: HashMap::new(),
            kitting: Vec::new(),
            ahead: Vec::new(),
            in_place: Vec::new(),
            partner: partners::Partners::default(),
            hypothesis: partners::Hypothesis::default(),
            crowded: Vec::new(),
            kitted: Vec::new(),
            strayed: BTreeSet::new(),
            pushed: None,
            push_planned: BTreeSet::new(),
            tooled: BTreeSet::new(),
            refused: HashMap::new(),
            inserting: None,
            picked: HashMap::new(),
            sequence,
            reassigned: Vec::new(),
            monitor: None,
            skill: 0,
        }
    }

    /// A backend for running `seq`. The cell is turned to present the insertions to the arms
    /// the interpretation chose ([`Workcell::presenting_yaw`]); then a stretch the planned arm
    /// cannot put in place goes to an idle arm that can, or is handed over in place
    /// ([`super::reach::by_reach`]: run [`RapierBackend::sequence`], not `seq`); each part
    /// waits in the tray of the arm that grasps it first ([`super::pickers`]).
    pub fn for_sequence(
        asm: &'a Assembly,
        analysis: &'a Analysis,
        seq: &SkillSequence,
        options: RapierOptions,
    ) -> Self {
        let planned = super::pickers(asm, seq);
        let presented = || goals::presented_cell(asm, analysis, &planned);
        let cell = options.workcell.clone().unwrap_or_else(presented);
        let mut backend = Self::new(asm, analysis, (cell, seq.clone()), planned, options);
        backend.ahead = grasps::first_insertions(asm, seq);
        if backend.set_up_arms(&seq.cell.arms).is_ok() {
            let names = backend.names.clone();
            let (sequence, reassigned) = super::reach::by_reach(seq, |arm, part| {
                names.get(part).map(|&k| backend.reach(arm, k))
            });
            backend.sequence = sequence;
            backend.reassigned = reassigned;
        }
        backend.pickers = super::pickers(asm, &backend.sequence);
        backend.ahead = grasps::first_insertions(asm, &backend.sequence);
        backend.partner = partners::partners(asm, &backend.sequence);
        backend
    }

    /// The skills this backend runs: the interpretation's, with the arms chosen by reach.
    pub fn sequence(&self) -> &SkillSequence {
        &self.sequence
    }

    /// The cell in use.
    pub fn workcell(&self) -> &Workcell {
        &self.cell
    }

    /// Wall-clock seconds the last scene set-up took.
    pub fn setup_seconds(&self) -> f64 {
        self.setup_seconds
    }

    /// Simulated seconds so far.
    pub fn sim_time(&self) -> f64 {
        self.world.as_ref().map_or(0.0, CellWorld::time)
    }

    /// The recorded trajectories.
    pub fn replay(&self) -> &Replay {
        &self.replay
    }

    /// Sets up the controllers of `arms` (bases, half ranges, home postures) and returns the
    /// kitting scene: every part's world pose before the first skill, in the tray of the arm
    /// that picks it, turned for the grasp that arm will use. `flexasm export --scene` writes
    /// the same scene.
    pub fn kitting_scene(&mut self, arms: &[String]) -> Result<Vec<Isometry3<f64>>, Failure> {
        let asm = self.asm;
        self.set_up_arms(arms)?;
        let turns = self.kitting_turns();
        let poses = self.cell.kitting_poses_turned(asm, &self.pickers, &turns);
        let off = self.cell.off_table(asm, &poses);
        if !off.is_empty() {
            return Err(Failure::Invalid(format!(
                "the kitting trays run off the table for {}",
                off.join(", ")
            )));
        }
        Ok(poses)
    }

    /// The controllers of `arms`: bases, half ranges, home postures.
    fn set_up_arms(&mut self, arms: &[String]) -> Result<(), Failure> {
        let build = self.cell.assembly_location.translation.vector;
        self.arms.clear();
        for (i, name) in arms.iter().enumerate() {
            let Some((_, base)) = self
                .cell
                .arm_bases
                .iter()
                .find(|(n, _)| n == name)
                .or_else(|| self.cell.arm_bases.get(i))
            else {
                return Err(Failure::Invalid(format!(
                    "the cell has {} arm bases, the plan needs arm `{name}`",
                    self.cell.arm_bases.len()
                )));
            };
            // Half ranges: the shoulder faces the middle of the build point and the arm's tray.
            let tray = self.cell.trays.get(i).map_or(build, |(x, y)| {
                Vector3::new((x[0] + x[1]) / 2.0, (y[0] + y[1]) / 2.0, 0.0)
            });
            let toward = ((build - base.translation.vector).normalize()
                + (tray - base.translation.vector).normalize())
            .normalize();
            let local = base.rotation.inverse() * toward;
            let sel = Selection {
                weights: [1.5, 1.5, 1.0, 0.6, 0.6, 0.3],
                half_ranges: Some(HalfRanges::facing(local.y.atan2(local.x))),
            };
            let to_build = (build - base.translation.vector).normalize();
            let home = Self::home(&Ur::UR5, base, &to_build, &sel);
            self.arms.push(Arm {
                name: name.clone(),
                base: *base,
                q: home,
                home,
                selection: sel,
            });
        }
        Ok(())
    }

    fn part(&self, name: Option<&str>) -> Result<usize, Failure> {
        let name = name.ok_or_else(|| Failure::Invalid("the skill names no part".into()))?;
        self.names
            .get(name)
            .copied()
            .ok_or_else(|| Failure::Invalid(format!("no part `{name}` in the cell")))
    }

    fn arm(&self, name: &str) -> Result<usize, Failure> {
        self.arms
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| Failure::Invalid(format!("no arm `{name}` in the cell")))
    }

    fn world(&mut self) -> Result<&mut CellWorld, Failure> {
        self.world
            .as_mut()
            .ok_or_else(|| Failure::Invalid("the scene is not set up (reset first)".into()))
    }

    /// The snapshot part `k` was put in place for: the last unless an insertion said otherwise.
    fn snapshot_of(&self, k: usize) -> usize {
        self.placed_in
            .get(&k)
            .copied()
            .unwrap_or(self.asm.snapshots.len().saturating_sub(1))
    }

    /// Whether part `k` is at its assembled pose (in the snapshot it was placed for) relative to
    /// the grounded part.
    pub(super) fn at_final(&self, k: usize) -> bool {
        let (Some(w), Some(g)) = (&self.world, self.asm.parts.iter().position(|p| p.grounded))
        else {
            return false;
        };
        let (Some(pg), Some(pk)) = (w.pose(g), w.pose(k)) else {
            return false;
        };
        let want = match self.snapshot_poses.get(self.snapshot_of(k)) {
            Some(poses) => poses[g].inverse() * poses[k],
            None => self.asm.parts[g].pose.inverse() * self.asm.parts[k].pose,
        };
        let (dp, da) = crate::kinematics::pose_error(&(pg.inverse() * pk), &want);
        dp <= self.options.tolerance.0 && da <= self.options.tolerance.1
    }

    /// Whether part `k` is in place: at its assembled pose, linked, or inserted (a Grasp then
    /// holds it where it is and may take it from any side).
    pub(super) fn in_place(&self, k: usize) -> bool {
        self.at_final(k)
            || self.links.contains_key(&k)
            || self.inserted.iter().any(|(c, _)| *c == k)
    }

    /// Whether `child` sits at its assembled pose relative to `parent`.
    pub(super) fn mated(&self, child: usize, parent: usize) -> bool {
        let Some(w) = &self.world else { return false };
        let (Some(pp), Some(pc)) = (w.pose(parent), w.pose(child)) else {
            return false;
        };
        let want = crate::analyze::relative_in(self.asm, self.snapshot_of(child), child, parent);
        let (dp, da) = crate::kinematics::pose_error(&(pp.inverse() * pc), &want);
        // Twice the placement tolerance: a free part on its parent may settle a little.
        dp <= 2.0 * self.options.tolerance.0 && da <= 2.0 * self.options.tolerance.1
    }

    fn observe(&self, duration: f64) -> Observation {
        let Some(w) = &self.world else {
            return Observation::default();
        };
        let name = |k: usize| self.asm.parts[k].name.clone();
        let holding = self
            .arms
            .iter()
            .enumerate()
            .map(|(i, a)| (a.name.clone(), w.held(i).map(name)))
            .collect();
        let placed = (0..self.asm.parts.len())
            .filter(|&k| self.at_final(k))
            .map(name)
            .collect();
        let attached = self
            .inserted
            .iter()
            .filter(|(c, p)| self.mated(*c, *p))
            .map(|(c, p)| (name(*c), name(*p)))
            .collect();
        let poses: BTreeMap<String, Isometry3<f64>> = (0..self.asm.parts.len())
            .filter_map(|k| Some((name(k), w.pose(k)?)))
            .collect();
        Observation {
            holding,
            placed,
            attached,
            duration,
            poses,
            pose_error: None,
            released: None,
        }
    }

    /// The arms' home configurations: the tool pointing down above the arm's side of the build
    /// point, elbow up.
    fn home(ur: &Ur, base: &Isometry3<f64>, toward: &Vector3<f64>, sel: &Selection) -> Joints {
        let down =
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let at = base.translation.vector + 0.25 * toward + Vector3::new(0.0, -0.2, 0.4);
        let flange = base.inverse() * Isometry3::from_parts(Translation3::from(at), down);
        let guess = [0.0, -1.6, 1.6, -1.57, -1.57, 0.0];
        ur.nearest(&flange, &guess, sel).unwrap_or(guess)
    }
}

impl ExecutionBackend for RapierBackend<'_> {
    fn name(&self) -> &str {
        "rapier"
    }

    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        let started = std::time::Instant::now();
        let result = self.build(scene);
        self.setup_seconds = started.elapsed().as_secs_f64();
        result
    }

    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        self.skill = c.index;
        self.snapshot = c
            .snapshot
            .as_deref()
            .and_then(|n| self.asm.snapshots.iter().position(|s| s.name == n))
            .unwrap_or(self.asm.snapshots.len().saturating_sub(1));
        let start = self.sim_time();
        let result = self.run_skill(c);
        let end = self.sim_time();
        let outcome = self.outcome(c, start, end, &result);
        let pose_error = outcome
            .position_error_mm
            .zip(outcome.angle_error_deg)
            .map(|(p, a)| (p * 1e-3, a.to_radians()));
        self.outcomes.push(outcome);
        let released = self.pushed.take().map(|k| self.asm.parts[k].name.clone());
        result?;
        Ok(Observation {
            pose_error,
            released,
            ..self.observe(end - start)
        })
    }
}
