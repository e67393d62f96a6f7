//! Time parameterisation of a piecewise-linear joint path.
//!
//! A planner returns corners in joint space; a controller needs positions over time that every
//! joint can follow. Every maximal straight stretch of the path (consecutive segments with
//! the same direction) is traversed with one trapezoidal velocity profile along its arc length
//! (triangular if the stretch is too short to reach cruise speed), starting and ending at rest.
//! The arm stops at every corner: a piecewise-linear path changes the joint velocity direction
//! there, which no finite acceleration can do at non-zero speed, so stopping is what keeps
//! every joint within its acceleration limit (a blended path would be faster, and is not built).

use crate::kinematics::Joints;

/// Velocity and acceleration bounds of every joint: what the time parameterisation respects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest joint speed, rad/s.
    pub velocity: Joints,
    /// Largest joint acceleration, rad/s².
    pub acceleration: Joints,
}

impl Limits {
    /// The UR5 (CB3) data sheet's 180°/s on every joint, with 3 rad/s² acceleration. The data
    /// sheet gives no acceleration limit; 3 rad/s² is a conservative choice, well below what the
    /// controller allows, so that a loaded arm follows the profile.
    pub const UR5: Limits = Limits {
        velocity: [std::f64::consts::PI; 6],
        acceleration: [3.0; 6],
    };
}

/// Smallest limit used in place of a limit that is not a positive finite number.
const FLOOR: f64 = 1e-3;

/// Directions closer than this (1 − cos) count as one straight stretch.
const STRAIGHT: f64 = 1e-12;

/// One straight stretch, traversed from rest to rest.
#[derive(Debug, Clone, PartialEq)]
struct Stretch {
    /// When the stretch starts, s.
    t0: f64,
    /// Acceleration (and deceleration) time, s.
    t_acc: f64,
    /// Cruise time, s.
    t_cruise: f64,
    /// Path acceleration, rad/s².
    accel: f64,
    /// Peak path speed, rad/s.
    peak: f64,
    /// Index of the first waypoint (into `Trajectory::points`).
    first: usize,
    /// Index of the last waypoint.
    last: usize,
}

impl Stretch {
    fn duration(&self) -> f64 {
        2.0 * self.t_acc + self.t_cruise
    }

    /// Arc length travelled `t` seconds after the start of the stretch.
    fn arc(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.duration());
        let ramp = 0.5 * self.accel * self.t_acc * self.t_acc;
        if t <= self.t_acc {
            0.5 * self.accel * t * t
        } else if t <= self.t_acc + self.t_cruise {
            ramp + self.peak * (t - self.t_acc)
        } else {
            let r = self.duration() - t;
            2.0 * ramp + self.peak * self.t_cruise - 0.5 * self.accel * r * r
        }
    }
}

/// A joint path with a timing that keeps every joint within its velocity and acceleration
/// limit: what a backend streams to an arm (see the module documentation for the profile).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The waypoints as given (up to the first non-finite one).
    points: Vec<Joints>,
    /// Arc length from the first waypoint to each waypoint, rad.
    arc: Vec<f64>,
    /// Time at which each waypoint is reached, s.
    times: Vec<f64>,
    /// The straight stretches in order.
    stretches: Vec<Stretch>,
}

fn distance(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt()
}

fn unit(a: &Joints, b: &Joints) -> Option<Joints> {
    let d = distance(a, b);
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    let mut u = [0.0; 6];
    for i in 0..6 {
        u[i] = (b[i] - a[i]) / d;
    }
    Some(u)
}

fn positive(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 {
        x
    } else {
        FLOOR
    }
}

impl Trajectory {
    /// Times `path` at full speed. A single waypoint gives a trajectory of duration 0; an empty
    /// path an empty one. The path ends at its first non-finite waypoint; a limit that is not a
    /// positive finite number is replaced by 0.001 (slow, never faster than asked).
    pub fn new(path: &[Joints], limits: &Limits) -> Trajectory {
        Trajectory::with_scale(path, limits, 1.0)
    }

    /// Times `path` with every velocity limit scaled by `scale` and every acceleration limit by
    /// `scale²` (the full-speed motion slowed down in time by `1 / scale`): for slow approach
    /// and insertion moves. `scale` is clamped to [0.001, 1]; NaN counts as 0.001.
    pub fn with_scale(path: &[Joints], limits: &Limits, scale: f64) -> Trajectory {
        Trajectory::build(path, limits, scale, STRAIGHT)
    }

    /// [`Trajectory::with_scale`] for a dense path sampled from a smooth curve (a straight
    /// Cartesian move turned into joint space): where consecutive segments turn by less than
    /// `bend` radians the arm does not stop; the stretch takes the slowest speed bound of its
    /// segments, and the velocity direction jumps by at most `bend` at those corners, a small
    /// error the joint motors' damping absorbs. Stopping at each of a hundred IK samples would
    /// make a 5 cm approach take seconds.
    pub fn through(path: &[Joints], limits: &Limits, scale: f64, bend: f64) -> Trajectory {
        let bend = if bend.is_finite() {
            bend.clamp(0.0, 0.5)
        } else {
            0.0
        };
        Trajectory::build(path, limits, scale, (1.0 - bend.cos()).max(STRAIGHT))
    }

    fn build(path: &[Joints], limits: &Limits, scale: f64, straight: f64) -> Trajectory {
        let scale = if scale.is_nan() {
            FLOOR
        } else {
            scale.clamp(FLOOR, 1.0)
        };
        let points: Vec<Joints> = path
            .iter()
            .take_while(|q| q.iter().all(|x| x.is_finite()))
            .copied()
            .collect();
        let mut arc = vec![0.0; points.len()];
        for k in 1..points.len() {
            arc[k] = arc[k - 1] + distance(&points[k - 1], &points[k]);
        }
        let mut times = vec![0.0; points.len()];
        let mut stretches = Vec::new();
        let mut k = 0;
        let mut t = 0.0;
        while k + 1 < points.len() {
            // Skip repeated waypoints: reached at the same time as the previous one.
            let Some(dir) = unit(&points[k], &points[k + 1]) else {
                times[k + 1] = t;
                k += 1;
                continue;
            };
            // Extend the stretch over following segments in (nearly) the same direction.
            let mut last = k + 1;
            let mut dirs = vec![dir];
            while last + 1 < points.len() {
                let previous = *dirs.last().expect("starts with one");
                match unit(&points[last], &points[last + 1]) {
                    Some(next) if 1.0 - dot(&previous, &next) < straight => {
                        dirs.push(next);
                        last += 1;
                    }
                    _ => break,
                }
            }
            let (mut speed, mut accel) = (f64::INFINITY, f64::INFINITY);
            for d in &dirs {
                for (i, u) in d.iter().map(|u| u.abs()).enumerate() {
                    if u > 0.0 {
                        speed = speed.min(positive(limits.velocity[i]) * scale / u);
                        accel = accel.min(positive(limits.acceleration[i]) * scale * scale / u);
                    }
                }
            }
            let length = arc[last] - arc[k];
            let (t_acc, t_cruise, peak) = if length >= speed * speed / accel {
                (
                    speed / accel,
                    (length - speed * speed / accel) / speed,
                    speed,
                )
            } else {
                let peak = (length * accel).sqrt();
                (peak / accel, 0.0, peak)
            };
            let stretch = Stretch {
                t0: t,
                t_acc,
                t_cruise,
                accel,
                peak,
                first: k,
                last,
            };
            for j in k + 1..=last {
                times[j] = t + stretch.time_at(arc[j] - arc[k]);
            }
            t += stretch.duration();
            times[last] = t;
            stretches.push(stretch);
            k = last;
        }
        Trajectory {
            points,
            arc,
            times,
            stretches,
        }
    }

    /// Total time from the first waypoint to the last, s.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The configuration at time `t`, clamped to [0, duration] (NaN counts as 0). An empty
    /// trajectory has no configuration and returns NaN for every joint, which
    /// [`CollisionWorld::check`](super::CollisionWorld::check) rejects.
    pub fn sample(&self, t: f64) -> Joints {
        let Some(first) = self.points.first() else {
            return [f64::NAN; 6];
        };
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        // The last stretch that starts at or before t.
        let n = self.stretches.partition_point(|s| s.t0 <= t);
        let Some(stretch) = n.checked_sub(1).map(|i| &self.stretches[i]) else {
            return *first;
        };
        let s = self.arc[stretch.first] + stretch.arc(t - stretch.t0);
        // The segment of the stretch that contains arc length s.
        let seg = &self.arc[stretch.first..=stretch.last];
        let j = (seg.partition_point(|&a| a <= s).max(1) - 1).min(seg.len() - 2);
        let (a, b) = (stretch.first + j, stretch.first + j + 1);
        let len = self.arc[b] - self.arc[a];
        let f = if len > 0.0 {
            ((s - self.arc[a]) / len).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (pa, pb) = (&self.points[a], &self.points[b]);
        std::array::from_fn(|i| pa[i] + f * (pb[i] - pa[i]))
    }

    /// The waypoints the trajectory passes through, in order (the path as given, up to its first
    /// non-finite waypoint).
    pub fn waypoints(&self) -> &[Joints] {
        &self.points
    }

    /// When each waypoint is reached, s: for a backend that reports progress per waypoint.
    pub fn waypoint_times(&self) -> &[f64] {
        &self.times
    }
}

impl Stretch {
    /// Time after the start of the stretch at which arc length `s` is reached.
    fn time_at(&self, s: f64) -> f64 {
        let ramp = 0.5 * self.accel * self.t_acc * self.t_acc;
        let total = 2.0 * ramp + self.peak * self.t_cruise;
        if s <= ramp {
            (2.0 * s.max(0.0) / self.accel).sqrt()
        } else if s <= ramp + self.peak * self.t_cruise {
            self.t_acc + (s - ramp) / self.peak
        } else {
            self.duration() - (2.0 * (total - s).max(0.0) / self.accel).sqrt()
        }
    }
}

fn dot(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|i| a[i] * b[i]).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_duration_matches_closed_form() {
        // 4 rad on joint 1 at π rad/s and 3 rad/s²: ramps of π/3 s covering π²/6 rad each.
        let tr = Trajectory::new(&[[0.0; 6], [4.0, 0.0, 0.0, 0.0, 0.0, 0.0]], &Limits::UR5);
        let v = std::f64::consts::PI;
        let expected = 2.0 * v / 3.0 + (4.0 - v * v / 3.0) / v;
        assert!(
            (tr.duration() - expected).abs() < 1e-12,
            "{}",
            tr.duration()
        );
        assert!((tr.sample(tr.duration() / 2.0)[0] - 2.0).abs() < 1e-12);
        // 1 rad is too short to reach π rad/s: a triangle of 2·sqrt(1/3) s.
        let tr = Trajectory::new(&[[0.0; 6], [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]], &Limits::UR5);
        assert!((tr.duration() - 2.0 * (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn collinear_segments_form_one_stretch() {
        let path = [
            [0.0; 6],
            [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let one = Trajectory::new(&[path[0], path[2]], &Limits::UR5);
        let two = Trajectory::new(&path, &Limits::UR5);
        assert_eq!(two.stretches.len(), 1);
        assert!((one.duration() - two.duration()).abs() < 1e-12);
        let t = two.waypoint_times()[1];
        assert!((two.sample(t)[0] - 0.5).abs() < 1e-9);
    }

    #[test]
    fn bad_input_does_not_panic() {
        let empty = Trajectory::new(&[], &Limits::UR5);
        assert_eq!(empty.duration(), 0.0);
        assert!(empty.sample(1.0)[0].is_nan());
        let nan = [[0.0; 6], [f64::NAN; 6]];
        let tr = Trajectory::with_scale(&nan, &Limits::UR5, f64::NAN);
        assert_eq!(tr.waypoints().len(), 1);
        assert_eq!(tr.sample(f64::NAN), [0.0; 6]);
    }
}
