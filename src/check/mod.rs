//! Insertion feasibility: can every action of a plan actually be carried out?
//!
//! The plan is replayed on the model: parts appear as the actions place them, and each
//! insertion is swept (`sweep`) along its axis from outside the parent's enlarged box to the
//! final pose against every part already there. A blocked action names the blocking part and
//! how far the moving part got; the report then tries the subassembly rule (Sec. 5.1.1.5: put the
//! child on its parent before the parent goes in, insert both) and a reordering (insert before
//! the blocker), and says which of them would make it feasible.

mod sweep;

use std::collections::HashMap;

use nalgebra::{Unit, Vector3};
use serde::Serialize;

use crate::model::Assembly;
use crate::plan::Action;
pub use sweep::{Hit, Shapes, Sweep, START_MARGIN};

/// The feasibility of one plan action.
#[derive(Debug, Clone, Serialize)]
pub struct ActionCheck {
    /// 1-based plan position.
    pub index: usize,
    /// Parent part.
    pub parent: String,
    /// Child part.
    pub child: String,
    /// The parts that move (the child, or the subassembly it belongs to).
    pub moving: Vec<String>,
    /// Insertion direction in the assembly frame (unit), if swept.
    pub axis: Option<[f64; 3]>,
    /// Length of the swept path, metres.
    pub path: Option<f64>,
    /// The part a screwed child threads into (its parent), when they overlap at the final pose:
    /// threads are modelled at nominal size, so that overlap is engagement, not a collision.
    pub threads_into: Vec<String>,
    /// The outcome.
    pub verdict: Verdict,
}

/// The outcome of one action's check.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "kebab-case")]
pub enum Verdict {
    /// The sweep reaches the final pose.
    Free,
    /// The sweep hits a part before the final pose.
    Blocked {
        /// The blocking part.
        by: String,
        /// The moving part that touched it.
        mover: String,
        /// Metres travelled from the start pose.
        travelled: f64,
        /// What would make it feasible, if anything found.
        remedy: Option<String>,
    },
    /// Not swept, with the reason (an undo, a tightening, a deformable part, no geometry).
    Skipped {
        /// Why.
        reason: String,
    },
}

/// The feasibility report of a whole plan.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The assembly.
    pub assembly: String,
    /// Clearance used, metres.
    pub clearance: f64,
    /// One entry per action.
    pub actions: Vec<ActionCheck>,
}

impl Report {
    /// The blocked actions.
    pub fn blocked(&self) -> impl Iterator<Item = &ActionCheck> {
        self.actions
            .iter()
            .filter(|a| matches!(a.verdict, Verdict::Blocked { .. }))
    }

    /// Whether no action is blocked.
    pub fn feasible(&self) -> bool {
        self.blocked().next().is_none()
    }

    /// The report as a table (one row per action).
    pub fn table(&self) -> (Vec<String>, Vec<Vec<String>>) {
        let header = [
            "#", "Parent", "Child", "moves", "axis", "path mm", "verdict",
        ];
        let rows = self
            .actions
            .iter()
            .map(|a| {
                let verdict = match &a.verdict {
                    Verdict::Free if a.threads_into.is_empty() => "free".to_string(),
                    Verdict::Free => format!("free (threads into {})", a.threads_into.join(", ")),
                    Verdict::Blocked {
                        by,
                        mover,
                        travelled,
                        remedy,
                    } => {
                        let mut s =
                            format!("BLOCKED: {mover} hits {by} after {:.1} mm", travelled * 1e3);
                        if let Some(r) = remedy {
                            s.push_str(&format!("; {r}"));
                        }
                        s
                    }
                    Verdict::Skipped { reason } => format!("skipped: {reason}"),
                };
                vec![
                    a.index.to_string(),
                    a.parent.clone(),
                    a.child.clone(),
                    a.moving.len().to_string(),
                    a.axis
                        .map(|v| format!("{:+.2} {:+.2} {:+.2}", v[0], v[1], v[2]))
                        .unwrap_or_default(),
                    a.path
                        .map(|p| format!("{:.1}", p * 1e3))
                        .unwrap_or_default(),
                    verdict,
                ]
            })
            .collect();
        (header.iter().map(|s| s.to_string()).collect(), rows)
    }
}

/// The plan's actions in another order: the children named in `order` come in that order, and
/// every other action stays right after the named action it followed in the plan (screws stay
/// with the part they fasten). Used to check an order written by hand, e.g. the one a team's
/// robots used.
pub fn reorder(actions: &[Action], order: &[String]) -> Vec<Action> {
    let rank: HashMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(k, n)| (n.as_str(), k))
        .collect();
    let mut current = 0;
    let mut keyed: Vec<(usize, usize, &Action)> = Vec::new();
    for (i, a) in actions.iter().enumerate() {
        if let Some(&r) = rank.get(a.child.as_str()) {
            current = r;
        }
        keyed.push((current, i, a));
    }
    keyed.sort_by_key(|(r, i, _)| (*r, *i));
    keyed
        .into_iter()
        .enumerate()
        .map(|(k, (_, _, a))| Action {
            index: k + 1,
            ..a.clone()
        })
        .collect()
}

/// Checks every action of `actions` (a plan of `asm`); `clearance` in metres.
pub fn check_plan(asm: &Assembly, actions: &[Action], clearance: f64) -> Report {
    let shapes = Shapes::new(asm, clearance);
    let index: HashMap<&str, usize> = asm
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| (p.name.as_str(), i))
        .collect();
    let snapshot_of: HashMap<&str, usize> = asm
        .snapshots
        .iter()
        .enumerate()
        .map(|(i, s)| (s.name.as_str(), i))
        .collect();
    // Group id per placed part: parts joined by performed actions move together.
    let mut group: HashMap<usize, usize> = HashMap::new();
    let mut next_group = 0;
    let mut inserted: HashMap<usize, Insertion> = HashMap::new();
    let mut out = Vec::new();
    for a in actions {
        let (Some(&p), Some(&c)) = (index.get(a.parent.as_str()), index.get(a.child.as_str()))
        else {
            continue;
        };
        let mut entry = ActionCheck {
            index: a.index,
            parent: a.parent.clone(),
            child: a.child.clone(),
            moving: Vec::new(),
            axis: None,
            path: None,
            threads_into: Vec::new(),
            verdict: Verdict::Free,
        };
        let skip = |e: &mut ActionCheck, reason: &str| {
            e.verdict = Verdict::Skipped {
                reason: reason.to_string(),
            }
        };
        let snapshot = snapshot_of.get(a.snapshot.as_str()).copied().unwrap_or(0);
        let relations: Vec<usize> = asm.snapshots[snapshot]
            .relations
            .iter()
            .copied()
            .filter(|&r| asm.relations[r].parent == p && asm.relations[r].child == c)
            .collect();
        if a.undo {
            group.remove(&c);
            skip(&mut entry, "undo (the part is removed, not inserted)");
            out.push(entry);
            continue;
        }
        if let std::collections::hash_map::Entry::Vacant(e) = group.entry(p) {
            e.insert(next_group);
            next_group += 1;
        }
        let (gp, gc) = (group[&p], group.get(&c).copied());
        if gc == Some(gp) {
            skip(
                &mut entry,
                "already in place (a further relation, or tightening)",
            );
            out.push(entry);
            continue;
        }
        if relations.iter().any(|&r| asm.relations[r].group.is_some()) {
            join(&mut group, c, gc, gp);
            skip(
                &mut entry,
                "deformable multi-contact part: mounted, not swept",
            );
            out.push(entry);
            continue;
        }
        let Some(&r) = relations.first() else {
            join(&mut group, c, gc, gp);
            skip(&mut entry, "no relation of this connection in its snapshot");
            out.push(entry);
            continue;
        };
        let axis_parent = -asm.relations[r].parent_surface.normal.into_inner();
        let mut direction = Unit::new_normalize(asm.parts[p].pose.rotation * axis_parent);
        // The child moves, with what is already on it; a child already in a larger group
        // stays, and the parent's group comes to it (a subassembly inserted onto it).
        let (mut moving, target) = match gc {
            Some(g) if group_size(&group, g) > group_size(&group, gp) => {
                direction = -direction;
                (members(&group, gp), c)
            }
            Some(g) => (members(&group, g), p),
            None => (vec![c], p),
        };
        moving.sort_unstable();
        entry.moving = moving.iter().map(|&i| asm.parts[i].name.clone()).collect();
        if moving.iter().any(|&m| !shapes.has_shape(m)) {
            join(&mut group, c, gc, gp);
            skip(
                &mut entry,
                "a moving part has no mesh (primitive shapes have no holes)",
            );
            out.push(entry);
            continue;
        }
        let mut obstacles: Vec<usize> = group
            .keys()
            .copied()
            .filter(|o| !moving.contains(o))
            .collect();
        obstacles.sort_unstable();
        if relations.iter().any(|&r| asm.relations[r].screw) {
            let engaged: Vec<usize> = obstacles
                .iter()
                .copied()
                .filter(|&o| o == p && moving.iter().any(|&m| shapes.interferes(m, o)))
                .collect();
            obstacles.retain(|o| !engaged.contains(o));
            entry.threads_into = engaged.iter().map(|&o| asm.parts[o].name.clone()).collect();
        }
        let sweep = shapes.sweep(&moving, &direction, target, &obstacles);
        entry.axis = Some(direction.into_inner().into());
        entry.path = Some(sweep.length);
        if let Some(hit) = sweep.hit {
            let remedy = if shapes.interferes(hit.mover, hit.obstacle) {
                Some(format!(
                    "{} overlaps {} at its final pose by more than the clearance: the model's \
                     poses or meshes interfere, no order can fix that",
                    asm.parts[hit.mover].name, asm.parts[hit.obstacle].name
                ))
            } else {
                remedy(
                    &shapes, asm, &moving, &direction, target, &obstacles, &hit, &inserted,
                )
            };
            entry.verdict = Verdict::Blocked {
                by: asm.parts[hit.obstacle].name.clone(),
                mover: asm.parts[hit.mover].name.clone(),
                travelled: hit.travelled,
                remedy,
            };
        }
        if let [m] = moving.as_slice() {
            inserted.insert(*m, (direction, target));
        }
        join(&mut group, c, gc, gp);
        out.push(entry);
    }
    Report {
        assembly: asm.name.clone(),
        clearance,
        actions: out,
    }
}

/// Puts the child (and its group) into the parent's group.
fn join(
    group: &mut HashMap<usize, usize>,
    child: usize,
    child_group: Option<usize>,
    parent_group: usize,
) {
    match child_group {
        Some(g) => {
            for v in group.values_mut() {
                if *v == g {
                    *v = parent_group;
                }
            }
        }
        None => {
            group.insert(child, parent_group);
        }
    }
}

fn members(group: &HashMap<usize, usize>, g: usize) -> Vec<usize> {
    group
        .iter()
        .filter(|(_, v)| **v == g)
        .map(|(k, _)| *k)
        .collect()
}

fn group_size(group: &HashMap<usize, usize>, g: usize) -> usize {
    group.values().filter(|v| **v == g).count()
}

/// How a part went in: the direction it moved and the part it was inserted into.
type Insertion = (Unit<Vector3<f64>>, usize);

/// What would unblock a blocked insertion of `moving` onto `target`: the subassembly rule
/// (Sec. 5.1.1.5: put the child on its parent before the parent goes in, then insert both the
/// way the parent went), or inserting before the blocking part.
#[allow(clippy::too_many_arguments)]
fn remedy(
    shapes: &Shapes,
    asm: &Assembly,
    moving: &[usize],
    direction: &Unit<Vector3<f64>>,
    target: usize,
    obstacles: &[usize],
    hit: &Hit,
    inserted: &HashMap<usize, Insertion>,
) -> Option<String> {
    if let (&[c], Some((parent_direction, into))) = (moving, inserted.get(&target)) {
        let alone = shapes.sweep(&[c], direction, target, &[target]);
        let rest: Vec<usize> = obstacles.iter().copied().filter(|&o| o != target).collect();
        let both = [target, c];
        if alone.hit.is_none()
            && shapes
                .sweep(&both, parent_direction, *into, &rest)
                .hit
                .is_none()
        {
            return Some(format!(
                "feasible as a subassembly (Sec. 5.1.1.5): put {} on {} first, then insert both into {}",
                asm.parts[c].name, asm.parts[target].name, asm.parts[*into].name
            ));
        }
    }
    if asm.parts[hit.obstacle].grounded {
        return None;
    }
    let rest: Vec<usize> = obstacles
        .iter()
        .copied()
        .filter(|&o| o != hit.obstacle)
        .collect();
    if shapes.sweep(moving, direction, target, &rest).hit.is_none() {
        return Some(format!(
            "feasible if inserted before {}",
            asm.parts[hit.obstacle].name
        ));
    }
    None
}
