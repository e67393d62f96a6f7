//! The collision monitor: what the planner prevents, checked in the physics. The arm links have
//! no colliders (their contacts are not simulated), so an arm meeting the table, the pedestal,
//! the other arm or itself would go unseen; every few steps the arms' measured configurations
//! are checked at zero margin against exactly those, with the kinematic shapes the planner
//! uses. The pads are left out: they touch what they take, and the table under a thin part.
//!
//! A measured joint a little past its limit (the motors track their targets, they do not stop
//! on them) is not a collision: the geometry is checked as measured and the overshoot reported
//! apart, as a finding naming the joint and by how much.

use std::collections::BTreeMap;

use crate::backend::motion::CollisionWorld;
use crate::kinematics::Joints;

/// Physics steps between two checks (at 240 Hz: 30 checks a second).
const EVERY: usize = 8;

/// One pair of bodies seen overlapping.
#[derive(Debug, Clone)]
struct Contact {
    /// Simulated time of the first check that saw it, seconds.
    first: f64,
    /// The skill running then (1-based).
    skill: usize,
    /// Checks that saw it.
    checks: usize,
}

/// One joint seen past its limit.
#[derive(Debug, Clone)]
struct Overshoot {
    /// Simulated time of the first check that saw it, seconds.
    first: f64,
    /// The skill running then (1-based).
    skill: usize,
    /// Checks that saw it.
    checks: usize,
    /// The largest overshoot seen, radians.
    most: f64,
}

/// Arms, table and pedestal at zero margin, and what they were seen doing.
pub(super) struct Monitor {
    world: CollisionWorld,
    steps: usize,
    seen: BTreeMap<String, Contact>,
    /// By arm and joint (0-based).
    past_limits: BTreeMap<(usize, usize), Overshoot>,
    /// How many of each arm's hand shapes are the gripper's (a screw tool's follow).
    gripper_shapes: usize,
}

impl Monitor {
    /// A monitor of `world` (arms without pads, the cell's fixed obstacles; margin 0).
    pub(super) fn new(mut world: CollisionWorld) -> Monitor {
        world.margin = 0.0;
        for arm in &mut world.arms {
            arm.pads.clear();
        }
        let gripper_shapes = world.arms.first().map_or(0, |a| a.tool.len());
        Monitor {
            gripper_shapes,
            world,
            steps: 0,
            seen: BTreeMap::new(),
            past_limits: BTreeMap::new(),
        }
    }

    /// Arm `arm`'s hand holds `tool` (shapes in its flange frame; none: it put it back): checked
    /// with the hand from now on.
    pub(super) fn set_tool(
        &mut self,
        arm: usize,
        tool: Vec<(nalgebra::Isometry3<f64>, rapier3d::prelude::SharedShape)>,
    ) {
        let Some(a) = self.world.arms.get_mut(arm) else {
            return;
        };
        a.tool.truncate(self.gripper_shapes);
        a.tool.extend(tool);
    }

    /// `q` of arm `arm` as the collision check takes it: each joint past its limit replaced by
    /// the same angle a turn back (the same geometry), or, where the range leaves no such angle,
    /// by the limit; each overshoot recorded.
    fn within_limits(&mut self, arm: usize, q: &Joints, t: f64, skill: usize) -> Joints {
        let limits = self.world.arms[arm].ur.limits;
        let mut out = *q;
        for (j, x) in out.iter_mut().enumerate() {
            let (lo, hi) = (limits.lower[j], limits.upper[j]);
            if !x.is_finite() || (lo..=hi).contains(x) {
                continue;
            }
            let past = if *x > hi { *x - hi } else { lo - *x };
            *x = limits
                .nearest_equivalent(j, *x, *x)
                .unwrap_or_else(|| x.clamp(lo, hi));
            (self.past_limits.entry((arm, j)))
                .and_modify(|o| {
                    o.checks += 1;
                    o.most = o.most.max(past);
                })
                .or_insert(Overshoot {
                    first: t,
                    skill,
                    checks: 1,
                    most: past,
                });
        }
        out
    }

    /// Called once per physics step with the simulated time, the skill running and how to read
    /// every arm's measured configuration (indexed like the monitored arms); reads and checks
    /// them every [`EVERY`] steps only.
    pub(super) fn step(&mut self, t: f64, skill: usize, measured: impl FnOnce() -> Vec<Joints>) {
        self.steps += 1;
        if !self.steps.is_multiple_of(EVERY) {
            return;
        }
        let q = measured();
        if q.len() != self.world.arms.len() {
            return;
        }
        let q: Vec<Joints> = (q.iter().enumerate())
            .map(|(arm, qa)| self.within_limits(arm, qa, t, skill))
            .collect();
        let q = q.as_slice();
        // One entry per pair, whichever arm's check saw it, counted once per check.
        let mut now = std::collections::BTreeSet::new();
        for (arm, qa) in q.iter().enumerate() {
            if let Err(hit) = self.world.check(arm, qa, q, &[], &[]) {
                let mut pair: Vec<&str> = hit.what.splitn(2, " and ").collect();
                pair.sort_unstable();
                now.insert(pair.join(" and "));
            }
        }
        for pair in now {
            (self.seen.entry(pair))
                .and_modify(|c| c.checks += 1)
                .or_insert(Contact {
                    first: t,
                    skill,
                    checks: 1,
                });
        }
    }

    /// Each pair seen overlapping, in words: which bodies, when first and during which skill,
    /// for how long in all (checks × the check interval).
    pub(super) fn report(&self, dt: f64) -> Vec<String> {
        let mut out: Vec<(f64, String)> = (self.seen.iter())
            .map(|(what, c)| {
                (
                    c.first,
                    format!(
                        "{what}: first at {:.2} s (skill {}), seen for {:.2} s",
                        c.first,
                        c.skill,
                        c.checks as f64 * EVERY as f64 * dt
                    ),
                )
            })
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.into_iter().map(|(_, s)| s).collect()
    }

    /// Each joint seen past its limit, in words: which, by how much at most, when first and
    /// during which skill, for how long in all. Findings, not collisions.
    pub(super) fn limit_findings(&self, dt: f64) -> Vec<String> {
        (self.past_limits.iter())
            .map(|(&(arm, j), o)| {
                format!(
                    "{} joint {} measured past its limit by up to {:.4} rad: first at {:.2} s \
                     (skill {}), seen for {:.2} s",
                    self.world.arms[arm].name,
                    j + 1,
                    o.most,
                    o.first,
                    o.skill,
                    o.checks as f64 * EVERY as f64 * dt
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::motion::{ArmModel, Obstacle};
    use crate::kinematics::Ur;
    use nalgebra::Isometry3;
    use rapier3d::prelude::SharedShape;

    fn monitor() -> Monitor {
        Monitor::new(CollisionWorld {
            arms: vec![ArmModel::new("left", Ur::UR5, Isometry3::identity())],
            obstacles: vec![Obstacle {
                label: "table".into(),
                pose: Isometry3::translation(0.0, 0.0, -0.025),
                shape: SharedShape::cuboid(1.0, 1.0, 0.025),
            }],
            margin: 0.005,
        })
    }

    #[test]
    fn an_arm_reaching_into_the_table_is_reported_once_per_pair() {
        let mut m = monitor();
        // Shoulder lifted half a radian below the horizontal: the forearm goes through the
        // table top.
        let into = [0.0, 0.5, 0.0, -1.57, 0.0, 0.0];
        for i in 0..4 * EVERY {
            m.step(i as f64 / 240.0, 3, || vec![into]);
        }
        let seen = m.report(1.0 / 240.0);
        assert_eq!(seen.len(), 1, "{seen:?}");
        assert!(
            seen[0].contains("table") && seen[0].contains("(skill 3)"),
            "{seen:?}"
        );
        assert!(seen[0].ends_with("seen for 0.13 s"), "{seen:?}");
    }

    #[test]
    fn two_arms_reaching_into_each_other_are_counted_once_per_check_and_pair() {
        // Two arms 0.5 m apart, stretched out towards each other (each reaches 0.8 m along
        // its base's −X at these joint angles).
        let turned = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            nalgebra::UnitQuaternion::from_axis_angle(
                &nalgebra::Vector3::z_axis(),
                std::f64::consts::PI,
            ),
        );
        let mut m = Monitor::new(CollisionWorld {
            arms: vec![
                ArmModel::new("left", Ur::UR5, turned),
                ArmModel::new("right", Ur::UR5, Isometry3::translation(0.5, 0.0, 0.0)),
            ],
            obstacles: Vec::new(),
            margin: 0.0,
        });
        let out = [0.0, 0.0, 0.0, -1.57, 0.0, 0.0];
        for i in 0..4 * EVERY {
            m.step(i as f64 / 240.0, 5, || vec![out, out]);
        }
        // Each upper arm reaches the other's base: two pairs, each named left first and
        // counted once per check although both arms' checks see it.
        let seen = m.report(1.0 / 240.0);
        assert!(!seen.is_empty(), "{seen:?}");
        for s in &seen {
            assert!(s.starts_with("left ") && s.contains(" and right "), "{s}");
            assert!(s.ends_with("(skill 5), seen for 0.13 s"), "{s}");
        }
    }

    #[test]
    fn a_joint_measured_past_its_limit_is_a_finding_not_a_collision() {
        let mut m = monitor();
        // Upright, the last joint a little past +2π: the same geometry as at 0.003 rad.
        let past = [0.0, -1.57, 0.0, -1.57, 0.0, std::f64::consts::TAU + 0.003];
        for i in 0..2 * EVERY {
            m.step(i as f64 / 240.0, 4, || vec![past]);
        }
        assert!(m.report(1.0 / 240.0).is_empty());
        let found = m.limit_findings(1.0 / 240.0);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].starts_with("left joint 6 measured past its limit by up to 0.0030 rad")
                && found[0].contains("(skill 4)"),
            "{found:?}"
        );
        // Past the limit and into the table: the collision is still seen.
        let into = [0.0, 0.5, 0.0, -1.57, 0.0, -std::f64::consts::TAU - 0.01];
        for i in 0..EVERY {
            m.step(1.0 + i as f64 / 240.0, 5, || vec![into]);
        }
        let seen = m.report(1.0 / 240.0);
        assert!(seen.len() == 1 && seen[0].contains("table"), "{seen:?}");
        assert_eq!(m.limit_findings(1.0 / 240.0).len(), 1);
    }

    #[test]
    fn an_arm_standing_clear_is_not_reported() {
        let mut m = monitor();
        let upright = [0.0, -1.57, 0.0, -1.57, 0.0, 0.0];
        for i in 0..4 * EVERY {
            m.step(i as f64 / 240.0, 1, || vec![upright]);
        }
        assert!(m.report(1.0 / 240.0).is_empty());
    }
}
