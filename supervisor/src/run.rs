//! `lab run`: start in order, wait for readiness, run to the end, stop in reverse
//! order, clean the run's shared memory, write the summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2_prelude::*;
use ipc_schema::{Heartbeat, ProcessState, services};
use runtime::ports::{Subscriber, Wakeup};
use runtime::{ProcessArgs, ProcessContext, RunNamespace};
use scenario::{ClockMode, Scenario};
use serde_json::json;

use crate::child::{Child, Identity, describe};
use crate::events::EventLog;
use crate::plan::{self, Overrides, WORLD};

mod iceoryx2_prelude {
    pub use iceoryx2::prelude::{CallbackProgression, WaitSet, WaitSetBuilder, ipc};
    pub use iceoryx2::waitset::WaitSetRunResult;
}

/// Wall time a process has to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(20);
/// Wall time the other processes have to finish after the world's final tick.
const FINISH_GRACE: Duration = Duration::from_secs(5);
/// SIGTERM → SIGKILL grace when stopping a process.
const STOP_GRACE: Duration = Duration::from_secs(3);
/// How often the supervisor looks at its children while it waits.
const WATCH_PERIOD: Duration = Duration::from_millis(50);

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
}

/// How the run ended, before shutdown.
#[derive(Debug, Clone, PartialEq)]
enum Outcome {
    Finished,
    Interrupted,
    Failed(String),
}

pub fn run(args: RunArgs) -> ExitCode {
    let scenario = match Scenario::from_path(&args.scenario) {
        Ok(scenario) => scenario,
        Err(errors) => {
            eprintln!("{errors}");
            return ExitCode::from(2);
        }
    };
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
    let run_dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&run_id));
    if let Err(e) = std::fs::create_dir_all(&run_dir) {
        eprintln!("error: cannot create {}: {e}", run_dir.display());
        return ExitCode::from(2);
    }
    match Supervisor::start(&args, &scenario, &namespace, &run_dir) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            // Whatever failed, no shared memory of this run stays behind.
            let _ = namespace.remove_resources();
            ExitCode::from(1)
        }
    }
}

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
        .take(24)
        .collect();
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!("{name}-{secs}-{}", std::process::id())
}

struct Supervisor<'a> {
    events: EventLog,
    scenario: &'a Scenario,
    seed: u64,
    mode: ClockMode,
    run_dir: &'a Path,
    children: Vec<Child>,
}

impl<'a> Supervisor<'a> {
    fn start(
        args: &RunArgs,
        scenario: &'a Scenario,
        namespace: &RunNamespace,
        run_dir: &'a Path,
    ) -> Result<ExitCode, Box<dyn std::error::Error>> {
        runtime::logging::init(run_dir, "lab")?;
        let mode = match args.mode {
            Some(ModeArg::Lockstep) => ClockMode::Lockstep,
            Some(ModeArg::Realtime) => ClockMode::Realtime,
            None => scenario.world.mode,
        };
        let overrides = Overrides {
            mode: args.mode.map(|_| mode),
            duration_s: args.duration,
        };
        let plans = plan::plan(scenario, &args.scenario, &overrides)?;
        let mut supervisor = Supervisor {
            events: EventLog::create(&run_dir.join("events.jsonl"))?,
            scenario,
            seed: args.seed.unwrap_or(scenario.seed),
            mode,
            run_dir,
            children: Vec::new(),
        };
        let started = Instant::now();
        let outcome = {
            let ctx = ProcessContext::new(&ProcessArgs {
                run_id: namespace.run_id().to_owned(),
                name: "lab".into(),
                run_dir: run_dir.to_owned(),
                seed: supervisor.seed,
                incarnation: 0,
            })?;
            let heartbeat_spec = services::heartbeat();
            let mut heartbeats = Subscriber::<Heartbeat>::new(&ctx, &heartbeat_spec)?;
            let wakeup = Wakeup::new(&ctx, &heartbeat_spec)?;
            let waitset = WaitSetBuilder::new().create::<ipc::Service>()?;
            let _guard = waitset.attach_notification(wakeup.listener())?;
            let mut watch = Watch {
                ctx: &ctx,
                heartbeats: &mut heartbeats,
                wakeup: &wakeup,
                waitset: &waitset,
            };
            let identity = Identity {
                run_id: namespace.run_id(),
                run_dir,
                seed: supervisor.seed,
                incarnation: 0,
            };
            let outcome = supervisor.start_all(&plans, &identity, &mut watch);
            let outcome = match outcome {
                Outcome::Finished => supervisor.await_end(&mut watch),
                other => other,
            };
            supervisor.stop_all(&outcome);
            outcome
            // The supervisor's own node goes here, before the run's resources are removed.
        };
        let removed = namespace.remove_resources()?;
        supervisor
            .events
            .record("cleanup", "lab", json!({ "removed_files": removed }));
        supervisor.finish(&outcome, started.elapsed())
    }

    /// Starts every process in order; each must report ready before the next starts.
    fn start_all(
        &mut self,
        plans: &[plan::ProcessPlan],
        identity: &Identity,
        watch: &mut Watch,
    ) -> Outcome {
        for plan in plans {
            let child = match Child::spawn(plan, identity) {
                Ok(child) => child,
                Err(e) => return Outcome::Failed(e.to_string()),
            };
            self.events.record(
                "start",
                &plan.name,
                json!({ "pid": child.pid(), "incarnation": 0, "command": plan.command_line() }),
            );
            tracing::info!(process = %plan.name, pid = child.pid(), "started");
            self.children.push(child);
            let deadline = Instant::now() + READY_TIMEOUT;
            loop {
                if watch.ready_seen(&plan.name) {
                    self.events.record("ready", &plan.name, json!({}));
                    break;
                }
                if let Some(outcome) = self.check_children() {
                    return outcome;
                }
                if Instant::now() >= deadline {
                    return Outcome::Failed(format!(
                        "{} did not report ready within {READY_TIMEOUT:?}",
                        plan.name
                    ));
                }
                if watch.wait() {
                    return Outcome::Interrupted;
                }
            }
        }
        Outcome::Finished
    }

    /// Waits for the world to finish the scenario (or a failure, or Ctrl-C).
    fn await_end(&mut self, watch: &mut Watch) -> Outcome {
        loop {
            if let Some(outcome) = self.check_children() {
                return outcome;
            }
            if watch.wait() {
                return Outcome::Interrupted;
            }
        }
    }

    /// `Some` once a child has exited: the world's clean exit ends the run, any other
    /// exit fails it (restart policies come with the supervision issue).
    fn check_children(&mut self) -> Option<Outcome> {
        for index in 0..self.children.len() {
            let child = &mut self.children[index];
            let Some(status) = child.poll() else { continue };
            let name = child.name.clone();
            if self.children[index].name == WORLD && status.success() {
                self.record_exit(index);
                return Some(Outcome::Finished);
            }
            self.record_exit(index);
            return Some(Outcome::Failed(format!("{name} {}", describe(status))));
        }
        None
    }

    fn record_exit(&mut self, index: usize) {
        let child = &mut self.children[index];
        if let Some(status) = child.poll() {
            let name = child.name.clone();
            self.events.record(
                "exit",
                &name,
                json!({ "status": status.code(), "signal": std::os::unix::process::ExitStatusExt::signal(&status), "describe": describe(status) }),
            );
        }
    }

    /// Stops the run: after a finished scenario the others get a grace to end on their
    /// own; then SIGTERM → grace → SIGKILL in reverse start order.
    fn stop_all(&mut self, outcome: &Outcome) {
        if *outcome == Outcome::Finished {
            for child in &mut self.children {
                child.wait_for(FINISH_GRACE);
            }
        }
        for index in (0..self.children.len()).rev() {
            let already_recorded = self.children[index].poll().is_some();
            let status = self.children[index].stop(STOP_GRACE);
            let name = self.children[index].name.clone();
            if !already_recorded || self.children[index].name != WORLD {
                self.events.record(
                    "stop",
                    &name,
                    json!({ "describe": describe(status), "status": status.code() }),
                );
            }
        }
    }

    fn finish(
        &mut self,
        outcome: &Outcome,
        wall: Duration,
    ) -> Result<ExitCode, Box<dyn std::error::Error>> {
        let world_state: Option<serde_json::Value> =
            std::fs::read_to_string(self.run_dir.join("world").join("final_state.json"))
                .ok()
                .and_then(|text| serde_json::from_str(&text).ok());
        let sim_time_s = world_state
            .as_ref()
            .and_then(|state| state["sim_time_s"].as_f64())
            .unwrap_or(0.0);
        let wall_time_s = wall.as_secs_f64();
        let processes: Vec<_> = self
            .children
            .iter_mut()
            .map(|child| {
                let status = child.poll();
                json!({
                    "name": child.name,
                    "restarts": 0,
                    "final_status": status.map(describe),
                    "clean": status.is_some_and(|s| s.success()),
                })
            })
            .collect();
        let clean = self
            .children
            .iter_mut()
            .all(|child| child.poll().is_some_and(|s| s.success()));
        let passed = *outcome == Outcome::Finished && clean;
        let summary = json!({
            "scenario": self.scenario.name,
            "seed": self.seed,
            "mode": match self.mode { ClockMode::Lockstep => "lockstep", ClockMode::Realtime => "realtime" },
            "outcome": match outcome {
                Outcome::Finished => "finished".to_owned(),
                Outcome::Interrupted => "interrupted".to_owned(),
                Outcome::Failed(why) => format!("failed: {why}"),
            },
            "sim_time_s": sim_time_s,
            "wall_time_s": wall_time_s,
            "real_time_factor": if wall_time_s > 0.0 { sim_time_s / wall_time_s } else { 0.0 },
            "checks": [],
            "metrics": world_state.as_ref().map(|s| s["metrics"].clone()).unwrap_or(json!({})),
            "processes": processes,
        });
        if let Outcome::Failed(why) = outcome {
            tracing::error!("run failed: {why}");
        }
        if world_state.is_some() {
            match crate::plot::trajectories(self.run_dir, self.scenario) {
                Ok(path) => tracing::info!(plot = %path.display(), "trajectories drawn"),
                Err(e) => tracing::warn!("no plot: {e}"),
            }
        }
        let path = self.run_dir.join("summary.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")?;
        println!(
            "{}: {} in {:.1} s sim / {:.1} s wall; run directory {}",
            self.scenario.name,
            summary["outcome"].as_str().unwrap_or("?"),
            sim_time_s,
            wall_time_s,
            self.run_dir.display()
        );
        Ok(if passed {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

/// What the supervisor waits on: heartbeats (readiness) and termination signals.
struct Watch<'w> {
    ctx: &'w ProcessContext,
    heartbeats: &'w mut Subscriber<Heartbeat>,
    wakeup: &'w Wakeup,
    waitset: &'w WaitSet<ipc::Service>,
}

impl Watch<'_> {
    /// Waits for a heartbeat or the watch period; `true` on SIGINT/SIGTERM.
    fn wait(&mut self) -> bool {
        let result = self
            .waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, WATCH_PERIOD);
        let _ = self.wakeup.clear();
        matches!(
            result,
            Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt)
        )
    }

    /// Drains heartbeats; `true` if `process` reported ready among them.
    fn ready_seen(&mut self, process: &str) -> bool {
        let mut seen = false;
        while let Ok(Some(beat)) = self.heartbeats.receive(self.ctx, 0) {
            seen |= beat.process.as_str() == process && beat.state == ProcessState::Ready;
        }
        seen
    }
}
