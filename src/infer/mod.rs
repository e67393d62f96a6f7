//! Connection inference (the thesis's future work, Ch. 8): from parts in their final poses and
//! nothing else, infer which part is connected to which (parent → child), along which
//! insertion axis and with which offset, so that an assembly without relations can be planned.
//!
//! The method is assembly by disassembly (documented with its measured precision and recall in
//! `docs/inference.md`):
//!
//! 1. **Contacts**: the exact contact graph ([`crate::analyze::contacts_exact`], parts handed to
//!    parry in millimetres). Pairs that overlap by more than the clearance at their final poses
//!    are *engaged*: a thread modelled at nominal size, or a primitive envelope through another
//!    (a screw's cylinder through a plate).
//! 2. **Grounded part** ([`choose_ground`]): the most covered part (most other parts stand
//!    over its footprint), then the lowest, with gravity along −Z or, when another world axis
//!    covers more (o2ac frames put the base plate's normal along Y), along that axis, as the
//!    thesis recommends (Sec. 5.1.1.1).
//! 3. **Disassembly**: repeatedly remove a part that can translate to infinity along some
//!    direction without meeting the parts still there ([`crate::check::Shapes::escape`], shrunk
//!    mover, primitives included). Parts far from the ground in the remaining contact graph are
//!    tried first. Candidate directions are ± the world axes and ± the part's frame axes; a part
//!    engaged with another may only leave along the "odd" axis of itself or its partner (a
//!    screw's length, a nut's thickness), since its thread holds it otherwise. Among the free
//!    directions the one along which the part is *seated* wins: pushed back the other way it
//!    meets a remaining neighbour soonest.
//! 4. **Parent**: among the neighbours still present when the part is removed (so a part is
//!    always removed before its parent), the engaged one it reaches deepest into along the
//!    insertion axis (what a screw threads into, not the plate its head clamps), else the one
//!    it is seated on, else the nearest touching one.
//!
//! The insertion axis is the opposite of the removal direction; the offset is the distance the
//! child travels after first touching the parent ([`crate::check::Shapes::depth`]).

mod apply;
mod ground;
mod removal;
mod score;

use std::collections::{BTreeSet, VecDeque};

use serde::Serialize;

use crate::analyze::contacts_exact;
use crate::check::Shapes;
use crate::error::{Error, Problem, Result};
use crate::model::{Assembly, RelationKind, Shape};
pub use apply::with_relations;
pub use ground::{choose_ground, Up};
use removal::{Context, Removal};
pub use score::{score, Score, AXIS_TOLERANCE_DEG};

/// Parts whose bottoms are within this of each other count as equally low (metres).
pub const GROUND_BAND: f64 = 0.002;

/// A part pushed back along its insertion axis that meets a part it does not touch within
/// this distance still counts as seated on it (metres): a washer the model leaves out.
pub const SEAT_GAP: f64 = 0.003;

/// How far from a screw-like part a part may be and still hold its tip (metres): threads
/// modelled as clearance holes.
pub const TIP_GAP: f64 = 0.001;

/// Gaps (metres) tried in turn to join parts the contact tolerance leaves apart.
pub const BRIDGE_GAPS: [f64; 4] = [0.0005, 0.001, 0.002, 0.003];

/// Settings of an inference run.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Contact gap, metres.
    pub tolerance: f64,
    /// Clearance: movers are shrunk by it, and overlaps shallower than it are not engagement.
    pub clearance: f64,
    /// The world's up direction, if known ([`choose_ground`] tries all six otherwise).
    pub up: Option<Up>,
}

impl Options {
    /// The assembly's contact tolerance for both.
    pub fn for_assembly(asm: &Assembly) -> Self {
        Options {
            tolerance: asm.contact_tolerance,
            clearance: asm.contact_tolerance,
            up: None,
        }
    }
}

/// Why a parent was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Basis {
    /// The child overlaps the parent at its final pose (a thread, an envelope through it) and
    /// reaches deepest into it along the axis.
    Engaged,
    /// A screw-like child (long along its axis, nothing threaded onto it) near several parts:
    /// the one around its tip, which it threads into, not the one its head clamps.
    Tip,
    /// Pushed back along the insertion axis the child meets the parent first.
    Seated,
    /// Only a touching neighbour was left.
    Touching,
}

/// One inferred connection.
#[derive(Debug, Clone, Serialize)]
pub struct InferredConnection {
    /// Parent part index.
    pub parent: usize,
    /// Child part index.
    pub child: usize,
    /// Insertion direction in the assembly frame (unit): the child moves along it into its
    /// final pose; it leaves along the opposite direction without collision.
    pub axis: [f64; 3],
    /// Distance travelled after first touching the parent, metres.
    pub offset: f64,
    /// The relation kind it becomes ([`with_relations`]).
    #[serde(serialize_with = "kind_name")]
    pub kind: RelationKind,
    /// How the parent was chosen.
    pub basis: Basis,
    /// Whether the child had a free direction when removed (false: forced out, the least
    /// blocked part at a dead end).
    pub free: bool,
    /// 0..1, from the basis, the number of candidates and freedom.
    pub confidence: f64,
    /// Human-readable reason.
    pub reason: String,
}

impl InferredConnection {
    /// Whether it becomes a screw relation.
    pub fn screw_kind(&self) -> bool {
        self.kind == RelationKind::Rigid
    }
}

fn kind_name<S: serde::Serializer>(k: &RelationKind, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(k.name())
}

/// The result of [`infer`].
#[derive(Debug, Clone, Serialize)]
pub struct Inference {
    /// The inferred grounded part.
    pub grounded: usize,
    /// Connections, in disassembly order (the reverse is an assembly order).
    pub connections: Vec<InferredConnection>,
    /// Parts left without a parent (no contact with anything still present when removed).
    pub unconnected: Vec<usize>,
    /// Mesh parts overlapping three or more parts, two of them larger, at their final poses (deformable or
    /// misplaced, e.g. a belt laid as a ring): left out of the inference.
    pub set_aside: Vec<usize>,
    /// Unordered contact pairs the inference started from.
    pub contacts: Vec<(usize, usize)>,
}

/// Infers the connections of `asm` from its parts' shapes and final poses; relations in `asm`
/// are ignored. Fails only on an assembly without parts.
pub fn infer(asm: &Assembly, options: &Options) -> Result<Inference> {
    if asm.parts.is_empty() {
        return Err(Error::document(
            &asm.name,
            Problem::new(
                "parts",
                "no parts to infer connections between",
                "add parts",
            ),
        ));
    }
    let mut bare = asm.clone();
    bare.relations.clear();
    let n = bare.parts.len();
    let all: Vec<usize> = (0..n).collect();
    let mut contacts = contacts_exact(&bare, &all, options.tolerance);
    // Bridge gaps: a part or group touching nothing else joins its nearest part within
    // BRIDGE_GAPS (a panel the data leaves floating 2 mm above its base).
    let mut group: Vec<usize> = (0..n).collect();
    fn root(g: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while g[r] != r {
            r = g[r];
        }
        g[i] = r;
        r
    }
    for &(i, j) in &contacts {
        let (a, b) = (root(&mut group, i), root(&mut group, j));
        group[a] = b;
    }
    for gap in BRIDGE_GAPS {
        if gap <= options.tolerance {
            continue;
        }
        for (i, j) in contacts_exact(&bare, &all, gap) {
            let (a, b) = (root(&mut group, i), root(&mut group, j));
            if a != b {
                group[a] = b;
                contacts.push((i, j));
            }
        }
    }
    contacts.sort_unstable();
    let mut adj = vec![BTreeSet::new(); n];
    for &(i, j) in &contacts {
        adj[i].insert(j);
        adj[j].insert(i);
    }
    let shapes = Shapes::new(&bare, options.clearance);
    let engaged: Vec<BTreeSet<usize>> = (0..n)
        .map(|i| {
            adj[i]
                .iter()
                .copied()
                .filter(|&j| shapes.interferes(i, j) || shapes.interferes(j, i))
                .collect()
        })
        .collect();
    // A rigid part fits into at most one larger part (a thread, a press fit): a mesh part
    // overlapping three or more parts, two or more of them larger, at its final pose is no rigid part at its place (a
    // belt ring laid nominally over the pulleys), and it is set aside.
    let set_aside: BTreeSet<usize> = (0..n)
        .filter(|&i| {
            matches!(bare.parts[i].shape, Some(Shape::Mesh { .. }))
                && engaged[i].len() >= 3
                && engaged[i]
                    .iter()
                    .filter(|&&j| volume(&bare, j) > volume(&bare, i))
                    .count()
                    >= 2
        })
        .collect();
    for a in adj.iter_mut() {
        a.retain(|j| !set_aside.contains(j));
    }
    let engaged: Vec<BTreeSet<usize>> = engaged
        .into_iter()
        .map(|e| e.into_iter().filter(|j| !set_aside.contains(j)).collect())
        .collect();
    let grounded = choose_ground(&bare, &adj, &set_aside, options.up);
    let ctx = Context {
        asm: &bare,
        shapes: &shapes,
        adj: &adj,
        engaged: &engaged,
    };
    let mut remaining: BTreeSet<usize> = all
        .iter()
        .copied()
        .filter(|i| !set_aside.contains(i))
        .collect();
    let mut blocked_by: Vec<Option<BTreeSet<usize>>> = vec![None; n];
    let mut connections = Vec::new();
    let mut unconnected = Vec::new();
    while remaining.len() > 1 {
        let dist = distances(grounded, &adj, &remaining);
        let mut order: Vec<usize> = remaining
            .iter()
            .copied()
            .filter(|&p| p != grounded)
            .collect();
        order.sort_by(|&a, &b| {
            dist[b]
                .cmp(&dist[a])
                .then(volume(&bare, a).total_cmp(&volume(&bare, b)))
                .then(a.cmp(&b))
        });
        let mut chosen: Option<(usize, Removal)> = None;
        let mut fallback: Option<(usize, Removal)> = None;
        for &c in &order {
            if let Some(b) = &blocked_by[c] {
                if b.iter().all(|x| remaining.contains(x)) {
                    continue;
                }
            }
            let r = ctx.removal(c, &remaining);
            if r.free {
                chosen = Some((c, r));
                break;
            }
            blocked_by[c] = Some(r.blockers.clone());
            if fallback.as_ref().is_none_or(|(_, f)| r.travel > f.travel) {
                fallback = Some((c, r));
            }
        }
        let (c, r) = match chosen.or(fallback) {
            Some(x) => x,
            // Every candidate is cached as blocked by parts still present: force the first.
            None => {
                let c = order[0];
                (c, ctx.removal(c, &remaining))
            }
        };
        remaining.remove(&c);
        // A bolt something threads onto (a nut) is held by it, not by a tapped part.
        let bolt = connections
            .iter()
            .any(|k: &InferredConnection| k.parent == c && k.basis == Basis::Engaged);
        match ctx.connection(c, &r, &remaining, bolt) {
            Some(conn) => connections.push(conn),
            None => unconnected.push(c),
        }
    }
    Ok(Inference {
        grounded,
        connections,
        unconnected,
        set_aside: set_aside.into_iter().collect(),
        contacts,
    })
}

/// Breadth-first hop counts from `root` over contacts among `remaining` (unreachable: max).
fn distances(root: usize, adj: &[BTreeSet<usize>], remaining: &BTreeSet<usize>) -> Vec<usize> {
    let mut dist = vec![usize::MAX; adj.len()];
    dist[root] = 0;
    let mut queue = VecDeque::from([root]);
    while let Some(p) = queue.pop_front() {
        for &q in &adj[p] {
            if remaining.contains(&q) && dist[q] == usize::MAX {
                dist[q] = dist[p] + 1;
                queue.push_back(q);
            }
        }
    }
    dist
}

/// The volume of a part's bounding box (a size order for the removal tries).
fn volume(asm: &Assembly, p: usize) -> f64 {
    asm.parts[p]
        .bounding_box
        .map(|b| (b.max - b.min).product())
        .unwrap_or(0.0)
}
