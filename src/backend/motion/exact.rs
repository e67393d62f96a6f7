//! Proximity of two primitives (box, cylinder, capsule, ball) measured in millimetres.
//!
//! parry 0.31's tolerances are absolute: in metres, its GJK between a box and a cylinder,
//! capsule or convex polyhedron a few millimetres across reads a 3 mm gap as overlap and a
//! 0.2 mm overlap as 3.5 mm apart (box–box pairs, solved apart from GJK, are exact). The same
//! shapes scaled to millimetres are exact to a micrometre, as [`crate::analyze`] found for its
//! contact matrix: so a pair of primitives is scaled before it is measured. Other shapes (meshes,
//! convex pieces, compounds) are left to the caller.

use parry3d::math::Pose;
use parry3d::query::{self, ClosestPoints};
use parry3d::shape::{Ball, Capsule, Cuboid, Cylinder, Shape, TypedShape};

/// Millimetres per metre.
const MM: f32 = 1000.0;

/// A primitive rebuilt in millimetres.
enum Primitive {
    Cuboid(Cuboid),
    Cylinder(Cylinder),
    Capsule(Capsule),
    Ball(Ball),
}

impl Primitive {
    /// `shape` scaled to millimetres, if it is a primitive.
    fn of(shape: &dyn Shape) -> Option<Primitive> {
        Some(match shape.as_typed_shape() {
            TypedShape::Cuboid(c) => Primitive::Cuboid(Cuboid::new(c.half_extents * MM)),
            TypedShape::Cylinder(c) => {
                Primitive::Cylinder(Cylinder::new(c.half_height * MM, c.radius * MM))
            }
            TypedShape::Capsule(c) => Primitive::Capsule(Capsule::new(
                c.segment.a * MM,
                c.segment.b * MM,
                c.radius * MM,
            )),
            TypedShape::Ball(b) => Primitive::Ball(Ball::new(b.radius * MM)),
            _ => return None,
        })
    }

    fn shape(&self) -> &dyn Shape {
        match self {
            Primitive::Cuboid(s) => s,
            Primitive::Cylinder(s) => s,
            Primitive::Capsule(s) => s,
            Primitive::Ball(s) => s,
        }
    }
}

/// A pose (metres) with its translation in millimetres.
fn in_mm(pose: &Pose) -> Pose {
    Pose::from_parts(pose.translation * MM, pose.rotation)
}

/// Whether two primitives at their poses (metres) overlap or come within `margin` metres of
/// each other; `None` if either is not a primitive or parry cannot measure the pair.
pub(super) fn close(
    pa: &Pose,
    a: &dyn Shape,
    pb: &Pose,
    b: &dyn Shape,
    margin: f32,
) -> Option<bool> {
    let (a, b) = (Primitive::of(a)?, Primitive::of(b)?);
    let (pa, pb) = (in_mm(pa), in_mm(pb));
    if margin <= 0.0 {
        return query::intersection_test(&pa, a.shape(), &pb, b.shape())
            .ok()
            .map(|i| i.intersecting);
    }
    // Closest points, not contact: overlap needs no penetration depth (EPA).
    let near = query::closest_points(&pa, a.shape(), &pb, b.shape(), margin * MM).ok()?;
    Some(!matches!(near, ClosestPoints::Disjoint))
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d::math::Vector;

    /// A pad-sized box (8 × 20 × 30 mm) and, `gap` metres from its +X face, a small
    /// cylinder, capsule or ball: within a 0.5 mm margin exactly when the gap is under it.
    #[test]
    fn a_small_primitive_beside_a_box_is_measured_to_the_micrometre() {
        let pad = Cuboid::new(Vector::new(0.004, 0.01, 0.015));
        let others: [(&str, Box<dyn Shape>, f32); 3] = [
            ("cylinder", Box::new(Cylinder::new(0.005, 0.003)), 0.003),
            ("capsule", Box::new(Capsule::new_y(0.005, 0.003)), 0.003),
            ("ball", Box::new(Ball::new(0.002)), 0.002),
        ];
        for (name, shape, radius) in &others {
            for (gap, margin, want) in [
                (-0.0002, 0.0, true),
                (0.0002, 0.0, false),
                (0.0003, 0.0005, true),
                (0.0007, 0.0005, false),
                (0.003, 0.005, true),
                (0.0055, 0.005, false),
            ] {
                let at = Pose::from_translation(Vector::new(0.004 + radius + gap, 0.0, 0.0));
                let got = close(&Pose::IDENTITY, &pad, &at, shape.as_ref(), margin);
                assert_eq!(got, Some(want), "{name}, gap {gap} m, margin {margin} m");
            }
        }
    }

    #[test]
    fn a_pair_with_a_shape_other_than_a_primitive_is_left_to_the_caller() {
        let pad = Cuboid::new(Vector::new(0.004, 0.01, 0.015));
        let points = [
            Vector::new(0.0, 0.0, 0.0),
            Vector::new(0.01, 0.0, 0.0),
            Vector::new(0.0, 0.01, 0.0),
            Vector::new(0.0, 0.0, 0.01),
        ];
        let hull = parry3d::shape::ConvexPolyhedron::from_convex_hull(&points).unwrap();
        let at = Pose::from_translation(Vector::new(0.02, 0.0, 0.0));
        assert_eq!(close(&Pose::IDENTITY, &pad, &at, &hull, 0.001), None);
    }
}
