//! The symbolic backend: applies every skill's effect exactly, in plain Rust.
//!
//! It is an independent implementation of the effects that `queries/skills/*.ru` describe, so
//! the dispatcher's comparison of predicted and observed state is a real cross-check. Durations
//! are nominal (a few seconds per skill) so that logs have plausible times.

use std::collections::{BTreeMap, BTreeSet};

use super::{Command, ExecutionBackend, Failure, Observation, Scene};
use crate::interpret::SkillKind;

/// Exact, instantaneous-in-effect execution.
#[derive(Debug, Clone, Default)]
pub struct SymbolicBackend {
    holding: BTreeMap<String, Option<String>>,
    placed: BTreeSet<String>,
    attached: BTreeSet<(String, String)>,
}

impl SymbolicBackend {
    /// A backend with an empty scene; call `reset` first.
    pub fn new() -> Self {
        Self::default()
    }

    /// A part attached, through other parts, to a placed part is in place too.
    fn settle(&mut self) {
        loop {
            let more: Vec<String> = self
                .attached
                .iter()
                .flat_map(|(a, b)| [(a, b), (b, a)])
                .filter(|(a, b)| self.placed.contains(*b) && !self.placed.contains(*a))
                .map(|(a, _)| a.clone())
                .collect();
            if more.is_empty() {
                return;
            }
            self.placed.extend(more);
        }
    }

    fn observe(&self, duration: f64) -> Observation {
        Observation {
            holding: self.holding.clone(),
            placed: self.placed.clone(),
            attached: self.attached.clone(),
            duration,
            poses: BTreeMap::new(),
            pose_error: None,
            released: None,
        }
    }
}

/// Nominal seconds per skill, after the thesis's simulated UR5 motions.
fn nominal_duration(kind: SkillKind) -> f64 {
    match kind {
        SkillKind::Grasp => 4.0,
        SkillKind::Insert | SkillKind::Shift => 3.0,
        SkillKind::Screw => 6.0,
        SkillKind::Unscrew => 2.0,
        SkillKind::Release => 2.0,
        SkillKind::MultiContact => 0.0,
    }
}

impl ExecutionBackend for SymbolicBackend {
    fn name(&self) -> &str {
        "symbolic"
    }

    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.holding = scene.arms.iter().map(|a| (a.clone(), None)).collect();
        self.placed = scene.placed.clone();
        self.attached = scene.attached.clone();
        self.settle();
        Ok(())
    }

    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        let slot = self
            .holding
            .get_mut(&c.arm)
            .ok_or_else(|| Failure::Invalid(format!("no arm `{}`", c.arm)))?;
        let target = || {
            c.part
                .clone()
                .ok_or_else(|| Failure::Invalid(format!("{} needs a target", c.kind.name())))
        };
        match c.kind {
            SkillKind::Grasp => *slot = Some(target()?),
            SkillKind::Release => {
                if let (true, Some(t)) = (c.removal, slot.take()) {
                    // Back on the table: off the assembly.
                    self.placed.remove(&t);
                    self.attached.retain(|(a, _)| *a != t);
                }
                *slot = None;
            }
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift => {
                let t = target()?;
                if slot.as_deref() != Some(t.as_str()) {
                    return Err(Failure::Invalid(format!("{} does not hold {t}", c.arm)));
                }
                // Placed only onto a placed part: one put on a subassembly held in the air is
                // placed with it when it goes in (`settle`).
                if c.onto.as_ref().is_none_or(|o| self.placed.contains(o)) {
                    self.placed.insert(t.clone());
                }
                if let Some(o) = &c.onto {
                    self.attached.insert((t, o.clone()));
                }
                if c.kind == SkillKind::Screw {
                    *slot = None; // the screw skill lets go of the screw once it is tight
                }
            }
            SkillKind::Unscrew | SkillKind::MultiContact => {}
        }
        self.settle();
        Ok(self.observe(nominal_duration(c.kind)))
    }
}
