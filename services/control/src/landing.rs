//! The landing of a drone that has lost its pose source. With no position (the
//! QDrone's only position is motion capture, §3.3), it descends open loop from its
//! last estimated height `h`: levelled by the onboard stabilizer, with a constant
//! thrust `m·(g − a)` below hover, `a = v²/(2h)`, so that without drag it touches
//! down at the descent rate `v` and with drag slower. A land detector (PX4's needs
//! a vertical velocity estimate) is not available without the pose, so the motors
//! stop after three times the drag-free descent time: on the floor the thrust below
//! hover keeps the vehicle down until then. The leader algorithm of
//! uav-ugv-leader-follower (Fig. 3.6) lands on localisation problems; PX4's
//! equivalent is the descend failsafe without position.
use crate::InputError;
use crate::failsafe::{
    FailsafeConfigError, PoseSourceFailsafe, PoseSourceFailsafeConfig, PoseSourceMode,
};
use crate::pose_estimator::Pose;
use crate::position_hold::{Attitude, PositionHold, PositionTarget, ThrustTorque};

/// Parameters of a [`BlindDescent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlindDescentConfig {
    /// Vehicle mass (kg).
    pub mass_kg: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity_mps2: f64,
    /// Touchdown speed without drag (m/s), below the world's hard-contact speed.
    pub descent_rate_mps: f64,
}

impl BlindDescentConfig {
    /// The QDrone of Table 3.1 at 0.3 m/s.
    pub fn qdrone() -> Self {
        Self {
            mass_kg: crate::quadrotor::QuadrotorParams::qdrone().mass_kg,
            gravity_mps2: crate::quadrotor::GRAVITY_MPS2,
            descent_rate_mps: 0.3,
        }
    }
}

/// Lowest height a descent is planned for (m): below it, the acceleration of a
/// descent from there.
const MIN_HEIGHT_M: f64 = 0.05;
/// Motors stop after this many drag-free descent times.
const MOTORS_OFF_FACTOR: f64 = 3.0;

/// An open-loop descent begun at a known height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlindDescent {
    thrust_n: f64,
    /// When the motors stop (s after the start).
    motors_off_s: f64,
}

impl BlindDescent {
    /// Starts a descent from `height_m` above the floor (the last estimate).
    pub fn new(config: BlindDescentConfig, height_m: f64) -> Self {
        let height_m = height_m.max(MIN_HEIGHT_M);
        let acceleration = config.descent_rate_mps.powi(2) / (2.0 * height_m);
        Self {
            thrust_n: config.mass_kg * (config.gravity_mps2 - acceleration),
            motors_off_s: MOTORS_OFF_FACTOR * (2.0 * height_m / acceleration).sqrt(),
        }
    }

    /// Total vertical thrust (N) `elapsed_s` after the start.
    pub fn thrust_n(&self, elapsed_s: f64) -> f64 {
        if self.finished(elapsed_s) {
            0.0
        } else {
            self.thrust_n
        }
    }

    /// Whether the motors have stopped.
    pub fn finished(&self, elapsed_s: f64) -> bool {
        elapsed_s >= self.motors_off_s
    }
}

/// Position hold under the pose-source failsafe: nominal flight on fresh poses;
/// after [`PoseSourceFailsafeConfig::pose_timeout_s`] without one, a hold on the
/// last estimate: the onboard stabilizer keeps the vehicle level at the last
/// heading on its IMU with hover thrust ([`PositionHold::stabilize_level`]); after
/// [`PoseSourceFailsafeConfig::estimate_hold_s`] more, a [`BlindDescent`] from the
/// last estimated height, still levelled, which nothing interrupts (the land is
/// latched, as PX4's). Without an IMU reading the torques are zero.
#[derive(Debug, Clone)]
pub struct GuardedPositionHold {
    hold: PositionHold,
    failsafe: PoseSourceFailsafe,
    descent_config: BlindDescentConfig,
    descent: Option<(u64, BlindDescent)>,
    last_pose_ns: Option<u64>,
}

impl GuardedPositionHold {
    pub fn new(
        hold: PositionHold,
        failsafe: PoseSourceFailsafeConfig,
        descent: BlindDescentConfig,
    ) -> Result<Self, FailsafeConfigError> {
        Ok(Self {
            hold,
            failsafe: PoseSourceFailsafe::new(failsafe)?,
            descent_config: descent,
            descent: None,
            last_pose_ns: None,
        })
    }

    pub fn hold(&self) -> &PositionHold {
        &self.hold
    }

    pub fn mode(&self) -> PoseSourceMode {
        self.failsafe.mode()
    }

    /// Where the position hold flies to (in nominal flight).
    pub fn set_target(&mut self, target: PositionTarget) -> Result<(), InputError> {
        self.hold.set_target(target)
    }

    /// One control period at sim time `now_ns`; `pose` is this period's valid pose,
    /// if any, `attitude` the IMU's latest reading. Returns the command and, when the
    /// mode changed, the new mode.
    pub fn update(
        &mut self,
        now_ns: u64,
        pose: Option<&Pose>,
        attitude: Option<&Attitude>,
        dt_s: f64,
    ) -> Result<(ThrustTorque, Option<PoseSourceMode>), InputError> {
        if pose.is_some() && self.descent.is_none() {
            self.last_pose_ns = Some(now_ns);
        }
        let before = self.failsafe.mode();
        let mode = self.failsafe.update(now_ns, self.last_pose_ns);
        let changed = (mode != before).then_some(mode);
        let vertical_thrust_n = match (mode, attitude) {
            (PoseSourceMode::Nominal, Some(imu)) => {
                return Ok((self.hold.update_with_imu(pose, imu, dt_s)?, changed));
            }
            (PoseSourceMode::Nominal, None) => return Ok((self.hold.update(pose, dt_s)?, changed)),
            (PoseSourceMode::HoldOnEstimate, _) => self.hold.config().vehicle.hover_thrust_n(),
            (PoseSourceMode::Land, _) => {
                let (started_ns, descent) = *self.descent.get_or_insert_with(|| {
                    let height = self.hold.estimate().map_or(0.0, |e| e.pose.position_m.z);
                    (now_ns, BlindDescent::new(self.descent_config, height))
                });
                descent.thrust_n((now_ns - started_ns) as f64 * 1e-9)
            }
        };
        let heading = self
            .hold
            .estimate()
            .map_or(0.0, |e| e.pose.roll_pitch_yaw_rad.z);
        let command = match attitude {
            Some(imu) => self
                .hold
                .stabilize_level(imu, heading, vertical_thrust_n, dt_s)?,
            None => ThrustTorque {
                thrust_n: vertical_thrust_n,
                ..ThrustTorque::ZERO
            },
        };
        Ok((command, changed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point mass under the descent's thrust, on a floor at 0, with linear drag
    /// `drag_per_s`; returns the touchdown speed and when the motors stopped
    /// relative to the touchdown.
    fn fly(height_m: f64, drag_per_s: f64) -> (f64, f64) {
        let config = BlindDescentConfig::qdrone();
        let descent = BlindDescent::new(config, height_m);
        let dt = 1e-4;
        let (mut z, mut v, mut t) = (height_m, 0.0f64, 0.0);
        while z > 0.0 {
            let a = descent.thrust_n(t) / config.mass_kg - config.gravity_mps2 - drag_per_s * v;
            v += a * dt;
            z += v * dt;
            t += dt;
            assert!(t < 600.0, "never landed");
        }
        let off = (0..)
            .map(|k| k as f64 * dt)
            .find(|&s| descent.finished(s))
            .expect("motors stop");
        (-v, off - t)
    }

    #[test]
    fn touches_down_at_the_descent_rate_and_stops_the_motors_on_the_floor() {
        for height in [0.3, 1.0, 2.5] {
            let (speed, motors_after_touchdown) = fly(height, 0.0);
            assert!((speed - 0.3).abs() < 1e-3, "{height} m: {speed} m/s");
            assert!(motors_after_touchdown > 0.0, "{height} m");
            // Drag (the QDrone's in sim-world is ≈ 0.1 /s) slows the descent; the
            // motors still wait for the touchdown.
            let (speed, motors_after_touchdown) = fly(height, 0.1);
            assert!(speed < 0.3, "{height} m with drag: {speed} m/s");
            assert!(motors_after_touchdown > 0.0, "{height} m with drag");
        }
    }

    #[test]
    fn pose_loss_holds_then_lands_blind_and_the_landing_is_latched() {
        use crate::position_hold::PositionHoldConfig;
        use nalgebra::Vector3;
        let target = PositionTarget {
            position_m: Vector3::new(0.0, 0.0, 1.0),
            yaw_rad: 0.0,
        };
        let hold = PositionHold::new(PositionHoldConfig::default(), target).unwrap();
        let failsafe = PoseSourceFailsafeConfig {
            pose_timeout_s: 0.2,
            estimate_hold_s: 1.0,
        };
        let config = BlindDescentConfig::qdrone();
        let mut guarded = GuardedPositionHold::new(hold, failsafe, config).unwrap();
        let pose = Pose {
            position_m: Vector3::new(0.0, 0.0, 1.0),
            roll_pitch_yaw_rad: Vector3::zeros(),
        };
        let ms = 1_000_000u64;
        let mut changes = Vec::new();
        let mut thrust_at = std::collections::BTreeMap::new();
        for k in 0..400u64 {
            let now = k * 10 * ms;
            // Poses for the first second, none for two, then poses again.
            let seen = now < 1000 * ms || now >= 3000 * ms;
            let (command, changed) = guarded
                .update(now, seen.then_some(&pose), None, 0.01)
                .unwrap();
            changes.extend(changed.map(|mode| (now / ms, mode)));
            thrust_at.insert(now / ms, command.thrust_n);
        }
        // The last pose came at 990 ms.
        assert_eq!(
            changes,
            [
                (1190, PoseSourceMode::HoldOnEstimate),
                (2190, PoseSourceMode::Land)
            ]
        );
        // From 1 m at 0.3 m/s: a = 0.045 m/s² below hover, poses back or not.
        let descending = config.mass_kg * (config.gravity_mps2 - 0.045);
        assert!((thrust_at[&2200] - descending).abs() < 1e-9);
        assert!(
            (thrust_at[&3500] - descending).abs() < 1e-9,
            "poses back: still landing"
        );
    }

    #[test]
    fn a_drone_near_the_floor_lands_slower_than_the_descent_rate() {
        let (speed, motors_after_touchdown) = fly(0.01, 0.0);
        assert!(speed < 0.3, "{speed}");
        assert!(motors_after_touchdown > 0.0);
    }
}
