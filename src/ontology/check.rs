//! Checking a data graph against the schema without a reasoner.
//!
//! These are the checks `flexasm validate` runs on knowledge-base graphs (and on OWL files before
//! they are imported): every term declared, no punning, literals of the declared datatype with a
//! valid lexical form, functional properties single-valued, subjects and values of the declared
//! classes, and no individual in two disjoint classes. HermiT, in CI, does the open-world
//! consistency check on top.

use std::collections::{BTreeMap, HashMap, HashSet};

use oxigraph::model::vocab::{rdf, rdfs, xsd};
use oxigraph::model::{NamedOrBlankNode, Term, Triple};

use super::Schema;

/// One violation found in a graph.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Finding {
    /// The subject (IRI) the violation is about.
    pub subject: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "<{}>: {}", self.subject, self.message)
    }
}

const OWL: &str = "http://www.w3.org/2002/07/owl#";

/// Predicates allowed in a data graph besides the schema's own.
const ALLOWED_PREDICATES: [&str; 6] = [
    "http://www.w3.org/1999/02/22-rdf-syntax-ns#type",
    "http://www.w3.org/2000/01/rdf-schema#label",
    "http://www.w3.org/2000/01/rdf-schema#comment",
    "http://www.w3.org/2002/07/owl#imports",
    "http://www.w3.org/2002/07/owl#versionIRI",
    "http://www.w3.org/2002/07/owl#versionInfo",
];

/// Whether `lexical` is a valid literal of `datatype` (the XSD types the schema uses).
pub fn valid_lexical(datatype: &str, lexical: &str) -> bool {
    match datatype {
        d if d == xsd::DOUBLE.as_str() => {
            matches!(lexical, "INF" | "-INF" | "NaN")
                || (lexical.parse::<f64>().is_ok() && !lexical.contains(['i', 'n', 'I', 'N']))
        }
        d if d == xsd::BOOLEAN.as_str() => matches!(lexical, "true" | "false" | "1" | "0"),
        d if d == xsd::INTEGER.as_str() => {
            let digits = lexical.strip_prefix(['+', '-']).unwrap_or(lexical);
            !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
        }
        d if d == xsd::STRING.as_str() => true,
        _ => true,
    }
}

/// Checks `triples` (one data graph) against `schema`; returns the findings, sorted.
pub fn check_graph(schema: &Schema, triples: &[Triple]) -> Vec<Finding> {
    let mut out = Vec::new();
    let mut fail = |s: &NamedOrBlankNode, m: String| {
        out.push(Finding {
            subject: match s {
                NamedOrBlankNode::NamedNode(n) => n.as_str().to_string(),
                other => other.to_string(),
            },
            message: m,
        })
    };
    let declared = schema.declared_terms();
    let mut types: HashMap<&NamedOrBlankNode, Vec<&str>> = HashMap::new();
    for t in triples {
        if t.predicate == rdf::TYPE {
            if let Term::NamedNode(c) = &t.object {
                types.entry(&t.subject).or_default().push(c.as_str());
            }
        }
    }
    let ancestors: HashMap<&NamedOrBlankNode, HashSet<String>> = types
        .iter()
        .map(|(s, cs)| {
            let mut all = HashSet::new();
            for c in cs {
                all.extend(schema.ancestors(c));
            }
            (*s, all)
        })
        .collect();
    let is_a = |s: &NamedOrBlankNode, classes: &[String]| {
        ancestors
            .get(s)
            .is_some_and(|a| classes.iter().any(|c| a.contains(c)))
    };
    let mut values: BTreeMap<(String, String), HashSet<String>> = BTreeMap::new();
    for t in triples {
        let p = t.predicate.as_str();
        if let NamedOrBlankNode::NamedNode(n) = &t.subject {
            if declared.contains(n.as_str()) {
                fail(&t.subject, "a schema term is used as a subject in data: no punning, and no schema changes in a data graph".into());
                continue;
            }
        }
        if t.predicate == rdf::TYPE {
            match &t.object {
                Term::NamedNode(c)
                    if schema.classes.contains(c.as_str())
                        || c.as_str() == format!("{OWL}NamedIndividual")
                        || c.as_str() == format!("{OWL}Ontology") => {}
                other => fail(
                    &t.subject,
                    format!("typed with {other}, which the schema does not declare as a class"),
                ),
            }
            continue;
        }
        // A declared property: its value checked against its range here, its domain and
        // functionality below, the same for both kinds.
        let declared = if let Some(decl) = schema.object_properties.get(p) {
            match &t.object {
                Term::NamedNode(n) => {
                    if let Some(range) = &decl.range {
                        let obj = NamedOrBlankNode::from(n.clone());
                        if !is_a(&obj, std::slice::from_ref(range)) {
                            fail(
                                &t.subject,
                                format!("value {} of <{p}> is not typed as <{range}>", t.object),
                            );
                        }
                    }
                }
                other => fail(
                    &t.subject,
                    format!("<{p}> is an object property but has the value {other}"),
                ),
            }
            Some((&decl.domain, decl.functional))
        } else if let Some(decl) = schema.data_properties.get(p) {
            match &t.object {
                Term::Literal(l) => {
                    let dt = l.datatype().as_str();
                    let range = decl.range.as_deref().unwrap_or(dt);
                    if dt != range {
                        fail(
                            &t.subject,
                            format!("value {l} of <{p}> is not of its datatype <{range}>"),
                        );
                    } else if !valid_lexical(dt, l.value()) {
                        fail(
                            &t.subject,
                            format!("value {l} of <{p}> is not a valid <{dt}> literal"),
                        );
                    }
                }
                other => fail(
                    &t.subject,
                    format!("<{p}> is a data property but has the value {other}"),
                ),
            }
            Some((&decl.domain, decl.functional))
        } else {
            if !ALLOWED_PREDICATES.contains(&p) && !schema.annotation_properties.contains(p) {
                fail(
                    &t.subject,
                    format!("uses <{p}>, which the schema does not declare"),
                );
            } else if (t.predicate == rdfs::LABEL || t.predicate == rdfs::COMMENT)
                && !matches!(t.object, Term::Literal(_))
            {
                fail(&t.subject, format!("<{p}> must be a literal"));
            }
            None
        };
        if let Some((domain, functional)) = declared {
            if !domain.is_empty() && !is_a(&t.subject, domain) {
                fail(
                    &t.subject,
                    format!(
                        "uses <{p}> but is not of its domain ({})",
                        domain.join(" or ")
                    ),
                );
            }
            if functional {
                values
                    .entry((t.subject.to_string(), p.into()))
                    .or_default()
                    .insert(t.object.to_string());
            }
        }
    }
    for ((s, p), v) in values {
        if v.len() > 1 {
            out.push(Finding {
                subject: s.trim_matches(['<', '>']).to_string(),
                message: format!("functional property <{p}> has {} values", v.len()),
            });
        }
    }
    for (s, a) in &ancestors {
        for group in &schema.disjoint {
            let hit: Vec<&String> = group.iter().filter(|c| a.contains(*c)).collect();
            if hit.len() > 1 {
                let names: Vec<&str> = hit.iter().map(|c| c.as_str()).collect();
                out.push(Finding {
                    subject: match s {
                        NamedOrBlankNode::NamedNode(n) => n.as_str().to_string(),
                        other => other.to_string(),
                    },
                    message: format!("is in disjoint classes {}", names.join(" and ")),
                });
            }
        }
        let Some(ts) = types.get(s) else { continue };
        let individual = ts.iter().any(|c| schema.classes.contains(*c));
        if individual && !ts.contains(&format!("{OWL}NamedIndividual").as_str()) {
            out.push(Finding {
                subject: s.to_string().trim_matches(['<', '>']).to_string(),
                message: "is not declared an owl:NamedIndividual".into(),
            });
        }
    }
    out.sort();
    out.dedup();
    out
}
