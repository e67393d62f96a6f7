//! The ontology stage: the `assembly_base.owl` schema, embedded in the binary.
//!
//! The RDF/XML file in `ontologies/` is the source; the Turtle copy beside it is generated from
//! it by [`schema_turtle`] (`flexasm ontology -f turtle`), and a test fails when it is stale.

mod check;
mod schema;

use oxigraph::io::{RdfFormat, RdfParser, RdfSerializer};
use oxigraph::model::{Graph, GraphName, NamedNode, Quad, Term, Triple};

pub use check::{check_graph, Finding};
pub use schema::Schema;

use crate::error::{Error, Result};
use crate::vocab;

/// The schema as written, RDF/XML.
pub const ASSEMBLY_BASE_OWL: &str = include_str!("../../ontologies/assembly_base.owl");

/// The schema's triples.
pub fn schema_triples() -> Result<Vec<Triple>> {
    RdfParser::from_format(RdfFormat::RdfXml)
        .with_base_iri(vocab::ONTOLOGY)
        .map_err(|e| Error::Store(e.to_string()))?
        .for_slice(ASSEMBLY_BASE_OWL.as_bytes())
        .map(|q| {
            q.map(Triple::from).map_err(|e| Error::Rdf {
                file: "ontologies/assembly_base.owl".into(),
                message: e.to_string(),
            })
        })
        .collect()
}

/// The schema's quads in its own named graph (the ontology IRI).
pub fn schema_quads() -> Result<Vec<Quad>> {
    let g = GraphName::NamedNode(NamedNode::new_unchecked(vocab::ONTOLOGY));
    Ok(schema_triples()?
        .into_iter()
        .map(|t| t.in_graph(g.clone()))
        .collect())
}

/// Well-known prefixes written into serialised output.
pub const PREFIXES: [(&str, &str); 6] = [
    ("rdf", "http://www.w3.org/1999/02/22-rdf-syntax-ns#"),
    ("rdfs", "http://www.w3.org/2000/01/rdf-schema#"),
    ("owl", "http://www.w3.org/2002/07/owl#"),
    ("xsd", "http://www.w3.org/2001/XMLSchema#"),
    ("dcterms", "http://purl.org/dc/terms/"),
    (vocab::PREFIX, vocab::NS),
];

/// Serialises triples deterministically: blank nodes canonicalised, triples sorted.
///
/// The same set of triples always yields the same bytes, which is what makes exports diffable
/// and reruns byte-identical.
pub fn serialize_sorted(
    triples: impl IntoIterator<Item = Triple>,
    format: RdfFormat,
    extra_prefixes: &[(&str, &str)],
) -> Result<Vec<u8>> {
    let mut sorted: Vec<Triple> = triples.into_iter().collect();
    let blank = sorted
        .iter()
        .any(|t| t.subject.is_blank_node() || t.object.is_blank_node());
    if blank {
        // Parsers name blank nodes at random; canonical labels make the output reproducible.
        let mut graph: Graph = sorted.into_iter().collect();
        graph.canonicalize(oxigraph::model::dataset::CanonicalizationAlgorithm::Unstable);
        sorted = graph.iter().map(|t| t.into_owned()).collect();
    }
    sorted.sort_unstable_by(triple_order);
    sorted.dedup();
    let mut ser = RdfSerializer::from_format(format);
    for (p, iri) in PREFIXES.iter().chain(extra_prefixes) {
        ser = ser
            .with_prefix(*p, *iri)
            .map_err(|e| Error::Store(e.to_string()))?;
    }
    let mut w = ser.for_writer(Vec::new());
    for t in &sorted {
        w.serialize_triple(t)
            .map_err(|e| Error::Store(e.to_string()))?;
    }
    w.finish().map_err(|e| Error::Store(e.to_string()))
}

const RDF_TYPE: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type";
const NAMED_INDIVIDUAL: &str = "http://www.w3.org/2002/07/owl#NamedIndividual";

/// Output order: by subject; per subject its class first (RDF/XML then writes
/// `<fa:Part rdf:about=..>`), then `owl:NamedIndividual`, then the other triples by predicate
/// and object. Compares borrowed strings only: this runs on millions of triples.
fn triple_order(a: &Triple, b: &Triple) -> std::cmp::Ordering {
    fn subject(t: &Triple) -> (bool, &str) {
        match &t.subject {
            oxigraph::model::NamedOrBlankNode::NamedNode(n) => (false, n.as_str()),
            oxigraph::model::NamedOrBlankNode::BlankNode(b) => (true, b.as_str()),
        }
    }
    fn object(t: &Term) -> (u8, &str, &str, &str) {
        match t {
            Term::NamedNode(n) => (0, n.as_str(), "", ""),
            Term::BlankNode(b) => (1, b.as_str(), "", ""),
            Term::Literal(l) => (
                2,
                l.value(),
                l.datatype().as_str(),
                l.language().unwrap_or(""),
            ),
            #[allow(unreachable_patterns)]
            _ => (3, "", "", ""),
        }
    }
    let rank = |t: &Triple| {
        let is_type = t.predicate.as_str() == RDF_TYPE;
        let ni = matches!(&t.object, Term::NamedNode(n) if n.as_str() == NAMED_INDIVIDUAL);
        (!is_type, ni)
    };
    subject(a)
        .cmp(&subject(b))
        .then_with(|| rank(a).cmp(&rank(b)))
        .then_with(|| a.predicate.as_str().cmp(b.predicate.as_str()))
        .then_with(|| object(&a.object).cmp(&object(&b.object)))
}

/// The schema as Turtle, as committed in `ontologies/assembly_base.ttl`.
pub fn schema_turtle() -> Result<String> {
    let bytes = serialize_sorted(schema_triples()?, RdfFormat::Turtle, &[])?;
    let body = String::from_utf8(bytes).map_err(|e| Error::Store(e.to_string()))?;
    Ok(format!(
        "# Generated from assembly_base.owl by `flexasm ontology -f turtle`; do not edit.\n{body}"
    ))
}
