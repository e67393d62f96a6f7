//! Where the parts are in each snapshot. The CAD poses are those of the finished assembly (the
//! last snapshot); an earlier snapshot may put a part elsewhere (the block world builds one
//! tower, takes it apart and builds another, Sec. 7.2.4), and only its relations say where.

use nalgebra::{Isometry3, Translation3};

use crate::model::Assembly;

/// The pose of `child` in `parent`'s frame in snapshot `s` (an index into
/// `asm.snapshots`): the CAD relative pose if the last snapshot relates the pair (a loosened or
/// partly screwed state of the same pair is not modelled: the pair's final pose stands for it);
/// else, if snapshot `s` relates them, the child turned as in CAD with its surface centre on the
/// parent's, the relation's explicit distance along the parent's normal; else the CAD pose.
pub fn relative_in(asm: &Assembly, s: usize, child: usize, parent: usize) -> Isometry3<f64> {
    let cad = asm.parts[parent].pose.inverse() * asm.parts[child].pose;
    let pair = |r: &usize| asm.relations[*r].child == child && asm.relations[*r].parent == parent;
    let Some(last) = asm.snapshots.last() else {
        return cad;
    };
    if last.relations.iter().any(pair) {
        return cad;
    }
    let Some(&r) = asm
        .snapshots
        .get(s)
        .and_then(|sn| sn.relations.iter().find(|r| pair(r)))
    else {
        return cad;
    };
    let r = &asm.relations[r];
    let at =
        r.parent_surface.point + r.parent_surface.normal.into_inner() * r.distance.unwrap_or(0.0);
    let offset = at - cad.rotation * r.child_surface.point;
    Isometry3::from_parts(Translation3::from(offset), cad.rotation)
}

/// Per snapshot, every part's world pose: the grounded parts where CAD puts them, the others
/// chained from them through the snapshot's relations ([`relative_in`]); a part the chain does
/// not reach keeps its CAD pose. The last snapshot's poses are the CAD poses.
pub fn snapshot_poses(asm: &Assembly) -> Vec<Vec<Isometry3<f64>>> {
    (0..asm.snapshots.len())
        .map(|s| {
            let mut pose: Vec<Isometry3<f64>> = asm.parts.iter().map(|p| p.pose).collect();
            let mut known: Vec<bool> = asm.parts.iter().map(|p| p.grounded).collect();
            loop {
                let mut changed = false;
                for &r in &asm.snapshots[s].relations {
                    let (c, p) = (asm.relations[r].child, asm.relations[r].parent);
                    if known[p] && !known[c] {
                        pose[c] = pose[p] * relative_in(asm, s, c, p);
                        known[c] = true;
                        changed = true;
                    } else if known[c] && !known[p] {
                        pose[p] = pose[c] * relative_in(asm, s, c, p).inverse();
                        known[p] = true;
                        changed = true;
                    }
                }
                if !changed {
                    return pose;
                }
            }
        })
        .collect()
}
