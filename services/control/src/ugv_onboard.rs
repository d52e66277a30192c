//! The QBot 2e's onboard decisions (uav-ugv-leader-follower §3.4–3.5) as one pure
//! step: which order stands, whether the inputs are fresh enough to drive, and
//! follow-or-avoid. The `ugv` process reads its ports into [`UgvOnboard`], calls
//! it, and writes the [`DriveCommand`] it returns.
//!
//! * Orders pass the [`CommandAgeGate`]: a late, duplicated or replayed order is
//!   never acted upon. A `Follow` order's target may move every order; any other
//!   order (hold, mission end, the flying vehicle's takeoff or land) stops the
//!   robot.
//! * Two stale-input stops (Fig. 3.4: the follower runs "until there is a
//!   tracking problem"): the orders, which carry the target (the drone's x-y),
//!   and motion capture; either stale stops the robot. A fixed goal has no
//!   orders to go stale.
//! * With a standing `Follow` and both inputs fresh, the avoidance
//!   ([`UgvAvoidance`]) drives; otherwise the robot stops.

use nalgebra::Point2;

use crate::InputError;
use crate::failsafe::{
    CommandAgeGate, CommandAgeGateConfig, FailsafeConfigError, StaleReason, UgvAction,
    UgvStaleStop, UgvStaleStopConfig,
};
use crate::ugv_avoidance::{DriveCommand, UgvAvoidance, UgvAvoidanceConfig, UgvInputs, UgvUpdate};
use crate::wavefront::{ParamError, Pose2};

/// Where the robot's target comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// The mission server's orders (the drone's x-y).
    Orders,
    /// A fixed point: a position-hold setpoint's x-y.
    Fixed(Point2<f64>),
}

/// What an order asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// Follow the drone's x-y.
    Follow(Point2<f64>),
    /// Stand still.
    Stop,
}

/// [`UgvOnboard`] settings.
#[derive(Debug, Clone)]
pub struct UgvOnboardConfig {
    pub goal: Goal,
    pub avoidance: UgvAvoidanceConfig,
    pub command_age: CommandAgeGateConfig,
    /// The stop on silent orders.
    pub order_stale: UgvStaleStopConfig,
    /// The stop on silent motion capture.
    pub pose_stale: UgvStaleStopConfig,
}

/// A rejected [`UgvOnboardConfig`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UgvOnboardConfigError {
    #[error("avoidance: {0}")]
    Avoidance(#[from] ParamError),
    #[error("failsafe: {0}")]
    Failsafe(#[from] FailsafeConfigError),
}

/// Which input a stale-input stop watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WatchedInput {
    Orders,
    Mocap,
}

impl WatchedInput {
    pub fn name(self) -> &'static str {
        match self {
            Self::Orders => "orders",
            Self::Mocap => "mocap",
        }
    }
}

/// A stale-input stop that changed its action this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaleChange {
    pub input: WatchedInput,
    pub action: UgvAction,
    /// Whether it had acted before (its first action is no change of state).
    pub had_acted: bool,
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct OnboardStep {
    /// The command for the drive.
    pub command: DriveCommand,
    /// The stops that changed their action, orders first.
    pub stale_changes: [Option<StaleChange>; 2],
    /// The avoidance's update when it drove, or why it refused its inputs
    /// (the robot then stops); `None` when the robot did not drive.
    pub avoidance: Option<Result<(UgvInputs, UgvUpdate), (UgvInputs, InputError)>>,
}

/// The robot's onboard computer, without its ports.
#[derive(Debug, Clone)]
pub struct UgvOnboard {
    goal: Goal,
    avoidance: UgvAvoidance,
    gate: CommandAgeGate,
    order_stale: UgvStaleStop,
    pose_stale: UgvStaleStop,
    pose: Option<Pose2>,
    last_pose_ns: Option<u64>,
    ranges: (Option<f64>, Option<f64>),
    order: Option<Order>,
    actions: [Option<UgvAction>; 2],
}

impl UgvOnboard {
    pub fn new(config: UgvOnboardConfig) -> Result<Self, UgvOnboardConfigError> {
        Ok(Self {
            goal: config.goal,
            avoidance: UgvAvoidance::new(config.avoidance)?,
            gate: CommandAgeGate::new(config.command_age)?,
            order_stale: UgvStaleStop::new(config.order_stale)?,
            pose_stale: UgvStaleStop::new(config.pose_stale)?,
            pose: None,
            last_pose_ns: None,
            ranges: (None, None),
            order: match config.goal {
                Goal::Orders => None,
                Goal::Fixed(target) => Some(Order::Follow(target)),
            },
            actions: [None; 2],
        })
    }

    /// Where the target comes from.
    pub fn goal(&self) -> Goal {
        self.goal
    }

    /// The avoidance (its configuration, mode and planner).
    pub fn avoidance(&self) -> &UgvAvoidance {
        &self.avoidance
    }

    /// The last tracked pose.
    pub fn pose(&self) -> Option<Pose2> {
        self.pose
    }

    /// The standing order.
    pub fn order(&self) -> Option<Order> {
        self.order
    }

    /// Offers an order stamped `stamp_ns` at `now_ns`: refused if stale, else it
    /// stands; `Ok(true)` when it changes what the robot does (a moving `Follow`
    /// target is no change).
    pub fn offer_order(
        &mut self,
        now_ns: u64,
        stamp_ns: u64,
        order: Order,
    ) -> Result<bool, StaleReason> {
        self.gate.accept(now_ns, stamp_ns)?;
        let changed = match (self.order, order) {
            (Some(Order::Follow(_)), Order::Follow(_)) => false,
            (previous, next) => previous != Some(next),
        };
        self.order = Some(order);
        Ok(changed)
    }

    /// One tick: `pose` is this tick's tracked mocap pose (none if no sample or
    /// untracked), `ranges` this tick's ranger ping (left, right; none if no
    /// ping: the last one holds).
    pub fn step(
        &mut self,
        now_ns: u64,
        dt_s: f64,
        pose: Option<Pose2>,
        ranges: Option<(Option<f64>, Option<f64>)>,
    ) -> OnboardStep {
        if let Some(pose) = pose {
            self.pose = Some(pose);
            self.last_pose_ns = Some(now_ns);
        }
        if let Some(ranges) = ranges {
            self.ranges = ranges;
        }
        // The drone's x-y travels in the order, so command and target are
        // equally fresh.
        let last_order_ns = self.gate.last_accepted_ns();
        let orders = match self.goal {
            Goal::Orders => self
                .order_stale
                .update(now_ns, last_order_ns, last_order_ns),
            Goal::Fixed(_) => UgvAction::Drive,
        };
        let mocap = self
            .pose_stale
            .update(now_ns, self.last_pose_ns, self.last_pose_ns);
        let mut stale_changes = [None; 2];
        for (slot, (input, action)) in
            [(WatchedInput::Orders, orders), (WatchedInput::Mocap, mocap)]
                .into_iter()
                .enumerate()
        {
            if input == WatchedInput::Orders && self.goal != Goal::Orders {
                continue;
            }
            let previous = &mut self.actions[slot];
            if *previous != Some(action) {
                stale_changes[slot] = Some(StaleChange {
                    input,
                    action,
                    had_acted: previous.is_some(),
                });
                *previous = Some(action);
            }
        }
        let (command, avoidance) = match (self.order, orders, mocap, self.pose) {
            (Some(Order::Follow(target)), UgvAction::Drive, UgvAction::Drive, Some(pose)) => {
                let inputs = UgvInputs {
                    pose,
                    target,
                    left_range_m: self.ranges.0,
                    right_range_m: self.ranges.1,
                };
                match self.avoidance.update(&inputs, dt_s) {
                    Ok(update) => (update.command, Some(Ok((inputs, update)))),
                    Err(error) => (DriveCommand::STOP, Some(Err((inputs, error)))),
                }
            }
            _ => (DriveCommand::STOP, None),
        };
        OnboardStep {
            command,
            stale_changes,
            avoidance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn onboard(goal: Goal) -> UgvOnboard {
        UgvOnboard::new(UgvOnboardConfig {
            goal,
            avoidance: UgvAvoidanceConfig::corrected(),
            command_age: CommandAgeGateConfig {
                max_age_s: 0.5,
                future_tolerance_s: 0.0,
            },
            order_stale: UgvStaleStopConfig {
                stale_timeout_s: 1.0,
            },
            pose_stale: UgvStaleStopConfig {
                stale_timeout_s: 0.2,
            },
        })
        .unwrap()
    }

    fn pose() -> Option<Pose2> {
        Some(Pose2::new(0.0, 0.0, 0.0))
    }

    const AHEAD: Order = Order::Follow(Point2::new(2.0, 0.0));

    #[test]
    fn a_standing_follow_with_fresh_inputs_drives_and_a_stop_order_stops() {
        let mut ugv = onboard(Goal::Orders);
        // Nothing ordered yet: waiting, not driving.
        let step = ugv.step(0, 0.01, pose(), None);
        assert_eq!(step.command, DriveCommand::STOP);
        assert!(step.avoidance.is_none());
        assert_eq!(ugv.offer_order(10 * MS, 10 * MS, AHEAD), Ok(true));
        // A moving target is no change of what the robot does.
        let nearer = Order::Follow(Point2::new(1.5, 0.0));
        assert_eq!(ugv.offer_order(20 * MS, 20 * MS, nearer), Ok(false));
        let step = ugv.step(20 * MS, 0.01, pose(), Some((None, None)));
        assert!(step.command.v_mps > 0.0, "{:?}", step.command);
        assert!(matches!(step.avoidance, Some(Ok(_))));
        assert_eq!(ugv.offer_order(30 * MS, 30 * MS, Order::Stop), Ok(true));
        assert_eq!(
            ugv.step(30 * MS, 0.01, pose(), None).command,
            DriveCommand::STOP
        );
    }

    #[test]
    fn stale_orders_are_refused_and_silent_inputs_stop_the_robot() {
        let mut ugv = onboard(Goal::Orders);
        assert!(matches!(
            ugv.offer_order(1_000 * MS, 100 * MS, AHEAD),
            Err(StaleReason::TooOld { .. })
        ));
        assert_eq!(ugv.order(), None);
        ugv.offer_order(1_000 * MS, 990 * MS, AHEAD).unwrap();
        let first = ugv.step(1_000 * MS, 0.01, pose(), None);
        assert!(first.command.v_mps > 0.0);
        // Mocap silent past its 0.2 s: stopped, reported once, as a change.
        let step = ugv.step(1_250 * MS, 0.01, None, None);
        assert_eq!(step.command, DriveCommand::STOP);
        let mocap = step.stale_changes[1].expect("the mocap stop acted");
        assert_eq!(mocap.input, WatchedInput::Mocap);
        assert!(mocap.had_acted);
        assert!(matches!(mocap.action, UgvAction::Stop(_)));
        assert_eq!(
            ugv.step(1_260 * MS, 0.01, None, None).stale_changes,
            [None, None]
        );
        // Orders silent past their 1 s, mocap back: still stopped, for the orders.
        let step = ugv.step(2_100 * MS, 0.01, pose(), None);
        assert_eq!(step.command, DriveCommand::STOP);
        assert!(matches!(
            step.stale_changes[0],
            Some(StaleChange {
                input: WatchedInput::Orders,
                action: UgvAction::Stop(_),
                ..
            })
        ));
    }

    #[test]
    fn a_fixed_goal_drives_without_orders_and_never_watches_them() {
        let mut ugv = onboard(Goal::Fixed(Point2::new(2.0, 0.0)));
        assert_eq!(ugv.order(), Some(AHEAD));
        let step = ugv.step(0, 0.01, pose(), None);
        assert!(step.command.v_mps > 0.0);
        assert!(step.stale_changes[0].is_none());
        assert!(ugv.step(5_000 * MS, 0.01, pose(), None).command.v_mps > 0.0);
    }
}
