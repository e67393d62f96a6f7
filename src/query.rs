//! SPARQL over the knowledge base, with output for people (tables) and programs (JSON, CSV, TSV,
//! XML; Turtle, N-Triples or RDF/XML for graph results).
//!
//! The usual prefixes (`fa:`, `rdf:`, `rdfs:`, `owl:`, `xsd:`) are predeclared, so a query
//! typed at the command line need not repeat them.

use std::io::Write;

use oxigraph::io::RdfSerializer;
use oxigraph::model::{GraphName, NamedNode, Term, Triple};
use oxigraph::sparql::results::{QueryResultsFormat, QueryResultsSerializer};
use oxigraph::sparql::{QueryResults, SparqlEvaluator};

use crate::error::{Error, Result};
use crate::export::ExportFormat;
use crate::ontology::PREFIXES;
use crate::store::KnowledgeBase;

/// Output formats of `flexasm query`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputFormat {
    /// Aligned columns with prefixed names (graph results fall back to Turtle).
    #[default]
    Table,
    /// SPARQL 1.1 Query Results JSON.
    Json,
    /// SPARQL 1.1 Query Results CSV.
    Csv,
    /// SPARQL 1.1 Query Results TSV.
    Tsv,
    /// SPARQL Query Results XML.
    Xml,
}

/// What a query's default graph is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Scope {
    /// The union of all graphs, so `?p a fa:Part` finds parts of every assembly.
    #[default]
    Union,
    /// One assembly's graph, the way the per-assembly queries in `queries/` are written.
    Graph(NamedNode),
}

/// A SPARQL evaluator with the usual prefixes predeclared (the CLI's `query` and the HTTP
/// API's `/sparql` and `/update` read queries the same way).
pub fn evaluator() -> Result<SparqlEvaluator> {
    let mut evaluator = SparqlEvaluator::new();
    for (p, iri) in PREFIXES {
        evaluator = evaluator
            .with_prefix(p, iri)
            .map_err(|e| Error::Sparql(e.to_string()))?;
    }
    Ok(evaluator)
}

/// Runs `sparql` on `kb` and writes the results to `out`.
pub fn run_query(
    kb: &KnowledgeBase,
    sparql: &str,
    scope: &Scope,
    format: OutputFormat,
    out: &mut dyn Write,
) -> Result<()> {
    let mut prepared = evaluator()?
        .parse_query(sparql)
        .map_err(|e| Error::Sparql(format!("{e}; correct the query syntax")))?;
    match scope {
        Scope::Union => prepared.dataset_mut().set_default_graph_as_union(),
        Scope::Graph(g) => prepared
            .dataset_mut()
            .set_default_graph(vec![GraphName::NamedNode(g.clone())]),
    }
    let results = prepared
        .on_store(kb.store())
        .execute()
        .map_err(|e| Error::Sparql(e.to_string()))?;
    let io = |e: std::io::Error| Error::Usage(format!("writing the results: {e}"));
    let results_format = match format {
        OutputFormat::Table => None,
        OutputFormat::Json => Some(QueryResultsFormat::Json),
        OutputFormat::Csv => Some(QueryResultsFormat::Csv),
        OutputFormat::Tsv => Some(QueryResultsFormat::Tsv),
        OutputFormat::Xml => Some(QueryResultsFormat::Xml),
    };
    match results {
        QueryResults::Boolean(b) => match results_format {
            None => writeln!(out, "{b}").map_err(io),
            Some(f) => QueryResultsSerializer::from_format(f)
                .serialize_boolean_to_writer(out, b)
                .map(|_| ())
                .map_err(io),
        },
        QueryResults::Solutions(solutions) => {
            let vars = solutions.variables().to_vec();
            let rows: Vec<Vec<Option<Term>>> = solutions
                .map(|s| {
                    s.map(|s| vars.iter().map(|v| s.get(v).cloned()).collect())
                        .map_err(|e| Error::Sparql(e.to_string()))
                })
                .collect::<Result<_>>()?;
            match results_format {
                None => {
                    let header: Vec<String> = vars.iter().map(|v| v.as_str().to_string()).collect();
                    let body: Vec<Vec<String>> = rows
                        .iter()
                        .map(|r| {
                            r.iter()
                                .map(|t| t.as_ref().map(short).unwrap_or_default())
                                .collect()
                        })
                        .collect();
                    out.write_all(render_table(&header, &body).as_bytes())
                        .map_err(io)
                }
                Some(f) => {
                    let mut ser = QueryResultsSerializer::from_format(f)
                        .serialize_solutions_to_writer(out, vars.clone())
                        .map_err(io)?;
                    for r in &rows {
                        ser.serialize(
                            vars.iter()
                                .zip(r)
                                .filter_map(|(v, t)| t.as_ref().map(|t| (v.as_ref(), t.as_ref()))),
                        )
                        .map_err(io)?;
                    }
                    ser.finish().map(|_| ()).map_err(io)
                }
            }
        }
        QueryResults::Graph(triples) => {
            let triples: Vec<Triple> = triples
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| Error::Sparql(e.to_string()))?;
            let mut ser = RdfSerializer::from_format(ExportFormat::Turtle.rdf_format());
            for (p, iri) in PREFIXES {
                ser = ser
                    .with_prefix(p, iri)
                    .map_err(|e| Error::Sparql(e.to_string()))?;
            }
            let mut w = ser.for_writer(out);
            for t in &triples {
                w.serialize_triple(t).map_err(io)?;
            }
            w.finish().map(|_| ()).map_err(io)
        }
    }
}

/// A term as a person reads it: IRIs with known prefixes shortened, literals by value.
pub fn short(term: &Term) -> String {
    match term {
        Term::NamedNode(n) => {
            for (p, iri) in PREFIXES {
                if let Some(local) = n.as_str().strip_prefix(iri) {
                    return format!("{p}:{local}");
                }
            }
            format!("<{}>", n.as_str())
        }
        Term::Literal(l) => l.value().to_string(),
        other => other.to_string(),
    }
}

/// Renders aligned columns with a header rule.
pub fn render_table(header: &[String], rows: &[Vec<String>]) -> String {
    let columns = rows
        .iter()
        .map(Vec::len)
        .chain([header.len()])
        .max()
        .unwrap_or(0);
    let mut widths = vec![0; columns];
    for r in rows.iter().chain([&header.to_vec()]) {
        for (i, c) in r.iter().enumerate() {
            widths[i] = widths[i].max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count())))
            .collect::<Vec<_>>()
            .join("  ");
        s.truncate(s.trim_end().len());
        s.push('\n');
        s
    };
    let mut out = line(header);
    out.push_str(&line(
        &widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>(),
    ));
    for r in rows {
        out.push_str(&line(r));
    }
    out
}
