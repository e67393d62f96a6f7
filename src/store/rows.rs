//! Reading SPARQL solutions: typed access to the variables of a row, with errors that name the
//! variable instead of panicking on an unexpected term.

use oxigraph::model::{NamedNode, Term};
use oxigraph::sparql::{QueryResults, QuerySolution};

use crate::error::{Error, Result};

/// All solutions of a SELECT query.
pub fn solutions(results: QueryResults<'_>) -> Result<Vec<QuerySolution>> {
    match results {
        QueryResults::Solutions(s) => s
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::Sparql(e.to_string())),
        _ => Err(Error::Sparql("expected a SELECT query".into())),
    }
}

/// An IRI-valued variable.
pub fn iri(row: &QuerySolution, var: &str) -> Result<NamedNode> {
    match row.get(var) {
        Some(Term::NamedNode(n)) => Ok(n.clone()),
        other => Err(Error::Store(format!(
            "?{var} is {other:?}, expected an IRI"
        ))),
    }
}

/// The lexical value of a literal-valued variable.
pub fn text<'a>(row: &'a QuerySolution, var: &str) -> Result<&'a str> {
    match row.get(var) {
        Some(Term::Literal(l)) => Ok(l.value()),
        other => Err(Error::Store(format!(
            "?{var} is {other:?}, expected a literal"
        ))),
    }
}

/// A numeric literal-valued variable.
pub fn number<T: std::str::FromStr>(row: &QuerySolution, var: &str) -> Result<T> {
    let t = text(row, var)?;
    t.parse()
        .map_err(|_| Error::Store(format!("?{var} = `{t}` is not a number")))
}

/// A boolean literal-valued variable.
pub fn boolean(row: &QuerySolution, var: &str) -> Result<bool> {
    Ok(matches!(text(row, var)?, "true" | "1"))
}
