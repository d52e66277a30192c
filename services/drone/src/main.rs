//! `drone`: the onboard computer of one drone. Each tick of the world's clock it
//! reads its motion-capture pose, runs the scenario's controller (from
//! `services/control`) under the pose-source failsafe (hold when mocap goes
//! silent, land blind when it stays silent) and publishes the actuator command to
//! its body in the world.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::failsafe::PoseSourceFailsafeConfig;
use control::landing::{BlindDescentConfig, GuardedPositionHold};
use control::pose_estimator::Pose;
use control::position_hold::{Attitude, PositionHold, PositionHoldConfig, PositionTarget};
use ipc_schema::{AttitudeSample, MocapPose, ThrustTorqueCommand, services};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::{Control, Scenario, VehicleModel};

#[derive(Parser)]
#[command(about = "A drone's onboard computer")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; this drone is the vehicle named like the process.
    #[arg(long)]
    scenario: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum DroneError {
    #[error("{0}")]
    Scenario(String),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error("controller: {0}")]
    Control(String),
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| matches!(e, DroneError::Scenario(_)),
    )
}

/// The position-hold controller this vehicle's scenario entry asks for, under its
/// pose-source failsafe.
fn controller(scenario: &Scenario, name: &str) -> Result<GuardedPositionHold, DroneError> {
    let vehicle = scenario.vehicle(name).ok_or_else(|| {
        DroneError::Scenario(format!("the scenario has no vehicle named {name:?}"))
    })?;
    if vehicle.model != VehicleModel::Qdrone {
        return Err(DroneError::Scenario(format!(
            "vehicle {name:?}: the drone process flies thrust/torque QDrones; {:?} has no controller yet",
            vehicle.model
        )));
    }
    let Some(Control::PositionHold {
        setpoint,
        yaw_deg,
        gains,
    }) = vehicle.control
    else {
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
    if let Some(gains) = gains {
        if let Some(xy) = gains.xy {
            config.gains.horizontal = to_pid(xy);
        }
        if let Some(z) = gains.z {
            config.gains.vertical = to_pid(z);
        }
    }
    let target = PositionTarget {
        position_m: Vector3::from(setpoint),
        yaw_rad: yaw_deg.to_radians(),
    };
    let hold = PositionHold::new(config, target).map_err(|e| DroneError::Control(e.to_string()))?;
    let failsafe = PoseSourceFailsafeConfig {
        pose_timeout_s: vehicle.failsafe.pose_timeout_s,
        estimate_hold_s: vehicle.failsafe.estimate_hold_s,
    };
    let descent = BlindDescentConfig {
        descent_rate_mps: vehicle.failsafe.blind_descent_rate_mps,
        ..BlindDescentConfig::qdrone()
    };
    GuardedPositionHold::new(hold, failsafe, descent)
        .map_err(|e| DroneError::Scenario(format!("vehicle {name:?}: failsafe: {e}")))
}

/// A mocap sample as the controller's pose; `None` when the body was not tracked.
fn tracked_pose(sample: &MocapPose) -> Option<Pose> {
    if !sample.valid {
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
    let scenario =
        Scenario::from_path(&args.scenario).map_err(|e| DroneError::Scenario(e.to_string()))?;
    let name = &args.process.name;
    let mut flight = controller(&scenario, name)?;
    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut mocap = Subscriber::<MocapPose>::new(&ctx, &services::mocap(name))?;
    let mut imu = Subscriber::<AttitudeSample>::new(&ctx, &services::attitude(name))?;
    let mut commands =
        Publisher::<ThrustTorqueCommand>::new(&ctx, &services::thrust_torque_command(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(target = ?flight.hold().target(), "drone ready");
    let mut last_pose: Option<MocapPose> = None;
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        // The latest sample of this tick, if mocap published one; otherwise the
        // estimator predicts across the gap.
        let fresh = mocap.latest(&ctx, tick.sim_time_ns)?;
        let pose = fresh.as_ref().and_then(tracked_pose);
        if fresh.is_some() {
            last_pose = fresh;
        }
        let attitude = imu.latest(&ctx, tick.sim_time_ns)?.map(|sample| {
            let [w, x, y, z] = sample.orientation;
            let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
            let (roll, pitch, yaw) = q.euler_angles();
            Attitude {
                roll_pitch_yaw_rad: Vector3::new(roll, pitch, yaw),
                body_rates_radps: Vector3::from(sample.body_rates),
            }
        });
        let dt_s = tick.tick_period_ns as f64 * 1e-9;
        let (output, changed) = flight
            .update(tick.sim_time_ns, pose.as_ref(), attitude.as_ref(), dt_s)
            .map_err(|e| DroneError::Control(e.to_string()))?;
        if let Some(mode) = changed {
            tracing::warn!(
                sim_time_s = tick.sim_time_ns as f64 * 1e-9,
                ?mode,
                "pose-source failsafe"
            );
        }
        let command = ThrustTorqueCommand {
            thrust_n: output.thrust_n,
            roll_torque_nm: output.roll_torque_nm,
            pitch_torque_nm: output.pitch_torque_nm,
            yaw_torque_nm: output.yaw_torque_nm,
            ..ThrustTorqueCommand::default()
        };
        commands.send(command, tick.sim_time_ns)?;
        Ok(())
    })?;
    if let Some(last) = last_pose {
        tracing::info!(position = ?last.pose.position, "last mocap pose");
    }
    tracing::info!(mocap = ?mocap.counts(), "link accounting");
    Ok(exit)
}
