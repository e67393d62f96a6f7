//! `flexasm infer`: infer the connections of an assembly from its parts' final poses and
//! shapes, ignoring its relations, and score them against those relations when it has any.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use flexasm::error::{Error, Result};
use flexasm::import;
use flexasm::infer::{self, InferredConnection, Options, Score, Up};
use flexasm::query::render_table;

/// Arguments of `flexasm infer`.
#[derive(Args, Debug)]
pub struct InferArgs {
    /// An assembly document, o2ac sidecar or o2ac assembly folder.
    input: PathBuf,
    /// Contact tolerance and clearance in millimetres (default: the assembly's tolerance).
    #[arg(long)]
    tolerance: Option<f64>,
    /// The world's up direction (`z`, `-y`, …) for choosing the grounded part; default: the
    /// world axis direction over whose lowest part the most parts stand.
    #[arg(long)]
    up: Option<String>,
    /// Output format.
    #[arg(short, long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// `--format` of `infer`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Format {
    Table,
    Json,
}

#[derive(Serialize)]
struct Named<'a> {
    parent_name: &'a str,
    child_name: &'a str,
    #[serde(flatten)]
    connection: &'a InferredConnection,
}

#[derive(Serialize)]
struct Output<'a> {
    assembly: &'a str,
    grounded: &'a str,
    connections: Vec<Named<'a>>,
    unconnected: Vec<&'a str>,
    score: Option<&'a Score>,
}

/// Runs `flexasm infer`.
pub fn run(args: InferArgs) -> Result<i32> {
    let (asm, _, _) = import::lint_document(&args.input)?;
    let mut options = Options::for_assembly(&asm);
    if let Some(t) = args.tolerance {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Error::Usage(format!(
                "--tolerance {t}: give a distance in millimetres, ≥ 0"
            )));
        }
        options.tolerance = t / 1000.0;
        options.clearance = t / 1000.0;
    }
    if let Some(u) = &args.up {
        options.up = Some(
            Up::parse(u)
                .ok_or_else(|| Error::Usage(format!("--up {u}: give x, y, z, -x, -y or -z")))?,
        );
    }
    let inference = infer::infer(&asm, &options)?;
    let score = (!asm.relations.is_empty()).then(|| infer::score(&asm, &inference));
    let name = |i: usize| asm.parts[i].name.as_str();
    let text = match args.format {
        Format::Json => {
            let out = Output {
                assembly: &asm.name,
                grounded: name(inference.grounded),
                connections: inference
                    .connections
                    .iter()
                    .map(|c| Named {
                        parent_name: name(c.parent),
                        child_name: name(c.child),
                        connection: c,
                    })
                    .collect(),
                unconnected: inference.unconnected.iter().map(|&i| name(i)).collect(),
                score: score.as_ref(),
            };
            serde_json::to_string_pretty(&out).map_err(|e| Error::Usage(e.to_string()))? + "\n"
        }
        Format::Table => {
            let header: Vec<String> = [
                "#",
                "Parent",
                "Child",
                "kind",
                "axis",
                "offset mm",
                "conf",
                "reason",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            let rows: Vec<Vec<String>> = inference
                .connections
                .iter()
                .rev()
                .enumerate()
                .map(|(k, c)| {
                    vec![
                        (k + 1).to_string(),
                        name(c.parent).to_string(),
                        name(c.child).to_string(),
                        c.kind.name().to_string(),
                        format!("{:+.2} {:+.2} {:+.2}", c.axis[0], c.axis[1], c.axis[2]),
                        format!("{:.1}", c.offset * 1e3),
                        format!("{:.2}", c.confidence),
                        c.reason.clone(),
                    ]
                })
                .collect();
            let mut s = render_table(&header, &rows);
            s.push_str(&format!(
                "{}: grounded {}, {} connections, {} contacts, {} unconnected{}\n",
                asm.name,
                name(inference.grounded),
                inference.connections.len(),
                inference.contacts.len(),
                inference.unconnected.len(),
                if inference.unconnected.is_empty() {
                    String::new()
                } else {
                    let u: Vec<&str> = inference.unconnected.iter().map(|&i| name(i)).collect();
                    format!(" ({})", u.join(", "))
                }
            ));
            if let Some(sc) = &score {
                s.push_str(&render_score(sc));
            }
            s
        }
    };
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .map_err(|e| Error::io("<stdout>", e))?;
    Ok(0)
}

/// The score as text lines.
fn render_score(s: &Score) -> String {
    let mut out = format!(
        "against the relations: precision {:.1} % ({}/{}), recall {:.1} % ({}/{}); \
         same direction: precision {:.1} %, recall {:.1} %; axis within {}°: {}/{}; \
         grounded part {}\n",
        100.0 * s.precision(),
        s.matched,
        s.inferred,
        100.0 * s.recall(),
        s.matched,
        s.truth,
        100.0 * s.directed_precision(),
        100.0 * s.directed_recall(),
        infer::AXIS_TOLERANCE_DEG,
        s.axis_agrees,
        s.matched,
        if s.grounded_agrees {
            "agrees"
        } else {
            "differs"
        },
    );
    for m in &s.missed {
        out.push_str(&format!("  missed: {m}\n"));
    }
    for e in &s.extra {
        out.push_str(&format!("  extra:  {e}\n"));
    }
    out
}
