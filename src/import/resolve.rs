//! Checking a parsed document and resolving it into the [`crate::model`].
//!
//! Every rule that spans more than one field lives here. All problems of a document are
//! collected (not just the first), each with its JSON path and a fix.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

use super::document::*;
use crate::error::Problem;
use crate::model::{self, Aabb, RelationKind, Surface};

/// Default contact gap: 0.2 mm, whatever the document's unit.
pub const DEFAULT_CONTACT_TOLERANCE: f64 = 0.0002;
/// Lengths beyond this (metres) are a unit mistake, not a workcell.
const MAX_LENGTH: f64 = 1.0e4;
/// Tolerance on a quaternion's norm.
const UNIT_TOLERANCE: f64 = 1e-6;

/// Resolves a document, or returns every problem found in it.
///
/// Mesh paths are relative to `base`, the document's folder.
pub fn resolve(doc: &Document, base: &Path) -> Result<model::Assembly, Vec<Problem>> {
    let mut r = Resolver {
        problems: Vec::new(),
        scale: doc.length_unit.scale(),
        base: base.to_path_buf(),
        meshes: HashMap::new(),
    };
    let asm = r.assembly(doc);
    if r.problems.is_empty() {
        Ok(asm)
    } else {
        Err(r.problems)
    }
}

/// The parts of a relation name: the base and the thesis's suffixes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RelationName {
    /// The name without suffixes.
    pub base: String,
    /// `_PRESAT` present.
    pub presatisfied: bool,
    /// `_NS` present.
    pub not_screw: bool,
    /// `_G<n>` present.
    pub group: Option<u32>,
}

/// Splits a relation name into its base and suffixes (Sec. 5.1.1/5.1.2 naming conventions).
///
/// Trailing `_`-separated tokens written in capitals and digits are suffixes; an unknown or
/// repeated one is an error, so that a typo never silently changes the plan.
pub fn parse_relation_name(name: &str) -> Result<RelationName, String> {
    let mut out = RelationName::default();
    let tokens: Vec<&str> = name.split('_').collect();
    let mut end = tokens.len();
    let mut seen = HashSet::new();
    while end > 1 {
        let t = tokens[end - 1];
        let looks_like_suffix = !t.is_empty()
            && t.chars().next().is_some_and(|c| c.is_ascii_uppercase())
            && t.chars()
                .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit());
        if !looks_like_suffix {
            break;
        }
        let key = if t.starts_with('G') && t != "G" {
            "G"
        } else {
            t
        };
        if !seen.insert(key.to_string()) {
            return Err(format!("suffix _{t} repeats a suffix already given"));
        }
        match t {
            "PRESAT" => out.presatisfied = true,
            "NS" => out.not_screw = true,
            _ if t.starts_with('G') => match t[1..].parse::<u32>() {
                Ok(n) if n > 0 => out.group = Some(n),
                _ => {
                    return Err(format!(
                        "suffix _{t} is not a group: write _G<n> with n ≥ 1"
                    ))
                }
            },
            _ => return Err(format!("unknown suffix _{t}")),
        }
        end -= 1;
    }
    out.base = tokens[..end].join("_");
    if out.base.is_empty() {
        return Err("the name has no base before its suffixes".into());
    }
    Ok(out)
}

/// Splits `component:index`.
pub fn parse_part_name(name: &str) -> Option<(String, u32)> {
    let (component, index) = name.rsplit_once(':')?;
    let component = component.trim();
    if component.is_empty() || component != component.trim_start() {
        return None;
    }
    if index.starts_with('0') || index.starts_with('+') {
        return None;
    }
    let index: u32 = index.parse().ok()?;
    (index > 0).then(|| (component.to_string(), index))
}

struct Resolver {
    problems: Vec<Problem>,
    scale: f64,
    /// Folder mesh paths are relative to.
    base: PathBuf,
    /// Meshes already loaded, by path, unit scale and placement (parts share component meshes).
    meshes: HashMap<String, std::sync::Arc<crate::analyze::Mesh>>,
}

impl Resolver {
    fn fail(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) {
        self.problems.push(Problem::new(path, message, fix));
    }

    /// A problem that breaks modelling rule `code` (docs/modelling-guide.md).
    fn fail_rule(
        &mut self,
        code: &'static str,
        path: impl Into<String>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) {
        self.problems
            .push(Problem::new(path, message, fix).rule(code));
    }

    fn finite(&mut self, path: &str, values: &[f64]) -> bool {
        if values.iter().all(|v| v.is_finite()) {
            true
        } else {
            self.fail(
                path,
                "contains a non-finite number (NaN or infinity)",
                "give finite numbers",
            );
            false
        }
    }

    fn point(&mut self, path: &str, v: [f64; 3]) -> Point3<f64> {
        let p = Point3::from(Vector3::from(v) * self.scale);
        if self.finite(path, &v) && p.coords.amax() > MAX_LENGTH {
            self.fail(
                path,
                format!("{:?} is more than {MAX_LENGTH} m from the origin", v),
                "check `length_unit` (\"m\" or \"mm\") and the value",
            );
        }
        p
    }

    fn pose(&mut self, path: &str, p: &PoseDoc) -> Isometry3<f64> {
        let position = p
            .position
            .map(|v| self.point(&format!("{path}.position"), v))
            .unwrap_or_else(Point3::origin);
        let rotation = match (p.orientation, p.rpy) {
            (Some(_), Some(_)) => {
                self.fail(
                    path,
                    "gives both `orientation` and `rpy`",
                    "keep one of the two",
                );
                UnitQuaternion::identity()
            }
            (Some(q), None) => self.quaternion(&format!("{path}.orientation"), q),
            (None, Some(rpy)) => {
                if self.finite(&format!("{path}.rpy"), &rpy) {
                    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
                } else {
                    UnitQuaternion::identity()
                }
            }
            (None, None) => UnitQuaternion::identity(),
        };
        Isometry3::from_parts(Translation3::from(position.coords), rotation)
    }

    fn quaternion(&mut self, path: &str, q: [f64; 4]) -> UnitQuaternion<f64> {
        if !self.finite(path, &q) {
            return UnitQuaternion::identity();
        }
        let raw = Quaternion::new(q[3], q[0], q[1], q[2]);
        let norm = raw.norm();
        if (norm - 1.0).abs() > UNIT_TOLERANCE {
            self.fail(
                path,
                format!("quaternion [x, y, z, w] has norm {norm:.6}, not 1"),
                "give a unit quaternion (divide each component by the norm)",
            );
            return UnitQuaternion::identity();
        }
        UnitQuaternion::new_normalize(raw)
    }

    fn positive(&mut self, path: &str, v: f64, what: &str) -> f64 {
        if !v.is_finite() || v <= 0.0 {
            self.fail(
                path,
                format!("{what} is {v}, not a positive number"),
                format!("give a positive {what}"),
            );
        }
        v
    }

    fn assembly(&mut self, doc: &Document) -> model::Assembly {
        if doc.flexasm != FORMAT_TAG {
            self.fail(
                "flexasm",
                format!("format tag is `{}`", doc.flexasm),
                format!("set `flexasm` to `{FORMAT_TAG}`"),
            );
        }
        let valid_name = !doc.name.is_empty()
            && doc
                .name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphanumeric())
            && doc
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !valid_name {
            self.fail(
                "name",
                format!("assembly name `{}` cannot be used in an IRI", doc.name),
                "use letters, digits, `-`, `_` and `.`, starting with a letter or digit",
            );
        }
        let contact_tolerance = match doc.contact_tolerance {
            Some(t) if !t.is_finite() || t < 0.0 => {
                self.fail(
                    "contact_tolerance",
                    format!("tolerance is {t}"),
                    "give a finite number ≥ 0",
                );
                DEFAULT_CONTACT_TOLERANCE
            }
            Some(t) => t * self.scale,
            None => DEFAULT_CONTACT_TOLERANCE,
        };
        if let Some(d) = doc.density {
            self.positive("density", d, "density");
        }
        if doc.parts.is_empty() {
            self.fail(
                "parts",
                "the assembly has no parts",
                "list at least one part",
            );
        }
        let parts: Vec<model::Part> = doc
            .parts
            .iter()
            .enumerate()
            .map(|(i, p)| self.part(i, p))
            .collect();
        let part_index = self.index("parts", doc.parts.iter().map(|p| p.name.as_str()), "part");
        let relations: Vec<Option<model::Relation>> = doc
            .relations
            .iter()
            .enumerate()
            .map(|(i, r)| self.relation(i, r, &part_index))
            .collect();
        let relation_index = self.index(
            "relations",
            doc.relations.iter().map(|r| r.name.as_str()),
            "relation",
        );
        let snapshots = self.snapshots(doc, &parts, &relations, &part_index, &relation_index);
        model::Assembly {
            name: doc.name.clone(),
            label: doc.label.clone(),
            strategy: doc.plan_strategy,
            contact_tolerance,
            contact_method: match doc.contacts {
                ContactsDoc::Mesh => model::ContactMethod::Exact,
                ContactsDoc::BoundingBox => model::ContactMethod::BoundingBox,
            },
            parts,
            relations: relations.into_iter().flatten().collect(),
            snapshots,
        }
    }

    /// Maps names to their position, reporting duplicates.
    fn index<'a>(
        &mut self,
        list: &str,
        names: impl Iterator<Item = &'a str>,
        what: &str,
    ) -> HashMap<String, usize> {
        let mut index = HashMap::new();
        for (i, n) in names.enumerate() {
            if let Some(first) = index.get(n) {
                self.fail(
                    format!("{list}[{i}].name"),
                    format!("duplicate {what} name `{n}` (first at {list}[{first}])"),
                    format!("give every {what} a unique name"),
                );
            } else {
                index.insert(n.to_string(), i);
            }
        }
        index
    }

    fn part(&mut self, i: usize, p: &PartDoc) -> model::Part {
        let path = format!("parts[{i}]");
        let (component, index) = parse_part_name(&p.name).unwrap_or_else(|| {
            self.fail(
                format!("{path}.name"),
                format!("part name `{}` is not `component:index`", p.name),
                "name parts like `SCB4-10:3`: the component, a colon, and an instance number ≥ 1",
            );
            (p.name.clone(), 0)
        });
        let pose = self.pose(&format!("{path}.pose"), &p.pose);
        let initial_pose = p
            .initial_pose
            .as_ref()
            .map(|q| self.pose(&format!("{path}.initial_pose"), q));
        let alternative_grasps = p
            .alternative_grasps
            .iter()
            .enumerate()
            .map(|(k, g)| self.pose(&format!("{path}.alternative_grasps[{k}]"), g))
            .collect();
        let shape = p
            .shape
            .as_ref()
            .and_then(|s| self.shape(&format!("{path}.shape"), s));
        let primitives = (p.primitives.iter().enumerate())
            .filter_map(|(k, s)| self.primitive(&format!("{path}.primitives[{k}]"), s))
            .collect();
        let mass = p
            .mass
            .map(|m| self.positive(&format!("{path}.mass"), m, "mass"));
        let explicit_com = p
            .center_of_mass
            .map(|c| self.point(&format!("{path}.center_of_mass"), c));
        let inertia = p.inertia.as_ref().map(|t| self.inertia(&path, t));
        let bounding_box = match &p.bounding_box {
            Some(b) => self.aabb(&format!("{path}.bounding_box"), b),
            None => shape.as_ref().map(crate::analyze::shape_aabb),
        };
        let center_of_mass = explicit_com
            .or_else(|| shape.as_ref().map(crate::analyze::shape_center))
            .or_else(|| bounding_box.map(|b| nalgebra::center(&b.min, &b.max)))
            .unwrap_or_else(Point3::origin);
        let grasp = match &p.grasp {
            Some(g) => self.pose(&format!("{path}.grasp"), g),
            None => Isometry3::translation(center_of_mass.x, center_of_mass.y, center_of_mass.z),
        };
        model::Part {
            name: p.name.clone(),
            component,
            index,
            grounded: p.grounded,
            pose,
            initial_pose,
            grasp,
            alternative_grasps,
            shape,
            primitives,
            mass,
            center_of_mass,
            inertia,
            bounding_box,
        }
    }

    fn inertia(&mut self, part_path: &str, t: &InertiaDoc) -> [f64; 6] {
        let path = format!("{part_path}.inertia");
        let v = [t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz];
        if self.finite(&path, &v) {
            let [a, b, c] = [t.ixx, t.iyy, t.izz];
            let tri = a + b >= c && b + c >= a && a + c >= b;
            if a < 0.0 || b < 0.0 || c < 0.0 || !tri {
                self.fail(
                    &path,
                    format!("principal moments {a}, {b}, {c} are not physically possible"),
                    "give moments ≥ 0 where each is at most the sum of the other two",
                );
            }
        }
        v
    }

    fn aabb(&mut self, path: &str, b: &BoxDoc) -> Option<Aabb> {
        let min = self.point(&format!("{path}.min"), b.min);
        let max = self.point(&format!("{path}.max"), b.max);
        if (0..3).any(|k| min[k] > max[k]) {
            self.fail(
                path,
                "`min` exceeds `max` on some axis",
                "give the lower corner as `min` and the upper as `max`",
            );
            return None;
        }
        Some(Aabb { min, max })
    }

    fn surface(&mut self, path: &str, s: &SurfaceDoc) -> Surface {
        let point = self.point(&format!("{path}.point"), s.point);
        let n = Vector3::from(s.normal);
        let normal = if self.finite(&format!("{path}.normal"), &s.normal) && n.norm() > 1e-12 {
            Unit::new_normalize(n)
        } else {
            if n.norm() <= 1e-12 {
                self.fail(
                    format!("{path}.normal"),
                    "the normal is the zero vector",
                    "give the surface's outward normal",
                );
            }
            Vector3::z_axis()
        };
        Surface { point, normal }
    }

    fn relation(
        &mut self,
        i: usize,
        r: &RelationDoc,
        parts: &HashMap<String, usize>,
    ) -> Option<model::Relation> {
        let path = format!("relations[{i}]");
        let name = match parse_relation_name(&r.name) {
            Ok(n) => Some(n),
            Err(e) => {
                self.fail_rule(
                    crate::lint::SUFFIX,
                    format!("{path}.name"),
                    format!("relation name `{}`: {e}", r.name),
                    "the known suffixes are _PRESAT, _NS and _G<n>, each at most once",
                );
                None
            }
        };
        let kind = RelationKind::parse(&r.kind);
        if kind.is_none() {
            let all: Vec<&str> = RelationKind::ALL.iter().map(|k| k.name()).collect();
            self.fail_rule(
                crate::lint::RELATION_TYPE,
                format!("{path}.type"),
                format!("unknown relation type `{}`", r.kind),
                format!("use one of {}", all.join(", ")),
            );
        }
        let mut lookup = |field: &str, n: &str| {
            let found = parts.get(n).copied();
            if found.is_none() {
                self.fail(
                    format!("{path}.{field}"),
                    format!("no part named `{n}`"),
                    "name a part listed in `parts` (names are `component:index`)",
                );
            }
            found
        };
        let child = lookup("child", &r.child);
        let parent = lookup("parent", &r.parent);
        if child.is_some() && child == parent {
            self.fail(
                &path,
                format!("relates `{}` to itself", r.child),
                "a relation joins two different parts",
            );
        }
        let child_surface = self.surface(&format!("{path}.child_surface"), &r.child_surface);
        let parent_surface = self.surface(&format!("{path}.parent_surface"), &r.parent_surface);
        let distance = r.distance.map(|d| {
            if !d.is_finite() || d < 0.0 {
                self.fail(
                    format!("{path}.distance"),
                    format!("distance is {d}"),
                    "give a finite distance ≥ 0",
                );
            }
            d * self.scale
        });
        let (name, kind, child, parent) = (name?, kind?, child?, parent?);
        if name.not_screw && kind != RelationKind::Rigid {
            self.fail_rule(
                crate::lint::SUFFIX,
                format!("{path}.name"),
                format!(
                    "_NS on a {} relation: only rigid joints are screws",
                    kind.name()
                ),
                "remove the _NS suffix",
            );
        }
        if r.inside.is_some() && name.group.is_none() {
            self.fail(
                format!("{path}.inside"),
                "`inside` is only meaningful for multi-contact relations",
                "add a _G<n> suffix to the name, or remove `inside`",
            );
        }
        Some(model::Relation {
            name: r.name.clone(),
            kind,
            child,
            parent,
            child_surface,
            parent_surface,
            distance,
            inside: r.inside,
            presatisfied: name.presatisfied,
            screw: kind == RelationKind::Rigid && !name.not_screw,
            group: name.group,
        })
    }
}

mod shape;
mod snapshots;
