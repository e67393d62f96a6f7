//! Independent OWL checks with horned-owl 4 (an RDF/XML → OWL 2 structural parser, no reasoner).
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
//! What horned-owl cannot see: anything that needs reasoning (inconsistency: disjoint classes
//! sharing an individual, two values of a functional property) and ill-typed literals
//! (`"abc"^^xsd:double`: literals are kept as strings). Those are HermiT's job in `.ci/run`;
//! here the corresponding `fixtures/invalid` files are only checked to be otherwise clean and to
//! still contain the contradiction they exist for, so HermiT rejects them for the right reason.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use std::path::{Path, PathBuf};

use horned_owl::error::HornedError;
use horned_owl::io::rdf::reader::{read, ConcreteRDFOntology, IncompleteParse, Term};
use horned_owl::io::{ParserConfiguration, RDFParserConfiguration};
use horned_owl::model::{
    AnnotatedComponent, AnnotationProperty, Build, Class, ClassAssertion, ClassExpression,
    Component, DataProperty, DataPropertyAssertion, Datatype, DeclareAnnotationProperty,
    DeclareClass, DeclareDataProperty, DeclareDatatype, DeclareObjectProperty, DisjointClasses,
    Individual, Literal, MutableOntology, NamedIndividual, NamedOWLEntityKind, ObjectProperty,
    ObjectPropertyAssertion, ObjectPropertyExpression, RcAnnotatedComponent, RcStr, SubClassOf,
};
use horned_owl::ontology::set::SetOntology;
use horned_owl::visitor::immutable::{Visit, Walk};

const FA: &str = "https://flexasm.org/ontology/assembly_base#";
const OWL: &str = "http://www.w3.org/2002/07/owl#";
const RDF: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#";
const RDFS: &str = "http://www.w3.org/2000/01/rdf-schema#";
const XSD: &str = "http://www.w3.org/2001/XMLSchema#";

/// The complete example of docs/assembly-format.md, kept here so the export path is tested even
/// while `fixtures/thesis/` is empty.
const EXAMPLE_DOCUMENT: &str = r#"{
  "flexasm": "assembly/1",
  "name": "switch",
  "label": "Toggle switch (thesis 7.1.1)",
  "length_unit": "mm",
  "parts": [
    {"name": "Case:1", "grounded": true, "pose": {"position": [0, 0, 10]},
     "shape": {"box": {"size": [30, 20, 20]}}},
    {"name": "Baton:1", "pose": {"position": [0, 0, 25]},
     "shape": {"box": {"size": [8, 8, 30]}}},
    {"name": "Pin:1", "pose": {"position": [0, 0, 25], "rpy": [1.5707963, 0, 0]},
     "shape": {"cylinder": {"radius": 1, "height": 20}}}
  ],
  "relations": [
    {"name": "Insert:1", "type": "insert", "child": "Baton:1", "parent": "Case:1",
     "child_surface": {"point": [0, 0, -5], "normal": [0, 0, -1]},
     "parent_surface": {"point": [0, 0, 10], "normal": [0, 0, 1]}},
    {"name": "Insert:2", "type": "insert", "child": "Pin:1", "parent": "Baton:1",
     "child_surface": {"point": [0, 0, 4], "normal": [0, 0, -1]},
     "parent_surface": {"point": [0, -4, 0], "normal": [0, -1, 0]}}
  ]
}
"#;

// ---------------------------------------------------------------------------------------------
// Parsing and the structural checks
// ---------------------------------------------------------------------------------------------

/// One RDF/XML document as horned-owl sees it.
struct Parsed {
    ontology: SetOntology<RcStr>,
    incomplete: IncompleteParse<RcStr>,
    /// IRIs horned-owl's declaration index saw as both class and individual.
    class_individual_puns: BTreeSet<String>,
    /// `owl:AllDisjointClasses` axioms taken back from the incomplete parse.
    recovered_all_disjoint: usize,
}

fn parse_rdfxml(bytes: &[u8]) -> Result<Parsed, HornedError> {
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
fn recover_all_disjoint_classes(p: &mut Parsed) {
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

fn parse_file(path: &Path) -> Result<Parsed, HornedError> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_rdfxml(&bytes)
}

/// A readable account of what the RDF reader could not map to OWL 2 (empty when complete).
fn incomplete_report(inc: &IncompleteParse<RcStr>) -> Vec<String> {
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

fn built_in(kind: NamedOWLEntityKind, iri: &str) -> bool {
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
fn declarations(ont: &SetOntology<RcStr>) -> BTreeMap<String, BTreeSet<NamedOWLEntityKind>> {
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

fn is_declaration(ac: &AnnotatedComponent<RcStr>) -> bool {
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
fn structural_problems(p: &Parsed) -> Vec<String> {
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

fn imports(ont: &SetOntology<RcStr>) -> Vec<String> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::Import(i) => Some(i.0.to_string()),
            _ => None,
        })
        .collect()
}

/// Named individuals asserted to be of one of `classes` (distinct individuals).
fn individuals_of(ont: &SetOntology<RcStr>, classes: &BTreeSet<String>) -> BTreeSet<String> {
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

fn one(iri: String) -> BTreeSet<String> {
    BTreeSet::from([iri])
}

/// Named classes with a direct `SubClassOf` axiom to `sup`.
fn direct_subclasses(ont: &SetOntology<RcStr>, sup: &str) -> BTreeSet<String> {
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
fn object_values(ont: &SetOntology<RcStr>, from: &str, property: &str) -> BTreeSet<String> {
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

fn component_count(ont: &SetOntology<RcStr>, pred: impl Fn(&Component<RcStr>) -> bool) -> usize {
    ont.iter().filter(|ac| pred(&ac.component)).count()
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn files_with_extension(dir: &Path, ext: &str) -> Vec<PathBuf> {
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

// ---------------------------------------------------------------------------------------------
// (a) the schema
// ---------------------------------------------------------------------------------------------

fn schema() -> Parsed {
    let path = repo("ontologies/assembly_base.owl");
    parse_file(&path).unwrap_or_else(|e| panic!("horned-owl rejects {}: {e}", path.display()))
}

#[test]
fn schema_parses_completely_with_every_term_declared_and_no_illegal_punning() {
    let s = schema();
    let problems = structural_problems(&s);
    assert!(
        problems.is_empty(),
        "horned-owl finds {} problem(s) in ontologies/assembly_base.owl:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
    assert!(
        imports(&s.ontology).is_empty(),
        "the schema imports nothing"
    );

    // Non-vacuous: horned-owl must see as many class declarations and disjointness axioms as
    // the file spells out, and the relation taxonomy.
    let text = std::fs::read_to_string(repo("ontologies/assembly_base.owl")).unwrap();
    let classes = component_count(&s.ontology, |c| matches!(c, Component::DeclareClass(_)));
    assert_eq!(
        classes,
        text.matches("<owl:Class rdf:about=").count(),
        "owl:Class declarations"
    );
    let disjoint = component_count(&s.ontology, |c| matches!(c, Component::DisjointClasses(_)));
    assert_eq!(
        disjoint,
        text.matches("<owl:AllDisjointClasses>").count(),
        "AllDisjointClasses"
    );
    let data_props = component_count(&s.ontology, |c| {
        matches!(c, Component::DeclareDataProperty(_))
    });
    assert_eq!(
        data_props,
        text.matches("<owl:DatatypeProperty rdf:about=").count()
    );
    let obj_props = component_count(&s.ontology, |c| {
        matches!(c, Component::DeclareObjectProperty(_))
    });
    assert_eq!(
        obj_props,
        text.matches("<owl:ObjectProperty rdf:about=").count()
    );
    assert!(!direct_subclasses(&s.ontology, &format!("{FA}Joint")).is_empty());
    assert!(!direct_subclasses(&s.ontology, &format!("{FA}Constraint")).is_empty());
    println!(
        "schema: {} components, {classes} classes, {obj_props} object and {data_props} data properties, {disjoint} disjointness axioms ({} owl:AllDisjointClasses recovered from horned-owl's incomplete parse)",
        s.ontology.iter().count(),
        s.recovered_all_disjoint
    );
}

// ---------------------------------------------------------------------------------------------
// (b) standalone exports of the thesis fixtures (and of the format's own example)
// ---------------------------------------------------------------------------------------------

/// Imports `path`, exports it standalone as RDF/XML and checks the result with horned-owl.
fn check_standalone_export(path: &Path, schema: &Parsed) -> String {
    let kb = flexasm::KnowledgeBase::new().expect("knowledge base");
    let summary = flexasm::import::import_path(&kb, path, false)
        .unwrap_or_else(|e| panic!("{}: import failed: {e}", path.display()));
    let graph = kb
        .resolve_assembly(&summary.graph)
        .expect("imported graph resolves");
    // Export with the plan, as `flexasm run` does: Plan and Action individuals must parse too.
    let plan = flexasm::plan::plan_assembly(&kb, &graph).expect("the fixture plans");
    assert!(!plan.actions.is_empty(), "{}: empty plan", path.display());
    // … and with the skill sequence and the execution log, as `flexasm run` exports it.
    let cell = flexasm::interpret::Cell::with_arms(2);
    let seq = flexasm::interpret::interpret(&kb, &graph, &cell).expect("the plan interprets");
    let report = flexasm::dispatch::dispatch(
        &kb,
        &graph,
        &seq,
        &mut flexasm::backend::SymbolicBackend::new(),
    )
    .expect("the skills dispatch");
    assert!(
        report.stop.is_none(),
        "{}: dispatch stopped",
        path.display()
    );
    let bytes = flexasm::export::export(&kb, &graph, flexasm::export::ExportFormat::RdfXml, true)
        .expect("standalone RDF/XML export");
    let what = format!("standalone export of {}", path.display());
    let p = parse_rdfxml(&bytes).unwrap_or_else(|e| panic!("horned-owl rejects the {what}: {e}"));

    let problems = structural_problems(&p);
    assert!(
        problems.is_empty(),
        "horned-owl finds {} problem(s) in the {what}:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
    assert_eq!(
        imports(&p.ontology),
        Vec::<String>::new(),
        "{what}: standalone means no owl:imports"
    );

    // Standalone means the whole schema is in the file: every schema axiom except the schema's
    // own ontology header.
    let exported: BTreeSet<&AnnotatedComponent<RcStr>> = p.ontology.iter().collect();
    let missing: Vec<String> = schema
        .ontology
        .iter()
        .filter(|ac| {
            !matches!(
                ac.component,
                Component::OntologyID(_) | Component::DocIRI(_) | Component::OntologyAnnotation(_)
            )
        })
        .filter(|ac| !exported.contains(ac))
        .take(5)
        .map(|ac| format!("{:?}", ac.component))
        .collect();
    assert!(
        missing.is_empty(),
        "{what}: schema axioms missing, e.g. {missing:?}"
    );

    // Counts that can fail for a real reason: what horned-owl sees against the importer's summary.
    let parts = individuals_of(&p.ontology, &one(format!("{FA}Part")));
    assert_eq!(
        parts.len(),
        summary.parts,
        "{what}: individuals asserted fa:Part"
    );
    let actions = individuals_of(&p.ontology, &one(format!("{FA}Action")));
    assert_eq!(
        actions.len(),
        plan.actions.len(),
        "{what}: individuals asserted fa:Action"
    );
    let records = individuals_of(&p.ontology, &one(format!("{FA}ExecutionRecord")));
    assert_eq!(
        records.len(),
        report.records.len(),
        "{what}: individuals asserted fa:ExecutionRecord"
    );
    let snapshots = individuals_of(&p.ontology, &one(format!("{FA}Snapshot")));
    assert_eq!(
        snapshots.len(),
        summary.snapshots,
        "{what}: individuals asserted fa:Snapshot"
    );
    let mut relation_kinds: BTreeSet<String> = [
        format!("{FA}Relation"),
        format!("{FA}Joint"),
        format!("{FA}Constraint"),
    ]
    .into();
    relation_kinds.extend(direct_subclasses(&schema.ontology, &format!("{FA}Joint")));
    relation_kinds.extend(direct_subclasses(
        &schema.ontology,
        &format!("{FA}Constraint"),
    ));
    let relations = individuals_of(&p.ontology, &relation_kinds);
    assert_eq!(
        relations.len(),
        summary.relations,
        "{what}: individuals of a relation kind"
    );
    let assemblies = individuals_of(&p.ontology, &one(format!("{FA}Assembly")));
    assert_eq!(
        assemblies.len(),
        1,
        "{what}: one fa:Assembly individual, got {assemblies:?}"
    );
    let assembly = assemblies.iter().next().unwrap();
    let has_part = object_values(&p.ontology, assembly, &format!("{FA}hasPart"));
    assert_eq!(
        has_part, parts,
        "{what}: fa:hasPart of the assembly = the fa:Part individuals"
    );
    let has_snapshot = object_values(&p.ontology, assembly, &format!("{FA}hasSnapshot"));
    assert_eq!(
        has_snapshot, snapshots,
        "{what}: fa:hasSnapshot = the fa:Snapshot individuals"
    );
    // Every part is a declared named individual (flexasm writes owl:NamedIndividual for each).
    let declared = declarations(&p.ontology);
    for part in &parts {
        assert!(
            declared
                .get(part)
                .is_some_and(|k| k.contains(&NamedOWLEntityKind::NamedIndividual)),
            "{what}: part <{part}> is not declared owl:NamedIndividual"
        );
    }
    format!(
        "{}: {} parts, {} relations, {} snapshots, {} OWL components",
        summary.name,
        parts.len(),
        relations.len(),
        snapshots.len(),
        p.ontology.iter().count()
    )
}

#[test]
fn format_example_exports_standalone_cleanly() {
    let dir = std::env::temp_dir().join(format!("flexasm-owl-horned-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("switch.json");
    std::fs::write(&path, EXAMPLE_DOCUMENT).unwrap();
    let line = check_standalone_export(&path, &schema());
    let _ = std::fs::remove_dir_all(&dir);
    println!("{line}");
}

#[test]
fn thesis_fixtures_export_standalone_cleanly() {
    let fixtures = files_with_extension(&repo("fixtures/thesis"), "json");
    if fixtures.is_empty() {
        // Not a silent skip: the schema, the format example and fixtures/invalid are still
        // checked by the other tests of this file.
        println!("fixtures/thesis has no .json yet: nothing to export (schema and example still checked)");
        return;
    }
    let schema = schema();
    for f in &fixtures {
        println!("{}", check_standalone_export(f, &schema));
    }
    println!("{} thesis fixture(s) exported and checked", fixtures.len());
}

#[test]
fn o2ac_assemblies_export_standalone_cleanly() {
    let schema = schema();
    // Our own o2ac-format fixture always; the WRS 2020 unit with its sidecar when the o2ac data
    // is beside the repository (or at $FLEXASM_O2AC_DIR).
    println!(
        "{}",
        check_standalone_export(&repo("fixtures/o2ac/peg_board"), &schema)
    );
    let db = std::env::var_os("FLEXASM_O2AC_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo("../shared/data/o2ac"));
    if !db.join("wrs_assembly_2020/frames_to_mate.csv").is_file() {
        println!("skipped WRS 2020: no o2ac data at {}", db.display());
        return;
    }
    println!(
        "{}",
        check_standalone_export(&repo("fixtures/o2ac/wrs2020.yaml"), &schema)
    );
}

// ---------------------------------------------------------------------------------------------
// (c) fixtures/invalid
// ---------------------------------------------------------------------------------------------

/// What horned-owl must make of each file of fixtures/invalid (see its README.md).
enum Expect {
    /// `read` returns an error.
    ReadError,
    /// Parsed, but [`structural_problems`] reports something containing this text.
    Problem(&'static str),
    /// horned-owl cannot see the fault (HermiT rejects it in .ci/run): the file must parse
    /// cleanly, and this check confirms the fault is still in it.
    HermitOnly(fn(&SetOntology<RcStr>) -> Result<(), String>),
}

fn has_class_assertion(ont: &SetOntology<RcStr>, individual: &str, class: &str) -> bool {
    individuals_of(ont, &one(class.to_string())).contains(individual)
}

fn disjoint_pair(ont: &SetOntology<RcStr>, a: &str, b: &str) -> bool {
    ont.iter().any(|ac| match &ac.component {
        Component::DisjointClasses(d) => {
            let named: BTreeSet<&str> =
                d.0.iter()
                    .filter_map(|ce| match ce {
                        ClassExpression::Class(c) => Some(&*c.0),
                        _ => None,
                    })
                    .collect();
            named.contains(a) && named.contains(b)
        }
        _ => false,
    })
}

fn data_values(ont: &SetOntology<RcStr>, from: &str, property: &str) -> Vec<(String, String)> {
    ont.iter()
        .filter_map(|ac| match &ac.component {
            Component::DataPropertyAssertion(DataPropertyAssertion {
                dp,
                from: Individual::Named(NamedIndividual(f)),
                to:
                    Literal::Datatype {
                        literal,
                        datatype_iri,
                    },
            }) if &*dp.0 == property && &**f == from => {
                Some((literal.clone(), datatype_iri.to_string()))
            }
            _ => None,
        })
        .collect()
}

fn still_disjoint_violation(ont: &SetOntology<RcStr>) -> Result<(), String> {
    let ind = "https://flexasm.org/test/invalid/inconsistent_disjoint#relation-Mate-1";
    let ok = has_class_assertion(ont, ind, &format!("{FA}RigidJoint"))
        && has_class_assertion(ont, ind, &format!("{FA}MateConstraint"))
        && disjoint_pair(ont, &format!("{FA}Joint"), &format!("{FA}Constraint"))
        && direct_subclasses(ont, &format!("{FA}Joint")).contains(&format!("{FA}RigidJoint"))
        && direct_subclasses(ont, &format!("{FA}Constraint"))
            .contains(&format!("{FA}MateConstraint"));
    ok.then_some(()).ok_or_else(|| {
        "expected <relation-Mate-1> typed fa:RigidJoint and fa:MateConstraint, both subclass axioms and DisjointClasses(fa:Joint, fa:Constraint)".into()
    })
}

fn still_functional_violation(ont: &SetOntology<RcStr>) -> Result<(), String> {
    let ind = "https://flexasm.org/test/invalid/inconsistent_functional#part-Case-1";
    let prop = format!("{FA}isGrounded");
    let functional = ont.iter().any(
        |ac| matches!(&ac.component, Component::FunctionalDataProperty(f) if *f.0 .0 == *prop),
    );
    let values: BTreeSet<String> = data_values(ont, ind, &prop)
        .into_iter()
        .filter(|(_, dt)| *dt == format!("{XSD}boolean"))
        .map(|(v, _)| v)
        .collect();
    (functional && values == BTreeSet::from(["false".into(), "true".into()]))
        .then_some(())
        .ok_or_else(|| format!("expected FunctionalDataProperty(fa:isGrounded) and values true and false, got functional={functional}, values={values:?}"))
}

fn still_malformed_literal(ont: &SetOntology<RcStr>) -> Result<(), String> {
    let ind = "https://flexasm.org/test/invalid/malformed_literal#part-Case-1";
    let values = data_values(ont, ind, &format!("{FA}mass"));
    (values == vec![("abc".to_string(), format!("{XSD}double"))])
        .then_some(())
        .ok_or_else(|| format!("expected fa:mass \"abc\"^^xsd:double, got {values:?}"))
}

fn invalid_expectations() -> BTreeMap<&'static str, Expect> {
    BTreeMap::from([
        // Reasoning needed: horned-owl cannot see an inconsistency.
        (
            "inconsistent_disjoint.owl",
            Expect::HermitOnly(still_disjoint_violation),
        ),
        (
            "inconsistent_functional.owl",
            Expect::HermitOnly(still_functional_violation),
        ),
        // horned-owl keeps a literal's lexical form as a string and never checks it against
        // its datatype, so "abc"^^xsd:double passes it.
        (
            "malformed_literal.owl",
            Expect::HermitOnly(still_malformed_literal),
        ),
        // What horned-owl can see.
        (
            "undeclared_property.owl",
            Expect::Problem("simple triple(s) left unparsed"),
        ),
        (
            "undeclared_class.owl",
            Expect::Problem("undeclared Class used"),
        ),
        ("illegal_punning.owl", Expect::Problem("illegal punning")),
        ("malformed_rdfxml.owl", Expect::ReadError),
    ])
}

#[test]
fn invalid_fixtures_are_rejected_where_horned_owl_can_see_the_fault() {
    let dir = repo("fixtures/invalid");
    let files = files_with_extension(&dir, "owl");
    let expectations = invalid_expectations();
    let names: BTreeSet<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = expectations.keys().map(|k| k.to_string()).collect();
    assert_eq!(
        names, expected,
        "fixtures/invalid/*.owl and this test's table (and fixtures/invalid/README.md) must list the same files"
    );

    for file in &files {
        let name = file.file_name().unwrap().to_string_lossy();
        let parsed = parse_file(file);
        match (&expectations[&*name], parsed) {
            (Expect::ReadError, Err(e)) => println!("{name}: rejected by horned-owl: {e}"),
            (Expect::ReadError, Ok(_)) => panic!("{name}: horned-owl must fail to read it"),
            (Expect::Problem(_) | Expect::HermitOnly(_), Err(e)) => {
                panic!("{name}: horned-owl cannot read it at all ({e}); the fixture is broken in the wrong way")
            }
            (Expect::Problem(text), Ok(p)) => {
                let problems = structural_problems(&p);
                assert!(
                    problems.iter().any(|m| m.contains(text)),
                    "{name}: expected a problem containing {text:?}, got {problems:?}"
                );
                println!("{name}: reported by horned-owl: {}", problems.join("; "));
            }
            (Expect::HermitOnly(still_faulty), Ok(p)) => {
                let problems = structural_problems(&p);
                assert!(
                    problems.is_empty(),
                    "{name}: must be clean OWL 2 DL apart from its one fault (so HermiT rejects it for that), but horned-owl finds: {problems:?}"
                );
                assert!(
                    imports(&p.ontology).is_empty(),
                    "{name}: must be standalone"
                );
                if let Err(e) = still_faulty(&p.ontology) {
                    panic!("{name}: no longer contains its fault: {e}");
                }
                println!("{name}: parses cleanly; its fault is for HermiT (.ci/run)");
            }
        }
    }
}
