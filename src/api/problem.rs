//! Errors as `application/problem+json` (RFC 9457): every refusal of the server names the kind
//! of problem (`type`), what went wrong and where (`detail`), and how to fix it.
//!
//! A client can branch on `type` (stable, one per [`Kind`], listed in docs/http-api.md) and show
//! `detail` to a person. Handlers build an [`ApiError`]; [`ensure_problem`] rewrites anything
//! else that leaves the server with an error status (axum's own rejections), so no error
//! escapes in another format.

use axum::body::Body;
use axum::http::{header, HeaderName, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::{json, Map, Value};

use crate::error::{Error, Problem};

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Base of the `type` URIs; the fragment-free slug after it names the kind.
pub const TYPE_BASE: &str = "https://flexasm.org/problems/";

/// The kinds of problem the server reports, each with a fixed status and title.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// No route has this path.
    UnknownRoute,
    /// The route exists, the method does not.
    MethodNotAllowed,
    /// The body exceeds `--body-limit`.
    BodyTooLarge,
    /// The body's `Content-Type` is not one the endpoint reads.
    UnsupportedMediaType,
    /// No representation matches the `Accept` header.
    NotAcceptable,
    /// A query parameter is missing, repeated or malformed.
    BadParameter,
    /// The body cannot be read (not UTF-8, an empty form, …).
    BadBody,
    /// The SPARQL query or update does not parse, or fails while evaluated.
    SparqlSyntax,
    /// SPARQL Update is off: the server was started without `--update-token`.
    UpdatesDisabled,
    /// A write needs `Authorization: Bearer <token>` and the request has none.
    MissingToken,
    /// The bearer token is not the server's.
    BadToken,
    /// A graph IRI is not an absolute IRI.
    BadGraphIri,
    /// An RDF body (Turtle, RDF/XML, N-Triples) does not parse.
    RdfSyntax,
    /// An assembly document (or assembly graph) breaks the format or the modelling rules.
    InvalidDocument,
    /// The graph is the schema's, which the server loads itself.
    ReadOnlyGraph,
    /// No such assembly.
    UnknownAssembly,
    /// An assembly of that name is in the store already.
    DuplicateAssembly,
    /// No such named graph.
    UnknownGraph,
    /// The assembly has no plan yet.
    NotPlanned,
    /// The assembly has no interpretation (in this server process) yet.
    NotInterpreted,
    /// The interpretation fails the experts' checks, so it is not executed.
    ChecksFailed,
    /// The assembly is being executed already.
    JobRunning,
    /// No such job.
    UnknownJob,
    /// No backend of that name.
    UnknownBackend,
    /// `--max-jobs` jobs are queued or running.
    TooManyJobs,
    /// The query ran longer than `--query-timeout` and was cancelled.
    QueryTimeout,
    /// The assembly's data does not support the step (e.g. a graph without snapshots).
    Unprocessable,
    /// A failure of the server itself.
    Internal,
}

impl Kind {
    /// The slug after [`TYPE_BASE`], the HTTP status and the title.
    pub fn describe(self) -> (&'static str, StatusCode, &'static str) {
        use Kind::*;
        use StatusCode as S;
        match self {
            UnknownRoute => ("unknown-route", S::NOT_FOUND, "No such endpoint"),
            MethodNotAllowed => (
                "method-not-allowed",
                S::METHOD_NOT_ALLOWED,
                "Method not allowed",
            ),
            BodyTooLarge => (
                "body-too-large",
                S::PAYLOAD_TOO_LARGE,
                "Request body too large",
            ),
            UnsupportedMediaType => (
                "unsupported-media-type",
                S::UNSUPPORTED_MEDIA_TYPE,
                "Unsupported content type",
            ),
            NotAcceptable => (
                "not-acceptable",
                S::NOT_ACCEPTABLE,
                "No acceptable representation",
            ),
            BadParameter => ("bad-parameter", S::BAD_REQUEST, "Bad query parameter"),
            BadBody => ("bad-body", S::BAD_REQUEST, "Unreadable request body"),
            SparqlSyntax => ("sparql", S::BAD_REQUEST, "SPARQL error"),
            UpdatesDisabled => ("updates-disabled", S::FORBIDDEN, "Writes are disabled"),
            MissingToken => ("missing-token", S::FORBIDDEN, "Update token required"),
            BadToken => ("bad-token", S::FORBIDDEN, "Wrong update token"),
            BadGraphIri => ("bad-graph-iri", S::BAD_REQUEST, "Bad graph IRI"),
            RdfSyntax => ("rdf-syntax", S::BAD_REQUEST, "Malformed RDF"),
            InvalidDocument => (
                "invalid-document",
                S::UNPROCESSABLE_ENTITY,
                "Invalid assembly",
            ),
            ReadOnlyGraph => ("read-only-graph", S::FORBIDDEN, "Read-only graph"),
            UnknownAssembly => ("unknown-assembly", S::NOT_FOUND, "No such assembly"),
            DuplicateAssembly => ("duplicate-assembly", S::CONFLICT, "Assembly already exists"),
            UnknownGraph => ("unknown-graph", S::NOT_FOUND, "No such graph"),
            NotPlanned => ("not-planned", S::CONFLICT, "Assembly not planned"),
            NotInterpreted => ("not-interpreted", S::CONFLICT, "Assembly not interpreted"),
            ChecksFailed => (
                "checks-failed",
                S::CONFLICT,
                "Interpretation fails the checks",
            ),
            JobRunning => ("job-running", S::CONFLICT, "Assembly already executing"),
            UnknownJob => ("unknown-job", S::NOT_FOUND, "No such job"),
            UnknownBackend => ("unknown-backend", S::BAD_REQUEST, "No such backend"),
            TooManyJobs => ("too-many-jobs", S::TOO_MANY_REQUESTS, "Too many jobs"),
            QueryTimeout => ("query-timeout", S::SERVICE_UNAVAILABLE, "Query timed out"),
            Unprocessable => (
                "unprocessable",
                S::UNPROCESSABLE_ENTITY,
                "Step not possible for this assembly",
            ),
            Internal => ("internal", S::INTERNAL_SERVER_ERROR, "Internal error"),
        }
    }
}

/// An error response: a [`Kind`], a detail naming the place and the fix, and optional extension
/// members and headers.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// What kind of problem.
    pub kind: Kind,
    /// What went wrong, where, and how to fix it.
    pub detail: String,
    /// Extension members (RFC 9457 §3.2), e.g. `problems` for a document's findings.
    pub extra: Map<String, Value>,
    /// Extra headers (`Allow`, `Retry-After`, `WWW-Authenticate`).
    pub headers: Vec<(HeaderName, HeaderValue)>,
}

impl ApiError {
    /// A problem of `kind`.
    pub fn new(kind: Kind, detail: impl Into<String>) -> Self {
        ApiError {
            kind,
            detail: detail.into(),
            extra: Map::new(),
            headers: Vec::new(),
        }
    }

    /// The same problem with an extension member.
    pub fn with(mut self, key: &str, value: Value) -> Self {
        self.extra.insert(key.to_string(), value);
        self
    }

    /// The same problem with a response header.
    pub fn header(mut self, name: HeaderName, value: &'static str) -> Self {
        self.headers.push((name, HeaderValue::from_static(value)));
        self
    }

    /// The HTTP status.
    pub fn status(&self) -> StatusCode {
        self.kind.describe().1
    }

    /// An internal failure (a bug or a store failure), with what was being done.
    pub fn internal(doing: &str, e: impl std::fmt::Display) -> Self {
        ApiError::new(Kind::Internal, format!("{doing}: {e}"))
    }

    /// The problem JSON body.
    pub fn body(&self) -> Value {
        let (slug, status, title) = self.kind.describe();
        let mut body = json!({
            "type": format!("{TYPE_BASE}{slug}"),
            "title": title,
            "status": status.as_u16(),
            "detail": self.detail,
        });
        if let Value::Object(map) = &mut body {
            map.extend(self.extra.clone());
        }
        body
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut response = (
            self.status(),
            [(header::CONTENT_TYPE, PROBLEM_JSON)],
            self.body().to_string(),
        )
            .into_response();
        for (name, value) in self.headers {
            response.headers_mut().insert(name, value);
        }
        response
    }
}

fn problems_json(problems: &[Problem]) -> Value {
    Value::Array(
        problems
            .iter()
            .map(|p| json!({"path": p.path, "message": p.message, "fix": p.fix, "code": p.code}))
            .collect(),
    )
}

impl From<Error> for ApiError {
    /// Maps a library error to its HTTP kind, with fixes phrased for HTTP clients.
    fn from(e: Error) -> Self {
        match e {
            Error::Document { problems, .. } => {
                let detail = problems
                    .iter()
                    .map(|p| p.to_string().replacen("<request body>: ", "", 1))
                    .collect::<Vec<_>>()
                    .join("\n");
                ApiError::new(
                    Kind::InvalidDocument,
                    format!("nothing was written; {detail}"),
                )
                .with("problems", problems_json(&problems))
            }
            Error::Rdf { message, .. } => ApiError::new(
                Kind::RdfSyntax,
                format!("request body: {message}; nothing was written"),
            ),
            Error::Sparql(m) => ApiError::new(Kind::SparqlSyntax, m),
            Error::UnknownAssembly(a) => ApiError::new(
                Kind::UnknownAssembly,
                format!("no assembly `{a}` in the store; GET /assemblies lists them, POST /assemblies imports one"),
            ),
            Error::DuplicateAssembly(a) => ApiError::new(
                Kind::DuplicateAssembly,
                format!("assembly <{a}> is already in the store; give the document another `name`, or POST with ?replace=true and the update token"),
            ),
            Error::Usage(m) => ApiError::new(Kind::BadParameter, m),
            Error::Io { path, source } => {
                ApiError::internal(&format!("reading {}", path.display()), source)
            }
            Error::Store(m) => ApiError::new(Kind::Internal, format!("store: {m}")),
        }
    }
}

/// The detail for an unknown path.
pub async fn unknown_route(uri: axum::http::Uri) -> ApiError {
    ApiError::new(
        Kind::UnknownRoute,
        format!(
            "no endpoint at `{}`; GET /openapi.json lists every endpoint",
            uri.path()
        ),
    )
}

/// The detail for a known path with an unsupported method.
pub async fn method_not_allowed(method: axum::http::Method, uri: axum::http::Uri) -> ApiError {
    ApiError::new(
        Kind::MethodNotAllowed,
        format!(
            "`{method} {}` is not supported; GET /openapi.json lists the methods of each endpoint",
            uri.path()
        ),
    )
}

/// Rewrites any error response that is not problem+json yet (axum's extractor rejections, e.g.
/// a malformed path segment) into one, keeping its status and text as the detail.
pub async fn ensure_problem(response: Response) -> Response {
    let status = response.status();
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if !(status.is_client_error() || status.is_server_error()) || is_problem {
        return response;
    }
    let (parts, body) = response.into_parts();
    let text = axum::body::to_bytes(body, 64 * 1024)
        .await
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_default();
    let kind = match status {
        StatusCode::NOT_FOUND => Kind::UnknownRoute,
        StatusCode::METHOD_NOT_ALLOWED => Kind::MethodNotAllowed,
        StatusCode::PAYLOAD_TOO_LARGE => Kind::BodyTooLarge,
        StatusCode::UNSUPPORTED_MEDIA_TYPE => Kind::UnsupportedMediaType,
        s if s.is_client_error() => Kind::BadParameter,
        _ => Kind::Internal,
    };
    let detail = if text.is_empty() {
        status
            .canonical_reason()
            .unwrap_or("request refused")
            .to_string()
    } else {
        text
    };
    let body = ApiError::new(kind, detail).body();
    let mut out = Response::from_parts(parts, Body::from(body.to_string()));
    *out.status_mut() = status;
    out.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    out.headers_mut().remove(header::CONTENT_LENGTH);
    out
}
