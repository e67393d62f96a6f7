//! Importing an exported knowledge-base graph back from OWL (RDF/XML) or Turtle.
//!
//! The file must be one assembly ontology as `flexasm export` (or Protégé, after editing one)
//! writes it: one `owl:Ontology` whose IRI is an assembly graph IRI, individuals typed with the
//! schema's classes. Schema triples in a standalone export are recognised and left out. The graph
//! is checked against the schema before anything is written.

use std::collections::HashSet;
use std::path::Path;

use oxigraph::io::{RdfFormat, RdfParser};
use oxigraph::model::vocab::rdf;
use oxigraph::model::{NamedNode, NamedOrBlankNode, Quad, Term, Triple};

use crate::error::{Error, Problem, Result};
use crate::ontology::{self, Schema};
use crate::store::{AssemblyIris, AssemblySummary, KnowledgeBase};
use crate::vocab;

/// The RDF syntax a file name's extension announces, if any.
pub fn rdf_format(path: &Path) -> Option<RdfFormat> {
    match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
        "owl" | "rdf" | "xml" => Some(RdfFormat::RdfXml),
        "ttl" => Some(RdfFormat::Turtle),
        "nt" => Some(RdfFormat::NTriples),
        _ => None,
    }
}

/// Parses an RDF file into triples of its default graph.
pub fn read_triples(path: &Path, format: RdfFormat) -> Result<Vec<Triple>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_triples(&bytes, format, &format!("file://{}", path.display()), path)
}

/// Parses RDF bytes (a file's or a request body's) against base IRI `base`; `path` only names
/// the source in errors. Every triple is parsed before any is returned, so a syntax error late
/// in the input leaves nothing half-read.
pub fn parse_triples(
    bytes: &[u8],
    format: RdfFormat,
    base: &str,
    path: &Path,
) -> Result<Vec<Triple>> {
    let parser = RdfParser::from_format(format)
        .with_base_iri(base)
        .map_err(|e| Error::Usage(e.to_string()))?;
    parser
        .for_slice(bytes)
        .map(|q| {
            q.map(Triple::from).map_err(|e| Error::Rdf {
                file: path.to_path_buf(),
                message: format!("{e}; fix the syntax (the file must be {format})"),
            })
        })
        .collect()
}

/// Checks an assembly graph's triples and finds its graph IRI; drops schema triples.
pub fn prepare(path: &Path, triples: Vec<Triple>) -> Result<(NamedNode, Vec<Triple>)> {
    let schema_triples = ontology::schema_triples()?;
    let schema_set: HashSet<&Triple> = schema_triples.iter().collect();
    let schema_onto = NamedNode::new_unchecked(vocab::ONTOLOGY);
    // A standalone export carries the schema: its triples, and those about its blank nodes.
    let schema_bnodes: HashSet<String> = schema_subjects_blank(&triples, &schema_onto);
    let data: Vec<Triple> = triples
        .into_iter()
        .filter(|t| !schema_set.contains(t))
        .filter(|t| match &t.subject {
            NamedOrBlankNode::NamedNode(n) => {
                !n.as_str().starts_with(vocab::NS) && n.as_str() != vocab::ONTOLOGY
            }
            NamedOrBlankNode::BlankNode(b) => !schema_bnodes.contains(b.as_str()),
        })
        .collect();
    let owl_ontology = Term::NamedNode(NamedNode::new_unchecked(
        "http://www.w3.org/2002/07/owl#Ontology",
    ));
    let ontologies: Vec<&NamedOrBlankNode> = data
        .iter()
        .filter(|t| t.predicate == rdf::TYPE && t.object == owl_ontology)
        .map(|t| &t.subject)
        .collect();
    let graph = match ontologies.as_slice() {
        [NamedOrBlankNode::NamedNode(n)] if AssemblyIris::from_graph(n.as_str()).is_some() => n.clone(),
        [] => {
            return Err(Error::document(
                path,
                Problem::new(
                    "",
                    "no owl:Ontology of an assembly in the file",
                    "import a file written by `flexasm export` (its ontology IRI is https://flexasm.org/kb/<name>)",
                ),
            ))
        }
        [other] => {
            return Err(Error::document(
                path,
                Problem::new(
                    "",
                    format!("the ontology {other} is not an assembly graph IRI"),
                    format!("name the ontology {}<name>", vocab::DATA_NS),
                ),
            ))
        }
        _ => {
            return Err(Error::document(
                path,
                Problem::new("", "the file declares several owl:Ontology", "import one assembly per file"),
            ))
        }
    };
    // A stored assembly graph always imports the schema (a standalone export inlined it instead).
    let mut data = data;
    let imports = Triple::new(
        graph.clone(),
        NamedNode::new_unchecked("http://www.w3.org/2002/07/owl#imports"),
        schema_onto.clone(),
    );
    if !data.contains(&imports) {
        data.push(imports);
    }
    let schema = Schema::from_triples(&schema_triples);
    let findings = ontology::check_graph(&schema, &data);
    if !findings.is_empty() {
        return Err(Error::Document {
            file: path.to_path_buf(),
            problems: findings
                .into_iter()
                .map(|f| {
                    Problem::new(
                        f.subject,
                        f.message,
                        "correct the triple to match assembly_base.owl",
                    )
                })
                .collect(),
        });
    }
    Ok((graph, data))
}

/// Blank nodes reachable from schema-term subjects (unionOf lists and disjointness axioms).
fn schema_subjects_blank(triples: &[Triple], schema_onto: &NamedNode) -> HashSet<String> {
    let mut out = HashSet::new();
    let mut changed = true;
    while changed {
        changed = false;
        for t in triples {
            let from_schema = match &t.subject {
                NamedOrBlankNode::NamedNode(n) => {
                    n.as_str().starts_with(vocab::NS) || n == schema_onto
                }
                NamedOrBlankNode::BlankNode(b) => out.contains(b.as_str()),
            };
            let disjoint_axiom = matches!(&t.subject, NamedOrBlankNode::BlankNode(_))
                && t.predicate == rdf::TYPE
                && t.object.to_string() == "<http://www.w3.org/2002/07/owl#AllDisjointClasses>";
            if from_schema || disjoint_axiom {
                if let NamedOrBlankNode::BlankNode(b) = &t.subject {
                    changed |= out.insert(b.as_str().to_string());
                }
                if let Term::BlankNode(b) = &t.object {
                    changed |= out.insert(b.as_str().to_string());
                }
            }
        }
    }
    out
}

/// Imports an OWL/Turtle file as one assembly graph, atomically.
pub fn import_rdf(
    kb: &KnowledgeBase,
    path: &Path,
    format: RdfFormat,
    replace: bool,
) -> Result<AssemblySummary> {
    import_triples(kb, path, read_triples(path, format)?, replace)
}

/// Imports parsed triples as one assembly graph, atomically; `path` only names the source in
/// errors.
pub fn import_triples(
    kb: &KnowledgeBase,
    path: &Path,
    triples: Vec<Triple>,
    replace: bool,
) -> Result<AssemblySummary> {
    let (graph, data) = prepare(path, triples)?;
    let quads: Vec<Quad> = data
        .into_iter()
        .map(|t| t.in_graph(graph.clone()))
        .collect();
    kb.write_graph(&graph, &quads, replace)?;
    kb.summary(&graph)
}
