//! The grounded part, chosen from geometry alone (Sec. 5.1.1.1).

use std::collections::BTreeSet;

use super::GROUND_BAND;
use crate::analyze::world_aabb;
use crate::model::Assembly;

/// The grounded part, by the thesis's two criteria (Sec. 5.1.1.1): "the lowest minimal Z" and
/// "most covered by adding all other components". Along a gravity direction (a world axis,
/// `up` if given, else each of the six in turn), the candidates are the lowest parts (bottoms
/// within [`GROUND_BAND`] of the lowest); each scores the number of other parts whose box
/// centre lies over its footprint, then its box volume ("largest"), then its contacts. With
/// no `up`, the direction whose best candidate covers most wins, −Z first on ties. Parts in
/// `skip` never ground.
pub fn choose_ground(
    asm: &Assembly,
    adj: &[BTreeSet<usize>],
    skip: &BTreeSet<usize>,
    up: Option<Up>,
) -> usize {
    let boxes: Vec<_> = (0..asm.parts.len())
        .map(|i| world_aabb(&asm.parts[i]).filter(|_| !skip.contains(&i)))
        .collect();
    let directions: Vec<Up> = match up {
        Some(u) => vec![u],
        None => Up::ALL.to_vec(),
    };
    let mut best: Option<((usize, f64, usize), usize)> = None;
    for Up(axis, sign) in directions {
        let bottom = |b: &crate::model::Aabb| {
            if sign > 0.0 {
                b.min[axis]
            } else {
                -b.max[axis]
            }
        };
        let lowest = boxes
            .iter()
            .flatten()
            .map(bottom)
            .fold(f64::INFINITY, f64::min);
        let mut here: Option<((usize, f64, usize), usize)> = None;
        for (g, gb) in boxes.iter().enumerate() {
            let Some(gb) = gb.filter(|b| bottom(b) <= lowest + GROUND_BAND) else {
                continue;
            };
            let covered = boxes
                .iter()
                .enumerate()
                .filter(|&(i, b)| {
                    i != g
                        && b.is_some_and(|b| {
                            let c = nalgebra::center(&b.min, &b.max);
                            (0..3)
                                .filter(|&k| k != axis)
                                .all(|k| gb.min[k] <= c[k] && c[k] <= gb.max[k])
                        })
                })
                .count();
            let key = (covered, (gb.max - gb.min).product(), adj[g].len());
            let better = here.is_none_or(|(k, _)| {
                key.0
                    .cmp(&k.0)
                    .then(key.1.total_cmp(&k.1))
                    .then(key.2.cmp(&k.2))
                    .is_gt()
            });
            if better {
                here = Some((key, g));
            }
        }
        if let Some((key, g)) = here {
            if best.is_none_or(|(k, _)| key.0 > k.0) {
                best = Some((key, g));
            }
        }
    }
    best.map_or(0, |(_, g)| g)
}

/// Which way is up: a world axis (0 = X, 1 = Y, 2 = Z) and a sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Up(pub usize, pub f64);

impl Up {
    /// The six world axis directions, +Z first.
    pub const ALL: [Up; 6] = [
        Up(2, 1.0),
        Up(2, -1.0),
        Up(0, 1.0),
        Up(0, -1.0),
        Up(1, 1.0),
        Up(1, -1.0),
    ];

    /// Parses `x`, `-y`, `+z`, ….
    pub fn parse(s: &str) -> Option<Up> {
        let (sign, axis) = match s.as_bytes() {
            [b'-', a] => (-1.0, *a),
            [b'+', a] | [a] => (1.0, *a),
            _ => return None,
        };
        let k = match axis.to_ascii_lowercase() {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
        Some(Up(k, sign))
    }
}
