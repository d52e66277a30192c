//! The goal errors of quadral-fuzzy-formation §III-A.1: eq. 2 (δe), Algorithm 1
//! (δa) and eq. 3 (δz), the inputs of the leader's and the workers' position
//! controllers and of the self-preservation possibility map (§III-C).

use std::f64::consts::TAU;

use crate::wrap_angle;

/// The errors from a drone's pose to a goal point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalErrors {
    /// δe [m], eq. 2: the 3D Euclidean distance (the equation sums all three
    /// axes; the worker's and the leader's v_z close the height part).
    pub distance_m: f64,
    /// δa [deg] in `(−180, 180]`, Algorithm 1: the bearing of the goal minus
    /// the heading, counter-clockwise positive (goal on the left is positive).
    pub bearing_error_deg: f64,
    /// δz [m], eq. 3: goal height minus own height (goal above is positive).
    pub height_error_m: f64,
}

impl GoalErrors {
    /// The horizontal part of δe, `√(δe² − δz²)` [m].
    pub fn horizontal_distance_m(&self) -> f64 {
        (self.distance_m.powi(2) - self.height_error_m.powi(2))
            .max(0.0)
            .sqrt()
    }
}

/// δe, δa, δz from a drone at `position` (world, m) with heading `yaw_rad` to
/// `goal` (world, m).
///
/// Algorithm 1 maps `atan2` onto `[0, 2π)`, subtracts the yaw and folds the
/// result into `[−π, π]`; we read its lines 7–8 (the sign flip when the yaw is
/// below the bearing) as inside the `if` of line 5, the only reading for which
/// the sign is consistent, which makes it `wrap(bearing − yaw)`. With the goal
/// straight above or below (no horizontal offset) there is no bearing and δa
/// is 0 (Algorithm 1's `atan2(0, 0) = 0` would give `−yaw`, an arbitrary turn).
pub fn goal_errors(position: [f64; 3], yaw_rad: f64, goal: [f64; 3]) -> GoalErrors {
    let [dx, dy, dz] = [0, 1, 2].map(|axis| goal[axis] - position[axis]);
    let bearing_error_deg = if dx == 0.0 && dy == 0.0 {
        0.0
    } else {
        let bearing = dy.atan2(dx).rem_euclid(TAU);
        wrap_angle(bearing - yaw_rad).to_degrees()
    };
    GoalErrors {
        distance_m: (dx * dx + dy * dy + dz * dz).sqrt(),
        bearing_error_deg,
        height_error_m: dz,
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    /// Algorithm 1 line by line, lines 7–8 inside the `if` of line 5, angles
    /// in radians.
    fn algorithm_1(position: [f64; 3], yaw: f64, goal: [f64; 3]) -> f64 {
        let mut difference = (goal[1] - position[1]).atan2(goal[0] - position[0]);
        if difference < 0.0 {
            difference = PI + (PI - difference.abs());
        }
        let mut delta = difference - yaw;
        if delta.abs() > PI {
            delta = 2.0 * PI - delta.abs();
            if yaw < difference {
                delta = -delta;
            }
        }
        delta
    }

    #[test]
    fn distance_is_3d_and_height_error_is_goal_minus_own() {
        let errors = goal_errors([1.0, 2.0, 3.0], 0.3, [4.0, 6.0, 15.0]);
        assert_eq!(errors.distance_m, 13.0);
        assert_eq!(errors.height_error_m, 12.0);
        assert!((errors.horizontal_distance_m() - 5.0).abs() < 1e-12);
        let below = goal_errors([0.0, 0.0, 2.0], 0.0, [0.0, 0.0, 0.5]);
        assert_eq!(below.height_error_m, -1.5);
        assert_eq!(below.distance_m, 1.5);
    }

    #[test]
    fn bearing_error_is_counter_clockwise_positive() {
        let at = |yaw: f64, goal: [f64; 2]| {
            goal_errors([1.0, 1.0, 0.0], yaw, [1.0 + goal[0], 1.0 + goal[1], 0.0]).bearing_error_deg
        };
        assert!(at(0.0, [1.0, 0.0]).abs() < 1e-12);
        assert!((at(0.0, [0.0, 1.0]) - 90.0).abs() < 1e-12, "left");
        assert!((at(0.0, [0.0, -1.0]) + 90.0).abs() < 1e-12, "right");
        assert!((at(0.0, [-1.0, 0.0]) - 180.0).abs() < 1e-12, "behind");
        assert!((at(PI / 2.0, [1.0, 0.0]) + 90.0).abs() < 1e-12);
        assert!(
            (at(-3.0, [-1.0, 0.1]) - (0.1f64.atan2(-1.0) + 3.0 - TAU).to_degrees()).abs() < 1e-9
        );
        // Across the ±π seam: heading 170°, goal at −170° is 20° to the left.
        let seam = at(
            170f64.to_radians(),
            [(-170f64).to_radians().cos(), (-170f64).to_radians().sin()],
        );
        assert!((seam - 20.0).abs() < 1e-9, "{seam}");
    }

    #[test]
    fn matches_algorithm_1_for_headings_in_either_range() {
        for yaw_step in -12..=24 {
            let yaw = f64::from(yaw_step) * PI / 12.0 + 0.01;
            for goal_step in 0..24 {
                let angle = f64::from(goal_step) * PI / 12.0 + 0.003;
                let goal = [2.0 + 3.0 * angle.cos(), -1.0 + 3.0 * angle.sin(), 4.0];
                let ours = goal_errors([2.0, -1.0, 1.0], wrap_angle(yaw), goal).bearing_error_deg;
                // Algorithm 1 gives the same for a heading in (−π, π] or [0, 2π).
                for heading in [wrap_angle(yaw), wrap_angle(yaw).rem_euclid(TAU)] {
                    let paper = algorithm_1([2.0, -1.0, 1.0], heading, goal);
                    assert!(
                        (ours - paper.to_degrees()).abs() < 1e-9,
                        "yaw {heading} goal {angle}: {ours} vs {paper}"
                    );
                }
                assert!(ours > -180.0 && ours <= 180.0);
            }
        }
    }

    #[test]
    fn goal_straight_above_has_no_bearing_error() {
        let errors = goal_errors([1.0, 1.0, 1.0], 2.0, [1.0, 1.0, 3.0]);
        assert_eq!(errors.bearing_error_deg, 0.0);
        assert_eq!(errors.horizontal_distance_m(), 0.0);
    }
}
