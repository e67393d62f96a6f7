//! `flexasm run`: the batch job. Each input is imported, planned, interpreted for the cell,
//! checked, dispatched (on the symbolic backend, or in physics with `--backend rapier`), validated and exported on its own; a failing
//! input is reported and the others still complete.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use flexasm::error::{Error, Result};
use flexasm::export::{self, ExportFormat};
use flexasm::import;
use flexasm::query::render_table;
use flexasm::store::AssemblySummary;
use flexasm::KnowledgeBase;

/// Arguments of `flexasm run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Input files or directories (searched recursively for .json, .yaml, .yml, .owl, .ttl).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Inputs processed in parallel.
    #[arg(short, long, default_value_t = 1)]
    jobs: usize,
    /// Directory for the exported ontologies (with catalog-v001.xml for Protégé).
    #[arg(short, long, default_value = "flexasm-out")]
    out: PathBuf,
    /// Export the schema's axioms into each file instead of importing it.
    #[arg(long)]
    standalone: bool,
    /// Arms of the cell the plan is interpreted for.
    #[arg(long, default_value_t = 2)]
    arms: usize,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// The execution backend and its options.
    #[command(flatten)]
    backend: super::execute::BackendArgs,
}

/// What happened to one input.
struct Outcome {
    input: PathBuf,
    result: Result<Done>,
    seconds: f64,
}

/// Expands directories into the supported files below them, sorted.
fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            if import::o2ac::is_assembly_dir(&p) {
                out.push(p);
            } else if p.is_dir() {
                walk(&p, out)?;
            } else if import::input_kind(&p).is_ok() {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    for i in inputs {
        if i.is_dir() && !import::o2ac::is_assembly_dir(i) {
            walk(i, &mut out)?;
        } else {
            out.push(i.clone());
        }
    }
    Ok(out)
}

/// What the job produced for one input.
struct Done {
    summary: AssemblySummary,
    actions: usize,
    skills: usize,
    file: PathBuf,
    /// The physics report as text, if the rapier backend ran.
    execution: Option<String>,
    /// `ok`, or for a physics run that did not assemble everything `incomplete` (a skill
    /// failed) or `not assembled` (every skill ran, some part is off its final pose).
    status: &'static str,
}

/// import → plan → interpret (with the experts' checks) → dispatch on the symbolic backend →
/// validate → export.
fn process(kb: &KnowledgeBase, input: &Path, args: &RunArgs) -> Result<Done> {
    // Documents are planned by the feasibility check; graphs are planned here.
    let (graph, actions, loaded) = if import::input_kind(input)? == import::InputKind::Document {
        let (report, graph, loaded) = super::check::feasibility(kb, input, None, false)?;
        if !report.feasible() {
            return Err(Error::Usage(format!(
                "{}: the plan is not feasible:\n{}",
                input.display(),
                super::check::render(&report)
            )));
        }
        (graph, report.actions.len(), Some(loaded))
    } else {
        let imported = import::import_path(kb, input, false)?;
        let graph = kb.resolve_assembly(&imported.graph)?;
        let plan = flexasm::plan::plan_assembly(kb, &graph)?;
        (graph, plan.actions.len(), None)
    };
    let (seq, violations) = super::interpret_checked(kb, &graph, args.arms)?;
    if let Some(v) = violations.first() {
        return Err(Error::Usage(format!(
            "{}: the skill sequence fails a check: {v}",
            input.display()
        )));
    }
    let executed = super::execute::execute(
        kb,
        &graph,
        &seq,
        loaded.as_ref(),
        &args.backend,
        &args.out,
        input,
    )?;
    let summary = kb.summary(&graph)?;
    super::check_stored(kb, &summary)?;
    let bytes = export::export(kb, &graph, ExportFormat::RdfXml, args.standalone)?;
    let file = args.out.join(format!("{}.owl", summary.name));
    std::fs::write(&file, bytes).map_err(|e| Error::io(&file, e))?;
    Ok(Done {
        summary,
        actions,
        skills: seq.skills.len(),
        file,
        status: match &executed.report {
            Some(r) if !r.complete => "incomplete",
            Some(r) if !r.assembled => "not assembled",
            _ => "ok",
        },
        execution: executed.report.as_ref().map(|r| {
            let mut text = super::execute::render(r);
            for f in &executed.files {
                text.push_str(&format!("wrote {}\n", f.display()));
            }
            text
        }),
    })
}

/// Runs the batch; returns 1 if any input failed.
pub fn run(kb: &KnowledgeBase, args: RunArgs) -> Result<i32> {
    args.backend.validate()?;
    let inputs = expand(&args.inputs)?;
    if inputs.is_empty() {
        return Err(Error::Usage("no supported input files found".into()));
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    if !args.standalone {
        export::write_catalog(&args.out)?;
    }
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(inputs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .map_err(|e| Error::Usage(e.to_string()))?,
    );
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..args.jobs.max(1).min(inputs.len()) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(input) = inputs.get(i) else { break };
                let start = Instant::now();
                let result = process(kb, input, &args);
                bar.set_message(input.display().to_string());
                bar.inc(1);
                outcomes
                    .lock()
                    .expect("no panics while holding the lock")
                    .push((
                        i,
                        Outcome {
                            input: input.clone(),
                            result,
                            seconds: start.elapsed().as_secs_f64(),
                        },
                    ));
            });
        }
    });
    bar.finish_and_clear();
    let mut outcomes = outcomes.into_inner().expect("threads joined");
    outcomes.sort_by_key(|(i, _)| *i);
    let header: Vec<String> = [
        "input",
        "assembly",
        "parts",
        "relations",
        "snapshots",
        "actions",
        "skills",
        "triples",
        "export",
        "seconds",
        "status",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for (_, o) in &outcomes {
        let secs = format!("{:.3}", o.seconds);
        match &o.result {
            Ok(d) => rows.push(vec![
                o.input.display().to_string(),
                d.summary.name.clone(),
                d.summary.parts.to_string(),
                d.summary.relations.to_string(),
                d.summary.snapshots.to_string(),
                d.actions.to_string(),
                d.skills.to_string(),
                d.summary.triples.to_string(),
                d.file.display().to_string(),
                secs,
                d.status.into(),
            ]),
            Err(e) => {
                rows.push(vec![
                    o.input.display().to_string(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    secs,
                    "FAILED".into(),
                ]);
                failures.push(e.to_string());
            }
        }
    }
    for (_, o) in &outcomes {
        if let Ok(Done {
            execution: Some(text),
            ..
        }) = &o.result
        {
            println!("{text}");
        }
    }
    print!("{}", render_table(&header, &rows));
    for f in &failures {
        eprintln!("error: {f}");
    }
    let short = outcomes
        .iter()
        .filter(|(_, o)| matches!(&o.result, Ok(d) if d.status != "ok"))
        .count();
    println!(
        "{} inputs ok, {} failed{}",
        outcomes.len() - failures.len() - short,
        failures.len(),
        if short > 0 {
            format!(", {short} not fully assembled in physics")
        } else {
            String::new()
        }
    );
    Ok(if failures.is_empty() && short == 0 {
        0
    } else {
        1
    })
}
