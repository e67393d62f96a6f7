//! `flexasm check`: import an assembly with its geometry, plan it, and sweep every insertion
//! of the plan (the feasibility report); exit status 1 if any action is blocked.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use flexasm::check::{self, Report};
use flexasm::error::{Error, Result};
use flexasm::import;
use flexasm::query::render_table;
use flexasm::KnowledgeBase;
use oxigraph::model::NamedNode;

use super::TableArg;

/// Arguments of `flexasm check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    /// An assembly document, o2ac sidecar or o2ac assembly folder (geometry is read from it).
    input: PathBuf,
    /// Clearance in millimetres: touching surfaces and interference shallower than this are
    /// allowed (default: the assembly's contact tolerance).
    #[arg(long)]
    clearance: Option<f64>,
    /// Output format.
    #[arg(short, long, value_enum, default_value_t = TableArg::Table)]
    format: TableArg,
}

/// Imports (replacing or not), plans and checks `input`; the plan is written to the store.
/// Returns the report and the assembly's graph.
pub fn feasibility(
    kb: &KnowledgeBase,
    input: &Path,
    clearance: Option<f64>,
    replace: bool,
) -> Result<(Report, NamedNode)> {
    let loaded = import::load_document(input)?;
    let summary = kb.insert_assembly(&loaded.assembly, &loaded.analysis, replace)?;
    let graph = kb.resolve_assembly(&summary.graph)?;
    let plan = flexasm::plan::plan_assembly(kb, &graph)?;
    let clearance = clearance.unwrap_or(loaded.assembly.contact_tolerance);
    let report = check::check_plan(&loaded.assembly, &plan.actions, clearance);
    Ok((report, graph))
}

/// The report as text: the table and a verdict line.
pub fn render(report: &Report) -> String {
    let (header, rows) = report.table();
    let blocked = report.blocked().count();
    let mut s = render_table(&header, &rows);
    s.push_str(&format!(
        "{}: {} actions, {} blocked (clearance {:.2} mm)\n",
        report.assembly,
        report.actions.len(),
        blocked,
        report.clearance * 1e3
    ));
    s
}

/// Runs `flexasm check`.
pub fn run(kb: &KnowledgeBase, args: CheckArgs) -> Result<i32> {
    if let Some(c) = args.clearance {
        if !(c.is_finite() && c >= 0.0) {
            return Err(Error::Usage(format!(
                "--clearance {c}: give a distance in millimetres, ≥ 0"
            )));
        }
    }
    let (report, _) = feasibility(kb, &args.input, args.clearance.map(|c| c / 1000.0), true)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let text = match args.format {
        TableArg::Table => render(&report),
        TableArg::Json => {
            serde_json::to_string_pretty(&report).map_err(|e| Error::Usage(e.to_string()))? + "\n"
        }
        TableArg::Csv => {
            let (header, rows) = report.table();
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record(&header)
                .map_err(|e| Error::Usage(e.to_string()))?;
            for r in rows {
                w.write_record(&r)
                    .map_err(|e| Error::Usage(e.to_string()))?;
            }
            String::from_utf8_lossy(&w.into_inner().map_err(|e| Error::Usage(e.to_string()))?)
                .into_owned()
        }
    };
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io("<stdout>", e))?;
    Ok(if report.feasible() { 0 } else { 1 })
}
