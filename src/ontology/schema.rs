//! An index of the schema's declarations, for checking data graphs against it.

use std::collections::{BTreeSet, HashMap, HashSet};

use oxigraph::model::vocab::{rdf, rdfs};
use oxigraph::model::{NamedOrBlankNode, Term, Triple};

const OWL: &str = "http://www.w3.org/2002/07/owl#";

/// What the schema declares about one property.
#[derive(Debug, Clone, Default)]
pub struct PropertyDecl {
    /// Classes of which the subject must be one (the union in `rdfs:domain`).
    pub domain: Vec<String>,
    /// The class (object property) or datatype (data property) of the values.
    pub range: Option<String>,
    /// At most one value per subject.
    pub functional: bool,
}

/// The declarations of `assembly_base.owl`, indexed.
#[derive(Debug, Clone, Default)]
pub struct Schema {
    /// Declared classes.
    pub classes: BTreeSet<String>,
    /// Declared object properties.
    pub object_properties: HashMap<String, PropertyDecl>,
    /// Declared data properties.
    pub data_properties: HashMap<String, PropertyDecl>,
    /// Declared annotation properties.
    pub annotation_properties: BTreeSet<String>,
    /// Direct superclasses of each class.
    pub superclasses: HashMap<String, Vec<String>>,
    /// Sets of pairwise disjoint classes.
    pub disjoint: Vec<Vec<String>>,
}

impl Schema {
    /// Indexes the schema's triples.
    pub fn from_triples(triples: &[Triple]) -> Self {
        let mut s = Schema::default();
        let mut by_subject: HashMap<&NamedOrBlankNode, Vec<&Triple>> = HashMap::new();
        for t in triples {
            by_subject.entry(&t.subject).or_default().push(t);
        }
        let objects = |subj: &NamedOrBlankNode, pred: &str| -> Vec<Term> {
            by_subject
                .get(subj)
                .into_iter()
                .flatten()
                .filter(|t| t.predicate.as_str() == pred)
                .map(|t| t.object.clone())
                .collect()
        };
        // rdf:List → members.
        let list = |head: &Term| -> Vec<String> {
            let mut out = Vec::new();
            let mut cur = head.clone();
            while let Term::BlankNode(b) = &cur {
                let node = NamedOrBlankNode::BlankNode(b.clone());
                if let Some(Term::NamedNode(first)) = objects(&node, rdf::FIRST.as_str()).first() {
                    out.push(first.as_str().to_string());
                }
                match objects(&node, rdf::REST.as_str()).first() {
                    Some(next) => cur = next.clone(),
                    None => break,
                }
            }
            out
        };
        // A class expression: a named class, or an owl:unionOf of named classes.
        let classes_of = |t: &Term| -> Vec<String> {
            match t {
                Term::NamedNode(n) => vec![n.as_str().to_string()],
                Term::BlankNode(b) => objects(
                    &NamedOrBlankNode::BlankNode(b.clone()),
                    &format!("{OWL}unionOf"),
                )
                .first()
                .map(&list)
                .unwrap_or_default(),
                _ => Vec::new(),
            }
        };
        for t in triples {
            let NamedOrBlankNode::NamedNode(subj) = &t.subject else {
                if t.predicate == rdf::TYPE
                    && t.object.to_string() == format!("<{OWL}AllDisjointClasses>")
                {
                    if let Some(m) = objects(&t.subject, &format!("{OWL}members")).first() {
                        s.disjoint.push(list(m));
                    }
                }
                continue;
            };
            let iri = subj.as_str().to_string();
            if t.predicate == rdf::TYPE {
                let Term::NamedNode(ty) = &t.object else {
                    continue;
                };
                let ty = ty.as_str();
                let decl = || {
                    let mut d = PropertyDecl {
                        domain: objects(&t.subject, rdfs::DOMAIN.as_str())
                            .iter()
                            .flat_map(&classes_of)
                            .collect(),
                        range: objects(&t.subject, rdfs::RANGE.as_str())
                            .first()
                            .map(|r| match r {
                                Term::NamedNode(n) => n.as_str().to_string(),
                                other => other.to_string(),
                            }),
                        functional: false,
                    };
                    d.functional = objects(&t.subject, rdf::TYPE.as_str())
                        .iter()
                        .any(|o| o.to_string() == format!("<{OWL}FunctionalProperty>"));
                    d
                };
                match ty.strip_prefix(OWL) {
                    Some("Class") => {
                        s.classes.insert(iri.clone());
                        let sup = objects(&t.subject, rdfs::SUB_CLASS_OF.as_str())
                            .iter()
                            .filter_map(|o| match o {
                                Term::NamedNode(n) => Some(n.as_str().to_string()),
                                _ => None,
                            })
                            .collect();
                        s.superclasses.insert(iri, sup);
                    }
                    Some("ObjectProperty") => {
                        s.object_properties.insert(iri, decl());
                    }
                    Some("DatatypeProperty") => {
                        s.data_properties.insert(iri, decl());
                    }
                    Some("AnnotationProperty") => {
                        s.annotation_properties.insert(iri);
                    }
                    _ => {}
                }
            }
        }
        s
    }

    /// `class` and all its superclasses.
    pub fn ancestors(&self, class: &str) -> HashSet<String> {
        let mut out = HashSet::new();
        let mut todo = vec![class.to_string()];
        while let Some(c) = todo.pop() {
            if out.insert(c.clone()) {
                todo.extend(self.superclasses.get(&c).into_iter().flatten().cloned());
            }
        }
        out
    }

    /// Every IRI the schema declares (classes and properties).
    pub fn declared_terms(&self) -> BTreeSet<String> {
        let mut all = self.classes.clone();
        all.extend(self.object_properties.keys().cloned());
        all.extend(self.data_properties.keys().cloned());
        all.extend(self.annotation_properties.iter().cloned());
        all
    }
}
