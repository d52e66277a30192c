//! Closed-loop proof of the position-hold cascade: a rigid-body quadrotor with
//! the QDrone's mass and inertia (uav-ugv-leader-follower Table 3.1), thrust
//! along body z, Euler's equations, gravity, a ground plane and a 30 ms
//! first-order actuator lag (`sim-world`'s motor time constant), integrated at
//! 1 kHz while the controller runs at 100 Hz and its command is held constant
//! across each 10 ms tick (zero-order hold).

use control::pose_estimator::Pose;
use control::position_hold::{PositionHold, PositionHoldConfig, PositionTarget, ThrustTorque};
use control::quadrotor::QuadrotorParams;
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, Normal};

const PHYSICS_DT_S: f64 = 0.001;
const CONTROL_DT_S: f64 = 0.01;
const PHYSICS_STEPS_PER_TICK: usize = 10;
const ACTUATOR_TIME_CONSTANT_S: f64 = 0.03;

/// Rigid body in the world frame; body rates in FLU.
struct RigidQuadrotor {
    params: QuadrotorParams,
    position_m: Vector3<f64>,
    velocity_mps: Vector3<f64>,
    attitude: UnitQuaternion<f64>,
    body_rate_radps: Vector3<f64>,
    /// A constant external force in the world frame (a fan) [N].
    disturbance_n: Vector3<f64>,
    /// The lagged actuator output.
    actuated: ThrustTorque,
}

impl RigidQuadrotor {
    fn at_rest_on_ground(params: QuadrotorParams) -> Self {
        Self {
            params,
            position_m: Vector3::zeros(),
            velocity_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            body_rate_radps: Vector3::zeros(),
            disturbance_n: Vector3::zeros(),
            actuated: ThrustTorque::ZERO,
        }
    }

    /// Semi-implicit Euler step. Resting on the ground (z = 0, net vertical force
    /// not upward) the body does not move: its legs carry it.
    fn step(&mut self, command: &ThrustTorque, dt_s: f64) {
        let lag = dt_s / (ACTUATOR_TIME_CONSTANT_S + dt_s);
        let actuated = &mut self.actuated;
        actuated.thrust_n += lag * (command.thrust_n - actuated.thrust_n);
        actuated.roll_torque_nm += lag * (command.roll_torque_nm - actuated.roll_torque_nm);
        actuated.pitch_torque_nm += lag * (command.pitch_torque_nm - actuated.pitch_torque_nm);
        actuated.yaw_torque_nm += lag * (command.yaw_torque_nm - actuated.yaw_torque_nm);
        let command = *actuated;
        let params = &self.params;
        let thrust = self.attitude * Vector3::new(0.0, 0.0, command.thrust_n);
        let acceleration = (thrust + self.disturbance_n) / params.mass_kg
            - Vector3::new(0.0, 0.0, params.gravity_mps2);
        if self.position_m.z <= 0.0 && acceleration.z <= 0.0 {
            self.position_m.z = 0.0;
            self.velocity_mps = Vector3::zeros();
            self.body_rate_radps = Vector3::zeros();
            return;
        }
        let torque = Vector3::new(
            command.roll_torque_nm,
            command.pitch_torque_nm,
            command.yaw_torque_nm,
        );
        let inertia = params.inertia_kgm2;
        let omega = self.body_rate_radps;
        // Euler's equations: J·ω̇ = τ − ω × (J·ω).
        let angular_acceleration =
            (torque - omega.cross(&inertia.component_mul(&omega))).component_div(&inertia);
        self.velocity_mps += acceleration * dt_s;
        self.position_m += self.velocity_mps * dt_s;
        self.body_rate_radps += angular_acceleration * dt_s;
        self.attitude *= UnitQuaternion::from_scaled_axis(self.body_rate_radps * dt_s);
        if self.position_m.z < 0.0 {
            self.position_m.z = 0.0;
            self.velocity_mps = Vector3::zeros();
        }
    }

    fn tilt_rad(&self) -> f64 {
        (self.attitude * Vector3::z()).z.clamp(-1.0, 1.0).acos()
    }
}

/// Mocap: true pose plus seeded Gaussian noise.
struct MotionCapture {
    rng: ChaCha8Rng,
    position_noise: Normal<f64>,
    attitude_noise: Normal<f64>,
}

impl MotionCapture {
    fn new(seed: u64, position_sigma_m: f64, attitude_sigma_rad: f64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            position_noise: Normal::new(0.0, position_sigma_m).unwrap(),
            attitude_noise: Normal::new(0.0, attitude_sigma_rad).unwrap(),
        }
    }

    fn noiseless() -> Self {
        Self::new(0, 0.0, 0.0)
    }

    fn sample(&mut self, body: &RigidQuadrotor) -> Pose {
        let mut pose = Pose::from_quaternion(body.position_m, &body.attitude);
        for axis in 0..3 {
            pose.position_m[axis] += self.position_noise.sample(&mut self.rng);
            pose.roll_pitch_yaw_rad[axis] += self.attitude_noise.sample(&mut self.rng);
        }
        pose
    }
}

struct Flight {
    body: RigidQuadrotor,
    controller: PositionHold,
    mocap: MotionCapture,
    time_s: f64,
    min_thrust_n: f64,
    max_tilt_rad: f64,
    max_abs_torque_nm: Vector3<f64>,
}

impl Flight {
    fn new(target: PositionTarget, mocap: MotionCapture) -> Self {
        let config = PositionHoldConfig::default();
        Self {
            body: RigidQuadrotor::at_rest_on_ground(config.vehicle),
            controller: PositionHold::new(config, target).unwrap(),
            mocap,
            time_s: 0.0,
            min_thrust_n: f64::INFINITY,
            max_tilt_rad: 0.0,
            max_abs_torque_nm: Vector3::zeros(),
        }
    }

    /// One 10 ms control tick; `pose_lost` withholds the mocap sample.
    fn tick(&mut self, pose_lost: bool) {
        let pose = self.mocap.sample(&self.body);
        let command = self
            .controller
            .update((!pose_lost).then_some(&pose), CONTROL_DT_S)
            .unwrap();
        self.min_thrust_n = self.min_thrust_n.min(command.thrust_n);
        let torque = Vector3::new(
            command.roll_torque_nm,
            command.pitch_torque_nm,
            command.yaw_torque_nm,
        );
        self.max_abs_torque_nm = self.max_abs_torque_nm.sup(&torque.abs());
        for _ in 0..PHYSICS_STEPS_PER_TICK {
            self.body.step(&command, PHYSICS_DT_S);
            self.max_tilt_rad = self.max_tilt_rad.max(self.body.tilt_rad());
        }
        self.time_s += CONTROL_DT_S;
    }

    /// Runs for `duration_s`, returning the largest distance from `point`.
    fn max_deviation_over(&mut self, duration_s: f64, point: Vector3<f64>) -> f64 {
        let mut max_deviation: f64 = 0.0;
        for _ in 0..ticks(duration_s) {
            self.tick(false);
            max_deviation = max_deviation.max((self.body.position_m - point).norm());
        }
        max_deviation
    }

    fn assert_envelope(&self) {
        assert!(
            self.min_thrust_n >= 0.0,
            "thrust went negative: {}",
            self.min_thrust_n
        );
        let limit = self.controller.config().max_tilt_rad;
        assert!(
            self.max_tilt_rad <= limit,
            "tilt {:.1}° beyond the {:.1}° limit",
            self.max_tilt_rad.to_degrees(),
            limit.to_degrees()
        );
    }
}

fn ticks(duration_s: f64) -> usize {
    (duration_s / CONTROL_DT_S).round() as usize
}

fn hover_target() -> PositionTarget {
    PositionTarget {
        position_m: Vector3::new(0.0, 0.0, 1.0),
        yaw_rad: 0.0,
    }
}

/// Takeoff from rest to (0, 0, 1): ramped climb, then 10 s within 5 cm.
fn takeoff_and_hold(mocap: MotionCapture) -> (Flight, f64) {
    let mut flight = Flight::new(hover_target(), mocap);
    let mut previous_height = 0.0;
    let climb_rate_limit = flight.controller.config().max_climb_rate_mps;
    let mut max_climb_rate: f64 = 0.0;
    for _ in 0..ticks(5.0) {
        flight.tick(false);
        max_climb_rate =
            max_climb_rate.max((flight.body.position_m.z - previous_height) / CONTROL_DT_S);
        previous_height = flight.body.position_m.z;
    }
    assert!(
        max_climb_rate < 1.3 * climb_rate_limit,
        "takeoff slammed: climbed at {max_climb_rate:.2} m/s"
    );
    let max_deviation = flight.max_deviation_over(10.0, hover_target().position_m);
    flight.assert_envelope();
    (flight, max_deviation)
}

#[test]
fn takes_off_to_one_metre_and_holds_within_5_cm_for_10_s() {
    let (_, max_deviation) = takeoff_and_hold(MotionCapture::noiseless());
    println!(
        "noiseless hover: max deviation {:.2} mm",
        max_deviation * 1e3
    );
    assert!(max_deviation < 0.05, "max deviation {max_deviation} m");
}

#[test]
fn holds_within_5_cm_with_2_mm_pose_noise() {
    // 2 mm on position (the OptiTrack accuracy of §3.3), 0.1° on attitude.
    let (flight, max_deviation) =
        takeoff_and_hold(MotionCapture::new(7, 0.002, 0.1f64.to_radians()));
    println!(
        "noisy hover: max deviation {:.2} mm, max |torque| {:.3?} N·m",
        max_deviation * 1e3,
        flight.max_abs_torque_nm
    );
    assert!(max_deviation < 0.05, "max deviation {max_deviation} m");
    let torque_limit = flight.controller.config().vehicle.max_torque_nm;
    assert!(
        flight
            .max_abs_torque_nm
            .iter()
            .zip(torque_limit.iter())
            .all(|(torque, limit)| torque < &(0.8 * limit)),
        "noise drives the torques near saturation: {:?}",
        flight.max_abs_torque_nm
    );
}

#[test]
fn step_in_x_settles_without_excessive_overshoot() {
    let (mut flight, _) = takeoff_and_hold(MotionCapture::noiseless());
    let step_m = 1.0;
    let target = PositionTarget {
        position_m: Vector3::new(step_m, 0.0, 1.0),
        yaw_rad: 0.0,
    };
    flight.controller.set_target(target).unwrap();
    let mut max_x: f64 = 0.0;
    let mut max_height_error: f64 = 0.0;
    let mut settled_at_s = None;
    let step_time_s = flight.time_s;
    for _ in 0..ticks(8.0) {
        flight.tick(false);
        let position = flight.body.position_m;
        max_x = max_x.max(position.x);
        max_height_error = max_height_error.max((position.z - 1.0).abs());
        let within_band = (position - target.position_m).norm() < 0.05;
        match (within_band, settled_at_s) {
            (true, None) => settled_at_s = Some(flight.time_s - step_time_s),
            (false, Some(_)) => settled_at_s = None,
            _ => {}
        }
    }
    let overshoot = (max_x - step_m) / step_m;
    let settled_at_s = settled_at_s.expect("did not settle within 5 cm");
    println!(
        "1 m step: overshoot {:.1} %, settled (5 cm) after {settled_at_s:.2} s, height error {:.1} mm",
        overshoot * 100.0,
        max_height_error * 1e3
    );
    assert!(overshoot < 0.10, "overshoot {:.1} %", overshoot * 100.0);
    assert!(settled_at_s < 4.0, "settling time {settled_at_s} s");
    assert!(
        max_height_error < 0.05,
        "height error {max_height_error} m during the step"
    );
    flight.assert_envelope();
}

#[test]
fn yaw_turn_keeps_position() {
    let (mut flight, _) = takeoff_and_hold(MotionCapture::noiseless());
    let target = PositionTarget {
        yaw_rad: std::f64::consts::FRAC_PI_2,
        ..hover_target()
    };
    flight.controller.set_target(target).unwrap();
    let max_deviation = flight.max_deviation_over(6.0, target.position_m);
    let (_, _, yaw) = flight.body.attitude.euler_angles();
    println!(
        "90° yaw turn: max deviation {:.2} mm, final yaw {:.2}°",
        max_deviation * 1e3,
        yaw.to_degrees()
    );
    assert!((yaw - target.yaw_rad).abs() < 0.5f64.to_radians());
    assert!(max_deviation < 0.05, "max deviation {max_deviation} m");
    flight.assert_envelope();
}

#[test]
fn pose_dropouts_are_bridged() {
    let (mut flight, _) = takeoff_and_hold(MotionCapture::new(11, 0.002, 0.1f64.to_radians()));
    let mut max_deviation: f64 = 0.0;
    for tick in 0..ticks(10.0) {
        // Every second, mocap loses the drone for 50 ms.
        flight.tick(tick % 100 < 5);
        max_deviation =
            max_deviation.max((flight.body.position_m - hover_target().position_m).norm());
    }
    println!(
        "hover with dropouts: max deviation {:.2} mm",
        max_deviation * 1e3
    );
    assert!(max_deviation < 0.05, "max deviation {max_deviation} m");
    flight.assert_envelope();
}

#[test]
fn integrators_reject_a_constant_side_force_and_a_heavier_drone() {
    let (mut flight, _) = takeoff_and_hold(MotionCapture::noiseless());
    // A fan pushing 0.3 N along +y (P alone would leave 9 cm), and 10 % extra mass
    // the controller does not know about.
    flight.body.disturbance_n = Vector3::new(0.0, 0.3, 0.0);
    flight.body.params.mass_kg *= 1.1;
    let transient = flight.max_deviation_over(10.0, hover_target().position_m);
    let residual = flight.max_deviation_over(5.0, hover_target().position_m);
    println!(
        "side force + heavier: transient {:.1} mm, residual after 10 s {:.1} mm",
        transient * 1e3,
        residual * 1e3
    );
    assert!(residual < 0.05, "residual {residual} m");
    flight.assert_envelope();
}

#[test]
fn no_command_before_the_first_pose_and_bad_inputs_are_rejected() {
    let mut controller = PositionHold::new(PositionHoldConfig::default(), hover_target()).unwrap();
    assert_eq!(
        controller.update(None, CONTROL_DT_S).unwrap(),
        ThrustTorque::ZERO
    );
    assert!(controller.update(None, 0.0).is_err());
    let nan_target = PositionTarget {
        yaw_rad: f64::NAN,
        ..hover_target()
    };
    assert!(controller.set_target(nan_target).is_err());
    assert_eq!(controller.target(), hover_target());
    let zero_tilt = PositionHoldConfig {
        max_tilt_rad: 0.0,
        ..PositionHoldConfig::default()
    };
    assert!(PositionHold::new(zero_tilt, hover_target()).is_err());
}
