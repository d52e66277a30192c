//! Obstacle detection (§4.2): the kept points of one lap grouped into
//! obstacles, each a circle (eq. 13–16).
//!
//! Walking the points in scan order, a point joins the current group when its
//! Cartesian distance to the previous one (eq. 13) is below d_m; otherwise it
//! starts a new group ("a single detected point is considered as an
//! obstacle"). For a group P_1 … P_k:
//!
//! * r_obs = |P_k − P_1| / 2 (eq. 14), half the chord of the visible arc;
//! * l_obs = (Σ l_n) / k + r_obs (eq. 15), the centre's range;
//! * θ_obs = (Σ θ̄_n) / k (eq. 16), the centre's bearing.
//!
//! Choice: the groups are formed on every point eq. (12) kept (up to l_M =
//! 5 m), and a group is an obstacle when any of its points is closer than l_s
//! ("one or several laser scan sensor measurements with a magnitude smaller
//! than a safe distance"). Cutting the points at l_s first would split a trunk
//! that straddles l_s and shrink r_obs; §4.1 says the eq. (12) set "will be
//! used to estimate the dimensions and location of the obstacles".
//!
//! Choice (the wrap): the lap is a circle, and a trunk across θ̄ = 0 must be
//! one group with its extreme points as P_1 and P_k. The walk therefore goes
//! round the lap starting after the largest angular gap between consecutive
//! points, and a group never spans that gap. With gaps between the trunks this
//! is the same as joining the lap's last group to its first when they are
//! closer than d_m; it also keeps a lone trunk at θ̄ = 0 (points at 0°, 1°, 2°,
//! 358°, 359°, where 2° and 358° are closer than d_m) from being walked as
//! 0° … 359°, with P_1 and P_k 1° apart.
//!
//! Eq. (14) sees only the near side of a trunk: the chord between the outermost
//! beams that hit it, which are up to one beam step (1°) inside the tangents.
//! For a 0.2 m-diameter trunk 2 m away (1° beams) r_obs comes out ≈ 30 %
//! short; l_obs lands within a few centimetres of the centre because the mean
//! range lies behind the nearest point (see the tests).

use std::f64::consts::TAU;

use nalgebra::Vector2;

use super::filter::Point;
use crate::wrap_angle;

/// The parameters of §4.2 (Table 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionConfig {
    /// d_m [m]: consecutive points closer than this belong to one obstacle.
    pub max_gap_m: f64,
    /// l_s [m]: a group is an obstacle when one of its points is closer than
    /// this. `f64::INFINITY` hands every group to the planner, which judges
    /// l_s against where the vehicle is when the late scan arrives.
    pub safety_distance_m: f64,
}

impl Default for DetectionConfig {
    /// Table 1: d_m = 0.15 m, l_s = 3 m.
    fn default() -> Self {
        Self {
            max_gap_m: 0.15,
            safety_distance_m: 3.0,
        }
    }
}

/// A rejected [`DetectionConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DetectionConfigError {
    #[error("{0} must be > 0 (d_m finite)")]
    NotPositive(&'static str),
}

/// One obstacle of a lap, in the body (= sensor) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// l_obs [m], eq. (15): the range of the circle's centre.
    pub range_m: f64,
    /// θ_obs [rad] in (−π, π], eq. (16): the centre's bearing,
    /// counter-clockwise from x_b.
    pub bearing_rad: f64,
    /// r_obs [m], eq. (14).
    pub radius_m: f64,
    /// The smallest range of the group [m] (what §4.2 compares with l_s).
    pub nearest_m: f64,
    /// k, the number of points.
    pub points: usize,
}

impl Obstacle {
    /// The circle's centre in the body frame, x forward, y left [m].
    pub fn position_body(&self) -> Vector2<f64> {
        let (s, c) = self.bearing_rad.sin_cos();
        Vector2::new(self.range_m * c, self.range_m * s)
    }

    /// l_obs − the nearest range [m]: the distance from the estimated centre to
    /// the nearest measured point, ≥ r_obs. The planner keeps l_s from that
    /// point.
    pub fn keep_out_radius_m(&self) -> f64 {
        (self.range_m - self.nearest_m).max(0.0)
    }

    pub fn is_finite(&self) -> bool {
        [
            self.range_m,
            self.bearing_rad,
            self.radius_m,
            self.nearest_m,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// The running sums of one group.
#[derive(Debug, Clone, Copy)]
struct Group {
    first: Point,
    first_xy: Vector2<f64>,
    last: Point,
    last_xy: Vector2<f64>,
    /// The last angle, unwrapped along the group, relative to the first.
    last_relative_rad: f64,
    /// Σ of the unwrapped angles relative to the first.
    sum_relative_rad: f64,
    sum_range_m: f64,
    nearest_m: f64,
    count: usize,
}

impl Group {
    fn new(p: Point) -> Self {
        let xy = p.xy();
        Self {
            first: p,
            first_xy: xy,
            last: p,
            last_xy: xy,
            last_relative_rad: 0.0,
            sum_relative_rad: 0.0,
            sum_range_m: p.range_m,
            nearest_m: p.range_m,
            count: 1,
        }
    }

    fn push(&mut self, p: Point, xy: Vector2<f64>) {
        self.last_relative_rad += wrap_angle(p.angle_rad - self.last.angle_rad);
        self.sum_relative_rad += self.last_relative_rad;
        self.sum_range_m += p.range_m;
        self.nearest_m = self.nearest_m.min(p.range_m);
        self.count += 1;
        self.last = p;
        self.last_xy = xy;
    }

    fn obstacle(&self) -> Obstacle {
        let k = self.count as f64;
        // Eq. (14).
        let radius_m = (self.last_xy - self.first_xy).norm() / 2.0;
        Obstacle {
            // Eq. (15).
            range_m: self.sum_range_m / k + radius_m,
            // Eq. (16). Choice: the arithmetic mean of eq. (16) on the angles
            // unwrapped step by step along the group, so that a trunk across
            // θ̄ = 0 (359°, 0°, 1°) has its bearing at 0°, not at 120°. Without
            // a wrap this is exactly eq. (16); unlike the vector mean
            // atan2(Σ sin, Σ cos) it weighs the angles as the paper does.
            bearing_rad: wrap_angle(self.first.angle_rad + self.sum_relative_rad / k),
            radius_m,
            nearest_m: self.nearest_m,
            points: self.count,
        }
    }
}

impl DetectionConfig {
    pub fn validate(&self) -> Result<(), DetectionConfigError> {
        if !(self.max_gap_m.is_finite() && self.max_gap_m > 0.0) {
            return Err(DetectionConfigError::NotPositive("max_gap_m"));
        }
        if self.safety_distance_m.is_nan() || self.safety_distance_m <= 0.0 {
            return Err(DetectionConfigError::NotPositive("safety_distance_m"));
        }
        Ok(())
    }

    /// The obstacles of one lap's kept points (in scan order, as
    /// [`super::filter::FilterConfig::filter_lap`] gives them, angles in
    /// [0, 2π)) into `out` (cleared first); returns their number. They come in
    /// scan order from the point after the lap's largest angular gap. Allocates
    /// nothing once `out` has room for one obstacle per point.
    pub fn detect(&self, points: &[Point], out: &mut Vec<Obstacle>) -> usize {
        out.clear();
        let n = points.len();
        if n == 0 {
            return 0;
        }
        // The point after the largest gap (the first of equal ones).
        let mut start = 0;
        let mut largest = -1.0;
        for i in 0..n {
            let previous = points[(i + n - 1) % n].angle_rad;
            let gap = (points[i].angle_rad - previous).rem_euclid(TAU);
            // One point: its own predecessor, a gap of a full turn.
            let gap = if n == 1 { TAU } else { gap };
            if gap > largest {
                largest = gap;
                start = i;
            }
        }
        let mut group = Group::new(points[start]);
        for j in 1..n {
            let p = points[(start + j) % n];
            let xy = p.xy();
            // Eq. (13).
            if (xy - group.last_xy).norm() < self.max_gap_m {
                group.push(p, xy);
            } else {
                self.emit(&group, out);
                group = Group::new(p);
            }
        }
        self.emit(&group, out);
        out.len()
    }

    fn emit(&self, group: &Group, out: &mut Vec<Obstacle>) {
        if group.nearest_m < self.safety_distance_m {
            out.push(group.obstacle());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::filter::FilterConfig;
    use super::super::test_support::{Tree, scan};
    use super::*;
    use std::f64::consts::PI;

    fn at(range_m: f64, angle_deg: f64) -> Point {
        Point {
            range_m,
            angle_rad: f64::to_radians(angle_deg).rem_euclid(TAU),
        }
    }

    fn detect(config: &DetectionConfig, points: &[Point]) -> Vec<Obstacle> {
        let mut out = Vec::with_capacity(points.len());
        config.detect(points, &mut out);
        out
    }

    #[test]
    fn defaults_are_table_1() {
        let c = DetectionConfig::default();
        assert_eq!((c.max_gap_m, c.safety_distance_m), (0.15, 3.0));
        assert_eq!(c.validate(), Ok(()));
        let everything = DetectionConfig {
            safety_distance_m: f64::INFINITY,
            ..c
        };
        assert_eq!(everything.validate(), Ok(()));
        for bad in [
            DetectionConfig {
                max_gap_m: 0.0,
                ..c
            },
            DetectionConfig {
                safety_distance_m: f64::NAN,
                ..c
            },
        ] {
            assert!(bad.validate().is_err());
        }
    }

    #[test]
    fn two_trees_and_a_single_point() {
        // At 2 m, 1° apart is 3.5 cm: one group; 10° is 35 cm: a new one.
        let points = [
            at(2.00, 10.0),
            at(1.95, 11.0),
            at(1.97, 12.0),
            at(2.50, 40.0),
            at(1.50, 90.0),
            at(1.48, 91.0),
            at(1.49, 92.0),
            at(1.52, 93.0),
        ];
        let c = DetectionConfig::default();
        let obs = detect(&c, &points);
        assert_eq!(obs.len(), 3);
        // In scan order from the largest gap (93° → 10°).
        let (first, single, second) = (obs[0], obs[1], obs[2]);
        assert_eq!(single.points, 1);
        assert_eq!(single.radius_m, 0.0);
        assert_eq!(single.range_m, 2.5);
        assert!((single.bearing_rad - f64::to_radians(40.0)).abs() < 1e-12);
        assert_eq!(first.points, 3);
        assert!((first.bearing_rad - f64::to_radians(11.0)).abs() < 1e-12);
        let half_chord = (points[2].xy() - points[0].xy()).norm() / 2.0;
        assert!((first.radius_m - half_chord).abs() < 1e-12);
        let mean = (2.00 + 1.95 + 1.97) / 3.0;
        assert!((first.range_m - (mean + half_chord)).abs() < 1e-12);
        assert_eq!(first.nearest_m, 1.95);
        assert_eq!(second.points, 4);
        assert!((second.bearing_rad - f64::to_radians(91.5)).abs() < 1e-12);

        // Only groups with a point inside l_s are obstacles.
        let near = DetectionConfig {
            safety_distance_m: 1.96,
            ..c
        };
        let obs = detect(&near, &points);
        assert_eq!(obs.len(), 2);
        assert!(obs.iter().all(|o| o.nearest_m < 1.96));
        assert!(detect(&c, &[]).is_empty());
        assert_eq!(detect(&c, &points[3..4]).len(), 1);
    }

    #[test]
    fn a_trunk_across_the_wrap_is_one_obstacle_ahead() {
        let points = [
            at(2.00, 0.0),
            at(1.99, 1.0),
            at(2.02, 2.0),
            at(2.90, 180.0),
            at(2.02, 357.0),
            at(1.99, 358.0),
            at(1.98, 359.0),
        ];
        let obs = detect(&DetectionConfig::default(), &points);
        assert_eq!(obs.len(), 2, "{obs:?}");
        let trunk = obs.iter().find(|o| o.points == 6).unwrap();
        // Mean of −3, −2, −1, 0, 1, 2 degrees.
        assert!(
            (trunk.bearing_rad - f64::to_radians(-0.5)).abs() < 1e-12,
            "{}",
            trunk.bearing_rad.to_degrees()
        );
        // P_1 is the point at 357°, P_k the one at 2°.
        let half_chord = (points[2].xy() - points[4].xy()).norm() / 2.0;
        assert!((trunk.radius_m - half_chord).abs() < 1e-12);
        assert_eq!(trunk.nearest_m, 1.98);
        let other = obs.iter().find(|o| o.points == 1).unwrap();
        assert!((other.bearing_rad - PI).abs() < 1e-12);

        // A lone trunk across θ̄ = 0: 2° and 358° are 0.135 m apart, yet P_1
        // and P_k are the extreme points.
        let alone = [
            at(1.90, 0.0),
            at(1.91, 1.0),
            at(1.93, 2.0),
            at(1.93, 358.0),
            at(1.91, 359.0),
        ];
        assert!((alone[2].xy() - alone[3].xy()).norm() < 0.15);
        let obs = detect(&DetectionConfig::default(), &alone);
        assert_eq!(obs.len(), 1);
        assert_eq!(obs[0].points, 5);
        let half_chord = (alone[2].xy() - alone[3].xy()).norm() / 2.0;
        assert!((obs[0].radius_m - half_chord).abs() < 1e-12);
        assert!(obs[0].bearing_rad.abs() < 1e-12);

        // A lap that is all one ring is one group.
        let ring: Vec<Point> = (0..360).map(|i| at(1.0, f64::from(i))).collect();
        let obs = detect(&DetectionConfig::default(), &ring);
        assert_eq!(obs.len(), 1);
        assert_eq!(obs[0].points, 360);
    }

    #[test]
    fn circle_fit_of_a_scanned_trunk() {
        // Trunks 2 m ahead, seen by 1° beams, beams aligned on the centre and
        // half a step off it.
        let filter = FilterConfig::default();
        let c = DetectionConfig::default();
        for (radius, offset_deg, max_r_error, max_l_error) in [
            (0.1, 0.0, 0.04, 0.03),
            (0.1, 0.5, 0.04, 0.03),
            (0.2, 0.0, 0.04, 0.03),
            (0.2, 0.5, 0.04, 0.03),
        ] {
            let bearing = f64::to_radians(offset_deg);
            let tree = Tree {
                centre: Vector2::new(2.0 * bearing.cos(), 2.0 * bearing.sin()),
                radius_m: radius,
            };
            let lap = scan(&Vector2::zeros(), 0.0, &[tree], None);
            let mut points = Vec::new();
            filter.filter_lap(&lap, &mut points);
            let obs = detect(&c, &points);
            assert_eq!(obs.len(), 1);
            let o = obs[0];
            let r_error = o.radius_m - radius;
            let l_error = o.range_m - 2.0;
            eprintln!(
                "trunk r = {radius} m at 2 m, beams {offset_deg}° off: k = {}, r_obs = {:.4} m \
                 ({:+.1} %), l_obs = {:.4} m ({:+.4} m), θ_obs = {:.3}°, nearest = {:.4} m",
                o.points,
                o.radius_m,
                100.0 * r_error / radius,
                o.range_m,
                l_error,
                o.bearing_rad.to_degrees(),
                o.nearest_m
            );
            // The chord of the visible arc never exceeds the diameter.
            assert!(r_error <= 1e-9 && -r_error < max_r_error, "{r_error}");
            assert!(l_error.abs() < max_l_error, "{l_error}");
            assert!((o.bearing_rad - bearing).abs() < f64::to_radians(0.51));
        }
    }
}
