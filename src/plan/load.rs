//! Reading what the planner needs from the store, with the queries in `queries/plan/`.
//!
//! One query per kind of fact for the whole assembly (snapshots, parts, connections, grounded
//! parts, contacts), not one per part: the round trips stay constant as assemblies grow.

use std::collections::{BTreeSet, HashMap, HashSet};

use oxigraph::model::NamedNode;
use oxigraph::sparql::QuerySolution;

use crate::error::{Error, Result};
use crate::store::rows::{boolean, iri, number, solutions, text};
use crate::store::KnowledgeBase;

const SNAPSHOTS: &str = include_str!("../../queries/plan/snapshots.rq");
const PARTS: &str = include_str!("../../queries/plan/parts.rq");
const CONNECTIONS: &str = include_str!("../../queries/plan/connections.rq");
const GROUNDED: &str = include_str!("../../queries/plan/grounded.rq");
const CONTACTS: &str = include_str!("../../queries/plan/contacts.rq");

/// The planner's queries by name, in the order `load` runs them (for benchmarks, and for
/// running them over HTTP the way the planner runs them in-process).
pub const QUERIES: [(&str, &str); 5] = [
    ("snapshots", SNAPSHOTS),
    ("parts", PARTS),
    ("connections", CONNECTIONS),
    ("grounded", GROUNDED),
    ("contacts", CONTACTS),
];

/// Index of a part in [`Assembly::parts`].
pub type PartId = usize;

/// One connection of one snapshot, as the planner sees it.
#[derive(Debug, Clone)]
pub struct Conn {
    /// The connection individual.
    pub iri: NamedNode,
    /// Parent part.
    pub parent: PartId,
    /// Child part.
    pub child: PartId,
    /// The relations (IRIs), as a set: two connections are equal when these are.
    pub relations: BTreeSet<String>,
    /// CAD order of its first relation: the order of the snapshot's connections.
    pub order: i64,
    /// Largest offset of its relations (Alg. 5.5).
    pub max_offset: f64,
    /// Some relation is pre-satisfied.
    pub presat: bool,
    /// Some relation is a screw.
    pub screw: bool,
    /// Multi-contact groups of its relations.
    pub groups: BTreeSet<i64>,
}

/// One snapshot's graph.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The snapshot individual.
    pub iri: NamedNode,
    /// Its name.
    pub label: String,
    /// Connections in CAD order.
    pub conns: Vec<Conn>,
    /// `(parent, child)` → index in `conns`.
    pub by_key: HashMap<(PartId, PartId), usize>,
    /// Grounded parts in CAD order.
    pub grounded: Vec<PartId>,
    /// Unordered contact pairs (smaller id first).
    pub contacts: HashSet<(PartId, PartId)>,
    /// Per connection, the other connections sharing a multi-contact group.
    pub related: Vec<BTreeSet<usize>>,
}

impl Snapshot {
    /// Whether two parts touch in this snapshot.
    pub fn touch(&self, a: PartId, b: PartId) -> bool {
        self.contacts.contains(&(a.min(b), a.max(b)))
    }
}

/// Everything the planner reads of one assembly.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// The assembly individual.
    pub iri: NamedNode,
    /// `general` or `block-world`.
    pub strategy: String,
    /// Part IRIs, in CAD order.
    pub parts: Vec<NamedNode>,
    /// Part names, same order.
    pub labels: Vec<String>,
    /// Snapshots in creation order.
    pub snapshots: Vec<Snapshot>,
}

/// Loads the planner's view of the assembly in `graph`.
pub fn load(kb: &KnowledgeBase, graph: &NamedNode) -> Result<Assembly> {
    let snapshot_rows = solutions(kb.query_graph(SNAPSHOTS, graph)?)?;
    let first = snapshot_rows.first().ok_or_else(|| {
        Error::Store(format!(
            "<{}> has no assembly with snapshots",
            graph.as_str()
        ))
    })?;
    let asm_iri = iri(first, "assembly")?;
    let strategy = text(first, "strategy")?.to_string();
    let mut snapshots = Vec::new();
    let mut snapshot_index = HashMap::new();
    for row in &snapshot_rows {
        let s = iri(row, "snapshot")?;
        snapshot_index.insert(s.clone(), snapshots.len());
        snapshots.push(Snapshot {
            iri: s,
            label: text(row, "label")?.to_string(),
            conns: Vec::new(),
            by_key: HashMap::new(),
            grounded: Vec::new(),
            contacts: HashSet::new(),
            related: Vec::new(),
        });
    }
    let mut parts = Vec::new();
    let mut labels = Vec::new();
    let mut part_index = HashMap::new();
    for row in solutions(kb.query_graph(PARTS, graph)?)? {
        let p = iri(&row, "part")?;
        part_index.insert(p.clone(), parts.len());
        parts.push(p);
        labels.push(text(&row, "label")?.to_string());
    }
    let part = |row: &QuerySolution, var: &str| -> Result<PartId> {
        let p = iri(row, var)?;
        part_index
            .get(&p)
            .copied()
            .ok_or_else(|| Error::Store(format!("<{}> is not a part of the assembly", p.as_str())))
    };
    let snap = |row: &QuerySolution| -> Result<usize> {
        let s = iri(row, "snapshot")?;
        snapshot_index.get(&s).copied().ok_or_else(|| {
            Error::Store(format!(
                "<{}> is not a snapshot of the assembly",
                s.as_str()
            ))
        })
    };
    // Connections: one row per relation; merge rows of the same connection.
    let mut conn_index: HashMap<(usize, NamedNode), usize> = HashMap::new();
    for row in solutions(kb.query_graph(CONNECTIONS, graph)?)? {
        let s = snap(&row)?;
        let c = iri(&row, "connection")?;
        let order: i64 = number(&row, "order")?;
        let offset: f64 = number(&row, "offset")?;
        let snapshot = &mut snapshots[s];
        let k = *conn_index.entry((s, c.clone())).or_insert_with(|| {
            snapshot.conns.push(Conn {
                iri: c.clone(),
                parent: 0,
                child: 0,
                relations: BTreeSet::new(),
                order,
                max_offset: f64::NEG_INFINITY,
                presat: false,
                screw: false,
                groups: BTreeSet::new(),
            });
            snapshot.conns.len() - 1
        });
        let conn = &mut snapshot.conns[k];
        conn.parent = part(&row, "parent")?;
        conn.child = part(&row, "child")?;
        conn.relations
            .insert(iri(&row, "relation")?.as_str().to_string());
        conn.order = conn.order.min(order);
        conn.max_offset = conn.max_offset.max(offset);
        conn.presat |= boolean(&row, "presat")?;
        conn.screw |= boolean(&row, "screw")?;
        if row.get("group").is_some() {
            conn.groups.insert(number(&row, "group")?);
        }
    }
    for row in solutions(kb.query_graph(GROUNDED, graph)?)? {
        let s = snap(&row)?;
        let p = part(&row, "part")?;
        snapshots[s].grounded.push(p);
    }
    for row in solutions(kb.query_graph(CONTACTS, graph)?)? {
        let s = snap(&row)?;
        let (a, b) = (part(&row, "a")?, part(&row, "b")?);
        snapshots[s].contacts.insert((a.min(b), a.max(b)));
    }
    for s in &mut snapshots {
        s.conns.sort_by_key(|c| c.order);
        s.by_key = s
            .conns
            .iter()
            .enumerate()
            .map(|(i, c)| ((c.parent, c.child), i))
            .collect();
        let mut members: HashMap<i64, Vec<usize>> = HashMap::new();
        for (i, c) in s.conns.iter().enumerate() {
            for g in &c.groups {
                members.entry(*g).or_default().push(i);
            }
        }
        s.related = (0..s.conns.len())
            .map(|i| {
                s.conns[i]
                    .groups
                    .iter()
                    .flat_map(|g| members[g].iter().copied())
                    .filter(|&j| j != i)
                    .collect()
            })
            .collect();
    }
    Ok(Assembly {
        iri: asm_iri,
        strategy,
        parts,
        labels,
        snapshots,
    })
}
