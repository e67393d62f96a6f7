//! Part shapes: primitives checked for sane sizes, meshes read from their files (relative to
//! the document) and measured once per distinct file, unit and placement.

use nalgebra::{Isometry3, Vector3};

use super::Resolver;
use crate::analyze::load_mesh;
use crate::import::document::ShapeDoc;
use crate::model::Shape;

impl Resolver {
    /// A box or cylinder approximating a mesh part (`primitives[k]` at `path`): no mesh.
    pub(super) fn primitive(&mut self, path: &str, s: &ShapeDoc) -> Option<Shape> {
        if s.mesh.is_some() {
            self.fail(
                format!("{path}.mesh"),
                "a primitive cannot be a mesh",
                "give a `box` or a `cylinder` (the part's own mesh goes in `shape`)",
            );
            return None;
        }
        self.shape(path, s)
    }

    /// The shape at `path` (`parts[i].shape`, or a primitive).
    pub(super) fn shape(&mut self, path: &str, s: &ShapeDoc) -> Option<Shape> {
        let path = path.to_string();
        let given = [s.r#box.is_some(), s.cylinder.is_some(), s.mesh.is_some()]
            .iter()
            .filter(|b| **b)
            .count();
        if given != 1 {
            self.fail(
                &path,
                format!("gives {given} shapes"),
                "give exactly one of `box`, `cylinder` or `mesh`",
            );
            return None;
        }
        let pose = s
            .pose
            .as_ref()
            .map(|p| self.pose(&format!("{path}.pose"), p))
            .unwrap_or_else(Isometry3::identity);
        if let Some(b) = &s.r#box {
            let ok = b.size.iter().all(|v| v.is_finite() && *v > 0.0);
            if !ok {
                self.fail(
                    format!("{path}.box.size"),
                    format!("box size {:?} is not three positive numbers", b.size),
                    "give the three edge lengths, each > 0",
                );
                return None;
            }
            return Some(Shape::Box {
                size: Vector3::from(b.size) * self.scale,
                pose,
            });
        }
        if let Some(c) = &s.cylinder {
            let r = self.positive(&format!("{path}.cylinder.radius"), c.radius, "radius");
            let h = self.positive(&format!("{path}.cylinder.height"), c.height, "height");
            if !(r > 0.0 && h > 0.0 && r.is_finite() && h.is_finite()) {
                return None;
            }
            return Some(Shape::Cylinder {
                radius: r * self.scale,
                height: h * self.scale,
                pose,
            });
        }
        let m = s.mesh.as_ref()?;
        if m.path.trim().is_empty() {
            self.fail(
                format!("{path}.mesh.path"),
                "mesh path is empty",
                "give the mesh file's path relative to the document",
            );
            return None;
        }
        let scale = m.unit.scale();
        let key = format!("{}|{scale}|{pose:?}", m.path);
        let file = self.base.join(&m.path);
        let mesh = match self.meshes.get(&key) {
            Some(mesh) => mesh.clone(),
            None => match load_mesh(&file, scale, &pose) {
                Ok(mesh) => {
                    self.meshes.insert(key, mesh.clone());
                    mesh
                }
                Err(e) => {
                    self.fail(format!("{path}.mesh.path"), e.message, e.fix);
                    return None;
                }
            },
        };
        Some(Shape::Mesh {
            path: m.path.clone(),
            file,
            scale,
            pose,
            mesh,
        })
    }
}
