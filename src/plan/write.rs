//! Writing a plan into its assembly's graph, replacing any earlier one, in one transaction.

use oxigraph::model::vocab::{rdf, rdfs, xsd};
use oxigraph::model::{GraphName, Literal, NamedNode, NamedNodeRef, Quad, Term};
use oxigraph::sparql::{QueryResults, SparqlEvaluator};

use super::Plan;
use crate::error::{Error, Result};
use crate::store::{AssemblyIris, KnowledgeBase};
use crate::vocab as fa;

const EXISTING_PLAN: &str = include_str!("../../queries/plan/existing_plan.rq");
const OWL_NAMED_INDIVIDUAL: NamedNodeRef<'static> =
    NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#NamedIndividual");

/// Replaces the plan of `plan.graph` with `plan`, atomically.
pub fn write_plan(kb: &KnowledgeBase, plan: &Plan) -> Result<()> {
    let iris = AssemblyIris::from_graph(plan.graph.as_str())
        .ok_or_else(|| Error::UnknownAssembly(plan.graph.as_str().into()))?;
    let graph = GraphName::NamedNode(plan.graph.clone());
    let quad = |s: &NamedNode, p: NamedNodeRef<'_>, o: Term| {
        Quad::new(s.clone(), p.into_owned(), o, graph.clone())
    };
    let mut quads = Vec::new();
    let p = iris.plan();
    quads.push(quad(&p, rdf::TYPE, fa::PLAN.into_owned().into()));
    quads.push(quad(
        &p,
        rdf::TYPE,
        OWL_NAMED_INDIVIDUAL.into_owned().into(),
    ));
    quads.push(quad(
        &p,
        rdfs::LABEL,
        Literal::new_simple_literal("assembly plan").into(),
    ));
    quads.push(quad(&p, fa::PLAN_OF, plan.assembly.clone().into()));
    quads.push(quad(
        &p,
        fa::PLAN_STRATEGY,
        Literal::new_simple_literal(&plan.strategy).into(),
    ));
    for a in &plan.actions {
        let n = iris.action(a.index);
        let undo = if a.undo { "undo " } else { "" };
        quads.push(quad(&p, fa::HAS_ACTION, n.clone().into()));
        quads.push(quad(&n, rdf::TYPE, fa::ACTION.into_owned().into()));
        quads.push(quad(
            &n,
            rdf::TYPE,
            OWL_NAMED_INDIVIDUAL.into_owned().into(),
        ));
        quads.push(quad(
            &n,
            rdfs::LABEL,
            Literal::new_simple_literal(format!("{} {undo}{} → {}", a.index, a.parent, a.child))
                .into(),
        ));
        quads.push(quad(
            &n,
            fa::ACTION_INDEX,
            Literal::new_typed_literal(a.index.to_string(), xsd::INTEGER).into(),
        ));
        quads.push(quad(&n, fa::ACTION_CONNECTION, a.connection.clone().into()));
        quads.push(quad(&n, fa::HAS_PARENT, a.parent_iri.clone().into()));
        quads.push(quad(&n, fa::HAS_CHILD, a.child_iri.clone().into()));
        quads.push(quad(&n, fa::IS_UNDO, Literal::from(a.undo).into()));
        quads.push(quad(
            &n,
            fa::IS_PRESATISFIED,
            Literal::from(a.presat).into(),
        ));
        quads.push(quad(&n, fa::IS_SCREW, Literal::from(a.screw).into()));
        quads.push(quad(&n, fa::ORIGIN_SNAPSHOT, a.snapshot_iri.clone().into()));
    }
    for (c, changed) in &plan.changed {
        quads.push(quad(c, fa::IS_CHANGED, Literal::from(*changed).into()));
    }
    let mut tx = kb.store().start_transaction()?;
    let mut old = Vec::new();
    {
        let mut prepared = SparqlEvaluator::new()
            .parse_query(EXISTING_PLAN)
            .map_err(|e| Error::Sparql(e.to_string()))?;
        prepared
            .dataset_mut()
            .set_default_graph(vec![graph.clone()]);
        if let QueryResults::Graph(triples) = prepared
            .on_transaction(&tx)
            .execute()
            .map_err(|e| Error::Sparql(e.to_string()))?
        {
            for t in triples {
                let t = t.map_err(|e| Error::Sparql(e.to_string()))?;
                old.push(t.in_graph(graph.clone()));
            }
        }
    }
    for q in &old {
        tx.remove(q);
    }
    tx.extend(quads.iter());
    tx.commit()?;
    Ok(())
}
