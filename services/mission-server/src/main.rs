//! `mission-server`: the ground station of uav-ugv-leader-follower §3.4 (Fig. 3.5).
//! Each tick of the world's clock it reads the motion-capture poses of the
//! scenario's `[mission]` leader (the drone) and follower (the UGV, optional), runs
//! `control::mission_server` — takeoff, waypoints released once the follower is
//! under the drone, landing at the workspace centre — and sends each vehicle its
//! current order at `order_rate_hz` (and at once when it changes): the drone's
//! command-age gate acts only on fresh orders, and its datalink failsafe holds, then
//! lands, when they stop. While the drone is not tracked the server sends nothing
//! (the paper cancels the drone's commander). Every mission event is logged with
//! its sim time and written to `RUN_DIR/mission/events.json` for the run's checks.
//! A restarted server reads that file and resumes the mission where the events left
//! it (`MissionServer::resume`), so a crash does not fly the mission again.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use control::mission_server::{
    Fix, LeaderOrder, MissionConfig, MissionEvent, MissionServer, Phase, Tracking,
};
use ipc_schema::{MissionCommand, MissionCommandKind, MocapPose, services};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Latest, Publisher};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::{Mission, Scenario};
use serde_json::{Value, json};

#[derive(Parser)]
#[command(
    about = "The mission server: waypoints for the leader, the leader's x-y for the follower"
)]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; its `[mission]` is flown.
    #[arg(long)]
    scenario: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum ServerError {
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
        |e| matches!(e, ServerError::Input(_) | ServerError::ScenarioFile(_)),
    )
}

/// A tracked body's fix; `None` when mocap marked the sample untracked.
fn fix(sample: &MocapPose) -> Option<Fix> {
    if !sample.valid.value() {
        return None;
    }
    let [w, x, y, z] = sample.pose.orientation;
    let (_, _, yaw_rad) =
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).euler_angles();
    Some(Fix {
        position_m: Vector3::from(sample.pose.position),
        yaw_rad,
        stamp_ns: sample.header.stamp_ns,
    })
}

fn leader_command(order: &LeaderOrder, yaw_rad: f64) -> MissionCommand {
    let (kind, waypoint_index) = match *order {
        LeaderOrder::Takeoff { .. } => (MissionCommandKind::Takeoff, 0),
        LeaderOrder::GotoWaypoint { index, .. } => (MissionCommandKind::GotoWaypoint, index),
        LeaderOrder::MissionEnd { .. } => (MissionCommandKind::MissionEnd, 0),
    };
    MissionCommand {
        kind: kind.into(),
        waypoint_index: u32::try_from(waypoint_index).unwrap_or(u32::MAX),
        target: order.target_m().into(),
        target_yaw_rad: yaw_rad,
        ..MissionCommand::default()
    }
}

/// Sim time in seconds; a division, so whole ticks print as such (6.1, not
/// 6.1000000000000005).
fn seconds(ns: u64) -> f64 {
    ns as f64 / 1e9
}

fn log_event(event: &MissionEvent) {
    let sim_time_s = seconds(event.t_ns());
    match *event {
        MissionEvent::TakeoffComplete { position_m: p, .. } => {
            tracing::info!(sim_time_s, x = p.x, y = p.y, z = p.z, "takeoff complete");
        }
        MissionEvent::WaypointReleased {
            index,
            follower_distance_m,
            ..
        } => {
            tracing::info!(sim_time_s, index, ?follower_distance_m, "waypoint released");
        }
        MissionEvent::WaypointReached {
            index,
            position_m: p,
            ..
        } => {
            tracing::info!(
                sim_time_s,
                index,
                x = p.x,
                y = p.y,
                z = p.z,
                "waypoint reached"
            );
        }
        MissionEvent::MissionEndReleased {
            follower_distance_m,
            ..
        } => {
            tracing::info!(sim_time_s, ?follower_distance_m, "mission end released");
        }
        MissionEvent::Landed { position_m: p, .. } => {
            tracing::info!(sim_time_s, x = p.x, y = p.y, z = p.z, "landed");
        }
        MissionEvent::Stalled {
            since_ns, phase, ..
        } => {
            let since_s = seconds(since_ns);
            tracing::warn!(sim_time_s, since_s, phase, "mission stalled: no progress");
        }
        MissionEvent::Skipped {
            to: Some(index), ..
        } => {
            tracing::warn!(sim_time_s, index, "stall policy: on to the next waypoint");
        }
        MissionEvent::Skipped { to: None, .. } => {
            tracing::warn!(sim_time_s, "stall policy: the mission ends, landing");
        }
    }
}

fn event_json(event: &MissionEvent) -> Value {
    let mut value = json!({
        "event": event.name(),
        "t_ns": event.t_ns(),
        "t_s": seconds(event.t_ns()),
    });
    let fields = match *event {
        MissionEvent::TakeoffComplete { position_m, .. }
        | MissionEvent::Landed { position_m, .. } => json!({ "position": position_m.as_slice() }),
        MissionEvent::WaypointReleased {
            index,
            follower_distance_m,
            ..
        } => json!({ "index": index, "follower_distance_m": follower_distance_m }),
        MissionEvent::WaypointReached {
            index, position_m, ..
        } => json!({ "index": index, "position": position_m.as_slice() }),
        MissionEvent::MissionEndReleased {
            follower_distance_m,
            ..
        } => json!({ "follower_distance_m": follower_distance_m }),
        MissionEvent::Stalled {
            since_ns, phase, ..
        } => json!({ "since_s": seconds(since_ns), "phase": phase }),
        MissionEvent::Skipped { to, .. } => json!({ "to": to }),
    };
    if let (Some(out), Value::Object(extra)) = (value.as_object_mut(), fields) {
        out.extend(extra);
    }
    value
}

/// The phase as the event file names it, with its waypoint.
fn phase_json(phase: Phase) -> (&'static str, Option<usize>) {
    match phase {
        Phase::WaitingForLeader => ("waiting_for_leader", None),
        Phase::Takeoff {
            complete: false, ..
        } => ("taking_off", None),
        Phase::Takeoff { complete: true, .. } => ("hovering_for_follower", None),
        Phase::Waypoint {
            index,
            reached: false,
        } => ("to_waypoint", Some(index)),
        Phase::Waypoint {
            index,
            reached: true,
        } => ("at_waypoint", Some(index)),
        Phase::MissionEnd { landed: false } => ("landing", None),
        Phase::MissionEnd { landed: true } => ("landed", None),
    }
}

/// The inverse of [`event_json`]; `None` for anything else.
fn event_from_json(value: &Value) -> Option<MissionEvent> {
    let t_ns = value["t_ns"].as_u64()?;
    let index = || {
        value["index"]
            .as_u64()
            .and_then(|i| usize::try_from(i).ok())
    };
    let position = || {
        let p = value["position"].as_array()?;
        let xyz: Vec<f64> = p.iter().filter_map(Value::as_f64).collect();
        (xyz.len() == 3).then(|| Vector3::new(xyz[0], xyz[1], xyz[2]))
    };
    let follower_distance_m = value["follower_distance_m"].as_f64();
    Some(match value["event"].as_str()? {
        "takeoff_complete" => MissionEvent::TakeoffComplete {
            t_ns,
            position_m: position()?,
        },
        "waypoint_released" => MissionEvent::WaypointReleased {
            index: index()?,
            t_ns,
            follower_distance_m,
        },
        "waypoint_reached" => MissionEvent::WaypointReached {
            index: index()?,
            t_ns,
            position_m: position()?,
        },
        "mission_end_released" => MissionEvent::MissionEndReleased {
            t_ns,
            follower_distance_m,
        },
        "landed" => MissionEvent::Landed {
            t_ns,
            position_m: position()?,
        },
        "stalled" => MissionEvent::Stalled {
            t_ns,
            since_ns: (value["since_s"].as_f64()? * 1e9).round() as u64,
            phase: Phase::NAMES
                .into_iter()
                .find(|name| value["phase"] == *name)?,
        },
        "skipped" => MissionEvent::Skipped {
            t_ns,
            to: match &value["to"] {
                Value::Null => None,
                to => Some(usize::try_from(to.as_u64()?).ok()?),
            },
        },
        _ => return None,
    })
}

/// The server a restarted incarnation goes on with: the mission as the previous
/// incarnation's event file left it. A file that cannot be read or does not make
/// sense is named and the mission starts over (as the first incarnation did).
fn resumed(path: &Path, config: MissionConfig) -> Result<MissionServer, ServerError> {
    let events = std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|text| serde_json::from_str::<Value>(&text).map_err(|e| e.to_string()))
        .and_then(|file| {
            file["events"]
                .as_array()
                .ok_or("no `events` array".to_owned())?
                .iter()
                .map(|v| event_from_json(v).ok_or(format!("not a mission event: {v}")))
                .collect::<Result<Vec<_>, _>>()
        });
    let server = events.and_then(|events| {
        MissionServer::resume(config.clone(), &events).map_err(|e| e.to_string())
    });
    match server {
        Ok(server) => {
            tracing::info!(
                events = server.events().len(),
                phase = phase_json(server.phase()).0,
                "mission resumed from {}",
                path.display()
            );
            Ok(server)
        }
        Err(why) => {
            tracing::warn!("{}: {why}: the mission starts over", path.display());
            MissionServer::new(config).map_err(|e| ServerError::Input(format!("[mission]: {e}")))
        }
    }
}

/// What the event file records besides the events.
struct Report<'a> {
    mission: &'a Mission,
    incarnation: u32,
    leader_losses: u64,
    ticks_without_leader: u64,
}

/// Writes `RUN_DIR/mission/events.json` (through a temporary file, so a reader
/// never sees half of it).
fn write_events(
    run_dir: &Path,
    report: &Report<'_>,
    server: &MissionServer,
) -> Result<(), ServerError> {
    let dir = run_dir.join("mission");
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| ServerError::Io { path, source }
    };
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let mission = report.mission;
    let (phase, waypoint_index) = phase_json(server.phase());
    let value = json!({
        "leader": mission.leader,
        "follower": mission.follower,
        "waypoints": mission.waypoints,
        "takeoff_altitude_m": mission.takeoff_altitude_m,
        "waypoint_tolerance_m": mission.waypoint_tolerance_m,
        "release_distance_m": mission.release_distance_m,
        "landing": mission.landing,
        "incarnation": report.incarnation,
        "phase": phase,
        "waypoint_index": waypoint_index,
        "leader_losses": report.leader_losses,
        "ticks_without_leader": report.ticks_without_leader,
        "events": server.events().iter().map(event_json).collect::<Vec<_>>(),
    });
    let path = dir.join("events.json");
    let tmp = dir.join("events.json.tmp");
    let text = serde_json::to_string_pretty(&value).expect("JSON values serialize");
    std::fs::write(&tmp, text + "\n").map_err(io(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io(&path))
}

fn run(args: &Args) -> Result<ClockExit, ServerError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let Some(mission) = scenario.mission.as_ref() else {
        return Err(ServerError::Input(format!(
            "{}: the scenario has no [mission] to serve",
            args.scenario.display()
        )));
    };
    let events_path = args.process.run_dir.join("mission").join("events.json");
    let mut server = if args.process.incarnation > 0 {
        resumed(&events_path, mission.server_config())?
    } else {
        MissionServer::new(mission.server_config())
            .map_err(|e| ServerError::Input(format!("[mission]: {e}")))?
    };
    let period_ns = (1e9 / mission.order_rate_hz).round().max(1.0) as u64;
    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut leader = Latest::new(&ctx, &services::mocap(&mission.leader))?;
    let mut follower = match &mission.follower {
        Some(name) => Some((
            Latest::new(&ctx, &services::mocap(name))?,
            Publisher::<MissionCommand>::new(&ctx, &services::mission_command(name))?,
        )),
        None => None,
    };
    let mut leader_orders =
        Publisher::<MissionCommand>::new(&ctx, &services::mission_command(&mission.leader))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(
        leader = mission.leader,
        follower = ?mission.follower,
        waypoints = mission.waypoints.len(),
        "mission server ready"
    );
    let mut report = Report {
        mission,
        incarnation: ctx.incarnation,
        leader_losses: 0,
        ticks_without_leader: 0,
    };
    let run_dir = args.process.run_dir.clone();
    write_events(&run_dir, &report, &server)?;
    let mut next_send_ns = 0;
    let mut sent_leader: Option<LeaderOrder> = None;
    let exit = participant.run(&ctx, |tick| -> Result<(), ServerError> {
        let now = tick.sim_time_ns;
        let sim_time_s = seconds(now);
        let leader_fix = leader.poll(&ctx, now)?.and_then(fix);
        let follower_fix = match &mut follower {
            Some((tracker, _)) => tracker.poll(&ctx, now)?.and_then(fix),
            None => None,
        };
        let step = server.update(now, leader_fix.as_ref(), follower_fix.as_ref());
        match step.tracking {
            Some(Tracking::Lost) => {
                report.leader_losses += 1;
                tracing::warn!(sim_time_s, "leader not tracked: orders stopped");
            }
            Some(Tracking::Regained) => {
                tracing::warn!(sim_time_s, "leader tracked again: orders resumed");
            }
            None => {}
        }
        if step.leader.is_none() && server.phase() != Phase::WaitingForLeader {
            report.ticks_without_leader += 1;
        }
        for event in &server.events()[step.new_events.clone()] {
            log_event(event);
        }
        if !step.new_events.is_empty() {
            write_events(&run_dir, &report, &server)?;
        }
        // The current orders at the order rate, and a changed one at once.
        if now < next_send_ns && step.leader == sent_leader {
            return Ok(());
        }
        next_send_ns = now + period_ns;
        if let Some(order) = &step.leader {
            leader_orders.send(leader_command(order, step.leader_yaw_rad), now)?;
        }
        sent_leader = step.leader;
        if let Some((_, orders)) = &mut follower {
            let command = match (step.follower, server.phase()) {
                (Some(order), _) => Some(MissionCommand {
                    kind: MissionCommandKind::GotoWaypoint.into(),
                    waypoint_index: u32::try_from(order.waypoint_index).unwrap_or(u32::MAX),
                    target: [order.target_m.x, order.target_m.y, 0.0],
                    ..MissionCommand::default()
                }),
                // The mission is over: the follower stops where it is at once, so the
                // drone lands at the centre clear of it (its stale-order stop would
                // keep it following for its timeout).
                (None, Phase::MissionEnd { .. }) => Some(MissionCommand {
                    kind: MissionCommandKind::MissionEnd.into(),
                    ..MissionCommand::default()
                }),
                (None, _) => None,
            };
            if let Some(command) = command {
                orders.send(command, now)?;
            }
        }
        Ok(())
    })?;
    write_events(&run_dir, &report, &server)?;
    let (phase, waypoint_index) = phase_json(server.phase());
    tracing::info!(
        phase,
        ?waypoint_index,
        events = server.events().len(),
        leader_losses = report.leader_losses,
        ticks_without_leader = report.ticks_without_leader,
        "mission server stopped"
    );
    tracing::info!(leader_mocap = ?leader.counts(), "link accounting");
    Ok(exit)
}
