//! A formation member's onboard computer (quadral-fuzzy-formation §III), for a
//! velocity-commanded drone. Where the computation runs follows the paper:
//!
//! * the **leader** reads its depth camera (the cloud straight from shared
//!   memory, never copied), finds the obstacles without the workers' points
//!   (it knows their poses from motion capture), flies to the goal with the
//!   fuzzy position control or the obstacle avoidance (`control::formation::
//!   leader`), runs the formation function (`control::formation::maintenance`)
//!   and sends each worker its desired position over the lab's Wi-Fi;
//! * a **worker** flies to the place it was sent (`control::formation::worker`)
//!   under its self-preservation, with the others' positions from motion
//!   capture (the paper's transformation trees in one global frame).
//!
//! Both record what the formation metrics of a run need in `RUN_DIR/formation/`:
//! the leader every reference it sends (`leader.csv`), a worker each start and
//! end of a detour (`WORKER.csv`).
//!
//! Failsafes, on sim time: without its own pose for `pose_timeout_s` a member
//! hovers (a zero velocity to its autopilot), and after `estimate_hold_s` more
//! it descends at `blind_descent_rate_mps`; a worker without a reference for
//! `datalink_loss_timeout_s` hovers, and after `datalink_hold_then_land_s` more
//! it descends.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use control::failsafe::{DatalinkFailsafe, DatalinkMode, PoseSourceFailsafe, PoseSourceMode};
use control::formation::BodyVelocity;
use control::formation::geometry::HeadingFrame;
use control::formation::leader::{LeaderConfig, LeaderController};
use control::formation::maintenance::{
    FormationMaintenance, FormationMode, MaintenanceConfig, place_velocity,
};
use control::formation::self_preservation::SelfPreservationConfig;
use control::formation::worker::{Place, WorkerController};
use control::perception::{DetectorConfig, ObstacleDetector};
use control::pose_estimator::{Pose as EstimatorPose, PoseEstimator, PoseEstimatorConfig};
use ipc_schema::{
    CommandFrame, FixedName, FormationReference, MocapPose, Pose, VelocityCommand, services,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{CloudSubscriber, Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext};
use scenario::{Formation, Scenario, Vehicle};

use crate::DroneError;

/// Flies the scenario's `[formation]` as the member named like the process.
pub fn run(args: &ProcessArgs, scenario: &Scenario) -> Result<ClockExit, DroneError> {
    let formation = scenario.formation.as_ref().ok_or_else(|| {
        DroneError::Scenario("a formation flight needs the scenario's [formation]".into())
    })?;
    let vehicle = scenario
        .vehicle(&args.name)
        .ok_or_else(|| DroneError::Scenario(format!("no vehicle named {:?}", args.name)))?;
    if args.name == formation.leader {
        lead(args, scenario, formation, vehicle)
    } else {
        work(args, scenario, formation, vehicle)
    }
}

/// The latest known positions of a set of bodies, from their mocap services.
struct Positions {
    feeds: Vec<Subscriber<MocapPose>>,
    latest: Vec<Option<[f64; 3]>>,
}

impl Positions {
    fn new<'a>(
        ctx: &ProcessContext,
        bodies: impl Iterator<Item = &'a str>,
    ) -> Result<Self, DroneError> {
        let feeds = bodies
            .map(|body| Subscriber::new(ctx, &services::mocap(body)))
            .collect::<Result<Vec<_>, _>>()?;
        let latest = vec![None; feeds.len()];
        Ok(Self { feeds, latest })
    }

    /// Takes this tick's samples; a body not tracked keeps its last position.
    fn update(&mut self, ctx: &ProcessContext, now_ns: u64) -> Result<(), DroneError> {
        for (feed, latest) in self.feeds.iter_mut().zip(&mut self.latest) {
            if let Some(sample) = feed.latest(ctx, now_ns)?
                && sample.valid.value()
            {
                *latest = Some(sample.pose.position);
            }
        }
        Ok(())
    }

    /// The positions known so far, and (if asked) whose they are: indices into
    /// the bodies given at construction.
    fn known(&self, out: &mut Vec<[f64; 3]>, mut whose: Option<&mut Vec<usize>>) {
        out.clear();
        if let Some(whose) = whose.as_deref_mut() {
            whose.clear();
        }
        for (index, position) in self.latest.iter().enumerate() {
            if let Some(position) = position {
                out.push(*position);
                if let Some(whose) = whose.as_deref_mut() {
                    whose.push(index);
                }
            }
        }
    }
}

/// The member's own pose: its level heading frame, its motion, and when it was
/// last tracked.
struct OwnPose {
    feed: Subscriber<MocapPose>,
    frame: Option<HeadingFrame>,
    estimator: PoseEstimator,
    tracked_ns: Option<u64>,
    failsafe: PoseSourceFailsafe,
}

impl OwnPose {
    fn new(ctx: &ProcessContext, vehicle: &Vehicle) -> Result<Self, DroneError> {
        let failsafe = PoseSourceFailsafe::new(vehicle.failsafe.pose_source()).map_err(|e| {
            DroneError::Scenario(format!("vehicle {:?}: failsafe: {e}", vehicle.name))
        })?;
        Ok(Self {
            feed: Subscriber::new(ctx, &services::mocap(&vehicle.name))?,
            frame: None,
            estimator: PoseEstimator::new(PoseEstimatorConfig::default()),
            tracked_ns: None,
            failsafe,
        })
    }

    /// Forward speed (m/s) and yaw rate (rad/s), estimated from mocap.
    fn motion(&self) -> (f64, f64) {
        self.estimator.estimate().map_or((0.0, 0.0), |e| {
            let (sin, cos) = e.pose.roll_pitch_yaw_rad.z.sin_cos();
            (
                cos * e.velocity_mps.x + sin * e.velocity_mps.y,
                e.euler_rates_radps.z,
            )
        })
    }

    /// Takes this tick's sample; the pose-source failsafe's mode after it.
    fn update(
        &mut self,
        ctx: &ProcessContext,
        now_ns: u64,
        dt_s: f64,
    ) -> Result<PoseSourceMode, DroneError> {
        let tracked = self
            .feed
            .latest(ctx, now_ns)?
            .filter(|sample| sample.valid.value());
        if let Some(sample) = &tracked {
            self.frame = Some(heading_frame(&sample.pose));
            self.tracked_ns = Some(now_ns);
        }
        let pose = tracked.map(|sample| {
            EstimatorPose::from_quaternion(
                nalgebra::Vector3::from(sample.pose.position),
                &orientation(&sample.pose),
            )
        });
        self.estimator
            .update(pose.as_ref(), dt_s)
            .map_err(control_error)?;
        let before = self.failsafe.mode();
        let mode = self.failsafe.update(now_ns, self.tracked_ns);
        if mode != before {
            tracing::warn!(
                sim_time_s = now_ns as f64 * 1e-9,
                ?mode,
                "pose-source failsafe"
            );
        }
        Ok(mode)
    }
}

fn orientation(pose: &Pose) -> UnitQuaternion<f64> {
    let [w, x, y, z] = pose.orientation;
    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
}

fn heading_frame(pose: &Pose) -> HeadingFrame {
    HeadingFrame {
        origin: pose.position,
        yaw_rad: orientation(pose).euler_angles().2,
    }
}

/// What a member flies when a failsafe holds or lands it.
fn failsafe_velocity(vehicle: &Vehicle, holds: bool, lands: bool) -> Option<BodyVelocity> {
    if lands {
        Some(BodyVelocity {
            vz_mps: -vehicle.failsafe.blind_descent_rate_mps,
            ..BodyVelocity::default()
        })
    } else if holds {
        Some(BodyVelocity::default())
    } else {
        None
    }
}

fn command(velocity: &BodyVelocity) -> VelocityCommand {
    VelocityCommand {
        frame: CommandFrame::Body.into(),
        vx: velocity.vx_mps,
        vy: velocity.vy_mps,
        vz: velocity.vz_mps,
        yaw_rate: velocity.yaw_rate_radps,
        ..VelocityCommand::default()
    }
}

/// A CSV file of `RUN_DIR/formation/`, appended to across incarnations (the
/// header only when the file is new).
struct CsvLog {
    path: PathBuf,
    file: BufWriter<File>,
}

impl CsvLog {
    fn open(run_dir: &Path, name: &str, header: &str) -> Result<Self, DroneError> {
        let dir = run_dir.join("formation");
        let path = dir.join(format!("{name}.csv"));
        let io = DroneError::io(&path);
        std::fs::create_dir_all(&dir).map_err(DroneError::io(&dir))?;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(&io)?;
        let fresh = file.metadata().map_err(io)?.len() == 0;
        let mut log = Self {
            path,
            file: BufWriter::new(file),
        };
        if fresh {
            log.line(format_args!("{header}"))?;
        }
        Ok(log)
    }

    /// Writes one line, flushed so that a kill loses at most the line in flight.
    fn line(&mut self, line: std::fmt::Arguments<'_>) -> Result<(), DroneError> {
        writeln!(self.file, "{line}")
            .and_then(|()| self.file.flush())
            .map_err(DroneError::io(&self.path))
    }
}

fn control_error(e: impl std::fmt::Display) -> DroneError {
    DroneError::Control(e.to_string())
}

fn lead(
    args: &ProcessArgs,
    scenario: &Scenario,
    formation: &Formation,
    vehicle: &Vehicle,
) -> Result<ClockExit, DroneError> {
    let camera = vehicle
        .sensors
        .depth_camera
        .ok_or_else(|| DroneError::Scenario("the leader needs a depth camera".into()))?;
    let mut detector = ObstacleDetector::new(
        DetectorConfig::default(),
        (camera.width * camera.height) as usize,
    )
    .map_err(control_error)?;
    let mut controller = LeaderController::new(LeaderConfig {
        goal_tolerance_m: formation.goal_tolerance_m,
        ..LeaderConfig::default()
    })
    .map_err(control_error)?;
    let mut config = MaintenanceConfig::default();
    config.cruiser.distance_m = formation.spacing_m;
    config.cruiser.spread_rad = formation.arc_deg.to_radians();
    config.line.spacing_m = formation.line_spacing_m;
    let workers = &formation.workers;
    let mut maintenance =
        FormationMaintenance::new(config, workers.len()).map_err(control_error)?;

    let mut ctx = ProcessContext::new(args)?;
    ctx.join_lab_network(scenario);
    let mut own = OwnPose::new(&ctx, vehicle)?;
    let mut fleet = Positions::new(&ctx, workers.iter().map(String::as_str))?;
    let mut clouds = CloudSubscriber::new(&ctx, &services::depth_cloud(&vehicle.name))?;
    let mut commands = Publisher::new(&ctx, &services::velocity_command(&vehicle.name))?;
    let mut references = workers
        .iter()
        .map(|w| Publisher::new(&ctx, &services::formation_reference(w)))
        .collect::<Result<Vec<_>, _>>()?;
    let names = workers
        .iter()
        .map(|w| {
            FixedName::new(w).ok_or_else(|| DroneError::Scenario(format!("{w:?}: name too long")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut header =
        "t_s,mode,yaw_deviation_deg,pitch_deviation_deg,obstacles,closest_m,leader_mode".to_owned();
    for member in formation.members() {
        header += &format!(",{member}_x,{member}_y,{member}_z");
    }
    let mut log = CsvLog::open(&args.run_dir, "leader", &header)?;
    let reference_period_ns = (1e9 / formation.reference_rate_hz).round() as u64;
    let mut next_reference_ns = 0;
    let mut desired = vec![[0.0; 3]; workers.len()];
    // The places sent last and when, to send each place's velocity with it.
    let mut sent = desired.clone();
    let mut sent_ns: Option<u64> = None;
    let mut sent_mode = FormationMode::Cruiser;
    let mut members = Vec::with_capacity(workers.len() + 1);
    let mut last_mode = FormationMode::Cruiser;

    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(workers = workers.len(), "formation leader ready");
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        let now = tick.sim_time_ns;
        let dt_s = tick.tick_period_ns as f64 * 1e-9;
        let pose_mode = own.update(&ctx, now, dt_s)?;
        fleet.update(&ctx, now)?;
        let Some(frame) = own.frame else {
            commands.send(command(&BodyVelocity::default()), now)?;
            return Ok(());
        };
        fleet.known(&mut members, None);
        members.push(frame.origin);
        // The newest frame of the tick, read where the world wrote it.
        let mut newest = None;
        while let Some(cloud) = clouds.receive(&ctx, now)? {
            newest = Some(cloud);
        }
        if let Some(cloud) = &newest {
            let sensor = &cloud.header().sensor_pose;
            let sensor_in_world = Isometry3::from_parts(
                Translation3::from(nalgebra::Vector3::from(sensor.position)),
                orientation(sensor),
            );
            detector.detect(
                cloud.points().iter().map(|p| [p.x, p.y, p.z]),
                &sensor_in_world,
                &frame,
                &members,
            );
        }
        let report = detector.report();
        let flight = controller
            .update(&frame, formation.goal, report.closest())
            .map_err(control_error)?;
        let velocity = failsafe_velocity(
            vehicle,
            pose_mode != PoseSourceMode::Nominal,
            pose_mode == PoseSourceMode::Land,
        )
        .unwrap_or(flight.velocity);
        commands.send(command(&velocity), now)?;
        let shape = maintenance
            .update(dt_s, &frame, report, &mut desired)
            .map_err(control_error)?;
        if shape.mode != last_mode {
            tracing::info!(sim_time_s = now as f64 * 1e-9, mode = ?shape.mode, switches = shape.switches, "formation mode");
            last_mode = shape.mode;
        }
        if now >= next_reference_ns {
            next_reference_ns = now + reference_period_ns;
            let leader_pose = Pose {
                position: frame.origin,
                orientation: {
                    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, frame.yaw_rad);
                    [q.w, q.i, q.j, q.k]
                },
            };
            let since_s = sent_ns
                .filter(|&at| now > at)
                .map_or(0.0, |at| (now - at) as f64 * 1e-9);
            let switched = shape.mode != sent_mode;
            sent_mode = shape.mode;
            for (((name, publisher), place), before) in names
                .iter()
                .zip(&mut references)
                .zip(&desired)
                .zip(&mut sent)
            {
                let velocity = place_velocity(before, place, since_s, switched);
                *before = *place;
                publisher.send(
                    FormationReference {
                        member: *name,
                        mode: match shape.mode {
                            FormationMode::Cruiser => ipc_schema::FormationMode::Cruiser,
                            FormationMode::Safe => ipc_schema::FormationMode::Safe,
                        }
                        .into(),
                        desired_position: *place,
                        desired_velocity: velocity,
                        desired_yaw_rad: frame.yaw_rad,
                        leader_pose,
                        ..FormationReference::default()
                    },
                    now,
                )?;
            }
            sent_ns = Some(now);
            let places: Vec<String> = std::iter::once(&frame.origin)
                .chain(&desired)
                .map(|[x, y, z]| format!("{x:.4},{y:.4},{z:.4}"))
                .collect();
            log.line(format_args!(
                "{:.3},{},{:.3},{:.3},{},{},{:?},{}",
                now as f64 * 1e-9,
                match shape.mode {
                    FormationMode::Cruiser => "cruiser",
                    FormationMode::Safe => "safe",
                },
                shape.deviation.yaw_rad.to_degrees(),
                shape.deviation.pitch_rad.to_degrees(),
                report.obstacles().len(),
                report
                    .closest()
                    .map_or_else(String::new, |o| format!("{:.3}", o.distance_m)),
                flight.mode,
                places.join(","),
            ))?;
        }
        Ok(())
    })?;
    tracing::info!(
        switches = maintenance.switches(),
        clouds = ?clouds.counts(),
        "formation leader done"
    );
    Ok(exit)
}

fn work(
    args: &ProcessArgs,
    scenario: &Scenario,
    formation: &Formation,
    vehicle: &Vehicle,
) -> Result<ClockExit, DroneError> {
    let mut controller = WorkerController::new(SelfPreservationConfig {
        cube_half_size_m: formation.security_cube_half_m,
        ..SelfPreservationConfig::default()
    })
    .map_err(control_error)?;
    let failsafe = &vehicle.failsafe;
    let mut datalink = DatalinkFailsafe::new(failsafe.datalink())
        .map_err(|e| DroneError::Scenario(format!("vehicle {:?}: failsafe: {e}", vehicle.name)))?;
    let others: Vec<&str> = formation.members().filter(|m| *m != vehicle.name).collect();

    let mut ctx = ProcessContext::new(args)?;
    ctx.join_lab_network(scenario);
    let mut own = OwnPose::new(&ctx, vehicle)?;
    let mut fleet = Positions::new(&ctx, others.iter().copied())?;
    let mut references =
        Subscriber::<FormationReference>::new(&ctx, &services::formation_reference(&vehicle.name))?;
    let mut commands = Publisher::new(&ctx, &services::velocity_command(&vehicle.name))?;
    let mut log = CsvLog::open(
        &args.run_dir,
        &vehicle.name,
        "t_s,detouring,neighbour,force",
    )?;
    let mut desired: Option<Place> = None;
    let mut referenced_ns: Option<u64> = None;
    let mut neighbours = Vec::with_capacity(others.len());
    let mut whose = Vec::with_capacity(others.len());
    let mut detouring_from: Option<usize> = None;
    let mut flown = BodyVelocity::default();

    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!("formation worker ready");
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        let now = tick.sim_time_ns;
        let sim_time_s = now as f64 * 1e-9;
        let pose_mode = own.update(&ctx, now, tick.tick_period_ns as f64 * 1e-9)?;
        fleet.update(&ctx, now)?;
        while let Some(reference) = references.receive(&ctx, now)? {
            desired = Some(Place {
                position_m: reference.desired_position,
                velocity_mps: reference.desired_velocity,
            });
            referenced_ns = Some(now);
        }
        let link_before = datalink.mode();
        let link_mode = datalink.update(now, referenced_ns);
        if link_mode != link_before {
            tracing::warn!(sim_time_s, mode = ?link_mode, "formation reference failsafe");
        }
        let tracked = match (own.frame, desired) {
            (Some(frame), Some(place)) => {
                fleet.known(&mut neighbours, Some(&mut whose));
                // The self-preservation map weighs directions with the
                // worker's measured motion (§III-C).
                let step = controller
                    .update(
                        frame.origin,
                        frame.yaw_rad,
                        own.motion(),
                        &place,
                        &neighbours,
                    )
                    .map_err(control_error)?;
                let from = step.detour.map(|d| d.neighbour);
                if from != detouring_from {
                    match step.detour {
                        Some(detour) => log.line(format_args!(
                            "{sim_time_s:.3},1,{},{:.3}",
                            others[whose[detour.neighbour]], detour.force
                        ))?,
                        None => log.line(format_args!("{sim_time_s:.3},0,,"))?,
                    }
                    detouring_from = from;
                }
                Some(step.velocity)
            }
            _ => None,
        };
        flown = failsafe_velocity(
            vehicle,
            pose_mode != PoseSourceMode::Nominal || link_mode != DatalinkMode::Nominal,
            pose_mode == PoseSourceMode::Land || link_mode == DatalinkMode::Land,
        )
        .or(tracked)
        .unwrap_or_default();
        commands.send(command(&flown), now)?;
        Ok(())
    })?;
    tracing::info!(references = ?references.counts(), "formation worker done");
    Ok(exit)
}
