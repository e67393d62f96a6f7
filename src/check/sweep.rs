//! One insertion sweep: move a set of parts along a direction from outside the parent's enlarged
//! box to their final poses, and find the first part they hit (parry3d shape casting).
//!
//! Moving parts are swept with their shapes shrunk by the clearance (meshes eroded along vertex
//! normals, primitives made smaller), obstacles with their exact shapes: surfaces that touch by
//! design (a peg in a hole of its size, a face on a face) do not count, interference deeper than
//! the clearance does. Triangle meshes, not convex decompositions, since those close holes.

use nalgebra::{Isometry3, Translation3, Unit, Vector3};
use parry3d::query::{cast_shapes, ShapeCastOptions};
use parry3d::shape::{Cuboid, Cylinder, Shape as ParryShape, TriMesh};

use crate::analyze::{collider, to_pose, to_vector, world_aabb, Collider, PARRY_SCALE};
use crate::model::{Aabb, Assembly, Shape};

/// Extra margin around the parent's box for the start pose, metres (Eq. 7.4–7.8's enlargement).
pub const START_MARGIN: f64 = 0.01;

/// A parry shape and its placement in the part frame.
type Placed = (Box<dyn ParryShape>, Isometry3<f64>);

/// Per-part shapes, built once per check.
pub struct Shapes<'a> {
    asm: &'a Assembly,
    exact: Vec<Option<Collider<'a>>>,
    shrunk: Vec<Option<Placed>>,
}

/// The first obstacle a sweep meets.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// The obstacle part.
    pub obstacle: usize,
    /// The moving part that touched it.
    pub mover: usize,
    /// Distance travelled from the start pose before the contact, metres.
    pub travelled: f64,
}

/// Where a sweep starts and whether it arrives.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Length of the path, metres.
    pub length: f64,
    /// The first hit before the final pose, if any.
    pub hit: Option<Hit>,
}

impl<'a> Shapes<'a> {
    /// Builds the exact and the shrunk shape of every part; `clearance` in metres.
    pub fn new(asm: &'a Assembly, clearance: f64) -> Self {
        let exact = asm.parts.iter().map(collider).collect();
        let shrunk = asm
            .parts
            .iter()
            .map(|p| shrunk_shape(p.shape.as_ref()?, clearance))
            .collect();
        Shapes { asm, exact, shrunk }
    }

    /// Whether the part takes part in sweeps: it has a mesh that parry accepted. Primitive
    /// shapes approximate a part from outside (the thesis fixtures' boxes have no holes), so a
    /// screw would always "hit" the plate it goes through; they are left out.
    pub fn has_shape(&self, part: usize) -> bool {
        matches!(self.asm.parts[part].shape, Some(Shape::Mesh { .. }))
            && self.exact[part].is_some()
            && self.shrunk[part].is_some()
    }

    /// Sweeps `moving` along `direction` (world frame, the way the parts travel) into their
    /// final poses, starting clear of `parent`'s box grown by [`START_MARGIN`], against
    /// `obstacles` at their final poses.
    pub fn sweep(
        &self,
        moving: &[usize],
        direction: &Unit<Vector3<f64>>,
        parent: usize,
        obstacles: &[usize],
    ) -> Sweep {
        let length = self.start_distance(moving, direction, parent, obstacles);
        let back = Translation3::from(-direction.into_inner() * length);
        // One metre per unit of time (in parry's millimetres): times of impact are metres.
        let vel = to_vector(direction);
        let mut first: Option<Hit> = None;
        for &m in moving {
            let Some((_, local)) = &self.shrunk[m] else {
                continue;
            };
            let start = to_pose(&(back * self.asm.parts[m].pose * local));
            let m_box = self.path_box(m, direction, length);
            for &o in obstacles {
                if !self.has_shape(o) {
                    continue;
                }
                if let Some(t) = self.cast(m, &start, vel, length, m_box, o) {
                    if t < length - 1e-6 && first.as_ref().is_none_or(|f| t < f.travelled) {
                        first = Some(Hit {
                            obstacle: o,
                            mover: m,
                            travelled: t,
                        });
                    }
                }
            }
        }
        Sweep { length, hit: first }
    }

    /// Moves part `m` (shrunk) from its final pose along `away` until its box clears the boxes
    /// of the parts `clear` (all `obstacles` if empty) by [`START_MARGIN`], and returns the first
    /// of `obstacles` it meets on the way.
    /// Unlike [`Shapes::sweep`], primitive shapes take part: free-direction tests for
    /// connection inference ([`crate::infer`]) run on the thesis's primitive fixtures too.
    pub fn escape(
        &self,
        m: usize,
        away: &Unit<Vector3<f64>>,
        obstacles: &[usize],
        clear: &[usize],
    ) -> Option<Hit> {
        let (_, local) = self.shrunk[m].as_ref()?;
        let mb = world_aabb(&self.asm.parts[m])?;
        let clear = if clear.is_empty() { obstacles } else { clear };
        let all = union_box(
            clear
                .iter()
                .chain(std::iter::once(&m))
                .filter_map(|&o| world_aabb(&self.asm.parts[o])),
        )?;
        let mut length = START_MARGIN;
        for k in 0..3 {
            let dk = away[k];
            if dk > 1e-9 {
                length = length.max((all.max[k] + START_MARGIN - mb.min[k]) / dk);
            } else if dk < -1e-9 {
                length = length.max((mb.max[k] - (all.min[k] - START_MARGIN)) / -dk);
            }
        }
        let start = to_pose(&(self.asm.parts[m].pose * local));
        let shift = away.into_inner() * length;
        let path = Aabb {
            min: mb.min.inf(&(mb.min + shift)),
            max: mb.max.sup(&(mb.max + shift)),
        };
        obstacles
            .iter()
            .filter_map(|&o| {
                let t = self.cast(m, &start, to_vector(away), length, Some(path), o)?;
                Some(Hit {
                    obstacle: o,
                    mover: m,
                    travelled: t,
                })
            })
            .min_by(|a, b| a.travelled.total_cmp(&b.travelled))
    }

    /// How far part `m` (shrunk) travels along `into` after first touching `o` on its way from
    /// outside into its final pose, metres (0 if it never touches `o`): the insertion depth.
    pub fn depth(&self, m: usize, into: &Unit<Vector3<f64>>, o: usize) -> f64 {
        let Some((_, local)) = &self.shrunk[m] else {
            return 0.0;
        };
        let length = self.start_distance(&[m], into, o, &[o]);
        let back = Translation3::from(-into.into_inner() * length);
        let start = to_pose(&(back * self.asm.parts[m].pose * local));
        let path = self.path_box(m, into, length);
        self.cast(m, &start, to_vector(into), length, path, o)
            .map_or(0.0, |t| (length - t).max(0.0))
    }

    /// Time of impact (metres travelled) of the shrunk part `m` starting at `start` with
    /// velocity `vel` against obstacle `o` at its final pose, within `length`.
    fn cast(
        &self,
        m: usize,
        start: &parry3d::math::Pose,
        vel: parry3d::math::Vector,
        length: f64,
        path: Option<Aabb>,
        o: usize,
    ) -> Option<f64> {
        let (shape, _) = self.shrunk[m].as_ref()?;
        let obstacle = self.exact[o].as_ref()?;
        if let (Some(a), Some(b)) = (path, world_aabb(&self.asm.parts[o])) {
            if !overlaps(&a, &b) {
                return None;
            }
        }
        let options = ShapeCastOptions {
            max_time_of_impact: length as f32,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        let pose_o = obstacle.world(&self.asm.parts[o].pose);
        let zero = parry3d::math::Vector::ZERO;
        let hit = cast_shapes(
            start,
            vel,
            shape.as_ref(),
            &pose_o,
            zero,
            obstacle.shape(),
            options,
        )
        .ok()??;
        Some(hit.time_of_impact as f64)
    }

    /// Whether moving part `m` (shrunk) overlaps obstacle `o` at their final poses.
    pub fn interferes(&self, m: usize, o: usize) -> bool {
        let (Some((shape, local)), Some(obstacle)) = (&self.shrunk[m], &self.exact[o]) else {
            return false;
        };
        let pm = to_pose(&(self.asm.parts[m].pose * local));
        let po = obstacle.world(&self.asm.parts[o].pose);
        parry3d::query::intersection_test(&pm, shape.as_ref(), &po, obstacle.shape())
            .map(|i| i.intersecting)
            .unwrap_or(false)
    }

    /// How far back along the direction the moving parts start: until their box clears the
    /// box of the parent and of every obstacle their final box reaches into, grown by the margin
    /// (at least the margin itself).
    fn start_distance(
        &self,
        moving: &[usize],
        d: &Unit<Vector3<f64>>,
        parent: usize,
        obstacles: &[usize],
    ) -> f64 {
        let Some(m) = union_box(
            moving
                .iter()
                .filter_map(|&i| world_aabb(&self.asm.parts[i])),
        ) else {
            return START_MARGIN;
        };
        let grown = Aabb {
            min: m.min - Vector3::repeat(START_MARGIN),
            max: m.max + Vector3::repeat(START_MARGIN),
        };
        let near = obstacles
            .iter()
            .filter_map(|&o| world_aabb(&self.asm.parts[o]))
            .filter(|b| overlaps(b, &grown));
        let Some(p) = union_box(world_aabb(&self.asm.parts[parent]).into_iter().chain(near)) else {
            return START_MARGIN;
        };
        let mut best = f64::INFINITY;
        for k in 0..3 {
            let dk = d[k];
            if dk > 1e-9 {
                best = best.min((m.max[k] - (p.min[k] - START_MARGIN)) / dk);
            } else if dk < -1e-9 {
                best = best.min(((p.max[k] + START_MARGIN) - m.min[k]) / -dk);
            }
        }
        best.max(START_MARGIN)
    }

    /// The box a moving part sweeps through, for a cheap prefilter.
    fn path_box(&self, part: usize, d: &Unit<Vector3<f64>>, length: f64) -> Option<Aabb> {
        let b = world_aabb(&self.asm.parts[part])?;
        let shift = -d.into_inner() * length;
        Some(Aabb {
            min: b.min.inf(&(b.min + shift)),
            max: b.max.sup(&(b.max + shift)),
        })
    }
}

fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|k| a.min[k] <= b.max[k] && b.min[k] <= a.max[k])
}

fn union_box(boxes: impl Iterator<Item = Aabb>) -> Option<Aabb> {
    boxes.reduce(|a, b| Aabb {
        min: a.min.inf(&b.min),
        max: a.max.sup(&b.max),
    })
}

/// The shape a moving part is swept with: `clearance` smaller all round.
fn shrunk_shape(shape: &Shape, clearance: f64) -> Option<Placed> {
    let shrink = |v: f64| (v - clearance).max(v * 0.5);
    match shape {
        Shape::Box { size, pose } => {
            let half = Vector3::new(
                shrink(size.x / 2.0),
                shrink(size.y / 2.0),
                shrink(size.z / 2.0),
            );
            Some((Box::new(Cuboid::new(to_vector(&half))), *pose))
        }
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            let c = Cylinder::new(
                (shrink(height / 2.0) * PARRY_SCALE) as f32,
                (shrink(*radius) * PARRY_SCALE) as f32,
            );
            let local = pose
                * nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                );
            Some((Box::new(c), local))
        }
        Shape::Mesh { mesh, .. } => {
            let eroded: TriMesh = mesh.eroded(clearance)?;
            Some((Box::new(eroded), Isometry3::identity()))
        }
    }
}
