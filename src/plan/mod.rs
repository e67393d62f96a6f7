//! The plan stage: the thesis's plan generation (Sec. 5.1.4, Alg. 5.2–5.12) over the store.
//!
//! The planner reads an assembly only through the SPARQL queries in `queries/plan/` and writes
//! a `fa:Plan` with ordered `fa:Action` individuals back into the assembly's graph, in one
//! transaction that first removes any earlier plan, so planning twice replaces the plan.
//!
//! Two strategies: `general` (Alg. 5.2 with FindDifferences/IdentifyAffected/AddAffected between
//! snapshots) and `block-world` (Sec. 7.1.4: undo back to the earliest change, then rebuild),
//! chosen by the assembly's `fa:planStrategy`.

mod changes;
mod load;
mod order;
mod write;

use oxigraph::model::NamedNode;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::store::KnowledgeBase;
pub use load::QUERIES;
pub use write::write_plan;

/// One action of a plan, as the thesis's tables show it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Action {
    /// 1-based position in the plan.
    pub index: usize,
    /// Parent part name.
    pub parent: String,
    /// Child part name.
    pub child: String,
    /// Release the connection instead of satisfying it.
    pub undo: bool,
    /// Some relation of the connection is pre-satisfied.
    pub presat: bool,
    /// Some relation of the connection is a screw.
    pub screw: bool,
    /// Name of the snapshot whose differences produced the action.
    pub snapshot: String,
    /// The connection individual (for an undo, the previous snapshot's).
    #[serde(skip)]
    pub connection: NamedNode,
    /// Parent part individual.
    #[serde(skip)]
    pub parent_iri: NamedNode,
    /// Child part individual.
    #[serde(skip)]
    pub child_iri: NamedNode,
    /// The originating snapshot individual.
    #[serde(skip)]
    pub snapshot_iri: NamedNode,
}

/// A derived plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The assembly's graph.
    pub graph: NamedNode,
    /// The assembly individual.
    pub assembly: NamedNode,
    /// The strategy used.
    pub strategy: String,
    /// The actions in order.
    pub actions: Vec<Action>,
    /// `fa:isChanged` of every connection of the second and later snapshots (Alg. 5.10).
    pub changed: Vec<(NamedNode, bool)>,
}

/// Derives the plan of the assembly in `graph` without writing it.
pub fn derive(kb: &KnowledgeBase, graph: &NamedNode) -> Result<Plan> {
    let asm = load::load(kb, graph)?;
    let block_world = match asm.strategy.as_str() {
        "general" => false,
        "block-world" => true,
        other => {
            return Err(Error::Store(format!(
                "unknown fa:planStrategy `{other}`; use `general` or `block-world`"
            )))
        }
    };
    let mut steps = Vec::new();
    let mut changed = Vec::new();
    let mut previous: Vec<usize> = Vec::new();
    for si in 0..asm.snapshots.len() {
        let execution =
            on_deep_stack(|| order::execution_order(&asm.snapshots[si], asm.parts.len()));
        if si == 0 {
            steps.extend(execution.iter().map(|&c| changes::Step {
                snapshot: 0,
                conn: c,
                undo: false,
                origin: 0,
            }));
        } else {
            let (s, z) = (&asm.snapshots[si], &asm.snapshots[si - 1]);
            for c in 0..s.conns.len() {
                changed.push((s.conns[c].iri.clone(), changes::changed(s, c, z)));
            }
            steps.extend(if block_world {
                changes::block_world(&asm.snapshots, si, si - 1, &previous, &execution)
            } else {
                changes::affected(&asm.snapshots, si, si - 1, &execution)
            });
        }
        previous = execution;
    }
    let actions = steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            let s = &asm.snapshots[step.snapshot];
            let c = &s.conns[step.conn];
            let origin = &asm.snapshots[step.origin];
            Action {
                index: i + 1,
                parent: asm.labels[c.parent].clone(),
                child: asm.labels[c.child].clone(),
                undo: step.undo,
                presat: c.presat,
                screw: c.screw,
                snapshot: origin.label.clone(),
                connection: c.iri.clone(),
                parent_iri: asm.parts[c.parent].clone(),
                child_iri: asm.parts[c.child].clone(),
                snapshot_iri: origin.iri.clone(),
            }
        })
        .collect();
    Ok(Plan {
        graph: graph.clone(),
        assembly: asm.iri,
        strategy: asm.strategy,
        actions,
        changed,
    })
}

/// Runs `f` on a thread with a large stack: the graph walk of Alg. 5.3 recurses once per level
/// of the assembly, and a column of 100 000 parts would overflow a default thread stack. The
/// memory is only reserved; pages are used as deep as the walk goes.
fn on_deep_stack<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    const STACK: usize = 1 << 30;
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("plan-walk".into())
            .stack_size(STACK)
            .spawn_scoped(scope, f)
            .expect("a thread for the plan walk")
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// Derives the plan of the assembly in `graph` and writes it into the store.
pub fn plan_assembly(kb: &KnowledgeBase, graph: &NamedNode) -> Result<Plan> {
    let plan = derive(kb, graph)?;
    write_plan(kb, &plan)?;
    Ok(plan)
}

/// The column names of the thesis's plan tables.
pub const COLUMNS: [&str; 7] = [
    "#", "Parent", "Child", "undo", "presat", "screw", "snapshot",
];

/// One action as table cells (`yes`/`no` flags, as the thesis prints them).
pub fn cells(a: &Action) -> [String; 7] {
    row(
        a.index,
        &a.parent,
        &a.child,
        [a.undo, a.presat, a.screw],
        &a.snapshot,
    )
}

/// Table cells of an action given by its columns (`flags`: undo, presat, screw), for actions
/// read back from the store (`GET /assemblies/{id}/plan`) as well as derived ones.
pub fn row(
    index: usize,
    parent: &str,
    child: &str,
    flags: [bool; 3],
    snapshot: &str,
) -> [String; 7] {
    let yn = |b: bool| if b { "yes" } else { "no" }.to_string();
    [
        index.to_string(),
        parent.to_string(),
        child.to_string(),
        yn(flags[0]),
        yn(flags[1]),
        yn(flags[2]),
        snapshot.to_string(),
    ]
}
