//! What a physics run reports: per skill what the cell measured, per part where it ended up,
//! and the trajectories of every body for a replay viewer.

use std::io::Write;

use nalgebra::Isometry3;
use serde::Serialize;

/// One executed skill, as measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillOutcome {
    /// Skill index (1-based, the dispatcher's).
    pub index: usize,
    /// Skill kind (`Grasp`, `Insert`, …).
    pub kind: String,
    /// Acting arm.
    pub arm: String,
    /// The part moved.
    pub part: Option<String>,
    /// The part it is moved onto.
    pub onto: Option<String>,
    /// Simulated start, seconds.
    pub start: f64,
    /// Simulated end, seconds.
    pub end: f64,
    /// `ok` or the failure.
    pub outcome: String,
    /// Position error of the moved part against the skill's predicted pose, mm.
    pub position_error_mm: Option<f64>,
    /// Angle error of the moved part against the skill's predicted pose, degrees.
    pub angle_error_deg: Option<f64>,
    /// Whether each gripper pad touched the part as the grasp closed (the attach condition;
    /// the grip is eased once the part is held).
    pub pad_contacts: Option<[bool; 2]>,
    /// Distance between the measured and the commanded flange pose at the end, mm (how well
    /// the joint motors track).
    pub tracking_error_mm: f64,
}

/// Where one part ended up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartOutcome {
    /// `component:index`.
    pub name: String,
    /// Position error relative to the grounded part against the CAD final pose, mm.
    pub position_error_mm: Option<f64>,
    /// Angle error relative to the grounded part, degrees.
    pub angle_error_deg: Option<f64>,
    /// Whether a joint secures it (grounded, screwed, press fit, delivered).
    pub secured: bool,
    /// Within the run's tolerance (1 mm, 1° by default).
    pub within_tolerance: bool,
}

/// Body poses over simulated time, for a viewer to replay (`flexasm-replay/1`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Replay {
    /// The format name and version.
    pub format: &'static str,
    /// Body names, in the order of each frame's poses (parts, then per arm links and pads).
    pub bodies: Vec<String>,
    /// Frames: simulated time and one `[x, y, z, qx, qy, qz, qw]` per body (metres, world).
    pub frames: Vec<Frame>,
    /// Frames per simulated second (0: none recorded).
    pub frame_rate: f64,
}

/// One replay frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frame {
    /// Simulated seconds.
    pub t: f64,
    /// Per body, position and quaternion.
    pub poses: Vec<[f32; 7]>,
}

impl Replay {
    /// An empty replay of `bodies` at `frame_rate` frames per simulated second.
    pub fn new(bodies: Vec<String>, frame_rate: f64) -> Replay {
        Replay {
            format: "flexasm-replay/1",
            bodies,
            frames: Vec::new(),
            frame_rate,
        }
    }

    /// Whether a frame is due at simulated time `t`.
    pub fn due(&self, t: f64) -> bool {
        if self.frame_rate <= 0.0 {
            return false;
        }
        self.frames
            .last()
            .is_none_or(|f| t - f.t >= 1.0 / self.frame_rate - 1e-9)
    }

    /// Records a frame.
    pub fn push(&mut self, t: f64, poses: &[Isometry3<f64>]) {
        let poses = poses
            .iter()
            .map(|p| {
                let (v, q) = (p.translation.vector, p.rotation.quaternion());
                [v.x, v.y, v.z, q.i, q.j, q.k, q.w].map(|x| x as f32)
            })
            .collect();
        self.frames.push(Frame { t, poses });
    }

    /// Writes the replay as JSON.
    pub fn write(&self, out: &mut dyn Write) -> std::io::Result<()> {
        serde_json::to_writer(&mut *out, self)?;
        out.write_all(b"\n")
    }
}

/// The fault injection a run used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Faults {
    /// Kitting pose noise (± x and y), mm.
    pub part_noise_mm: f64,
    /// Grasp pose noise (± along the grasp's X and Y), mm.
    pub grasp_noise_mm: f64,
    /// The grasp (1-based) whose part slips out while lifting.
    pub forced_slip: Option<usize>,
}

/// A whole physics run (`flexasm-execution/1`): what `flexasm run --backend rapier` prints and
/// writes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExecutionReport {
    /// The format name and version.
    pub format: &'static str,
    /// The assembly's name.
    pub assembly: String,
    /// The backend (`rapier`).
    pub backend: String,
    /// The seed of the run's random choices.
    pub seed: u64,
    /// Faults injected.
    pub faults: Faults,
    /// Every skill ran (slips recovered from count as run; a skill not done does not).
    pub complete: bool,
    /// Why dispatching stopped, if it did.
    pub stop: Option<String>,
    /// Every part at its CAD final pose relative to the grounded part within tolerance, and
    /// no arm collision seen in the physics ([`ExecutionReport::collisions`]).
    pub assembled: bool,
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Wall-clock seconds of the execution (setting up the scene included).
    pub wall_seconds: f64,
    /// Wall-clock seconds of building the cell (convex decompositions, the kitting scene).
    pub setup_seconds: f64,
    /// Simulated seconds per wall-clock second, set-up included.
    pub real_time_factor: f64,
    /// Simulated seconds per wall-clock second of the skills alone (set-up excluded).
    pub stepping_real_time_factor: f64,
    /// Slips recovered from by re-planning.
    pub retries: usize,
    /// Skills the dispatcher skipped, with the reason (e.g. a multi-contact belt).
    pub skipped: Vec<String>,
    /// Skills not done because their part could not be taken (the run went on without it).
    pub not_done: Vec<String>,
    /// The parts left out, where and why (`PART at skill N: why`).
    pub left_out: Vec<String>,
    /// Per skill executed (failed attempts included).
    pub skills: Vec<SkillOutcome>,
    /// Per part.
    pub parts: Vec<PartOutcome>,
    /// Parts within tolerance.
    pub parts_within_tolerance: usize,
    /// What the run saw that is not a failure (filtered contacts, parts that moved when let go).
    pub findings: Vec<String>,
    /// Arm collisions seen in the physics: an arm's links or palm overlapping the table, the
    /// pedestal, the other arm or itself (the collision monitor; empty: none).
    pub collisions: Vec<String>,
}

impl ExecutionReport {
    /// The report as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

impl super::RapierBackend<'_> {
    /// Per part, its final pose error relative to the grounded part, and whether it is secured.
    pub fn part_outcomes(&self) -> Vec<PartOutcome> {
        let Some(w) = &self.world else {
            return Vec::new();
        };
        let ground = self.asm.parts.iter().position(|p| p.grounded);
        self.asm
            .parts
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let error = ground.and_then(|g| {
                    let (pg, pk) = (w.pose(g)?, w.pose(k)?);
                    let seen = pg.inverse() * pk;
                    let want = self.asm.parts[g].pose.inverse() * p.pose;
                    Some(crate::kinematics::pose_error(&seen, &want))
                });
                PartOutcome {
                    name: p.name.clone(),
                    position_error_mm: error.map(|e| e.0 * 1e3),
                    angle_error_deg: error.map(|e| e.1.to_degrees()),
                    secured: p.grounded || self.links.contains_key(&k),
                    within_tolerance: error.is_some_and(|e| {
                        e.0 <= self.options.tolerance.0 && e.1 <= self.options.tolerance.1
                    }),
                }
            })
            .collect()
    }

    /// The run's report after `dispatch` returned `run`, which took `wall` seconds.
    pub fn report(&self, run: &crate::dispatch::Report, wall: f64) -> ExecutionReport {
        let parts = self.part_outcomes();
        let listed = |prefix: &str| -> Vec<String> {
            (run.records.iter())
                .filter(|r| r.outcome.starts_with(prefix))
                .map(|r| format!("skill {} ({}): {}", r.index, r.kind.name(), r.outcome))
                .collect()
        };
        let not_done = listed(crate::dispatch::NOT_DONE);
        let sim = self.sim_time();
        let collisions = (self.monitor.as_ref())
            .map(|m| m.report(crate::backend::physics::DT))
            .unwrap_or_default();
        ExecutionReport {
            format: "flexasm-execution/1",
            assembly: self.asm.name.clone(),
            backend: crate::backend::ExecutionBackend::name(self).to_string(),
            seed: self.options.seed,
            faults: Faults {
                part_noise_mm: self.options.part_noise * 1e3,
                grasp_noise_mm: self.options.grasp_noise * 1e3,
                forced_slip: self.options.forced_slip,
            },
            complete: run.stop.is_none() && run.left_out.is_empty(),
            stop: run.stop.as_ref().map(|s| s.to_string()),
            assembled: parts.iter().all(|p| p.within_tolerance) && collisions.is_empty(),
            sim_seconds: sim,
            wall_seconds: wall,
            setup_seconds: self.setup_seconds,
            real_time_factor: if wall > 0.0 { sim / wall } else { 0.0 },
            stepping_real_time_factor: if wall > self.setup_seconds {
                sim / (wall - self.setup_seconds)
            } else {
                0.0
            },
            // Every slip record was retried, except one the run stopped on.
            retries: run
                .records
                .iter()
                .filter(|r| r.outcome.starts_with("slip"))
                .count()
                .saturating_sub(usize::from(
                    run.stop
                        .as_ref()
                        .is_some_and(|s| s.reason.contains("failed: slip")),
                )),
            skipped: listed("skipped"),
            not_done,
            left_out: (run.left_out.iter())
                .map(|l| format!("{} at skill {}: {}", l.part, l.at, l.why))
                .collect(),
            skills: self.outcomes.clone(),
            parts_within_tolerance: parts.iter().filter(|p| p.within_tolerance).count(),
            parts,
            findings: (self.findings.iter().cloned())
                .chain(
                    (self.monitor.as_ref())
                        .map_or_else(Vec::new, |m| m.limit_findings(crate::backend::physics::DT)),
                )
                .collect(),
            collisions,
        }
    }
}
