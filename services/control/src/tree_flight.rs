//! The Pixhawk's loop of lidar-tree-avoidance-sdnlc (§3–4, §6) as one pure
//! step per control period T: the GPS and barometer estimate
//! ([`crate::gps_estimator`]), the laps the companion board sends over the
//! serial port (decoded, [`filter::decode_lap`], and clustered into trunks,
//! [`crate::lidar_avoidance::obstacles`]), the take-off to z_p, the line / repulsion / arc planner
//! ([`planner`]) and the SDNLC ([`crate::sdnlc`]) that tracks its reference.
//!
//! The estimate is predicted with the IMU's accelerometer (its specific force
//! rotated to the world, less g) and corrected by the fixes.
//!
//! A lap reaches the autopilot when its last byte is read, seconds after it was
//! taken (§4.1). Choice: the autopilot dates a lap by when its first byte was
//! read, its arrival less its length at the port's throughput (the Pixhawk
//! knows its own read schedule), and the planner projects it from the pose of
//! that time ([`planner::ObstaclePose`]).

use nalgebra::{Rotation3, Vector3};

use crate::InputError;
use crate::gps_estimator::{GpsEstimator, GpsEstimatorConfig};
use crate::lidar_avoidance::filter::{self, Point};
use crate::lidar_avoidance::obstacles::{DetectionConfig, DetectionConfigError, Obstacle};
use crate::lidar_avoidance::planner::{self, Mode, Planner, PlannerConfig, PlannerConfigError};
use crate::sdnlc::{self, QuadState, Sdnlc, SdnlcConfig, SdnlcConfigError};

/// The whole autopilot's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeFlightConfig {
    pub planner: PlannerConfig,
    pub detection: DetectionConfig,
    pub sdnlc: SdnlcConfig,
    pub estimator: GpsEstimatorConfig,
    /// The serial port's throughput [B/s], to date a lap from its arrival.
    pub serial_bytes_per_s: f64,
    /// The take-off reference's climb rate [m/s]. Choice: 0.3 m/s (the paper
    /// takes off "to about 1 m" without saying how).
    pub climb_rate_mps: f64,
    /// The take-off ends when the estimate is this close to its end, z_p
    /// above the take-off point [m]. Choice: 0.1 m.
    pub takeoff_tolerance_m: f64,
    /// How fast the velocity the SDNLC tracks may change [m/s²]. Choice:
    /// 0.5 m/s². The planner reverses its reference velocity at once at a
    /// repulsion (§6: "the UAV had to move back immediately"); fed to the
    /// SDNLC as it is, the step comes out as a 0.6–0.7 N·m torque step
    /// (docs/paper-tables.md). The SDNLC tracks the planner's position with
    /// its velocity rate-limited and no acceleration feed-forward (whose own
    /// step would step the tilt reference).
    pub max_reference_acceleration_mps2: f64,
}

impl TreeFlightConfig {
    /// Table 1's perception and control with the planner's defaults, from
    /// `planner.start` to `planner.goal`, reading a port of
    /// `serial_bytes_per_s`.
    pub fn new(planner: PlannerConfig, serial_bytes_per_s: f64) -> Self {
        Self {
            detection: DetectionConfig {
                safety_distance_m: planner.safety_distance_m,
                ..DetectionConfig::default()
            },
            planner,
            sdnlc: SdnlcConfig::default(),
            estimator: GpsEstimatorConfig::default(),
            serial_bytes_per_s,
            climb_rate_mps: 0.3,
            takeoff_tolerance_m: 0.1,
            max_reference_acceleration_mps2: 0.5,
        }
    }

    pub fn validate(&self) -> Result<(), TreeFlightConfigError> {
        self.planner.validate()?;
        self.detection.validate()?;
        self.sdnlc.validate()?;
        self.estimator
            .validate()
            .map_err(|_| TreeFlightConfigError::NotPositive("estimator's σ"))?;
        for (value, name) in [
            (self.serial_bytes_per_s, "serial_bytes_per_s"),
            (self.climb_rate_mps, "climb_rate_mps"),
            (self.takeoff_tolerance_m, "takeoff_tolerance_m"),
            (
                self.max_reference_acceleration_mps2,
                "max_reference_acceleration_mps2",
            ),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(TreeFlightConfigError::NotPositive(name));
            }
        }
        Ok(())
    }
}

/// A rejected [`TreeFlightConfig`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TreeFlightConfigError {
    #[error("planner: {0}")]
    Planner(#[from] PlannerConfigError),
    #[error("obstacle detection: {0}")]
    Detection(#[from] DetectionConfigError),
    #[error("SDNLC: {0}")]
    Sdnlc(#[from] SdnlcConfigError),
    #[error("{0} must be finite and > 0")]
    NotPositive(&'static str),
}

/// The IMU's attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    /// (φ, θ, ψ), `R = Rz(ψ)·Ry(θ)·Rx(φ)` [rad].
    pub roll_pitch_yaw_rad: Vector3<f64>,
    /// Body rates (FLU) [rad/s].
    pub body_rates_radps: Vector3<f64>,
    /// The accelerometer's specific force (FLU) [m/s²], +g upwards at rest.
    pub specific_force_mps2: Vector3<f64>,
}

impl Imu {
    fn is_finite(&self) -> bool {
        self.roll_pitch_yaw_rad
            .iter()
            .chain(self.body_rates_radps.iter())
            .chain(self.specific_force_mps2.iter())
            .all(|v| v.is_finite())
    }

    /// The world-frame acceleration: the specific force rotated to the world,
    /// less gravity.
    fn acceleration(&self, gravity_mps2: f64) -> Vector3<f64> {
        let [roll, pitch, yaw] = [0, 1, 2].map(|i| self.roll_pitch_yaw_rad[i]);
        Rotation3::from_euler_angles(roll, pitch, yaw) * self.specific_force_mps2
            - Vector3::z() * gravity_mps2
    }
}

/// What arrived in one control period.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs<'a> {
    /// A GPS fix (world, m).
    pub gps: Option<Vector3<f64>>,
    /// A barometer reading (m).
    pub altitude_m: Option<f64>,
    pub imu: Option<Imu>,
    /// The bytes of one lap read from the serial port.
    pub lap: Option<&'a [u8]>,
}

/// Where the flight is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// No estimate or no attitude yet: motors idle.
    Waiting,
    /// Climbing to z_p above the line's start.
    Takeoff,
    /// The planner's line, repulsions and arcs.
    Mission,
}

impl Phase {
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Waiting => "waiting",
            Self::Takeoff => "takeoff",
            Self::Mission => "mission",
        }
    }
}

/// One lap as the autopilot read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapReport {
    /// Bytes read.
    pub bytes: usize,
    /// When the autopilot dates the lap [s].
    pub dated_s: f64,
    pub frames: filter::LapFrames,
    /// Trunks found (eq. 13–16).
    pub obstacles: usize,
    /// Whether the planner was given it (laps of the take-off are not).
    pub used: bool,
}

/// One period's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub phase: Phase,
    /// Thrust [N] and body torques [N·m] for the motors.
    pub thrust_n: f64,
    pub torque_nm: Vector3<f64>,
    /// The reference the SDNLC tracked (none while waiting).
    pub reference: Option<sdnlc::Reference>,
    pub mode: Option<Mode>,
    /// Position and velocity estimate.
    pub estimate: Option<(Vector3<f64>, Vector3<f64>)>,
    pub lap: Option<LapReport>,
}

/// The autopilot; see the [module documentation](self). Nothing allocates
/// after [`TreeFlight::new`] while the planner's events are drained.
#[derive(Debug, Clone)]
pub struct TreeFlight {
    config: TreeFlightConfig,
    estimator: GpsEstimator,
    planner: Planner,
    sdnlc: Sdnlc,
    phase: Phase,
    /// When and where (estimated) the take-off started.
    takeoff_from: Option<(f64, Vector3<f64>)>,
    imu: Option<Imu>,
    /// The velocity the SDNLC tracked last, and when.
    tracked_velocity: Option<(f64, Vector3<f64>)>,
    points: Vec<Point>,
    obstacles: Vec<Obstacle>,
}

impl TreeFlight {
    pub fn new(config: TreeFlightConfig) -> Result<Self, TreeFlightConfigError> {
        config.validate()?;
        Ok(Self {
            estimator: GpsEstimator::new(config.estimator).expect("validated"),
            planner: Planner::new(config.planner.clone())?,
            sdnlc: Sdnlc::new(config.sdnlc)?,
            phase: Phase::Waiting,
            takeoff_from: None,
            imu: None,
            tracked_velocity: None,
            points: Vec::with_capacity(filter::MAX_RETURNS_PER_LAP),
            obstacles: Vec::with_capacity(filter::MAX_RETURNS_PER_LAP),
            config,
        })
    }

    pub fn config(&self) -> &TreeFlightConfig {
        &self.config
    }

    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The planner's events since the last drain.
    pub fn drain_events(&mut self) -> impl Iterator<Item = planner::Event> + '_ {
        self.planner.drain_events()
    }

    /// One control period at `t_s`. Non-finite inputs are rejected before
    /// anything changes.
    pub fn step(&mut self, t_s: f64, inputs: &Inputs<'_>) -> Result<Step, InputError> {
        let finite = t_s.is_finite()
            && inputs.gps.is_none_or(|p| p.iter().all(|v| v.is_finite()))
            && inputs.altitude_m.is_none_or(f64::is_finite)
            && inputs.imu.is_none_or(|imu| imu.is_finite());
        if !finite {
            return Err(InputError::NonFinite);
        }
        if let Some(imu) = inputs.imu {
            self.imu = Some(imu);
        }
        let gravity = self.config.sdnlc.vehicle.gravity_mps2;
        let acceleration = self
            .imu
            .map_or_else(Vector3::zeros, |imu| imu.acceleration(gravity));
        self.estimator.predict(t_s, &acceleration)?;
        if let Some(fix) = &inputs.gps {
            self.estimator.gps(fix)?;
        }
        if let Some(altitude) = inputs.altitude_m {
            self.estimator.barometer(altitude)?;
        }
        let mut lap = inputs.lap.map(|bytes| self.read_lap(t_s, bytes));

        let (Some(estimate), Some(imu)) = (self.estimator.estimate(), self.imu) else {
            return Ok(Step {
                phase: Phase::Waiting,
                thrust_n: 0.0,
                torque_nm: Vector3::zeros(),
                reference: None,
                mode: None,
                estimate: None,
                lap,
            });
        };
        let (position, velocity) = estimate;
        let yaw = imu.roll_pitch_yaw_rad.z;
        if self.phase == Phase::Waiting {
            self.phase = Phase::Takeoff;
            self.takeoff_from = Some((t_s, position));
        }
        let (mut reference, mode) = match self.phase {
            Phase::Takeoff => (self.takeoff_reference(t_s, &position), None),
            _ => {
                let lap_stamp = lap.as_mut().map(|lap| {
                    lap.used = true;
                    lap.dated_s
                });
                let planned = self.planner.step(
                    t_s,
                    position,
                    yaw,
                    if lap_stamp.is_some() {
                        &self.obstacles
                    } else {
                        &[]
                    },
                    lap_stamp,
                )?;
                (
                    sdnlc::Reference {
                        position_m: planned.position,
                        velocity_mps: planned.velocity,
                        acceleration_mps2: Vector3::zeros(),
                        yaw_rad: planned.yaw,
                    },
                    Some(planned.mode),
                )
            }
        };
        self.limit_acceleration(t_s, &mut reference);
        let output = self.sdnlc.update(
            &QuadState {
                position_m: position,
                velocity_mps: velocity,
                roll_pitch_yaw_rad: imu.roll_pitch_yaw_rad,
                body_rates_radps: imu.body_rates_radps,
            },
            &reference,
        )?;
        Ok(Step {
            phase: self.phase,
            thrust_n: output.thrust_n,
            torque_nm: output.torque_nm,
            reference: Some(reference),
            mode,
            estimate: Some(estimate),
            lap,
        })
    }

    /// Rate-limits the reference's velocity (see
    /// [`TreeFlightConfig::max_reference_acceleration_mps2`]).
    fn limit_acceleration(&mut self, t_s: f64, reference: &mut sdnlc::Reference) {
        let wanted = reference.velocity_mps;
        let velocity = match self.tracked_velocity {
            Some((then_s, before)) if t_s > then_s => {
                let change = wanted - before;
                let most = self.config.max_reference_acceleration_mps2 * (t_s - then_s);
                if change.norm() > most {
                    before + change * (most / change.norm())
                } else {
                    wanted
                }
            }
            _ => wanted,
        };
        self.tracked_velocity = Some((t_s, velocity));
        reference.velocity_mps = velocity;
    }

    /// The climb above the take-off point, then the hand-over to the planner.
    fn takeoff_reference(&mut self, t_s: f64, position: &Vector3<f64>) -> sdnlc::Reference {
        let c = &self.config;
        let (t0, from) = self.takeoff_from.expect("set when the take-off starts");
        let target = c.planner.start.z;
        let z_ref = (from.z + c.climb_rate_mps * (t_s - t0)).min(target);
        let climbing = z_ref < target;
        // The planner starts from the vehicle's position: hand over once the
        // estimate is at the take-off's end, so the reference does not jump.
        let top = Vector3::new(from.x, from.y, target);
        if !climbing && (position - top).norm() < c.takeoff_tolerance_m {
            self.phase = Phase::Mission;
        }
        // Straight up from where the estimate stood: the planner then takes
        // over from the vehicle's position without a jump.
        sdnlc::Reference {
            position_m: Vector3::new(from.x, from.y, z_ref),
            velocity_mps: Vector3::new(0.0, 0.0, if climbing { c.climb_rate_mps } else { 0.0 }),
            acceleration_mps2: Vector3::zeros(),
            yaw_rad: c.planner.yaw_rad,
        }
    }

    /// Decodes a lap into `self.obstacles`.
    fn read_lap(&mut self, t_s: f64, bytes: &[u8]) -> LapReport {
        self.points.clear();
        self.obstacles.clear();
        let frames = filter::decode_lap(bytes, &mut self.points);
        let found = self
            .config
            .detection
            .detect(&self.points, &mut self.obstacles);
        LapReport {
            bytes: bytes.len(),
            dated_s: t_s - bytes.len() as f64 / self.config.serial_bytes_per_s,
            frames,
            obstacles: found,
            used: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lidar_avoidance::filter::encode_lap;
    use sim_world::vehicles::{Command, QDroneParams, VehicleModel};
    use sim_world::world::World;

    /// The autopilot against the world's X550 without IPC: sensors from the
    /// truth at 5 Hz (GPS, white noise of `gps_sigma_m` per horizontal axis)
    /// and 50 Hz (barometer, 0.1 m when the GPS is noisy), no trees. As in a
    /// lockstep run, a command reaches the motors one period after the
    /// measurements it was computed from.
    fn fly(goal: [f64; 2], seconds: f64, gps_sigma_m: f64) -> (Vec<Step>, Vec<Vector3<f64>>) {
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let gps_noise = Normal::new(0.0, gps_sigma_m).unwrap();
        let baro_noise = Normal::new(0.0, if gps_sigma_m > 0.0 { 0.1 } else { 0.0 }).unwrap();
        let start = Vector3::new(0.0, 0.0, 1.0);
        let planner = PlannerConfig::new(start, Vector3::new(goal[0], goal[1], 1.0));
        let mut flight = TreeFlight::new(TreeFlightConfig::new(planner, 28.8)).unwrap();
        let mut world = World::new(Default::default());
        let id = world.add_vehicle(
            "x550",
            VehicleModel::QDrone(QDroneParams::x550()),
            Default::default(),
        );
        let (mut steps, mut truth) = (Vec::new(), Vec::new());
        let mut pending: Option<Command> = None;
        let mut accelerometer = sim_world::sensors::imu::Accelerometer::new(9.81);
        let ticks = (seconds * 100.0) as u64;
        for tick in 0..ticks {
            let state = world.vehicle_state(id).unwrap();
            let (r, p, y) = state.roll_pitch_yaw();
            let inputs = Inputs {
                gps: (tick % 20 == 0).then(|| {
                    let noise =
                        Vector3::new(gps_noise.sample(&mut rng), gps_noise.sample(&mut rng), 0.0);
                    state.position + noise
                }),
                altitude_m: (tick % 2 == 0).then(|| state.position.z + baro_noise.sample(&mut rng)),
                imu: Some(Imu {
                    roll_pitch_yaw_rad: Vector3::new(r, p, y),
                    body_rates_radps: state.angular_velocity,
                    specific_force_mps2: accelerometer.sample(
                        tick * 10_000_000,
                        &state.linear_velocity,
                        &state.orientation,
                    ),
                }),
                lap: None,
            };
            let step = flight.step(tick as f64 * 0.01, &inputs).unwrap();
            if let Some(command) = pending.replace(Command::ThrustTorque {
                thrust: step.thrust_n,
                torque: step.torque_nm,
            }) {
                world.apply_command(id, command).unwrap();
            }
            world.advance(10_000_000);
            steps.push(step);
            truth.push(state.position);
        }
        (steps, truth)
    }

    #[test]
    fn it_takes_off_to_z_p_and_flies_the_line_to_the_goal_on_the_x550() {
        let (steps, truth) = fly([6.0, 0.0], 45.0, 0.0);
        let takeoff_end = steps
            .iter()
            .position(|s| s.phase == Phase::Mission)
            .unwrap();
        assert!(takeoff_end < 800, "climbed within 8 s: {takeoff_end}");
        let last = truth.last().unwrap();
        assert!((last.x - 6.0).abs() < 0.3 && last.y.abs() < 0.1, "{last}");
        assert!((last.z - 1.0).abs() < 0.1, "{last}");
        assert_eq!(steps.last().unwrap().mode, Some(Mode::Arrived));
        // Smooth: no thrust jump beyond 0.5 N between two periods of the line.
        let jumps = steps[takeoff_end..]
            .windows(2)
            .map(|w| (w[1].thrust_n - w[0].thrust_n).abs())
            .fold(0.0, f64::max);
        assert!(jumps < 0.5, "{jumps}");
    }

    #[test]
    fn on_the_gps_noise_it_keeps_pace_near_the_line_without_chattering() {
        let (steps, truth) = fly([10.0, 0.0], 70.0, 0.4);
        // Along the line the vehicle keeps up with the reference (the
        // accelerometer carries the estimate between fixes).
        let lag: Vec<f64> = steps
            .iter()
            .zip(&truth)
            .filter(|(s, _)| s.mode == Some(Mode::Line))
            .map(|(s, p)| s.reference.unwrap().position_m.x - p.x)
            .collect();
        let mean_lag = lag.iter().sum::<f64>() / lag.len() as f64;
        assert!(lag.len() > 1000 && mean_lag.abs() < 0.2, "{mean_lag}");
        let off_line = truth
            .iter()
            .skip(1000)
            .map(|p| p.y.abs())
            .fold(0.0, f64::max);
        let height = truth
            .iter()
            .skip(1000)
            .map(|p| (p.z - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(off_line < 0.5 && height < 0.15, "{off_line} {height}");
        // No torque at its limit: no bang-bang between the limits.
        let limit = SdnlcConfig::default().vehicle.max_torque_nm;
        let saturated = steps
            .iter()
            .filter(|s| (0..2).any(|i| s.torque_nm[i].abs() >= limit[i] - 1e-9))
            .count();
        assert_eq!(saturated, 0);
    }

    #[test]
    fn a_lap_is_dated_back_by_its_reading_time_and_clustered() {
        let planner = PlannerConfig::paper_flight();
        let mut flight = TreeFlight::new(TreeFlightConfig::new(planner, 28.8)).unwrap();
        // A trunk 2 m ahead: five points 1° apart.
        let points: Vec<Point> = (-2..=2)
            .map(|i| Point {
                range_m: 2.0,
                angle_rad: (f64::from(i))
                    .to_radians()
                    .rem_euclid(std::f64::consts::TAU),
            })
            .collect();
        let mut bytes = Vec::new();
        encode_lap(&points, &mut bytes).unwrap();
        let step = flight
            .step(
                10.0,
                &Inputs {
                    lap: Some(&bytes),
                    ..Inputs::default()
                },
            )
            .unwrap();
        let lap = step.lap.unwrap();
        assert_eq!(step.phase, Phase::Waiting);
        assert_eq!((lap.bytes, lap.frames.points, lap.obstacles), (36, 5, 1));
        assert!((lap.dated_s - (10.0 - 36.0 / 28.8)).abs() < 1e-12);
        assert!(!lap.used, "no estimate yet: the planner does not run");
    }

    #[test]
    fn non_finite_inputs_are_refused() {
        let mut flight =
            TreeFlight::new(TreeFlightConfig::new(PlannerConfig::paper_flight(), 28.8)).unwrap();
        let bad = Inputs {
            altitude_m: Some(f64::NAN),
            ..Inputs::default()
        };
        assert_eq!(flight.step(0.0, &bad), Err(InputError::NonFinite));
        let config = TreeFlightConfig {
            serial_bytes_per_s: 0.0,
            ..TreeFlightConfig::new(PlannerConfig::paper_flight(), 28.8)
        };
        assert!(TreeFlight::new(config).is_err());
    }
}
