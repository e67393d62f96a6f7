//! Screws driven with the screw tool ([`crate::backend::physics::ToolSpec`]): a screw that no
//! finger grasp lets an arm put in place (the WRS unit's M4 screws: the palm meets the base
//! beside the head, or the panel's plate under it) is held by the tip of a screwdriver the
//! gripper takes from its holder, the hand then `reach` further back along the screw's axis.
//!
//! The choice is made with the kitting scene ([`RapierBackend::kitting_turns`]): such a screw
//! waits in its tray standing on its tip, head up, and its Grasp first has the arm take its
//! tool (putting it back before any other part is taken with the fingers). The tool's grasps
//! are judged as the fingers' are, with the hand modelled holding the tool
//! ([`super::partners::Hypothesis::tool`]).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::skills::SLOW;
use super::RapierBackend;
use crate::backend::Failure;
use crate::interpret::SkillKind;
use crate::kinematics::poses::{self, PartFrames};

/// Turns about the screw's axis a tool grasp is tried at (the tool is round; the wrist is not).
const TOOL_TURNS: usize = 8;
/// How far above the holder the hand starts down onto the tool's handle and lifts it, metres.
const HOLDER_CLEARANCE: f64 = 0.06;
/// How much further than touching the tip is pressed onto the head to take a screw, metres.
const TIP_PRESS: f64 = 5e-4;

impl RapierBackend<'_> {
    /// Whether part `k` is driven by a Screw skill of the run.
    pub(super) fn is_screw(&self, k: usize) -> bool {
        let name = self.asm.parts[k].name.as_str();
        (self.sequence.skills.iter())
            .any(|s| s.kind == SkillKind::Screw && s.other.as_deref() == Some(name))
    }

    /// The tool's grasps of screw `k` (about its centre of mass): the tip on the middle of the
    /// head, along the screw's axis (the insertion's, in the screw's frame), so the tool
    /// centre point (the pads' tips) is the tool's reach further out; at [`TOOL_TURNS`] turns
    /// about the axis. Empty for a part without a box or an insertion.
    pub(super) fn tool_candidates(&self, k: usize) -> Vec<Isometry3<f64>> {
        let Some(r) = self.relation_of(|r| r.child == k) else {
            return Vec::new();
        };
        let Some(b) = self.analysis.parts[k].bbox_about_com else {
            return Vec::new();
        };
        let rel = &self.analysis.relations[r];
        // Out of the head: against the insertion, in the screw's axes.
        let out = rel.transform.rotation.inverse() * -rel.insertion_axis.into_inner();
        let centre = nalgebra::center(&b.min, &b.max).coords;
        let half = (b.max - b.min) / 2.0;
        let extent = out.x.abs() * half.x + out.y.abs() * half.y + out.z.abs() * half.z;
        let head = centre + out * extent;
        let tcp = head + out * self.options.tool.reach;
        let Some(up) = UnitQuaternion::rotation_between(&Vector3::z(), &out) else {
            return Vec::new();
        };
        (0..TOOL_TURNS)
            .map(|i| {
                let turn = UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    i as f64 * std::f64::consts::TAU / TOOL_TURNS as f64,
                );
                Isometry3::from_parts(Translation3::from(tcp), up * turn)
            })
            .collect()
    }

    /// `f` judged with arm `arm` holding its screw tool for part `k`: the hand modelled with
    /// it, `k`'s grasps the tool's ([`Self::grasp_candidates`]).
    pub(super) fn with_tool<R>(&self, arm: usize, k: usize, f: impl FnOnce(&Self) -> R) -> R {
        let before = self.hypothesis.tool.replace(Some((arm, k)));
        let out = f(self);
        self.hypothesis.tool.set(before);
        out
    }

    /// Whether arm `arm` is to be judged holding its screw tool: it does, or it is assumed to.
    pub(super) fn holds_tool(&self, arm: usize) -> bool {
        self.hypothesis.tool.get().is_some_and(|(a, _)| a == arm)
            || self.world.as_ref().is_some_and(|w| w.tool_mounted(arm))
    }

    /// Whether part `k`'s grasps are judged as the screw tool's.
    pub(super) fn tool_grasps_of(&self, k: usize) -> bool {
        self.hypothesis.tool.get().is_some_and(|(_, p)| p == k)
    }

    /// The tool's shapes as a hand holds it, in the flange frame.
    pub(super) fn tool_in_flange(&self) -> Vec<(Isometry3<f64>, rapier3d::prelude::SharedShape)> {
        let tool = &self.options.tool;
        let at = tool.in_flange(self.options.gripper.tcp);
        (tool.shapes().into_iter())
            .map(|(pose, shape)| (at * pose, shape))
            .collect()
    }

    /// Where arm `arm`'s screw tool stands (world): on its holder block, whose top centre
    /// this is, behind the arm's side of the build point ([`Workcell::tool_holders`]). `None`
    /// where the cell gives the arm no holder: it has no screw tool.
    ///
    /// [`Workcell::tool_holders`]: crate::backend::workcell::Workcell::tool_holders
    pub(super) fn tool_holder(&self, arm: usize) -> Option<Isometry3<f64>> {
        let &(x, y) = self.cell.tool_holders.get(arm)?;
        Some(Isometry3::translation(x, y, self.options.tool.holder[1]))
    }

    /// Whether arm `arm` can drive screw `k` with a screw tool: `k` is a screw and the arm has
    /// a tool.
    pub(super) fn tool_for(&self, arm: usize, k: usize) -> bool {
        self.tool_holder(arm).is_some() && self.is_screw(k)
    }

    /// The planner's name for arm `arm`'s screw tool standing in its holder.
    pub(super) fn tool_label(&self, arm: usize) -> String {
        format!("{} screw tool", self.arms[arm].name)
    }

    /// Arm `arm`'s hand takes its screw tool from its holder: over it, down around the handle
    /// (the pads opened on it), closed on it, lifted out. Nothing to do if it holds it already.
    pub(super) fn fetch_tool(&mut self, arm: usize) -> Result<(), Failure> {
        if self.world()?.tool_mounted(arm) {
            return Ok(());
        }
        let Some(parked) = self.world()?.tool_parked_pose(arm) else {
            return Err(Failure::Invalid(format!(
                "the {} arm has no screw tool in the cell",
                self.arms[arm].name
            )));
        };
        let (over, at) = self.tool_in_holder(arm, &parked)?;
        let open = self.options.tool.grip_width() + 2.0 * super::skills::GRASP_CLEARANCE;
        self.world()?.set_opening(arm, open);
        self.move_to_opening(arm, &over, Some(open))?;
        self.move_straight(arm, &at, SLOW)?;
        self.world()?.mount_tool(arm);
        self.settle(0.2)?;
        let shapes = self.tool_in_flange();
        if let Some(m) = &mut self.monitor {
            m.set_tool(arm, shapes);
        }
        self.move_straight(arm, &over, SLOW)
    }

    /// Arm `arm`'s hand puts its screw tool back in its holder: over it, down, the pads opened,
    /// up again. Nothing to do if it does not hold it.
    pub(super) fn park_tool(&mut self, arm: usize) -> Result<(), Failure> {
        if !self.world()?.tool_mounted(arm) {
            return Ok(());
        }
        let Some(parked) = self.world()?.tool_parked_pose(arm) else {
            return Ok(());
        };
        let (over, at) = self.tool_in_holder(arm, &parked)?;
        self.move_to(arm, &over)?;
        self.move_straight(arm, &at, SLOW)?;
        self.world()?.park_tool(arm);
        if let Some(m) = &mut self.monitor {
            m.set_tool(arm, Vec::new());
        }
        let open = self.options.tool.grip_width() + 2.0 * super::skills::GRASP_CLEARANCE;
        self.world()?.set_opening(arm, open);
        self.settle(0.2)?;
        self.move_straight(arm, &over, SLOW)
    }

    /// The flange poses over arm `arm`'s tool standing at `parked` and around its handle: of
    /// the turns about the tool's axis, the first whose both poses the arm reaches free.
    fn tool_in_holder(
        &self,
        arm: usize,
        parked: &Isometry3<f64>,
    ) -> Result<(Isometry3<f64>, Isometry3<f64>), Failure> {
        let tool = self.options.tool;
        let in_flange = tool.in_flange(self.options.gripper.tcp);
        // Around the handle the tool standing there is the hand's to take, and the tip of one
        // held comes down to just over the holder's block (ignored there all the same).
        let label = self.tool_label(arm);
        let holder = format!("{label} holder");
        let open = Some(tool.grip_width() + 2.0 * super::skills::GRASP_CLEARANCE);
        let mut first_why = None;
        for i in 0..TOOL_TURNS {
            let turn = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                i as f64 * std::f64::consts::TAU / TOOL_TURNS as f64,
            );
            let at = parked * turn * in_flange.inverse();
            let over = Translation3::new(0.0, 0.0, HOLDER_CLEARANCE) * at;
            let free = self.ik_free_opening(arm, &over, &[], open).and_then(|_| {
                self.ik_free_opening(arm, &at, &[label.as_str(), holder.as_str()], open)
            });
            match free {
                Ok(_) => return Ok((over, at)),
                Err(e) => {
                    first_why.get_or_insert(e);
                }
            }
        }
        Err(Failure::Unreachable(format!(
            "the {} arm cannot reach its screw tool in its holder ({})",
            self.arms[arm].name,
            first_why.map_or_else(String::new, |e| e.to_string())
        )))
    }

    /// Grasp with the screw tool: its grasp chosen as the fingers' are, the tool taken, the
    /// tip brought straight down the screw's axis onto its head and pressed on, the screw held
    /// once the tip touches it; then lifted and carried as any grasped part.
    pub(super) fn grasp_with_tool(&mut self, arm: usize, k: usize) -> Result<(), Failure> {
        let name = self.asm.parts[k].name.clone();
        let pose = self
            .world()?
            .pose(k)
            .ok_or_else(|| Failure::Invalid(format!("{name} has no geometry to grasp")))?;
        let frames = self.with_tool(arm, k, |b| b.choose_grasp(arm, k, &pose))?;
        self.fetch_tool(arm)?;
        self.tip_on(arm, k, &pose, &frames)?;
        self.take_up(arm, k, pose)
    }

    /// The tool's tip onto screw `k` lying at `pose` as `frames` take it: to the pre-contact
    /// pose, straight down the axis, pressed on; the screw held once the tip touches it (else
    /// backed out: a slip).
    fn tip_on(
        &mut self,
        arm: usize,
        k: usize,
        pose: &Isometry3<f64>,
        frames: &PartFrames,
    ) -> Result<(), Failure> {
        let name = self.asm.parts[k].name.clone();
        let approach = self.grasp_approach_of(k, pose, frames)?;
        let tcp = self.options.gripper.tcp;
        self.move_to(arm, &poses::flange_target(&approach.distant, tcp))?;
        let exact = poses::flange_target(&approach.exact, tcp);
        let pressed = exact * Translation3::new(0.0, 0.0, TIP_PRESS);
        self.move_straight(arm, &pressed, SLOW)?;
        if !self.settle_until(10, |w| w.tool_touches(arm, k))? {
            self.move_straight(arm, &poses::flange_target(&approach.distant, tcp), SLOW)?;
            return Err(Failure::Slip(format!(
                "the {} screw tool's tip came down without touching {name}'s head",
                self.arms[arm].name
            )));
        }
        // The pads hold the tool, not the screw.
        self.closed_on = None;
        self.world()?.stand_in_tray(k, false);
        self.world()?.hold(arm, k);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::super::test_support::{build_cell, with_backend, with_backend_mut};

    #[test]
    fn each_arm_takes_its_screw_tool_from_its_holder_and_puts_it_back() {
        with_backend_mut("fixtures/thesis/switch.json", |b, _| {
            build_cell(b);
            let tcp = b.options.gripper.tcp;
            for arm in 0..b.arms.len() {
                let parked = b.world.as_ref().unwrap().tool_parked_pose(arm).unwrap();
                b.fetch_tool(arm).unwrap();
                assert!(b.holds_tool(arm));
                // In the hand the tool's tip is its reach beyond the pads' tips, lifted out.
                let tip = b.flange_measured(arm) * b.options.tool.in_flange(tcp);
                let lifted = parked.inverse() * tip;
                assert!(
                    (lifted.translation.z - super::HOLDER_CLEARANCE).abs() < 3e-3,
                    "{lifted}"
                );
                assert!(lifted.translation.vector.xy().norm() < 3e-3, "{lifted}");
                // Pads stay on the handle, whatever is asked.
                b.world.as_mut().unwrap().set_opening(arm, 0.15);
                b.settle(0.3).unwrap();
                let opening = b.world.as_ref().unwrap().opening(arm).unwrap();
                assert!(
                    (opening - b.options.tool.grip_width()).abs() < 2e-3,
                    "{opening}"
                );
                b.park_tool(arm).unwrap();
                assert!(!b.holds_tool(arm));
                let opening = b.world.as_ref().unwrap().opening(arm).unwrap();
                assert!(opening > b.options.tool.grip_width() + 0.01, "{opening}");
            }
        });
    }

    #[test]
    fn a_screws_tool_grasps_put_the_tip_on_its_head_along_its_axis() {
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data/o2ac/wrs_assembly_2020/frames_to_mate.csv");
        if std::env::var_os("FLEXASM_O2AC_DIR").is_none() && !data.is_file() {
            eprintln!("skipped: no o2ac data at {}", data.display());
            return;
        }
        with_backend("fixtures/o2ac/wrs2020.yaml", |b, part| {
            let k = part("m4_screw:1");
            assert!(b.is_screw(k) && !b.is_screw(part("panel_motor:1")));
            let grasps = b.tool_candidates(k);
            assert_eq!(grasps.len(), super::TOOL_TURNS);
            let r = b.relation_of(|r| r.child == k).unwrap();
            let rel = &b.analysis.relations[r];
            let into = rel.transform.rotation.inverse() * rel.insertion_axis.into_inner();
            let bbox = b.analysis.parts[k].bbox_about_com.unwrap();
            for g in &grasps {
                // The gripper comes along the insertion (the grasp's −Z), from beyond the head.
                let approach = g.rotation * -Vector3::z();
                assert!((approach - into).norm() < 1e-9, "{approach}");
                // The pads' tips the tool's reach beyond the head's face, on the axis.
                let tcp = g.translation.vector;
                let head = (bbox.min.coords.dot(&into)).min(bbox.max.coords.dot(&into));
                let out = -(tcp.dot(&into) - head);
                assert!((out - b.options.tool.reach).abs() < 1e-9, "{out}");
            }
            // Turned about the axis, so the wrist can choose.
            let x0 = grasps[0].rotation * Vector3::x();
            let x1 = grasps[1].rotation * Vector3::x();
            assert!(x0.angle(&x1) > 0.5);
            // The fingers' grasps are not the tool's, nor another part's with the tool assumed.
            assert_ne!(b.grasp_candidates(k), grasps);
            let other = part("m4_screw:2");
            let assumed = b.with_tool(0, k, |b| (b.grasp_candidates(k), b.grasp_candidates(other)));
            assert_eq!(assumed.0, grasps);
            assert_eq!(assumed.1, b.grasp_candidates(other));
        });
    }
}
