//! `lab run`: start the scenario's processes in order, each ready before the next;
//! supervise them (restart policies, backoff, intensity, liveness); stop in reverse
//! order; clean the run's shared memory; write the summary.

use std::io::IsTerminal;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::prelude::{CallbackProgression, SignalHandlingMode, WaitSet, WaitSetBuilder, ipc};
use ipc_schema::{ClockTick, Heartbeat, LiveFault, ProcessState, services};
use runtime::namespace::RunLock;
use runtime::ports::{Subscriber, Wakeup};
use runtime::{ProcessArgs, ProcessContext, RunNamespace, RuntimeError};
use scenario::{ClockMode, ProcessRole, RestartPolicy, Scenario};
use serde_json::json;

use crate::checks;
use crate::child::{Child, Debugger, Identity, describe, external_instructions};
use crate::events::EventLog;
use crate::inject::{Action, Injected, Injector};
use crate::live::LiveFaults;
use crate::plan::{self, Launch, Overrides};
use crate::policy::{Decision, ExitKind, Liveness, RestartTracker};

/// Wall time the other processes have to finish after the world's final tick.
const FINISH_GRACE: Duration = Duration::from_secs(5);
/// How often the supervisor looks at its deadlines while it waits (a heartbeat
/// or a child's exit wakes it at once).
const WATCH_PERIOD: Duration = Duration::from_millis(20);
/// How often the status line is redrawn.
const STATUS_PERIOD: Duration = Duration::from_millis(500);

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ModeArg {
    Lockstep,
    Realtime,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scenario file.
    scenario: PathBuf,
    /// Run seed (default: the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Clock mode (default: the scenario's).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Sim seconds to run (default: the scenario's duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Run directory (default: runs/RUN_ID).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run id (default: scenario name, time and pid).
    #[arg(long)]
    run_id: Option<String>,
    /// Leave this process to the user: print its command and environment, wait for it.
    #[arg(long, value_name = "NAME")]
    external: Vec<String>,
    /// Start this process under a debugger (on this terminal), liveness suspended.
    #[arg(long, value_name = "NAME")]
    debug: Option<String>,
    /// The debugger for `--debug`.
    #[arg(long, value_enum, default_value = "gdb")]
    debugger: Debugger,
    /// No status line.
    #[arg(long)]
    quiet: bool,
    /// Record the run to `RUN_DIR/record.mcap` (the scenario's `[record]`
    /// table, or its defaults: every service, every cloud, Foxglove views).
    #[arg(long)]
    record: bool,
    /// Leave out the checks' comparisons with other scenarios' runs (a compared
    /// run itself is run so, so that comparisons never nest).
    #[arg(long, hide = true)]
    no_compare: bool,
}

/// How the run ended, before shutdown.
#[derive(Debug, Clone, PartialEq)]
enum Outcome {
    Finished,
    Interrupted,
    Failed(String),
}

pub fn run(mut args: RunArgs) -> ExitCode {
    let scenario = match Scenario::from_path_with(&args.scenario, plan::preflight(&args.scenario)) {
        Ok(scenario) => scenario,
        Err(errors) => {
            eprintln!("{errors}");
            return ExitCode::from(2);
        }
    };
    let names: Vec<String> = scenario.processes().into_iter().map(|p| p.name).collect();
    for name in args.external.iter().chain(&args.debug) {
        if !names.contains(name) {
            eprintln!(
                "error: no process {name:?} in {} (it has {})",
                args.scenario.display(),
                names.join(", ")
            );
            return ExitCode::from(2);
        }
    }
    let run_id = args
        .run_id
        .clone()
        .unwrap_or_else(|| default_run_id(&scenario.name));
    let namespace = match RunNamespace::new(&run_id) {
        Ok(namespace) => namespace,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let lock = match namespace.lock() {
        Ok(lock) => lock,
        Err(e @ RuntimeError::RunIdInUse { .. }) => {
            eprintln!("error: {e}; wait for that run to end or pick another --run-id");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("error: cannot lock the run id: {e}");
            return ExitCode::from(1);
        }
    };
    share_with_children(&lock);
    report_removed(
        &runtime::namespace::remove_abandoned(),
        &mut std::io::stderr(),
    );
    let run_dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&run_id));
    if let Err(e) = std::fs::create_dir_all(&run_dir) {
        eprintln!("error: cannot create {}: {e}", run_dir.display());
        return ExitCode::from(2);
    }
    // Every process runs the scenario as resolved for this seed (its generated scene
    // drawn), from the run directory: `lab run` on that file repeats the run.
    let (scenario, resolved) = match resolve(&args, &scenario, &run_dir) {
        Ok(resolved) => resolved,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    args.scenario = resolved;
    match supervise(&args, &scenario, &namespace, &run_dir) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            // Whatever failed, no shared memory of this run stays behind.
            let _ = namespace.remove_resources();
            ExitCode::from(1)
        }
    }
}

/// Writes `scenario.resolved.toml` (the scenario with its `[generate]` drawn for the
/// run's seed, and a `[record]` table if `--record` asks for one) into `run_dir` and
/// loads it back.
fn resolve(
    args: &RunArgs,
    scenario: &Scenario,
    run_dir: &Path,
) -> Result<(Scenario, PathBuf), String> {
    let origin = args.scenario.display().to_string();
    let text =
        std::fs::read_to_string(&args.scenario).map_err(|e| format!("error: {origin}: {e}"))?;
    let seed = args.seed.unwrap_or(scenario.seed);
    let mut resolved = scenario
        .resolve(&text, &origin, seed)
        .map_err(|e| e.to_string())?;
    if args.record && scenario.record.is_none() {
        // A table header after the last line is valid TOML whatever precedes it.
        resolved.push_str("\n# lab run --record\n[record]\n");
    }
    let out = run_dir.join("scenario.resolved.toml");
    std::fs::write(&out, resolved).map_err(|e| format!("error: {}: {e}", out.display()))?;
    let scenario = Scenario::from_path(&out).map_err(|e| e.to_string())?;
    Ok((scenario, out))
}

/// `NAME-SECONDS-PID`, the name cut at 12 characters: at most 31, within
/// `RunNamespace`'s limit.
fn default_run_id(scenario_name: &str) -> String {
    let name: String = scenario_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(12)
        .collect();
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!("{name}-{secs}-{}", std::process::id())
}

/// Lets the children inherit the run's lock (flock is shared by every copy of the
/// descriptor): a run whose supervisor died still counts as live until its last
/// child is gone too, so a sweep never removes shared memory a process still uses.
fn share_with_children(lock: &RunLock) {
    // SAFETY: fcntl(2) on a descriptor this process owns; clearing FD_CLOEXEC only.
    unsafe {
        libc::fcntl(lock.file().as_raw_fd(), libc::F_SETFD, 0);
    }
}

/// Writes what a sweep of dead runs' namespaces removed; `true` if nothing failed.
fn report_removed(
    removed: &[Result<(String, Vec<PathBuf>), RuntimeError>],
    out: &mut dyn std::io::Write,
) -> bool {
    let mut ok = true;
    for result in removed {
        match result {
            Ok((run_id, files)) => {
                let root = RunNamespace::new(run_id).map(|ns| ns.root_path()).ok();
                let under_root = files
                    .iter()
                    .filter(|f| root.as_ref().is_some_and(|r| f.starts_with(r)))
                    .count();
                let _ = writeln!(
                    out,
                    "lab: removed dead run {run_id}: {} files in /dev/shm, {under_root} under {}",
                    files.len() - under_root,
                    root.map_or_else(String::new, |r| r.display().to_string())
                );
            }
            Err(e) => {
                let _ = writeln!(out, "lab: cannot remove a dead run's shared memory: {e}");
                ok = false;
            }
        }
    }
    ok
}

/// `lab clean`: removes the shared memory of every run whose supervisor is dead.
pub fn clean() -> ExitCode {
    let removed = runtime::namespace::remove_abandoned();
    if removed.is_empty() {
        say!("lab: no dead run's shared memory to remove");
    }
    if report_removed(&removed, &mut std::io::stdout()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Stop-signal counter (SIGINT, SIGTERM, SIGHUP of a closed terminal, SIGQUIT): the
/// first stops the run cleanly, a second kills the children at once; once they are
/// gone and the shared memory removed (`stopped`), a second ends `lab` at once,
/// without the summary.
pub(crate) fn install_signal_counter(
    stopped: &Arc<AtomicBool>,
) -> std::io::Result<Arc<AtomicUsize>> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2};
    let count = Arc::new(AtomicUsize::new(0));
    // Every signal whose default would end `lab` without a summary stops the run.
    for signal in [SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2] {
        let (count, stopped) = (Arc::clone(&count), Arc::clone(stopped));
        // SAFETY: the handler only touches atomics and calls _exit(2), both
        // async-signal-safe.
        unsafe {
            signal_hook::low_level::register(signal, move || {
                if count.fetch_add(1, Ordering::SeqCst) >= 1 && stopped.load(Ordering::SeqCst) {
                    signal_hook::low_level::exit(1);
                }
            })?;
        }
    }
    Ok(count)
}

fn supervise(
    args: &RunArgs,
    scenario: &Scenario,
    namespace: &RunNamespace,
    run_dir: &Path,
) -> Result<ExitCode, Box<dyn std::error::Error>> {
    runtime::logging::init(run_dir, "lab")?;
    let stopped = Arc::new(AtomicBool::new(false));
    let signals = install_signal_counter(&stopped)?;
    let mode = match args.mode {
        Some(ModeArg::Lockstep) => ClockMode::Lockstep,
        Some(ModeArg::Realtime) => ClockMode::Realtime,
        None => scenario.world.mode,
    };
    let overrides = Overrides {
        mode: args.mode.map(|_| mode),
        duration_s: args.duration,
    };
    let seed = args.seed.unwrap_or(scenario.seed);
    let launches = plan::plan(scenario, &args.scenario, &overrides);
    let started = Instant::now();
    let mut fleet = Fleet {
        events: EventLog::create(&run_dir.join("events.jsonl"))?,
        identity: Identity {
            run_id: namespace.run_id(),
            run_dir,
            seed,
        },
        mode,
        end_s: args.duration.unwrap_or(scenario.duration_s),
        clock_ns: 0,
        started,
        signals,
        procs: launches
            .into_iter()
            .map(|launch| {
                let how = if args.external.iter().any(|n| n == launch.name()) {
                    How::External
                } else if args.debug.as_deref() == Some(launch.name()) {
                    How::Debugged(args.debugger)
                } else {
                    How::Spawned
                };
                Managed::new(launch, how)
            })
            .collect(),
        world_finishing: false,
        injector: None,
        live: None,
        live_pauses: Vec::new(),
        injected: Vec::new(),
    };
    crate::env::write_run_files(run_dir, namespace, &args.scenario, scenario)?;
    let outcome = {
        let ctx = ProcessContext::with_signal_handling(
            &ProcessArgs {
                run_id: namespace.run_id().to_owned(),
                name: "lab".into(),
                run_dir: run_dir.to_owned(),
                seed,
                incarnation: 0,
            },
            SignalHandlingMode::Disabled,
        )?;
        let heartbeat_spec = services::heartbeat();
        let wakeup = Wakeup::new(&ctx, &heartbeat_spec)?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()?;
        let _guard = waitset.attach_notification(wakeup.listener())?;
        let child_exits = crate::child_exits::ChildExits::install()?;
        let _exits_guard = waitset.attach_notification(&child_exits)?;
        let mut watch = Watch {
            child_exits: &child_exits,
            heartbeats: Subscriber::<Heartbeat>::new(&ctx, &heartbeat_spec)?,
            clock: Subscriber::<ClockTick>::new(&ctx, &services::clock())?,
            wakeup: &wakeup,
            waitset: &waitset,
            ctx: &ctx,
            sim_time_ns: 0,
            tick: None,
            final_tick_seen: false,
            status_shown: None,
            status_line: !args.quiet && std::io::stderr().is_terminal(),
        };
        let participants = fleet
            .procs
            .iter()
            .filter(|p| p.launch.process.lockstep_participant)
            .map(|p| p.name().to_owned())
            .collect();
        let mut injector = Injector::new(
            &ctx,
            mode,
            scenario.world.tick_period_ns(),
            scenario.process_faults(),
            participants,
        )?;
        for (name, action) in injector.slow_starts_due(0) {
            fleet.apply(&name, &action);
        }
        fleet.injector = Some(injector);
        fleet.live = Some(LiveFaults::new(&ctx)?);
        let outcome = fleet
            .start_all(&mut watch)
            .unwrap_or_else(|| fleet.run_to_end(&mut watch));
        watch.clear_status();
        fleet.stop_all(&outcome);
        // The supervisor's ports go with its node, before the resources are removed.
        fleet.live = None;
        fleet.injected = fleet
            .injector
            .take()
            .map(|i| i.injected)
            .unwrap_or_default();
        outcome
        // The supervisor's own node goes here, before the run's resources are removed.
    };
    let removed = namespace.remove_resources()?;
    fleet
        .events
        .record("cleanup", "lab", json!({ "removed_files": removed }));
    stopped.store(true, Ordering::SeqCst);
    fleet.finish(
        scenario,
        &outcome,
        run_dir,
        (&args.scenario, !args.no_compare),
    )
}

/// How a process is run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum How {
    Spawned,
    /// Started by the user; the supervisor only waits for it.
    External,
    /// Spawned under a debugger on the supervisor's terminal.
    Debugged(Debugger),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    NotStarted,
    Starting,
    Ready,
    /// Waiting to be restarted at this offset from the run's start.
    Backoff(Duration),
    /// Exited and not restarted.
    Down,
}

/// One process under supervision.
struct Managed {
    launch: Launch,
    how: How,
    child: Option<Child>,
    incarnation: u32,
    state: State,
    tracker: RestartTracker,
    liveness: Liveness,
    started_at: Duration,
    killed_for_liveness: bool,
    /// When the current outage began (exit seen or liveness kill), for recovery times.
    down_since: Option<Duration>,
    recoveries: Vec<Duration>,
    final_status: Option<(String, bool)>,
    /// Injected faults: starts left that crash at once, a late ready for the next
    /// start, and whether the process is stopped (SIGSTOP; liveness suspended).
    crash_starts: u32,
    slow_start_ms: Option<u64>,
    paused: bool,
}

impl Managed {
    fn new(launch: Launch, how: How) -> Self {
        let supervision = &launch.process.supervision;
        Self {
            tracker: RestartTracker::new(supervision),
            liveness: Liveness::new(
                crate::policy::duration_s(supervision.heartbeat_deadline_s),
                Duration::ZERO,
            ),
            launch,
            how,
            child: None,
            incarnation: 0,
            state: State::NotStarted,
            started_at: Duration::ZERO,
            killed_for_liveness: false,
            down_since: None,
            recoveries: Vec::new(),
            final_status: None,
            crash_starts: 0,
            slow_start_ms: None,
            paused: false,
        }
    }

    /// The environment an injected fault adds to the next start.
    fn fault_env(&mut self) -> Vec<(String, String)> {
        let mut env = Vec::new();
        if self.crash_starts > 0 {
            self.crash_starts -= 1;
            env.push((
                runtime::context::CRASH_AT_START_ENV.to_owned(),
                "1".to_owned(),
            ));
        }
        if let Some(delay_ms) = self.slow_start_ms.take() {
            env.push((
                runtime::context::READY_DELAY_ENV.to_owned(),
                delay_ms.to_string(),
            ));
        }
        env
    }

    fn name(&self) -> &str {
        self.launch.name()
    }

    /// Liveness and ready deadlines apply to processes the supervisor runs by itself.
    fn watched(&self) -> bool {
        self.how == How::Spawned
    }

    fn ready_timeout(&self) -> Duration {
        crate::policy::duration_s(self.launch.process.supervision.ready_timeout_s)
    }
}

struct Fleet<'a> {
    events: EventLog,
    identity: Identity<'a>,
    mode: ClockMode,
    /// The sim time the run is to end at (s).
    end_s: f64,
    /// The newest sim time of the world's clock seen.
    clock_ns: u64,
    started: Instant,
    signals: Arc<AtomicUsize>,
    procs: Vec<Managed>,
    /// The world has published its final tick: clean exits are the run's end.
    world_finishing: bool,
    /// The scenario's process faults (set once the supervisor's node exists).
    injector: Option<Injector>,
    /// Faults requested by `lab fault` while the run goes.
    live: Option<LiveFaults>,
    /// Processes a live pause stopped, and the sim time they continue at.
    live_pauses: Vec<(String, u64)>,
    /// Every fault injected, once the run is over.
    injected: Vec<Injected>,
}

impl Fleet<'_> {
    fn now(&self) -> Duration {
        self.started.elapsed()
    }

    fn interrupted(&self) -> bool {
        self.signals.load(Ordering::SeqCst) > 0
    }

    /// Starts (or, for an external process, announces) incarnation `p.incarnation`.
    fn launch(&mut self, index: usize) -> Result<(), String> {
        let now = self.now();
        let p = &mut self.procs[index];
        p.started_at = now;
        p.state = State::Starting;
        p.killed_for_liveness = false;
        p.liveness = Liveness::new(
            crate::policy::duration_s(p.launch.process.supervision.heartbeat_deadline_s),
            now,
        );
        let fault_env = p.fault_env();
        match p.how {
            How::External => {
                say!(
                    "{}",
                    external_instructions(&p.launch, &self.identity, p.incarnation, &fault_env)
                );
                let name = p.launch.name().to_owned();
                self.events.record(
                    "external",
                    &name,
                    json!({ "command": self.procs[index].launch.command_line() }),
                );
                Ok(())
            }
            How::Spawned | How::Debugged(_) => {
                let debugger = match p.how {
                    How::Debugged(debugger) => Some(debugger),
                    _ => None,
                };
                let child = Child::spawn(
                    &p.launch,
                    &self.identity,
                    p.incarnation,
                    &fault_env,
                    debugger,
                )
                .map_err(|e| e.to_string())?;
                let (name, pid, incarnation) =
                    (p.launch.name().to_owned(), child.pid(), p.incarnation);
                let command = p.launch.command_line();
                p.child = Some(child);
                let event = if incarnation == 0 { "start" } else { "restart" };
                self.events.record(
                    event,
                    &name,
                    json!({ "pid": pid, "incarnation": incarnation, "command": command }),
                );
                tracing::info!(process = %name, pid, incarnation, "{event}");
                Ok(())
            }
        }
    }

    /// Starts every process in order; each must report ready (or be down for good)
    /// before the next starts. `None` once all are started; `Some` if the run ended
    /// meanwhile (a short run can be over before the last ready beat is read).
    fn start_all(&mut self, watch: &mut Watch) -> Option<Outcome> {
        for index in 0..self.procs.len() {
            if let Err(why) = self.launch(index) {
                return Some(Outcome::Failed(why));
            }
            loop {
                if let Some(outcome) = self.supervise(watch) {
                    return Some(outcome);
                }
                let p = &self.procs[index];
                if matches!(p.state, State::Ready | State::Down) {
                    break;
                }
                if p.watched()
                    && p.incarnation == 0
                    && p.state == State::Starting
                    && self.now().saturating_sub(p.started_at) > p.ready_timeout()
                {
                    return Some(Outcome::Failed(format!(
                        "{} did not report ready within {:?}",
                        p.name(),
                        p.ready_timeout()
                    )));
                }
                if self.interrupted() {
                    return Some(Outcome::Interrupted);
                }
                watch.wait();
            }
        }
        None
    }

    /// Supervises until the world finishes the scenario, a failure, or Ctrl-C.
    fn run_to_end(&mut self, watch: &mut Watch) -> Outcome {
        loop {
            if let Some(outcome) = self.supervise(watch) {
                return outcome;
            }
            if self.interrupted() {
                return Outcome::Interrupted;
            }
            watch.show_status(self.now(), &self.procs);
            watch.wait();
        }
    }

    /// One round: heartbeats, exits and restart decisions, restarts due, deadlines.
    fn supervise(&mut self, watch: &mut Watch) -> Option<Outcome> {
        let now = self.now();
        // Exits first, then the clock: a process that exited after the world's final
        // tick is then always known to have followed it.
        for p in &mut self.procs {
            if let Some(child) = &mut p.child {
                child.poll();
            }
        }
        watch.follow_clock();
        self.world_finishing = watch.final_tick_seen;
        self.clock_ns = watch.sim_time_ns;
        if let Some(outcome) = self.inject(watch) {
            return Some(outcome);
        }
        for beat in watch.heartbeats() {
            self.on_heartbeat(&beat, now);
        }
        // An external world has no exit status: its stopping beat ends the run.
        if self.procs.iter().any(|p| {
            p.launch.process.role == ProcessRole::World
                && p.how == How::External
                && p.state == State::Down
        }) {
            // Its final tick came before that beat.
            watch.follow_clock();
            return Some(self.world_ended(watch.final_tick_seen, watch.sim_time_ns));
        }
        for index in 0..self.procs.len() {
            if let Some(outcome) = self.check_exit(index, now) {
                return Some(outcome);
            }
        }
        for index in 0..self.procs.len() {
            if let State::Backoff(due) = self.procs[index].state
                && now >= due
            {
                // The dead incarnation's ports are released before the next one opens its own.
                let cleaned = watch.ctx.node.try_cleanup_dead_nodes();
                tracing::debug!(
                    cleanups = cleaned.cleanups,
                    "dead nodes cleaned before a restart"
                );
                self.procs[index].incarnation += 1;
                if let Err(why) = self.launch(index) {
                    return Some(Outcome::Failed(why));
                }
            }
        }
        for index in 0..self.procs.len() {
            self.check_deadlines(index, now);
        }
        None
    }

    /// Injects the process faults due at the clock's current tick, and the live
    /// faults requested since the last round.
    fn inject(&mut self, watch: &mut Watch) -> Option<Outcome> {
        self.inject_live(watch);
        let tick = watch.tick?;
        let injector = self.injector.as_mut()?;
        let mut actions = injector.slow_starts_due(tick);
        match injector.due(watch.ctx, tick) {
            Ok(due) => actions.extend(due),
            Err(e) => return Some(Outcome::Failed(format!("fault injection: {e}"))),
        }
        for (name, action) in actions {
            self.apply(&name, &action);
        }
        let injector = self.injector.as_mut()?;
        injector
            .acknowledge(watch.ctx)
            .err()
            .map(|e| Outcome::Failed(format!("fault injection: {e}")))
    }

    fn inject_live(&mut self, watch: &mut Watch) {
        let now_ns = watch.sim_time_ns;
        let (resumed, paused): (Vec<_>, Vec<_>) = std::mem::take(&mut self.live_pauses)
            .into_iter()
            .partition(|(_, resume_ns)| now_ns >= *resume_ns);
        self.live_pauses = paused;
        for (name, _) in resumed {
            self.apply(&name, &Action::Continue);
        }
        let Some(mut live) = self.live.take() else {
            return;
        };
        let tick = watch.tick.unwrap_or(0);
        for request in live.requests(watch.ctx, now_ns) {
            let process = request.process.as_str().to_owned();
            let (action, fault) = match request.fault.value() {
                LiveFault::Kill => (Action::Kill, "kill"),
                LiveFault::Terminate => (Action::Terminate, "terminate"),
                LiveFault::Pause => (Action::Stop, "pause"),
                LiveFault::Partition | LiveFault::SetLink => {
                    let fault = if request.fault == LiveFault::Partition {
                        "partition"
                    } else {
                        "set_link"
                    };
                    match live.change_links(&request, now_ns) {
                        Ok(links) => {
                            let message = format!(
                                "{fault} {} from sim time {:.3} s",
                                links.join(", "),
                                now_ns as f64 * 1e-9
                            );
                            for link in links {
                                self.record_live(tick, now_ns, &link, fault);
                            }
                            self.events
                                .record("fault", "lab", json!({ "live": message }));
                            live.reply(&request, true, &message, now_ns);
                        }
                        Err(e) => {
                            tracing::error!("lab fault {fault}: {e}");
                            live.reply(&request, false, &e.to_string(), now_ns);
                        }
                    }
                    continue;
                }
            };
            let refusal = if !self.procs.iter().any(|p| p.name() == process) {
                Some(format!("no process {process:?} in the run"))
            } else if action == Action::Stop && self.mode == ClockMode::Lockstep {
                Some("in lockstep a stopped participant stops the clock: schedule pauses in [[faults]]".into())
            } else {
                None
            };
            if let Some(why) = refusal {
                tracing::error!(process = %process, "lab fault {fault} refused: {why}");
                self.events.record(
                    "fault_refused",
                    &process,
                    json!({ "fault": fault, "reason": why }),
                );
                live.reply(&request, false, &why, now_ns);
                continue;
            }
            if action == Action::Stop {
                self.live_pauses
                    .push((process.clone(), now_ns.saturating_add(request.for_ns)));
            }
            self.apply(&process, &action);
            self.record_live(tick, now_ns, &process, fault);
            let message = format!(
                "{fault} {process} at sim time {:.3} s",
                now_ns as f64 * 1e-9
            );
            live.reply(&request, true, &message, now_ns);
        }
        self.live = Some(live);
    }

    fn record_live(&mut self, tick: u64, now_ns: u64, subject: &str, fault: &'static str) {
        if let Some(injector) = self.injector.as_mut() {
            injector.injected.push(Injected {
                t_ns: now_ns,
                tick,
                process: subject.to_owned(),
                fault,
                field: "lab fault".into(),
            });
        }
    }

    /// Performs one injected fault on the process `name`.
    fn apply(&mut self, name: &str, action: &Action) {
        let now = self.now();
        let Some(p) = self.procs.iter_mut().find(|p| p.name() == name) else {
            return;
        };
        let signal = match *action {
            Action::Kill | Action::CrashLoop { .. } => Some(libc::SIGKILL),
            Action::Terminate => Some(libc::SIGTERM),
            Action::Stop => Some(libc::SIGSTOP),
            Action::Continue => Some(libc::SIGCONT),
            Action::SlowStart { .. } => None,
        };
        match *action {
            Action::CrashLoop { times } => p.crash_starts = times,
            Action::SlowStart { delay_ms } => p.slow_start_ms = Some(delay_ms),
            Action::Stop => p.paused = true,
            Action::Continue => {
                p.paused = false;
                p.liveness.on_beat(now);
            }
            Action::Kill | Action::Terminate => {}
        }
        if let (Some(signal), Some(child)) = (signal, &mut p.child) {
            // Done before the clock goes on: a dying or stopping process acts no more.
            match signal {
                libc::SIGKILL => {
                    child.kill();
                    p.down_since = Some(now);
                }
                libc::SIGSTOP => {
                    child.signal(signal);
                    child.await_stopped();
                }
                _ => child.signal(signal),
            }
        }
        let incarnation = p.incarnation;
        tracing::warn!(process = %name, ?action, "fault injected");
        self.events.record(
            "fault",
            name,
            json!({ "incarnation": incarnation, "action": format!("{action:?}") }),
        );
    }

    fn on_heartbeat(&mut self, beat: &Heartbeat, now: Duration) {
        let Some(p) = self
            .procs
            .iter_mut()
            .find(|p| p.name() == beat.process.as_str())
        else {
            return;
        };
        // A beat of an earlier, dead incarnation still in the buffer is not a sign of life.
        let current = match (&p.child, p.how) {
            (Some(child), How::Spawned) => child.pid() == beat.pid,
            (_, How::External | How::Debugged(_)) => true,
            (None, How::Spawned) => false,
        };
        if !current {
            return;
        }
        p.liveness.on_beat(now);
        if beat.state == ProcessState::Ready && p.state == State::Starting {
            p.state = State::Ready;
            p.tracker.on_ready(now);
            let recovery = p.down_since.take().map(|down| now.saturating_sub(down));
            if let Some(recovery) = recovery {
                p.recoveries.push(recovery);
            }
            let (name, incarnation) = (p.name().to_owned(), p.incarnation);
            self.events.record(
                "ready",
                &name,
                json!({
                    "incarnation": incarnation,
                    "recovery_ms": recovery.map(|r| r.as_secs_f64() * 1e3),
                }),
            );
        }
        if beat.state == ProcessState::Stopping && p.how == How::External {
            p.state = State::Down;
            p.final_status = Some(("external, stopped".into(), true));
        }
    }

    /// Handles an exited child: records it and applies its restart policy.
    fn check_exit(&mut self, index: usize, now: Duration) -> Option<Outcome> {
        let p = &mut self.procs[index];
        let status = p.child.as_mut()?.poll()?;
        p.child = None;
        let clean = status.success();
        p.final_status = Some((describe(status), clean));
        let kind = if clean {
            ExitKind::Clean
        } else if p.killed_for_liveness {
            ExitKind::KilledForLiveness
        } else {
            ExitKind::Abnormal
        };
        if p.launch.process.role == ProcessRole::World && clean {
            p.state = State::Down;
            let finished = self.world_finishing;
            self.record_exit(
                index,
                if finished {
                    "the scenario is over"
                } else {
                    "ended early"
                },
            );
            return Some(self.world_ended(finished, self.clock_ns));
        }
        if self.world_finishing && clean {
            // It followed the world's final tick: the end of the run, not a failure.
            p.state = State::Down;
            self.record_exit(index, "finished with the world");
            return None;
        }
        p.down_since.get_or_insert(now);
        let decision = p.tracker.on_exit(now, kind);
        let (name, policy) = (p.name().to_owned(), p.launch.process.supervision.restart);
        match decision {
            Decision::Restart { delay } => {
                self.procs[index].state = State::Backoff(now + delay);
                self.record_exit(index, &format!("restart in {} ms", delay.as_millis()));
                None
            }
            Decision::LeaveDown => {
                self.procs[index].state = State::Down;
                self.record_exit(index, &format!("left down ({policy:?})"));
                let p = &self.procs[index];
                if p.launch.process.role == ProcessRole::World {
                    return Some(Outcome::Failed(format!("the world {}", describe(status))));
                }
                if p.launch.process.lockstep_participant && self.mode == ClockMode::Lockstep {
                    return Some(Outcome::Failed(format!(
                        "{name} {} and its restart policy ({}) leaves it down: the lockstep clock cannot advance without it",
                        describe(status),
                        policy_name(policy)
                    )));
                }
                None
            }
            Decision::Escalate { restarts, period } => {
                self.record_exit(index, "restart intensity exceeded");
                let why = format!(
                    "{name} exceeded its restart intensity ({restarts} restarts within {} s): the run is stopped instead of flapping",
                    period.as_secs_f64()
                );
                self.events
                    .record("escalation", &name, json!({ "reason": why }));
                Some(Outcome::Failed(why))
            }
        }
    }

    /// The run's end when the world stopped cleanly: finished after its final tick,
    /// failed before it (stopped from outside the lab, e.g. by SIGTERM).
    fn world_ended(&self, final_tick_seen: bool, sim_time_ns: u64) -> Outcome {
        if final_tick_seen {
            Outcome::Finished
        } else {
            Outcome::Failed(format!(
                "the world stopped at sim time {:.3} s, before the scenario's end at {} s \
                 (it was stopped from outside the lab, e.g. by SIGTERM)",
                sim_time_ns as f64 * 1e-9,
                self.end_s
            ))
        }
    }

    fn record_exit(&mut self, index: usize, decision: &str) {
        let p = &self.procs[index];
        let (status, clean) = p.final_status.clone().unwrap_or_default();
        let (name, incarnation) = (p.name().to_owned(), p.incarnation);
        tracing::info!(process = %name, incarnation, "{status}: {decision}");
        self.events.record(
            "exit",
            &name,
            json!({ "incarnation": incarnation, "status": status, "clean": clean, "decision": decision }),
        );
    }

    /// Ready timeout of a restarted process and the liveness deadline of a ready one:
    /// either kills it, and its exit goes through the restart policy.
    fn check_deadlines(&mut self, index: usize, now: Duration) {
        let p = &mut self.procs[index];
        if !p.watched() || p.killed_for_liveness || p.paused {
            return;
        }
        let Some(child) = &p.child else { return };
        let (event, silent) = match p.state {
            State::Starting
                if p.incarnation > 0 && now.saturating_sub(p.started_at) > p.ready_timeout() =>
            {
                ("ready_timeout", now.saturating_sub(p.started_at))
            }
            State::Ready => match p.liveness.missed(now) {
                Some(silent) => ("liveness_miss", silent),
                None => return,
            },
            _ => return,
        };
        // A stopped process (its host's stall, a debugger, job control) is not hung:
        // its deadline starts over when it continues.
        if child.is_stopped() {
            p.liveness.on_beat(now);
            return;
        }
        child.signal(libc::SIGKILL);
        p.killed_for_liveness = true;
        p.down_since = Some(now);
        let (name, incarnation) = (p.name().to_owned(), p.incarnation);
        tracing::warn!(process = %name, silent_ms = silent.as_millis() as u64, "{event}: killed");
        self.events.record(
            event,
            &name,
            json!({ "incarnation": incarnation, "silent_ms": silent.as_secs_f64() * 1e3, "action": "SIGKILL" }),
        );
    }

    /// Stops the run: after a finished scenario the others get a grace to end on their
    /// own; then SIGTERM → grace → SIGKILL in reverse start order. A second Ctrl-C
    /// skips the graces.
    fn stop_all(&mut self, outcome: &Outcome) {
        let signals = Arc::clone(&self.signals);
        let hurry = move || signals.load(Ordering::SeqCst) >= 2;
        if *outcome == Outcome::Finished {
            let deadline = Instant::now() + FINISH_GRACE;
            for p in &mut self.procs {
                if let Some(child) = &mut p.child {
                    child.wait_for(deadline.saturating_duration_since(Instant::now()), &hurry);
                }
            }
        }
        for index in (0..self.procs.len()).rev() {
            let p = &mut self.procs[index];
            if p.how == How::External && p.state != State::Down {
                say!("lab: stop {} yourself: the run is over", p.name());
            }
            let Some(child) = &mut p.child else { continue };
            let grace = crate::policy::duration_s(p.launch.process.supervision.stop_grace_s);
            let status = if hurry() {
                child.kill()
            } else {
                child.stop(grace, &hurry)
            };
            p.child = None;
            p.final_status = Some((describe(status), status.success()));
            let name = p.name().to_owned();
            self.events.record(
                "stop",
                &name,
                json!({ "status": describe(status), "clean": status.success() }),
            );
        }
    }

    /// `(origin, compare)`: the scenario file the run ran, and whether to run the
    /// scenarios its checks compare with.
    fn finish(
        &mut self,
        scenario: &Scenario,
        outcome: &Outcome,
        run_dir: &Path,
        (origin, compare): (&Path, bool),
    ) -> Result<ExitCode, Box<dyn std::error::Error>> {
        if let Outcome::Failed(why) = outcome {
            tracing::error!("run failed: {why}");
        }
        let wall_time_s = self.now().as_secs_f64();
        let restarts: Vec<(String, usize)> = self
            .procs
            .iter()
            .map(|p| (p.name().to_owned(), p.tracker.restarts()))
            .collect();
        let clock_s = self.clock_ns as f64 * 1e-9;
        let mut results = checks::evaluate(scenario, run_dir, wall_time_s, clock_s, &restarts)?;
        crate::compare::settle(
            scenario,
            origin,
            run_dir,
            self.identity.seed,
            &mut results.checks,
            !compare,
        );
        let mut recoveries_ms: Vec<f64> = self
            .procs
            .iter()
            .flat_map(|p| p.recoveries.iter().map(|r| r.as_secs_f64() * 1e3))
            .collect();
        recoveries_ms.sort_by(f64::total_cmp);
        let mut metrics = results.metrics.clone();
        if let Some(median) = recoveries_ms.get(recoveries_ms.len() / 2) {
            metrics.insert("recovery_ms_median".into(), json!(median));
        }
        let processes: Vec<_> = self
            .procs
            .iter()
            .map(|p| {
                let (status, clean) = p.final_status.clone().unwrap_or(("not started".into(), false));
                json!({
                    "name": p.name(),
                    "restarts": p.tracker.restarts(),
                    "incarnations": p.incarnation + 1,
                    "final_status": status,
                    "clean": clean,
                    "recovery_ms": p.recoveries.iter().map(|r| r.as_secs_f64() * 1e3).collect::<Vec<_>>(),
                })
            })
            .collect();
        let clean = self
            .procs
            .iter()
            .all(|p| p.final_status.as_ref().is_some_and(|(_, clean)| *clean));
        // What the run could not write or read back (a full disk, say) is named in
        // the summary and fails the run; the rest is still written.
        let mut problems: Vec<String> = Vec::new();
        let mut note = |problem: String| {
            tracing::error!("{problem}");
            problems.push(problem);
        };
        let fault_lines = crate::links::merge_fault_logs(run_dir, &self.injected)
            .map_err(|e| note(format!("the fault log is incomplete: {e}")))
            .ok();
        let world = self
            .procs
            .iter()
            .find(|p| p.launch.process.role == ProcessRole::World)
            .map_or("world", |p| p.name());
        let links = crate::links::link_totals(run_dir, &[(scenario::MOCAP_STATION, world)])
            .map_err(|e| note(format!("no link totals: {e}")))
            .unwrap_or_default();
        let overflowed: Vec<_> = links.iter().filter(|l| l["overflowed"] == true).collect();
        for link in &overflowed {
            tracing::warn!(
                service = %link["service"], from = %link["from"], to = %link["to"],
                lost = %link["overflow_drops"], "a link lost samples to buffer overflow"
            );
        }
        // The recorder's own account of the recording (what it holds, what it missed).
        let record = scenario.record.as_ref().and_then(|_| {
            let path = run_dir.join("record.json");
            std::fs::read_to_string(&path)
                .map_err(|e| e.to_string())
                .and_then(|text| {
                    serde_json::from_str::<serde_json::Value>(&text).map_err(|e| e.to_string())
                })
                .map_err(|e| {
                    note(format!(
                        "the run was to be recorded: {}: {e}",
                        path.display()
                    ))
                })
                .ok()
        });
        if record.as_ref().is_some_and(|r| r["complete"] != true) {
            tracing::warn!("the recording misses samples: see record.json");
        }
        let checks_passed = results.checks.iter().all(|c| c.passed);
        let passed = *outcome == Outcome::Finished && clean && checks_passed && problems.is_empty();
        let summary = json!({
            "scenario": scenario.name,
            "seed": self.identity.seed,
            "mode": match self.mode { ClockMode::Lockstep => "lockstep", ClockMode::Realtime => "realtime" },
            "outcome": match outcome {
                Outcome::Finished => "finished".to_owned(),
                Outcome::Interrupted => "interrupted".to_owned(),
                Outcome::Failed(why) => format!("failed: {why}"),
            },
            "passed": passed,
            "sim_time_s": results.sim_time_s,
            "wall_time_s": wall_time_s,
            "real_time_factor": if wall_time_s > 0.0 { results.sim_time_s / wall_time_s } else { 0.0 },
            "checks": results.checks,
            "metrics": metrics,
            "processes": processes,
            "faults": fault_lines,
            "links_overflowed": overflowed.len(),
            "links": links,
            "formation": results.formation.as_ref().map(crate::formation::Report::to_json),
            "path_following": results.path_following.as_ref().map(crate::path_following::Report::to_json),
            "tree_avoidance": results.tree_avoidance.as_ref().map(crate::tree_avoidance::Report::to_json),
            "record": record,
            "problems": problems,
        });
        let summary_path = run_dir.join("summary.json");
        let summary_written = std::fs::write(
            &summary_path,
            serde_json::to_string_pretty(&summary)? + "\n",
        )
        .map_err(|e| tracing::error!("{}: {e}", summary_path.display()))
        .is_ok();
        if results.sim_time_s > 0.0 && summary_written {
            match crate::plot::trajectories(run_dir, scenario) {
                Ok(path) => tracing::info!(plot = %path.display(), "trajectories drawn"),
                Err(e) => tracing::warn!("no plot: {e}"),
            }
            if let Some(report) = &results.path_following {
                match crate::plot::path_following(run_dir, scenario, report) {
                    Ok(path) => tracing::info!(plot = %path.display(), "path following drawn"),
                    Err(e) => tracing::warn!("no path-following plot: {e}"),
                }
            }
            if let Some(report) = &results.tree_avoidance {
                match crate::plot::tree_avoidance(run_dir, scenario, report) {
                    Ok(path) => tracing::info!(plot = %path.display(), "tree avoidance drawn"),
                    Err(e) => tracing::warn!("no tree-avoidance plot: {e}"),
                }
            }
            if let Some(report) = &results.formation {
                match crate::plot::formation(run_dir, scenario, report) {
                    Ok(path) => tracing::info!(plot = %path.display(), "formation drawn"),
                    Err(e) => tracing::warn!("no formation plot: {e}"),
                }
                match crate::plot::fig15(run_dir, scenario, report) {
                    Ok(path) => tracing::info!(plot = %path.display(), "Fig. 15 boxes drawn"),
                    Err(e) => tracing::warn!("no Fig. 15 plot: {e}"),
                }
            }
            match crate::plot::link_faults(run_dir, results.sim_time_s) {
                Ok(Some(path)) => tracing::info!(plot = %path.display(), "link faults drawn"),
                Ok(None) => {}
                Err(e) => tracing::warn!("no link plot: {e}"),
            }
        }
        for check in &results.checks {
            let paper = check
                .paper
                .map_or_else(String::new, |p| format!("; paper {p:.3e}"));
            let paper = check
                .compared
                .map_or(paper.clone(), |c| format!("{paper}; compared run {c:.4}"));
            say!(
                "  {} {}: {} ({}{paper})",
                if check.passed { "pass" } else { "FAIL" },
                check.name,
                check
                    .value
                    .map_or_else(|| "no value".to_owned(), |v| format!("{v:.4}")),
                check.limit
            );
        }
        say!(
            "{}: {} in {:.1} s sim / {:.1} s wall; run directory {}",
            scenario.name,
            summary["outcome"].as_str().unwrap_or("?"),
            results.sim_time_s,
            wall_time_s,
            run_dir.display()
        );
        Ok(if passed {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

fn policy_name(policy: RestartPolicy) -> &'static str {
    match policy {
        RestartPolicy::Permanent => "permanent",
        RestartPolicy::Transient => "transient",
        RestartPolicy::Temporary => "temporary",
    }
}

/// What the supervisor listens to: heartbeats (readiness, liveness) and the clock
/// (for the status line).
struct Watch<'w> {
    ctx: &'w ProcessContext,
    heartbeats: Subscriber<Heartbeat>,
    clock: Subscriber<ClockTick>,
    wakeup: &'w Wakeup,
    child_exits: &'w crate::child_exits::ChildExits,
    waitset: &'w WaitSet<ipc::Service>,
    sim_time_ns: u64,
    /// The newest tick of the world's clock seen.
    tick: Option<u64>,
    final_tick_seen: bool,
    status_shown: Option<Instant>,
    status_line: bool,
}

impl Watch<'_> {
    /// Takes the newest tick of the world's clock.
    fn follow_clock(&mut self) {
        if let Ok(Some(tick)) = self.clock.latest(self.ctx, self.sim_time_ns) {
            self.sim_time_ns = tick.sim_time_ns;
            self.tick = Some(tick.tick);
            self.final_tick_seen |= tick.final_tick.value();
        }
    }

    /// Waits for a heartbeat, a child's exit or the watch period.
    fn wait(&mut self) {
        let _ = self
            .waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, WATCH_PERIOD);
        let _ = self.wakeup.clear();
        self.child_exits.clear();
    }

    fn heartbeats(&mut self) -> Vec<Heartbeat> {
        let mut beats = Vec::new();
        while let Ok(Some(beat)) = self.heartbeats.receive(self.ctx, self.sim_time_ns) {
            beats.push(beat);
        }
        beats
    }

    /// One status line on a terminal: sim time, real-time factor, process states.
    fn show_status(&mut self, wall: Duration, procs: &[Managed]) {
        if !self.status_line
            || self
                .status_shown
                .is_some_and(|t| t.elapsed() < STATUS_PERIOD)
        {
            return;
        }
        self.status_shown = Some(Instant::now());
        let sim = self.sim_time_ns as f64 * 1e-9;
        let states: Vec<String> = procs
            .iter()
            .map(|p| {
                let state = match p.state {
                    State::NotStarted => "waiting",
                    State::Starting => "starting",
                    State::Ready => "ready",
                    State::Backoff(_) => "restarting",
                    State::Down => "down",
                };
                format!("{} {state}", p.name())
            })
            .collect();
        eprint!(
            "\r\x1b[2K[lab] sim {sim:.1} s, {:.0}× real time | {}",
            sim / wall.as_secs_f64().max(1e-9),
            states.join(" | ")
        );
    }

    fn clear_status(&mut self) {
        if self.status_shown.is_some() {
            eprint!("\r\x1b[2K");
        }
    }
}
