//! `companion`: a vehicle's companion board, the Arduino Mega of
//! lidar-tree-avoidance-sdnlc §4.1. Each LiDAR lap (`vehicle/<v>/scan`, the
//! Sweep at 5 Hz) is thresholded by eq. (12) (`control::lidar_avoidance::filter`)
//! and its kept points are written, as 6-byte frames closed by an end-of-lap
//! frame, to the vehicle's serial port `[vehicles.serial.<port>]`, which the
//! autopilot reads (and which the lab times as that port's reader reads it).
//!
//! It writes `RUN_DIR/tree-avoidance/<process>.csv`, one row per lap (returns,
//! returns with a range, points kept, bytes written), and `<process>-lap.json`,
//! the returns and kept points of the lap with the most kept points (the paper's
//! Figs. 3–4).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use control::lidar_avoidance::filter::{self, FilterConfig, Point, Return};
use ipc_schema::{LaserScan, MAX_SERIAL_CHUNK_BYTES, SerialChunk, services};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::Scenario;
use serde_json::json;

#[derive(Parser)]
#[command(
    about = "A vehicle's companion board: LiDAR laps in, filtered frames out on a serial port"
)]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; this is the companion of the vehicle whose
    /// `[vehicles.companion]` names this process.
    #[arg(long)]
    scenario: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum CompanionError {
    #[error("{0}")]
    Scenario(String),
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
        |e| {
            matches!(
                e,
                CompanionError::Scenario(_) | CompanionError::ScenarioFile(_)
            )
        },
    )
}

/// The lap with the most kept points, for the record.
#[derive(Default)]
struct Showcase {
    t_s: f64,
    returns: Vec<Return>,
    kept: Vec<Point>,
}

fn run(args: &Args) -> Result<ClockExit, CompanionError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let name = &args.process.name;
    let Some((vehicle, companion)) = scenario.vehicles.iter().find_map(|v| {
        let companion = v.companion.as_ref()?;
        (v.companion_process().as_ref() == Some(name)).then_some((v, companion))
    }) else {
        return Err(CompanionError::Scenario(format!(
            "no vehicle has {name:?} as its companion (a [vehicles.companion] table makes `<vehicle>-companion`)"
        )));
    };
    let filter = FilterConfig::default();
    let out_dir = args.process.run_dir.join("tree-avoidance");
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| CompanionError::Io { path, source }
    };
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    let csv_path = out_dir.join(format!("{name}.csv"));
    let mut csv = BufWriter::new(if args.process.incarnation > 0 {
        std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(io(&csv_path))?
    } else {
        let mut file = File::create(&csv_path).map_err(io(&csv_path))?;
        writeln!(file, "t_s,returns,ranged,kept,bytes").map_err(io(&csv_path))?;
        file
    });

    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut scans = Subscriber::<LaserScan>::new(&ctx, &services::laser_scan(&vehicle.name))?;
    let mut port =
        Publisher::<SerialChunk>::new(&ctx, &services::serial(&vehicle.name, &companion.port))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!(
        vehicle = vehicle.name,
        port = companion.port,
        "companion ready"
    );

    let mut returns = Vec::with_capacity(ipc_schema::MAX_LASER_RETURNS);
    let mut kept = Vec::with_capacity(ipc_schema::MAX_LASER_RETURNS);
    let mut bytes = Vec::with_capacity(MAX_SERIAL_CHUNK_BYTES);
    let mut showcase = Showcase::default();
    let exit = participant.run(&ctx, |tick| -> Result<(), CompanionError> {
        let now = tick.sim_time_ns;
        while let Some(scan) = scans.receive(&ctx, now)? {
            returns.clear();
            returns.extend(
                scan.returns[..(scan.len as usize).min(scan.returns.len())]
                    .iter()
                    .map(|r| Return {
                        range_m: f64::from(r.range_m),
                        angle_rad: f64::from(r.angle_rad),
                        health: r.health,
                    }),
            );
            let count = filter.filter_lap(&returns, &mut kept);
            bytes.clear();
            // The frames hold ranges up to 65 m; eq. (12) keeps < l_M = 5 m.
            filter::encode_lap(&kept, &mut bytes)
                .map_err(|e| CompanionError::Scenario(format!("a kept point: {e}")))?;
            let mut chunk = SerialChunk {
                len: bytes.len() as u32,
                ..SerialChunk::default()
            };
            chunk.bytes[..bytes.len()].copy_from_slice(&bytes);
            port.send(chunk, now)?;
            let t_s = now as f64 * 1e-9;
            let ranged = returns.iter().filter(|r| r.health > 0).count();
            writeln!(
                csv,
                "{t_s},{},{ranged},{count},{}",
                returns.len(),
                bytes.len()
            )
            .map_err(io(&csv_path))?;
            if count > showcase.kept.len() {
                showcase = Showcase {
                    t_s,
                    returns: returns.clone(),
                    kept: kept.clone(),
                };
            }
        }
        Ok(())
    })?;
    csv.flush().map_err(io(&csv_path))?;
    let lap_path = out_dir.join(format!("{name}-lap.json"));
    let lap = json!({
        "t_s": showcase.t_s,
        "returns": showcase.returns.iter().map(|r| [r.range_m, r.angle_rad, f64::from(r.health)]).collect::<Vec<_>>(),
        "kept": showcase.kept.iter().map(|p| [p.range_m, p.angle_rad]).collect::<Vec<_>>(),
    });
    std::fs::write(&lap_path, lap.to_string()).map_err(io(&lap_path))?;
    tracing::info!(scans = ?scans.counts(), "companion stopped");
    Ok(exit)
}
