//! Which grasps a part has, judged by the part alone: the document's grasp poses, those
//! synthesised from its box or cylinder, and their symmetric images, kept where the pads get
//! enough of the part to hold and the stroke closes on it; and, for a part standing on the
//! table, those whose tips would end on the table raised off it. Whether an arm can use one,
//! where the part lies and at its final pose, is [`super::grasps`]'s question.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::grasps::{closed_width, straight_down, TIPS_OVER_TABLE};
use super::synth::{
    box_grasps, end_grasps, pads_hold, side_grasps, slender, stands_up, symmetries, BOX_EDGE,
    END_SHALLOW, MIN_HOLD, SHALLOW,
};
use super::RapierBackend;
use crate::backend::physics::GripperSpec;
use crate::kinematics::poses::{self, PartFrames};
use crate::model::Shape;

/// How far above the table a grasp whose tips would end below [`TIPS_OVER_TABLE`] is raised
/// to, metres ([`RapierBackend::tips_raised`]).
const TIPS_RAISED: f64 = 0.001;

impl RapierBackend<'_> {
    /// Every grasp of part `k` (relative to its centre of mass): the preferred one first, the
    /// alternatives, their symmetric images, each also turned half a turn about its approach;
    /// only those that give the pads [`MIN_HOLD`] of the part to hold ([`pads_hold`]) and, for a
    /// box or cylinder, that the gripper's stroke closes on ([`Self::wider_than_stroke`]).
    pub(super) fn grasp_candidates(&self, k: usize) -> Vec<Isometry3<f64>> {
        if self.tool_grasps_of(k) {
            return self.tool_candidates(k);
        }
        let p = &self.asm.parts[k];
        let g = &self.analysis.parts[k];
        let spec = &self.options.gripper;
        let com = Translation3::from(p.center_of_mass.coords);
        let mut given = self.given_grasps(k);
        let frames = PartFrames::new(p, g);
        let holds = |grasp: &Isometry3<f64>| {
            let e = poses::grasp_target(&Isometry3::identity(), &frames.with_grasp(*grasp));
            let flange = poses::flange_target(&e, spec.tcp);
            pads_hold(p.shape.as_ref(), &flange, spec).is_none_or(|h| h >= MIN_HOLD - 1e-9)
        };
        given.retain(|grasp| holds(grasp) && self.wider_than_stroke(k, grasp).is_none());
        let mut out = Vec::new();
        let flip = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI);
        let images: Vec<Isometry3<f64>> = std::iter::once(Isometry3::identity())
            .chain(symmetries(p.shape.as_ref()))
            .collect();
        for grasp in given {
            for s in &images {
                // The grasp in the part frame, mapped by the symmetry, back about the COM.
                let image = com.inverse() * s * com * grasp;
                out.push(image);
                out.push(image * flip);
            }
        }
        out
    }

    /// How wide part `k` is where grasp `g` (about its centre of mass) closes the pads, metres,
    /// where that is more than the gripper's stroke: the pads open around nothing they can close
    /// on. Only for a box or cylinder, whose envelope is the part (a mesh's width from its box
    /// would be too much: a grasp at its rim holds a wall).
    fn wider_than_stroke(&self, k: usize, g: &Isometry3<f64>) -> Option<f64> {
        let p = &self.asm.parts[k];
        if !matches!(p.shape, Some(Shape::Box { .. } | Shape::Cylinder { .. })) {
            return None;
        }
        let width = closed_width(&PartFrames::new(p, &self.analysis.parts[k]).with_grasp(*g));
        (width > self.options.gripper.stroke + 1e-9).then_some(width)
    }

    /// Why part `k` has no grasp candidate at all ([`Self::grasp_candidates`]).
    pub(super) fn no_grasp_why(&self, k: usize) -> String {
        let p = &self.asm.parts[k];
        let given = self.given_grasps(k);
        let widths: Option<Vec<f64>> = (given.iter())
            .map(|g| self.wider_than_stroke(k, g))
            .collect();
        match widths {
            Some(w) if !w.is_empty() => format!(
                "no grasp of {} closes on it: it is {:.0} mm across where the pads close, wider than the gripper's {:.0} mm stroke (its {} is a solid envelope, so a grasp at its rim finds no wall to hold: give the part a mesh)",
                p.name,
                w.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
                self.options.gripper.stroke * 1e3,
                if matches!(p.shape, Some(Shape::Box { .. })) { "box" } else { "cylinder" },
            ),
            _ => format!(
                "no grasp gives the pads {:.0} mm of {} to hold steadily (its shape is too thin where they close on it)",
                MIN_HOLD * 1e3,
                p.name
            ),
        }
    }

    /// The grasps of part `k` before any is judged (relative to its centre of mass): the
    /// document's, then those synthesised from its box or cylinder, or a mesh part's primitives.
    fn given_grasps(&self, k: usize) -> Vec<Isometry3<f64>> {
        let p = &self.asm.parts[k];
        let g = &self.analysis.parts[k];
        let com = Translation3::from(p.center_of_mass.coords);
        let mut given = vec![g.grasp_about_com];
        given.extend(g.alternative_grasps_about_com.iter().copied());
        // A box can be taken from any face: those grasps join the document's, after them. A
        // mesh part, from the boxes and cylinders approximating it.
        let primitives: Vec<&Shape> = match &p.shape {
            Some(s @ (Shape::Box { .. } | Shape::Cylinder { .. })) => vec![s],
            _ => p.primitives.iter().collect(),
        };
        for shape in primitives {
            let synthesised = synthesised(shape, &self.options.gripper);
            given.extend(synthesised.into_iter().map(|b| com.inverse() * b));
        }
        given
    }

    /// Grasp `g` of part `k` lying at `pose`, coming straight down with the pads' tips less
    /// than [`TIPS_OVER_TABLE`] above the table, moved back along its approach to end
    /// [`TIPS_RAISED`] above it, if the pads still hold enough of it ([`MIN_HOLD`]); `None`
    /// for any other grasp.
    pub(super) fn tips_raised(
        &self,
        k: usize,
        pose: &Isometry3<f64>,
        frames: &PartFrames,
        g: &Isometry3<f64>,
    ) -> Option<PartFrames> {
        let down = straight_down(&(pose.rotation * g.rotation * -Vector3::z()));
        let tips = poses::grasp_target(pose, &frames.with_grasp(*g))
            .translation
            .z;
        if !down || tips >= TIPS_OVER_TABLE {
            return None;
        }
        let raised = frames.with_grasp(g * Translation3::new(0.0, 0.0, TIPS_RAISED - tips));
        let spec = &self.options.gripper;
        let flange = poses::flange_target(
            &poses::grasp_target(&Isometry3::identity(), &raised),
            spec.tcp,
        );
        let shape = self.asm.parts[k].shape.as_ref();
        pads_hold(shape, &flange, spec)
            .is_none_or(|h| h >= MIN_HOLD - 1e-9)
            .then_some(raised)
    }
}

/// The grasps synthesised from a box or cylinder (part frame): a box from any face, also by
/// less of its end; a cylinder from its side and, a short one or a disc, along its axis.
fn synthesised(shape: &Shape, spec: &GripperSpec) -> Vec<Isometry3<f64>> {
    let depth = (spec.pad[2] / 2.0).min(0.015);
    let mut out = Vec::new();
    match shape {
        Shape::Box { size, pose } => {
            // Also held by less of its end: a part standing 15 mm out of its parent, or
            // only its last few millimetres (a bearing housing in its plate).
            for d in [depth, SHALLOW * depth, BOX_EDGE.min(depth)] {
                out.extend(box_grasps(pose, &(size / 2.0), spec.stroke, d));
            }
        }
        // A cylinder from its side too: held by its lower part, it leaves its top free.
        Shape::Cylinder {
            radius,
            height,
            pose,
        } if 2.0 * radius <= spec.stroke => {
            out.extend(side_grasps(
                pose,
                *radius,
                *height,
                spec.pad[1] / 2.0,
                depth,
            ));
            // A short one also along its axis (standing: in its tray, or stood up), a slender
            // one by its end ([`slender`]: only where nothing else fits), and a disc (it lies
            // flat): by its rim from the end face up, the pads also only over its
            // last millimetres (a pulley pushed onto a shaft that stands out of its back).
            let standing = stands_up(*radius, *height);
            let thin = slender(*radius, *height);
            if standing || thin || *height < 2.0 * radius {
                let clear = if standing { 0.0 } else { END_SHALLOW[0] };
                // A slender one's only at the quarter turns its symmetries give: a thin end
                // has no neighbours to turn the pads away from, and every grasp is judged for
                // both arms at set-up (with six, the switch's 2 mm pin took it from 3.4 to
                // 10.1 s).
                let rolls = if thin { 1 } else { 6 };
                out.extend(end_grasps(pose, *height, depth, clear, rolls));
            }
        }
        _ => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

    use super::super::test_support::with_backend;
    use super::TIPS_RAISED;
    use crate::kinematics::poses::{self, PartFrames};

    #[test]
    fn a_mesh_part_with_primitives_gets_their_grasps() {
        let sidecar = "fixtures/o2ac/wrs2020.yaml";
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data/o2ac/wrs_assembly_2020/frames_to_mate.csv");
        if std::env::var_os("FLEXASM_O2AC_DIR").is_none() && !data.is_file() {
            eprintln!("skipped: no o2ac data at {}", data.display());
            return;
        }
        with_backend(sidecar, |b, part| {
            let documented = |k: usize| 1 + b.analysis.parts[k].alternative_grasps_about_com.len();
            // The motor panel: a mesh whose metadata gives its plate and its foot as boxes.
            let k = part("panel_motor:1");
            assert_eq!(b.asm.parts[k].primitives.len(), 2);
            let given = b.given_grasps(k);
            assert!(given.len() > documented(k), "{}", given.len());
            // Among them, from the plate's face, across its 70 mm (part X) by its 5 mm ends.
            let com = Translation3::from(b.asm.parts[k].center_of_mass.coords);
            let across = given[documented(k)..].iter().any(|g| {
                let g = com * g;
                (g.rotation * Vector3::x()).x.abs() > 0.999
                    && (g.rotation * Vector3::z()).z.abs() > 0.999
            });
            assert!(across, "no grasp across the plate's 70 mm");
            // A mesh part without primitives keeps the document's grasps alone.
            let screw = part("m4_screw:1");
            assert!(b.asm.parts[screw].primitives.is_empty());
            assert_eq!(b.given_grasps(screw).len(), documented(screw));
        });
    }

    #[test]
    fn a_solid_envelope_wider_than_the_stroke_has_no_grasp_and_says_why() {
        with_backend("fixtures/thesis/clutch_outer.json", |b, part| {
            // The end piece, a 190 mm solid cylinder gripped at its rim in the document.
            let end = part("End Piece:1");
            assert!(b.grasp_candidates(end).is_empty());
            let why = b.no_grasp_why(end);
            assert!(
                why.contains("190 mm across") && why.contains("150 mm stroke"),
                "{why}"
            );
            // The hub beside it: across its 24 mm, and by its ends.
            assert!(!b.grasp_candidates(part("Splined Hub:1")).is_empty());
        });
    }

    /// A slender cylinder (the BDU's 35 mm shaft BGPSL6, r 3 mm) is also taken along its axis
    /// by its end, down to its last 2 mm; stood on that end it counts as standing tall (in its
    /// tray only where nothing else fits).
    #[test]
    fn a_slender_shaft_is_also_taken_by_its_end() {
        use super::super::synth::{slender, stands_slender};
        with_backend("fixtures/thesis/bdu.json", |b, part| {
            let k = part("BGPSL6-9-L30-F7:1");
            let p = &b.asm.parts[k];
            let Some(crate::model::Shape::Cylinder {
                radius,
                height,
                pose,
            }) = &p.shape
            else {
                panic!("a cylinder");
            };
            assert!(slender(*radius, *height));
            let com = Translation3::from(p.center_of_mass.coords);
            // In the part frame: along the cylinder's axis, the tips this far inside an end.
            let depths: Vec<f64> = (b.grasp_candidates(k).iter())
                .map(|g| pose.inverse() * com * g)
                .filter(|g| (g.rotation * Vector3::z()).z.abs() > 0.999)
                .map(|g| height / 2.0 - g.translation.vector.z.abs())
                .collect();
            for d in [0.002, 0.003] {
                assert!(
                    depths.iter().any(|x| (x - d).abs() < 1e-9),
                    "{d}: {depths:?}"
                );
            }
            // Stood on that end, it stands tall: only where nothing else fits.
            let up = pose.rotation.inverse();
            assert!(stands_slender(p.shape.as_ref(), &up));
            let lying = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI / 2.0) * up;
            assert!(!stands_slender(p.shape.as_ref(), &lying));
        });
    }

    /// A grasp from straight above with its tips at the face a part stands on is raised to end
    /// just above the table; one already clear of it, or from the side, is not; a washer too
    /// thin to hold once raised has none.
    #[test]
    fn a_grasp_with_its_tips_on_the_table_is_raised_off_it() {
        with_backend("fixtures/thesis/perfume.json", |b, part| {
            let k = part("Spring:1");
            let frames = PartFrames::new(&b.asm.parts[k], &b.analysis.parts[k]);
            // The 15 mm spring standing on the table, its frame at its centre.
            let pose = Isometry3::translation(0.3, 0.0, 0.0075);
            let at_bottom = Isometry3::translation(0.0, 0.0, -0.0075);
            let raised = b.tips_raised(k, &pose, &frames, &at_bottom).unwrap();
            let tips = poses::grasp_target(&pose, &raised).translation.z;
            assert!((tips - TIPS_RAISED).abs() < 1e-9, "tips at {tips} m");
            let clear = Isometry3::translation(0.0, 0.0, -0.005);
            assert!(b.tips_raised(k, &pose, &frames, &clear).is_none());
            let side = Isometry3::from_parts(
                Translation3::new(0.0, 0.0, -0.0075),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI / 2.0),
            );
            assert!(b.tips_raised(k, &pose, &frames, &side).is_none());
        });
        with_backend("fixtures/thesis/clutch_inner.json", |b, part| {
            let k = part("Plate Washer:1");
            let frames = PartFrames::new(&b.asm.parts[k], &b.analysis.parts[k]);
            // The 1 mm washer flat on the table, taken by its rim down to the table.
            let pose = Isometry3::translation(0.3, 0.0, 0.0005);
            let rim = Isometry3::translation(0.03, 0.0, -0.0005);
            assert!(b.tips_raised(k, &pose, &frames, &rim).is_none());
        });
    }
}
