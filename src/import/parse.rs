//! Reading an assembly document from JSON or YAML, with the JSON path of any syntax error; o2ac
//! folders and sidecars are turned into documents by [`super::o2ac`].

use std::path::{Path, PathBuf};

use super::document::Document;
use super::o2ac;
use crate::error::{Error, Problem, Result};

/// The syntaxes an assembly document may be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    /// JSON (`.json`).
    Json,
    /// YAML (`.yaml`, `.yml`).
    Yaml,
}

impl Syntax {
    /// The syntax a file name's extension announces, if it is a document extension.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "json" => Some(Syntax::Json),
            "yaml" | "yml" => Some(Syntax::Yaml),
            _ => None,
        }
    }
}

/// Reads an assembly from a path: a document, an o2ac sidecar, or an o2ac assembly folder.
///
/// Also returns the folder that mesh paths in the document are relative to.
pub fn read_input(path: &Path) -> Result<(Document, PathBuf)> {
    if o2ac::is_assembly_dir(path) {
        return o2ac::document_from_dir(path);
    }
    if path.is_dir() {
        return Err(Error::document(
            path,
            Problem::new(
                "",
                "is a folder but not an o2ac assembly (no frames_to_mate.csv)",
                "give an assembly document, a sidecar, or an o2ac assembly folder",
            ),
        ));
    }
    let base = path
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .to_path_buf();
    let syntax = Syntax::from_path(path);
    if let Some(syntax) = syntax {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        if format_tag(&text, syntax).as_deref() == Some(o2ac::sidecar::SIDECAR_TAG) {
            let side: o2ac::sidecar::Sidecar = deserialize(&text, syntax, path)?;
            return o2ac::document_from_sidecar(path, &side);
        }
        return Ok((parse_document(&text, syntax, path)?, base));
    }
    Ok((read_document(path)?, base))
}

/// The `flexasm` value of a document, if it parses far enough to have one.
fn format_tag(text: &str, syntax: Syntax) -> Option<String> {
    let v: serde_json::Value = match syntax {
        Syntax::Json => serde_json::from_str(text).ok()?,
        Syntax::Yaml => serde_yaml_ng::from_str(text).ok()?,
    };
    v.get("flexasm")?.as_str().map(str::to_string)
}

/// Reads and parses a document file.
pub fn read_document(path: &Path) -> Result<Document> {
    let syntax = Syntax::from_path(path).ok_or_else(|| {
        Error::document(
            path,
            Problem::new(
                "",
                "not an assembly document file name",
                "name it *.json, *.yaml or *.yml",
            ),
        )
    })?;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_document(&text, syntax, path)
}

/// Parses document text; `file` only names the source in errors.
pub fn parse_document(text: &str, syntax: Syntax, file: &Path) -> Result<Document> {
    deserialize(text, syntax, file)
}

/// Parses JSON or YAML into `T`, with the path and position of the first error.
fn deserialize<T: for<'de> serde::Deserialize<'de>>(
    text: &str,
    syntax: Syntax,
    file: &Path,
) -> Result<T> {
    let fail = |path: String, message: String| {
        let fix = if message.contains("unknown field") {
            "remove or correct the key (see docs/assembly-format.md for the keys allowed here)"
        } else if message.contains("missing field") {
            "add the key (see docs/assembly-format.md)"
        } else {
            "correct the value's syntax or type (see docs/assembly.schema.json)"
        };
        Error::document(file, Problem::new(path, message, fix))
    };
    match syntax {
        Syntax::Json => {
            let de = &mut serde_json::Deserializer::from_str(text);
            serde_path_to_error::deserialize(de).map_err(|e| {
                let path = json_path(&e.path().to_string());
                let inner = e.into_inner();
                let msg = format!(
                    "{} (line {}, column {})",
                    strip_position(&inner.to_string()),
                    inner.line(),
                    inner.column()
                );
                fail(path, msg)
            })
        }
        Syntax::Yaml => {
            let de = serde_yaml_ng::Deserializer::from_str(text);
            serde_path_to_error::deserialize(de).map_err(|e| {
                let path = json_path(&e.path().to_string());
                let inner = e.into_inner();
                let msg = match inner.location() {
                    Some(l) => format!(
                        "{} (line {}, column {})",
                        strip_position(&inner.to_string()),
                        l.line(),
                        l.column()
                    ),
                    None => inner.to_string(),
                };
                fail(path, msg)
            })
        }
    }
}

/// serde_path_to_error writes the root as `.`; we write it as the empty path.
fn json_path(p: &str) -> String {
    if p == "." {
        String::new()
    } else {
        p.to_string()
    }
}

/// serde_json and serde_yaml append " at line X column Y"; we report the position ourselves.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}
