//! The modelling-rule linter: the rules of thesis Sec. 5.1.1 and 5.1.2 that a CAD model must
//! follow for the planner to derive a correct plan.
//!
//! Each rule has a stable code (explained for CAD users in `docs/modelling-guide.md`). Errors
//! make a plan impossible or wrong, and the importer refuses them; warnings point at likely
//! mistakes and do not block. The rules that concern single fields (L001, L003, L009) are checked
//! while the document is resolved; the rest run on the resolved model and its analysis here.

use std::collections::{BTreeMap, HashMap, HashSet};

use crate::analyze::Analysis;
use crate::model::{Assembly, RelationKind};

/// L001: exactly one grounded part per snapshot (Sec. 5.1.1.1).
pub const GROUNDED: &str = "L001";
/// L002: grounded parts are parents, never children (Sec. 5.1.1.4).
pub const GROUNDED_IS_PARENT: &str = "L002";
/// L003: only the relation types the thesis allows (Sec. 5.1.1.4).
pub const RELATION_TYPE: &str = "L003";
/// L004: one connection per part pair and snapshot (Sec. 5.1.3.2).
pub const ONE_CONNECTION: &str = "L004";
/// L005: every part of a snapshot is reachable from its grounded part.
pub const REACHABLE: &str = "L005";
/// L006: the parent → child graph has no cycle.
pub const NO_CYCLE: &str = "L006";
/// L007: children stacked on one parent surface have strictly increasing offsets, in the order
/// they sit along the axis (the Fig. 5.9 mistake).
pub const STACK_ORDER: &str = "L007";
/// L008: the screw closing a stack has the largest offset (Sec. 5.1.1.5).
pub const CLOSING_SCREW: &str = "L008";
/// L009: relation name suffixes are `_PRESAT`, `_NS`, `_G<n>` (Sec. 5.1.1, 5.1.2).
pub const SUFFIX: &str = "L009";
/// L010: a changed relation is replaced by a new one that describes the new state, and the old
/// one keeps the state it described (Sec. 5.1.2.1).
pub const REPLACED: &str = "L010";
/// L011: a change to a part happens before a part that blocks access to it is added (Sec. 5.1.2.2).
pub const BLOCKED_CHANGE: &str = "L011";
/// L012: every part and relation is used by some snapshot.
pub const UNUSED: &str = "L012";
/// L013: a mesh is a closed surface; a few defective edges are tolerated but reported.
pub const MESH_DEFECTS: &str = "L013";

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// A likely modelling mistake; import goes on.
    Warning,
    /// The model cannot be planned correctly; import is refused.
    Error,
}

/// One broken rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// Rule code.
    pub code: &'static str,
    /// Error or warning.
    pub severity: Severity,
    /// Snapshot name, if the rule is per snapshot.
    pub snapshot: Option<String>,
    /// Parts and relations involved, by name.
    pub involved: Vec<String>,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub fix: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sev = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{sev}[{}]", self.code)?;
        if let Some(s) = &self.snapshot {
            write!(f, " snapshot `{s}`")?;
        }
        write!(
            f,
            ": {} (involves {}); fix: {}",
            self.message,
            self.involved.join(", "),
            self.fix
        )
    }
}

/// Distance below which two surface points or normals are the same (metres / unit vector).
const SAME_SURFACE: f64 = 1e-6;

/// Runs every model-level rule.
pub fn lint(asm: &Assembly, analysis: &Analysis) -> Vec<Finding> {
    let mut out = Vec::new();
    let name = |p: usize| asm.parts[p].name.clone();
    let rel = |r: usize| asm.relations[r].name.clone();
    // L003 (warning part): joints the planner and skills do not support.
    for r in &asm.relations {
        if r.kind.is_joint() && !matches!(r.kind, RelationKind::Rigid | RelationKind::Rotational) {
            out.push(Finding {
                code: RELATION_TYPE,
                severity: Severity::Warning,
                snapshot: None,
                involved: vec![r.name.clone()],
                message: format!(
                    "a {} joint: the only joints the assembly rules allow are rigid and rotational",
                    r.kind.name()
                ),
                fix: "use a rigid or rotational joint, or constraints (mate, insert, flush …)"
                    .into(),
            });
        }
    }
    // L013: meshes with tolerated defects (more than 1 % are refused on import).
    for p in &asm.parts {
        if let Some(crate::model::Shape::Mesh { path, mesh, .. }) = &p.shape {
            if mesh.defective_edges > 0 {
                out.push(Finding {
                    code: MESH_DEFECTS,
                    severity: Severity::Warning,
                    snapshot: None,
                    involved: vec![p.name.clone()],
                    message: format!(
                        "mesh {path} has {} of {} edges open or shared by more than two \
                         triangles: its volume, centre of mass and inertia are approximate, and \
                         contacts and sweeps may miss a gap",
                        mesh.defective_edges,
                        mesh.triangles.len() * 3 / 2
                    ),
                    fix: "repair the mesh (close holes, remove duplicate faces), or give `mass`, \
                          `center_of_mass` and `inertia`"
                        .into(),
                });
            }
        }
    }
    // L012: unused parts and relations.
    let used_parts: HashSet<usize> = asm
        .snapshots
        .iter()
        .flat_map(|s| s.parts.iter().copied())
        .collect();
    let used_relations: HashSet<usize> = asm
        .snapshots
        .iter()
        .flat_map(|s| s.relations.iter().copied())
        .collect();
    for p in (0..asm.parts.len()).filter(|p| !used_parts.contains(p)) {
        out.push(unused(name(p), "part"));
    }
    for r in (0..asm.relations.len()).filter(|r| !used_relations.contains(r)) {
        out.push(unused(rel(r), "relation"));
    }
    for (k, (snap, sa)) in asm.snapshots.iter().zip(&analysis.snapshots).enumerate() {
        let at = |code, severity, involved: Vec<String>, message: String, fix: &str| Finding {
            code,
            severity,
            snapshot: Some(snap.name.clone()),
            involved,
            message,
            fix: fix.to_string(),
        };
        // L002: grounded parts are parents.
        for c in &sa.connections {
            if asm.parts[c.child].grounded {
                out.push(at(
                    GROUNDED_IS_PARENT,
                    Severity::Error,
                    vec![name(c.child), name(c.parent)],
                    format!("grounded part `{}` is the child of `{}`", name(c.child), name(c.parent)),
                    "recreate the relation selecting the other part first: it is the child, the grounded part the parent",
                ));
            }
        }
        // L004: one connection per unordered pair.
        let mut pairs: HashMap<(usize, usize), usize> = HashMap::new();
        for (i, c) in sa.connections.iter().enumerate() {
            let key = (c.parent.min(c.child), c.parent.max(c.child));
            if let Some(&j) = pairs.get(&key) {
                let d = &sa.connections[j];
                let mut involved = vec![name(c.parent), name(c.child)];
                involved.extend(c.relations.iter().chain(&d.relations).map(|&r| rel(r)));
                out.push(at(
                    ONE_CONNECTION,
                    Severity::Error,
                    involved,
                    format!("`{}` and `{}` are related in both directions", name(c.parent), name(c.child)),
                    "keep all relations between two parts with the same child (the part that is moved)",
                ));
            } else {
                pairs.insert(key, i);
            }
        }
        // L005: reachability from the grounded parts, over connections in either direction.
        let mut adjacent: HashMap<usize, Vec<usize>> = HashMap::new();
        for c in &sa.connections {
            adjacent.entry(c.parent).or_default().push(c.child);
            adjacent.entry(c.child).or_default().push(c.parent);
        }
        let mut seen: HashSet<usize> = sa.grounded.iter().copied().collect();
        let mut todo: Vec<usize> = sa.grounded.clone();
        while let Some(p) = todo.pop() {
            for &q in adjacent.get(&p).into_iter().flatten() {
                if seen.insert(q) {
                    todo.push(q);
                }
            }
        }
        for &p in snap.parts.iter().filter(|p| !seen.contains(p)) {
            out.push(at(
                REACHABLE,
                Severity::Error,
                vec![name(p)],
                format!(
                    "`{}` is not connected to the grounded part by any active relation",
                    name(p)
                ),
                "relate it to a part of the assembly, or leave it out of this snapshot",
            ));
        }
        // L006: directed cycles (Kahn's algorithm; what remains is on or behind a cycle).
        let mut indegree: HashMap<usize, usize> = snap.parts.iter().map(|&p| (p, 0)).collect();
        for c in &sa.connections {
            *indegree.entry(c.child).or_default() += 1;
        }
        let mut queue: Vec<usize> = indegree
            .iter()
            .filter(|(_, d)| **d == 0)
            .map(|(p, _)| *p)
            .collect();
        let mut removed = HashSet::new();
        while let Some(p) = queue.pop() {
            removed.insert(p);
            for c in sa.connections.iter().filter(|c| c.parent == p) {
                let d = indegree
                    .get_mut(&c.child)
                    .expect("every child has an in-degree");
                *d -= 1;
                if *d == 0 {
                    queue.push(c.child);
                }
            }
        }
        let mut on_cycle: Vec<usize> = indegree
            .keys()
            .copied()
            .filter(|p| !removed.contains(p))
            .collect();
        if !on_cycle.is_empty() {
            on_cycle.sort_unstable();
            out.push(at(
                NO_CYCLE,
                Severity::Error,
                on_cycle.iter().map(|&p| name(p)).collect(),
                "the parent → child relations form a cycle".into(),
                "every part has to be placed after its parents: reverse one relation of the cycle",
            ));
        }
        stacks(asm, analysis, k, &mut out);
        if k > 0 {
            changes(asm, analysis, k, &mut out);
        }
    }
    out.sort_by(|a, b| b.severity.cmp(&a.severity).then(a.code.cmp(b.code)));
    out
}

fn unused(what: String, kind: &str) -> Finding {
    Finding {
        code: UNUSED,
        severity: Severity::Warning,
        snapshot: None,
        involved: vec![what],
        message: format!("the {kind} is in no snapshot"),
        fix: format!("add the {kind} to a snapshot or remove it from the document"),
    }
}

/// L007 and L008: children sharing one parent surface.
fn stacks(asm: &Assembly, analysis: &Analysis, k: usize, out: &mut Vec<Finding>) {
    let snap = &asm.snapshots[k];
    // (parent, quantised surface) → relations on it.
    let mut by_surface: BTreeMap<(usize, [i64; 6]), Vec<usize>> = BTreeMap::new();
    for &r in &snap.relations {
        let rel = &asm.relations[r];
        let (p, n) = (rel.parent_surface.point, rel.parent_surface.normal);
        let q = |v: f64| (v / SAME_SURFACE).round() as i64;
        let key = [q(p.x), q(p.y), q(p.z), q(n.x), q(n.y), q(n.z)];
        by_surface.entry((rel.parent, key)).or_default().push(r);
    }
    for ((parent, _), rels) in by_surface {
        let mut children: Vec<usize> = rels.iter().map(|&r| asm.relations[r].child).collect();
        children.sort_unstable();
        children.dedup();
        if children.len() < 2 {
            continue;
        }
        let pname = asm.parts[parent].name.clone();
        let finding = |code, involved, message, fix: &str| Finding {
            code,
            severity: Severity::Warning,
            snapshot: Some(snap.name.clone()),
            involved,
            message,
            fix: fix.to_string(),
        };
        // Each child's extent along the stacking direction (the parent surface normal).
        let parent_pose = asm.parts[parent].pose;
        let rel0 = &asm.relations[rels[0]];
        let origin = parent_pose * rel0.parent_surface.point;
        let dir = parent_pose.rotation * rel0.parent_surface.normal.into_inner();
        let extent = |p: usize| -> Option<(f64, f64)> {
            let b = crate::analyze::world_aabb(&asm.parts[p])?;
            let corners = (0..8).map(|i| {
                nalgebra::Vector3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                )
            });
            let along: Vec<f64> = corners.map(|c| (c - origin.coords).dot(&dir)).collect();
            Some((
                along.iter().copied().fold(f64::INFINITY, f64::min),
                along.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ))
        };
        let mut entries: Vec<(f64, usize)> = rels
            .iter()
            .map(|&r| (analysis.relations[r].offset, r))
            .collect();
        entries.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (i, &(offset_a, ra)) in entries.iter().enumerate() {
            for &(offset_b, rb) in &entries[i + 1..] {
                let (a, b) = (&asm.relations[ra], &asm.relations[rb]);
                if a.child == b.child {
                    continue;
                }
                let names = vec![pname.clone(), a.name.clone(), b.name.clone()];
                let (ca, cb) = (&asm.parts[a.child].name, &asm.parts[b.child].name);
                if (offset_b - offset_a).abs() < SAME_SURFACE && offset_a > SAME_SURFACE {
                    out.push(finding(
                        STACK_ORDER,
                        names,
                        format!("`{ca}` and `{cb}` are stacked on the same surface of `{pname}` at the same offset, so their order is undefined"),
                        "pick child surfaces whose distance to the parent surface grows in stacking order (Fig. 5.9)",
                    ));
                } else if let (Some(ea), Some(eb)) = (extent(a.child), extent(b.child)) {
                    // `a` comes first but lies wholly beyond `b`: the Fig. 5.9 (top) mistake.
                    if offset_b > offset_a + SAME_SURFACE
                        && ea.0 >= eb.1 - SAME_SURFACE
                        && eb.1 > 0.0
                    {
                        out.push(finding(
                            STACK_ORDER,
                            names,
                            format!("`{ca}` has the smaller offset but lies beyond `{cb}` on `{pname}`: it would be placed first and block it"),
                            "select the child surface on the far side of each stacked part (Fig. 5.9, bottom)",
                        ));
                    }
                }
            }
        }
        let last = entries.last().map(|e| e.1);
        for &(_, r) in &entries {
            let rel = &asm.relations[r];
            if rel.screw && Some(r) != last {
                out.push(finding(
                    CLOSING_SCREW,
                    vec![pname.clone(), rel.name.clone()],
                    format!(
                        "screw `{}` closes the stack on `{pname}` but does not have the largest offset",
                        asm.parts[rel.child].name
                    ),
                    "the screw or nut that closes a stack is placed last: give it the surface farthest from the parent's",
                ));
            }
        }
    }
}

/// L010 and L011: what changes from snapshot `k - 1` to `k`.
fn changes(asm: &Assembly, analysis: &Analysis, k: usize, out: &mut Vec<Finding>) {
    let (z, s) = (&asm.snapshots[k - 1], &asm.snapshots[k]);
    let (zs, ss) = (&analysis.snapshots[k - 1], &analysis.snapshots[k]);
    let parts_before: HashSet<usize> = z.parts.iter().copied().collect();
    let pair = |r: usize| (asm.relations[r].parent, asm.relations[r].child);
    let name = |p: usize| asm.parts[p].name.clone();
    // A replaced relation (suppressed while a new one joins the same parts) describes the old
    // state, which the final poses no longer show: it needs its offset given explicitly.
    for &r in z.relations.iter().filter(|r| !s.relations.contains(r)) {
        let (p, c) = pair(r);
        let replaced = s
            .relations
            .iter()
            .any(|&n| pair(n) == (p, c) && !z.relations.contains(&n));
        if replaced && asm.relations[r].distance.is_none() {
            out.push(Finding {
                code: REPLACED,
                severity: Severity::Warning,
                snapshot: Some(s.name.clone()),
                involved: vec![asm.relations[r].name.clone(), name(p), name(c)],
                message: format!(
                    "relation `{}` is replaced here, but its offset is computed from the final poses, which show the new state",
                    asm.relations[r].name
                ),
                fix: "give the replaced relation the `distance` it had before the change; keep the new relation's geometry in the final poses".into(),
            });
        }
    }
    // Connections whose relations changed, and parts first added in this snapshot.
    let before: HashMap<(usize, usize), &Vec<usize>> = zs
        .connections
        .iter()
        .map(|c| ((c.parent, c.child), &c.relations))
        .collect();
    let added: Vec<usize> = s
        .parts
        .iter()
        .copied()
        .filter(|p| !parts_before.contains(p))
        .collect();
    let touching: HashSet<(usize, usize)> = ss.contacts.iter().copied().collect();
    for c in &ss.connections {
        let changed = before.get(&(c.parent, c.child)).is_some_and(|old| {
            let mut a = (*old).clone();
            let mut b = c.relations.clone();
            a.sort_unstable();
            b.sort_unstable();
            a != b
        });
        if !changed {
            continue;
        }
        for &n in &added {
            if touching.contains(&(c.child.min(n), c.child.max(n))) {
                out.push(Finding {
                    code: BLOCKED_CHANGE,
                    severity: Severity::Warning,
                    snapshot: Some(s.name.clone()),
                    involved: vec![name(c.child), name(n)],
                    message: format!(
                        "`{}` changes in the same snapshot that adds `{}`, which touches it and may block access to it",
                        name(c.child),
                        name(n)
                    ),
                    fix: "make the change in a snapshot of its own before the one that adds the blocking part".into(),
                });
            }
        }
    }
}

/// The findings that block an import.
pub fn errors(findings: &[Finding]) -> impl Iterator<Item = &Finding> {
    findings.iter().filter(|f| f.severity == Severity::Error)
}
