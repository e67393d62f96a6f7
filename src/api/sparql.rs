//! The SPARQL 1.1 Protocol: queries at `/sparql` (GET, POST form, POST
//! `application/sparql-query`) and updates at `/update` (POST form, POST
//! `application/sparql-update`, with the update token).
//!
//! The dataset: `default-graph-uri` and `named-graph-uri` are honoured as the protocol says
//! (they replace the query's `FROM`/`FROM NAMED`; one of them alone leaves the other part of the
//! dataset empty). With neither, and no `FROM` in the query, the default graph is the union of
//! all graphs, as in `flexasm query`; the per-assembly queries in `queries/` are run with
//! `default-graph-uri=<assembly graph>`, which is how the planner binds them in-process.

use axum::extract::{RawQuery, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::Response;
use oxigraph::io::RdfSerializer;
use oxigraph::model::{GraphName, NamedOrBlankNode};
use oxigraph::sparql::results::{QueryResultsFormat, QueryResultsSerializer};
use oxigraph::sparql::{CancellationToken, PreparedSparqlQuery, QueryResults};
use serde_json::json;

use super::negotiate::{choose, represented, GRAPH_OFFERS, RESULT_OFFERS};
use super::problem::{ApiError, Kind};
use super::request::{
    content_type, query_params, require_token, unsupported, utf8, written, Body, Params,
};
use super::results_json;
use super::AppState;
use crate::ontology::PREFIXES;
use crate::query::evaluator;

const QUERY_TYPES: [&str; 2] = [
    "application/sparql-query",
    "application/x-www-form-urlencoded",
];
const UPDATE_TYPES: [&str; 2] = [
    "application/sparql-update",
    "application/x-www-form-urlencoded",
];

fn accept(headers: &HeaderMap) -> Option<String> {
    headers
        .get(header::ACCEPT)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string)
}

/// The query text of parameter `query`, which must be given once.
fn query_text(params: &Params) -> Result<String, ApiError> {
    if params.has("update") && !params.has("query") {
        return Err(ApiError::new(
            Kind::BadParameter,
            "`update` was sent to /sparql; SPARQL Update goes to POST /update",
        ));
    }
    params.one("query")?.map(str::to_string).ok_or_else(|| {
        ApiError::new(
            Kind::BadParameter,
            "parameter `query` is missing; send `?query=<SPARQL, percent-encoded>` or POST the query as application/sparql-query",
        )
    })
}

/// `GET /sparql?query=…`
pub async fn query_get(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let params = query_params(raw.as_deref());
    let text = query_text(&params)?;
    run_query(state, text, params, accept(&headers)).await
}

/// `POST /sparql`, a form (`query=…`) or the query itself as `application/sparql-query`.
pub async fn query_post(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
    Body(body): Body,
) -> Result<Response, ApiError> {
    let url = query_params(raw.as_deref());
    let ct = content_type(&headers);
    let (text, params) = match ct.as_deref() {
        Some("application/sparql-query") => (utf8(&body, "the query")?, url),
        Some("application/x-www-form-urlencoded") => {
            let form = Params::parse(&utf8(&body, "the form")?);
            (query_text(&form)?, url.merged(form))
        }
        other => return Err(unsupported(other, &QUERY_TYPES, "POST /sparql")),
    };
    run_query(state, text, params, accept(&headers)).await
}

/// Applies the protocol's dataset parameters (see the module documentation).
fn apply_dataset(params: &Params, prepared: &mut PreparedSparqlQuery) -> Result<(), ApiError> {
    let default = params.iris("default-graph-uri")?;
    let named = params.iris("named-graph-uri")?;
    let dataset = prepared.dataset_mut();
    if default.is_empty() && named.is_empty() {
        if dataset.is_default_dataset() {
            dataset.set_default_graph_as_union();
        }
        return Ok(());
    }
    dataset.set_default_graph(default.into_iter().map(GraphName::NamedNode).collect());
    dataset.set_available_named_graphs(named.into_iter().map(NamedOrBlankNode::from).collect());
    Ok(())
}

fn io_error(e: std::io::Error) -> ApiError {
    ApiError::internal("writing the results", e)
}

/// Evaluates and serialises, in the negotiated format.
fn evaluate(
    state: &AppState,
    text: &str,
    params: &Params,
    accept: Option<&str>,
    token: CancellationToken,
) -> Result<(&'static str, Vec<u8>), ApiError> {
    let mut prepared = evaluator()?
        .with_cancellation_token(token)
        .parse_query(text)
        .map_err(|e| {
            ApiError::new(
                Kind::SparqlSyntax,
                format!("the query does not parse: {e}; correct the syntax (prefixes fa:, rdf:, rdfs:, owl:, xsd:, dcterms: are predeclared)"),
            )
        })?;
    apply_dataset(params, &mut prepared)?;
    let results = prepared
        .on_store(state.kb().store())
        .execute()
        .map_err(|e| ApiError::new(Kind::SparqlSyntax, format!("evaluating the query: {e}")))?;
    let failed = |e: oxigraph::sparql::QueryEvaluationError| {
        ApiError::new(Kind::SparqlSyntax, format!("evaluating the query: {e}"))
    };
    let mut out = Vec::new();
    match results {
        QueryResults::Boolean(b) => {
            let (media, format) = choose(accept, &RESULT_OFFERS, "an ASK result")?;
            QueryResultsSerializer::from_format(format)
                .serialize_boolean_to_writer(&mut out, b)
                .map_err(io_error)?;
            Ok((media, out))
        }
        QueryResults::Solutions(solutions) => {
            let (media, format) = choose(accept, &RESULT_OFFERS, "SELECT results")?;
            if format == QueryResultsFormat::Json {
                results_json::start(&mut out, solutions.variables());
                for (i, solution) in solutions.enumerate() {
                    results_json::solution(&mut out, &solution.map_err(failed)?, i == 0);
                }
                results_json::finish(&mut out);
                return Ok((media, out));
            }
            let mut ser = QueryResultsSerializer::from_format(format)
                .serialize_solutions_to_writer(&mut out, solutions.variables().to_vec())
                .map_err(io_error)?;
            for solution in solutions {
                ser.serialize(&solution.map_err(failed)?)
                    .map_err(io_error)?;
            }
            ser.finish().map_err(io_error)?;
            Ok((media, out))
        }
        QueryResults::Graph(triples) => {
            let (media, format) = choose(accept, &GRAPH_OFFERS, "a CONSTRUCT or DESCRIBE result")?;
            let mut ser = RdfSerializer::from_format(format);
            for (p, iri) in PREFIXES {
                ser = ser
                    .with_prefix(p, iri)
                    .map_err(|e| ApiError::internal("a prefix", e))?;
            }
            let mut w = ser.for_writer(&mut out);
            for t in triples {
                w.serialize_triple(&t.map_err(failed)?).map_err(io_error)?;
            }
            w.finish().map_err(io_error)?;
            Ok((media, out))
        }
    }
}

async fn run_query(
    state: AppState,
    text: String,
    params: Params,
    accept: Option<String>,
) -> Result<Response, ApiError> {
    let token = CancellationToken::new();
    let cancel = token.clone();
    let (media, body) = state
        .timed(cancel, move |s| {
            evaluate(s, &text, &params, accept.as_deref(), token)
        })
        .await?;
    Ok(represented(media, body))
}

/// `POST /update`: one SPARQL Update request, in one transaction (all of it or nothing).
pub async fn update(
    State(state): State<AppState>,
    headers: HeaderMap,
    Body(body): Body,
) -> Result<Response, ApiError> {
    require_token(&state, &headers, "SPARQL Update")?;
    let ct = content_type(&headers);
    let text = match ct.as_deref() {
        Some("application/sparql-update") => utf8(&body, "the update")?,
        Some("application/x-www-form-urlencoded") => {
            let form = Params::parse(&utf8(&body, "the form")?);
            if form.has("using-graph-uri") || form.has("using-named-graph-uri") {
                return Err(ApiError::new(
                    Kind::BadParameter,
                    "using-graph-uri / using-named-graph-uri are not supported; write USING / USING NAMED clauses in the update itself",
                ));
            }
            form.one("update")?.map(str::to_string).ok_or_else(|| {
                ApiError::new(
                    Kind::BadParameter,
                    "form parameter `update` is missing; send `update=<SPARQL Update>`",
                )
            })?
        }
        other => return Err(unsupported(other, &UPDATE_TYPES, "POST /update")),
    };
    let token = CancellationToken::new();
    let cancel = token.clone();
    let revision = state
        .timed(cancel, move |s| {
            evaluator()?
                .with_cancellation_token(token)
                .parse_update(&text)
                .map_err(|e| {
                    ApiError::new(
                        Kind::SparqlSyntax,
                        format!("the update does not parse: {e}; correct the syntax"),
                    )
                })?
                .on_store(s.kb().store())
                .execute()
                .map_err(|e| {
                    ApiError::new(
                        Kind::SparqlSyntax,
                        format!("the update failed and nothing of it was written: {e}"),
                    )
                })?;
            Ok(s.feed()
                .publish("update", None, json!({"bytes": text.len()})))
        })
        .await?;
    Ok(written(StatusCode::NO_CONTENT, revision))
}
