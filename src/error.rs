//! Errors of every stage, each naming the place and the fix.

use std::fmt;
use std::path::PathBuf;

/// Result alias used throughout flexasm.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A problem at one place of an input document: what is wrong there and how to fix it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// JSON path of the offending value, e.g. `parts[3].pose.orientation` (empty: the whole file).
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub fix: String,
    /// The modelling-rule code (`L001` …, see docs/modelling-guide.md), if a rule is broken.
    pub code: Option<&'static str>,
}

impl Problem {
    /// A problem at `path`.
    pub fn new(
        path: impl Into<String>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        Problem {
            path: path.into(),
            message: message.into(),
            fix: fix.into(),
            code: None,
        }
    }

    /// The same problem, marked as breaking modelling rule `code`.
    pub fn rule(mut self, code: &'static str) -> Self {
        self.code = Some(code);
        self
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(code) = self.code {
            write!(f, "[{code}] ")?;
        }
        if self.path.is_empty() {
            write!(f, "{}; {}", self.message, self.fix)
        } else {
            write!(f, "{}: {}; {}", self.path, self.message, self.fix)
        }
    }
}

/// Every error flexasm reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input document is invalid; nothing of it was imported.
    #[error("{}", render_document(.file, .problems))]
    Document {
        /// The file (or `<input>` for in-memory documents).
        file: PathBuf,
        /// Every problem found, in document order.
        problems: Vec<Problem>,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// An RDF file (OWL, Turtle) could not be parsed.
    #[error("{}: {message}", .file.display())]
    Rdf {
        /// The file.
        file: PathBuf,
        /// Parser message, with line and column where the parser gives them.
        message: String,
    },
    /// A SPARQL query or update is malformed or failed.
    #[error("SPARQL: {0}")]
    Sparql(String),
    /// No assembly with that name or IRI is in the store.
    #[error("no assembly `{0}` in the store; `flexasm query` with `SELECT ?a {{ ?a a fa:Assembly }}` lists them")]
    UnknownAssembly(String),
    /// An assembly with the same IRI is already in the store.
    #[error("assembly `{0}` is already in the store; give the document another `name`, or replace it (`--replace`)")]
    DuplicateAssembly(String),
    /// The store itself failed.
    #[error("store: {0}")]
    Store(String),
    /// A command-line usage error that clap cannot see (e.g. an unsupported file kind).
    #[error("{0}")]
    Usage(String),
}

fn render_document(file: &std::path::Path, problems: &[Problem]) -> String {
    let mut out = String::new();
    for (i, p) in problems.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&format!("{}: {}", file.display(), p));
    }
    out
}

impl Error {
    /// A document error with one problem.
    pub fn document(file: impl Into<PathBuf>, problem: Problem) -> Self {
        Error::Document {
            file: file.into(),
            problems: vec![problem],
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

impl From<oxigraph::store::StorageError> for Error {
    fn from(e: oxigraph::store::StorageError) -> Self {
        Error::Store(e.to_string())
    }
}
