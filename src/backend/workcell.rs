//! The robot cell a backend builds: a table, where the assembly is built, where the arms
//! stand, and where every part waits before it is used (the kitting scene, Sec. 5.2).
//!
//! The world frame is on the table top (Z up). Parts with a kitting pose in the document keep
//! it; the others are laid out in rows along the table's front edge, unrotated, resting on the
//! lowest face of their bounding box, so any assembly (an o2ac folder has no kitting poses) gets
//! a scene without writing one.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::analyze::world_aabb;
use crate::model::{Assembly, Part};

/// Gap between parts laid out for kitting, metres.
const KITTING_GAP: f64 = 0.02;

/// The cell's layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Workcell {
    /// Table size (x, y) in metres; its top is the world's z = 0.
    pub table: [f64; 2],
    /// Table thickness, metres.
    pub table_thickness: f64,
    /// Pose of the assembly frame in the world (where the grounded part is built).
    pub assembly_location: Isometry3<f64>,
    /// Arm bases in the world, main arm first (the thesis's left and right arm).
    pub arm_bases: Vec<(String, Isometry3<f64>)>,
    /// The y coordinate of the first kitting row (parts without a kitting pose).
    pub kitting_y: f64,
}

impl Default for Workcell {
    /// A 1.6 × 1.0 m table, the assembly at its centre, two arms 0.45 m to its left and right
    /// at the back edge facing the front, kitting rows along the front edge.
    fn default() -> Self {
        let facing =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        Workcell {
            table: [1.6, 1.0],
            table_thickness: 0.05,
            assembly_location: Isometry3::translation(-0.1, 0.05, 0.0),
            arm_bases: vec![
                (
                    "left".into(),
                    Isometry3::from_parts(Translation3::new(-0.45, 0.35, 0.0), facing),
                ),
                (
                    "right".into(),
                    Isometry3::from_parts(Translation3::new(0.45, 0.35, 0.0), facing),
                ),
            ],
            kitting_y: -0.3,
        }
    }
}

impl Workcell {
    /// Final pose of a part in the world.
    pub fn final_pose(&self, part: &Part) -> Isometry3<f64> {
        self.assembly_location * part.pose
    }

    /// Kitting pose of every part in the world: the document's, the final pose for grounded
    /// parts, else a place in the kitting rows.
    pub fn kitting_poses(&self, asm: &Assembly) -> Vec<Isometry3<f64>> {
        let half_x = self.table[0] / 2.0;
        let mut x = -half_x + KITTING_GAP;
        let mut y = self.kitting_y;
        let mut row_depth: f64 = 0.0;
        asm.parts
            .iter()
            .map(|p| {
                if p.grounded {
                    return self.final_pose(p);
                }
                if let Some(ip) = p.initial_pose {
                    return ip;
                }
                let b = p.bounding_box.unwrap_or(crate::model::Aabb {
                    min: Point3::new(-0.01, -0.01, -0.01),
                    max: Point3::new(0.01, 0.01, 0.01),
                });
                let size = b.max - b.min;
                if x + size.x > half_x - KITTING_GAP {
                    x = -half_x + KITTING_GAP;
                    y -= row_depth + KITTING_GAP;
                    row_depth = 0.0;
                }
                row_depth = row_depth.max(size.y);
                // The box's lower corner at (x, y - depth, 0): unrotated, resting on the table.
                let at = Vector3::new(x - b.min.x, y - size.y - b.min.y, -b.min.z);
                x += size.x + KITTING_GAP;
                Isometry3::translation(at.x, at.y, at.z)
            })
            .collect()
    }

    /// The parts whose kitting pose is not on the table (the rows may run out of room).
    pub fn off_table(&self, asm: &Assembly, poses: &[Isometry3<f64>]) -> Vec<String> {
        let half = [self.table[0] / 2.0, self.table[1] / 2.0];
        asm.parts
            .iter()
            .zip(poses)
            .filter(|(p, pose)| {
                let mut q = (*p).clone();
                q.pose = **pose;
                world_aabb(&q).is_some_and(|b| {
                    b.min.x < -half[0]
                        || b.max.x > half[0]
                        || b.min.y < -half[1]
                        || b.max.y > half[1]
                })
            })
            .map(|(p, _)| p.name.clone())
            .collect()
    }
}
