//! The initial scene as SDF or URDF (Sec. 5.2: the thesis exported its kitting scene for
//! Gazebo): the table, every part at its kitting pose with its mass properties and its mesh or
//! primitive as visual and collision geometry, and the arms' base frames.
//!
//! SDF 1.7 holds a world: one static table model, one model per part (the grounded part
//! static). URDF holds one tree, so the scene is a `world` link with the table and each part
//! attached by a fixed joint at its kitting pose; a simulator that should let parts fall frees
//! them itself. Meshes are referenced by absolute `file://` URI with their unit scale.

use quick_xml::events::BytesText;
use quick_xml::Writer;

use nalgebra::Isometry3;

use super::workcell::Workcell;
use crate::analyze::Analysis;
use crate::error::{Error, Result};
use crate::model::{Assembly, Shape};

/// The two scene formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneFormat {
    /// SDF 1.7 world (Gazebo).
    Sdf,
    /// URDF robot description with a `world` root link.
    Urdf,
}

type W = Writer<Vec<u8>>;

fn xml_err(e: impl std::fmt::Display) -> Error {
    Error::Usage(format!("writing the scene: {e}"))
}

/// `x y z roll pitch yaw`, as both formats write poses.
fn pose_text(p: &Isometry3<f64>) -> String {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    format!(
        "{:.6} {:.6} {:.6} {:.6} {:.6} {:.6}",
        t.x, t.y, t.z, r, pi, y
    )
}

/// A number as both formats read it, without the long decimal expansions of tiny values.
fn num(v: f64) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) {
        format!("{}", (v * 1e9).round() / 1e9)
    } else {
        format!("{v:.6e}")
    }
}

fn text(w: &mut W, name: &str, value: &str) -> Result<()> {
    w.create_element(name)
        .write_text_content(BytesText::new(value))
        .map_err(xml_err)?;
    Ok(())
}

/// The geometry element's content for a shape (SDF and URDF spell it differently).
fn geometry(w: &mut W, shape: &Shape, format: SceneFormat) -> Result<()> {
    let el = w.create_element("geometry");
    el.write_inner_content(|w| {
        match (shape, format) {
            (Shape::Box { size, .. }, SceneFormat::Sdf) => {
                w.create_element("box").write_inner_content(|w| {
                    w.create_element("size")
                        .write_text_content(BytesText::new(&format!(
                            "{} {} {}",
                            size.x, size.y, size.z
                        )))?;
                    Ok(())
                })?;
            }
            (Shape::Box { size, .. }, SceneFormat::Urdf) => {
                w.create_element("box")
                    .with_attribute(("size", format!("{} {} {}", size.x, size.y, size.z).as_str()))
                    .write_empty()?;
            }
            (Shape::Cylinder { radius, height, .. }, SceneFormat::Sdf) => {
                w.create_element("cylinder").write_inner_content(|w| {
                    w.create_element("radius")
                        .write_text_content(BytesText::new(&radius.to_string()))?;
                    w.create_element("length")
                        .write_text_content(BytesText::new(&height.to_string()))?;
                    Ok(())
                })?;
            }
            (Shape::Cylinder { radius, height, .. }, SceneFormat::Urdf) => {
                w.create_element("cylinder")
                    .with_attribute(("radius", radius.to_string().as_str()))
                    .with_attribute(("length", height.to_string().as_str()))
                    .write_empty()?;
            }
            (Shape::Mesh { file, scale, .. }, f) => {
                let uri = format!(
                    "file://{}",
                    std::path::absolute(file)
                        .unwrap_or_else(|_| file.clone())
                        .display()
                );
                let s = format!("{scale} {scale} {scale}");
                if f == SceneFormat::Sdf {
                    w.create_element("mesh").write_inner_content(|w| {
                        w.create_element("uri")
                            .write_text_content(BytesText::new(&uri))?;
                        w.create_element("scale")
                            .write_text_content(BytesText::new(&s))?;
                        Ok(())
                    })?;
                } else {
                    w.create_element("mesh")
                        .with_attribute(("filename", uri.as_str()))
                        .with_attribute(("scale", s.as_str()))
                        .write_empty()?;
                }
            }
        }
        Ok(())
    })
    .map_err(xml_err)?;
    Ok(())
}

/// Where a shape sits in its part frame.
fn shape_pose(shape: &Shape) -> Isometry3<f64> {
    match shape {
        Shape::Box { pose, .. } | Shape::Cylinder { pose, .. } => *pose,
        // Mesh vertices are already in the part frame; the file's own frame is `pose`.
        Shape::Mesh { pose, .. } => *pose,
    }
}

/// Writes the scene of `asm` in `cell`.
pub fn write_scene(
    asm: &Assembly,
    analysis: &Analysis,
    cell: &Workcell,
    poses: &[Isometry3<f64>],
    format: SceneFormat,
) -> Result<String> {
    let off = cell.off_table(asm, poses);
    if !off.is_empty() {
        return Err(Error::Usage(format!(
            "the kitting trays run off the {:.1} × {:.1} m table for {}: the cell has no room \
             for this many parts (fewer parts per arm, or a larger table in the workcell)",
            cell.table[0],
            cell.table[1],
            off.join(", ")
        )));
    }
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let root = match format {
        SceneFormat::Sdf => w.create_element("sdf").with_attribute(("version", "1.7")),
        SceneFormat::Urdf => w
            .create_element("robot")
            .with_attribute(("name", asm.name.as_str())),
    };
    root.write_inner_content(|w| {
        let body = |w: &mut W| -> Result<()> {
            table(w, cell, format)?;
            for (name, base) in &cell.arm_bases {
                arm_frame(w, name, base, format)?;
            }
            for (k, pose) in poses.iter().enumerate() {
                part(w, asm, analysis, k, pose, format)?;
            }
            Ok(())
        };
        match format {
            SceneFormat::Sdf => {
                w.create_element("world")
                    .with_attribute(("name", asm.name.as_str()))
                    .write_inner_content(|w| {
                        text(w, "gravity", "0 0 -9.81").map_err(std::io::Error::other)?;
                        body(w).map_err(std::io::Error::other)
                    })?;
            }
            SceneFormat::Urdf => {
                w.create_element("link")
                    .with_attribute(("name", "world"))
                    .write_empty()?;
                body(w).map_err(std::io::Error::other)?;
            }
        }
        Ok(())
    })
    .map_err(xml_err)?;
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    out.push_str(&String::from_utf8_lossy(&w.into_inner()));
    out.push('\n');
    Ok(out)
}

fn table(w: &mut W, cell: &Workcell, format: SceneFormat) -> Result<()> {
    let t = cell.table_thickness;
    let shape = Shape::Box {
        size: nalgebra::Vector3::new(cell.table[0], cell.table[1], t),
        pose: Isometry3::identity(),
    };
    let at = Isometry3::translation(0.0, 0.0, -t / 2.0);
    link(w, "table", &at, None, &shape, true, format)
}

fn arm_frame(w: &mut W, name: &str, base: &Isometry3<f64>, format: SceneFormat) -> Result<()> {
    let frame = format!("{name}_arm_base");
    match format {
        SceneFormat::Sdf => {
            w.create_element("frame")
                .with_attribute(("name", frame.as_str()))
                .write_inner_content(|w| {
                    w.create_element("pose")
                        .write_text_content(BytesText::new(&pose_text(base)))?;
                    Ok(())
                })
                .map_err(xml_err)?;
        }
        SceneFormat::Urdf => {
            w.create_element("link")
                .with_attribute(("name", frame.as_str()))
                .write_empty()
                .map_err(xml_err)?;
            fixed_joint(w, &frame, base)?;
        }
    }
    Ok(())
}

fn fixed_joint(w: &mut W, child: &str, at: &Isometry3<f64>) -> Result<()> {
    let (r, p, y) = at.rotation.euler_angles();
    let t = at.translation.vector;
    w.create_element("joint")
        .with_attribute(("name", format!("{child}_joint").as_str()))
        .with_attribute(("type", "fixed"))
        .write_inner_content(|w| {
            w.create_element("parent")
                .with_attribute(("link", "world"))
                .write_empty()?;
            w.create_element("child")
                .with_attribute(("link", child))
                .write_empty()?;
            w.create_element("origin")
                .with_attribute(("xyz", format!("{:.6} {:.6} {:.6}", t.x, t.y, t.z).as_str()))
                .with_attribute(("rpy", format!("{r:.6} {p:.6} {y:.6}").as_str()))
                .write_empty()?;
            Ok(())
        })
        .map_err(xml_err)?;
    Ok(())
}

fn part(
    w: &mut W,
    asm: &Assembly,
    analysis: &Analysis,
    k: usize,
    at: &Isometry3<f64>,
    format: SceneFormat,
) -> Result<()> {
    let p = &asm.parts[k];
    let Some(shape) = &p.shape else {
        return Ok(());
    };
    let g = &analysis.parts[k];
    let inertial = g.mass.zip(g.inertia).map(|(m, i)| (m, p.center_of_mass, i));
    let name = p.name.replace(':', "_");
    link(w, &name, at, inertial, shape, p.grounded, format)
}

/// One body: a model with a link (SDF) or a link with a fixed joint to the world (URDF).
fn link(
    w: &mut W,
    name: &str,
    at: &Isometry3<f64>,
    inertial: Option<(f64, nalgebra::Point3<f64>, [f64; 6])>,
    shape: &Shape,
    fixed: bool,
    format: SceneFormat,
) -> Result<()> {
    let local = shape_pose(shape);
    let content = |w: &mut W| -> std::io::Result<()> {
        if let Some((m, com, i)) = inertial {
            w.create_element("inertial").write_inner_content(|w| {
                let com_pose = Isometry3::translation(com.x, com.y, com.z);
                match format {
                    SceneFormat::Sdf => {
                        w.create_element("pose")
                            .write_text_content(BytesText::new(&pose_text(&com_pose)))?;
                        w.create_element("mass")
                            .write_text_content(BytesText::new(&num(m)))?;
                        w.create_element("inertia").write_inner_content(|w| {
                            for (tag, v) in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"].iter().zip(i)
                            {
                                w.create_element(*tag)
                                    .write_text_content(BytesText::new(&num(v)))?;
                            }
                            Ok(())
                        })?;
                    }
                    SceneFormat::Urdf => {
                        w.create_element("origin")
                            .with_attribute((
                                "xyz",
                                format!("{} {} {}", com.x, com.y, com.z).as_str(),
                            ))
                            .write_empty()?;
                        w.create_element("mass")
                            .with_attribute(("value", num(m).as_str()))
                            .write_empty()?;
                        let mut e = w.create_element("inertia");
                        for (tag, v) in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"].iter().zip(i) {
                            e = e.with_attribute((*tag, num(v).as_str()));
                        }
                        e.write_empty()?;
                    }
                }
                Ok(())
            })?;
        }
        for tag in ["visual", "collision"] {
            let mut e = w.create_element(tag);
            if format == SceneFormat::Sdf {
                e = e.with_attribute(("name", tag));
            }
            e.write_inner_content(|w| {
                match format {
                    SceneFormat::Sdf => {
                        w.create_element("pose")
                            .write_text_content(BytesText::new(&pose_text(&local)))?;
                    }
                    SceneFormat::Urdf => {
                        let (r, p, y) = local.rotation.euler_angles();
                        let t = local.translation.vector;
                        w.create_element("origin")
                            .with_attribute(("xyz", format!("{} {} {}", t.x, t.y, t.z).as_str()))
                            .with_attribute(("rpy", format!("{r} {p} {y}").as_str()))
                            .write_empty()?;
                    }
                }
                geometry(w, shape, format).map_err(std::io::Error::other)
            })?;
        }
        Ok(())
    };
    match format {
        SceneFormat::Sdf => {
            w.create_element("model")
                .with_attribute(("name", name))
                .write_inner_content(|w| {
                    w.create_element("static")
                        .write_text_content(BytesText::new(if fixed { "true" } else { "false" }))?;
                    w.create_element("pose")
                        .write_text_content(BytesText::new(&pose_text(at)))?;
                    w.create_element("link")
                        .with_attribute(("name", "link"))
                        .write_inner_content(content)?;
                    Ok(())
                })
                .map_err(xml_err)?;
        }
        SceneFormat::Urdf => {
            w.create_element("link")
                .with_attribute(("name", name))
                .write_inner_content(content)
                .map_err(xml_err)?;
            fixed_joint(w, name, at)?;
        }
    }
    Ok(())
}
