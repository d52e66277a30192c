//! The ground station's mission: the paper's Matlab controller (§IV–V) as one
//! pure step per 0.1 s control period.
//!
//! Each [`Station::step`] takes the motion-capture poses of both robots and
//! returns the UGV's control-point velocity reference (its own frame) and the
//! Bebop's normalised autopilot input:
//!
//! * h₁ = the Pioneer's control point ([`super::pioneer::control_point`], z₁ = 0),
//!   h₂ = the Bebop's mocap position, q = f(x) (eq. 2); the path tracker gives
//!   c_n, ψ_T and ñ for h₁ (§IV-A).
//! * V_d by the [`SpeedRule`] (UGV task Follow) or 0 (Stop, and §V-A's "at this
//!   stage V_d = 0"); V_e by eq. (7); q̇_d by eq. (6) (in Touchdown plus the
//!   descent's ρ̇_d, β̇_d); q_d = [c_n, shape].
//! * q̇_r (eq. 4) → ẋ_r (eq. 10) → v_r₁, v_r₂ (eq. 11–13); ψ̇_r (eq. 14–17);
//!   u = the dynamic compensation (eq. 18) of v_r₂ = [v_r₂, ψ̇_r].
//!
//! The mission is a list of [`Step`]s, each a UAV task and a UGV task:
//!
//! ```text
//! Navigate step: Navigate (the navigation formation q_dn) for for_s
//! Land step:     Approach (the landing formation q_dl) ─within the tolerance
//!                for 1 s─▶ Touchdown (descend at v_td behind the UGV) ─land
//!                detector─▶ Landed (u = 0) for for_s (None: to the end)
//! after the last step: Done (UGV reference 0, UAV input 0)
//! ```
//!
//! The UGV follows its step's task in every phase (the paper's UAV lands on a
//! moving UGV, which keeps following the path, §V-B).
//!
//! Ambiguities of the paper resolved here (each marked "Choice" where it is
//! implemented):
//! * Estimates are raw backward differences over the control period, as the
//!   paper says (ψ̇₁ "by numerically differentiating its orientation", the
//!   UAV's velocities "by numerically deriving the position data"), and v̇_r₂
//!   likewise; no filter. With 2 mm / 0.1° mocap noise the UAV's normalised
//!   input chatters (rms change per period ≈ 0.34 forward, 0.36 left, about
//!   half of it the reference's genuine jerk in the bends), but path errors,
//!   formation offsets and the landing spot are the same as without noise
//!   to within millimetres, so a moving average was not needed. v₂ is
//!   rotated into the UAV's frame by its yaw at the newer sample.
//! * ψ̇_d₁ of eq. (15), "the desired rotational speed" of the UGV, is the one
//!   its velocity controller will command: v_r₁,y / a.
//! * The paper does not say how the UAV touches down (presumably the Bebop's
//!   land command). Here: once the UAV is within the approach tolerance of
//!   the landing formation for 1 s, the target height above the UGV sinks at
//!   the touchdown speed, at the landing formation's horizontal offset, until
//!   a PX4-style land detector sees that the UAV stopped descending although
//!   told to.
//! * The approach is measured against the landing formation around the UGV's
//!   actual control point h₁, not around c_n: it is the UGV that the UAV lands
//!   on, and a UGV driving along a bend lags c_n by ñ.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Vector2, Vector3, Vector4, Vector6};

use super::compensation::DynamicCompensation;
use super::law::{
    Gains, SpeedRule, desired_formation_velocity, formation_error, formation_velocity, path_speed,
    robot_velocities, to_robot_frames, yaw_rate_reference,
};
use super::path::{FigureEight, PathPoint, PathTracker};
use super::pioneer::{CONTROL_POINT_M, control_point};
use super::virtual_structure::{BETA, RHO, direct, inverse};
use crate::{InputError, wrap_angle};

/// The paper's control period [s] (§IV-E: "the sampling rate of 0.1 seconds").
pub const CONTROL_PERIOD_S: f64 = 0.1;
/// Choice: how long the UAV must stay within the approach tolerance before it
/// touches down [s].
pub const APPROACH_HOLD_S: f64 = 1.0;
/// Choice (PX4-style land detector): the UAV counts as stopped while its
/// vertical speed relative to the UGV is below this [m/s] … The speed is a
/// difference of two mocap heights 0.1 s apart: with OptiTrack's 2 mm σ it has
/// 0.028 m/s σ, so the bound sits at 3.5 σ (at 0.05 m/s a drone resting on
/// the platform read as moving one sample in twelve, and waited for three quiet
/// ones in a row).
pub const LAND_DETECT_SPEED_MPS: f64 = 0.1;
/// … for this long [s] …
pub const LAND_DETECT_HOLD_S: f64 = 0.3;
/// … while told to descend: its target height is at least this far below it
/// [m].
pub const LAND_DETECT_MARGIN_M: f64 = 0.02;
/// Choice: a landed UAV has taken off once this far above where it landed [m].
pub const TAKEOFF_CLIMB_M: f64 = 0.1;
/// Choice: a UAV first seen lower than this [m] counts as landed (on the floor
/// or on a ground robot: the lab's are at most 0.27 m tall), so that its
/// first climb is reported as a takeoff.
pub const START_LANDED_MAX_HEIGHT_M: f64 = 0.3;
/// Slack on the phase timers, for sample times that are sums of 0.1 s [s].
const TIME_SLACK_S: f64 = 1e-9;
/// Events held without allocating between two drains (a step records at most
/// four).
const EVENT_CAPACITY: usize = 16;

/// What the UAV does in a step (§V-A's two desired formations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UavTask {
    /// Keep the navigation formation q_dn (a landed UAV takes off for it).
    Navigate,
    /// Approach the landing formation q_dl, touch down, stay landed.
    Land,
}

/// What the UGV does in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UgvTask {
    /// Follow the path at V_d of the speed rule.
    Follow,
    /// V_d = 0: hold c_n (§V-A: "at this stage V_d = 0 m/s").
    Stop,
}

/// One step of the mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub uav: UavTask,
    pub ugv: UgvTask,
    /// Navigate: the step's duration [s]. Land: how long the UAV stays landed
    /// before the next step [s]. `None` (only on the last step): until the run
    /// ends.
    pub for_s: Option<f64>,
}

impl Step {
    /// A Navigate step of `for_s` seconds.
    pub fn navigate(ugv: UgvTask, for_s: f64) -> Self {
        Self {
            uav: UavTask::Navigate,
            ugv,
            for_s: Some(for_s),
        }
    }

    /// A Land step, landed for `for_s` seconds (`None`: to the end).
    pub fn land(ugv: UgvTask, for_s: Option<f64>) -> Self {
        Self {
            uav: UavTask::Land,
            ugv,
            for_s,
        }
    }
}

/// The desired azimuth α_d of a formation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaReference {
    /// A constant [rad].
    Fixed(f64),
    /// ψ₁ + π: the UAV behind the UGV (§V-A's q_dl).
    BehindUgv,
}

impl AlphaReference {
    /// α_d [rad] in (−π, π] for the UGV's yaw `ugv_yaw`.
    pub fn alpha_rad(&self, ugv_yaw: f64) -> f64 {
        match *self {
            Self::Fixed(alpha) => wrap_angle(alpha),
            Self::BehindUgv => wrap_angle(ugv_yaw + PI),
        }
    }
}

/// The shape part [ρ_d α_d β_d] of a desired formation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormationShape {
    /// ρ_d [m].
    pub rho_m: f64,
    /// α_d.
    pub alpha: AlphaReference,
    /// β_d [rad].
    pub beta_rad: f64,
}

impl FormationShape {
    /// q_dn of §V-A: 1.2 m straight above the UGV (ρ = 1.2 m, α = 0, β = π/2).
    pub fn navigation() -> Self {
        Self {
            rho_m: 1.2,
            alpha: AlphaReference::Fixed(0.0),
            beta_rad: FRAC_PI_2,
        }
    }

    /// q_dl of §V-A: ρ = 0.75 m, α = ψ₁ + π, β = 4π/9, "which centers the UAV
    /// on the platform on the top of the UGV" (0.13 m behind the control
    /// point, 0.74 m up).
    pub fn landing() -> Self {
        Self {
            rho_m: 0.75,
            alpha: AlphaReference::BehindUgv,
            beta_rad: 4.0 * PI / 9.0,
        }
    }

    /// [ρ_d α_d β_d] for the UGV's yaw.
    pub fn shape(&self, ugv_yaw: f64) -> Vector3<f64> {
        Vector3::new(self.rho_m, self.alpha.alpha_rad(ugv_yaw), self.beta_rad)
    }

    /// Where this formation puts the UAV for the virtual robot at `h1`.
    pub fn uav_position(&self, h1: &Vector3<f64>, ugv_yaw: f64) -> Vector3<f64> {
        let s = self.shape(ugv_yaw);
        inverse(&Vector6::new(h1.x, h1.y, h1.z, s.x, s.y, s.z)).1
    }

    fn validate(&self, name: &'static str) -> Result<(), StationConfigError> {
        positive(self.rho_m, name)?;
        let alpha_finite = match self.alpha {
            AlphaReference::Fixed(a) => a.is_finite(),
            AlphaReference::BehindUgv => true,
        };
        if !alpha_finite || !(-FRAC_PI_2..=FRAC_PI_2).contains(&self.beta_rad) {
            return Err(StationConfigError::Shape(name));
        }
        Ok(())
    }
}

/// The ground station's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct StationConfig {
    pub path: FigureEight,
    pub speed: SpeedRule,
    /// e_c of eq. (7) [m].
    pub path_error_threshold_m: f64,
    /// a, the Pioneer's control point ahead of its axle [m].
    pub control_point_m: f64,
    pub gains: Gains,
    /// q_dn's shape.
    pub navigation: FormationShape,
    /// q_dl's shape (its β must be > 0: above the UGV).
    pub landing: FormationShape,
    /// v_td, the sink rate of the touchdown's target height [m/s].
    pub touchdown_descent_mps: f64,
    /// The UAV is at the landing formation when both its horizontal and its
    /// vertical distance to it are below this [m].
    pub approach_tolerance_m: f64,
    pub steps: Vec<Step>,
}

/// Choice: e_c of eq. (7) [m]. The paper does not give it and studies only the
/// formation already on the path (§IV-A), so e_c must not act there: 0.5 m
/// brings back a formation thrown well off the path, yet stays below the figure
/// eight's half-width (0.8 m) so the way back is to the nearer branch. A
/// tighter e_c (the Pioneer's size, 0.27 m) would stop a formation that merely
/// lags in a bend, and hide the errors §V-A compares.
pub const DEFAULT_PATH_ERROR_THRESHOLD_M: f64 = 0.5;
/// Choice: the touchdown's sink rate, an autopilot's usual landing speed
/// (0.3–0.5 m/s) at its gentle end [m/s].
pub const DEFAULT_TOUCHDOWN_DESCENT_MPS: f64 = 0.3;
/// Choice: the approach tolerance [m].
pub const DEFAULT_APPROACH_TOLERANCE_M: f64 = 0.05;

impl StationConfig {
    /// §V-A: follow the figure eight at a constant V_d = 0.45 m/s for 30 s,
    /// then land on the static UGV and stay there.
    pub fn static_landing() -> Self {
        Self {
            path: FigureEight::default(),
            speed: SpeedRule::Constant { speed_mps: 0.45 },
            path_error_threshold_m: DEFAULT_PATH_ERROR_THRESHOLD_M,
            control_point_m: CONTROL_POINT_M,
            gains: Gains::default(),
            navigation: FormationShape::navigation(),
            landing: FormationShape::landing(),
            touchdown_descent_mps: DEFAULT_TOUCHDOWN_DESCENT_MPS,
            approach_tolerance_m: DEFAULT_APPROACH_TOLERANCE_M,
            steps: vec![
                Step::navigate(UgvTask::Follow, 30.0),
                Step::land(UgvTask::Stop, None),
            ],
        }
    }

    /// §V-B with the cautious speed rule, V_dmax = 0.5 m/s: take off from the
    /// static UGV, navigate, land on the moving UGV, ride along, take off from
    /// it, and after some seconds land on the UGV stopped. Choice: the paper
    /// gives no durations; here 5 s static takeoff, 25 s navigation, 10 s
    /// landed, 15 s navigation, then the final landing.
    pub fn moving_landing() -> Self {
        Self {
            speed: SpeedRule::Cautious { max_speed_mps: 0.5 },
            steps: vec![
                Step::navigate(UgvTask::Stop, 5.0),
                Step::navigate(UgvTask::Follow, 25.0),
                Step::land(UgvTask::Follow, Some(10.0)),
                Step::navigate(UgvTask::Follow, 15.0),
                Step::land(UgvTask::Stop, None),
            ],
            ..Self::static_landing()
        }
    }
}

/// A rejected [`StationConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StationConfigError {
    #[error("a mission needs at least one step")]
    NoSteps,
    #[error("step {0} is not the last one, so it needs a duration (for_s)")]
    OpenEndedStep(usize),
    #[error("step {0}: for_s must be finite and > 0")]
    StepDuration(usize),
    #[error("{0} must be finite and > 0")]
    NotPositive(&'static str),
    #[error("{0}: α must be finite and β within [−π/2, π/2] (the landing's > 0)")]
    Shape(&'static str),
}

fn positive(value: f64, name: &'static str) -> Result<(), StationConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(StationConfigError::NotPositive(name))
    }
}

impl StationConfig {
    /// Checks every value (see [`StationConfigError`]).
    pub fn validate(&self) -> Result<(), StationConfigError> {
        if self.steps.is_empty() {
            return Err(StationConfigError::NoSteps);
        }
        for (i, step) in self.steps.iter().enumerate() {
            match step.for_s {
                None if i + 1 < self.steps.len() => {
                    return Err(StationConfigError::OpenEndedStep(i));
                }
                Some(d) if !(d.is_finite() && d > 0.0) => {
                    return Err(StationConfigError::StepDuration(i));
                }
                _ => {}
            }
        }
        if !self.path.is_valid() {
            return Err(StationConfigError::NotPositive("path"));
        }
        positive(self.speed.max_speed_mps(), "speed")?;
        positive(self.path_error_threshold_m, "path_error_threshold_m")?;
        positive(self.control_point_m, "control_point_m")?;
        if !self.gains.is_valid() {
            return Err(StationConfigError::NotPositive("gains"));
        }
        self.navigation.validate("navigation")?;
        self.landing.validate("landing")?;
        if self.landing.beta_rad <= 0.0 {
            return Err(StationConfigError::Shape("landing"));
        }
        positive(self.touchdown_descent_mps, "touchdown_descent_mps")?;
        positive(self.approach_tolerance_m, "approach_tolerance_m")
    }
}

/// One motion-capture sample of both robots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Sim time [s]; must increase from step to step.
    pub t_s: f64,
    /// The Pioneer's body (axle) centre, world [m].
    pub ugv_position: Vector2<f64>,
    /// ψ₁ [rad].
    pub ugv_yaw: f64,
    /// The Bebop's bottom centre, world [m].
    pub uav_position: Vector3<f64>,
    /// ψ₂ [rad].
    pub uav_yaw: f64,
}

impl Observation {
    fn is_finite(&self) -> bool {
        self.ugv_position
            .iter()
            .chain(self.uav_position.iter())
            .chain([self.t_s, self.ugv_yaw, self.uav_yaw].iter())
            .all(|v| v.is_finite())
    }
}

/// Where the mission is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// A Navigate step: the navigation formation.
    Navigate,
    /// A Land step, before touchdown: the landing formation.
    Approach,
    /// A Land step, descending onto the UGV.
    Touchdown,
    /// A Land step, down on the UGV: UAV input zero.
    Landed,
    /// After the last step: UGV reference zero, UAV input zero.
    Done,
}

impl Phase {
    /// Every phase's name, in the order of the variants.
    pub const NAMES: [&'static str; 5] = ["navigate", "approach", "touchdown", "landed", "done"];

    /// Snake-case name, for logs.
    pub fn as_str(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }
}

/// What a step computed, for logs and plots (the paper's Fig. 6–16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub t_s: f64,
    /// The step's index (the number of steps once Done).
    pub step: usize,
    pub phase: Phase,
    /// q = f(x), eq. (2).
    pub q: Vector6<f64>,
    /// q_d.
    pub q_desired: Vector6<f64>,
    /// q̃ = q_d − q (α̃ wrapped); its shape part is zero while Landed, where it
    /// has no meaning (§V-B: "there are no errors associated with the shape").
    pub q_error: Vector6<f64>,
    /// c_n, ψ_T, ñ.
    pub path: PathPoint,
    /// V_d [m/s].
    pub desired_speed_mps: f64,
    /// V_e [m/s], eq. (7).
    pub path_speed_mps: f64,
    /// The ψ̇₁ estimate [rad/s].
    pub ugv_yaw_rate_radps: f64,
    /// v_r₂ = [forward, left, up, yaw rate] in the UAV's frame (zero while
    /// Landed and Done).
    pub uav_reference: Vector4<f64>,
    /// The v₂ estimate, same frame.
    pub uav_velocity: Vector4<f64>,
}

/// The station's output for one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// v_r₁'s (forward, left): the control point's velocity reference in the
    /// UGV's frame [m/s] (to [`super::pioneer::unicycle_command`]).
    pub ugv_reference: Vector2<f64>,
    /// The Bebop autopilot's normalised input u ∈ [−1, 1]⁴ (eq. 18).
    pub uav_input: Vector4<f64>,
    /// The autopilot is to hover (hold its horizontal position itself) rather
    /// than fly `uav_input`'s tilt: landed, or the mission done.
    pub uav_hover: bool,
    pub status: Status,
}

/// A transition of the mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// Step `step` started.
    StepStarted { step: usize, t_s: f64 },
    /// The UAV was at the landing formation long enough: descending.
    TouchdownStarted { t_s: f64 },
    /// The land detector fired.
    Landed { t_s: f64 },
    /// A landed UAV climbed [`TAKEOFF_CLIMB_M`] above where it landed.
    TookOff { t_s: f64 },
}

impl Event {
    pub fn t_s(&self) -> f64 {
        match *self {
            Self::StepStarted { t_s, .. }
            | Self::TouchdownStarted { t_s }
            | Self::Landed { t_s }
            | Self::TookOff { t_s } => t_s,
        }
    }

    /// Snake-case name, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::StepStarted { .. } => "step_started",
            Self::TouchdownStarted { .. } => "touchdown_started",
            Self::Landed { .. } => "landed",
            Self::TookOff { .. } => "took_off",
        }
    }
}

/// The previous step's sample, for the backward differences.
#[derive(Debug, Clone, Copy)]
struct Previous {
    t_s: f64,
    ugv_yaw: f64,
    uav_position: Vector3<f64>,
    uav_yaw: f64,
}

/// The touchdown's desired shape and its rates at one instant.
#[derive(Debug, Clone, Copy)]
struct Descent {
    rho: f64,
    beta: f64,
    rho_dot: f64,
    beta_dot: f64,
    /// The target height above the UGV's plane [m].
    height: f64,
}

/// The ground station. Nothing allocates after [`Station::new`] as long as the
/// events are drained (each step records at most four; sixteen fit).
#[derive(Debug, Clone)]
pub struct Station {
    config: StationConfig,
    tracker: PathTracker,
    compensation: DynamicCompensation,
    previous: Option<Previous>,
    /// v_r₂ of the previous step; `None` restarts its differentiator.
    uav_reference: Option<Vector4<f64>>,
    /// Whether the first observation was taken.
    started: bool,
    /// Put back mid-mission by [`Station::resume`]: the first observation does
    /// not start the mission over.
    resumed: bool,
    step: usize,
    phase: Phase,
    step_started_s: f64,
    touchdown_started_s: f64,
    landed_s: f64,
    aligned_since_s: Option<f64>,
    still_since_s: Option<f64>,
    /// Where the UAV is down (its height), until it takes off.
    landed_height_m: Option<f64>,
    events: Vec<Event>,
}

impl Station {
    pub fn new(config: StationConfig) -> Result<Self, StationConfigError> {
        config.validate()?;
        let phase = Self::first_phase(&config.steps[0]);
        Ok(Self {
            tracker: PathTracker::new(config.path),
            compensation: DynamicCompensation::bebop(config.gains.ld),
            config,
            previous: None,
            uav_reference: None,
            started: false,
            resumed: false,
            step: 0,
            phase,
            step_started_s: 0.0,
            touchdown_started_s: 0.0,
            landed_s: 0.0,
            aligned_since_s: None,
            still_since_s: None,
            landed_height_m: None,
            events: Vec::with_capacity(EVENT_CAPACITY),
        })
    }

    /// A station restarted mid-mission, put back where its predecessor's
    /// `events` left the mission instead of flying it from its first step again:
    /// in the last step started, a navigation keeping its start time, a landing
    /// that had landed staying landed from then (one that had not approaches
    /// again: a descent is a thing of the moment). A UAV first seen low counts as
    /// landed, as at a start.
    pub fn resume(config: StationConfig, events: &[Event]) -> Result<Self, StationConfigError> {
        let mut station = Self::new(config)?;
        let Some((at, step, started_s)) =
            events.iter().enumerate().rev().find_map(|(i, e)| match *e {
                Event::StepStarted { step, t_s } => Some((i, step, t_s)),
                _ => None,
            })
        else {
            return Ok(station);
        };
        station.resumed = true;
        let Some(current) = station.config.steps.get(step).copied() else {
            station.step = station.config.steps.len();
            station.phase = Phase::Done;
            return Ok(station);
        };
        station.step = step;
        station.step_started_s = started_s;
        station.phase = Self::first_phase(&current);
        let landed_s = events[at..].iter().rev().find_map(|e| match *e {
            Event::Landed { t_s } => Some(t_s),
            _ => None,
        });
        if let (UavTask::Land, Some(landed_s)) = (current.uav, landed_s) {
            station.phase = Phase::Landed;
            station.landed_s = landed_s;
        }
        Ok(station)
    }

    fn first_phase(step: &Step) -> Phase {
        match step.uav {
            UavTask::Navigate => Phase::Navigate,
            UavTask::Land => Phase::Approach,
        }
    }

    pub fn config(&self) -> &StationConfig {
        &self.config
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The current step's index (the number of steps once Done).
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// The events recorded since the last drain, in time order.
    pub fn drain_events(&mut self) -> impl Iterator<Item = Event> + '_ {
        self.events.drain(..)
    }

    /// One control period. A non-finite observation or a time that does not
    /// increase is rejected before anything changes.
    pub fn step(&mut self, obs: &Observation) -> Result<Command, InputError> {
        if !obs.is_finite() {
            return Err(InputError::NonFinite);
        }
        let dt = match self.previous {
            Some(p) => {
                let dt = obs.t_s - p.t_s;
                if dt <= 0.0 {
                    return Err(InputError::InvalidTimeStep(dt));
                }
                Some(dt)
            }
            None => None,
        };
        // Choice: raw backward differences over the period, as the paper says;
        // zero on the first step.
        let (ugv_yaw_rate, uav_velocity) = match (self.previous, dt) {
            (Some(p), Some(dt)) => {
                let world = (obs.uav_position - p.uav_position) / dt;
                let (s, c) = obs.uav_yaw.sin_cos();
                let velocity = Vector4::new(
                    c * world.x + s * world.y,
                    -s * world.x + c * world.y,
                    world.z,
                    wrap_angle(obs.uav_yaw - p.uav_yaw) / dt,
                );
                (wrap_angle(obs.ugv_yaw - p.ugv_yaw) / dt, velocity)
            }
            _ => (0.0, Vector4::zeros()),
        };

        let a = self.config.control_point_m;
        let h1 = control_point(&obs.ugv_position, obs.ugv_yaw, a).push(0.0);
        let h2 = obs.uav_position;
        let q = direct(&h1, &h2);
        let path = match self.tracker.last_s() {
            Some(_) => self.tracker.nearest(&h1),
            None => self.tracker.start(&h1, obs.ugv_yaw),
        };

        self.advance(obs, &h1, &uav_velocity);

        let ugv_task = self.config.steps.get(self.step).map(|s| s.ugv);
        let v_d = match ugv_task {
            Some(UgvTask::Follow) => self.config.speed.desired_speed(ugv_yaw_rate),
            Some(UgvTask::Stop) | None => 0.0,
        };
        let v_e = path_speed(v_d, path.distance_m, self.config.path_error_threshold_m);
        let mut q_dot_d = desired_formation_velocity(v_e, path.heading_rad);
        let shape = match self.phase {
            Phase::Navigate | Phase::Done => self.config.navigation.shape(obs.ugv_yaw),
            Phase::Approach | Phase::Landed => self.config.landing.shape(obs.ugv_yaw),
            Phase::Touchdown => {
                let descent = self.descent(obs.t_s);
                q_dot_d[RHO] = descent.rho_dot;
                q_dot_d[BETA] = descent.beta_dot;
                Vector3::new(
                    descent.rho,
                    self.config.landing.alpha.alpha_rad(obs.ugv_yaw),
                    descent.beta,
                )
            }
        };
        let c_n = path.point;
        let q_d = Vector6::new(c_n.x, c_n.y, c_n.z, shape.x, shape.y, shape.z);
        let mut q_error = formation_error(&q, &q_d);
        let gains = &self.config.gains;
        let q_dot_r = formation_velocity(&q, &q_d, &q_dot_d, gains);
        let x_dot_r = robot_velocities(&q, &q_dot_r);
        let (v_r1, v_r2) = to_robot_frames(&x_dot_r, obs.ugv_yaw, obs.uav_yaw);
        // Choice: ψ̇_d₁ of eq. (15) is the UGV's commanded rotation, v_r₁,y / a.
        let ugv_yaw_rate_desired = v_r1.y / a;
        let yaw_rate = yaw_rate_reference(
            obs.ugv_yaw,
            obs.uav_yaw,
            ugv_yaw_rate_desired,
            gains.l3,
            gains.l4,
        );
        let mut uav_reference = Vector4::new(v_r2.x, v_r2.y, v_r2.z, yaw_rate);
        let mut ugv_reference = v_r1.xy();
        let uav_hover = matches!(self.phase, Phase::Landed | Phase::Done);
        let uav_input = match self.phase {
            Phase::Landed | Phase::Done => {
                // Landed: motors idle on the UGV (u_z ≤ 0); Done: hover if
                // airborne. The differentiator restarts from the next flight.
                if self.phase == Phase::Landed {
                    q_error.fixed_rows_mut::<3>(RHO).fill(0.0);
                } else {
                    ugv_reference = Vector2::zeros();
                }
                uav_reference = Vector4::zeros();
                self.uav_reference = None;
                Vector4::zeros()
            }
            Phase::Navigate | Phase::Approach | Phase::Touchdown => {
                // Choice: v̇_r₂ by the same backward difference; zero on the
                // first step of a flight (the first step, and after Landed:
                // the reference starts from nothing, its step no derivative).
                let v_r_dot = match (self.uav_reference, dt) {
                    (Some(previous), Some(dt)) => (uav_reference - previous) / dt,
                    _ => Vector4::zeros(),
                };
                self.uav_reference = Some(uav_reference);
                self.compensation
                    .normalised_input(&v_r_dot, &uav_reference, &uav_velocity)
            }
        };
        self.previous = Some(Previous {
            t_s: obs.t_s,
            ugv_yaw: obs.ugv_yaw,
            uav_position: obs.uav_position,
            uav_yaw: obs.uav_yaw,
        });
        Ok(Command {
            ugv_reference,
            uav_input,
            uav_hover,
            status: Status {
                t_s: obs.t_s,
                step: self.step,
                phase: self.phase,
                q,
                q_desired: q_d,
                q_error,
                path,
                desired_speed_mps: v_d,
                path_speed_mps: v_e,
                ugv_yaw_rate_radps: ugv_yaw_rate,
                uav_reference,
                uav_velocity,
            },
        })
    }

    /// The mission's transitions at this sample.
    fn advance(&mut self, obs: &Observation, h1: &Vector3<f64>, uav_velocity: &Vector4<f64>) {
        let t = obs.t_s;
        let z2 = obs.uav_position.z;
        if !self.started {
            self.started = true;
            // Choice: a UAV first seen this low is on the floor or on a UGV.
            if z2 < START_LANDED_MAX_HEIGHT_M {
                self.landed_height_m = Some(z2);
            }
            if !self.resumed {
                self.start_step(0, t);
            }
        }
        if let Some(landed_z) = self.landed_height_m
            && self.phase != Phase::Landed
            && z2 > landed_z + TAKEOFF_CLIMB_M
        {
            self.landed_height_m = None;
            self.events.push(Event::TookOff { t_s: t });
        }
        match self.phase {
            Phase::Navigate => {
                let for_s = self.config.steps[self.step].for_s;
                if for_s.is_some_and(|d| t - self.step_started_s >= d - TIME_SLACK_S) {
                    self.start_step(self.step + 1, t);
                }
            }
            Phase::Approach => {
                // Choice: around the UGV's own control point (module docs).
                let target = self.config.landing.uav_position(h1, obs.ugv_yaw);
                let offset = obs.uav_position - target;
                let tolerance = self.config.approach_tolerance_m;
                if offset.xy().norm() < tolerance && offset.z.abs() < tolerance {
                    let since = *self.aligned_since_s.get_or_insert(t);
                    if t - since >= APPROACH_HOLD_S - TIME_SLACK_S {
                        self.phase = Phase::Touchdown;
                        self.touchdown_started_s = t;
                        self.still_since_s = None;
                        self.events.push(Event::TouchdownStarted { t_s: t });
                    }
                } else {
                    self.aligned_since_s = None;
                }
            }
            Phase::Touchdown => {
                // Choice: PX4-style — stopped (relative to the UGV, whose z is
                // 0) although told to go lower.
                let target = self.descent(t).height;
                let told = target <= z2 - h1.z - LAND_DETECT_MARGIN_M;
                if told && uav_velocity.z.abs() < LAND_DETECT_SPEED_MPS {
                    let since = *self.still_since_s.get_or_insert(t);
                    if t - since >= LAND_DETECT_HOLD_S - TIME_SLACK_S {
                        self.phase = Phase::Landed;
                        self.landed_s = t;
                        self.landed_height_m = Some(z2);
                        self.events.push(Event::Landed { t_s: t });
                    }
                } else {
                    self.still_since_s = None;
                }
            }
            Phase::Landed => {
                let for_s = self.config.steps[self.step].for_s;
                if for_s.is_some_and(|d| t - self.landed_s >= d - TIME_SLACK_S) {
                    self.start_step(self.step + 1, t);
                }
            }
            Phase::Done => {}
        }
    }

    fn start_step(&mut self, step: usize, t: f64) {
        self.step = step;
        self.step_started_s = t;
        self.aligned_since_s = None;
        self.still_since_s = None;
        match self.config.steps.get(step) {
            Some(s) => {
                self.phase = Self::first_phase(s);
                self.events.push(Event::StepStarted { step, t_s: t });
            }
            None => {
                self.step = self.config.steps.len();
                self.phase = Phase::Done;
            }
        }
    }

    /// Choice: the touchdown keeps the landing formation's horizontal offset
    /// d = ρ_l cos β_l and sinks its height h = ρ_l sin β_l − v_td (t − t₀),
    /// i.e. ρ_d = √(d² + h²), β_d = atan2(h, d), with ρ̇_d = h ḣ / ρ_d,
    /// β̇_d = d ḣ / ρ_d² as feed-forward. The target keeps sinking through the
    /// platform and the UGV's plane, as an autopilot descends until its land
    /// detector fires: stopping it at the platform would step the feed-forward
    /// to zero there, and the derivative of that step (eq. 18's v̇_r) is a climb
    /// command that lifts the drone off the platform it just touched. It stops
    /// only as far below the UGV's plane as it started above (h = −ρ_l sin β_l),
    /// for a drone that never lands.
    fn descent(&self, t: f64) -> Descent {
        let landing = &self.config.landing;
        let (sb, cb) = landing.beta_rad.sin_cos();
        let (d, h0) = (landing.rho_m * cb, landing.rho_m * sb);
        let v = self.config.touchdown_descent_mps;
        let height = (h0 - v * (t - self.touchdown_started_s)).max(-h0);
        let height_rate = if height > -h0 { -v } else { 0.0 };
        let rho = d.hypot(height);
        let (rho_dot, beta_dot) = if rho > 1e-9 {
            (height * height_rate / rho, d * height_rate / (rho * rho))
        } else {
            (0.0, 0.0)
        };
        Descent {
            rho,
            beta: height.atan2(d),
            rho_dot,
            beta_dot,
            height,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(steps: Vec<Step>) -> StationConfig {
        StationConfig {
            steps,
            ..StationConfig::static_landing()
        }
    }

    /// A UGV standing with its control point at the origin (on the path),
    /// facing along the path's tangent there.
    struct Script {
        station: Station,
        t: f64,
        ugv_yaw: f64,
        ugv_position: Vector2<f64>,
    }

    impl Script {
        fn new(steps: Vec<Step>) -> Self {
            let c = FigureEight::default();
            let ugv_yaw = c.heading(0.0);
            let ugv_position = -CONTROL_POINT_M * Vector2::new(ugv_yaw.cos(), ugv_yaw.sin());
            Self {
                station: Station::new(config(steps)).unwrap(),
                t: 0.0,
                ugv_yaw,
                ugv_position,
            }
        }

        fn h1(&self) -> Vector3<f64> {
            Vector3::zeros()
        }

        fn landing_spot(&self) -> Vector3<f64> {
            FormationShape::landing().uav_position(&self.h1(), self.ugv_yaw)
        }

        fn observe(&mut self, uav: Vector3<f64>) -> Command {
            let obs = Observation {
                t_s: self.t,
                ugv_position: self.ugv_position,
                ugv_yaw: self.ugv_yaw,
                uav_position: uav,
                uav_yaw: self.ugv_yaw,
            };
            self.t = ((self.t + CONTROL_PERIOD_S) * 10.0).round() / 10.0;
            self.station.step(&obs).unwrap()
        }

        fn events(&mut self) -> Vec<Event> {
            self.station.drain_events().collect()
        }
    }

    #[test]
    fn the_paper_s_shapes() {
        let n = FormationShape::navigation();
        let above = n.uav_position(&Vector3::new(1.0, 2.0, 0.0), 0.7);
        assert!((above - Vector3::new(1.0, 2.0, 1.2)).norm() < 1e-12);
        let l = FormationShape::landing();
        let behind = l.uav_position(&Vector3::zeros(), FRAC_PI_2);
        let d = 0.75 * (4.0 * PI / 9.0).cos();
        assert!((behind - Vector3::new(0.0, -d, 0.75 * (4.0 * PI / 9.0).sin())).norm() < 1e-12);
        assert!((d - 0.1302).abs() < 1e-4);
        assert_eq!(l.alpha.alpha_rad(PI), wrap_angle(2.0 * PI));
        assert_eq!(AlphaReference::Fixed(3.0 * PI).alpha_rad(1.0), PI);
    }

    #[test]
    fn bad_configs_are_rejected() {
        let cases: Vec<(StationConfig, StationConfigError)> = vec![
            (config(vec![]), StationConfigError::NoSteps),
            (
                config(vec![
                    Step::land(UgvTask::Stop, None),
                    Step::navigate(UgvTask::Follow, 3.0),
                ]),
                StationConfigError::OpenEndedStep(0),
            ),
            (
                config(vec![Step::navigate(UgvTask::Follow, 0.0)]),
                StationConfigError::StepDuration(0),
            ),
            (
                config(vec![
                    Step::navigate(UgvTask::Follow, 1.0),
                    Step::land(UgvTask::Stop, Some(f64::NAN)),
                ]),
                StationConfigError::StepDuration(1),
            ),
            (
                StationConfig {
                    path_error_threshold_m: -0.1,
                    ..StationConfig::static_landing()
                },
                StationConfigError::NotPositive("path_error_threshold_m"),
            ),
            (
                StationConfig {
                    speed: SpeedRule::Cautious {
                        max_speed_mps: f64::INFINITY,
                    },
                    ..StationConfig::static_landing()
                },
                StationConfigError::NotPositive("speed"),
            ),
            (
                StationConfig {
                    path: FigureEight {
                        period: 0.0,
                        ..FigureEight::default()
                    },
                    ..StationConfig::static_landing()
                },
                StationConfigError::NotPositive("path"),
            ),
            (
                StationConfig {
                    gains: Gains {
                        l2: Vector6::zeros(),
                        ..Gains::default()
                    },
                    ..StationConfig::static_landing()
                },
                StationConfigError::NotPositive("gains"),
            ),
            (
                StationConfig {
                    landing: FormationShape {
                        beta_rad: 0.0,
                        ..FormationShape::landing()
                    },
                    ..StationConfig::static_landing()
                },
                StationConfigError::Shape("landing"),
            ),
            (
                StationConfig {
                    navigation: FormationShape {
                        beta_rad: 2.0,
                        ..FormationShape::navigation()
                    },
                    ..StationConfig::static_landing()
                },
                StationConfigError::Shape("navigation"),
            ),
            (
                StationConfig {
                    touchdown_descent_mps: 0.0,
                    ..StationConfig::static_landing()
                },
                StationConfigError::NotPositive("touchdown_descent_mps"),
            ),
        ];
        for (config, error) in cases {
            assert_eq!(Station::new(config).unwrap_err(), error);
        }
        assert!(Station::new(StationConfig::static_landing()).is_ok());
        assert!(Station::new(StationConfig::moving_landing()).is_ok());
        assert_eq!(
            StationConfigError::OpenEndedStep(2).to_string(),
            "step 2 is not the last one, so it needs a duration (for_s)"
        );
    }

    #[test]
    fn bad_observations_are_rejected_and_change_nothing() {
        let mut s = Script::new(StationConfig::static_landing().steps);
        let first = s.observe(Vector3::new(0.0, 0.0, 1.2));
        let before = s.station.clone();
        let bad = Observation {
            t_s: 0.1,
            ugv_position: s.ugv_position,
            ugv_yaw: f64::NAN,
            uav_position: Vector3::zeros(),
            uav_yaw: 0.0,
        };
        assert_eq!(s.station.step(&bad), Err(InputError::NonFinite));
        let stale = Observation {
            t_s: 0.0,
            ugv_yaw: 0.0,
            ..bad
        };
        assert!(matches!(
            s.station.step(&stale),
            Err(InputError::InvalidTimeStep(dt)) if dt == 0.0
        ));
        assert_eq!(format!("{:?}", s.station), format!("{before:?}"));
        assert_eq!(first.status.phase, Phase::Navigate);
    }

    #[test]
    fn the_first_step_of_the_paper_s_formation_commands_the_equations() {
        let mut s = Script::new(StationConfig::static_landing().steps);
        // UAV 1 m above the control point: ρ̃ = 0.2, nothing else.
        let cmd = s.observe(Vector3::new(0.0, 0.0, 1.0));
        let st = cmd.status;
        assert!(st.path.distance_m < 1e-9);
        assert_eq!((st.desired_speed_mps, st.path_speed_mps), (0.45, 0.45));
        assert!((st.q_error - Vector6::new(0.0, 0.0, 0.0, 0.2, 0.0, 0.0)).norm() < 1e-9);
        // The UGV: V_e along the tangent, which it faces: straight ahead.
        assert!((cmd.ugv_reference - Vector2::new(0.45, 0.0)).norm() < 1e-9);
        // The UAV: the UGV's velocity plus 3 tanh(0.2) up.
        let up = 3.0 * 0.2f64.tanh();
        let v_r2 = Vector4::new(0.45, 0.0, up, 0.0);
        assert!(
            (st.uav_reference - v_r2).norm() < 1e-9,
            "{}",
            st.uav_reference
        );
        let k = super::super::compensation::BEBOP_K;
        // 2·0.45/K₁ = 1.07: clipped to the autopilot's 1.
        let u = Vector4::new(1.0, 0.0, 1.8 * up / k[4], 0.0);
        assert!((cmd.uav_input - u).norm() < 1e-9, "{}", cmd.uav_input);
    }

    #[test]
    fn a_land_step_approaches_touches_down_lands_and_moves_on() {
        let mut s = Script::new(vec![
            Step::navigate(UgvTask::Follow, 1.0),
            Step::land(UgvTask::Stop, Some(2.0)),
            Step::navigate(UgvTask::Stop, 1.0),
        ]);
        let spot = s.landing_spot();
        // On the ground at the start: taken for landed.
        s.observe(Vector3::new(0.5, 0.5, 0.0));
        assert_eq!(s.events(), vec![Event::StepStarted { step: 0, t_s: 0.0 }]);
        // Climbing: TookOff once 0.1 m up.
        s.observe(Vector3::new(0.5, 0.5, 0.05));
        s.observe(Vector3::new(0.5, 0.5, 0.12));
        assert_eq!(s.events(), vec![Event::TookOff { t_s: 0.2 }]);
        while s.t < 1.0 - 1e-9 {
            assert_eq!(
                s.observe(spot + Vector3::new(0.3, 0.0, 0.0)).status.phase,
                Phase::Navigate
            );
        }
        // 1 s: the Land step starts; away from the spot it keeps approaching.
        let cmd = s.observe(spot + Vector3::new(0.3, 0.0, 0.0));
        assert_eq!((cmd.status.phase, cmd.status.step), (Phase::Approach, 1));
        assert_eq!(s.events(), vec![Event::StepStarted { step: 1, t_s: 1.0 }]);
        // V_d = 0 (Stop) and the landing formation.
        assert_eq!(cmd.status.desired_speed_mps, 0.0);
        assert!((cmd.status.q_desired[RHO] - 0.75).abs() < 1e-12);
        // Within tolerance from 1.1 s: touchdown 1 s later, at 2.1 s.
        let mut t_touchdown = None;
        while t_touchdown.is_none() {
            let cmd = s.observe(spot + Vector3::new(0.03, 0.0, -0.03));
            if cmd.status.phase == Phase::Touchdown {
                t_touchdown = Some(cmd.status.t_s);
            }
            assert!(s.t < 3.0);
        }
        assert_eq!(t_touchdown, Some(2.1));
        assert_eq!(s.events(), vec![Event::TouchdownStarted { t_s: 2.1 }]);
        // Descending as told: the target sinks at 0.3 m/s, ρ_d and β_d with it.
        let mut z = spot.z;
        let mut cmd = s.observe(Vector3::new(spot.x, spot.y, z));
        let h = 0.75 * (4.0 * PI / 9.0).sin() - 0.3 * 0.1;
        let d = 0.75 * (4.0 * PI / 9.0).cos();
        assert!((cmd.status.q_desired[RHO] - d.hypot(h)).abs() < 1e-9);
        assert!((cmd.status.q_desired[BETA] - h.atan2(d)).abs() < 1e-9);
        assert!(
            cmd.status.uav_reference.z < -0.25,
            "{}",
            cmd.status.uav_reference
        );
        while z > 0.25 {
            z -= 0.03;
            cmd = s.observe(Vector3::new(spot.x, spot.y, z));
            assert_eq!(cmd.status.phase, Phase::Touchdown);
        }
        // Resting on the platform: still for 0.3 s (the first still sample
        // starts the timer) → Landed.
        let mut landed = None;
        for k in 0..6 {
            cmd = s.observe(Vector3::new(spot.x, spot.y, z));
            if cmd.status.phase == Phase::Landed && landed.is_none() {
                landed = Some(k);
            }
        }
        // Sample 0 is the first still one (the last drop was the sample
        // before): it starts the timer, 0.3 s later sample 3 fires.
        assert_eq!(landed, Some(3));
        assert_eq!(cmd.uav_input, Vector4::zeros());
        assert_eq!(
            cmd.status.q_error.fixed_rows::<3>(RHO).into_owned(),
            Vector3::zeros()
        );
        let landed_t = match s.events()[..] {
            [Event::Landed { t_s }] => t_s,
            ref e => panic!("{e:?}"),
        };
        // Landed for 2 s, then the last Navigate step commands a climb.
        let mut next = None;
        while next.is_none() {
            cmd = s.observe(Vector3::new(spot.x, spot.y, z));
            if cmd.status.phase == Phase::Navigate {
                next = Some(cmd.status.t_s);
                assert!(cmd.uav_input.z > 0.0);
            } else {
                assert_eq!(cmd.uav_input, Vector4::zeros());
            }
        }
        assert!((next.unwrap() - landed_t - 2.0).abs() < 1e-9);
        assert_eq!(
            s.events(),
            vec![Event::StepStarted {
                step: 2,
                t_s: next.unwrap()
            }]
        );
        cmd = s.observe(Vector3::new(spot.x, spot.y, z + 0.11));
        assert_eq!(
            s.events(),
            vec![Event::TookOff {
                t_s: cmd.status.t_s
            }]
        );
        // After the last step: Done, nothing commanded.
        while cmd.status.phase != Phase::Done {
            cmd = s.observe(Vector3::new(spot.x, spot.y, 1.0));
        }
        assert_eq!(cmd.status.step, 3);
        assert_eq!(
            (cmd.ugv_reference, cmd.uav_input),
            (Vector2::zeros(), Vector4::zeros())
        );
        assert_eq!(s.station.phase().as_str(), "done");
    }

    #[test]
    fn a_uav_following_the_descent_is_not_taken_for_landed() {
        let mut s = Script::new(vec![Step::land(UgvTask::Stop, None)]);
        let spot = s.landing_spot();
        for _ in 0..11 {
            s.observe(spot);
        }
        assert_eq!(s.station.phase(), Phase::Touchdown);
        s.events();
        // On the touchdown's first sample the target is where the UAV is: not
        // told to descend yet, so hovering there starts no timer.
        assert!(s.station.still_since_s.is_none());
        // Lagging one period behind the descent (still at the spot 0.1 s in,
        // the target 3 cm below: the timer starts), then sinking at the
        // commanded 0.3 m/s all the way down: never landed.
        let mut z = spot.z;
        assert_eq!(s.observe(spot).status.phase, Phase::Touchdown);
        assert!(s.station.still_since_s.is_some());
        for _ in 0..30 {
            z -= 0.03;
            let cmd = s.observe(Vector3::new(spot.x, spot.y, z));
            assert_eq!(cmd.status.phase, Phase::Touchdown);
        }
        assert!(s.events().is_empty());
    }

    #[test]
    fn phase_names() {
        let names: Vec<_> = [
            Phase::Navigate,
            Phase::Approach,
            Phase::Touchdown,
            Phase::Landed,
            Phase::Done,
        ]
        .iter()
        .map(Phase::as_str)
        .collect();
        assert_eq!(names, Phase::NAMES);
        assert_eq!(Event::TookOff { t_s: 1.0 }.name(), "took_off");
    }

    #[test]
    fn a_resumed_station_goes_on_in_the_step_its_events_left() {
        let steps = StationConfig::moving_landing().steps;
        let resumed = |events: &[Event], t: f64| {
            let mut script = Script::new(steps.clone());
            script.station = Station::resume(config(steps.clone()), events).unwrap();
            script.t = t;
            script
        };
        // Navigating in step 1 (started at 5 s, 25 s long): it is not started over.
        let navigating = [
            Event::StepStarted { step: 0, t_s: 0.0 },
            Event::TookOff { t_s: 0.4 },
            Event::StepStarted { step: 1, t_s: 5.0 },
        ];
        let mut script = resumed(&navigating, 29.8);
        let above = script.h1() + Vector3::new(0.0, 0.0, 1.2);
        let command = script.observe(above);
        assert_eq!(
            (command.status.step, command.status.phase),
            (1, Phase::Navigate)
        );
        assert!(script.events().is_empty());
        script.observe(above);
        script.observe(above);
        assert_eq!(
            script.events(),
            vec![Event::StepStarted { step: 2, t_s: 30.0 }]
        );
        // Landed in step 2 (10 s from its landing at 34.5 s): riding on, then on.
        let landed = [
            navigating.as_slice(),
            &[
                Event::StepStarted { step: 2, t_s: 30.0 },
                Event::TouchdownStarted { t_s: 32.5 },
                Event::Landed { t_s: 34.5 },
            ],
        ]
        .concat();
        let mut script = resumed(&landed, 44.4);
        let spot = Vector3::new(0.0, 0.0, 0.237);
        assert_eq!(script.observe(spot).status.phase, Phase::Landed);
        script.observe(spot);
        assert_eq!(
            script.events(),
            vec![Event::StepStarted { step: 3, t_s: 44.5 }]
        );
        // No step started: a fresh start.
        let mut script = resumed(&[], 0.0);
        script.observe(above);
        assert_eq!(
            script.events(),
            vec![Event::StepStarted { step: 0, t_s: 0.0 }]
        );
    }
}
