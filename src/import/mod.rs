//! The import stage: assembly documents (JSON/YAML) and exported graphs (OWL/Turtle) into the
//! knowledge base.
//!
//! A document goes parse → resolve (every rule checked, all problems collected) → analyze →
//! one store transaction, so a bad document never leaves anything behind.

pub mod document;
pub mod o2ac;
pub mod parse;
pub mod rdf;
pub mod resolve;

use std::path::Path;

use crate::analyze::{self, Analysis};
use crate::error::{Error, Problem, Result};
use crate::lint;
use crate::model::Assembly;
use crate::store::{AssemblySummary, KnowledgeBase, DEFAULT_DENSITY};

/// What kind of input a path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// An assembly document (`.json`, `.yaml`, `.yml`), an o2ac sidecar, or an o2ac folder.
    Document,
    /// An exported graph (`.owl`, `.rdf`, `.ttl`, `.nt`).
    Rdf,
}

/// Classifies a path by its extension.
pub fn input_kind(path: &Path) -> Result<InputKind> {
    if parse::Syntax::from_path(path).is_some() || o2ac::is_assembly_dir(path) {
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

/// A document, resolved, analysed and linted, ready to write.
#[derive(Debug, Clone)]
pub struct LoadedDocument {
    /// The resolved assembly.
    pub assembly: Assembly,
    /// Its geometry analysis.
    pub analysis: Analysis,
    /// Modelling-rule warnings (errors make loading fail).
    pub warnings: Vec<lint::Finding>,
}

/// Reads, resolves, analyses and lints an assembly document; every problem is reported at once.
///
/// Fails on any document problem or modelling-rule error; warnings are returned.
pub fn load_document(path: &Path) -> Result<LoadedDocument> {
    checked(lint_document(path)?, path)
}

/// [`load_document`] for document text already in memory (an HTTP request body); `file` only
/// names the source in errors. Parts with mesh files are refused: text has no folder for them.
pub fn load_document_text(
    text: &str,
    syntax: parse::Syntax,
    file: &Path,
) -> Result<LoadedDocument> {
    let doc = parse::parse_document(text, syntax, file)?;
    // Text in memory has no folder: a mesh path would name a file wherever the process runs
    // (for the HTTP API, any file on the server), so meshes are refused here.
    let meshes: Vec<Problem> = doc
        .parts
        .iter()
        .enumerate()
        .filter(|(_, p)| p.shape.as_ref().is_some_and(|s| s.mesh.is_some()))
        .map(|(i, _)| {
            Problem::new(
                format!("parts[{i}].shape.mesh"),
                "a document sent as text has no folder for mesh files to be read from",
                "import documents with meshes from a file (`flexasm import`, `flexasm serve --load FILE`), or give the part a box or cylinder shape",
            )
        })
        .collect();
    if !meshes.is_empty() {
        return Err(Error::Document {
            file: file.to_path_buf(),
            problems: meshes,
        });
    }
    checked(resolve_and_lint(&doc, Path::new("."), file)?, file)
}

/// Turns modelling-rule errors into a document error; keeps the warnings.
fn checked(
    (assembly, analysis, findings): (Assembly, Analysis, Vec<lint::Finding>),
    path: &Path,
) -> Result<LoadedDocument> {
    let problems: Vec<Problem> = lint::errors(&findings)
        .map(|f| {
            let place = f
                .snapshot
                .as_ref()
                .and_then(|name| assembly.snapshots.iter().position(|s| &s.name == name))
                .map(|i| format!("snapshots[{i}]"))
                .unwrap_or_default();
            Problem::new(
                place,
                format!("{} (involves {})", f.message, f.involved.join(", ")),
                f.fix.clone(),
            )
            .rule(f.code)
        })
        .collect();
    if !problems.is_empty() {
        return Err(Error::Document {
            file: path.to_path_buf(),
            problems,
        });
    }
    Ok(LoadedDocument {
        assembly,
        analysis,
        warnings: findings,
    })
}

/// Reads, resolves and analyses a document and runs every modelling rule on it.
///
/// Fails only on problems that stop the model from being resolved; rule findings, errors
/// included, are returned for `flexasm lint` to report.
pub fn lint_document(path: &Path) -> Result<(Assembly, Analysis, Vec<lint::Finding>)> {
    let (doc, base) = parse::read_input(path)?;
    resolve_and_lint(&doc, &base, path)
}

/// Resolves (mesh paths relative to `base`), analyses and lints a parsed document.
fn resolve_and_lint(
    doc: &document::Document,
    base: &Path,
    path: &Path,
) -> Result<(Assembly, Analysis, Vec<lint::Finding>)> {
    let assembly = resolve::resolve(doc, base).map_err(|problems| Error::Document {
        file: path.to_path_buf(),
        problems,
    })?;
    let analysis = analyze::analyze(&assembly, doc.density.unwrap_or(DEFAULT_DENSITY));
    let findings = lint::lint(&assembly, &analysis);
    Ok((assembly, analysis, findings))
}

/// Imports any supported file into `kb`; the store is unchanged if it fails.
pub fn import_path(kb: &KnowledgeBase, path: &Path, replace: bool) -> Result<AssemblySummary> {
    match input_kind(path)? {
        InputKind::Document => {
            let loaded = load_document(path)?;
            kb.insert_assembly(&loaded.assembly, &loaded.analysis, replace)
        }
        InputKind::Rdf => {
            let format = rdf::rdf_format(path).expect("classified as RDF");
            rdf::import_rdf(kb, path, format, replace)
        }
    }
}
