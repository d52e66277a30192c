//! Collision avoidance and path planning (§4.2–4.3, Fig. 1, 7) as one pure
//! step per control period: the vehicle's pose and the newest lap's obstacles
//! in, a moving position reference out.
//!
//! ```text
//! from                 when                                         then
//! Line                 an obstacle closer than l_s                  Repulsion
//! Repulsion            the reference reached the repulsion point   Evasion (Blocked once blocked)
//! Evasion              an obstacle closer than l_s                  Repulsion
//! Evasion              the arc's end, on the line                   Line
//! Evasion              the arc's end nearest a goal within l_s     Blocked
//! Blocked              an obstacle closer than l_s                  Repulsion
//! Line                 the reference at the goal, the vehicle near  Arrived
//! ```
//!
//! * Line (Fig. 7a): the reference runs along the straight line from `start`
//!   to `goal` at the cruise speed; off the line (after an arc that did not
//!   end on it) it merges back at 45°.
//! * Repulsion (Fig. 7b–c, eq. 17–18): it runs at the repulsion speed straight
//!   away from the trunk's centre, to where the vehicle's clearance to the
//!   trunk is l_s + Δr.
//! * Evasion (Fig. 7d–e): it runs round the trunk's centre on the arc through
//!   the repulsion point, at the cruise speed, until the arc meets the line
//!   ahead; "the repulsion algorithm continues active".
//! * Arrived: the reference stays at the goal; obstacles are ignored (the
//!   pilot lands, §6).
//!
//! The reference moves; it never jumps. Its speed drops linearly to zero as
//! the vehicle falls between half and all of [`PlannerConfig::max_lead_m`]
//! behind it, so a vehicle that cannot follow is not left behind by a
//! reference running on round the trunk. The reference velocity is the
//! reference's displacement over the step (zero on the first step); it changes
//! direction at once where the paper's does ("the UAV had to move back
//! immediately", §6).
//!
//! Choices (see also the module docs of [`super`]):
//! * The clearance to a trunk is the distance to its nearest measured point:
//!   |p − c| − (l_obs − l_near), l_near the group's smallest range, so that
//!   the trigger is §4.2's "measurements with a magnitude smaller than l_s"
//!   carried to where the vehicle is now. A trunk triggers when its clearance
//!   is below l_s (step 4's "l_m" is read as l_s).
//! * The repulsion point is on the ray from the centre through the vehicle at
//!   clearance l_s + Δr (eq. 17–18 with the sign of Δr flipped: the printed
//!   l_s − l_obs − Δr stops at clearance l_s − Δr − (l_obs − l_near), inside
//!   l_s, which re-triggers at once; Δr "to avoid repeating the repulsion
//!   process continuously" must put the vehicle outside it). The arc of
//!   Fig. 7d has that point's radius,
//!   d_s + Δr with d_s = l_s + (l_obs − l_near): the whole evasion keeps the
//!   trunk Δr outside the trigger.
//! * The arc ends where it meets the line ahead (the intersection farther along
//!   the line, if it lies between the repulsion point and the goal); where it
//!   does not, at its point nearest the goal, from which the line is rejoined.
//!   It goes the shorter way round (ties: counter-clockwise, the trunk on the
//!   left) — from the line, the side of the line away from the trunk's centre.
//! * A goal whose clearance to the trunk is below l_s (the goal's "safety
//!   circle"; a tree by the goal, §6 Fig. 15) cannot be reached without
//!   triggering: the arc ends at its point nearest the goal and the reference
//!   holds there (Blocked). From then on ("blocked") a repulsion ends in a hold
//!   at its repulsion point instead of a new arc, so that trees around the
//!   goal push the vehicle out of their safety circles and then leave it
//!   alone, instead of sending it round and round. A goal inside the arc but
//!   outside l_s is reached from the arc's point nearest it by the line rule.
//! * Each new lap (a newer `obstacles_stamp_s`) is judged once. In Repulsion a
//!   lap's obstacle takes over only if it is another trunk (centres farther
//!   apart than their keep-out radii + [`SAME_OBSTACLE_M`]) with a smaller
//!   clearance: the late laps keep showing the trunk being repelled from inside
//!   l_s. In the other modes the obstacle with the smallest clearance below l_s
//!   starts a new repulsion.
//! * Gates (fleetlab's extension beyond the paper, which flies round one tree
//!   at a time): two trunks closer than about 2 (l_s + Δr) with the line
//!   between them leave no way through that keeps l_s from both, and the
//!   paper's rule livelocks there: the repulsion from one pushes the vehicle
//!   into the other's safety circle, whose repulsion pushes it back. So the
//!   planner remembers every trunk it has seen, in the world frame (at most
//!   [`KNOWN_CAPACITY`], sightings of one trunk, as [`SAME_OBSTACLE_M`] says,
//!   merged into a running mean). When a repulsion starts, its target and the
//!   arc it leads to (the shorter way round, as above) are checked against
//!   the safety circles (l_s) of the remembered trunks; if they would enter
//!   one, that trunk joins the repelling trunk in a cluster, which is evaded
//!   as one trunk: the repulsion runs straight away from the centre of the
//!   smallest circle enclosing the members' arc circles (l_s + Δr outside
//!   each) to that circle, and the arc runs on it. The check is repeated on
//!   the cluster's circle until it enters no other remembered trunk. An
//!   isolated trunk, or one whose arc does not reach a remembered trunk,
//!   is evaded exactly as in the paper. The cluster's arc keeps every member
//!   Δr outside its trigger, so none of them re-triggers: the vehicle goes
//!   round the pair instead of between. Trunks whose safety circle holds the
//!   goal are left to the Blocked rule (never clustered), and so is every
//!   repulsion once blocked. In Repulsion, a lap's obstacle that belongs to
//!   the cluster does not take over, and another takes over only if it is
//!   closer than the cluster's nearest member. Only trunks seen (inside l_s,
//!   §4.2) are known: a trunk first seen from the cluster's arc triggers as
//!   usual and, if its arc would lead back into the cluster, joins it.
//! * Delay (§4.1: ~1.5 s from the lap to the Pixhawk): obstacles are projected
//!   into the world from the pose at the lap's time (`ObstaclePose::ScanTime`),
//!   interpolated in a ring buffer of poses one per [`HISTORY_PERIOD_S`] over
//!   [`PlannerConfig::pose_history_s`]; a lap older than the buffer uses its
//!   oldest pose (counted, [`Planner::history_misses`]). Their clearance is then
//!   measured from the current position: a late lap of a trunk already left
//!   behind does not trigger. `ObstaclePose::Current` projects from the current
//!   pose as the paper does; late laps then place the trunk where the vehicle
//!   has meanwhile flown (0.75 m ahead at 0.5 m/s), and keep re-triggering
//!   for the length of the delay. Either way the vehicle is 1.5 s deeper into
//!   l_s than the lap showed when the repulsion starts (≈ 0.75 m at 0.5 m/s):
//!   the cruise speed times the delay must stay well below l_s.

use std::f64::consts::TAU;

use nalgebra::{Vector2, Vector3};

use super::obstacles::Obstacle;
use crate::InputError;

/// Choice: one pose in the history per this period [s].
pub const HISTORY_PERIOD_S: f64 = 0.02;
/// Choice: two detections are one trunk when their centres are closer than
/// their keep-out radii plus this [m].
pub const SAME_OBSTACLE_M: f64 = 0.5;
/// Choice: trunks remembered in the world frame, at most this many (the
/// forests hold six; when full, the one farthest from the vehicle is
/// forgotten).
pub const KNOWN_CAPACITY: usize = 16;
/// Choice: a remembered trunk's centre and radii are the running mean of its
/// sightings, the newest weighing at least 1 / this.
const KNOWN_MEAN_SIGHTINGS: u32 = 20;
/// Events held without allocating between two drains (a step records at most
/// four).
const EVENT_CAPACITY: usize = 16;
/// Longest accepted pose history [s] (a bound on the buffer's size).
const MAX_POSE_HISTORY_S: f64 = 60.0;
/// Geometric slack [m, rad].
const EPS: f64 = 1e-9;

/// The pose from which a late lap's obstacles are projected into the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstaclePose {
    /// The pose at the lap's time, from the history (default).
    ScanTime,
    /// The current pose, as the paper does.
    Current,
}

/// The planner's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// (x_0, y_0, z_p), world [m]: the line's start and the flight altitude.
    pub start: Vector3<f64>,
    /// (x_goal, y_goal, z_p), world [m] (same altitude as `start`).
    pub goal: Vector3<f64>,
    /// l_s [m] (Table 1: 3 m).
    pub safety_distance_m: f64,
    /// Δr [m]: the repulsion ends, and the arc runs, this far outside l_s.
    pub extra_radius_m: f64,
    /// Speed of the reference along the line and the arc [m/s].
    pub cruise_speed_mps: f64,
    /// Speed of the reference during the repulsion [m/s].
    pub repulsion_speed_mps: f64,
    /// The vehicle has arrived within this horizontal distance of the goal
    /// [m].
    pub goal_tolerance_m: f64,
    /// The reference stops advancing when the vehicle is this far behind it
    /// [m] (full speed up to half of it).
    pub max_lead_m: f64,
    /// ψ_d [rad] (§6: ψ kept at zero).
    pub yaw_rad: f64,
    pub obstacle_pose: ObstaclePose,
    /// How far back the pose history reaches [s] (at least the link's delay).
    pub pose_history_s: f64,
}

/// Choice: Δr [m]. The paper gives no value; 0.3 m is of the order of the
/// GPS's error (0.6–0.9 m, §5) halved and of the flight's tracking error
/// (0.23–0.26 m, §6).
pub const DEFAULT_EXTRA_RADIUS_M: f64 = 0.3;
/// Choice: cruise speed [m/s], the pace of §6's flight: its first repulsion
/// came at t = 30 s (Fig. 12), from the tree at x ≈ 5.6 m, i.e. some 3 m along
/// the line in the 15–25 s after a manual take-off: about 0.2 m/s (its speeds
/// stay below 1 m/s, Fig. 12). The cruise speed times the laps' delay (1.5 s,
/// 3–4 s with two trunks in view) must stay well below l_s.
pub const DEFAULT_CRUISE_SPEED_MPS: f64 = 0.2;
/// Choice: repulsion speed [m/s] ("a previously defined speed", step 5).
pub const DEFAULT_REPULSION_SPEED_MPS: f64 = 0.5;
/// Choice: goal tolerance [m], the flight's tracking error.
pub const DEFAULT_GOAL_TOLERANCE_M: f64 = 0.3;
/// Choice: the reference's lead at which it stops [m].
pub const DEFAULT_MAX_LEAD_M: f64 = 1.0;
/// Choice: the pose history [s], three times the paper's average delay.
pub const DEFAULT_POSE_HISTORY_S: f64 = 5.0;

impl PlannerConfig {
    /// From `start` to `goal` with Table 1's l_s and the defaults above.
    pub fn new(start: Vector3<f64>, goal: Vector3<f64>) -> Self {
        Self {
            start,
            goal,
            safety_distance_m: 3.0,
            extra_radius_m: DEFAULT_EXTRA_RADIUS_M,
            cruise_speed_mps: DEFAULT_CRUISE_SPEED_MPS,
            repulsion_speed_mps: DEFAULT_REPULSION_SPEED_MPS,
            goal_tolerance_m: DEFAULT_GOAL_TOLERANCE_M,
            max_lead_m: DEFAULT_MAX_LEAD_M,
            yaw_rad: 0.0,
            obstacle_pose: ObstaclePose::ScanTime,
            pose_history_s: DEFAULT_POSE_HISTORY_S,
        }
    }

    /// §6's flight: along the x axis from (0, 0) to (20, 0) at z_p = 1 m.
    pub fn paper_flight() -> Self {
        Self::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(20.0, 0.0, 1.0))
    }

    /// Checks every value (see [`PlannerConfigError`]).
    pub fn validate(&self) -> Result<(), PlannerConfigError> {
        if !self.start.iter().all(|v| v.is_finite()) {
            return Err(PlannerConfigError::NonFinite("start"));
        }
        if !self.goal.iter().all(|v| v.is_finite()) {
            return Err(PlannerConfigError::NonFinite("goal"));
        }
        if !self.yaw_rad.is_finite() {
            return Err(PlannerConfigError::NonFinite("yaw_rad"));
        }
        if (self.goal.z - self.start.z).abs() > 1e-6 {
            return Err(PlannerConfigError::Altitude {
                start_m: self.start.z,
                goal_m: self.goal.z,
            });
        }
        if (self.goal.xy() - self.start.xy()).norm() < 1e-6 {
            return Err(PlannerConfigError::NoLine);
        }
        for (value, name) in [
            (self.safety_distance_m, "safety_distance_m"),
            (self.extra_radius_m, "extra_radius_m"),
            (self.cruise_speed_mps, "cruise_speed_mps"),
            (self.repulsion_speed_mps, "repulsion_speed_mps"),
            (self.goal_tolerance_m, "goal_tolerance_m"),
            (self.max_lead_m, "max_lead_m"),
            (self.pose_history_s, "pose_history_s"),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlannerConfigError::NotPositive(name));
            }
        }
        if self.pose_history_s > MAX_POSE_HISTORY_S {
            return Err(PlannerConfigError::PoseHistory(self.pose_history_s));
        }
        Ok(())
    }
}

/// A rejected [`PlannerConfig`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlannerConfigError {
    #[error("{0} must be finite")]
    NonFinite(&'static str),
    #[error("{0} must be finite and > 0")]
    NotPositive(&'static str),
    #[error("start ({start_m} m) and goal ({goal_m} m) must be at the same altitude z_p")]
    Altitude { start_m: f64, goal_m: f64 },
    #[error("start and goal coincide horizontally: no line to follow")]
    NoLine,
    #[error("pose_history_s = {0} s exceeds 60 s")]
    PoseHistory(f64),
}

/// Eq. (19)–(20): an obstacle's centre in the world, seen from `position`
/// with yaw `yaw`.
///
/// Choice: the paper's x_obs = x_pos + l_obs sin θ_obs, y_obs = y_pos + l_obs
/// cos θ_obs is the compass convention and contradicts §4.1 (θ̄ = 0 on x_b,
/// counter-clockwise), and leaves out the yaw that §4.3 says is used ("the
/// position and attitude of the vehicle"). The trunk lies at world bearing
/// ψ + θ_obs: x_obs = x + l_obs cos(ψ + θ_obs), y_obs = y + l_obs sin(ψ + θ_obs).
pub fn obstacle_position(position: &Vector2<f64>, yaw: f64, obstacle: &Obstacle) -> Vector2<f64> {
    let (s, c) = (yaw + obstacle.bearing_rad).sin_cos();
    position + obstacle.range_m * Vector2::new(c, s)
}

/// Eq. (17)–(18): the repulsion point, `radius_m` from the obstacle's centre
/// on the ray from the centre through the vehicle (the direction θ_obs + π,
/// "the opposite direction to the position of the tree"); the vehicle moves
/// radius_m − |p − c| (the paper's l_s − l_obs − Δr, see [`Planner`]'s choices
/// for the radius). A vehicle exactly at the centre moves along `fallback`.
pub fn repulsion_point(
    position: &Vector2<f64>,
    centre: &Vector2<f64>,
    radius_m: f64,
    fallback: &Vector2<f64>,
) -> Vector2<f64> {
    let away = position - centre;
    let norm = away.norm();
    let dir = if norm > EPS {
        away / norm
    } else {
        fallback.normalize()
    };
    centre + radius_m * dir
}

/// What the reference is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Along the line to the goal (Fig. 7a).
    Line,
    /// Away from a trunk (Fig. 7b–c).
    Repulsion,
    /// Round a trunk on an arc (Fig. 7d–e).
    Evasion,
    /// Holding: the goal lies inside a trunk's safety circle.
    Blocked,
    /// At the goal.
    Arrived,
}

impl Mode {
    /// Every mode's name, in the order of the variants.
    pub const NAMES: [&'static str; 5] = ["line", "repulsion", "evasion", "blocked", "arrived"];

    /// Snake-case name, for logs.
    pub fn as_str(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }
}

/// The planner's output for one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// World [m]; z = z_p.
    pub position: Vector3<f64>,
    /// World [m/s]; z = 0.
    pub velocity: Vector3<f64>,
    /// ψ_d [rad].
    pub yaw: f64,
    pub mode: Mode,
}

/// A transition of the planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A repulsion started from the trunk at `obstacle_world` (eq. 19–20) of
    /// radius r_obs (eq. 14), towards `target` (eq. 17–18).
    Repulsion {
        t_s: f64,
        obstacle_world: Vector2<f64>,
        radius_m: f64,
        target: Vector2<f64>,
    },
    /// An arc of `radius_m` round `centre` started, to end at `end`.
    EvasionStarted {
        t_s: f64,
        centre: Vector2<f64>,
        radius_m: f64,
        counter_clockwise: bool,
        end: Vector2<f64>,
    },
    /// The arc ended at `position`: flown to its end (`completed`) or cut
    /// short by a new repulsion.
    EvasionEnded {
        t_s: f64,
        position: Vector2<f64>,
        completed: bool,
    },
    /// The reference holds at `position`: the goal is inside a trunk's safety
    /// circle.
    Blocked { t_s: f64, position: Vector2<f64> },
    /// The vehicle reached the goal.
    Arrived { t_s: f64 },
}

impl Event {
    pub fn t_s(&self) -> f64 {
        match *self {
            Self::Repulsion { t_s, .. }
            | Self::EvasionStarted { t_s, .. }
            | Self::EvasionEnded { t_s, .. }
            | Self::Blocked { t_s, .. }
            | Self::Arrived { t_s } => t_s,
        }
    }

    /// Snake-case name, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Repulsion { .. } => "repulsion",
            Self::EvasionStarted { .. } => "evasion_started",
            Self::EvasionEnded { .. } => "evasion_ended",
            Self::Blocked { .. } => "blocked",
            Self::Arrived { .. } => "arrived",
        }
    }
}

/// The trunk being repelled from or evaded, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidedObstacle {
    /// (x_obs, y_obs) [m].
    pub centre: Vector2<f64>,
    /// r_obs [m], eq. (14).
    pub radius_m: f64,
    /// l_obs − l_near [m]: the clearance is measured this far from the centre.
    pub keep_out_m: f64,
}

impl AvoidedObstacle {
    /// The clearance of `position` [m].
    pub fn clearance_m(&self, position: &Vector2<f64>) -> f64 {
        (position - self.centre).norm() - self.keep_out_m
    }

    fn same_as(&self, other: &AvoidedObstacle) -> bool {
        (self.centre - other.centre).norm() < self.keep_out_m + other.keep_out_m + SAME_OBSTACLE_M
    }
}

/// A circle in the world: a trunk's or a cluster's arc circle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Circle {
    centre: Vector2<f64>,
    radius_m: f64,
}

impl Circle {
    /// The smallest circle enclosing both (exact for two circles).
    fn enclosing(&self, other: &Circle) -> Circle {
        let gap = other.centre - self.centre;
        let d = gap.norm();
        if d + other.radius_m <= self.radius_m {
            return *self;
        }
        if d + self.radius_m <= other.radius_m {
            return *other;
        }
        let radius_m = 0.5 * (d + self.radius_m + other.radius_m);
        Circle {
            centre: self.centre + gap * ((radius_m - self.radius_m) / d),
            radius_m,
        }
    }
}

/// A trunk remembered in the world frame.
#[derive(Debug, Clone, Copy)]
struct KnownTrunk {
    obstacle: AvoidedObstacle,
    sightings: u32,
}

/// Where an arc leads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AfterArc {
    Line,
    Blocked,
}

#[derive(Debug, Clone, Copy)]
struct Arc {
    centre: Vector2<f64>,
    radius_m: f64,
    angle_rad: f64,
    remaining_rad: f64,
    counter_clockwise: bool,
    end: Vector2<f64>,
    then: AfterArc,
}

impl Arc {
    /// Whether the arc, from its current angle to its end, enters `disc`.
    fn enters(&self, disc: &Circle) -> bool {
        let gap = disc.centre - self.centre;
        let d = gap.norm();
        let r = self.radius_m;
        if d >= r + disc.radius_m || d + disc.radius_m <= r {
            return false;
        }
        if d + r <= disc.radius_m {
            return true;
        }
        // The arc circle is inside the disc within `half` of the disc's
        // bearing (the law of cosines).
        let half = ((r * r + d * d - disc.radius_m * disc.radius_m) / (2.0 * r * d))
            .clamp(-1.0, 1.0)
            .acos();
        let sense = if self.counter_clockwise { 1.0 } else { -1.0 };
        let ahead = (sense * (gap.y.atan2(gap.x) - self.angle_rad)).rem_euclid(TAU);
        ahead - half <= self.remaining_rad || ahead + half >= TAU
    }
}

#[derive(Debug, Clone, Copy)]
struct Pose {
    t_s: f64,
    xy: Vector2<f64>,
    yaw: f64,
}

/// Past poses, one per [`HISTORY_PERIOD_S`], in a fixed ring.
#[derive(Debug, Clone)]
struct PoseHistory {
    ring: Vec<Pose>,
    next: usize,
    len: usize,
}

impl PoseHistory {
    fn new(history_s: f64) -> Self {
        let capacity = (history_s / HISTORY_PERIOD_S).ceil() as usize + 1;
        Self {
            ring: vec![
                Pose {
                    t_s: 0.0,
                    xy: Vector2::zeros(),
                    yaw: 0.0,
                };
                capacity
            ],
            next: 0,
            len: 0,
        }
    }

    fn newest(&self) -> Option<&Pose> {
        (self.len > 0).then(|| &self.ring[(self.next + self.ring.len() - 1) % self.ring.len()])
    }

    fn record(&mut self, pose: Pose) {
        if self
            .newest()
            .is_some_and(|n| pose.t_s - n.t_s < HISTORY_PERIOD_S - EPS)
        {
            return;
        }
        self.ring[self.next] = pose;
        self.next = (self.next + 1) % self.ring.len();
        self.len = (self.len + 1).min(self.ring.len());
    }

    /// The pose at `t_s`, interpolated between the recorded poses and
    /// `current`; `false` when `t_s` is older than the history (then the
    /// oldest pose).
    fn at(&self, t_s: f64, current: &Pose) -> (Pose, bool) {
        if t_s >= current.t_s {
            return (*current, true);
        }
        let n = self.ring.len();
        let mut newer = *current;
        for k in 0..self.len {
            let older = self.ring[(self.next + n - 1 - k) % n];
            if older.t_s <= t_s {
                return (interpolate(&older, &newer, t_s), true);
            }
            newer = older;
        }
        (newer, false)
    }
}

fn interpolate(a: &Pose, b: &Pose, t_s: f64) -> Pose {
    let span = b.t_s - a.t_s;
    if span <= 0.0 {
        return *a;
    }
    let s = (t_s - a.t_s) / span;
    Pose {
        t_s,
        xy: a.xy + s * (b.xy - a.xy),
        yaw: a.yaw + s * crate::wrap_angle(b.yaw - a.yaw),
    }
}

/// Moves `from` towards `to` by at most `step`; true once there.
fn move_towards(from: &mut Vector2<f64>, to: &Vector2<f64>, step: f64) -> bool {
    let gap = to - *from;
    let distance = gap.norm();
    if distance <= step + EPS {
        *from = *to;
        true
    } else {
        *from += gap * (step / distance);
        false
    }
}

/// The planner. Nothing allocates after [`Planner::new`] as long as the
/// events are drained (each step records at most four; sixteen fit).
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    /// The line's unit direction and length [m].
    direction: Vector2<f64>,
    length_m: f64,
    history: PoseHistory,
    previous_t_s: Option<f64>,
    last_scan_s: Option<f64>,
    reference: Vector2<f64>,
    mode: Mode,
    obstacle: Option<AvoidedObstacle>,
    /// The trunks seen so far, in the world frame.
    known: [Option<KnownTrunk>; KNOWN_CAPACITY],
    /// The slots of `known` repelled from and evaded together (bit k: slot k).
    cluster: u32,
    /// The circle of the current repulsion and evasion: the trunk's arc circle
    /// or the cluster's.
    circle: Circle,
    /// The goal lies inside the safety circle of the trunk repelled from.
    goal_blocked: bool,
    target: Vector2<f64>,
    arc: Option<Arc>,
    blocked: bool,
    repulsions: usize,
    clusters: usize,
    history_misses: usize,
    events: Vec<Event>,
}

impl Planner {
    pub fn new(config: PlannerConfig) -> Result<Self, PlannerConfigError> {
        config.validate()?;
        let line = config.goal.xy() - config.start.xy();
        Ok(Self {
            direction: line.normalize(),
            length_m: line.norm(),
            history: PoseHistory::new(config.pose_history_s),
            previous_t_s: None,
            last_scan_s: None,
            reference: config.start.xy(),
            mode: Mode::Line,
            obstacle: None,
            known: [None; KNOWN_CAPACITY],
            cluster: 0,
            circle: Circle {
                centre: config.start.xy(),
                radius_m: 0.0,
            },
            goal_blocked: false,
            target: config.start.xy(),
            arc: None,
            blocked: false,
            repulsions: 0,
            clusters: 0,
            history_misses: 0,
            events: Vec::with_capacity(EVENT_CAPACITY),
            config,
        })
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The trunk of the current or last repulsion.
    pub fn obstacle(&self) -> Option<AvoidedObstacle> {
        self.obstacle
    }

    /// Repulsions started so far.
    pub fn repulsions(&self) -> usize {
        self.repulsions
    }

    /// Repulsions that were widened to a cluster of trunks.
    pub fn cluster_repulsions(&self) -> usize {
        self.clusters
    }

    /// The trunks remembered so far, in the world frame.
    pub fn known_trunks(&self) -> impl Iterator<Item = AvoidedObstacle> + '_ {
        self.known.iter().flatten().map(|k| k.obstacle)
    }

    /// Laps older than the pose history (projected from its oldest pose).
    pub fn history_misses(&self) -> usize {
        self.history_misses
    }

    /// The goal lay inside a trunk's safety circle: repulsions end in holds.
    pub fn is_blocked(&self) -> bool {
        self.blocked
    }

    /// The events recorded since the last drain, in time order.
    pub fn drain_events(&mut self) -> impl Iterator<Item = Event> + '_ {
        self.events.drain(..)
    }

    /// One control period at sim time `t_s` (increasing from step to step):
    /// the vehicle's world `position` and `yaw`, and the obstacles of a lap
    /// taken at `obstacles_stamp_s` (body frame at that time). A lap is used
    /// once, on the first step with a stamp newer than the last one used;
    /// `None` or an old stamp: no new lap. The reference starts where the
    /// vehicle is on the first step. Non-finite inputs and times that do not
    /// increase are rejected before anything changes.
    pub fn step(
        &mut self,
        t_s: f64,
        position: Vector3<f64>,
        yaw: f64,
        obstacles: &[Obstacle],
        obstacles_stamp_s: Option<f64>,
    ) -> Result<Reference, InputError> {
        let finite = t_s.is_finite()
            && yaw.is_finite()
            && position.iter().all(|v| v.is_finite())
            && obstacles_stamp_s.is_none_or(f64::is_finite)
            && obstacles.iter().all(Obstacle::is_finite);
        if !finite {
            return Err(InputError::NonFinite);
        }
        let dt = match self.previous_t_s {
            Some(previous) => {
                let dt = t_s - previous;
                if dt <= 0.0 {
                    return Err(InputError::InvalidTimeStep(dt));
                }
                dt
            }
            None => {
                self.reference = position.xy();
                0.0
            }
        };
        self.previous_t_s = Some(t_s);
        let pose = Pose {
            t_s,
            xy: position.xy(),
            yaw,
        };
        self.history.record(pose);
        let before = self.reference;

        if let Some(stamp) = obstacles_stamp_s
            && self.last_scan_s.is_none_or(|last| stamp > last)
        {
            self.last_scan_s = Some(stamp);
            if self.mode != Mode::Arrived {
                self.react(stamp, obstacles, &pose);
            }
        }
        self.advance(dt, &pose);

        let velocity = if dt > 0.0 {
            (self.reference - before) / dt
        } else {
            Vector2::zeros()
        };
        Ok(Reference {
            position: Vector3::new(self.reference.x, self.reference.y, self.config.start.z),
            velocity: Vector3::new(velocity.x, velocity.y, 0.0),
            yaw: self.config.yaw_rad,
            mode: self.mode,
        })
    }

    /// Judges one lap's obstacles against the current position (and
    /// remembers them).
    fn react(&mut self, stamp_s: f64, obstacles: &[Obstacle], pose: &Pose) {
        let seen_from = match self.config.obstacle_pose {
            ObstaclePose::Current => *pose,
            ObstaclePose::ScanTime => {
                let (at, within) = self.history.at(stamp_s, pose);
                if !within {
                    self.history_misses += 1;
                }
                at
            }
        };
        let current = self.obstacle.filter(|_| self.mode == Mode::Repulsion);
        let current_clearance = current.map(|c| self.cluster_clearance_m(&c, &pose.xy));
        let mut worst: Option<(AvoidedObstacle, usize, f64)> = None;
        for o in obstacles {
            let candidate = AvoidedObstacle {
                centre: obstacle_position(&seen_from.xy, seen_from.yaw, o),
                radius_m: o.radius_m,
                keep_out_m: o.keep_out_radius_m(),
            };
            let slot = self.remember(candidate, &pose.xy);
            let clearance = candidate.clearance_m(&pose.xy);
            if clearance >= self.config.safety_distance_m {
                continue;
            }
            if let (Some(current), Some(current_clearance)) = (current, current_clearance)
                && (current.same_as(&candidate)
                    || self.cluster & (1 << slot) != 0
                    || clearance >= current_clearance)
            {
                continue;
            }
            if worst.is_none_or(|(_, _, c)| clearance < c) {
                worst = Some((candidate, slot, clearance));
            }
        }
        if let Some((obstacle, slot, _)) = worst {
            self.start_repulsion(pose.t_s, obstacle, slot, &pose.xy);
        }
    }

    /// The clearance of `position` to the trunk repelled from, or to the
    /// nearest of its cluster.
    fn cluster_clearance_m(&self, obstacle: &AvoidedObstacle, position: &Vector2<f64>) -> f64 {
        let own = obstacle.clearance_m(position);
        if self.cluster.count_ones() <= 1 {
            return own;
        }
        self.members()
            .map(|k| k.obstacle.clearance_m(position))
            .fold(own, f64::min)
    }

    /// The remembered trunks of the current cluster.
    fn members(&self) -> impl Iterator<Item = &KnownTrunk> + '_ {
        self.known
            .iter()
            .enumerate()
            .filter(|(k, _)| self.cluster & (1 << k) != 0)
            .filter_map(|(_, known)| known.as_ref())
    }

    /// Merges a sighting into the trunks remembered (the nearest same trunk's
    /// running mean, else a free slot, else the slot of the trunk farthest
    /// from `position`); its slot.
    fn remember(&mut self, seen: AvoidedObstacle, position: &Vector2<f64>) -> usize {
        let mut same: Option<(usize, f64)> = None;
        let mut free = None;
        let mut farthest = (0, f64::NEG_INFINITY);
        for (k, slot) in self.known.iter().enumerate() {
            let Some(known) = slot else {
                free = free.or(Some(k));
                continue;
            };
            let gap = (known.obstacle.centre - seen.centre).norm();
            if known.obstacle.same_as(&seen) && same.is_none_or(|(_, best)| gap < best) {
                same = Some((k, gap));
            }
            let distance = (known.obstacle.centre - position).norm();
            if distance > farthest.1 {
                farthest = (k, distance);
            }
        }
        if let Some((k, _)) = same
            && let Some(known) = self.known[k].as_mut()
        {
            known.sightings = (known.sightings + 1).min(KNOWN_MEAN_SIGHTINGS);
            let w = 1.0 / f64::from(known.sightings);
            let o = &mut known.obstacle;
            o.centre += (seen.centre - o.centre) * w;
            o.radius_m += (seen.radius_m - o.radius_m) * w;
            o.keep_out_m += (seen.keep_out_m - o.keep_out_m) * w;
            return k;
        }
        let k = free.unwrap_or_else(|| {
            self.cluster &= !(1 << farthest.0);
            farthest.0
        });
        self.known[k] = Some(KnownTrunk {
            obstacle: seen,
            sightings: 1,
        });
        k
    }

    /// Two trunks make a gate when their safety circles overlap by more than
    /// 2 Δr: no point between them is within Δr of both triggers.
    fn is_gate(&self, a: &AvoidedObstacle, b: &AvoidedObstacle) -> bool {
        let inner = self.config.safety_distance_m - self.config.extra_radius_m;
        (a.centre - b.centre).norm() < a.keep_out_m + b.keep_out_m + 2.0 * inner
    }

    /// A trunk's arc circle: l_s + Δr outside its nearest measured point.
    fn arc_circle(&self, obstacle: &AvoidedObstacle) -> Circle {
        Circle {
            centre: obstacle.centre,
            radius_m: obstacle.keep_out_m
                + self.config.safety_distance_m
                + self.config.extra_radius_m,
        }
    }

    fn start_repulsion(
        &mut self,
        t_s: f64,
        obstacle: AvoidedObstacle,
        slot: usize,
        position: &Vector2<f64>,
    ) {
        if self.mode == Mode::Evasion {
            self.events.push(Event::EvasionEnded {
                t_s,
                position: self.reference,
                completed: false,
            });
        }
        let fallback = -self.direction;
        let goal = self.config.goal.xy();
        self.goal_blocked = obstacle.clearance_m(&goal) < self.config.safety_distance_m;
        let mut circle = self.arc_circle(&obstacle);
        let mut cluster = 1u32 << slot;
        let mut target = repulsion_point(position, &circle.centre, circle.radius_m, &fallback);
        if !self.blocked && !self.goal_blocked {
            while let Some(k) = self.entered_trunk(&obstacle, &circle, &target, cluster) {
                cluster |= 1 << k;
                if let Some(known) = self.known[k] {
                    circle = circle.enclosing(&self.arc_circle(&known.obstacle));
                }
                target = repulsion_point(position, &circle.centre, circle.radius_m, &fallback);
            }
        }
        if cluster.count_ones() > 1 {
            self.clusters += 1;
        }
        self.cluster = cluster;
        self.circle = circle;
        self.target = target;
        self.obstacle = Some(obstacle);
        self.arc = None;
        self.mode = Mode::Repulsion;
        self.repulsions += 1;
        self.events.push(Event::Repulsion {
            t_s,
            obstacle_world: obstacle.centre,
            radius_m: obstacle.radius_m,
            target: self.target,
        });
    }

    /// The remembered trunk outside `cluster` (and not blocking the goal)
    /// that makes a gate with `repelled` or a member of `cluster` and whose
    /// safety circle the repulsion to `target` or the arc on `circle` from
    /// there would enter, the one nearest `target` if several.
    fn entered_trunk(
        &self,
        repelled: &AvoidedObstacle,
        circle: &Circle,
        target: &Vector2<f64>,
        cluster: u32,
    ) -> Option<usize> {
        let l_s = self.config.safety_distance_m;
        let goal = self.config.goal.xy();
        let arc = self.plan_arc(circle, target, false);
        let mut entered: Option<(usize, f64)> = None;
        for (k, slot) in self.known.iter().enumerate() {
            let Some(known) = slot else { continue };
            let o = &known.obstacle;
            if cluster & (1 << k) != 0 || o.clearance_m(&goal) < l_s {
                continue;
            }
            let gate = self.is_gate(repelled, o)
                || self
                    .known
                    .iter()
                    .enumerate()
                    .filter(|(m, _)| cluster & (1 << m) != 0)
                    .filter_map(|(_, member)| member.as_ref())
                    .any(|member| self.is_gate(&member.obstacle, o));
            if !gate {
                continue;
            }
            let clearance = o.clearance_m(target);
            let safety = Circle {
                centre: o.centre,
                radius_m: o.keep_out_m + l_s,
            };
            let enters = clearance < l_s || arc.as_ref().is_some_and(|a| a.enters(&safety));
            if enters && entered.is_none_or(|(_, c)| clearance < c) {
                entered = Some((k, clearance));
            }
        }
        entered.map(|(k, _)| k)
    }

    fn advance(&mut self, dt: f64, pose: &Pose) {
        let lead = (self.reference - pose.xy).norm();
        let pace = (2.0 * (1.0 - lead / self.config.max_lead_m)).clamp(0.0, 1.0);
        let cruise = self.config.cruise_speed_mps * dt * pace;
        match self.mode {
            Mode::Line => {
                self.line_step(cruise);
                let goal = self.config.goal.xy();
                if (self.reference - goal).norm() <= EPS
                    && (pose.xy - goal).norm() <= self.config.goal_tolerance_m
                {
                    self.mode = Mode::Arrived;
                    self.events.push(Event::Arrived { t_s: pose.t_s });
                }
            }
            Mode::Repulsion => {
                let step = self.config.repulsion_speed_mps * dt * pace;
                let target = self.target;
                if move_towards(&mut self.reference, &target, step) {
                    self.start_evasion(pose.t_s);
                }
            }
            Mode::Evasion => self.arc_step(cruise, pose.t_s),
            Mode::Blocked | Mode::Arrived => {}
        }
    }

    /// Along the line: towards the point |offset| ahead of the reference's
    /// foot on the line (a 45° merge; on the line, straight ahead), never past
    /// the goal.
    fn line_step(&mut self, step: f64) {
        let start = self.config.start.xy();
        let rel = self.reference - start;
        let along = self.direction.dot(&rel);
        let offset = self.direction.perp(&rel);
        let aim_along = (along + offset.abs().max(step)).clamp(0.0, self.length_m);
        let aim = start + aim_along * self.direction;
        move_towards(&mut self.reference, &aim, step);
    }

    fn start_evasion(&mut self, t_s: f64) {
        if self.obstacle.is_none() {
            self.mode = Mode::Line;
            return;
        }
        if self.blocked {
            self.hold(t_s);
            return;
        }
        let Some(arc) = self.plan_arc(&self.circle, &self.reference, self.goal_blocked) else {
            self.mode = Mode::Line;
            return;
        };
        if arc.then == AfterArc::Blocked {
            self.blocked = true;
        }
        self.arc = Some(arc);
        self.mode = Mode::Evasion;
        self.events.push(Event::EvasionStarted {
            t_s,
            centre: arc.centre,
            radius_m: arc.radius_m,
            counter_clockwise: arc.counter_clockwise,
            end: arc.end,
        });
    }

    /// The arc round `circle`'s centre through `from` (`None` at the centre);
    /// `goal_blocked`: the goal is inside the safety circle of the trunk.
    fn plan_arc(&self, circle: &Circle, from: &Vector2<f64>, goal_blocked: bool) -> Option<Arc> {
        let centre = circle.centre;
        let radial = from - centre;
        let radius_m = radial.norm();
        if radius_m <= EPS {
            return None;
        }
        let angle_rad = radial.y.atan2(radial.x);
        let (end, then) = self.arc_end(&centre, radius_m, goal_blocked, from);
        let end_radial = end - centre;
        let counter_clockwise_sweep =
            (end_radial.y.atan2(end_radial.x) - angle_rad).rem_euclid(TAU);
        let clockwise_sweep = TAU - counter_clockwise_sweep;
        // The shorter way round; a tie passes the trunk on the right.
        let counter_clockwise = counter_clockwise_sweep <= clockwise_sweep + EPS;
        let remaining_rad = if counter_clockwise {
            counter_clockwise_sweep
        } else {
            clockwise_sweep
        };
        Some(Arc {
            centre,
            radius_m,
            angle_rad,
            remaining_rad,
            counter_clockwise,
            end,
            then,
        })
    }

    /// Where an arc of `radius_m` round `centre` from `from` ends.
    fn arc_end(
        &self,
        centre: &Vector2<f64>,
        radius_m: f64,
        goal_blocked: bool,
        from: &Vector2<f64>,
    ) -> (Vector2<f64>, AfterArc) {
        let goal = self.config.goal.xy();
        let to_goal = goal - centre;
        let nearest_goal = if to_goal.norm() > EPS {
            centre + to_goal * (radius_m / to_goal.norm())
        } else {
            *from
        };
        if goal_blocked {
            return (nearest_goal, AfterArc::Blocked);
        }
        let start = self.config.start.xy();
        let rel = centre - start;
        let centre_along = self.direction.dot(&rel);
        let offset = self.direction.perp(&rel);
        let here_along = self.direction.dot(&(from - start));
        if offset.abs() < radius_m {
            let front = centre_along + (radius_m * radius_m - offset * offset).sqrt();
            if front > here_along + EPS && front <= self.length_m + EPS {
                return (start + front * self.direction, AfterArc::Line);
            }
        }
        (nearest_goal, AfterArc::Line)
    }

    fn arc_step(&mut self, step: f64, t_s: f64) {
        let Some(arc) = self.arc.as_mut() else {
            self.mode = Mode::Line;
            return;
        };
        let delta = (step / arc.radius_m).min(arc.remaining_rad);
        arc.remaining_rad -= delta;
        arc.angle_rad += if arc.counter_clockwise { delta } else { -delta };
        if arc.remaining_rad > 0.0 {
            let (s, c) = arc.angle_rad.sin_cos();
            self.reference = arc.centre + arc.radius_m * Vector2::new(c, s);
            return;
        }
        self.reference = arc.end;
        let then = arc.then;
        self.arc = None;
        self.events.push(Event::EvasionEnded {
            t_s,
            position: self.reference,
            completed: true,
        });
        match then {
            AfterArc::Line => self.mode = Mode::Line,
            AfterArc::Blocked => self.hold(t_s),
        }
    }

    fn hold(&mut self, t_s: f64) {
        self.mode = Mode::Blocked;
        self.events.push(Event::Blocked {
            t_s,
            position: self.reference,
        });
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;
    use std::f64::consts::{FRAC_PI_2, PI};

    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    use super::super::filter::{FilterConfig, MAX_RETURNS_PER_LAP, decode, encode};
    use super::super::obstacles::DetectionConfig;
    use super::super::test_support::{Tree, scan};
    use super::*;

    /// Table 1's sample time [s].
    const DT: f64 = 0.01;
    /// The Sweep's lap at 5 Hz [s].
    const LAP_S: f64 = 0.2;
    /// §4.1's average delay from the lap to the Pixhawk [s].
    const DELAY_S: f64 = 1.5;

    fn v2(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    fn tree(x: f64, y: f64, radius_m: f64) -> Tree {
        Tree {
            centre: v2(x, y),
            radius_m,
        }
    }

    /// The obstacle a perfect sensor would report for `tree`.
    fn exact(tree: &Tree, position: &Vector2<f64>, yaw: f64) -> Obstacle {
        let rel = tree.centre - position;
        Obstacle {
            range_m: rel.norm(),
            bearing_rad: crate::wrap_angle(rel.y.atan2(rel.x) - yaw),
            radius_m: tree.radius_m,
            nearest_m: rel.norm() - tree.radius_m,
            points: 5,
        }
    }

    #[test]
    fn config_is_validated() {
        let ok = PlannerConfig::paper_flight();
        assert_eq!(ok.validate(), Ok(()));
        assert_eq!(ok.safety_distance_m, 3.0);
        let cases = [
            (
                PlannerConfig {
                    goal: Vector3::new(20.0, 0.0, 2.0),
                    ..ok.clone()
                },
                "altitude",
            ),
            (
                PlannerConfig {
                    goal: ok.start,
                    ..ok.clone()
                },
                "line",
            ),
            (
                PlannerConfig {
                    extra_radius_m: 0.0,
                    ..ok.clone()
                },
                "extra_radius_m",
            ),
            (
                PlannerConfig {
                    cruise_speed_mps: f64::NAN,
                    ..ok.clone()
                },
                "cruise_speed_mps",
            ),
            (
                PlannerConfig {
                    pose_history_s: 100.0,
                    ..ok.clone()
                },
                "pose_history_s",
            ),
            (
                PlannerConfig {
                    start: Vector3::new(f64::INFINITY, 0.0, 1.0),
                    ..ok.clone()
                },
                "start",
            ),
        ];
        for (config, what) in cases {
            assert!(Planner::new(config).is_err(), "{what}");
        }
    }

    #[test]
    fn obstacle_position_is_at_yaw_plus_bearing() {
        let p = v2(1.0, 2.0);
        let ahead = Obstacle {
            range_m: 2.0,
            bearing_rad: 0.0,
            radius_m: 0.1,
            nearest_m: 1.9,
            points: 3,
        };
        let left = Obstacle {
            bearing_rad: FRAC_PI_2,
            ..ahead
        };
        let close = |a: Vector2<f64>, b: Vector2<f64>| (a - b).norm() < 1e-12;
        assert!(close(obstacle_position(&p, 0.0, &ahead), v2(3.0, 2.0)));
        assert!(close(obstacle_position(&p, 0.0, &left), v2(1.0, 4.0)));
        assert!(close(
            obstacle_position(&p, FRAC_PI_2, &ahead),
            v2(1.0, 4.0)
        ));
        assert!(close(
            obstacle_position(&p, FRAC_PI_2, &left),
            v2(-1.0, 2.0)
        ));
        assert!(close(obstacle_position(&p, PI, &ahead), v2(-1.0, 2.0)));
        // The paper's printed eq. (19)–(20) would put the trunk ahead on +y.
        let (x, y) = (p.x + 2.0 * 0f64.sin(), p.y + 2.0 * 0f64.cos());
        assert!(close(v2(x, y), v2(1.0, 4.0)));
    }

    #[test]
    fn lidar_obstacle_lands_on_the_tree_at_any_yaw() {
        let truth = tree(5.6, 1.7, 0.15);
        let filter = FilterConfig::default();
        let detection = DetectionConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut points = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        let mut obstacles = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        for (position, yaw) in [
            (v2(3.6, 0.0), 0.0),
            (v2(3.6, 0.0), FRAC_PI_2),
            (v2(4.0, -0.5), -2.5),
            (v2(7.0, 3.0), 3.0),
            (v2(5.0, 4.0), PI),
            (v2(6.5, -0.4), 0.7),
        ] {
            let lap = scan(&position, yaw, &[truth], Some(&mut rng));
            filter.filter_lap(&lap, &mut points);
            detection.detect(&points, &mut obstacles);
            assert_eq!(obstacles.len(), 1, "{position:?} {yaw}");
            let o = obstacles[0];
            let world = obstacle_position(&position, yaw, &o);
            let error = (world - truth.centre).norm();
            eprintln!(
                "yaw {yaw:+.2} rad from ({:.1}, {:.1}): θ_obs = {:+.1}°, l_obs = {:.3} m, \
                 r_obs = {:.3} m → ({:.3}, {:.3}), error {:.3} m",
                position.x,
                position.y,
                o.bearing_rad.to_degrees(),
                o.range_m,
                o.radius_m,
                world.x,
                world.y,
                error
            );
            assert!(error < 0.06, "{error}");
        }
    }

    #[test]
    fn repulsion_point_ends_delta_r_outside_the_safety_circle() {
        let (l_s, delta_r) = (3.0, 0.3);
        // A trunk of r = 0.15 m dead ahead, centre 2 m away.
        let o = Obstacle {
            range_m: 2.0,
            bearing_rad: 0.0,
            radius_m: 0.15,
            nearest_m: 1.85,
            points: 5,
        };
        let p = v2(0.0, 0.0);
        let c = obstacle_position(&p, 0.0, &o);
        let radius = o.keep_out_radius_m() + l_s + delta_r;
        let target = repulsion_point(&p, &c, radius, &v2(-1.0, 0.0));
        assert!((target - v2(-1.45, 0.0)).norm() < 1e-12);
        let obstacle = AvoidedObstacle {
            centre: c,
            radius_m: 0.15,
            keep_out_m: o.keep_out_radius_m(),
        };
        assert!((obstacle.clearance_m(&target) - (l_s + delta_r)).abs() < 1e-12);
        // Seen at yaw π/2 the same trunk is on +y: the vehicle backs off to −y.
        let c = obstacle_position(&p, FRAC_PI_2, &o);
        let target = repulsion_point(&p, &c, radius, &v2(-1.0, 0.0));
        assert!((target - v2(0.0, -1.45)).norm() < 1e-12);
        // The printed eq. (17): move l_s − l_obs − Δr = 0.7 m away, 0.25 m
        // inside l_s: the next lap triggers again.
        let printed = p + (l_s - o.range_m - delta_r) * v2(-1.0, 0.0);
        let printed_clearance = (printed - v2(2.0, 0.0)).norm() - 0.15;
        assert!((printed_clearance - (l_s - delta_r - 0.15)).abs() < 1e-12);
        assert!(printed_clearance < l_s);
        // At the centre, along the fallback.
        let target = repulsion_point(&c, &c, 2.0, &v2(0.0, -3.0));
        assert!((target - (c + v2(0.0, -2.0))).norm() < 1e-12);
    }

    #[test]
    fn rejects_bad_inputs_before_changing_anything() {
        let mut planner = Planner::new(PlannerConfig::paper_flight()).unwrap();
        let p = Vector3::new(0.0, 0.0, 1.0);
        assert!(planner.step(0.0, p, 0.0, &[], None).is_ok());
        assert_eq!(
            planner.step(0.0, p, 0.0, &[], None),
            Err(InputError::InvalidTimeStep(0.0))
        );
        assert_eq!(
            planner.step(0.01, p, f64::NAN, &[], None),
            Err(InputError::NonFinite)
        );
        let bad = Obstacle {
            range_m: f64::NAN,
            bearing_rad: 0.0,
            radius_m: 0.0,
            nearest_m: 1.0,
            points: 1,
        };
        assert_eq!(
            planner.step(0.01, p, 0.0, &[bad], Some(0.0)),
            Err(InputError::NonFinite)
        );
        let r = planner.step(0.01, p, 0.0, &[], None).unwrap();
        assert_eq!(r.mode, Mode::Line);
        let v = DEFAULT_CRUISE_SPEED_MPS;
        assert!((r.position - Vector3::new(0.01 * v, 0.0, 1.0)).norm() < 1e-12);
        assert!((r.velocity - Vector3::new(v, 0.0, 0.0)).norm() < 1e-9);
        assert_eq!(r.yaw, 0.0);
    }

    /// A kinematic vehicle on its reference, a perfect sensor without delay:
    /// the states of Fig. 7 in order.
    #[test]
    fn dead_ahead_trunk_is_passed_on_the_right_and_the_line_rejoined() {
        let config = PlannerConfig::paper_flight();
        let mut planner = Planner::new(config.clone()).unwrap();
        let trunk = tree(6.0, 0.0, 0.15);
        let mut position = config.start;
        let mut events = Vec::new();
        let mut min_y = f64::INFINITY;
        let mut max_speed = 0.0f64;
        for k in 0..20_000 {
            let t = k as f64 * DT;
            let lap = (k % 20 == 0).then(|| exact(&trunk, &position.xy(), 0.0));
            let r = planner
                .step(t, position, 0.0, lap.as_slice(), lap.map(|_| t))
                .unwrap();
            events.extend(planner.drain_events());
            min_y = min_y.min(r.position.y);
            max_speed = max_speed.max(r.velocity.norm());
            assert_eq!(r.position.z, 1.0);
            position = r.position;
            if r.mode == Mode::Arrived {
                break;
            }
        }
        for e in &events {
            eprintln!("{:7.2} s {} {e:?}", e.t_s(), e.name());
        }
        let names: Vec<_> = events.iter().map(Event::name).collect();
        assert_eq!(
            names,
            ["repulsion", "evasion_started", "evasion_ended", "arrived"]
        );
        // Seen at clearance < 3 m: the lap at x = 2.9 (laps every 0.1 m).
        let Event::Repulsion {
            obstacle_world,
            target,
            ..
        } = events[0]
        else {
            unreachable!()
        };
        assert!((obstacle_world - trunk.centre).norm() < 1e-9);
        assert!((target - v2(2.55, 0.0)).norm() < 1e-9, "{target:?}");
        let Event::EvasionStarted {
            radius_m,
            counter_clockwise,
            end,
            ..
        } = events[1]
        else {
            unreachable!()
        };
        assert!((radius_m - 3.45).abs() < 1e-9);
        assert!(counter_clockwise, "a tie passes on the right");
        assert!((end - v2(9.45, 0.0)).norm() < 1e-9);
        assert!((min_y + 3.45).abs() < 1e-3, "{min_y}");
        assert!(max_speed <= 0.5 + 1e-9, "{max_speed}");
        assert!((position.xy() - v2(20.0, 0.0)).norm() < 1e-9);
        assert_eq!(planner.repulsions(), 1);
    }

    #[test]
    fn late_laps_are_projected_from_the_pose_at_the_lap() {
        // The vehicle drifts and turns; its pose comes from outside.
        let pose = |t: f64| (v2(0.5 * t, 0.1 * t), 0.2 * t);
        let trunk = tree(4.5, 1.0, 0.2);
        // Where the paper's current pose puts the lap's trunk.
        let seen = exact(&trunk, &pose(3.5).0, pose(3.5).1);
        let phantom = obstacle_position(&pose(5.0).0, pose(5.0).1, &seen);
        let phantom_error = (phantom - trunk.centre).norm();
        assert!(phantom_error > 0.5);
        for (mode, expected_error) in [
            (ObstaclePose::ScanTime, 0.0),
            (ObstaclePose::Current, phantom_error),
        ] {
            let mut planner = Planner::new(PlannerConfig {
                obstacle_pose: mode,
                ..PlannerConfig::paper_flight()
            })
            .unwrap();
            let mut lap = None;
            for k in 0..=500 {
                let t = k as f64 * DT;
                let (p, yaw) = pose(t);
                if k == 350 {
                    lap = Some(exact(&trunk, &p, yaw));
                }
                let deliver = k == 500;
                let obstacles = if deliver { lap.as_slice() } else { &[] };
                planner
                    .step(t, p.push(1.0), yaw, obstacles, deliver.then_some(3.5))
                    .unwrap();
            }
            let avoided = planner.obstacle().expect("a repulsion");
            let error = (avoided.centre - trunk.centre).norm();
            eprintln!(
                "{mode:?}: centre error {error:.3} m for a lap 1.5 s late \
                 (0.76 m flown, 0.3 rad turned)"
            );
            assert!((error - expected_error).abs() < 1e-9, "{mode:?} {error}");
            assert_eq!(planner.mode(), Mode::Repulsion);
            assert_eq!(planner.history_misses(), 0);
        }
        // A lap older than the history is placed from its oldest pose.
        let mut planner = Planner::new(PlannerConfig {
            pose_history_s: 1.0,
            ..PlannerConfig::paper_flight()
        })
        .unwrap();
        for k in 0..=500 {
            let t = k as f64 * DT;
            let (p, yaw) = pose(t);
            let lap = [exact(&trunk, &p, yaw)];
            let obstacles: &[Obstacle] = if k == 500 { &lap } else { &[] };
            planner
                .step(t, p.push(1.0), yaw, obstacles, (k == 500).then_some(2.0))
                .unwrap();
        }
        assert_eq!(planner.history_misses(), 1);
    }

    /// One simulated flight.
    struct Flight {
        /// (t, vehicle, reference).
        samples: Vec<(f64, Vector2<f64>, Reference)>,
        events: Vec<Event>,
        /// The smallest |p − c| − R over trees and time [m].
        min_clearance_m: f64,
        planner: Planner,
    }

    /// A kinematic vehicle that is where its last reference was, with yaw
    /// `yaw(t)`; the synthetic Sweep (1 cm noise, spurious low-health points)
    /// laps every 0.2 s; its points go through eq. (12), the 6-byte link and
    /// §4.2's detection (Table 1) and reach the planner 1.5 s later.
    fn fly(
        config: PlannerConfig,
        trees: &[Tree],
        duration_s: f64,
        yaw: impl Fn(f64) -> f64,
    ) -> Flight {
        let mut planner = Planner::new(config.clone()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let filter = FilterConfig::default();
        let detection = DetectionConfig::default();
        let mut points = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        let mut received = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        let mut obstacles = Vec::with_capacity(MAX_RETURNS_PER_LAP);
        let mut link: VecDeque<(f64, Vec<Obstacle>)> = VecDeque::new();
        let mut position = config.start;
        let mut flight = Flight {
            samples: Vec::new(),
            events: Vec::new(),
            min_clearance_m: f64::INFINITY,
            planner: planner.clone(),
        };
        let lap_steps = (LAP_S / DT).round() as usize;
        let delay_steps = (DELAY_S / DT).round() as usize;
        for k in 0..=(duration_s / DT).round() as usize {
            let t = k as f64 * DT;
            let psi = yaw(t);
            if k % lap_steps == 0 {
                let lap = scan(&position.xy(), psi, trees, Some(&mut rng));
                filter.filter_lap(&lap, &mut points);
                received.clear();
                received.extend(points.iter().map(|p| decode(&encode(p).unwrap()).unwrap()));
                detection.detect(&received, &mut obstacles);
                link.push_back((t, obstacles.clone()));
            }
            let due = link
                .front()
                .is_some_and(|(stamp, _)| ((t - stamp) / DT).round() as usize >= delay_steps);
            let lap = if due { link.pop_front() } else { None };
            let (lap_obstacles, stamp) = match &lap {
                Some((stamp, o)) => (o.as_slice(), Some(*stamp)),
                None => (&[][..], None),
            };
            let r = planner
                .step(t, position, psi, lap_obstacles, stamp)
                .unwrap();
            flight.events.extend(planner.drain_events());
            for tree in trees {
                let clearance = (position.xy() - tree.centre).norm() - tree.radius_m;
                flight.min_clearance_m = flight.min_clearance_m.min(clearance);
            }
            flight.samples.push((t, position.xy(), r));
            position = r.position;
        }
        flight.planner = planner;
        flight
    }

    fn report(name: &str, flight: &Flight, trees: &[Tree]) {
        eprintln!("--- {name}");
        for e in &flight.events {
            match *e {
                Event::Repulsion {
                    t_s,
                    obstacle_world,
                    radius_m,
                    target,
                } => {
                    let (nearest, error) = trees
                        .iter()
                        .map(|t| (t.centre, (t.centre - obstacle_world).norm()))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap();
                    eprintln!(
                        "{t_s:7.2} s repulsion from ({:.2}, {:.2}) r_obs {radius_m:.3} m \
                         [tree ({:.1}, {:.1}), error {error:.3} m] to ({:.2}, {:.2})",
                        obstacle_world.x,
                        obstacle_world.y,
                        nearest.x,
                        nearest.y,
                        target.x,
                        target.y
                    );
                }
                Event::EvasionStarted {
                    t_s,
                    centre,
                    radius_m,
                    counter_clockwise,
                    end,
                } => eprintln!(
                    "{t_s:7.2} s evasion round ({:.2}, {:.2}) at {radius_m:.2} m, {}, to \
                     ({:.2}, {:.2})",
                    centre.x,
                    centre.y,
                    if counter_clockwise { "ccw" } else { "cw" },
                    end.x,
                    end.y
                ),
                Event::EvasionEnded {
                    t_s,
                    position,
                    completed,
                } => eprintln!(
                    "{t_s:7.2} s evasion ended at ({:.2}, {:.2}){}",
                    position.x,
                    position.y,
                    if completed { "" } else { " (cut short)" }
                ),
                Event::Blocked { t_s, position } => eprintln!(
                    "{t_s:7.2} s blocked, holding ({:.2}, {:.2})",
                    position.x, position.y
                ),
                Event::Arrived { t_s } => eprintln!("{t_s:7.2} s arrived"),
            }
        }
        let (t, p, r) = flight.samples.last().unwrap();
        let max_y = flight
            .samples
            .iter()
            .map(|s| s.1.y)
            .fold(f64::NAN, f64::max);
        let min_y = flight
            .samples
            .iter()
            .map(|s| s.1.y)
            .fold(f64::NAN, f64::min);
        eprintln!(
            "end {t:.1} s at ({:.2}, {:.2}) mode {}; y in [{min_y:.2}, {max_y:.2}] m; min \
             clearance to a trunk {:.2} m; {} repulsions; reference path {:.1} m",
            p.x,
            p.y,
            r.mode.as_str(),
            flight.min_clearance_m,
            flight.planner.repulsions(),
            path_length(flight)
        );
    }

    fn path_length(flight: &Flight) -> f64 {
        flight
            .samples
            .windows(2)
            .map(|w| (w[1].2.position - w[0].2.position).norm())
            .sum()
    }

    fn max_speed(flight: &Flight) -> f64 {
        flight
            .samples
            .iter()
            .map(|s| s.2.velocity.norm())
            .fold(0.0, f64::max)
    }

    /// Trees along §6's flight, the first one at (5.6, 1.7) as in Fig. 15,
    /// their trigger circles (l_s from the trunk) apart.
    fn orchard() -> Vec<Tree> {
        vec![
            tree(5.6, 1.7, 0.15),
            tree(12.0, -1.2, 0.2),
            tree(17.5, 2.6, 0.12),
        ]
    }

    fn assert_flew_past(flight: &Flight, trees: &[Tree]) {
        assert!(flight.min_clearance_m >= 0.3, "{}", flight.min_clearance_m);
        assert!(max_speed(flight) <= 0.5 + 1e-9);
        // Left the line …
        let max_offset = flight
            .samples
            .iter()
            .map(|s| s.1.y.abs())
            .fold(0.0, f64::max);
        assert!(max_offset > 1.0, "{max_offset}");
        // … and came back to it after the last arc.
        let last_arc_end = flight
            .events
            .iter()
            .rev()
            .find_map(|e| match e {
                Event::EvasionEnded {
                    t_s,
                    completed: true,
                    ..
                } => Some(*t_s),
                _ => None,
            })
            .expect("an arc flown to its end");
        assert!(
            flight
                .samples
                .iter()
                .any(|(t, p, r)| *t > last_arc_end && r.mode == Mode::Line && p.y.abs() < 1e-6)
        );
        // Every tree was repelled from.
        for tree in trees {
            assert!(
                flight.events.iter().any(|e| matches!(e,
                    Event::Repulsion { obstacle_world, .. }
                        if (obstacle_world - tree.centre).norm() < 0.3)),
                "{tree:?}"
            );
        }
        let (_, p, r) = flight.samples.last().unwrap();
        assert_eq!(r.mode, Mode::Arrived);
        assert!(p.x >= 19.5 && (p - v2(20.0, 0.0)).norm() <= 0.3);
        assert!(flight.events.iter().any(|e| e.name() == "arrived"));
        assert_eq!(flight.planner.history_misses(), 0);
    }

    #[test]
    fn flight_past_the_trees_with_late_laps() {
        let trees = orchard();
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |_| 0.0);
        report("orchard, yaw 0, laps 1.5 s late", &flight, &trees);
        assert_flew_past(&flight, &trees);
        // With the history, late laps of a trunk already left do not re-trigger:
        // one repulsion per tree.
        assert_eq!(flight.planner.repulsions(), trees.len());
        // Isolated trees: the paper's evasion, no cluster.
        assert_eq!(flight.planner.cluster_repulsions(), 0);
        assert_eq!(flight.planner.known_trunks().count(), trees.len());

        // The same with the vehicle yawing ±0.3 rad.
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |t| {
            0.3 * (0.4 * t).sin()
        });
        report("orchard, yaw ±0.3 rad, laps 1.5 s late", &flight, &trees);
        assert_flew_past(&flight, &trees);
    }

    #[test]
    fn flight_between_two_trees_closer_than_twice_l_s() {
        // 5.6 m apart, 6.3 m of trigger circles: no way between them keeps
        // l_s from both, and the repulsions hand the vehicle back and forth
        // until it is through.
        let trees = vec![
            tree(5.6, 1.7, 0.15),
            tree(12.0, -1.2, 0.2),
            tree(17.0, 2.6, 0.12),
        ];
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |_| 0.0);
        report("close pair, laps 1.5 s late", &flight, &trees);
        assert_flew_past(&flight, &trees);
        // Each hand-over gains ground (13 at the default 0.2 m/s, 8 at
        // 0.5 m/s): a bounded number, not a loop.
        assert!(flight.planner.repulsions() <= 16);
    }

    /// Through `trees`, within `within_s`, never closer than the X550's
    /// body radius (0.4 m) to a trunk; the gate's pair evaded as a cluster.
    fn assert_went_round_the_gate(flight: &Flight, trees: &[Tree], within_s: f64) {
        assert_flew_past(flight, trees);
        assert!(flight.min_clearance_m >= 0.4, "{}", flight.min_clearance_m);
        let arrived = flight
            .events
            .iter()
            .find_map(|e| match e {
                Event::Arrived { t_s } => Some(*t_s),
                _ => None,
            })
            .expect("arrived");
        assert!(arrived < within_s, "{arrived}");
        assert!(flight.planner.cluster_repulsions() >= 1);
        assert!(
            flight.planner.repulsions() <= 8,
            "{}",
            flight.planner.repulsions()
        );
        // The cluster's arc encloses both trunks' arc circles.
        assert!(flight.events.iter().any(|e| matches!(e,
            Event::EvasionStarted { centre, radius_m, .. }
                if trees.iter().all(|t| (t.centre - centre).norm() + t.radius_m + 3.3
                    <= radius_m + 0.1))));
    }

    #[test]
    fn flight_through_a_gate_narrower_than_twice_l_s_goes_round_the_pair() {
        // 3.4 m between the centres, 2.9 m between the trunks: every point
        // between them is inside both safety circles.
        let trees = vec![tree(6.0, 1.6, 0.2), tree(6.5, -1.8, 0.3)];
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |_| 0.0);
        report("gate of 2.9 m, laps 1.5 s late", &flight, &trees);
        assert_went_round_the_gate(&flight, &trees, 250.0);

        // Forest seed 7's first pair: a thick trunk by the start.
        let trees = vec![tree(3.5, -1.6, 0.5), tree(5.9, 2.1, 0.3)];
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |_| 0.0);
        report("forest seed 7's gate, laps 1.5 s late", &flight, &trees);
        assert_went_round_the_gate(&flight, &trees, 250.0);

        // The gate again, yawing.
        let trees = vec![tree(6.0, 1.6, 0.2), tree(6.5, -1.8, 0.3)];
        let flight = fly(PlannerConfig::paper_flight(), &trees, 300.0, |t| {
            0.3 * (0.4 * t).sin()
        });
        report("gate of 2.9 m, yaw ±0.3 rad", &flight, &trees);
        assert_went_round_the_gate(&flight, &trees, 250.0);
    }

    #[test]
    fn arc_enters_a_disc_only_where_it_sweeps() {
        // A quarter arc from +x counter-clockwise to +y round the origin, r = 3.
        let arc = Arc {
            centre: v2(0.0, 0.0),
            radius_m: 3.0,
            angle_rad: 0.0,
            remaining_rad: FRAC_PI_2,
            counter_clockwise: true,
            end: v2(0.0, 3.0),
            then: AfterArc::Line,
        };
        let disc = |x: f64, y: f64, r: f64| Circle {
            centre: v2(x, y),
            radius_m: r,
        };
        assert!(arc.enters(&disc(2.2, 2.2, 0.5)));
        assert!(!arc.enters(&disc(-2.2, 2.2, 0.5)));
        assert!(!arc.enters(&disc(2.2, -2.2, 0.5)));
        // Near the start, on either side of it.
        assert!(arc.enters(&disc(3.0, -0.3, 0.5)));
        assert!(!arc.enters(&disc(3.0, -0.6, 0.5)));
        // Inside or outside the arc circle without touching it.
        assert!(!arc.enters(&disc(0.5, 0.5, 1.0)));
        assert!(!arc.enters(&disc(5.0, 5.0, 1.0)));
        assert!(arc.enters(&disc(0.0, 0.0, 4.0)));
        // The same quarter clockwise: from +x to −y.
        let cw = Arc {
            counter_clockwise: false,
            ..arc
        };
        assert!(cw.enters(&disc(2.2, -2.2, 0.5)));
        assert!(!cw.enters(&disc(2.2, 2.2, 0.5)));
        // A disc on the rest of the circle, past the arc's end.
        assert!(!arc.enters(&disc(-3.0, 0.0, 1.0)));
        assert!(
            Arc {
                remaining_rad: PI + 0.5,
                ..arc
            }
            .enters(&disc(-3.0, 0.0, 1.0))
        );
    }

    #[test]
    fn enclosing_circle_holds_both() {
        let a = Circle {
            centre: v2(0.0, 0.0),
            radius_m: 3.5,
        };
        let b = Circle {
            centre: v2(4.0, 0.0),
            radius_m: 3.0,
        };
        let c = a.enclosing(&b);
        assert!((c.radius_m - 5.25).abs() < 1e-12);
        assert!((c.centre - v2(1.75, 0.0)).norm() < 1e-12);
        assert_eq!(b.enclosing(&a), c);
        let inner = Circle {
            centre: v2(0.5, 0.0),
            radius_m: 1.0,
        };
        assert_eq!(a.enclosing(&inner), a);
        assert_eq!(inner.enclosing(&a), a);
    }

    #[test]
    fn flight_with_the_papers_current_pose() {
        let trees = orchard();
        let config = PlannerConfig {
            obstacle_pose: ObstaclePose::Current,
            ..PlannerConfig::paper_flight()
        };
        let flight = fly(config, &trees, 200.0, |_| 0.0);
        report(
            "orchard, current pose (paper), laps 1.5 s late",
            &flight,
            &trees,
        );
        // Late laps keep re-triggering, but the vehicle stays clear and the
        // references bounded.
        assert!(flight.min_clearance_m >= 0.3, "{}", flight.min_clearance_m);
        assert!(max_speed(&flight) <= 0.5 + 1e-9);
        assert!(flight.planner.repulsions() > trees.len());
        assert!(
            flight
                .samples
                .iter()
                .all(|s| s.2.position.xy().norm() < 40.0)
        );
    }

    #[test]
    fn trees_at_the_goal_stop_the_vehicle_short_of_y_0() {
        for (name, trees) in [
            (
                "one tree by the goal",
                vec![tree(5.6, 1.7, 0.15), tree(20.0, -2.0, 0.15)],
            ),
            (
                "two trees round the goal",
                vec![
                    tree(5.6, 1.7, 0.15),
                    tree(20.0, -2.0, 0.15),
                    tree(21.8, 1.6, 0.2),
                ],
            ),
        ] {
            let flight = fly(PlannerConfig::paper_flight(), &trees, 200.0, |_| 0.0);
            report(name, &flight, &trees);
            let (_, p, r) = *flight.samples.last().unwrap();
            assert_eq!(r.mode, Mode::Blocked, "{name}");
            assert!(flight.planner.is_blocked());
            assert!(flight.min_clearance_m >= 0.3, "{name}");
            assert!(max_speed(&flight) <= 0.5 + 1e-9);
            assert!((p.x - 20.0).abs() < 2.5, "{name}: {p:?}");
            assert!(p.y.abs() > 1.0, "{name}: {p:?}");
            assert!(flight.planner.repulsions() <= 6, "{name}");
            // Settled: the reference stands still for the last 30 s.
            let settled = flight.samples.iter().rev().take(3000);
            assert!(settled.clone().all(|s| s.2.velocity.norm() == 0.0));
            assert!(settled.clone().all(|s| (s.1 - p).norm() < 1e-9));
            assert!(path_length(&flight) < 60.0, "{name}");
        }
    }
}
