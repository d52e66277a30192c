//! From a scenario to the ordered list of processes a run starts.

use std::path::{Path, PathBuf};

use scenario::{ClockMode, Scenario, VehicleKind};

/// The world process's name in every run.
pub const WORLD: &str = "world";

/// One process to start.
#[derive(Debug, Clone)]
pub struct ProcessPlan {
    pub name: String,
    pub binary: PathBuf,
    pub args: Vec<String>,
}

impl ProcessPlan {
    /// The command as a person would type it (identity comes from the environment).
    pub fn command_line(&self) -> String {
        std::iter::once(self.binary.display().to_string())
            .chain(self.args.iter().cloned())
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// Command-line overrides of the scenario's own settings.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub mode: Option<ClockMode>,
    pub duration_s: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error(
        "vehicle {vehicle:?}: there is no onboard process for {kind:?} vehicles yet \
         (only aerial vehicles with a controller run here)"
    )]
    NoOnboardProcess { vehicle: String, kind: VehicleKind },
}

/// Where the lab's process binaries are: beside the `lab` executable.
pub fn binary_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The world first (it owns the clock), then each vehicle's onboard computer.
pub fn plan(
    scenario: &Scenario,
    scenario_path: &Path,
    overrides: &Overrides,
) -> Result<Vec<ProcessPlan>, PlanError> {
    let bin = binary_dir();
    let scenario_arg = scenario_path.display().to_string();
    let mut onboard = Vec::new();
    for vehicle in scenario.vehicles.iter().filter(|v| v.control.is_some()) {
        if vehicle.kind() != VehicleKind::Aerial {
            return Err(PlanError::NoOnboardProcess {
                vehicle: vehicle.name.clone(),
                kind: vehicle.kind(),
            });
        }
        onboard.push(ProcessPlan {
            name: vehicle.name.clone(),
            binary: bin.join("drone"),
            args: vec!["--scenario".into(), scenario_arg.clone()],
        });
    }
    let mut world_args = vec!["--scenario".into(), scenario_arg.clone()];
    let participants: Vec<&str> = onboard.iter().map(|p| p.name.as_str()).collect();
    if !participants.is_empty() {
        world_args.extend(["--participants".into(), participants.join(",")]);
    }
    if let Some(mode) = overrides.mode {
        let mode = match mode {
            ClockMode::Lockstep => "lockstep",
            ClockMode::Realtime => "realtime",
        };
        world_args.extend(["--mode".into(), mode.into()]);
    }
    if let Some(duration) = overrides.duration_s {
        world_args.extend(["--duration".into(), duration.to_string()]);
    }
    let world = ProcessPlan {
        name: WORLD.into(),
        binary: bin.join("sim-world"),
        args: world_args,
    };
    Ok(std::iter::once(world).chain(onboard).collect())
}
