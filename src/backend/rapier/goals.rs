//! Where a part goes and how it gets there: its assembled pose on its parent in the current
//! snapshot (measured parent, stacked free parts kept true to the grounded part), the relation
//! and insertion axis that place it, the distance of the pre-contact pose (Eq. 7.4–7.8), and
//! whether what a part goes through is in its place.

use nalgebra::{Isometry3, Translation3, Unit, Vector3};
use rapier3d::prelude::SharedShape;

use super::skills::{planner_shape, MARGIN};
use super::RapierBackend;

/// Height of the standby pose above the build point, metres.
const STANDBY_HEIGHT: f64 = 0.25;
/// How far to the arm's side of the build point the standby pose is, metres.
const STANDBY_SIDE: f64 = 0.12;
use crate::backend::motion::to_parry;
use crate::backend::Failure;
use crate::interpret::SkillKind;
use crate::kinematics::poses::{self, PartFrames};

impl RapierBackend<'_> {
    /// Refuses to take part `k` for the Grasp numbered `at` if it goes through a part (their
    /// shapes overlap when assembled: a screw through a cap) that the plan puts in before this
    /// Grasp and that is not in its place: let go and not stayed, or never put in.
    pub(super) fn goes_through_missing(&self, k: usize, at: usize) -> Result<(), Failure> {
        if self.in_place(k) {
            return Ok(());
        }
        let put_in_before = |j: usize| {
            let name = self.asm.parts[j].name.as_str();
            (self.sequence.skills.iter()).any(|s| {
                s.index < at
                    && s.moved() == Some(name)
                    && matches!(
                        s.kind,
                        SkillKind::Insert | SkillKind::Screw | SkillKind::Shift
                    )
            })
        };
        let missing = |j: usize| {
            let through = self.world.as_ref().is_some_and(|w| w.is_filtered(k, j));
            through && (self.strayed.contains(&j) || (put_in_before(j) && !self.in_place(j)))
        };
        match (0..self.asm.parts.len()).find(|&j| j != k && missing(j)) {
            Some(j) => Err(Failure::Invalid(format!(
                "{} goes through {}, which is not in its place",
                self.asm.parts[k].name, self.asm.parts[j].name
            ))),
            None => Ok(()),
        }
    }

    /// Where part `k` goes in the world: its pose in the current command's snapshot.
    pub(super) fn goal_pose(&self, k: usize) -> Isometry3<f64> {
        let pose = self
            .snapshot_poses
            .get(self.snapshot)
            .map_or(self.asm.parts[k].pose, |poses| poses[k]);
        self.cell.assembly_location * pose
    }

    /// Where arm `arm` holds part `k` waiting for its insertion (the standby pose): in its
    /// assembled orientation, its centre of mass above the build point on the arm's side, or
    /// right above it where the other arm will put a part on it there (within both arms' reach).
    pub(super) fn standby_pose(&self, arm: usize, k: usize) -> Isometry3<f64> {
        let build = self.cell.assembly_location.translation.vector;
        let base = self.arms[arm].base.translation.vector;
        let side = if self.partner.in_air.get(k).copied().unwrap_or(false) {
            Vector3::zeros()
        } else {
            Vector3::new(base.x - build.x, 0.0, 0.0).normalize() * STANDBY_SIDE
        };
        let rotation = self.cell.assembly_location.rotation * self.asm.parts[k].pose.rotation;
        let com = self.asm.parts[k].center_of_mass.coords;
        let at = build + side + Vector3::new(0.0, 0.0, STANDBY_HEIGHT) - rotation * com;
        Isometry3::from_parts(Translation3::from(at), rotation)
    }

    /// Where part `k`'s parent is when `k` is first inserted onto it: held in the air at the
    /// standby pose by the other arm (the perfume's straw, the BDU's shafts), else at its final
    /// pose. `None` for a part never inserted.
    pub(super) fn first_parent(&self, k: usize) -> Option<(usize, Isometry3<f64>)> {
        if let Some(&Some(parent)) = self.partner.onto_in_air.get(k) {
            let holder = self.pickers.get(parent).copied().flatten().unwrap_or(0);
            return Some((parent, self.standby_pose(holder, parent)));
        }
        let r = self.relation_of(|r| r.child == k)?;
        let parent = self.asm.relations[r].parent;
        Some((parent, self.goal_pose(parent)))
    }

    /// Where part `k`'s first insertion puts it in the world: its final pose, or, inserted onto
    /// a part held in the air, that pose relative to its parent where the parent is held.
    pub(super) fn insertion_goal(&self, k: usize) -> Isometry3<f64> {
        match self.partner.onto_in_air.get(k).copied().flatten() {
            Some(parent) => self.first_parent(k).map_or(self.goal_pose(k), |(_, at)| {
                at * self.goal_pose(parent).inverse() * self.goal_pose(k)
            }),
            None => self.goal_pose(k),
        }
    }

    /// Where part `k` will be at the pre-contact pose of its first insertion
    /// ([`Self::insertion_goal`]): moved back from there along the insertion axis by the
    /// approach distance.
    pub(super) fn insertion_distant(&self, k: usize) -> Option<Isometry3<f64>> {
        let (parent, at) = self.first_parent(k)?;
        let axis = at.rotation
            * self
                .insertion_axis_local(k, parent, self.snapshot)?
                .into_inner();
        let distance = self.approach_distance_at(k, parent, &at);
        Some(Translation3::from(-axis * distance) * self.insertion_goal(k))
    }

    /// The world pose of `child` assembled on `parent` where `parent` is now. A part that only
    /// rests on a placed parent (no tight fit) is put, across the insertion axis, where it
    /// belongs relative to the grounded part, so that the small offsets of a stack of free
    /// parts do not add up (at most 2 mm of correction; along the axis it sits on the parent).
    pub(super) fn target(&self, child: usize, parent: usize) -> Option<Isometry3<f64>> {
        self.target_in(child, parent, self.snapshot)
    }

    /// [`Self::target`] in snapshot `s`.
    pub(super) fn target_in(
        &self,
        child: usize,
        parent: usize,
        s: usize,
    ) -> Option<Isometry3<f64>> {
        let w = self.world.as_ref()?;
        let on_parent = w.pose(parent)? * crate::analyze::relative_in(self.asm, s, child, parent);
        let g = self.asm.parts.iter().position(|p| p.grounded)?;
        if self.carrier(parent).is_some() || w.is_filtered(child, parent) || parent == g {
            return Some(on_parent);
        }
        let poses = self.snapshot_poses.get(s)?;
        let belongs = w.pose(g)? * poses[g].inverse() * poses[child];
        let axis = self.insertion_axis_in(child, parent, s).into_inner();
        let d = belongs.translation.vector - on_parent.translation.vector;
        let across = d - axis * axis.dot(&d);
        if across.norm() > 2e-3 {
            return Some(on_parent);
        }
        Some(Translation3::from(across) * on_parent)
    }

    /// The pose of `child` in `parent`'s frame in the current command's snapshot.
    pub(super) fn relative(&self, child: usize, parent: usize) -> Isometry3<f64> {
        crate::analyze::relative_in(self.asm, self.snapshot, child, parent)
    }

    /// The relation placing `child` on `parent`: the current snapshot's, else the last one.
    pub(super) fn relation(&self, child: usize, parent: usize) -> Option<usize> {
        self.relation_of(|r| r.parent == parent && r.child == child)
    }

    /// [`Self::relation`] between `a` and `b` either way round: the one with `a` the child
    /// first, else the one with `b` the child (a plan can move a model's parent onto its child).
    pub(super) fn relation_either(&self, a: usize, b: usize) -> Option<usize> {
        self.relation(a, b).or_else(|| self.relation(b, a))
    }

    /// The first relation of the current snapshot that `pick` accepts, else the last of the
    /// model's relations that it accepts.
    pub(super) fn relation_of(
        &self,
        pick: impl Fn(&crate::model::Relation) -> bool,
    ) -> Option<usize> {
        self.relation_in(self.snapshot, pick)
    }

    /// [`Self::relation_of`] in snapshot `s`.
    fn relation_in(
        &self,
        s: usize,
        pick: impl Fn(&crate::model::Relation) -> bool,
    ) -> Option<usize> {
        self.asm
            .snapshots
            .get(s)
            .and_then(|s| {
                s.relations
                    .iter()
                    .copied()
                    .find(|&r| pick(&self.asm.relations[r]))
            })
            .or_else(|| self.asm.relations.iter().rposition(&pick))
    }

    /// The insertion direction of `child` into `parent`, in the world (down if no relation
    /// names one).
    pub(super) fn insertion_axis(&self, child: usize, parent: usize) -> Unit<Vector3<f64>> {
        self.insertion_axis_in(child, parent, self.snapshot)
    }

    /// [`Self::insertion_axis`] by the relation of snapshot `s`.
    fn insertion_axis_in(&self, child: usize, parent: usize, s: usize) -> Unit<Vector3<f64>> {
        let pose = self
            .world
            .as_ref()
            .and_then(|w| w.pose(parent))
            .unwrap_or_else(Isometry3::identity);
        match self.insertion_axis_local(child, parent, s) {
            Some(axis) => Unit::new_normalize(pose.rotation * axis.into_inner()),
            None => -Vector3::z_axis(),
        }
    }

    /// The insertion direction of `child` into `parent` in `parent`'s frame, by the relation of
    /// snapshot `s` that joins them either way: a relation the other way round (the bearing
    /// housing onto the BDU's idler shaft, which the plan moves into the housing instead) moves
    /// `child` against its axis, turned into `parent`'s frame. `None` where none joins them.
    pub(super) fn insertion_axis_local(
        &self,
        child: usize,
        parent: usize,
        s: usize,
    ) -> Option<Unit<Vector3<f64>>> {
        if let Some(r) = self.relation_in(s, |r| r.parent == parent && r.child == child) {
            return Some(self.analysis.relations[r].insertion_axis);
        }
        let r = self.relation_in(s, |r| r.parent == child && r.child == parent)?;
        let turn = crate::analyze::relative_in(self.asm, s, child, parent).rotation;
        Some(Unit::new_normalize(
            -(turn * self.analysis.relations[r].insertion_axis.into_inner()),
        ))
    }

    /// The distance of the pre-contact pose from the assembled pose along the insertion axis.
    /// Past the parent's box (Eq. 7.4–7.8), and further while the part's box there is within
    /// the planner's reach of another part's box as it lies now (a neighbour flush with the
    /// place, as in the block world), at most 0.25 m.
    pub(super) fn approach_distance(&self, k: usize, onto: usize) -> f64 {
        match self.target(k, onto) {
            Some(target) => self.approach_distance_from(k, onto, &target),
            None => 0.08,
        }
    }

    /// [`Self::approach_distance`] for `k` at `target` (world) on `onto`.
    pub(super) fn approach_distance_from(
        &self,
        k: usize,
        onto: usize,
        target: &Isometry3<f64>,
    ) -> f64 {
        let Some(w) = self.world.as_ref() else {
            return 0.08;
        };
        let Some(parent_pose) = w.pose(onto) else {
            return 0.08;
        };
        let mut distance = self.approach_distance_at(k, onto, &parent_pose);
        let axis = self.insertion_axis(k, onto).into_inner();
        // The part and what is linked to it (a motor's shaft), each where it will be.
        let Some(seen) = w.pose(k) else {
            return distance;
        };
        let moving: Vec<(bool, Isometry3<f64>, SharedShape)> = self
            .moving_with(k)
            .into_iter()
            .filter_map(|j| {
                let (l, s) = planner_shape(&self.asm.parts[j])?;
                Some((j == k, target * seen.inverse() * w.pose(j)? * l, s))
            })
            .collect();
        // The parent too, for what comes with the part (the part itself clears its parent's
        // box above): a shaft through the plate its motor goes onto.
        let neighbours: Vec<(bool, Isometry3<f64>, SharedShape)> = (0..self.asm.parts.len())
            .filter(|&j| j != k && (j == onto || self.carrier(j).is_none()))
            .filter_map(|j| {
                let (l, s) = self.obstacle_shape(j)?;
                Some((j == onto, w.pose(j)? * l, s))
            })
            .collect();
        let near = |d: f64| {
            moving.iter().any(|(itself, placed, shape)| {
                let at = to_parry(&(Translation3::from(-axis * d) * placed));
                neighbours
                    .iter()
                    .filter(|n| !(*itself && n.0))
                    .any(|(_, pose, s)| {
                        // `contact`, not `distance`: wrong between a cuboid and a cylinder.
                        let (p, q) = (to_parry(pose), 0.01f32);
                        rapier3d::parry::query::contact(&at, &**shape, &p, &**s, q)
                            .is_ok_and(|c| c.is_some_and(|c| c.dist < q))
                    })
            })
        };
        while distance < 0.25 && near(distance) {
            distance += 0.01;
        }
        distance.min(0.25)
    }

    /// Part `k` and every part linked to it, directly or through others, or delivered in it
    /// (a shaft in its motor): what moves when `k` moves.
    pub(super) fn group(&self, k: usize) -> Vec<usize> {
        let leads_to_k = |mut j: usize| {
            for _ in 0..self.asm.parts.len() {
                if j == k {
                    return true;
                }
                // Linked in the cell, or (before it is built) delivered in its parent.
                let delivered = || {
                    let r = self.asm.relations.iter();
                    r.filter(|r| r.presatisfied && r.child == j)
                        .map(|r| r.parent)
                        .next()
                };
                match self
                    .links
                    .get(&j)
                    .map(|&(parent, _)| parent)
                    .or_else(delivered)
                {
                    Some(parent) => j = parent,
                    None => return false,
                }
            }
            false
        };
        (0..self.asm.parts.len())
            .filter(|&j| leads_to_k(j))
            .collect()
    }

    /// [`Self::group`] of the subassembly `k` belongs to: from the part it is linked onto
    /// while that is not in place (held in the air: the perfume's straw, which the spring
    /// pressed onto it carries into the bottle), else `k`'s own.
    pub(super) fn moving_with(&self, k: usize) -> Vec<usize> {
        let mut root = k;
        for _ in 0..self.asm.parts.len() {
            match self.in_air_parent(root) {
                Some(p) => root = p,
                None => break,
            }
        }
        self.group(root)
    }

    /// The part `k` is linked onto while that one is not in place (a subassembly built in
    /// the air), if any.
    pub(super) fn in_air_parent(&self, k: usize) -> Option<usize> {
        let &(p, _) = self.links.get(&k)?;
        (!self.in_place(p)).then_some(p)
    }

    /// [`Self::approach_distance`] with the parent at `parent_pose`.
    pub(super) fn approach_distance_at(
        &self,
        k: usize,
        onto: usize,
        parent_pose: &Isometry3<f64>,
    ) -> f64 {
        // The relation either way round, its axis in `onto`'s frame (the BDU's idler shaft goes
        // into the bearing housing that the model has on it).
        let (Some(r), Some(axis)) = (
            self.relation_either(k, onto),
            self.insertion_axis_local(k, onto, self.snapshot),
        ) else {
            return 0.08;
        };
        let parent = PartFrames::new(&self.asm.parts[onto], &self.analysis.parts[onto]);
        let child = PartFrames::new(&self.asm.parts[k], &self.analysis.parts[k]);
        // The child where the current snapshot puts it (not always its CAD place).
        let relation = crate::analyze::RelationGeometry {
            transform: self.relative(k, onto),
            offset: self.analysis.relations[r].offset,
            insertion_axis: axis,
        };
        poses::insert_approach(parent_pose, &parent, &relation, &child, MARGIN)
            .map_or(0.08, |a| a.distance.min(0.25))
    }
}

/// The default cell for `asm` with the assembly turned to present its insertions to the arms
/// that make them.
pub(super) fn presented_cell(
    asm: &crate::model::Assembly,
    analysis: &crate::analyze::Analysis,
    pickers: &[Option<usize>],
) -> crate::backend::workcell::Workcell {
    use crate::backend::workcell::Workcell;
    let yaw = Workcell::for_assembly(asm).presenting_yaw(&directions(asm, analysis, pickers));
    Workcell::for_assembly_turned(asm, yaw)
}

/// Every insertion's direction in the assembly frame (the way the part moves into place) with
/// the arm that picks the part, for [`Workcell::presenting_yaw`](crate::backend::workcell::Workcell::presenting_yaw);
/// delivered parts and parts no arm picks are left out.
fn directions(
    asm: &crate::model::Assembly,
    analysis: &crate::analyze::Analysis,
    pickers: &[Option<usize>],
) -> Vec<(Vector3<f64>, usize)> {
    (asm.relations.iter().zip(&analysis.relations))
        .filter(|(r, _)| !r.presatisfied)
        .filter_map(|(r, g)| {
            let arm = pickers.get(r.child).copied().flatten()?;
            let parent = &asm.parts[r.parent];
            Some((parent.pose.rotation * g.insertion_axis.into_inner(), arm))
        })
        .collect()
}
