//! The X550's Pixhawk (lidar-tree-avoidance-sdnlc §3–6): each control period it
//! reads the GPS fix, the barometer and the IMU of its body in the world and the
//! laps its companion board wrote to the serial port, runs one step of
//! `control::tree_flight` (estimate, take-off, line / repulsion / arc planner,
//! SDNLC) and sends the thrust and torques to the motors.
//!
//! It writes what the run's checks and plots read to `RUN_DIR/tree-avoidance/`:
//! `<vehicle>.csv`, one row per control period (phase, planner mode, reference,
//! estimate, last GPS fix, command), and `<vehicle>-events.json`: the planner's
//! events, the phase changes and every lap read (sent and read times, bytes,
//! points, trunks).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use control::lidar_avoidance::planner::Event;
use control::tree_flight::{Imu, Inputs, Phase, Step, TreeFlight};
use ipc_schema::{
    AttitudeSample, BarometerSample, PositionEstimate, SerialChunk, ThrustTorqueCommand, services,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext};
use scenario::{Scenario, Vehicle};
use serde_json::{Value, json};

use crate::DroneError;

const CSV_HEADER: &str = "t_s,phase,mode,ref_x,ref_y,ref_z,ref_vx,ref_vy,ref_vz,\
est_x,est_y,est_z,est_vx,est_vy,est_vz,gps_x,gps_y,gps_z,\
thrust_n,torque_x,torque_y,torque_z";

fn csv_row(t_s: f64, step: &Step, gps: Option<Vector3<f64>>) -> String {
    let mut row = format!(
        "{t_s},{},{}",
        step.phase.as_str(),
        step.mode.map_or("", |m| m.as_str())
    );
    let blank = [f64::NAN; 3];
    let reference = step.reference.as_ref();
    let (position, velocity) = step
        .estimate
        .map_or((blank, blank), |(p, v)| (p.into(), v.into()));
    let values = reference
        .map_or(blank, |r| r.position_m.into())
        .into_iter()
        .chain(reference.map_or(blank, |r| r.velocity_mps.into()))
        .chain(position)
        .chain(velocity)
        .chain(gps.map_or(blank, Into::into))
        .chain([step.thrust_n])
        .chain(step.torque_nm.iter().copied());
    for value in values {
        row.push(',');
        if value.is_finite() {
            row.push_str(&value.to_string());
        }
    }
    row
}

fn event_json(event: &Event) -> Value {
    let xy = |v: &nalgebra::Vector2<f64>| [v.x, v.y];
    match event {
        Event::Repulsion {
            t_s,
            obstacle_world,
            radius_m,
            target,
        } => json!({"event": "repulsion", "t_s": t_s, "obstacle": xy(obstacle_world),
                    "radius_m": radius_m, "target": xy(target)}),
        Event::EvasionStarted {
            t_s,
            centre,
            radius_m,
            counter_clockwise,
            end,
        } => json!({"event": "evasion_started", "t_s": t_s, "centre": xy(centre),
                    "radius_m": radius_m, "counter_clockwise": counter_clockwise, "end": xy(end)}),
        Event::EvasionEnded {
            t_s,
            position,
            completed,
        } => json!({"event": "evasion_ended", "t_s": t_s, "position": xy(position),
                    "completed": completed}),
        Event::Blocked { t_s, position } => {
            json!({"event": "blocked", "t_s": t_s, "position": xy(position)})
        }
        Event::Arrived { t_s } => json!({"event": "arrived", "t_s": t_s}),
    }
}

fn imu(sample: &AttitudeSample) -> Imu {
    let [w, x, y, z] = sample.orientation;
    let (roll, pitch, yaw) =
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).euler_angles();
    Imu {
        roll_pitch_yaw_rad: Vector3::new(roll, pitch, yaw),
        body_rates_radps: Vector3::from(sample.body_rates),
        specific_force_mps2: Vector3::from(sample.specific_force),
    }
}

/// Flies the vehicle named like the process.
pub fn run(
    args: &ProcessArgs,
    scenario: &Scenario,
    vehicle: &Vehicle,
) -> Result<ClockExit, DroneError> {
    let name = &args.name;
    let period_s = 1.0 / f64::from(scenario.world.tick_hz);
    let config = vehicle
        .tree_flight(period_s)
        .expect("dispatched on kind = \"tree-avoidance\"");
    let mut flight = TreeFlight::new(config)
        .map_err(|e| DroneError::Scenario(format!("vehicle {name:?}: control: {e}")))?;
    let port = vehicle
        .companion
        .as_ref()
        .map(|c| c.port.clone())
        .ok_or_else(|| DroneError::Scenario(format!("vehicle {name:?} has no companion")))?;

    let out_dir = args.run_dir.join("tree-avoidance");
    let io = DroneError::io;
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let csv_path = out_dir.join(format!("{name}.csv"));
    let events_path: PathBuf = out_dir.join(format!("{name}-events.json"));
    let mut csv = BufWriter::new(File::create(&csv_path).map_err(io(&csv_path))?);
    writeln!(csv, "{CSV_HEADER}").map_err(io(&csv_path))?;
    let mut events: Vec<Value> = Vec::new();

    let mut ctx = ProcessContext::new(args)?;
    ctx.join_lab_network(scenario);
    let mut gps = Subscriber::<PositionEstimate>::new(&ctx, &services::position_estimate(name))?;
    let mut barometer = Subscriber::<BarometerSample>::new(&ctx, &services::barometer(name))?;
    let mut attitude = Subscriber::<AttitudeSample>::new(&ctx, &services::attitude(name))?;
    let mut serial = Subscriber::<SerialChunk>::new(&ctx, &services::serial(name, &port))?;
    let mut motors =
        Publisher::<ThrustTorqueCommand>::new(&ctx, &services::thrust_torque_command(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(port, "tree-avoidance autopilot ready");
    let mut last_fix: Option<Vector3<f64>> = None;
    let mut phase = Phase::Waiting;
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        let now = tick.sim_time_ns;
        let t_s = now as f64 * 1e-9;
        let fix = gps
            .latest(&ctx, now)?
            .filter(|fix| fix.valid.value())
            .map(|fix| Vector3::from(fix.position));
        if fix.is_some() {
            last_fix = fix;
        }
        let altitude_m = barometer.latest(&ctx, now)?.map(|b| b.altitude_m);
        let imu = attitude.latest(&ctx, now)?.as_ref().map(imu);
        // One lap a period at most: the port delivers a write only once the
        // previous one has been read.
        let lap = serial.receive(&ctx, now)?;
        let inputs = Inputs {
            gps: fix,
            altitude_m,
            imu,
            lap: lap.as_ref().map(SerialChunk::data),
        };
        let step = flight
            .step(t_s, &inputs)
            .map_err(|e| DroneError::Control(format!("at {t_s} s: {e}")))?;
        motors.send(
            ThrustTorqueCommand {
                thrust_n: step.thrust_n,
                roll_torque_nm: step.torque_nm.x,
                pitch_torque_nm: step.torque_nm.y,
                yaw_torque_nm: step.torque_nm.z,
                ..ThrustTorqueCommand::default()
            },
            now,
        )?;
        writeln!(csv, "{}", csv_row(t_s, &step, last_fix)).map_err(io(&csv_path))?;
        if step.phase != phase {
            phase = step.phase;
            tracing::info!(sim_time_s = t_s, phase = phase.as_str(), "phase");
            events.push(json!({"event": "phase", "t_s": t_s, "phase": phase.as_str()}));
        }
        if let (Some(chunk), Some(read)) = (&lap, &step.lap) {
            events.push(json!({
                "event": "lap",
                "t_s": t_s,
                "sent_s": chunk.header.stamp_ns as f64 * 1e-9,
                "dated_s": read.dated_s,
                "bytes": read.bytes,
                "points": read.frames.points,
                "corrupt": read.frames.corrupt,
                "complete": read.frames.complete,
                "obstacles": read.obstacles,
                "used": read.used,
            }));
        }
        for event in flight.drain_events() {
            tracing::info!(sim_time_s = t_s, event = event.name(), "planner");
            events.push(event_json(&event));
        }
        Ok(())
    })?;
    csv.flush().map_err(io(&csv_path))?;
    let text =
        serde_json::to_vec_pretty(&json!({ "events": events })).expect("a JSON value serialises");
    std::fs::write(&events_path, text).map_err(io(&events_path))?;
    tracing::info!(
        mode = flight.planner().mode().as_str(),
        repulsions = flight.planner().repulsions(),
        serial = ?serial.counts(),
        gps = ?gps.counts(),
        "tree-avoidance autopilot stopped"
    );
    Ok(exit)
}
