//! Independent OWL checks with horned-owl 4 (an RDF/XML → OWL 2 structural parser, no reasoner)
//! of the OWL files in the repository: the schema (ontologies/assembly_base.owl) and the
//! deliberately invalid files of fixtures/invalid. The standalone exports are checked in
//! tests/owl_horned_export.rs. What horned-owl can see and how it is asked (the parse,
//! [`structural_problems`], the `owl:AllDisjointClasses` workaround) is described in
//! tests/common/owl_horned.rs, which both files share.
//!
//! What horned-owl cannot see: anything that needs reasoning (inconsistency: disjoint classes
//! sharing an individual, two values of a functional property) and ill-typed literals
//! (`"abc"^^xsd:double`: literals are kept as strings). Those are HermiT's job in `.ci/run`;
//! here the corresponding `fixtures/invalid` files are only checked to be otherwise clean and to
//! still contain the contradiction they exist for, so HermiT rejects them for the right reason.

use std::collections::{BTreeMap, BTreeSet};

use horned_owl::model::{
    ClassExpression, Component, DataPropertyAssertion, Individual, Literal, NamedIndividual, RcStr,
};
use horned_owl::ontology::set::SetOntology;

#[path = "common/owl_horned.rs"]
mod owl_common;

use owl_common::*;

// ---------------------------------------------------------------------------------------------
// (a) the schema
// ---------------------------------------------------------------------------------------------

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
