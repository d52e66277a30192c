//! The QDrone position-hold cascade: pose samples + position setpoint → total
//! thrust and body torques, one call per control period (tuned for 10 ms).
//!
//! ```text
//! pose ─▶ PoseEstimator ─▶ position, velocity, attitude, body rates
//! target ─▶ reference model ─▶ outer PID per world axis (eq. 3.9: position error
//!        + velocity error) ─▶ desired acceleration ─▶ thrust vector, tilt limit,
//!        exact inversion in the heading frame ─▶ roll/pitch setpoint (+ yaw target)
//!        ─▶ inner PD on angle and body rate (the onboard stabilizer), scaled by
//!        inertia ─▶ ThrustTorque
//! ```
//!
//! * Thrust vector: `f = m·(a_x, a_y, g + a_z)`. Its horizontal part is scaled
//!   down so the tilt stays within [`PositionHoldConfig::max_tilt_rad`]. The
//!   body z axis is `Rz(ψ)·(sinθ·cosφ, −sinφ, cosθ·cosφ)`, so in the frame rotated
//!   by the measured yaw, `θ = atan2(f_fwd, f_z)` (nose down accelerates forward)
//!   and `φ = atan2(−f_left, √(f_fwd² + f_z²))` (positive roll accelerates right).
//! * Total thrust is `f` projected on the *measured* body z axis, clamped to
//!   `[0, max_thrust]`: while the attitude catches up, the vehicle does not push
//!   sideways.
//! * Inner loop: `τ = J·(ω²·(angle_setpoint − angle) − 2ζω·body_rate)` per axis,
//!   angle errors wrapped, Euler-angle errors taken as body-axis errors (valid
//!   within the tilt limit), clamped to the vehicle's torque limits.
//! * Setpoint shaping (takeoff, landing, waypoint jumps): the position
//!   reference follows the target through a critically damped second-order
//!   reference model (a prefilter), `r̈ = ω_r²·(target − r) − 2ω_r·ṙ`, its
//!   velocity bounded by [`PositionHoldConfig::max_horizontal_speed_mps`]
//!   horizontally and [`PositionHoldConfig::max_climb_rate_mps`] /
//!   [`PositionHoldConfig::max_descent_rate_mps`] vertically. It starts at rest
//!   at the measured position at the first valid pose (after construction or
//!   [`PositionHold::reset`]), so a takeoff climbs from the current height at a
//!   bounded rate and stops without overshoot. `ṙ` feeds the outer PIDs'
//!   velocity error, `r̈` is added as acceleration feed-forward, so the
//!   integrators see only tracking error, not the whole jump. Yaw targets are
//!   steps.
//! * Position controller ([`PositionHoldConfig::controller`], see
//!   [`crate::position_controller`]): the PID above on the reference model
//!   (default), or the thesis' three (§3.6): PID on the raw target, the fuzzy PD
//!   of Table 3.2 per axis on the raw target, or on the reference model. The
//!   fuzzy x/y/z commands become the same desired acceleration; the fuzzy yaw
//!   command drives the inner loop's yaw axis in place of its PD.
//! * Invalid pose (`None` or non-finite): the estimator holds its estimate and the
//!   controller returns its last command unchanged without advancing any loop (no
//!   integration on stale data). Before the first valid pose the command is
//!   [`ThrustTorque::ZERO`]. Acting on a long dropout
//!   ([`PositionHold::time_since_valid_pose_s`]) is a failsafe's job.

use nalgebra::Vector3;

use crate::InputError;
use crate::fuzzy::FuzzyConfigError;
use crate::pid::{AntiWindup, DerivativeSource, Pid, PidConfig, PidConfigError, PidGains};
use crate::pose_estimator::{Pose, PoseEstimate, PoseEstimator, PoseEstimatorConfig};
use crate::position_controller::{FuzzyPositionController, FuzzyRanges, PositionControllerKind};
use crate::quadrotor::QuadrotorParams;
use crate::wrap_angle;

/// The actuator command: total thrust along body +z and body torques (FLU).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThrustTorque {
    pub thrust_n: f64,
    /// About body x; positive rolls right side down.
    pub roll_torque_nm: f64,
    /// About body y; positive pitches nose down.
    pub pitch_torque_nm: f64,
    /// About body z; positive yaws counter-clockwise.
    pub yaw_torque_nm: f64,
}

impl ThrustTorque {
    pub const ZERO: Self = Self {
        thrust_n: 0.0,
        roll_torque_nm: 0.0,
        pitch_torque_nm: 0.0,
        yaw_torque_nm: 0.0,
    };
}

/// The onboard IMU's reading: what the stabilizer flies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// (roll φ, pitch θ, yaw ψ) with `R = Rz(ψ)·Ry(θ)·Rx(φ)` [rad].
    pub roll_pitch_yaw_rad: Vector3<f64>,
    /// Body angular velocity (FLU) [rad/s].
    pub body_rates_radps: Vector3<f64>,
}

impl Attitude {
    fn check(&self) -> Result<(), InputError> {
        let finite = self
            .roll_pitch_yaw_rad
            .iter()
            .chain(self.body_rates_radps.iter())
            .all(|value| value.is_finite());
        if finite {
            Ok(())
        } else {
            Err(InputError::NonFinite)
        }
    }
}

/// Where to hold the vehicle: world position [m] and heading [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionTarget {
    pub position_m: Vector3<f64>,
    pub yaw_rad: f64,
}

impl PositionTarget {
    pub fn is_finite(&self) -> bool {
        self.position_m.iter().all(|value| value.is_finite()) && self.yaw_rad.is_finite()
    }
}

/// A rejected [`PositionHold`] configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Pid(#[from] PidConfigError),
    #[error(transparent)]
    Fuzzy(#[from] FuzzyConfigError),
    #[error("position target must be finite")]
    NonFiniteTarget,
    #[error("tilt must be in (0, π/2), speeds, ω_r and descent acceleration > 0 (the latter ≤ g)")]
    InvalidLimit,
}

/// The shaped setpoint: the reference model's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub position_m: Vector3<f64>,
    pub velocity_mps: Vector3<f64>,
    pub acceleration_mps2: Vector3<f64>,
}

/// Inner attitude loop as a second-order response per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeGains {
    /// Natural frequency ω of the (roll, pitch, yaw) loops [rad/s].
    pub natural_frequency_radps: Vector3<f64>,
    /// Damping ratio ζ of all three loops.
    pub damping_ratio: f64,
}

/// Cascade gains. Outer gains map metres to m/s² (eq. 3.9: `Kp` on the position
/// error, `Ki` on its integral, `Kd` on the velocity error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionHoldGains {
    pub horizontal: PidGains,
    pub vertical: PidGains,
    /// Bound of each outer integral term [m/s²].
    pub integral_limit_mps2: f64,
    pub attitude: AttitudeGains,
}

/// Outer-loop pole of the horizontal axes [rad/s].
const HORIZONTAL_POLE_RADPS: f64 = 1.2;
/// Outer-loop pole of the vertical axis [rad/s].
const VERTICAL_POLE_RADPS: f64 = 1.5;

/// PID gains that place the three closed-loop poles of a double integrator
/// (`ẍ = u`, with `u = Kp·e + Ki·∫e + Kd·ė`) at `−a`:
/// `s³ + Kd·s² + Kp·s + Ki = (s + a)³`, so `Kd = 3a`, `Kp = 3a²`, `Ki = a³`.
pub fn triple_pole_gains(pole_radps: f64) -> PidGains {
    PidGains {
        kp: 3.0 * pole_radps * pole_radps,
        ki: pole_radps.powi(3),
        kd: 3.0 * pole_radps,
    }
}

impl Default for PositionHoldGains {
    /// Tuned for a 10 ms period with the QDrone of Table 3.1 (checked by
    /// `tests/closed_loop_hover.rs`, which includes a 30 ms motor lag). Attitude:
    /// ω = 8 rad/s roll/pitch, 5 rad/s yaw, ζ = 0.9: over five times the outer
    /// loops, with phase to spare for the 5 ms ZOH, the estimator and the motor
    /// lag (at 14 rad/s, 2 mm mocap noise already drives the torques into their
    /// limits and a 50 ms pose dropout costs 13 cm). Outer loops: triple pole
    /// at −1.2 rad/s horizontally (Kp 4.32, Ki 1.73, Kd 3.6) and −1.5 rad/s
    /// vertically (Kp 6.75, Ki 3.38, Kd 4.5), so steps settle without overshoot
    /// and the integrators trim a fan or a 10 % mass error within seconds.
    fn default() -> Self {
        Self {
            horizontal: triple_pole_gains(HORIZONTAL_POLE_RADPS),
            vertical: triple_pole_gains(VERTICAL_POLE_RADPS),
            integral_limit_mps2: 2.0,
            attitude: AttitudeGains {
                natural_frequency_radps: Vector3::new(8.0, 8.0, 5.0),
                damping_ratio: 0.9,
            },
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionHoldConfig {
    pub vehicle: QuadrotorParams,
    pub gains: PositionHoldGains,
    pub estimator: PoseEstimatorConfig,
    /// Largest angle between body z and world z commanded [rad].
    pub max_tilt_rad: f64,
    /// Largest commanded downward acceleration [m/s²], below g so that thrust,
    /// and with it attitude authority, never vanishes in flight.
    pub max_descent_acceleration_mps2: f64,
    /// Natural frequency ω_r of the reference model [rad/s].
    pub reference_natural_frequency_radps: f64,
    pub max_horizontal_speed_mps: f64,
    pub max_climb_rate_mps: f64,
    pub max_descent_rate_mps: f64,
    /// The position controller (uav-ugv-leader-follower §3.6).
    pub controller: PositionControllerKind,
    /// Universes of the fuzzy PDs (used by the fuzzy controllers).
    pub fuzzy_ranges: FuzzyRanges,
}

impl Default for PositionHoldConfig {
    fn default() -> Self {
        Self {
            vehicle: QuadrotorParams::qdrone(),
            gains: PositionHoldGains::default(),
            estimator: PoseEstimatorConfig::default(),
            max_tilt_rad: 20f64.to_radians(),
            max_descent_acceleration_mps2: 0.5 * crate::quadrotor::GRAVITY_MPS2,
            reference_natural_frequency_radps: 1.5,
            max_horizontal_speed_mps: 1.0,
            max_climb_rate_mps: 0.5,
            max_descent_rate_mps: 0.3,
            controller: PositionControllerKind::default(),
            fuzzy_ranges: FuzzyRanges::default(),
        }
    }
}

/// The position-hold cascade; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct PositionHold {
    config: PositionHoldConfig,
    estimator: PoseEstimator,
    /// x, y, z: desired world acceleration [m/s²].
    position_pids: [Pid; 3],
    /// roll, pitch, yaw: desired angular acceleration [rad/s²].
    attitude_pids: [Pid; 3],
    /// The fuzzy PDs, for the fuzzy controllers.
    fuzzy: Option<FuzzyPositionController>,
    /// The climb acceleration limit [m/s²].
    climb_limit_mps2: f64,
    target: PositionTarget,
    reference: Option<Reference>,
    attitude_setpoint_rad: Vector3<f64>,
    /// The force the position loop asks for (world frame) [N].
    force_n: Vector3<f64>,
    last_command: ThrustTorque,
}

impl PositionHold {
    /// A controller holding `target` once it has a pose. Fails on an invalid
    /// gain or limit, or a non-finite target.
    pub fn new(config: PositionHoldConfig, target: PositionTarget) -> Result<Self, ConfigError> {
        if !target.is_finite() {
            return Err(ConfigError::NonFiniteTarget);
        }
        let positive = |value: f64| value > 0.0 && value.is_finite();
        let limits_valid = positive(config.max_tilt_rad)
            && config.max_tilt_rad < std::f64::consts::FRAC_PI_2
            && positive(config.reference_natural_frequency_radps)
            && positive(config.max_horizontal_speed_mps)
            && positive(config.max_climb_rate_mps)
            && positive(config.max_descent_rate_mps)
            && positive(config.max_descent_acceleration_mps2)
            && config.max_descent_acceleration_mps2 <= config.vehicle.gravity_mps2;
        if !limits_valid {
            return Err(ConfigError::InvalidLimit);
        }
        let vehicle = &config.vehicle;
        let gains = &config.gains;
        let outer = |pid_gains: PidGains, min: f64, max: f64| {
            Pid::new(
                PidConfig::new(pid_gains)
                    .with_derivative_source(DerivativeSource::Error)
                    .with_output_limits(min, max)
                    .with_integral_limit(gains.integral_limit_mps2)
                    .with_anti_windup(AntiWindup::ConditionalIntegration),
            )
        };
        let horizontal_limit = vehicle.gravity_mps2 * config.max_tilt_rad.tan();
        let climb_limit = vehicle.max_thrust_n * config.max_tilt_rad.cos() / vehicle.mass_kg
            - vehicle.gravity_mps2;
        let position_pids = [
            outer(gains.horizontal, -horizontal_limit, horizontal_limit)?,
            outer(gains.horizontal, -horizontal_limit, horizontal_limit)?,
            outer(
                gains.vertical,
                -config.max_descent_acceleration_mps2,
                climb_limit,
            )?,
        ];
        let attitude = |axis: usize| {
            let omega = gains.attitude.natural_frequency_radps[axis];
            let max_angular_acceleration = vehicle.max_torque_nm[axis] / vehicle.inertia_kgm2[axis];
            Pid::new(
                PidConfig::new(PidGains {
                    kp: omega * omega,
                    ki: 0.0,
                    kd: 2.0 * gains.attitude.damping_ratio * omega,
                })
                .with_output_limits(-max_angular_acceleration, max_angular_acceleration),
            )
        };
        let attitude_pids = [attitude(0)?, attitude(1)?, attitude(2)?];
        let fuzzy = if config.controller.is_fuzzy() {
            Some(FuzzyPositionController::new(config.fuzzy_ranges)?)
        } else {
            None
        };
        Ok(Self {
            fuzzy,
            climb_limit_mps2: climb_limit,
            estimator: PoseEstimator::new(config.estimator),
            config,
            position_pids,
            attitude_pids,
            target,
            reference: None,
            attitude_setpoint_rad: Vector3::zeros(),
            force_n: Vector3::zeros(),
            last_command: ThrustTorque::ZERO,
        })
    }

    pub fn config(&self) -> &PositionHoldConfig {
        &self.config
    }

    /// Sets the position and heading to hold; the height is approached at the
    /// bounded climb/descent rate. A non-finite target is rejected.
    pub fn set_target(&mut self, target: PositionTarget) -> Result<(), InputError> {
        if !target.is_finite() {
            return Err(InputError::NonFinite);
        }
        self.target = target;
        Ok(())
    }

    pub fn target(&self) -> PositionTarget {
        self.target
    }

    /// The shaped setpoint the outer loops track now, once a pose arrived.
    pub fn reference(&self) -> Option<&Reference> {
        self.reference.as_ref()
    }

    /// The last commanded (roll, pitch, yaw) [rad].
    pub fn attitude_setpoint_rad(&self) -> Vector3<f64> {
        self.attitude_setpoint_rad
    }

    pub fn estimate(&self) -> Option<&PoseEstimate> {
        self.estimator.estimate()
    }

    /// Simulated time since the last valid pose [s].
    pub fn time_since_valid_pose_s(&self) -> f64 {
        self.estimator.time_since_valid_pose_s()
    }

    /// Forgets estimates, integrators and the reference; the next valid pose
    /// restarts the reference from the measured position (a fresh takeoff).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.position_pids.iter_mut().for_each(Pid::reset);
        self.attitude_pids.iter_mut().for_each(Pid::reset);
        self.reference = None;
        self.attitude_setpoint_rad = Vector3::zeros();
        self.force_n = Vector3::zeros();
        self.last_command = ThrustTorque::ZERO;
    }

    /// One control period on motion capture alone: `pose` is this period's mocap
    /// sample (`None` if lost), `dt_s` the simulated time since the previous call.
    /// Both loops run on the mocap estimate; on a lost sample the last command is
    /// returned unchanged. Errors (state untouched) only on a time step that is
    /// not finite and > 0.
    pub fn update(&mut self, pose: Option<&Pose>, dt_s: f64) -> Result<ThrustTorque, InputError> {
        let valid_pose = pose.is_some_and(Pose::is_finite);
        let Some(estimate) = self.estimator.update(pose, dt_s)?.copied() else {
            return Ok(ThrustTorque::ZERO);
        };
        if !valid_pose {
            return Ok(self.last_command);
        }
        self.outer_loop(&estimate, dt_s)?;
        self.inner_loop(
            &Attitude {
                roll_pitch_yaw_rad: estimate.pose.roll_pitch_yaw_rad,
                body_rates_radps: estimate.body_rates_radps(),
            },
            dt_s,
            true,
        )
    }

    /// One control period as the QDrone's firmware flies it: the position loop on
    /// motion capture when a sample arrived (else its last output is kept), the
    /// attitude loop (the onboard stabilizer) every period on the onboard IMU, so
    /// Wi-Fi delay and loss reach only the position loop.
    pub fn update_with_imu(
        &mut self,
        pose: Option<&Pose>,
        imu: &Attitude,
        dt_s: f64,
    ) -> Result<ThrustTorque, InputError> {
        imu.check()?;
        let valid_pose = pose.is_some_and(Pose::is_finite);
        let Some(estimate) = self.estimator.update(pose, dt_s)?.copied() else {
            return Ok(ThrustTorque::ZERO);
        };
        if valid_pose {
            self.outer_loop(&estimate, dt_s)?;
        }
        self.inner_loop(imu, dt_s, true)
    }

    /// The onboard stabilizer alone (attitude mode, no position feedback), as when the
    /// pose source is lost: the inner loops hold the vehicle level at `yaw_rad` on
    /// the onboard IMU, and the total thrust is such that its vertical part is
    /// `vertical_thrust_n`.
    pub fn stabilize_level(
        &mut self,
        imu: &Attitude,
        yaw_rad: f64,
        vertical_thrust_n: f64,
        dt_s: f64,
    ) -> Result<ThrustTorque, InputError> {
        imu.check()?;
        if !(yaw_rad.is_finite() && vertical_thrust_n.is_finite()) {
            return Err(InputError::NonFinite);
        }
        self.attitude_setpoint_rad = Vector3::new(0.0, 0.0, yaw_rad);
        self.force_n = Vector3::new(0.0, 0.0, vertical_thrust_n);
        self.inner_loop(imu, dt_s, false)
    }

    /// The position loop: reference, outer PIDs, desired force and the attitude
    /// setpoint that points the thrust along it.
    fn outer_loop(&mut self, estimate: &PoseEstimate, dt_s: f64) -> Result<(), InputError> {
        let vehicle = self.config.vehicle;
        let position = estimate.pose.position_m;
        let velocity = estimate.velocity_mps;
        let yaw = estimate.pose.roll_pitch_yaw_rad.z;

        let controller = self.config.controller;
        let reference = if controller.is_prefiltered() {
            self.advance_reference(position, dt_s)
        } else {
            // The raw target: a step, at rest.
            let raw = Reference {
                position_m: self.target.position_m,
                velocity_mps: Vector3::zeros(),
                acceleration_mps2: Vector3::zeros(),
            };
            self.reference = Some(raw);
            raw
        };
        let mut acceleration = Vector3::zeros();
        if let Some(fuzzy) = self.fuzzy.as_mut() {
            let fuzzy_acceleration = fuzzy.acceleration(
                reference.position_m - position,
                reference.velocity_mps - velocity,
                vehicle.gravity_mps2,
            )?;
            acceleration = fuzzy_acceleration;
            acceleration.z = acceleration.z.clamp(
                -self.config.max_descent_acceleration_mps2,
                self.climb_limit_mps2,
            );
        } else {
            let feed_forward = if controller == PositionControllerKind::CascadePid {
                reference.acceleration_mps2
            } else {
                Vector3::zeros()
            };
            for (axis, pid) in self.position_pids.iter_mut().enumerate() {
                acceleration[axis] = feed_forward[axis]
                    + pid.update_with_rates(
                        reference.position_m[axis],
                        position[axis],
                        reference.velocity_mps[axis],
                        velocity[axis],
                        dt_s,
                    )?;
            }
        }

        let mut force =
            vehicle.mass_kg * (acceleration + Vector3::new(0.0, 0.0, vehicle.gravity_mps2));
        let max_horizontal = force.z * self.config.max_tilt_rad.tan();
        let horizontal = force.xy().norm();
        if horizontal > max_horizontal {
            force.x *= max_horizontal / horizontal;
            force.y *= max_horizontal / horizontal;
        }
        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        let force_forward = cos_yaw * force.x + sin_yaw * force.y;
        let force_left = -sin_yaw * force.x + cos_yaw * force.y;
        self.attitude_setpoint_rad = Vector3::new(
            (-force_left).atan2(force_forward.hypot(force.z)),
            force_forward.atan2(force.z),
            wrap_angle(self.target.yaw_rad),
        );
        self.force_n = force;
        Ok(())
    }

    /// The attitude loop: thrust = the desired force projected on the measured body
    /// z axis, torques from the inner PDs toward the attitude setpoint; with
    /// `position_yaw` and a fuzzy controller, the yaw torque from the fuzzy yaw PD.
    fn inner_loop(
        &mut self,
        attitude: &Attitude,
        dt_s: f64,
        position_yaw: bool,
    ) -> Result<ThrustTorque, InputError> {
        let vehicle = self.config.vehicle;
        let [roll, pitch, yaw] = [0, 1, 2].map(|axis| attitude.roll_pitch_yaw_rad[axis]);
        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        let body_z = Vector3::new(
            cos_yaw * pitch.sin() * roll.cos() + sin_yaw * roll.sin(),
            sin_yaw * pitch.sin() * roll.cos() - cos_yaw * roll.sin(),
            pitch.cos() * roll.cos(),
        );
        let thrust_n = self.force_n.dot(&body_z).clamp(0.0, vehicle.max_thrust_n);

        let mut torque = Vector3::zeros();
        for (axis, pid) in self.attitude_pids.iter_mut().enumerate() {
            let error =
                wrap_angle(self.attitude_setpoint_rad[axis] - attitude.roll_pitch_yaw_rad[axis]);
            let angular_acceleration =
                pid.update_with_rates(error, 0.0, 0.0, attitude.body_rates_radps[axis], dt_s)?;
            torque[axis] = vehicle.inertia_kgm2[axis] * angular_acceleration;
        }
        if let Some(fuzzy) = self.fuzzy.as_mut().filter(|_| position_yaw) {
            let error = wrap_angle(self.attitude_setpoint_rad.z - yaw);
            let angular_acceleration =
                fuzzy.yaw_acceleration(error, -attitude.body_rates_radps.z)?;
            torque.z = (vehicle.inertia_kgm2.z * angular_acceleration)
                .clamp(-vehicle.max_torque_nm.z, vehicle.max_torque_nm.z);
        }

        self.last_command = ThrustTorque {
            thrust_n,
            roll_torque_nm: torque.x,
            pitch_torque_nm: torque.y,
            yaw_torque_nm: torque.z,
        };
        Ok(self.last_command)
    }

    /// Advances the reference model by one period toward the target.
    fn advance_reference(&mut self, measured_position_m: Vector3<f64>, dt_s: f64) -> Reference {
        let config = &self.config;
        let previous = *self.reference.get_or_insert(Reference {
            position_m: measured_position_m,
            velocity_mps: Vector3::zeros(),
            acceleration_mps2: Vector3::zeros(),
        });
        let omega = config.reference_natural_frequency_radps;
        let model_acceleration = omega * omega * (self.target.position_m - previous.position_m)
            - 2.0 * omega * previous.velocity_mps;
        let mut velocity = previous.velocity_mps + model_acceleration * dt_s;
        let horizontal_speed = velocity.xy().norm();
        if horizontal_speed > config.max_horizontal_speed_mps {
            let scale = config.max_horizontal_speed_mps / horizontal_speed;
            velocity.x *= scale;
            velocity.y *= scale;
        }
        velocity.z = velocity
            .z
            .clamp(-config.max_descent_rate_mps, config.max_climb_rate_mps);
        let reference = Reference {
            position_m: previous.position_m + velocity * dt_s,
            velocity_mps: velocity,
            acceleration_mps2: (velocity - previous.velocity_mps) / dt_s,
        };
        self.reference = Some(reference);
        reference
    }
}
