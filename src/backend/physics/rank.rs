//! Contact dominance: which of two touching bodies gives way.

use super::CellWorld;

/// Contact dominance (rapier's dominance groups: in a contact the body of the higher group acts
/// as if it had infinite mass). A part put on its parent ranks one below it, so a stack of free
/// parts rests as on fixed ground instead of sinking into itself under its soft contacts (the
/// outer clutch's 1 kg inner assembly sank 0.6 mm into its 80 g facing, the pressure ring on top
/// ended 1.04 mm low; ranked, 0.03 mm). Everything not in place — parts in their trays or held,
/// the arms and their pads — ranks lowest, [`LOOSE_DOMINANCE`]: a pad, a link or a held part that
/// meets a part in place is stopped by it instead of knocking it away, and a held part and the
/// pads squeezing it rank alike (a held part ranked above its pads tilted 5° in the hand).
pub(super) const PLACED_DOMINANCE: i8 = 100;
/// See [`PLACED_DOMINANCE`].
pub(super) const LOOSE_DOMINANCE: i8 = -127;

impl CellWorld {
    /// Ranks `child`, put on `parent`, one below it ([`PLACED_DOMINANCE`]; a fixed parent, the
    /// grounded part, ranks that); on a part not in place (held in the air), as loose as it.
    pub fn rest_on(&mut self, child: usize, parent: usize) {
        let under = self.dominance(parent).unwrap_or(LOOSE_DOMINANCE);
        self.set_dominance(child, under.saturating_sub(1).max(LOOSE_DOMINANCE));
    }

    /// Ranks `part`, taken in hand or off the assembly, as loose ([`LOOSE_DOMINANCE`]).
    pub fn loosen(&mut self, part: usize) {
        self.set_dominance(part, LOOSE_DOMINANCE);
    }

    /// The dominance group of `part`'s body; `None` without a body, the placed rank for a fixed
    /// one (fixed bodies dominate anyway).
    fn dominance(&self, part: usize) -> Option<i8> {
        let b = self
            .world
            .bodies
            .get(self.bodies.get(part).copied().flatten()?)?;
        Some(if b.is_fixed() {
            PLACED_DOMINANCE
        } else {
            b.dominance_group()
        })
    }

    fn set_dominance(&mut self, part: usize, rank: i8) {
        let body = self.bodies.get(part).copied().flatten();
        if let Some(b) = body.and_then(|h| self.world.bodies.get_mut(h)) {
            b.set_dominance_group(rank);
        }
    }
}
