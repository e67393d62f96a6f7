//! The contact matrix of a snapshot by the thesis's heuristic (Sec. 5.1.3.3): two parts are in
//! contact when their world-aligned bounding boxes, grown by the tolerance, intersect.
//!
//! Exact mesh proximity comes with the geometry stage; this heuristic stays available beside it.

use nalgebra::Point3;

use crate::model::{Aabb, Assembly, Part};

/// The world-aligned box around a part's bounding box at its final pose.
pub fn world_aabb(part: &Part) -> Option<Aabb> {
    let b = part.bounding_box?;
    let mut min = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut max = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for corner in 0..8 {
        let local = Point3::new(
            if corner & 1 == 0 { b.min.x } else { b.max.x },
            if corner & 2 == 0 { b.min.y } else { b.max.y },
            if corner & 4 == 0 { b.min.z } else { b.max.z },
        );
        let w = part.pose * local;
        min = min.inf(&w);
        max = max.sup(&w);
    }
    Some(Aabb { min, max })
}

/// Part pairs `(i, j)`, `i < j`, of `parts` in contact, sorted.
///
/// Sweep and prune along X keeps large assemblies near-linear instead of quadratic.
pub fn contacts_bbox(asm: &Assembly, parts: &[usize], tolerance: f64) -> Vec<(usize, usize)> {
    let mut boxes: Vec<(usize, Aabb)> = parts
        .iter()
        .filter_map(|&p| world_aabb(&asm.parts[p]).map(|b| (p, b)))
        .collect();
    boxes.sort_by(|a, b| a.1.min.x.total_cmp(&b.1.min.x));
    let mut out = Vec::new();
    for i in 0..boxes.len() {
        let (pi, a) = &boxes[i];
        for (pj, b) in &boxes[i + 1..] {
            if b.min.x > a.max.x + tolerance {
                break;
            }
            let touches = (0..3)
                .all(|k| a.min[k] <= b.max[k] + tolerance && b.min[k] <= a.max[k] + tolerance);
            if touches {
                out.push(((*pi).min(*pj), (*pi).max(*pj)));
            }
        }
    }
    out.sort_unstable();
    out
}
