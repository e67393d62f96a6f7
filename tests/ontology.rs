//! The schema file, the vocabulary module and the generated Turtle copy agree.

use std::collections::BTreeSet;

use flexasm::ontology::{self, Schema};
use flexasm::vocab;
use oxigraph::model::vocab::{rdf, rdfs};
use oxigraph::model::{NamedOrBlankNode, Term};

fn schema() -> Schema {
    Schema::from_triples(&ontology::schema_triples().expect("schema parses"))
}

#[test]
fn vocab_module_declares_exactly_the_schema_terms() {
    let declared: BTreeSet<String> = schema()
        .declared_terms()
        .into_iter()
        .filter(|t| t.starts_with(vocab::NS))
        .collect();
    let in_code: BTreeSet<String> = vocab::ALL.iter().map(|t| t.as_str().to_string()).collect();
    assert_eq!(
        in_code.len(),
        vocab::ALL.len(),
        "a term is listed twice in vocab.rs"
    );
    let missing_in_code: Vec<_> = declared.difference(&in_code).collect();
    let missing_in_schema: Vec<_> = in_code.difference(&declared).collect();
    assert!(
        missing_in_code.is_empty(),
        "declared but not in vocab.rs: {missing_in_code:?}"
    );
    assert!(
        missing_in_schema.is_empty(),
        "in vocab.rs but not declared: {missing_in_schema:?}"
    );
}

#[test]
fn every_term_has_label_comment_and_properties_domain_and_range() {
    let triples = ontology::schema_triples().unwrap();
    let s = schema();
    let has = |iri: &str, pred: &str| {
        triples.iter().any(|t| {
            matches!(&t.subject, NamedOrBlankNode::NamedNode(n) if n.as_str() == iri)
                && t.predicate.as_str() == pred
        })
    };
    for term in vocab::ALL {
        let iri = term.as_str();
        assert!(has(iri, rdfs::LABEL.as_str()), "{iri} has no rdfs:label");
        assert!(
            has(iri, rdfs::COMMENT.as_str()),
            "{iri} has no rdfs:comment"
        );
    }
    for (iri, decl) in s.object_properties.iter().chain(&s.data_properties) {
        assert!(!decl.domain.is_empty(), "{iri} has no domain");
        assert!(decl.range.is_some(), "{iri} has no range");
        for d in &decl.domain {
            assert!(
                s.classes.contains(d),
                "{iri}: domain {d} is not a declared class"
            );
        }
    }
    for (iri, decl) in &s.object_properties {
        let r = decl.range.as_ref().unwrap();
        assert!(
            s.classes.contains(r),
            "{iri}: range {r} is not a declared class"
        );
    }
}

#[test]
fn no_punning_and_no_remote_imports() {
    let s = schema();
    let mut kinds: Vec<BTreeSet<String>> = vec![
        s.classes.clone(),
        s.object_properties.keys().cloned().collect(),
        s.data_properties.keys().cloned().collect(),
        s.annotation_properties.clone(),
    ];
    for i in 0..kinds.len() {
        for j in i + 1..kinds.len() {
            let both: Vec<_> = kinds[i].intersection(&kinds[j]).collect();
            assert!(both.is_empty(), "IRIs declared with two kinds: {both:?}");
        }
    }
    kinds.clear();
    let triples = ontology::schema_triples().unwrap();
    assert!(
        !triples
            .iter()
            .any(|t| t.predicate.as_str() == "http://www.w3.org/2002/07/owl#imports"),
        "the schema must not import anything"
    );
    let version = triples
        .iter()
        .find(|t| t.predicate.as_str() == "http://www.w3.org/2002/07/owl#versionIRI");
    assert!(
        matches!(version.map(|t| &t.object), Some(Term::NamedNode(n)) if n.as_str() == vocab::VERSION_IRI),
        "owl:versionIRI must be {}",
        vocab::VERSION_IRI
    );
    let ontologies = triples
        .iter()
        .filter(|t| {
            t.predicate == rdf::TYPE
                && t.object.to_string() == "<http://www.w3.org/2002/07/owl#Ontology>"
        })
        .count();
    assert_eq!(ontologies, 1);
}

#[test]
fn relation_kinds_are_disjoint_joint_and_constraint_classes() {
    let s = schema();
    for kind in flexasm::model::RelationKind::ALL {
        let class = kind.class().as_str();
        let up = s.ancestors(class);
        let parent = if kind.is_joint() {
            vocab::JOINT
        } else {
            vocab::CONSTRAINT
        };
        assert!(
            up.contains(parent.as_str()),
            "{class} is not under {}",
            parent.as_str()
        );
        assert!(up.contains(vocab::RELATION.as_str()));
    }
    let joints = s
        .disjoint
        .iter()
        .find(|g| g.contains(&vocab::RIGID_JOINT.as_str().to_string()))
        .expect("joint kinds are declared disjoint");
    assert_eq!(joints.len(), 6);
}

#[test]
fn turtle_copy_is_generated_from_the_rdfxml_source() {
    let committed = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/ontologies/assembly_base.ttl"
    ))
    .expect("ontologies/assembly_base.ttl exists");
    let generated = ontology::schema_turtle().unwrap();
    assert!(
        committed == generated,
        "ontologies/assembly_base.ttl is stale: run `cargo run -- ontology -f turtle -o ontologies/assembly_base.ttl`"
    );
}

#[test]
fn the_documentation_lists_every_term() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/ontology.md")).unwrap();
    for term in vocab::ALL {
        let local = term.as_str().trim_start_matches(vocab::NS);
        assert!(
            doc.contains(&format!("| `fa:{local}` |")),
            "docs/ontology.md has no row for fa:{local}"
        );
    }
}
