//! The world state in the store: the `<assembly>/world` graph, the skill files that read and
//! change it, and the execution log.

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use oxigraph::model::vocab::{rdf, rdfs};
use oxigraph::model::{GraphName, Literal, NamedNode, NamedNodeRef, Quad, Term};
use oxigraph::sparql::{QueryResults, SparqlEvaluator};

use super::{Predicted, Record};
use crate::backend::{PartRef, Scene};
use crate::error::{Error, Result};
use crate::interpret::{Skill, SkillKind, SkillSequence};
use crate::store::rows::{boolean, number, solutions, text};
use crate::store::{iri, KnowledgeBase};
use crate::vocab as fa;

const PARTS: &str = include_str!("../../queries/dispatch/parts.rq");
const DELIVERED: &str = include_str!("../../queries/dispatch/delivered.rq");
const SECURED: &str = include_str!("../../queries/rules/secured.rq");
const PLACED: &str = include_str!("../../queries/rules/placed.rq");
const LOST: &str = include_str!("../../queries/skills/lost.effect.ru");
const DISPLACED: &str = include_str!("../../queries/skills/displaced.effect.ru");

/// The precondition (ASK) and effect (UPDATE) of a skill.
fn skill_files(skill: &Skill) -> (&'static str, &'static str, &'static str) {
    if skill.removal {
        return (
            "remove",
            include_str!("../../queries/skills/remove.pre.rq"),
            include_str!("../../queries/skills/remove.effect.ru"),
        );
    }
    match skill.kind {
        SkillKind::Grasp => (
            "grasp",
            include_str!("../../queries/skills/grasp.pre.rq"),
            include_str!("../../queries/skills/grasp.effect.ru"),
        ),
        SkillKind::Insert => (
            "insert",
            include_str!("../../queries/skills/insert.pre.rq"),
            include_str!("../../queries/skills/insert.effect.ru"),
        ),
        SkillKind::Screw => (
            "screw",
            include_str!("../../queries/skills/screw.pre.rq"),
            include_str!("../../queries/skills/screw.effect.ru"),
        ),
        SkillKind::Unscrew => (
            "unscrew",
            include_str!("../../queries/skills/unscrew.pre.rq"),
            include_str!("../../queries/skills/unscrew.effect.ru"),
        ),
        SkillKind::Shift => (
            "shift",
            include_str!("../../queries/skills/shift.pre.rq"),
            include_str!("../../queries/skills/shift.effect.ru"),
        ),
        SkillKind::Release | SkillKind::MultiContact => (
            "release",
            include_str!("../../queries/skills/release.pre.rq"),
            include_str!("../../queries/skills/release.effect.ru"),
        ),
    }
}

/// The world-state graph of one assembly and the names it needs.
pub struct World {
    graph: NamedNode,
    assembly: NamedNode,
    parts: HashMap<String, NamedNode>,
    arms: HashMap<String, NamedNode>,
    /// The starting scene, for the backend.
    pub scene: Scene,
}

fn pose(row: &oxigraph::sparql::QuerySolution, p: &str) -> Result<Option<Isometry3<f64>>> {
    if row.get(&*format!("{p}x")).is_none() {
        return Ok(None);
    }
    let v = |s: &str| number::<f64>(row, &format!("{p}{s}"));
    let q =
        UnitQuaternion::from_quaternion(Quaternion::new(v("qw")?, v("qx")?, v("qy")?, v("qz")?));
    Ok(Some(Isometry3::from_parts(
        Translation3::new(v("x")?, v("y")?, v("z")?),
        q,
    )))
}

impl World {
    /// Sets up the world graph of `assembly` for running `seq`: grounded parts placed, delivered
    /// parts attached, arms empty.
    pub fn start(kb: &KnowledgeBase, assembly: &NamedNode, seq: &SkillSequence) -> Result<World> {
        let graph = iri::child_of(assembly, "world");
        let mut parts = HashMap::new();
        let mut scene = Scene {
            arms: seq.cell.arms.clone(),
            parts: Vec::new(),
            placed: Default::default(),
            attached: Default::default(),
        };
        for row in solutions(kb.query_graph(PARTS, assembly)?)? {
            let name = text(&row, "name")?.to_string();
            let final_pose = pose(&row, "f")?.unwrap_or_else(Isometry3::identity);
            if boolean(&row, "grounded")? {
                scene.placed.insert(name.clone());
            }
            scene.parts.push(PartRef {
                name: name.clone(),
                final_pose,
                initial_pose: pose(&row, "i")?.unwrap_or(final_pose),
                grasp: pose(&row, "g")?.unwrap_or_else(Isometry3::identity),
                center_of_mass: nalgebra::Point3::new(
                    number::<f64>(&row, "cx")?,
                    number::<f64>(&row, "cy")?,
                    number::<f64>(&row, "cz")?,
                ),
            });
            parts.insert(name, crate::store::rows::iri(&row, "part")?);
        }
        for row in solutions(kb.query_graph(DELIVERED, assembly)?)? {
            scene.attached.insert((
                text(&row, "child")?.to_string(),
                text(&row, "parent")?.to_string(),
            ));
        }
        let arms = seq
            .cell
            .arms
            .iter()
            .map(|a| (a.clone(), seq.arm_iri(assembly, a)))
            .collect();
        let world = World {
            graph,
            assembly: assembly.clone(),
            parts,
            arms,
            scene,
        };
        let g = GraphName::NamedNode(world.graph.clone());
        let mut quads = Vec::new();
        for p in &world.scene.placed {
            quads.push(Quad::new(
                world.parts[p].clone(),
                fa::IS_PLACED.into_owned(),
                Literal::from(true),
                g.clone(),
            ));
        }
        for (c, p) in &world.scene.attached {
            quads.push(Quad::new(
                world.parts[c].clone(),
                fa::ATTACHED_TO.into_owned(),
                world.parts[p].clone(),
                g.clone(),
            ));
        }
        kb.write_graph(&world.graph, &quads, true)?;
        let all: Vec<NamedNode> = world.parts.values().cloned().collect();
        world.derive(kb, &all)?;
        Ok(world)
    }

    /// The skill's terms by variable name: world, asm, arm, target (the moved part), other.
    fn terms(&self, skill: &Skill) -> Result<Vec<(&'static str, Option<String>)>> {
        let part = |n: Option<&str>| -> Result<Option<String>> {
            n.map(|n| {
                self.parts.get(n).map(|p| p.to_string()).ok_or_else(|| {
                    Error::Store(format!("skill {} names unknown part `{n}`", skill.index))
                })
            })
            .transpose()
        };
        let arm_name = skill.arm_name.clone().unwrap_or_default();
        let arm = self.arms.get(&arm_name).ok_or_else(|| {
            Error::Store(format!(
                "skill {} names unknown arm `{arm_name}`",
                skill.index
            ))
        })?;
        Ok(vec![
            ("world", Some(self.graph.to_string())),
            ("asm", Some(self.assembly.to_string())),
            ("arm", Some(arm.to_string())),
            ("target", part(skill.moved())?),
            ("other", part(skill.onto())?),
        ])
    }

    /// `None` if the skill may run now; else the precondition that fails.
    pub fn precondition(&self, kb: &KnowledgeBase, skill: &Skill) -> Result<Option<String>> {
        let (name, pre, _) = skill_files(skill);
        let q = bind(pre, &self.terms(skill)?);
        match kb.query(&q)? {
            QueryResults::Boolean(true) => Ok(None),
            QueryResults::Boolean(false) => {
                let why: Vec<&str> = pre
                    .lines()
                    .take_while(|l| l.starts_with('#'))
                    .map(|l| l.trim_start_matches('#').trim())
                    .collect();
                Ok(Some(format!(
                    "precondition queries/skills/{name}.pre.rq does not hold ({})",
                    why.join(" ")
                )))
            }
            _ => Err(Error::Sparql(format!(
                "queries/skills/{name}.pre.rq is not an ASK query"
            ))),
        }
    }

    /// Applies the skill's effect and re-derives the rule facts.
    pub fn apply_effect(&self, kb: &KnowledgeBase, skill: &Skill) -> Result<()> {
        let (name, _, effect) = skill_files(skill);
        self.update(kb, skill, name, effect)?;
        let moved: Vec<NamedNode> = skill
            .moved()
            .and_then(|p| self.parts.get(p))
            .cloned()
            .into_iter()
            .collect();
        self.derive(kb, &moved)
    }

    /// Records that the part Release `skill` let go of did not stay there
    /// (`queries/skills/lost.effect.ru`): no longer in place or attached.
    pub fn lost(&self, kb: &KnowledgeBase, skill: &Skill) -> Result<()> {
        self.update(kb, skill, "lost", LOST)
    }

    /// Records that the part insertion `again` put in place was pushed out of it since, its
    /// arm still holding it (`queries/skills/displaced.effect.ru`): `again` may run again.
    pub fn displaced(&self, kb: &KnowledgeBase, again: &Skill) -> Result<()> {
        self.update(kb, again, "displaced", DISPLACED)
    }

    /// Runs the update `queries/skills/{name}.effect.ru` (`text`) bound to `skill`'s terms.
    fn update(&self, kb: &KnowledgeBase, skill: &Skill, name: &str, text: &str) -> Result<()> {
        let u = bind(text, &self.terms(skill)?);
        let failed = |e: &dyn std::fmt::Display| {
            Error::Sparql(format!("queries/skills/{name}.effect.ru: {e}"))
        };
        SparqlEvaluator::new()
            .parse_update(&u)
            .map_err(|e| failed(&e))?
            .on_store(kb.store())
            .execute()
            .map_err(|e| failed(&e))
    }

    /// Re-runs the rules for the parts a skill changed: `queries/rules/placed.rq` from them
    /// outwards until nothing new is placed, and `queries/rules/secured.rq` for them.
    fn derive(&self, kb: &KnowledgeBase, changed: &[NamedNode]) -> Result<()> {
        let g = GraphName::NamedNode(self.graph.clone());
        let list = |nodes: &[NamedNode]| {
            nodes
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut frontier: Vec<NamedNode> = changed.to_vec();
        let mut touched: Vec<NamedNode> = changed.to_vec();
        while !frontier.is_empty() {
            let q = PLACED.replace("$FROM", &list(&frontier));
            let placed = self.run_rule(kb, &q, "placed")?;
            frontier = placed
                .iter()
                .filter_map(|t| match &t.subject {
                    oxigraph::model::NamedOrBlankNode::NamedNode(n) => Some(n.clone()),
                    _ => None,
                })
                .collect();
            touched.extend(frontier.iter().cloned());
            let mut tx = kb.store().start_transaction()?;
            for t in placed {
                tx.insert(&t.in_graph(g.clone()));
            }
            tx.commit()?;
        }
        if touched.is_empty() {
            return Ok(());
        }
        let derived = self.run_rule(kb, &SECURED.replace("$PARTS", &list(&touched)), "secured")?;
        let mut tx = kb.store().start_transaction()?;
        for part in &touched {
            let old: Vec<Quad> = tx
                .quads_for_pattern(
                    Some(part.as_ref().into()),
                    Some(fa::IS_SECURED),
                    None,
                    Some(g.as_ref()),
                )
                .collect::<std::result::Result<_, _>>()?;
            for q in &old {
                tx.remove(q);
            }
        }
        for t in derived {
            tx.insert(&t.in_graph(g.clone()));
        }
        tx.commit()?;
        Ok(())
    }

    fn run_rule(
        &self,
        kb: &KnowledgeBase,
        rule: &str,
        name: &str,
    ) -> Result<Vec<oxigraph::model::Triple>> {
        let q = bind(rule, &[("world", Some(self.graph.to_string()))]);
        match kb.query_graph(&q, &self.assembly)? {
            QueryResults::Graph(t) => t
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| Error::Sparql(e.to_string())),
            _ => Err(Error::Sparql(format!(
                "queries/rules/{name}.rq is not a CONSTRUCT query"
            ))),
        }
    }

    fn name_of(&self) -> HashMap<&str, &str> {
        self.parts
            .iter()
            .map(|(n, i)| (i.as_str(), n.as_str()))
            .chain(self.arms.iter().map(|(n, i)| (i.as_str(), n.as_str())))
            .collect()
    }

    /// The world graph's facts as (fact, a, b) by name, sorted; `about` limits them to facts
    /// whose subject is one of those IRIs (the parts a skill touched).
    fn state_rows(
        &self,
        kb: &KnowledgeBase,
        about: Option<&[NamedNode]>,
    ) -> Result<Vec<(String, String, String)>> {
        let g = GraphName::NamedNode(self.graph.clone());
        let names = self.name_of();
        let name = |t: &Term| match t {
            Term::NamedNode(n) => names.get(n.as_str()).map(|s| s.to_string()),
            _ => None,
        };
        let facts = [
            (fa::HOLDS, "holds"),
            (fa::ATTACHED_TO, "attached"),
            (fa::IS_PLACED, "placed"),
            (fa::IS_SECURED, "secured"),
            (fa::IS_LOOSENED, "loosened"),
        ];
        let subjects: Vec<Option<&NamedNode>> = match about {
            Some(list) => list.iter().map(Some).collect(),
            None => vec![None],
        };
        let mut rows = Vec::new();
        for (predicate, fact) in facts {
            // Arms' holdings are always read: there are few, and every skill may change them.
            let all = predicate == fa::HOLDS;
            for subject in if all { vec![None] } else { subjects.clone() } {
                let quads = kb.store().quads_for_pattern(
                    subject.map(|s| s.as_ref().into()),
                    Some(predicate),
                    None,
                    Some(g.as_ref()),
                );
                for q in quads {
                    let q = q?;
                    let Some(a) = name(&q.subject.clone().into()) else {
                        continue;
                    };
                    rows.push((fact.to_string(), a, name(&q.object).unwrap_or_default()));
                }
            }
        }
        rows.sort();
        rows.dedup();
        Ok(rows)
    }

    /// What the skill files predict about the arms and the parts `about` (names), in the
    /// backend's terms.
    pub fn predicted(&self, kb: &KnowledgeBase, about: &[&str]) -> Result<Predicted> {
        let iris: Vec<NamedNode> = about
            .iter()
            .filter_map(|p| self.parts.get(*p).cloned())
            .collect();
        let mut p = Predicted {
            holding: self.scene.arms.iter().map(|a| (a.clone(), None)).collect(),
            about: about.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        };
        for (fact, a, b) in self.state_rows(kb, Some(&iris))? {
            match fact.as_str() {
                "holds" => {
                    p.holding.insert(a, Some(b));
                }
                "placed" => {
                    p.placed.insert(a);
                }
                "attached" => {
                    p.attached.insert((a, b));
                }
                _ => {}
            }
        }
        Ok(p)
    }

    /// The parts attached to part `part` (by name): what was put onto it.
    pub fn attached_to(&self, kb: &KnowledgeBase, part: &str) -> Result<Vec<String>> {
        let Some(iri) = self.parts.get(part) else {
            return Ok(Vec::new());
        };
        let names = self.name_of();
        let g = GraphName::NamedNode(self.graph.clone());
        let mut out = Vec::new();
        for q in kb.store().quads_for_pattern(
            None,
            Some(fa::ATTACHED_TO),
            Some(iri.as_ref().into()),
            Some(g.as_ref()),
        ) {
            if let oxigraph::model::NamedOrBlankNode::NamedNode(n) = q?.subject {
                out.extend(names.get(n.as_str()).map(|s| s.to_string()));
            }
        }
        out.sort();
        Ok(out)
    }

    /// The world state as sentences, for failure reports.
    pub fn facts(&self, kb: &KnowledgeBase) -> Result<Vec<String>> {
        Ok(self
            .state_rows(kb, None)?
            .into_iter()
            .map(|(f, a, b)| match f.as_str() {
                "holds" => format!("{a} holds {b}"),
                "attached" => format!("{a} is attached to {b}"),
                other => format!("{a} is {other}"),
            })
            .collect())
    }

    /// Writes the execution log into the assembly graph, replacing an earlier one.
    pub fn log(
        &self,
        kb: &KnowledgeBase,
        assembly: &NamedNode,
        seq: &SkillSequence,
        records: &[Record],
        backend: &str,
    ) -> Result<()> {
        let g = GraphName::NamedNode(assembly.clone());
        let quad = |s: &NamedNode, p: NamedNodeRef<'_>, o: Term| {
            Quad::new(s.clone(), p.into_owned(), o, g.clone())
        };
        let mut tx = kb.store().start_transaction()?;
        let old: Vec<Quad> = tx
            .quads_for_pattern(
                None,
                Some(rdf::TYPE),
                Some(fa::EXECUTION_RECORD.into()),
                Some(g.as_ref()),
            )
            .collect::<std::result::Result<_, _>>()?;
        for r in old {
            let theirs: Vec<Quad> = tx
                .quads_for_pattern(Some(r.subject.as_ref()), None, None, Some(g.as_ref()))
                .collect::<std::result::Result<_, _>>()?;
            for q in &theirs {
                tx.remove(q);
            }
        }
        // Numbered by position: a retried skill has several records.
        for (position, r) in records.iter().enumerate() {
            let n = iri::child_of(assembly, &format!("execution/{}", position + 1));
            tx.insert(&quad(
                &n,
                rdf::TYPE,
                fa::EXECUTION_RECORD.into_owned().into(),
            ));
            tx.insert(&quad(
                &n,
                rdf::TYPE,
                NamedNodeRef::new_unchecked("http://www.w3.org/2002/07/owl#NamedIndividual")
                    .into_owned()
                    .into(),
            ));
            tx.insert(&quad(
                &n,
                rdfs::LABEL,
                Literal::new_simple_literal(format!("{} {} {}", r.index, r.kind.name(), r.arm))
                    .into(),
            ));
            tx.insert(&quad(
                &n,
                fa::LOGGED_SKILL,
                seq.skill_iri(assembly, r.index).into(),
            ));
            if let Some(arm) = self.arms.get(&r.arm) {
                tx.insert(&quad(&n, fa::ACTING_ARM, arm.clone().into()));
            }
            tx.insert(&quad(&n, fa::START_TIME, Literal::from(r.start).into()));
            tx.insert(&quad(&n, fa::END_TIME, Literal::from(r.end).into()));
            tx.insert(&quad(
                &n,
                fa::OUTCOME,
                Literal::new_simple_literal(&r.outcome).into(),
            ));
            tx.insert(&quad(
                &n,
                fa::BACKEND_NAME,
                Literal::new_simple_literal(backend).into(),
            ));
            if let Some((position, angle)) = r.pose_error {
                tx.insert(&quad(
                    &n,
                    fa::POSITION_ERROR,
                    Literal::from(position).into(),
                ));
                tx.insert(&quad(&n, fa::ANGLE_ERROR, Literal::from(angle).into()));
            }
        }
        tx.commit()?;
        Ok(())
    }
}

/// Pre-binds a skill or rule file: drops its `VALUES … { $BINDINGS }` / `{ $WORLD }` line and
/// writes the given terms in place of their variables, so that the store evaluates the patterns
/// with constants (an index lookup) instead of joining a VALUES table late. A variable without a
/// term (`None`) stays free, like UNDEF. The files remain runnable SPARQL with their VALUES line.
fn bind(template: &str, terms: &[(&str, Option<String>)]) -> String {
    let mut out = String::with_capacity(template.len());
    for line in template.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("VALUES") && (line.contains("$BINDINGS") || line.contains("$WORLD"))
        {
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    let mut result = String::with_capacity(out.len());
    let mut rest = out.as_str();
    while let Some(i) = rest.find('?') {
        result.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let len = after
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        let name = &after[..len];
        match terms.iter().find(|(v, _)| *v == name) {
            Some((_, Some(term))) => result.push_str(term),
            _ => {
                result.push('?');
                result.push_str(name);
            }
        }
        rest = &after[len..];
    }
    result.push_str(rest);
    result
}
