//! The robot cell a backend builds: a table, where the assembly is built, where the arms
//! stand, and where every part waits before it is used (the kitting scene, Sec. 5.2).
//!
//! The world frame is on the table top (Z up). The assembly is built between the two arms; each
//! arm has a kitting tray in front of it, and every part waits in the tray of the arm that picks
//! it first, within that arm's reach. A part keeps the orientation of its document kitting pose
//! (the thesis fixtures turn each part so it is picked from above); a part without one is
//! turned so that its preferred grasp approaches from above. Either way it rests on the lowest
//! face of its turned bounding box. The document's kitting *positions* are those of the
//! thesis's Gazebo cell, which UR5s on this table cannot all reach: they are not used.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::model::{Aabb, Assembly, Part};

/// Gap between parts in a tray, metres.
const KITTING_GAP: f64 = 0.03;

/// The room beside a part `width` wide along a tray row for a gripper taking it from above:
/// the palm reaches past a part narrower than itself (beside a 24 mm shaft, 33 mm), and on a
/// low part it comes down past a tall neighbour's top; plus the planner's 5 mm margin and 1 mm.
fn palm_room(width: f64) -> f64 {
    (super::physics::PALM_HALF[0] + 0.006 - width / 2.0).max(0.0)
}

/// The cell's layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Workcell {
    /// Table size (x, y) in metres; its top is the world's z = 0, its centre the origin.
    pub table: [f64; 2],
    /// Table thickness, metres.
    pub table_thickness: f64,
    /// Pose of the assembly frame in the world (where the grounded part is built).
    pub assembly_location: Isometry3<f64>,
    /// Arm bases in the world, main arm first (the thesis's left and right arm).
    pub arm_bases: Vec<(String, Isometry3<f64>)>,
    /// Height of the fixture the grounded part is built on, metres: it lifts the assembly off
    /// the table so that a gripper can reach its lowest parts from the side.
    pub pedestal: f64,
    /// Per arm, its kitting tray on the table: (x range, y range) in the world, metres. Rows
    /// fill from the first x towards the second, from the first y towards the second.
    pub trays: Vec<([f64; 2], [f64; 2])>,
    /// Per arm, where its screw tool's holder stands on the table (x, y of its centre), metres:
    /// behind the line of the arm bases, clear of the trays and the assembly.
    pub tool_holders: Vec<(f64, f64)>,
}

impl Default for Workcell {
    /// A 1.6 × 1.0 m table; two arms 0.55 m left and right of the build point (0, 0.05) facing
    /// the front edge; each arm's tray in front of it, from the middle outwards.
    fn default() -> Self {
        let facing =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        Workcell {
            table: [1.6, 1.0],
            table_thickness: 0.05,
            assembly_location: Isometry3::translation(-0.1, -0.05, 0.15),
            arm_bases: vec![
                (
                    "left".into(),
                    Isometry3::from_parts(Translation3::new(-0.55, 0.05, 0.0), facing),
                ),
                (
                    "right".into(),
                    Isometry3::from_parts(Translation3::new(0.55, 0.05, 0.0), facing),
                ),
            ],
            pedestal: 0.15,
            trays: vec![
                ([-0.12, -0.76], [-0.17, -0.49]),
                ([0.12, 0.76], [-0.17, -0.49]),
            ],
            tool_holders: vec![(-0.3, 0.35), (0.3, 0.35)],
        }
    }
}

/// The bounding box of `part`'s box turned by `rotation` (world axes, about the part frame).
fn turned_box(part: &Part, rotation: &UnitQuaternion<f64>) -> Aabb {
    let b = part.bounding_box.unwrap_or(Aabb {
        min: Point3::new(-0.01, -0.01, -0.01),
        max: Point3::new(0.01, 0.01, 0.01),
    });
    b.transformed(&Isometry3::from_parts(Translation3::identity(), *rotation))
}

/// The kitting orientation of `part`: its document kitting pose's, else the turn that points
/// its preferred grasp's Z axis (the gripper comes from Z → ∞) straight up.
fn kitting_rotation(part: &Part) -> UnitQuaternion<f64> {
    if let Some(ip) = part.initial_pose {
        return ip.rotation;
    }
    let z = part.grasp.rotation * Vector3::z();
    UnitQuaternion::rotation_between(&z, &Vector3::z()).unwrap_or_else(|| {
        // Z points straight down: half a turn about X.
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

impl Workcell {
    /// The default cell with the assembly centred on the build point (0, 0.05), its lowest point
    /// on the pedestal.
    pub fn for_assembly(asm: &Assembly) -> Workcell {
        Workcell::for_assembly_turned(asm, 0.0)
    }

    /// [`Workcell::for_assembly`] with the assembly turned by `yaw` (radians) about the
    /// vertical.
    pub fn for_assembly_turned(asm: &Assembly, yaw: f64) -> Workcell {
        let mut cell = Workcell::default();
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let boxes: Vec<Aabb> = asm
            .parts
            .iter()
            .filter_map(|p| {
                let mut q = p.clone();
                q.pose = Isometry3::from_parts(Translation3::identity(), turn) * p.pose;
                crate::analyze::world_aabb(&q)
            })
            .collect();
        if let Some(first) = boxes.first() {
            let (min, max) = boxes.iter().fold((first.min, first.max), |(lo, hi), b| {
                (lo.inf(&b.min), hi.sup(&b.max))
            });
            let centre = nalgebra::center(&min, &max);
            let at = Translation3::new(-centre.x, 0.05 - centre.y, cell.pedestal - min.z);
            cell.assembly_location = Isometry3::from_parts(at, turn);
        }
        cell
    }

    /// The quarter turn about the vertical (0, 90, 180 or 270°, the first best) that best
    /// presents the assembly to the arms: every insertion that is not vertical scores how far
    /// its direction (`directions`: in the assembly frame, with the index of the arm making
    /// it) points away from that arm's base across the build point. An arm reaches out along
    /// its tool; a tool pointing back at the arm's base or across the line of the two bases
    /// (where a UR5's wrist is singular: the insertions of a plate screwed from the front)
    /// folds the arm into itself.
    pub fn presenting_yaw(&self, directions: &[(Vector3<f64>, usize)]) -> f64 {
        let score = |yaw: f64| -> f64 {
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
            directions
                .iter()
                .filter_map(|(d, arm)| self.pointing_away(&(turn * d), *arm))
                .sum()
        };
        let quarter = std::f64::consts::FRAC_PI_2;
        let mut best = (0.0, score(0.0));
        for k in 1..4 {
            let yaw = k as f64 * quarter;
            let s = score(yaw);
            if s > best.1 + 1e-9 {
                best = (yaw, s);
            }
        }
        best.0
    }

    /// How far a motion along `direction` (world frame) points away from arm `arm` across the
    /// build point: the horizontal part of `direction` along the unit line from the arm's base
    /// to the build point; 1 straight away, 0 vertical or across, −1 straight back at the arm
    /// (which would have to reach round the assembly). `None` for an unknown arm.
    pub fn pointing_away(&self, direction: &Vector3<f64>, arm: usize) -> Option<f64> {
        let (_, base) = self.arm_bases.get(arm)?;
        let out = self.assembly_location.translation.vector - base.translation.vector;
        let out = Vector3::new(out.x, out.y, 0.0).try_normalize(1e-9)?;
        Some(Vector3::new(direction.x, direction.y, 0.0).dot(&out))
    }

    /// The pedestal as a box: its centre in the world and its half extents, under the grounded
    /// parts' footprint (none if the pedestal has no height or nothing is grounded).
    pub fn pedestal_box(&self, asm: &Assembly) -> Option<(Isometry3<f64>, [f64; 3])> {
        if self.pedestal <= 0.0 {
            return None;
        }
        let boxes: Vec<Aabb> = asm
            .parts
            .iter()
            .filter(|p| p.grounded)
            .filter_map(|p| {
                let mut q = p.clone();
                q.pose = self.final_pose(p);
                crate::analyze::world_aabb(&q)
            })
            .collect();
        let first = boxes.first()?;
        let (min, max) = boxes.iter().fold((first.min, first.max), |(lo, hi), b| {
            (lo.inf(&b.min), hi.sup(&b.max))
        });
        let half = [
            (max.x - min.x) / 2.0,
            (max.y - min.y) / 2.0,
            self.pedestal / 2.0,
        ];
        let centre = Isometry3::translation(
            (min.x + max.x) / 2.0,
            (min.y + max.y) / 2.0,
            self.pedestal / 2.0,
        );
        Some((centre, half))
    }

    /// Where `part`, turned by `rotation`, rests on the table over the footprint it took at
    /// its kitting pose `slot` (its bounding box centred there, `lift` above the surface): where
    /// a part taken off the assembly again is set down.
    pub fn put_back(
        &self,
        part: &Part,
        slot: &Isometry3<f64>,
        rotation: &UnitQuaternion<f64>,
        lift: f64,
    ) -> Isometry3<f64> {
        let was = turned_box(part, &slot.rotation);
        let centre = slot.translation.vector + (was.min.coords + was.max.coords) / 2.0;
        let b = turned_box(part, rotation);
        let mid = (b.min.coords + b.max.coords) / 2.0;
        let at = Vector3::new(centre.x - mid.x, centre.y - mid.y, lift - b.min.z);
        Isometry3::from_parts(Translation3::from(at), *rotation)
    }

    /// Final pose of a part in the world.
    pub fn final_pose(&self, part: &Part) -> Isometry3<f64> {
        self.assembly_location * part.pose
    }

    /// Kitting pose of every part in the world: grounded parts at their final pose, parts
    /// delivered in another (a pre-satisfied relation) at their delivered placement in it (the
    /// document kitting poses' relative pose, else the assembled one), every other part in the
    /// tray of arm `picker[k]` (the arm that grasps it first; `None` = the first arm's tray), in
    /// document order.
    pub fn kitting_poses(&self, asm: &Assembly, picker: &[Option<usize>]) -> Vec<Isometry3<f64>> {
        self.kitting_poses_turned(asm, picker, &[])
    }

    /// [`Workcell::kitting_poses`] with the kitting orientation of part `k` given by
    /// `turns[k]` where it is `Some` (a backend that chose each part's grasp).
    pub fn kitting_poses_turned(
        &self,
        asm: &Assembly,
        picker: &[Option<usize>],
        turns: &[Option<UnitQuaternion<f64>>],
    ) -> Vec<Isometry3<f64>> {
        let mut delivered_in = vec![None; asm.parts.len()];
        for r in asm.relations.iter().filter(|r| r.presatisfied) {
            if !asm.parts[r.child].grounded && r.parent != r.child {
                delivered_in[r.child] = Some(r.parent);
            }
        }
        let mut poses = self.tray_poses(asm, picker, &delivered_in, turns);
        // Parents before children: repeat until every delivered part follows its carrier.
        for _ in 0..asm.parts.len() {
            let mut changed = false;
            for (child, parent) in delivered_in.iter().enumerate() {
                let Some(parent) = *parent else { continue };
                let (c, p) = (&asm.parts[child], &asm.parts[parent]);
                let relative = match (p.initial_pose, c.initial_pose) {
                    (Some(pi), Some(ci)) => pi.inverse() * ci,
                    _ => p.pose.inverse() * c.pose,
                };
                let pose = poses[parent] * relative;
                if pose != poses[child] {
                    poses[child] = pose;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        poses
    }

    fn tray_poses(
        &self,
        asm: &Assembly,
        picker: &[Option<usize>],
        delivered_in: &[Option<usize>],
        turns: &[Option<UnitQuaternion<f64>>],
    ) -> Vec<Isometry3<f64>> {
        // Per tray: x cursor, y of the current row, depth of the current row, the room the last
        // part's gripper needs beyond it along the row.
        let mut cursor: Vec<(f64, f64, f64, f64)> = self
            .trays
            .iter()
            .map(|(x, y)| (x[0], y[0], 0.0, 0.0))
            .collect();
        asm.parts
            .iter()
            .enumerate()
            .map(|(k, p)| {
                if p.grounded || delivered_in[k].is_some() {
                    return self.final_pose(p);
                }
                let rotation = turns
                    .get(k)
                    .copied()
                    .flatten()
                    .unwrap_or_else(|| kitting_rotation(p));
                let b = turned_box(p, &rotation);
                let size = b.max - b.min;
                // The picker's tray, else (full, or no picker) the first with room.
                let first = picker.get(k).copied().flatten().unwrap_or(0);
                let order =
                    std::iter::once(first).chain((0..self.trays.len()).filter(|&t| t != first));
                let mut chosen = None;
                for t in order {
                    let Some(((xr, yr), c)) = self.trays.get(t).zip(cursor.get(t)) else {
                        continue;
                    };
                    let (sx, sy) = ((xr[1] - xr[0]).signum(), (yr[1] - yr[0]).signum());
                    let mut c = *c;
                    if c.0 != xr[0] {
                        // Room for the palm of whichever gripper takes this part or the last.
                        c.0 += sx * (c.3.max(palm_room(size.x)) - KITTING_GAP).max(0.0);
                    }
                    if (c.0 + sx * size.x - xr[1]) * sx > 0.0 && c.0 != xr[0] {
                        c = (xr[0], c.1 + sy * (c.2 + KITTING_GAP), 0.0, 0.0);
                    }
                    if (c.1 + sy * size.y - yr[1]) * sy <= 0.0 {
                        chosen = Some((t, c));
                        break;
                    }
                    chosen.get_or_insert((t, c));
                }
                let Some((t, start)) = chosen else {
                    return self.final_pose(p);
                };
                let (xr, yr) = self.trays[t];
                let (sx, sy) = ((xr[1] - xr[0]).signum(), (yr[1] - yr[0]).signum());
                let c = &mut cursor[t];
                *c = start;
                c.2 = f64::max(c.2, size.y);
                // The turned box spans [c.0, c.0 + sx·size.x] × [c.1, c.1 + sy·size.y].
                let (x0, y0) = (c.0.min(c.0 + sx * size.x), c.1.min(c.1 + sy * size.y));
                let at = Vector3::new(x0 - b.min.x, y0 - b.min.y, -b.min.z);
                c.0 += sx * (size.x + KITTING_GAP);
                c.3 = palm_room(size.x);
                Isometry3::from_parts(Translation3::from(at), rotation)
            })
            .collect()
    }

    /// The parts whose kitting pose is not on the table (a tray may run out of room).
    pub fn off_table(&self, asm: &Assembly, poses: &[Isometry3<f64>]) -> Vec<String> {
        let half = [self.table[0] / 2.0, self.table[1] / 2.0];
        asm.parts
            .iter()
            .zip(poses)
            .filter(|(p, pose)| {
                let mut q = (*p).clone();
                q.pose = **pose;
                crate::analyze::world_aabb(&q).is_some_and(|b| {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_assembly_is_turned_so_a_front_screw_points_away_from_its_arm() {
        let cell = Workcell::default();
        // Screws going in along +Y (into a plate's front face), driven by the right arm.
        let screws = vec![(Vector3::y(), 1); 4];
        let yaw = cell.presenting_yaw(&screws);
        // A quarter turn points them along −X: away from the right arm at x = +0.55 m.
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{yaw}");
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * Vector3::y();
        assert!((turned + Vector3::x()).norm() < 1e-12);
        // The same screws driven by the left arm: three quarters.
        let left = vec![(Vector3::y(), 0); 4];
        assert!((cell.presenting_yaw(&left) - 3.0 * std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Vertical insertions leave the assembly as it is.
        assert_eq!(
            cell.presenting_yaw(&[(-Vector3::z(), 0), (-Vector3::z(), 1)]),
            0.0
        );
        assert_eq!(cell.presenting_yaw(&[]), 0.0);
    }
}
