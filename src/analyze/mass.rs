//! Mass properties of shapes (uniform density) about a given centre of mass: analytic for
//! boxes and cylinders, integrated over the closed surface for meshes.

use nalgebra::{Isometry3, Matrix3, Point3};

use crate::model::Shape;

/// Mass and inertia of a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass in kg.
    pub mass: f64,
    /// Inertia tensor about the requested centre, in the part frame: xx, yy, zz, xy, xz, yz.
    pub inertia: [f64; 6],
}

/// Mass properties of a shape of uniform density.
///
/// The mass is `mass` if given, else `density` × volume. The inertia is the tensor about the
/// shape's own centre (analytic for primitives, integrated for meshes) in the part frame, moved
/// to `com` with the parallel-axis theorem (so an explicit centre of mass off the shape centre
/// stays consistent).
pub fn mass_properties(
    shape: &Shape,
    mass: Option<f64>,
    density: f64,
    com: Point3<f64>,
) -> MassProperties {
    // Volume, inertia about the centre per unit mass (part-frame axes), centre.
    let (volume, per_mass, center) = match shape {
        Shape::Box { size, pose } => {
            let (a, b, c) = (size.x, size.y, size.z);
            let i = Matrix3::from_diagonal(&nalgebra::Vector3::new(
                (b * b + c * c) / 12.0,
                (a * a + c * c) / 12.0,
                (a * a + b * b) / 12.0,
            ));
            (a * b * c, rotate(i, pose), pose.translation.vector)
        }
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            let (r, h) = (*radius, *height);
            let side = (3.0 * r * r + h * h) / 12.0;
            let i = Matrix3::from_diagonal(&nalgebra::Vector3::new(side, side, r * r / 2.0));
            (
                std::f64::consts::PI * r * r * h,
                rotate(i, pose),
                pose.translation.vector,
            )
        }
        Shape::Mesh { mesh, .. } => (
            mesh.volume,
            mesh.unit_inertia / mesh.volume,
            mesh.centroid.coords,
        ),
    };
    let m = mass.unwrap_or(density * volume);
    let d = com.coords - center;
    let shifted = per_mass * m + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * m;
    MassProperties {
        mass: m,
        inertia: [
            shifted[(0, 0)],
            shifted[(1, 1)],
            shifted[(2, 2)],
            shifted[(0, 1)],
            shifted[(0, 2)],
            shifted[(1, 2)],
        ],
    }
}

fn rotate(i: Matrix3<f64>, pose: &Isometry3<f64>) -> Matrix3<f64> {
    let r = pose.rotation.to_rotation_matrix().into_inner();
    r * i * r.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn box_matches_textbook() {
        let s = Shape::Box {
            size: Vector3::new(0.1, 0.2, 0.3),
            pose: Isometry3::identity(),
        };
        let p = mass_properties(&s, None, 1000.0, Point3::origin());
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
        let p = mass_properties(&s, Some(2.0), 0.0, Point3::new(0.0, 0.0, 0.1));
        assert!((p.inertia[2] - 2.0 * 0.0025 / 2.0).abs() < 1e-12);
        let side = 2.0 * (3.0 * 0.0025 + 0.04) / 12.0;
        assert!((p.inertia[0] - (side + 2.0 * 0.01)).abs() < 1e-12);
    }
}
