//! The assembly document: what a CAD plugin exports, as serde types.
//!
//! The format is described for users in `docs/assembly-format.md` and formally in
//! `docs/assembly.schema.json`. These types only describe the *shape* of a document; the rules
//! that need more than one field (names that must exist, one grounded part per snapshot, unit
//! quaternions, …) are checked in [`super::resolve`].

use serde::Deserialize;

/// The value the `flexasm` key must have; it versions the format.
pub const FORMAT_TAG: &str = "assembly/1";

/// A whole assembly document.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Document {
    /// Format tag, always [`FORMAT_TAG`].
    pub flexasm: String,
    /// Identifier of the assembly, used in IRIs: letters, digits, `-`, `_` and `.`.
    pub name: String,
    /// Human-readable title.
    #[serde(default)]
    pub label: Option<String>,
    /// Unit of every length in the document.
    #[serde(default)]
    pub length_unit: LengthUnit,
    /// Gap below which two parts count as in contact, in `length_unit`; default 0.2 mm.
    #[serde(default)]
    pub contact_tolerance: Option<f64>,
    /// How contacts are derived: `mesh` (exact shape proximity, the default) or `bounding-box`
    /// (the thesis's heuristic).
    #[serde(default)]
    pub contacts: ContactsDoc,
    /// Plan algorithm the assembly asks for: `general` (default) or `block-world`.
    #[serde(default)]
    pub plan_strategy: PlanStrategy,
    /// Density in kg/m³ used for parts that give a primitive shape but no mass; default 1000.
    #[serde(default)]
    pub density: Option<f64>,
    /// Every part occurrence of the assembly.
    pub parts: Vec<PartDoc>,
    /// Every joint and constraint of the CAD model, whichever snapshots use it.
    #[serde(default)]
    pub relations: Vec<RelationDoc>,
    /// The ordered snapshots; absent means one snapshot with every part and relation.
    #[serde(default)]
    pub snapshots: Vec<SnapshotDoc>,
}

/// Which plan algorithm an assembly is meant for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanStrategy {
    /// The thesis's general algorithm (Sec. 5.1.4): one grounded part per snapshot.
    #[default]
    General,
    /// The block-world variant (Sec. 7.1.4): undo back to the earliest change, then rebuild;
    /// several grounded parts per snapshot are allowed.
    BlockWorld,
}

impl PlanStrategy {
    /// The name stored as `fa:planStrategy`.
    pub fn as_str(self) -> &'static str {
        match self {
            PlanStrategy::General => "general",
            PlanStrategy::BlockWorld => "block-world",
        }
    }
}

/// The contact method a document asks for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactsDoc {
    /// Exact proximity of shapes.
    #[default]
    Mesh,
    /// Overlap of world-aligned bounding boxes (thesis Sec. 5.1.3.3).
    BoundingBox,
}

/// Unit of the lengths in a document.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Metres (the default, and the unit of the knowledge base).
    #[default]
    M,
    /// Millimetres, as most CAD tools and STL files use.
    Mm,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn scale(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 0.001,
        }
    }
}

/// One part occurrence.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartDoc {
    /// `component:index`, e.g. `SCB4-10:3`.
    pub name: String,
    /// Whether this is the grounded part (the assembly's fixed starting point).
    #[serde(default)]
    pub grounded: bool,
    /// Final pose of the part frame in the assembly frame.
    pub pose: PoseDoc,
    /// Pose in the initial (kitting) scene, in the world frame.
    #[serde(default)]
    pub initial_pose: Option<PoseDoc>,
    /// Preferred grasp pose in the part frame; absent means the centre of mass with the part's
    /// orientation (the thesis's heuristic, Sec. 5.1.3.3).
    #[serde(default)]
    pub grasp: Option<PoseDoc>,
    /// Other admissible grasp poses, in the part frame.
    #[serde(default)]
    pub alternative_grasps: Vec<PoseDoc>,
    /// Geometry of the part.
    #[serde(default)]
    pub shape: Option<ShapeDoc>,
    /// Boxes and cylinders approximating a mesh part where a gripper may hold it: grasps are
    /// synthesised from them (docs/assembly-format.md); no meshes.
    #[serde(default)]
    pub primitives: Vec<ShapeDoc>,
    /// Mass in kg.
    #[serde(default)]
    pub mass: Option<f64>,
    /// Centre of mass in the part frame.
    #[serde(default)]
    pub center_of_mass: Option<[f64; 3]>,
    /// Inertia tensor about the centre of mass, in kg m² (never scaled by `length_unit`).
    #[serde(default)]
    pub inertia: Option<InertiaDoc>,
    /// Axis-aligned bounding box in the part frame; computed from primitive shapes if absent.
    #[serde(default)]
    pub bounding_box: Option<BoxDoc>,
}

/// A pose: a position and either a unit quaternion or roll-pitch-yaw angles.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseDoc {
    /// Translation.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Unit quaternion `[x, y, z, w]`.
    #[serde(default)]
    pub orientation: Option<[f64; 4]>,
    /// Roll, pitch, yaw in radians (rotations about fixed X, then Y, then Z, as in ROS).
    #[serde(default)]
    pub rpy: Option<[f64; 3]>,
}

impl PoseDoc {
    /// `p` as a position and a unit quaternion (what importers of other formats write).
    pub fn from_isometry(p: &nalgebra::Isometry3<f64>) -> PoseDoc {
        let q = p.rotation.quaternion();
        PoseDoc {
            position: Some(p.translation.vector.into()),
            orientation: Some([q.i, q.j, q.k, q.w]),
            rpy: None,
        }
    }
}

/// A part's shape.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeDoc {
    /// A box primitive.
    #[serde(default)]
    pub r#box: Option<BoxShapeDoc>,
    /// A cylinder primitive along the Z axis of its pose.
    #[serde(default)]
    pub cylinder: Option<CylinderShapeDoc>,
    /// A mesh file.
    #[serde(default)]
    pub mesh: Option<MeshShapeDoc>,
    /// Where the primitive or the mesh's coordinate frame sits in the part frame (default: at
    /// the origin, unrotated).
    #[serde(default)]
    pub pose: Option<PoseDoc>,
}

/// Box primitive dimensions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShapeDoc {
    /// Edge lengths along X, Y and Z.
    pub size: [f64; 3],
}

/// Cylinder primitive dimensions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderShapeDoc {
    /// Radius.
    pub radius: f64,
    /// Length along the axis.
    pub height: f64,
}

/// A mesh file reference.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshShapeDoc {
    /// Path relative to the document.
    pub path: String,
    /// Unit of the mesh coordinates (STL has none of its own).
    #[serde(default)]
    pub unit: LengthUnit,
}

/// An inertia tensor's six independent entries.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct InertiaDoc {
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
    #[serde(default)]
    pub ixy: f64,
    #[serde(default)]
    pub ixz: f64,
    #[serde(default)]
    pub iyz: f64,
}

/// An axis-aligned box by its corners.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxDoc {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// One joint or constraint.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelationDoc {
    /// Name as in the CAD tool, with the thesis's suffixes: `_PRESAT`, `_NS`, `_G<n>`.
    pub name: String,
    /// Joint or constraint kind.
    #[serde(rename = "type")]
    pub kind: String,
    /// The part that is moved and placed (Inventor selects it first).
    pub child: String,
    /// The part it is placed on or into.
    pub parent: String,
    /// The child's aligned surface, in the child's frame.
    pub child_surface: SurfaceDoc,
    /// The parent's aligned surface, in the parent's frame.
    pub parent_surface: SurfaceDoc,
    /// Explicit offset; default: the distance between the two surface centre points.
    #[serde(default)]
    pub distance: Option<f64>,
    /// For a multi-contact (`_G<n>`) relation: whether the parent is inside the deformable child.
    #[serde(default)]
    pub inside: Option<bool>,
}

/// A surface: centre point and outward normal in its part's frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceDoc {
    /// Centre point of the surface.
    pub point: [f64; 3],
    /// Outward normal (need not be normalised, must not be zero).
    pub normal: [f64; 3],
}

/// One snapshot: either full lists, or the changes from an earlier snapshot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SnapshotDoc {
    /// Snapshot name, unique in the document.
    pub name: String,
    /// Name of an earlier snapshot this one starts from.
    #[serde(default)]
    pub extends: Option<String>,
    /// The parts present (full list; not with `extends`).
    #[serde(default)]
    pub parts: Option<Vec<String>>,
    /// The relations active (full list; not with `extends`).
    #[serde(default)]
    pub relations: Option<Vec<String>>,
    /// Parts added to the extended snapshot.
    #[serde(default)]
    pub add_parts: Vec<String>,
    /// Parts removed from the extended snapshot.
    #[serde(default)]
    pub remove_parts: Vec<String>,
    /// Relations added to the extended snapshot.
    #[serde(default)]
    pub add_relations: Vec<String>,
    /// Relations removed from (suppressed in) the extended snapshot.
    #[serde(default)]
    pub remove_relations: Vec<String>,
}
