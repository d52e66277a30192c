//! `sim-world`: the world process. It owns the truth — bodies, obstacles, wind,
//! sensors and the clock. Each tick it applies the vehicles' latest commands, advances
//! the physics to the tick's time, publishes every sensor sample that is due, the
//! contacts and the ground truth, then publishes the tick and (in lockstep) waits for
//! every participant's acknowledgement. At the end (duration or SIGTERM) it writes
//! `RUN_DIR/world/final_state.json`; the trajectory of every tick is in
//! `RUN_DIR/world/truth.csv`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use ipc_schema::{
    AttitudeSample, AutopilotInput, BarometerSample, BatteryState, ClockMode, CloudHeader,
    ContactEvent, ContactPhase, EstimateSource, FixedName, LaserReturn, LaserScan, MocapPose, Pose,
    PositionEstimate, ThrustTorqueCommand, TruthState, UltrasonicRanges, UltrasonicReturn,
    VelocityCommand, services,
};
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector4};
use runtime::clock::{ClockDriver, ClockExit, ClockPlan};
use runtime::ports::{CloudPublisher, Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::{ProcessFaultKind, Scenario};
use serde_json::json;
use sim_world::sensors::imu::Accelerometer;
use sim_world::sensors::mocap::MocapReading;
use sim_world::sensors::ultrasonic::RangeStatus;
use sim_world::suite::{Reading, SensorSuite, body_pose};
use sim_world::vehicles::{Command, VehicleModel};
use sim_world::world::{ContactBody, ContactTally, VehicleId, World};

#[derive(Parser)]
#[command(about = "The fleetlab world: physics, sensors and the sim clock")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file.
    #[arg(long)]
    scenario: PathBuf,
    /// Processes whose acknowledgement each lockstep tick waits for.
    #[arg(long, value_delimiter = ',')]
    participants: Vec<String>,
    /// Participants that only read the run: each tick waits for their
    /// acknowledgement of the tick before.
    #[arg(long, value_delimiter = ',')]
    observers: Vec<String>,
    /// Clock mode, overriding the scenario's.
    #[arg(long, value_parser = ["lockstep", "realtime"])]
    mode: Option<String>,
    /// Sim seconds to run, overriding the scenario's duration.
    #[arg(long)]
    duration: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
enum WorldError {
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
        |e| matches!(e, WorldError::Input(_) | WorldError::ScenarioFile(_)),
    )
}

/// A vehicle's command input, by the kind its model takes.
enum CommandInput {
    ThrustTorque(Subscriber<ThrustTorqueCommand>),
    Velocity(Subscriber<VelocityCommand>, bool),
    /// A Bebop flown on a ground station's normalised inputs (`kind = "station"`).
    Autopilot(Subscriber<AutopilotInput>),
}

/// What the world publishes and reads for one vehicle.
struct VehiclePorts {
    id: VehicleId,
    name: FixedName,
    label: String,
    suite: SensorSuite,
    command: CommandInput,
    truth: Publisher<TruthState>,
    /// The onboard IMU of a thrust/torque drone (its stabilizer's attitude source).
    attitude: Option<(Publisher<AttitudeSample>, Accelerometer)>,
    mocap: Option<Publisher<MocapPose>>,
    position: Option<Publisher<PositionEstimate>>,
    barometer: Option<Publisher<BarometerSample>>,
    scan: Option<Publisher<LaserScan>>,
    ultrasonic: Option<Publisher<UltrasonicRanges>>,
    battery: Option<Publisher<BatteryState>>,
    cloud: Option<(CloudPublisher, u32, u32)>,
    rejected_logged: u64,
    /// Contacts this vehicle took part in (begun).
    contacts: ContactTally,
    /// Whether it was outside the world bounds at the last tick.
    outside: bool,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> WorldError + '_ {
    move |source| WorldError::Io {
        path: path.to_owned(),
        source,
    }
}

fn to_pose(isometry: &Isometry3<f64>) -> Pose {
    let q = isometry.rotation.quaternion();
    Pose {
        position: isometry.translation.vector.into(),
        orientation: [q.w, q.i, q.j, q.k],
    }
}

impl VehiclePorts {
    fn open(
        ctx: &ProcessContext,
        world: &World,
        spec: &scenario::Vehicle,
        seed: u64,
    ) -> Result<Self, WorldError> {
        let name = spec.name.as_str();
        let id = world
            .vehicle_id(name)
            .expect("the world was built from the same scenario");
        let suite = SensorSuite::from_scenario(spec, id, seed)
            .map_err(|e| WorldError::Input(e.to_string()))?;
        let mut attitude = None;
        let command = match world.vehicle(id).map(|v| *v.model()) {
            Some(VehicleModel::QDrone(params)) => {
                attitude = Some((
                    Publisher::new(ctx, &services::attitude(name))?,
                    Accelerometer::new(params.gravity),
                ));
                CommandInput::ThrustTorque(Subscriber::new(
                    ctx,
                    &services::thrust_torque_command(name),
                )?)
            }
            Some(VehicleModel::Bebop(_))
                if matches!(spec.control, Some(scenario::Control::Station {})) =>
            {
                CommandInput::Autopilot(Subscriber::new(ctx, &services::autopilot_input(name))?)
            }
            Some(model) => CommandInput::Velocity(
                Subscriber::new(ctx, &services::velocity_command(name))?,
                model.is_aerial(),
            ),
            None => unreachable!("vehicle ids come from the world"),
        };
        let sensors = &spec.sensors;
        let cloud = match suite.depth_frame_points() {
            Some((width, height)) => Some((
                CloudPublisher::new(ctx, &services::depth_cloud(name), width * height)?,
                width as u32,
                height as u32,
            )),
            None => None,
        };
        Ok(Self {
            id,
            name: FixedName::new(name).ok_or_else(|| {
                WorldError::Input(format!("vehicle name {name:?} is longer than 31 bytes"))
            })?,
            label: name.to_owned(),
            command,
            truth: Publisher::new(ctx, &services::truth(name))?,
            attitude,
            mocap: sensors
                .mocap
                .map(|_| Publisher::new(ctx, &services::mocap(name)))
                .transpose()?,
            position: sensors
                .gps
                .map(|_| Publisher::new(ctx, &services::position_estimate(name)))
                .transpose()?,
            barometer: sensors
                .barometer
                .map(|_| Publisher::new(ctx, &services::barometer(name)))
                .transpose()?,
            scan: sensors
                .lidar
                .map(|_| Publisher::new(ctx, &services::laser_scan(name)))
                .transpose()?,
            ultrasonic: sensors
                .ultrasonic
                .map(|_| Publisher::new(ctx, &services::ultrasonic(name)))
                .transpose()?,
            battery: sensors
                .battery
                .map(|_| Publisher::new(ctx, &services::battery(name)))
                .transpose()?,
            cloud,
            suite,
            rejected_logged: 0,
            contacts: ContactTally::default(),
            outside: false,
        })
    }

    /// Applies the newest command received since the last tick. A rejected command
    /// (non-finite) is counted by the world, logged, and the last valid one stays held.
    fn apply_latest_command(
        &mut self,
        ctx: &ProcessContext,
        world: &mut World,
    ) -> Result<(), WorldError> {
        let now = world.now_ns();
        let command = match &mut self.command {
            CommandInput::ThrustTorque(sub) => {
                sub.latest(ctx, now)?.map(|c| Command::ThrustTorque {
                    thrust: c.thrust_n,
                    torque: Vector3::new(c.roll_torque_nm, c.pitch_torque_nm, c.yaw_torque_nm),
                })
            }
            CommandInput::Velocity(sub, aerial) => sub.latest(ctx, now)?.map(|c| {
                let linear = match c.frame.value() {
                    ipc_schema::CommandFrame::Body => Vector3::new(c.vx, c.vy, c.vz),
                    ipc_schema::CommandFrame::World => {
                        let yaw = world
                            .vehicle_state(self.id)
                            .map_or(0.0, |s| s.roll_pitch_yaw().2);
                        UnitQuaternion::from_euler_angles(0.0, 0.0, -yaw)
                            * Vector3::new(c.vx, c.vy, c.vz)
                    }
                };
                if *aerial {
                    Command::Velocity {
                        linear,
                        yaw_rate: c.yaw_rate,
                    }
                } else {
                    Command::Unicycle {
                        v: linear.x,
                        omega: c.yaw_rate,
                    }
                }
            }),
            CommandInput::Autopilot(sub) => sub.latest(ctx, now)?.map(|c| Command::Normalised {
                input: Vector4::new(c.forward, c.left, c.up, c.yaw),
                hover: c.hover.value(),
            }),
        };
        if let Some(command) = command
            && let Err(rejected) = world.apply_command(self.id, command)
        {
            let count = world.rejected_commands(self.id).unwrap_or(0);
            // The first rejection and then every hundredth, so a flood stays readable.
            if self.rejected_logged == 0 || count >= self.rejected_logged + 100 {
                tracing::warn!(vehicle = %self.label, count, "command rejected: {rejected}; keeping the last valid command");
                self.rejected_logged = count;
            }
        }
        Ok(())
    }

    /// Publishes the ground truth and every sensor sample due now.
    fn publish(&mut self, world: &mut World) -> Result<(), WorldError> {
        let now = world.now_ns();
        let Some(state) = world.vehicle_state(self.id) else {
            return Ok(());
        };
        let truth = TruthState {
            pose: to_pose(&body_pose(&state)),
            velocity: state.linear_velocity.into(),
            angular_velocity: state.angular_velocity.into(),
            rejected_commands: world.rejected_commands(self.id).unwrap_or(0),
            ..TruthState::default()
        };
        self.truth.send(truth, now)?;
        if let Some((attitude, accelerometer)) = &mut self.attitude {
            // The IMU's estimate is taken as exact: its errors are not modelled.
            let q = state.orientation.quaternion();
            let sample = AttitudeSample {
                orientation: [q.w, q.i, q.j, q.k],
                body_rates: state.angular_velocity.into(),
                specific_force: accelerometer
                    .sample(now, &state.linear_velocity, &state.orientation)
                    .into(),
                ..AttitudeSample::default()
            };
            attitude.send(sample, now)?;
        }
        let Self {
            name,
            suite,
            mocap,
            position,
            barometer,
            scan,
            ultrasonic,
            battery,
            cloud,
            ..
        } = self;
        suite.sample_due(world, |reading| -> Result<(), WorldError> {
            match reading {
                Reading::Mocap(sample) => {
                    if let Some(publisher) = mocap {
                        let (pose, valid) = match sample.reading {
                            MocapReading::Tracked(pose) => (to_pose(&pose), true),
                            MocapReading::Lost(_) => (Pose::default(), false),
                        };
                        let body = *name;
                        publisher.send(
                            MocapPose {
                                body,
                                pose,
                                valid: valid.into(),
                                ..MocapPose::default()
                            },
                            now,
                        )?;
                    }
                }
                Reading::Gps(fix) => {
                    if let Some(publisher) = position {
                        let estimate = PositionEstimate {
                            position: fix.position.coords.into(),
                            std_dev_m: 0.0,
                            source: EstimateSource::Gps.into(),
                            valid: true.into(),
                            ..PositionEstimate::default()
                        };
                        publisher.send(estimate, now)?;
                    }
                }
                Reading::Barometer(reading) => {
                    if let Some(publisher) = barometer {
                        let sample = BarometerSample {
                            altitude_m: reading.altitude_m,
                            ..BarometerSample::default()
                        };
                        publisher.send(sample, now)?;
                    }
                }
                Reading::Lidar(lidar_scan, sensor_pose) => {
                    if let Some(publisher) = scan {
                        let mut sample = LaserScan {
                            sensor_pose: to_pose(&sensor_pose),
                            len: lidar_scan.returns.len() as u32,
                            ..LaserScan::default()
                        };
                        for (out, ret) in sample.returns.iter_mut().zip(&lidar_scan.returns) {
                            *out = LaserReturn {
                                range_m: ret.range_m,
                                angle_rad: ret.angle_rad,
                                health: ret.health,
                                ..LaserReturn::default()
                            };
                        }
                        publisher.send(sample, now)?;
                    }
                }
                Reading::Ultrasonic(ranges) => {
                    if let Some(publisher) = ultrasonic {
                        let mut sample = UltrasonicRanges {
                            len: ranges.len().min(ipc_schema::MAX_ULTRASONIC_RANGERS) as u32,
                            ..UltrasonicRanges::default()
                        };
                        for (out, range) in sample.rangers.iter_mut().zip(ranges) {
                            *out = UltrasonicReturn {
                                range_m: range.range_m as f32,
                                valid: (range.status == RangeStatus::Valid).into(),
                                ..UltrasonicReturn::default()
                            };
                        }
                        publisher.send(sample, now)?;
                    }
                }
                Reading::Battery(reading) => {
                    if let Some(publisher) = battery {
                        let sample = BatteryState {
                            fraction: reading.soc as f32,
                            voltage_v: reading.voltage_v as f32,
                            ..BatteryState::default()
                        };
                        publisher.send(sample, now)?;
                    }
                }
            }
            Ok(())
        })?;
        if let Some((publisher, width, height)) = cloud
            && suite.depth_due(world)
        {
            let (width, height) = (*width, *height);
            publisher.send_with((width * height) as usize, now, |out| CloudHeader {
                sensor_pose: suite
                    .sample_depth(world, out)
                    .map_or_else(Pose::default, |(pose, _valid)| to_pose(&pose)),
                width,
                height,
                ..CloudHeader::default()
            })?;
        }
        Ok(())
    }
}

fn body_label(world: &World, body: ContactBody) -> String {
    match body {
        ContactBody::Ground => "ground".into(),
        ContactBody::Obstacle(index) => format!("obstacle-{index}"),
        ContactBody::Vehicle(id) => world
            .vehicle_names()
            .find(|(other, _)| *other == id)
            .map_or_else(|| format!("vehicle-{}", id.0), |(_, name)| name.to_owned()),
    }
}

/// The clock's part in the scenario's process faults: the supervisor acts at the end
/// of their ticks, and a paused participant is not waited for while it is stopped.
fn fault_plan(scenario: &Scenario) -> ClockPlan {
    let mut plan = ClockPlan::default();
    for fault in scenario.process_faults() {
        match fault.kind {
            ProcessFaultKind::SlowStart { .. } => continue,
            ProcessFaultKind::Pause { resume_tick } => {
                plan.fault_barriers.push(resume_tick);
                plan.pauses.push((fault.process, fault.tick, resume_tick));
            }
            ProcessFaultKind::Kill
            | ProcessFaultKind::Terminate
            | ProcessFaultKind::CrashLoop { .. } => {}
        }
        plan.fault_barriers.push(fault.tick);
    }
    plan.fault_barriers.sort_unstable();
    plan.fault_barriers.dedup();
    plan
}

fn run(args: &Args) -> Result<ClockExit, WorldError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let seed = args.process.seed;
    let mut world = World::from_scenario(&scenario, seed)
        .map_err(|e| WorldError::Input(format!("{}: {e}", args.scenario.display())))?;
    let mode = match args.mode.as_deref() {
        Some("realtime") => ClockMode::Realtime,
        Some(_) => ClockMode::Lockstep,
        None => match scenario.world.mode {
            scenario::ClockMode::Lockstep => ClockMode::Lockstep,
            scenario::ClockMode::Realtime => ClockMode::Realtime,
        },
    };
    let tick_period_ns = scenario.world.tick_period_ns();
    let duration_s = args.duration.unwrap_or(scenario.duration_s);
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(WorldError::Input(format!(
            "--duration must be a positive number of seconds, got {duration_s}"
        )));
    }
    let final_tick = (duration_s * 1e9 / tick_period_ns as f64).round() as u64;

    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut vehicles = scenario
        .vehicles
        .iter()
        .map(|spec| VehiclePorts::open(&ctx, &world, spec, seed))
        .collect::<Result<Vec<_>, _>>()?;
    let mut contacts = Publisher::<ContactEvent>::new(&ctx, &services::contacts())?;
    let out_dir = args.process.run_dir.join("world");
    std::fs::create_dir_all(&out_dir).map_err(io_error(&out_dir))?;
    let truth_path = out_dir.join("truth.csv");
    let mut truth_csv = BufWriter::new(File::create(&truth_path).map_err(io_error(&truth_path))?);
    writeln!(truth_csv, "t_s,vehicle,x,y,z,roll,pitch,yaw,vx,vy,vz")
        .map_err(io_error(&truth_path))?;
    let contacts_path = out_dir.join("contacts.csv");
    let mut contacts_csv =
        BufWriter::new(File::create(&contacts_path).map_err(io_error(&contacts_path))?);
    writeln!(contacts_csv, "t_s,phase,body_a,body_b,x,y,z,speed_mps,hard")
        .map_err(io_error(&contacts_path))?;

    let mut driver = ClockDriver::new(
        &ctx,
        ClockPlan {
            mode,
            tick_period_ns,
            final_tick: Some(final_tick),
            participants: args.participants.clone(),
            observers: args.observers.clone(),
            ..fault_plan(&scenario)
        },
    )?;
    driver.ready()?;
    tracing::info!(?mode, final_tick, participants = ?args.participants, "world ready");
    let mut tally = ContactTally::default();
    let exit = driver.run(&ctx, |tick, sim_time_ns| -> Result<(), WorldError> {
        if tick > 0 {
            for vehicle in &mut vehicles {
                vehicle.apply_latest_command(&ctx, &mut world)?;
            }
            world.advance(tick_period_ns);
            for vehicle in &mut vehicles {
                vehicle.suite.drain_battery(&world, tick_period_ns);
            }
        }
        debug_assert_eq!(world.now_ns(), sim_time_ns);
        let events: Vec<_> = world.drain_contacts().collect();
        for event in events {
            tally.record(&event);
            for vehicle in vehicles
                .iter_mut()
                .filter(|v| v.id == event.vehicle || event.other == ContactBody::Vehicle(v.id))
            {
                vehicle.contacts.record(&event);
            }
            let body_a = body_label(&world, ContactBody::Vehicle(event.vehicle));
            let body_b = body_label(&world, event.other);
            if event.phase == sim_world::world::ContactPhase::Begin {
                tracing::info!(
                    sim_time_s = event.time_ns as f64 * 1e-9,
                    body_a,
                    body_b,
                    position = ?event.position,
                    speed_mps = event.relative_speed,
                    hard = event.hard,
                    "contact"
                );
            }
            let p = event.position;
            writeln!(
                contacts_csv,
                "{},{},{body_a},{body_b},{},{},{},{},{}",
                event.time_ns as f64 * 1e-9,
                match event.phase {
                    sim_world::world::ContactPhase::Begin => "begin",
                    sim_world::world::ContactPhase::End => "end",
                },
                p.x,
                p.y,
                p.z,
                event.relative_speed,
                event.hard
            )
            .map_err(io_error(&contacts_path))?;
            let sample = ContactEvent {
                phase: match event.phase {
                    sim_world::world::ContactPhase::Begin => ContactPhase::Begin,
                    sim_world::world::ContactPhase::End => ContactPhase::End,
                }
                .into(),
                body_a: FixedName::new(&body_a).unwrap_or_default(),
                body_b: FixedName::new(&body_b).unwrap_or_default(),
                position: event.position.into(),
                normal_speed_m_s: event.relative_speed,
                ..ContactEvent::default()
            };
            contacts.send(sample, event.time_ns)?;
        }
        let t_s = sim_time_ns as f64 * 1e-9;
        for vehicle in &mut vehicles {
            vehicle.publish(&mut world)?;
            if let Some(state) = world.vehicle_state(vehicle.id) {
                let (roll, pitch, yaw) = state.roll_pitch_yaw();
                let (p, v) = (state.position, state.linear_velocity);
                let outside = !scenario.world.bounds.contains([p.x, p.y, p.z]);
                if outside != vehicle.outside {
                    vehicle.outside = outside;
                    let position = [p.x, p.y, p.z];
                    if outside {
                        tracing::warn!(sim_time_s = t_s, vehicle = %vehicle.label, ?position, "left the world bounds");
                    } else {
                        tracing::info!(sim_time_s = t_s, vehicle = %vehicle.label, ?position, "back inside the world bounds");
                    }
                }
                writeln!(
                    truth_csv,
                    "{t_s},{},{},{},{},{roll},{pitch},{yaw},{},{},{}",
                    vehicle.label, p.x, p.y, p.z, v.x, v.y, v.z
                )
                .map_err(io_error(&truth_path))?;
            }
        }
        Ok(())
    })?;
    truth_csv.flush().map_err(io_error(&truth_path))?;
    contacts_csv.flush().map_err(io_error(&contacts_path))?;
    write_final_state(&out_dir, &world, &vehicles, &tally)?;
    Ok(exit)
}

/// The final state of every vehicle, for results and for repeatability checks
/// (serde_json writes f64 in shortest round-trip form, so equal text is equal bits).
fn write_final_state(
    out_dir: &Path,
    world: &World,
    vehicles: &[VehiclePorts],
    contacts: &ContactTally,
) -> Result<(), WorldError> {
    let mut rejected_total = 0;
    let states: Vec<_> = vehicles
        .iter()
        .filter_map(|vehicle| {
            let state = world.vehicle_state(vehicle.id)?;
            let q = state.orientation.quaternion();
            let rejected = world.rejected_commands(vehicle.id).unwrap_or(0);
            rejected_total += rejected;
            Some(json!({
                "name": vehicle.label,
                "position": [state.position.x, state.position.y, state.position.z],
                "orientation": [q.w, q.i, q.j, q.k],
                "velocity": [state.linear_velocity.x, state.linear_velocity.y, state.linear_velocity.z],
                "angular_velocity": [state.angular_velocity.x, state.angular_velocity.y, state.angular_velocity.z],
                "rejected_commands": rejected,
                "contacts": vehicle.contacts.total,
                "hard_contacts": vehicle.contacts.hard,
                "obstacle_contacts": vehicle.contacts.obstacle,
                "vehicle_contacts": vehicle.contacts.vehicle,
                "ground_contacts": vehicle.contacts.ground,
            }))
        })
        .collect();
    let final_state = json!({
        "sim_time_s": world.now_ns() as f64 * 1e-9,
        "sim_time_ns": world.now_ns(),
        "vehicles": states,
        "metrics": {
            "contacts": contacts.total,
            "hard_contacts": contacts.hard,
            "obstacle_contacts": contacts.obstacle,
            "vehicle_contacts": contacts.vehicle,
            "ground_contacts": contacts.ground,
            "rejected_commands": rejected_total,
        },
    });
    let path = out_dir.join("final_state.json");
    let text = serde_json::to_string_pretty(&final_state).expect("JSON of numbers and strings");
    std::fs::write(&path, text + "\n").map_err(io_error(&path))
}
