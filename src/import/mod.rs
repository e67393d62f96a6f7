//! The import stage: assembly documents (JSON/YAML) and exported graphs (OWL/Turtle) into the
//! knowledge base.
//!
//! A document goes parse → resolve (every rule checked, all problems collected) → analyze →
//! one store transaction, so a bad document never leaves anything behind.

pub mod document;
pub mod parse;
pub mod rdf;
pub mod resolve;

use std::path::Path;

use crate::error::{Error, Result};
use crate::model::Assembly;
use crate::store::{AssemblySummary, KnowledgeBase, DEFAULT_DENSITY};

/// What kind of input a path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// An assembly document (`.json`, `.yaml`, `.yml`).
    Document,
    /// An exported graph (`.owl`, `.rdf`, `.ttl`, `.nt`).
    Rdf,
}

/// Classifies a path by its extension.
pub fn input_kind(path: &Path) -> Result<InputKind> {
    if parse::Syntax::from_path(path).is_some() {
        Ok(InputKind::Document)
    } else if rdf::rdf_format(path).is_some() {
        Ok(InputKind::Rdf)
    } else {
        Err(Error::Usage(format!(
            "{}: unknown input kind; give an assembly document (.json, .yaml) or an exported graph (.owl, .ttl, .nt)",
            path.display()
        )))
    }
}

/// A document, resolved and ready to write.
#[derive(Debug, Clone)]
pub struct LoadedDocument {
    /// The resolved assembly.
    pub assembly: Assembly,
    /// Density for primitive masses.
    pub density: f64,
}

/// Reads and resolves an assembly document; every problem is reported at once.
pub fn load_document(path: &Path) -> Result<LoadedDocument> {
    let doc = parse::read_document(path)?;
    let assembly = resolve::resolve(&doc).map_err(|problems| Error::Document {
        file: path.to_path_buf(),
        problems,
    })?;
    Ok(LoadedDocument {
        assembly,
        density: doc.density.unwrap_or(DEFAULT_DENSITY),
    })
}

/// Imports any supported file into `kb`; the store is unchanged if it fails.
pub fn import_path(kb: &KnowledgeBase, path: &Path, replace: bool) -> Result<AssemblySummary> {
    match input_kind(path)? {
        InputKind::Document => {
            let loaded = load_document(path)?;
            kb.insert_assembly(&loaded.assembly, loaded.density, replace)
        }
        InputKind::Rdf => {
            let format = rdf::rdf_format(path).expect("classified as RDF");
            rdf::import_rdf(kb, path, format, replace)
        }
    }
}
