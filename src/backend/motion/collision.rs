//! A kinematic collision model of UR5 arms, their tools, carried parts and static obstacles
//! (the approximation is described at [`ArmModel`]).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d::bounding_volume::BoundingVolume;
use parry3d::math::{Pose, Rot3, Vector};
use parry3d::query;
use parry3d::shape::SharedShape;

use crate::kinematics::{Joints, Ur};

/// The index [`ArmModel::shapes`] gives the tool's shapes (links are 0…6).
pub const TOOL: usize = 7;
/// The index [`ArmModel::shapes`] gives the finger pads' shapes.
pub const PADS: usize = 8;
/// How close a finger pad may come to an obstacle or a held part, metres: the pads are exact boxes whose
/// tips close on parts among others (a screw head standing 4 mm out of its plate is held by
/// its last 3 mm), where the arm's margin would keep them off every part they must reach.
pub const PAD_MARGIN: f64 = 0.0005;

/// The real UR5's shoulder offset along the joint-2 axis, metres: where the upper arm runs.
const SHOULDER_OFFSET: f64 = 0.13585;
/// The real UR5's wrist-1 offset from the forearm along the joint-4 axis, metres.
const WRIST_OFFSET: f64 = 0.093;

/// One arm for collision checking: its kinematics, where it stands and what it carries on its
/// flange.
///
/// Every link is a capsule (the base column a cylinder, the flange a disc) placed by forward
/// kinematics: no dynamics, no contact forces, only "would these shapes come closer than the
/// margin at this configuration". The capsules follow the real UR5 rather than the DH skeleton:
/// the DH model nets the real 0.13585 m shoulder offset and −0.1197 m elbow offset along the
/// joint-2 axis into `d4` = 0.10915 m, so here the upper arm runs 0.13585 m along that axis and
/// the forearm 0.01615 m, joined by an elbow capsule along the axis. Radii (0.075 m base column
/// and shoulder, 0.06 m upper arm and elbow, 0.045 m forearm and wrist, 0.0315 m flange) enclose
/// the housings, so the model errs towards reporting a collision. The offsets are the UR5's; the
/// link lengths come from [`ArmModel::ur`].
#[derive(Debug, Clone)]
pub struct ArmModel {
    /// The arm's name, used in [`Hit`] messages ("left link 3 and table").
    pub name: String,
    /// The arm's kinematics (DH parameters and joint limits).
    pub ur: Ur,
    /// The arm's base frame in the world.
    pub base: Isometry3<f64>,
    /// Gripper shapes, each posed in the flange frame (DH frame 6).
    pub tool: Vec<(Isometry3<f64>, SharedShape)>,
    /// The finger pads, posed in the flange frame: like [`ArmModel::tool`], but kept only
    /// `PAD_MARGIN` off obstacles and the parts the other arms hold.
    pub pads: Vec<(Isometry3<f64>, SharedShape)>,
}

/// A static shape in the cell: a table, a fixture, a placed part.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// The name [`Hit`] reports and `ignore` lists match ("table" is special, see
    /// [`CollisionWorld::check`]).
    pub label: String,
    /// The shape's pose in the world.
    pub pose: Isometry3<f64>,
    /// The shape, in metres.
    pub shape: SharedShape,
}

/// A part carried by an arm: it moves with that arm's flange.
#[derive(Debug, Clone)]
pub struct Held {
    /// Index of the carrying arm in [`CollisionWorld::arms`].
    pub arm: usize,
    /// The part's shape, in metres.
    pub shape: SharedShape,
    /// The shape's pose in the flange frame.
    pub in_flange: Isometry3<f64>,
    /// The part's name, for [`Hit`] messages.
    pub label: String,
}

/// Why a configuration is not free: the first pair of shapes found too close (or why the
/// configuration could not be checked). Displays as `what`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what}")]
pub struct Hit {
    /// The two things that collide, e.g. "left link 3 and table".
    pub what: String,
}

impl Hit {
    fn new(what: impl Into<String>) -> Hit {
        Hit { what: what.into() }
    }
}

/// Arms, obstacles and a safety margin: everything a configuration is checked against.
#[derive(Debug, Clone)]
pub struct CollisionWorld {
    /// Every arm in the cell.
    pub arms: Vec<ArmModel>,
    /// Every static shape.
    pub obstacles: Vec<Obstacle>,
    /// Shapes closer than this count as colliding, metres (≤ 0: only overlap counts).
    pub margin: f64,
}

/// An nalgebra pose (metres) as parry's single-precision pose (metres, no scaling).
pub fn to_parry(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rot3::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

fn capsule_z(z0: f64, z1: f64, radius: f64) -> SharedShape {
    capsule([0.0, 0.0, z0], [0.0, 0.0, z1], radius)
}

fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> SharedShape {
    let v = |p: [f64; 3]| Vector::new(p[0] as f32, p[1] as f32, p[2] as f32);
    SharedShape::capsule(v(a), v(b), radius as f32)
}

/// A cylinder along Z from `z0` to `z1` of the frame it is placed in: (local pose, shape).
fn cylinder_z(z0: f64, z1: f64, r: f64) -> (Isometry3<f64>, SharedShape) {
    // parry's cylinders run along Y.
    let up = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let pose = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.5 * (z0 + z1)), up);
    let half = (0.5 * (z1 - z0)).abs() as f32;
    (pose, SharedShape::cylinder(half, r as f32))
}

impl ArmModel {
    /// A bare arm (no tool) named `name` standing at `base`.
    pub fn new(name: &str, ur: Ur, base: Isometry3<f64>) -> ArmModel {
        ArmModel {
            name: name.to_string(),
            ur,
            base,
            tool: Vec::new(),
            pads: Vec::new(),
        }
    }

    /// The arm's collision shapes at `q`, each as (link, world pose, shape): link 0 is the base
    /// column, 1…6 the links moved by joints 1…6 (a link may have several shapes), [`TOOL`] the
    /// tool's shapes. See [`ArmModel`] for the approximation.
    pub fn shapes(&self, q: &Joints) -> Vec<LinkShape> {
        self.shapes_and_flange(q).0
    }

    /// [`Self::shapes`] and the flange's world pose, from one forward kinematics pass.
    fn shapes_and_flange(&self, q: &Joints) -> (Vec<LinkShape>, Isometry3<f64>) {
        let ur = &self.ur;
        let f = ur.frames(q);
        let w = |k: usize| self.base * f[k];
        let forearm = ur.d4 - WRIST_OFFSET;
        let (base_pose, base_shape) = cylinder_z(0.0, ur.d1, 0.075);
        let (flange_pose, flange_shape) = cylinder_z(-0.01, 0.0, 0.0315);
        let (s, f) = (SHOULDER_OFFSET, forearm);
        let upper = capsule([-ur.a2, 0.0, s], [0.0, 0.0, s], 0.06);
        let fore = capsule([-ur.a3, 0.0, f], [0.0, 0.0, f], 0.045);
        let mut out = vec![
            (0, self.base * base_pose, base_shape),
            (1, w(0), capsule_z(0.0, s, 0.075)),
            (2, w(1), upper),
            (2, w(1), capsule_z(f, s, 0.06)),
            (3, w(2), fore),
            (4, w(2), capsule_z(f, ur.d4, 0.045)),
            (4, w(3), capsule_z(0.0, ur.d5, 0.045)),
            (5, w(4), capsule_z(0.0, (ur.d6 - 0.045).max(0.0), 0.045)),
            (6, w(5) * flange_pose, flange_shape),
        ];
        let flange = w(5);
        let tool = self.tool.iter();
        out.extend(tool.map(|(pose, shape)| (TOOL, flange * pose, shape.clone())));
        let pads = self.pads.iter();
        out.extend(pads.map(|(pose, shape)| (PADS, flange * pose, shape.clone())));
        (out, flange)
    }
}

/// One collision shape of an arm: (link, world pose, shape), as [`ArmModel::shapes`] gives them.
pub type LinkShape = (usize, Isometry3<f64>, SharedShape);

/// What a body in a check belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owner {
    /// Link or [`TOOL`] of an arm: (arm, link).
    Link(usize, usize),
    /// A held part: (arm, index into `held`).
    Held(usize, usize),
    /// An obstacle: index into `obstacles`.
    Obstacle(usize),
}

/// A shape placed for one check, with its bounding box for a quick rejection.
struct Body {
    owner: Owner,
    pose: Pose,
    shape: SharedShape,
    aabb: parry3d::bounding_volume::Aabb,
}

impl Body {
    fn new(owner: Owner, iso: &Isometry3<f64>, shape: SharedShape) -> Body {
        let pose = to_parry(iso);
        let aabb = shape.compute_aabb(&pose);
        Body {
            owner,
            pose,
            shape,
            aabb,
        }
    }
}

fn finite_pose(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().all(|x| x.is_finite())
        && iso.rotation.coords.iter().all(|x| x.is_finite())
}

/// Whether the moving arm's own bodies `a` and `b` are a pair worth checking (the pairs are
/// listed at [`CollisionWorld::check`]); `l >= 4` is the wrist group or the tool.
fn self_pair(a: Owner, b: Owner) -> bool {
    match (a, b) {
        (Owner::Link(_, i), Owner::Link(_, j)) => {
            let (i, j) = (i.min(j), i.max(j));
            // (3, 5): the wrist-2 housing sits on wrist 1's offset beside the forearm; their
            // capsules touch in folded-wrist postures the real arm takes without contact.
            j - i >= 2 && (i, j) != (0, 2) && (i, j) != (3, 5) && !(i >= 4 && j >= 4)
        }
        (Owner::Link(_, l), Owner::Held(..)) | (Owner::Held(..), Owner::Link(_, l)) => l < 4,
        _ => false,
    }
}

impl CollisionWorld {
    fn name(&self, owner: Owner, held: &[Held]) -> String {
        let arm = |a: usize| self.arms.get(a).map_or("?", |m| m.name.as_str());
        match owner {
            // The palm, the pads and a screw tool in them: "hand" (it said "tool" before the
            // screw tool came, which then read as the screwdriver).
            Owner::Link(a, TOOL | PADS) => format!("{} hand", arm(a)),
            Owner::Link(a, l) => format!("{} link {l}", arm(a)),
            Owner::Held(a, h) => format!("{} {}", arm(a), held[h].label),
            Owner::Obstacle(o) => self.obstacles[o].label.clone(),
        }
    }

    fn hit(&self, a: Owner, b: Owner, held: &[Held]) -> Hit {
        Hit::new(format!("{} and {}", self.name(a, held), self.name(b, held)))
    }

    /// Every body of arm `a` at `q`: links, tool and the parts it holds; `None` if `q` or the
    /// arm's base is not finite or `q` is outside the joint limits.
    fn bodies(&self, a: usize, q: &Joints, held: &[Held], ignore: &[&str]) -> Option<Vec<Body>> {
        let arm = &self.arms[a];
        let valid = q.iter().all(|x| x.is_finite()) && arm.ur.limits.contains(q);
        if !valid || !finite_pose(&arm.base) {
            return None;
        }
        let (shapes, flange) = arm.shapes_and_flange(q);
        if !shapes.iter().all(|(_, iso, _)| finite_pose(iso)) {
            return None; // a non-finite tool pose
        }
        let mut out: Vec<Body> = (shapes.into_iter())
            .map(|(link, iso, shape)| Body::new(Owner::Link(a, link), &iso, shape))
            .collect();
        let carried = |h: &Held| h.arm == a && !ignore.contains(&h.label.as_str());
        for (h, part) in held.iter().enumerate().filter(|(_, h)| carried(h)) {
            let iso = flange * part.in_flange;
            if !finite_pose(&iso) {
                return None;
            }
            out.push(Body::new(Owner::Held(a, h), &iso, part.shape.clone()));
        }
        Some(out)
    }

    /// Whether two bodies come closer than the margin (an unsupported shape pair counts as a
    /// collision: the check errs on the safe side).
    fn close(&self, a: &Body, b: &Body) -> bool {
        let margin = if self.margin.is_finite() {
            self.margin.max(0.0)
        } else {
            0.0
        };
        let pad = |x: &Body| matches!(x.owner, Owner::Link(_, PADS));
        // A part: in place or in the other hand (this arm's own are not checked against it).
        let obstacle = |x: &Body| matches!(x.owner, Owner::Obstacle(_) | Owner::Held(..));
        let margin = if (pad(a) && obstacle(b)) || (pad(b) && obstacle(a)) {
            margin.min(PAD_MARGIN) as f32
        } else {
            margin as f32
        };
        if !a.aabb.loosened(margin).intersects(&b.aabb) {
            return false;
        }
        if margin > 0.0 {
            // `contact` with the margin as its prediction, not `distance`: parry 0.31's
            // distance between a cuboid and a cylinder is 0 where they are a millimetre apart.
            query::contact(&a.pose, &*a.shape, &b.pose, &*b.shape, margin).map_or(true, |c| {
                c.is_some_and(|c| c.dist.is_nan() || c.dist < margin)
            })
        } else {
            query::intersection_test(&a.pose, &*a.shape, &b.pose, &*b.shape)
                .map_or(true, |i| i.intersecting)
        }
    }

    /// Checks arm `arm` at configuration `q`: its links, tool and the parts in `held` it carries
    /// against every obstacle whose label is not in `ignore`, against the other arms' links,
    /// tools and held parts at their configurations in `others` (indexed like `arms`; this arm's
    /// entry is ignored and may be absent if it is the last), and against its own links. The
    /// arm's base column and link 1 are not checked against an obstacle labelled "table": they
    /// stand on it. Held parts labelled in `ignore` are skipped too. Self-collision covers links
    /// at least two apart, except the base column and upper arm (they touch at the shoulder by
    /// construction) and the wrist group 4–6 among itself and against the tool; a held part is
    /// checked against links 0–3 only (not its own tool or wrist). A non-finite or
    /// out-of-limits configuration, a non-finite pose, an unknown arm (also in `held`) or a
    /// missing configuration is a [`Hit`].
    pub fn check(
        &self,
        arm: usize,
        q: &Joints,
        others: &[Joints],
        held: &[Held],
        ignore: &[&str],
    ) -> Result<(), Hit> {
        let Some(model) = self.arms.get(arm) else {
            return Err(Hit::new(format!("arm {arm} does not exist")));
        };
        let invalid = |name: &str| Hit::new(format!("{name}: invalid configuration or pose"));
        if let Some(h) = held.iter().find(|h| h.arm >= self.arms.len()) {
            let (label, k) = (&h.label, h.arm);
            return Err(Hit::new(format!("{label} is held by a missing arm {k}")));
        }
        let moving = self
            .bodies(arm, q, held, ignore)
            .ok_or_else(|| invalid(&model.name))?;

        // Self collision.
        for (i, a) in moving.iter().enumerate() {
            for b in &moving[i + 1..] {
                if self_pair(a.owner, b.owner) && self.close(a, b) {
                    return Err(self.hit(a.owner, b.owner, held));
                }
            }
        }

        // Obstacles.
        for (o, obstacle) in self.obstacles.iter().enumerate() {
            if ignore.contains(&obstacle.label.as_str()) {
                continue;
            }
            if !finite_pose(&obstacle.pose) {
                let label = &obstacle.label;
                return Err(Hit::new(format!("obstacle {label} has a non-finite pose")));
            }
            let body = Body::new(Owner::Obstacle(o), &obstacle.pose, obstacle.shape.clone());
            for a in &moving {
                let stands_on = obstacle.label == "table"
                    && matches!(a.owner, Owner::Link(_, 0) | Owner::Link(_, 1));
                if !stands_on && self.close(a, &body) {
                    return Err(self.hit(a.owner, body.owner, held));
                }
            }
        }

        // Other arms.
        for other in (0..self.arms.len()).filter(|&k| k != arm) {
            let name = &self.arms[other].name;
            let qo = others
                .get(other)
                .ok_or_else(|| Hit::new(format!("no configuration given for {name}")))?;
            let bodies = self
                .bodies(other, qo, held, ignore)
                .ok_or_else(|| invalid(name))?;
            for a in &moving {
                for b in &bodies {
                    if self.close(a, b) {
                        return Err(self.hit(a.owner, b.owner, held));
                    }
                }
            }
        }
        Ok(())
    }

    /// Checks arm `arm`'s hand alone (tool and pads) along a straight flange move from `from` to
    /// `to` (world poses, orientation interpolated), at poses no more than `step` metres apart
    /// (clamped to at least 0.1 mm; at most 10 000 poses), against every obstacle whose label is
    /// not in `ignore`. Neither end of an insertion shows a hand that passes through what the
    /// part goes into on the way (pads holding a flanged bearing by the faces across its axis
    /// cross the plate it goes into); the arm's links are the joint path's check.
    pub fn hand_sweep(
        &self,
        arm: usize,
        from: &Isometry3<f64>,
        to: &Isometry3<f64>,
        ignore: &[&str],
        step: f64,
    ) -> Result<(), Hit> {
        let Some(model) = self.arms.get(arm) else {
            return Err(Hit::new(format!("arm {arm} does not exist")));
        };
        let length = (to.translation.vector - from.translation.vector).norm();
        let n = (length / step.max(1e-4)).ceil();
        if !n.is_finite() || n > 10_000.0 || !finite_pose(from) || !finite_pose(to) {
            return Err(Hit::new(format!(
                "{}: a hand sweep that cannot be checked",
                model.name
            )));
        }
        let n = (n as usize).max(1);
        let hand: Vec<(usize, &(Isometry3<f64>, SharedShape))> = (model.tool.iter())
            .map(|t| (TOOL, t))
            .chain(model.pads.iter().map(|p| (PADS, p)))
            .collect();
        let obstacles: Vec<Body> = (self.obstacles.iter().enumerate())
            .filter(|(_, o)| !ignore.contains(&o.label.as_str()) && finite_pose(&o.pose))
            .map(|(i, o)| Body::new(Owner::Obstacle(i), &o.pose, o.shape.clone()))
            .collect();
        for i in 0..=n {
            let flange = from.lerp_slerp(to, i as f64 / n as f64);
            for (link, (pose, shape)) in &hand {
                let body = Body::new(Owner::Link(arm, *link), &(flange * pose), shape.clone());
                if let Some(o) = obstacles.iter().find(|o| self.close(&body, o)) {
                    return Err(self.hit(body.owner, o.owner, &[]));
                }
            }
        }
        Ok(())
    }

    /// Checks the straight joint-space segment from `a` to `b` at configurations no more than
    /// `step` radians apart on any joint (both ends first, then the interior in bisection
    /// order), with [`check`](Self::check)'s arguments. `step` is clamped to at least 1e-4 rad
    /// (NaN: 0.01), and at most 100 000 configurations are checked; a longer segment is a
    /// [`Hit`].
    #[allow(clippy::too_many_arguments)]
    pub fn segment(
        &self,
        arm: usize,
        a: &Joints,
        b: &Joints,
        others: &[Joints],
        held: &[Held],
        ignore: &[&str],
        step: f64,
    ) -> Result<(), Hit> {
        let step = if step.is_nan() { 0.01 } else { step.max(1e-4) };
        let span = (0..6).map(|i| (b[i] - a[i]).abs()).fold(0.0, f64::max);
        if !span.is_finite() || !a.iter().chain(b).all(|x| x.is_finite()) {
            return Err(Hit::new("segment end is not finite"));
        }
        let n = (span / step).ceil().max(1.0);
        if n > 100_000.0 {
            let what = format!("segment of {span} rad is too long to check at {step} rad");
            return Err(Hit::new(what));
        }
        let n = n as usize;
        // Ends first, then bisection order (midpoint, quarters, …): a blocked edge fails fast.
        self.check(arm, a, others, held, ignore)?;
        self.check(arm, b, others, held, ignore)?;
        let mut stride = n.next_power_of_two() / 2;
        while stride >= 1 {
            for k in (stride..n).step_by(2 * stride) {
                let f = k as f64 / n as f64;
                let q = std::array::from_fn(|i| a[i] + f * (b[i] - a[i]));
                self.check(arm, &q, others, held, ignore)?;
            }
            stride /= 2;
        }
        Ok(())
    }
}
