//! The parts and relations of a generated `assembly/1` document, each with the snapshot that
//! adds it (and, for a relation, the one that removes it): what the planner's generated test
//! assemblies (common/plan_gen.rs) and the planner benchmark (benches/plan.rs) are built from.
//! All parts are axis-aligned boxes, so a surface point in a part frame is its world point
//! minus the part's centre. Included by path:
//!
//! ```ignore
//! #[path = "common/plan_doc.rs"]
//! mod plan_doc;
//! ```
#![allow(dead_code)]

use std::collections::HashMap;

use serde_json::{json, Value};

/// The grounded base plate every generated assembly stands on.
pub const BASE: &str = "Base:1";

/// A document under construction.
pub struct Doc {
    /// Parts (JSON), each with the snapshot that adds it; the base is not among them.
    pub parts: Vec<(Value, usize)>,
    /// Relations (JSON), each with the snapshot that adds it and the one that removes it.
    pub relations: Vec<(Value, usize, Option<usize>)>,
    centres: HashMap<String, [f64; 3]>,
    counters: HashMap<String, usize>,
    /// Give every relation without an explicit offset a distinct one (geometric + k·1e-4 mm).
    distinct: bool,
    /// Give every part a grasp pose at the middle of its top face.
    grasps: bool,
}

impl Doc {
    /// An empty document on a base centred at (0, 0, 5).
    pub fn new(distinct: bool, grasps: bool) -> Doc {
        let mut centres = HashMap::new();
        centres.insert(BASE.to_string(), [0.0, 0.0, 5.0]);
        Doc {
            parts: Vec::new(),
            relations: Vec::new(),
            centres,
            counters: HashMap::new(),
            distinct,
            grasps,
        }
    }

    fn count(&mut self, key: &str) -> usize {
        let c = self.counters.entry(key.to_string()).or_insert(0);
        *c += 1;
        *c
    }

    /// A box part of `component` (numbered on), added in `snapshot`; its name.
    pub fn part(
        &mut self,
        component: &str,
        centre: [f64; 3],
        size: [f64; 3],
        snapshot: usize,
    ) -> String {
        let name = format!("{component}:{}", self.count(component));
        let part = if self.grasps {
            json!({"name": name, "pose": {"position": centre},
                   "grasp": {"position": [0, 0, size[2] / 2.0]},
                   "shape": {"box": {"size": size}}})
        } else {
            json!({"name": name, "pose": {"position": centre},
                   "shape": {"box": {"size": size}}})
        };
        self.parts.push((part, snapshot));
        self.centres.insert(name.clone(), centre);
        name
    }

    /// `world` in the frame of `part`.
    pub fn local(&self, part: &str, world: [f64; 3]) -> [f64; 3] {
        let c = self.centres[part];
        [world[0] - c[0], world[1] - c[1], world[2] - c[2]]
    }

    /// A relation (`mate`, `insert` or `rigid`; `suffix` ends its name), surfaces as (point,
    /// normal) in world coordinates, added in snapshot `added` and removed in `removed`.
    /// `distance` is an explicit offset that overrides the geometric one; its name.
    #[allow(clippy::too_many_arguments)]
    pub fn relation(
        &mut self,
        kind: &str,
        suffix: &str,
        parent: &str,
        child: &str,
        parent_surface: ([f64; 3], [f64; 3]),
        child_surface: ([f64; 3], [f64; 3]),
        distance: Option<f64>,
        added: usize,
        removed: Option<usize>,
    ) -> String {
        let type_name = match kind {
            "mate" => "Mate",
            "insert" => "Insert",
            _ => "Rigid",
        };
        let name = format!("{type_name}:{}{suffix}", self.count(type_name));
        let mut r = json!({"name": name, "type": kind, "parent": parent, "child": child,
            "parent_surface": {"point": self.local(parent, parent_surface.0), "normal": parent_surface.1},
            "child_surface": {"point": self.local(child, child_surface.0), "normal": child_surface.1}});
        let geometric = {
            let (a, b) = (parent_surface.0, child_surface.0);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        if let Some(d) = distance {
            r["distance"] = json!(d);
        } else if self.distinct {
            r["distance"] = json!(geometric + (self.relations.len() + 1) as f64 * 1e-4);
        }
        self.relations.push((r, added, removed));
        name
    }

    /// A screw (a 4 × 4 × 10 mm box) standing in `plate` at (x, y), the plate's top at `top`:
    /// its tip 6 mm deep when tightened (the offset), its head 4 mm above; added in snapshot
    /// `added`. With `tighten`, it is delivered 3 mm deep (explicit, the final pose no longer
    /// shows it: a pre-satisfied relation) and tightened in that snapshot, as the BDU's set
    /// screws. Its name.
    pub fn screw_in(
        &mut self,
        plate: &str,
        [x, y, top]: [f64; 3],
        added: usize,
        tighten: Option<usize>,
    ) -> String {
        let s = self.part("Screw", [x, y, top - 1.0], [4.0, 4.0, 10.0], added);
        let hole = ([x, y, top], [0.0, 0.0, 1.0]);
        let tip = ([x, y, top - 6.0], [0.0, 0.0, -1.0]);
        if let Some(t) = tighten {
            let (depth, removed) = (Some(3.0), Some(t));
            self.relation(
                "rigid", "_PRESAT", plate, &s, hole, tip, depth, added, removed,
            );
        }
        let tightened = tighten.unwrap_or(added);
        self.relation("rigid", "", plate, &s, hole, tip, None, tightened, None);
        s
    }

    /// A face-to-face mate of `child` (bottom face) on `parent` (top face at `z`), at (x, y).
    pub fn mate_on(&mut self, parent: &str, child: &str, x: f64, y: f64, z: f64, added: usize) {
        let (up, down) = ([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]);
        self.relation(
            "mate",
            "",
            parent,
            child,
            ([x, y, z], up),
            ([x, y, z], down),
            None,
            added,
            None,
        );
    }

    /// The names of the parts snapshot `s` adds.
    pub fn parts_added(&self, s: usize) -> Vec<Value> {
        (self.parts.iter())
            .filter(|(_, a)| *a == s)
            .map(|(p, _)| p["name"].clone())
            .collect()
    }

    /// The names of the relations snapshot `s` adds.
    pub fn relations_added(&self, s: usize) -> Vec<Value> {
        (self.relations.iter())
            .filter(|(_, a, _)| *a == s)
            .map(|(r, _, _)| r["name"].clone())
            .collect()
    }

    /// The names of the relations snapshot `s` removes.
    pub fn relations_removed(&self, s: usize) -> Vec<Value> {
        (self.relations.iter())
            .filter(|(_, _, r)| *r == Some(s))
            .map(|(r, _, _)| r["name"].clone())
            .collect()
    }

    /// The document named `name`: `base` (the grounded part's JSON) first, then the parts and
    /// relations, with `snapshots`.
    pub fn document(self, name: &str, base: Value, snapshots: Value) -> Value {
        let mut parts = vec![base];
        parts.extend(self.parts.into_iter().map(|(p, _)| p));
        json!({
            "flexasm": "assembly/1",
            "name": name,
            "length_unit": "mm",
            "parts": parts,
            "relations": self.relations.into_iter().map(|(r, _, _)| r).collect::<Vec<_>>(),
            "snapshots": snapshots,
        })
    }
}
