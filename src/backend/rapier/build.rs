//! Building the cell for a run: the kitting scene (with the part pose noise), the arms and
//! grippers, delivered parts attached to their carriers, the collision monitor over the cell's
//! fixed obstacles, and a short settle whose findings (parts that moved, contacts filtered)
//! start the report.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3};
use rand::Rng;
use rapier3d::prelude::SharedShape;

use super::monitor::Monitor;
use super::{RapierBackend, Replay};
use crate::backend::motion::{CollisionWorld, Obstacle};
use crate::backend::physics::CellWorld;
use crate::backend::{Failure, Scene};

impl RapierBackend<'_> {
    /// Builds the cell for `scene` (what `reset` times).
    pub(super) fn build(&mut self, scene: &Scene) -> Result<(), Failure> {
        let asm = self.asm;
        let mut poses = self.kitting_scene(&scene.arms)?;
        let noise = self.options.part_noise;
        if noise > 0.0 {
            // A delivered part moves with its carrier.
            let carrier: HashMap<usize, usize> = scene
                .attached
                .iter()
                .filter_map(|(c, p)| Some((*self.names.get(c)?, *self.names.get(p)?)))
                .collect();
            let offsets: Vec<Translation3<f64>> = (0..asm.parts.len())
                .map(|_| {
                    let dx = self.rng.random_range(-noise..=noise);
                    let dy = self.rng.random_range(-noise..=noise);
                    Translation3::new(dx, dy, 0.0)
                })
                .collect();
            for (k, p) in asm.parts.iter().enumerate() {
                let mut root = k;
                for _ in 0..asm.parts.len() {
                    match carrier.get(&root) {
                        Some(&c) => root = c,
                        None => break,
                    }
                }
                if !asm.parts[root].grounded && !p.grounded {
                    poses[k] = offsets[root] * poses[k];
                }
            }
        }
        let fixed: Vec<bool> = asm.parts.iter().map(|p| p.grounded).collect();
        let mut world = CellWorld::new(asm, self.analysis, &self.cell, &poses, &fixed);
        for i in 0..self.arms.len() {
            let (name, base, home) = (
                self.arms[i].name.clone(),
                self.arms[i].base,
                self.arms[i].home,
            );
            let index = world.add_arm(&name, base, home);
            world.add_gripper(index, self.options.gripper);
            if let Some(top) = self.tool_holder(index) {
                world.add_tool(index, self.options.tool, &top);
            }
        }
        self.links.clear();
        self.refused.clear();
        self.inserted.clear();
        self.loosened.clear();
        self.placed_in.clear();
        self.strayed.clear();
        self.inserting = None;
        self.picked.clear();
        self.kitting = poses.clone();
        for (c, p) in &scene.attached {
            let (Some(&c), Some(&p)) = (self.names.get(c), self.names.get(p)) else {
                return Err(Failure::Invalid(format!(
                    "no part `{c}` or `{p}` in the cell"
                )));
            };
            if let Some(j) = world.attach(p, c) {
                self.links.insert(c, (p, j));
            }
            self.inserted.insert((c, p));
        }
        // Screws for the screw tool stand head up in holes of their trays until it takes them.
        for &k in &self.tooled {
            world.stand_in_tray(k, true);
        }
        let tooled: Vec<&str> = (self.tooled.iter())
            .map(|&k| self.asm.parts[k].name.as_str())
            .collect();
        let tool_finding = (!tooled.is_empty()).then(|| {
            format!(
                "screw tool: no finger grasp puts {} in place; they wait head up in their trays for the screw tool",
                tooled.join(", ")
            )
        });
        self.replay = Replay::new(world.body_names(asm), self.options.frame_rate);
        self.world = Some(world);
        self.monitor = Some(Monitor::new(self.arms_in_cell(0.0)));
        self.skill = 0;
        self.outcomes.clear();
        self.findings = self.crowded.clone();
        self.findings.extend(tool_finding);
        let reach = self.reassigned.iter().map(|r| format!("arm by reach: {r}"));
        self.findings.extend(reach);
        self.grasps = 0;
        // Let the scene settle with the arms at home.
        self.settle(0.5)?;
        let moved: Vec<String> = (0..asm.parts.len())
            .filter(|&k| {
                let w = self.world.as_ref().expect("set above");
                w.pose(k)
                    .is_some_and(|p| crate::kinematics::pose_error(&p, &poses[k]).0 > 2e-3)
            })
            .map(|k| asm.parts[k].name.clone())
            .collect();
        if !moved.is_empty() {
            self.findings.push(format!(
                "kitting scene: {} moved more than 2 mm while settling",
                moved.join(", ")
            ));
        }
        let filtered: Vec<String> = self
            .world
            .as_ref()
            .expect("set above")
            .filtered_pairs()
            .into_iter()
            .map(|(a, b)| format!("{}–{}", asm.parts[a].name, asm.parts[b].name))
            .collect();
        if !filtered.is_empty() {
            self.findings.push(format!(
                "contacts filtered (overlapping when assembled): {}",
                filtered.join(", ")
            ));
        }
        Ok(())
    }
}

impl RapierBackend<'_> {
    /// The arms without their pads and the cell's fixed obstacles, no parts, at `margin`: what
    /// the collision monitor and a screw's turn check the arms against (the pads touch what
    /// they take; the hand is in the assembly by design).
    pub(super) fn arms_in_cell(&self, margin: f64) -> CollisionWorld {
        let mut arms = self.arm_models(0, None);
        for a in &mut arms {
            a.pads.clear();
        }
        CollisionWorld {
            arms,
            obstacles: self.cell_obstacles(),
            margin,
        }
    }

    /// The cell's fixed obstacles: the table, and the pedestal under the grounded part.
    pub(super) fn cell_obstacles(&self) -> Vec<Obstacle> {
        let mut obstacles = vec![Obstacle {
            label: "table".into(),
            pose: Isometry3::translation(0.0, 0.0, -self.cell.table_thickness / 2.0),
            shape: SharedShape::cuboid(
                (self.cell.table[0] / 2.0) as f32,
                (self.cell.table[1] / 2.0) as f32,
                (self.cell.table_thickness / 2.0) as f32,
            ),
        }];
        // The screw tools' holder blocks (the tools in them are [`Self::collision_scene`]'s).
        let [edge, height] = self.options.tool.holder;
        for (i, top) in (0..self.arms.len()).filter_map(|i| Some((i, self.tool_holder(i)?))) {
            obstacles.push(Obstacle {
                label: format!("{} screw tool holder", self.arms[i].name),
                pose: top * Translation3::new(0.0, 0.0, -height / 2.0),
                shape: SharedShape::cuboid(
                    (edge / 2.0) as f32,
                    (edge / 2.0) as f32,
                    (height / 2.0) as f32,
                ),
            });
        }
        if let Some((at, half)) = self.cell.pedestal_box(self.asm) {
            obstacles.push(Obstacle {
                label: "pedestal".into(),
                pose: at,
                shape: SharedShape::cuboid(half[0] as f32, half[1] as f32, half[2] as f32),
            });
        }
        obstacles
    }
}
