//! The cell in rapier3d: the table, every part a rigid body with its mass properties under
//! gravity, and fixed joints to attach parts to each other (a secured relation, a grasp).
//!
//! This is the physics layer the rapier backend drives; UR5 arms are multibodies on position
//! motors ([`CellWorld::add_arm`]) with parallel grippers ([`CellWorld::add_gripper`]); the
//! arm links have no collision shapes (the motion planner keeps them clear). Parts collide through a convex decomposition of their meshes (fine for dynamics;
//! the insertion checks use triangle meshes), primitives through their own shapes. Contacts
//! between two parts whose collision shapes interpenetrate at their assembled poses (mated: a
//! tight fit, a thread, a hole the convex decomposition filled; or not: a screw through a plate
//! without a hole on its way into the part below) are filtered, so they do not push each other apart (what made the thesis's Gazebo parts fly away);
//! nor are contacts between parts fixed to each other (`physics/filter.rs`); all other contacts stay
//! on, so a part resting on its parent is held by it.
//! Lengths are metres; rapier's tolerances are scaled to centimetre parts (`length_unit`).

mod arm;
mod filter;
mod gripper;
mod rank;
mod seat;
mod tool;

use std::collections::HashSet;

use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion};
use rapier3d::prelude::*;

use self::filter::ContactFilter;
use super::workcell::Workcell;
use crate::analyze::Analysis;
use crate::check::Shapes;
use crate::model::{Assembly, Shape};

/// Simulation step, seconds.
pub const DT: f64 = 1.0 / 240.0;

/// Natural frequency of contacts between moving bodies, hertz (twice that against fixed ones).
const CONTACT_FREQUENCY: f64 = 120.0;

/// Linear damping of parts, 1/s.
const PART_LINEAR_DAMPING: f32 = 0.5;
/// The least mass a part is simulated with, kg. Rapier's solver does not hold a gram-light part
/// against a kilogram arm link: a 2 g cap on the grasp joint shook by degrees in the hand, and
/// soft contacts let pads sink a millimetre into it. Lighter parts are simulated this heavy.
const MIN_MASS: f64 = 0.02;
/// Angular damping of parts, 1/s.
const PART_ANGULAR_DAMPING: f32 = 3.0;

/// The cell as rapier bodies.
pub struct CellWorld {
    world: PhysicsWorld,
    /// Per part, its body (`None` for a part without geometry).
    bodies: Vec<Option<RigidBodyHandle>>,
    /// Which contacts are not computed (parts overlapping when assembled, parts fixed to each
    /// other).
    ignored: ContactFilter,
    /// Part pairs (parent, child) whose meshes interfere when assembled (a press fit, a thread).
    press_fits: HashSet<(usize, usize)>,
    /// Simulated time, seconds.
    time: f64,
    /// The arms.
    arms: Vec<arm::ArmBodies>,
}

pub use arm::ArmBodies;
pub use gripper::{Grip, GripperBodies, GripperSpec, PALM_HALF};
pub use tool::{ToolBodies, ToolSpec};

fn to_pose(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    let t = p.translation.vector;
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

fn from_pose(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

fn vector(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// The dynamic collision shape of a part, in its part frame.
fn shape(s: &Shape) -> Option<Dynamic> {
    match s {
        Shape::Box { size, pose } => Some((
            SharedShape::cuboid(
                (size.x / 2.0) as f32,
                (size.y / 2.0) as f32,
                (size.z / 2.0) as f32,
            ),
            *pose,
        )),
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            // A disc (no taller than its radius) as parry's exact cylinder: two 24-sided prisms
            // face on face get a single contact point, and a 4 mm facing let go 0.5 mm above
            // a base plate fell through it; exact cylinders get four and rest. Anything
            // slenderer as a 24-sided prism: the exact cylinder lets a thin one lying on its
            // side (a 1 mm pin) sink through the table, polyhedra rest.
            if *height <= *radius {
                // parry's cylinder runs along its Y axis; ours along Z.
                let upright = UnitQuaternion::from_axis_angle(
                    &nalgebra::Vector3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                );
                return Some((
                    SharedShape::cylinder((height / 2.0) as f32, *radius as f32),
                    *pose * upright,
                ));
            }
            let n = 24;
            let points: Vec<Vector> = (0..2 * n)
                .map(|i| {
                    // Facets (not edges) face ±X and ±Y: a cylinder lying in a quarter-turn
                    // orientation rests on a facet instead of rolling 7.5° off an edge.
                    let a = ((i % n) as f64 + 0.5) * std::f64::consts::TAU / n as f64;
                    let z = if i < n { -height / 2.0 } else { height / 2.0 };
                    Vector::new(
                        (radius * a.cos()) as f32,
                        (radius * a.sin()) as f32,
                        z as f32,
                    )
                })
                .collect();
            let prism = SharedShape::convex_hull(&points)?;
            // Standing on an end face, the prism alone walks (a 50 mm hub 4 mm in 5 s, nothing
            // else touching) or, slender, falls over (the BDU's 35 mm shaft BGPSL6 in 3 s):
            // parry's contact features have four vertices at most, so its 24-gon end face meets
            // the table in a patch at one side. A square plate well inside each end face, flush
            // with it, gives the table a four-point contact.
            let half = 0.6 * radius;
            let t = (0.1 * height).min(1e-3);
            let plate = SharedShape::cuboid(half as f32, half as f32, (t / 2.0) as f32);
            let end = |z: f64| (to_pose(&Isometry3::translation(0.0, 0.0, z)), plate.clone());
            let parts = vec![
                (Pose::IDENTITY, prism),
                end(-(height - t) / 2.0),
                end((height - t) / 2.0),
            ];
            Some((SharedShape::compound(parts), *pose))
        }
        Shape::Mesh { mesh, .. } => {
            // A block (the mesh fills its box) as parry's exact cuboid: as a polyhedron, the
            // peg board's cap resting on its peg got a 15 mm penetration across the peg's side
            // from the polyhedra's contact search instead of the 0.2 mm one on its top, fell
            // and walked 1.5 mm off with nothing touching it.
            let aabb = mesh.aabb();
            let size = aabb.max - aabb.min;
            if size.x * size.y * size.z <= mesh.volume * (1.0 + CONVEX) {
                let half = size / 2.0;
                let centre = Isometry3::translation(
                    aabb.min.x + half.x,
                    aabb.min.y + half.y,
                    aabb.min.z + half.z,
                );
                let cuboid = SharedShape::cuboid(half.x as f32, half.y as f32, half.z as f32);
                return Some((cuboid, centre));
            }
            let v: Vec<Vector> = mesh.vertices.iter().map(vector).collect();
            // Any other convex mesh (a plain pin) is its own hull: the decomposition voxelizes
            // it into overlapping pieces whose inner edges catch what rests or slides on it.
            let hull = SharedShape::convex_hull(&v).filter(|hull| {
                f64::from(hull.mass_properties(1.0).mass()) <= mesh.volume * (1.0 + CONVEX)
            });
            let shape =
                hull.unwrap_or_else(|| SharedShape::convex_decomposition(&v, &mesh.triangles));
            Some((shape, Isometry3::identity()))
        }
    }
}

/// How much more than a mesh's own volume its box or convex hull may hold to stand for it (a
/// block or a convex mesh read in single precision): a hole or a notch holds far more.
const CONVEX: f64 = 0.01;

/// A part's dynamic collision shape and its placement in the part frame.
type Dynamic = (SharedShape, Isometry3<f64>);

/// Whether `a` and `b` are the same mesh file read the same way (scale, placement in the part
/// frame): their dynamic shapes are the same.
fn same_mesh(a: &Shape, b: &Shape) -> bool {
    match (a, b) {
        (
            Shape::Mesh {
                file: fa,
                scale: sa,
                pose: pa,
                ..
            },
            Shape::Mesh {
                file: fb,
                scale: sb,
                pose: pb,
                ..
            },
        ) => fa == fb && sa == sb && pa == pb,
        _ => false,
    }
}

/// Penetration (m) beyond which two parts' convex decompositions count as overlapping:
/// more than the decomposition's own inflation (about a voxel), less than a filled hole.
const OVERLAP: f64 = 2e-3;

/// Whether parts `a` and `b` overlap at their assembled poses: their meshes interfere (a
/// thread, a press fit), or their dynamic shapes do (a hole the decomposition filled).
fn interpenetrate(
    asm: &Assembly,
    exact: &Shapes,
    dynamic: &[Option<(SharedShape, Isometry3<f64>)>],
    cell: &Workcell,
    a: usize,
    b: usize,
) -> bool {
    if exact.interferes(a, b) || exact.interferes(b, a) {
        return true;
    }
    let (Some((sa, la)), Some((sb, lb))) = (&dynamic[a], &dynamic[b]) else {
        return false;
    };
    let pa = to_pose(&(cell.final_pose(&asm.parts[a]) * la));
    let pb = to_pose(&(cell.final_pose(&asm.parts[b]) * lb));
    // parry measures penetration between convex shapes: compare the pieces pairwise.
    let pieces = |s: &SharedShape, p: Pose| -> Vec<(Pose, SharedShape)> {
        match s.as_compound() {
            Some(c) => c
                .shapes()
                .iter()
                .map(|(q, s)| (p * *q, s.clone()))
                .collect(),
            None => vec![(p, s.clone())],
        }
    };
    let (qa, qb) = (pieces(sa, pa), pieces(sb, pb));
    qa.iter().any(|(p1, s1)| {
        qb.iter().any(|(p2, s2)| {
            match rapier3d::parry::query::contact(p1, s1.as_ref(), p2, s2.as_ref(), 0.0) {
                Ok(Some(c)) => (c.dist as f64) < -OVERLAP,
                Ok(None) => false,
                // A pair parry cannot measure: better passing through than exploding.
                Err(_) => true,
            }
        })
    })
}

impl CellWorld {
    /// Builds the cell with every part at `poses` (world frame); parts in `fixed` (the grounded
    /// part) do not move. Mass properties come from the analysis, not from the collider.
    pub fn new(
        asm: &Assembly,
        analysis: &Analysis,
        cell: &Workcell,
        poses: &[Isometry3<f64>],
        fixed: &[bool],
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = DT as f32;
        world.integration_parameters.length_unit = 0.01;
        // Stiffer contacts than rapier's (30 Hz between moving bodies, 60 Hz against fixed
        // ones): at those, a stack of three 45 g blocks settles 0.5–1 mm into itself, as much as
        // the placement tolerance.
        world
            .integration_parameters
            .contact_softness
            .natural_frequency = CONTACT_FREQUENCY as f32;
        world
            .integration_parameters
            .static_contact_softness
            .natural_frequency = 2.0 * CONTACT_FREQUENCY as f32;
        let table = world.bodies.insert(RigidBodyBuilder::fixed().pose(to_pose(
            &Isometry3::translation(0.0, 0.0, -cell.table_thickness / 2.0),
        )));
        let top = ColliderBuilder::cuboid(
            (cell.table[0] / 2.0) as f32,
            (cell.table[1] / 2.0) as f32,
            (cell.table_thickness / 2.0) as f32,
        )
        .friction(0.8);
        world
            .colliders
            .insert_with_parent(top, table, &mut world.bodies);
        if let Some((at, half)) = cell.pedestal_box(asm) {
            let pedestal = world
                .bodies
                .insert(RigidBodyBuilder::fixed().pose(to_pose(&at)));
            let c = ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                .friction(0.8);
            world
                .colliders
                .insert_with_parent(c, pedestal, &mut world.bodies);
        }
        let mut bodies = Vec::new();
        // Each part's dynamic shape once, and once per mesh file that several parts are made
        // of (a convex decomposition is costly: the WRS unit's nine M4 screws share one).
        let mut made: Vec<(&Shape, Option<Dynamic>)> = Vec::new();
        let dynamic: Vec<Option<Dynamic>> = (asm.parts.iter())
            .map(|p| {
                let s = p.shape.as_ref()?;
                if let Some((_, d)) = made.iter().find(|(m, _)| same_mesh(m, s)) {
                    return d.clone();
                }
                let d = shape(s);
                made.push((s, d.clone()));
                d
            })
            .collect();
        for (k, p) in asm.parts.iter().enumerate() {
            let Some((collider, local)) = dynamic[k].clone() else {
                bodies.push(None);
                continue;
            };
            let g = &analysis.parts[k];
            let builder = if fixed[k] {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            // Damping stands in for rolling resistance and air, which rapier does not model: a
            // round part lying on the table would otherwise roll away on solver jitter.
            let mut builder = builder
                .pose(to_pose(&poses[k]))
                .can_sleep(false)
                .linear_damping(PART_LINEAR_DAMPING)
                .angular_damping(PART_ANGULAR_DAMPING)
                .dominance_group(rank::LOOSE_DOMINANCE)
                .ccd_enabled(true);
            if let (Some(m), Some(i)) = (g.mass, g.inertia) {
                // At least MIN_MASS, the inertia scaled alike (the same mass distribution).
                let scale = (MIN_MASS / m).max(1.0);
                let m = m * scale;
                let tensor =
                    Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]) * scale;
                let c = |r: usize, col: usize| tensor[(r, col)] as f32;
                let matrix = Matrix::from_cols(
                    Vector::new(c(0, 0), c(1, 0), c(2, 0)),
                    Vector::new(c(0, 1), c(1, 1), c(2, 1)),
                    Vector::new(c(0, 2), c(1, 2), c(2, 2)),
                );
                builder = builder.additional_mass_properties(MassProperties::with_inertia_matrix(
                    vector(&p.center_of_mass),
                    m as f32,
                    matrix,
                ));
            }
            let handle = world.bodies.insert(builder);
            let c = ColliderBuilder::new(collider)
                .position(to_pose(&local))
                .density(0.0)
                .friction(0.7)
                .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
            world
                .colliders
                .insert_with_parent(c, handle, &mut world.bodies);
            bodies.push(Some(handle));
        }
        let mut ignored = ContactFilter::default();
        let exact = Shapes::new(asm, asm.contact_tolerance);
        let mut press_fits = HashSet::new();
        for r in &asm.relations {
            let (Some(a), Some(b)) = (bodies[r.parent], bodies[r.child]) else {
                continue;
            };
            if interpenetrate(asm, &exact, &dynamic, cell, r.parent, r.child) {
                ignored.overlapping.insert(filter::key(a, b));
            }
            if exact.interferes(r.parent, r.child) || exact.interferes(r.child, r.parent) {
                press_fits.insert((r.parent, r.child));
            }
        }
        // Parts not mated with each other that overlap when assembled cannot both reach their
        // place with their contacts on (a screw through a plate into the base: a primitive
        // plate has no hole).
        let mated: HashSet<(usize, usize)> = asm
            .relations
            .iter()
            .map(|r| (r.parent.min(r.child), r.parent.max(r.child)))
            .collect();
        let boxes: Vec<_> = asm.parts.iter().map(crate::analyze::world_aabb).collect();
        // Deep along every axis, or across the whole of a part thinner than that (the BDU
        // pulley's 1 mm flange, a solid disc with the shaft through it: the two fought in the
        // physics as if the shaft pierced a wall, and the pulley shook on its shaft).
        let deep = |a: usize, b: usize| match (&boxes[a], &boxes[b]) {
            (Some(x), Some(y)) => (0..3).all(|i| {
                let thinner = (x.max[i] - x.min[i]).min(y.max[i] - y.min[i]);
                x.max[i].min(y.max[i]) - x.min[i].max(y.min[i]) > OVERLAP.min(thinner / 2.0)
            }),
            _ => false,
        };
        for a in 0..asm.parts.len() {
            for b in a + 1..asm.parts.len() {
                let (Some(ha), Some(hb)) = (bodies[a], bodies[b]) else {
                    continue;
                };
                if mated.contains(&(a, b)) || !deep(a, b) {
                    continue;
                }
                if interpenetrate(asm, &exact, &dynamic, cell, a, b) {
                    ignored.overlapping.insert(filter::key(ha, hb));
                }
            }
        }
        CellWorld {
            world,
            bodies,
            ignored,
            press_fits,
            time: 0.0,
            arms: Vec::new(),
        }
    }

    /// Advances the simulation by `seconds` (whole steps).
    pub fn run(&mut self, seconds: f64) {
        let steps = (seconds / DT).round() as usize;
        for _ in 0..steps {
            self.world.step_with_events(&self.ignored, &());
            self.time += DT;
        }
    }

    /// The part pairs whose contacts are filtered (overlapping when assembled).
    pub fn filtered_pairs(&self) -> Vec<(usize, usize)> {
        let part = |h: RigidBodyHandle| self.bodies.iter().position(|b| *b == Some(h));
        let mut out: Vec<(usize, usize)> = self
            .ignored
            .overlapping
            .iter()
            .filter_map(|&(a, b)| Some((part(a)?, part(b)?)))
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        out.sort_unstable();
        out
    }

    /// Simulated time so far, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The collider of a part (`None` without geometry).
    fn part_collider(&self, part: usize) -> Option<ColliderHandle> {
        let h = self.bodies.get(part).copied().flatten()?;
        self.world.bodies.get(h)?.colliders().first().copied()
    }

    /// A part's collision shape as the physics has it, posed in the part frame (a mesh's
    /// convex pieces: what a hand meets, a few millimetres fuller than the mesh where the
    /// decomposition bridges a notch).
    pub fn part_shape(&self, part: usize) -> Option<(Isometry3<f64>, SharedShape)> {
        let c = self.world.colliders.get(self.part_collider(part)?)?;
        let local = c
            .position_wrt_parent()
            .map_or(Isometry3::identity(), from_pose);
        Some((local, c.shared_shape().clone()))
    }

    /// The world pose of a part's frame (`None` without geometry).
    pub fn pose(&self, part: usize) -> Option<Isometry3<f64>> {
        let h = self.bodies.get(part).copied().flatten()?;
        Some(from_pose(self.world.bodies.get(h)?.position()))
    }

    /// A part's mass in the physics, kilograms (`None` without geometry).
    pub fn mass(&self, part: usize) -> Option<f64> {
        let h = self.bodies.get(part).copied().flatten()?;
        Some(self.world.bodies.get(h)?.mass() as f64)
    }

    /// Fixes `child` to `parent` where they are now (a secured relation); returns the joint.
    pub fn attach(&mut self, parent: usize, child: usize) -> Option<ImpulseJointHandle> {
        let (a, b) = (self.bodies[parent]?, self.bodies[child]?);
        let pa = *self.world.bodies.get(a)?.position();
        let pb = *self.world.bodies.get(b)?.position();
        let joint = FixedJointBuilder::new()
            .local_frame1(pa.inv_mul(&pb))
            .local_frame2(Pose::IDENTITY);
        let handle = self.world.impulse_joints.insert(a, b, joint, true);
        self.ignored.fixed(handle, a, b);
        Some(handle)
    }

    /// Removes a joint made by [`CellWorld::attach`], [`CellWorld::attach_at`] or
    /// [`CellWorld::seat`].
    pub fn detach(&mut self, joint: ImpulseJointHandle) {
        self.world.impulse_joints.remove(joint, true);
        self.ignored.unfixed(joint);
    }
}

/// Body bookkeeping for recording and securing, kept apart from the constructor.
impl CellWorld {
    /// Fixes `child` to `parent` at the relative pose `child_in_parent` (seats it exactly: a
    /// screw pulled tight, a press fit); returns the joint.
    pub fn attach_at(
        &mut self,
        parent: usize,
        child: usize,
        child_in_parent: &Isometry3<f64>,
    ) -> Option<ImpulseJointHandle> {
        let (a, b) = (self.bodies[parent]?, self.bodies[child]?);
        let joint = FixedJointBuilder::new()
            .local_frame1(to_pose(child_in_parent))
            .local_frame2(Pose::IDENTITY);
        let handle = self.world.impulse_joints.insert(a, b, joint, true);
        self.ignored.fixed(handle, a, b);
        Some(handle)
    }

    /// Whether `child`'s mesh interferes with `parent`'s when assembled (a press fit, a thread).
    pub fn is_press_fit(&self, parent: usize, child: usize) -> bool {
        self.press_fits.contains(&(parent, child))
    }

    /// Whether the contacts between parts `a` and `b` are filtered.
    pub fn is_filtered(&self, a: usize, b: usize) -> bool {
        match (
            self.bodies.get(a).copied().flatten(),
            self.bodies.get(b).copied().flatten(),
        ) {
            (Some(x), Some(y)) => self.ignored.overlapping.contains(&filter::key(x, y)),
            _ => false,
        }
    }

    /// Every body's world pose for a replay frame: parts with geometry (model order), then per
    /// arm its six links and its two pads.
    pub fn body_poses(&self) -> Vec<Isometry3<f64>> {
        let pose = |h: RigidBodyHandle| {
            self.world
                .bodies
                .get(h)
                .map(|b| from_pose(b.position()))
                .unwrap_or_else(Isometry3::identity)
        };
        let mut out: Vec<Isometry3<f64>> = self.bodies.iter().flatten().map(|h| pose(*h)).collect();
        for a in &self.arms {
            out.extend(a.links.iter().map(|h| pose(*h)));
            if let Some(g) = &a.gripper {
                out.extend(g.pad_bodies().map(pose));
            }
        }
        out
    }

    /// The names of [`CellWorld::body_poses`]' entries.
    pub fn body_names(&self, asm: &Assembly) -> Vec<String> {
        let mut out: Vec<String> = self
            .bodies
            .iter()
            .zip(&asm.parts)
            .filter(|(b, _)| b.is_some())
            .map(|(_, p)| p.name.clone())
            .collect();
        for a in &self.arms {
            out.extend((1..=6).map(|i| format!("{}/link{i}", a.name)));
            if a.gripper.is_some() {
                out.extend(["pad+x", "pad-x"].map(|p| format!("{}/{p}", a.name)));
            }
        }
        out
    }
}
