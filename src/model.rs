//! The resolved assembly: what the importer hands to the analysis and the store.
//!
//! Unlike the document, every name is resolved to an index, every length is in metres and every
//! rotation is a unit quaternion, so later stages never re-check the input.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use crate::analyze::Mesh;

use crate::import::document::PlanStrategy;
use crate::vocab;
use oxigraph::model::NamedNodeRef;

/// A whole assembly, validated.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// Identifier, used in IRIs.
    pub name: String,
    /// Title, if any.
    pub label: Option<String>,
    /// The plan algorithm the assembly asks for.
    pub strategy: PlanStrategy,
    /// Contact gap in metres.
    pub contact_tolerance: f64,
    /// How the contact matrix is derived.
    pub contact_method: ContactMethod,
    /// Part occurrences.
    pub parts: Vec<Part>,
    /// Joints and constraints.
    pub relations: Vec<Relation>,
    /// Snapshots in creation order (at least one).
    pub snapshots: Vec<Snapshot>,
}

/// How a snapshot's contact matrix is derived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ContactMethod {
    /// Exact proximity of the parts' shapes (meshes or primitives), within the tolerance.
    #[default]
    Exact,
    /// The thesis's heuristic: world-aligned bounding boxes grown by the tolerance overlap.
    BoundingBox,
}

impl ContactMethod {
    /// The name stored as `fa:contactMethod` and written in documents.
    pub fn as_str(self) -> &'static str {
        match self {
            ContactMethod::Exact => "mesh",
            ContactMethod::BoundingBox => "bounding-box",
        }
    }
}

/// One part occurrence.
#[derive(Debug, Clone)]
pub struct Part {
    /// `component:index`.
    pub name: String,
    /// The component part of the name.
    pub component: String,
    /// The instance index of the name.
    pub index: u32,
    /// The CAD grounded flag.
    pub grounded: bool,
    /// Final pose in the assembly frame.
    pub pose: Isometry3<f64>,
    /// Pose in the kitting scene.
    pub initial_pose: Option<Isometry3<f64>>,
    /// Preferred grasp pose in the part frame.
    pub grasp: Isometry3<f64>,
    /// Other grasp poses in the part frame.
    pub alternative_grasps: Vec<Isometry3<f64>>,
    /// Geometry.
    pub shape: Option<Shape>,
    /// Boxes and cylinders (part frame) that approximate a mesh part where a gripper may hold
    /// it (o2ac's collision primitives): grasps are synthesised from them as from a primitive
    /// part's shape, while physics and checks keep the mesh. Empty for most parts.
    pub primitives: Vec<Shape>,
    /// Mass in kg.
    pub mass: Option<f64>,
    /// Centre of mass in the part frame.
    pub center_of_mass: Point3<f64>,
    /// Inertia tensor about the centre of mass (xx, yy, zz, xy, xz, yz).
    pub inertia: Option<[f64; 6]>,
    /// Bounding box in the part frame.
    pub bounding_box: Option<Aabb>,
}

/// A part's geometry.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A box with edge lengths, placed in the part frame.
    Box {
        /// Edge lengths.
        size: Vector3<f64>,
        /// Placement in the part frame.
        pose: Isometry3<f64>,
    },
    /// A cylinder along the Z axis of its placement.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length along the axis.
        height: f64,
        /// Placement in the part frame.
        pose: Isometry3<f64>,
    },
    /// A triangle mesh read from a file.
    Mesh {
        /// Path as written in the document.
        path: String,
        /// The file it was read from (the document's folder joined with `path`).
        file: std::path::PathBuf,
        /// Metres per mesh unit.
        scale: f64,
        /// Placement of the mesh coordinates in the part frame.
        pose: Isometry3<f64>,
        /// The mesh, in the part frame and in metres.
        mesh: Arc<Mesh>,
    },
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3<f64>,
    /// Upper corner.
    pub max: Point3<f64>,
}

impl Aabb {
    /// The axis-aligned box around this one moved by `pose` (its eight corners).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Aabb {
        let mut min = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut max = -min;
        for corner in 0..8 {
            let pick =
                |axis: usize, lo: f64, hi: f64| if corner >> axis & 1 == 0 { lo } else { hi };
            let p = pose
                * Point3::new(
                    pick(0, self.min.x, self.max.x),
                    pick(1, self.min.y, self.max.y),
                    pick(2, self.min.z, self.max.z),
                );
            min = min.inf(&p);
            max = max.sup(&p);
        }
        Aabb { min, max }
    }
}

/// The twelve relation kinds of the thesis (Sec. 2.9.3): six joints, six constraints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum RelationKind {
    Rigid,
    Rotational,
    Slider,
    Cylindrical,
    Planar,
    Ball,
    Mate,
    Flush,
    Insert,
    Angle,
    Tangent,
    Symmetry,
}

impl RelationKind {
    /// Every kind, joints first.
    pub const ALL: [RelationKind; 12] = [
        RelationKind::Rigid,
        RelationKind::Rotational,
        RelationKind::Slider,
        RelationKind::Cylindrical,
        RelationKind::Planar,
        RelationKind::Ball,
        RelationKind::Mate,
        RelationKind::Flush,
        RelationKind::Insert,
        RelationKind::Angle,
        RelationKind::Tangent,
        RelationKind::Symmetry,
    ];

    /// The document's name of the kind (`"rigid"`, `"mate"`, …).
    pub fn name(self) -> &'static str {
        match self {
            RelationKind::Rigid => "rigid",
            RelationKind::Rotational => "rotational",
            RelationKind::Slider => "slider",
            RelationKind::Cylindrical => "cylindrical",
            RelationKind::Planar => "planar",
            RelationKind::Ball => "ball",
            RelationKind::Mate => "mate",
            RelationKind::Flush => "flush",
            RelationKind::Insert => "insert",
            RelationKind::Angle => "angle",
            RelationKind::Tangent => "tangent",
            RelationKind::Symmetry => "symmetry",
        }
    }

    /// Parses a document name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The ontology class of relations of this kind.
    pub fn class(self) -> NamedNodeRef<'static> {
        match self {
            RelationKind::Rigid => vocab::RIGID_JOINT,
            RelationKind::Rotational => vocab::ROTATIONAL_JOINT,
            RelationKind::Slider => vocab::SLIDER_JOINT,
            RelationKind::Cylindrical => vocab::CYLINDRICAL_JOINT,
            RelationKind::Planar => vocab::PLANAR_JOINT,
            RelationKind::Ball => vocab::BALL_JOINT,
            RelationKind::Mate => vocab::MATE_CONSTRAINT,
            RelationKind::Flush => vocab::FLUSH_CONSTRAINT,
            RelationKind::Insert => vocab::INSERT_CONSTRAINT,
            RelationKind::Angle => vocab::ANGLE_CONSTRAINT,
            RelationKind::Tangent => vocab::TANGENT_CONSTRAINT,
            RelationKind::Symmetry => vocab::SYMMETRY_CONSTRAINT,
        }
    }

    /// The kind whose ontology class is `class`.
    pub fn from_class(class: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.class().as_str() == class)
    }

    /// Whether this is a joint (as opposed to a constraint).
    pub fn is_joint(self) -> bool {
        matches!(
            self,
            RelationKind::Rigid
                | RelationKind::Rotational
                | RelationKind::Slider
                | RelationKind::Cylindrical
                | RelationKind::Planar
                | RelationKind::Ball
        )
    }
}

/// A surface aligned by a relation, in its part's frame.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    /// Centre point.
    pub point: Point3<f64>,
    /// Outward unit normal.
    pub normal: Unit<Vector3<f64>>,
}

/// One joint or constraint.
#[derive(Debug, Clone)]
pub struct Relation {
    /// Full CAD name, suffixes included.
    pub name: String,
    /// Joint or constraint kind.
    pub kind: RelationKind,
    /// Index of the child part.
    pub child: usize,
    /// Index of the parent part.
    pub parent: usize,
    /// The child's surface.
    pub child_surface: Surface,
    /// The parent's surface.
    pub parent_surface: Surface,
    /// Explicit offset in metres.
    pub distance: Option<f64>,
    /// Multi-contact inside flag.
    pub inside: Option<bool>,
    /// `_PRESAT`.
    pub presatisfied: bool,
    /// Rigid and not `_NS`.
    pub screw: bool,
    /// `_G<n>`.
    pub group: Option<u32>,
}

/// One snapshot.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Name from the document.
    pub name: String,
    /// Part indices, in document order.
    pub parts: Vec<usize>,
    /// Relation indices, in document order.
    pub relations: Vec<usize>,
}
