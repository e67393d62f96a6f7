//! The o2ac part catalogue: `parts_list.yaml` and `object_metadata/<name>.yaml`.
//!
//! Numbers in the metadata may be written as expressions (`-pi/2`); they are evaluated here so
//! later steps only see poses.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::Deserialize;

use super::expr;
use crate::error::{Error, Problem, Result};
use crate::import::document::{BoxShapeDoc, CylinderShapeDoc, PoseDoc, ShapeDoc};

/// One catalogue entry with its metadata.
#[derive(Debug, Clone)]
pub struct CatalogPart {
    /// The numeric id (`part_<id>` in the mating file).
    pub id: u32,
    /// The part's name, e.g. `shaft` (trimmed).
    pub name: String,
    /// Mesh file relative to the assembly folder (`meshes/<cad>`), if the file exists.
    pub mesh: Option<String>,
    /// Named frames on the part, in the part frame.
    pub subframes: BTreeMap<String, Isometry3<f64>>,
    /// Grasp points in file order, as our grasp frames (approach −Z, pads along X), not as
    /// o2ac's tip-link poses: see [`tip_link_to_grasp`].
    pub grasps: Vec<(String, Isometry3<f64>)>,
    /// Placement of the mesh coordinates in the part frame.
    pub mesh_pose: Isometry3<f64>,
    /// The boxes and cylinders of `collision_primitives`, in the part frame (metres).
    pub primitives: Vec<ShapeDoc>,
}

/// Our grasp frame in o2ac's gripper tip link frame. An o2ac grasp point is where their
/// gripper's tip link goes (o2ac_assembly_database README); that link is oriented like UR's
/// `ee_link`: X points out of the hand (the approach) and the Robotiq fingers close along Y.
/// Ours approaches along −Z with the pads opening along X (Sec. 5.1.1.1), so our X is their Y,
/// our −Z their X, and our Y = Z × X their −Z. The origin is the same point: the closed pads'
/// tips. (Read verbatim, panel_bearing's `default_grasp` came in horizontally along its flange
/// and closed across the flange's height; so read, it comes down on the 5 mm flange and pinches
/// it.)
fn tip_link_to_grasp() -> UnitQuaternion<f64> {
    // Rows; the columns are their Y, −Z, −X.
    let m = nalgebra::Matrix3::new(
        0.0, 0.0, -1.0, //
        1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    );
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

#[derive(Deserialize)]
struct PartsList {
    parts_list: Vec<Entry>,
}

#[derive(Deserialize)]
struct Entry {
    id: u32,
    name: String,
    cad: String,
}

#[derive(Deserialize, Default)]
struct Metadata {
    #[serde(default)]
    subframes: Vec<Named>,
    #[serde(default)]
    grasp_points: Vec<Grasp>,
    #[serde(default)]
    mesh_pose: Vec<MeshPose>,
    #[serde(default)]
    collision_primitives: Vec<RawPrimitive>,
}

/// `collision_primitives[]`: a ROS `SolidPrimitive` type name, its dimensions (BOX x, y, z;
/// CYLINDER height, radius) and its pose `[x, y, z, roll, pitch, yaw]`.
#[derive(Deserialize)]
struct RawPrimitive {
    r#type: String,
    dimensions: Vec<Number>,
    pose: Vec<Number>,
}

#[derive(Deserialize)]
struct Named {
    name: String,
    pose_xyzrpy: Vec<Number>,
}

#[derive(Deserialize)]
struct Grasp {
    grasp_name: String,
    pose_xyzrpy: Vec<Number>,
}

#[derive(Deserialize)]
struct MeshPose {
    pose_xyzrpy: Vec<Number>,
}

/// A number or an expression string.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
pub enum Number {
    /// A literal number.
    Value(f64),
    /// An expression such as `-pi/2`.
    Text(String),
}

impl Number {
    /// The value, evaluating expressions.
    pub fn value(&self) -> std::result::Result<f64, String> {
        match self {
            Number::Value(v) => Ok(*v),
            Number::Text(t) => expr::eval(t),
        }
    }
}

impl Default for Number {
    fn default() -> Self {
        Number::Value(0.0)
    }
}

/// A pose from x, y, z (metres) and roll, pitch, yaw (radians, fixed axes as in ROS).
pub fn xyzrpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn pose_of(values: &[Number], place: &str, problems: &mut Vec<Problem>) -> Isometry3<f64> {
    if values.len() != 6 {
        problems.push(Problem::new(
            place,
            format!("has {} numbers, not 6", values.len()),
            format!(
                "write `{}: [x, y, z, roll, pitch, yaw]`",
                place.rsplit('.').next().unwrap_or("pose_xyzrpy")
            ),
        ));
        return Isometry3::identity();
    }
    let mut v = [0.0; 6];
    for (k, n) in values.iter().enumerate() {
        match n.value() {
            Ok(x) => v[k] = x,
            Err(e) => problems.push(Problem::new(
                format!("{place}[{k}]"),
                e,
                "write a number or an expression of numbers, `pi`, + - * / and parentheses",
            )),
        }
    }
    xyzrpy([v[0], v[1], v[2]], [v[3], v[4], v[5]])
}

/// A box or cylinder from `c` (at `place`); `None` for a sphere or cone, which grasp synthesis
/// does not use, and for a malformed entry (its problem added).
fn primitive(c: &RawPrimitive, place: &str, problems: &mut Vec<Problem>) -> Option<ShapeDoc> {
    let kind = c.r#type.trim().to_ascii_uppercase();
    let wanted = match kind.as_str() {
        "BOX" => 3,
        "CYLINDER" => 2,
        "SPHERE" | "CONE" => return None,
        _ => {
            problems.push(Problem::new(
                format!("{place}.type"),
                format!("unknown primitive type `{}`", c.r#type.trim()),
                "write BOX, CYLINDER, SPHERE or CONE",
            ));
            return None;
        }
    };
    let pose = pose_of(&c.pose, &format!("{place}.pose"), problems);
    let mut dims = Vec::new();
    for (k, n) in c.dimensions.iter().enumerate() {
        match n.value() {
            Ok(d) => dims.push(d),
            Err(e) => {
                problems.push(Problem::new(
                    format!("{place}.dimensions[{k}]"),
                    e,
                    "write a number or an expression of numbers, `pi`, + - * / and parentheses",
                ));
                return None;
            }
        }
    }
    if dims.len() != wanted || dims.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        problems.push(Problem::new(
            format!("{place}.dimensions"),
            format!("a {kind} needs {wanted} positive dimensions"),
            if wanted == 3 {
                "write `dimensions: [x, y, z]` in metres"
            } else {
                "write `dimensions: [height, radius]` in metres"
            },
        ));
        return None;
    }
    let (r#box, cylinder) = if wanted == 3 {
        let size = [dims[0], dims[1], dims[2]];
        (Some(BoxShapeDoc { size }), None)
    } else {
        let (height, radius) = (dims[0], dims[1]);
        (None, Some(CylinderShapeDoc { radius, height }))
    };
    Some(ShapeDoc {
        r#box,
        cylinder,
        mesh: None,
        pose: Some(PoseDoc::from_isometry(&pose)),
    })
}

fn read_yaml<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let de = serde_yaml_ng::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| Error::Document {
        file: path.to_path_buf(),
        problems: vec![Problem::new(
            e.path().to_string(),
            e.inner().to_string(),
            "see docs/o2ac.md for the fields of o2ac files",
        )],
    })
}

/// Reads the catalogue of an o2ac assembly folder; every metadata problem is reported at once.
pub fn read_catalog(dir: &Path) -> Result<Vec<CatalogPart>> {
    let list: PartsList = read_yaml(&dir.join("parts_list.yaml"))?;
    let mut parts = Vec::new();
    let mut problems = Vec::new();
    let mut file_of_problems: Option<PathBuf> = None;
    for e in list.parts_list {
        let name = e.name.trim().to_string();
        let meta_path = dir.join("object_metadata").join(format!("{name}.yaml"));
        let meta: Metadata = if meta_path.exists() {
            read_yaml(&meta_path)?
        } else {
            Metadata::default()
        };
        let before = problems.len();
        let place = |what: &str, k: usize| format!("{name}.yaml: {what}[{k}].pose_xyzrpy");
        let subframes = meta
            .subframes
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let pose = pose_of(&s.pose_xyzrpy, &place("subframes", k), &mut problems);
                (s.name.trim().to_string(), pose)
            })
            .collect();
        let grasps = meta
            .grasp_points
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let pose = pose_of(&g.pose_xyzrpy, &place("grasp_points", k), &mut problems);
                (g.grasp_name.trim().to_string(), pose * tip_link_to_grasp())
            })
            .collect();
        let mesh_pose = match meta.mesh_pose.first() {
            Some(m) => pose_of(&m.pose_xyzrpy, &place("mesh_pose", 0), &mut problems),
            None => Isometry3::identity(),
        };
        let primitives = (meta.collision_primitives.iter().enumerate())
            .filter_map(|(k, c)| {
                primitive(
                    c,
                    &format!("{name}.yaml: collision_primitives[{k}]"),
                    &mut problems,
                )
            })
            .collect();
        if problems.len() > before && file_of_problems.is_none() {
            file_of_problems = Some(meta_path.clone());
        }
        let mesh_rel = format!("meshes/{}", e.cad.trim());
        parts.push(CatalogPart {
            id: e.id,
            name,
            mesh: dir.join(&mesh_rel).is_file().then_some(mesh_rel),
            subframes,
            grasps,
            mesh_pose,
            primitives,
        });
    }
    if !problems.is_empty() {
        return Err(Error::Document {
            file: file_of_problems.unwrap_or_else(|| dir.to_path_buf()),
            problems,
        });
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn an_o2ac_tip_link_pointing_down_is_our_grasp_from_above_with_the_pads_along_its_y() {
        // o2ac's "gripper pointing down": pitch π/2 turns the tip link's X onto −Z.
        let tip = UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let ours = tip * tip_link_to_grasp();
        let approach = ours * -Vector3::z();
        assert!((approach - -Vector3::z()).norm() < 1e-12, "{approach}");
        let pads = ours * Vector3::x();
        assert!((pads - tip * Vector3::y()).norm() < 1e-12, "{pads}");
        // A yaw about the approach turns the fingers with it.
        let turned = UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.3);
        let ours = turned * tip_link_to_grasp();
        assert!((ours * -Vector3::z() - -Vector3::z()).norm() < 1e-12);
        assert!((ours * Vector3::x() - turned * Vector3::y()).norm() < 1e-12);
    }
}
