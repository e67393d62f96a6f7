//! The command line: `flexasm <command>`.

mod check;
mod execute;
mod infer;
mod run;
mod scene;
mod serve;

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand, ValueEnum};

use flexasm::error::{Error, Result};
use flexasm::export::{self, ExportFormat};
use flexasm::import::{self, InputKind};
use flexasm::ontology::{self, Schema};
use flexasm::query::{self, OutputFormat};
use flexasm::store::AssemblySummary;
use flexasm::KnowledgeBase;

/// flexasm: CAD assemblies in, an OWL knowledge base and (later) validated robot programs out.
#[derive(Parser, Debug)]
#[command(name = "flexasm", version, about, long_about = None)]
pub struct Cli {
    /// Keep the knowledge base in this directory (needs the `rocksdb` build feature);
    /// without it every command works on a fresh in-memory store.
    #[arg(long, global = true, value_name = "DIR")]
    store: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Import assembly documents (.json, .yaml) or exported graphs (.owl, .ttl, .nt).
    Import {
        /// Files to import.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Replace an assembly that is already in the store.
        #[arg(long)]
        replace: bool,
    },
    /// Write one assembly as OWL (RDF/XML), Turtle or N-Triples.
    Export {
        /// A document or graph to import first (omit with --store to export a stored assembly).
        input: Option<PathBuf>,
        /// The assembly to export (name or graph IRI); default: the only one in the store.
        #[arg(long)]
        assembly: Option<String>,
        /// Output syntax.
        #[arg(short, long, value_enum, default_value_t = ExportArg::Rdfxml)]
        format: ExportArg,
        /// Include the schema's axioms instead of importing it by IRI.
        #[arg(long)]
        standalone: bool,
        /// Output file (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Also write catalog-v001.xml and assembly_base.owl beside the output, for Protégé.
        #[arg(long, requires = "output")]
        catalog: bool,
        /// Write the initial (kitting) scene for a simulator instead of the ontology: the table,
        /// the arms' base frames and every part with its mesh and mass (needs a document input).
        #[arg(long, value_enum, conflicts_with_all = ["format", "standalone", "catalog"])]
        scene: Option<scene::SceneArg>,
    },
    /// Run a SPARQL query: a file (e.g. queries/assembly_summary.rq) or inline text.
    Query {
        /// The query, or the path of a .rq file.
        query: String,
        /// Documents or graphs to import first.
        inputs: Vec<PathBuf>,
        /// Make this assembly's graph the default graph (default: the union of all graphs).
        #[arg(long)]
        assembly: Option<String>,
        /// Output format.
        #[arg(short, long, value_enum, default_value_t = QueryArg::Table)]
        format: QueryArg,
    },
    /// Derive the assembly plan (thesis Sec. 5.1.4), store it, and print its action table.
    Plan {
        /// A document or graph to import first (omit with --store to plan a stored assembly).
        input: Option<PathBuf>,
        /// The assembly to plan (name or graph IRI); default: the only one in the store.
        #[arg(long)]
        assembly: Option<String>,
        /// Output format.
        #[arg(short, long, value_enum, default_value_t = TableArg::Table)]
        format: TableArg,
    },
    /// Interpret the plan for a cell of arms (thesis Sec. 5.1.5) and print the skill table.
    Interpret {
        /// A document or graph to import first (omit with --store to use a stored assembly).
        input: Option<PathBuf>,
        /// The assembly (name or graph IRI); default: the only one in the store.
        #[arg(long)]
        assembly: Option<String>,
        /// Number of arms (the thesis's cell has 2: left is the main arm).
        #[arg(long, default_value_t = 2)]
        arms: usize,
        /// Output format.
        #[arg(short, long, value_enum, default_value_t = TableArg::Table)]
        format: TableArg,
    },
    /// Plan an assembly and sweep every insertion along its axis (feasibility report).
    Check(check::CheckArgs),
    /// Infer connections (parent → child, axis, offset) from final poses; score against relations.
    Infer(infer::InferArgs),
    /// Draw each snapshot's connection graph as DOT and SVG (parents → children).
    Graph {
        /// A document or graph to import first (omit with --store to draw a stored assembly).
        input: Option<PathBuf>,
        /// The assembly to draw (name or graph IRI); default: the only one in the store.
        #[arg(long)]
        assembly: Option<String>,
        /// Directory for `<assembly>-snapshot-<k>.dot` and `.svg`.
        #[arg(short, long, default_value = "flexasm-out")]
        out: PathBuf,
    },
    /// Check assembly documents against the modelling rules (thesis Sec. 5.1.1, 5.1.2).
    Lint {
        /// Documents to check (.json, .yaml).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
    /// Check documents or graphs without Java: every import rule, and the graph against the schema.
    Validate {
        /// Files to check.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
    },
    /// Batch: import, validate and export each input (files or directories); a summary at the end.
    Run(run::RunArgs),
    /// Serve the knowledge base over HTTP: SPARQL 1.1 Protocol, Graph Store, the pipeline API.
    Serve(serve::ServeArgs),
    /// Print the assembly_base ontology (RDF/XML as written, or generated Turtle).
    Ontology {
        /// Output syntax.
        #[arg(short, long, value_enum, default_value_t = ExportArg::Rdfxml)]
        format: ExportArg,
        /// Output file (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

/// `--format` of export-like commands.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ExportArg {
    Rdfxml,
    Turtle,
    Ntriples,
}

impl From<ExportArg> for ExportFormat {
    fn from(a: ExportArg) -> Self {
        match a {
            ExportArg::Rdfxml => ExportFormat::RdfXml,
            ExportArg::Turtle => ExportFormat::Turtle,
            ExportArg::Ntriples => ExportFormat::NTriples,
        }
    }
}

/// `--format` of commands printing a table.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TableArg {
    Table,
    Json,
    Csv,
}

/// `--format` of `query`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum QueryArg {
    Table,
    Json,
    Csv,
    Tsv,
    Xml,
}

impl From<QueryArg> for OutputFormat {
    fn from(a: QueryArg) -> Self {
        match a {
            QueryArg::Table => OutputFormat::Table,
            QueryArg::Json => OutputFormat::Json,
            QueryArg::Csv => OutputFormat::Csv,
            QueryArg::Tsv => OutputFormat::Tsv,
            QueryArg::Xml => OutputFormat::Xml,
        }
    }
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match execute(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn open_store(dir: Option<&Path>) -> Result<KnowledgeBase> {
    match dir {
        None => KnowledgeBase::new(),
        #[cfg(feature = "rocksdb")]
        Some(d) => KnowledgeBase::open(d),
        #[cfg(not(feature = "rocksdb"))]
        Some(_) => Err(Error::Usage(
            "--store needs the persistent store; rebuild with `cargo build --release --features rocksdb`".into(),
        )),
    }
}

fn execute(cli: Cli) -> Result<i32> {
    let kb = open_store(cli.store.as_deref())?;
    match cli.command {
        Command::Import { inputs, replace } => {
            let mut rows = Vec::new();
            for input in &inputs {
                let s = import::import_path(&kb, input, replace)?;
                rows.push(summary_row(input, &s));
            }
            print!("{}", summary_table(&rows));
            Ok(0)
        }
        Command::Export {
            input,
            assembly,
            format,
            standalone,
            output,
            catalog,
            scene,
        } => {
            if let Some(scene) = scene {
                return scene::export_scene(&kb, input.as_deref(), scene, output.as_deref());
            }
            let graph = pick_assembly(&kb, input.as_deref(), assembly.as_deref())?;
            let bytes = export::export(&kb, &graph, format.into(), standalone)?;
            match &output {
                Some(path) => {
                    std::fs::write(path, &bytes).map_err(|e| Error::io(path, e))?;
                    if catalog {
                        let dir = path
                            .parent()
                            .filter(|p| !p.as_os_str().is_empty())
                            .unwrap_or(Path::new("."));
                        export::write_catalog(dir)?;
                    }
                }
                None => std::io::stdout()
                    .write_all(&bytes)
                    .map_err(|e| Error::io("<stdout>", e))?,
            }
            Ok(0)
        }
        Command::Query {
            query: q,
            inputs,
            assembly,
            format,
        } => {
            for input in &inputs {
                import::import_path(&kb, input, true)?;
            }
            let text = if q.ends_with(".rq") || Path::new(&q).is_file() {
                std::fs::read_to_string(&q).map_err(|e| Error::io(&q, e))?
            } else {
                q
            };
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            let scope = match &assembly {
                Some(a) => query::Scope::Graph(kb.resolve_assembly(a)?),
                None => query::Scope::Union,
            };
            query::run_query(&kb, &text, &scope, format.into(), &mut out)?;
            Ok(0)
        }
        Command::Plan {
            input,
            assembly,
            format,
        } => {
            let graph = pick_assembly(&kb, input.as_deref(), assembly.as_deref())?;
            let plan = flexasm::plan::plan_assembly(&kb, &graph)?;
            let stdout = std::io::stdout();
            print_plan(&plan, format, &mut stdout.lock())?;
            Ok(0)
        }
        Command::Interpret {
            input,
            assembly,
            arms,
            format,
        } => {
            let graph = pick_assembly(&kb, input.as_deref(), assembly.as_deref())?;
            flexasm::plan::plan_assembly(&kb, &graph)?;
            let (seq, violations) = interpret_checked(&kb, &graph, arms)?;
            let rows: Vec<[String; 7]> = seq.skills.iter().map(flexasm::interpret::cells).collect();
            let stdout = std::io::stdout();
            print_rows(
                &flexasm::interpret::COLUMNS,
                &rows,
                &seq.skills,
                format,
                &mut stdout.lock(),
            )?;
            for v in &violations {
                eprintln!("check failed: {v}");
            }
            Ok(if violations.is_empty() { 0 } else { 1 })
        }
        Command::Graph {
            input,
            assembly,
            out,
        } => {
            let graph = pick_assembly(&kb, input.as_deref(), assembly.as_deref())?;
            let name = graph
                .as_str()
                .rsplit('/')
                .next()
                .unwrap_or("assembly")
                .to_string();
            std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
            for g in flexasm::graph::snapshot_graphs(&kb, &graph)? {
                let stem = out.join(format!("{name}-snapshot-{}", g.index));
                let dot = stem.with_extension("dot");
                std::fs::write(&dot, &g.dot).map_err(|e| Error::io(&dot, e))?;
                let svg = stem.with_extension("svg");
                std::fs::write(&svg, flexasm::graph::render_svg(&g.dot)?)
                    .map_err(|e| Error::io(&svg, e))?;
                println!("{} {}", dot.display(), svg.display());
            }
            Ok(0)
        }
        Command::Lint { inputs } => {
            let mut errors = 0;
            for input in &inputs {
                if import::input_kind(input)? != InputKind::Document {
                    return Err(Error::Usage(format!(
                        "{}: the linter reads assembly documents (.json, .yaml); graphs were linted when they were imported",
                        input.display()
                    )));
                }
                match import::lint_document(input) {
                    Ok((_, _, findings)) => {
                        for f in &findings {
                            println!("{}: {f}", input.display());
                        }
                        let e = flexasm::lint::errors(&findings).count();
                        errors += e;
                        println!(
                            "{}: {} errors, {} warnings",
                            input.display(),
                            e,
                            findings.len() - e
                        );
                    }
                    Err(e) => {
                        errors += 1;
                        eprintln!("{e}");
                    }
                }
            }
            Ok(if errors > 0 { 1 } else { 0 })
        }
        Command::Validate { inputs } => {
            let mut failed = 0;
            for input in &inputs {
                match validate_file(input) {
                    Ok(s) => println!(
                        "{}: ok ({} parts, {} relations, {} snapshots, {} triples)",
                        input.display(),
                        s.parts,
                        s.relations,
                        s.snapshots,
                        s.triples
                    ),
                    Err(e) => {
                        failed += 1;
                        eprintln!("{e}");
                    }
                }
            }
            if failed > 0 {
                eprintln!("{failed} of {} inputs invalid", inputs.len());
                Ok(1)
            } else {
                Ok(0)
            }
        }
        Command::Run(args) => run::run(&kb, args),
        Command::Check(args) => check::run(&kb, args),
        Command::Infer(args) => infer::run(args),
        Command::Serve(args) => serve::serve(kb, args),
        Command::Ontology { format, output } => {
            let bytes = match ExportFormat::from(format) {
                ExportFormat::RdfXml => ontology::ASSEMBLY_BASE_OWL.as_bytes().to_vec(),
                ExportFormat::Turtle => ontology::schema_turtle()?.into_bytes(),
                ExportFormat::NTriples => ontology::serialize_sorted(
                    ontology::schema_triples()?,
                    ExportFormat::NTriples.rdf_format(),
                    &[],
                )?,
            };
            match output {
                Some(p) => std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))?,
                None => std::io::stdout()
                    .write_all(&bytes)
                    .map_err(|e| Error::io("<stdout>", e))?,
            }
            Ok(0)
        }
    }
}

/// Imports `input` if given, then picks `--assembly`, the imported one, or the only one.
fn pick_assembly(
    kb: &KnowledgeBase,
    input: Option<&Path>,
    assembly: Option<&str>,
) -> Result<oxigraph::model::NamedNode> {
    let imported = match input {
        Some(i) => Some(import::import_path(kb, i, true)?),
        None => None,
    };
    match (assembly, &imported) {
        (Some(a), _) => kb.resolve_assembly(a),
        (None, Some(s)) => kb.resolve_assembly(&s.graph),
        (None, None) => only_assembly(kb),
    }
}

/// Interprets the stored plan for `arms` arms and runs the experts' checks.
pub fn interpret_checked(
    kb: &KnowledgeBase,
    graph: &oxigraph::model::NamedNode,
    arms: usize,
) -> Result<(
    flexasm::interpret::SkillSequence,
    Vec<flexasm::interpret::checks::Violation>,
)> {
    let cell = flexasm::interpret::Cell::with_arms(arms);
    flexasm::interpret::interpret_checked(kb, graph, &cell)
}

/// Prints a plan's action table in the thesis's columns.
pub fn print_plan(plan: &flexasm::plan::Plan, format: TableArg, out: &mut dyn Write) -> Result<()> {
    let rows: Vec<[String; 7]> = plan.actions.iter().map(flexasm::plan::cells).collect();
    print_rows(&flexasm::plan::COLUMNS, &rows, &plan.actions, format, out)
}

/// Prints rows as an aligned table or CSV, or `items` as JSON.
pub fn print_rows<T: serde::Serialize>(
    columns: &[&str; 7],
    rows: &[[String; 7]],
    items: &[T],
    format: TableArg,
    out: &mut dyn Write,
) -> Result<()> {
    let io = |e: std::io::Error| Error::io("<stdout>", e);
    match format {
        TableArg::Table => {
            let header: Vec<String> = columns.iter().map(|c| c.to_string()).collect();
            let body: Vec<Vec<String>> = rows.iter().map(|r| r.to_vec()).collect();
            out.write_all(query::render_table(&header, &body).as_bytes())
                .map_err(io)
        }
        TableArg::Json => {
            serde_json::to_writer_pretty(&mut *out, items)
                .map_err(|e| Error::Usage(e.to_string()))?;
            writeln!(out).map_err(io)
        }
        TableArg::Csv => {
            let mut w = csv::Writer::from_writer(out);
            w.write_record(columns)
                .map_err(|e| Error::Usage(e.to_string()))?;
            for r in rows {
                w.write_record(r).map_err(|e| Error::Usage(e.to_string()))?;
            }
            w.flush().map_err(io)
        }
    }
}

fn only_assembly(kb: &KnowledgeBase) -> Result<oxigraph::model::NamedNode> {
    let all = kb.assemblies()?;
    match all.as_slice() {
        [one] => kb.resolve_assembly(&one.graph),
        [] => Err(Error::Usage(
            "the store holds no assembly; give an input file".into(),
        )),
        _ => Err(Error::Usage(format!(
            "the store holds {} assemblies; pick one with --assembly NAME",
            all.len()
        ))),
    }
}

/// Imports into a scratch store and checks the resulting graph against the schema.
pub fn validate_file(input: &Path) -> Result<AssemblySummary> {
    let kb = KnowledgeBase::new()?;
    let summary = import::import_path(&kb, input, false)?;
    check_stored(&kb, &summary)?;
    Ok(summary)
}

/// Checks one stored assembly graph against the schema.
pub fn check_stored(kb: &KnowledgeBase, summary: &AssemblySummary) -> Result<()> {
    let graph = kb.resolve_assembly(&summary.graph)?;
    let schema = Schema::from_triples(&ontology::schema_triples()?);
    let findings = ontology::check_graph(&schema, &kb.graph_triples(&graph)?);
    if findings.is_empty() {
        Ok(())
    } else {
        Err(Error::Document {
            file: summary.graph.clone().into(),
            problems: findings
                .into_iter()
                .map(|f| {
                    flexasm::Problem::new(
                        f.subject,
                        f.message,
                        "this is a flexasm bug if the input was a document; please report it",
                    )
                })
                .collect(),
        })
    }
}

fn summary_row(input: &Path, s: &AssemblySummary) -> Vec<String> {
    let kind = match import::input_kind(input) {
        Ok(InputKind::Document) => "document",
        Ok(InputKind::Rdf) => "graph",
        Err(_) => "?",
    };
    vec![
        input.display().to_string(),
        kind.into(),
        s.name.clone(),
        s.parts.to_string(),
        s.relations.to_string(),
        s.snapshots.to_string(),
        s.triples.to_string(),
    ]
}

fn summary_table(rows: &[Vec<String>]) -> String {
    let header: Vec<String> = [
        "input",
        "kind",
        "assembly",
        "parts",
        "relations",
        "snapshots",
        "triples",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    query::render_table(&header, rows)
}
