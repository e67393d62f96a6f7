//! Team O2AC's assembly database as an assembly document.
//!
//! An o2ac assembly folder (`parts_list.yaml`, `object_metadata/`, `frames_to_mate.csv`,
//! `meshes/`) becomes the same [`Document`] a CAD plugin would write, so every rule of the
//! resolver and linter applies: each mating is a relation (the frames give the aligned surfaces
//! and the insertion axis, which is the child frame's X axis), the root of the mating tree is
//! grounded, every part's final pose follows from the tree, grasp points become grasp poses.
//! A sidecar ([`sidecar::Sidecar`]) adds what the tree omits. The mapping is in `docs/o2ac.md`.

mod catalog;
mod emit;
pub mod expr;
pub mod sidecar;
mod tree;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use self::catalog::{read_catalog, xyzrpy, CatalogPart, Number};
use self::emit::to_document;
use self::sidecar::{Sidecar, SIDECAR_TAG};
use self::tree::{read_matings, RawMating};
use super::document::*;
use crate::error::{Error, Problem, Result};

/// Environment variable naming the o2ac database folder (overrides a sidecar's).
pub const O2AC_DIR_VAR: &str = "FLEXASM_O2AC_DIR";

/// Whether `path` is an o2ac assembly folder.
pub fn is_assembly_dir(path: &Path) -> bool {
    path.is_dir() && path.join("frames_to_mate.csv").is_file()
}

/// The document of an o2ac assembly folder alone (mating tree only); the second value is the
/// folder mesh paths are relative to.
pub fn document_from_dir(dir: &Path) -> Result<(Document, PathBuf)> {
    let name = dir
        .canonicalize()
        .ok()
        .and_then(|d| d.file_name().map(|f| f.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "o2ac".into());
    let name: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let side = Sidecar {
        flexasm: SIDECAR_TAG.into(),
        name,
        ..Sidecar::default()
    };
    build(dir, &side, dir)
}

/// The document of a sidecar and the o2ac folder it names.
pub fn document_from_sidecar(path: &Path, side: &Sidecar) -> Result<(Document, PathBuf)> {
    let here = path.parent().unwrap_or_else(|| Path::new("."));
    let database = match std::env::var_os(O2AC_DIR_VAR) {
        Some(d) => PathBuf::from(d),
        None => here.join(side.o2ac_database.as_deref().unwrap_or(".")),
    };
    let dir = database.join(&side.o2ac_assembly);
    if !is_assembly_dir(&dir) {
        return Err(Error::document(
            path,
            Problem::new(
                "o2ac_assembly",
                format!(
                    "{} is not an o2ac assembly folder (no frames_to_mate.csv)",
                    dir.display()
                ),
                format!(
                    "set `o2ac_database` (relative to the sidecar) or the {O2AC_DIR_VAR} \
                     environment variable to the folder holding `{}`",
                    side.o2ac_assembly
                ),
            ),
        ));
    }
    build(&dir, side, path)
}

/// A resolved frame: the part (index into the document's parts) and the frame in its part frame.
#[derive(Clone, Copy)]
struct Frame {
    part: usize,
    pose: Isometry3<f64>,
}

/// One mating, frames resolved.
struct Mating {
    place: String,
    name: Option<String>,
    kind: String,
    parent: Frame,
    child: Frame,
    offset: Isometry3<f64>,
    inside: Option<bool>,
    /// The relation's parent part, when it is not the placing frame's.
    relation_parent: Option<usize>,
    /// The mating file's own offset, when the sidecar corrects it: the parent's surface moves
    /// with the correction, so the relation keeps the file's offset between the surfaces.
    original: Option<Isometry3<f64>>,
}

struct Builder<'a> {
    catalog: &'a [CatalogPart],
    /// Document parts: name and catalogue index.
    parts: Vec<(String, usize)>,
    by_name: HashMap<String, usize>,
    problems: Vec<Problem>,
}

impl Builder<'_> {
    /// A part already in the assembly, by name.
    fn known_part(&mut self, name: &str, place: &str) -> Option<usize> {
        let found = self.by_name.get(name).copied();
        if found.is_none() {
            let known: Vec<&str> = self.parts.iter().map(|(n, _)| n.as_str()).collect();
            self.problems.push(Problem::new(
                place,
                format!("no part `{name}` in the assembly"),
                format!(
                    "name a part of the tree or of `parts`: {}",
                    known.join(", ")
                ),
            ));
        }
        found
    }

    fn part_named(&mut self, name: &str, place: &str) -> Option<usize> {
        if let Some(&i) = self.by_name.get(name) {
            return Some(i);
        }
        let component = name.split(':').next().unwrap_or(name);
        match self.catalog.iter().position(|c| c.name == component) {
            Some(k) => {
                self.parts.push((name.to_string(), k));
                self.by_name.insert(name.to_string(), self.parts.len() - 1);
                Some(self.parts.len() - 1)
            }
            None => {
                let known: Vec<&str> = self.catalog.iter().map(|c| c.name.as_str()).collect();
                self.problems.push(Problem::new(
                    place,
                    format!("no part `{component}` in parts_list.yaml"),
                    format!("use one of: {}", known.join(", ")),
                ));
                None
            }
        }
    }

    /// `part_<id>_<subframe>` or `<part name>/<subframe>`; `origin` is the part frame.
    fn frame(&mut self, text: &str, place: &str) -> Option<Frame> {
        let (part, sub) = if let Some((p, s)) = text.split_once('/') {
            (self.part_named(p, place)?, s.to_string())
        } else {
            let rest = text.strip_prefix("part_");
            let split = rest.and_then(|r| r.split_once('_'));
            let Some((id, sub)) = split.and_then(|(i, s)| Some((i.parse::<u32>().ok()?, s))) else {
                self.problems.push(Problem::new(
                    place,
                    format!(
                        "frame `{text}` is neither `part_<id>_<subframe>` nor `<part>/<subframe>`"
                    ),
                    "write frames as in frames_to_mate.csv, e.g. part_03_front_hole",
                ));
                return None;
            };
            let Some(k) = self.catalog.iter().position(|c| c.id == id) else {
                self.problems.push(Problem::new(
                    place,
                    format!("frame `{text}`: no part with id {id} in parts_list.yaml"),
                    "use an id listed in parts_list.yaml",
                ));
                return None;
            };
            let name = format!("{}:1", self.catalog[k].name);
            (self.part_named(&name, place)?, sub.to_string())
        };
        let c = &self.catalog[self.parts[part].1];
        if sub == "origin" {
            return Some(Frame {
                part,
                pose: Isometry3::identity(),
            });
        }
        match c.subframes.get(&sub) {
            Some(pose) => Some(Frame { part, pose: *pose }),
            None => {
                let known: Vec<&str> = c.subframes.keys().map(String::as_str).collect();
                self.problems.push(Problem::new(
                    place,
                    format!("part `{}` has no subframe `{sub}`", c.name),
                    format!("use `origin` or one of: {}", known.join(", ")),
                ));
                None
            }
        }
    }
}

fn numbers(v: &[Number; 3], place: &str, problems: &mut Vec<Problem>) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, n) in v.iter().enumerate() {
        match n.value() {
            Ok(x) => out[k] = x,
            Err(e) => problems.push(Problem::new(
                format!("{place}[{k}]"),
                e,
                "write a number or an expression of numbers, `pi`, + - * / and parentheses",
            )),
        }
    }
    out
}

fn build(dir: &Path, side: &Sidecar, source: &Path) -> Result<(Document, PathBuf)> {
    let catalog = read_catalog(dir)?;
    let raw = read_matings(&dir.join("frames_to_mate.csv"))?;
    if raw.is_empty() && side.matings.is_empty() {
        return Err(Error::document(
            dir.join("frames_to_mate.csv"),
            Problem::new(
                "",
                "has no matings: the parts' final poses and relations are unknown",
                "write a sidecar (docs/o2ac.md) whose `matings` place the parts",
            ),
        ));
    }
    let mut b = Builder {
        catalog: &catalog,
        parts: Vec::new(),
        by_name: HashMap::new(),
        problems: Vec::new(),
    };
    let mut matings = Vec::new();
    for m in &raw {
        let over = side.relations.get(&m.child).cloned().unwrap_or_default();
        let place = format!("relations.{}", m.child);
        let parent = b.frame(&m.parent, &m.place);
        let child = b.frame(&m.child, &m.place);
        let relation_parent = over
            .parent_part
            .as_ref()
            .and_then(|p| b.known_part(p, &format!("{place}.parent_part")));
        let corrected = over.rpy.is_some() || over.xyz.is_some() || over.parent_part.is_some();
        if corrected && over.reason.as_deref().is_none_or(|r| r.trim().is_empty()) {
            b.problems.push(Problem::new(
                format!("{place}.reason"),
                "corrects the mating file's offset without saying why",
                "add `reason:` with the evidence (e.g. the interference the check found)",
            ));
        }
        let offset = if corrected {
            let (tr, rot) = (
                m.offset.translation.vector,
                m.offset.rotation.euler_angles(),
            );
            let xyz = match &over.xyz {
                Some(v) => numbers(v, &format!("{place}.xyz"), &mut b.problems),
                None => tr.into(),
            };
            let rpy = match &over.rpy {
                Some(v) => numbers(v, &format!("{place}.rpy"), &mut b.problems),
                None => [rot.0, rot.1, rot.2],
            };
            xyzrpy(xyz, rpy)
        } else {
            m.offset
        };
        if let (Some(parent), Some(child)) = (parent, child) {
            let mut mating = tree_mating(m, parent, child, offset, over);
            mating.relation_parent = relation_parent;
            mating.original = corrected.then_some(m.offset);
            matings.push(mating);
        }
    }
    for component in side.primitives.keys() {
        if !catalog.iter().any(|c| &c.name == component) {
            b.problems.push(Problem::new(
                format!("primitives.{component}"),
                format!("no part `{component}` in parts_list.yaml"),
                "key primitives by a component name of parts_list.yaml (e.g. `m4_screw`)",
            ));
        }
    }
    for key in side.relations.keys() {
        if !raw.iter().any(|m| &m.child == key) {
            b.problems.push(Problem::new(
                format!("relations.{key}"),
                "no mating in frames_to_mate.csv has this child frame",
                "key relation overrides by the child frame of a mating-tree line",
            ));
        }
    }
    let mut at = HashMap::new();
    for (k, p) in side.parts.iter().enumerate() {
        let place = format!("parts[{k}]");
        if b.by_name.contains_key(&p.name) {
            b.problems.push(Problem::new(
                format!("{place}.name"),
                format!("part `{}` is already in the assembly", p.name),
                "give each added part its own instance number",
            ));
            continue;
        }
        let Some(i) = b.part_named(&p.name, &format!("{place}.name")) else {
            continue;
        };
        if let Some(fp) = &p.at {
            let frame = b.frame(&fp.frame, &format!("{place}.at.frame"));
            let rpy = numbers(&fp.rpy, &format!("{place}.at.rpy"), &mut b.problems);
            let xyz = numbers(&fp.xyz, &format!("{place}.at.xyz"), &mut b.problems);
            if let Some(f) = frame {
                at.insert(i, (f, xyzrpy(xyz, rpy)));
            }
        }
    }
    for (k, m) in side.matings.iter().enumerate() {
        let place = format!("matings[{k}]");
        let parent = b.frame(&m.parent, &format!("{place}.parent"));
        let child = b.frame(&m.child, &format!("{place}.child"));
        let rpy = numbers(&m.rpy, &format!("{place}.rpy"), &mut b.problems);
        let xyz = numbers(&m.xyz, &format!("{place}.xyz"), &mut b.problems);
        let relation_parent = m
            .parent_part
            .as_ref()
            .and_then(|p| b.known_part(p, &format!("{place}.parent_part")));
        if let (Some(parent), Some(child)) = (parent, child) {
            matings.push(Mating {
                place,
                name: m.name.clone(),
                kind: m.kind.clone(),
                parent,
                child,
                offset: xyzrpy(xyz, rpy),
                inside: m.inside,
                relation_parent,
                original: None,
            });
        }
    }
    let mut poses = solve_poses(&mut b, &matings, &at);
    if let Some(turn) = side.up.as_ref().and_then(|up| upright(up, &mut b.problems)) {
        for p in poses.iter_mut().flatten() {
            *p = turn * *p;
        }
    }
    let doc = to_document(&b, side, &matings, &poses);
    if !b.problems.is_empty() {
        return Err(Error::Document {
            file: source.to_path_buf(),
            problems: b.problems,
        });
    }
    Ok((doc, dir.to_path_buf()))
}

fn tree_mating(
    m: &RawMating,
    parent: Frame,
    child: Frame,
    offset: Isometry3<f64>,
    over: sidecar::RelationOverride,
) -> Mating {
    Mating {
        place: m.place.clone(),
        name: over.name,
        kind: over.kind.unwrap_or_else(|| "insert".into()),
        parent,
        child,
        offset,
        inside: None,
        relation_parent: None,
        original: None,
    }
}

/// Whether a relation name marks a multi-contact group (`_G<n>`), whose child is deformable and
/// so placed by its first relation only.
fn grouped(m: &Mating) -> bool {
    m.name
        .as_deref()
        .and_then(|n| super::resolve::parse_relation_name(n).ok())
        .is_some_and(|n| n.group.is_some())
}

/// The turn that points the assembly frame's `up` (the sidecar's) along the cell's Z: every
/// final pose is turned by it, so the grounded part and the document's Z-up world agree.
fn upright(up: &[Number; 3], problems: &mut Vec<Problem>) -> Option<UnitQuaternion<f64>> {
    let before = problems.len();
    let v = Vector3::from(numbers(up, "up", problems));
    if problems.len() > before {
        return None;
    }
    if !(v.norm() > 1e-9 && v.iter().all(|x| x.is_finite())) {
        problems.push(Problem::new(
            "up",
            format!("[{}, {}, {}] is no direction", v.x, v.y, v.z),
            "write the assembly frame's axis that points up, e.g. `up: [0, 1, 0]`",
        ));
        return None;
    }
    Some(
        UnitQuaternion::rotation_between(&v, &Vector3::z()).unwrap_or_else(|| {
            // Straight down: half a turn about X.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        }),
    )
}

/// Final poses from the tree: the root (a part that is never a child) at the origin, every
/// child at `parent * parent_frame * offset * child_frame⁻¹`. Placing a part twice must agree.
fn solve_poses(
    b: &mut Builder,
    matings: &[Mating],
    at: &HashMap<usize, (Frame, Isometry3<f64>)>,
) -> Vec<Option<Isometry3<f64>>> {
    let n = b.parts.len();
    let mut pose: Vec<Option<Isometry3<f64>>> = vec![None; n];
    let is_child: Vec<bool> = (0..n)
        .map(|i| matings.iter().any(|m| m.child.part == i) || at.contains_key(&i))
        .collect();
    let roots: Vec<usize> = (0..n).filter(|&i| !is_child[i]).collect();
    match roots.as_slice() {
        [r] => pose[*r] = Some(Isometry3::identity()),
        [] => b.problems.push(Problem::new(
            "frames_to_mate.csv",
            "every part is the child of a mating: the tree has no root",
            "remove the mating that closes the cycle",
        )),
        many => {
            let names: Vec<&str> = many.iter().map(|&i| b.parts[i].0.as_str()).collect();
            b.problems.push(Problem::new(
                "frames_to_mate.csv",
                format!(
                    "the matings form {} trees, rooted at {}",
                    many.len(),
                    names.join(", ")
                ),
                "connect every part to the base plate by a chain of matings",
            ));
        }
    }
    loop {
        let mut progress = false;
        for m in matings {
            let (Some(p), None) = (pose[m.parent.part], pose[m.child.part]) else {
                continue;
            };
            if at.contains_key(&m.child.part) {
                continue;
            }
            pose[m.child.part] = Some(p * m.parent.pose * m.offset * m.child.pose.inverse());
            progress = true;
        }
        for (&i, (f, off)) in at {
            if let (None, Some(p)) = (pose[i], pose[f.part]) {
                pose[i] = Some(p * f.pose * off);
                progress = true;
            }
        }
        if !progress {
            break;
        }
    }
    for m in matings {
        let (Some(p), Some(c)) = (pose[m.parent.part], pose[m.child.part]) else {
            continue;
        };
        let implied = p * m.parent.pose * m.offset * m.child.pose.inverse();
        let dt = (implied.translation.vector - c.translation.vector).norm();
        let da = implied.rotation.angle_to(&c.rotation);
        if (dt > 1e-4 || da > 1e-3) && !grouped(m) {
            b.problems.push(Problem::new(
                &m.place,
                format!(
                    "places `{}` {:.2} mm / {:.2}° away from where its other mating puts it",
                    b.parts[m.child.part].0,
                    dt * 1000.0,
                    da.to_degrees()
                ),
                "correct the offset so both matings agree",
            ));
        }
    }
    for (i, p) in pose.iter().enumerate() {
        if p.is_none() && !roots.is_empty() {
            b.problems.push(Problem::new(
                "frames_to_mate.csv",
                format!(
                    "part `{}` is not connected to the root by any mating",
                    b.parts[i].0
                ),
                "add a mating that places it",
            ));
        }
    }
    pose
}
