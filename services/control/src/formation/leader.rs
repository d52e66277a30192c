//! The leader's control system of quadral-fuzzy-formation §III-A (Fig. 3):
//! the goal errors of Algorithm 1 and eq. 2–3 into the fuzzy position control
//! (Tables 1–2, [`leader_position`]), the closest obstacle into the fuzzy
//! obstacle avoidance (Table 3, [`leader_obstacle_avoidance`]), and the
//! switch between them on the obstacle's distance.
//!
//! **The switch.** "If the Euclidean distance among the closest obstacles and
//! the leader drone is less than a threshold, then the leader's control
//! system output comes from obstacle avoidance subsystem otherwise they are
//! the velocities computed by fuzzy position control" (§III-A.2): the switch
//! selects one whole command, it does not mix them. Avoidance "only
//! implements obstacle detour maneuvers in the z-y plan ... the leader drone
//! linearly moves along these two axes", and the switch "turns off the motion
//! controller", so while avoiding `v_x = ω_z = 0` and `(v_y, v_z)` come from
//! Table 3. The paper's next sentence, "Any angular actions are carried out
//! to deflect obstacles; that is, the leader drone is ever oriented to the
//! goal position", only makes sense as "*no* angular actions": the leader
//! keeps its heading (as §III puts it, "only linear deviations are allowed"
//! so that a detour does not turn the formation, whose shape follows the
//! leader's yaw).
//!
//! **Threshold.** The paper gives no value. Table 3's "close" (as shifted
//! onto `[0, 5]` m, see [`crate::fuzzy::formation`]) is full up to 2.3 m and
//! gone at 2.5 m, where the leader is left idle unless the obstacle is dead
//! ahead or level. Avoidance takes over below 2.2 m and hands back above
//! threshold + `release_margin_m`, 2.4 m: without that hysteresis the
//! command would jump between the two controllers on every tick while the
//! distance hovers at the threshold. The hand-back distance must stay below
//! [`TABLE_3_CLOSE_END_M`]: while "close" fires, every rule commands a motion
//! away, beyond it the leader could hang in avoidance with nothing commanded.
//!
//! **Goal.** Within `goal_tolerance_m` of the goal the command is zero
//! (avoidance still comes first).
//! Tables 1–2 make `v_x` vanish within 1 m of the goal (δe's A1 is 1 up to
//! 1 m and maps to `v_x`'s A1, centred on 0), so the fuzzy leader parks about
//! 1 m short of it horizontally; a tolerance of 1 m or less is never met.
//!
//! **In the way.** Read literally, any obstacle within the threshold stops
//! the leader (`v_x = 0`), so no formation could ever fly through a passage
//! narrower than twice the threshold, the safe mode's very purpose (§III-D.2,
//! Fig. 11.E). The evident intent is to avoid obstacles in the leader's way:
//! avoidance takes over only for an obstacle whose closest point lies inside
//! the leader's flight corridor, `|δy| < corridor_half_width_m` and
//! `|δz| < corridor_half_height_m` (widened by `release_margin_m` while
//! avoiding); one beside or below the corridor is flown past.

use crate::InputError;
use crate::fuzzy::FuzzySystem;
use crate::fuzzy::formation::{leader_obstacle_avoidance, leader_position};
use crate::perception::Obstacle;
use crate::wavefront::{ParamError, non_negative, positive};

use super::BodyVelocity;
use super::errors::{GoalErrors, goal_errors};
use super::geometry::HeadingFrame;

/// Where Table 3's "close" ends (δe as shifted onto `[0, 5]` m) [m].
pub const TABLE_3_CLOSE_END_M: f64 = 2.5;

/// Configuration of a [`LeaderController`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderConfig {
    /// Closest-obstacle distance below which avoidance takes over [m], ≥ 0;
    /// 2.2 (module doc).
    pub avoidance_threshold_m: f64,
    /// Hysteresis: avoidance hands back above threshold + this [m], ≥ 0, the
    /// sum below [`TABLE_3_CLOSE_END_M`]; 0.2.
    pub release_margin_m: f64,
    /// Goal distance δe below which the goal is reached [m], > 0; 1.2 (the
    /// fuzzy leader stops about 1 m short, module doc).
    pub goal_tolerance_m: f64,
    /// Half width of the flight corridor an obstacle must be in to be avoided
    /// [m], > 0; 0.6 (the 0.2 m drone radius plus 0.4 m of clearance).
    pub corridor_half_width_m: f64,
    /// Half height of that corridor [m], > 0; 0.6.
    pub corridor_half_height_m: f64,
}

impl Default for LeaderConfig {
    fn default() -> Self {
        Self {
            avoidance_threshold_m: 2.2,
            release_margin_m: 0.2,
            goal_tolerance_m: 1.2,
            corridor_half_width_m: 0.6,
            corridor_half_height_m: 0.6,
        }
    }
}

impl LeaderConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("avoidance_threshold_m", self.avoidance_threshold_m)?;
        non_negative("release_margin_m", self.release_margin_m)?;
        let release = self.avoidance_threshold_m + self.release_margin_m;
        if release >= TABLE_3_CLOSE_END_M {
            return Err(ParamError::new(
                "release_margin_m",
                self.release_margin_m,
                "such that threshold + margin < TABLE_3_CLOSE_END_M",
            ));
        }
        positive("goal_tolerance_m", self.goal_tolerance_m)?;
        positive("corridor_half_width_m", self.corridor_half_width_m)?;
        positive("corridor_half_height_m", self.corridor_half_height_m)
    }
}

/// Which controller the switch of Fig. 3 selected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeaderMode {
    /// Fuzzy position control towards the goal.
    Position,
    /// Fuzzy obstacle avoidance.
    Avoidance,
    /// Within the goal tolerance: stopped.
    GoalReached,
}

/// One tick's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderCommand {
    /// The velocity to fly (body frame, yaw only).
    pub velocity: BodyVelocity,
    /// The controller that produced it.
    pub mode: LeaderMode,
    /// The goal errors it was computed from.
    pub errors: GoalErrors,
}

/// The leader's control system (Fig. 3).
#[derive(Debug, Clone)]
pub struct LeaderController {
    config: LeaderConfig,
    position: FuzzySystem,
    avoidance: FuzzySystem,
    avoiding: bool,
}

impl LeaderController {
    /// A controller not avoiding anything yet.
    pub fn new(config: LeaderConfig) -> Result<Self, ParamError> {
        config.validate()?;
        Ok(Self {
            config,
            position: leader_position(),
            avoidance: leader_obstacle_avoidance(),
            avoiding: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LeaderConfig {
        &self.config
    }

    /// The command for the leader at `pose` flying to `goal` (world, m), with
    /// the closest obstacle in its heading frame, if any
    /// ([`crate::perception::ObstacleReport::closest`]).
    pub fn update(
        &mut self,
        pose: &HeadingFrame,
        goal: [f64; 3],
        closest: Option<&Obstacle>,
    ) -> Result<LeaderCommand, InputError> {
        let finite = pose.origin.iter().chain(&goal).all(|c| c.is_finite())
            && closest.is_none_or(|o| o.fuzzy_inputs().iter().all(|c| c.is_finite()));
        if !(finite && pose.yaw_rad.is_finite()) {
            return Err(InputError::NonFinite);
        }
        let errors = goal_errors(pose.origin, pose.yaw_rad, goal);
        let c = &self.config;
        let widening = if self.avoiding {
            c.release_margin_m
        } else {
            0.0
        };
        let threat = closest.filter(|obstacle| {
            obstacle.distance_m < c.avoidance_threshold_m + widening
                && obstacle.lateral_m().abs() < c.corridor_half_width_m + widening
                && obstacle.vertical_m().abs() < c.corridor_half_height_m + widening
        });
        let (velocity, mode) = match threat {
            Some(obstacle) => {
                let mut dodge = [0.0; 2];
                self.avoidance
                    .evaluate(&obstacle.fuzzy_inputs(), &mut dodge)?;
                let [vy_mps, vz_mps] = dodge;
                let velocity = BodyVelocity {
                    vy_mps,
                    vz_mps,
                    ..BodyVelocity::default()
                };
                (velocity, LeaderMode::Avoidance)
            }
            None if errors.distance_m < self.config.goal_tolerance_m => {
                (BodyVelocity::default(), LeaderMode::GoalReached)
            }
            None => {
                let mut command = [0.0; 3];
                self.position.evaluate(
                    &[
                        errors.distance_m,
                        errors.bearing_error_deg,
                        errors.height_error_m,
                    ],
                    &mut command,
                )?;
                let [vx_mps, yaw_rate_radps, vz_mps] = command;
                let velocity = BodyVelocity {
                    vx_mps,
                    vy_mps: 0.0,
                    vz_mps,
                    yaw_rate_radps,
                };
                (velocity, LeaderMode::Position)
            }
        };
        self.avoiding = mode == LeaderMode::Avoidance;
        Ok(LeaderCommand {
            velocity,
            mode,
            errors,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.05;

    /// A vehicle that flies its commanded body velocity exactly.
    fn integrate(pose: &mut HeadingFrame, velocity: &BodyVelocity) {
        let (sin, cos) = pose.yaw_rad.sin_cos();
        pose.origin[0] += (cos * velocity.vx_mps - sin * velocity.vy_mps) * DT;
        pose.origin[1] += (sin * velocity.vx_mps + cos * velocity.vy_mps) * DT;
        pose.origin[2] += velocity.vz_mps * DT;
        pose.yaw_rad = crate::wrap_angle(pose.yaw_rad + velocity.yaw_rate_radps * DT);
    }

    /// A spherical obstacle as the leader's perception reports it: its
    /// nearest surface point in the heading frame, if ahead and within 5 m.
    fn sphere_seen_from(pose: &HeadingFrame, centre: [f64; 3], radius: f64) -> Option<Obstacle> {
        let c = pose.to_local(centre);
        let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        let nearest = c.map(|v| v * (norm - radius) / norm);
        (nearest[0] > 0.0 && norm - radius <= 5.0).then(|| Obstacle::point(nearest))
    }

    fn fly(
        goal: [f64; 3],
        obstacle: Option<([f64; 3], f64)>,
        ticks: usize,
    ) -> (HeadingFrame, f64, Vec<LeaderMode>) {
        let mut leader = LeaderController::new(LeaderConfig::default()).unwrap();
        let mut pose = HeadingFrame {
            origin: [0.0, 0.0, 1.5],
            yaw_rad: 0.0,
        };
        let mut closest_approach = f64::INFINITY;
        let mut modes = Vec::new();
        for _ in 0..ticks {
            let seen = obstacle.and_then(|(centre, radius)| {
                let c = pose.origin;
                let gap = (0..3)
                    .map(|a| (c[a] - centre[a]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    - radius;
                closest_approach = closest_approach.min(gap);
                sphere_seen_from(&pose, centre, radius)
            });
            let command = leader.update(&pose, goal, seen.as_ref()).unwrap();
            if modes.last() != Some(&command.mode) {
                modes.push(command.mode);
            }
            integrate(&mut pose, &command.velocity);
        }
        (pose, closest_approach, modes)
    }

    fn goal_ahead() -> [f64; 3] {
        let bearing = 30f64.to_radians();
        [10.0 * bearing.cos(), 10.0 * bearing.sin(), 1.5]
    }

    #[test]
    fn the_leader_reaches_a_goal_ten_metres_ahead_and_thirty_degrees_off() {
        let goal = goal_ahead();
        let (pose, _, modes) = fly(goal, None, 2000);
        let errors = goal_errors(pose.origin, pose.yaw_rad, goal);
        assert!(errors.distance_m < 1.2, "{pose:?}");
        assert!(errors.bearing_error_deg.abs() < 10.0, "{errors:?}");
        assert_eq!(modes, [LeaderMode::Position, LeaderMode::GoalReached]);
    }

    #[test]
    fn the_leader_dodges_an_obstacle_on_its_path_and_still_reaches_the_goal() {
        let goal = goal_ahead();
        // A 0.5 m ball halfway, on the straight line to the goal.
        let ball = (
            [
                5.0 * 30f64.to_radians().cos(),
                5.0 * 30f64.to_radians().sin(),
                1.5,
            ],
            0.5,
        );
        let (pose, closest, modes) = fly(goal, Some(ball), 4000);
        // It slides until the ball is out of its corridor, then passes it:
        // about the corridor's half width from its surface.
        assert!(closest > 0.5, "came within {closest} m of the ball");
        assert!(modes.contains(&LeaderMode::Avoidance), "{modes:?}");
        let errors = goal_errors(pose.origin, pose.yaw_rad, goal);
        assert!(errors.distance_m < 1.2, "{pose:?}");
        // Without avoidance it would fly into the ball.
        let mut blind = LeaderController::new(LeaderConfig {
            avoidance_threshold_m: 0.0,
            release_margin_m: 0.0,
            ..LeaderConfig::default()
        })
        .unwrap();
        let mut pose = HeadingFrame {
            origin: [0.0, 0.0, 1.5],
            yaw_rad: 0.0,
        };
        let mut hit = false;
        for _ in 0..4000 {
            let seen = sphere_seen_from(&pose, ball.0, ball.1);
            let command = blind.update(&pose, goal, seen.as_ref()).unwrap();
            integrate(&mut pose, &command.velocity);
            let gap = (0..3)
                .map(|a| (pose.origin[a] - ball.0[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            hit |= gap < ball.1 + 0.2;
        }
        assert!(hit);
    }

    #[test]
    fn obstacles_beside_or_below_the_corridor_are_flown_past() {
        let mut leader = LeaderController::new(LeaderConfig::default()).unwrap();
        let pose = HeadingFrame {
            origin: [0.0, 0.0, 1.5],
            yaw_rad: 0.0,
        };
        let goal = [20.0, 0.0, 1.5];
        // The walls of a passage 1.7 m wide, 0.85 m to each side, and a
        // barrier 0.7 m below: close, but not in the way.
        for beside in [[0.5, 0.85, 0.0], [0.5, -0.85, 0.0], [1.0, 0.0, -0.7]] {
            let command = leader
                .update(&pose, goal, Some(&Obstacle::point(beside)))
                .unwrap();
            assert_eq!(command.mode, LeaderMode::Position, "{beside:?}");
            assert!(command.velocity.vx_mps > 0.3);
        }
        // Inside the corridor it is avoided.
        let command = leader
            .update(&pose, goal, Some(&Obstacle::point([1.0, 0.5, 0.0])))
            .unwrap();
        assert_eq!(command.mode, LeaderMode::Avoidance);
        assert_eq!(command.velocity.vx_mps, 0.0);
    }

    #[test]
    fn avoidance_slides_without_turning_or_advancing_and_hands_back_with_hysteresis() {
        let mut leader = LeaderController::new(LeaderConfig::default()).unwrap();
        let pose = HeadingFrame {
            origin: [0.0, 0.0, 1.5],
            yaw_rad: 0.3,
        };
        let goal = [20.0, 0.0, 1.5];
        let at = |distance: f64| Obstacle::point([distance, 0.0, 0.0]);
        let command = leader.update(&pose, goal, Some(&at(2.3))).unwrap();
        assert_eq!(command.mode, LeaderMode::Position);
        assert!(command.velocity.vx_mps > 0.3 && command.velocity.vy_mps == 0.0);
        let command = leader.update(&pose, goal, Some(&at(2.0))).unwrap();
        assert_eq!(command.mode, LeaderMode::Avoidance);
        let v = command.velocity;
        assert_eq!((v.vx_mps, v.yaw_rate_radps), (0.0, 0.0));
        // Dead ahead and level: left, not up (Table 3's rules).
        assert!(v.vy_mps > 0.5 && v.vz_mps.abs() < 1e-12, "{v:?}");
        // Still avoiding at 2.3 m, released above 2.4 m.
        let mode = |leader: &mut LeaderController, d| {
            leader.update(&pose, goal, Some(&at(d))).unwrap().mode
        };
        assert_eq!(mode(&mut leader, 2.3), LeaderMode::Avoidance);
        assert_eq!(mode(&mut leader, 2.45), LeaderMode::Position);
        assert_eq!(mode(&mut leader, 2.3), LeaderMode::Position);
        let command = leader.update(&pose, goal, None).unwrap();
        assert_eq!(command.mode, LeaderMode::Position);
    }

    #[test]
    fn bad_inputs_and_configurations_are_rejected() {
        let mut leader = LeaderController::new(LeaderConfig::default()).unwrap();
        let pose = HeadingFrame::default();
        assert_eq!(
            leader.update(&pose, [f64::NAN, 0.0, 0.0], None),
            Err(InputError::NonFinite)
        );
        let lost = Obstacle::point([1.0, f64::NAN, 0.0]);
        assert_eq!(
            leader.update(&pose, [5.0, 0.0, 0.0], Some(&lost)),
            Err(InputError::NonFinite)
        );
        let reject = |config| LeaderController::new(config).unwrap_err().field;
        let base = LeaderConfig::default();
        assert_eq!(
            reject(LeaderConfig {
                goal_tolerance_m: 0.0,
                ..base
            }),
            "goal_tolerance_m"
        );
        assert_eq!(
            reject(LeaderConfig {
                avoidance_threshold_m: 2.4,
                ..base
            }),
            "release_margin_m"
        );
    }
}
