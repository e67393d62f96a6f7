//! Which contacts the physics computes: not between parts that overlap at their assembled poses
//! (a filled hole, a screw through a plate without a hole), nor between parts fixed to each
//! other, directly or through others (a pulley and a spacer both pressed onto one shaft).
//!
//! Two parts fixed together cannot move apart, so their contact can only fight the joints: the
//! spacer flush against the pulley on the BDU's idler shaft pushed the whole shaft out of its
//! bearing at a steady 1 cm/s once the hand let go (the iterative solver turns the fight between
//! a contact and the joints into a drift).

use std::collections::{HashMap, HashSet};

use rapier3d::prelude::*;

/// An unordered pair of bodies.
pub(super) type Pair = (RigidBodyHandle, RigidBodyHandle);

/// The contact filter, a rapier physics hook.
#[derive(Default)]
pub(super) struct ContactFilter {
    /// Pairs overlapping at their assembled poses (fixed for the run).
    pub overlapping: HashSet<Pair>,
    /// Pairs within one cluster of parts fixed to each other (kept up to date by
    /// [`Self::fixed`] and [`Self::unfixed`]).
    rigid: HashSet<Pair>,
    /// The fixed joints between two parts, with their bodies.
    joints: HashMap<ImpulseJointHandle, Pair>,
}

/// The unordered key of `a` and `b`.
pub(super) fn key(a: RigidBodyHandle, b: RigidBodyHandle) -> Pair {
    if a.into_raw_parts() <= b.into_raw_parts() {
        (a, b)
    } else {
        (b, a)
    }
}

impl ContactFilter {
    /// Records a fixed joint between two parts' bodies.
    pub fn fixed(&mut self, joint: ImpulseJointHandle, a: RigidBodyHandle, b: RigidBodyHandle) {
        self.joints.insert(joint, (a, b));
        self.cluster();
    }

    /// Forgets a joint removed (a fixed one or any other: then nothing changes).
    pub fn unfixed(&mut self, joint: ImpulseJointHandle) {
        if self.joints.remove(&joint).is_some() {
            self.cluster();
        }
    }

    /// Recomputes the pairs within each cluster of parts fixed to each other.
    fn cluster(&mut self) {
        let mut next: HashMap<RigidBodyHandle, Vec<RigidBodyHandle>> = HashMap::new();
        for &(a, b) in self.joints.values() {
            next.entry(a).or_default().push(b);
            next.entry(b).or_default().push(a);
        }
        self.rigid.clear();
        let mut seen = HashSet::new();
        for &start in next.keys() {
            if !seen.insert(start) {
                continue;
            }
            let (mut cluster, mut stack) = (vec![start], vec![start]);
            while let Some(x) = stack.pop() {
                for &y in &next[&x] {
                    if seen.insert(y) {
                        cluster.push(y);
                        stack.push(y);
                    }
                }
            }
            for (i, &a) in cluster.iter().enumerate() {
                for &b in &cluster[i + 1..] {
                    self.rigid.insert(key(a, b));
                }
            }
        }
    }
}

impl PhysicsHooks for ContactFilter {
    fn filter_contact_pair(&self, c: &PairFilterContext) -> Option<SolverFlags> {
        match (c.rigid_body1, c.rigid_body2) {
            (Some(a), Some(b)) => {
                let k = key(a, b);
                if self.overlapping.contains(&k) || self.rigid.contains(&k) {
                    None
                } else {
                    Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
                }
            }
            _ => Some(SolverFlags::COMPUTE_RIGID_IMPULSES),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_fixed_through_a_third_form_one_cluster_until_a_joint_goes() {
        let mut bodies = RigidBodySet::new();
        let mut joints = ImpulseJointSet::new();
        let [shaft, pulley, spacer, other] =
            [(); 4].map(|_| bodies.insert(RigidBodyBuilder::dynamic()));
        let mut f = ContactFilter::default();
        let j1 = joints.insert(shaft, pulley, FixedJointBuilder::new(), true);
        let j2 = joints.insert(shaft, spacer, FixedJointBuilder::new(), true);
        f.fixed(j1, shaft, pulley);
        f.fixed(j2, shaft, spacer);
        assert!(f.rigid.contains(&key(spacer, pulley)));
        assert!(f.rigid.contains(&key(pulley, shaft)));
        assert!(!f.rigid.iter().any(|&(a, b)| a == other || b == other));
        f.unfixed(j2);
        assert!(!f.rigid.contains(&key(spacer, pulley)));
        assert!(f.rigid.contains(&key(pulley, shaft)));
    }
}
