//! Shared by the horned-owl test files (tests/owl_horned.rs: the schema and fixtures/invalid;
//! tests/owl_horned_export.rs: standalone exports): RDF/XML parsed with horned-owl 4 (an RDF/XML
//! → OWL 2 structural parser, no reasoner), and the structural checks.
//!
//! What horned-owl 4.0.0 can see, and how this file asks it:
//!
//! * **Triples that do not map to OWL 2**: `horned_owl::io::rdf::reader::read` returns an
//!   `IncompleteParse` beside the ontology; `IncompleteParse::is_complete()` is false when any
//!   triple, blank-node structure, class expression, data range or annotation was left over.
//!   The reader drops a property assertion whose predicate is declared neither as an object nor
//!   as a data property into `IncompleteParse::simple`, so an *undeclared property* shows here.
//! * **Undeclared classes, properties and datatypes**: the reader accepts `x rdf:type C` for an
//!   undeclared `C` silently, so [`structural_problems`] walks every axiom with
//!   `horned_owl::visitor::immutable::{Visit, Walk}` and checks each class, object property, data
//!   property, annotation property and datatype it uses against the `Declare*` axioms (and the
//!   built-ins: `horned_owl::vocab::to_built_in_entity`, `is_annotation_builtin`,
//!   `is_known_xsd_datatype`), the OWL 2 DL typing constraints of the structural specification.
//! * **Punning**: horned-owl 4 has no OWL 2 DL profile checker of its own (that is the separate
//!   `horned-profile` crate, not a dependency here). Its declaration index reports IRIs used as
//!   both class and individual (`DeclarationMappedIndex::puns()`, reached through
//!   `ConcreteRDFOntology::j()`); that punning is legal in OWL 2 DL, but flexasm never means it,
//!   so it is asserted absent. The *illegal* punning of OWL 2 DL (one IRI declared as two of
//!   object/data/annotation property, or as both class and datatype) is checked here from the
//!   declarations.
//! * **Malformed RDF/XML**: `read` returns an `Err`.
//!
//! A gap in horned-owl 4.0.0 worked around here: its RDF reader has no rule for
//! `owl:AllDisjointClasses` (the n-ary form our schema uses; upstream horned-owl PR #289, open
//! when this was written) and leaves each one in the `IncompleteParse` as a blank-node group
//! plus an `rdf:List`. [`recover_all_disjoint_classes`] turns exactly that shape back into
//! `DisjointClasses` axioms, and only when the counts pair up, so nothing else is excused. Once
//! horned-owl reads them itself there is nothing left to recover and the step does nothing.
//!
//! What horned-owl cannot see (anything that needs reasoning, ill-typed literals) is described in
//! tests/owl_horned.rs.
#![allow(dead_code)]

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use std::path::{Path, PathBuf};

use horned_owl::error::HornedError;
use horned_owl::io::rdf::reader::{read, ConcreteRDFOntology, IncompleteParse, Term};
use horned_owl::io::{ParserConfiguration, RDFParserConfiguration};
use horned_owl::model::{
    AnnotatedComponent, AnnotationProperty, Build, Class, ClassAssertion, ClassExpression,
    Component, DataProperty, Datatype, DeclareAnnotationProperty, DeclareClass,
    DeclareDataProperty, DeclareDatatype, DeclareObjectProperty, DisjointClasses, Individual,
    Literal, MutableOntology, NamedIndividual, NamedOWLEntityKind, ObjectProperty,
    ObjectPropertyAssertion, ObjectPropertyExpression, RcAnnotatedComponent, RcStr, SubClassOf,
};
use horned_owl::ontology::set::SetOntology;
use horned_owl::visitor::immutable::{Visit, Walk};

pub const FA: &str = "https://flexasm.org/ontology/assembly_base#";
pub const OWL: &str = "http://www.w3.org/2002/07/owl#";
pub const RDF: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#";
pub const RDFS: &str = "http://www.w3.org/2000/01/rdf-schema#";
pub const XSD: &str = "http://www.w3.org/2001/XMLSchema#";

// ---------------------------------------------------------------------------------------------
// Parsing and the structural checks
// ---------------------------------------------------------------------------------------------

/// One RDF/XML document as horned-owl sees it.
pub struct Parsed {
    pub ontology: SetOntology<RcStr>,
    pub incomplete: IncompleteParse<RcStr>,
    /// IRIs horned-owl's declaration index saw as both class and individual.
    pub class_individual_puns: BTreeSet<String>,
    /// `owl:AllDisjointClasses` axioms taken back from the incomplete parse.
    pub recovered_all_disjoint: usize,
}

pub fn parse_rdfxml(bytes: &[u8]) -> Result<Parsed, HornedError> {
    let mut common = ParserConfiguration::new(Build::new_rc());
    // Never touch the network (owl:imports are not followed by `read` anyway).
    common.local_only = true;
    let config = RDFParserConfiguration {
        common,
        format: None, // RDF/XML
    };
    let (ont, incomplete): (ConcreteRDFOntology<RcStr, RcAnnotatedComponent>, _) =
        read(&mut Cursor::new(bytes), config)?;
    let class_individual_puns = ont.j().puns().iter().map(|i| i.to_string()).collect();
    let mut parsed = Parsed {
        ontology: ont.into(),
        incomplete,
        class_individual_puns,
        recovered_all_disjoint: 0,
    };
    recover_all_disjoint_classes(&mut parsed);
    Ok(parsed)
}

/// Works around horned-owl 4.0.0 not reading `owl:AllDisjointClasses` (see the file comment).
///
/// Each such axiom is left over as the blank-node group `{_:x owl:members _:l . _:x rdf:type
/// owl:AllDisjointClasses}` plus the `rdf:List` `_:l` (whose node is no longer known). They are
/// recovered only when the groups of exactly that shape and the lists made of IRIs alone are
/// equally many: then every such list is the member list of one such axiom (which list belongs
/// to which group does not matter for a `DisjointClasses` axiom). Otherwise nothing is touched
/// and all of it stays reported as incomplete.
pub fn recover_all_disjoint_classes(p: &mut Parsed) {
    let all_disjoint = format!("{OWL}AllDisjointClasses");
    let is_group = |group: &Vec<[Term<RcStr>; 3]>| {
        group.len() == 2
            && group.iter().any(|t| {
                matches!(t, [_, Term::OWL(horned_owl::vocab::OWL::Members), Term::BNode(_)])
            })
            && group.iter().any(|t| {
                matches!(t, [_, Term::RDF(horned_owl::vocab::RDF::Type), Term::Iri(c)] if **c == *all_disjoint)
            })
    };
    let is_class_list =
        |list: &Vec<Term<RcStr>>| list.len() >= 2 && list.iter().all(|t| matches!(t, Term::Iri(_)));
    let groups = p
        .incomplete
        .bnode
        .iter()
        .filter(|g| is_group(g.vec_triple()))
        .count();
    let lists = p
        .incomplete
        .bnode_seq
        .iter()
        .filter(|l| is_class_list(l))
        .count();
    if groups == 0 || groups != lists {
        return;
    }
    p.incomplete.bnode.retain(|g| !is_group(g.vec_triple()));
    let (recovered, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut p.incomplete.bnode_seq)
        .into_iter()
        .partition(is_class_list);
    p.incomplete.bnode_seq = rest;
    for list in recovered {
        let members = list
            .into_iter()
            .map(|t| match t {
                Term::Iri(iri) => ClassExpression::Class(Class(iri)),
                _ => unreachable!("checked by is_class_list"),
            })
            .collect();
        p.ontology.insert(AnnotatedComponent {
            component: Component::DisjointClasses(DisjointClasses(members)),
            ann: BTreeSet::new(),
        });
        p.recovered_all_disjoint += 1;
    }
}

pub fn parse_file(path: &Path) -> Result<Parsed, HornedError> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_rdfxml(&bytes)
}

/// A readable account of what the RDF reader could not map to OWL 2 (empty when complete).
pub fn incomplete_report(inc: &IncompleteParse<RcStr>) -> Vec<String> {
    if inc.is_complete() {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut part = |what: &str, n: usize, sample: Vec<String>| {
        if n > 0 {
            out.push(format!(
                "{n} {what} left unparsed, e.g. {}",
                sample.join(" | ")
            ));
        }
    };
    part(
        "simple triple(s)",
        inc.simple.len(),
        inc.simple
            .iter()
            .take(5)
            .map(|t| format!("{:?}", t.triple()))
            .collect(),
    );
    part(
        "blank-node triple group(s)",
        inc.bnode.len(),
        inc.bnode
            .iter()
            .take(3)
            .map(|t| format!("{:?}", t.vec_triple()))
            .collect(),
    );
    part(
        "rdf:List(s)",
        inc.bnode_seq.len(),
        inc.bnode_seq
            .iter()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    part(
        "class expression(s)",
        inc.class_expression.len(),
        inc.class_expression
            .iter()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    part(
        "object property expression(s)",
        inc.object_property_expression.len(),
        inc.object_property_expression
            .iter()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    part(
        "data range(s)",
        inc.data_range.len(),
        inc.data_range
            .iter()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    part(
        "SWRL atom(s)",
        inc.atom.len(),
        inc.atom
            .values()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    part(
        "annotation(s)",
        inc.ann_map.len(),
        inc.ann_map
            .iter()
            .take(3)
            .map(|t| format!("{t:?}"))
            .collect(),
    );
    out
}

/// Entities an axiom uses (not declares), by kind.
#[derive(Default)]
struct Used {
    classes: BTreeSet<String>,
    object_properties: BTreeSet<String>,
    data_properties: BTreeSet<String>,
    annotation_properties: BTreeSet<String>,
    datatypes: BTreeSet<String>,
}

impl Visit<RcStr> for Used {
    fn visit_class(&mut self, c: &Class<RcStr>) {
        self.classes.insert(c.0.to_string());
    }
    fn visit_object_property(&mut self, p: &ObjectProperty<RcStr>) {
        self.object_properties.insert(p.0.to_string());
    }
    fn visit_data_property(&mut self, p: &DataProperty<RcStr>) {
        self.data_properties.insert(p.0.to_string());
    }
    fn visit_annotation_property(&mut self, p: &AnnotationProperty<RcStr>) {
        self.annotation_properties.insert(p.0.to_string());
    }
    fn visit_datatype(&mut self, d: &Datatype<RcStr>) {
        self.datatypes.insert(d.0.to_string());
    }
    fn visit_literal(&mut self, l: &Literal<RcStr>) {
        // A typed literal's datatype must be built in or declared, like any other datatype.
        if let Literal::Datatype { datatype_iri, .. } = l {
            self.datatypes.insert(datatype_iri.to_string());
        }
    }
}

pub fn built_in(kind: NamedOWLEntityKind, iri: &str) -> bool {
    let b = Build::new_rc();
    if horned_owl::vocab::to_built_in_entity(&b.iri(iri)) == Some(kind) {
        return true;
    }
    match kind {
        NamedOWLEntityKind::AnnotationProperty => horned_owl::vocab::is_annotation_builtin(iri),
        NamedOWLEntityKind::Datatype => {
            horned_owl::vocab::is_known_xsd_datatype(iri)
                || [
                    format!("{RDFS}Literal"),
                    format!("{RDF}PlainLiteral"),
                    format!("{RDF}XMLLiteral"),
                    format!("{RDF}langString"),
                    format!("{OWL}real"),
                    format!("{OWL}rational"),
                ]
                .iter()
                .any(|d| d == iri)
        }
        NamedOWLEntityKind::ObjectProperty => iri == format!("{OWL}bottomObjectProperty"),
        NamedOWLEntityKind::DataProperty => iri == format!("{OWL}bottomDataProperty"),
        _ => false,
    }
}

/// Declarations, by IRI: every kind each IRI is declared as.
pub fn declarations(ont: &SetOntology<RcStr>) -> BTreeMap<String, BTreeSet<NamedOWLEntityKind>> {
    let mut out: BTreeMap<String, BTreeSet<NamedOWLEntityKind>> = BTreeMap::new();
    for ac in ont.iter() {
        let (iri, kind) = match &ac.component {
            Component::DeclareClass(DeclareClass(c)) => (&c.0, NamedOWLEntityKind::Class),
            Component::DeclareObjectProperty(DeclareObjectProperty(p)) => {
                (&p.0, NamedOWLEntityKind::ObjectProperty)
            }
            Component::DeclareDataProperty(DeclareDataProperty(p)) => {
                (&p.0, NamedOWLEntityKind::DataProperty)
            }
            Component::DeclareAnnotationProperty(DeclareAnnotationProperty(p)) => {
                (&p.0, NamedOWLEntityKind::AnnotationProperty)
            }
            Component::DeclareDatatype(DeclareDatatype(d)) => (&d.0, NamedOWLEntityKind::Datatype),
            Component::DeclareNamedIndividual(d) => (&d.0 .0, NamedOWLEntityKind::NamedIndividual),
            _ => continue,
        };
        out.entry(iri.to_string()).or_default().insert(kind);
    }
    out
}

pub fn is_declaration(ac: &AnnotatedComponent<RcStr>) -> bool {
    matches!(
        ac.component,
        Component::DeclareClass(_)
            | Component::DeclareObjectProperty(_)
            | Component::DeclareDataProperty(_)
            | Component::DeclareAnnotationProperty(_)
            | Component::DeclareDatatype(_)
            | Component::DeclareNamedIndividual(_)
    )
}

/// Everything horned-owl-based this file checks, as a list of problems (empty = clean):
/// incomplete parse, undeclared terms, illegal punning, class/individual punning.
pub fn structural_problems(p: &Parsed) -> Vec<String> {
    let mut problems = incomplete_report(&p.incomplete);

    let declared = declarations(&p.ontology);
    let mut walk = Walk::new(Used::default());
    for ac in p.ontology.iter() {
        if is_declaration(ac) {
            // The declared entity is not a use; the declaration's own annotations are.
            walk.annotation_set(&ac.ann);
        } else {
            walk.annotated_component(ac);
        }
    }
    let used = walk.into_visit();
    let checks = [
        (NamedOWLEntityKind::Class, &used.classes),
        (NamedOWLEntityKind::ObjectProperty, &used.object_properties),
        (NamedOWLEntityKind::DataProperty, &used.data_properties),
        (
            NamedOWLEntityKind::AnnotationProperty,
            &used.annotation_properties,
        ),
        (NamedOWLEntityKind::Datatype, &used.datatypes),
    ];
    for (kind, iris) in checks {
        for iri in iris {
            let ok = declared.get(iri).is_some_and(|k| k.contains(&kind)) || built_in(kind, iri);
            if !ok {
                problems.push(format!("undeclared {kind:?} used: <{iri}>"));
            }
        }
    }

    use NamedOWLEntityKind as K;
    for (iri, kinds) in &declared {
        let properties = [K::ObjectProperty, K::DataProperty, K::AnnotationProperty]
            .iter()
            .filter(|k| kinds.contains(k))
            .count();
        if properties > 1 || (kinds.contains(&K::Class) && kinds.contains(&K::Datatype)) {
            problems.push(format!(
                "illegal punning (not OWL 2 DL): <{iri}> declared as {kinds:?}"
            ));
        }
    }
    for iri in &p.class_individual_puns {
        problems.push(format!("class/individual punning: <{iri}>"));
    }
    problems
}

pub fn imports(ont: &SetOntology<RcStr>) -> Vec<String> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::Import(i) => Some(i.0.to_string()),
            _ => None,
        })
        .collect()
}

/// Named individuals asserted to be of one of `classes` (distinct individuals).
pub fn individuals_of(ont: &SetOntology<RcStr>, classes: &BTreeSet<String>) -> BTreeSet<String> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::ClassAssertion(ClassAssertion {
                ce: ClassExpression::Class(c),
                i: Individual::Named(NamedIndividual(i)),
            }) if classes.contains(&*c.0) => Some(i.to_string()),
            _ => None,
        })
        .collect()
}

pub fn one(iri: String) -> BTreeSet<String> {
    BTreeSet::from([iri])
}

/// Named classes with a direct `SubClassOf` axiom to `sup`.
pub fn direct_subclasses(ont: &SetOntology<RcStr>, sup: &str) -> BTreeSet<String> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::SubClassOf(SubClassOf {
                sub: ClassExpression::Class(sub),
                sup: ClassExpression::Class(s),
            }) if &*s.0 == sup => Some(sub.0.to_string()),
            _ => None,
        })
        .collect()
}

/// Object property assertions of `property` whose subject is `from`.
pub fn object_values(ont: &SetOntology<RcStr>, from: &str, property: &str) -> BTreeSet<String> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::ObjectPropertyAssertion(ObjectPropertyAssertion {
                ope: ObjectPropertyExpression::ObjectProperty(p),
                from: Individual::Named(NamedIndividual(f)),
                to: Individual::Named(NamedIndividual(t)),
            }) if &*p.0 == property && &**f == from => Some(t.to_string()),
            _ => None,
        })
        .collect()
}

pub fn component_count(
    ont: &SetOntology<RcStr>,
    pred: impl Fn(&Component<RcStr>) -> bool,
) -> usize {
    ont.iter().filter(|ac| pred(&ac.component)).count()
}

pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn files_with_extension(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.expect("readable directory entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == ext) && p.is_file())
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => panic!("{}: {e}", dir.display()),
    };
    out.sort();
    out
}

/// The schema, ontologies/assembly_base.owl, as horned-owl sees it.
pub fn schema() -> Parsed {
    let path = repo("ontologies/assembly_base.owl");
    parse_file(&path).unwrap_or_else(|e| panic!("horned-owl rejects {}: {e}", path.display()))
}
