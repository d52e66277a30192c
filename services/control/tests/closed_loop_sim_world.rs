//! The position-hold cascade flying `sim-world`'s QDrone (RK4 rigid body, motor
//! allocation with saturation, 30 ms motor lag, rotor drag, floor contact) at
//! 1 kHz, the controller at 100 Hz with its command held across each tick, and
//! 2 mm / 0.1° seeded Gaussian mocap noise.

use control::pose_estimator::Pose;
use control::position_hold::{PositionHold, PositionHoldConfig, PositionTarget};
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, Normal};
use sim_world::vehicles::{Command, Vehicle, VehicleModel};

const PHYSICS_DT_S: f64 = 0.001;
const CONTROL_DT_S: f64 = 0.01;

struct Flight {
    vehicle: Vehicle,
    controller: PositionHold,
    rng: ChaCha8Rng,
    min_thrust_n: f64,
    max_tilt_rad: f64,
}

impl Flight {
    fn on_the_ground(target: PositionTarget) -> Self {
        Self {
            vehicle: Vehicle::new(VehicleModel::qdrone(), sim_world::vehicles::Pose::default()),
            controller: PositionHold::new(PositionHoldConfig::default(), target).unwrap(),
            rng: ChaCha8Rng::seed_from_u64(3),
            min_thrust_n: f64::INFINITY,
            max_tilt_rad: 0.0,
        }
    }

    /// Flies `duration_s`; returns the largest distance from `point` and the largest x.
    fn fly(&mut self, duration_s: f64, point: Vector3<f64>) -> (f64, f64) {
        let position_noise = Normal::new(0.0, 0.002).unwrap();
        let attitude_noise = Normal::new(0.0, 0.1f64.to_radians()).unwrap();
        let (mut max_deviation, mut max_x): (f64, f64) = (0.0, f64::NEG_INFINITY);
        for _ in 0..(duration_s / CONTROL_DT_S).round() as usize {
            let truth = self.vehicle.state();
            let mut pose = Pose::from_quaternion(truth.position, &truth.orientation);
            for axis in 0..3 {
                pose.position_m[axis] += position_noise.sample(&mut self.rng);
                pose.roll_pitch_yaw_rad[axis] += attitude_noise.sample(&mut self.rng);
            }
            let command = self.controller.update(Some(&pose), CONTROL_DT_S).unwrap();
            self.min_thrust_n = self.min_thrust_n.min(command.thrust_n);
            self.vehicle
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
                self.vehicle.step(PHYSICS_DT_S, 0.0, &|_| Vector3::zeros());
                let state = self.vehicle.state();
                self.max_tilt_rad = self
                    .max_tilt_rad
                    .max((state.orientation * Vector3::z()).z.clamp(-1.0, 1.0).acos());
                max_deviation = max_deviation.max((state.position - point).norm());
                max_x = max_x.max(state.position.x);
            }
        }
        (max_deviation, max_x)
    }
}

#[test]
fn sim_world_qdrone_takes_off_holds_and_steps() {
    let hover = Vector3::new(0.0, 0.0, 1.0);
    let mut flight = Flight::on_the_ground(PositionTarget {
        position_m: hover,
        yaw_rad: 0.0,
    });
    flight.fly(5.0, hover);
    let (hover_deviation, _) = flight.fly(10.0, hover);

    let stepped = Vector3::new(1.0, 0.0, 1.0);
    flight
        .controller
        .set_target(PositionTarget {
            position_m: stepped,
            yaw_rad: 0.0,
        })
        .unwrap();
    let (_, max_x) = flight.fly(5.0, stepped);
    let (settled_deviation, _) = flight.fly(3.0, stepped);
    println!(
        "sim-world QDrone: hover max deviation {:.1} mm, 1 m step overshoot {:.1} %, \
         then within {:.1} mm; tilt ≤ {:.1}°",
        hover_deviation * 1e3,
        (max_x - 1.0) * 100.0,
        settled_deviation * 1e3,
        flight.max_tilt_rad.to_degrees()
    );
    assert!(
        hover_deviation < 0.05,
        "hover deviation {hover_deviation} m"
    );
    assert!(max_x - 1.0 < 0.10, "overshoot {} m", max_x - 1.0);
    assert!(
        settled_deviation < 0.05,
        "after the step: {settled_deviation} m"
    );
    assert!(flight.min_thrust_n >= 0.0);
    assert!(flight.max_tilt_rad <= flight.controller.config().max_tilt_rad);
}
