//! The QBot 2e's follow-or-avoid behaviour (uav-ugv-leader-follower §3.1, §3.5,
//! §4.2): drive straight at the target (the drone's x-y, or a fixed goal); when
//! the forward rangers find an obstacle, mark it, plan around it with the
//! wavefront of [`crate::wavefront`], and drive the path.
//!
//! `Paper` (§3.5.2 as built):
//!
//! ```text
//! from                   when                                   then
//! FollowTarget           a ranger < 0.3 m, target not reached   plan → AvoidObstacle | NoPath
//! AvoidObstacle          path end or target reached             FollowTarget
//! AvoidObstacle, NoPath  new marks                              plan → AvoidObstacle | NoPath
//! NoPath                 target reached                         FollowTarget
//! ```
//!
//! `Corrected` (it decides on the map, not on the trigger; "line" is the straight
//! segment to the target, "free" crossing only free cells):
//!
//! ```text
//! from                     when                                        then
//! any                      target reached                              FollowTarget (stopped)
//! FollowTarget             line not free                               plan → AvoidObstacle | NoPath
//! AvoidObstacle            new marks on the path ahead, or the target  plan
//!                          moved a cell's width
//! AvoidObstacle            path end short of the target's cell         Waiting
//! AvoidObstacle            path end                                    FollowTarget
//! Waiting, NoPath          new marks, or the target moved              plan
//! AvoidObstacle, Waiting,  line free, target within the mapping range  FollowTarget
//!   NoPath                 line free, farther                          Aligning
//! Aligning                 has looked 30° to each side, then faces it  FollowTarget
//! Aligning                 line not free                               plan
//! ```
//!
//! A reading triggers when strictly below the distance ("closer than 0.3 m",
//! §3.5.2); `None` (no echo) never does. In `NoPath` and `Waiting` the robot
//! stops; in `Aligning` it turns in place.
//!
//! The paper gives no path-tracking law (the commander "receives these data in
//! the form of angular and linear speeds"), so [`PurePursuit`] turns the path
//! into (v, ω): pure pursuit on the path's cell centres, turning in place when
//! the aim point is far off the heading, with speed, yaw-rate and acceleration
//! limits that keep the commanded curvature.
//!
//! **Variants** ([`AvoidanceVariant`]). `Paper` marks the 60 cm wall on every
//! tick a ranger is triggered, plans strictly and avoids until it reaches the
//! path's end. Chapter 4 reports where that fails: a robot still decelerating
//! keeps marking a new row 30 cm ahead of itself and builds a wall "several
//! decimeters thick" that closed a 4 dm corridor (Table 4.1, test 3, limitation
//! 1); obstacles are "recognized only right in front of the sensors"
//! (limitation 2); paths hug the marks (limitation 3); a robot that sped up
//! after a stop hit the obstacle (Fig. 4.9). `Corrected` changes:
//!
//! * every echo closer than [`UgvAvoidanceConfig::mapping_range_m`] (0.6 m) is
//!   marked where it is, on its ranger's axis at the measured range
//!   ([`WavefrontPlanner::mark_ranged_detection`]): a decelerating robot
//!   re-marks the same wall instead of thickening it, and obstacles go on the
//!   map before they are 30 cm away, as §4.2 itself proposes ("program the
//!   sensors to detect obstacles at both long and short distances", which the
//!   Raspberry Pi could not process). The 0.3 m trigger keeps one role: a
//!   speed cap;
//! * marks are inflated by the robot's radius in every direction;
//! * planning leads a start out of the inflation and ends at the free cell
//!   nearest the target that can be reached ([`WavefrontPlanner::plan_relaxed`]):
//!   when the drone flies over a box the robot waits beside it (`Waiting`)
//!   instead of stopping with "no path" wherever it is;
//! * it drives straight while the map leaves the line free, so a ranger reading
//!   an obstacle beside the line does not hold it in avoidance; a path is kept
//!   until new marks block the part still ahead or the target moves by a cell's
//!   width, so marks found while turning onto a detour do not flip it to the
//!   other side of the obstacle, and a hovering drone's x-y on a cell boundary
//!   does not re-plan every tick;
//! * it leaves a detour (or a wait) for a line longer than the mapping range only
//!   after turning in place to look 30° to either side of the target and then
//!   facing it (`Aligning`). The two rangers are 20 cm apart with 15° cones on a
//!   35 cm robot, so what lies just beside its front is never seen, and an arc
//!   onto the line sweeps the robot's side over it: the unseen end of the
//!   obstacle just passed. Nearer targets are driven to at once: there the
//!   look-around would hold the robot turning right where the mission server
//!   measures its 0.25 m release distance.
//!
//! Its preset ([`UgvAvoidanceConfig::corrected`]) also caps the speed while a
//! ranger is triggered and limits the acceleration. It fails safe rather than
//! squeezing through: on the 0.1 m grid with 17.5 cm clearance a gap under
//! 0.5 m between marks is closed, so a 4 dm corridor like test 3's is not
//! taken: the robot goes around when there is a way, and otherwise waits at the
//! nearest reachable cell, stopped, not in a collision.

use nalgebra::Point2;

use crate::wavefront::{
    ParamError, PlanError, Pose2, WavefrontConfig, WavefrontPlanner, non_negative, positive,
};
use crate::{InputError, wrap_angle};

/// A differential-drive command (eq. 3.5): linear speed and yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveCommand {
    pub v_mps: f64,
    pub omega_radps: f64,
}

impl DriveCommand {
    pub const STOP: Self = Self {
        v_mps: 0.0,
        omega_radps: 0.0,
    };
}

/// Configuration of a [`PurePursuit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PurePursuitConfig {
    /// Look-ahead distance [m]; 0.3, three cells, smooths the 4-connected staircase.
    pub lookahead_m: f64,
    /// Top linear speed [m/s]; 0.5 (the QBot 2e's is 0.7).
    pub max_speed_mps: f64,
    /// Top yaw rate [rad/s]; 2.0.
    pub max_yaw_rate_radps: f64,
    /// Largest speed increase per second [m/s²], > 0, may be infinite; braking
    /// is never limited. Infinite by default (the paper's robot).
    pub max_accel_mps2: f64,
    /// Heading error beyond which the robot turns in place [rad]; 60°.
    pub turn_in_place_rad: f64,
    /// Yaw rate per radian of heading error while turning in place [1/s]; 2.5.
    pub heading_gain_per_s: f64,
    /// Remaining distance below which the speed falls linearly to 0 [m]; 0.4.
    pub slowdown_distance_m: f64,
    /// Distance to the end at which it counts as reached [m]; 0.05.
    pub goal_tolerance_m: f64,
}

impl Default for PurePursuitConfig {
    fn default() -> Self {
        Self {
            lookahead_m: 0.3,
            max_speed_mps: 0.5,
            max_yaw_rate_radps: 2.0,
            max_accel_mps2: f64::INFINITY,
            turn_in_place_rad: 60f64.to_radians(),
            heading_gain_per_s: 2.5,
            slowdown_distance_m: 0.4,
            goal_tolerance_m: 0.05,
        }
    }
}

impl PurePursuitConfig {
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("lookahead_m", self.lookahead_m)?;
        positive("max_speed_mps", self.max_speed_mps)?;
        positive("max_yaw_rate_radps", self.max_yaw_rate_radps)?;
        if self.max_accel_mps2.is_nan() || self.max_accel_mps2 <= 0.0 {
            return Err(ParamError::new(
                "max_accel_mps2",
                self.max_accel_mps2,
                "> 0 (may be infinite)",
            ));
        }
        if !(self.turn_in_place_rad > 0.0 && self.turn_in_place_rad <= std::f64::consts::PI) {
            return Err(ParamError::new(
                "turn_in_place_rad",
                self.turn_in_place_rad,
                "in (0, π]",
            ));
        }
        positive("heading_gain_per_s", self.heading_gain_per_s)?;
        non_negative("slowdown_distance_m", self.slowdown_distance_m)?;
        positive("goal_tolerance_m", self.goal_tolerance_m)
    }
}

/// A [`PurePursuit`] step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowOutput {
    pub command: DriveCommand,
    /// Within the goal tolerance of the path's end: the command is [`DriveCommand::STOP`].
    pub reached: bool,
    /// The point steered at.
    pub aim: Point2<f64>,
}

/// A rejected [`PurePursuit::follow_path`] step.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FollowError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("empty path")]
    EmptyPath,
}

/// Pure pursuit for a differential-drive robot; see the [module documentation](self).
///
/// Per step: move on to the nearest segment a little ahead, intersect the
/// look-ahead circle with the path beyond the robot's projection (the next
/// vertex when the robot is farther off than the look-ahead, the end when it
/// is nearer), then steer on the arc `κ = 2·sin α / ℓ` to it. Progress only moves forward; call
/// [`restart`](Self::restart) for a new path.
#[derive(Debug, Clone)]
pub struct PurePursuit {
    config: PurePursuitConfig,
    /// Index of the path segment the robot is on.
    progress: usize,
    last_v_mps: f64,
    speed_limit_mps: f64,
}

impl PurePursuit {
    pub fn new(config: PurePursuitConfig) -> Result<Self, ParamError> {
        config.validate()?;
        Ok(Self {
            config,
            progress: 0,
            last_v_mps: 0.0,
            speed_limit_mps: f64::INFINITY,
        })
    }

    pub fn config(&self) -> &PurePursuitConfig {
        &self.config
    }

    /// Follows a new path from its beginning.
    pub fn restart(&mut self) {
        self.progress = 0;
    }

    /// [`restart`](Self::restart), and the robot counts as standing still for
    /// the acceleration limit.
    pub fn reset(&mut self) {
        self.progress = 0;
        self.last_v_mps = 0.0;
    }

    /// An extra cap on the speed until changed (`f64::INFINITY` lifts it; NaN
    /// or negative stop the robot).
    pub fn set_speed_limit(&mut self, limit_mps: f64) {
        self.speed_limit_mps = limit_mps.max(0.0);
    }

    /// Index of the path segment the robot is on.
    pub fn progress(&self) -> usize {
        self.progress
    }

    /// One step along `path` (world points, at least one).
    pub fn follow_path(
        &mut self,
        pose: Pose2,
        path: &[Point2<f64>],
        dt_s: f64,
    ) -> Result<FollowOutput, FollowError> {
        check(pose, &[], dt_s)?;
        let (&end, n) = match path {
            [] => return Err(FollowError::EmptyPath),
            [only] => return Ok(self.go_to(pose, *only, dt_s)?),
            [.., last] => (last, path.len()),
        };
        let position = pose.position();
        self.progress = self.advance(path, position);
        let (a, b) = (path[self.progress], path[self.progress + 1]);
        let t = segment_param(a, b, position);
        let projection = a + (b - a) * t.clamp(0.0, 1.0);
        if self.progress == n - 2 && (end - position).norm() < self.config.goal_tolerance_m {
            return Ok(self.stop(end));
        }
        let remaining = (b - projection).norm()
            + path[self.progress + 1..]
                .windows(2)
                .map(|w| (w[1] - w[0]).norm())
                .sum::<f64>();
        let aim = self.aim_point(position, projection, &path[self.progress + 1..]);
        Ok(self.steer(pose, aim, remaining, dt_s))
    }

    /// The segment the robot is on: of the current one and those starting
    /// within one look-ahead of path length after it, the nearest to the robot
    /// (ties to the later). Never backwards, and never farther ahead than the
    /// look-ahead, so a path that doubles back past an obstacle is not cut short.
    fn advance(&self, path: &[Point2<f64>], position: Point2<f64>) -> usize {
        let last = path.len() - 2;
        let from = self.progress.min(last);
        let mut best = (segment_distance(path[from], path[from + 1], position), from);
        let mut ahead = 0.0;
        for i in from + 1..=last {
            ahead += (path[i] - path[i - 1]).norm();
            if ahead > self.config.lookahead_m {
                break;
            }
            let d = segment_distance(path[i], path[i + 1], position);
            if d <= best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// One step straight at a point (the look-ahead is the point itself).
    pub fn go_to(
        &mut self,
        pose: Pose2,
        target: Point2<f64>,
        dt_s: f64,
    ) -> Result<FollowOutput, InputError> {
        check(pose, &[target.x, target.y], dt_s)?;
        let distance = (target - pose.position()).norm();
        if distance < self.config.goal_tolerance_m {
            return Ok(self.stop(target));
        }
        Ok(self.steer(pose, target, distance, dt_s))
    }

    /// Turns in place toward a heading [rad], with the heading gain and yaw-rate
    /// limit of turning in place; the robot counts as standing still afterwards.
    pub fn turn_toward(&mut self, pose: Pose2, heading_rad: f64) -> DriveCommand {
        self.last_v_mps = 0.0;
        self.turn_in_place(wrap_angle(heading_rad - pose.yaw))
    }

    fn turn_in_place(&self, heading_error_rad: f64) -> DriveCommand {
        let c = &self.config;
        DriveCommand {
            v_mps: 0.0,
            omega_radps: (c.heading_gain_per_s * heading_error_rad)
                .clamp(-c.max_yaw_rate_radps, c.max_yaw_rate_radps),
        }
    }

    fn stop(&mut self, aim: Point2<f64>) -> FollowOutput {
        self.last_v_mps = 0.0;
        FollowOutput {
            command: DriveCommand::STOP,
            reached: true,
            aim,
        }
    }

    /// The first crossing of the look-ahead circle with the path from
    /// `projection` through `ahead` (the remaining vertices).
    fn aim_point(
        &self,
        position: Point2<f64>,
        projection: Point2<f64>,
        ahead: &[Point2<f64>],
    ) -> Point2<f64> {
        let radius = self.config.lookahead_m;
        let mut from = projection;
        for &to in ahead {
            if (to - position).norm() >= radius {
                // |from + s·(to − from) − position| = radius, the larger root.
                let d = to - from;
                let f = from - position;
                let (qa, qb, qc) = (d.dot(&d), 2.0 * f.dot(&d), f.dot(&f) - radius * radius);
                let discriminant = qb * qb - 4.0 * qa * qc;
                if qa > 0.0 && discriminant >= 0.0 {
                    let s = (-qb + discriminant.sqrt()) / (2.0 * qa);
                    if (0.0..=1.0).contains(&s) {
                        return from + d * s;
                    }
                }
                return to;
            }
            from = to;
        }
        *ahead.last().unwrap_or(&projection)
    }

    fn steer(
        &mut self,
        pose: Pose2,
        aim: Point2<f64>,
        remaining_m: f64,
        dt_s: f64,
    ) -> FollowOutput {
        let c = &self.config;
        let to_aim = aim - pose.position();
        let distance = to_aim.norm();
        let alpha = wrap_angle(to_aim.y.atan2(to_aim.x) - pose.yaw);
        let command = if alpha.abs() > c.turn_in_place_rad || distance < 1e-9 {
            self.turn_in_place(alpha)
        } else {
            let curvature = 2.0 * alpha.sin() / distance;
            let slowdown = if c.slowdown_distance_m > 0.0 {
                (remaining_m / c.slowdown_distance_m).min(1.0)
            } else {
                1.0
            };
            let v = (c.max_speed_mps * slowdown)
                .min(self.speed_limit_mps)
                .min(self.last_v_mps + c.max_accel_mps2 * dt_s)
                .min(c.max_yaw_rate_radps / curvature.abs());
            DriveCommand {
                v_mps: v,
                omega_radps: v * curvature,
            }
        };
        self.last_v_mps = command.v_mps;
        FollowOutput {
            command,
            reached: false,
            aim,
        }
    }
}

/// Parameter of the projection of `p` on the line `a`–`b` (unclamped; 1 for a
/// degenerate segment, so it is skipped).
fn segment_param(a: Point2<f64>, b: Point2<f64>, p: Point2<f64>) -> f64 {
    let d = b - a;
    let length_sq = d.dot(&d);
    if length_sq > 0.0 {
        (p - a).dot(&d) / length_sq
    } else {
        1.0
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(a: Point2<f64>, b: Point2<f64>, p: Point2<f64>) -> f64 {
    let t = segment_param(a, b, p).clamp(0.0, 1.0);
    (a + (b - a) * t - p).norm()
}

fn check(pose: Pose2, values: &[f64], dt_s: f64) -> Result<(), InputError> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(InputError::InvalidTimeStep(dt_s));
    }
    if !pose.is_finite() || values.iter().any(|v| !v.is_finite()) {
        return Err(InputError::NonFinite);
    }
    Ok(())
}

/// How many headings [`UgvMode::Aligning`] turns to: each side, then the target.
const LOOK_HEADINGS: usize = 3;

/// Which avoidance behaviour; see the [module documentation](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AvoidanceVariant {
    /// §3.5.2 as built, with the failures of §4.2.
    Paper,
    /// The paper's method with those failures fixed.
    Corrected,
}

/// Configuration of a [`UgvAvoidance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvAvoidanceConfig {
    pub variant: AvoidanceVariant,
    /// A ranger reading below this triggers avoidance [m]: 0.3 (§3.1, §3.5.1).
    pub trigger_distance_m: f64,
    /// Closer than this the target counts as reached and avoidance ends [m].
    pub target_reached_m: f64,
    /// Speed cap while a ranger is triggered [m/s], ≥ 0, may be infinite.
    pub triggered_speed_limit_mps: f64,
    /// Corrected variant: echoes closer than this are marked [m], > 0 (the paper
    /// marks on the trigger only); also the distance to the target within which
    /// a cleared line is driven without looking around first.
    pub mapping_range_m: f64,
    /// Corrected variant: a heading within this of the one turned to counts as
    /// reached while looking around [rad], in (0, π].
    pub aligned_rad: f64,
    /// Corrected variant: how far to either side of the target the robot looks
    /// before it leaves a detour for the line [rad], in [0, π].
    pub look_around_rad: f64,
    pub planner: WavefrontConfig,
    pub follower: PurePursuitConfig,
}

impl UgvAvoidanceConfig {
    /// §3.5 as built: the 60 cm wall, no inflation, no speed cap, unlimited
    /// acceleration.
    pub fn paper() -> Self {
        Self {
            variant: AvoidanceVariant::Paper,
            trigger_distance_m: 0.3,
            target_reached_m: 0.1,
            triggered_speed_limit_mps: f64::INFINITY,
            mapping_range_m: 0.3,
            aligned_rad: 10f64.to_radians(),
            look_around_rad: 30f64.to_radians(),
            planner: WavefrontConfig::paper(),
            follower: PurePursuitConfig::default(),
        }
    }

    /// [`AvoidanceVariant::Corrected`]: echoes closer than 0.6 m marked where
    /// they are and inflated by 17.5 cm, a look 30° to either side before leaving
    /// a detour, 0.15 m/s while triggered and 0.5 m/s² acceleration.
    pub fn corrected() -> Self {
        Self {
            variant: AvoidanceVariant::Corrected,
            triggered_speed_limit_mps: 0.15,
            mapping_range_m: 0.6,
            planner: WavefrontConfig::corrected(),
            follower: PurePursuitConfig {
                max_accel_mps2: 0.5,
                ..PurePursuitConfig::default()
            },
            ..Self::paper()
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        positive("trigger_distance_m", self.trigger_distance_m)?;
        positive("target_reached_m", self.target_reached_m)?;
        positive("mapping_range_m", self.mapping_range_m)?;
        if !(self.aligned_rad > 0.0 && self.aligned_rad <= std::f64::consts::PI) {
            return Err(ParamError::new(
                "aligned_rad",
                self.aligned_rad,
                "in (0, π]",
            ));
        }
        if !(0.0..=std::f64::consts::PI).contains(&self.look_around_rad) {
            return Err(ParamError::new(
                "look_around_rad",
                self.look_around_rad,
                "in [0, π]",
            ));
        }
        if self.triggered_speed_limit_mps.is_nan() || self.triggered_speed_limit_mps < 0.0 {
            return Err(ParamError::new(
                "triggered_speed_limit_mps",
                self.triggered_speed_limit_mps,
                "≥ 0 (may be infinite)",
            ));
        }
        self.planner.validate()?;
        self.follower.validate()
    }
}

/// What the UGV is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UgvMode {
    /// Driving straight at the target.
    #[default]
    FollowTarget,
    /// Driving the planned path around marked obstacles.
    AvoidObstacle,
    /// Stopped: the last plan failed (start or goal blocked, or unreachable).
    NoPath,
    /// Corrected variant: stopped at the end of a path to the free cell nearest
    /// a target that lies in an obstacle or out of reach (the drone above a
    /// box), until the target moves or the line to it clears.
    Waiting,
    /// Corrected variant: the line to the target has cleared after a detour or
    /// a wait; turning in place to face the target before driving it.
    Aligning,
}

/// A mode change, reported once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModeTransition {
    pub from: UgvMode,
    pub to: UgvMode,
}

/// One tick's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvInputs {
    pub pose: Pose2,
    /// Where to go: the drone's x, y.
    pub target: Point2<f64>,
    /// Left ranger reading [m]; `None` without an echo.
    pub left_range_m: Option<f64>,
    /// Right ranger reading [m]; `None` without an echo.
    pub right_range_m: Option<f64>,
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvUpdate {
    pub command: DriveCommand,
    pub mode: UgvMode,
    pub transition: Option<ModeTransition>,
    /// Whether a ranger read below the trigger distance.
    pub triggered: bool,
    /// Cells newly marked as obstacles this tick.
    pub new_obstacle_cells: usize,
    /// Whether a path was planned this tick.
    pub replanned: bool,
    /// Why this tick's plan failed.
    pub plan_error: Option<PlanError>,
}

/// The UGV's follow-or-avoid state machine; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct UgvAvoidance {
    config: UgvAvoidanceConfig,
    planner: WavefrontPlanner,
    pursuit: PurePursuit,
    mode: UgvMode,
    /// The target when the last plan was attempted.
    planned_target: Option<Point2<f64>>,
    /// While [`UgvMode::Aligning`]: how many of the look-around headings
    /// (target bearing ± [`UgvAvoidanceConfig::look_around_rad`], then the
    /// bearing) have been reached.
    looked: usize,
}

impl UgvAvoidance {
    pub fn new(config: UgvAvoidanceConfig) -> Result<Self, ParamError> {
        config.validate()?;
        Ok(Self {
            config,
            planner: WavefrontPlanner::new(config.planner)?,
            pursuit: PurePursuit::new(config.follower)?,
            mode: UgvMode::FollowTarget,
            planned_target: None,
            looked: 0,
        })
    }

    pub fn config(&self) -> &UgvAvoidanceConfig {
        &self.config
    }

    pub fn mode(&self) -> UgvMode {
        self.mode
    }

    /// The map of marked obstacles and the last path.
    pub fn planner(&self) -> &WavefrontPlanner {
        &self.planner
    }

    /// Forgets every obstacle and returns to following.
    pub fn reset(&mut self) {
        self.planner.clear_obstacles();
        self.pursuit.reset();
        self.mode = UgvMode::FollowTarget;
        self.planned_target = None;
        self.looked = 0;
    }

    /// One tick. Invalid inputs change nothing.
    pub fn update(&mut self, inputs: &UgvInputs, dt_s: f64) -> Result<UgvUpdate, InputError> {
        let UgvInputs {
            pose,
            target,
            left_range_m,
            right_range_m,
        } = *inputs;
        check(pose, &[target.x, target.y], dt_s)?;
        let ranges = [left_range_m, right_range_m];
        if ranges.iter().flatten().any(|range| !range.is_finite()) {
            return Err(InputError::NonFinite);
        }
        let corrected = self.config.variant == AvoidanceVariant::Corrected;
        let [left, right] =
            ranges.map(|range| range.is_some_and(|r| r < self.config.trigger_distance_m));
        let triggered = left || right;
        let position = pose.position();

        // The paper marks a fixed row 30 cm ahead on every trigger (§3.5.2); the
        // corrected variant marks where each ranger's echo is.
        let new_obstacle_cells = if corrected {
            let mapped = |range: Option<f64>| range.filter(|&r| r < self.config.mapping_range_m);
            self.planner
                .mark_ranged_detection(pose, mapped(left_range_m), mapped(right_range_m))
        } else if triggered {
            self.planner.mark_sensor_detection(pose, left, right)
        } else {
            0
        };

        let from = self.mode;
        let goal_cell = self.planner.cell_of(target);
        let near_target = (target - position).norm() < self.config.target_reached_m;
        let replan = if corrected {
            self.corrected_transition(pose, target, new_obstacle_cells)
        } else {
            self.paper_transition(triggered, near_target, new_obstacle_cells)
        };
        let mut plan_error = None;
        if replan {
            self.planned_target = Some(target);
            let result = if corrected {
                self.planner.plan_relaxed(position, target)
            } else {
                self.planner.plan(position, target)
            };
            match result {
                Ok(_) => {
                    self.mode = UgvMode::AvoidObstacle;
                    self.pursuit.restart();
                }
                Err(error) => {
                    self.mode = UgvMode::NoPath;
                    plan_error = Some(error);
                }
            }
        }

        self.pursuit.set_speed_limit(if triggered {
            self.config.triggered_speed_limit_mps
        } else {
            f64::INFINITY
        });
        if self.mode == UgvMode::AvoidObstacle {
            match self.pursuit.follow_path(pose, self.planner.path(), dt_s) {
                Ok(out) if !out.reached => {
                    return Ok(self.finish(
                        from,
                        out.command,
                        triggered,
                        new_obstacle_cells,
                        replan,
                    ));
                }
                // The path's end: the corrected variant waits there if it stands
                // for a target it cannot reach; otherwise follow the target again.
                Ok(_) | Err(FollowError::EmptyPath) => {
                    let short = self.planner.path_cells().last().copied() != goal_cell;
                    self.mode = if corrected && short && !near_target {
                        UgvMode::Waiting
                    } else {
                        UgvMode::FollowTarget
                    };
                }
                Err(FollowError::Input(error)) => return Err(error),
            }
        }
        let command = match self.mode {
            UgvMode::FollowTarget if !near_target => {
                self.pursuit.go_to(pose, target, dt_s)?.command
            }
            UgvMode::Aligning => {
                let to_target = target - position;
                let heading = self.look_heading(to_target.y.atan2(to_target.x));
                self.pursuit.turn_toward(pose, heading)
            }
            _ => {
                self.pursuit.reset();
                DriveCommand::STOP
            }
        };
        let mut update = self.finish(from, command, triggered, new_obstacle_cells, replan);
        update.plan_error = plan_error;
        Ok(update)
    }

    /// §3.5.2 as built: a trigger while following plans; avoidance lasts until
    /// the path's end or the target, re-planning on new marks. Returns whether
    /// to plan.
    fn paper_transition(
        &mut self,
        triggered: bool,
        near_target: bool,
        new_obstacle_cells: usize,
    ) -> bool {
        match self.mode {
            UgvMode::FollowTarget => triggered && !near_target,
            UgvMode::AvoidObstacle | UgvMode::NoPath | UgvMode::Waiting | UgvMode::Aligning => {
                if near_target {
                    self.mode = UgvMode::FollowTarget;
                    false
                } else {
                    new_obstacle_cells > 0
                }
            }
        }
    }

    /// The corrected variant's transitions (see the [module documentation](self)).
    /// Returns whether to plan.
    fn corrected_transition(
        &mut self,
        pose: Pose2,
        target: Point2<f64>,
        new_obstacle_cells: usize,
    ) -> bool {
        let position = pose.position();
        let to_target = target - position;
        let distance = to_target.norm();
        if distance < self.config.target_reached_m {
            self.mode = UgvMode::FollowTarget;
            return false;
        }
        if self.planner.segment_is_free(position, target) {
            if self.mode == UgvMode::FollowTarget || distance <= self.config.mapping_range_m {
                self.mode = UgvMode::FollowTarget;
                return false;
            }
            if self.mode != UgvMode::Aligning {
                self.mode = UgvMode::Aligning;
                self.looked = 0;
            }
            let heading = self.look_heading(to_target.y.atan2(to_target.x));
            if wrap_angle(heading - pose.yaw).abs() <= self.config.aligned_rad {
                self.looked += 1;
            }
            if self.looked == LOOK_HEADINGS {
                self.mode = UgvMode::FollowTarget;
            }
            return false;
        }
        // A cell's width, not a change of cell: a hovering drone's x-y on a cell
        // boundary would otherwise re-plan (and maybe flip the detour) each tick.
        let target_moved = self
            .planned_target
            .is_none_or(|p| (target - p).norm() >= self.planner.config().cell_size_m);
        match self.mode {
            UgvMode::FollowTarget | UgvMode::Aligning => true,
            UgvMode::AvoidObstacle => {
                target_moved
                    || (new_obstacle_cells > 0
                        && self.planner.path_blocked_from(self.pursuit.progress() + 1))
            }
            UgvMode::Waiting | UgvMode::NoPath => target_moved || new_obstacle_cells > 0,
        }
    }

    /// The heading the look-around turns to next, for a target at `bearing`:
    /// one side, the other, then the target.
    fn look_heading(&self, bearing: f64) -> f64 {
        let look = self.config.look_around_rad;
        match self.looked {
            0 => bearing + look,
            1 => bearing - look,
            _ => bearing,
        }
    }

    fn finish(
        &self,
        from: UgvMode,
        command: DriveCommand,
        triggered: bool,
        new_obstacle_cells: usize,
        replanned: bool,
    ) -> UgvUpdate {
        UgvUpdate {
            command,
            mode: self.mode,
            transition: (from != self.mode).then_some(ModeTransition {
                from,
                to: self.mode,
            }),
            triggered,
            new_obstacle_cells,
            replanned: replanned && self.mode != UgvMode::NoPath,
            plan_error: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wavefront::{CellState, GridCell};

    const DT: f64 = 0.01;

    /// The unicycle of eq. 3.5, integrated along the arc.
    fn unicycle(pose: Pose2, command: DriveCommand, dt: f64) -> Pose2 {
        let mid = pose.yaw + 0.5 * command.omega_radps * dt;
        Pose2::new(
            pose.x + command.v_mps * dt * mid.cos(),
            pose.y + command.v_mps * dt * mid.sin(),
            wrap_angle(pose.yaw + command.omega_radps * dt),
        )
    }

    /// Corners joined by points `spacing` apart, like a planner's cell centres.
    fn polyline(corners: &[(f64, f64)], spacing: f64) -> Vec<Point2<f64>> {
        let mut points = vec![Point2::new(corners[0].0, corners[0].1)];
        for pair in corners.windows(2) {
            let (a, b) = (
                Point2::new(pair[0].0, pair[0].1),
                Point2::new(pair[1].0, pair[1].1),
            );
            let steps = ((b - a).norm() / spacing).round() as usize;
            points.extend((1..=steps).map(|k| a + (b - a) * (k as f64 / steps as f64)));
        }
        points
    }

    fn distance_to_path(p: Point2<f64>, path: &[Point2<f64>]) -> f64 {
        path.windows(2)
            .map(|w| {
                let t = segment_param(w[0], w[1], p).clamp(0.0, 1.0);
                (w[0] + (w[1] - w[0]) * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Follows `path` from `start` for at most `seconds`; returns the poses and
    /// whether the end was reached.
    fn drive(
        config: PurePursuitConfig,
        path: &[Point2<f64>],
        start: Pose2,
        seconds: f64,
    ) -> (Vec<Pose2>, bool) {
        let mut pursuit = PurePursuit::new(config).unwrap();
        let mut pose = start;
        let mut trace = vec![pose];
        for _ in 0..(seconds / DT) as usize {
            let out = pursuit.follow_path(pose, path, DT).unwrap();
            let c = out.command;
            assert!(
                c.v_mps >= 0.0 && c.v_mps <= config.max_speed_mps + 1e-12,
                "{c:?}"
            );
            assert!(
                c.omega_radps.abs() <= config.max_yaw_rate_radps + 1e-12,
                "{c:?}"
            );
            if out.reached {
                return (trace, true);
            }
            pose = unicycle(pose, c, DT);
            trace.push(pose);
        }
        (trace, false)
    }

    #[test]
    fn pursuit_converges_on_a_straight_path() {
        let path = polyline(&[(-2.0, 0.0), (2.0, 0.0)], 0.1);
        let start = Pose2::new(-2.0, 0.3, -0.4);
        let (trace, reached) = drive(PurePursuitConfig::default(), &path, start, 20.0);
        assert!(reached);
        let end = trace.last().unwrap();
        assert!(
            (end.position() - Point2::new(2.0, 0.0)).norm() < 0.05,
            "{end:?}"
        );
        for pose in trace.iter().filter(|p| p.x > -1.0) {
            assert!(pose.y.abs() < 0.02, "not converged: {pose:?}");
        }
        // About 4 m at 0.5 m/s, plus the slowdown.
        assert!(
            (trace.len() as f64) * DT < 11.0,
            "{} s",
            trace.len() as f64 * DT
        );
    }

    #[test]
    fn pursuit_converges_on_an_l_shaped_path() {
        let path = polyline(&[(-1.5, -1.0), (1.0, -1.0), (1.0, 1.5)], 0.1);
        let (trace, reached) = drive(
            PurePursuitConfig::default(),
            &path,
            Pose2::new(-1.5, -1.0, 0.0),
            20.0,
        );
        assert!(reached);
        let worst = trace
            .iter()
            .map(|p| distance_to_path(p.position(), &path))
            .fold(0.0, f64::max);
        // The corner is cut by a fraction of the 0.3 m look-ahead, no more.
        assert!(worst < 0.1, "{worst} m off the path");
        let end = trace.last().unwrap();
        assert!((end.position() - Point2::new(1.0, 1.5)).norm() < 0.05);
        // Back on the second leg within 1.2 m of the corner.
        for pose in trace.iter().filter(|p| p.y > 0.2) {
            assert!((pose.x - 1.0).abs() < 0.005, "{pose:?}");
        }
    }

    #[test]
    fn pursuit_turns_in_place_towards_an_aim_behind() {
        let mut pursuit = PurePursuit::new(PurePursuitConfig::default()).unwrap();
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let behind_left = pursuit.go_to(pose, Point2::new(-1.0, 0.5), DT).unwrap();
        assert_eq!(behind_left.command.v_mps, 0.0);
        assert_eq!(behind_left.command.omega_radps, 2.0);
        let right = pursuit.go_to(pose, Point2::new(0.1, -1.0), DT).unwrap();
        assert_eq!(right.command.v_mps, 0.0);
        assert!(right.command.omega_radps < 0.0);
        let reached = pursuit.go_to(pose, Point2::new(0.01, 0.0), DT).unwrap();
        assert!(reached.reached);
        assert_eq!(reached.command, DriveCommand::STOP);
    }

    #[test]
    fn pursuit_limits_keep_the_curvature() {
        let config = PurePursuitConfig {
            max_accel_mps2: 0.5,
            ..PurePursuitConfig::default()
        };
        let mut pursuit = PurePursuit::new(config).unwrap();
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let aim = Point2::new(2.0, 0.4);
        // From standstill the speed ramps at 0.5 m/s².
        for k in 1..=10 {
            let c = pursuit.go_to(pose, aim, DT).unwrap().command;
            assert!((c.v_mps - 0.5 * DT * k as f64).abs() < 1e-12, "{k}: {c:?}");
        }
        let curvature = |c: DriveCommand| c.omega_radps / c.v_mps;
        let mut free = PurePursuit::new(PurePursuitConfig::default()).unwrap();
        let unlimited = free.go_to(pose, aim, DT).unwrap().command;
        free.set_speed_limit(0.1);
        let limited = free.go_to(pose, aim, DT).unwrap().command;
        assert_eq!(limited.v_mps, 0.1);
        assert!((curvature(limited) - curvature(unlimited)).abs() < 1e-12);
        // A sharp arc is slowed to the yaw-rate limit, on the same arc.
        let mut sharp = PurePursuit::new(PurePursuitConfig {
            slowdown_distance_m: 0.0,
            ..PurePursuitConfig::default()
        })
        .unwrap();
        let sharp = sharp
            .go_to(pose, Point2::new(0.2, 0.2), DT)
            .unwrap()
            .command;
        assert!((sharp.omega_radps - 2.0).abs() < 1e-12);
        assert!((curvature(sharp) - 2.0 * (PI_4).sin() / 0.08f64.sqrt()).abs() < 1e-9);
    }

    const PI_4: f64 = std::f64::consts::FRAC_PI_4;

    #[test]
    fn pursuit_rejects_bad_inputs_and_configs() {
        let mut pursuit = PurePursuit::new(PurePursuitConfig::default()).unwrap();
        let pose = Pose2::default();
        assert_eq!(
            pursuit.follow_path(pose, &[], DT),
            Err(FollowError::EmptyPath)
        );
        assert_eq!(
            pursuit.follow_path(pose, &[Point2::new(1.0, 0.0)], 0.0),
            Err(FollowError::Input(InputError::InvalidTimeStep(0.0)))
        );
        let nan = Pose2::new(f64::NAN, 0.0, 0.0);
        assert_eq!(
            pursuit.go_to(nan, Point2::new(1.0, 0.0), DT),
            Err(InputError::NonFinite)
        );
        let bad = |change: fn(&mut PurePursuitConfig)| {
            let mut config = PurePursuitConfig::default();
            change(&mut config);
            PurePursuit::new(config).unwrap_err().field
        };
        assert_eq!(bad(|c| c.lookahead_m = 0.0), "lookahead_m");
        assert_eq!(bad(|c| c.max_accel_mps2 = f64::NAN), "max_accel_mps2");
        assert_eq!(bad(|c| c.turn_in_place_rad = 4.0), "turn_in_place_rad");
        let mut config = UgvAvoidanceConfig::corrected();
        config.planner.cols = 0;
        assert_eq!(UgvAvoidance::new(config).unwrap_err().field, "cols");
        config = UgvAvoidanceConfig::paper();
        config.triggered_speed_limit_mps = -1.0;
        assert_eq!(
            UgvAvoidance::new(config).unwrap_err().field,
            "triggered_speed_limit_mps"
        );
    }

    fn inputs(pose: Pose2, left: Option<f64>, right: Option<f64>) -> UgvInputs {
        UgvInputs {
            pose,
            target: Point2::new(1.0, 0.0),
            left_range_m: left,
            right_range_m: right,
        }
    }

    #[test]
    fn paper_avoidance_triggers_below_0_3_m() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::paper()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        for quiet in [None, Some(0.3), Some(4.0)] {
            let update = ugv.update(&inputs(pose, quiet, quiet), DT).unwrap();
            assert_eq!(update.mode, UgvMode::FollowTarget);
            assert!(!update.triggered && update.transition.is_none());
            assert!(update.command.v_mps > 0.0);
            assert!(
                update.command.omega_radps.abs() < 1e-9,
                "straight at the target"
            );
        }
        assert_eq!(ugv.planner().obstacle_cell_count(), 0);
        let update = ugv.update(&inputs(pose, Some(0.2999), None), DT).unwrap();
        assert_eq!(update.mode, UgvMode::AvoidObstacle);
        assert_eq!(
            update.transition,
            Some(ModeTransition {
                from: UgvMode::FollowTarget,
                to: UgvMode::AvoidObstacle
            })
        );
        assert!(update.triggered && update.replanned);
        // The left third of the 60 cm wall, 30 cm ahead of the front.
        assert_eq!(update.new_obstacle_cells, 3);
        let planner = ugv.planner();
        assert!(planner.path_cells().iter().all(|&c| planner.is_free(c)));
        // The robot's centreline is a cell boundary: the left marks start at
        // its own row, so the path leaves to the right.
        assert!(planner.path().iter().any(|p| p.y < 0.0));
        assert!(planner.path().iter().all(|p| p.y < 0.05 + 1e-9));
    }

    #[test]
    fn corrected_avoidance_maps_echoes_within_0_6_m_and_caps_the_speed_below_0_3_m() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::corrected()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        for far in [None, Some(0.6), Some(4.0)] {
            let update = ugv.update(&inputs(pose, far, far), DT).unwrap();
            assert_eq!(update.mode, UgvMode::FollowTarget);
            assert_eq!(update.new_obstacle_cells, 0);
            assert!(update.command.v_mps > 0.0);
        }
        // An echo 0.45 m ahead of the left ranger: one mark where it is (0.1 m
        // left of the centreline, 0.625 m ahead of the centre), and the line to
        // the target, inside its inflation, is blocked: a detour, not triggered.
        let update = ugv.update(&inputs(pose, Some(0.45), None), DT).unwrap();
        assert!(!update.triggered);
        assert_eq!(update.new_obstacle_cells, 1);
        let planner = ugv.planner();
        let mark = planner.cell_of(Point2::new(-1.0 + 0.625, 0.1)).unwrap();
        assert_eq!(planner.cell_state(mark), Some(CellState::Obstacle));
        assert_eq!(update.mode, UgvMode::AvoidObstacle);
        assert!(update.replanned);
        assert!(
            planner.path().iter().any(|p| p.y < -0.1),
            "right of the mark"
        );
        let free = ugv.update(&inputs(pose, Some(0.45), None), DT).unwrap();
        assert!(!free.replanned && free.new_obstacle_cells == 0, "{free:?}");
        let fast = free.command.v_mps;
        // The same echo read closer than 0.3 m triggers: marked again where it
        // is (no new cell), and the speed is capped.
        let closer = Pose2::new(-0.84, 0.0, 0.0);
        let triggered = ugv.update(&inputs(closer, Some(0.285), None), DT).unwrap();
        assert!(triggered.triggered && triggered.new_obstacle_cells == 0);
        assert!(
            triggered.command.v_mps <= 0.15 && fast <= 0.15,
            "{triggered:?}"
        );
    }

    #[test]
    fn paper_avoidance_lasts_until_the_path_ends_or_the_target_is_reached() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::paper()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        ugv.update(&inputs(pose, Some(0.2), Some(0.2)), DT).unwrap();
        assert_eq!(ugv.mode(), UgvMode::AvoidObstacle);
        // Past the wall with a clear line to the target: the paper keeps avoiding.
        let beside = Pose2::new(-0.5, 0.8, 0.0);
        let update = ugv.update(&inputs(beside, None, None), DT).unwrap();
        assert_eq!(update.mode, UgvMode::AvoidObstacle);
        // At the target it follows again, and holds still.
        let there = Pose2::new(0.95, 0.0, 0.0);
        let update = ugv.update(&inputs(there, None, None), DT).unwrap();
        assert_eq!(
            (update.mode, update.command),
            (UgvMode::FollowTarget, DriveCommand::STOP)
        );
        assert_eq!(
            update.transition.map(|t| t.from),
            Some(UgvMode::AvoidObstacle)
        );
    }

    #[test]
    fn corrected_avoidance_looks_around_before_it_leaves_a_detour() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::corrected()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        ugv.update(&inputs(pose, Some(0.2), Some(0.2)), DT).unwrap();
        assert_eq!(ugv.mode(), UgvMode::AvoidObstacle);
        // Past the wall, facing away from the target, a ranger reading something
        // that is not in the way: the echo goes on the map, off the line to the
        // target, which is free. The robot turns in place to look 30° to either
        // side of the target, then faces it and follows.
        let mut beside = Pose2::new(-0.5, 0.8, std::f64::consts::FRAC_PI_2);
        let update = ugv.update(&inputs(beside, Some(0.25), None), DT).unwrap();
        assert!(update.triggered && update.new_obstacle_cells > 0);
        assert_eq!(update.mode, UgvMode::Aligning);
        assert!(!update.replanned);
        let bearing = (-0.8f64).atan2(1.5);
        let mut headings = Vec::new();
        for _ in 0..1000 {
            let update = ugv.update(&inputs(beside, None, None), DT).unwrap();
            if update.mode == UgvMode::FollowTarget {
                break;
            }
            assert_eq!(update.mode, UgvMode::Aligning);
            assert_eq!(update.command.v_mps, 0.0, "in place");
            beside.yaw = wrap_angle(beside.yaw + update.command.omega_radps * DT);
            headings.push(wrap_angle(beside.yaw - bearing));
        }
        assert_eq!(ugv.mode(), UgvMode::FollowTarget);
        // Each look counts within 10° of its heading: +30°, then −30°, then 0.
        let (look, within) = (30f64.to_radians(), 10f64.to_radians() + 1e-9);
        let first = headings.iter().position(|h| (h - look).abs() <= within);
        let second = headings.iter().position(|h| (h + look).abs() <= within);
        assert!(
            first.is_some_and(|i| second.is_some_and(|j| i < j)),
            "{headings:?}"
        );
        assert!(headings.last().unwrap().abs() <= within);
        let update = ugv.update(&inputs(beside, None, None), DT).unwrap();
        assert!(update.command.v_mps > 0.0);
        assert!(update.command.omega_radps.abs() < 0.5);
    }

    #[test]
    fn corrected_avoidance_drives_a_near_target_without_looking_around() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::corrected()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        ugv.update(&inputs(pose, Some(0.2), Some(0.2)), DT).unwrap();
        assert_eq!(ugv.mode(), UgvMode::AvoidObstacle);
        // Past the wall, 0.36 m from the target with a free line to it.
        let near = UgvInputs {
            target: Point2::new(0.0, 0.7),
            ..inputs(Pose2::new(-0.3, 0.5, 0.0), None, None)
        };
        let update = ugv.update(&near, DT).unwrap();
        assert_eq!(update.mode, UgvMode::FollowTarget, "{update:?}");
    }

    #[test]
    fn corrected_avoidance_keeps_its_detour_when_new_marks_are_off_it() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::corrected()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        let first = ugv.update(&inputs(pose, Some(0.2), Some(0.2)), DT).unwrap();
        assert!(first.replanned);
        let detour = ugv.planner().path_cells().to_vec();
        let side = ugv
            .planner()
            .path()
            .iter()
            .map(|p| p.y)
            .sum::<f64>()
            .signum();
        // Turning onto the detour, the rangers find more of the wall on the far
        // side: marked, but the detour stays.
        let turned = Pose2::new(-1.0, 0.0, -side * 0.6);
        let update = ugv
            .update(&inputs(turned, Some(0.25), Some(0.25)), DT)
            .unwrap();
        assert!(update.new_obstacle_cells > 0, "{update:?}");
        assert!(!update.replanned, "{update:?}");
        assert_eq!(ugv.planner().path_cells(), &detour[..]);
        // A mark on the detour ahead re-plans.
        let point = detour
            .iter()
            .map(|&cell| ugv.planner().cell_center(cell))
            .find(|p| (0.3..0.4).contains(&(p - pose.position()).norm()))
            .unwrap();
        let facing = (point - pose.position())
            .y
            .atan2((point - pose.position()).x);
        let range = (point - pose.position()).norm() - 0.175;
        let update = ugv
            .update(
                &inputs(Pose2::new(-1.0, 0.0, facing), Some(range), Some(range)),
                DT,
            )
            .unwrap();
        assert!(update.replanned, "{update:?}");
        assert_ne!(ugv.planner().path_cells(), &detour[..]);
    }

    #[test]
    fn paper_marks_stack_into_a_thick_wall_while_decelerating() {
        // Table 4.1, test 3: both rangers stay triggered while the robot creeps
        // 27.5 cm toward a wall at x = −0.55 m; the paper marks a new row 30 cm
        // ahead each tick, the corrected variant marks the wall where the echoes are.
        let columns = |variant_config: UgvAvoidanceConfig| {
            let mut ugv = UgvAvoidance::new(variant_config).unwrap();
            let front_offset = variant_config.planner.marking.front_offset_m;
            let mut x = -1.0;
            for _ in 0..12 {
                let pose = Pose2::new(x, 0.0, 0.0);
                let range = -0.55 - (x + front_offset);
                ugv.update(&inputs(pose, Some(range), Some(range)), DT)
                    .unwrap();
                x += 0.025;
            }
            let planner = ugv.planner();
            let mut cols: Vec<usize> = (0..60)
                .filter(|&col| {
                    (0..40).any(|row| {
                        planner.cell_state(GridCell::new(col, row)) == Some(CellState::Obstacle)
                    })
                })
                .collect();
            cols.dedup();
            cols
        };
        let paper = columns(UgvAvoidanceConfig::paper());
        assert!(paper.len() >= 3, "a wall {} cells thick", paper.len());
        let corrected = columns(UgvAvoidanceConfig::corrected());
        assert_eq!(corrected.len(), 1, "{corrected:?}");
    }

    #[test]
    fn no_path_stops_the_robot() {
        let mut config = UgvAvoidanceConfig::paper();
        config.planner.border_walls = true;
        let mut ugv = UgvAvoidance::new(config).unwrap();
        // The target outside the field.
        let far = UgvInputs {
            target: Point2::new(5.0, 0.0),
            ..inputs(Pose2::new(-1.0, 0.0, 0.0), Some(0.2), None)
        };
        let update = ugv.update(&far, DT).unwrap();
        assert_eq!(update.mode, UgvMode::NoPath);
        assert_eq!(update.command, DriveCommand::STOP);
        assert!(!update.replanned);
        assert!(matches!(
            update.plan_error,
            Some(PlanError::OutsideGrid(crate::wavefront::Endpoint::Goal))
        ));
        assert_eq!(
            ugv.update(&inputs(Pose2::new(0.0, 0.0, 0.0), Some(f64::NAN), None), DT),
            Err(InputError::NonFinite)
        );
        assert_eq!(ugv.mode(), UgvMode::NoPath, "a bad input changes nothing");
        ugv.reset();
        assert_eq!(ugv.mode(), UgvMode::FollowTarget);
    }

    /// An axis-aligned box obstacle in the test's little world.
    #[derive(Debug, Clone, Copy)]
    struct Block {
        min: Point2<f64>,
        max: Point2<f64>,
    }

    impl Block {
        fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
            Self {
                min: Point2::new(x0, y0),
                max: Point2::new(x1, y1),
            }
        }

        fn distance(&self, p: Point2<f64>) -> f64 {
            let dx = (self.min.x - p.x).max(p.x - self.max.x).max(0.0);
            let dy = (self.min.y - p.y).max(p.y - self.max.y).max(0.0);
            dx.hypot(dy)
        }

        /// Slab test: distance along a unit ray to the box, if hit.
        fn ray(&self, origin: Point2<f64>, dir: nalgebra::Vector2<f64>) -> Option<f64> {
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for axis in 0..2 {
                let (o, d) = (origin[axis], dir[axis]);
                let (lo, hi) = (self.min[axis], self.max[axis]);
                if d.abs() < 1e-12 {
                    if o < lo || o > hi {
                        return None;
                    }
                } else {
                    let (a, b) = ((lo - o) / d, (hi - o) / d);
                    t0 = t0.max(a.min(b));
                    t1 = t1.min(a.max(b));
                }
            }
            (t0 <= t1).then_some(t0)
        }
    }

    /// An HC-SR04 at the front, 0.1 m off the centreline: nearest echo of a
    /// centre ray and two at the cone's 7.5° edge, up to 4 m.
    fn ranger(pose: Pose2, lateral: f64, blocks: &[Block]) -> Option<f64> {
        let origin = pose.position() + pose.forward() * 0.175 + pose.left() * lateral;
        let mut best: Option<f64> = None;
        for offset in [-7.5f64, 0.0, 7.5] {
            let yaw = pose.yaw + offset.to_radians();
            let dir = nalgebra::Vector2::new(yaw.cos(), yaw.sin());
            for block in blocks {
                if let Some(range) = block.ray(origin, dir).filter(|r| *r <= 4.0) {
                    best = Some(best.map_or(range, |b| b.min(range)));
                }
            }
        }
        best
    }

    struct Run {
        reached_s: Option<f64>,
        min_clearance_m: f64,
        obstacle_cells: usize,
        final_mode: UgvMode,
        /// Per tick: sim time, mode, pose.
        modes: Vec<(f64, UgvMode, Pose2)>,
    }

    impl std::fmt::Debug for Run {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.debug_struct("Run")
                .field("reached_s", &self.reached_s)
                .field("min_clearance_m", &self.min_clearance_m)
                .field("obstacle_cells", &self.obstacle_cells)
                .field("final_mode", &self.final_mode)
                .field("final_pose", &self.modes.last().map(|m| m.2))
                .finish()
        }
    }

    /// The QBot 2e in a field of blocks: unicycle with a 0.15 s first-order lag
    /// on v and ω (the wheels), rangers pinging at 16 Hz, from (−1.5, 0) facing
    /// +x toward a target that may move (`target_at(t)`), for up to 60 s.
    fn obstacle_course(
        config: UgvAvoidanceConfig,
        blocks: &[Block],
        target_at: impl Fn(f64) -> Point2<f64>,
    ) -> Run {
        let mut ugv = UgvAvoidance::new(config).unwrap();
        let mut pose = Pose2::new(-1.5, 0.0, 0.0);
        let mut actual = DriveCommand::STOP;
        let mut ranges = (None, None);
        let mut min_clearance_m = f64::INFINITY;
        let mut modes = Vec::new();
        for tick in 0..6000 {
            let t_s = tick as f64 * DT;
            if tick % 6 == 0 {
                ranges = (ranger(pose, 0.1, blocks), ranger(pose, -0.1, blocks));
            }
            let target = target_at(t_s);
            let inputs = UgvInputs {
                pose,
                target,
                left_range_m: ranges.0,
                right_range_m: ranges.1,
            };
            let update = ugv.update(&inputs, DT).unwrap();
            modes.push((t_s, update.mode, pose));
            if (pose.position() - target).norm() < 0.1 {
                return Run {
                    reached_s: Some(t_s),
                    min_clearance_m,
                    obstacle_cells: ugv.planner().obstacle_cell_count(),
                    final_mode: update.mode,
                    modes,
                };
            }
            let lag = DT / (0.15 + DT);
            actual.v_mps += lag * (update.command.v_mps - actual.v_mps);
            actual.omega_radps += lag * (update.command.omega_radps - actual.omega_radps);
            pose = unicycle(pose, actual, DT);
            for block in blocks {
                min_clearance_m = min_clearance_m.min(block.distance(pose.position()) - 0.175);
            }
        }
        Run {
            reached_s: None,
            min_clearance_m,
            obstacle_cells: ugv.planner().obstacle_cell_count(),
            final_mode: ugv.mode(),
            modes,
        }
    }

    /// Obstacle formations in the spirit of Fig. 4.5 (the figure gives no
    /// coordinates): start (−1.5, 0) facing +x, target (1.5, 0).
    fn courses() -> [(&'static str, Vec<Block>); 4] {
        [
            ("wall ahead", vec![Block::new(-0.2, -0.3, 0.0, 0.3)]),
            ("block on the left", vec![Block::new(-0.2, 0.0, 0.2, 0.5)]),
            ("long wall", vec![Block::new(-0.2, -0.7, 0.0, 0.5)]),
            (
                "slalom",
                vec![
                    Block::new(-0.8, -0.6, -0.6, 0.3),
                    Block::new(0.4, -0.3, 0.6, 0.8),
                ],
            ),
        ]
    }

    #[test]
    fn on_obstacle_courses_the_paper_variant_collides_and_the_corrected_one_clears() {
        let target = Point2::new(1.5, 0.0);
        for (name, blocks) in courses() {
            let corrected = obstacle_course(UgvAvoidanceConfig::corrected(), &blocks, |_| target);
            assert!(
                corrected.reached_s.is_some_and(|t| t < 30.0),
                "{name}: {corrected:?}"
            );
            assert!(
                corrected.min_clearance_m > 0.0,
                "{name}: contact, {corrected:?}"
            );
            assert_eq!(corrected.final_mode, UgvMode::FollowTarget, "{name}");
            // Every test of Table 4.1 had collisions: the paper's marks hug the
            // obstacle, the robot turns onto the detour at full speed, and the
            // marks stack up while it closes in.
            let paper = obstacle_course(UgvAvoidanceConfig::paper(), &blocks, |_| target);
            assert!(paper.min_clearance_m < 0.0, "{name}: {paper:?}");
            assert!(
                paper.obstacle_cells > 2 * corrected.obstacle_cells,
                "{name}: {paper:?} vs {corrected:?}"
            );
        }
    }

    #[test]
    fn the_corrected_variant_waits_beside_a_box_the_drone_hovers_over() {
        // The drone stops above a 10 × 60 cm wall for 20 s, then flies on: the
        // target's cell is an obstacle once the wall's face is on the map.
        let boxed = [Block::new(-0.05, -0.3, 0.05, 0.3)];
        let (over, beyond) = (Point2::new(-0.03, 0.05), Point2::new(1.5, 0.0));
        let target_at = |t_s: f64| if t_s < 20.0 { over } else { beyond };
        let corrected = obstacle_course(UgvAvoidanceConfig::corrected(), &boxed, target_at);
        assert!(corrected.min_clearance_m > 0.0, "contact: {corrected:?}");
        assert!(
            corrected.reached_s.is_some_and(|t| t > 20.0),
            "{corrected:?}"
        );
        let at = |t_s: f64| *corrected.modes.iter().find(|m| m.0 >= t_s - 1e-9).unwrap();
        let (_, mode, pose) = at(19.9);
        assert_eq!(mode, UgvMode::Waiting, "{pose:?}");
        let gap = boxed[0].distance(pose.position()) - 0.175;
        assert!((0.0..0.25).contains(&gap), "waits beside the box: {gap} m");
        // The paper plans strictly to a goal inside the box: no path, stopped.
        let paper = obstacle_course(UgvAvoidanceConfig::paper(), &boxed, |_| over);
        assert_eq!(paper.final_mode, UgvMode::NoPath, "{paper:?}");
    }

    #[test]
    fn a_target_jittering_on_a_cell_boundary_does_not_re_plan() {
        let mut ugv = UgvAvoidance::new(UgvAvoidanceConfig::corrected()).unwrap();
        let pose = Pose2::new(-1.0, 0.0, 0.0);
        // The target on the boundary x = 1.0 between two cells.
        assert!(
            ugv.update(&inputs(pose, Some(0.2), Some(0.2)), DT)
                .unwrap()
                .replanned
        );
        for (dx, replans) in [
            (-0.002, false),
            (0.002, false),
            (-0.002, false),
            (0.1, true),
        ] {
            let jittered = UgvInputs {
                target: Point2::new(1.0 + dx, 0.0),
                ..inputs(pose, None, None)
            };
            let update = ugv.update(&jittered, DT).unwrap();
            assert_eq!(update.replanned, replans, "{dx}: {update:?}");
        }
    }

    #[test]
    fn pursuit_moves_on_past_a_short_first_segment_it_is_beside() {
        // A re-planned path starts in the robot's cell with a short step sideways;
        // the robot, driving the next leg, is beside that step, never past its
        // end. It must still move on (it used to spin in place there).
        let path = polyline(
            &[(0.55, 0.85), (0.55, 0.95), (0.95, 0.95), (0.95, 0.45)],
            0.1,
        );
        let (trace, reached) = drive(
            PurePursuitConfig::default(),
            &path,
            Pose2::new(0.6, 0.9, 0.0),
            10.0,
        );
        assert!(reached, "{:?}", trace.last());
    }
}
