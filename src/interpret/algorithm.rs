//! Alg. 5.14–5.21: ExecutePlan, ExecuteAction, HandleGrounded, GetParentAndChild,
//! CheckReleasePrevious, IdentifyArms, ExecuteSkill, CheckReleaseCurrent.
//!
//! The thesis states the rules for a main and a secondary arm. With more arms, "an empty arm" is
//! the first empty one in cell order; with one arm, an action that needs a second arm to hold
//! its other part (a subassembly) is reported as impossible.

use super::{Cell, PlanAction, PlanView, Skill, SkillKind};
use crate::error::{Error, Result};

/// The interpretation's bookkeeping (Alg. 5.14 lines 2–5).
struct State<'a> {
    view: &'a PlanView,
    cell: &'a Cell,
    /// What each arm holds (H).
    holding: Vec<Option<String>>,
    /// Parts connected to the grounded part, in the order they joined (G).
    grounded: Vec<String>,
    /// Parts of the subassembly being built (S).
    sub: Vec<String>,
    /// Children of skipped multi-contact actions (M).
    multi: Vec<String>,
    /// Non-acting arm of the previous action (r₂,ₗ).
    previous_support: Option<usize>,
    /// Part grasped in the previous action (xₗ).
    previous_grasped: Option<String>,
    skills: Vec<Skill>,
}

impl State<'_> {
    fn emit(
        &mut self,
        kind: SkillKind,
        arm: usize,
        target: Option<&str>,
        other: Option<&str>,
        action: Option<&PlanAction>,
    ) {
        self.skills.push(Skill {
            index: self.skills.len() + 1,
            kind,
            arm,
            arm_name: self.cell.arms[arm].clone(),
            target: target.map(str::to_string),
            other: other.map(str::to_string),
            action: action.map(|a| a.index),
            snapshot: action.map(|a| a.snapshot.clone()),
        });
    }

    fn release(&mut self, arm: usize, action: Option<&PlanAction>) {
        let held = self.holding[arm].take();
        self.emit(SkillKind::Release, arm, held.as_deref(), None, action);
    }

    fn holder(&self, part: &str) -> Option<usize> {
        self.holding.iter().position(|h| h.as_deref() == Some(part))
    }

    fn empty_arm(&self, except: Option<usize>) -> Option<usize> {
        (0..self.holding.len()).find(|&i| Some(i) != except && self.holding[i].is_none())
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
                return (a.child.clone(), a.parent.clone());
            }
        };
        if !self.grounded.contains(&x) {
            self.grounded.push(x.clone());
        }
        for s in std::mem::take(&mut self.sub) {
            if !self.grounded.contains(&s) {
                self.grounded.push(s);
            }
        }
        (x, y)
    }

    /// Alg. 5.18 CheckReleasePrevious.
    fn release_previous(&mut self, a: &PlanAction, l: Option<&PlanAction>) {
        let Some(l) = l else { return };
        if l.screw {
            if !a.screw || (a.undo && !self.sub.is_empty()) {
                for arm in 0..self.holding.len() {
                    if self.holding[arm].is_some() {
                        self.release(arm, Some(a));
                    }
                }
            }
        } else if !self.sub.is_empty() {
            if let Some(x) = self.previous_grasped.clone() {
                if a.parent != x {
                    if let Some(arm) = self.holder(&x) {
                        self.release(arm, Some(a));
                    }
                }
            }
        }
    }

    /// Alg. 5.19 IdentifyArms: the acting arm (holding x, else empty, else holding a part not in
    /// contact with x) and the supporting arm (holding y, else another arm).
    fn identify_arms(&self, a: &PlanAction, x: &str, y: &str) -> Result<(usize, usize)> {
        let touching = self.view.contacts.get(&a.snapshot_index);
        let touches = |p: &str, q: &str| {
            let pair = if p < q {
                (p.to_string(), q.to_string())
            } else {
                (q.to_string(), p.to_string())
            };
            touching.is_some_and(|t| t.contains(&pair))
        };
        let acting = self
            .holder(x)
            .or_else(|| self.empty_arm(None))
            .or_else(|| {
                (0..self.holding.len())
                    .find(|&i| self.holding[i].as_deref().is_some_and(|h| !touches(h, x)))
            })
            .ok_or_else(|| {
                Error::Usage(format!(
                    "action {} ({} → {}): no arm is free to take {x} with {} arm(s)",
                    a.index,
                    a.parent,
                    a.child,
                    self.cell.arms.len()
                ))
            })?;
        let support = match self.holder(y) {
            Some(h) => h,
            None => (0..self.holding.len())
                .find(|&i| i != acting)
                .unwrap_or(acting),
        };
        Ok((acting, support))
    }

    /// Alg. 5.20 ExecuteSkill.
    fn execute_skill(
        &mut self,
        a: &PlanAction,
        l: Option<&PlanAction>,
        x: &str,
        y: &str,
        acting: usize,
        support: usize,
    ) -> Result<()> {
        if a.undo && !a.screw {
            return Ok(()); // only screws are undone; disassembly is not needed
        }
        if self.holding[acting].as_deref() != Some(x) {
            self.grasp(acting, x, a)?;
        }
        if self.holding[support].as_deref() != Some(y) && !self.grounded.iter().any(|g| g == y) {
            if support == acting {
                return Err(Error::Usage(format!(
                    "action {} ({} → {}): {y} must be held while {x} is placed, which needs a second arm",
                    a.index, a.parent, a.child
                )));
            }
            self.grasp(support, y, a)?;
        }
        let kind = if a.undo {
            SkillKind::Unscrew
        } else if a.screw {
            SkillKind::Screw
        } else if l.is_some_and(|l| l.undo) {
            SkillKind::Shift
        } else {
            SkillKind::Insert
        };
        self.emit(kind, acting, Some(x), Some(y), Some(a));
        Ok(())
    }

    fn grasp(&mut self, arm: usize, part: &str, a: &PlanAction) -> Result<()> {
        if let Some(held) = &self.holding[arm] {
            return Err(Error::Usage(format!(
                "action {}: the arm {} must take {part} but still holds {held}",
                a.index, self.cell.arms[arm]
            )));
        }
        self.holding[arm] = Some(part.to_string());
        self.emit(SkillKind::Grasp, arm, Some(part), None, Some(a));
        Ok(())
    }

    /// Alg. 5.21 CheckReleaseCurrent.
    fn release_current(&mut self, a: &PlanAction, l: Option<&PlanAction>) {
        let none_empty = self.holding.iter().all(Option::is_some);
        let l_ok = l.is_none_or(|l| !l.undo && !l.screw);
        if none_empty && self.sub.is_empty() && !a.undo && l_ok {
            if let Some(r) = self.previous_support {
                if self.holding[r].is_some() {
                    self.release(r, Some(a));
                }
            }
        }
    }

    /// Alg. 5.15 ExecuteAction.
    fn execute_action(&mut self, a: &PlanAction, l: Option<&PlanAction>, skip: bool) -> Result<()> {
        let (x, y) = self.parent_and_child(a);
        self.release_previous(a, l);
        let (acting, support) = self.identify_arms(a, &x, &y)?;
        if !skip {
            if !a.multi && !self.multi.contains(&a.parent) && !self.multi.contains(&a.child) {
                self.execute_skill(a, l, &x, &y, acting, support)?;
            } else if let Some(m) = &a.common {
                if !self.multi.contains(m) {
                    self.multi.push(m.clone());
                }
                self.emit(
                    SkillKind::MultiContact,
                    acting,
                    Some(&a.child),
                    Some(&a.parent),
                    Some(a),
                );
            }
            self.release_current(a, l);
        }
        self.previous_support = Some(support);
        self.previous_grasped = Some(x);
        Ok(())
    }
}

/// Alg. 5.14 ExecutePlan over the plan in `view`, for `cell`.
pub fn interpret(view: &PlanView, cell: &Cell) -> Result<Vec<Skill>> {
    if cell.arms.is_empty() {
        return Err(Error::Usage("a cell needs at least one arm".into()));
    }
    let mut st = State {
        view,
        cell,
        holding: vec![None; cell.arms.len()],
        grounded: Vec::new(),
        sub: Vec::new(),
        multi: Vec::new(),
        previous_support: None,
        previous_grasped: None,
        skills: Vec::new(),
    };
    let mut last: Option<&PlanAction> = None;
    for a in &view.actions {
        if a.redone && !last.is_some_and(|l| l.undo) {
            // An undo redone at once is a shift (or a re-tightening): skip it (Alg. 5.14 l. 9–10).
            st.execute_action(a, last, true)?;
        } else if a.undo || !a.presat {
            if view.grounded.contains(&a.parent) && !st.grounded.contains(&a.parent) {
                // Alg. 5.16 HandleGrounded: the grounded part starts at the assembly location.
                st.grounded.push(a.parent.clone());
            }
            st.execute_action(a, last, false)?;
        } else {
            st.execute_action(a, last, true)?;
        }
        last = Some(a);
    }
    for arm in 0..st.holding.len() {
        if st.holding[arm].is_some() {
            st.release(arm, None);
        }
    }
    Ok(st.skills)
}
