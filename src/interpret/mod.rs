//! The interpret stage: a plan becomes a skill sequence for a cell of arms (Sec. 5.1.5,
//! Alg. 5.13–5.21).
//!
//! The plan is read from the store (`queries/interpret/`), with the undo→redo pairs derived by
//! the rule `queries/rules/shift.rq`; the skill sequence is written back as `fa:SkillSequence`
//! and `fa:Skill` individuals, with the cell's `fa:Robot` and `fa:Arm`s.

mod algorithm;
pub mod checks;
mod skill;

use oxigraph::model::vocab::{rdf, rdfs, xsd};
use oxigraph::model::{GraphName, Literal, NamedNode, NamedNodeRef, Quad, Term};
use oxigraph::sparql::QueryResults;

use crate::error::{Error, Result};
use crate::store::rows::{boolean, number, solutions, text};
use crate::store::{iri, AssemblyIris, KnowledgeBase};
use crate::vocab as fa;
pub use skill::{cells, Cell, Skill, SkillKind, COLUMNS};

const ACTIONS: &str = include_str!("../../queries/interpret/actions.rq");
const RELATED: &str = include_str!("../../queries/interpret/related_children.rq");
const GROUNDED: &str = include_str!("../../queries/interpret/grounded.rq");
const CONTACTS: &str = include_str!("../../queries/interpret/contacts.rq");
const STRATEGY: &str = include_str!("../../queries/interpret/strategy.rq");
const SHIFT_RULE: &str = include_str!("../../queries/rules/shift.rq");

/// One plan action, as the interpretation reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanAction {
    /// 1-based index.
    pub index: usize,
    /// Parent part name.
    pub parent: String,
    /// Child part name.
    pub child: String,
    /// Release instead of satisfy.
    pub undo: bool,
    /// A relation is pre-satisfied.
    pub presat: bool,
    /// A relation is a screw.
    pub screw: bool,
    /// Originating snapshot name.
    pub snapshot: String,
    /// Originating snapshot index.
    pub snapshot_index: usize,
    /// The connection has related (multi-contact) connections.
    pub multi: bool,
    /// The common child of the related connections (the belt), for a multi-contact action.
    pub common: Option<String>,
    /// An undo redone by the next action (derived by `queries/rules/shift.rq`).
    pub redone: bool,
}

/// What the interpretation works on.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanView {
    /// The actions in order.
    pub actions: Vec<PlanAction>,
    /// Grounded part names.
    pub grounded: Vec<String>,
    /// Per snapshot index, the touching part pairs (names, sorted pair).
    pub contacts: std::collections::BTreeMap<usize, std::collections::BTreeSet<(String, String)>>,
    /// The assembly's plan strategy (`general` or `block-world`).
    pub strategy: String,
}

impl PlanView {
    /// Parts delivered attached to another (pre-satisfied actions): (child, parent).
    pub fn delivered(&self) -> Vec<(String, String)> {
        self.actions
            .iter()
            .filter(|a| a.presat && !a.undo)
            .map(|a| (a.child.clone(), a.parent.clone()))
            .collect()
    }
}

/// An interpreted plan.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillSequence {
    /// The cell.
    pub cell: Cell,
    /// The skills in order.
    pub skills: Vec<Skill>,
}

impl SkillSequence {
    /// IRI of the cell's arm `name` in `graph`.
    pub fn arm_iri(&self, graph: &NamedNode, name: &str) -> NamedNode {
        iri::child_of(graph, &format!("cell/arm/{}", iri::encode_segment(name)))
    }

    /// IRI of skill `index` in `graph`.
    pub fn skill_iri(&self, graph: &NamedNode, index: usize) -> NamedNode {
        iri::child_of(graph, &format!("skills/{index}"))
    }
}

/// Derives the rule facts the interpretation uses (`fa:redoneBy`) and adds them to the graph.
fn derive_rules(kb: &KnowledgeBase, graph: &NamedNode) -> Result<()> {
    let triples: Vec<oxigraph::model::Triple> = match kb.query_graph(SHIFT_RULE, graph)? {
        QueryResults::Graph(t) => t
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::Sparql(e.to_string()))?,
        _ => {
            return Err(Error::Sparql(
                "queries/rules/shift.rq is not a CONSTRUCT query".into(),
            ))
        }
    };
    let g = GraphName::NamedNode(graph.clone());
    let quads: Vec<Quad> = triples.into_iter().map(|t| t.in_graph(g.clone())).collect();
    let mut tx = kb.store().start_transaction()?;
    tx.extend(quads.iter());
    tx.commit()?;
    Ok(())
}

/// Reads the stored plan of `graph` (planning must have run).
pub fn load(kb: &KnowledgeBase, graph: &NamedNode) -> Result<PlanView> {
    derive_rules(kb, graph)?;
    let related: std::collections::HashMap<String, String> =
        solutions(kb.query_graph(RELATED, graph)?)?
            .iter()
            .map(|r| {
                Ok((
                    crate::store::rows::iri(r, "action")?.as_str().to_string(),
                    text(r, "common")?.to_string(),
                ))
            })
            .collect::<Result<_>>()?;
    let mut actions = Vec::new();
    for row in solutions(kb.query_graph(ACTIONS, graph)?)? {
        let iri = crate::store::rows::iri(&row, "action")?;
        actions.push(PlanAction {
            index: number(&row, "index")?,
            parent: text(&row, "parent")?.to_string(),
            child: text(&row, "child")?.to_string(),
            undo: boolean(&row, "undo")?,
            presat: boolean(&row, "presat")?,
            screw: boolean(&row, "screw")?,
            snapshot: text(&row, "snapshot")?.to_string(),
            snapshot_index: number(&row, "snapshotIndex")?,
            multi: boolean(&row, "multi")?,
            common: related.get(iri.as_str()).cloned(),
            redone: boolean(&row, "redone")?,
        });
    }
    if actions.is_empty() {
        return Err(Error::Store(format!(
            "<{}> has no plan; run `flexasm plan` (or plan::plan_assembly) first",
            graph.as_str()
        )));
    }
    let grounded = solutions(kb.query_graph(GROUNDED, graph)?)?
        .iter()
        .map(|r| Ok(text(r, "name")?.to_string()))
        .collect::<Result<_>>()?;
    let mut contacts: std::collections::BTreeMap<
        usize,
        std::collections::BTreeSet<(String, String)>,
    > = Default::default();
    for r in solutions(kb.query_graph(CONTACTS, graph)?)? {
        let (a, b) = (text(&r, "a")?.to_string(), text(&r, "b")?.to_string());
        let pair = if a < b { (a, b) } else { (b, a) };
        contacts
            .entry(number(&r, "snapshotIndex")?)
            .or_default()
            .insert(pair);
    }
    let strategy = solutions(kb.query_graph(STRATEGY, graph)?)?
        .first()
        .map(|r| text(r, "strategy").map(str::to_string))
        .transpose()?
        .unwrap_or_else(|| "general".into());
    Ok(PlanView {
        actions,
        grounded,
        contacts,
        strategy,
    })
}

/// Interprets the stored plan of `graph` for `cell`, and writes the skill sequence back.
pub fn interpret(kb: &KnowledgeBase, graph: &NamedNode, cell: &Cell) -> Result<SkillSequence> {
    interpret_checked(kb, graph, cell).map(|(seq, _)| seq)
}

/// [`interpret`], then the experts' checks (Sec. 7.2) on the result, from the same reading of
/// the plan: the CLI and the HTTP API both report the violations next to the skill table.
pub fn interpret_checked(
    kb: &KnowledgeBase,
    graph: &NamedNode,
    cell: &Cell,
) -> Result<(SkillSequence, Vec<checks::Violation>)> {
    let view = load(kb, graph)?;
    let skills = algorithm::interpret(&view, cell, view.strategy == "block-world")?;
    let seq = SkillSequence {
        cell: cell.clone(),
        skills,
    };
    write(kb, graph, &seq)?;
    let violations = checks::check(&seq, &view.grounded, &view.delivered());
    Ok((seq, violations))
}

/// Replaces the skill sequence (and the cell) stored in `graph` with `seq`.
pub fn write(kb: &KnowledgeBase, graph: &NamedNode, seq: &SkillSequence) -> Result<()> {
    let iris = AssemblyIris::from_graph(graph.as_str())
        .ok_or_else(|| Error::UnknownAssembly(graph.as_str().into()))?;
    let g = GraphName::NamedNode(graph.clone());
    let quad = |s: &NamedNode, p: NamedNodeRef<'_>, o: Term| {
        Quad::new(s.clone(), p.into_owned(), o, g.clone())
    };
    let ni: Term = NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#NamedIndividual")
        .into_owned()
        .into();
    let robot = iri::child_of(graph, "cell");
    let sequence = iri::child_of(graph, "skills");
    let part = |name: &str| iris.part(name);
    let mut quads = vec![
        quad(&robot, rdf::TYPE, fa::ROBOT.into_owned().into()),
        quad(&robot, rdf::TYPE, ni.clone()),
        quad(
            &robot,
            rdfs::LABEL,
            Literal::new_simple_literal(format!("{}-arm cell", seq.cell.arms.len())).into(),
        ),
        quad(&sequence, rdf::TYPE, fa::SKILL_SEQUENCE.into_owned().into()),
        quad(&sequence, rdf::TYPE, ni.clone()),
        quad(
            &sequence,
            rdfs::LABEL,
            Literal::new_simple_literal("skill sequence").into(),
        ),
        quad(&sequence, fa::SEQUENCE_OF, iris.plan().into()),
        quad(&sequence, fa::EXECUTED_BY, robot.clone().into()),
    ];
    for a in &seq.cell.arms {
        let arm = seq.arm_iri(graph, a);
        let gripper = iri::child_of(&arm, "gripper");
        quads.push(quad(&robot, fa::HAS_ARM, arm.clone().into()));
        quads.push(quad(&arm, rdf::TYPE, fa::ARM.into_owned().into()));
        quads.push(quad(&arm, rdf::TYPE, ni.clone()));
        quads.push(quad(
            &arm,
            rdfs::LABEL,
            Literal::new_simple_literal(a).into(),
        ));
        quads.push(quad(
            &arm,
            fa::ARM_NAME,
            Literal::new_simple_literal(a).into(),
        ));
        quads.push(quad(&arm, fa::HAS_GRIPPER, gripper.clone().into()));
        quads.push(quad(&gripper, rdf::TYPE, fa::GRIPPER.into_owned().into()));
        quads.push(quad(&gripper, rdf::TYPE, ni.clone()));
        quads.push(quad(
            &gripper,
            rdfs::LABEL,
            Literal::new_simple_literal(format!("{a} gripper")).into(),
        ));
    }
    for s in &seq.skills {
        let n = seq.skill_iri(graph, s.index);
        quads.push(quad(&sequence, fa::HAS_SKILL, n.clone().into()));
        quads.push(quad(&n, rdf::TYPE, s.kind.class().into_owned().into()));
        quads.push(quad(&n, rdf::TYPE, ni.clone()));
        quads.push(quad(
            &n,
            rdfs::LABEL,
            Literal::new_simple_literal(cells(s)[..5].join(" ").trim_end().to_string()).into(),
        ));
        quads.push(quad(
            &n,
            fa::SKILL_INDEX,
            Literal::new_typed_literal(s.index.to_string(), xsd::INTEGER).into(),
        ));
        if let Some(arm) = &s.arm_name {
            quads.push(quad(&n, fa::ACTING_ARM, seq.arm_iri(graph, arm).into()));
        }
        if let Some(t) = &s.target {
            quads.push(quad(&n, fa::SKILL_TARGET, part(t).into()));
        }
        if let Some(o) = &s.other {
            quads.push(quad(&n, fa::OTHER_TARGET, part(o).into()));
        }
        if let Some(a) = s.action {
            quads.push(quad(&n, fa::FROM_ACTION, iris.action(a).into()));
        }
    }
    let mut tx = kb.store().start_transaction()?;
    // Remove the previous sequence and cell: their own triples, and those of their skills, arms
    // and grippers (found through the links, not by scanning the graph).
    let mut subjects: Vec<NamedNode> = vec![sequence.clone(), robot.clone()];
    let linked = |tx: &oxigraph::store::Transaction<'_>,
                  s: &NamedNode,
                  p: NamedNodeRef<'_>|
     -> Result<Vec<NamedNode>> {
        tx.quads_for_pattern(Some(s.as_ref().into()), Some(p), None, Some(g.as_ref()))
            .filter_map(|q| match q {
                Ok(q) => match q.object {
                    Term::NamedNode(n) => Some(Ok(n)),
                    _ => None,
                },
                Err(e) => Some(Err(e.into())),
            })
            .collect()
    };
    subjects.extend(linked(&tx, &sequence, fa::HAS_SKILL)?);
    let arms = linked(&tx, &robot, fa::HAS_ARM)?;
    for arm in &arms {
        subjects.extend(linked(&tx, arm, fa::HAS_GRIPPER)?);
    }
    subjects.extend(arms);
    let mut old = Vec::new();
    for subject in &subjects {
        for q in tx.quads_for_pattern(Some(subject.as_ref().into()), None, None, Some(g.as_ref())) {
            old.push(q?);
        }
    }
    for q in &old {
        tx.remove(q);
    }
    tx.extend(quads.iter());
    tx.commit()?;
    Ok(())
}
