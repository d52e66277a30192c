//! PX4-style failsafe state machines, in simulated time.
//!
//! ```text
//! command ─▶ CommandAgeGate::accept(now, stamp) ─ Ok ─▶ act on it
//!                 └─ last_accepted_ns ──────────▶ VehicleInputs::last_command_ns
//! mocap pose ─ sim time of the last valid sample ─▶ VehicleInputs::last_pose_ns
//! battery ─ below threshold (PX4 BAT_CRIT_THR) ──▶ VehicleInputs::battery_low
//! VehicleFailsafe::update(now, inputs) ─▶ Continue | HoldPosition | Land
//!                                         (+ a Transition to log, once)
//! ```
//!
//! * [`CommandAgeGate`]: rejects stale, future and replayed commands, so no
//!   command older than `max_age_s` is acted upon and a healed link does not
//!   replay its backlog.
//! * [`DatalinkFailsafe`]: mission-server link loss, PX4 `COM_DL_LOSS_T` with
//!   `NAV_DLL_ACT` = Land, preceded by a hold of `COM_FAIL_ACT_T`.
//! * [`PoseSourceFailsafe`]: motion-capture loss, PX4 `COM_POS_FS_DELAY`, then
//!   dead reckoning for a bounded time (like `EKF2_NOAID_TOUT`), then Land.
//! * [`UgvStaleStop`]: the ground robot stops on a stale command or target
//!   (like `COM_OF_LOSS_T`).
//! * [`VehicleFailsafe`]: the drone's merge of the above with a battery check,
//!   the leader algorithm of uav-ugv-leader-follower Fig. 3.6 (battery level,
//!   communication and localization checked; land on a problem). Its flying
//!   altitude check is a mission precondition (take off to ≥ 0.5 m), not a
//!   failsafe, and stays with the mission logic.
//!
//! Conventions:
//! * Every time is simulated time in nanoseconds (`u64`), passed in. Configs
//!   hold seconds (`f64`, from the scenario file), converted once by the
//!   constructors, which reject values that are not finite, negative, zero
//!   where zero would never be nominal, or above [`MAX_TIMEOUT_S`].
//! * A timeout `T` fires when the silence reaches it: at `last + T − 1 ns` the
//!   machine is still nominal, at `last + T` it is in failsafe. Modes follow
//!   from the silence, not from the update cadence, so one late update may go
//!   from nominal straight to land.
//! * A `now_ns` earlier than a previous call's is taken as the latest seen: sim
//!   time does not run backwards, and a failsafe must not unwind because of it.
//! * Actions are ordered by severity as in PX4 (Hold < Land); where several
//!   apply, the most severe wins.
//! * The outputs map onto `ipc_schema::FailsafeState`: Continue → `Nominal`,
//!   HoldPosition → `Hold`, Land → `Land`, [`UgvAction::Stop`] → `Stopped`.

/// Longest accepted timeout in s (about 31.7 years): sums of two timeouts stay
/// well inside `u64` nanoseconds.
pub const MAX_TIMEOUT_S: f64 = 1.0e9;

const NS_PER_S: f64 = 1.0e9;

/// A rejected failsafe configuration; `field` names the offending config field.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FailsafeConfigError {
    #[error("{field} must be finite and at least 1 ns, got {value_s} s")]
    NotPositive { field: &'static str, value_s: f64 },
    #[error("{field} must be finite and ≥ 0 s, got {value_s} s")]
    Negative { field: &'static str, value_s: f64 },
    #[error("{field} must be at most {MAX_TIMEOUT_S} s, got {value_s} s")]
    TooLong { field: &'static str, value_s: f64 },
}

/// Whether a timeout may be zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Zero {
    Allowed,
    Rejected,
}

/// Converts a timeout in seconds to nanoseconds (rounded), validating it.
fn timeout_ns(field: &'static str, value_s: f64, zero: Zero) -> Result<u64, FailsafeConfigError> {
    let invalid = match zero {
        Zero::Allowed => FailsafeConfigError::Negative { field, value_s },
        Zero::Rejected => FailsafeConfigError::NotPositive { field, value_s },
    };
    if !value_s.is_finite() || value_s < 0.0 {
        return Err(invalid);
    }
    if value_s > MAX_TIMEOUT_S {
        return Err(FailsafeConfigError::TooLong { field, value_s });
    }
    // In [0, 1e18]: the cast is exact up to rounding of the product.
    let ns = (value_s * NS_PER_S).round() as u64;
    if ns == 0 && zero == Zero::Rejected {
        return Err(invalid);
    }
    Ok(ns)
}

/// Stage of a [`TwoStageTimeout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Nominal,
    Degraded,
    Final,
}

/// The machine behind [`DatalinkFailsafe`] and [`PoseSourceFailsafe`]:
/// silence ≥ `first_ns` → Degraded, silence ≥ `first_ns + second_ns` → Final,
/// Final latched unless `recover_from_final`.
#[derive(Debug, Clone, Copy)]
struct TwoStageTimeout {
    first_ns: u64,
    final_ns: u64,
    recover_from_final: bool,
    stage: Stage,
    /// `now_ns` of the first update: the reference while nothing was received.
    origin_ns: Option<u64>,
    latest_now_ns: u64,
}

impl TwoStageTimeout {
    fn new(first_ns: u64, second_ns: u64, recover_from_final: bool) -> Self {
        Self {
            first_ns,
            final_ns: first_ns.saturating_add(second_ns),
            recover_from_final,
            stage: Stage::Nominal,
            origin_ns: None,
            latest_now_ns: 0,
        }
    }

    fn update(&mut self, now_ns: u64, last_ns: Option<u64>) -> Stage {
        let now_ns = now_ns.max(self.latest_now_ns);
        self.latest_now_ns = now_ns;
        let origin_ns = *self.origin_ns.get_or_insert(now_ns);
        let silence_ns = now_ns.saturating_sub(last_ns.unwrap_or(origin_ns));
        let stage = if silence_ns >= self.final_ns {
            Stage::Final
        } else if silence_ns >= self.first_ns {
            Stage::Degraded
        } else {
            Stage::Nominal
        };
        if self.stage != Stage::Final || self.recover_from_final {
            self.stage = stage;
        }
        self.stage
    }

    fn reset(&mut self) {
        *self = Self {
            stage: Stage::Nominal,
            origin_ns: None,
            latest_now_ns: 0,
            ..*self
        };
    }
}

/// [`DatalinkFailsafe`] settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatalinkFailsafeConfig {
    /// Silence before holding (s), > 0 (PX4 `COM_DL_LOSS_T`, default 10 s).
    pub loss_timeout_s: f64,
    /// Hold before landing (s), ≥ 0; 0 lands at once (PX4 `COM_FAIL_ACT_T`,
    /// default 5 s, then `NAV_DLL_ACT` = 3 Land).
    pub hold_then_land_s: f64,
    /// Whether a fresh command ends a landing already begun. PX4 keeps landing
    /// (its datalink Land clears only on a mode change or disarm), hence
    /// `false` by default; the landing then ends only with
    /// [`DatalinkFailsafe::reset`].
    pub recover_from_land: bool,
}

impl Default for DatalinkFailsafeConfig {
    /// PX4's defaults.
    fn default() -> Self {
        Self {
            loss_timeout_s: 10.0,
            hold_then_land_s: 5.0,
            recover_from_land: false,
        }
    }
}

impl DatalinkFailsafeConfig {
    pub fn validate(&self) -> Result<(), FailsafeConfigError> {
        self.timeouts_ns().map(|_| ())
    }

    fn timeouts_ns(&self) -> Result<(u64, u64), FailsafeConfigError> {
        Ok((
            timeout_ns("loss_timeout_s", self.loss_timeout_s, Zero::Rejected)?,
            timeout_ns("hold_then_land_s", self.hold_then_land_s, Zero::Allowed)?,
        ))
    }
}

/// What the mission-server link allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DatalinkMode {
    #[default]
    Nominal,
    /// No command for `loss_timeout_s`: hold position at the current estimate.
    Hold,
    /// No command for `loss_timeout_s + hold_then_land_s`: land.
    Land,
}

/// Mission-server link-loss failsafe (PX4 `COM_DL_LOSS_T`, `COM_FAIL_ACT_T`,
/// `NAV_DLL_ACT` = Land): Nominal → Hold → Land as the silence since the last
/// accepted command grows. A fresh command in Hold returns to Nominal; in Land
/// only with [`DatalinkFailsafeConfig::recover_from_land`]. Before any command
/// the silence counts from the first update.
#[derive(Debug, Clone)]
pub struct DatalinkFailsafe {
    config: DatalinkFailsafeConfig,
    timeout: TwoStageTimeout,
}

impl DatalinkFailsafe {
    pub fn new(config: DatalinkFailsafeConfig) -> Result<Self, FailsafeConfigError> {
        let (loss_ns, hold_ns) = config.timeouts_ns()?;
        Ok(Self {
            config,
            timeout: TwoStageTimeout::new(loss_ns, hold_ns, config.recover_from_land),
        })
    }

    pub fn config(&self) -> &DatalinkFailsafeConfig {
        &self.config
    }

    /// The mode of the last update (Nominal before the first).
    pub fn mode(&self) -> DatalinkMode {
        Self::mode_of(self.timeout.stage)
    }

    /// `last_command_ns`: sim time at which the last command was accepted
    /// ([`CommandAgeGate::last_accepted_ns`]), `None` if none yet.
    pub fn update(&mut self, now_ns: u64, last_command_ns: Option<u64>) -> DatalinkMode {
        Self::mode_of(self.timeout.update(now_ns, last_command_ns))
    }

    /// Back to Nominal, the silence counting again from the next update
    /// (after landing and disarming, before the next flight).
    pub fn reset(&mut self) {
        self.timeout.reset();
    }

    fn mode_of(stage: Stage) -> DatalinkMode {
        match stage {
            Stage::Nominal => DatalinkMode::Nominal,
            Stage::Degraded => DatalinkMode::Hold,
            Stage::Final => DatalinkMode::Land,
        }
    }
}

/// [`PoseSourceFailsafe`] settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSourceFailsafeConfig {
    /// Pose silence before dead reckoning (s), > 0; short, like PX4
    /// `COM_POS_FS_DELAY` (default 1 s), since the position loop is blind.
    pub pose_timeout_s: f64,
    /// Dead reckoning on the last estimate before landing (s), ≥ 0 (the
    /// role of PX4 `EKF2_NOAID_TOUT`).
    pub estimate_hold_s: f64,
}

impl Default for PoseSourceFailsafeConfig {
    /// For 100 Hz mocap: 20 missed samples, then 1 s on the estimate (our
    /// choice; PX4's 1 s and 5 s assume an IMU-aided estimator).
    fn default() -> Self {
        Self {
            pose_timeout_s: 0.2,
            estimate_hold_s: 1.0,
        }
    }
}

impl PoseSourceFailsafeConfig {
    pub fn validate(&self) -> Result<(), FailsafeConfigError> {
        self.timeouts_ns().map(|_| ())
    }

    fn timeouts_ns(&self) -> Result<(u64, u64), FailsafeConfigError> {
        Ok((
            timeout_ns("pose_timeout_s", self.pose_timeout_s, Zero::Rejected)?,
            timeout_ns("estimate_hold_s", self.estimate_hold_s, Zero::Allowed)?,
        ))
    }
}

/// What the pose source allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PoseSourceMode {
    #[default]
    Nominal,
    /// No pose for `pose_timeout_s`: dead-reckon on the last estimate, i.e.
    /// keep the last setpoint ([`crate::position_hold::PositionHold`] repeats
    /// its last command while the pose is invalid).
    HoldOnEstimate,
    /// No pose for `pose_timeout_s + estimate_hold_s`: land (latched).
    Land,
}

/// Localization-loss failsafe (PX4 `COM_POS_FS_DELAY`, then `EKF2_NOAID_TOUT`
/// worth of dead reckoning): Nominal → HoldOnEstimate → Land as the silence
/// since the last valid pose grows. A pose in HoldOnEstimate returns to
/// Nominal; Land is latched until [`PoseSourceFailsafe::reset`]. Before any
/// pose the silence counts from the first update.
#[derive(Debug, Clone)]
pub struct PoseSourceFailsafe {
    config: PoseSourceFailsafeConfig,
    timeout: TwoStageTimeout,
}

impl PoseSourceFailsafe {
    pub fn new(config: PoseSourceFailsafeConfig) -> Result<Self, FailsafeConfigError> {
        let (pose_ns, hold_ns) = config.timeouts_ns()?;
        Ok(Self {
            config,
            timeout: TwoStageTimeout::new(pose_ns, hold_ns, false),
        })
    }

    pub fn config(&self) -> &PoseSourceFailsafeConfig {
        &self.config
    }

    /// The mode of the last update (Nominal before the first).
    pub fn mode(&self) -> PoseSourceMode {
        Self::mode_of(self.timeout.stage)
    }

    /// `last_pose_ns`: sim time of the last valid pose sample, `None` if none yet.
    pub fn update(&mut self, now_ns: u64, last_pose_ns: Option<u64>) -> PoseSourceMode {
        Self::mode_of(self.timeout.update(now_ns, last_pose_ns))
    }

    /// Back to Nominal, the silence counting again from the next update.
    pub fn reset(&mut self) {
        self.timeout.reset();
    }

    fn mode_of(stage: Stage) -> PoseSourceMode {
        match stage {
            Stage::Nominal => PoseSourceMode::Nominal,
            Stage::Degraded => PoseSourceMode::HoldOnEstimate,
            Stage::Final => PoseSourceMode::Land,
        }
    }
}

/// [`CommandAgeGate`] settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandAgeGateConfig {
    /// Oldest command acted upon (s), > 0; a command exactly this old passes.
    pub max_age_s: f64,
    /// How far a stamp may lie ahead of `now` (s), ≥ 0 (processes read the sim
    /// clock at slightly different moments in realtime mode).
    pub future_tolerance_s: f64,
}

impl Default for CommandAgeGateConfig {
    /// 200 ms maximum age, one 100 Hz tick of tolerance.
    fn default() -> Self {
        Self {
            max_age_s: 0.2,
            future_tolerance_s: 0.01,
        }
    }
}

impl CommandAgeGateConfig {
    pub fn validate(&self) -> Result<(), FailsafeConfigError> {
        self.limits_ns().map(|_| ())
    }

    fn limits_ns(&self) -> Result<(u64, u64), FailsafeConfigError> {
        Ok((
            timeout_ns("max_age_s", self.max_age_s, Zero::Rejected)?,
            timeout_ns("future_tolerance_s", self.future_tolerance_s, Zero::Allowed)?,
        ))
    }
}

/// Why [`CommandAgeGate::accept`] rejected a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, thiserror::Error)]
pub enum StaleReason {
    #[error("command is {age_ns} ns old, older than the maximum age")]
    TooOld { age_ns: u64 },
    #[error("command is stamped {ahead_ns} ns in the future, beyond the tolerance")]
    FromFuture { ahead_ns: u64 },
    #[error("command has the stamp of the last accepted one (duplicate)")]
    Duplicate,
    #[error("command is {behind_ns} ns older than the last accepted one (replayed or reordered)")]
    OlderThanLast { behind_ns: u64 },
}

impl StaleReason {
    /// A short name of the reason, for counts: `too_old`, `from_future`,
    /// `duplicate`, `older_than_last`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::TooOld { .. } => "too_old",
            Self::FromFuture { .. } => "from_future",
            Self::Duplicate => "duplicate",
            Self::OlderThanLast { .. } => "older_than_last",
        }
    }
}

/// Last command let through by a [`CommandAgeGate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Accepted {
    stamp_ns: u64,
    at_ns: u64,
}

/// Admits a command only if it is fresh (`now − stamp ≤ max_age`), not from
/// the future (`stamp − now ≤ future_tolerance`) and strictly newer than the
/// last accepted one. Stale commands are thus never acted upon, and after a
/// heal the backlog is dropped: what is older than `max_age` as too old,
/// anything reordered behind a newer command as older than last. One command
/// per publisher and stamp: a second with the same stamp is a duplicate.
/// A rejection leaves the gate untouched.
#[derive(Debug, Clone)]
pub struct CommandAgeGate {
    config: CommandAgeGateConfig,
    max_age_ns: u64,
    future_tolerance_ns: u64,
    last: Option<Accepted>,
}

impl CommandAgeGate {
    pub fn new(config: CommandAgeGateConfig) -> Result<Self, FailsafeConfigError> {
        let (max_age_ns, future_tolerance_ns) = config.limits_ns()?;
        Ok(Self {
            config,
            max_age_ns,
            future_tolerance_ns,
            last: None,
        })
    }

    pub fn config(&self) -> &CommandAgeGateConfig {
        &self.config
    }

    /// Checks a command stamped `stamp_ns` (its header's sim time) received at
    /// `now_ns`; `Ok` records it as the last accepted.
    pub fn accept(&mut self, now_ns: u64, stamp_ns: u64) -> Result<(), StaleReason> {
        if stamp_ns > now_ns {
            let ahead_ns = stamp_ns - now_ns;
            if ahead_ns > self.future_tolerance_ns {
                return Err(StaleReason::FromFuture { ahead_ns });
            }
        } else {
            let age_ns = now_ns - stamp_ns;
            if age_ns > self.max_age_ns {
                return Err(StaleReason::TooOld { age_ns });
            }
        }
        if let Some(last) = self.last {
            if stamp_ns == last.stamp_ns {
                return Err(StaleReason::Duplicate);
            }
            if stamp_ns < last.stamp_ns {
                return Err(StaleReason::OlderThanLast {
                    behind_ns: last.stamp_ns - stamp_ns,
                });
            }
        }
        self.last = Some(Accepted {
            stamp_ns,
            at_ns: now_ns,
        });
        Ok(())
    }

    /// Sim time at which the last command was accepted: the input of
    /// [`DatalinkFailsafe::update`] and [`UgvStaleStop::update`].
    pub fn last_accepted_ns(&self) -> Option<u64> {
        self.last.map(|last| last.at_ns)
    }

    /// Stamp of the last accepted command.
    pub fn last_accepted_stamp_ns(&self) -> Option<u64> {
        self.last.map(|last| last.stamp_ns)
    }

    /// Forgets the last accepted command. Not needed across a sender's
    /// restart: stamps are sim time and keep increasing.
    pub fn reset(&mut self) {
        self.last = None;
    }
}

/// [`UgvStaleStop`] settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvStaleStopConfig {
    /// Age at which a command or target is stale (s), > 0 (like PX4
    /// `COM_OF_LOSS_T`, the offboard-setpoint loss timeout).
    pub stale_timeout_s: f64,
}

impl Default for UgvStaleStopConfig {
    /// 0.5 s: PX4 SITL's `COM_OF_LOSS_T`.
    fn default() -> Self {
        Self {
            stale_timeout_s: 0.5,
        }
    }
}

impl UgvStaleStopConfig {
    pub fn validate(&self) -> Result<(), FailsafeConfigError> {
        timeout_ns("stale_timeout_s", self.stale_timeout_s, Zero::Rejected).map(|_| ())
    }
}

/// Which input of a [`UgvStaleStop`] is stale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StaleInput {
    Command,
    Target,
    CommandAndTarget,
}

/// What the ground robot may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum UgvAction {
    /// Both inputs fresh: follow the command.
    Drive,
    /// Command zero velocity.
    Stop(StaleInput),
}

/// The ground robot's failsafe: stop while its command or its target (the
/// leader's pose it follows, paper Fig. 3.4) is stale, i.e. `stale_timeout_s`
/// old or more, or never received; drive again as soon as both are fresh.
/// Nothing latches.
#[derive(Debug, Clone)]
pub struct UgvStaleStop {
    config: UgvStaleStopConfig,
    stale_timeout_ns: u64,
    action: UgvAction,
    latest_now_ns: u64,
}

impl UgvStaleStop {
    pub fn new(config: UgvStaleStopConfig) -> Result<Self, FailsafeConfigError> {
        Ok(Self {
            config,
            stale_timeout_ns: timeout_ns(
                "stale_timeout_s",
                config.stale_timeout_s,
                Zero::Rejected,
            )?,
            action: UgvAction::Stop(StaleInput::CommandAndTarget),
            latest_now_ns: 0,
        })
    }

    pub fn config(&self) -> &UgvStaleStopConfig {
        &self.config
    }

    /// The action of the last update (stopped before the first).
    pub fn action(&self) -> UgvAction {
        self.action
    }

    /// `last_command_ns`: sim time the last command was accepted
    /// ([`CommandAgeGate::last_accepted_ns`]); `last_target_ns`: sim time of the
    /// last target sample; `None` if none yet.
    pub fn update(
        &mut self,
        now_ns: u64,
        last_command_ns: Option<u64>,
        last_target_ns: Option<u64>,
    ) -> UgvAction {
        let now_ns = now_ns.max(self.latest_now_ns);
        self.latest_now_ns = now_ns;
        let stale = |last_ns: Option<u64>| {
            last_ns.is_none_or(|last_ns| now_ns.saturating_sub(last_ns) >= self.stale_timeout_ns)
        };
        self.action = match (stale(last_command_ns), stale(last_target_ns)) {
            (false, false) => UgvAction::Drive,
            (true, false) => UgvAction::Stop(StaleInput::Command),
            (false, true) => UgvAction::Stop(StaleInput::Target),
            (true, true) => UgvAction::Stop(StaleInput::CommandAndTarget),
        };
        self.action
    }
}

/// [`VehicleFailsafe`] settings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleFailsafeConfig {
    pub datalink: DatalinkFailsafeConfig,
    pub pose: PoseSourceFailsafeConfig,
}

impl VehicleFailsafeConfig {
    pub fn validate(&self) -> Result<(), FailsafeConfigError> {
        self.datalink.validate()?;
        self.pose.validate()
    }
}

/// One update's inputs to a [`VehicleFailsafe`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VehicleInputs {
    /// Sim time the last command was accepted ([`CommandAgeGate::last_accepted_ns`]).
    pub last_command_ns: Option<u64>,
    /// Sim time of the last valid pose sample.
    pub last_pose_ns: Option<u64>,
    /// The power monitor's verdict (e.g. charge below PX4 `BAT_CRIT_THR`).
    pub battery_low: bool,
}

/// What the drone does, ordered by severity (PX4: Hold < Land).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum FailsafeAction {
    /// Fly the mission.
    #[default]
    Continue,
    /// Hold position at the current estimate.
    HoldPosition,
    Land,
}

/// Why a [`VehicleFailsafe`] acts. Among causes calling for equally severe
/// actions, the later variant is reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum FailsafeCause {
    /// No failsafe: the cause of [`FailsafeAction::Continue`].
    #[default]
    AllClear,
    /// See [`DatalinkFailsafe`].
    DatalinkLost,
    /// See [`PoseSourceFailsafe`].
    PoseLost,
    /// Battery low (paper Fig. 3.6): land at once.
    BatteryLow,
}

/// A change of [`FailsafeAction`]; `cause` is the cause of `to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Transition {
    pub from: FailsafeAction,
    pub to: FailsafeAction,
    pub cause: FailsafeCause,
}

/// The result of [`VehicleFailsafe::update`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FailsafeUpdate {
    pub action: FailsafeAction,
    pub cause: FailsafeCause,
    /// `Some` only on the update at which the action changed, so each
    /// transition is logged once.
    pub transition: Option<Transition>,
}

/// The drone's failsafe, the checks of the leader algorithm (uav-ugv-leader-follower
/// Fig. 3.6): [`DatalinkFailsafe`], [`PoseSourceFailsafe`] and a battery check
/// merged into one [`FailsafeAction`], the most severe winning. Low battery
/// lands at once and latches until [`VehicleFailsafe::reset`], since a loaded
/// battery's voltage recovers when the load drops (PX4 likewise only raises its
/// battery warning level while armed). A change of action is reported once.
#[derive(Debug, Clone)]
pub struct VehicleFailsafe {
    config: VehicleFailsafeConfig,
    datalink: DatalinkFailsafe,
    pose: PoseSourceFailsafe,
    battery_low_latched: bool,
    action: FailsafeAction,
    cause: FailsafeCause,
}

impl VehicleFailsafe {
    pub fn new(config: VehicleFailsafeConfig) -> Result<Self, FailsafeConfigError> {
        Ok(Self {
            config,
            datalink: DatalinkFailsafe::new(config.datalink)?,
            pose: PoseSourceFailsafe::new(config.pose)?,
            battery_low_latched: false,
            action: FailsafeAction::Continue,
            cause: FailsafeCause::AllClear,
        })
    }

    pub fn config(&self) -> &VehicleFailsafeConfig {
        &self.config
    }

    /// The action of the last update (Continue before the first).
    pub fn action(&self) -> FailsafeAction {
        self.action
    }

    pub fn cause(&self) -> FailsafeCause {
        self.cause
    }

    pub fn datalink_mode(&self) -> DatalinkMode {
        self.datalink.mode()
    }

    pub fn pose_mode(&self) -> PoseSourceMode {
        self.pose.mode()
    }

    /// Whether a low battery has been seen since construction or reset.
    pub fn battery_low_latched(&self) -> bool {
        self.battery_low_latched
    }

    pub fn update(&mut self, now_ns: u64, inputs: VehicleInputs) -> FailsafeUpdate {
        self.battery_low_latched |= inputs.battery_low;
        let datalink = match self.datalink.update(now_ns, inputs.last_command_ns) {
            DatalinkMode::Nominal => FailsafeAction::Continue,
            DatalinkMode::Hold => FailsafeAction::HoldPosition,
            DatalinkMode::Land => FailsafeAction::Land,
        };
        let pose = match self.pose.update(now_ns, inputs.last_pose_ns) {
            PoseSourceMode::Nominal => FailsafeAction::Continue,
            PoseSourceMode::HoldOnEstimate => FailsafeAction::HoldPosition,
            PoseSourceMode::Land => FailsafeAction::Land,
        };
        let battery = if self.battery_low_latched {
            FailsafeAction::Land
        } else {
            FailsafeAction::Continue
        };
        let (action, cause) = [
            (datalink, FailsafeCause::DatalinkLost),
            (pose, FailsafeCause::PoseLost),
            (battery, FailsafeCause::BatteryLow),
        ]
        .into_iter()
        .filter(|&(action, _)| action != FailsafeAction::Continue)
        .max()
        .unwrap_or((FailsafeAction::Continue, FailsafeCause::AllClear));
        let transition = (action != self.action).then_some(Transition {
            from: self.action,
            to: action,
            cause,
        });
        self.action = action;
        self.cause = cause;
        FailsafeUpdate {
            action,
            cause,
            transition,
        }
    }

    /// Clears every failsafe, latches included (after landing and disarming).
    pub fn reset(&mut self) {
        self.datalink.reset();
        self.pose.reset();
        self.battery_low_latched = false;
        self.action = FailsafeAction::Continue;
        self.cause = FailsafeCause::AllClear;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    const S: u64 = 1_000_000_000;

    fn datalink(recover_from_land: bool) -> DatalinkFailsafe {
        DatalinkFailsafe::new(DatalinkFailsafeConfig {
            loss_timeout_s: 1.0,
            hold_then_land_s: 2.0,
            recover_from_land,
        })
        .unwrap()
    }

    fn pose_source() -> PoseSourceFailsafe {
        PoseSourceFailsafe::new(PoseSourceFailsafeConfig {
            pose_timeout_s: 0.1,
            estimate_hold_s: 0.5,
        })
        .unwrap()
    }

    fn gate() -> CommandAgeGate {
        CommandAgeGate::new(CommandAgeGateConfig {
            max_age_s: 0.2,
            future_tolerance_s: 0.01,
        })
        .unwrap()
    }

    fn vehicle() -> VehicleFailsafe {
        VehicleFailsafe::new(VehicleFailsafeConfig {
            datalink: DatalinkFailsafeConfig {
                loss_timeout_s: 1.0,
                hold_then_land_s: 2.0,
                recover_from_land: false,
            },
            pose: PoseSourceFailsafeConfig {
                pose_timeout_s: 0.1,
                estimate_hold_s: 0.5,
            },
        })
        .unwrap()
    }

    /// Fresh inputs at `now_ns`.
    fn fresh(now_ns: u64) -> VehicleInputs {
        VehicleInputs {
            last_command_ns: Some(now_ns),
            last_pose_ns: Some(now_ns),
            battery_low: false,
        }
    }

    #[test]
    fn datalink_holds_exactly_at_the_loss_timeout() {
        let mut failsafe = datalink(false);
        let last = Some(5 * S);
        assert_eq!(failsafe.update(5 * S, last), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(6 * S - 1, last), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(6 * S, last), DatalinkMode::Hold);
        assert_eq!(failsafe.mode(), DatalinkMode::Hold);
    }

    #[test]
    fn datalink_lands_exactly_hold_then_land_after_the_hold_began() {
        let mut failsafe = datalink(false);
        let last = Some(5 * S);
        assert_eq!(failsafe.update(6 * S, last), DatalinkMode::Hold);
        assert_eq!(failsafe.update(8 * S - 1, last), DatalinkMode::Hold);
        assert_eq!(failsafe.update(8 * S, last), DatalinkMode::Land);
    }

    #[test]
    fn datalink_fresh_command_in_hold_returns_to_nominal() {
        let mut failsafe = datalink(false);
        assert_eq!(failsafe.update(7 * S, Some(5 * S)), DatalinkMode::Hold);
        assert_eq!(failsafe.update(7 * S, Some(7 * S)), DatalinkMode::Nominal);
        // The timer restarts from the new command.
        assert_eq!(
            failsafe.update(8 * S - 1, Some(7 * S)),
            DatalinkMode::Nominal
        );
        assert_eq!(failsafe.update(8 * S, Some(7 * S)), DatalinkMode::Hold);
    }

    #[test]
    fn datalink_keeps_landing_when_the_link_returns_by_default() {
        let mut failsafe = datalink(false);
        assert_eq!(failsafe.update(8 * S, Some(5 * S)), DatalinkMode::Land);
        assert_eq!(failsafe.update(9 * S, Some(9 * S)), DatalinkMode::Land);
        assert_eq!(failsafe.update(20 * S, Some(20 * S)), DatalinkMode::Land);
        failsafe.reset();
        assert_eq!(failsafe.mode(), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(21 * S, Some(20 * S)), DatalinkMode::Hold);
        assert_eq!(failsafe.update(21 * S, Some(21 * S)), DatalinkMode::Nominal);
    }

    #[test]
    fn datalink_recovers_from_land_when_configured() {
        let mut failsafe = datalink(true);
        assert_eq!(failsafe.update(8 * S, Some(5 * S)), DatalinkMode::Land);
        assert_eq!(failsafe.update(9 * S, Some(9 * S)), DatalinkMode::Nominal);
    }

    #[test]
    fn datalink_without_any_command_counts_from_the_first_update() {
        let mut failsafe = datalink(false);
        assert_eq!(failsafe.update(3 * S, None), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(4 * S - 1, None), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(4 * S, None), DatalinkMode::Hold);
        assert_eq!(failsafe.update(6 * S, None), DatalinkMode::Land);
    }

    #[test]
    fn datalink_mode_follows_the_silence_not_the_update_cadence() {
        let mut failsafe = datalink(false);
        assert_eq!(failsafe.update(5 * S, Some(5 * S)), DatalinkMode::Nominal);
        // One late update after 3 s of silence: straight to Land.
        assert_eq!(failsafe.update(8 * S, Some(5 * S)), DatalinkMode::Land);
    }

    #[test]
    fn datalink_zero_hold_lands_at_the_loss_timeout() {
        let mut failsafe = DatalinkFailsafe::new(DatalinkFailsafeConfig {
            loss_timeout_s: 1.0,
            hold_then_land_s: 0.0,
            recover_from_land: false,
        })
        .unwrap();
        assert_eq!(failsafe.update(S - 1, Some(0)), DatalinkMode::Nominal);
        assert_eq!(failsafe.update(S, Some(0)), DatalinkMode::Land);
    }

    #[test]
    fn datalink_time_running_backwards_does_not_unwind_the_failsafe() {
        let mut failsafe = datalink(false);
        assert_eq!(failsafe.update(6 * S, Some(5 * S)), DatalinkMode::Hold);
        assert_eq!(failsafe.update(5 * S, Some(5 * S)), DatalinkMode::Hold);
        assert_eq!(failsafe.update(8 * S, Some(5 * S)), DatalinkMode::Land);
    }

    #[test]
    fn pose_source_holds_on_estimate_exactly_at_the_pose_timeout() {
        let mut failsafe = pose_source();
        let last = Some(2 * S);
        assert_eq!(
            failsafe.update(2 * S + 100 * MS - 1, last),
            PoseSourceMode::Nominal
        );
        assert_eq!(
            failsafe.update(2 * S + 100 * MS, last),
            PoseSourceMode::HoldOnEstimate
        );
    }

    #[test]
    fn pose_source_lands_after_the_estimate_hold() {
        let mut failsafe = pose_source();
        let last = Some(2 * S);
        assert_eq!(
            failsafe.update(2 * S + 600 * MS - 1, last),
            PoseSourceMode::HoldOnEstimate
        );
        assert_eq!(
            failsafe.update(2 * S + 600 * MS, last),
            PoseSourceMode::Land
        );
    }

    #[test]
    fn pose_source_returning_in_hold_on_estimate_is_nominal() {
        let mut failsafe = pose_source();
        assert_eq!(
            failsafe.update(2 * S + 300 * MS, Some(2 * S)),
            PoseSourceMode::HoldOnEstimate
        );
        let returned = Some(2 * S + 300 * MS);
        assert_eq!(
            failsafe.update(2 * S + 300 * MS, returned),
            PoseSourceMode::Nominal
        );
        assert_eq!(failsafe.mode(), PoseSourceMode::Nominal);
    }

    #[test]
    fn pose_source_land_is_latched_until_reset() {
        let mut failsafe = pose_source();
        assert_eq!(failsafe.update(3 * S, Some(2 * S)), PoseSourceMode::Land);
        assert_eq!(failsafe.update(3 * S, Some(3 * S)), PoseSourceMode::Land);
        failsafe.reset();
        assert_eq!(failsafe.update(4 * S, Some(4 * S)), PoseSourceMode::Nominal);
    }

    #[test]
    fn gate_accepts_fresh_increasing_commands_and_records_the_last() {
        let mut gate = gate();
        assert_eq!(gate.last_accepted_ns(), None);
        assert_eq!(gate.last_accepted_stamp_ns(), None);
        assert_eq!(gate.accept(10 * S, 10 * S - 5 * MS), Ok(()));
        assert_eq!(gate.accept(10 * S + 10 * MS, 10 * S + 5 * MS), Ok(()));
        assert_eq!(gate.last_accepted_ns(), Some(10 * S + 10 * MS));
        assert_eq!(gate.last_accepted_stamp_ns(), Some(10 * S + 5 * MS));
    }

    #[test]
    fn gate_rejects_commands_older_than_the_maximum_age() {
        let mut gate = gate();
        assert_eq!(
            gate.accept(10 * S, 10 * S - 200 * MS - 1),
            Err(StaleReason::TooOld {
                age_ns: 200 * MS + 1
            })
        );
        assert_eq!(gate.last_accepted_ns(), None);
        assert_eq!(gate.accept(10 * S, 10 * S - 200 * MS), Ok(()));
    }

    #[test]
    fn gate_rejects_stamps_from_the_future_beyond_the_tolerance() {
        let mut gate = gate();
        assert_eq!(
            gate.accept(10 * S, 10 * S + 10 * MS + 1),
            Err(StaleReason::FromFuture {
                ahead_ns: 10 * MS + 1
            })
        );
        assert_eq!(gate.accept(10 * S, 10 * S + 10 * MS), Ok(()));
        assert_eq!(gate.last_accepted_stamp_ns(), Some(10 * S + 10 * MS));
    }

    #[test]
    fn gate_rejects_a_duplicate() {
        let mut gate = gate();
        assert_eq!(gate.accept(10 * S, 10 * S), Ok(()));
        assert_eq!(
            gate.accept(10 * S + MS, 10 * S),
            Err(StaleReason::Duplicate)
        );
        assert_eq!(gate.last_accepted_ns(), Some(10 * S));
    }

    #[test]
    fn gate_does_not_replay_the_backlog_after_a_heal() {
        let mut gate = gate();
        assert_eq!(gate.accept(10 * S, 10 * S), Ok(()));
        // A 1 s outage; the link then releases its queue, oldest first.
        let heal = 11 * S + 50 * MS;
        assert_eq!(
            gate.accept(heal, 10 * S + 10 * MS),
            Err(StaleReason::TooOld {
                age_ns: S + 40 * MS
            })
        );
        assert_eq!(gate.accept(heal, 11 * S), Ok(()));
        // Reordered behind a newer command: dropped even though young enough.
        assert_eq!(
            gate.accept(heal, 11 * S - 20 * MS),
            Err(StaleReason::OlderThanLast { behind_ns: 20 * MS })
        );
        assert_eq!(gate.last_accepted_stamp_ns(), Some(11 * S));
        assert_eq!(gate.last_accepted_ns(), Some(heal));
    }

    #[test]
    fn gate_reset_forgets_the_last_accepted() {
        let mut gate = gate();
        assert_eq!(gate.accept(10 * S, 10 * S), Ok(()));
        gate.reset();
        assert_eq!(gate.last_accepted_ns(), None);
        assert_eq!(gate.accept(10 * S, 10 * S - MS), Ok(()));
    }

    #[test]
    fn ugv_stops_until_it_has_both_inputs() {
        let mut stop = UgvStaleStop::new(UgvStaleStopConfig {
            stale_timeout_s: 0.5,
        })
        .unwrap();
        assert_eq!(stop.action(), UgvAction::Stop(StaleInput::CommandAndTarget));
        assert_eq!(
            stop.update(S, None, None),
            UgvAction::Stop(StaleInput::CommandAndTarget)
        );
        assert_eq!(
            stop.update(S, Some(S), None),
            UgvAction::Stop(StaleInput::Target)
        );
        assert_eq!(
            stop.update(S, None, Some(S)),
            UgvAction::Stop(StaleInput::Command)
        );
        assert_eq!(stop.update(S, Some(S), Some(S)), UgvAction::Drive);
    }

    #[test]
    fn ugv_stops_exactly_at_the_stale_timeout_and_resumes_on_fresh_input() {
        let mut stop = UgvStaleStop::new(UgvStaleStopConfig {
            stale_timeout_s: 0.5,
        })
        .unwrap();
        let command = Some(S);
        let target = Some(S + 100 * MS);
        assert_eq!(
            stop.update(S + 500 * MS - 1, command, target),
            UgvAction::Drive
        );
        assert_eq!(
            stop.update(S + 500 * MS, command, target),
            UgvAction::Stop(StaleInput::Command)
        );
        assert_eq!(
            stop.update(S + 600 * MS, command, target),
            UgvAction::Stop(StaleInput::CommandAndTarget)
        );
        let resumed = Some(S + 600 * MS);
        assert_eq!(
            stop.update(S + 600 * MS, resumed, target),
            UgvAction::Stop(StaleInput::Target)
        );
        assert_eq!(
            stop.update(S + 600 * MS, resumed, resumed),
            UgvAction::Drive
        );
        assert_eq!(stop.action(), UgvAction::Drive);
    }

    #[test]
    fn vehicle_continues_on_fresh_inputs() {
        let mut failsafe = vehicle();
        let update = failsafe.update(S, fresh(S));
        assert_eq!(
            update,
            FailsafeUpdate {
                action: FailsafeAction::Continue,
                cause: FailsafeCause::AllClear,
                transition: None,
            }
        );
    }

    #[test]
    fn vehicle_most_severe_action_wins() {
        // Datalink Hold (1.5 s silent) + pose Land (0.6 s silent) → Land for the pose.
        let mut failsafe = vehicle();
        let now = 10 * S;
        let mut inputs = VehicleInputs {
            last_command_ns: Some(now - 1500 * MS),
            last_pose_ns: Some(now - 600 * MS),
            battery_low: false,
        };
        let update = failsafe.update(now, inputs);
        assert_eq!(failsafe.datalink_mode(), DatalinkMode::Hold);
        assert_eq!(failsafe.pose_mode(), PoseSourceMode::Land);
        assert_eq!(
            (update.action, update.cause),
            (FailsafeAction::Land, FailsafeCause::PoseLost)
        );

        // Datalink Hold + battery low → Land for the battery.
        let mut failsafe = vehicle();
        inputs.last_pose_ns = Some(now);
        inputs.battery_low = true;
        let update = failsafe.update(now, inputs);
        assert_eq!(
            (update.action, update.cause),
            (FailsafeAction::Land, FailsafeCause::BatteryLow)
        );

        // Datalink Hold alone → Hold for the datalink.
        let mut failsafe = vehicle();
        inputs.battery_low = false;
        let update = failsafe.update(now, inputs);
        assert_eq!(
            (update.action, update.cause),
            (FailsafeAction::HoldPosition, FailsafeCause::DatalinkLost)
        );

        // Datalink Hold + pose HoldOnEstimate: equally severe, the pose is reported.
        let mut failsafe = vehicle();
        inputs.last_pose_ns = Some(now - 100 * MS);
        let update = failsafe.update(now, inputs);
        assert_eq!(
            (update.action, update.cause),
            (FailsafeAction::HoldPosition, FailsafeCause::PoseLost)
        );

        // Datalink Land + pose HoldOnEstimate → Land for the datalink.
        let mut failsafe = vehicle();
        inputs.last_command_ns = Some(now - 3 * S);
        let update = failsafe.update(now, inputs);
        assert_eq!(
            (update.action, update.cause),
            (FailsafeAction::Land, FailsafeCause::DatalinkLost)
        );
    }

    #[test]
    fn vehicle_reports_each_transition_once() {
        let mut failsafe = vehicle();
        let last_pose = |now_ns| Some(now_ns);
        let command = Some(0);
        let mut transitions = Vec::new();
        // 10 ms ticks for 4 s, commands stop at t = 0, the pose keeps coming.
        for tick in 0..=400 {
            let now = tick * 10 * MS;
            let inputs = VehicleInputs {
                last_command_ns: command,
                last_pose_ns: last_pose(now),
                battery_low: false,
            };
            if let Some(transition) = failsafe.update(now, inputs).transition {
                transitions.push((now, transition));
            }
        }
        assert_eq!(
            transitions,
            [
                (
                    S,
                    Transition {
                        from: FailsafeAction::Continue,
                        to: FailsafeAction::HoldPosition,
                        cause: FailsafeCause::DatalinkLost,
                    }
                ),
                (
                    3 * S,
                    Transition {
                        from: FailsafeAction::HoldPosition,
                        to: FailsafeAction::Land,
                        cause: FailsafeCause::DatalinkLost,
                    }
                ),
            ]
        );
        assert_eq!(failsafe.action(), FailsafeAction::Land);
    }

    #[test]
    fn vehicle_reports_recovery_from_hold() {
        let mut failsafe = vehicle();
        let inputs = VehicleInputs {
            last_command_ns: Some(S),
            ..fresh(2 * S)
        };
        let hold = failsafe.update(2 * S, inputs);
        assert_eq!(
            hold.transition,
            Some(Transition {
                from: FailsafeAction::Continue,
                to: FailsafeAction::HoldPosition,
                cause: FailsafeCause::DatalinkLost,
            })
        );
        let recovered = failsafe.update(2 * S + 10 * MS, fresh(2 * S + 10 * MS));
        assert_eq!(
            recovered,
            FailsafeUpdate {
                action: FailsafeAction::Continue,
                cause: FailsafeCause::AllClear,
                transition: Some(Transition {
                    from: FailsafeAction::HoldPosition,
                    to: FailsafeAction::Continue,
                    cause: FailsafeCause::AllClear,
                }),
            }
        );
        assert_eq!(
            failsafe
                .update(2 * S + 20 * MS, fresh(2 * S + 20 * MS))
                .transition,
            None
        );
    }

    #[test]
    fn vehicle_battery_low_lands_and_latches_until_reset() {
        let mut failsafe = vehicle();
        let low = VehicleInputs {
            battery_low: true,
            ..fresh(S)
        };
        let update = failsafe.update(S, low);
        assert_eq!(
            update.transition,
            Some(Transition {
                from: FailsafeAction::Continue,
                to: FailsafeAction::Land,
                cause: FailsafeCause::BatteryLow,
            })
        );
        let update = failsafe.update(S + 10 * MS, fresh(S + 10 * MS));
        assert_eq!(
            (update.action, update.cause, update.transition),
            (FailsafeAction::Land, FailsafeCause::BatteryLow, None)
        );
        assert!(failsafe.battery_low_latched());
        failsafe.reset();
        assert_eq!(failsafe.action(), FailsafeAction::Continue);
        assert_eq!(
            failsafe.update(2 * S, fresh(2 * S)).action,
            FailsafeAction::Continue
        );
    }

    #[test]
    fn vehicle_datalink_land_follows_recover_from_land() {
        let config = VehicleFailsafeConfig {
            datalink: DatalinkFailsafeConfig {
                loss_timeout_s: 1.0,
                hold_then_land_s: 0.0,
                recover_from_land: true,
            },
            pose: PoseSourceFailsafeConfig::default(),
        };
        let mut failsafe = VehicleFailsafe::new(config).unwrap();
        let silent = VehicleInputs {
            last_command_ns: Some(0),
            ..fresh(S)
        };
        assert_eq!(failsafe.update(S, silent).action, FailsafeAction::Land);
        let update = failsafe.update(S + 10 * MS, fresh(S + 10 * MS));
        assert_eq!(
            update.transition,
            Some(Transition {
                from: FailsafeAction::Land,
                to: FailsafeAction::Continue,
                cause: FailsafeCause::AllClear,
            })
        );
    }

    #[test]
    fn timeouts_are_converted_to_whole_nanoseconds() {
        assert_eq!(timeout_ns("t", 0.1, Zero::Rejected), Ok(100_000_000));
        assert_eq!(timeout_ns("t", 1e-9, Zero::Rejected), Ok(1));
        assert_eq!(timeout_ns("t", 0.0, Zero::Allowed), Ok(0));
        assert_eq!(
            timeout_ns("t", MAX_TIMEOUT_S, Zero::Allowed),
            Ok(1_000_000_000 * S)
        );
    }

    #[test]
    fn invalid_configs_are_rejected() {
        let datalink = DatalinkFailsafeConfig::default();
        for value_s in [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e-10] {
            let config = DatalinkFailsafeConfig {
                loss_timeout_s: value_s,
                ..datalink
            };
            let error = DatalinkFailsafe::new(config).unwrap_err();
            assert!(
                matches!(error, FailsafeConfigError::NotPositive { field: "loss_timeout_s", value_s: v } if v.to_bits() == value_s.to_bits()),
                "{value_s}: {error:?}"
            );
        }
        assert_eq!(
            DatalinkFailsafeConfig {
                hold_then_land_s: -0.5,
                ..datalink
            }
            .validate(),
            Err(FailsafeConfigError::Negative {
                field: "hold_then_land_s",
                value_s: -0.5
            })
        );
        assert_eq!(
            DatalinkFailsafeConfig {
                hold_then_land_s: f64::NEG_INFINITY,
                ..datalink
            }
            .validate(),
            Err(FailsafeConfigError::Negative {
                field: "hold_then_land_s",
                value_s: f64::NEG_INFINITY
            })
        );
        assert_eq!(
            DatalinkFailsafeConfig {
                loss_timeout_s: 2e9,
                ..datalink
            }
            .validate(),
            Err(FailsafeConfigError::TooLong {
                field: "loss_timeout_s",
                value_s: 2e9
            })
        );
        let pose = PoseSourceFailsafeConfig {
            estimate_hold_s: f64::NAN,
            ..PoseSourceFailsafeConfig::default()
        };
        assert!(matches!(
            PoseSourceFailsafe::new(pose),
            Err(FailsafeConfigError::Negative {
                field: "estimate_hold_s",
                ..
            })
        ));
        assert_eq!(
            PoseSourceFailsafeConfig {
                pose_timeout_s: 0.0,
                ..PoseSourceFailsafeConfig::default()
            }
            .validate(),
            Err(FailsafeConfigError::NotPositive {
                field: "pose_timeout_s",
                value_s: 0.0
            })
        );
        assert_eq!(
            CommandAgeGate::new(CommandAgeGateConfig {
                max_age_s: -0.2,
                future_tolerance_s: 0.0,
            })
            .unwrap_err(),
            FailsafeConfigError::NotPositive {
                field: "max_age_s",
                value_s: -0.2
            }
        );
        assert_eq!(
            CommandAgeGateConfig {
                max_age_s: 0.2,
                future_tolerance_s: -0.01,
            }
            .validate(),
            Err(FailsafeConfigError::Negative {
                field: "future_tolerance_s",
                value_s: -0.01
            })
        );
        assert_eq!(
            UgvStaleStop::new(UgvStaleStopConfig {
                stale_timeout_s: f64::INFINITY
            })
            .unwrap_err(),
            FailsafeConfigError::NotPositive {
                field: "stale_timeout_s",
                value_s: f64::INFINITY
            }
        );
        let vehicle = VehicleFailsafeConfig {
            pose: PoseSourceFailsafeConfig {
                pose_timeout_s: -1.0,
                ..PoseSourceFailsafeConfig::default()
            },
            ..VehicleFailsafeConfig::default()
        };
        assert_eq!(
            vehicle.validate(),
            VehicleFailsafe::new(vehicle).map(|_| ())
        );
        assert_eq!(
            vehicle.validate(),
            Err(FailsafeConfigError::NotPositive {
                field: "pose_timeout_s",
                value_s: -1.0
            })
        );
        assert_eq!(
            FailsafeConfigError::Negative {
                field: "hold_then_land_s",
                value_s: -0.5
            }
            .to_string(),
            "hold_then_land_s must be finite and ≥ 0 s, got -0.5 s"
        );
    }

    #[test]
    fn default_configs_are_valid() {
        assert_eq!(VehicleFailsafeConfig::default().validate(), Ok(()));
        assert_eq!(CommandAgeGateConfig::default().validate(), Ok(()));
        assert_eq!(UgvStaleStopConfig::default().validate(), Ok(()));
        // Zero where allowed.
        let zero_hold = DatalinkFailsafeConfig {
            hold_then_land_s: 0.0,
            ..DatalinkFailsafeConfig::default()
        };
        assert_eq!(zero_hold.validate(), Ok(()));
        let zero_tolerance = CommandAgeGateConfig {
            future_tolerance_s: 0.0,
            ..CommandAgeGateConfig::default()
        };
        assert_eq!(zero_tolerance.validate(), Ok(()));
    }
}
