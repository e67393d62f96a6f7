//! Closed-loop fine placement of a held part: the last millimetre is measured, as a
//! force/vision-guided insertion would, not trusted to the motors' stiffness.

use nalgebra::Isometry3;

use super::RapierBackend;
use crate::backend::Failure;
use crate::kinematics::pose_error;

/// A part this far (m, rad) from where it was brought is stuck, not to be corrected.
pub(super) const JAMMED: (f64, f64) = (5e-3, 5f64.to_radians());
/// A part touching nothing but the hand holding it is straightened by fine placement up to
/// this far (m, rad) off.
const IN_HAND: (f64, f64) = (5e-3, 15f64.to_radians());
/// Fine placement stops within this position (m) and angle (rad) error.
const FINE: (f64, f64) = (1.5e-4, 0.1f64.to_radians());

impl RapierBackend<'_> {
    /// Moves arm `arm`'s hand so that the part it holds, seen at `seen`, comes to `target`
    /// (as it sits in the hand now), and lets it settle.
    fn correct_in_hand(
        &mut self,
        arm: usize,
        seen: &Isometry3<f64>,
        target: &Isometry3<f64>,
    ) -> Result<(), Failure> {
        let measured = self.flange_measured(arm);
        let in_hand = measured.inverse() * seen;
        let needed = target * in_hand.inverse();
        let correction = needed * measured.inverse();
        let command = correction * self.flange_commanded(arm);
        self.move_straight(arm, &command, 0.2)?;
        self.settle(0.2)
    }

    /// Moves held `part` to `target` (world) within the fine tolerance by measuring and
    /// correcting, at most a few times; returns the remaining (position, angle) error.
    pub(super) fn place_precisely(
        &mut self,
        arm: usize,
        part: usize,
        target: &Isometry3<f64>,
    ) -> Result<(f64, f64), Failure> {
        // The best measured so far and the command it was measured at: a correction can
        // make it worse (a thin part turning against its parent in the hand), and the last
        // one is measured too.
        let mut best: Option<((f64, f64), Isometry3<f64>)> = None;
        let worse = |e: (f64, f64), b: (f64, f64)| {
            e.0 / FINE.0 + e.1 / FINE.1 > b.0 / FINE.0 + b.1 / FINE.1
        };
        for round in 0..=5 {
            let Some(seen) = self.world.as_ref().and_then(|w| w.pose(part)) else {
                break;
            };
            let error = pose_error(&seen, target);
            if super::tracing() {
                eprintln!(
                    "fine placement: {:.2} mm, {:.2}°",
                    error.0 * 1e3,
                    error.1.to_degrees()
                );
            }
            if best.is_none_or(|(b, _)| worse(b, error)) {
                best = Some((error, self.flange_commanded(arm)));
            }
            if round == 5 || (error.0 <= FINE.0 && error.1 <= FINE.1) {
                break;
            }
            let within = |e: (f64, f64)| e.0 <= JAMMED.0 && e.1 <= JAMMED.1;
            if round > 0 && !within(error) && best.is_some_and(|(b, _)| within(b)) {
                // A correction turned the part off (a thin pin pivoting between the pads): back
                // to the best pose measured, below.
                break;
            }
            if !within(error) {
                // Corrections that large would drive the hand into whatever holds the part;
                // where nothing does (the part touches only this hand, the hand nothing else),
                // it sits askew in the hand, and a correction up to IN_HAND straightens it.
                let name = &self.asm.parts[part].name;
                let (touching, hand) = self.world.as_ref().map_or_else(Default::default, |w| {
                    (w.touching(self.asm, part), w.hand_touching(self.asm, arm))
                });
                let askew = hand.is_empty()
                    && (self.world.as_ref()).is_some_and(|w| w.touches_only_hand(part, arm));
                if askew && error.0 <= IN_HAND.0 && error.1 <= IN_HAND.1 {
                    self.correct_in_hand(arm, &seen, target)?;
                    continue;
                }
                let what = match (touching.is_empty(), hand.is_empty()) {
                    (true, true) => "something is in the way".to_string(),
                    (false, true) => format!("it touches {}", touching.join(", ")),
                    (true, false) => format!("the hand touches {}", hand.join(", ")),
                    (false, false) => format!(
                        "it touches {}; the hand touches {}",
                        touching.join(", "),
                        hand.join(", ")
                    ),
                };
                return Err(Failure::Collision(format!(
                    "{name} is stuck {:.1} mm / {:.1}° from where it was to be: {what}",
                    error.0 * 1e3,
                    error.1.to_degrees()
                )));
            }
            self.correct_in_hand(arm, &seen, target)?;
        }
        let Some((error, at)) = best else {
            return Ok((f64::INFINITY, f64::INFINITY));
        };
        let now = self.world.as_ref().and_then(|w| w.pose(part));
        if now.is_some_and(|seen| worse(pose_error(&seen, target), error)) {
            self.move_straight(arm, &at, 0.2)?;
            self.settle(0.2)?;
        }
        Ok(error)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};

    use super::super::test_support::{build_cell, with_backend_mut};
    use super::*;

    /// The switch's cell built, with the left arm holding the baton where the grasp carried it.
    fn holding_the_baton(then: impl FnOnce(&mut RapierBackend<'_>, usize)) {
        with_backend_mut("fixtures/thesis/switch.json", |b, part| {
            build_cell(b);
            let baton = part("Baton:1");
            b.grasp(0, baton).unwrap();
            then(b, baton);
        });
    }

    #[test]
    fn a_held_part_is_brought_within_the_fine_tolerance_of_a_nearby_target() {
        holding_the_baton(|b, baton| {
            let seen = b.world.as_ref().unwrap().pose(baton).unwrap();
            // 3 mm aside and 2° about a tilted axis: the motors alone do not get it there.
            let turn = UnitQuaternion::from_axis_angle(
                &Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
                2f64.to_radians(),
            );
            let target = Translation3::new(0.002, -0.002, 0.001) * seen * turn;
            let (dp, da) = b.place_precisely(0, baton, &target).unwrap();
            assert!(dp <= FINE.0 && da <= FINE.1, "{dp} m, {da} rad");
            // What it returns is what the cell shows.
            let now = b.world.as_ref().unwrap().pose(baton).unwrap();
            let (np, na) = pose_error(&now, &target);
            assert!(np <= 2.0 * FINE.0 && na <= 2.0 * FINE.1, "{np} m, {na} rad");
        });
    }

    #[test]
    fn a_target_farther_than_a_correction_goes_is_refused_naming_the_distance() {
        holding_the_baton(|b, baton| {
            let seen = b.world.as_ref().unwrap().pose(baton).unwrap();
            let target = Translation3::new(0.0, 0.0, 0.02) * seen;
            match b.place_precisely(0, baton, &target) {
                Err(Failure::Collision(why)) => {
                    assert!(
                        why.starts_with("Baton:1 is stuck 20.0 mm / 0.0° from where it was to be"),
                        "{why}"
                    );
                }
                other => panic!("{other:?}"),
            }
            // Nothing was corrected: the baton is where it was.
            let now = b.world.as_ref().unwrap().pose(baton).unwrap();
            assert!(pose_error(&now, &seen).0 < 1e-3);
        });
    }
}
