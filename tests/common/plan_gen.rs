//! Assemblies generated for the planner's property test files: a [`Spec`] (features on a base,
//! snapshots that add them) built by [`Gen`] into an `assembly/1` document (with
//! common/plan_doc.rs, which it includes). Included next to common/plan.rs, as `plan_common`
//! (for its [`Rng`]):
//!
//! ```ignore
//! #[path = "common/plan.rs"]
//! mod plan_common;
//! #[path = "common/plan_gen.rs"]
//! mod plan_gen;
//! ```
#![allow(dead_code)]

use serde_json::{json, Value};

use super::plan_common::Rng;

#[path = "plan_doc.rs"]
mod plan_doc;
use plan_doc::{Doc, BASE};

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

/// Builds an `assembly/1` document from a [`Spec`] (its features on a grid, `Layout` apart or
/// touching).
pub struct Gen {
    layout: Layout,
    doc: Doc,
}

const CELL: f64 = 70.0;

impl Gen {
    /// `distinct`: give every relation an explicit, distinct offset (geometric + k·1e-4 mm).
    pub fn new(layout: Layout, distinct: bool) -> Gen {
        Gen {
            layout,
            doc: Doc::new(distinct, false),
        }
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
                    let pad = self
                        .doc
                        .part("Pad", [cx, cy, 11.0], [CELL, CELL, 2.0], first);
                    self.doc.mate_on(BASE, &pad, cx, cy, 10.0, first);
                    (pad, 12.0)
                }
            };
            match f {
                Feature::Stack { blocks } => {
                    let mut below = ground.clone();
                    for (level, &s) in blocks.iter().enumerate() {
                        let z = z0 + level as f64 * 20.0;
                        let b = self
                            .doc
                            .part("Block", [cx, cy, z + 10.0], [20.0, 20.0, 20.0], s);
                        self.doc.mate_on(&below, &b, cx, cy, z, s);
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
        let plate = self
            .doc
            .part("Plate", [cx, cy, z0 + 3.0], [size, size, 6.0], at);
        self.doc.mate_on(ground, &plate, cx, cy, z0, at);
        for (k, &(added, tighten)) in screws.iter().enumerate() {
            let x = cx + (k % g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            let y = cy + (k / g) as f64 * pitch - (g - 1) as f64 * pitch / 2.0;
            self.doc.screw_in(&plate, [x, y, top], added, tighten);
        }
    }

    fn sub(&mut self, ground: &str, cx: f64, cy: f64, z0: f64, at: usize) {
        let zc = z0 + 15.0;
        let plate = self
            .doc
            .part("Upright", [cx, cy, zc], [6.0, 30.0, 30.0], at);
        self.doc.mate_on(ground, &plate, cx, cy, z0, at);
        // Bolt along +x: head [r-4, r], shank [r, r+26]; its reference surface is the head's
        // underside at x = r, normal +x (along the stack).
        let r = cx - 5.0;
        let bolt = self
            .doc
            .part("Bolt", [r + 11.0, cy, zc], [30.0, 6.0, 6.0], at);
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
                self.doc
                    .part(component, [far - width / 2.0, cy, zc], size, at)
            };
            let kind = if component == "Nut" {
                "rigid"
            } else {
                "insert"
            };
            self.doc.relation(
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

    fn document(self, name: &str, extent: f64, snapshots: usize) -> Value {
        let size = extent + 20.0;
        let base = json!({"name": BASE, "grounded": true, "pose": {"position": [0.0, 0.0, 5.0]},
                          "shape": {"box": {"size": [size, size, 10.0]}}});
        let d = &self.doc;
        let snaps: Vec<Value> = (0..snapshots)
            .map(|s| {
                if s == 0 {
                    let mut parts = vec![json!(BASE)];
                    parts.extend(d.parts_added(0));
                    json!({"name": "1", "parts": parts, "relations": d.relations_added(0)})
                } else {
                    json!({"name": (s + 1).to_string(), "extends": s.to_string(),
                           "add_parts": d.parts_added(s),
                           "add_relations": d.relations_added(s),
                           "remove_relations": d.relations_removed(s)})
                }
            })
            .collect();
        self.doc.document(name, base, json!(snaps))
    }
}
