//! Assemblies generated for the planner's property test files: a [`Spec`] (features on a base,
//! snapshots that add them) built by [`Gen`] into an `assembly/1` document. Included next to
//! common/plan.rs, as `plan_common` (for its [`Rng`]):
//!
//! ```ignore
//! #[path = "common/plan.rs"]
//! mod plan_common;
//! #[path = "common/plan_gen.rs"]
//! mod plan_gen;
//! ```
#![allow(dead_code)]

use std::collections::HashMap;

use serde_json::{json, Value};

use super::plan_common::Rng;

/// One feature on the base, with the snapshot each piece is added in.
#[derive(Debug, Clone)]
pub enum Feature {
    /// A column of blocks, each mated on the one below; `blocks[i]` = snapshot of block `i`.
    Stack { blocks: Vec<usize> },
    /// A plate on the base with screws in it; per screw the snapshot it is added in, and the
    /// snapshot in which it is tightened if it is delivered pre-satisfied (`_PRESAT`).
    Fan {
        at: usize,
        screws: Vec<(usize, Option<usize>)>,
    },
    /// Sec. 5.1.1.5: a vertical plate on the base and a bolt with two washers, the plate, a
    /// washer and a nut stacked on the bolt's head surface with increasing offsets, so the bolt
    /// is an extra parent of the plate (as BDU's idler bolt).
    Sub { at: usize },
}

/// What to generate: features and the number of snapshots.
#[derive(Debug, Clone)]
pub struct Spec {
    pub features: Vec<Feature>,
    pub snapshots: usize,
}

impl Spec {
    /// Random features over `snapshots` snapshots. `presat`: fan screws may be delivered
    /// pre-satisfied and tightened later (a replaced relation); otherwise snapshots only add.
    pub fn random(rng: &mut Rng, snapshots: usize, presat: bool) -> Spec {
        let mut features = Vec::new();
        let n = 3 + rng.below(4);
        for _ in 0..n {
            let at = rng.below(snapshots);
            let later = |rng: &mut Rng, from: usize| from + rng.below(snapshots - from);
            features.push(match rng.below(3) {
                0 => {
                    let mut blocks = vec![at];
                    for _ in 0..rng.below(4) {
                        let prev = *blocks.last().unwrap();
                        blocks.push(later(rng, prev));
                    }
                    Feature::Stack { blocks }
                }
                1 => {
                    let screws = (0..1 + rng.below(6))
                        .map(|_| {
                            let s = later(rng, at);
                            let tighten = (presat && s + 1 < snapshots && rng.chance(50))
                                .then(|| s + 1 + rng.below(snapshots - s - 1));
                            (s, tighten)
                        })
                        .collect();
                    Feature::Fan { at, screws }
                }
                _ => Feature::Sub { at },
            });
        }
        // Every snapshot adds something: put a new stack in any that would be empty.
        for s in 0..snapshots {
            let adds = features.iter().any(|f| match f {
                Feature::Stack { blocks } => blocks.contains(&s),
                Feature::Fan { at, screws } => {
                    *at == s || screws.iter().any(|(a, t)| *a == s || *t == Some(s))
                }
                Feature::Sub { at } => *at == s,
            });
            if !adds {
                features.push(Feature::Stack { blocks: vec![s] });
            }
        }
        Spec {
            features,
            snapshots,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// Features in cells far apart: nothing touches across features.
    Apart,
    /// Every feature stands on its own pad; the pads tile the base, so all pads touch
    /// (transitively) and the fan screws touch their neighbours.
    Touching,
}

/// Builds an `assembly/1` document from a [`Spec`]. All parts are axis-aligned boxes, so a
/// surface point in a part frame is its world point minus the part's centre.
pub struct Gen {
    layout: Layout,
    /// Give every relation an explicit, distinct offset (geometric + k·1e-4 mm).
    distinct: bool,
    parts: Vec<(Value, usize)>,
    relations: Vec<(Value, usize, Option<usize>)>,
    centres: HashMap<String, [f64; 3]>,
    counters: HashMap<String, usize>,
    relation_count: usize,
}

const BASE: &str = "Base:1";
const CELL: f64 = 70.0;

impl Gen {
    pub fn new(layout: Layout, distinct: bool) -> Gen {
        let mut centres = HashMap::new();
        centres.insert(BASE.to_string(), [0.0, 0.0, 5.0]);
        Gen {
            layout,
            distinct,
            parts: Vec::new(),
            relations: Vec::new(),
            centres,
            counters: HashMap::new(),
            relation_count: 0,
        }
    }

    fn count(&mut self, key: &str) -> usize {
        let c = self.counters.entry(key.to_string()).or_insert(0);
        *c += 1;
        *c
    }

    fn part(
        &mut self,
        component: &str,
        centre: [f64; 3],
        size: [f64; 3],
        snapshot: usize,
    ) -> String {
        let name = format!("{component}:{}", self.count(component));
        self.parts.push((
            json!({"name": name, "pose": {"position": centre},
                   "shape": {"box": {"size": size}}}),
            snapshot,
        ));
        self.centres.insert(name.clone(), centre);
        name
    }

    fn local(&self, part: &str, world: [f64; 3]) -> [f64; 3] {
        let c = self.centres[part];
        [world[0] - c[0], world[1] - c[1], world[2] - c[2]]
    }

    /// A relation; surfaces in world coordinates. `offset` is what the geometry gives (checked
    /// by nothing but the plans), `distance` an explicit offset that overrides it.
    #[allow(clippy::too_many_arguments)]
    fn relation(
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
        self.relation_count += 1;
        let geometric = {
            let (a, b) = (parent_surface.0, child_surface.0);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        if let Some(d) = distance {
            r["distance"] = json!(d);
        } else if self.distinct {
            r["distance"] = json!(geometric + self.relation_count as f64 * 1e-4);
        }
        self.relations.push((r, added, removed));
        name
    }

    /// A face-to-face mate of `child` (bottom face) on `parent` (top face at `z`).
    fn mate_on(&mut self, parent: &str, child: &str, x: f64, y: f64, z: f64, added: usize) {
        let up = [0.0, 0.0, 1.0];
        let down = [0.0, 0.0, -1.0];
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

    pub fn build(mut self, name: &str, spec: &Spec) -> Value {
        let n = spec.features.len();
        let side = (n as f64).sqrt().ceil() as usize;
        let extent = side as f64 * CELL;
        for (i, f) in spec.features.iter().enumerate() {
            let cx = (i % side) as f64 * CELL - extent / 2.0 + CELL / 2.0;
            let cy = (i / side) as f64 * CELL - extent / 2.0 + CELL / 2.0;
            let first = match f {
                Feature::Stack { blocks } => blocks[0],
                Feature::Fan { at, .. } | Feature::Sub { at } => *at,
            };
            // The part the feature stands on, and its top.
            let (ground, z0) = match self.layout {
                Layout::Apart => (BASE.to_string(), 10.0),
                Layout::Touching => {
                    let pad = self.part("Pad", [cx, cy, 11.0], [CELL, CELL, 2.0], first);
                    self.mate_on(BASE, &pad, cx, cy, 10.0, first);
                    (pad, 12.0)
                }
            };
            match f {
                Feature::Stack { blocks } => {
                    let mut below = ground.clone();
                    for (level, &s) in blocks.iter().enumerate() {
                        let z = z0 + level as f64 * 20.0;
                        let b = self.part("Block", [cx, cy, z + 10.0], [20.0, 20.0, 20.0], s);
                        self.mate_on(&below, &b, cx, cy, z, s);
                        below = b;
                    }
                }
                Feature::Fan { at, screws } => self.fan(&ground, cx, cy, z0, *at, screws),
                Feature::Sub { at } => self.sub(&ground, cx, cy, z0, *at),
            }
        }
        self.document(name, extent, spec.snapshots)
    }

    fn fan(
        &mut self,
        ground: &str,
        cx: f64,
        cy: f64,
        z0: f64,
        at: usize,
        screws: &[(usize, Option<usize>)],
    ) {
        // Screws of radius 2 on a grid: pitch 4 touches the neighbours, 8 leaves 4 mm.
        let pitch = if self.layout == Layout::Touching {
            4.0
        } else {
            8.0
        };
        let g = (screws.len() as f64).sqrt().ceil() as usize;
        let size = g as f64 * pitch + 8.0;
        let top = z0 + 6.0;
        let plate = self.part("Plate", [cx, cy, z0 + 3.0], [size, size, 6.0], at);
        self.mate_on(ground, &plate, cx, cy, z0, at);
        for (k, &(added, tighten)) in screws.iter().enumerate() {
            let x = cx + (k % g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            let y = cy + (k / g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            // Tip 6 mm deep in the plate when tightened (the offset), head 4 mm above it.
            let s = self.part("Screw", [x, y, top - 1.0], [4.0, 4.0, 10.0], added);
            let hole = ([x, y, top], [0.0, 0.0, 1.0]);
            let tip = ([x, y, top - 6.0], [0.0, 0.0, -1.0]);
            match tighten {
                None => {
                    self.relation("rigid", "", &plate, &s, hole, tip, None, added, None);
                }
                Some(t) => {
                    // Delivered 3 mm deep (explicit, the final pose no longer shows it), then
                    // tightened: the BDU's set screws.
                    self.relation(
                        "rigid",
                        "_PRESAT",
                        &plate,
                        &s,
                        hole,
                        tip,
                        Some(3.0),
                        added,
                        Some(t),
                    );
                    self.relation("rigid", "", &plate, &s, hole, tip, None, t, None);
                }
            }
        }
    }

    fn sub(&mut self, ground: &str, cx: f64, cy: f64, z0: f64, at: usize) {
        let zc = z0 + 15.0;
        let plate = self.part("Upright", [cx, cy, zc], [6.0, 30.0, 30.0], at);
        self.mate_on(ground, &plate, cx, cy, z0, at);
        // Bolt along +x: head [r-4, r], shank [r, r+26]; its reference surface is the head's
        // underside at x = r, normal +x (along the stack).
        let r = cx - 5.0;
        let bolt = self.part("Bolt", [r + 11.0, cy, zc], [30.0, 6.0, 6.0], at);
        // Stack on the shank from the head: washer, washer, plate, washer, nut.
        let stack: [(&str, f64, f64); 5] = [
            ("Washer", 0.0, 1.0),
            ("Washer", 1.0, 1.0),
            ("", 2.0, 6.0),
            ("Washer", 8.0, 1.0),
            ("Nut", 9.0, 4.0),
        ];
        let reference = ([r, cy, zc], [1.0, 0.0, 0.0]);
        for (component, from, width) in stack {
            let far = r + from + width;
            let child = if component.is_empty() {
                plate.clone()
            } else {
                let size = if component == "Nut" {
                    [4.0, 10.0, 10.0]
                } else {
                    [1.0, 12.0, 12.0]
                };
                self.part(component, [far - width / 2.0, cy, zc], size, at)
            };
            let kind = if component == "Nut" {
                "rigid"
            } else {
                "insert"
            };
            self.relation(
                kind,
                "",
                &bolt,
                &child,
                reference,
                ([far, cy, zc], [1.0, 0.0, 0.0]),
                None,
                at,
                None,
            );
        }
    }

    fn document(mut self, name: &str, extent: f64, snapshots: usize) -> Value {
        let size = extent + 20.0;
        self.parts.insert(
            0,
            (
                json!({"name": BASE, "grounded": true, "pose": {"position": [0.0, 0.0, 5.0]},
                       "shape": {"box": {"size": [size, size, 10.0]}}}),
                0,
            ),
        );
        let mut snaps = Vec::new();
        for s in 0..snapshots {
            let parts_at = |s: usize| -> Vec<Value> {
                self.parts
                    .iter()
                    .filter(|(_, a)| *a == s)
                    .map(|(p, _)| p["name"].clone())
                    .collect()
            };
            let rels = |f: &dyn Fn(usize, Option<usize>) -> bool| -> Vec<Value> {
                self.relations
                    .iter()
                    .filter(|(_, a, r)| f(*a, *r))
                    .map(|(r, _, _)| r["name"].clone())
                    .collect()
            };
            snaps.push(if s == 0 {
                json!({"name": "1", "parts": parts_at(0),
                       "relations": rels(&|a, _| a == 0)})
            } else {
                json!({"name": (s + 1).to_string(), "extends": s.to_string(),
                       "add_parts": parts_at(s),
                       "add_relations": rels(&|a, _| a == s),
                       "remove_relations": rels(&|_, r| r == Some(s))})
            });
        }
        json!({
            "flexasm": "assembly/1",
            "name": name,
            "length_unit": "mm",
            "parts": self.parts.into_iter().map(|(p, _)| p).collect::<Vec<_>>(),
            "relations": self.relations.into_iter().map(|(r, _, _)| r).collect::<Vec<_>>(),
            "snapshots": snaps,
        })
    }
}
