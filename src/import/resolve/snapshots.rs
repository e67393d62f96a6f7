//! Resolving the snapshot list: full lists or changes from an earlier snapshot.

use std::collections::{HashMap, HashSet};

use super::Resolver;
use crate::import::document::{Document, PlanStrategy, SnapshotDoc};
use crate::model;

impl Resolver {
    pub(super) fn snapshots(
        &mut self,
        doc: &Document,
        parts: &[model::Part],
        relations: &[Option<model::Relation>],
        part_index: &HashMap<String, usize>,
        relation_index: &HashMap<String, usize>,
    ) -> Vec<model::Snapshot> {
        if doc.snapshots.is_empty() {
            // Sec. 5.1.2.2: every assembly needs at least one snapshot; without a list the whole
            // model is that snapshot.
            let s = model::Snapshot {
                name: "1".into(),
                parts: (0..parts.len()).collect(),
                relations: (0..relations.len()).collect(),
            };
            self.check_snapshot("", &s, doc.plan_strategy, parts, relations);
            return vec![s];
        }
        let mut out: Vec<model::Snapshot> = Vec::new();
        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (i, sd) in doc.snapshots.iter().enumerate() {
            let path = format!("snapshots[{i}]");
            if sd.name.trim().is_empty() {
                self.fail(
                    format!("{path}.name"),
                    "snapshot name is empty",
                    "name the snapshot",
                );
            } else if let Some(first) = by_name.get(sd.name.as_str()) {
                self.fail(
                    format!("{path}.name"),
                    format!(
                        "duplicate snapshot name `{}` (first at snapshots[{first}])",
                        sd.name
                    ),
                    "give every snapshot a unique name",
                );
            }
            let s = self.snapshot(&path, sd, &out, &by_name, part_index, relation_index);
            self.check_snapshot(&path, &s, doc.plan_strategy, parts, relations);
            by_name.entry(sd.name.as_str()).or_insert(i);
            out.push(s);
        }
        out
    }

    fn snapshot(
        &mut self,
        path: &str,
        sd: &SnapshotDoc,
        earlier: &[model::Snapshot],
        by_name: &HashMap<&str, usize>,
        part_index: &HashMap<String, usize>,
        relation_index: &HashMap<String, usize>,
    ) -> model::Snapshot {
        let has_changes = !(sd.add_parts.is_empty()
            && sd.remove_parts.is_empty()
            && sd.add_relations.is_empty()
            && sd.remove_relations.is_empty());
        let (mut part_list, mut relation_list) = match &sd.extends {
            Some(base) => {
                if sd.parts.is_some() || sd.relations.is_some() {
                    self.fail(
                        path,
                        "gives full `parts`/`relations` lists and `extends`",
                        "either list everything, or extend an earlier snapshot with add_*/remove_*",
                    );
                }
                match by_name.get(base.as_str()) {
                    Some(&k) => (earlier[k].parts.clone(), earlier[k].relations.clone()),
                    None => {
                        self.fail(
                            format!("{path}.extends"),
                            format!("no earlier snapshot named `{base}`"),
                            "name a snapshot listed before this one",
                        );
                        (Vec::new(), Vec::new())
                    }
                }
            }
            None => {
                if has_changes {
                    self.fail(
                        path,
                        "gives add_*/remove_* lists without `extends`",
                        "add `extends` with the name of an earlier snapshot, or give full lists",
                    );
                }
                if sd.parts.is_none() {
                    self.fail(
                        format!("{path}.parts"),
                        "the snapshot lists no parts",
                        "give `parts` (and `relations`), or `extends` an earlier snapshot",
                    );
                }
                let parts = self.names(
                    &format!("{path}.parts"),
                    sd.parts.as_deref().unwrap_or(&[]),
                    part_index,
                    "part",
                );
                let relations = self.names(
                    &format!("{path}.relations"),
                    sd.relations.as_deref().unwrap_or(&[]),
                    relation_index,
                    "relation",
                );
                (parts, relations)
            }
        };
        self.apply(
            path,
            "parts",
            &mut part_list,
            &sd.add_parts,
            &sd.remove_parts,
            part_index,
        );
        self.apply(
            path,
            "relations",
            &mut relation_list,
            &sd.add_relations,
            &sd.remove_relations,
            relation_index,
        );
        model::Snapshot {
            name: sd.name.clone(),
            parts: part_list,
            relations: relation_list,
        }
    }

    /// Resolves a list of names, reporting unknown and repeated ones.
    fn names(
        &mut self,
        path: &str,
        names: &[String],
        index: &HashMap<String, usize>,
        what: &str,
    ) -> Vec<usize> {
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        for (k, n) in names.iter().enumerate() {
            match index.get(n) {
                Some(&i) if !seen.insert(i) => self.fail(
                    format!("{path}[{k}]"),
                    format!("{what} `{n}` is listed twice"),
                    "list it once",
                ),
                Some(&i) => out.push(i),
                None => self.fail(
                    format!("{path}[{k}]"),
                    format!("no {what} named `{n}`"),
                    format!("name a {what} of the document's `{what}s` list"),
                ),
            }
        }
        out
    }

    fn apply(
        &mut self,
        path: &str,
        what: &str,
        list: &mut Vec<usize>,
        add: &[String],
        remove: &[String],
        index: &HashMap<String, usize>,
    ) {
        let singular = what.trim_end_matches('s');
        let removed = self.names(&format!("{path}.remove_{what}"), remove, index, singular);
        let present: HashSet<usize> = list.iter().copied().collect();
        for &i in &removed {
            if !present.contains(&i) {
                self.fail(
                    format!("{path}.remove_{what}"),
                    format!(
                        "removes {singular} `{}` that the extended snapshot lacks",
                        name_of(index, i)
                    ),
                    "remove only what the extended snapshot has",
                );
            }
        }
        let removed: HashSet<usize> = removed.into_iter().collect();
        list.retain(|i| !removed.contains(i));
        let mut present: HashSet<usize> = list.iter().copied().collect();
        for i in self.names(&format!("{path}.add_{what}"), add, index, singular) {
            if !present.insert(i) {
                self.fail(
                    format!("{path}.add_{what}"),
                    format!(
                        "adds {singular} `{}` that the snapshot already has",
                        name_of(index, i)
                    ),
                    "add only what is new in this snapshot",
                );
            } else {
                list.push(i);
            }
        }
    }

    fn check_snapshot(
        &mut self,
        path: &str,
        s: &model::Snapshot,
        strategy: PlanStrategy,
        parts: &[model::Part],
        relations: &[Option<model::Relation>],
    ) {
        let label = if path.is_empty() { "snapshots" } else { path };
        let present: HashSet<usize> = s.parts.iter().copied().collect();
        for &ri in &s.relations {
            let Some(r) = &relations[ri] else { continue };
            for (role, p) in [("child", r.child), ("parent", r.parent)] {
                if !present.contains(&p) {
                    self.fail(
                        label,
                        format!(
                            "relation `{}` is active but its {role} `{}` is not in snapshot `{}`",
                            r.name, parts[p].name, s.name
                        ),
                        format!(
                            "add `{}` to the snapshot's parts or remove the relation",
                            parts[p].name
                        ),
                    );
                }
            }
        }
        let grounded: Vec<&str> = s
            .parts
            .iter()
            .filter(|&&p| parts[p].grounded)
            .map(|&p| parts[p].name.as_str())
            .collect();
        match (grounded.len(), strategy) {
            (0, _) => self.fail_rule(
                crate::lint::GROUNDED,
                label,
                format!("snapshot `{}` has no grounded part", s.name),
                "mark the part the assembly starts from with \"grounded\": true and include it",
            ),
            (1, _) | (_, PlanStrategy::BlockWorld) => {}
            (_, PlanStrategy::General) => self.fail_rule(
                crate::lint::GROUNDED,
                label,
                format!(
                    "snapshot `{}` has {} grounded parts ({})",
                    s.name,
                    grounded.len(),
                    grounded.join(", ")
                ),
                "keep exactly one grounded part (Sec. 5.1.1.1), or set \"plan_strategy\": \"block-world\"",
            ),
        }
    }
}

fn name_of(index: &HashMap<String, usize>, i: usize) -> &str {
    index
        .iter()
        .find(|(_, v)| **v == i)
        .map(|(k, _)| k.as_str())
        .unwrap_or("?")
}
