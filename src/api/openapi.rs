//! `GET /openapi.json`: an OpenAPI 3.1 description of every endpoint, written by hand with
//! `serde_json` (no code generator: the routes are few and their media types matter more than
//! their schemas). A test checks that every route of [`super::router`] is described, and CI
//! validates the document with `openapi-spec-validator`.

use axum::Json;
use serde_json::{json, Map, Value};

fn problem(description: &str) -> Value {
    json!({
        "description": description,
        "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
    })
}

fn param(name: &str, place: &str, description: &str, schema: Value, required: bool) -> Value {
    json!({"name": name, "in": place, "description": description, "required": required, "schema": schema})
}

fn id_param() -> Value {
    param(
        "id",
        "path",
        "assembly id (the name in its graph IRI https://flexasm.org/kb/<id>)",
        json!({"type": "string"}),
        true,
    )
}

fn text_types(types: &[&str]) -> Value {
    Value::Object(
        types
            .iter()
            .map(|t| (t.to_string(), json!({"schema": {"type": "string"}})))
            .collect::<Map<String, Value>>(),
    )
}

fn json_body(description: &str) -> Value {
    json!({"description": description, "content": {"application/json": {"schema": {"type": "object"}}}})
}

/// An operation with its responses; every operation may answer a problem.
fn op(summary: &str, parameters: Vec<Value>, body: Option<Value>, mut responses: Value) -> Value {
    responses["4XX"] = problem("refused: see `type` and `detail`");
    responses["5XX"] = problem("server failure or query timeout (503)");
    let mut o = json!({"summary": summary, "parameters": parameters, "responses": responses});
    if let Some(b) = body {
        o["requestBody"] = b;
    }
    o
}

const RESULTS: [&str; 4] = [
    "application/sparql-results+json",
    "application/sparql-results+xml",
    "text/csv",
    "text/tab-separated-values",
];
const GRAPHS: [&str; 3] = [
    "text/turtle",
    "application/rdf+xml",
    "application/n-triples",
];

fn token() -> Value {
    json!([{"updateToken": []}])
}

/// The document.
pub fn document() -> Value {
    let mut sparql_types: Vec<&str> = RESULTS.to_vec();
    sparql_types.extend(GRAPHS);
    let dataset = || {
        vec![
            param("default-graph-uri", "query", "graph(s) making up the default graph (repeatable); without it and without FROM, the default graph is the union of all graphs", json!({"type": "array", "items": {"type": "string", "format": "iri"}}), false),
            param("named-graph-uri", "query", "named graphs available to GRAPH (repeatable)", json!({"type": "array", "items": {"type": "string", "format": "iri"}}), false),
        ]
    };
    let graph_params = || {
        vec![
            param(
                "graph",
                "query",
                "the named graph's IRI",
                json!({"type": "string", "format": "iri"}),
                false,
            ),
            {
                let mut d = param(
                    "default",
                    "query",
                    "the default graph (give this or graph)",
                    json!({"type": "string"}),
                    false,
                );
                d["allowEmptyValue"] = json!(true);
                d
            },
        ]
    };
    let ok =
        |d: &str, types: &[&str]| json!({"200": {"description": d, "content": text_types(types)}});
    let mut q_params = dataset();
    q_params.insert(
        0,
        param(
            "query",
            "query",
            "the SPARQL query",
            json!({"type": "string"}),
            true,
        ),
    );
    let mut delete = op(
        "Remove a named graph, or empty the default graph",
        graph_params(),
        None,
        json!({"204": {"description": "removed"}}),
    );
    delete["security"] = token();
    let mut put = op(
        "Replace (or create) a graph",
        graph_params(),
        Some(json!({"required": true, "content": text_types(&GRAPHS)})),
        json!({"201": {"description": "created"}, "204": {"description": "replaced"}}),
    );
    put["security"] = token();
    let mut post_store = op(
        "Add triples to a graph (created if absent)",
        graph_params(),
        Some(json!({"required": true, "content": text_types(&GRAPHS)})),
        json!({"201": {"description": "created"}, "204": {"description": "merged"}}),
    );
    post_store["security"] = token();
    let mut update = op(
        "SPARQL 1.1 Update, in one transaction",
        vec![],
        Some(json!({"required": true, "content": {
            "application/sparql-update": {"schema": {"type": "string"}},
            "application/x-www-form-urlencoded": {"schema": {"type": "object", "properties": {"update": {"type": "string"}}, "required": ["update"]}}
        }})),
        json!({"204": {"description": "applied"}}),
    );
    update["security"] = token();
    let mut import_types: Vec<&str> = vec!["application/json", "application/yaml"];
    import_types.extend(GRAPHS);
    json!({
        "openapi": "3.1.0",
        "info": {
            "title": "flexasm knowledge-base API",
            "version": env!("CARGO_PKG_VERSION"),
            "description": "SPARQL 1.1 Protocol, Graph Store HTTP Protocol and the import-plan-interpret-execute API of flexasm. Errors are RFC 9457 problem details. See docs/http-api.md.",
            "license": {"name": "MIT", "identifier": "MIT"}
        },
        "paths": {
            "/sparql": {
                "get": op("SPARQL query (SELECT, ASK, CONSTRUCT, DESCRIBE); the result format follows Accept", q_params, None, ok("results", &sparql_types)),
                "post": op("SPARQL query in the body (application/sparql-query) or a form (query=…)", dataset(), Some(json!({"required": true, "content": {
                    "application/sparql-query": {"schema": {"type": "string"}},
                    "application/x-www-form-urlencoded": {"schema": {"type": "object", "properties": {"query": {"type": "string"}}, "required": ["query"]}}
                }})), ok("results", &sparql_types)),
            },
            "/update": {"post": update},
            "/store": {
                "get": op("A graph (Graph Store HTTP Protocol)", graph_params(), None, ok("the graph, sorted", &GRAPHS)),
                "put": put,
                "post": post_store,
                "delete": delete,
            },
            "/assemblies": {
                "get": op("Every assembly, with pipeline status", vec![], None, json!({"200": json_body("the assemblies")})),
                "post": op("Import an assembly document (JSON, YAML) or assembly graph (RDF/XML, Turtle, N-Triples)",
                    vec![param("replace", "query", "replace an existing assembly (needs the update token)", json!({"type": "boolean"}), false)],
                    Some(json!({"required": true, "content": text_types(&import_types)})),
                    json!({"201": json_body("imported: id, iri, counts, lint warnings")})),
            },
            "/assemblies/{id}": {
                "get": op("An assembly's parts, snapshots and lint findings; with a .owl suffix on the id, its RDF/XML export",
                    vec![id_param(), param("standalone", "query", "for .owl: inline the schema instead of importing it", json!({"type": "boolean"}), false)],
                    None,
                    json!({"200": {"description": "details (JSON) or the OWL file", "content": {"application/json": {"schema": {"type": "object"}}, "application/rdf+xml": {"schema": {"type": "string"}}}}})),
            },
            "/assemblies/{id}/plan": {
                "get": op("The stored plan's action table", vec![id_param()], None, json!({"200": json_body("columns and rows")})),
                "post": op("Derive and store the plan", vec![id_param()], None, json!({"200": json_body("the action table")})),
            },
            "/assemblies/{id}/interpret": {
                "post": op("Interpret the stored plan as skills for a cell of arms, with the experts' checks",
                    vec![id_param(), param("arms", "query", "number of arms", json!({"type": "integer", "minimum": 1, "maximum": super::assemblies::MAX_ARMS, "default": 2}), false)],
                    None, json!({"200": json_body("the skill table and violations")})),
            },
            "/assemblies/{id}/execute": {
                "post": op("Execute the interpreted skills on a backend, in the background",
                    vec![id_param(), param("backend", "query", "backend name", json!({"type": "string", "default": super::Backends::DEFAULT}), false)],
                    None, json!({"202": json_body("the job id; Location: /jobs/{job}")})),
            },
            "/jobs/{id}": {
                "get": op("A job's state, progress and errors",
                    vec![param("id", "path", "job id", json!({"type": "integer"}), true)],
                    None, json!({"200": json_body("state queued|running|done|failed, skills_done, skills_total, current_skill, errors")})),
            },
            "/events": {
                "get": op("Server-sent events: import, plan, interpret, skill, execute, graph, update; id = store revision",
                    vec![param("since", "query", "replay events after this revision (like Last-Event-ID)", json!({"type": "integer"}), false),
                         param("Last-Event-ID", "header", "replay events after this revision", json!({"type": "integer"}), false)],
                    None, json!({"200": {"description": "the event stream", "content": {"text/event-stream": {"schema": {"type": "string"}}}}})),
            },
            "/health": {"get": op("Liveness, store revision and job slots",
                vec![param("store", "query", "also count assemblies and quads (takes time in proportion to the store)", json!({"type": "boolean"}), false)],
                None, json!({"200": json_body("status")}))},
            "/openapi.json": {"get": op("This document", vec![], None, json!({"200": json_body("OpenAPI 3.1")}))},
        },
        "components": {
            "schemas": {
                "Problem": {
                    "type": "object",
                    "description": "RFC 9457 problem details",
                    "required": ["type", "title", "status", "detail"],
                    "properties": {
                        "type": {"type": "string", "format": "uri"},
                        "title": {"type": "string"},
                        "status": {"type": "integer"},
                        "detail": {"type": "string"},
                        "problems": {"type": "array", "items": {"type": "object"}}
                    }
                }
            },
            "securitySchemes": {
                "updateToken": {"type": "http", "scheme": "bearer", "description": "the --update-token the server was started with"}
            }
        }
    })
}

/// The handler.
pub async fn handler() -> Json<Value> {
    Json(document())
}
