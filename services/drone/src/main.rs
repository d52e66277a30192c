//! `drone`: the onboard computer of one drone. Each tick of the world's clock it
//! reads its motion-capture pose, runs the scenario's controller (from
//! `services/control`) — a fixed setpoint, or the mission server's orders under the
//! command-age gate and the datalink failsafe — under the pose-source failsafe
//! (hold when mocap goes silent, land blind when it stays silent) and publishes the
//! actuator command to its body in the world. A formation member
//! (`formation.rs`) and a Bebop on a ground station's link (`station.rs`) are
//! velocity-autopilot drones with loops of their own.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::landing::{BlindDescentConfig, GuardedPositionHold};
use control::mission_flight::{MissionFlight, MissionFlightConfig, MissionOrder, OrderKind};
use control::pose_estimator::Pose;
use control::position_controller::PositionControllerKind;
use control::position_hold::{Attitude, PositionHold, PositionHoldConfig, PositionTarget};
use control::reference::MovingTarget;
use ipc_schema::{
    AttitudeSample, MissionCommand, MissionCommandKind, MocapPose, ThrustTorqueCommand, services,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::{Control, PositionController, Scenario, VehicleModel};

#[derive(Parser)]
#[command(about = "A drone's onboard computer")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; this drone is the vehicle named like the process.
    #[arg(long)]
    scenario: PathBuf,
}

mod formation;
mod station;
mod tree_avoidance;

#[derive(Debug, thiserror::Error)]
enum DroneError {
    #[error("{0}")]
    Scenario(String),
    #[error(transparent)]
    ScenarioFile(#[from] scenario::ScenarioErrors),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error("controller: {0}")]
    Control(String),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl DroneError {
    /// A closure mapping an I/O error on `path` to [`DroneError::Io`].
    fn io(path: &std::path::Path) -> impl Fn(std::io::Error) -> Self + use<> {
        let path = path.to_owned();
        move |source| Self::Io {
            path: path.clone(),
            source,
        }
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| matches!(e, DroneError::Scenario(_) | DroneError::ScenarioFile(_)),
    )
}

/// What the onboard computer flies: a fixed setpoint, or the mission server's
/// orders.
enum Flight {
    /// A fixed setpoint, or one that oscillates (the position-control test).
    Hold(GuardedPositionHold, Option<MovingTarget>),
    Mission(MissionFlight),
}

/// The controller this vehicle's scenario entry asks for, under its failsafes.
fn controller(scenario: &Scenario, name: &str) -> Result<Flight, DroneError> {
    let vehicle = scenario.vehicle(name).ok_or_else(|| {
        DroneError::Scenario(format!("the scenario has no vehicle named {name:?}"))
    })?;
    if vehicle.model != VehicleModel::Qdrone {
        return Err(DroneError::Scenario(format!(
            "vehicle {name:?}: the drone process flies thrust/torque QDrones; {:?} has no controller yet",
            vehicle.model
        )));
    }
    let Some(control) = vehicle.control else {
        return Err(DroneError::Scenario(format!(
            "vehicle {name:?} has no [vehicles.control] table"
        )));
    };
    let mut config = PositionHoldConfig::default();
    let to_pid = |g: scenario::PidGains| control::pid::PidGains {
        kp: g.kp,
        ki: g.ki,
        kd: g.kd,
    };
    if let Some(gains) = control.gains() {
        if let Some(xy) = gains.xy {
            config.gains.horizontal = to_pid(xy);
        }
        if let Some(z) = gains.z {
            config.gains.vertical = to_pid(z);
        }
    }
    // The position controller (§3.6), the scenario's choice; by default the
    // cascade's PID on its reference model, whose bounded climb and descent
    // rates smooth a mission's takeoffs and landings.
    config.controller = match control {
        Control::PositionHold { controller, .. } | Control::Mission { controller, .. } => {
            match controller {
                PositionController::Cascade => PositionControllerKind::CascadePid,
                PositionController::Pid => PositionControllerKind::Pid,
                PositionController::Fuzzy => PositionControllerKind::Fuzzy,
                PositionController::FuzzyPrefilter => PositionControllerKind::FuzzyPrefilter,
            }
        }
        Control::Formation {} | Control::Station {} => {
            return Err(DroneError::Scenario(format!(
                "vehicle {name:?}: formation and station members are velocity-commanded (model = \"bebop\")"
            )));
        }
        Control::TreeAvoidance { .. } => {
            unreachable!("a tree-avoidance flight is dispatched before")
        }
    };
    let target = match control {
        Control::PositionHold {
            setpoint, yaw_deg, ..
        } => PositionTarget {
            position_m: Vector3::from(setpoint),
            yaw_rad: yaw_deg.to_radians(),
        },
        // On the floor where it stands until the first order.
        Control::Mission { .. }
        | Control::Formation {}
        | Control::Station {}
        | Control::TreeAvoidance { .. } => PositionTarget {
            position_m: Vector3::from(vehicle.initial.position),
            yaw_rad: vehicle.initial.yaw_deg.to_radians(),
        },
    };
    let hold = PositionHold::new(config, target).map_err(|e| DroneError::Control(e.to_string()))?;
    let failsafe = &vehicle.failsafe;
    let invalid = |e: control::failsafe::FailsafeConfigError| {
        DroneError::Scenario(format!("vehicle {name:?}: failsafe: {e}"))
    };
    let guarded = GuardedPositionHold::new(
        hold,
        failsafe.pose_source(),
        BlindDescentConfig {
            descent_rate_mps: failsafe.blind_descent_rate_mps,
            ..BlindDescentConfig::qdrone()
        },
    )
    .map_err(invalid)?;
    Ok(match control {
        Control::PositionHold {
            setpoint,
            yaw_deg,
            oscillation,
            ..
        } => Flight::Hold(
            guarded,
            oscillation.map(|o| o.moving_target(setpoint, yaw_deg)),
        ),
        Control::Mission { .. }
        | Control::Formation {}
        | Control::Station {}
        | Control::TreeAvoidance { .. } => Flight::Mission(
            MissionFlight::new(
                guarded,
                MissionFlightConfig {
                    datalink: failsafe.datalink(),
                    command_age: failsafe.command_age(),
                    touchdown_height_m: 0.05,
                },
            )
            .map_err(invalid)?,
        ),
    })
}

/// A mission server's order as the flight takes it.
fn order(command: &MissionCommand) -> MissionOrder {
    MissionOrder {
        kind: match command.kind.value() {
            MissionCommandKind::Hold => OrderKind::Hold,
            MissionCommandKind::Takeoff => OrderKind::Takeoff,
            MissionCommandKind::GotoWaypoint => OrderKind::Goto,
            MissionCommandKind::Land | MissionCommandKind::MissionEnd => OrderKind::Land,
        },
        target_m: Vector3::from(command.target),
        yaw_rad: command.target_yaw_rad,
        stamp_ns: command.header.stamp_ns,
    }
}

/// A mocap sample as the controller's pose; `None` when the body was not tracked.
fn tracked_pose(sample: &MocapPose) -> Option<Pose> {
    if !sample.valid.value() {
        return None;
    }
    let [w, x, y, z] = sample.pose.orientation;
    let orientation = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    Some(Pose::from_quaternion(
        Vector3::from(sample.pose.position),
        &orientation,
    ))
}

fn run(args: &Args) -> Result<ClockExit, DroneError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let name = &args.process.name;
    match scenario.vehicle(name) {
        Some(v) if matches!(v.control, Some(Control::Formation {})) => {
            return formation::run(&args.process, &scenario);
        }
        Some(v) if matches!(v.control, Some(Control::Station {})) => {
            return station::run(&args.process, &scenario, v);
        }
        Some(v) if matches!(v.control, Some(Control::TreeAvoidance { .. })) => {
            return tree_avoidance::run(&args.process, &scenario, v);
        }
        _ => {}
    }
    let mut flight = controller(&scenario, name)?;
    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut mocap = Subscriber::<MocapPose>::new(&ctx, &services::mocap(name))?;
    let mut imu = Subscriber::<AttitudeSample>::new(&ctx, &services::attitude(name))?;
    let mut orders = match flight {
        Flight::Mission(_) => Some(Subscriber::<MissionCommand>::new(
            &ctx,
            &services::mission_command(name),
        )?),
        Flight::Hold(..) => None,
    };
    let mut commands =
        Publisher::<ThrustTorqueCommand>::new(&ctx, &services::thrust_torque_command(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!("drone ready");
    let mut last_pose: Option<MocapPose> = None;
    let mut stale: BTreeMap<&'static str, u64> = BTreeMap::new();
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        let now = tick.sim_time_ns;
        let sim_time_s = now as f64 * 1e-9;
        // The latest sample of this tick, if mocap published one; otherwise the
        // estimator predicts across the gap.
        let fresh = mocap.latest(&ctx, now)?;
        let pose = fresh.as_ref().and_then(tracked_pose);
        if fresh.is_some() {
            last_pose = fresh;
        }
        let attitude = imu.latest(&ctx, now)?.map(|sample| {
            let [w, x, y, z] = sample.orientation;
            let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
            let (roll, pitch, yaw) = q.euler_angles();
            Attitude {
                roll_pitch_yaw_rad: Vector3::new(roll, pitch, yaw),
                body_rates_radps: Vector3::from(sample.body_rates),
            }
        });
        let dt_s = tick.tick_period_ns as f64 * 1e-9;
        let control = |e: control::InputError| DroneError::Control(e.to_string());
        let output = match &mut flight {
            Flight::Hold(hold, moving) => {
                if let Some(moving) = moving {
                    hold.set_target(moving.at(sim_time_s)).map_err(control)?;
                }
                let (output, changed) = hold
                    .update(now, pose.as_ref(), attitude.as_ref(), dt_s)
                    .map_err(control)?;
                if let Some(mode) = changed {
                    tracing::warn!(sim_time_s, ?mode, "pose-source failsafe");
                }
                output
            }
            Flight::Mission(mission) => {
                let orders = orders.as_mut().expect("a mission flight has its orders");
                while let Some(command) = orders.receive(&ctx, now)? {
                    if let Err(reason) = mission.offer(now, &order(&command)) {
                        *stale.entry(reason.name()).or_default() += 1;
                        tracing::debug!(sim_time_s, %reason, "order not acted upon");
                    }
                }
                let step = mission
                    .update(now, pose.as_ref(), attitude.as_ref(), dt_s)
                    .map_err(control)?;
                if let Some(mode) = step.datalink {
                    tracing::warn!(sim_time_s, ?mode, "datalink failsafe");
                }
                if let Some(mode) = step.pose {
                    tracing::warn!(sim_time_s, ?mode, "pose-source failsafe");
                }
                if step.motors_off {
                    tracing::info!(sim_time_s, cause = ?mission.landing(), "landed: motors off");
                }
                step.command
            }
        };
        let command = ThrustTorqueCommand {
            thrust_n: output.thrust_n,
            roll_torque_nm: output.roll_torque_nm,
            pitch_torque_nm: output.pitch_torque_nm,
            yaw_torque_nm: output.yaw_torque_nm,
            ..ThrustTorqueCommand::default()
        };
        commands.send(command, now)?;
        Ok(())
    })?;
    if let Some(last) = last_pose {
        tracing::info!(position = ?last.pose.position, "last mocap pose");
    }
    if orders.is_some() {
        tracing::info!(?stale, "mission orders not acted upon");
    }
    tracing::info!(mocap = ?mocap.counts(), "link accounting");
    Ok(exit)
}
