//! RRT-Connect (Kuffner and LaValle, 2000) in joint space, and random shortcutting.
//!
//! The planner knows nothing about geometry: it asks two closures whether a configuration and a
//! straight joint-space edge are free, so the same code plans for one arm among obstacles, an
//! arm carrying a part, or a test's toy world. Randomness comes from a small built-in
//! generator (SplitMix64), so a seed gives the same path on every platform and every version of
//! the crate's dependencies.

use crate::kinematics::{JointLimits, Joints};

/// Settings of [`rrt_connect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtOptions {
    /// Seed of the random samples: the same seed gives the same path.
    pub seed: u64,
    /// Samples drawn before giving up.
    pub max_iterations: usize,
    /// Largest joint-space distance (Euclidean, rad) a tree grows by in one extension.
    pub step: f64,
    /// Sample only within ±`window` rad around the box spanned by start and goal (clipped to
    /// the joint limits), instead of the whole joint range: much faster for local detours,
    /// blind to detours that leave the box.
    pub sample_window: Option<f64>,
}

impl Default for RrtOptions {
    /// Seed 0, 5000 iterations, 0.2 rad steps, the whole joint range.
    fn default() -> Self {
        RrtOptions {
            seed: 0,
            max_iterations: 5000,
            step: 0.2,
            sample_window: None,
        }
    }
}

/// SplitMix64: tiny, fast and fully specified, so results never change with a dependency.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n (n > 0).
    fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

fn distance(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt()
}

fn lerp(a: &Joints, b: &Joints, f: f64) -> Joints {
    let mut q = [0.0; 6];
    for i in 0..6 {
        q[i] = a[i] + f * (b[i] - a[i]);
    }
    q
}

fn finite(q: &Joints) -> bool {
    q.iter().all(|x| x.is_finite())
}

/// One tree: configurations and their parents (the root has none).
struct Tree {
    nodes: Vec<(Joints, Option<usize>)>,
}

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

impl Tree {
    fn nearest(&self, q: &Joints) -> usize {
        let mut best = (0, f64::INFINITY);
        for (k, (p, _)) in self.nodes.iter().enumerate() {
            let d = distance(p, q);
            if d < best.1 {
                best = (k, d);
            }
        }
        best.0
    }

    /// Grows one step from the node nearest `target` towards it.
    fn extend(
        &mut self,
        target: &Joints,
        step: f64,
        free: &dyn Fn(&Joints) -> bool,
        edge_free: &dyn Fn(&Joints, &Joints) -> bool,
    ) -> Extend {
        let near = self.nearest(target);
        let from = self.nodes[near].0;
        let d = distance(&from, target);
        if d == 0.0 {
            return Extend::Reached(near);
        }
        let reached = d <= step;
        let new = if reached {
            *target
        } else {
            lerp(&from, target, step / d)
        };
        if !free(&new) || !edge_free(&from, &new) {
            return Extend::Trapped;
        }
        self.nodes.push((new, Some(near)));
        let k = self.nodes.len() - 1;
        if reached {
            Extend::Reached(k)
        } else {
            Extend::Advanced(k)
        }
    }

    /// The configurations from the root to node `k`.
    fn path_to(&self, mut k: usize) -> Vec<Joints> {
        let mut out = vec![self.nodes[k].0];
        while let Some(p) = self.nodes[k].1 {
            out.push(self.nodes[p].0);
            k = p;
        }
        out.reverse();
        out
    }
}

/// Plans a path from `start` to `goal` within `limits` with RRT-Connect: two trees, one from
/// each end, each extension of one followed by a greedy connection attempt of the other. `free`
/// says whether a configuration is collision-free, `edge_free` whether a straight joint-space
/// edge is (both ends already known free). Returns the path start first, goal last, every edge
/// accepted by `edge_free`; `None` if the ends are not finite, outside `limits` or not free,
/// the step is not a positive number, or no path was found within the iterations.
pub fn rrt_connect(
    start: &Joints,
    goal: &Joints,
    limits: &JointLimits,
    free: &dyn Fn(&Joints) -> bool,
    edge_free: &dyn Fn(&Joints, &Joints) -> bool,
    options: &RrtOptions,
) -> Option<Vec<Joints>> {
    let step = options.step;
    if !(step.is_finite() && step > 0.0 && finite(start) && finite(goal)) {
        return None;
    }
    if !limits.contains(start) || !limits.contains(goal) || !free(start) || !free(goal) {
        return None;
    }
    if edge_free(start, goal) {
        return Some(vec![*start, *goal]);
    }
    let (mut lo, mut hi) = (limits.lower, limits.upper);
    if let Some(w) = options.sample_window.filter(|w| w.is_finite() && *w >= 0.0) {
        for i in 0..6 {
            lo[i] = lo[i].max(start[i].min(goal[i]) - w);
            hi[i] = hi[i].min(start[i].max(goal[i]) + w);
        }
    }
    if !(0..6).all(|i| lo[i].is_finite() && hi[i].is_finite() && lo[i] <= hi[i]) {
        return None;
    }
    let mut rng = Rng(options.seed);
    let mut a = Tree {
        nodes: vec![(*start, None)],
    };
    let mut b = Tree {
        nodes: vec![(*goal, None)],
    };
    // Whether `a` is the tree rooted at the start.
    let mut a_is_start = true;
    for _ in 0..options.max_iterations {
        let mut sample = [0.0; 6];
        for i in 0..6 {
            sample[i] = lo[i] + rng.unit() * (hi[i] - lo[i]);
        }
        let new = match a.extend(&sample, step, free, edge_free) {
            Extend::Trapped => None,
            Extend::Advanced(k) | Extend::Reached(k) => Some(k),
        };
        if let Some(k) = new {
            let target = a.nodes[k].0;
            let joined = loop {
                match b.extend(&target, step, free, edge_free) {
                    Extend::Advanced(_) => continue,
                    Extend::Reached(j) => break Some(j),
                    Extend::Trapped => break None,
                }
            };
            if let Some(j) = joined {
                // Root of a … meeting point, then meeting point … root of b.
                let mut path = a.path_to(k);
                let mut rest = b.path_to(j);
                rest.reverse();
                let skip = usize::from(rest.first() == path.last());
                path.extend_from_slice(&rest[skip..]);
                if !a_is_start {
                    path.reverse();
                }
                return Some(path);
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    None
}

/// Shortens `path` by random shortcuts: `iterations` times, two random points on two different
/// edges are joined directly if `edge_free` accepts the edge between them, dropping the
/// configurations in between; then every waypoint whose neighbours `edge_free` can join directly
/// is dropped. The ends stay; the result is never longer than `path` and is the same for the
/// same seed. Paths with non-finite configurations are returned unchanged.
pub fn shortcut(
    path: &[Joints],
    edge_free: &dyn Fn(&Joints, &Joints) -> bool,
    seed: u64,
    iterations: usize,
) -> Vec<Joints> {
    let mut path = path.to_vec();
    if !path.iter().all(finite) {
        return path;
    }
    let mut rng = Rng(seed ^ 0x5EED_5EED_5EED_5EED);
    for _ in 0..iterations {
        let edges = path.len().saturating_sub(1);
        if edges < 2 {
            break;
        }
        let (mut i, mut j) = (rng.below(edges), rng.below(edges));
        if i == j {
            continue;
        }
        if i > j {
            std::mem::swap(&mut i, &mut j);
        }
        let (t1, t2) = (rng.unit(), rng.unit());
        let p1 = lerp(&path[i], &path[i + 1], t1);
        let p2 = lerp(&path[j], &path[j + 1], t2);
        // Only shorter: the detour p1 → path[i+1] … path[j] → p2 is replaced by one edge.
        let mut detour = distance(&p1, &path[i + 1]) + distance(&path[j], &p2);
        for k in i + 1..j {
            detour += distance(&path[k], &path[k + 1]);
        }
        if distance(&p1, &p2) >= detour - 1e-9 || !edge_free(&p1, &p2) {
            continue;
        }
        let mut next = path[..=i].to_vec();
        next.extend([p1, p2]);
        next.extend_from_slice(&path[j + 1..]);
        // Drop points equal to their predecessor (t = 0 or 1).
        next.dedup();
        path = next;
    }
    // Finally drop every waypoint its neighbours can do without (near-duplicates the random
    // points leave behind, corners the shortcuts made unnecessary).
    let mut k = 1;
    while k + 1 < path.len() {
        if edge_free(&path[k - 1], &path[k + 1]) {
            path.remove(k);
        } else {
            k += 1;
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_uniform_enough() {
        let mut r = Rng(7);
        let mean = (0..10_000).map(|_| r.unit()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
        assert!((0..1000).all(|_| r.below(3) < 3));
    }

    #[test]
    fn plans_around_a_wall_in_a_toy_world() {
        // Joints 1 and 2 only: a wall at q[0] ∈ [-0.2, 0.2] for q[1] < 1.
        let blocked = |q: &Joints| q[0].abs() < 0.2 && q[1] < 1.0;
        let free = |q: &Joints| !blocked(q);
        let edge = |a: &Joints, b: &Joints| (0..=50).all(|k| free(&lerp(a, b, k as f64 / 50.0)));
        let start = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let goal = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let limits = JointLimits {
            lower: [-2.0; 6],
            upper: [2.0; 6],
        };
        let options = RrtOptions::default();
        let path = rrt_connect(&start, &goal, &limits, &free, &edge, &options).unwrap();
        assert_eq!(path.first(), Some(&start));
        assert_eq!(path.last(), Some(&goal));
        assert!(path.windows(2).all(|w| edge(&w[0], &w[1])));
        let short = shortcut(&path, &edge, 1, 200);
        assert!(short.windows(2).all(|w| edge(&w[0], &w[1])));
        let len = |p: &[Joints]| p.windows(2).map(|w| distance(&w[0], &w[1])).sum::<f64>();
        assert!(len(&short) <= len(&path) + 1e-9);
        assert_eq!(short.first(), Some(&start));
        assert_eq!(short.last(), Some(&goal));
        // A window around start and goal (q[1] up to 1.5 > 1) still holds the detour; same seed,
        // same path.
        let local = RrtOptions {
            sample_window: Some(1.5),
            ..options
        };
        let windowed = rrt_connect(&start, &goal, &limits, &free, &edge, &local).unwrap();
        assert!(windowed.iter().all(|q| q[2].abs() <= 1.5 && q[1] <= 1.5));
        assert_eq!(
            rrt_connect(&start, &goal, &limits, &free, &edge, &local),
            Some(windowed)
        );
        // A window too small for the detour (q[1] ≤ 0.5 < 1) finds nothing.
        let tight = RrtOptions {
            sample_window: Some(0.5),
            max_iterations: 300,
            ..options
        };
        assert!(rrt_connect(&start, &goal, &limits, &free, &edge, &tight).is_none());
    }

    #[test]
    fn bad_input_gives_none() {
        let yes = |_: &Joints| true;
        let edge = |_: &Joints, _: &Joints| false;
        let l = JointLimits::UR5;
        let o = RrtOptions::default();
        assert!(rrt_connect(&[f64::NAN; 6], &[0.0; 6], &l, &yes, &edge, &o).is_none());
        let bad = RrtOptions { step: -1.0, ..o };
        assert!(rrt_connect(&[0.0; 6], &[1.0; 6], &l, &yes, &edge, &bad).is_none());
    }
}
