//! The sidecar document: what the o2ac mating tree omits (screws, the belt, snapshots, relation
//! kinds), written against o2ac frame names. Format tag `flexasm: o2ac-sidecar/1`; described in
//! `docs/o2ac.md`.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::catalog::Number;
use crate::import::document::{ContactsDoc, PoseDoc, ShapeDoc, SnapshotDoc};

/// The value the `flexasm` key of a sidecar must have.
pub const SIDECAR_TAG: &str = "o2ac-sidecar/1";

/// A sidecar document.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Format tag, always [`SIDECAR_TAG`].
    pub flexasm: String,
    /// The o2ac database folder, relative to the sidecar; `FLEXASM_O2AC_DIR` overrides it.
    #[serde(default)]
    pub o2ac_database: Option<String>,
    /// The assembly folder inside the database, e.g. `wrs_assembly_2020`.
    pub o2ac_assembly: String,
    /// Identifier of the assembly, used in IRIs.
    pub name: String,
    /// Title.
    #[serde(default)]
    pub label: Option<String>,
    /// The direction of the o2ac assembly frame that points up in the cell (default `[0, 0,
    /// 1]`): the WRS 2020 frame has its base plate in the X–Z plane, Y up.
    #[serde(default)]
    pub up: Option<[Number; 3]>,
    /// Density in kg/m³ for parts without a mass (default 1000).
    #[serde(default)]
    pub density: Option<f64>,
    /// Masses in kg by part name.
    #[serde(default)]
    pub masses: BTreeMap<String, f64>,
    /// Boxes and cylinders (metres, part frame) approximating a component's mesh where a
    /// gripper may hold it, by `parts_list.yaml` name, for every instance: added to the
    /// metadata's `collision_primitives` (a screw's head, which o2ac gives no grasp).
    #[serde(default)]
    pub primitives: BTreeMap<String, Vec<ShapeDoc>>,
    /// Contact gap in metres (default 0.2 mm).
    #[serde(default)]
    pub contact_tolerance: Option<f64>,
    /// Contact method.
    #[serde(default)]
    pub contacts: ContactsDoc,
    /// Overrides for mating-tree relations, keyed by the mating's child frame.
    #[serde(default)]
    pub relations: BTreeMap<String, RelationOverride>,
    /// Parts the mating tree omits.
    #[serde(default)]
    pub parts: Vec<SidecarPart>,
    /// Matings the tree omits, in the mating file's terms.
    #[serde(default)]
    pub matings: Vec<SidecarMating>,
    /// Kitting poses by part name (world frame).
    #[serde(default)]
    pub initial_poses: BTreeMap<String, PoseDoc>,
    /// Snapshots, as in assembly documents; absent means one snapshot with everything.
    #[serde(default)]
    pub snapshots: Vec<SnapshotDoc>,
}

/// How a mating-tree relation is modelled.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelationOverride {
    /// Relation kind (`insert` by default).
    #[serde(rename = "type", default)]
    pub kind: Option<String>,
    /// Relation name, with the thesis's suffixes if any (`_PRESAT`, `_NS`).
    #[serde(default)]
    pub name: Option<String>,
    /// The part the relation is made with, when it is not the part of the placing frame (a
    /// nut placed on a washer but screwed onto a pin); needs `reason`.
    #[serde(default)]
    pub parent_part: Option<String>,
    /// A corrected roll, pitch, yaw of the child frame (replaces the tree's); needs `reason`.
    #[serde(default)]
    pub rpy: Option<[Number; 3]>,
    /// A corrected translation of the child frame, metres (replaces the tree's); needs `reason`.
    #[serde(default)]
    pub xyz: Option<[Number; 3]>,
    /// Why the tree's offset is corrected (kept for the reader; the importer checks it is given).
    #[serde(default)]
    pub reason: Option<String>,
}

/// A part the tree omits.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarPart {
    /// `component:index`, the component a `parts_list.yaml` name, e.g. `m4_screw:3`.
    pub name: String,
    /// Where the part frame is, if no mating of its own places it.
    #[serde(default)]
    pub at: Option<FramePose>,
}

/// A pose relative to a frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramePose {
    /// The frame: `part_<NN>_<subframe>` or `<part name>/<subframe>` (`origin` for the part frame).
    pub frame: String,
    /// Roll, pitch, yaw in the frame (numbers or expressions).
    #[serde(default)]
    pub rpy: [Number; 3],
    /// Translation in the frame, metres.
    #[serde(default)]
    pub xyz: [Number; 3],
}

/// A mating the tree omits: the child frame placed at `rpy`/`xyz` in the parent frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarMating {
    /// Relation name (default `<Kind>:<child>`).
    #[serde(default)]
    pub name: Option<String>,
    /// Relation kind.
    #[serde(rename = "type")]
    pub kind: String,
    /// Parent frame: places the child.
    pub parent: String,
    /// The part the relation is made with, if not the parent frame's part (a screw placed at
    /// a panel's hole that threads into the base plate).
    #[serde(default)]
    pub parent_part: Option<String>,
    /// Child frame.
    pub child: String,
    /// Roll, pitch, yaw of the child frame in the parent frame.
    #[serde(default)]
    pub rpy: [Number; 3],
    /// Translation of the child frame in the parent frame, metres.
    #[serde(default)]
    pub xyz: [Number; 3],
    /// For a multi-contact relation: whether the parent is inside the deformable child.
    #[serde(default)]
    pub inside: Option<bool>,
}
