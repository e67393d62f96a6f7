//! Grasps synthesised from a primitive's shape: a box from any face, a cylinder from its side
//! and, a small one, along its axis; and the turns that map a shape onto itself (each grasp's
//! symmetric equivalents). [`super::grasps`] judges them.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::backend::physics::GripperSpec;
use crate::model::Shape;
/// The shape's symmetries (part frame): turns about its centre that map it onto itself.
pub(super) fn symmetries(shape: Option<&Shape>) -> Vec<Isometry3<f64>> {
    let turns: Vec<UnitQuaternion<f64>> = match shape {
        Some(Shape::Box { .. }) => vec![
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
        ],
        Some(Shape::Cylinder { .. }) => vec![
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -FRAC_PI_2),
        ],
        _ => Vec::new(),
    };
    let centre = match shape {
        Some(Shape::Box { pose, .. }) | Some(Shape::Cylinder { pose, .. }) => *pose,
        _ => Isometry3::identity(),
    };
    turns
        .into_iter()
        .map(|t| centre * t * centre.inverse())
        .collect()
}

/// Grasp `g` (about the centre of mass at `com`, part frame) of a cylinder lying with its
/// part frame turned by `rotation` (world), turned about the cylinder's axis so that it
/// approaches straight down: a round part rolls where it lies (a 2 mm pin settled a few
/// degrees round in its tray, leaving its side grasps, 15° apart, tilted into the table).
/// The part ends where it should all the same: the hand holds it turned by as much. `None`
/// for other shapes, a cylinder standing up, or a grasp that approaches down already or is
/// more than [`ROLL_MOST`] round from it.
pub(super) fn rolled_down(
    shape: Option<&Shape>,
    rotation: &UnitQuaternion<f64>,
    com: &Translation3<f64>,
    g: &Isometry3<f64>,
) -> Option<Isometry3<f64>> {
    let Some(Shape::Cylinder { pose: c, .. }) = shape else {
        return None;
    };
    let axis = c.rotation * Vector3::z();
    let u = rotation * axis;
    let down = -Vector3::z();
    let a = rotation * g.rotation * -Vector3::z();
    let (a_flat, d_flat) = (a - u * a.dot(&u), down - u * down.dot(&u));
    if d_flat.norm() < 0.5 || a_flat.norm() < 1e-6 {
        return None; // standing, or approaching along the axis: no roll helps
    }
    let roll = u.dot(&a_flat.cross(&d_flat)).atan2(a_flat.dot(&d_flat));
    if roll.abs() < 1e-3 || roll.abs() > ROLL_MOST {
        return None;
    }
    let about = nalgebra::Unit::new_normalize(axis);
    let centre = Translation3::from(c.translation.vector);
    let turn = centre * UnitQuaternion::from_axis_angle(&about, roll) * centre.inverse();
    Some(com.inverse() * turn * com * g)
}

/// The largest roll about its axis [`rolled_down`] turns a grasp by (between two side grasps
/// and their images 15° apart, with room to spare).
const ROLL_MOST: f64 = 0.5;

/// How much of a shaft's end the pads hold when they reach past it, metres.
pub(super) const END_HOLD: f64 = 0.003;

/// Grasps synthesised from the side of a cylinder (axis along Z of `centre`, in the part
/// frame): approaching radially from six directions 15° apart, the pads closing across the
/// diameter, the tool centre point `depth` inside the surface (at the axis for a thin one), at
/// the middle and, where the pads (`half_width` either side) fit, near either end and over its
/// last [`END_HOLD`] only.
pub(super) fn side_grasps(
    centre: &Isometry3<f64>,
    radius: f64,
    height: f64,
    half_width: f64,
    depth: f64,
) -> Vec<Isometry3<f64>> {
    let along = height / 2.0 - half_width;
    // A shaft also by only its last few millimetres, the pads reaching past its end: what is
    // left free of a shaft held in the air while parts slide on from its other end.
    let past = height / 2.0 + half_width - END_HOLD;
    let heights: Vec<f64> = if along > 1e-3 {
        vec![0.0, along, -along, past, -past]
    } else {
        vec![0.0]
    };
    let mut out = Vec::new();
    // Every 15° of a quarter turn (the cylinder's symmetries add the other quarters): a part
    // rolled to any angle has one within 7.5° of straight down.
    for k in 0..6 {
        let a = k as f64 * PI / 12.0;
        // The gripper comes from +Z of the grasp frame: Z points out of the side.
        let z = Vector3::new(a.cos(), a.sin(), 0.0);
        let x = Vector3::z().cross(&z);
        let y = z.cross(&x);
        let rotation =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[
                x, y, z,
            ]));
        for &u in &heights {
            let at = z * (radius - depth).max(0.0) + Vector3::z() * u;
            out.push(centre * Isometry3::from_parts(Translation3::from(at), rotation));
        }
    }
    out
}

/// How deep the pads reach over the end of a cylinder when they cannot reach further: a
/// screw head standing 4 mm out of its plate is held by its last 3 mm, one standing 3 mm
/// out by its last 2 mm (the pads' tips 1 mm off the plate once it is tight).
pub(super) const END_SHALLOW: [f64; 2] = [0.003, 0.002];

/// Whether a cylinder stands steadily on an end face: no taller than two and a half diameters
/// (it tips over only past 22°) and more than a disc (a disc is taken across its diameter from
/// the side). Such a part can be taken along its axis standing; one that lies in its tray is
/// stood up on the table for that ([`super::regrasp`]).
pub(super) fn stands_up(radius: f64, height: f64) -> bool {
    radius < height && height <= 5.0 * radius
}

/// Whether a cylinder is a slender one: longer than [`stands_up`] allows (a pin, a shaft). It
/// has grasps along its axis too, by its end ([`end_grasps`]), for where it is held in the air
/// or put in place end first with its side covered (the BDU's shaft BGPSL6, its gear and
/// collar on it, goes through its plate held by its last millimetres only); to be taken so it
/// must stand on its end, which it does only set down gently: only where nothing else fits.
pub(super) fn slender(radius: f64, height: f64) -> bool {
    height > 5.0 * radius
}

/// Whether `turn` stands a slender cylinder ([`slender`]) on an end face.
pub(super) fn stands_slender(shape: Option<&Shape>, turn: &UnitQuaternion<f64>) -> bool {
    cylinder_turned(shape, turn)
        .is_some_and(|(radius, height, axis)| axis >= UPRIGHT.cos() && slender(radius, height))
}

/// Whether a cylinder is a small part that stands up ([`stands_up`]) and is no taller than
/// 30 mm (the outer clutch's 50 mm hub stood up in its tray was in the way of the arm's
/// shoulder): such a part (a screw, a bolt) can wait standing in its tray.
pub(super) fn stands_on_end(radius: f64, height: f64) -> bool {
    stands_up(radius, height) && height <= 0.03
}

/// Whether a part turned by `turn` can wait so in its tray: it rests steadily
/// ([`rests_steadily`]) and is not a tall cylinder standing on an end face (one that stands
/// up, [`stands_up`], but is no small part, [`stands_on_end`]); a disc lies flat.
pub(super) fn waits_in_tray(shape: Option<&Shape>, turn: &UnitQuaternion<f64>) -> bool {
    let tall_standing = cylinder_turned(shape, turn).is_some_and(|(radius, height, axis)| {
        axis >= UPRIGHT.cos() && stands_up(radius, height) && !stands_on_end(radius, height)
    });
    rests_steadily(shape, turn) && !tall_standing
}

/// Whether a part turned by `turn` (world from part frame, the frame's orientation only) rests
/// steadily on the table: a box on any face; a cylinder flat on an end face, or lying on its
/// side if it is no disc (at least a diameter long: a disc stood on its rim rolls away, as the
/// BDU's gear did off the table); a mesh if it only falls over tilted by more than
/// [`TIP_OVER`] ([`crate::analyze::steadiness`]: the WRS panels stood on their 5 mm edges do
/// not, and one tipped as the pads closed on it).
pub(super) fn rests_steadily(shape: Option<&Shape>, turn: &UnitQuaternion<f64>) -> bool {
    if let Some(Shape::Mesh { mesh, .. }) = shape {
        return crate::analyze::steadiness(mesh, turn).is_none_or(|s| s >= TIP_OVER.tan());
    }
    cylinder_turned(shape, turn).is_none_or(|(radius, height, axis)| {
        axis >= UPRIGHT.cos() || (axis <= UPRIGHT.sin() && height >= 2.0 * radius)
    })
}

/// The least tilt at which a mesh set down in a tray may fall over, radians: the WRS bearing
/// panel stood on its 5 mm end falls at 4.6° (and tipped 12° as the pads closed on it), on its
/// foot at 7.6°; the peg board's peg at 18°.
const TIP_OVER: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// How far from level or upright a cylinder may be and still count as lying or standing,
/// radians.
const UPRIGHT: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// A cylinder's radius, height and how upright it is turned by `turn` (the absolute vertical
/// component of its axis: 1 standing, 0 lying); `None` for any other shape.
fn cylinder_turned(shape: Option<&Shape>, turn: &UnitQuaternion<f64>) -> Option<(f64, f64, f64)> {
    match shape {
        Some(Shape::Cylinder {
            radius,
            height,
            pose,
        }) => Some((
            *radius,
            *height,
            (turn * pose.rotation * Vector3::z()).z.abs(),
        )),
        _ => None,
    }
}

/// The least the pads must hold of a part, across and along the approach, metres: a 1 mm
/// washer taken by its rim gives them 0.5 mm and tilts in the hand (the inner clutch's plate
/// washer came out 1.5° off, its place 1°).
pub const MIN_HOLD: f64 = 0.001;

/// How much of a part the pads hold with the flange at `flange` (in the part frame): the
/// smaller extent of the contact patch on the pads' faces (width `pad[1]` across the approach,
/// length `pad[2]` along it, tips at the tool centre point), metres. A cylinder held by its
/// side touches along a line (the patch's length across the approach counts); by its rim or its
/// end faces, a patch. `None` where the shape is not judged (a mesh, a part held askew).
pub(super) fn pads_hold(
    shape: Option<&Shape>,
    flange: &Isometry3<f64>,
    spec: &GripperSpec,
) -> Option<f64> {
    let (half_width, tcp, length) = (spec.pad[1] / 2.0, spec.tcp, spec.pad[2]);
    // The overlap of [c - h, c + h] with the pads across (y) and along (z) the approach.
    let across = |c: f64, h: f64| (c + h).min(half_width) - (c - h).max(-half_width);
    let along = |c: f64, h: f64| (c + h).min(tcp) - (c - h).max(tcp - length);
    let aligned = |v: &Vector3<f64>| v.abs().max() >= 10f64.to_radians().cos();
    match shape? {
        Shape::Cylinder {
            radius,
            height,
            pose,
        } => {
            let local = flange.inverse() * pose;
            let (c, u) = (local.translation.vector, local.rotation * Vector3::z());
            if !aligned(&u) {
                return None;
            }
            let (r, h) = (*radius, height / 2.0);
            Some(if u.z.abs() > 0.5 {
                along(c.z, h) // by the rim: a line along the approach
            } else if u.y.abs() > 0.5 {
                // By the side, the axis across the pads: a line there, if the pads reach it.
                let reached = c.z <= tcp + 1e-6 && c.z >= tcp - length;
                if reached {
                    across(c.y, h)
                } else {
                    0.0
                }
            } else {
                along(c.z, r).min(across(c.y, r)) // by the end faces
            })
        }
        Shape::Box { size, pose } => {
            let local = flange.inverse() * pose;
            let m = local.rotation.to_rotation_matrix();
            let c = local.translation.vector;
            let half = size / 2.0;
            // Each box axis must lie along a flange axis; its half extent along flange y and z.
            let mut extent = Vector3::zeros();
            for i in 0..3 {
                let axis = m.matrix().column(i).into_owned();
                if !aligned(&axis) {
                    return None;
                }
                extent += axis.abs() * half[i];
            }
            Some(across(c.y, extent.y).min(along(c.z, extent.z)))
        }
        _ => None,
    }
}

/// Grasps synthesised along the axis of a cylinder (axis along Z of `centre`, in the part
/// frame): the gripper coming at either end face, the pads closing across the diameter (in
/// `rolls` directions 15° apart), the tool centre point `depth` below the face (the far end's
/// 3 mm left clear: the pads must not reach the table under a standing part) and also only
/// [`END_SHALLOW`] below it (what a screw going into a plate leaves out to hold), deepest
/// first; none deeper than `height` less
/// `clear` (a disc lying flat keeps its lower 3 mm clear of the pads too: they would reach
/// through a washer into the table).
pub(super) fn end_grasps(
    centre: &Isometry3<f64>,
    height: f64,
    depth: f64,
    clear: f64,
    rolls: usize,
) -> Vec<Isometry3<f64>> {
    let deep = depth.min(height - END_SHALLOW[0]);
    let mut depths = END_SHALLOW.to_vec();
    if deep > END_SHALLOW[0] + 1e-4 {
        depths.insert(0, deep);
    }
    depths.retain(|&d| d <= height - clear + 1e-9);
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        // The gripper comes from +Z of the grasp frame: out of the end face; the pads close
        // along X, across the diameter.
        let rotation = if sign > 0.0 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
        };
        for &d in &depths {
            let at = Vector3::z() * sign * (height / 2.0 - d);
            // Turned about the axis in `rolls` steps of 15° (the cylinder's symmetries add the
            // quarter turns): pads clear of neighbours 15 mm off the axis (a motor's shaft and
            // screw heads around it).
            for k in 0..rolls {
                let about =
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * PI / 12.0);
                out.push(centre * Isometry3::from_parts(Translation3::from(at), rotation * about));
            }
        }
    }
    out
}

/// The depth of the shallower box grasps, as a fraction of the usual one.
pub(super) const SHALLOW: f64 = 0.6;

/// The depth of the shallowest box grasps, metres: a flanged bearing housing that goes
/// through its plate leaves only its 5 mm flange out to hold, the pads' tips 1 mm off the plate.
pub(super) const BOX_EDGE: f64 = 0.004;

/// Grasps synthesised for a box (half extents `h`, centred at `centre` in the part frame): from
/// each of its six faces, the pads on either pair of side faces that fits the stroke, the tool
/// centre point `depth` below the face (or at the centre for a thin box).
pub(super) fn box_grasps(
    centre: &Isometry3<f64>,
    h: &Vector3<f64>,
    stroke: f64,
    depth: f64,
) -> Vec<Isometry3<f64>> {
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let mut out = Vec::new();
    for a in 0..3 {
        for sign in [1.0, -1.0] {
            // The gripper comes from +Z of the grasp frame: Z points out of the face.
            let z = axes[a] * sign;
            for f in (0..3).filter(|&f| f != a) {
                if 2.0 * h[f] > stroke {
                    continue;
                }
                let x = axes[f];
                let y = z.cross(&x);
                let rotation = UnitQuaternion::from_rotation_matrix(
                    &nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]),
                );
                let at = z * (h[a] - depth).max(0.0);
                out.push(centre * Isometry3::from_parts(Translation3::from(at), rotation));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pads_hold_a_rim_by_its_height_and_a_side_by_its_length() {
        let spec = GripperSpec::default();
        let disc = |height: f64| Shape::Cylinder {
            radius: 0.03,
            height,
            pose: Isometry3::identity(),
        };
        // From above (flange Z down the cylinder's axis), the tool centre point at its middle:
        // the pads' tips reach half its height down the rim.
        // A flange turned by `r` whose tool centre point is at the part frame's origin.
        let flange = |r: UnitQuaternion<f64>| {
            Isometry3::from_parts(Translation3::identity(), r)
                * Translation3::new(0.0, 0.0, -spec.tcp)
        };
        let above = flange(UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI));
        let held = |h: f64| pads_hold(Some(&disc(h)), &above, &spec).unwrap();
        assert!((held(0.001) - 0.0005).abs() < 1e-9, "a 1 mm washer: 0.5 mm");
        assert!(
            (held(0.003) - 0.0015).abs() < 1e-9,
            "a 3 mm ring plate: 1.5 mm"
        );
        assert!(held(0.001) < MIN_HOLD && held(0.003) >= MIN_HOLD);
        // From the side, the axis across the pads (flange Y): held along the part's length,
        // at most the pads' 20 mm width.
        let side = flange(UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            FRAC_PI_2,
        ));
        let pin = Shape::Cylinder {
            radius: 0.001,
            height: 0.02,
            pose: Isometry3::identity(),
        };
        let along = pads_hold(Some(&pin), &side, &spec).unwrap();
        assert!((along - 0.02).abs() < 1e-9, "{along}");
        // A 4 mm plate standing on edge, taken from above by its 50 mm faces' ends: the patch
        // is 4 mm across the approach (its thickness) and 30 mm along it (the pads' length).
        let plate = Shape::Box {
            size: Vector3::new(0.05, 0.004, 0.1),
            pose: Isometry3::identity(),
        };
        let h = pads_hold(Some(&plate), &above, &spec).unwrap();
        assert!((h - 0.004).abs() < 1e-9, "{h}");
    }

    #[test]
    fn a_disc_is_not_stood_on_its_rim_but_a_pin_may_lie() {
        let cylinder = |radius: f64, height: f64| Shape::Cylinder {
            radius,
            height,
            pose: Isometry3::identity(),
        };
        let flat = UnitQuaternion::identity();
        let lying = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        let tilted = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5);
        let gear = cylinder(0.015, 0.007);
        assert!(rests_steadily(Some(&gear), &flat));
        assert!(!rests_steadily(Some(&gear), &lying));
        assert!(!rests_steadily(Some(&gear), &tilted));
        assert!(rests_steadily(Some(&cylinder(0.001, 0.02)), &lying));
        let block = Shape::Box {
            size: Vector3::new(0.02, 0.02, 0.04),
            pose: Isometry3::identity(),
        };
        assert!(
            rests_steadily(Some(&block), &tilted),
            "boxes are not judged"
        );
    }

    #[test]
    fn a_hub_stands_up_on_the_table_but_waits_lying_in_its_tray() {
        // The outer clutch's splined hub: radius 12 mm, 50 mm long.
        let hub = Shape::Cylinder {
            radius: 0.012,
            height: 0.05,
            pose: Isometry3::identity(),
        };
        assert!(stands_up(0.012, 0.05), "steady on an end face");
        assert!(!stands_on_end(0.012, 0.05), "a hub is no screw");
        let standing = UnitQuaternion::identity();
        let lying = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        assert!(rests_steadily(Some(&hub), &standing));
        assert!(
            !waits_in_tray(Some(&hub), &standing),
            "too tall to wait standing"
        );
        assert!(waits_in_tray(Some(&hub), &lying));
        let screw = Shape::Cylinder {
            radius: 0.0035,
            height: 0.014,
            pose: Isometry3::identity(),
        };
        assert!(waits_in_tray(Some(&screw), &standing));
        let gear = Shape::Cylinder {
            radius: 0.015,
            height: 0.007,
            pose: Isometry3::identity(),
        };
        assert!(waits_in_tray(Some(&gear), &standing), "a disc lies flat");
        assert!(!stands_up(0.0015, 0.08), "a straw falls over");
        assert!(!stands_up(0.03, 0.001), "a disc lies");
    }

    #[test]
    fn side_grasps_come_radially_and_close_across_the_diameter() {
        // A cylinder of radius 5 mm and length 60 mm along Z, its centre 10 mm up.
        let centre = Isometry3::translation(0.0, 0.0, 0.01);
        let grasps = side_grasps(&centre, 0.005, 0.06, 0.01, 0.015);
        // Six directions × (middle, both ends, and both ends' last 3 mm).
        assert_eq!(grasps.len(), 30);
        for g in &grasps {
            let (x, z) = (g.rotation * Vector3::x(), g.rotation * Vector3::z());
            // The gripper comes from +Z of the grasp frame: radially, never along the axis.
            assert!(z.z.abs() < 1e-12, "{z}");
            // The pads close across the diameter: X is normal to both the axis and the approach.
            assert!(x.z.abs() < 1e-12 && x.dot(&z).abs() < 1e-12, "{x}");
            // The tool centre point is on the axis (the radius is thinner than the depth), at the
            // middle, 20 mm from it (the pads' 10 mm half width inside either end) or 37 mm
            // (the pads over the last 3 mm and past the end).
            let p = g.translation.vector;
            assert!(p.x.abs() < 1e-12 && p.y.abs() < 1e-12, "{p}");
            let u = p.z - 0.01;
            assert!(
                [0.0, 0.02, -0.02, 0.037, -0.037]
                    .iter()
                    .any(|v| (u - v).abs() < 1e-12),
                "{u}"
            );
        }
        // A cylinder shorter than the pads' width is taken at its middle only.
        assert_eq!(side_grasps(&centre, 0.005, 0.015, 0.01, 0.015).len(), 6);
    }

    #[test]
    fn end_grasps_come_along_the_axis_and_leave_the_far_end_clear() {
        // A screw 14 mm long, radius 3.5 mm, its axis along Z through the origin.
        let centre = Isometry3::identity();
        assert!(stands_on_end(0.0035, 0.014));
        assert!(stands_on_end(0.00275, 0.013), "an M3 × 10 screw stands");
        assert!(!stands_on_end(0.03, 0.001), "a disc is not stood on end");
        assert!(!stands_on_end(0.0015, 0.08), "a straw falls over");
        assert!(!stands_on_end(0.012, 0.05), "a hub is no screw");
        let grasps = end_grasps(&centre, 0.014, 0.015, 0.0, 6);
        // Both ends × (deep: 11 mm, the far end's 3 mm left clear; shallow: 3 and 2 mm) × six
        // closing directions.
        assert_eq!(grasps.len(), 36);
        for g in &grasps {
            let z = g.rotation * Vector3::z();
            assert!((z.z.abs() - 1.0).abs() < 1e-12, "along the axis: {z}");
            // The tool centre point on the axis, `d` below the end face it comes at.
            let p = g.translation.vector;
            assert!(p.x.abs() < 1e-12 && p.y.abs() < 1e-12, "{p}");
            let d = 0.007 - p.z * z.z;
            let depths = [0.011, 0.003, 0.002];
            assert!(depths.iter().any(|x| (d - x).abs() < 1e-12), "{d}");
        }
    }

    #[test]
    fn a_grasp_of_a_rolled_cylinder_is_turned_to_approach_straight_down() {
        // A pin lying along X (its cylinder's axis, Z of its centre frame, turned onto X), the
        // part rolled 10° about X where it lies; a grasp from the part's +Z side.
        let shape = Shape::Cylinder {
            radius: 0.001,
            height: 0.02,
            pose: Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
            ),
        };
        let lying = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 10f64.to_radians());
        let com = Translation3::new(0.0, 0.0, 0.0);
        let g = Isometry3::translation(0.0, 0.0, 0.001);
        let down = |g: &Isometry3<f64>| (lying * g.rotation * -Vector3::z()).dot(&-Vector3::z());
        assert!(down(&g) < 0.99);
        let r = rolled_down(Some(&shape), &lying, &com, &g).expect("rolled");
        assert!((down(&r) - 1.0).abs() < 1e-9, "{}", down(&r));
        // Turned about the axis: the grasp point keeps its distance from it and its place along it.
        let p = r.translation.vector;
        assert!(p.x.abs() < 1e-12 && ((p.y * p.y + p.z * p.z).sqrt() - 0.001).abs() < 1e-12);
        // Standing on end, or already straight down: nothing to turn.
        let standing = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
        assert!(rolled_down(Some(&shape), &standing, &com, &g).is_none());
        assert!(rolled_down(Some(&shape), &UnitQuaternion::identity(), &com, &g).is_none());
        // A box does not roll.
        let block = Shape::Box {
            size: Vector3::new(0.01, 0.01, 0.01),
            pose: Isometry3::identity(),
        };
        assert!(rolled_down(Some(&block), &lying, &com, &g).is_none());
    }
}
