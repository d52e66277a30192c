//! `lab replay RUN_DIR --process NAME`: one process of a recorded run, its real
//! binary, alone against the recording (as openpilot's process replay guards its
//! processes). `lab` stands in for the world and every other process: it drives
//! the clock in lockstep with the recorded ticks and, before each tick, sends the
//! recorded samples the process received then, byte for byte, headers and all, so
//! the process's own fault layer decides as it did. It taps what the process sends
//! and compares it with what it sent in the run: the first divergence (service,
//! tick, sample, where in the sample, both values), or "identical".
//!
//! `--debug NAME` starts it under a debugger on the terminal and `--external NAME`
//! leaves it to the user (the printed command); the clock waits while it is
//! stopped. What is replayed is the process's first incarnation: faults that killed or
//! paused it in the run are not injected, so its outputs after such a fault differ.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ipc_schema::services::{SampleType, ServiceId, ServiceVisitor};
use ipc_schema::wire::{self, TypeInfo};
use ipc_schema::{
    ClockMode, ClockTick, CloudHeader, Header, MAX_CLOUD_POINTS, Point, ServiceSpec, sample_bytes,
    sample_from_bytes,
};
use runtime::clock::{ClockDriver, ClockExit, ClockPlan};
use runtime::namespace::RunNamespace;
use runtime::ports::{CloudPublisher, Publisher, Tap};
use runtime::{ProcessArgs, ProcessContext, RuntimeError, source_id};
use scenario::{ProcessRole, Scenario};
use serde_json::json;

use crate::child::{Child, Debugger, Identity, external_instructions};
use crate::plan::{self, Overrides};

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The run directory of a recorded run (`lab run --record`).
    run_dir: PathBuf,
    /// The process to replay (`--debug NAME` or `--external NAME` may name it instead).
    #[arg(long, required_unless_present_any = ["debug", "external"])]
    process: Option<String>,
    /// Replay the process under a debugger on this terminal; the recording's clock
    /// waits while it is stopped. The replay's exit status is then the debugger's.
    #[arg(long, value_name = "NAME", conflicts_with = "external")]
    debug: Option<String>,
    /// The debugger for `--debug`.
    #[arg(long, value_enum, default_value = "gdb")]
    debugger: Debugger,
    /// Leave the process to the user: print its command and environment, and replay
    /// the recording to it once it joins.
    #[arg(long, value_name = "NAME")]
    external: Option<String>,
    /// The scenario the process is given (default: the run's
    /// `scenario.resolved.toml`); a changed one shows where behaviour moves.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Where the replay writes its logs and `replay.json` (default:
    /// RUN_DIR/replay-NAME).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// How the replayed process is started.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    Spawned,
    Debugged(Debugger),
    External,
}

impl ReplayArgs {
    /// The process replayed and how it is started.
    fn target(&self) -> Result<(&str, Start), String> {
        let (named, start) = match (&self.debug, &self.external) {
            (Some(name), _) => (Some(name.as_str()), Start::Debugged(self.debugger)),
            (None, Some(name)) => (Some(name.as_str()), Start::External),
            (None, None) => (None, Start::Spawned),
        };
        match (self.process.as_deref(), named) {
            (Some(process), Some(named)) if process != named => Err(format!(
                "--process {process} and --debug/--external {named} name two processes: a replay runs one"
            )),
            (Some(name), _) | (None, Some(name)) => Ok((name, start)),
            (None, None) => Err("name the process to replay: --process NAME".into()),
        }
    }
}

/// The encoding of the recording's exact-bytes channels.
const RAW_ENCODING: &str = "fleetlab/repr-c";

/// One message of a recording's raw channels.
struct Recorded {
    service: String,
    id: ServiceId,
    header: Header,
    bytes: Vec<u8>,
}

fn read_recording(path: &Path) -> Result<Vec<Recorded>, String> {
    let file = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let stream = mcap::MessageStream::new(&file).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut messages = Vec::new();
    for message in stream {
        let message = message.map_err(|e| format!("{}: {e}", path.display()))?;
        if message.channel.message_encoding != RAW_ENCODING {
            continue;
        }
        let service = message.channel.topic.clone();
        let (Some(id), Some(header)) = (
            ServiceId::parse(&service),
            Header::of_sample_bytes(&message.data),
        ) else {
            return Err(format!(
                "{}: a message on {service:?} is not a fleetlab sample",
                path.display()
            ));
        };
        messages.push(Recorded {
            service,
            id,
            header,
            bytes: message.data.into_owned(),
        });
    }
    Ok(messages)
}

/// Where two versions of one sample of `info` first differ, if they do: the
/// field and both values.
fn field_difference(info: &'static TypeInfo, recorded: &[u8], replayed: &[u8]) -> Option<String> {
    match wire::first_difference(info, recorded, replayed) {
        Ok(Some((ours, theirs))) => Some(format!(
            "{} {}: recorded {}, replayed {}",
            info.name, ours.path, ours.value, theirs.value
        )),
        Ok(None) => None,
        Err(_) => first_difference(recorded, replayed),
    }
}

/// Where two versions of one sample first differ, if they do, by byte.
pub fn first_difference(recorded: &[u8], replayed: &[u8]) -> Option<String> {
    if recorded.len() != replayed.len() {
        return Some(format!(
            "{} bytes recorded, {} replayed",
            recorded.len(),
            replayed.len()
        ));
    }
    let at = recorded.iter().zip(replayed).position(|(a, b)| a != b)?;
    // The 8-byte word around it, as the f64 most sample fields are.
    let word = at / 8 * 8;
    let value = |bytes: &[u8]| -> String {
        match bytes.get(word..word + 8) {
            Some(b) => {
                let b: [u8; 8] = b.try_into().expect("8 bytes");
                format!(
                    "{:e} (0x{:016x})",
                    f64::from_le_bytes(b),
                    u64::from_le_bytes(b)
                )
            }
            None => format!("byte 0x{:02x}", bytes[at]),
        }
    };
    let place = if at < size_of::<Header>() {
        "the header"
    } else {
        "the payload"
    };
    Some(format!(
        "byte {at} ({place}; word at {word}): recorded {}, replayed {}",
        value(recorded),
        value(replayed)
    ))
}

/// Sends recorded samples of one service.
trait Resend {
    fn send(&mut self, bytes: &[u8]) -> Result<(), RuntimeError>;
}

struct SampleResend<P: SampleType>(Publisher<P>);

impl<P: SampleType> Resend for SampleResend<P> {
    fn send(&mut self, bytes: &[u8]) -> Result<(), RuntimeError> {
        let sample = sample_from_bytes::<P>(bytes)
            .ok_or_else(|| RuntimeError::service("replay", "decode", "a sample of another size"))?;
        self.0.send_as_recorded(sample)
    }
}

struct CloudResend(CloudPublisher);

impl Resend for CloudResend {
    fn send(&mut self, bytes: &[u8]) -> Result<(), RuntimeError> {
        let split = size_of::<CloudHeader>().min(bytes.len());
        let header = sample_from_bytes::<CloudHeader>(&bytes[..split])
            .ok_or_else(|| RuntimeError::service("replay", "decode", "a truncated cloud"))?;
        self.0.send_as_recorded(header, &bytes[split..])
    }
}

/// Takes the samples sent on one service, as bytes.
trait Take {
    fn take(&mut self) -> Result<Vec<Vec<u8>>, RuntimeError>;
}

impl<P: SampleType> Take for Tap<P> {
    fn take(&mut self) -> Result<Vec<Vec<u8>>, RuntimeError> {
        let mut taken = Vec::new();
        while let Some(sample) = self.receive()? {
            taken.push(sample_bytes(sample.payload()).to_vec());
        }
        Ok(taken)
    }
}

impl Take for Tap<[Point], CloudHeader> {
    fn take(&mut self) -> Result<Vec<Vec<u8>>, RuntimeError> {
        let mut taken = Vec::new();
        while let Some(sample) = self.receive()? {
            let mut bytes = sample_bytes(sample.user_header()).to_vec();
            bytes.extend_from_slice(sample_bytes(sample.payload()));
            taken.push(bytes);
        }
        Ok(taken)
    }
}

struct OpenResend<'a>(&'a ProcessContext);

impl ServiceVisitor for OpenResend<'_> {
    type Output = Result<Box<dyn Resend>, RuntimeError>;
    fn samples<P: SampleType>(self, spec: ServiceSpec<P>) -> Self::Output {
        Ok(Box::new(SampleResend(Publisher::new(self.0, &spec)?)))
    }
    fn clouds(self, spec: ServiceSpec<[Point], CloudHeader>) -> Self::Output {
        Ok(Box::new(CloudResend(CloudPublisher::new(
            self.0,
            &spec,
            MAX_CLOUD_POINTS,
        )?)))
    }
}

struct OpenTake<'a>(&'a ProcessContext);

impl ServiceVisitor for OpenTake<'_> {
    /// The tap, and the payload's field table (none for a cloud, compared by byte).
    type Output = Result<(Box<dyn Take>, Option<&'static TypeInfo>), RuntimeError>;
    fn samples<P: SampleType>(self, spec: ServiceSpec<P>) -> Self::Output {
        Ok((Box::new(Tap::new(self.0, &spec)?), Some(&P::INFO)))
    }
    fn clouds(self, spec: ServiceSpec<[Point], CloudHeader>) -> Self::Output {
        Ok((Box::new(Tap::cloud(self.0, &spec)?), None))
    }
}

/// The first place the replay left the run, and how many samples differed.
#[derive(Default)]
struct Comparison {
    /// Per output service: the recorded samples, and how many replayed ones were seen.
    expected: BTreeMap<String, (Vec<Vec<u8>>, usize)>,
    /// Per output service of fixed-size samples: the payload's field table.
    layouts: BTreeMap<String, &'static TypeInfo>,
    compared: u64,
    differing: u64,
    /// `(stamp, service, sample index, what differs)` of the earliest divergence.
    first: Option<(u64, String, usize, String)>,
}

impl Comparison {
    fn note(&mut self, stamp_ns: u64, service: &str, index: usize, detail: String) {
        self.differing += 1;
        if self.first.as_ref().is_none_or(|f| stamp_ns < f.0) {
            self.first = Some((stamp_ns, service.to_owned(), index, detail));
        }
    }

    fn replayed(&mut self, service: &str, bytes: Vec<u8>) {
        let Some((expected, seen)) = self.expected.get_mut(service) else {
            return;
        };
        let index = *seen;
        *seen += 1;
        self.compared += 1;
        let stamp = Header::of_sample_bytes(&bytes).map_or(0, |h| h.stamp_ns);
        let detail = match expected.get(index) {
            Some(recorded) => match self.layouts.get(service) {
                Some(info) => field_difference(info, recorded, &bytes),
                None => first_difference(recorded, &bytes),
            },
            None => Some("the replay sent a sample the run did not".to_owned()),
        };
        if let Some(detail) = detail {
            self.note(stamp, service, index, detail);
        }
    }

    /// Recorded samples the replay never sent.
    fn missing(&mut self) {
        let missing: Vec<(u64, String, usize)> = self
            .expected
            .iter()
            .filter_map(|(service, (expected, seen))| {
                let header = Header::of_sample_bytes(expected.get(*seen)?)?;
                Some((header.stamp_ns, service.clone(), *seen))
            })
            .collect();
        for (stamp, service, index) in missing {
            self.note(
                stamp,
                &service,
                index,
                "the replay never sent this sample".into(),
            );
        }
    }
}

pub fn replay(args: ReplayArgs) -> ExitCode {
    match replay_inner(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `Ok(true)` when the replay is identical.
fn replay_inner(args: &ReplayArgs) -> Result<bool, String> {
    let (name, start) = args.target()?;
    let scenario_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| args.run_dir.join("scenario.resolved.toml"));
    let scenario = Scenario::from_path(&scenario_path).map_err(|e| e.to_string())?;
    let record_path = args.run_dir.join("record.mcap");
    let recording = read_recording(&record_path)?;
    let launches = plan::plan(&scenario, &scenario_path, &Overrides::default());
    let world = launches
        .iter()
        .find(|l| l.process.role == ProcessRole::World)
        .map(|l| l.name().to_owned())
        .unwrap_or_else(|| "world".to_owned());
    let launch = launches
        .iter()
        .find(|l| l.name() == name)
        .filter(|l| !matches!(l.process.role, ProcessRole::World | ProcessRole::Recorder))
        .ok_or_else(|| {
            format!(
                "{:?} is not a process of {} that a replay can run (not the world or the recorder)",
                name,
                scenario_path.display()
            )
        })?;
    let me = source_id(name);
    // The world's own samples at t_k precede tick k; everyone else's answer a tick.
    let world_sources = [source_id(&world), source_id(scenario::MOCAP_STATION)];
    let ticks: Vec<ClockTick> = recording
        .iter()
        .filter(|m| m.id == ServiceId::Clock)
        .filter_map(|m| sample_from_bytes::<ClockTick>(&m.bytes))
        .collect();
    let (Some(first), Some(last)) = (ticks.first(), ticks.last()) else {
        return Err(format!(
            "{}: no clock ticks recorded",
            record_path.display()
        ));
    };
    if first.tick != 0 {
        return Err(format!(
            "{}: the recording starts at tick {}",
            record_path.display(),
            first.tick
        ));
    }
    let mut comparison = Comparison::default();
    let mut inputs: Vec<&Recorded> = Vec::new();
    for message in &recording {
        if message.id.is_lab_control() || message.id == ServiceId::Clock {
            continue;
        }
        if message.header.source == me {
            if message.header.incarnation == 0 {
                comparison
                    .expected
                    .entry(message.service.clone())
                    .or_default()
                    .0
                    .push(message.bytes.clone());
            }
        } else {
            inputs.push(message);
        }
    }
    // Release order: by stamp, the world's samples of a tick before the others'.
    inputs.sort_by_key(|m| (m.header.stamp_ns, !world_sources.contains(&m.header.source)));

    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join(format!("replay-{name}")));
    std::fs::create_dir_all(out.join("logs")).map_err(|e| format!("{}: {e}", out.display()))?;
    let run_id = format!("rp{}", std::process::id());
    let namespace = RunNamespace::new(&run_id).map_err(|e| e.to_string())?;
    let _lock = namespace.lock().map_err(|e| e.to_string())?;
    let result = drive(
        Replayed {
            name,
            start,
            launch,
        },
        &world,
        &run_id,
        &out,
        &scenario,
        &ticks,
        &inputs,
        &mut comparison,
    );
    let _ = namespace.remove_resources();
    let status = result?;
    comparison.missing();

    // An external process's exit is not ours to see: its final ack ends it.
    let ended_well = status.is_none_or(|s| s.success());
    let exit = status.map_or_else(|| "external".to_owned(), crate::child::describe);
    let identical = comparison.first.is_none() && ended_well;
    let report = json!({
        "process": name,
        "recording": record_path,
        "scenario": scenario_path,
        "identical": identical,
        "exit": exit,
        "compared": comparison.compared,
        "differing": comparison.differing,
        "first_divergence": comparison.first.as_ref().map(|(stamp, service, index, detail)| json!({
            "service": service,
            "tick": stamp / last.tick_period_ns.max(1),
            "t_s": *stamp as f64 * 1e-9,
            "sample": index,
            "detail": detail,
        })),
    });
    let report_path = out.join("replay.json");
    std::fs::write(&report_path, format!("{report:#}\n"))
        .map_err(|e| format!("{}: {e}", report_path.display()))?;
    let mut stdout = std::io::stdout();
    match &comparison.first {
        None if ended_well => {
            let _ = writeln!(
                stdout,
                "{}: identical ({} samples compared over {} ticks)",
                name,
                comparison.compared,
                last.tick + 1
            );
        }
        None => {
            let _ = writeln!(stdout, "{name}: {exit}");
        }
        Some((stamp, service, index, detail)) => {
            let _ = writeln!(
                stdout,
                "{}: first divergence on {service} at tick {} (t = {:.3} s), sample {index}: {detail} ({} of {} samples differ)",
                name,
                stamp / last.tick_period_ns.max(1),
                *stamp as f64 * 1e-9,
                comparison.differing,
                comparison.compared,
            );
        }
    }
    let _ = writeln!(stdout, "replay written to {}", report_path.display());
    Ok(identical)
}

/// The process a replay runs.
struct Replayed<'a> {
    name: &'a str,
    start: Start,
    launch: &'a crate::plan::Launch,
}

/// Runs the process against the recording; its exit status (`None` when it is
/// external).
#[allow(clippy::too_many_arguments)]
fn drive(
    replayed: Replayed<'_>,
    world: &str,
    run_id: &str,
    out: &Path,
    scenario: &Scenario,
    ticks: &[ClockTick],
    inputs: &[&Recorded],
    comparison: &mut Comparison,
) -> Result<Option<std::process::ExitStatus>, String> {
    let runtime_error = |e: RuntimeError| e.to_string();
    let ctx = ProcessContext::new(&ProcessArgs {
        run_id: run_id.to_owned(),
        name: world.to_owned(),
        run_dir: out.to_owned(),
        seed: scenario.seed,
        incarnation: 0,
    })
    .map_err(runtime_error)?;
    let mut senders: BTreeMap<&str, Box<dyn Resend>> = BTreeMap::new();
    for input in inputs {
        if !senders.contains_key(input.service.as_str()) {
            let sender = input.id.visit(OpenResend(&ctx)).map_err(runtime_error)?;
            senders.insert(&input.service, sender);
        }
    }
    let mut takers: Vec<(String, Box<dyn Take>)> = Vec::new();
    let services: Vec<String> = comparison.expected.keys().cloned().collect();
    for service in services {
        let id = ServiceId::parse(&service).expect("recorded services parse");
        let (taker, layout) = id.visit(OpenTake(&ctx)).map_err(runtime_error)?;
        if let Some(info) = layout {
            comparison.layouts.insert(service.clone(), info);
        }
        takers.push((service, taker));
    }
    let last = ticks.last().expect("ticks were checked");
    let mut driver = ClockDriver::new(
        &ctx,
        ClockPlan {
            mode: ClockMode::Lockstep,
            tick_period_ns: last.tick_period_ns,
            final_tick: Some(last.tick),
            participants: vec![replayed.name.to_owned()],
            ..ClockPlan::default()
        },
    )
    .map_err(runtime_error)?;
    driver.ready().map_err(runtime_error)?;

    let identity = Identity {
        run_id,
        run_dir: out,
        seed: scenario.seed,
    };
    // A process that dies ends the replay: its exit wakes the clock's wait as a
    // termination request would.
    let finished = Arc::new(AtomicBool::new(false));
    let watch = |debugger: Option<Debugger>| -> Result<_, String> {
        let mut child = Child::spawn(replayed.launch, &identity, 0, &[], debugger)
            .map_err(|e| e.to_string())?;
        let pid = child.pid();
        let finished = Arc::clone(&finished);
        let watcher = std::thread::spawn(move || {
            let status = child.wait();
            if !finished.load(Ordering::SeqCst) {
                // SAFETY: raise(2) with a valid signal number.
                unsafe { libc::raise(libc::SIGTERM) };
            }
            status
        });
        Ok((pid, watcher))
    };
    let watched = match replayed.start {
        Start::Spawned => Some(watch(None)?),
        Start::Debugged(debugger) => Some(watch(Some(debugger))?),
        Start::External => {
            say!(
                "{}",
                external_instructions(replayed.launch, &identity, 0, &[])
            );
            None
        }
    };

    let mut next_input = 0;
    let exit = driver.run(&ctx, |_tick, sim_time_ns| -> Result<(), RuntimeError> {
        for (service, taker) in &mut takers {
            for bytes in taker.take()? {
                comparison.replayed(service, bytes);
            }
        }
        while let Some(input) = inputs.get(next_input) {
            let world_sample = input.header.stamp_ns == sim_time_ns;
            if input.header.stamp_ns > sim_time_ns
                || (world_sample && !is_world_source(input, world))
            {
                break;
            }
            senders
                .get_mut(input.service.as_str())
                .expect("a sender per input service")
                .send(&input.bytes)?;
            next_input += 1;
        }
        Ok(())
    });
    finished.store(true, Ordering::SeqCst);
    let signal = |signal| {
        if let Some((pid, _)) = &watched {
            // SAFETY: kill(2) of our own child, which may be gone already.
            unsafe { libc::kill(*pid as i32, signal) };
        }
    };
    let exit = exit.inspect_err(|_| signal(libc::SIGKILL));
    if matches!(exit, Ok(ClockExit::Terminated)) {
        signal(libc::SIGTERM);
    }
    let status = match watched {
        Some((_, watcher)) => Some(
            watcher
                .join()
                .map_err(|_| "the process watcher panicked".to_owned())?
                .map_err(|e| e.to_string())?,
        ),
        None => None,
    };
    exit.map_err(|e| e.to_string())?;
    // What the process sent after the final tick.
    for (service, taker) in &mut takers {
        for bytes in taker.take().map_err(runtime_error)? {
            comparison.replayed(service, bytes);
        }
    }
    Ok(status)
}

fn is_world_source(input: &Recorded, world: &str) -> bool {
    [world, scenario::MOCAP_STATION]
        .iter()
        .any(|name| source_id(name) == input.header.source)
}

#[cfg(test)]
mod tests {
    use super::{Debugger, ReplayArgs, Start, first_difference};
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        replay: ReplayArgs,
    }

    fn target(words: &[&str]) -> Result<(String, Start), String> {
        let cli = Cli::try_parse_from(["lab", "run-dir"].iter().chain(words))
            .map_err(|e| e.to_string())?;
        let (name, start) = cli.replay.target()?;
        Ok((name.to_owned(), start))
    }

    #[test]
    fn the_replayed_process_is_named_once_by_process_debug_or_external() {
        let named = |name: &str, start| Ok((name.to_owned(), start));
        assert_eq!(target(&["--process", "a"]), named("a", Start::Spawned));
        assert_eq!(
            target(&["--debug", "a", "--debugger", "lldb"]),
            named("a", Start::Debugged(Debugger::Lldb))
        );
        assert_eq!(
            target(&["--process", "a", "--external", "a"]),
            named("a", Start::External)
        );
        assert!(
            target(&["--process", "a", "--debug", "b"])
                .unwrap_err()
                .contains("two processes")
        );
        assert!(target(&[]).is_err());
        assert!(target(&["--debug", "a", "--external", "a"]).is_err());
    }

    #[test]
    fn the_first_difference_names_its_byte_and_both_words() {
        let recorded: Vec<u8> = (0..48).collect();
        assert_eq!(first_difference(&recorded, &recorded), None);
        let mut replayed = recorded.clone();
        replayed[41] ^= 1;
        let detail = first_difference(&recorded, &replayed).unwrap();
        assert!(
            detail.starts_with("byte 41 (the payload; word at 40)"),
            "{detail}"
        );
        assert!(
            first_difference(&recorded, &replayed[..40])
                .unwrap()
                .contains("40 replayed")
        );
        replayed[3] ^= 1;
        assert!(
            first_difference(&recorded, &replayed)
                .unwrap()
                .contains("the header")
        );
    }
}
