//! The ontology's terms, defined once.
//!
//! Every IRI of `assembly_base.owl` that Rust code uses is a constant here, so a typo is a
//! compile error rather than an empty query result. `tests/ontology.rs` checks that this list and
//! the ontology file declare exactly the same terms.

use oxigraph::model::NamedNodeRef;

/// Namespace of the assembly base ontology's terms.
pub const NS: &str = "https://flexasm.org/ontology/assembly_base#";
/// IRI of the ontology document itself; also the name of the store graph holding the schema.
pub const ONTOLOGY: &str = "https://flexasm.org/ontology/assembly_base";
/// Version IRI of this release of the ontology.
pub const VERSION_IRI: &str = "https://flexasm.org/ontology/assembly_base/0.1.0";
/// Base of the IRIs minted for imported individuals and their named graphs.
pub const DATA_NS: &str = "https://flexasm.org/kb/";
/// Prefix used for the ontology namespace in serialised output.
pub const PREFIX: &str = "fa";

macro_rules! terms {
    ($( $(#[$doc:meta])* $name:ident = $local:literal; )*) => {
        $(
            $(#[$doc])*
            pub const $name: NamedNodeRef<'static> =
                NamedNodeRef::new_unchecked(concat!("https://flexasm.org/ontology/assembly_base#", $local));
        )*
        /// Every term of the ontology, in declaration order.
        pub const ALL: &[NamedNodeRef<'static>] = &[$($name),*];
    };
}

terms! {
    // Classes
    /// A complete CAD assembly: its parts, the relations between them and an ordered list of snapshots (Sec. 5.1.3.2).
    ASSEMBLY = "Assembly";
    /// The state of the assembly at one moment of its construction: the parts and relations the modeller left unsuppressed (Sec. 5.1.2.2). Snapshots are ordered by snapshotIndex.
    SNAPSHOT = "Snapshot";
    /// One occurrence of a component in the assembly, named component:index as in SCB4-10:3 (Sec. 5.1.3.3).
    PART = "Part";
    /// The single link between one parent and one child part within one snapshot; it groups every relation between the two (Sec. 5.1.3.2).
    CONNECTION = "Connection";
    /// A joint or constraint placed in the CAD model between a child and a parent part. Every relation is exactly one of the joint or constraint kinds below.
    RELATION = "Relation";
    /// A high-level relation that removes several degrees of freedom at once (Inventor joints).
    JOINT = "Joint";
    /// A low-level geometric relation between two surfaces (Inventor constraints).
    CONSTRAINT = "Constraint";
    /// Removes all degrees of freedom. A rigid joint is a screw unless its name carries the _NS suffix (Sec. 5.1.1.4).
    RIGID_JOINT = "RigidJoint";
    /// Leaves one rotational degree of freedom about the joint axis.
    ROTATIONAL_JOINT = "RotationalJoint";
    /// Leaves one translational degree of freedom along the joint axis.
    SLIDER_JOINT = "SliderJoint";
    /// Leaves rotation about and translation along the joint axis.
    CYLINDRICAL_JOINT = "CylindricalJoint";
    /// Leaves the two translations in a plane and the rotation about its normal.
    PLANAR_JOINT = "PlanarJoint";
    /// Leaves the three rotations about a common point.
    BALL_JOINT = "BallJoint";
    /// Two surfaces face each other (normals opposed), optionally at a distance.
    MATE_CONSTRAINT = "MateConstraint";
    /// Two surfaces are coplanar with aligned normals, optionally at a distance.
    FLUSH_CONSTRAINT = "FlushConstraint";
    /// A circular edge is inserted into another: axes aligned and the two planes mated (peg in hole).
    INSERT_CONSTRAINT = "InsertConstraint";
    /// Two surfaces or axes are held at a given angle.
    ANGLE_CONSTRAINT = "AngleConstraint";
    /// A curved surface touches another surface tangentially, as a belt touches a pulley.
    TANGENT_CONSTRAINT = "TangentConstraint";
    /// Two features are placed symmetrically about a plane.
    SYMMETRY_CONSTRAINT = "SymmetryConstraint";
    /// A rigid transform: a position and a unit-quaternion orientation. Lengths are in metres.
    POSE = "Pose";
    /// Three Cartesian coordinates (x, y, z).
    VECTOR3 = "Vector3";
    /// A point or translation, in metres.
    POSITION = "Position";
    /// A unit direction vector, such as a surface normal or an insertion axis.
    DIRECTION = "Direction";
    /// A rotation as a unit quaternion (qx, qy, qz, qw).
    ORIENTATION = "Orientation";
    /// The axis-aligned box of a part in its own frame, given as six signed distances from the centre of mass (Sec. 5.1.3.2): min values are negative or zero, max values positive or zero.
    BOUNDING_BOX = "BoundingBox";
    /// The inertia tensor about the centre of mass, in the part frame, in kg m^2.
    INERTIA_TENSOR = "InertiaTensor";
    /// The geometry of a part: a primitive or a reference to a mesh file.
    SHAPE = "Shape";
    /// A box with the given edge lengths, centred at its shape pose.
    BOX_SHAPE = "BoxShape";
    /// A cylinder of the given radius and height whose axis is the Z axis of its shape pose, centred there.
    CYLINDER_SHAPE = "CylinderShape";
    /// A triangle mesh stored in a file (STL or OBJ), with the length unit of its coordinates.
    MESH_SHAPE = "MeshShape";
    /// The surface a relation aligns on one side: the centre point of the surface and its outward normal, in that part's frame (Sec. 5.1.1.4).
    SURFACE = "Surface";
    /// Two parts of one snapshot that touch or overlap: one entry of the snapshot's symmetric collision matrix (Sec. 5.1.3.2).
    CONTACT = "Contact";
    /// An ordered list of actions that builds the assembly, derived from its snapshots (Sec. 5.1.4).
    PLAN = "Plan";
    /// One step of a plan: satisfy (or, if undo, release) one connection (Sec. 5.1.4).
    ACTION = "Action";
    /// A robot cell that executes skills: one or more arms (the thesis's cell has two, Sec. 5.1.5).
    ROBOT = "Robot";
    /// A robot arm with a gripper; at any moment it holds at most one part.
    ARM = "Arm";
    /// The end effector of an arm; a parallel gripper opens along the X axis of a grasp pose (Sec. 5.1.1.1).
    GRIPPER = "Gripper";
    /// The ordered elementary skills that execute a plan on a given cell (Sec. 5.1.5): the robot program.
    SKILL_SEQUENCE = "SkillSequence";
    /// One elementary skill of a skill sequence, executed by one arm (Sec. 5.1.6.1).
    SKILL = "Skill";
    /// Open the gripper, approach the part's grasp pose from outside its bounding box and close on it.
    GRASP_SKILL = "GraspSkill";
    /// Move the held part along the insertion axis to its final pose relative to the other target.
    INSERT_SKILL = "InsertSkill";
    /// Insert the held part while turning it about the insertion axis, advancing by the thread pitch.
    SCREW_SKILL = "ScrewSkill";
    /// Turn the held screw back one turn so that the parts it fixes can be shifted.
    UNSCREW_SKILL = "UnscrewSkill";
    /// Move a loosened, held part to its new pose within its slot.
    SHIFT_SKILL = "ShiftSkill";
    /// Open the gripper and move the arm to its home pose.
    RELEASE_SKILL = "ReleaseSkill";
    /// Stands for a multi-contact action (a belt over its pulleys) that no elementary skill performs yet; the dispatcher reports it instead of executing it.
    MULTI_CONTACT_SKILL = "MultiContactSkill";
    /// The log entry of one executed (or failed) skill: arm, start and end time, outcome.
    EXECUTION_RECORD = "ExecutionRecord";
    // Object properties
    /// A part occurrence of the assembly.
    HAS_PART = "hasPart";
    /// A snapshot of the assembly; their order is given by snapshotIndex.
    HAS_SNAPSHOT = "hasSnapshot";
    /// A joint or constraint of the CAD model, whichever snapshots use it.
    DECLARES_RELATION = "declaresRelation";
    /// A part that is present (unsuppressed) in the snapshot.
    INCLUDES_PART = "includesPart";
    /// A connection that is active in the snapshot.
    HAS_CONNECTION = "hasConnection";
    /// A grounded part of the snapshot, where the assembly starts (Sec. 5.1.1.1). The general strategy requires exactly one; the block-world strategy (Sec. 7.1.4) allows several.
    GROUNDED_PART = "groundedPart";
    /// A pair of parts in contact in the snapshot (a 1 in its collision matrix).
    HAS_CONTACT = "hasContact";
    /// One of the two parts of a contact.
    CONTACT_PART = "contactPart";
    /// The parent part: the one the child is placed on or into (Sec. 5.1.1.4).
    HAS_PARENT = "hasParent";
    /// The child part: the one that is moved and placed; Inventor selects it first.
    HAS_CHILD = "hasChild";
    /// A relation between the connection's parent and child that is active in its snapshot.
    HAS_RELATION = "hasRelation";
    /// Another connection of the same snapshot whose relations share a multi-contact group with this one; all related connections are satisfied before their common child (Sec. 5.1.3.3).
    RELATED_CONNECTION = "relatedConnection";
    /// The pose of the child's frame in the parent's frame once the relation is satisfied.
    HAS_TRANSFORM = "hasTransform";
    /// The surface of the parent that the relation aligns.
    PARENT_SURFACE = "parentSurface";
    /// The surface of the child that the relation aligns.
    CHILD_SURFACE = "childSurface";
    /// The direction in which the child moves into place, in the parent's frame: the inverse of the parent surface's normal (Sec. 5.1.1.4).
    INSERTION_AXIS = "insertionAxis";
    /// The centre point of the surface in its part's frame.
    SURFACE_POINT = "surfacePoint";
    /// The outward unit normal at the surface's centre point, in its part's frame.
    SURFACE_NORMAL = "surfaceNormal";
    /// The pose of the part's frame in the assembly frame once assembled.
    HAS_FINAL_POSE = "hasFinalPose";
    /// The pose of the part's frame in the world in the initial (kitting) scene (Sec. 5.2).
    HAS_INITIAL_POSE = "hasInitialPose";
    /// The preferred grasp pose relative to the centre of mass, axes parallel to the part frame: the gripper approaches along -Z and opens along X (Sec. 5.1.1.1).
    HAS_GRASP_POSE = "hasGraspPose";
    /// Another admissible grasp pose, expressed like hasGraspPose.
    HAS_ALTERNATIVE_GRASP_POSE = "hasAlternativeGraspPose";
    /// The bounding box of the part about its centre of mass.
    HAS_BOUNDING_BOX = "hasBoundingBox";
    /// The centre of mass in the part's frame.
    HAS_CENTER_OF_MASS = "hasCenterOfMass";
    /// The inertia tensor about the centre of mass.
    HAS_INERTIA = "hasInertia";
    /// The geometry of the part.
    HAS_SHAPE = "hasShape";
    /// A box or cylinder approximating a mesh part where a gripper may hold it: grasps are synthesised from it, physics keeps the mesh.
    HAS_PRIMITIVE = "hasPrimitive";
    /// Where a primitive shape sits in its part's frame; absent means the identity.
    SHAPE_POSE = "shapePose";
    /// The translation of the pose.
    HAS_POSITION = "hasPosition";
    /// The rotation of the pose.
    HAS_ORIENTATION = "hasOrientation";
    /// An action of the plan; their order is given by actionIndex.
    HAS_ACTION = "hasAction";
    /// The assembly the plan builds.
    PLAN_OF = "planOf";
    /// The connection the action satisfies or releases.
    ACTION_CONNECTION = "actionConnection";
    /// The snapshot whose differences produced the action (for a skill: its action's).
    ORIGIN_SNAPSHOT = "originSnapshot";
    /// An arm of the robot cell.
    HAS_ARM = "hasArm";
    /// The gripper mounted on the arm.
    HAS_GRIPPER = "hasGripper";
    /// The plan the skill sequence executes.
    SEQUENCE_OF = "sequenceOf";
    /// The robot cell the skill sequence is interpreted for.
    EXECUTED_BY = "executedBy";
    /// A skill of the sequence; their order is given by skillIndex.
    HAS_SKILL = "hasSkill";
    /// The arm that executes the skill.
    ACTING_ARM = "actingArm";
    /// The part the skill acts on (the part grasped, inserted, screwed …).
    SKILL_TARGET = "skillTarget";
    /// The part the target is inserted into, screwed into or shifted within.
    OTHER_TARGET = "otherTarget";
    /// The plan action the skill executes.
    FROM_ACTION = "fromAction";
    /// World state: the arm's gripper holds the part (a dynamic description, Sec. 4.4).
    HOLDS = "holds";
    /// World state: the part is placed on or in the other part.
    ATTACHED_TO = "attachedTo";
    /// The skill the record logs.
    LOGGED_SKILL = "loggedSkill";
    /// Derived: this undo action is immediately redone by the next action between the same parent and child, so together they are a shift or a re-tightening, not a disassembly (Sec. 5.1.5.2).
    REDONE_BY = "redoneBy";
    // Data properties
    /// The 1-based position of the snapshot in creation order.
    SNAPSHOT_INDEX = "snapshotIndex";
    /// The gap in metres below which two parts count as in contact in this snapshot.
    CONTACT_TOLERANCE = "contactTolerance";
    /// How the contacts were derived: 'bounding-box' (the thesis's heuristic) or 'mesh' (exact proximity).
    CONTACT_METHOD = "contactMethod";
    /// True for the part marked grounded in the CAD model; it is never moved by the robots.
    IS_GROUNDED = "isGrounded";
    /// The component (file) name shared by all instances, e.g. SCB4-10.
    COMPONENT_NAME = "componentName";
    /// The 1-based instance number of the component, e.g. 3 in SCB4-10:3.
    INSTANCE_INDEX = "instanceIndex";
    /// The mass in kilograms.
    MASS = "mass";
    /// The 1-based position of the part or relation in the CAD document, the order the CAD tool lists them in; algorithms that need a stable tie-break use it.
    DECLARATION_INDEX = "declarationIndex";
    /// True if the connection differs from its counterpart in the previous snapshot (Alg. 5.10).
    IS_CHANGED = "isChanged";
    /// For a multi-contact connection: true if the parent lies inside the deformable child (e.g. a pulley inside a belt).
    IS_INSIDE = "isInside";
    /// The distance in metres between the centre points of the two aligned surfaces (Sec. 2.9.3).
    OFFSET = "offset";
    /// True if satisfying the relation means screwing (rigid joints unless named _NS).
    IS_SCREW = "isScrew";
    /// True if the relation is already satisfied in the initial scene (named _PRESAT), e.g. a set screw delivered in its pulley.
    IS_PRESATISFIED = "isPresatisfied";
    /// The n of a `_G<n>` suffix: relations with the same group belong to one multi-contact child such as a belt.
    MULTI_CONTACT_GROUP = "multiContactGroup";
    /// The X coordinate.
    X = "x";
    /// The Y coordinate.
    Y = "y";
    /// The Z coordinate.
    Z = "z";
    /// The i component of the unit quaternion.
    QX = "qx";
    /// The j component of the unit quaternion.
    QY = "qy";
    /// The k component of the unit quaternion.
    QZ = "qz";
    /// The real component of the unit quaternion.
    QW = "qw";
    /// The signed distance from the centre of mass to the box's lower X face (<= 0).
    MIN_X = "minX";
    /// The signed distance from the centre of mass to the box's upper X face (>= 0).
    MAX_X = "maxX";
    /// The signed distance from the centre of mass to the box's lower Y face (<= 0).
    MIN_Y = "minY";
    /// The signed distance from the centre of mass to the box's upper Y face (>= 0).
    MAX_Y = "maxY";
    /// The signed distance from the centre of mass to the box's lower Z face (<= 0).
    MIN_Z = "minZ";
    /// The signed distance from the centre of mass to the box's upper Z face (>= 0).
    MAX_Z = "maxZ";
    /// The XX moment of inertia in kg m^2.
    IXX = "ixx";
    /// The YY moment of inertia in kg m^2.
    IYY = "iyy";
    /// The ZZ moment of inertia in kg m^2.
    IZZ = "izz";
    /// The XY product of inertia in kg m^2.
    IXY = "ixy";
    /// The XZ product of inertia in kg m^2.
    IXZ = "ixz";
    /// The YZ product of inertia in kg m^2.
    IYZ = "iyz";
    /// The edge length along X in metres.
    SIZE_X = "sizeX";
    /// The edge length along Y in metres.
    SIZE_Y = "sizeY";
    /// The edge length along Z in metres.
    SIZE_Z = "sizeZ";
    /// The radius in metres.
    RADIUS = "radius";
    /// The length along the axis in metres.
    HEIGHT = "height";
    /// The path of the mesh file, relative to the assembly document.
    MESH_PATH = "meshPath";
    /// Metres per mesh coordinate unit (0.001 for millimetres).
    MESH_UNIT_SCALE = "meshUnitScale";
    /// The 1-based position of the action in its plan.
    ACTION_INDEX = "actionIndex";
    /// True if the action releases its connection instead of satisfying it.
    IS_UNDO = "isUndo";
    /// The 1-based position of the skill in its sequence.
    SKILL_INDEX = "skillIndex";
    /// The arm's name in the cell, e.g. left or right.
    ARM_NAME = "armName";
    /// World state: the part is at its assembled pose (grounded parts from the start).
    IS_PLACED = "isPlaced";
    /// World state: the screw was turned back by one turn and no longer secures the parts it holds.
    IS_LOOSENED = "isLoosened";
    /// Derived world state: the part cannot move when released (grounded, screwed, pre-satisfied, or held down by a screwed part).
    IS_SECURED = "isSecured";
    /// Seconds since the start of the execution when the skill started.
    START_TIME = "startTime";
    /// Seconds since the start of the execution when the skill ended.
    END_TIME = "endTime";
    /// ok, or the reason the skill failed.
    OUTCOME = "outcome";
    /// Distance in metres between the pose the skill's effect predicts for the part it moved and the pose the backend measured.
    POSITION_ERROR = "positionError";
    /// Angle in radians between the orientation the skill's effect predicts for the part it moved and the one the backend measured.
    ANGLE_ERROR = "angleError";
    /// The execution backend that ran the skill: symbolic or rapier.
    BACKEND_NAME = "backendName";
    /// The plan algorithm: 'general' (Sec. 5.1.4) or 'block-world' (Sec. 7.1.4); on an assembly the one it asks for, on a plan the one that produced it.
    PLAN_STRATEGY = "planStrategy";
}
