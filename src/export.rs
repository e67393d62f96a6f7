//! The export stage: one assembly graph as an OWL ontology file.
//!
//! By default the file holds the individuals only and imports the schema by IRI; Protégé finds
//! the schema through a `catalog-v001.xml` written beside it ([`write_catalog`]). A *standalone*
//! export carries the schema's axioms itself, for tools that cannot resolve imports (HermiT here,
//! with the network closed). Output is deterministic: the same graph gives the same bytes.

use std::path::Path;

use oxigraph::io::RdfFormat;
use oxigraph::model::{NamedNode, NamedOrBlankNode, Triple};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::error::{Error, Result};
use crate::ontology;
use crate::store::KnowledgeBase;
use crate::vocab;

/// The serialisations `export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExportFormat {
    /// RDF/XML, the format Protégé opens as OWL.
    #[default]
    RdfXml,
    /// Turtle.
    Turtle,
    /// N-Triples (one triple per line; handy for diffs).
    NTriples,
}

impl ExportFormat {
    /// The oxigraph format.
    pub fn rdf_format(self) -> RdfFormat {
        match self {
            ExportFormat::RdfXml => RdfFormat::RdfXml,
            ExportFormat::Turtle => RdfFormat::Turtle,
            ExportFormat::NTriples => RdfFormat::NTriples,
        }
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::RdfXml => "owl",
            ExportFormat::Turtle => "ttl",
            ExportFormat::NTriples => "nt",
        }
    }
}

/// The triples an export of `graph` contains.
pub fn export_triples(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    standalone: bool,
) -> Result<Vec<Triple>> {
    let mut triples = kb.graph_triples(graph)?;
    if standalone {
        let imports = "http://www.w3.org/2002/07/owl#imports";
        triples.retain(|t| t.predicate.as_str() != imports);
        let schema_onto = NamedOrBlankNode::NamedNode(NamedNode::new_unchecked(vocab::ONTOLOGY));
        triples.extend(
            ontology::schema_triples()?
                .into_iter()
                .filter(|t| t.subject != schema_onto),
        );
    }
    Ok(triples)
}

/// Serialises one assembly graph.
pub fn export(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    format: ExportFormat,
    standalone: bool,
) -> Result<Vec<u8>> {
    let triples = export_triples(kb, graph, standalone)?;
    ontology::serialize_sorted(triples, format.rdf_format(), &[])
}

/// Writes `catalog-v001.xml` and a copy of the schema into `dir`, so Protégé resolves
/// `owl:imports <assembly_base>` to the local file instead of the network.
pub fn write_catalog(dir: &Path) -> Result<()> {
    let schema_file = "assembly_base.owl";
    std::fs::write(dir.join(schema_file), ontology::ASSEMBLY_BASE_OWL)
        .map_err(|e| Error::io(dir.join(schema_file), e))?;
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let xml = |e: std::io::Error| Error::io(dir.join("catalog-v001.xml"), e);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(xml)?;
    let mut catalog = BytesStart::new("catalog");
    catalog.push_attribute(("xmlns", "urn:oasis:names:tc:entity:xmlns:xml:catalog"));
    catalog.push_attribute(("prefer", "public"));
    w.write_event(Event::Start(catalog)).map_err(xml)?;
    for name in [vocab::ONTOLOGY, vocab::VERSION_IRI] {
        let mut uri = BytesStart::new("uri");
        uri.push_attribute(("name", name));
        uri.push_attribute(("uri", schema_file));
        w.write_event(Event::Empty(uri)).map_err(xml)?;
    }
    w.write_event(Event::End(BytesEnd::new("catalog")))
        .map_err(xml)?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    std::fs::write(dir.join("catalog-v001.xml"), bytes)
        .map_err(|e| Error::io(dir.join("catalog-v001.xml"), e))
}
