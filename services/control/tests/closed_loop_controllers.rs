//! The thesis' three position controllers (uav-ugv-leader-follower §3.6, hover
//! tests of §4.3 / Table 4.3) flying `sim-world`'s QDrone: takeoff from the
//! floor to 1 m, then a hover, with and without the pedestal fan 1 m away
//! blowing along +x (the "0°" case) or from (−0.71, −0.71) (the "45°" case).
//!
//! As on the QDrone (and in the `drone` process): the position loop on 100 Hz
//! mocap (2 mm / 0.1° noise), the attitude loop on the IMU every 10 ms period,
//! physics at 1 kHz with the command held.

use control::pose_estimator::Pose;
use control::position_controller::PositionControllerKind;
use control::position_hold::{Attitude, PositionHold, PositionHoldConfig, PositionTarget};
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, Normal};
use sim_world::vehicles::{Command, Vehicle, VehicleModel};
use sim_world::wind::{Fan, FanParams, wind_at};

const PHYSICS_DT_S: f64 = 0.001;
const CONTROL_DT_S: f64 = 0.01;
const HOVER: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Disturbance {
    None,
    /// Fan at (−1, 0) blowing along +x.
    Fan0Deg,
    /// Fan at (−0.71, −0.71) blowing toward the takeoff point.
    Fan45Deg,
}

impl Disturbance {
    fn fans(self) -> Vec<Fan> {
        let fan = |x: f64, y: f64, yaw: f64| {
            Fan::new(
                FanParams::polaris_psf40(Vector3::new(x, y, 1.0), yaw),
                ChaCha8Rng::seed_from_u64(11),
            )
        };
        match self {
            Self::None => vec![],
            Self::Fan0Deg => vec![fan(-1.0, 0.0, 0.0)],
            Self::Fan45Deg => vec![fan(-0.71, -0.71, 45f64.to_radians())],
        }
    }
}

/// Per-axis statistics of the hover window.
#[derive(Debug, Default)]
struct Hover {
    rmse_m: Vector3<f64>,
    mean_m: Vector3<f64>,
    max_deviation_m: f64,
    yaw_rmse_rad: f64,
}

/// Takes off and flies `settle_s`, then measures `hold_s` of hover.
fn fly(
    kind: PositionControllerKind,
    disturbance: Disturbance,
    settle_s: f64,
    hold_s: f64,
) -> Hover {
    let config = PositionHoldConfig {
        controller: kind,
        ..PositionHoldConfig::default()
    };
    let mut controller = PositionHold::new(
        config,
        PositionTarget {
            position_m: HOVER,
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    let mut vehicle = Vehicle::new(VehicleModel::qdrone(), sim_world::vehicles::Pose::default());
    let mut fans = disturbance.fans();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let position_noise = Normal::new(0.0, 0.002).unwrap();
    let attitude_noise = Normal::new(0.0, 0.1f64.to_radians()).unwrap();
    let steps = ((settle_s + hold_s) / CONTROL_DT_S).round() as usize;
    let settle_steps = (settle_s / CONTROL_DT_S).round() as usize;
    let (mut sum_sq, mut sum, mut yaw_sq, mut samples) =
        (Vector3::zeros(), Vector3::zeros(), 0.0, 0.0);
    let mut max_deviation: f64 = 0.0;
    for step in 0..steps {
        let truth = vehicle.state();
        let mut pose = Pose::from_quaternion(truth.position, &truth.orientation);
        for axis in 0..3 {
            pose.position_m[axis] += position_noise.sample(&mut rng);
            pose.roll_pitch_yaw_rad[axis] += attitude_noise.sample(&mut rng);
        }
        let (roll, pitch, yaw) = truth.roll_pitch_yaw();
        let imu = Attitude {
            roll_pitch_yaw_rad: Vector3::new(roll, pitch, yaw),
            body_rates_radps: truth.angular_velocity,
        };
        let command = controller
            .update_with_imu(Some(&pose), &imu, CONTROL_DT_S)
            .unwrap();
        assert!(command.thrust_n >= 0.0);
        vehicle
            .apply_command(Command::ThrustTorque {
                thrust: command.thrust_n,
                torque: Vector3::new(
                    command.roll_torque_nm,
                    command.pitch_torque_nm,
                    command.yaw_torque_nm,
                ),
            })
            .unwrap();
        for _ in 0..(CONTROL_DT_S / PHYSICS_DT_S).round() as usize {
            fans.iter_mut().for_each(|fan| fan.advance(PHYSICS_DT_S));
            vehicle.step(PHYSICS_DT_S, 0.0, &|p| wind_at(&fans, p));
        }
        if step >= settle_steps {
            let state = vehicle.state();
            let error = state.position - HOVER;
            sum += error;
            sum_sq += error.component_mul(&error);
            yaw_sq += state.roll_pitch_yaw().2.powi(2);
            samples += 1.0;
            max_deviation = max_deviation.max(error.norm());
        }
    }
    Hover {
        rmse_m: (sum_sq / samples).map(f64::sqrt),
        mean_m: sum / samples,
        max_deviation_m: max_deviation,
        yaw_rmse_rad: (yaw_sq / samples).sqrt(),
    }
}

fn check(kind: PositionControllerKind, disturbance: Disturbance, max_deviation_m: f64) {
    let hover = fly(kind, disturbance, 6.0, 10.0);
    println!(
        "{kind:?} {disturbance:?}: RMSE x {:.1} y {:.1} z {:.1} mm, mean ({:.1}, {:.1}, {:.1}) mm, \
         max {:.1} mm, yaw RMSE {:.2}°",
        hover.rmse_m.x * 1e3,
        hover.rmse_m.y * 1e3,
        hover.rmse_m.z * 1e3,
        hover.mean_m.x * 1e3,
        hover.mean_m.y * 1e3,
        hover.mean_m.z * 1e3,
        hover.max_deviation_m * 1e3,
        hover.yaw_rmse_rad.to_degrees(),
    );
    assert!(
        hover.max_deviation_m < max_deviation_m,
        "{kind:?} {disturbance:?}: {hover:?}"
    );
    assert!(hover.yaw_rmse_rad < 1f64.to_radians(), "{hover:?}");
}

use Disturbance::*;
use PositionControllerKind::*;

#[test]
fn pid_holds_1_m() {
    check(Pid, None, 0.02);
}

#[test]
fn pid_holds_1_m_in_the_fan() {
    check(Pid, Fan0Deg, 0.05);
    check(Pid, Fan45Deg, 0.05);
}

#[test]
fn fuzzy_holds_1_m() {
    check(Fuzzy, None, 0.02);
}

#[test]
fn fuzzy_holds_1_m_in_the_fan() {
    // No integral: the fan's drag leaves an offset (see `position_controller`).
    check(Fuzzy, Fan0Deg, 0.20);
    check(Fuzzy, Fan45Deg, 0.20);
}

#[test]
fn fuzzy_prefilter_holds_1_m() {
    check(FuzzyPrefilter, None, 0.02);
}

#[test]
fn fuzzy_prefilter_holds_1_m_in_the_fan() {
    check(FuzzyPrefilter, Fan0Deg, 0.20);
    check(FuzzyPrefilter, Fan45Deg, 0.20);
}

#[test]
fn cascade_pid_holds_1_m() {
    check(CascadePid, None, 0.02);
    check(CascadePid, Fan0Deg, 0.05);
}

/// The prefilter shapes the takeoff: no overshoot of the 1 m step, where the raw
/// step overshoots with the fuzzy PD.
#[test]
fn the_prefilter_removes_the_takeoff_overshoot() {
    let peak = |kind| {
        let mut controller = PositionHold::new(
            PositionHoldConfig {
                controller: kind,
                ..PositionHoldConfig::default()
            },
            PositionTarget {
                position_m: HOVER,
                yaw_rad: 0.0,
            },
        )
        .unwrap();
        let mut vehicle =
            Vehicle::new(VehicleModel::qdrone(), sim_world::vehicles::Pose::default());
        let mut peak: f64 = 0.0;
        for _ in 0..600 {
            let truth = vehicle.state();
            let pose = Pose::from_quaternion(truth.position, &truth.orientation);
            let command = controller.update(Some(&pose), CONTROL_DT_S).unwrap();
            vehicle
                .apply_command(Command::ThrustTorque {
                    thrust: command.thrust_n,
                    torque: Vector3::new(
                        command.roll_torque_nm,
                        command.pitch_torque_nm,
                        command.yaw_torque_nm,
                    ),
                })
                .unwrap();
            for _ in 0..10 {
                vehicle.step(PHYSICS_DT_S, 0.0, &|_| Vector3::zeros());
                peak = peak.max(vehicle.state().position.z);
            }
        }
        peak
    };
    let (raw, prefiltered, pid) = (peak(Fuzzy), peak(FuzzyPrefilter), peak(Pid));
    println!("takeoff peak: fuzzy {raw:.3} m, fuzzy+prefilter {prefiltered:.3} m, pid {pid:.3} m");
    assert!(prefiltered < 1.01, "{prefiltered}");
    assert!(prefiltered <= raw + 1e-3, "{prefiltered} vs {raw}");
}
