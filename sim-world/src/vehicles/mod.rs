//! The lab's vehicle models behind one [`Vehicle`] type.
//!
//! * [`qdrone`]: Quanser QDrone, 6-DoF rigid body, thrust/torque input
//!   (uav-ugv-leader-follower eq. 3.1–3.4, Table 3.1).
//! * [`bebop`]: Parrot Bebop 2 with its velocity autopilot
//!   (ugv-uav-path-following-landing eq. (1), Table I).
//! * [`diff_drive`]: QBot 2e and Pioneer 3-DX (uav-ugv-leader-follower eq. 3.5–3.8).
//!
//! A vehicle's pose origin is its bottom centre (skids, wheel contact), so a vehicle
//! resting on the ground has z = 0; its collision volume is the vertical cylinder
//! [`BodyShape`] standing on that point.

pub mod bebop;
pub mod diff_drive;
pub mod qdrone;

use nalgebra::{UnitQuaternion, Vector3, Vector4};

pub use bebop::{Bebop, BebopParams};
pub use diff_drive::{DiffDrive, DiffDriveParams};
pub use qdrone::{MotorAllocation, QDrone, QDroneParams, RigidBodyState, Wrench};

/// Standard gravity [m/s²] (Table 3.1: 9.81).
pub const GRAVITY: f64 = 9.81;

/// How far beyond what its actuators can do a command may ask before it is
/// rejected. Within it, the models saturate a demand as their hardware does (a
/// controller may ask for more than the vehicle gives); beyond it, a command is no
/// controller's output but a broken or foreign sender's, and would be held as if real.
/// The QDrone's and the QBot's controllers clamp their outputs to the actuators'
/// limits, so 10× is ample; the Bebop's velocity set-points have no such bound
/// ([`BebopParams::admits`]).
pub const ENVELOPE_MARGIN: f64 = 10.0;

/// A spawn pose: position of the bottom centre and heading (vehicles spawn level).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// World position [m].
    pub position: Vector3<f64>,
    /// Yaw, counter-clockwise from world +x [rad].
    pub yaw: f64,
}

/// A vertical cylinder standing on the pose origin: the vehicle's collision volume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyShape {
    /// Horizontal radius [m].
    pub radius: f64,
    /// Height above the pose origin [m].
    pub height: f64,
}

/// The truth a vehicle exposes to the world, sensors and mocap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Position of the bottom centre, world frame [m].
    pub position: Vector3<f64>,
    /// Attitude, body (FLU) → world.
    pub orientation: UnitQuaternion<f64>,
    /// Linear velocity, world frame [m/s].
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, body frame [rad/s].
    pub angular_velocity: Vector3<f64>,
}

impl VehicleState {
    /// ZYX Euler angles (roll φ, pitch θ, yaw ψ) of R = Rz(ψ)·Ry(θ)·Rx(φ) [rad].
    pub fn roll_pitch_yaw(&self) -> (f64, f64, f64) {
        self.orientation.euler_angles()
    }
}

/// Which model a vehicle is, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VehicleModel {
    /// Quanser QDrone, driven by [`Command::ThrustTorque`].
    QDrone(QDroneParams),
    /// Parrot Bebop 2, driven by [`Command::Velocity`] or [`Command::Normalised`].
    Bebop(BebopParams),
    /// A differential-drive robot, driven by [`Command::Unicycle`] or
    /// [`Command::WheelRates`].
    DiffDrive(DiffDriveParams),
}

impl VehicleModel {
    /// QDrone with Table 3.1 parameters.
    pub fn qdrone() -> Self {
        Self::QDrone(QDroneParams::default())
    }

    /// Bebop 2 with Table I parameters.
    pub fn bebop2() -> Self {
        Self::Bebop(BebopParams::default())
    }

    /// Quanser QBot 2e.
    pub fn qbot2e() -> Self {
        Self::DiffDrive(DiffDriveParams::qbot2e())
    }

    /// Pioneer 3-DX.
    pub fn pioneer3dx() -> Self {
        Self::DiffDrive(DiffDriveParams::pioneer3dx())
    }

    /// The collision volume.
    pub fn shape(&self) -> BodyShape {
        match self {
            Self::QDrone(p) => p.shape,
            Self::Bebop(p) => p.shape,
            Self::DiffDrive(p) => p.shape,
        }
    }

    /// False when a command of a kind this model takes lies outside its physical
    /// envelope (commands of other kinds are refused elsewhere).
    fn admits(&self, cmd: &Command) -> bool {
        match (self, *cmd) {
            (Self::QDrone(p), Command::ThrustTorque { thrust, torque }) => {
                p.admits(&Wrench { thrust, torque })
            }
            (Self::Bebop(p), Command::Velocity { linear, yaw_rate }) => p.admits(&linear, yaw_rate),
            // The autopilot takes nothing outside [−1, 1]: a controller must saturate.
            (Self::Bebop(_), Command::Normalised { input, .. }) => input.amax() <= 1.0,
            (Self::DiffDrive(p), Command::Unicycle { v, omega }) => p.admits_unicycle(v, omega),
            (Self::DiffDrive(p), Command::WheelRates { right, left }) => {
                p.admits_wheel_rates(right, left)
            }
            _ => true,
        }
    }

    /// True for the models that fly.
    pub fn is_aerial(&self) -> bool {
        !matches!(self, Self::DiffDrive(_))
    }
}

/// An actuator command, held by the vehicle until the next valid one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Total thrust [N] and body torques (roll, pitch, yaw) [N·m]: the paper's
    /// u, τφ, τθ, τψ (QDrone).
    ThrustTorque {
        /// Total thrust along body +z [N].
        thrust: f64,
        /// Body torques about FLU x, y, z [N·m].
        torque: Vector3<f64>,
    },
    /// Body-frame (FLU) velocity [m/s] and yaw rate [rad/s] (Bebop autopilot).
    Velocity {
        /// Forward, left, up [m/s].
        linear: Vector3<f64>,
        /// Counter-clockwise yaw rate [rad/s].
        yaw_rate: f64,
    },
    /// The Bebop autopilot's normalised input u = [u_vx, u_vy, u_z, u_ψ] ∈ [−1, 1]⁴
    /// as the real one takes it (ugv-uav-path-following-landing §II): ±1 is the
    /// configured tilt (5°) forward/left, vertical speed (1 m/s) and yaw rate
    /// (100°/s) of eq. (1)'s identified model.
    Normalised {
        /// u_vx, u_vy, u_z, u_ψ.
        input: Vector4<f64>,
        /// The autopilot hovers: it ignores u_vx, u_vy and brakes the
        /// horizontal velocity itself (the ARSDK piloting command's flag = 0).
        hover: bool,
    },
    /// Linear and angular velocity (v [m/s], ω [rad/s]) of a differential drive.
    Unicycle {
        /// Forward speed [m/s].
        v: f64,
        /// Yaw rate [rad/s].
        omega: f64,
    },
    /// Wheel angular rates [rad/s] of a differential drive (eq. 3.7).
    WheelRates {
        /// Right wheel [rad/s].
        right: f64,
        /// Left wheel [rad/s].
        left: f64,
    },
}

/// The kind of a [`Command`], for error reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// [`Command::ThrustTorque`].
    ThrustTorque,
    /// [`Command::Velocity`].
    Velocity,
    /// [`Command::Normalised`].
    Normalised,
    /// [`Command::Unicycle`].
    Unicycle,
    /// [`Command::WheelRates`].
    WheelRates,
}

impl Command {
    /// This command's kind.
    pub fn kind(&self) -> CommandKind {
        match self {
            Self::ThrustTorque { .. } => CommandKind::ThrustTorque,
            Self::Velocity { .. } => CommandKind::Velocity,
            Self::Normalised { .. } => CommandKind::Normalised,
            Self::Unicycle { .. } => CommandKind::Unicycle,
            Self::WheelRates { .. } => CommandKind::WheelRates,
        }
    }

    fn is_finite(&self) -> bool {
        match self {
            Self::ThrustTorque { thrust, torque } => {
                thrust.is_finite() && torque.iter().all(|x| x.is_finite())
            }
            Self::Velocity { linear, yaw_rate } => {
                yaw_rate.is_finite() && linear.iter().all(|x| x.is_finite())
            }
            Self::Normalised { input, .. } => input.iter().all(|u| u.is_finite()),
            Self::Unicycle { v, omega } => v.is_finite() && omega.is_finite(),
            Self::WheelRates { right, left } => right.is_finite() && left.is_finite(),
        }
    }
}

/// Why a command was refused. The vehicle keeps its last valid command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CommandRejected {
    /// A component was NaN or infinite.
    #[error("{0:?} command has a non-finite component")]
    NonFinite(CommandKind),
    /// A component was outside the model's physical envelope.
    #[error("{0:?} command is outside the vehicle's physical envelope")]
    OutOfEnvelope(CommandKind),
    /// The model does not take this kind of command.
    #[error("{got:?} command sent to a {model} vehicle")]
    WrongKind {
        /// The vehicle's model name.
        model: &'static str,
        /// The kind that was sent.
        got: CommandKind,
    },
    /// No vehicle has this id.
    #[error("no vehicle with id {0}")]
    UnknownVehicle(usize),
}

#[derive(Debug, Clone)]
enum Dynamics {
    QDrone(QDrone),
    Bebop(Bebop),
    DiffDrive(DiffDrive),
}

/// A vehicle: its model's dynamics, the held command and the rejection count.
#[derive(Debug, Clone)]
pub struct Vehicle {
    model: VehicleModel,
    dynamics: Dynamics,
    held: Option<Command>,
    rejected: u64,
}

impl Vehicle {
    /// A vehicle of `model` at rest at `pose` (ground robots are put on z = 0).
    pub fn new(model: VehicleModel, pose: Pose) -> Self {
        let dynamics = match model {
            VehicleModel::QDrone(p) => Dynamics::QDrone(QDrone::new(p, pose)),
            VehicleModel::Bebop(p) => Dynamics::Bebop(Bebop::new(p, pose)),
            VehicleModel::DiffDrive(p) => Dynamics::DiffDrive(DiffDrive::new(p, pose)),
        };
        Self {
            model,
            dynamics,
            held: None,
            rejected: 0,
        }
    }

    /// The model and its parameters.
    pub fn model(&self) -> &VehicleModel {
        &self.model
    }

    /// Validates and holds `cmd`. Non-finite commands, commands outside the model's
    /// physical envelope and commands of a kind this model does not take are refused
    /// and counted; the last valid command stays.
    pub fn apply_command(&mut self, cmd: Command) -> Result<(), CommandRejected> {
        let result = self.try_hold(cmd);
        if result.is_err() {
            self.rejected += 1;
        }
        result
    }

    fn try_hold(&mut self, cmd: Command) -> Result<(), CommandRejected> {
        let wrong_kind = |model| CommandRejected::WrongKind {
            model,
            got: cmd.kind(),
        };
        if !cmd.is_finite() {
            return Err(CommandRejected::NonFinite(cmd.kind()));
        }
        if !self.model.admits(&cmd) {
            return Err(CommandRejected::OutOfEnvelope(cmd.kind()));
        }
        match (&mut self.dynamics, cmd) {
            (Dynamics::QDrone(d), Command::ThrustTorque { thrust, torque }) => {
                d.set_demand(&Wrench { thrust, torque })
            }
            (Dynamics::QDrone(_), _) => return Err(wrong_kind("QDrone")),
            (Dynamics::Bebop(b), Command::Velocity { linear, yaw_rate }) => {
                b.set_velocity_command(&linear, yaw_rate)
            }
            (Dynamics::Bebop(b), Command::Normalised { input, hover }) => {
                b.set_input(&input, hover)
            }
            (Dynamics::Bebop(_), _) => return Err(wrong_kind("Bebop")),
            (Dynamics::DiffDrive(r), Command::Unicycle { v, omega }) => r.set_unicycle(v, omega),
            (Dynamics::DiffDrive(r), Command::WheelRates { right, left }) => {
                r.set_wheel_rates(right, left)
            }
            (Dynamics::DiffDrive(_), _) => return Err(wrong_kind("differential-drive")),
        }
        self.held = Some(cmd);
        Ok(())
    }

    /// The last valid command, if any.
    pub fn held_command(&self) -> Option<&Command> {
        self.held.as_ref()
    }

    /// How many commands were refused so far.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected
    }

    /// The kinematic truth.
    pub fn state(&self) -> VehicleState {
        match &self.dynamics {
            Dynamics::QDrone(d) => d.vehicle_state(),
            Dynamics::Bebop(b) => b.vehicle_state(),
            Dynamics::DiffDrive(r) => r.vehicle_state(),
        }
    }

    /// The collision volume.
    pub fn shape(&self) -> BodyShape {
        self.model.shape()
    }

    /// True while the vehicle stands on its floor (always, for ground robots).
    pub fn on_floor(&self) -> bool {
        match &self.dynamics {
            Dynamics::QDrone(d) => d.on_floor(),
            Dynamics::Bebop(b) => b.on_floor(),
            Dynamics::DiffDrive(_) => true,
        }
    }

    /// The QDrone's motor allocation of its held command (None for other models).
    pub fn motor_allocation(&self) -> Option<&MotorAllocation> {
        match &self.dynamics {
            Dynamics::QDrone(d) => Some(d.allocation()),
            _ => None,
        }
    }

    /// Advances `h` seconds with the held command, in the wind field `wind`, on a
    /// floor at height `floor_z`. Returns the downward speed of a touchdown.
    pub fn step(
        &mut self,
        h: f64,
        floor_z: f64,
        wind: &impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Option<f64> {
        match &mut self.dynamics {
            Dynamics::QDrone(d) => d.step(h, floor_z, wind),
            Dynamics::Bebop(b) => b.step(h, floor_z, wind),
            Dynamics::DiffDrive(r) => {
                r.step(h);
                None
            }
        }
    }

    /// Moves a vehicle resting on another one along with it: rotation by `yaw` about
    /// the vertical through `pivot`, then `translation`. Ground robots are not carried.
    pub fn carry(&mut self, translation: &Vector3<f64>, yaw: f64, pivot: &Vector3<f64>) {
        match &mut self.dynamics {
            Dynamics::QDrone(d) => d.carry(translation, yaw, pivot),
            Dynamics::Bebop(b) => b.carry(translation, yaw, pivot),
            Dynamics::DiffDrive(_) => {}
        }
    }

    /// Resolves a penetration: moves the vehicle by `depth` along the unit `normal`
    /// (pointing out of the obstacle) and removes its velocity into the obstacle.
    pub fn push_out(&mut self, normal: &Vector3<f64>, depth: f64) {
        match &mut self.dynamics {
            Dynamics::QDrone(d) => d.push_out(normal, depth),
            Dynamics::Bebop(b) => b.push_out(normal, depth),
            Dynamics::DiffDrive(r) => r.push_out(normal, depth),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calm(_: &Vector3<f64>) -> Vector3<f64> {
        Vector3::zeros()
    }

    #[test]
    fn a_nan_command_is_rejected_and_the_last_valid_one_is_kept() {
        let mut v = Vehicle::new(VehicleModel::qbot2e(), Pose::default());
        let good = Command::Unicycle { v: 0.2, omega: 0.0 };
        v.apply_command(good).unwrap();
        let bad = Command::Unicycle {
            v: f64::NAN,
            omega: 0.0,
        };
        assert_eq!(
            v.apply_command(bad),
            Err(CommandRejected::NonFinite(CommandKind::Unicycle))
        );
        assert_eq!(v.held_command(), Some(&good));
        assert_eq!(v.rejected_commands(), 1);
        for _ in 0..2000 {
            v.step(1e-3, 0.0, &calm);
        }
        // Still driving at the last valid 0.2 m/s.
        assert!((v.state().linear_velocity.x - 0.2).abs() < 1e-3);
    }

    #[test]
    fn an_infinite_torque_is_rejected() {
        let mut v = Vehicle::new(VehicleModel::qdrone(), Pose::default());
        let cmd = Command::ThrustTorque {
            thrust: 5.0,
            torque: Vector3::new(0.0, f64::INFINITY, 0.0),
        };
        assert!(v.apply_command(cmd).is_err());
        assert_eq!(v.held_command(), None);
        assert_eq!(v.motor_allocation().unwrap().commands.sum(), 0.0);
    }

    #[test]
    fn commands_outside_the_physical_envelope_are_rejected_counted_and_the_last_valid_one_kept() {
        let thrust_torque = |thrust, torque: [f64; 3]| Command::ThrustTorque {
            thrust,
            torque: Vector3::from(torque),
        };
        let velocity = |linear: [f64; 3], yaw_rate| Command::Velocity {
            linear: Vector3::from(linear),
            yaw_rate,
        };
        let cases = [
            // QDrone: 4b = 20.44 N, L_Roll·b = 1.09 N·m, 2d = 0.097 N·m; margin 10.
            (
                VehicleModel::qdrone(),
                thrust_torque(11.0, [0.0; 3]),
                vec![
                    thrust_torque(1e308, [0.0; 3]),
                    thrust_torque(-1.0, [0.0; 3]),
                    thrust_torque(205.0, [0.0; 3]),
                    thrust_torque(11.0, [0.0, 1e308, 0.0]),
                    thrust_torque(11.0, [-11.0, 0.0, 0.0]),
                    thrust_torque(11.0, [0.0, 0.0, 1.0]),
                ],
                vec![thrust_torque(204.0, [10.0, -8.0, 0.9])],
            ),
            // Bebop: any demand the autopilot can saturate, e.g. a formation
            // worker's at a formation switch; none too large to square.
            (
                VehicleModel::bebop2(),
                velocity([0.5, 0.0, 0.0], 0.0),
                vec![
                    velocity([1e308, 0.0, 0.0], 0.0),
                    velocity([0.0, 0.0, -1e308], 0.0),
                    velocity([0.0; 3], 1e200),
                    velocity([1e154, 1e154, 0.0], 0.0),
                ],
                vec![
                    velocity([-109.0, -28.4, -18.0], -3.5),
                    velocity([0.0, 112.0, -28.0], 4.0),
                    velocity([1e150, 0.0, -1e150], 0.0),
                ],
            ),
            // QBot 2e: 0.7 m/s, π rad/s, 35 mm wheels (20 rad/s); margin 10.
            (
                VehicleModel::qbot2e(),
                Command::Unicycle { v: 0.2, omega: 0.0 },
                vec![
                    Command::Unicycle {
                        v: -7.1,
                        omega: 0.0,
                    },
                    Command::Unicycle {
                        v: 0.0,
                        omega: 32.0,
                    },
                    Command::WheelRates {
                        right: 201.0,
                        left: 0.0,
                    },
                ],
                vec![
                    Command::Unicycle {
                        v: 6.9,
                        omega: -31.0,
                    },
                    Command::WheelRates {
                        right: -199.0,
                        left: 199.0,
                    },
                ],
            ),
        ];
        for (model, good, bad, edge) in cases {
            let mut v = Vehicle::new(model, Pose::default());
            v.apply_command(good).unwrap();
            for (i, cmd) in bad.iter().enumerate() {
                assert_eq!(
                    v.apply_command(*cmd),
                    Err(CommandRejected::OutOfEnvelope(cmd.kind())),
                    "{cmd:?}"
                );
                assert_eq!(v.held_command(), Some(&good));
                assert_eq!(v.rejected_commands(), i as u64 + 1);
            }
            // Inside the envelope, a demand beyond the actuators is held (and saturated).
            for cmd in edge {
                assert_eq!(v.apply_command(cmd), Ok(()), "{cmd:?}");
            }
            assert_eq!(v.rejected_commands(), bad.len() as u64);
        }
        assert_eq!(
            CommandRejected::OutOfEnvelope(CommandKind::ThrustTorque).to_string(),
            "ThrustTorque command is outside the vehicle's physical envelope"
        );
    }

    #[test]
    fn a_command_of_the_wrong_kind_is_rejected_and_counted() {
        let mut v = Vehicle::new(VehicleModel::bebop2(), Pose::default());
        let err = v
            .apply_command(Command::WheelRates {
                right: 1.0,
                left: 1.0,
            })
            .unwrap_err();
        assert_eq!(
            err,
            CommandRejected::WrongKind {
                model: "Bebop",
                got: CommandKind::WheelRates
            }
        );
        assert_eq!(
            err.to_string(),
            "WheelRates command sent to a Bebop vehicle"
        );
        assert_eq!(v.rejected_commands(), 1);
        let ok = Command::Velocity {
            linear: Vector3::zeros(),
            yaw_rate: 0.1,
        };
        assert_eq!(v.apply_command(ok), Ok(()));
        assert_eq!(v.rejected_commands(), 1);
    }

    #[test]
    fn ground_robots_spawn_on_the_floor() {
        let v = Vehicle::new(
            VehicleModel::pioneer3dx(),
            Pose {
                position: Vector3::new(1.0, 2.0, 3.0),
                yaw: 0.5,
            },
        );
        assert_eq!(v.state().position, Vector3::new(1.0, 2.0, 0.0));
        assert!(v.on_floor() && !v.model().is_aerial());
    }

    #[test]
    fn a_bebop_takes_a_normalised_input_within_its_range_only() {
        let mut v = Vehicle::new(VehicleModel::bebop2(), Pose::default());
        let input = |u: [f64; 4]| Command::Normalised {
            input: Vector4::from(u),
            hover: false,
        };
        assert_eq!(v.apply_command(input([1.0, -1.0, 0.5, -0.2])), Ok(()));
        assert_eq!(
            v.apply_command(input([0.0, 0.0, 1.01, 0.0])),
            Err(CommandRejected::OutOfEnvelope(CommandKind::Normalised))
        );
        assert_eq!(
            v.apply_command(input([f64::NAN, 0.0, 0.0, 0.0])),
            Err(CommandRejected::NonFinite(CommandKind::Normalised))
        );
        assert_eq!(v.rejected_commands(), 2);
        let Dynamics::Bebop(b) = &v.dynamics else {
            unreachable!()
        };
        assert_eq!(*b.input(), Vector4::new(1.0, -1.0, 0.5, -0.2));
    }
}
