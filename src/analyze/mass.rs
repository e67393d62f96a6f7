//! Mass properties of primitive shapes (uniform density), about a given centre of mass.

use nalgebra::{Matrix3, Point3};

use crate::model::Shape;

/// Mass and inertia of a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass in kg.
    pub mass: f64,
    /// Inertia tensor about the requested centre, in the part frame: xx, yy, zz, xy, xz, yz.
    pub inertia: [f64; 6],
}

/// Mass properties of a box or cylinder, `None` for meshes.
///
/// The mass is `mass` if given, else `density` × volume. The inertia is the analytic tensor
/// about the shape's centre, rotated into the part frame and moved to `com` with the
/// parallel-axis theorem (so an explicit centre of mass off the shape centre stays consistent).
pub fn primitive_mass_properties(
    shape: &Shape,
    mass: Option<f64>,
    density: f64,
    com: Point3<f64>,
) -> Option<MassProperties> {
    let (volume, unit_inertia, pose) = match shape {
        Shape::Box { size, pose } => {
            let (a, b, c) = (size.x, size.y, size.z);
            let i = Matrix3::from_diagonal(&nalgebra::Vector3::new(
                (b * b + c * c) / 12.0,
                (a * a + c * c) / 12.0,
                (a * a + b * b) / 12.0,
            ));
            (a * b * c, i, pose)
        }
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            let (r, h) = (*radius, *height);
            let side = (3.0 * r * r + h * h) / 12.0;
            let i = Matrix3::from_diagonal(&nalgebra::Vector3::new(side, side, r * r / 2.0));
            (std::f64::consts::PI * r * r * h, i, pose)
        }
        Shape::Mesh { .. } => return None,
    };
    let m = mass.unwrap_or(density * volume);
    let rot = pose.rotation.to_rotation_matrix().into_inner();
    let about_center = rot * (unit_inertia * m) * rot.transpose();
    let d = com.coords - pose.translation.vector;
    let shifted = about_center + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * m;
    Some(MassProperties {
        mass: m,
        inertia: [
            shifted[(0, 0)],
            shifted[(1, 1)],
            shifted[(2, 2)],
            shifted[(0, 1)],
            shifted[(0, 2)],
            shifted[(1, 2)],
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};

    #[test]
    fn box_matches_textbook() {
        let s = Shape::Box {
            size: Vector3::new(0.1, 0.2, 0.3),
            pose: Isometry3::identity(),
        };
        let p = primitive_mass_properties(&s, None, 1000.0, Point3::origin()).unwrap();
        assert!((p.mass - 6.0).abs() < 1e-12);
        assert!((p.inertia[0] - 6.0 * (0.04 + 0.09) / 12.0).abs() < 1e-12);
        assert!((p.inertia[2] - 6.0 * (0.01 + 0.04) / 12.0).abs() < 1e-12);
        assert_eq!(p.inertia[3], 0.0);
    }

    #[test]
    fn cylinder_matches_textbook_and_shifts() {
        let s = Shape::Cylinder {
            radius: 0.05,
            height: 0.2,
            pose: Isometry3::identity(),
        };
        let p = primitive_mass_properties(&s, Some(2.0), 0.0, Point3::new(0.0, 0.0, 0.1)).unwrap();
        assert!((p.inertia[2] - 2.0 * 0.0025 / 2.0).abs() < 1e-12);
        let side = 2.0 * (3.0 * 0.0025 + 0.04) / 12.0;
        assert!((p.inertia[0] - (side + 2.0 * 0.01)).abs() < 1e-12);
    }
}
