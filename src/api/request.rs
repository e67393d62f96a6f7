//! Reading requests: query parameters, bodies, content types and the update token, each
//! failing with a problem that names the parameter or header and the fix.

use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use oxigraph::model::NamedNode;

use super::problem::{ApiError, Kind};
use super::AppState;

/// Decoded `key=value` pairs of a query string or form body, in order, repeats kept (the
/// SPARQL protocol repeats `default-graph-uri` and `named-graph-uri`).
#[derive(Debug, Clone, Default)]
pub struct Params(pub Vec<(String, String)>);

impl Params {
    /// Parses `application/x-www-form-urlencoded` text (a query string or a form body).
    pub fn parse(text: &str) -> Self {
        Params(
            form_urlencoded::parse(text.as_bytes())
                .map(|(k, v)| (k.into_owned(), v.into_owned()))
                .collect(),
        )
    }

    /// The pairs of `other` added after these.
    pub fn merged(mut self, other: Params) -> Self {
        self.0.extend(other.0);
        self
    }

    /// Every value of `key`.
    pub fn all(&self, key: &str) -> Vec<&str> {
        self.0
            .iter()
            .filter(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .collect()
    }

    /// Whether `key` is present (with or without a value).
    pub fn has(&self, key: &str) -> bool {
        self.0.iter().any(|(k, _)| k == key)
    }

    /// The value of `key`, which may be given at most once.
    pub fn one(&self, key: &str) -> Result<Option<&str>, ApiError> {
        match self.all(key).as_slice() {
            [] => Ok(None),
            [v] => Ok(Some(v)),
            many => Err(ApiError::new(
                Kind::BadParameter,
                format!(
                    "parameter `{key}` is given {} times; give it once",
                    many.len()
                ),
            )),
        }
    }

    /// A boolean parameter: absent → `false`; `true`/`1`/empty → `true`; `false`/`0` → `false`.
    pub fn flag(&self, key: &str) -> Result<bool, ApiError> {
        match self.one(key)? {
            None => Ok(false),
            Some("" | "true" | "1") => Ok(true),
            Some("false" | "0") => Ok(false),
            Some(other) => Err(ApiError::new(
                Kind::BadParameter,
                format!("parameter `{key}={other}` is not a boolean; write `{key}=true` or `{key}=false`"),
            )),
        }
    }

    /// A positive integer parameter within `range`, `default` when absent.
    pub fn number(
        &self,
        key: &str,
        default: usize,
        range: std::ops::RangeInclusive<usize>,
    ) -> Result<usize, ApiError> {
        let Some(text) = self.one(key)? else {
            return Ok(default);
        };
        match text.parse::<usize>() {
            Ok(n) if range.contains(&n) => Ok(n),
            _ => Err(ApiError::new(
                Kind::BadParameter,
                format!(
                    "parameter `{key}={text}` must be an integer from {} to {}",
                    range.start(),
                    range.end()
                ),
            )),
        }
    }

    /// The IRIs given as `key`, each checked to be absolute.
    pub fn iris(&self, key: &str) -> Result<Vec<NamedNode>, ApiError> {
        self.all(key)
            .into_iter()
            .map(|v| graph_iri(key, v))
            .collect()
    }
}

/// A graph IRI from parameter `key`, which must be an absolute IRI.
pub fn graph_iri(key: &str, value: &str) -> Result<NamedNode, ApiError> {
    NamedNode::new(value).map_err(|e| {
        ApiError::new(
            Kind::BadGraphIri,
            format!("`{key}={value}` is not an absolute IRI ({e}); give a full IRI such as https://flexasm.org/kb/bdu, percent-encoded in the query string"),
        )
    })
}

/// The parameters of the request's query string.
pub fn query_params(query: Option<&str>) -> Params {
    query.map(Params::parse).unwrap_or_default()
}

/// The media type of the request body, lower-cased, without parameters (`None` if absent).
pub fn content_type(headers: &HeaderMap) -> Option<String> {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or_default()
                .trim()
                .to_ascii_lowercase()
        })
        .filter(|v| !v.is_empty())
}

/// The problem for a body of the wrong (or no) content type.
pub fn unsupported(got: Option<&str>, accepted: &[&str], what: &str) -> ApiError {
    ApiError::new(
        Kind::UnsupportedMediaType,
        format!(
            "{what}: the body's Content-Type is {}; send one of {}",
            got.map(|g| format!("`{g}`"))
                .unwrap_or_else(|| "missing".into()),
            accepted.join(", ")
        ),
    )
}

/// The body as UTF-8 text.
pub fn utf8(bytes: &Bytes, what: &str) -> Result<String, ApiError> {
    String::from_utf8(bytes.to_vec()).map_err(|e| {
        ApiError::new(
            Kind::BadBody,
            format!(
                "{what}: the body is not UTF-8 (at byte {}); send UTF-8 text",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// The whole request body, within `--body-limit`; a larger body is refused with a problem
/// that names the limit (axum's own rejection would be plain text).
pub struct Body(pub Bytes);

impl FromRequest<AppState> for Body {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, ApiError> {
        let limit = state.config().body_limit;
        Bytes::from_request(req, state)
            .await
            .map(Body)
            .map_err(|r| {
                if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::new(
                        Kind::BodyTooLarge,
                        format!("the request body is larger than the server's limit of {limit} bytes; send a smaller body, or restart the server with a larger --body-limit"),
                    )
                } else {
                    ApiError::new(Kind::BadBody, format!("reading the body: {}", r.body_text()))
                }
            })
    }
}

/// The answer to a successful write: `status`, and the store revision it made in
/// `X-Flexasm-Revision` (the `id` of its event on `/events`).
pub fn written(status: StatusCode, revision: u64) -> Response {
    (status, [("x-flexasm-revision", revision.to_string())]).into_response()
}

/// Checks the update token for a write (`what` names it in the refusal).
///
/// Without `--update-token` writes through this path are disabled; with one, the request must
/// carry `Authorization: Bearer <token>`. The comparison takes the same time wherever the
/// tokens differ.
pub fn require_token(state: &AppState, headers: &HeaderMap, what: &str) -> Result<(), ApiError> {
    let Some(token) = state.config().update_token.as_deref() else {
        return Err(ApiError::new(
            Kind::UpdatesDisabled,
            format!("{what} is refused: the server was started without --update-token, so it accepts no raw writes; restart it with `flexasm serve --update-token <secret>` and send `Authorization: Bearer <secret>`"),
        ));
    };
    let given = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    match given {
        None => Err(ApiError::new(
            Kind::MissingToken,
            format!("{what} needs the update token; send the header `Authorization: Bearer <token>`"),
        )
        .header(header::WWW_AUTHENTICATE, "Bearer")),
        Some(g) if constant_time_eq(g.trim().as_bytes(), token.as_bytes()) => Ok(()),
        Some(_) => Err(ApiError::new(
            Kind::BadToken,
            format!("{what} is refused: the bearer token is not the one the server was started with (--update-token)"),
        )),
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for (i, x) in a.iter().enumerate() {
        diff |= usize::from(x ^ b.get(i).copied().unwrap_or(!x));
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_keep_repeats_and_check_values() {
        let p = Params::parse("a=1&b=x%20y&a=2&flag&n=3&bad=yes");
        assert_eq!(p.all("a"), ["1", "2"]);
        assert!(p.one("a").is_err());
        assert_eq!(p.one("b").unwrap(), Some("x y"));
        assert!(p.flag("flag").unwrap());
        assert!(!p.flag("absent").unwrap());
        assert!(p.flag("bad").is_err());
        assert_eq!(p.number("n", 2, 1..=16).unwrap(), 3);
        assert_eq!(p.number("m", 2, 1..=16).unwrap(), 2);
        assert!(p.number("b", 2, 1..=16).is_err());
    }

    #[test]
    fn tokens_compare_whole() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secret2"));
        assert!(!constant_time_eq(b"", b"x"));
    }
}
