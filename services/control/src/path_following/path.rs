//! The path layer of §IV: the path c(s) and the point of it nearest to the
//! virtual robot.
//!
//! The path is parametrised by s (the paper's "curvilinear abscissa"; for the
//! figure eight of §V-A it is a parameter, not the arc length). Being static,
//! it is sampled once, outside the control loop ([`PathTracker::new`]); the
//! control layer then needs, at every period, the nearest point c_n, the
//! orientation ψ_T of the unit tangent t there and the distance ñ (§IV-A).

use std::f64::consts::PI;

use nalgebra::Vector3;

/// The figure eight of §V-A:
/// c(s) = (A_x sin(2πs/P), A_y sin(πs/P), 0), repeating every 2P.
///
/// It crosses itself at the origin (s = 0 and s = P) with two different
/// tangents; the loop s ∈ (0, P) is the one with y > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureEight {
    /// A_x [m].
    pub x_amplitude_m: f64,
    /// A_y [m].
    pub y_amplitude_m: f64,
    /// P, in units of s (the curve's period is 2P).
    pub period: f64,
}

impl Default for FigureEight {
    /// The paper's: A_x = 0.8 m, A_y = 1.2 m, P = 100.
    fn default() -> Self {
        Self {
            x_amplitude_m: 0.8,
            y_amplitude_m: 1.2,
            period: 100.0,
        }
    }
}

impl FigureEight {
    /// The length of one cycle in s: 2P.
    pub fn cycle(&self) -> f64 {
        2.0 * self.period
    }

    /// True when the amplitudes and the period are finite and > 0.
    pub fn is_valid(&self) -> bool {
        [self.x_amplitude_m, self.y_amplitude_m, self.period]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
    }

    /// c(s) [m].
    pub fn point(&self, s: f64) -> Vector3<f64> {
        let w = PI / self.period;
        Vector3::new(
            self.x_amplitude_m * (2.0 * w * s).sin(),
            self.y_amplitude_m * (w * s).sin(),
            0.0,
        )
    }

    /// dc/ds [m per unit of s].
    pub fn derivative(&self, s: f64) -> Vector3<f64> {
        let w = PI / self.period;
        Vector3::new(
            self.x_amplitude_m * 2.0 * w * (2.0 * w * s).cos(),
            self.y_amplitude_m * w * (w * s).cos(),
            0.0,
        )
    }

    /// d²c/ds².
    pub fn second_derivative(&self, s: f64) -> Vector3<f64> {
        let w = PI / self.period;
        Vector3::new(
            -self.x_amplitude_m * 4.0 * w * w * (2.0 * w * s).sin(),
            -self.y_amplitude_m * w * w * (w * s).sin(),
            0.0,
        )
    }

    /// ψ_T(s): the orientation of the unit tangent, in the direction of
    /// increasing s [rad].
    pub fn heading(&self, s: f64) -> f64 {
        let t = self.derivative(s);
        t.y.atan2(t.x)
    }

    /// The signed curvature κ(s) [1/m], positive turning left.
    pub fn curvature(&self, s: f64) -> f64 {
        let (d, dd) = (self.derivative(s), self.second_derivative(s));
        (d.x * dd.y - d.y * dd.x) / d.xy().norm().powi(3)
    }
}

/// The point of the path nearest to the virtual robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// The parameter of c_n. Continuous along the run: it keeps growing past
    /// 2P after a lap (c is 2P-periodic), so it never jumps back by a cycle.
    pub s: f64,
    /// c_n [m].
    pub point: Vector3<f64>,
    /// ψ_T: the orientation of the unit tangent t at c_n, in the direction of
    /// increasing s [rad], in (−π, π].
    pub heading_rad: f64,
    /// ñ: the distance from the robot to c_n [m].
    pub distance_m: f64,
}

/// Samples of one 2P cycle for the first, global search (every 2P/2048: 0.1 of
/// s, at most 6.3 mm of the paper's path between samples).
const GLOBAL_SAMPLES: usize = 2048;
/// Choice: the search window after the first call, as fractions of the cycle
/// 2P ahead of and behind the previous s: [s − 1.5 %·2P, s + 5 %·2P], i.e. [s − 3,
/// s + 10] for the paper's P = 100.
///
/// Sized for one call per 0.1 s control period at up to 0.75 m/s (the
/// Pioneer's lab limit): the paper's path moves at least 0.0257 m per unit of
/// s (near s = 27), so on the path c_n advances at most 2.9 units per call;
/// off the path on the inner side of a bend it moves faster by 1/(1 − ñκ)
/// (×1.8 at ñ = 0.1 m in the tightest bend, R = 0.225 m). 10 units ahead is
/// more than three times the on-path advance; 3 behind allows the small
/// backward moves of a robot that overshoots or holds a point, but the
/// other branch at the crossing (100 units away) is never in the window.
const WINDOW_AHEAD: f64 = 0.05;
const WINDOW_BEHIND: f64 = 0.015;
/// How much farther than the nearest point a start may pick a better-aligned
/// one [m]: more than the sample spacing, less than the path's smallest
/// separation between branches away from the crossing.
pub const START_BAND_M: f64 = 0.05;
/// Samples across the window (the best one is then refined).
const WINDOW_SAMPLES: usize = 65;
/// Golden-section iterations refining a sample bracket: 0.618⁶⁰ ≈ 3·10⁻¹³ of
/// its width.
const REFINE_ITERATIONS: usize = 60;

/// The nearest-point search along a [`FigureEight`]: global on the first call,
/// then local around the previous point, so that the tracker keeps to its
/// branch where the figure eight crosses itself (a global search would jump
/// between the two branches there).
#[derive(Debug, Clone)]
pub struct PathTracker {
    path: FigureEight,
    samples: Vec<Vector3<f64>>,
    last_s: Option<f64>,
}

impl PathTracker {
    /// A tracker of `path` (whose amplitudes and period must be finite and > 0,
    /// [`FigureEight::is_valid`]), with the global search's samples.
    pub fn new(path: FigureEight) -> Self {
        let step = path.cycle() / GLOBAL_SAMPLES as f64;
        let samples = (0..GLOBAL_SAMPLES)
            .map(|k| path.point(k as f64 * step))
            .collect();
        Self {
            path,
            samples,
            last_s: None,
        }
    }

    /// The path.
    pub fn path(&self) -> &FigureEight {
        &self.path
    }

    /// The s of the last [`Self::nearest`], if any.
    pub fn last_s(&self) -> Option<f64> {
        self.last_s
    }

    /// Forgets the previous point: the next search is global again.
    pub fn reset(&mut self) {
        self.last_s = None;
    }

    /// Starts the tracker for a robot at `p` heading `heading_rad`: of the path's
    /// points within [`START_BAND_M`] of the nearest one, the one whose tangent
    /// is best aligned with the heading (the robot follows the path the way it
    /// faces). A robot starting at the crossing, where the two branches are
    /// equally near, thus takes its own branch (choice: the paper starts on the
    /// path and does not say which way round).
    pub fn start(&mut self, p: &Vector3<f64>, heading_rad: f64) -> PathPoint {
        let forward = Vector3::new(heading_rad.cos(), heading_rad.sin(), 0.0);
        let step = self.path.cycle() / GLOBAL_SAMPLES as f64;
        let distance = |k: usize| (self.samples[k] - p).norm();
        let nearest = (0..GLOBAL_SAMPLES)
            .map(distance)
            .fold(f64::INFINITY, f64::min);
        let alignment = |k: usize| {
            let t = self.path.derivative(k as f64 * step);
            t.dot(&forward) / t.norm().max(f64::MIN_POSITIVE)
        };
        let k = (0..GLOBAL_SAMPLES)
            .filter(|&k| distance(k) <= nearest + START_BAND_M)
            .max_by(|&a, &b| alignment(a).total_cmp(&alignment(b)))
            .unwrap_or(0);
        self.last_s = Some(k as f64 * step);
        self.nearest(p)
    }

    /// The index of the global search's sample nearest to `p`.
    fn nearest_sample(&self, p: &Vector3<f64>) -> usize {
        self.samples
            .iter()
            .map(|c| (c - p).norm_squared())
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (k, d)| if d < best.1 { (k, d) } else { best },
            )
            .0
    }

    /// ñ for a point at `p`: its distance from the whole path, whatever branch
    /// (no state; for measuring, not for steering).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        let step = self.path.cycle() / GLOBAL_SAMPLES as f64;
        let k = self.nearest_sample(p);
        let distance2 = |s: f64| (self.path.point(s) - p).norm_squared();
        let s = golden_section(distance2, (k as f64 - 1.0) * step, (k as f64 + 1.0) * step);
        distance2(s).sqrt()
    }

    /// c_n, ψ_T and ñ for the robot at `p` (world [m]). Does not allocate.
    pub fn nearest(&mut self, p: &Vector3<f64>) -> PathPoint {
        let distance2 = |s: f64| (self.path.point(s) - p).norm_squared();
        let (s, step) = match self.last_s {
            None => {
                let step = self.path.cycle() / GLOBAL_SAMPLES as f64;
                (self.nearest_sample(p) as f64 * step, step)
            }
            Some(last) => {
                let cycle = self.path.cycle();
                let start = last - WINDOW_BEHIND * cycle;
                let step = (WINDOW_AHEAD + WINDOW_BEHIND) * cycle / (WINDOW_SAMPLES - 1) as f64;
                let best = (0..WINDOW_SAMPLES)
                    .map(|k| start + k as f64 * step)
                    .map(|s| (s, distance2(s)))
                    .fold((last, f64::INFINITY), |best, (s, d)| {
                        if d < best.1 { (s, d) } else { best }
                    })
                    .0;
                (best, step)
            }
        };
        let s = golden_section(distance2, s - step, s + step);
        let s = self.polish(p, s, step);
        self.last_s = Some(s);
        let point = self.path.point(s);
        PathPoint {
            s,
            point,
            heading_rad: self.path.heading(s),
            distance_m: (point - p).norm(),
        }
    }
}

impl PathTracker {
    /// Newton steps on g(s) = (c(s) − p)·c′(s) = 0 (the foot of the
    /// perpendicular) after the golden section, whose minimiser of |c − p|² is
    /// only √ε-accurate where the minimum is not zero. A step is taken only
    /// where g′ > 0 (a minimum), if it stays within `reach` and shrinks |g|.
    fn polish(&self, p: &Vector3<f64>, mut s: f64, reach: f64) -> f64 {
        let c = &self.path;
        // g(s) and g′(s).
        let newton = |s: f64| {
            let r = c.point(s) - p;
            let d = c.derivative(s);
            (r.dot(&d), d.norm_squared() + r.dot(&c.second_derivative(s)))
        };
        let start = s;
        let (mut g, mut g_prime) = newton(s);
        for _ in 0..NEWTON_ITERATIONS {
            if g_prime <= 0.0 {
                break;
            }
            let next = s - g / g_prime;
            let (g_next, g_prime_next) = newton(next);
            if (next - start).abs() > reach || g_next.abs() >= g.abs() {
                break;
            }
            (s, g, g_prime) = (next, g_next, g_prime_next);
        }
        s
    }
}

/// Newton iterations polishing the golden section's minimiser.
const NEWTON_ITERATIONS: usize = 3;

/// The minimiser of `f` on [a, b] by golden-section search (`f` unimodal on
/// the bracket around the best sample).
fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..REFINE_ITERATIONS {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_s_figure_eight_and_its_derivative() {
        let c = FigureEight::default();
        assert_eq!(c.cycle(), 200.0);
        assert!(c.point(0.0).norm() < 1e-15 && c.point(100.0).norm() < 1e-12);
        assert!((c.point(25.0) - Vector3::new(0.8, 1.2 * 0.5f64.sqrt(), 0.0)).norm() < 1e-12);
        assert!((c.point(50.0) - Vector3::new(0.0, 1.2, 0.0)).norm() < 1e-12);
        assert!((c.point(150.0) - Vector3::new(0.0, -1.2, 0.0)).norm() < 1e-12);
        // Periodic in 2P.
        assert!((c.point(37.0) - c.point(237.0)).norm() < 1e-12);
        // dc/ds and d²c/ds² against central differences.
        let h = 1e-4;
        for s in [0.0, 13.0, 27.0, 50.0, 99.0, 160.0] {
            let fd = (c.point(s + h) - c.point(s - h)) / (2.0 * h);
            assert!((c.derivative(s) - fd).norm() < 1e-10, "s = {s}");
            let fd2 = (c.derivative(s + h) - c.derivative(s - h)) / (2.0 * h);
            assert!((c.second_derivative(s) - fd2).norm() < 1e-10, "s = {s}");
        }
        // Two tangents at the crossing.
        assert!((c.heading(0.0) - (0.6f64).atan2(0.8)).abs() < 1e-12);
        assert!((c.heading(100.0) + (0.6f64).atan2(0.8)).abs() < 1e-12);
        // The tightest bends: R = 0.225 m at the loops' sides.
        assert!((1.0 / c.curvature(25.0).abs() - 0.2252).abs() < 1e-3);
    }

    #[test]
    fn points_on_the_path_give_their_s_and_zero_distance() {
        let c = FigureEight::default();
        for s in [3.0, 25.0, 50.0, 77.7, 120.0, 150.0, 199.0] {
            let mut tracker = PathTracker::new(c);
            let n = tracker.nearest(&c.point(s));
            assert!((n.s - s).abs() < 1e-6, "{s}: {}", n.s);
            assert!(n.distance_m < 1e-9, "{s}: {}", n.distance_m);
            assert!((n.heading_rad - c.heading(s)).abs() < 1e-9);
            assert!((n.point - c.point(s)).norm() < 1e-9);
        }
    }

    #[test]
    fn a_point_off_the_path_gives_the_perpendicular_foot() {
        let c = FigureEight::default();
        for (s, offset) in [(10.0, 0.15), (40.0, -0.1), (130.0, 0.2), (175.0, -0.05)] {
            // Off along the normal (inner or outer side of the bend).
            let t = c.derivative(s).normalize();
            let normal = Vector3::new(-t.y, t.x, 0.0);
            let p = c.point(s) + offset * normal;
            let mut tracker = PathTracker::new(c);
            let n = tracker.nearest(&p);
            assert!((n.s - s).abs() < 1e-5, "{s}: {}", n.s);
            assert!((n.distance_m - offset.abs()).abs() < 1e-9);
            // The foot: p − c_n ⟂ t.
            let foot = (p - n.point).dot(&c.derivative(n.s).normalize());
            assert!(foot.abs() < 1e-9, "{foot}");
        }
    }

    #[test]
    fn at_the_crossing_the_tracker_keeps_its_branch() {
        let c = FigureEight::default();
        // 0.75 m/s at 0.1 s along each branch through the origin, from the
        // lower loop's end (s → 200 ≡ 0) and from the upper loop's (s → 100).
        for start in [185.0, 85.0] {
            let mut tracker = PathTracker::new(c);
            let mut s = start;
            let mut previous = tracker.nearest(&c.point(s)).s;
            while s < start + 30.0 {
                s += 0.075 / c.derivative(s).norm();
                // A little off the path, to the side of the other branch.
                let p = c.point(s) + Vector3::new(0.0, 0.01, 0.0);
                let n = tracker.nearest(&p);
                assert!((n.s - s).abs() < 0.5, "from {start}: {} vs {s}", n.s);
                assert!(n.s > previous, "from {start}: {} after {previous}", n.s);
                previous = n.s;
            }
            // s kept growing through the cycle's end.
            assert!(previous > start + 29.0);
        }
        // A global search right at the crossing would pick either branch; a
        // start takes the one the robot faces.
        let mut fresh = PathTracker::new(c);
        let n = fresh.nearest(&Vector3::zeros());
        assert!(n.distance_m < 1e-9);
        for (heading, s) in [(c.heading(0.0), 0.0), (c.heading(100.0), 100.0)] {
            let mut tracker = PathTracker::new(c);
            let n = tracker.start(&Vector3::new(0.001, -0.001, 0.0), heading);
            assert!((n.s - s).abs() < 0.5, "heading {heading}: s = {}", n.s);
            assert!((n.heading_rad - heading).abs() < 0.05);
        }
    }

    #[test]
    fn the_distance_is_to_the_nearest_branch() {
        let tracker = PathTracker::new(FigureEight::default());
        assert!(tracker.distance(&Vector3::zeros()) < 1e-9);
        // The rightmost point of the upper loop is (0.8, 1.2 sin(π/4)).
        let edge = Vector3::new(0.9, 1.2 * std::f64::consts::FRAC_PI_4.sin(), 0.0);
        assert!((tracker.distance(&edge) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn the_paper_s_path_is_tracked_around_the_whole_figure_at_0_75_m_s() {
        let c = FigureEight::default();
        let mut tracker = PathTracker::new(c);
        let mut s = 0.0;
        tracker.nearest(&c.point(s));
        while s < 2.0 * c.cycle() {
            s += 0.075 / c.derivative(s).norm();
            let n = tracker.nearest(&c.point(s));
            assert!((n.s - s).abs() < 1e-6, "{} vs {s}", n.s);
        }
    }

    #[test]
    fn small_backward_moves_are_followed() {
        let c = FigureEight::default();
        let mut tracker = PathTracker::new(c);
        tracker.nearest(&c.point(60.0));
        let n = tracker.nearest(&c.point(58.0));
        assert!((n.s - 58.0).abs() < 1e-6);
        tracker.reset();
        assert_eq!(tracker.last_s(), None);
    }
}
