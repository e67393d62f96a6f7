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
    /// Check this order instead of the planner's: child part names, comma-separated; actions of
    /// parts not named stay after the named action they followed (screws after their plate).
    #[arg(long, value_delimiter = ',')]
    order: Vec<String>,
    /// Instead of the sweeps, compare the exact contact matrix with the bounding-box heuristic
    /// per snapshot (pairs in both, only exact, only heuristic).
    #[arg(long)]
    compare_contacts: bool,
}

/// The exact contact matrix against the thesis's heuristic, per snapshot.
fn compare_contacts(input: &Path) -> Result<String> {
    use flexasm::analyze::{contacts_bbox, contacts_exact};
    let loaded = import::load_document(input)?;
    let a = &loaded.assembly;
    let name = |p: &(usize, usize)| format!("{}–{}", a.parts[p.0].name, a.parts[p.1].name);
    let mut out = String::new();
    for s in &a.snapshots {
        let exact = contacts_exact(a, &s.parts, a.contact_tolerance);
        let bbox = contacts_bbox(a, &s.parts, a.contact_tolerance);
        let both = exact.iter().filter(|p| bbox.contains(p)).count();
        let only_exact: Vec<String> = exact
            .iter()
            .filter(|p| !bbox.contains(p))
            .map(name)
            .collect();
        let only_bbox: Vec<String> = bbox
            .iter()
            .filter(|p| !exact.contains(p))
            .map(name)
            .collect();
        out.push_str(&format!(
            "snapshot {}: {} parts, exact {} pairs, bounding-box {} pairs, {} in both (tolerance {:.2} mm)\n",
            s.name,
            s.parts.len(),
            exact.len(),
            bbox.len(),
            both,
            a.contact_tolerance * 1e3
        ));
        out.push_str(&format!(
            "  only exact ({}): {}\n",
            only_exact.len(),
            only_exact.join(", ")
        ));
        out.push_str(&format!(
            "  only bounding-box ({}): {}\n",
            only_bbox.len(),
            only_bbox.join(", ")
        ));
    }
    Ok(out)
}

/// Imports (replacing or not), plans and checks `input`; the plan is written to the store.
/// Returns the report, the assembly's graph and the loaded document (model and analysis).
pub fn feasibility(
    kb: &KnowledgeBase,
    input: &Path,
    clearance: Option<f64>,
    replace: bool,
) -> Result<(Report, NamedNode, import::LoadedDocument)> {
    feasibility_in_order(kb, input, clearance, replace, &[])
}

/// [`feasibility`] with the plan's actions put in `order` first ([`check::reorder`]).
fn feasibility_in_order(
    kb: &KnowledgeBase,
    input: &Path,
    clearance: Option<f64>,
    replace: bool,
    order: &[String],
) -> Result<(Report, NamedNode, import::LoadedDocument)> {
    if import::input_kind(input)? != import::InputKind::Document {
        return Err(Error::Usage(format!(
            "{}: the feasibility check needs the meshes, which an exported graph does not hold; \
             give the assembly document, sidecar or o2ac folder it was made from",
            input.display()
        )));
    }
    let loaded = import::load_document(input)?;
    let summary = kb.insert_assembly(&loaded.assembly, &loaded.analysis, replace)?;
    let graph = kb.resolve_assembly(&summary.graph)?;
    let plan = flexasm::plan::plan_assembly(kb, &graph)?;
    let clearance = clearance.unwrap_or(loaded.assembly.contact_tolerance);
    let actions = if order.is_empty() {
        plan.actions
    } else {
        for name in order {
            if !loaded.assembly.parts.iter().any(|p| &p.name == name) {
                return Err(Error::Usage(format!(
                    "--order: no part `{name}` in {}; name parts as the plan does (e.g. base:1)",
                    input.display()
                )));
            }
        }
        check::reorder(&plan.actions, order)
    };
    let report = check::check_plan(&loaded.assembly, &actions, clearance);
    Ok((report, graph, loaded))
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
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.compare_contacts {
        let text = compare_contacts(&args.input)?;
        out.write_all(text.as_bytes())
            .map_err(|e| Error::io("<stdout>", e))?;
        return Ok(0);
    }
    let clearance = args.clearance.map(|c| c / 1000.0);
    let (report, _, _) = feasibility_in_order(kb, &args.input, clearance, true, &args.order)?;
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
