//! `recorder`: records a `[record]` run to `RUN_DIR/record.mcap`.
//!
//! Started last, once every other process is ready, it finds the run's services
//! (iceoryx2's service list, named by `ipc_schema::services::ServiceId`), taps the
//! ones `[record]` names — zero-copy, before any fault layer, counted in no link
//! report — and follows the clock as a lockstep observer: the world runs at most
//! one tick ahead of it, so it never falls behind and never lengthens a tick, and
//! a run recorded is the run unrecorded, sample for sample. Each sample is written with its exact bytes on a channel named
//! after its service (for replay) and, where one fits, as a Foxglove message
//! (`viz`), stamped with the sim time it was sent at. An MCAP writer thread does
//! the encoding and compression, off the tick. After the final tick it takes what
//! the other processes still send until their publishers are gone, then writes
//! `RUN_DIR/record.json`: per service, messages, bytes, and samples missed.

mod streams;
mod viz;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Parser;
use foxglove::messages::{FrameTransform, SceneUpdate};
use foxglove::{Channel, McapCompression, McapWriteOptions, McapWriter};
use iceoryx2::prelude::*;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;
use ipc_schema::services::ServiceId;
use runtime::clock::{ClockExit, Participant};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::Scenario;
use serde_json::json;

use crate::streams::{Job, Stream};

/// How long after the final tick the recorder waits for the others' last samples.
const FINISH_BOUND: Duration = Duration::from_secs(4);
/// Jobs queued for the writer before a tick waits for it: about 200 ticks of a
/// run's services, so the low-priority writer can fall behind through a busy
/// stretch (at most ~40 depth clouds, 16 MB, held).
const WRITER_QUEUE: usize = 4096;

#[derive(Parser)]
#[command(about = "Records a run's services to RUN_DIR/record.mcap")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; its `[record]` table says what to record.
    #[arg(long)]
    scenario: PathBuf,
}

#[derive(Debug, thiserror::Error)]
enum RecorderError {
    #[error("{0}")]
    Scenario(String),
    #[error(transparent)]
    ScenarioFile(#[from] scenario::ScenarioErrors),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| {
            matches!(
                e,
                RecorderError::Scenario(_) | RecorderError::ScenarioFile(_)
            )
        },
    )
}

/// The run's publish-subscribe services the recording holds, by name.
fn recorded_services(
    ctx: &ProcessContext,
    record: &scenario::Record,
) -> Result<Vec<ServiceId>, RuntimeError> {
    let mut found = Vec::new();
    ipc::Service::list(ctx.node.config(), |service| {
        let name = service.static_details.name().to_string();
        if matches!(
            service.static_details.messaging_pattern(),
            StaticPattern::PublishSubscribe(_)
        ) && let Some(id) = ServiceId::parse(&name)
            && record.includes(&name, id.is_lab_control())
        {
            found.push((name, id));
        }
        CallbackProgression::Continue
    })
    .map_err(|e| RuntimeError::iceoryx("list the run's services", e))?;
    found.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(found.into_iter().map(|(_, id)| id).collect())
}

fn run(args: &Args) -> Result<ClockExit, RecorderError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let record = scenario.record.clone().ok_or_else(|| {
        RecorderError::Scenario(format!(
            "{} has no [record] table: there is nothing to record",
            args.scenario.display()
        ))
    })?;
    // A restarted recorder keeps what its predecessor wrote.
    let path_now = match args.process.incarnation {
        0 => args.process.run_dir.join("record.mcap"),
        n => args.process.run_dir.join(format!("record.{n}.mcap")),
    };
    let write_error = |message: String| RecorderError::Write {
        path: path_now.clone(),
        message,
    };
    // LZ4: fast enough for every cloud of a lockstep run (zstd was not).
    let options = McapWriteOptions::new()
        .compression(Some(McapCompression::Lz4))
        // Each LZ4 chunk carries its own content checksum: a CRC of it is redundant.
        .calculate_chunk_crcs(false)
        .profile("fleetlab");
    // A run directory used before may hold an older recording: it is replaced.
    let file = std::fs::File::create(&path_now).map_err(|e| write_error(e.to_string()))?;
    let mcap = McapWriter::with_options(options)
        .create(std::io::BufWriter::new(file))
        .map_err(|e| write_error(e.to_string()))?;

    let ctx = ProcessContext::new(&args.process)?;
    let tf = Arc::new(Channel::<FrameTransform>::new("/tf"));
    let mut streams: Vec<Box<dyn Stream>> = recorded_services(&ctx, &record)?
        .iter()
        .map(|id| streams::open(&ctx, id, record.foxglove, record.cloud_every, &tf))
        .collect::<Result<_, _>>()?;
    if record.foxglove {
        Channel::<SceneUpdate>::new("/world/obstacles")
            .log_with_time(&viz::obstacles(&scenario.world.obstacles), 0u64);
    }

    let (jobs, queue) = crossbeam_channel::bounded::<Job>(WRITER_QUEUE);
    let writer = std::thread::Builder::new()
        .name("mcap-writer".into())
        .spawn(move || {
            lower_priority();
            queue.into_iter().for_each(|job| job());
        })
        .map_err(|e| write_error(format!("cannot start the writer thread: {e}")))?;
    let mut send = |job: Job| {
        // The writer ends only when this sender is dropped.
        let _ = jobs.send(job);
    };

    let mut participant = Participant::observer(&ctx)?;
    participant.ready()?;
    tracing::info!(services = streams.len(), path = %path_now.display(), "recording");
    let exit = participant.run(&ctx, |_tick| -> Result<(), RecorderError> {
        for stream in &mut streams {
            stream.drain(&mut send)?;
        }
        Ok(())
    })?;

    // The others answer the final tick after the recorder saw it: take their last
    // samples until their publishers are gone (the lab's own control services
    // have the recorder itself as a publisher).
    let started = Instant::now();
    loop {
        for stream in &mut streams {
            stream.drain(&mut send)?;
        }
        let waiting = streams
            .iter()
            .filter(|s| s.publishers() > 0 && !is_lab_control(s.counts().service.as_str()))
            .count();
        if waiting == 0 || exit == ClockExit::Terminated {
            break;
        }
        if started.elapsed() > FINISH_BOUND {
            tracing::warn!(
                waiting,
                "services still have publishers {FINISH_BOUND:?} after the final tick: \
                 the recording may miss their last samples"
            );
            break;
        }
        ctx.node.try_cleanup_dead_nodes();
        if ctx.node.wait(Duration::from_millis(5)).is_err() {
            break;
        }
    }
    drop(jobs);
    writer
        .join()
        .map_err(|_| write_error("the writer thread panicked".into()))?;
    mcap.close().map_err(|e| write_error(e.to_string()))?;

    let counts: Vec<_> = streams.iter().map(|s| s.counts().clone()).collect();
    let report = json!({
        "file": path_now.file_name().map(|f| f.to_string_lossy().into_owned()),
        "complete": exit == ClockExit::Finished && counts.iter().all(|c| c.missed == 0),
        "foxglove": record.foxglove,
        "cloud_every": record.cloud_every,
        "services": counts,
    });
    let report_path = args.process.run_dir.join(if args.process.incarnation > 0 {
        format!("record.{}.json", args.process.incarnation)
    } else {
        "record.json".to_owned()
    });
    std::fs::write(&report_path, format!("{report:#}\n")).map_err(|e| RecorderError::Write {
        path: report_path,
        message: e.to_string(),
    })?;
    Ok(exit)
}

/// Gives the calling thread the lowest nice value (19): the writer's encoding and
/// compression take the cores' spare time between the lab's ticks instead of
/// competing with the world and the vehicles inside them, and when it cannot
/// keep up its queue fills, the recorder's tick waits, and the lab slows to its
/// pace. Not `SCHED_IDLE`: a machine kept busy by other work (parallel tests, a
/// sweep) would starve an idle-class writer for ever, the recorder would block
/// on its full queue and miss its heartbeat deadline.
fn lower_priority() {
    // SAFETY: plain syscalls on the calling thread (its thread id).
    let failed = unsafe {
        let thread = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS as _, thread, 19) != 0
    };
    if failed {
        tracing::debug!(error = %std::io::Error::last_os_error(), "the writer keeps its priority");
    }
}

fn is_lab_control(service: &str) -> bool {
    ServiceId::parse(service).is_some_and(|id| id.is_lab_control())
}
