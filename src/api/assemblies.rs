//! The domain API: assemblies in (documents or OWL), their details, the OWL download, planning
//! and interpretation, and `/health`.
//!
//! Each handler calls the library function the CLI calls (`import`, `plan::plan_assembly`,
//! `interpret::interpret_checked`, `export::export`), on the blocking pool, and announces what
//! it wrote on the change feed. Ids are assembly names as they appear in graph IRIs
//! (`https://flexasm.org/kb/<id>`), so `/assemblies/<id>` and the graph IRI name the same thing.

use std::path::Path;

use axum::extract::{Path as UrlPath, RawQuery, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use oxigraph::model::NamedNode;
use serde_json::{json, Value};

use super::negotiate::rdf_input;
use super::problem::{ApiError, Kind};
use super::request::{content_type, query_params, require_token, unsupported, utf8, Body};
use super::{AppState, Interpretation};
use crate::error::{Error, Result};
use crate::export::{self, ExportFormat};
use crate::import::{self, parse::Syntax, rdf, InputKind, LoadedDocument};
use crate::interpret::{self, Cell};
use crate::lint::{Finding, Severity};
use crate::plan;
use crate::store::rows::{boolean, iri, number, solutions, text};
use crate::store::AssemblySummary;
use crate::vocab;

const STATUS: &str = include_str!("../../queries/api/status.rq");
const PARTS: &str = include_str!("../../queries/plan/parts.rq");
const SNAPSHOTS: &str = include_str!("../../queries/plan/snapshots.rq");
const GROUNDED: &str = include_str!("../../queries/plan/grounded.rq");
const ACTIONS: &str = include_str!("../../queries/interpret/actions.rq");

/// Most arms `?arms=` may ask for.
pub const MAX_ARMS: usize = 16;

const DOCUMENT_TYPES: [(&str, Syntax); 6] = [
    ("application/json", Syntax::Json),
    ("application/yaml", Syntax::Yaml),
    ("application/x-yaml", Syntax::Yaml),
    ("text/yaml", Syntax::Yaml),
    ("text/x-yaml", Syntax::Yaml),
    ("application/vnd.flexasm.assembly+json", Syntax::Json),
];

/// Where a request body names itself in error messages.
const BODY: &str = "<request body>";

fn finding_json(f: &Finding) -> Value {
    json!({
        "code": f.code,
        "severity": match f.severity { Severity::Error => "error", Severity::Warning => "warning" },
        "snapshot": f.snapshot,
        "involved": f.involved,
        "message": f.message,
        "fix": f.fix,
    })
}

fn summary_json(s: &AssemblySummary) -> Value {
    json!({
        "id": s.name,
        "iri": s.graph,
        "parts": s.parts,
        "relations": s.relations,
        "snapshots": s.snapshots,
        "triples": s.triples,
        "links": {
            "self": format!("/assemblies/{}", s.name),
            "owl": format!("/assemblies/{}.owl", s.name),
            "plan": format!("/assemblies/{}/plan", s.name),
        },
    })
}

/// A table as `{"columns": […], "rows": [{column: cell}, …]}`.
fn table_json(columns: &[&str], rows: impl IntoIterator<Item = [String; 7]>) -> Value {
    let rows: Vec<Value> = rows
        .into_iter()
        .map(|r| {
            Value::Object(
                columns
                    .iter()
                    .zip(r)
                    .map(|(c, v)| (c.to_string(), Value::String(v)))
                    .collect(),
            )
        })
        .collect();
    json!({"columns": columns, "rows": rows})
}

/// Writes a loaded document and records its lint findings.
fn store_document(
    state: &AppState,
    loaded: LoadedDocument,
    replace: bool,
) -> Result<AssemblySummary> {
    let summary = state
        .kb()
        .insert_assembly(&loaded.assembly, &loaded.analysis, replace)?;
    state.reset_record(&summary.graph, Some(loaded.warnings));
    announce_import(state, &summary, "document");
    Ok(summary)
}

fn announce_import(state: &AppState, s: &AssemblySummary, source: &str) {
    state.feed().publish(
        "import",
        Some(&s.name),
        json!({"iri": s.graph, "source": source, "triples": s.triples}),
    );
}

/// Imports a file (`flexasm serve --load`) as `POST /assemblies` imports a body, so the
/// assembly has its lint record and its import event.
pub fn load_file(state: &AppState, path: &Path) -> Result<AssemblySummary> {
    match import::input_kind(path)? {
        InputKind::Document => store_document(state, import::load_document(path)?, false),
        InputKind::Rdf => {
            let format = rdf::rdf_format(path)
                .ok_or_else(|| Error::Usage(format!("{}: not an RDF file", path.display())))?;
            let summary = rdf::import_rdf(state.kb(), path, format, false)?;
            state.reset_record(&summary.graph, None);
            announce_import(state, &summary, "graph");
            Ok(summary)
        }
    }
}

/// `POST /assemblies`: a document (JSON, YAML) or an assembly graph (RDF/XML, Turtle,
/// N-Triples) by `Content-Type`; `?replace=true` (with the token) replaces an existing one.
pub async fn import(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
    Body(body): Body,
) -> std::result::Result<Response, ApiError> {
    let replace = query_params(raw.as_deref()).flag("replace")?;
    if replace {
        require_token(&state, &headers, "replacing an assembly (?replace=true)")?;
    }
    let ct = content_type(&headers);
    let syntax = ct.as_deref().and_then(|m| {
        DOCUMENT_TYPES
            .iter()
            .find(|(t, _)| *t == m)
            .map(|(_, s)| *s)
    });
    let format = ct.as_deref().and_then(rdf_input);
    if syntax.is_none() && format.is_none() {
        let mut types: Vec<&str> = DOCUMENT_TYPES.iter().map(|(t, _)| *t).collect();
        types.extend([
            "application/rdf+xml",
            "text/turtle",
            "application/n-triples",
        ]);
        return Err(unsupported(
            ct.as_deref(),
            &types,
            "POST /assemblies (o2ac bundle directories are imported with the CLI)",
        ));
    }
    let (summary, warnings) = state
        .blocking(move |s| {
            let summary = match (syntax, format) {
                (Some(syntax), _) => {
                    let text = utf8(&body, "the assembly document")?;
                    let loaded = import::load_document_text(&text, syntax, Path::new(BODY))?;
                    store_document(s, loaded, replace)?
                }
                (None, Some(format)) => {
                    let triples =
                        rdf::parse_triples(&body, format, vocab::DATA_NS, Path::new(BODY))?;
                    let summary = rdf::import_triples(s.kb(), Path::new(BODY), triples, replace)?;
                    s.reset_record(&summary.graph, None);
                    announce_import(s, &summary, "graph");
                    summary
                }
                (None, None) => {
                    return Err(ApiError::internal("POST /assemblies", "no input kind"))
                }
            };
            let warnings: Vec<Value> = s
                .records()
                .get(&summary.graph)
                .and_then(|r| r.lint.as_ref())
                .map(|l| l.iter().map(finding_json).collect())
                .unwrap_or_default();
            Ok((summary, warnings))
        })
        .await?;
    let mut out = summary_json(&summary);
    out["warnings"] = Value::Array(warnings);
    out["revision"] = json!(state.feed().revision());
    let location = HeaderValue::from_str(&format!("/assemblies/{}", summary.name))
        .map_err(|e| ApiError::internal("the Location header", e))?;
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(out),
    )
        .into_response())
}

/// `GET /assemblies`: every assembly, with how far the pipeline has got.
pub async fn list(State(state): State<AppState>) -> std::result::Result<Json<Value>, ApiError> {
    state
        .blocking(|s| {
            let mut out = Vec::new();
            for a in s.kb().assemblies()? {
                let graph = s.kb().resolve_assembly(&a.graph)?;
                let mut v = summary_json(&a);
                v["status"] = status(s, &graph)?;
                out.push(v);
            }
            Ok(Json(json!({"assemblies": out})))
        })
        .await
}

/// `{planned, interpreted, executed}` of one assembly graph.
fn status(state: &AppState, graph: &NamedNode) -> Result<Value> {
    let rows = solutions(state.kb().query_graph(STATUS, graph)?)?;
    let row = rows
        .first()
        .ok_or_else(|| Error::Sparql("queries/api/status.rq gave no row".into()))?;
    Ok(json!({
        "planned": boolean(row, "planned")?,
        "interpreted": boolean(row, "interpreted")?,
        "executed": boolean(row, "executed")?,
    }))
}

fn resolve(state: &AppState, id: &str) -> std::result::Result<NamedNode, ApiError> {
    Ok(state.kb().resolve_assembly(id)?)
}

/// `GET /assemblies/{id}` (parts, snapshots, lint findings) and `GET /assemblies/{id}.owl`
/// (the RDF/XML export; `?standalone=true` inlines the schema for tools that cannot resolve
/// `owl:imports`).
///
/// axum matches a whole segment, so the `.owl` suffix is recognised here: a name ending in
/// `.owl` whose stem is an assembly is the download, anything else is looked up as is.
pub async fn show(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
    RawQuery(raw): RawQuery,
) -> std::result::Result<Response, ApiError> {
    let standalone = query_params(raw.as_deref()).flag("standalone")?;
    state
        .blocking(move |s| {
            if let Some(stem) = id.strip_suffix(".owl") {
                if let Ok(graph) = s.kb().resolve_assembly(stem) {
                    let bytes = export::export(s.kb(), &graph, ExportFormat::RdfXml, standalone)?;
                    let disposition = HeaderValue::from_str(&format!(
                        "attachment; filename=\"{}.owl\"",
                        stem.replace(['"', '\\', '/'], "_")
                    ))
                    .map_err(|e| ApiError::internal("the Content-Disposition header", e))?;
                    return Ok((
                        [
                            (
                                header::CONTENT_TYPE,
                                HeaderValue::from_static("application/rdf+xml"),
                            ),
                            (header::CONTENT_DISPOSITION, disposition),
                        ],
                        bytes,
                    )
                        .into_response());
                }
            }
            let graph = resolve(s, &id)?;
            Ok(Json(details(s, &graph)?).into_response())
        })
        .await
}

fn details(state: &AppState, graph: &NamedNode) -> Result<Value> {
    let kb = state.kb();
    let summary = kb.summary(graph)?;
    let mut names = std::collections::HashMap::new();
    let mut parts = Vec::new();
    for row in solutions(kb.query_graph(PARTS, graph)?)? {
        let (part, name) = (iri(&row, "part")?, text(&row, "label")?.to_string());
        parts.push(
            json!({"name": name, "iri": part.as_str(), "index": number::<i64>(&row, "index")?}),
        );
        names.insert(part, name);
    }
    let mut grounded: std::collections::HashMap<NamedNode, Vec<String>> = Default::default();
    for row in solutions(kb.query_graph(GROUNDED, graph)?)? {
        let part = iri(&row, "part")?;
        grounded.entry(iri(&row, "snapshot")?).or_default().push(
            names
                .get(&part)
                .cloned()
                .unwrap_or_else(|| part.as_str().to_string()),
        );
    }
    let mut strategy = Value::Null;
    let mut snapshots = Vec::new();
    for row in solutions(kb.query_graph(SNAPSHOTS, graph)?)? {
        let snapshot = iri(&row, "snapshot")?;
        strategy = json!(text(&row, "strategy")?);
        snapshots.push(json!({
            "index": number::<i64>(&row, "index")?,
            "name": text(&row, "label")?,
            "iri": snapshot.as_str(),
            "grounded": grounded.remove(&snapshot).unwrap_or_default(),
        }));
    }
    let lint = match state
        .records()
        .get(graph.as_str())
        .and_then(|r| r.lint.clone())
    {
        Some(findings) => json!({
            "checked": true,
            "errors": findings.iter().filter(|f| f.severity == Severity::Error).count(),
            "findings": findings.iter().map(finding_json).collect::<Vec<_>>(),
        }),
        None => json!({
            "checked": false,
            "note": "the modelling rules run on assembly documents; this assembly came in as a graph (or was in the store before the server started)",
        }),
    };
    let mut out = summary_json(&summary);
    out["strategy"] = strategy;
    out["status"] = status(state, graph)?;
    out["part_list"] = Value::Array(parts);
    out["snapshot_list"] = Value::Array(snapshots);
    out["lint"] = lint;
    Ok(out)
}

fn plan_json(id: &str, rows: Vec<[String; 7]>) -> Value {
    let mut out = table_json(&plan::COLUMNS, rows);
    out["id"] = json!(id);
    out["actions"] = json!(out["rows"].as_array().map_or(0, Vec::len));
    out
}

/// Errors about the assembly's data (no snapshots, an unknown strategy, a plan the cell's arms
/// cannot carry out) are 422.
fn step_error(step: &str, graph: &NamedNode, e: Error) -> ApiError {
    match e {
        Error::Store(m) | Error::Usage(m) => ApiError::new(
            Kind::Unprocessable,
            format!("{step} <{}>: {m}", graph.as_str()),
        ),
        e => e.into(),
    }
}

/// `POST /assemblies/{id}/plan`: derives and stores the plan (replacing an earlier one).
pub async fn plan_post(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> std::result::Result<Json<Value>, ApiError> {
    state
        .blocking(move |s| {
            let graph = resolve(s, &id)?;
            let p = plan::plan_assembly(s.kb(), &graph)
                .map_err(|e| step_error("planning", &graph, e))?;
            if let Some(r) = s.records().get_mut(graph.as_str()) {
                r.interpretation = None; // it interpreted the plan just replaced
            }
            let revision = s.feed().publish(
                "plan",
                Some(&id),
                json!({"actions": p.actions.len(), "strategy": p.strategy}),
            );
            let mut out = plan_json(&id, p.actions.iter().map(plan::cells).collect());
            out["strategy"] = json!(p.strategy);
            out["revision"] = json!(revision);
            Ok(Json(out))
        })
        .await
}

fn not_planned(id: &str) -> ApiError {
    ApiError::new(
        Kind::NotPlanned,
        format!("assembly `{id}` has no plan yet; POST /assemblies/{id}/plan first"),
    )
}

/// `GET /assemblies/{id}/plan`: the stored plan's action table (read back from the store).
pub async fn plan_get(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> std::result::Result<Json<Value>, ApiError> {
    state
        .blocking(move |s| {
            let graph = resolve(s, &id)?;
            let mut rows = Vec::new();
            for r in solutions(s.kb().query_graph(ACTIONS, &graph)?)? {
                rows.push(plan::row(
                    number(&r, "index")?,
                    text(&r, "parent")?,
                    text(&r, "child")?,
                    [
                        boolean(&r, "undo")?,
                        boolean(&r, "presat")?,
                        boolean(&r, "screw")?,
                    ],
                    text(&r, "snapshot")?,
                ));
            }
            if rows.is_empty() {
                return Err(not_planned(&id));
            }
            Ok(Json(plan_json(&id, rows)))
        })
        .await
}

/// `POST /assemblies/{id}/interpret?arms=2`: the stored plan as skills for a cell of `arms`
/// arms, written back, with the experts' checks.
pub async fn interpret(
    State(state): State<AppState>,
    UrlPath(id): UrlPath<String>,
    RawQuery(raw): RawQuery,
) -> std::result::Result<Json<Value>, ApiError> {
    let arms = query_params(raw.as_deref()).number("arms", 2, 1..=MAX_ARMS)?;
    state
        .blocking(move |s| {
            let graph = resolve(s, &id)?;
            if status(s, &graph)?["planned"] != json!(true) {
                return Err(not_planned(&id));
            }
            let cell = Cell::with_arms(arms);
            let (sequence, violations) = interpret::interpret_checked(s.kb(), &graph, &cell)
                .map_err(|e| step_error("interpreting", &graph, e))?;
            let mut out = table_json(
                &interpret::COLUMNS,
                sequence.skills.iter().map(interpret::cells),
            );
            out["id"] = json!(id);
            out["arms"] = json!(cell.arms);
            out["skills"] = json!(sequence.skills.len());
            out["violations"] = violations
                .iter()
                .map(|v| json!({"skill": v.skill, "check": v.check, "message": v.message}))
                .collect();
            s.records()
                .entry(graph.as_str().to_string())
                .or_default()
                .interpretation = Some(std::sync::Arc::new(Interpretation {
                sequence,
                violations,
            }));
            out["revision"] = json!(s.feed().publish(
                "interpret",
                Some(&id),
                json!({"skills": out["skills"], "arms": arms, "violations": out["violations"]}),
            ));
            Ok(Json(out))
        })
        .await
}

/// `GET /health`: the server is up; revision and job slots. `?store=true` adds the number of
/// assemblies and quads, which takes time in proportion to the store (so a liveness probe
/// without it stays cheap).
pub async fn health(
    State(state): State<AppState>,
    RawQuery(raw): RawQuery,
) -> std::result::Result<Json<Value>, ApiError> {
    let counts = query_params(raw.as_deref()).flag("store")?;
    state
        .blocking(move |s| {
            let mut out = json!({
                "status": "ok",
                "version": env!("CARGO_PKG_VERSION"),
                "revision": s.feed().revision(),
                "jobs": {"active": s.jobs().active(), "max": s.config().max_jobs},
                "backends": s.backends().names(),
                "update_token": s.config().update_token.is_some(),
            });
            if counts {
                out["assemblies"] = json!(s.kb().assemblies()?.len());
                out["quads"] = json!(s.kb().len()?);
            }
            Ok(Json(out))
        })
        .await
}
