//! The mission server of uav-ugv-leader-follower §3.4 (Fig. 3.5) as a sans-IO state
//! machine: each update takes the sim time and the latest motion-capture fixes of the
//! leader (the drone) and the optional follower (the UGV), and says what to order
//! each of them. No IPC, no clock; nothing allocates after [`MissionServer::new`].
//!
//! ```text
//! WaitingForLeader ─first fix─▶ Takeoff (climb at the current x-y to the takeoff
//!   altitude, §3.4: "at least 0.5 m") ─reached─▶ hover, the follower drives under it
//!   ─follower < release distance─▶ Waypoint 0 ─reached─▶ … ─follower close─▶
//!   Waypoint i+1 … last reached ─follower close─▶ MissionEnd (land at the
//!   workspace centre, §3.1) ─down─▶ landed
//! ```
//!
//! * The follower's order is always the leader's present x-y (§3.1: "the robot's
//!   desired point is the X- and Y- coordinates of the drone"), from takeoff
//!   completion to the mission's end.
//! * Release rule (§3.1, §3.4): the next waypoint is released only once the leader
//!   has reached the current one *and* the follower is within
//!   [`MissionConfig::release_distance_m`] of the leader's x-y. Without a follower
//!   the rule is vacuous and a reached waypoint releases the next at once.
//! * Lost leader (§3.4: on inaccurate or missing OptiTrack data "the QDrone
//!   Commander model is instantly canceled"): while the leader's fix is missing,
//!   invalid, non-finite or older than [`MissionConfig::pose_max_age_ns`], the
//!   server sends no order at all, to the leader nor the follower (whose target is
//!   the leader's x-y), and the mission does not advance. The drone's own failsafes
//!   (`crate::mission_flight`: the datalink failsafe holds, then lands; the
//!   pose-source failsafe, when the drone's mocap is gone too, holds then lands
//!   blind) take it from there. Orders resume when the leader is tracked again.
//! * Every transition is recorded as a [`MissionEvent`] with its sim time
//!   ([`MissionServer::events`]), so a run's checks can verify that every waypoint
//!   was released and reached in order and that the release rule held.
//!
//! Ambiguities of the paper resolved here (Fig. 3.5 itself is a picture):
//! * The paper's pilot arms and takes off with the joystick and presses "Start";
//!   here the server orders the takeoff itself and the mission starts as soon as
//!   the leader hovers at the takeoff altitude and the follower is under it.
//! * "Within 0.25 m of each other" is measured in x-y: the drone flies ≥ 0.5 m
//!   above the floor robot, so a 3-D distance could never be that small. §3.1 says
//!   "less than", so the comparison is strict.
//! * "When the vehicles reach the last waypoint" (§3.1): the mission end obeys the
//!   release rule too — the follower must have caught up before the drone lands.
//! * A lost leader suspends the mission rather than ending it for good: a single
//!   lost mocap frame must not abort a run; the drone's latched failsafe landing is
//!   what makes a long loss final.

use std::ops::Range;

use nalgebra::{Vector2, Vector3};

/// A vehicle's motion-capture fix: position, heading and when it was measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    pub position_m: Vector3<f64>,
    pub yaw_rad: f64,
    /// Sim time of the measurement (ns).
    pub stamp_ns: u64,
}

impl Fix {
    fn is_finite(&self) -> bool {
        self.position_m.iter().all(|v| v.is_finite()) && self.yaw_rad.is_finite()
    }

    fn xy(&self) -> Vector2<f64> {
        self.position_m.xy()
    }
}

/// The mission (the scenario's `[mission]`).
#[derive(Debug, Clone, PartialEq)]
pub struct MissionConfig {
    /// Waypoints [x, y, z] (m), flown in order; at least one.
    pub waypoints: Vec<Vector3<f64>>,
    /// Height of the takeoff before the mission starts (m), ≥ 0.5 (§3.4).
    pub takeoff_altitude_m: f64,
    /// The leader is at a target when within this 3-D distance (m), > 0.
    pub waypoint_tolerance_m: f64,
    /// The next waypoint is released only when the follower is closer than this to
    /// the leader's x-y (m), > 0 (0.25 in §3.1).
    pub release_distance_m: f64,
    /// Where the drone lands at the end, [x, y] (m): the workspace's centre (§3.4).
    pub landing_m: Vector2<f64>,
    /// Whether a follower takes part (the release rule then waits for it).
    pub has_follower: bool,
    /// Oldest fix still taken as a vehicle's present position (ns), > 0.
    pub pose_max_age_ns: u64,
    /// The leader has landed once its fix is at most this high (m), > 0.
    pub landed_height_m: f64,
    /// A mission that made no progress (no event) for this long has stalled (ns),
    /// > 0; `None`: never.
    pub stall_timeout_ns: Option<u64>,
    /// What a stall leads to.
    pub stall_policy: StallPolicy,
}

/// What the server does when the mission stalls: a waypoint the leader cannot
/// reach, a follower that cannot come under the leader (an obstacle in the way).
/// The thesis's server waits for ever (Fig. 3.5); a lab run should not hang
/// silently, so the choice is the scenario's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StallPolicy {
    /// Record the stall and keep waiting (Fig. 3.5's behaviour).
    #[default]
    Report,
    /// Give up what the mission waits for: release the next waypoint (the mission
    /// end after the last) whatever the follower's distance.
    Skip,
    /// End the mission: the leader lands at the landing point, which the scenario
    /// keeps clear of obstacles.
    Land,
}

impl MissionConfig {
    /// A fix older than this (100 ms, ten frames of 100 Hz mocap) means the body is
    /// no longer tracked.
    pub const DEFAULT_POSE_MAX_AGE_NS: u64 = 100_000_000;
    /// The drone's touchdown height (`mission_flight`'s motors-off height).
    pub const DEFAULT_LANDED_HEIGHT_M: f64 = 0.05;
}

/// A rejected [`MissionConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MissionConfigError {
    #[error("a mission needs at least one waypoint")]
    NoWaypoints,
    #[error("waypoints and the landing point must be finite")]
    NonFinite,
    #[error("the takeoff altitude must be at least 0.5 m (§3.4)")]
    TakeoffTooLow,
    #[error(
        "waypoint tolerance, release distance, landed height and the pose age limit must be > 0"
    )]
    NotPositive,
    #[error("event {index} ({name}) cannot follow the events before it in this mission")]
    OutOfOrder { index: usize, name: &'static str },
}

/// The lowest takeoff altitude of §3.4 (m).
pub const MIN_TAKEOFF_ALTITUDE_M: f64 = 0.5;

/// Where the mission is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// No fix of the leader yet: nothing to order.
    WaitingForLeader,
    /// Climbing to `target_m` (the first fix's x-y at the takeoff altitude);
    /// `complete` once there, then hovering until the follower is under it.
    Takeoff {
        target_m: Vector3<f64>,
        complete: bool,
    },
    /// Flying to waypoint `index`; `reached` once there, then waiting for the
    /// follower.
    Waypoint { index: usize, reached: bool },
    /// Landing at the landing point; `landed` once down.
    MissionEnd { landed: bool },
}

impl Phase {
    /// Every phase's name, in the order of the variants.
    pub const NAMES: [&'static str; 4] =
        ["waiting_for_leader", "takeoff", "waypoint", "mission_end"];

    /// Snake-case name, for events.
    pub fn name(&self) -> &'static str {
        Self::NAMES[match self {
            Self::WaitingForLeader => 0,
            Self::Takeoff { .. } => 1,
            Self::Waypoint { .. } => 2,
            Self::MissionEnd { .. } => 3,
        }]
    }
}

/// The order for the leader, re-sent at the order rate while it stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LeaderOrder {
    /// Climb to `target_m`: the takeoff altitude at the x-y where the leader was
    /// first seen.
    Takeoff { target_m: Vector3<f64> },
    /// Fly to waypoint `index` at `target_m`.
    GotoWaypoint {
        index: usize,
        target_m: Vector3<f64>,
    },
    /// The mission is over: land at `landing_m` (z = 0, the floor).
    MissionEnd { landing_m: Vector3<f64> },
}

impl LeaderOrder {
    pub fn target_m(&self) -> Vector3<f64> {
        match *self {
            Self::Takeoff { target_m }
            | Self::GotoWaypoint { target_m, .. }
            | Self::MissionEnd {
                landing_m: target_m,
            } => target_m,
        }
    }
}

/// The order for the follower: go to the leader's present x-y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerOrder {
    pub target_m: Vector2<f64>,
    /// The waypoint the leader is at or flying to (0 while it hovers at takeoff).
    pub waypoint_index: usize,
}

/// Whether the leader's tracking changed in an update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tracking {
    /// No usable fix any more: orders stop.
    Lost,
    /// A usable fix again after a loss: orders resume.
    Regained,
}

/// A transition of the mission, at sim time `t_ns`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MissionEvent {
    /// The leader reached the takeoff altitude, at `position_m`.
    TakeoffComplete { t_ns: u64, position_m: Vector3<f64> },
    /// Waypoint `index` was sent to the leader, the follower then
    /// `follower_distance_m` from its x-y (`None`: no follower).
    WaypointReleased {
        index: usize,
        t_ns: u64,
        follower_distance_m: Option<f64>,
    },
    /// The leader came within the tolerance of waypoint `index`, at `position_m`.
    WaypointReached {
        index: usize,
        t_ns: u64,
        position_m: Vector3<f64>,
    },
    /// The mission end was sent (land at the landing point), under the same
    /// release rule as a waypoint.
    MissionEndReleased {
        t_ns: u64,
        follower_distance_m: Option<f64>,
    },
    /// The leader is down, at `position_m`.
    Landed { t_ns: u64, position_m: Vector3<f64> },
    /// No progress since `since_ns` (the last event, or the start) for the stall
    /// timeout, in `phase`; recorded once per stall.
    Stalled {
        t_ns: u64,
        since_ns: u64,
        phase: &'static str,
    },
    /// After a stall, the [`StallPolicy`] gave up what the mission waited for: it
    /// goes on to waypoint `to` (released outside the release rule), or with
    /// `None` to the mission end.
    Skipped { t_ns: u64, to: Option<usize> },
}

impl MissionEvent {
    pub fn t_ns(&self) -> u64 {
        match *self {
            Self::TakeoffComplete { t_ns, .. }
            | Self::WaypointReleased { t_ns, .. }
            | Self::WaypointReached { t_ns, .. }
            | Self::MissionEndReleased { t_ns, .. }
            | Self::Landed { t_ns, .. }
            | Self::Stalled { t_ns, .. }
            | Self::Skipped { t_ns, .. } => t_ns,
        }
    }

    /// Snake-case name, for logs and event files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::TakeoffComplete { .. } => "takeoff_complete",
            Self::WaypointReleased { .. } => "waypoint_released",
            Self::WaypointReached { .. } => "waypoint_reached",
            Self::MissionEndReleased { .. } => "mission_end_released",
            Self::Landed { .. } => "landed",
            Self::Stalled { .. } => "stalled",
            Self::Skipped { .. } => "skipped",
        }
    }
}

/// What to send after one update.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionStep {
    /// `None`: send the leader nothing (before its first fix, or while it is lost).
    pub leader: Option<LeaderOrder>,
    /// Heading for the leader's orders: its heading at the first fix, held.
    pub leader_yaw_rad: f64,
    /// `None`: send the follower nothing (before takeoff completes, after the
    /// mission end, while the leader is lost).
    pub follower: Option<FollowerOrder>,
    pub tracking: Option<Tracking>,
    /// The events this update recorded, as indices into [`MissionServer::events`].
    pub new_events: Range<usize>,
}

/// The mission server's state machine (Fig. 3.5).
#[derive(Debug, Clone)]
pub struct MissionServer {
    config: MissionConfig,
    phase: Phase,
    /// The leader's heading at its first fix (of this incarnation), held.
    yaw_rad: Option<f64>,
    /// Whether the leader was tracked at the last update; `None` before this
    /// incarnation's first (a resumed server has not lost what it never saw).
    tracked: Option<bool>,
    events: Vec<MissionEvent>,
    /// When the mission last made progress, and whether that stall is recorded.
    progress_ns: u64,
    stall_recorded: bool,
}

impl MissionServer {
    pub fn new(config: MissionConfig) -> Result<Self, MissionConfigError> {
        if config.waypoints.is_empty() {
            return Err(MissionConfigError::NoWaypoints);
        }
        let finite = config
            .waypoints
            .iter()
            .flat_map(|w| w.iter())
            .chain(config.landing_m.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(MissionConfigError::NonFinite);
        }
        let takeoff = config.takeoff_altitude_m;
        if !takeoff.is_finite() || takeoff < MIN_TAKEOFF_ALTITUDE_M {
            return Err(MissionConfigError::TakeoffTooLow);
        }
        let positive = |v: f64| v > 0.0 && v.is_finite();
        if !positive(config.waypoint_tolerance_m)
            || !positive(config.release_distance_m)
            || !positive(config.landed_height_m)
            || config.pose_max_age_ns == 0
            || config.stall_timeout_ns == Some(0)
        {
            return Err(MissionConfigError::NotPositive);
        }
        // Takeoff, a release (or skip) and a reach per waypoint, the end (or a skip to
        // it), the landing: each at most once, and at most one stall before each of
        // them and after the last, so `update` never grows the vector.
        let progress = 2 * config.waypoints.len() + 3;
        let stalls = if config.stall_timeout_ns.is_some() {
            progress + 1
        } else {
            0
        };
        let capacity = progress + stalls;
        Ok(Self {
            config,
            phase: Phase::WaitingForLeader,
            yaw_rad: None,
            tracked: None,
            events: Vec::with_capacity(capacity),
            progress_ns: 0,
            stall_recorded: false,
        })
    }

    /// A restarted server: where a previous incarnation's `events` (in order) left
    /// the mission, so that it goes on from there instead of starting over. The
    /// takeoff target becomes where the takeoff completed; the heading is the
    /// leader's at its next fix, as at a start. Events that the state machine could
    /// not have recorded in that order are refused.
    pub fn resume(
        config: MissionConfig,
        events: &[MissionEvent],
    ) -> Result<Self, MissionConfigError> {
        let mut server = Self::new(config)?;
        let last_index = server.config.waypoints.len() - 1;
        for (i, event) in events.iter().enumerate() {
            let next = match (server.phase, *event) {
                (_, MissionEvent::Stalled { .. }) if !server.stall_recorded => {
                    server.stall_recorded = true;
                    Some(server.phase)
                }
                (Phase::WaitingForLeader, MissionEvent::TakeoffComplete { position_m, .. }) => {
                    Some(Phase::Takeoff {
                        target_m: Vector3::new(
                            position_m.x,
                            position_m.y,
                            server.config.takeoff_altitude_m,
                        ),
                        complete: true,
                    })
                }
                (
                    Phase::Takeoff { complete: true, .. },
                    MissionEvent::WaypointReleased { index: 0, .. },
                ) => Some(Phase::Waypoint {
                    index: 0,
                    reached: false,
                }),
                (
                    Phase::Waypoint {
                        index,
                        reached: false,
                    },
                    MissionEvent::WaypointReached { index: reached, .. },
                ) if reached == index => Some(Phase::Waypoint {
                    index,
                    reached: true,
                }),
                (
                    Phase::Waypoint {
                        index,
                        reached: true,
                    },
                    MissionEvent::WaypointReleased { index: next, .. },
                ) if next == index + 1 && next <= last_index => Some(Phase::Waypoint {
                    index: next,
                    reached: false,
                }),
                (
                    Phase::Waypoint {
                        index,
                        reached: true,
                    },
                    MissionEvent::MissionEndReleased { .. },
                ) if index == last_index => Some(Phase::MissionEnd { landed: false }),
                (Phase::MissionEnd { landed: false }, MissionEvent::Landed { .. }) => {
                    Some(Phase::MissionEnd { landed: true })
                }
                // A resumed server is `WaitingForLeader` until the takeoff completed.
                (phase, MissionEvent::Skipped { to, .. }) => {
                    let phase = match phase {
                        Phase::WaitingForLeader => Phase::Takeoff {
                            target_m: Vector3::zeros(),
                            complete: false,
                        },
                        phase => phase,
                    };
                    Self::skip_target(
                        phase,
                        server.config.waypoints.len(),
                        server.config.stall_policy,
                    )
                    .filter(|target| *target == to)
                    .map(Self::phase_after_skip)
                }
                _ => None,
            };
            let Some(next) = next else {
                return Err(MissionConfigError::OutOfOrder {
                    index: i,
                    name: event.name(),
                });
            };
            if !matches!(event, MissionEvent::Stalled { .. }) {
                server.stall_recorded = false;
                server.progress_ns = event.t_ns();
            }
            server.phase = next;
            server.record(*event);
        }
        Ok(server)
    }

    pub fn config(&self) -> &MissionConfig {
        &self.config
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Every event so far, in the order they happened.
    pub fn events(&self) -> &[MissionEvent] {
        &self.events
    }

    /// One update at sim time `now_ns` with the latest fixes (`None`: none, or the
    /// body was not tracked). Fixes older than the pose age limit count as missing.
    pub fn update(
        &mut self,
        now_ns: u64,
        leader: Option<&Fix>,
        follower: Option<&Fix>,
    ) -> MissionStep {
        let first_event = self.events.len();
        let usable = |fix: Option<&Fix>| {
            fix.filter(|f| {
                f.is_finite() && now_ns.saturating_sub(f.stamp_ns) <= self.config.pose_max_age_ns
            })
            .copied()
        };
        let leader = usable(leader);
        let follower = usable(follower);
        let tracking = match (self.tracked, leader.is_some()) {
            (Some(true), false) => Some(Tracking::Lost),
            (Some(false), true) if self.phase != Phase::WaitingForLeader => {
                Some(Tracking::Regained)
            }
            _ => None,
        };
        self.tracked = Some(leader.is_some());
        let Some(leader) = leader else {
            self.watch_for_stall(now_ns, first_event);
            return MissionStep {
                leader: None,
                leader_yaw_rad: self.yaw_rad.unwrap_or(0.0),
                follower: None,
                tracking,
                new_events: first_event..first_event,
            };
        };
        let yaw_rad = *self.yaw_rad.get_or_insert(leader.yaw_rad);
        if self.phase == Phase::WaitingForLeader {
            let p = leader.position_m;
            self.phase = Phase::Takeoff {
                target_m: Vector3::new(p.x, p.y, self.config.takeoff_altitude_m),
                complete: false,
            };
        }
        // Each pass either advances the phase by one step or ends the loop; a
        // mission has finitely many steps.
        while self.advance(now_ns, &leader, follower.as_ref()) {}
        self.watch_for_stall(now_ns, first_event);
        MissionStep {
            leader: self.leader_order(),
            leader_yaw_rad: yaw_rad,
            follower: self.follower_order(&leader),
            tracking,
            new_events: first_event..self.events.len(),
        }
    }

    /// One step of Fig. 3.5 if its condition holds; whether it took it.
    fn advance(&mut self, now_ns: u64, leader: &Fix, follower: Option<&Fix>) -> bool {
        let tolerance = self.config.waypoint_tolerance_m;
        let at = |target: &Vector3<f64>| (leader.position_m - target).norm() <= tolerance;
        let next = match self.phase {
            Phase::WaitingForLeader => return false,
            Phase::Takeoff {
                target_m,
                complete: false,
            } => {
                if !at(&target_m) {
                    return false;
                }
                self.record(MissionEvent::TakeoffComplete {
                    t_ns: now_ns,
                    position_m: leader.position_m,
                });
                Phase::Takeoff {
                    target_m,
                    complete: true,
                }
            }
            Phase::Takeoff { complete: true, .. } => {
                let Some(follower_distance_m) = self.release(leader, follower) else {
                    return false;
                };
                self.record(MissionEvent::WaypointReleased {
                    index: 0,
                    t_ns: now_ns,
                    follower_distance_m,
                });
                Phase::Waypoint {
                    index: 0,
                    reached: false,
                }
            }
            Phase::Waypoint {
                index,
                reached: false,
            } => {
                if !at(&self.config.waypoints[index]) {
                    return false;
                }
                self.record(MissionEvent::WaypointReached {
                    index,
                    t_ns: now_ns,
                    position_m: leader.position_m,
                });
                Phase::Waypoint {
                    index,
                    reached: true,
                }
            }
            Phase::Waypoint {
                index,
                reached: true,
            } => {
                let Some(follower_distance_m) = self.release(leader, follower) else {
                    return false;
                };
                if index + 1 < self.config.waypoints.len() {
                    self.record(MissionEvent::WaypointReleased {
                        index: index + 1,
                        t_ns: now_ns,
                        follower_distance_m,
                    });
                    Phase::Waypoint {
                        index: index + 1,
                        reached: false,
                    }
                } else {
                    self.record(MissionEvent::MissionEndReleased {
                        t_ns: now_ns,
                        follower_distance_m,
                    });
                    Phase::MissionEnd { landed: false }
                }
            }
            Phase::MissionEnd { landed: false } => {
                if leader.position_m.z > self.config.landed_height_m {
                    return false;
                }
                self.record(MissionEvent::Landed {
                    t_ns: now_ns,
                    position_m: leader.position_m,
                });
                Phase::MissionEnd { landed: true }
            }
            Phase::MissionEnd { landed: true } => return false,
        };
        self.phase = next;
        true
    }

    /// The release rule (§3.1, §3.4): `Some(distance)` when the follower is closer
    /// than the release distance to the leader's x-y (`Some(None)` without a
    /// follower); `None` while it is farther or not tracked.
    fn release(&self, leader: &Fix, follower: Option<&Fix>) -> Option<Option<f64>> {
        if !self.config.has_follower {
            return Some(None);
        }
        let distance = (follower?.xy() - leader.xy()).norm();
        (distance < self.config.release_distance_m).then_some(Some(distance))
    }

    /// Progress (an event since `first_event`) restarts the stall clock; a mission
    /// not yet landed with none for the timeout records one stall.
    fn watch_for_stall(&mut self, now_ns: u64, first_event: usize) {
        if self.events.len() > first_event {
            self.progress_ns = now_ns;
            self.stall_recorded = false;
            return;
        }
        let Some(timeout) = self.config.stall_timeout_ns else {
            return;
        };
        let landed = self.phase == Phase::MissionEnd { landed: true };
        if !landed && !self.stall_recorded && now_ns.saturating_sub(self.progress_ns) >= timeout {
            self.stall_recorded = true;
            let since_ns = self.progress_ns;
            let phase = self.phase.name();
            self.record(MissionEvent::Stalled {
                t_ns: now_ns,
                since_ns,
                phase,
            });
            let waypoints = self.config.waypoints.len();
            if let Some(to) = Self::skip_target(self.phase, waypoints, self.config.stall_policy) {
                self.record(MissionEvent::Skipped { t_ns: now_ns, to });
                self.phase = Self::phase_after_skip(to);
                // A skip is progress: the next stall needs another timeout.
                self.progress_ns = now_ns;
                self.stall_recorded = false;
            }
        }
    }

    /// Where a stall in `phase` skips to under `policy` (see [`MissionEvent::Skipped`]);
    /// `None` when the policy only reports, or there is nothing to give up.
    fn skip_target(phase: Phase, waypoints: usize, policy: StallPolicy) -> Option<Option<usize>> {
        let next = match phase {
            Phase::Takeoff { .. } => 0,
            Phase::Waypoint { index, .. } => index + 1,
            Phase::WaitingForLeader | Phase::MissionEnd { .. } => return None,
        };
        match policy {
            StallPolicy::Report => None,
            StallPolicy::Skip => Some((next < waypoints).then_some(next)),
            StallPolicy::Land => Some(None),
        }
    }

    fn phase_after_skip(to: Option<usize>) -> Phase {
        match to {
            Some(index) => Phase::Waypoint {
                index,
                reached: false,
            },
            None => Phase::MissionEnd { landed: false },
        }
    }

    fn record(&mut self, event: MissionEvent) {
        debug_assert!(self.events.len() < self.events.capacity());
        self.events.push(event);
    }

    fn leader_order(&self) -> Option<LeaderOrder> {
        match self.phase {
            Phase::WaitingForLeader => None,
            Phase::Takeoff { target_m, .. } => Some(LeaderOrder::Takeoff { target_m }),
            Phase::Waypoint { index, .. } => Some(LeaderOrder::GotoWaypoint {
                index,
                target_m: self.config.waypoints[index],
            }),
            Phase::MissionEnd { .. } => Some(LeaderOrder::MissionEnd {
                landing_m: Vector3::new(self.config.landing_m.x, self.config.landing_m.y, 0.0),
            }),
        }
    }

    fn follower_order(&self, leader: &Fix) -> Option<FollowerOrder> {
        let waypoint_index = match self.phase {
            Phase::Takeoff { complete: true, .. } => 0,
            Phase::Waypoint { index, .. } => index,
            Phase::WaitingForLeader | Phase::Takeoff { .. } | Phase::MissionEnd { .. } => {
                return None;
            }
        };
        Some(FollowerOrder {
            target_m: leader.xy(),
            waypoint_index,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// The 0.6 m square of Fig. 4.17 at 1 m, landing at the centre.
    fn square(has_follower: bool) -> MissionConfig {
        MissionConfig {
            waypoints: vec![
                Vector3::new(0.3, 0.3, 1.0),
                Vector3::new(-0.3, 0.3, 1.0),
                Vector3::new(-0.3, -0.3, 1.0),
                Vector3::new(0.3, -0.3, 1.0),
            ],
            takeoff_altitude_m: 1.0,
            waypoint_tolerance_m: 0.1,
            release_distance_m: 0.25,
            landing_m: Vector2::zeros(),
            has_follower,
            pose_max_age_ns: MissionConfig::DEFAULT_POSE_MAX_AGE_NS,
            landed_height_m: MissionConfig::DEFAULT_LANDED_HEIGHT_M,
            stall_timeout_ns: None,
            stall_policy: StallPolicy::Report,
        }
    }

    /// Flies `square` with a follower kept 2 m away (a post in its way) under
    /// `policy` with a 5 s stall timeout, the leader reaching each waypoint it is
    /// sent to 1 s later, for 40 s; the events.
    fn blocked_follower(policy: StallPolicy) -> (MissionServer, Vec<MissionEvent>) {
        let mut config = square(true);
        config.stall_timeout_ns = Some(5_000_000_000);
        config.stall_policy = policy;
        let mut server = MissionServer::new(config).unwrap();
        let s = 1_000_000_000u64;
        let away = |t| fix(2.0, 2.0, 0.0, t);
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), Some(&away(0)));
        let mut target = Vector3::new(0.0, 0.0, 1.0);
        for t in (1..40).map(|k| k * s) {
            let step = server.update(t, Some(&at(target, t)), Some(&away(t)));
            if let Some(order) = step.leader {
                target = order.target_m();
            }
        }
        let events = server.events().to_vec();
        (server, events)
    }

    #[test]
    fn under_skip_a_stalled_release_goes_on_to_the_next_waypoint_and_the_end() {
        let (server, events) = blocked_follower(StallPolicy::Skip);
        let skips: Vec<_> = events
            .iter()
            .filter_map(|e| match e {
                MissionEvent::Skipped { to, .. } => Some(*to),
                _ => None,
            })
            .collect();
        // Waypoint 0 after the takeoff hover, 1–3 after each reach, then the end.
        assert_eq!(skips, [Some(0), Some(1), Some(2), Some(3), None]);
        assert!(
            events
                .iter()
                .all(|e| !matches!(e, MissionEvent::WaypointReleased { .. })),
            "no release broke the release rule: {events:?}"
        );
        // Each skip follows its stall, in the same update.
        for pair in events.windows(2) {
            if let [_, MissionEvent::Skipped { t_ns, .. }] = pair {
                assert!(matches!(pair[0], MissionEvent::Stalled { t_ns: s, .. } if s == *t_ns));
            }
        }
        assert!(matches!(server.phase(), Phase::MissionEnd { .. }));
        // A restarted server resumes from them.
        let resumed = MissionServer::resume(server.config().clone(), &events).unwrap();
        assert_eq!(resumed.phase(), server.phase());
    }

    #[test]
    fn under_land_a_stall_ends_the_mission_and_under_report_it_waits() {
        let (server, events) = blocked_follower(StallPolicy::Land);
        assert_eq!(
            events.iter().map(MissionEvent::name).collect::<Vec<_>>(),
            ["takeoff_complete", "stalled", "skipped", "landed"]
        );
        assert!(matches!(events[2], MissionEvent::Skipped { to: None, .. }));
        assert_eq!(server.phase(), Phase::MissionEnd { landed: true });

        let (server, events) = blocked_follower(StallPolicy::Report);
        assert_eq!(
            events.iter().map(MissionEvent::name).collect::<Vec<_>>(),
            ["takeoff_complete", "stalled"]
        );
        assert!(matches!(
            server.phase(),
            Phase::Takeoff { complete: true, .. }
        ));
    }

    #[test]
    fn a_skip_the_policy_could_not_have_made_is_refused_on_resume() {
        let (server, mut events) = blocked_follower(StallPolicy::Skip);
        let config = server.config().clone();
        let first_skip = events
            .iter()
            .position(|e| matches!(e, MissionEvent::Skipped { .. }))
            .unwrap();
        events[first_skip] = MissionEvent::Skipped {
            t_ns: events[first_skip].t_ns(),
            to: Some(2),
        };
        assert!(matches!(
            MissionServer::resume(config.clone(), &events),
            Err(MissionConfigError::OutOfOrder {
                name: "skipped",
                ..
            })
        ));
        let report = MissionConfig {
            stall_policy: StallPolicy::Report,
            ..config
        };
        let (_, skipped) = blocked_follower(StallPolicy::Skip);
        assert!(MissionServer::resume(report, &skipped).is_err());
    }

    #[test]
    fn a_mission_without_progress_for_the_timeout_stalls_once_per_stall() {
        let mut config = square(true);
        config.stall_timeout_ns = Some(5_000_000_000);
        let mut server = MissionServer::new(config).unwrap();
        let s = 1_000_000_000u64;
        // Takeoff completes at 1 s; the follower never comes under the drone.
        let up = |t| fix(0.0, 0.0, 1.0, t);
        let away = |t| fix(2.0, 2.0, 0.0, t);
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), Some(&away(0)));
        server.update(s, Some(&up(s)), Some(&away(s)));
        assert_eq!(server.events().last().unwrap().name(), "takeoff_complete");
        for t in (2..6).map(|k| k * s) {
            server.update(t, Some(&up(t)), Some(&away(t)));
        }
        assert_eq!(server.events().len(), 1, "4 s without progress is no stall");
        for t in (6..20).map(|k| k * s) {
            server.update(t, Some(&up(t)), Some(&away(t)));
        }
        let stalls: Vec<_> = server
            .events()
            .iter()
            .filter(|e| e.name() == "stalled")
            .collect();
        assert_eq!(
            stalls,
            [&MissionEvent::Stalled {
                t_ns: 6 * s,
                since_ns: s,
                phase: "takeoff"
            }]
        );
        // Progress (the follower arrives, waypoint 0 is released) and a new stall.
        let t = 20 * s;
        server.update(t, Some(&up(t)), Some(&fix(0.05, 0.0, 0.0, t)));
        assert_eq!(server.events().last().unwrap().name(), "waypoint_released");
        // Losing the leader does not hide a stall.
        server.update(26 * s, None, None);
        assert_eq!(server.events().last().unwrap().name(), "stalled");
    }

    fn fix(x: f64, y: f64, z: f64, stamp_ns: u64) -> Fix {
        Fix {
            position_m: Vector3::new(x, y, z),
            yaw_rad: 0.3,
            stamp_ns,
        }
    }

    fn at(p: Vector3<f64>, stamp_ns: u64) -> Fix {
        fix(p.x, p.y, p.z, stamp_ns)
    }

    /// A server without a follower flown by a leader that is always where it was
    /// ordered, for `ticks` updates 100 ms apart.
    fn flown(ticks: u64) -> MissionServer {
        let mut server = MissionServer::new(square(false)).unwrap();
        let mut at_m = Vector3::zeros();
        for tick in 0..ticks {
            let t = tick * 100 * MS;
            if let Some(order) = server.update(t, Some(&at(at_m, t)), None).leader {
                at_m = order.target_m();
            }
        }
        server
    }

    #[test]
    fn a_resumed_server_goes_on_where_its_events_left_the_mission() {
        for ticks in [0, 2, 3, 4, 5, 6, 9, 30] {
            let before = flown(ticks);
            let resumed = MissionServer::resume(square(false), before.events()).unwrap();
            assert_eq!(resumed.events(), before.events(), "after {ticks} updates");
            assert_eq!(
                resumed.phase().name(),
                before.phase().name(),
                "after {ticks} updates"
            );
            if let Phase::Waypoint { index, reached } = before.phase() {
                assert_eq!(resumed.phase(), Phase::Waypoint { index, reached });
            }
        }
        // Resumed on the way to a later waypoint, the next order is that waypoint,
        // never waypoint 0, with the heading of the resumed server's first fix.
        let (ticks, index) = (1..30)
            .find_map(|ticks| match flown(ticks).phase() {
                Phase::Waypoint { index, .. } if index >= 1 => Some((ticks, index)),
                _ => None,
            })
            .expect("the mission passes waypoint 1");
        let mut resumed = MissionServer::resume(square(false), flown(ticks).events()).unwrap();
        let t = 100 * ticks * MS;
        let step = resumed.update(t, Some(&fix(5.0, 5.0, 1.0, t)), None);
        assert!(
            matches!(step.leader, Some(LeaderOrder::GotoWaypoint { index: i, .. }) if i == index),
            "{:?}",
            step.leader
        );
        assert_eq!(step.leader_yaw_rad, 0.3);
        // Its first fix is no "tracked again": it had not lost the leader.
        assert_eq!(step.tracking, None);
        assert!(flown(30).phase() == Phase::MissionEnd { landed: true });
    }

    #[test]
    fn events_out_of_the_state_machines_order_are_refused() {
        let events = flown(30).events().to_vec();
        let p = Vector3::zeros();
        let cases: [(Vec<MissionEvent>, usize); 4] = [
            (events[1..].to_vec(), 0),
            (vec![events[0], events[0]], 1),
            (
                vec![
                    events[0],
                    MissionEvent::WaypointReleased {
                        index: 1,
                        t_ns: 0,
                        follower_distance_m: None,
                    },
                ],
                1,
            ),
            (
                [
                    &events[..],
                    &[MissionEvent::Landed {
                        t_ns: 0,
                        position_m: p,
                    }],
                ]
                .concat(),
                events.len(),
            ),
        ];
        for (events, index) in cases {
            assert!(
                matches!(
                    MissionServer::resume(square(false), &events),
                    Err(MissionConfigError::OutOfOrder { index: i, .. }) if i == index
                ),
                "{events:?}"
            );
        }
    }

    #[test]
    fn rejects_bad_missions() {
        let mut c = square(false);
        c.waypoints.clear();
        assert_eq!(
            MissionServer::new(c).unwrap_err(),
            MissionConfigError::NoWaypoints
        );
        let mut c = square(false);
        c.takeoff_altitude_m = 0.4;
        assert_eq!(
            MissionServer::new(c).unwrap_err(),
            MissionConfigError::TakeoffTooLow
        );
        let mut c = square(false);
        c.takeoff_altitude_m = f64::NAN;
        assert_eq!(
            MissionServer::new(c).unwrap_err(),
            MissionConfigError::TakeoffTooLow
        );
        let mut c = square(false);
        c.landing_m.x = f64::INFINITY;
        assert_eq!(
            MissionServer::new(c).unwrap_err(),
            MissionConfigError::NonFinite
        );
        let mut c = square(false);
        c.release_distance_m = 0.0;
        assert_eq!(
            MissionServer::new(c).unwrap_err(),
            MissionConfigError::NotPositive
        );
    }

    #[test]
    fn nothing_is_ordered_before_the_leader_is_seen_then_it_takes_off_where_it_stands() {
        let mut server = MissionServer::new(square(true)).unwrap();
        let step = server.update(0, None, None);
        assert_eq!(
            (step.leader, step.follower, step.tracking),
            (None, None, None)
        );
        let step = server.update(10 * MS, Some(&fix(0.1, -0.2, 0.0, 10 * MS)), None);
        assert_eq!(
            step.leader,
            Some(LeaderOrder::Takeoff {
                target_m: Vector3::new(0.1, -0.2, 1.0)
            })
        );
        assert_eq!(step.leader_yaw_rad, 0.3);
        // No follower order before the takeoff completes, even with the UGV under it.
        assert_eq!(step.follower, None);
        assert_eq!(step.tracking, None);
        // The takeoff point is latched: drifting does not move it.
        let step = server.update(20 * MS, Some(&fix(0.15, -0.2, 0.5, 20 * MS)), None);
        assert_eq!(
            step.leader.unwrap().target_m(),
            Vector3::new(0.1, -0.2, 1.0)
        );
        assert!(server.events().is_empty());
    }

    #[test]
    fn waypoint_zero_waits_for_the_follower_under_the_hovering_leader() {
        let mut server = MissionServer::new(square(true)).unwrap();
        let t = 1000 * MS;
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), None);
        // Takeoff complete; the follower is 0.5 m away: hover, follower ordered under.
        let step = server.update(
            t,
            Some(&fix(0.0, 0.0, 0.95, t)),
            Some(&fix(0.5, 0.0, 0.0, t)),
        );
        assert_eq!(
            server.events(),
            [MissionEvent::TakeoffComplete {
                t_ns: t,
                position_m: Vector3::new(0.0, 0.0, 0.95)
            }]
        );
        assert_eq!(step.new_events, 0..1);
        assert!(matches!(step.leader, Some(LeaderOrder::Takeoff { .. })));
        assert_eq!(
            step.follower,
            Some(FollowerOrder {
                target_m: Vector2::zeros(),
                waypoint_index: 0
            })
        );
        // Exactly at the release distance is not "less than 0.25 m".
        let step = server.update(
            t + 10 * MS,
            Some(&fix(0.0, 0.0, 1.0, t + 10 * MS)),
            Some(&fix(0.25, 0.0, 0.0, t + 10 * MS)),
        );
        assert!(matches!(step.leader, Some(LeaderOrder::Takeoff { .. })));
        assert!(step.new_events.is_empty());
        let step = server.update(
            t + 20 * MS,
            Some(&fix(0.0, 0.0, 1.0, t + 20 * MS)),
            Some(&fix(0.2, 0.0, 0.0, t + 20 * MS)),
        );
        assert_eq!(
            step.leader,
            Some(LeaderOrder::GotoWaypoint {
                index: 0,
                target_m: Vector3::new(0.3, 0.3, 1.0)
            })
        );
        assert_eq!(
            server.events()[step.new_events][0],
            MissionEvent::WaypointReleased {
                index: 0,
                t_ns: t + 20 * MS,
                follower_distance_m: Some(0.2)
            }
        );
    }

    #[test]
    fn a_reached_waypoint_is_held_until_the_follower_catches_up() {
        let mut server = MissionServer::new(square(true)).unwrap();
        let under = |p: Vector3<f64>, t| fix(p.x, p.y, 0.0, t);
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), None);
        let hover = Vector3::new(0.0, 0.0, 1.0);
        server.update(MS, Some(&at(hover, MS)), Some(&under(hover, MS)));
        assert_eq!(
            server.phase(),
            Phase::Waypoint {
                index: 0,
                reached: false
            }
        );
        let wp0 = square(true).waypoints[0];
        // The leader is at waypoint 0, the follower still at the start.
        let step = server.update(2 * MS, Some(&at(wp0, 2 * MS)), Some(&under(hover, 2 * MS)));
        assert_eq!(
            step.leader,
            Some(LeaderOrder::GotoWaypoint {
                index: 0,
                target_m: wp0
            })
        );
        assert_eq!(step.follower.unwrap().target_m, wp0.xy());
        assert_eq!(
            server.phase(),
            Phase::Waypoint {
                index: 0,
                reached: true
            }
        );
        // A follower fix that is too old does not count.
        let step = server.update(
            200 * MS,
            Some(&at(wp0, 200 * MS)),
            Some(&under(wp0, 2 * MS)),
        );
        assert!(step.new_events.is_empty());
        // The follower arrives: waypoint 1 is released.
        let step = server.update(
            300 * MS,
            Some(&at(wp0, 300 * MS)),
            Some(&under(wp0 + Vector3::new(0.1, 0.0, 0.0), 300 * MS)),
        );
        assert_eq!(
            step.leader,
            Some(LeaderOrder::GotoWaypoint {
                index: 1,
                target_m: square(true).waypoints[1]
            })
        );
        let MissionEvent::WaypointReleased {
            index: 1,
            follower_distance_m: Some(d),
            ..
        } = server.events()[step.new_events.start]
        else {
            panic!("{:?}", server.events());
        };
        assert!((d - 0.1).abs() < 1e-12);
    }

    /// Flies the whole mission with a leader that jumps to each target it is given
    /// and a follower that trails it by `lag` updates.
    fn fly(server: &mut MissionServer, lag: usize, updates: usize) -> Vec<MissionStep> {
        let mut leader = Vector3::new(0.0, 0.0, 0.0);
        let mut trail = vec![leader.xy(); lag + 1];
        let mut steps = Vec::new();
        for k in 0..updates {
            let t = k as u64 * 10 * MS;
            let follower = trail[0];
            let step = server.update(
                t,
                Some(&at(leader, t)),
                Some(&fix(follower.x, follower.y, 0.0, t)),
            );
            if let Some(order) = step.leader {
                leader = order.target_m();
            }
            trail.remove(0);
            trail.push(leader.xy());
            steps.push(step);
        }
        steps
    }

    #[test]
    fn the_whole_square_in_order_with_the_release_rule_then_landing_at_the_centre() {
        let config = square(true);
        let mut server = MissionServer::new(config.clone()).unwrap();
        let steps = fly(&mut server, 5, 200);
        let events = server.events();
        let names: Vec<_> = events.iter().map(MissionEvent::name).collect();
        assert_eq!(
            names,
            [
                "takeoff_complete",
                "waypoint_released",
                "waypoint_reached",
                "waypoint_released",
                "waypoint_reached",
                "waypoint_released",
                "waypoint_reached",
                "waypoint_released",
                "waypoint_reached",
                "mission_end_released",
                "landed",
            ]
        );
        let mut expected_index = 0;
        for pair in events.windows(2) {
            assert!(pair[0].t_ns() <= pair[1].t_ns());
        }
        for event in events {
            match *event {
                MissionEvent::WaypointReleased {
                    index,
                    follower_distance_m,
                    ..
                } => {
                    assert_eq!(index, expected_index);
                    assert!(follower_distance_m.unwrap() < config.release_distance_m);
                }
                MissionEvent::WaypointReached { index, .. } => {
                    assert_eq!(index, expected_index);
                    expected_index += 1;
                }
                MissionEvent::MissionEndReleased {
                    follower_distance_m,
                    ..
                } => assert!(follower_distance_m.unwrap() < 0.25),
                MissionEvent::Landed { position_m, .. } => {
                    assert_eq!(position_m, Vector3::zeros());
                }
                MissionEvent::TakeoffComplete { .. } => {}
                MissionEvent::Stalled { .. } | MissionEvent::Skipped { .. } => {
                    panic!("the square flies without a stall")
                }
            }
        }
        assert_eq!(expected_index, 4);
        assert_eq!(server.phase(), Phase::MissionEnd { landed: true });
        let last = steps.last().unwrap();
        assert_eq!(
            last.leader,
            Some(LeaderOrder::MissionEnd {
                landing_m: Vector3::zeros()
            })
        );
        assert_eq!(last.follower, None);
        // The event vector never grew past what `new` reserved.
        assert_eq!(server.events.capacity(), 2 * 4 + 3);
    }

    #[test]
    fn without_a_follower_a_reached_waypoint_releases_the_next_at_once() {
        let mut server = MissionServer::new(square(false)).unwrap();
        fly(&mut server, 0, 20);
        let released: Vec<_> = server
            .events()
            .iter()
            .filter_map(|e| match *e {
                MissionEvent::WaypointReleased {
                    index,
                    t_ns,
                    follower_distance_m,
                } => Some((index, t_ns / MS, follower_distance_m)),
                _ => None,
            })
            .collect();
        // Takeoff reached at the second update releases waypoint 0 in the same one;
        // each later waypoint is reached (and the next released) one update later.
        assert_eq!(
            released,
            [(0, 10, None), (1, 20, None), (2, 30, None), (3, 40, None)]
        );
        assert_eq!(server.phase(), Phase::MissionEnd { landed: true });
    }

    #[test]
    fn a_lost_leader_stops_every_order_and_the_mission_until_it_is_tracked_again() {
        let mut server = MissionServer::new(square(true)).unwrap();
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), None);
        let hover = fix(0.0, 0.0, 1.0, MS);
        let step = server.update(MS, Some(&hover), Some(&fix(0.0, 0.0, 0.0, MS)));
        assert!(matches!(
            step.leader,
            Some(LeaderOrder::GotoWaypoint { index: 0, .. })
        ));
        // Missing: no order to anyone.
        let step = server.update(2 * MS, None, Some(&fix(0.0, 0.0, 0.0, 2 * MS)));
        assert_eq!(step.tracking, Some(Tracking::Lost));
        assert_eq!((step.leader, step.follower), (None, None));
        // Still lost: no second report.
        let step = server.update(3 * MS, None, None);
        assert_eq!(step.tracking, None);
        // A fix too old to be the present, then a non-finite one: still lost, and
        // the mission does not advance although the stale fix is at waypoint 0.
        let wp0 = square(true).waypoints[0];
        let step = server.update(500 * MS, Some(&at(wp0, 300 * MS)), None);
        assert_eq!((step.leader, step.tracking), (None, None));
        let step = server.update(510 * MS, Some(&fix(f64::NAN, 0.0, 1.0, 510 * MS)), None);
        assert_eq!(step.leader, None);
        assert_eq!(
            server.phase(),
            Phase::Waypoint {
                index: 0,
                reached: false
            }
        );
        // Tracked again: orders resume where the mission was.
        let step = server.update(520 * MS, Some(&fix(0.0, 0.0, 1.0, 520 * MS)), None);
        assert_eq!(step.tracking, Some(Tracking::Regained));
        assert!(matches!(
            step.leader,
            Some(LeaderOrder::GotoWaypoint { index: 0, .. })
        ));
        assert_eq!(step.follower.unwrap().target_m, Vector2::zeros());
    }

    #[test]
    fn a_missing_follower_holds_the_release_but_not_its_own_order() {
        let mut server = MissionServer::new(square(true)).unwrap();
        server.update(0, Some(&fix(0.0, 0.0, 0.0, 0)), None);
        let step = server.update(MS, Some(&fix(0.0, 0.0, 1.0, MS)), None);
        assert!(matches!(step.leader, Some(LeaderOrder::Takeoff { .. })));
        assert_eq!(step.follower.unwrap().target_m, Vector2::zeros());
        assert_eq!(
            server.phase(),
            Phase::Takeoff {
                target_m: Vector3::new(0.0, 0.0, 1.0),
                complete: true
            }
        );
    }
}
