//! Alg. 5.14–5.21: ExecutePlan, ExecuteAction, HandleGrounded, GetParentAndChild,
//! CheckReleasePrevious, IdentifyArms, ExecuteSkill, CheckReleaseCurrent — and the block-world
//! pattern of Sec. 7.2.4.
//!
//! The pseudo-code is ambiguous or lossy in places; the readings used (numbered as in
//! `fixtures/thesis/expected/SKILLS.md`, where each is justified by the table it reproduces) are
//! marked "reading N" below. With two arms this reproduces Fig. 7.10–7.16.
//!
//! Generalisation: with three or more arms the same rules run with arms in priority order (the
//! main arm first). With one arm the dual-arm rules cannot hold a part while placing another,
//! so the block-world pattern is used — grasp, place, release per action — and an action that
//! needs a second arm (a subassembly, or a part that must stay held) is refused, naming it.

use std::collections::HashSet;

use super::{Cell, PlanAction, PlanView, Skill, SkillKind};
use crate::error::{Error, Result};

/// The interpretation's bookkeeping (Alg. 5.14 l. 2–5).
struct State<'a> {
    view: &'a PlanView,
    cell: &'a Cell,
    /// The Action column of each plan row (`u+r` for the redo of an undo→redo pair).
    labels: Vec<String>,
    /// What each arm holds (H).
    holding: Vec<Option<String>>,
    /// Parts connected to the grounded part, in the order they joined (G).
    grounded: Vec<String>,
    /// Parts of the subassembly being built (S).
    sub: Vec<String>,
    /// Parents of subassemblies (reading 4).
    roots: HashSet<String>,
    /// Children of multi-contact actions (M).
    multi: Vec<String>,
    /// x of the previous action (xₗ).
    previous_x: Option<String>,
    /// The last plan row (0-based) each part appears in, for reading 5.
    last_use: std::collections::HashMap<String, usize>,
    /// Children of each parent in the plan rows before the current one, for reading 7.
    children_so_far: std::collections::HashMap<String, HashSet<String>>,
    skills: Vec<Skill>,
}

fn same_pair(a: &PlanAction, b: &PlanAction) -> bool {
    a.parent == b.parent && a.child == b.child
}

impl<'a> State<'a> {
    fn new(view: &'a PlanView, cell: &'a Cell) -> Self {
        let labels = view
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| match i.checked_sub(1).map(|k| &view.actions[k]) {
                Some(l) if l.undo && !a.undo && same_pair(l, a) => {
                    format!("{}+{}", l.index, a.index)
                }
                _ => a.index.to_string(),
            })
            .collect();
        let mut last_use = std::collections::HashMap::new();
        for (i, a) in view.actions.iter().enumerate() {
            last_use.insert(a.parent.clone(), i);
            last_use.insert(a.child.clone(), i);
        }
        State {
            view,
            cell,
            labels,
            last_use,
            children_so_far: Default::default(),
            holding: vec![None; cell.arms.len()],
            grounded: Vec::new(),
            sub: Vec::new(),
            roots: HashSet::new(),
            multi: Vec::new(),
            previous_x: None,
            skills: Vec::new(),
        }
    }

    fn emit(
        &mut self,
        kind: SkillKind,
        arm: Option<usize>,
        target: Option<&str>,
        other: Option<&str>,
        of: &PlanAction,
    ) {
        self.skills.push(Skill {
            index: self.skills.len() + 1,
            kind,
            arm,
            arm_name: arm.map(|a| self.cell.arms[a].clone()),
            target: target.map(str::to_string),
            other: other.map(str::to_string),
            action: Some(of.index),
            label: Some(self.labels[of.index - 1].clone()),
            snapshot: Some(of.snapshot.clone()),
            removal: false,
        });
    }

    fn release(&mut self, arm: usize, of: &PlanAction) {
        let held = self.holding[arm].take();
        self.emit(SkillKind::Release, Some(arm), held.as_deref(), None, of);
    }

    fn grasp(&mut self, arm: usize, part: &str, a: &PlanAction) -> Result<()> {
        if let Some(held) = &self.holding[arm] {
            return Err(Error::Usage(format!(
                "action {} ({} → {}) cannot be done with {} arm(s): the {} arm must take {part} but still holds {held}",
                a.index,
                a.parent,
                a.child,
                self.cell.arms.len(),
                self.cell.arms[arm]
            )));
        }
        self.holding[arm] = Some(part.to_string());
        self.emit(SkillKind::Grasp, Some(arm), Some(part), None, a);
        Ok(())
    }

    fn holder(&self, part: &str) -> Option<usize> {
        self.holding.iter().position(|h| h.as_deref() == Some(part))
    }

    fn is_grounded_part(&self, part: &str) -> bool {
        self.view.grounded.iter().any(|g| g == part)
    }

    fn in_g(&self, part: &str) -> bool {
        self.grounded.iter().any(|g| g == part)
    }

    /// Subassembly mode (reading 4): S is not empty, or the action works on a subassembly
    /// parent that an arm still holds.
    fn in_subassembly(&self, a: &PlanAction) -> bool {
        !self.sub.is_empty() || (self.roots.contains(&a.parent) && self.holder(&a.parent).is_some())
    }

    /// Alg. 5.17 GetParentAndChild: which part moves (x) and which it goes to (y).
    fn parent_and_child(&mut self, a: &PlanAction) -> (String, String) {
        let p_i = self.grounded.iter().position(|g| *g == a.parent);
        let c_i = self.grounded.iter().position(|g| *g == a.child);
        let (x, y) = match (p_i, c_i) {
            (Some(p), c) if c.is_none_or(|c| p < c) => (a.child.clone(), a.parent.clone()),
            (p, Some(c)) if p.is_none_or(|p| c < p) => (a.parent.clone(), a.child.clone()),
            _ => {
                for part in [&a.parent, &a.child] {
                    if !self.sub.contains(part) {
                        self.sub.push(part.clone());
                    }
                }
                self.roots.insert(a.parent.clone());
                return (a.child.clone(), a.parent.clone());
            }
        };
        if !self.in_g(&x) {
            self.grounded.push(x.clone());
        }
        for s in std::mem::take(&mut self.sub) {
            if !self.in_g(&s) {
                self.grounded.push(s);
            }
        }
        (x, y)
    }

    /// Alg. 5.18 CheckReleasePrevious, with readings 2, 3 and 5. Releases finish the previous
    /// action's work, so they carry its label.
    fn release_previous(&mut self, i: usize, a: &PlanAction, l: &PlanAction) {
        if l.screw {
            if !a.screw || a.undo {
                for arm in 0..self.holding.len() {
                    let keep = self.holding[arm]
                        .as_deref()
                        .is_none_or(|p| p == a.parent || p == a.child);
                    if !keep {
                        self.release(arm, l);
                    }
                }
            }
            return;
        }
        let Some(x) = self.previous_x.clone() else {
            return;
        };
        if self.in_subassembly(a) {
            if a.parent != x {
                if let Some(arm) = self.holder(&x) {
                    self.release(arm, l);
                }
            }
        } else if self.is_grounded_part(&a.parent) {
            let used_later = self.last_use.get(&x).is_some_and(|&last| last >= i);
            if !used_later {
                if let Some(arm) = self.holder(&x) {
                    self.release(arm, l);
                }
            }
        }
    }

    /// Alg. 5.19 IdentifyArms: the acting arm holds x, else is the first empty arm; the
    /// supporting arm holds y, else is the first empty other arm, else the first other arm.
    fn identify_arms(&self, a: &PlanAction, x: &str, y: &str) -> Result<(usize, Option<usize>)> {
        let acting = self
            .holder(x)
            .or_else(|| self.holding.iter().position(Option::is_none))
            .ok_or_else(|| {
                Error::Usage(format!(
                    "action {} ({} → {}) cannot be done with {} arm(s): every arm is holding a part when {x} must be taken",
                    a.index,
                    a.parent,
                    a.child,
                    self.cell.arms.len()
                ))
            })?;
        let others = (0..self.holding.len()).filter(|&i| i != acting);
        let support = self
            .holder(y)
            .filter(|&h| h != acting)
            .or_else(|| others.clone().find(|&i| self.holding[i].is_none()))
            .or_else(|| others.clone().next());
        Ok((acting, support))
    }

    fn need_support(&self, a: &PlanAction, y: &str, support: Option<usize>) -> Result<usize> {
        support.ok_or_else(|| {
            Error::Usage(format!(
                "action {} ({} → {}) cannot be done with one arm: {y} has to be held while the other part is placed (a subassembly needs a second arm, Sec. 5.1.1.5)",
                a.index, a.parent, a.child
            ))
        })
    }

    /// Alg. 5.20 ExecuteSkill (readings 8 and 9); returns the skill placing or loosening x.
    fn execute_skill(
        &mut self,
        a: &PlanAction,
        l: Option<&PlanAction>,
        x: &str,
        y: &str,
        acting: usize,
        support: Option<usize>,
    ) -> Result<Option<SkillKind>> {
        if a.undo {
            if !a.screw {
                return Ok(None); // only screws are undone: disassembly is not needed
            }
            if self.holding[acting].as_deref() != Some(x) {
                self.grasp(acting, x, a)?;
            }
            let support = self.need_support(a, y, support)?;
            if self.holding[support].as_deref() != Some(y) {
                self.grasp(support, y, a)?; // reading 8: the counterpart is held, even in G
            }
            self.emit(SkillKind::Unscrew, Some(acting), Some(y), Some(x), a);
            return Ok(Some(SkillKind::Unscrew));
        }
        if self.holding[acting].as_deref() != Some(x) {
            self.grasp(acting, x, a)?;
        }
        if !self.in_g(y) && support.is_none_or(|s| self.holding[s].as_deref() != Some(y)) {
            let support = self.need_support(a, y, support)?;
            self.grasp(support, y, a)?;
        }
        let kind = if a.screw {
            SkillKind::Screw
        } else if l.is_some_and(|l| l.undo) {
            SkillKind::Shift
        } else {
            SkillKind::Insert
        };
        self.emit(kind, Some(acting), Some(y), Some(x), a);
        if kind == SkillKind::Screw {
            // Reading 9: the screw skill lets go of the screw by itself (no Release row, Sec.
            // 7.2.2). The thesis's variant for a screw inside an unattached subassembly (free the
            // arm holding the other part instead) is not needed by any table and is not used, so
            // the skill files, the checks and the backends share one meaning of Screw.
            self.holding[acting] = None;
        }
        Ok(Some(kind))
    }

    /// Alg. 5.21 CheckReleaseCurrent (readings 6 and 7).
    fn release_current(
        &mut self,
        a: &PlanAction,
        l: Option<&PlanAction>,
        support: Option<usize>,
        skill: Option<SkillKind>,
    ) {
        if skill == Some(SkillKind::Screw) {
            let empty = HashSet::new();
            let siblings = self
                .children_so_far
                .get(&a.parent)
                .unwrap_or(&empty)
                .clone();
            for arm in 0..self.holding.len() {
                let fixed = self.holding[arm]
                    .as_deref()
                    .is_none_or(|p| p == a.parent || p == a.child || siblings.contains(p));
                if !fixed {
                    self.release(arm, a);
                }
            }
            return;
        }
        let all_full = self.holding.iter().all(Option::is_some);
        let l_ok = l.is_none_or(|l| !l.undo && !l.screw);
        if all_full && !self.in_subassembly(a) && !a.undo && l_ok {
            if let Some(s) = support {
                if self.holding[s].is_some() {
                    self.release(s, a);
                }
            }
        }
    }

    /// Alg. 5.15 ExecuteAction.
    fn execute_action(&mut self, i: usize, skip: bool) -> Result<()> {
        let a = &self.view.actions[i];
        let l = i.checked_sub(1).map(|k| &self.view.actions[k]);
        let (x, y) = self.parent_and_child(a);
        if let Some(l) = l {
            self.release_previous(i, a, l);
        }
        if !skip {
            // A skipped action (pre-satisfied, or an undo redone at once) takes no part, so it
            // needs no free arm.
            let (acting, support) = self.identify_arms(a, &x, &y)?;
            let mut skill = None;
            if a.multi {
                // Multi-contact actions have no skill yet: a placeholder row, and the common
                // child (the belt) goes on M so that nothing later depends on it.
                let m = a.common.clone().unwrap_or_else(|| a.child.clone());
                self.emit(SkillKind::MultiContact, None, Some(&m), Some(&a.parent), a);
                if !self.multi.contains(&m) {
                    self.multi.push(m);
                }
            } else if !self.multi.contains(&a.parent) && !self.multi.contains(&a.child) {
                skill = self.execute_skill(a, l, &x, &y, acting, support)?;
            }
            self.release_current(a, l, support, skill);
        }
        self.previous_x = Some(x);
        Ok(())
    }
}

/// Alg. 5.14 ExecutePlan (the dual-arm rules) over the plan in `view`, for `cell`.
fn dual_arm(view: &PlanView, cell: &Cell) -> Result<Vec<Skill>> {
    let mut st = State::new(view, cell);
    for (i, a) in view.actions.iter().enumerate() {
        let l = i.checked_sub(1).map(|k| &view.actions[k]);
        // Reading 1: an undo redone at once (and not itself after an undo) gets no skills.
        let pair = a.redone && l.is_none_or(|l| !l.undo);
        if pair {
            st.execute_action(i, true)?;
        } else if a.undo || !a.presat {
            if st.is_grounded_part(&a.parent) && !st.in_g(&a.parent) {
                // Alg. 5.16 HandleGrounded: the cell starts with the grounded part in place.
                st.grounded.push(a.parent.clone());
            }
            st.execute_action(i, false)?;
        } else {
            st.execute_action(i, true)?; // pre-satisfied: nothing to do
        }
        st.children_so_far
            .entry(a.parent.clone())
            .or_default()
            .insert(a.child.clone());
    }
    if let Some(last) = view.actions.last() {
        for arm in 0..st.holding.len() {
            if st.holding[arm].is_some() {
                st.release(arm, last);
            }
        }
    }
    Ok(st.skills)
}

/// The block-world pattern (Sec. 7.2.4), also the one-arm interpretation: per action, the main
/// arm grasps the moving part, places it (or, for an undo, puts it back on the table) and lets go.
fn one_at_a_time(view: &PlanView, cell: &Cell) -> Result<Vec<Skill>> {
    let mut st = State::new(view, cell);
    let arm = 0;
    for a in &view.actions {
        let grounded = |p: &str| st.is_grounded_part(p) || st.in_g(p);
        if a.presat && !a.undo {
            // Delivered already in place on its parent: nothing to do, but it is now in place.
            let joined = if grounded(&a.parent) {
                Some(a.child.clone())
            } else if grounded(&a.child) {
                Some(a.parent.clone())
            } else {
                None
            };
            if let Some(p) = joined.filter(|p| !st.in_g(p)) {
                st.grounded.push(p);
            }
            continue;
        }
        let (x, y) = if grounded(&a.parent) {
            (a.child.clone(), a.parent.clone())
        } else if grounded(&a.child) {
            (a.parent.clone(), a.child.clone())
        } else {
            return Err(Error::Usage(format!(
                "action {} ({} → {}) cannot be done with {} arm(s): neither part is in place yet, so one would have to be held while the other is placed (a subassembly needs two arms)",
                a.index,
                a.parent,
                a.child,
                cell.arms.len()
            )));
        };
        st.grasp(arm, &x, a)?;
        if a.undo {
            if a.screw {
                st.emit(SkillKind::Unscrew, Some(arm), Some(&y), Some(&x), a);
            }
            st.grounded.retain(|g| *g != x);
        } else {
            let kind = if a.screw {
                SkillKind::Screw
            } else {
                SkillKind::Insert
            };
            st.emit(kind, Some(arm), Some(&y), Some(&x), a);
            if !st.in_g(&x) {
                st.grounded.push(x.clone());
            }
        }
        st.release(arm, a);
        if a.undo {
            // Not back into the assembly: the Release puts the part on the table.
            if let Some(last) = st.skills.last_mut() {
                last.removal = true;
            }
        }
    }
    Ok(st.skills)
}

/// Interprets the plan in `view` for `cell`; `block_world` selects the pattern of Sec. 7.2.4.
pub fn interpret(view: &PlanView, cell: &Cell, block_world: bool) -> Result<Vec<Skill>> {
    match cell.arms.len() {
        0 => Err(Error::Usage("a cell needs at least one arm".into())),
        1 => one_at_a_time(view, cell),
        _ if block_world => one_at_a_time(view, cell),
        _ => dual_arm(view, cell),
    }
}
