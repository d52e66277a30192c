//! Live faults: `lab fault RUN …` asks the supervisor of a running lab to fire a
//! process fault or change links now, and prints its reply. Link changes travel to
//! every process as `LinkOverride`s on a control service; on each link they apply
//! to the samples sent during the requested time from the moment the receiving
//! process learns of them.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use iceoryx2::prelude::{CallbackProgression, WaitSetBuilder, ipc};
use ipc_schema::{FaultReply, FaultRequest, FixedName, LinkOverride, LiveFault, services};
use runtime::ports::{Publisher, Subscriber, Wakeup};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};

use crate::env::RUN_FILE;

#[derive(clap::Args, Debug)]
pub struct FaultArgs {
    /// The run: its directory (with `run.json`) or its run id.
    run: String,
    #[command(subcommand)]
    fault: FaultCommand,
}

#[derive(clap::Subcommand, Debug)]
enum FaultCommand {
    /// SIGKILL a process (its restart policy applies).
    Kill { process: String },
    /// SIGTERM a process (a clean exit; its restart policy applies).
    Terminate { process: String },
    /// SIGSTOP a process for some sim time (realtime runs: in lockstep a stopped
    /// participant stops the clock; schedule pauses in `[[faults]]` instead).
    Pause {
        process: String,
        #[arg(long = "for", value_name = "SECONDS")]
        for_s: f64,
    },
    /// Cut links: "FROM -> TO" or "A <-> B".
    Partition {
        link: String,
        /// Sim seconds (default: to the end of the run).
        #[arg(long = "for", value_name = "SECONDS")]
        for_s: Option<f64>,
        /// Hold what is sent and release it when the partition ends.
        #[arg(long)]
        hold: bool,
        #[arg(long, default_value = "*")]
        service: String,
    },
    /// Switch links to a profile of the scenario's `[network.profiles]`.
    SetLink {
        link: String,
        profile: String,
        /// Sim seconds (default: to the end of the run).
        #[arg(long = "for", value_name = "SECONDS")]
        for_s: Option<f64>,
        #[arg(long, default_value = "*")]
        service: String,
    },
}

/// How long `lab fault` waits for the supervisor's reply (wall time).
const REPLY_TIMEOUT: Duration = Duration::from_secs(5);

/// `lab fault`: sends the request to the run's supervisor and prints its reply.
/// Exit status 0: done; 1: refused; 2: bad arguments or no lab answering.
pub fn fault(args: FaultArgs) -> ExitCode {
    match send(&args) {
        Ok(reply) if reply.accepted.value() => {
            say!("lab: {}", reply.message());
            ExitCode::SUCCESS
        }
        Ok(reply) => {
            eprintln!("error: refused: {}", reply.message());
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn name(field: &str, value: &str) -> Result<FixedName, String> {
    FixedName::new(value).ok_or_else(|| format!("{field} {value:?} is longer than 31 bytes"))
}

fn seconds_ns(value: Option<f64>) -> Result<u64, String> {
    match value {
        None => Ok(0),
        Some(s) if s.is_finite() && s > 0.0 => Ok((s * 1e9).round() as u64),
        Some(s) => Err(format!(
            "--for must be a positive number of seconds (got {s})"
        )),
    }
}

/// The ends of `"A -> B"` / `"A <-> B"`, and whether both ways.
fn parse_link(link: &str) -> Result<(String, String, bool), String> {
    let (both, (a, b)) = match (link.split_once("<->"), link.split_once("->")) {
        (Some(ends), _) => (true, ends),
        (None, Some(ends)) => (false, ends),
        (None, None) => {
            return Err(format!(
                "link must be \"FROM -> TO\" or \"A <-> B\" (got {link:?})"
            ));
        }
    };
    Ok((a.trim().to_owned(), b.trim().to_owned(), both))
}

fn set_link_fields(
    request: &mut FaultRequest,
    link: &str,
    for_s: Option<f64>,
    service: &str,
) -> Result<(), String> {
    let (from, to, both) = parse_link(link)?;
    request.from = name("link end", &from)?;
    request.to = name("link end", &to)?;
    request.both_ways = both.into();
    request.service = name("service pattern", service)?;
    request.for_ns = seconds_ns(for_s)?;
    Ok(())
}

fn request(fault: &FaultCommand) -> Result<FaultRequest, String> {
    let mut request = FaultRequest::default();
    match fault {
        FaultCommand::Kill { process } => {
            request.fault = LiveFault::Kill.into();
            request.process = name("process", process)?;
        }
        FaultCommand::Terminate { process } => {
            request.fault = LiveFault::Terminate.into();
            request.process = name("process", process)?;
        }
        FaultCommand::Pause { process, for_s } => {
            request.fault = LiveFault::Pause.into();
            request.process = name("process", process)?;
            request.for_ns = seconds_ns(Some(*for_s))?;
        }
        FaultCommand::Partition {
            link,
            for_s,
            hold,
            service,
        } => {
            set_link_fields(&mut request, link, *for_s, service)?;
            request.fault = LiveFault::Partition.into();
            request.hold = (*hold).into();
        }
        FaultCommand::SetLink {
            link,
            profile,
            for_s,
            service,
        } => {
            set_link_fields(&mut request, link, *for_s, service)?;
            request.fault = LiveFault::SetLink.into();
            request.profile = name("profile", profile)?;
        }
    }
    Ok(request)
}

/// The run id of `run`: a run directory's `run.json`, or `run` itself. Fails when
/// the directory names a lab that is no longer running.
fn run_id(run: &str) -> Result<(String, Option<PathBuf>), String> {
    let dir = Path::new(run);
    let file = dir.join(RUN_FILE);
    if !file.is_file() {
        return Ok((run.to_owned(), None));
    }
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let info: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let id = info["run_id"].as_str().unwrap_or_default().to_owned();
    let pid = info["pid"].as_i64().unwrap_or(0) as libc::pid_t;
    // SAFETY: kill(2) with signal 0 only checks that the process exists.
    if pid <= 0 || unsafe { libc::kill(pid, 0) } != 0 {
        return Err(format!(
            "the lab of {} (pid {pid}) is not running",
            dir.display()
        ));
    }
    Ok((id, Some(dir.to_owned())))
}

/// Sends the request and waits for the supervisor's reply (the publisher must stay
/// until the supervisor has taken the sample).
fn send(args: &FaultArgs) -> Result<FaultReply, String> {
    let request = request(&args.fault)?;
    let (run_id, run_dir) = run_id(&args.run)?;
    let ctx = ProcessContext::new(&ProcessArgs {
        run_id: run_id.clone(),
        name: format!("lab-fault-{}", std::process::id()),
        run_dir: run_dir.unwrap_or_else(std::env::temp_dir),
        seed: 0,
        incarnation: 0,
    })
    .map_err(|e| e.to_string())?;
    let text = |e: RuntimeError| e.to_string();
    let mut replies = Subscriber::new(&ctx, &services::fault_replies()).map_err(text)?;
    let reply_spec = services::fault_replies();
    let wakeup = Wakeup::new(&ctx, &reply_spec).map_err(text)?;
    let mut publisher = Publisher::new(&ctx, &services::fault_requests()).map_err(text)?;
    let seq = publisher.send(request, 0).map_err(text)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| e.to_string())?;
    let _guard = waitset
        .attach_notification(wakeup.listener())
        .map_err(|e| e.to_string())?;
    let started = Instant::now();
    while started.elapsed() < REPLY_TIMEOUT {
        while let Some(reply) = replies.receive(&ctx, 0).map_err(text)? {
            if reply.request_source == ctx.source_id && reply.request_seq == seq {
                return Ok(reply);
            }
        }
        let _ = waitset.wait_and_process_once_with_timeout(
            |_| CallbackProgression::Continue,
            Duration::from_millis(100),
        );
        wakeup.clear().map_err(text)?;
    }
    Err(format!(
        "no answer from the lab of run {run_id} within {REPLY_TIMEOUT:?}: is it running?"
    ))
}

/// The supervisor's end: takes requests, distributes link changes, replies.
pub struct LiveFaults {
    requests: Subscriber<FaultRequest>,
    replies: Publisher<FaultReply>,
    overrides: Publisher<LinkOverride>,
}

impl LiveFaults {
    pub fn new(ctx: &ProcessContext) -> Result<Self, RuntimeError> {
        Ok(Self {
            requests: Subscriber::new(ctx, &services::fault_requests())?,
            replies: Publisher::new(ctx, &services::fault_replies())?,
            overrides: Publisher::new(ctx, &services::link_overrides())?,
        })
    }

    /// Tells the requester what became of its request.
    pub fn reply(&mut self, request: &FaultRequest, accepted: bool, message: &str, now_ns: u64) {
        let reply = FaultReply::new(&request.header, accepted, message);
        if let Err(e) = self.replies.send(reply, now_ns) {
            tracing::warn!("lab fault reply: {e}");
        }
    }

    /// The requests that arrived.
    pub fn requests(&mut self, ctx: &ProcessContext, now_ns: u64) -> Vec<FaultRequest> {
        let mut requests = Vec::new();
        while let Ok(Some(request)) = self.requests.receive(ctx, now_ns) {
            requests.push(request);
        }
        // Processes that started since the last change get the recent ones.
        if let Err(e) = self.overrides.serve_late_subscribers() {
            tracing::warn!("link overrides: {e}");
        }
        requests
    }

    /// Sends a link request's rules to every process.
    pub fn change_links(
        &mut self,
        request: &FaultRequest,
        now_ns: u64,
    ) -> Result<Vec<String>, RuntimeError> {
        let mut directions = vec![(request.from, request.to)];
        if request.both_ways.value() {
            directions.push((request.to, request.from));
        }
        let mut links = Vec::new();
        for (from, to) in directions {
            let rule = LinkOverride {
                from,
                to,
                service: request.service,
                profile: match request.fault.value() {
                    LiveFault::SetLink => request.profile,
                    _ => FixedName::default(),
                },
                hold: request.hold,
                for_ns: request.for_ns,
                ..LinkOverride::default()
            };
            self.overrides.send(rule, now_ns)?;
            links.push(format!("{} -> {}", from.as_str(), to.as_str()));
        }
        Ok(links)
    }
}
