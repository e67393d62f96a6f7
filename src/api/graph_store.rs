//! The SPARQL 1.1 Graph Store HTTP Protocol at `/store?graph=IRI` and `/store?default`, so
//! Protégé's exports can be pushed in and pulled out with any HTTP client.
//!
//! GET is open; PUT, POST and DELETE need the update token. Bodies are Turtle, RDF/XML or
//! N-Triples (by `Content-Type`) and are parsed completely before anything is written, in one
//! transaction, so a malformed body leaves the store as it was. A graph whose IRI is an
//! assembly graph (`https://flexasm.org/kb/<name>`) gets the checks an OWL import gets: one
//! `owl:Ontology` naming that graph, every triple valid against the schema. The schema's own
//! graph is read-only (the server loads it from `assembly_base.owl`).

use std::path::Path;

use axum::extract::{RawQuery, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::Response;
use oxigraph::model::{GraphNameRef, NamedNode, Triple};
use serde_json::json;

use super::negotiate::{choose, rdf_input, represented, GRAPH_OFFERS, RDF_INPUTS};
use super::problem::{ApiError, Kind};
use super::request::{
    content_type, graph_iri, query_params, require_token, unsupported, written, Body,
};
use super::AppState;
use crate::import::rdf;
use crate::ontology::{self, Schema};
use crate::store::AssemblyIris;
use crate::vocab;

/// Which graph a request is about.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Target {
    /// `?default`
    Default,
    /// `?graph=IRI`
    Named(NamedNode),
}

impl Target {
    fn from_query(raw: Option<&str>) -> Result<Self, ApiError> {
        let params = query_params(raw);
        match (params.has("default"), params.one("graph")?) {
            (true, None) => Ok(Target::Default),
            (false, Some(g)) => Ok(Target::Named(graph_iri("graph", g)?)),
            (true, Some(_)) => Err(ApiError::new(
                Kind::BadParameter,
                "both `default` and `graph` are given; give one: ?default or ?graph=<IRI>",
            )),
            (false, None) => Err(ApiError::new(
                Kind::BadParameter,
                "no graph named; give ?graph=<IRI> (e.g. ?graph=https%3A%2F%2Fflexasm.org%2Fkb%2Fbdu) or ?default",
            )),
        }
    }

    fn as_ref(&self) -> GraphNameRef<'_> {
        match self {
            Target::Default => GraphNameRef::DefaultGraph,
            Target::Named(n) => GraphNameRef::NamedNode(n.as_ref()),
        }
    }

    fn label(&self) -> String {
        match self {
            Target::Default => "the default graph".into(),
            Target::Named(n) => format!("<{}>", n.as_str()),
        }
    }

    /// The assembly graph this is, if it is one.
    fn assembly(&self) -> Option<&NamedNode> {
        match self {
            Target::Named(n) if AssemblyIris::from_graph(n.as_str()).is_some() => Some(n),
            _ => None,
        }
    }

    fn writable(&self) -> Result<(), ApiError> {
        match self {
            Target::Named(n) if n.as_str() == vocab::ONTOLOGY => Err(ApiError::new(
                Kind::ReadOnlyGraph,
                format!("<{}> is the schema graph, which the server loads from assembly_base.owl; write assembly or other graphs", n.as_str()),
            )),
            _ => Ok(()),
        }
    }
}

fn exists(state: &AppState, target: &Target) -> Result<bool, ApiError> {
    match target {
        Target::Default => Ok(true),
        Target::Named(n) => Ok(state
            .kb()
            .store()
            .contains_named_graph(n)
            .map_err(|e| ApiError::internal("reading the store", e))?),
    }
}

fn absent(target: &Target) -> ApiError {
    ApiError::new(
        Kind::UnknownGraph,
        format!("{} is not in the store; GET /store?graph=… needs an existing graph (SELECT DISTINCT ?g {{ GRAPH ?g {{}} }} lists them), PUT creates one", target.label()),
    )
}

/// `GET /store`: the graph, sorted and with canonical blank nodes (the same bytes every time).
pub async fn get(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    let target = Target::from_query(raw.as_deref())?;
    let accept = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok());
    let (media, format) = choose(accept, &GRAPH_OFFERS, "a graph")?;
    let body = state
        .blocking(move |s| {
            if !exists(s, &target)? {
                return Err(absent(&target));
            }
            let triples = s.kb().triples_in(target.as_ref())?;
            Ok(ontology::serialize_sorted(triples, format, &[])?)
        })
        .await?;
    Ok(represented(media, body))
}

/// Parses the body and, for an assembly graph, checks it as an OWL import is checked.
fn parse_body(
    target: &Target,
    headers: &HeaderMap,
    body: &[u8],
    merge_with: Option<Vec<Triple>>,
) -> Result<Vec<Triple>, ApiError> {
    let ct = content_type(headers);
    let format = ct.as_deref().and_then(rdf_input).ok_or_else(|| {
        let types: Vec<&str> = RDF_INPUTS.iter().map(|(m, _)| *m).collect();
        unsupported(ct.as_deref(), &types, "a graph body")
    })?;
    let base = match target {
        Target::Named(n) => n.as_str().to_string(),
        Target::Default => vocab::DATA_NS.to_string(),
    };
    let source = Path::new("<request body>");
    let triples = rdf::parse_triples(body, format, &base, source)?;
    let Some(graph) = target.assembly() else {
        return Ok(triples);
    };
    match merge_with {
        // Adding to an existing assembly graph: the union must still be valid.
        Some(mut existing) => {
            existing.extend(triples.iter().cloned());
            let schema = Schema::from_triples(&ontology::schema_triples()?);
            let findings = ontology::check_graph(&schema, &existing);
            if let Some(f) = findings.first() {
                return Err(ApiError::new(
                    Kind::InvalidDocument,
                    format!("nothing was written: with these triples <{}> would break the schema: {}: {} (and {} more); correct the triples to match assembly_base.owl", graph.as_str(), f.subject, f.message, findings.len() - 1),
                ));
            }
            Ok(triples)
        }
        None => {
            let (declared, data) = rdf::prepare(source, triples)?;
            if &declared != graph {
                return Err(ApiError::new(
                    Kind::InvalidDocument,
                    format!("the body's owl:Ontology is <{}> but the target graph is <{}>; PUT it to ?graph={} or change the ontology IRI", declared.as_str(), graph.as_str(), declared.as_str()),
                ));
            }
            Ok(data)
        }
    }
}

async fn write(
    state: AppState,
    headers: HeaderMap,
    raw: Option<String>,
    body: axum::body::Bytes,
    replace: bool,
) -> Result<Response, ApiError> {
    let method = if replace { "PUT" } else { "POST" };
    require_token(&state, &headers, &format!("{method} /store"))?;
    let target = Target::from_query(raw.as_deref())?;
    target.writable()?;
    let (created, revision) = state
        .blocking(move |s| {
            let merge_with = if !replace && exists(s, &target)? && target.assembly().is_some() {
                Some(s.kb().triples_in(target.as_ref())?)
            } else {
                None
            };
            let triples = parse_body(&target, &headers, &body, merge_with)?;
            let existed = s.kb().put_triples(target.as_ref(), &triples, replace)?;
            if let Target::Named(n) = &target {
                s.reset_record(n.as_str(), None);
            }
            let revision = s.feed().publish(
                "graph",
                target
                    .assembly()
                    .map(|g| g.as_str().trim_start_matches(vocab::DATA_NS)),
                json!({"graph": target.label(), "method": method, "triples": triples.len()}),
            );
            Ok((!existed, revision))
        })
        .await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::NO_CONTENT
    };
    Ok(written(status, revision))
}

/// `PUT /store`: replaces (or creates) the graph with the body. 201 if created, else 204.
pub async fn put(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
    Body(body): Body,
) -> Result<Response, ApiError> {
    write(state, headers, raw, body, true).await
}

/// `POST /store`: adds the body's triples to the graph (created if absent).
pub async fn post(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
    Body(body): Body,
) -> Result<Response, ApiError> {
    write(state, headers, raw, body, false).await
}

/// `DELETE /store`: removes the named graph (404 if absent) or empties the default graph.
pub async fn delete(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(raw): RawQuery,
) -> Result<Response, ApiError> {
    require_token(&state, &headers, "DELETE /store")?;
    let target = Target::from_query(raw.as_deref())?;
    target.writable()?;
    let revision = state
        .blocking(move |s| {
            let store = s.kb().store();
            let failed = |e| ApiError::internal("writing the store", e);
            match &target {
                Target::Default => store
                    .clear_graph(GraphNameRef::DefaultGraph)
                    .map_err(failed)?,
                Target::Named(n) => {
                    if !exists(s, &target)? {
                        return Err(absent(&target));
                    }
                    store.remove_named_graph(n).map_err(failed)?;
                    s.reset_record(n.as_str(), None);
                }
            }
            Ok(s.feed().publish(
                "graph",
                target
                    .assembly()
                    .map(|g| g.as_str().trim_start_matches(vocab::DATA_NS)),
                json!({"graph": target.label(), "method": "DELETE"}),
            ))
        })
        .await?;
    Ok(written(StatusCode::NO_CONTENT, revision))
}
