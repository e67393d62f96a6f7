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
mod score;

use std::collections::{BTreeSet, VecDeque};

use nalgebra::{Unit, Vector3};
use serde::Serialize;

use crate::analyze::{contacts_exact, world_aabb};
use crate::check::Shapes;
use crate::error::{Error, Problem, Result};
use crate::model::{Assembly, RelationKind, Shape};
pub use apply::with_relations;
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

/// The grounded part, by the thesis's two criteria (Sec. 5.1.1.1): "the lowest minimal Z" and
/// "most covered by adding all other components". Along a gravity direction (a world axis,
/// `up` if given, else each of the six in turn), the candidates are the lowest parts (bottoms
/// within [`GROUND_BAND`] of the lowest); each scores the number of other parts whose box
/// centre lies over its footprint, then its box volume ("largest"), then its contacts. With
/// no `up`, the direction whose best candidate covers most wins, −Z first on ties. Parts in
/// `skip` never ground.
pub fn choose_ground(
    asm: &Assembly,
    adj: &[BTreeSet<usize>],
    skip: &BTreeSet<usize>,
    up: Option<Up>,
) -> usize {
    let boxes: Vec<_> = (0..asm.parts.len())
        .map(|i| world_aabb(&asm.parts[i]).filter(|_| !skip.contains(&i)))
        .collect();
    let directions: Vec<Up> = match up {
        Some(u) => vec![u],
        None => Up::ALL.to_vec(),
    };
    let mut best: Option<((usize, f64, usize), usize)> = None;
    for Up(axis, sign) in directions {
        let bottom = |b: &crate::model::Aabb| {
            if sign > 0.0 {
                b.min[axis]
            } else {
                -b.max[axis]
            }
        };
        let lowest = boxes
            .iter()
            .flatten()
            .map(bottom)
            .fold(f64::INFINITY, f64::min);
        let mut here: Option<((usize, f64, usize), usize)> = None;
        for (g, gb) in boxes.iter().enumerate() {
            let Some(gb) = gb.filter(|b| bottom(b) <= lowest + GROUND_BAND) else {
                continue;
            };
            let covered = boxes
                .iter()
                .enumerate()
                .filter(|&(i, b)| {
                    i != g
                        && b.is_some_and(|b| {
                            let c = nalgebra::center(&b.min, &b.max);
                            (0..3)
                                .filter(|&k| k != axis)
                                .all(|k| gb.min[k] <= c[k] && c[k] <= gb.max[k])
                        })
                })
                .count();
            let key = (covered, (gb.max - gb.min).product(), adj[g].len());
            let better = here.is_none_or(|(k, _)| {
                key.0
                    .cmp(&k.0)
                    .then(key.1.total_cmp(&k.1))
                    .then(key.2.cmp(&k.2))
                    .is_gt()
            });
            if better {
                here = Some((key, g));
            }
        }
        if let Some((key, g)) = here {
            if best.is_none_or(|(k, _)| key.0 > k.0) {
                best = Some((key, g));
            }
        }
    }
    best.map_or(0, |(_, g)| g)
}

/// Which way is up: a world axis (0 = X, 1 = Y, 2 = Z) and a sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Up(pub usize, pub f64);

impl Up {
    /// The six world axis directions, +Z first.
    pub const ALL: [Up; 6] = [
        Up(2, 1.0),
        Up(2, -1.0),
        Up(0, 1.0),
        Up(0, -1.0),
        Up(1, 1.0),
        Up(1, -1.0),
    ];

    /// Parses `x`, `-y`, `+z`, ….
    pub fn parse(s: &str) -> Option<Up> {
        let (sign, axis) = match s.as_bytes() {
            [b'-', a] => (-1.0, *a),
            [b'+', a] | [a] => (1.0, *a),
            _ => return None,
        };
        let k = match axis.to_ascii_lowercase() {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        Some(Up(k, sign))
    }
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

/// How a part leaves the remaining assembly.
struct Removal {
    /// Removal direction (world).
    away: Unit<Vector3<f64>>,
    /// Whether it leaves without collision.
    free: bool,
    /// When not free: the parts hit, over all directions tried.
    blockers: BTreeSet<usize>,
    /// When not free: the longest distance travelled before a hit.
    travel: f64,
    /// The remaining neighbour it is seated on along the removal, and the seat distance.
    seat: Option<(usize, f64)>,
}

struct Context<'a> {
    asm: &'a Assembly,
    shapes: &'a Shapes<'a>,
    adj: &'a [BTreeSet<usize>],
    engaged: &'a [BTreeSet<usize>],
}

impl Context<'_> {
    /// Tries every candidate direction of `c` against the other remaining parts.
    fn removal(&self, c: usize, remaining: &BTreeSet<usize>) -> Removal {
        let engaged: Vec<usize> = self.engaged[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let obstacles: Vec<usize> = remaining
            .iter()
            .copied()
            .filter(|&o| o != c && !engaged.contains(&o))
            .collect();
        let neighbours: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p) && !engaged.contains(p))
            .collect();
        // The removal must clear what the part touches; beyond that a robot can turn away.
        let near: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let mut best: Option<Removal> = None;
        let mut blockers = BTreeSet::new();
        let mut travel: f64 = 0.0;
        let mut first_dir = None;
        for away in self.directions(c, &engaged) {
            first_dir.get_or_insert(away);
            if let Some(hit) = self.shapes.escape(c, &away, &obstacles, &near) {
                blockers.insert(hit.obstacle);
                travel = travel.max(hit.travelled);
                continue;
            }
            let seat = self
                .shapes
                .escape(c, &-away, &obstacles, &near)
                .filter(|h| neighbours.contains(&h.obstacle) || h.travelled <= SEAT_GAP)
                .map(|h| (h.obstacle, h.travelled));
            let better = match (&best, seat) {
                (None, _) => true,
                (Some(b), Some(s)) => b.seat.is_none_or(|bs| s.1 < bs.1 - 1e-5),
                (Some(_), None) => false,
            };
            if better {
                best = Some(Removal {
                    away,
                    free: true,
                    blockers: BTreeSet::new(),
                    travel: f64::INFINITY,
                    seat,
                });
            }
            // An engaged part keeps the first free axis: its own comes first.
            if !engaged.is_empty() {
                break;
            }
        }
        best.unwrap_or(Removal {
            away: first_dir.unwrap_or(Vector3::z_axis()),
            free: false,
            blockers,
            travel,
            seat: None,
        })
    }

    /// Candidate removal directions of `c`, most plausible first: for an engaged part ± its
    /// own odd axis, then ± its partners'; otherwise ± its frame axes, then ± the world axes.
    fn directions(&self, c: usize, engaged: &[usize]) -> Vec<Unit<Vector3<f64>>> {
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        if engaged.is_empty() {
            let r = self.asm.parts[c].pose.rotation;
            axes.extend([r * Vector3::z(), r * Vector3::x(), r * Vector3::y()]);
            axes.extend([Vector3::z(), Vector3::x(), Vector3::y()]);
        } else {
            axes.extend(
                std::iter::once(c)
                    .chain(engaged.iter().copied())
                    .filter_map(|p| self.odd_axis(p)),
            );
        }
        let mut out: Vec<Unit<Vector3<f64>>> = Vec::new();
        for a in axes {
            for v in [a, -a] {
                let v = Unit::new_normalize(v);
                if !out.iter().any(|u| u.dot(&v) > 0.9998) {
                    out.push(v);
                }
            }
        }
        out
    }

    /// The axis of a part's bounding box whose extent differs most from the other two (a
    /// screw's length, a washer's thickness), in the world frame.
    fn odd_axis(&self, p: usize) -> Option<Vector3<f64>> {
        let part = &self.asm.parts[p];
        let b = part.bounding_box?;
        let e = b.max - b.min;
        let mut k = [0usize, 1, 2];
        k.sort_by(|&i, &j| e[i].total_cmp(&e[j]));
        let (lo, mid, hi) = (e[k[0]], e[k[1]], e[k[2]]);
        let axis = if hi - mid > mid - lo { k[2] } else { k[0] };
        Some(part.pose.rotation * Vector3::ith(axis, 1.0))
    }

    /// The connection of removed part `c` to its parent among `remaining`, if it has one.
    fn connection(
        &self,
        c: usize,
        r: &Removal,
        remaining: &BTreeSet<usize>,
        bolt: bool,
    ) -> Option<InferredConnection> {
        let into = -r.away;
        let own = world_aabb(&self.asm.parts[c])?;
        // How far along the axis the part's box overlaps a neighbour's (where its tip is).
        let reach = |p: usize| {
            world_aabb(&self.asm.parts[p])
                .map(|b| {
                    (0..3)
                        .map(|k| {
                            into[k]
                                * if into[k] > 0.0 {
                                    b.max[k].min(own.max[k])
                                } else {
                                    b.min[k].max(own.min[k])
                                }
                        })
                        .sum::<f64>()
                })
                .unwrap_or(f64::NEG_INFINITY)
        };
        let deepest = |ps: &[usize]| {
            ps.iter()
                .copied()
                .max_by(|&a, &b| reach(a).total_cmp(&reach(b)))
        };
        let engaged: Vec<usize> = self.engaged[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let neighbours: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let name = |p: usize| self.asm.parts[p].name.as_str();
        let screw = self.screw_like(c, &into);
        let tapped = screw && !bolt;
        let mesh = matches!(self.asm.parts[c].shape, Some(Shape::Mesh { .. }));
        let depth = |p: usize| self.shapes.depth(c, &into, p);
        let engaged_parent = if mesh {
            engaged
                .iter()
                .copied()
                .max_by(|&a, &b| depth(a).total_cmp(&depth(b)))
        } else {
            deepest(&engaged)
        };
        let (parent, basis, mut confidence, reason) = if let Some(p) = engaged_parent {
            let reason = if engaged.len() == 1 {
                format!("overlaps {} at its final pose (thread or fit)", name(p))
            } else {
                format!(
                    "overlaps {} parts; {} holds it deepest",
                    engaged.len(),
                    name(p)
                )
            };
            (
                p,
                Basis::Engaged,
                if engaged.len() == 1 { 0.9 } else { 0.7 },
                reason,
            )
        } else if let Some(p) = tapped
            .then(|| {
                let near: Vec<usize> = remaining
                    .iter()
                    .copied()
                    .filter(|&p| {
                        neighbours.contains(&p)
                            || !contacts_exact(self.asm, &[c, p], TIP_GAP).is_empty()
                    })
                    .collect();
                deepest(&near).filter(|_| near.len() > 1)
            })
            .flatten()
        {
            let reason = format!("screw-like: its tip is in {}", name(p));
            (p, Basis::Tip, 0.7, reason)
        } else if let Some((p, t)) = r.seat {
            let reason = format!(
                "seated on {} ({:.2} mm back along the axis)",
                name(p),
                t * 1e3
            );
            (p, Basis::Seated, 0.8, reason)
        } else {
            let mid = nalgebra::center(&own.min, &own.max);
            let d = |p: usize| {
                world_aabb(&self.asm.parts[p])
                    .map(|b| (nalgebra::center(&b.min, &b.max) - mid).norm())
                    .unwrap_or(f64::INFINITY)
            };
            let p = neighbours
                .iter()
                .copied()
                .min_by(|&a, &b| d(a).total_cmp(&d(b)))?;
            (p, Basis::Touching, 0.4, format!("touches {}", name(p)))
        };
        let mut reason = reason;
        if !r.free {
            confidence *= 0.5;
            reason.push_str("; no free direction, removed as the least blocked part");
        }
        let kind = match basis {
            Basis::Engaged | Basis::Tip if screw => RelationKind::Rigid,
            Basis::Engaged => RelationKind::Insert,
            _ => RelationKind::Mate,
        };
        Some(InferredConnection {
            parent,
            child: c,
            axis: into.into_inner().into(),
            offset: self.shapes.depth(c, &into, parent),
            kind,
            basis,
            free: r.free,
            confidence,
            reason,
        })
    }

    /// Whether `c` is long and thin along `axis` (a screw or bolt).
    fn screw_like(&self, c: usize, axis: &Unit<Vector3<f64>>) -> bool {
        let Some(b) = self.asm.parts[c].bounding_box else {
            return false;
        };
        let e = b.max - b.min;
        let local = self.asm.parts[c].pose.rotation.inverse() * axis.into_inner();
        let k = local.iamax();
        let across = (0..3).filter(|&i| i != k).map(|i| e[i]).fold(0.0, f64::max);
        e[k] >= 1.3 * across
    }
}
