//! One disassembly step: how a part leaves what remains (free directions by casting), and
//! which remaining part it was connected to.

use std::collections::BTreeSet;

use nalgebra::{Unit, Vector3};

use super::{Basis, InferredConnection, SEAT_GAP, TIP_GAP};
use crate::analyze::{contacts_exact, world_aabb};
use crate::check::Shapes;
use crate::model::{Assembly, RelationKind, Shape};

/// How a part leaves the remaining assembly.
pub(super) struct Removal {
    /// Removal direction (world).
    pub(super) away: Unit<Vector3<f64>>,
    /// Whether it leaves without collision.
    pub(super) free: bool,
    /// When not free: the parts hit, over all directions tried.
    pub(super) blockers: BTreeSet<usize>,
    /// When not free: the longest distance travelled before a hit.
    pub(super) travel: f64,
    /// The remaining neighbour it is seated on along the removal, and the seat distance.
    pub(super) seat: Option<(usize, f64)>,
}

pub(super) struct Context<'a> {
    pub(super) asm: &'a Assembly,
    pub(super) shapes: &'a Shapes<'a>,
    pub(super) adj: &'a [BTreeSet<usize>],
    pub(super) engaged: &'a [BTreeSet<usize>],
}

impl Context<'_> {
    /// Tries every candidate direction of `c` against the other remaining parts.
    pub(super) fn removal(&self, c: usize, remaining: &BTreeSet<usize>) -> Removal {
        let engaged: Vec<usize> = self.engaged[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let obstacles: Vec<usize> = remaining
            .iter()
            .copied()
            .filter(|&o| o != c && !engaged.contains(&o))
            .collect();
        let neighbours: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p) && !engaged.contains(p))
            .collect();
        // The removal must clear what the part touches; beyond that a robot can turn away.
        let near: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let mut best: Option<Removal> = None;
        let mut blockers = BTreeSet::new();
        let mut travel: f64 = 0.0;
        let mut first_dir = None;
        for away in self.directions(c, &engaged) {
            first_dir.get_or_insert(away);
            if let Some(hit) = self.shapes.escape(c, &away, &obstacles, &near) {
                blockers.insert(hit.obstacle);
                travel = travel.max(hit.travelled);
                continue;
            }
            let seat = self
                .shapes
                .escape(c, &-away, &obstacles, &near)
                .filter(|h| neighbours.contains(&h.obstacle) || h.travelled <= SEAT_GAP)
                .map(|h| (h.obstacle, h.travelled));
            let better = match (&best, seat) {
                (None, _) => true,
                (Some(b), Some(s)) => b.seat.is_none_or(|bs| s.1 < bs.1 - 1e-5),
                (Some(_), None) => false,
            };
            if better {
                best = Some(Removal {
                    away,
                    free: true,
                    blockers: BTreeSet::new(),
                    travel: f64::INFINITY,
                    seat,
                });
            }
            // An engaged part keeps the first free axis: its own comes first.
            if !engaged.is_empty() {
                break;
            }
        }
        best.unwrap_or(Removal {
            away: first_dir.unwrap_or(Vector3::z_axis()),
            free: false,
            blockers,
            travel,
            seat: None,
        })
    }

    /// Candidate removal directions of `c`, most plausible first: for an engaged part ± its
    /// own odd axis, then ± its partners'; otherwise ± its frame axes, then ± the world axes.
    fn directions(&self, c: usize, engaged: &[usize]) -> Vec<Unit<Vector3<f64>>> {
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        if engaged.is_empty() {
            let r = self.asm.parts[c].pose.rotation;
            axes.extend([r * Vector3::z(), r * Vector3::x(), r * Vector3::y()]);
            axes.extend([Vector3::z(), Vector3::x(), Vector3::y()]);
        } else {
            axes.extend(
                std::iter::once(c)
                    .chain(engaged.iter().copied())
                    .filter_map(|p| self.odd_axis(p)),
            );
        }
        let mut out: Vec<Unit<Vector3<f64>>> = Vec::new();
        for a in axes {
            for v in [a, -a] {
                let v = Unit::new_normalize(v);
                if !out.iter().any(|u| u.dot(&v) > 0.9998) {
                    out.push(v);
                }
            }
        }
        out
    }

    /// The axis of a part's bounding box whose extent differs most from the other two (a
    /// screw's length, a washer's thickness), in the world frame.
    fn odd_axis(&self, p: usize) -> Option<Vector3<f64>> {
        let part = &self.asm.parts[p];
        let b = part.bounding_box?;
        let e = b.max - b.min;
        let mut k = [0usize, 1, 2];
        k.sort_by(|&i, &j| e[i].total_cmp(&e[j]));
        let (lo, mid, hi) = (e[k[0]], e[k[1]], e[k[2]]);
        let axis = if hi - mid > mid - lo { k[2] } else { k[0] };
        Some(part.pose.rotation * Vector3::ith(axis, 1.0))
    }

    /// The connection of removed part `c` to its parent among `remaining`, if it has one.
    pub(super) fn connection(
        &self,
        c: usize,
        r: &Removal,
        remaining: &BTreeSet<usize>,
        bolt: bool,
    ) -> Option<InferredConnection> {
        let into = -r.away;
        let own = world_aabb(&self.asm.parts[c])?;
        // How far along the axis the part's box overlaps a neighbour's (where its tip is).
        // Where along the axis the part's box overlaps a neighbour's: (far end, near end). The
        // deepest neighbour holds its tip; on a tie the one whose overlap starts deeper.
        let reach = |p: usize| {
            world_aabb(&self.asm.parts[p])
                .map(|b| {
                    let (mut far, mut near) = (0.0, 0.0);
                    for k in 0..3 {
                        let (lo, hi) = (b.min[k].max(own.min[k]), b.max[k].min(own.max[k]));
                        let (f, n) = if into[k] > 0.0 { (hi, lo) } else { (lo, hi) };
                        far += into[k] * f;
                        near += into[k] * n;
                    }
                    (far, near)
                })
                .unwrap_or((f64::NEG_INFINITY, f64::NEG_INFINITY))
        };
        let deepest = |ps: &[usize]| {
            ps.iter().copied().max_by(|&a, &b| {
                let (ra, rb) = (reach(a), reach(b));
                if (ra.0 - rb.0).abs() <= 1e-6 {
                    ra.1.total_cmp(&rb.1)
                } else {
                    ra.0.total_cmp(&rb.0)
                }
            })
        };
        // A primitive that encloses the whole part is an envelope (a case, a cover, a belt
        // loop), not what the part is fixed in, unless nothing else holds it.
        let encloses = |p: usize| {
            world_aabb(&self.asm.parts[p]).is_some_and(|b| {
                !matches!(self.asm.parts[p].shape, Some(Shape::Mesh { .. }))
                    && (0..3)
                        .all(|k| b.min[k] <= own.min[k] + 1e-9 && own.max[k] <= b.max[k] + 1e-9)
            })
        };
        let mut engaged: Vec<usize> = self.engaged[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        if engaged.iter().any(|&p| !encloses(p)) {
            engaged.retain(|&p| !encloses(p));
        }
        let neighbours: Vec<usize> = self.adj[c]
            .iter()
            .copied()
            .filter(|p| remaining.contains(p))
            .collect();
        let name = |p: usize| self.asm.parts[p].name.as_str();
        let screw = self.screw_like(c, &into);
        let tapped = screw && !bolt;
        let mesh = matches!(self.asm.parts[c].shape, Some(Shape::Mesh { .. }));
        let depth = |p: usize| self.shapes.depth(c, &into, p);
        let engaged_parent = if mesh {
            engaged
                .iter()
                .copied()
                .max_by(|&a, &b| depth(a).total_cmp(&depth(b)))
        } else {
            deepest(&engaged)
        };
        let (parent, basis, mut confidence, reason) = if let Some(p) = engaged_parent {
            let reason = if engaged.len() == 1 {
                format!("overlaps {} at its final pose (thread or fit)", name(p))
            } else {
                format!(
                    "overlaps {} parts; {} holds it deepest",
                    engaged.len(),
                    name(p)
                )
            };
            (
                p,
                Basis::Engaged,
                if engaged.len() == 1 { 0.9 } else { 0.7 },
                reason,
            )
        } else if let Some(p) = tapped
            .then(|| {
                let near: Vec<usize> = remaining
                    .iter()
                    .copied()
                    .filter(|&p| {
                        neighbours.contains(&p)
                            || !contacts_exact(self.asm, &[c, p], TIP_GAP).is_empty()
                    })
                    .collect();
                deepest(&near).filter(|_| near.len() > 1)
            })
            .flatten()
        {
            let reason = format!("screw-like: its tip is in {}", name(p));
            (p, Basis::Tip, 0.7, reason)
        } else if let Some((p, t)) = r.seat {
            let reason = format!(
                "seated on {} ({:.2} mm back along the axis)",
                name(p),
                t * 1e3
            );
            (p, Basis::Seated, 0.8, reason)
        } else {
            let mid = nalgebra::center(&own.min, &own.max);
            let d = |p: usize| {
                world_aabb(&self.asm.parts[p])
                    .map(|b| (nalgebra::center(&b.min, &b.max) - mid).norm())
                    .unwrap_or(f64::INFINITY)
            };
            let p = neighbours
                .iter()
                .copied()
                .min_by(|&a, &b| d(a).total_cmp(&d(b)))?;
            (p, Basis::Touching, 0.4, format!("touches {}", name(p)))
        };
        let mut reason = reason;
        if !r.free {
            confidence *= 0.5;
            reason.push_str("; no free direction, removed as the least blocked part");
        }
        let kind = match basis {
            Basis::Engaged | Basis::Tip if screw => RelationKind::Rigid,
            Basis::Engaged => RelationKind::Insert,
            _ => RelationKind::Mate,
        };
        Some(InferredConnection {
            parent,
            child: c,
            axis: into.into_inner().into(),
            offset: self.shapes.depth(c, &into, parent),
            kind,
            basis,
            free: r.free,
            confidence,
            reason,
        })
    }

    /// Whether `c` is long and thin along `axis` (a screw or bolt).
    fn screw_like(&self, c: usize, axis: &Unit<Vector3<f64>>) -> bool {
        let Some(b) = self.asm.parts[c].bounding_box else {
            return false;
        };
        let e = b.max - b.min;
        let local = self.asm.parts[c].pose.rotation.inverse() * axis.into_inner();
        let k = local.iamax();
        let across = (0..3).filter(|&i| i != k).map(|i| e[i]).fold(0.0, f64::max);
        e[k] >= 1.3 * across
    }
}
