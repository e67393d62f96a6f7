//! Content negotiation: the `Accept` header against what an endpoint can write.
//!
//! SPARQL clients send lists such as SPARQLWrapper's
//! `application/sparql-results+json,application/json,text/javascript,application/javascript`, with
//! or without q-values, so this is a real RFC 9110 §12.5.1 match: the offer with the highest
//! quality wins, more specific ranges override wildcards, ties go to the server's order.

use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use oxigraph::io::RdfFormat;
use oxigraph::sparql::results::QueryResultsFormat;

use super::problem::{ApiError, Kind};

/// What SELECT and ASK results can be written as, canonical type first per format.
pub const RESULT_OFFERS: [(&str, QueryResultsFormat); 8] = [
    ("application/sparql-results+json", QueryResultsFormat::Json),
    ("application/json", QueryResultsFormat::Json),
    ("application/sparql-results+xml", QueryResultsFormat::Xml),
    ("application/xml", QueryResultsFormat::Xml),
    ("text/xml", QueryResultsFormat::Xml),
    ("text/csv", QueryResultsFormat::Csv),
    ("text/tab-separated-values", QueryResultsFormat::Tsv),
    ("text/plain", QueryResultsFormat::Tsv),
];

/// What graphs (CONSTRUCT, DESCRIBE, Graph Store GET) can be written as.
pub const GRAPH_OFFERS: [(&str, RdfFormat); 8] = [
    ("text/turtle", RdfFormat::Turtle),
    ("application/x-turtle", RdfFormat::Turtle),
    ("application/turtle", RdfFormat::Turtle),
    ("application/rdf+xml", RdfFormat::RdfXml),
    ("application/xml", RdfFormat::RdfXml),
    ("text/xml", RdfFormat::RdfXml),
    ("application/n-triples", RdfFormat::NTriples),
    ("text/plain", RdfFormat::NTriples),
];

/// The RDF syntaxes the server reads, by the request's `Content-Type`.
pub const RDF_INPUTS: [(&str, RdfFormat); 5] = [
    ("text/turtle", RdfFormat::Turtle),
    ("application/x-turtle", RdfFormat::Turtle),
    ("application/rdf+xml", RdfFormat::RdfXml),
    ("application/n-triples", RdfFormat::NTriples),
    ("text/plain", RdfFormat::NTriples),
];

/// The RDF format a request body's media type announces.
pub fn rdf_input(media_type: &str) -> Option<RdfFormat> {
    RDF_INPUTS
        .iter()
        .find(|(m, _)| *m == media_type)
        .map(|(_, f)| *f)
}

/// A `200` with the negotiated media type and `Vary: Accept` (caches must key on it).
pub fn represented(media: &'static str, body: Vec<u8>) -> Response {
    (
        StatusCode::OK,
        [(header::CONTENT_TYPE, media), (header::VARY, "Accept")],
        body,
    )
        .into_response()
}

/// One media range of an `Accept` header.
struct Range {
    kind: String,
    sub: String,
    q: f32,
}

fn parse_accept(accept: &str) -> Vec<Range> {
    accept
        .split(',')
        .filter_map(|item| {
            let mut parts = item.split(';');
            let media = parts.next()?.trim().to_ascii_lowercase();
            let (kind, sub) = media.split_once('/')?;
            let mut q = 1.0;
            for p in parts {
                if let Some((k, v)) = p.split_once('=') {
                    if k.trim().eq_ignore_ascii_case("q") {
                        q = v.trim().parse().unwrap_or(0.0);
                    }
                }
            }
            Some(Range {
                kind: kind.trim().to_string(),
                sub: sub.trim().to_string(),
                q,
            })
        })
        .collect()
}

/// The quality `ranges` give `media`: that of the most specific matching range, 0 if none.
fn quality(ranges: &[Range], media: &str) -> f32 {
    let (kind, sub) = media.split_once('/').unwrap_or((media, ""));
    let mut best: Option<(u8, f32)> = None;
    for r in ranges {
        let specificity = match (r.kind.as_str(), r.sub.as_str()) {
            (k, s) if k == kind && s == sub => 2,
            (k, "*") if k == kind => 1,
            ("*", "*") => 0,
            _ => continue,
        };
        if best.is_none_or(|(s, _)| specificity > s) {
            best = Some((specificity, r.q));
        }
    }
    best.map(|(_, q)| q).unwrap_or(0.0)
}

/// Picks the offer `accept` prefers; the first offer if the header is absent or empty.
/// Answers with the canonical media type of the chosen format (the first offer of it).
pub fn choose<T: Copy + PartialEq>(
    accept: Option<&str>,
    offers: &[(&'static str, T)],
    what: &str,
) -> Result<(&'static str, T), ApiError> {
    let canonical = |f: T| {
        offers
            .iter()
            .find(|(_, g)| *g == f)
            .map(|(m, _)| *m)
            .unwrap_or(offers[0].0)
    };
    let ranges = match accept.map(str::trim) {
        None | Some("") => return Ok(offers[0]),
        Some(a) => parse_accept(a),
    };
    let mut best: Option<(f32, T)> = None;
    for (media, format) in offers {
        let q = quality(&ranges, media);
        if q > 0.0 && best.is_none_or(|(b, _)| q > b) {
            best = Some((q, *format));
        }
    }
    match best {
        Some((_, f)) => Ok((canonical(f), f)),
        None => Err(ApiError::new(
            Kind::NotAcceptable,
            format!(
                "{what} can be written as {}, and the Accept header `{}` allows none of them; send one of those types (or */*)",
                offers.iter().map(|(m, _)| *m).collect::<Vec<_>>().join(", "),
                accept.unwrap_or_default()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_by_quality_and_specificity() {
        let pick = |a: &str| choose(Some(a), &RESULT_OFFERS, "results").map(|(m, _)| m);
        assert_eq!(
            pick("application/sparql-results+json,application/json,text/javascript").unwrap(),
            "application/sparql-results+json"
        );
        assert_eq!(pick("text/csv").unwrap(), "text/csv");
        assert_eq!(
            pick("text/*;q=0.5, application/sparql-results+xml").unwrap(),
            "application/sparql-results+xml"
        );
        assert_eq!(
            pick("text/csv;q=0.2, */*;q=0.1").unwrap(),
            "text/csv",
            "the specific range's q wins over the wildcard's"
        );
        assert_eq!(
            pick("application/json").unwrap(),
            "application/sparql-results+json"
        );
        assert!(pick("image/png").is_err());
        assert!(pick("text/csv;q=0").is_err());
        assert_eq!(
            choose(None, &GRAPH_OFFERS, "g").unwrap().0,
            "text/turtle",
            "no Accept: the first offer"
        );
        assert_eq!(
            choose(Some("application/rdf+xml"), &GRAPH_OFFERS, "g")
                .unwrap()
                .1,
            RdfFormat::RdfXml
        );
    }
}
