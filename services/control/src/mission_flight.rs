//! A drone flying a mission server's orders, under its failsafes: every order passes
//! the [`CommandAgeGate`] (stale, future, duplicated or replayed orders are never
//! acted upon); the [`DatalinkFailsafe`] holds position when the mission server falls
//! silent and lands when the silence lasts (PX4 `COM_DL_LOSS_T`, `NAV_DLL_ACT` =
//! Land); the pose-source failsafe of [`GuardedPositionHold`] takes over when motion
//! capture is lost. A landing — ordered or failsafe — ends with the motors off once
//! the drone is down. Before its first order the drone idles on the floor and the
//! datalink failsafe is not armed (there is no link to lose yet).

use nalgebra::Vector3;

use crate::InputError;
use crate::failsafe::{
    CommandAgeGate, CommandAgeGateConfig, DatalinkFailsafe, DatalinkFailsafeConfig, DatalinkMode,
    FailsafeConfigError, PoseSourceMode, StaleReason,
};
use crate::landing::GuardedPositionHold;
use crate::pose_estimator::Pose;
use crate::position_hold::{Attitude, PositionTarget, ThrustTorque};

/// What an order asks (uav-ugv-leader-follower Fig. 3.5/3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderKind {
    /// Hold the current position.
    Hold,
    /// Climb to the target (takeoff altitude in z).
    Takeoff,
    /// Fly to the target waypoint.
    Goto,
    /// Land at the target's x-y (the mission's end: the centre of the workspace).
    Land,
}

/// One order of the mission server, with the sim time it was sent at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOrder {
    pub kind: OrderKind,
    pub target_m: Vector3<f64>,
    pub yaw_rad: f64,
    pub stamp_ns: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionFlightConfig {
    pub datalink: DatalinkFailsafeConfig,
    pub command_age: CommandAgeGateConfig,
    /// Height below which a landing drone is down and stops its motors (m).
    pub touchdown_height_m: f64,
}

/// Why the drone is landing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandingCause {
    Ordered,
    DatalinkLost,
}

/// What changed in one control period, for the process to log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MissionStep {
    pub command: ThrustTorque,
    pub datalink: Option<DatalinkMode>,
    pub pose: Option<PoseSourceMode>,
    /// The motors stopped after a landing in this period.
    pub motors_off: bool,
}

#[derive(Debug, Clone)]
pub struct MissionFlight {
    flight: GuardedPositionHold,
    datalink: DatalinkFailsafe,
    gate: CommandAgeGate,
    touchdown_height_m: f64,
    armed: bool,
    landing: Option<LandingCause>,
    motors_off: bool,
}

impl MissionFlight {
    pub fn new(
        flight: GuardedPositionHold,
        config: MissionFlightConfig,
    ) -> Result<Self, FailsafeConfigError> {
        Ok(Self {
            flight,
            datalink: DatalinkFailsafe::new(config.datalink)?,
            gate: CommandAgeGate::new(config.command_age)?,
            touchdown_height_m: config.touchdown_height_m,
            armed: false,
            landing: None,
            motors_off: false,
        })
    }

    pub fn landing(&self) -> Option<LandingCause> {
        self.landing
    }

    pub fn motors_off(&self) -> bool {
        self.motors_off
    }

    pub fn target(&self) -> PositionTarget {
        self.flight.hold().target()
    }

    /// Offers an order received at sim time `now_ns`: acted upon only if the gate
    /// passes it, and never once a landing has begun.
    pub fn offer(&mut self, now_ns: u64, order: &MissionOrder) -> Result<(), StaleReason> {
        self.gate.accept(now_ns, order.stamp_ns)?;
        self.armed = true;
        if self.landing.is_some() {
            return Ok(());
        }
        let target = match order.kind {
            OrderKind::Hold => self.here(),
            OrderKind::Takeoff | OrderKind::Goto => order.target_m,
            OrderKind::Land => {
                self.landing = Some(LandingCause::Ordered);
                Vector3::new(order.target_m.x, order.target_m.y, 0.0)
            }
        };
        // A non-finite target is not acted upon; the gate has recorded the order.
        let _ = self.flight.set_target(PositionTarget {
            position_m: target,
            yaw_rad: order.yaw_rad,
        });
        Ok(())
    }

    /// One control period at sim time `now_ns`.
    pub fn update(
        &mut self,
        now_ns: u64,
        pose: Option<&Pose>,
        imu: Option<&Attitude>,
        dt_s: f64,
    ) -> Result<MissionStep, InputError> {
        let mut step = MissionStep::default();
        if !self.armed || self.motors_off {
            return Ok(step);
        }
        let before = self.datalink.mode();
        let mode = self.datalink.update(now_ns, self.gate.last_accepted_ns());
        if mode != before {
            step.datalink = Some(mode);
            match mode {
                DatalinkMode::Hold => {
                    let here = self.here();
                    self.retarget(here);
                }
                DatalinkMode::Land if self.landing.is_none() => {
                    self.landing = Some(LandingCause::DatalinkLost);
                    let here = self.here();
                    self.retarget(Vector3::new(here.x, here.y, 0.0));
                }
                DatalinkMode::Land | DatalinkMode::Nominal => {}
            }
        }
        let (command, pose_change) = self.flight.update(now_ns, pose, imu, dt_s)?;
        step.pose = pose_change;
        let down = self
            .flight
            .hold()
            .estimate()
            .is_some_and(|e| e.pose.position_m.z < self.touchdown_height_m);
        if self.landing.is_some() && self.flight.mode() == PoseSourceMode::Nominal && down {
            self.motors_off = true;
            step.motors_off = true;
            return Ok(step);
        }
        step.command = command;
        Ok(step)
    }

    /// The last estimated position (the target's when there is no estimate yet).
    fn here(&self) -> Vector3<f64> {
        let hold = self.flight.hold();
        hold.estimate()
            .map_or(hold.target().position_m, |e| e.pose.position_m)
    }

    fn retarget(&mut self, position_m: Vector3<f64>) {
        let yaw_rad = self.target().yaw_rad;
        let _ = self.flight.set_target(PositionTarget {
            position_m,
            yaw_rad,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::PoseSourceFailsafeConfig;
    use crate::landing::BlindDescentConfig;
    use crate::position_hold::{PositionHold, PositionHoldConfig};

    const MS: u64 = 1_000_000;

    fn flight() -> MissionFlight {
        let target = PositionTarget {
            position_m: Vector3::zeros(),
            yaw_rad: 0.0,
        };
        let hold = PositionHold::new(PositionHoldConfig::default(), target).unwrap();
        let guarded = GuardedPositionHold::new(
            hold,
            PoseSourceFailsafeConfig::default(),
            BlindDescentConfig::qdrone(),
        )
        .unwrap();
        let config = MissionFlightConfig {
            datalink: DatalinkFailsafeConfig {
                loss_timeout_s: 1.0,
                hold_then_land_s: 2.0,
                recover_from_land: false,
            },
            command_age: CommandAgeGateConfig {
                max_age_s: 0.5,
                future_tolerance_s: 0.0,
            },
            touchdown_height_m: 0.05,
        };
        MissionFlight::new(guarded, config).unwrap()
    }

    fn goto(x: f64, stamp_ns: u64) -> MissionOrder {
        MissionOrder {
            kind: OrderKind::Goto,
            target_m: Vector3::new(x, 0.0, 1.0),
            yaw_rad: 0.0,
            stamp_ns,
        }
    }

    fn pose(z: f64) -> Pose {
        Pose {
            position_m: Vector3::new(0.0, 0.0, z),
            roll_pitch_yaw_rad: Vector3::zeros(),
        }
    }

    #[test]
    fn idles_until_the_first_order_and_ignores_stale_ones() {
        let mut flight = flight();
        let step = flight.update(0, Some(&pose(0.0)), None, 0.01).unwrap();
        assert_eq!(step.command, ThrustTorque::ZERO);
        // A 0.6 s old order is never acted upon, and does not arm the drone.
        assert!(matches!(
            flight.offer(600 * MS, &goto(1.0, 0)),
            Err(StaleReason::TooOld { .. })
        ));
        assert_eq!(flight.target().position_m.x, 0.0);
        flight.offer(600 * MS, &goto(1.0, 590 * MS)).unwrap();
        assert_eq!(flight.target().position_m.x, 1.0);
        // Replayed backlog after a heal: fresh enough, but older than the last
        // accepted.
        assert!(matches!(
            flight.offer(700 * MS, &goto(2.0, 585 * MS)),
            Err(StaleReason::OlderThanLast { .. })
        ));
        assert_eq!(flight.target().position_m.x, 1.0);
    }

    #[test]
    fn a_silent_mission_server_means_hold_then_land_and_the_motors_stop_when_down() {
        let mut flight = flight();
        flight.offer(0, &goto(0.0, 0)).unwrap();
        let mut changes = Vec::new();
        let mut off_at = None;
        // Poses keep coming at 1 m, then the drone (in this test) is on the floor.
        for k in 0..500u64 {
            let now = k * 10 * MS;
            let z = if now < 3500 * MS { 1.0 } else { 0.0 };
            let step = flight.update(now, Some(&pose(z)), None, 0.01).unwrap();
            changes.extend(step.datalink.map(|mode| (now / MS, mode)));
            if step.motors_off {
                off_at = Some(now / MS);
            }
        }
        assert_eq!(
            changes,
            [(1000, DatalinkMode::Hold), (3000, DatalinkMode::Land)]
        );
        assert_eq!(flight.landing(), Some(LandingCause::DatalinkLost));
        assert_eq!(flight.target().position_m.z, 0.0);
        // Once the pose estimate is below the touchdown height.
        assert!(
            off_at.is_some_and(|t| (3500..3600).contains(&t)),
            "{off_at:?}"
        );
        // Latched: a fresh order after the landing changes nothing.
        flight.offer(5000 * MS, &goto(3.0, 5000 * MS)).unwrap();
        assert_eq!(flight.target().position_m.x, 0.0);
        assert!(flight.motors_off());
    }

    #[test]
    fn a_fresh_order_during_the_hold_resumes_the_mission() {
        let mut flight = flight();
        flight.offer(0, &goto(0.5, 0)).unwrap();
        for k in 0..=150u64 {
            flight
                .update(k * 10 * MS, Some(&pose(1.0)), None, 0.01)
                .unwrap();
        }
        // Holding where it is (the estimate, at x = 0) since 1 s.
        assert_eq!(flight.target().position_m.x, 0.0);
        flight.offer(1510 * MS, &goto(0.5, 1505 * MS)).unwrap();
        let step = flight
            .update(1510 * MS, Some(&pose(1.0)), None, 0.01)
            .unwrap();
        assert_eq!(step.datalink, Some(DatalinkMode::Nominal));
        assert_eq!(flight.target().position_m.x, 0.5);
        assert_eq!(flight.landing(), None);
    }
}
