//! The knowledge base: an embedded oxigraph store holding the schema and one named graph per
//! assembly.
//!
//! The store is in memory by default. With the `rocksdb` cargo feature it can live in a
//! directory (`KnowledgeBase::open`, with the `rocksdb` feature). Every write of an assembly is one transaction: either
//! all its triples land, or none do.

pub mod iri;
pub mod rows;
mod triples;

use oxigraph::model::{
    GraphName, GraphNameRef, NamedNode, NamedNodeRef, NamedOrBlankNode, Quad, Term, Triple,
};
use oxigraph::sparql::{QueryResults, SparqlEvaluator};
use oxigraph::store::Store;

use crate::analyze::Analysis;
use crate::error::{Error, Result};
use crate::model::Assembly;
use crate::ontology;
use crate::vocab;
pub use iri::AssemblyIris;
pub use triples::write_assembly;

/// Counts the parts, relations and snapshots of one assembly graph.
const ASSEMBLY_SUMMARY: &str = include_str!("../../queries/assembly_summary.rq");

/// Density used for primitive parts that give no mass (kg/m³).
pub const DEFAULT_DENSITY: f64 = 1000.0;

/// A short description of an assembly in the store.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AssemblySummary {
    /// Assembly name.
    pub name: String,
    /// The named graph (= exported ontology IRI).
    pub graph: String,
    /// Number of parts.
    pub parts: usize,
    /// Number of relations.
    pub relations: usize,
    /// Number of snapshots.
    pub snapshots: usize,
    /// Number of triples in the graph.
    pub triples: usize,
}

/// The embedded knowledge base.
pub struct KnowledgeBase {
    store: Store,
}

impl KnowledgeBase {
    /// An in-memory knowledge base with the schema loaded.
    pub fn new() -> Result<Self> {
        let kb = KnowledgeBase {
            store: Store::new()?,
        };
        kb.load_schema()?;
        Ok(kb)
    }

    /// A knowledge base persisted in `dir` (created if absent); the schema is (re)loaded.
    #[cfg(feature = "rocksdb")]
    pub fn open(dir: &std::path::Path) -> Result<Self> {
        let kb = KnowledgeBase {
            store: Store::open(dir)?,
        };
        kb.load_schema()?;
        Ok(kb)
    }

    fn load_schema(&self) -> Result<()> {
        let graph = NamedNodeRef::new_unchecked(vocab::ONTOLOGY);
        let mut tx = self.store.start_transaction()?;
        tx.clear_graph(graph)?;
        tx.extend(ontology::schema_quads()?.iter());
        tx.commit()?;
        Ok(())
    }

    /// The underlying oxigraph store, for SPARQL and the later stages.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Analyses and writes a resolved assembly in one transaction.
    ///
    /// Fails, leaving the store unchanged, if the assembly's graph exists and `replace` is false.
    pub fn insert_assembly(
        &self,
        asm: &Assembly,
        analysis: &Analysis,
        replace: bool,
    ) -> Result<AssemblySummary> {
        let graph = AssemblyIris::new(&asm.name).graph();
        let mut tx = self.start_graph(&graph, replace)?;
        write_assembly(asm, analysis, &mut |q| tx.insert(q));
        tx.commit()?;
        self.summary(&graph)
    }

    /// Replaces (or creates) one assembly graph with `quads`, atomically.
    pub fn write_graph(&self, graph: &NamedNode, quads: &[Quad], replace: bool) -> Result<()> {
        let mut tx = self.start_graph(graph, replace)?;
        tx.extend(quads.iter());
        tx.commit()?;
        Ok(())
    }

    /// A transaction in which `graph` exists and is empty; nothing is visible before commit.
    fn start_graph(
        &self,
        graph: &NamedNode,
        replace: bool,
    ) -> Result<oxigraph::store::Transaction<'_>> {
        let mut tx = self.store.start_transaction()?;
        if tx.contains_named_graph(graph)? {
            if !replace {
                return Err(Error::DuplicateAssembly(graph.as_str().to_string()));
            }
            tx.clear_graph(graph)?;
        }
        tx.insert_named_graph(graph);
        Ok(tx)
    }

    /// The graph of the assembly named or identified by `key` (a name or a graph IRI).
    pub fn resolve_assembly(&self, key: &str) -> Result<NamedNode> {
        let graph = if key.contains("://") {
            NamedNode::new(key).map_err(|_| Error::UnknownAssembly(key.into()))?
        } else {
            AssemblyIris::new(key).graph()
        };
        if self.store.contains_named_graph(&graph)? {
            Ok(graph)
        } else {
            Err(Error::UnknownAssembly(key.into()))
        }
    }

    /// Every assembly graph in the store, sorted by IRI.
    pub fn assemblies(&self) -> Result<Vec<AssemblySummary>> {
        let mut out = Vec::new();
        for g in self.store.named_graphs() {
            if let NamedOrBlankNode::NamedNode(n) = g? {
                if AssemblyIris::from_graph(n.as_str()).is_some() {
                    out.push(self.summary(&n)?);
                }
            }
        }
        out.sort_by(|a, b| a.graph.cmp(&b.graph));
        Ok(out)
    }

    /// The triples of one graph.
    pub fn graph_triples(&self, graph: &NamedNode) -> Result<Vec<Triple>> {
        self.triples_in(GraphNameRef::NamedNode(graph.as_ref()))
    }

    /// The triples of one graph, the default graph included.
    pub fn triples_in(&self, graph: GraphNameRef<'_>) -> Result<Vec<Triple>> {
        self.store
            .quads_for_pattern(None, None, None, Some(graph))
            .map(|q| Ok(Triple::from(q?)))
            .collect()
    }

    /// Writes `triples` into one graph (the default graph or a named one, created if absent) in
    /// one transaction, replacing what it held (`replace`) or adding to it. Returns whether the
    /// graph existed before (the default graph always does).
    pub fn put_triples(
        &self,
        graph: GraphNameRef<'_>,
        triples: &[Triple],
        replace: bool,
    ) -> Result<bool> {
        let mut tx = self.store.start_transaction()?;
        let existed = match graph {
            GraphNameRef::NamedNode(n) => tx.contains_named_graph(n)?,
            _ => true,
        };
        if replace {
            tx.clear_graph(graph)?;
        }
        if let GraphNameRef::NamedNode(n) = graph {
            tx.insert_named_graph(n);
        }
        for t in triples {
            tx.insert(t.as_ref().in_graph(graph));
        }
        tx.commit()?;
        Ok(existed)
    }

    /// Counts what one assembly graph holds.
    pub fn summary(&self, graph: &NamedNode) -> Result<AssemblySummary> {
        let mut summary = AssemblySummary {
            name: graph
                .as_str()
                .trim_start_matches(vocab::DATA_NS)
                .to_string(),
            graph: graph.as_str().to_string(),
            parts: 0,
            relations: 0,
            snapshots: 0,
            triples: self
                .store
                .quads_for_pattern(None, None, None, Some(graph.as_ref().into()))
                .count(),
        };
        let results = self.query_graph(ASSEMBLY_SUMMARY, graph)?;
        if let QueryResults::Solutions(rows) = results {
            for row in rows {
                let row = row.map_err(|e| Error::Sparql(e.to_string()))?;
                let count = |v: &str| match row.get(v) {
                    Some(Term::Literal(l)) => l.value().parse().unwrap_or(0),
                    _ => 0,
                };
                summary.parts = count("parts");
                summary.relations = count("relations");
                summary.snapshots = count("snapshots");
            }
        }
        Ok(summary)
    }

    /// Runs a SPARQL query over the whole store (named graphs by `GRAPH`).
    pub fn query(&self, sparql: &str) -> Result<QueryResults<'static>> {
        SparqlEvaluator::new()
            .parse_query(sparql)
            .map_err(|e| Error::Sparql(e.to_string()))?
            .on_store(&self.store)
            .execute()
            .map_err(|e| Error::Sparql(e.to_string()))
    }

    /// Runs a SPARQL query with one graph as the default graph, the way per-assembly queries
    /// in `queries/` are written.
    pub fn query_graph(&self, sparql: &str, graph: &NamedNode) -> Result<QueryResults<'static>> {
        let mut prepared = SparqlEvaluator::new()
            .parse_query(sparql)
            .map_err(|e| Error::Sparql(e.to_string()))?;
        prepared
            .dataset_mut()
            .set_default_graph(vec![GraphName::NamedNode(graph.clone())]);
        prepared
            .on_store(&self.store)
            .execute()
            .map_err(|e| Error::Sparql(e.to_string()))
    }

    /// Removes one assembly graph.
    pub fn remove_assembly(&self, graph: &NamedNode) -> Result<()> {
        self.store.remove_named_graph(graph)?;
        Ok(())
    }

    /// Total number of quads in the store, schema included.
    pub fn len(&self) -> Result<usize> {
        Ok(self.store.len()?)
    }

    /// Whether the store holds nothing (not even the schema).
    pub fn is_empty(&self) -> Result<bool> {
        Ok(self.store.is_empty()?)
    }
}
