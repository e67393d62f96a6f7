//! From one snapshot to the next: FindDifferences, IdentifyAffected and AddAffected
//! (Alg. 5.10–5.12) for the general strategy, and the block-world rule of Sec. 7.1.4.

use super::load::Snapshot;
use super::order::OFFSET_TIE;

/// One planned step before it is numbered: a connection of a snapshot, satisfied or undone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// Snapshot the connection belongs to (for an undo: the previous snapshot).
    pub snapshot: usize,
    /// Connection index in that snapshot.
    pub conn: usize,
    /// Release instead of satisfy.
    pub undo: bool,
    /// The snapshot whose differences produced the step.
    pub origin: usize,
}

/// Alg. 5.10 FindDifferences for one connection: changed if it has no counterpart in `z`
/// (it involves a new part, or a new pair) or its relations differ from the counterpart's.
pub fn changed(s: &Snapshot, c: usize, z: &Snapshot) -> bool {
    let conn = &s.conns[c];
    match z.by_key.get(&(conn.parent, conn.child)) {
        None => true,
        Some(&d) => z.conns[d].relations != conn.relations,
    }
}

fn counterpart(s: &Snapshot, c: usize, z: &Snapshot) -> Option<usize> {
    let conn = &s.conns[c];
    z.by_key.get(&(conn.parent, conn.child)).copied()
}

/// Alg. 5.11 IdentifyAffected and 5.12 AddAffected: the steps snapshot `si` adds after `zi`.
///
/// Reading of the printed test for an unchanged connection `c` following a changed one: it
/// joins the group if it shares a part with, and has a larger offset than, the counterpart of
/// the connection last added to the group (or that connection itself if it is new). Compared
/// with `c`'s own counterpart, as printed, the test is always false and BDU actions 39 and 42
/// (loosening and retightening the idler nut) would be lost. The last open group is appended
/// too (the printed loop drops it).
pub fn affected(snapshots: &[Snapshot], si: usize, zi: usize, execution: &[usize]) -> Vec<Step> {
    let (s, z) = (&snapshots[si], &snapshots[zi]);
    type Group = (Vec<Option<usize>>, Vec<usize>);
    let mut groups: Vec<Group> = Vec::new();
    let (mut undo, mut redo): Group = (Vec::new(), Vec::new());
    for &c in execution {
        let d = counterpart(s, c, z);
        if changed(s, c, z) {
            if !redo.is_empty() {
                groups.push((std::mem::take(&mut undo), std::mem::take(&mut redo)));
            }
            redo.push(c);
            undo.push(d);
        } else if !redo.is_empty() {
            let Some(d) = d else {
                redo.push(c);
                undo.push(None);
                continue;
            };
            let (ref_parent, ref_child, ref_offset) = match undo.last().copied().flatten() {
                Some(u) => (z.conns[u].parent, z.conns[u].child, z.conns[u].max_offset),
                None => {
                    let r = &s.conns[*redo.last().expect("redo is not empty")];
                    (r.parent, r.child, r.max_offset)
                }
            };
            let conn = &s.conns[c];
            let shares = [conn.parent, conn.child]
                .iter()
                .any(|p| *p == ref_parent || *p == ref_child);
            if conn.max_offset > ref_offset + OFFSET_TIE && shares {
                redo.push(c);
                undo.push(Some(d));
            } else {
                groups.push((std::mem::take(&mut undo), std::mem::take(&mut redo)));
            }
        }
    }
    if !redo.is_empty() {
        groups.push((undo, redo));
    }
    let mut steps = Vec::new();
    for (undo, redo) in groups {
        for d in undo.into_iter().rev().flatten() {
            steps.push(Step {
                snapshot: zi,
                conn: d,
                undo: true,
                origin: si,
            });
        }
        for c in redo {
            steps.push(Step {
                snapshot: si,
                conn: c,
                undo: false,
                origin: si,
            });
        }
    }
    steps
}

/// Whether connection `c` of `a` is in `b` with the same relations.
fn common(a: &Snapshot, c: usize, b: &Snapshot) -> bool {
    let conn = &a.conns[c];
    b.by_key
        .get(&(conn.parent, conn.child))
        .is_some_and(|&d| b.conns[d].relations == conn.relations)
}

/// Sec. 7.1.4: find the earliest action of the previous snapshot that the new one does not have
/// unchanged, undo everything after it in reverse (except what both share), then add the new
/// snapshot's actions that the previous one did not have.
pub fn block_world(
    snapshots: &[Snapshot],
    si: usize,
    zi: usize,
    previous: &[usize],
    execution: &[usize],
) -> Vec<Step> {
    let (s, z) = (&snapshots[si], &snapshots[zi]);
    let first = previous
        .iter()
        .position(|&c| !common(z, c, s))
        .unwrap_or(previous.len());
    let mut steps: Vec<Step> = previous[first..]
        .iter()
        .rev()
        .filter(|&&c| !common(z, c, s))
        .map(|&c| Step {
            snapshot: zi,
            conn: c,
            undo: true,
            origin: si,
        })
        .collect();
    steps.extend(
        execution
            .iter()
            .filter(|&&c| !common(s, c, z))
            .map(|&c| Step {
                snapshot: si,
                conn: c,
                undo: false,
                origin: si,
            }),
    );
    steps
}

#[cfg(test)]
mod tests {
    use super::super::order::offset_key;

    #[test]
    fn offsets_within_the_tie_compare_equal() {
        assert_eq!(offset_key(0.0235), offset_key(0.0235 + 1e-12));
        assert!(offset_key(0.0235) < offset_key(0.02639));
    }
}
