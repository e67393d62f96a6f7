//! `flexasm run --backend …`: which backend executes the skill sequence, its fault injection,
//! and the physics run's report (printed, and written as JSON with a replay file).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use oxigraph::model::NamedNode;

use flexasm::backend::rapier::{ExecutionReport, RapierBackend, RapierOptions};
use flexasm::backend::SymbolicBackend;
use flexasm::dispatch;
use flexasm::error::{Error, Result};
use flexasm::import::LoadedDocument;
use flexasm::interpret::SkillSequence;
use flexasm::query::render_table;
use flexasm::KnowledgeBase;

/// The execution backends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// Every skill's effect applied exactly (no physics).
    Symbolic,
    /// The rapier3d dual-arm cell: arms, grippers and parts in physics.
    Rapier,
}

/// Backend options of `flexasm run`.
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Which backend executes the skills.
    #[arg(long, value_enum, default_value_t = BackendArg::Symbolic)]
    pub backend: BackendArg,
    /// Seed of the physics run's random choices (noise, sampling planner).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fault injection: kitting pose noise, mm (each part moved by up to ± this in x and y).
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    pub part_noise: f64,
    /// Fault injection: grasp pose noise, mm (each grasp off by up to ± this along its X, Y).
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    pub grasp_noise: f64,
    /// Fault injection: the N-th grasp of the run slips out of the gripper while lifting.
    #[arg(long, value_name = "N")]
    pub slip: Option<usize>,
    /// Write no trajectory replay file.
    #[arg(long)]
    pub no_replay: bool,
}

/// What executing one assembly produced.
pub struct Executed {
    /// The physics report, if the rapier backend ran.
    pub report: Option<ExecutionReport>,
    /// Files written (report, replay).
    pub files: Vec<PathBuf>,
}

impl BackendArgs {
    fn options(&self) -> Result<RapierOptions> {
        for (name, v) in [
            ("--part-noise", self.part_noise),
            ("--grasp-noise", self.grasp_noise),
        ] {
            if !(v.is_finite() && (0.0..=50.0).contains(&v)) {
                return Err(Error::Usage(format!(
                    "{name} {v}: give a noise between 0 and 50 mm"
                )));
            }
        }
        if self.slip == Some(0) {
            return Err(Error::Usage(
                "--slip 0: grasps are counted from 1 (--slip 1 is the first grasp)".into(),
            ));
        }
        Ok(RapierOptions {
            seed: self.seed,
            part_noise: self.part_noise * 1e-3,
            grasp_noise: self.grasp_noise * 1e-3,
            forced_slip: self.slip,
            frame_rate: if self.no_replay { 0.0 } else { 30.0 },
            ..RapierOptions::default()
        })
    }

    /// Checks the options before any work is done.
    pub fn validate(&self) -> Result<()> {
        self.options().map(|_| ())
    }
}

/// Dispatches `seq` on the chosen backend; for rapier writes `<out>/<name>.execution.json` and
/// `<out>/<name>.replay.json`. A run that stops is an error naming the skill and the reason.
pub fn execute(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    seq: &SkillSequence,
    loaded: Option<&LoadedDocument>,
    args: &BackendArgs,
    out: &Path,
    input: &Path,
) -> Result<Executed> {
    if args.backend == BackendArg::Symbolic {
        let report = dispatch::dispatch(kb, graph, seq, &mut SymbolicBackend::new())?;
        if let Some(stop) = report.stop {
            return Err(Error::Usage(format!("{}: {stop}", input.display())));
        }
        return Ok(Executed {
            report: None,
            files: Vec::new(),
        });
    }
    let Some(loaded) = loaded else {
        return Err(Error::Usage(format!(
            "{}: the rapier backend needs the geometry, which an exported graph does not hold; \
             give the assembly document, sidecar or o2ac folder",
            input.display()
        )));
    };
    let mut backend =
        RapierBackend::for_sequence(&loaded.assembly, &loaded.analysis, seq, args.options()?);
    let seq = backend.sequence().clone();
    let start = Instant::now();
    let run = dispatch::dispatch(kb, graph, &seq, &mut backend)?;
    let report = backend.report(&run, start.elapsed().as_secs_f64());
    let name = &loaded.assembly.name;
    let file = out.join(format!("{name}.execution.json"));
    std::fs::write(&file, report.to_json()).map_err(|e| Error::io(&file, e))?;
    let mut files = vec![file];
    if !args.no_replay {
        let file = out.join(format!("{name}.replay.json"));
        let mut w =
            std::io::BufWriter::new(std::fs::File::create(&file).map_err(|e| Error::io(&file, e))?);
        backend
            .replay()
            .write(&mut w)
            .map_err(|e| Error::io(&file, e))?;
        files.push(file);
    }
    Ok(Executed {
        report: Some(report),
        files,
    })
}

/// The report as text: a skill table, the parts not within tolerance, findings and totals.
pub fn render(r: &ExecutionReport) -> String {
    let mm = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.2}"));
    let header: Vec<String> = [
        "#", "skill", "arm", "part", "onto", "start s", "end s", "err mm", "err °", "outcome",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows: Vec<Vec<String>> = r
        .skills
        .iter()
        .map(|s| {
            vec![
                s.index.to_string(),
                s.kind.clone(),
                s.arm.clone(),
                s.part.clone().unwrap_or_default(),
                s.onto.clone().unwrap_or_default(),
                format!("{:.2}", s.start),
                format!("{:.2}", s.end),
                mm(s.position_error_mm),
                mm(s.angle_error_deg),
                s.outcome.clone(),
            ]
        })
        .collect();
    let mut out = format!(
        "{} on the {} backend (seed {})\n",
        r.assembly, r.backend, r.seed
    );
    out.push_str(&render_table(&header, &rows));
    let off: Vec<String> = r
        .parts
        .iter()
        .filter(|p| !p.within_tolerance)
        .map(|p| {
            format!(
                "  {}: {} mm, {}°{}",
                p.name,
                mm(p.position_error_mm),
                mm(p.angle_error_deg),
                if p.secured { "" } else { " (unsecured)" }
            )
        })
        .collect();
    if !off.is_empty() {
        out.push_str("parts not at their final pose (relative to the grounded part):\n");
        out.push_str(&off.join("\n"));
        out.push('\n');
    }
    for s in &r.not_done {
        out.push_str(&format!("{s}\n"));
    }
    for s in &r.left_out {
        out.push_str(&format!("left out: {s}\n"));
    }
    for s in &r.skipped {
        out.push_str(&format!("skipped: {s}\n"));
    }
    for f in &r.findings {
        out.push_str(&format!("finding: {f}\n"));
    }
    for c in &r.collisions {
        out.push_str(&format!("collision in physics: {c}\n"));
    }
    if let Some(stop) = &r.stop {
        out.push_str(&format!("stopped: {stop}\n"));
    }
    out.push_str(&format!(
        "{}: {} of {} parts within tolerance, {} retries, {:.1} s simulated in {:.1} s \
         (real-time factor {:.1}), {}\n",
        r.assembly,
        r.parts_within_tolerance,
        r.parts.len(),
        r.retries,
        r.sim_seconds,
        r.wall_seconds,
        r.real_time_factor,
        if r.complete && r.assembled {
            "assembled"
        } else if r.complete {
            "every skill ran, not every part is in place"
        } else {
            "incomplete"
        }
    ));
    out
}
