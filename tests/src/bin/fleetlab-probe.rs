//! `fleetlab-probe`: a lockstep participant for fault-injection tests. It records
//! what a link delivers, sample by sample, to `RUN_DIR/probe/NAME.csv`
//! (`seq,stamp_ns,delivered_ns,points`), so a test measures loss, bursts, delays
//! and order on the receiving side; or it relays a vehicle's onboard depth cloud to
//! its Wi-Fi downlink, as a companion computer streaming to the ground would; or it
//! streams go-to orders to a drone every tick, as a minimal ground station (or, with
//! `--stamp-ns`, a broken one); or it
//! only follows the clock (`--idle`), the baseline of the lockstep benchmarks. With
//! `--hang-at`, its first incarnation hangs like a deadlocked process.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use ipc_schema::{MissionCommand, MissionCommandKind, MocapPose, services};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{CloudPublisher, CloudSubscriber, Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::Scenario;

#[derive(Parser)]
#[command(about = "Records a link's deliveries, or relays a depth cloud to the downlink")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file (for the lab network).
    #[arg(long)]
    scenario: PathBuf,
    /// Record the mocap poses of this body.
    #[arg(long, value_name = "BODY")]
    record_mocap: Option<String>,
    /// Record the depth clouds this vehicle streams on its downlink.
    #[arg(long, value_name = "VEHICLE")]
    record_downlink: Option<String>,
    /// Relay this vehicle's onboard depth cloud to its downlink.
    #[arg(long, value_name = "VEHICLE")]
    relay_cloud: Option<String>,
    /// Points per relayed cloud (the camera's width × height).
    #[arg(long, default_value_t = 25_344)]
    cloud_points: usize,
    /// Send this vehicle a go-to order every tick.
    #[arg(long, value_name = "VEHICLE")]
    send_goto: Option<String>,
    /// The go-to target `X,Y,Z` (m).
    #[arg(long, value_delimiter = ',', default_value = "0,0,1")]
    goto: Vec<f64>,
    /// From this sim time (s) on, order `--then-goto` instead.
    #[arg(long, requires = "then_goto")]
    switch_at: Option<f64>,
    #[arg(long, value_delimiter = ',')]
    then_goto: Option<Vec<f64>>,
    /// Stamp the go-to orders with this sim time (ns) instead of the tick's.
    #[arg(long, value_name = "NS", requires = "send_goto")]
    stamp_ns: Option<u64>,
    /// Do nothing but follow the clock.
    #[arg(long)]
    idle: bool,
    /// From this sim time (s) on, the first incarnation blocks for ever inside its
    /// tick, as a deadlocked process would: no heartbeat, no ack, and not stopped.
    #[arg(long, value_name = "S")]
    hang_at: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
enum ProbeError {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| matches!(e, ProbeError::Input(_)),
    )
}

/// What the probe does each tick.
enum Job {
    Mocap(Subscriber<MocapPose>),
    Downlink(CloudSubscriber),
    Relay(CloudSubscriber, Box<CloudPublisher>),
    Goto(Box<Publisher<MissionCommand>>),
    Idle,
}

fn run(args: &Args) -> Result<ClockExit, ProbeError> {
    let scenario =
        Scenario::from_path(&args.scenario).map_err(|e| ProbeError::Input(e.to_string()))?;
    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let jobs = [
        &args.record_mocap,
        &args.record_downlink,
        &args.relay_cloud,
        &args.send_goto,
    ];
    let mut job = match jobs {
        [None, None, None, None] if args.idle => Job::Idle,
        [Some(body), None, None, None] => {
            Job::Mocap(Subscriber::new(&ctx, &services::mocap(body))?)
        }
        [None, Some(vehicle), None, None] => Job::Downlink(CloudSubscriber::new(
            &ctx,
            &services::cloud_downlink(vehicle),
        )?),
        [None, None, Some(vehicle), None] => Job::Relay(
            CloudSubscriber::new(&ctx, &services::depth_cloud(vehicle))?,
            Box::new(CloudPublisher::new(
                &ctx,
                &services::cloud_downlink(vehicle),
                args.cloud_points,
            )?),
        ),
        [None, None, None, Some(vehicle)] => {
            let targets = std::iter::once(&args.goto).chain(&args.then_goto);
            if targets.into_iter().any(|target| target.len() != 3) {
                return Err(ProbeError::Input("a go-to target is X,Y,Z".into()));
            }
            Job::Goto(Box::new(Publisher::new(
                &ctx,
                &services::mission_command(vehicle),
            )?))
        }
        _ => {
            return Err(ProbeError::Input(
                "give exactly one of --record-mocap, --record-downlink, --relay-cloud, --send-goto, --idle"
                    .into(),
            ));
        }
    };
    let dir = args.process.run_dir.join("probe");
    std::fs::create_dir_all(&dir)?;
    let mut csv = BufWriter::new(File::create(dir.join(format!("{}.csv", ctx.name)))?);
    writeln!(csv, "seq,stamp_ns,delivered_ns,points")?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    let hangs = args.process.incarnation == 0;
    let exit = participant.run(&ctx, |tick| -> Result<(), ProbeError> {
        let now = tick.sim_time_ns;
        if hangs && args.hang_at.is_some_and(|at_s| now as f64 * 1e-9 >= at_s) {
            loop {
                std::thread::park();
            }
        }
        match &mut job {
            Job::Idle => {}
            Job::Mocap(subscriber) => {
                while let Some(pose) = subscriber.receive(&ctx, now)? {
                    writeln!(csv, "{},{},{now},0", pose.header.seq, pose.header.stamp_ns)?;
                }
            }
            Job::Downlink(subscriber) => {
                while let Some(cloud) = subscriber.receive(&ctx, now)? {
                    let header = cloud.header().header;
                    let points = cloud.points().len();
                    writeln!(csv, "{},{},{now},{points}", header.seq, header.stamp_ns)?;
                }
            }
            Job::Goto(orders) => {
                let switched = args.switch_at.is_some_and(|at_s| now as f64 * 1e-9 >= at_s);
                let target = match (&args.then_goto, switched) {
                    (Some(then), true) => then,
                    _ => &args.goto,
                };
                let order = MissionCommand {
                    kind: MissionCommandKind::GotoWaypoint.into(),
                    target: [target[0], target[1], target[2]],
                    ..MissionCommand::default()
                };
                let stamp = args.stamp_ns.unwrap_or(now);
                let seq = orders.send(order, stamp)?;
                writeln!(csv, "{seq},{stamp},{now},0")?;
            }
            Job::Relay(onboard, downlink) => {
                while let Some(cloud) = onboard.receive(&ctx, now)? {
                    let points = cloud.points();
                    downlink.send_with(points.len(), now, |out| {
                        out.copy_from_slice(points);
                        *cloud.header()
                    })?;
                }
            }
        }
        Ok(())
    })?;
    csv.flush()?;
    Ok(exit)
}
