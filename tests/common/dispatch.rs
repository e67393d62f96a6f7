//! Shared by the dispatcher's test files: thesis fixtures imported and planned, hand-written
//! skill lists, and a symbolic backend with a hook (a fault a physics backend would show).
#![allow(dead_code)]

use std::path::Path;

use flexasm::backend::{Command, ExecutionBackend, Failure, Observation, Scene, SymbolicBackend};
use flexasm::import::import_path;
use flexasm::interpret::{Cell, Skill, SkillKind, SkillSequence};
use flexasm::KnowledgeBase;

pub fn switch() -> (KnowledgeBase, oxigraph::model::NamedNode) {
    planned("switch")
}

/// A thesis fixture imported and planned.
pub fn planned(fixture: &str) -> (KnowledgeBase, oxigraph::model::NamedNode) {
    let kb = KnowledgeBase::new().unwrap();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fixtures/thesis/{fixture}.json"));
    let s = import_path(&kb, &path, false).unwrap();
    let g = kb.resolve_assembly(&s.graph).unwrap();
    flexasm::plan::plan_assembly(&kb, &g).unwrap();
    (kb, g)
}

/// A skill moving `moved` (onto `onto`), written in the thesis's Target/Other columns.
pub fn skill(
    index: usize,
    kind: SkillKind,
    arm: usize,
    moved: Option<&str>,
    onto: Option<&str>,
) -> Skill {
    let cell = Cell::with_arms(2);
    let (target, other) = match onto {
        Some(o) => (Some(o), moved),
        None => (moved, None),
    };
    Skill {
        index,
        kind,
        arm: Some(arm),
        arm_name: Some(cell.arms[arm].clone()),
        target: target.map(str::to_string),
        other: other.map(str::to_string),
        action: Some(1),
        label: Some("1".into()),
        snapshot: Some("1".into()),
        removal: false,
    }
}

pub fn sequence(skills: Vec<Skill>) -> SkillSequence {
    SkillSequence {
        cell: Cell::with_arms(2),
        skills,
    }
}

pub fn good() -> SkillSequence {
    sequence(vec![
        skill(1, SkillKind::Grasp, 0, Some("Baton:1"), None),
        skill(2, SkillKind::Insert, 0, Some("Baton:1"), Some("Case:1")),
        skill(3, SkillKind::Grasp, 1, Some("Pin:1"), None),
        skill(4, SkillKind::Insert, 1, Some("Pin:1"), Some("Baton:1")),
        skill(5, SkillKind::Release, 1, Some("Pin:1"), None),
        skill(6, SkillKind::Release, 0, Some("Baton:1"), None),
    ])
}

/// The symbolic backend, each command executed through `hook` (a fault a physics backend
/// would show).
pub struct Hooked<F>(pub SymbolicBackend, pub F);

pub type Execute = fn(&Command, &mut SymbolicBackend) -> Result<Observation, Failure>;

impl<F: FnMut(&Command, &mut SymbolicBackend) -> Result<Observation, Failure>> ExecutionBackend
    for Hooked<F>
{
    fn name(&self) -> &str {
        "hooked"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.0.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        (self.1)(c, &mut self.0)
    }
}
