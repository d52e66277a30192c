//! `ground-station`: the ground station of ugv-uav-path-following-landing, the
//! paper's Matlab controller (Fig. 4, Fig. 5). Every control period (§IV-E: 0.1 s
//! of sim time) it takes the newest motion-capture poses of the scenario's
//! `[path_following]` UGV and UAV (over the lab's Wi-Fi), runs one step of
//! `control::path_following::station` — path following, the virtual-structure
//! formation controller, the UAV's yaw controller and dynamic compensation, the
//! mission's navigate/land steps — and sends the UGV its control point's
//! velocity reference and the UAV its autopilot's normalised input, both over
//! the Wi-Fi. While either vehicle is untracked it sends nothing (the vehicles'
//! link failsafes hold them).
//!
//! It writes what the run's checks and plots read to `RUN_DIR/path-following/`:
//! `station.csv`, one row per control period (formation variables, their desired
//! values and errors, the path point, V_d, V_e, ψ̇₁, the commands), and
//! `events.json`, the mission's events with their sim times. A restarted station
//! reads them back and goes on in the step they left (`Station::resume`),
//! appending to both files.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::path_following::station::{Command, Event, Observation, Station};
use ipc_schema::{AutopilotInput, CommandFrame, MocapPose, VelocityCommand, services};
use nalgebra::{Quaternion, UnitQuaternion, Vector2, Vector3};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Latest, Publisher};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::Scenario;
use serde_json::{Value, json};

#[derive(Parser)]
#[command(about = "The ground station: both vehicles' mocap in, the formation's commands out")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; its `[path_following]` is flown.
    #[arg(long)]
    scenario: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum StationError {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    ScenarioFile(#[from] scenario::ScenarioErrors),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| matches!(e, StationError::Input(_) | StationError::ScenarioFile(_)),
    )
}

/// A tracked body's position and heading.
struct Fix {
    position: Vector3<f64>,
    yaw: f64,
}

/// A tracked body's pose; `None` while it is untracked.
fn fix(sample: &MocapPose) -> Option<Fix> {
    sample.valid.value().then(|| {
        let [w, x, y, z] = sample.pose.orientation;
        let (_, _, yaw) =
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).euler_angles();
        Fix {
            position: Vector3::from(sample.pose.position),
            yaw,
        }
    })
}

/// An event of `events.json` back as the station's; `None` for another line
/// (a restart's mark, or one this station does not know).
fn event_from_json(value: &Value) -> Option<Event> {
    let t_s = value["t_s"].as_f64()?;
    Some(match value["event"].as_str()? {
        "step_started" => Event::StepStarted {
            step: usize::try_from(value["step"].as_u64()?).ok()?,
            t_s,
        },
        "touchdown_started" => Event::TouchdownStarted { t_s },
        "landed" => Event::Landed { t_s },
        "took_off" => Event::TookOff { t_s },
        _ => return None,
    })
}

fn event_json(event: &Event) -> Value {
    match *event {
        Event::StepStarted { step, t_s } => {
            json!({"event": "step_started", "step": step, "t_s": t_s})
        }
        Event::TouchdownStarted { t_s } => json!({"event": "touchdown_started", "t_s": t_s}),
        Event::Landed { t_s } => json!({"event": "landed", "t_s": t_s}),
        Event::TookOff { t_s } => json!({"event": "took_off", "t_s": t_s}),
    }
}

const CSV_HEADER: &str = "t_s,step,phase,x_f,y_f,z_f,rho_f,alpha_f,beta_f,\
x_fd,y_fd,z_fd,rho_fd,alpha_fd,beta_fd,\
x_err,y_err,z_err,rho_err,alpha_err,beta_err,\
path_s,path_x,path_y,path_deviation_m,v_d_mps,v_e_mps,ugv_yaw_rate_radps,\
ugv_ref_vx,ugv_ref_vy,u_vx,u_vy,u_z,u_psi,\
uav_ref_vx,uav_ref_vy,uav_ref_vz,uav_ref_wz,uav_vx,uav_vy,uav_vz,uav_wz";

fn csv_row(command: &Command) -> String {
    let s = &command.status;
    let mut row = format!("{},{},{}", s.t_s, s.step, s.phase.as_str());
    let columns =
        s.q.iter()
            .chain(s.q_desired.iter())
            .chain(s.q_error.iter())
            .chain([
                &s.path.s,
                &s.path.point.x,
                &s.path.point.y,
                &s.path.distance_m,
                &s.desired_speed_mps,
                &s.path_speed_mps,
                &s.ugv_yaw_rate_radps,
            ])
            .chain(command.ugv_reference.iter())
            .chain(command.uav_input.iter())
            .chain(s.uav_reference.iter())
            .chain(s.uav_velocity.iter());
    for value in columns {
        row.push(',');
        row.push_str(&value.to_string());
    }
    row
}

fn run(args: &Args) -> Result<ClockExit, StationError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let Some(mission) = scenario.path_following.as_ref() else {
        return Err(StationError::Input(format!(
            "{}: the scenario has no [path_following] to fly",
            args.scenario.display()
        )));
    };
    let period_ns = (mission.control_period_s * 1e9).round() as u64;
    let out_dir = args.process.run_dir.join("path-following");
    let io = |path: &PathBuf| {
        let path = path.clone();
        move |source| StationError::Io { path, source }
    };
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let csv_path = out_dir.join("station.csv");
    let events_path = out_dir.join("events.json");
    // A restarted station goes on where its predecessor's events left the
    // mission, appending to its log and its events.
    let (mut events, mut csv) = if args.process.incarnation > 0 {
        let text = std::fs::read_to_string(&events_path).map_err(io(&events_path))?;
        let log: Value = serde_json::from_str(&text)
            .map_err(|e| StationError::Input(format!("{}: {e}", events_path.display())))?;
        let mut events = log["events"].as_array().cloned().unwrap_or_default();
        events.push(json!({"event": "restarted", "incarnation": args.process.incarnation}));
        let csv = std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(io(&csv_path))?;
        (events, BufWriter::new(csv))
    } else {
        let mut csv = BufWriter::new(File::create(&csv_path).map_err(io(&csv_path))?);
        writeln!(csv, "{CSV_HEADER}").map_err(io(&csv_path))?;
        (Vec::new(), csv)
    };
    let past: Vec<Event> = events.iter().filter_map(event_from_json).collect();
    let mut station = Station::resume(mission.station_config(), &past)
        .map_err(|e| StationError::Input(format!("[path_following]: {e}")))?;

    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut ugv = Latest::new(&ctx, &services::mocap(&mission.ugv))?;
    let mut uav = Latest::new(&ctx, &services::mocap(&mission.uav))?;
    let mut ugv_references =
        Publisher::<VelocityCommand>::new(&ctx, &services::station_reference(&mission.ugv))?;
    let mut uav_inputs =
        Publisher::<AutopilotInput>::new(&ctx, &services::station_input(&mission.uav))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(
        ugv = mission.ugv,
        uav = mission.uav,
        steps = mission.steps.len(),
        "ground station ready"
    );
    let mut untracked_periods = 0u64;
    let exit = participant.run(&ctx, |tick| -> Result<(), StationError> {
        let now = tick.sim_time_ns;
        let ugv_fix = ugv.poll(&ctx, now)?.and_then(fix);
        let uav_fix = uav.poll(&ctx, now)?.and_then(fix);
        if !now.is_multiple_of(period_ns) {
            return Ok(());
        }
        let (Some(ugv_fix), Some(uav_fix)) = (ugv_fix, uav_fix) else {
            untracked_periods += 1;
            return Ok(());
        };
        let observation = Observation {
            t_s: now as f64 / 1e9,
            ugv_position: Vector2::new(ugv_fix.position.x, ugv_fix.position.y),
            ugv_yaw: ugv_fix.yaw,
            uav_position: uav_fix.position,
            uav_yaw: uav_fix.yaw,
        };
        let command = station.step(&observation).map_err(|e| {
            StationError::Input(format!("station step at {} s: {e}", observation.t_s))
        })?;
        ugv_references.send(
            VelocityCommand {
                frame: CommandFrame::Body.into(),
                vx: command.ugv_reference.x,
                vy: command.ugv_reference.y,
                ..VelocityCommand::default()
            },
            now,
        )?;
        let u = command.uav_input;
        uav_inputs.send(
            AutopilotInput {
                forward: u[0],
                left: u[1],
                up: u[2],
                yaw: u[3],
                hover: command.uav_hover.into(),
                ..AutopilotInput::default()
            },
            now,
        )?;
        writeln!(csv, "{}", csv_row(&command)).map_err(io(&csv_path))?;
        let before = events.len();
        for event in station.drain_events() {
            tracing::info!(sim_time_s = observation.t_s, ?event, "mission event");
            events.push(event_json(&event));
        }
        if events.len() > before {
            write_events(&events_path, &events).map_err(io(&events_path))?;
        }
        Ok(())
    })?;
    csv.flush().map_err(io(&csv_path))?;
    write_events(&events_path, &events).map_err(io(&events_path))?;
    tracing::info!(
        phase = station.phase().as_str(),
        untracked_periods,
        ugv_mocap = ?ugv.counts(),
        uav_mocap = ?uav.counts(),
        "ground station stopped"
    );
    Ok(exit)
}

/// Rewrites the events file whole, through a temporary file, so a reader never
/// sees half of it.
fn write_events(path: &std::path::Path, events: &[Value]) -> std::io::Result<()> {
    let tmp = path.with_extension("json.tmp");
    std::fs::write(
        &tmp,
        serde_json::to_vec_pretty(&json!({ "events": events }))?,
    )?;
    std::fs::rename(&tmp, path)
}
