//! From a scenario's expanded process list to the exact commands a run starts.

use std::path::{Path, PathBuf};

use scenario::{ClockMode, PlannedProcess, ProcessRole, Scenario};

/// Command-line overrides of the scenario's own settings.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub mode: Option<ClockMode>,
    pub duration_s: Option<f64>,
}

/// One process as the supervisor starts it.
#[derive(Debug, Clone)]
pub struct Launch {
    pub process: PlannedProcess,
    pub binary: PathBuf,
    /// Full argument list: the lab's own (scenario, participants, overrides), then the
    /// scenario's extra arguments.
    pub args: Vec<String>,
}

impl Launch {
    pub fn name(&self) -> &str {
        &self.process.name
    }

    /// The command as a person would type it (identity comes from the environment).
    pub fn command_line(&self) -> String {
        std::iter::once(self.binary.display().to_string())
            .chain(self.args.iter().cloned())
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// Where the lab's process binaries are: beside the `lab` executable.
pub fn binary_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// A binary name from a scenario: a bare file name is looked up beside `lab`, anything
/// with a `/` is a path.
pub fn resolve_binary(binary: &str) -> PathBuf {
    if binary.contains('/') {
        PathBuf::from(binary)
    } else {
        binary_dir().join(binary)
    }
}

/// Everything `lab` checks of a scenario file beyond the scenario's own
/// validation before it starts anything: each process's binary exists, and
/// every compared scenario (a check's `compare`) loads.
pub fn preflight(path: &std::path::Path) -> impl FnOnce(&Scenario) -> Vec<(String, String)> + '_ {
    move |scenario| {
        let mut problems = missing_binaries(scenario);
        problems.extend(crate::compare::problems(scenario, path));
        problems
    }
}

/// The scenario's processes that name a binary that is not there, as located
/// scenario errors (`lab check` and `lab run` report them before starting anything).
pub fn missing_binaries(scenario: &Scenario) -> Vec<(String, String)> {
    scenario
        .processes()
        .into_iter()
        .filter(|process| !resolve_binary(&process.binary).is_file())
        .map(|process| {
            let field = if process.field.starts_with("processes") {
                format!("{}.binary", process.field)
            } else {
                process.field.clone()
            };
            let path = resolve_binary(&process.binary);
            (
                field,
                format!(
                    "process {:?}: binary {} not found (build it with `cargo build --bins`)",
                    process.name,
                    path.display()
                ),
            )
        })
        .collect()
}

/// The run's processes in start order, with their full command lines.
pub fn plan(scenario: &Scenario, scenario_path: &Path, overrides: &Overrides) -> Vec<Launch> {
    let processes = scenario.processes();
    let participants: Vec<&str> = processes
        .iter()
        .filter(|p| p.lockstep_participant)
        .map(|p| p.name.as_str())
        .collect();
    let observers: Vec<&str> = processes
        .iter()
        .filter(|p| p.lockstep_participant && p.lockstep_observer)
        .map(|p| p.name.as_str())
        .collect();
    let scenario_args = ["--scenario".to_owned(), scenario_path.display().to_string()];
    processes
        .iter()
        .map(|process| {
            let mut args = Vec::new();
            match process.role {
                ProcessRole::World => {
                    args.extend(scenario_args.iter().cloned());
                    if !participants.is_empty() {
                        args.extend(["--participants".into(), participants.join(",")]);
                    }
                    if !observers.is_empty() {
                        args.extend(["--observers".into(), observers.join(",")]);
                    }
                    if let Some(mode) = overrides.mode {
                        let mode = match mode {
                            ClockMode::Lockstep => "lockstep",
                            ClockMode::Realtime => "realtime",
                        };
                        args.extend(["--mode".into(), mode.into()]);
                    }
                    if let Some(duration) = overrides.duration_s {
                        args.extend(["--duration".into(), duration.to_string()]);
                    }
                }
                ProcessRole::Vehicle
                | ProcessRole::MissionServer
                | ProcessRole::GroundStation
                | ProcessRole::Companion
                | ProcessRole::Recorder => {
                    args.extend(scenario_args.iter().cloned());
                }
                ProcessRole::Service => {}
            }
            args.extend(process.args.iter().cloned());
            Launch {
                binary: resolve_binary(&process.binary),
                process: process.clone(),
                args,
            }
        })
        .collect()
}
