//! How steadily a mesh stands on a flat surface in a given orientation: where the backend lays
//! a part out in its tray, a part that the first pad to touch it tips over cannot be taken as
//! the planner chose (the WRS bearing panel, stood on its 5 mm edge, tipped 12° as the pads
//! closed and no longer fitted its place).

use nalgebra::{Point2, Point3, UnitQuaternion};

use super::Mesh;

/// How far above its lowest point a mesh point still counts as resting on the surface, metres:
/// a round part lying on its side rests on a band this deep, not on one line of points.
const SUPPORT_DEPTH: f64 = 0.001;

/// The steadiness of `mesh` turned by `turn` (world from part frame) and set down on a level
/// surface: the horizontal distance from its centroid to the nearest edge of its footprint (the
/// convex hull of the points within [`SUPPORT_DEPTH`] of its lowest), over the centroid's height
/// above the surface. That ratio is the tangent of the tilt at which it falls over; negative if
/// the centroid is not over the footprint at all. `None` for a mesh without points.
pub fn steadiness(mesh: &Mesh, turn: &UnitQuaternion<f64>) -> Option<f64> {
    steadiness_of(&mesh.vertices, &mesh.centroid, turn)
}

/// [`steadiness`] of the solid with corner points `vertices` and centroid `centroid`.
fn steadiness_of(
    vertices: &[Point3<f64>],
    centroid: &Point3<f64>,
    turn: &UnitQuaternion<f64>,
) -> Option<f64> {
    let points: Vec<_> = vertices.iter().map(|v| turn * v).collect();
    let low = points.iter().map(|p| p.z).reduce(f64::min)?;
    let support: Vec<Point2<f64>> = (points.iter())
        .filter(|p| p.z <= low + SUPPORT_DEPTH)
        .map(|p| Point2::new(p.x, p.y))
        .collect();
    let centroid = turn * centroid;
    let height = (centroid.z - low).max(1e-9);
    let hull = convex_hull(support);
    let c = Point2::new(centroid.x, centroid.y);
    let margin = match hull.len() {
        0 => return None,
        // A point or a line: nothing to stand on but a knife edge.
        1 | 2 => 0.0,
        n => (0..n)
            .map(|i| {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                let edge = b - a;
                // Counter-clockwise hull: inside is to the left of every edge.
                (edge.x * (c.y - a.y) - edge.y * (c.x - a.x)) / edge.norm().max(1e-12)
            })
            .fold(f64::INFINITY, f64::min),
    };
    Some(margin / height)
}

/// The convex hull of `points`, counter-clockwise, without collinear points (Andrew's
/// monotone chain).
fn convex_hull(mut points: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup_by(|a, b| (*a - *b).norm() < 1e-9);
    if points.len() < 3 {
        return points;
    }
    let cross = |o: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(points.len() * 2);
    for pass in [
        &points[..],
        &points.iter().rev().copied().collect::<Vec<_>>()[..],
    ] {
        let start = hull.len();
        for &p in pass {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// The corners of a box `size` with one corner at the origin, and its centre.
    fn block(size: [f64; 3]) -> (Vec<Point3<f64>>, Point3<f64>) {
        let corners = (0..8)
            .map(|i| {
                let bit = |k: usize| if i >> k & 1 == 1 { size[k] } else { 0.0 };
                Point3::new(bit(0), bit(1), bit(2))
            })
            .collect();
        (corners, Point3::from(Vector3::from(size) / 2.0))
    }

    #[test]
    fn a_plate_lies_steadily_flat_and_falls_from_its_edge() {
        // The WRS bearing panel's plate: 116 × 90 × 5 mm.
        let (plate, centre) = block([0.116, 0.09, 0.005]);
        let flat = steadiness_of(&plate, &centre, &UnitQuaternion::identity()).unwrap();
        assert!((flat - 0.045 / 0.0025).abs() < 1e-9, "{flat}");
        // Stood on its 90 × 5 mm end: the centroid 58 mm up, 2.5 mm from the footprint's edge.
        let on_end =
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
        let end = steadiness_of(&plate, &centre, &on_end).unwrap();
        assert!((end - 0.0025 / 0.058).abs() < 1e-9, "{end}");
    }

    #[test]
    fn a_centroid_beside_the_footprint_is_negative() {
        let (bar, _) = block([0.1, 0.01, 0.01]);
        let beside = Point3::new(0.12, 0.005, 0.005);
        assert!(steadiness_of(&bar, &beside, &UnitQuaternion::identity()).unwrap() < 0.0);
    }

    #[test]
    fn the_hull_drops_inner_and_collinear_points() {
        let pts = [
            (0.0, 0.0),
            (1.0, 0.0),
            (0.5, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
        ];
        let hull = convex_hull(pts.iter().map(|&(x, y)| Point2::new(x, y)).collect());
        assert_eq!(hull.len(), 4, "{hull:?}");
    }
}
