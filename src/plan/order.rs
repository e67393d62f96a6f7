//! The execution order of one snapshot: Alg. 5.3–5.9 (GetExecutionOrder with Group, Sort,
//! GetParentsAndChildren, ShouldWait, HandleParents and HandleChildren).
//!
//! Where the printed pseudo-code is ambiguous or lossy, the reading that reproduces the
//! thesis's tables is used; each is named at its place and listed in
//! `docs/thesis-reproduction.md`.

use std::collections::{BTreeSet, HashMap, HashSet};

use super::load::{PartId, Snapshot};

/// Offsets closer than this (metres) are equal: the thesis's tables keep CAD order for physical
/// ties such as six identical screws.
pub const OFFSET_TIE: f64 = 1e-9;

/// Quantised offset, so that ties compare equal.
pub fn offset_key(offset: f64) -> i64 {
    (offset / OFFSET_TIE).round() as i64
}

/// Walks one snapshot's connection graph.
struct Walk<'a> {
    s: &'a Snapshot,
    /// Per part, the connections it is parent or child of, in snapshot order.
    of_part: Vec<Vec<usize>>,
    /// Per part, the connections it is the child of.
    as_child: Vec<Vec<usize>>,
    /// Per part, the parts it touches.
    neighbours: Vec<Vec<PartId>>,
    /// Connections whose parent has been a root of the walk (for ShouldWait).
    visited: HashSet<usize>,
    /// Traversed parts (T).
    traversed: HashSet<PartId>,
    /// Connections already emitted, to keep A a list of distinct actions.
    emitted: HashSet<usize>,
    /// The execution order (A), as connection indices.
    order: Vec<usize>,
}

/// Alg. 5.3 from every grounded part (in CAD order; several only in the block world).
pub fn execution_order(s: &Snapshot, parts: usize) -> Vec<usize> {
    let mut of_part = vec![Vec::new(); parts];
    let mut as_child = vec![Vec::new(); parts];
    for (i, c) in s.conns.iter().enumerate() {
        of_part[c.parent].push(i);
        of_part[c.child].push(i);
        as_child[c.child].push(i);
    }
    let mut neighbours = vec![Vec::new(); parts];
    for &(a, b) in &s.contacts {
        neighbours[a].push(b);
        neighbours[b].push(a);
    }
    let mut w = Walk {
        s,
        of_part,
        as_child,
        neighbours,
        visited: HashSet::new(),
        traversed: HashSet::new(),
        emitted: HashSet::new(),
        order: Vec::new(),
    };
    for &g in &s.grounded {
        if !w.traversed.contains(&g) {
            w.geo(g, None);
        }
    }
    w.order
}

impl Walk<'_> {
    fn other(&self, c: usize, p: PartId) -> PartId {
        let c = &self.s.conns[c];
        if c.parent == p {
            c.child
        } else {
            c.parent
        }
    }

    /// Alg. 5.3 GetExecutionOrder(p, s, T, A, h).
    fn geo(&mut self, p: PartId, halt: Option<PartId>) {
        if halt == Some(p) {
            return;
        }
        let r = self.of_part[p].clone();
        for &c in &r {
            if self.s.conns[c].parent == p {
                self.visited.insert(c);
            }
        }
        let groups = self.group(&r, p);
        let sorted = self.sort(groups);
        let (parents, children) = self.parents_and_children(p, &sorted);
        self.traversed.insert(p);
        self.handle_parents(&parents, p);
        for &c in &sorted {
            if !self.should_wait(c) && self.s.conns[c].parent == p && self.emitted.insert(c) {
                self.order.push(c);
            }
        }
        // Alg. 5.9 HandleChildren.
        for child in children {
            if !self.traversed.contains(&child) {
                self.geo(child, halt);
            }
        }
    }

    /// Alg. 5.4 Group: connections of `p` whose *other* parts touch, transitively, in pool
    /// order. (Counting `p` itself, which touches all its neighbours, would make one group.)
    fn group(&self, r: &[usize], p: PartId) -> Vec<Vec<usize>> {
        // Same result as sweeping the pool again and again until nothing joins, without the
        // sweeps: a position joins at the first sweep that reaches it after it got a neighbour
        // in the group, i.e. the next flagged position after the cursor, else the first one.
        let mut at: HashMap<PartId, Vec<usize>> = HashMap::new();
        for (i, &c) in r.iter().enumerate() {
            at.entry(self.other(c, p)).or_default().push(i);
        }
        let mut assigned = vec![false; r.len()];
        let mut flagged = vec![false; r.len()];
        let mut groups = Vec::new();
        let mut start = 0;
        loop {
            while start < r.len() && assigned[start] {
                start += 1;
            }
            if start == r.len() {
                break;
            }
            let mut g = Vec::new();
            let mut pending = BTreeSet::new();
            let mut next = Some(start);
            while let Some(i) = next {
                pending.remove(&i);
                assigned[i] = true;
                g.push(r[i]);
                // Whichever is shorter: the far part's neighbours, or the pool.
                let e = self.other(r[i], p);
                if self.neighbours[e].len() <= r.len() {
                    for n in &self.neighbours[e] {
                        for &j in at.get(n).into_iter().flatten() {
                            if !assigned[j] && !flagged[j] {
                                flagged[j] = true;
                                pending.insert(j);
                            }
                        }
                    }
                } else {
                    for j in 0..r.len() {
                        if !assigned[j] && !flagged[j] && self.s.touch(e, self.other(r[j], p)) {
                            flagged[j] = true;
                            pending.insert(j);
                        }
                    }
                }
                next = pending
                    .range(i + 1..)
                    .next()
                    .or_else(|| pending.iter().next())
                    .copied();
            }
            groups.push(g);
        }
        groups
    }

    /// Alg. 5.5 Sort: within each group by largest relation offset, ascending and stable.
    fn sort(&self, groups: Vec<Vec<usize>>) -> Vec<usize> {
        let mut out = Vec::new();
        for mut g in groups {
            g.sort_by_key(|&c| offset_key(self.s.conns[c].max_offset));
            out.extend(g);
        }
        out
    }

    /// Alg. 5.7 ShouldWait, read as: a multi-contact connection waits until every connection
    /// of its group has been visited. (As printed, no belt connection would ever pass.)
    fn should_wait(&self, c: usize) -> bool {
        let related = &self.s.related[c];
        !related.is_empty() && !related.iter().all(|r| self.visited.contains(r))
    }

    /// Alg. 5.6 GetParentsAndChildren.
    fn parents_and_children(&self, p: PartId, sorted: &[usize]) -> (Vec<PartId>, Vec<PartId>) {
        let (mut parents, mut children): (Vec<PartId>, Vec<PartId>) = (Vec::new(), Vec::new());
        let (mut is_parent, mut is_child) = (HashSet::new(), HashSet::new());
        for &c in sorted {
            if self.should_wait(c) {
                continue;
            }
            let o = self.other(c, p);
            if o == self.s.conns[c].child {
                if is_child.insert(o) {
                    children.push(o);
                }
                for &d in &self.as_child[o] {
                    let q = self.s.conns[d].parent;
                    if q != p && is_parent.insert(q) {
                        parents.push(q);
                    }
                }
            } else if is_parent.insert(o) {
                parents.push(o);
            }
        }
        (parents, children)
    }

    /// The top-most untraversed ancestor of `p` (following first parents), if `p` is untraversed.
    fn topmost(&self, mut p: PartId) -> Option<PartId> {
        if self.traversed.contains(&p) {
            return None;
        }
        let mut seen = HashSet::from([p]);
        loop {
            let up = self.as_child[p]
                .iter()
                .map(|&c| self.s.conns[c].parent)
                .find(|q| !self.traversed.contains(q) && !seen.contains(q));
            match up {
                Some(q) => {
                    seen.insert(q);
                    p = q;
                }
                None => return Some(p),
            }
        }
    }

    /// Alg. 5.8 HandleParents: expand each parent's top-most ancestor until it reaches the
    /// child `ĉ` where the sub-branch meets the root `r` (or `r` itself, if the parent is one of
    /// `r`'s parents directly).
    fn handle_parents(&mut self, parents: &[PartId], r: PartId) {
        for &p in parents {
            let Some(top) = self.topmost(p) else { continue };
            let mut halt = None;
            let as_parent = self.of_part[p]
                .iter()
                .map(|&c| &self.s.conns[c])
                .filter(|c| c.parent == p);
            for c in as_parent {
                if c.child == r {
                    halt = Some(r);
                    break;
                }
                if self.as_child[c.child]
                    .iter()
                    .any(|&d| self.s.conns[d].parent == r)
                {
                    halt = Some(c.child);
                    break;
                }
            }
            if let Some(h) = halt {
                self.geo(top, Some(h));
            }
        }
    }
}
