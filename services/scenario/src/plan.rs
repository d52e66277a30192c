//! The run's process plan: the world, the `[[processes]]` entries with their fleet
//! templates expanded, and a process for every controlled vehicle that no entry
//! covers, each with its supervision resolved.

use std::collections::{BTreeMap, HashSet};

use crate::schema::{
    ProcessEntry, ProcessRole, RestartPolicy, Scenario, SupervisionSettings, VehicleModel,
};

/// Most instances one fleet template may declare.
pub(crate) const MAX_INSTANCES: u32 = 1000;

/// One process of the run, ready for the supervisor to start.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedProcess {
    /// Unique in the run; a vehicle process bears its vehicle's name.
    pub name: String,
    /// What the process is to the run.
    pub role: ProcessRole,
    /// Executable: a file name (looked up beside `lab`) or a path.
    pub binary: String,
    /// The user's extra arguments.
    pub args: Vec<String>,
    /// The user's extra environment, sorted by key.
    pub env: Vec<(String, String)>,
    /// Fully resolved supervision.
    pub supervision: Supervision,
    /// Whether the world's lockstep clock waits for this process each tick (the
    /// vehicle and mission-server roles).
    pub lockstep_participant: bool,
    /// Whether the process only reads the run (the recorder), so the clock may
    /// run a tick ahead of it (`runtime::clock::ClockPlan::observers`).
    pub lockstep_observer: bool,
    /// Where the process is declared, for error locations: `processes[2]`,
    /// `vehicles[0]`, or `world` for the implicit world process.
    pub field: String,
}

/// How one process is restarted and watched, resolved from the scenario's
/// [`SupervisionSettings`] tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervision {
    /// When the process is restarted.
    pub restart: RestartPolicy,
    /// Delay before the second restart in a row (s; the first is immediate);
    /// doubles with each further one.
    pub backoff_initial_s: f64,
    /// Cap of the restart delay (s); ≥ `backoff_initial_s`.
    pub backoff_max_s: f64,
    /// More restarts than this within `restart_period_s` fail the run.
    pub max_restarts: u32,
    /// Window of the restart intensity limit (s).
    pub restart_period_s: f64,
    /// Time from start to the ready report before the start fails (s).
    pub ready_timeout_s: f64,
    /// Longest silence between two heartbeats before the process is killed (s).
    pub heartbeat_deadline_s: f64,
    /// Time between SIGTERM and SIGKILL when stopping (s).
    pub stop_grace_s: f64,
}

impl Supervision {
    /// The built-in supervision of a process with `role`: what applies when no
    /// table of the scenario sets a field.
    pub fn builtin(role: ProcessRole) -> Self {
        Self {
            // Restarting the world would lose the run's physics.
            restart: match role {
                ProcessRole::World => RestartPolicy::Temporary,
                _ => RestartPolicy::Permanent,
            },
            backoff_initial_s: 0.1,
            backoff_max_s: 5.0,
            max_restarts: 5,
            restart_period_s: 10.0,
            ready_timeout_s: 10.0,
            heartbeat_deadline_s: 1.0,
            stop_grace_s: 3.0,
        }
    }
}

impl Scenario {
    /// The run's processes in start order: the world; the `[[processes]]` entries
    /// in file order, fleet templates expanded in index order; then a process for
    /// each vehicle with a `[vehicles.control]` table that no vehicle entry covers,
    /// and after it its companion board's (`[vehicles.companion]`), in vehicle order. Meaningful for loaded (hence valid) scenarios only.
    pub fn processes(&self) -> Vec<PlannedProcess> {
        expand(self)
            .into_iter()
            .map(|process| PlannedProcess {
                supervision: process.supervision(),
                binary: process
                    .binary
                    .expect("validation gives every process a binary"),
                lockstep_participant: process.lockstep.unwrap_or(matches!(
                    process.role,
                    ProcessRole::Vehicle
                        | ProcessRole::MissionServer
                        | ProcessRole::GroundStation
                        | ProcessRole::Companion
                        | ProcessRole::Recorder
                )),
                lockstep_observer: process.role == ProcessRole::Recorder,
                name: process.name,
                role: process.role,
                args: process.args,
                env: process.env.into_iter().collect(),
                field: process.field,
            })
            .collect()
    }
}

/// A supervision table of the file and its field path.
#[derive(Clone)]
pub(crate) struct Layer<'a> {
    pub settings: &'a SupervisionSettings,
    pub field: String,
}

/// A process of the plan, expanded from a scenario that may still be invalid.
pub(crate) struct Expanded<'a> {
    pub name: String,
    /// The field that gave the process its name: `processes[1].name`,
    /// `vehicles[0].name`, or `world`.
    pub name_field: String,
    pub role: ProcessRole,
    /// `None` when the file gives none and the role has no default.
    pub binary: Option<String>,
    /// The entry's `lockstep`, if it sets one.
    pub lockstep: Option<bool>,
    pub args: Vec<String>,
    pub env: BTreeMap<String, String>,
    /// The supervision tables that apply, most specific first.
    pub layers: Vec<Layer<'a>>,
    /// Where the process is declared (see [`PlannedProcess::field`]).
    pub field: String,
}

impl Expanded<'_> {
    /// Each field from the most specific table that sets it, else the built-in.
    pub fn supervision(&self) -> Supervision {
        let builtin = Supervision::builtin(self.role);
        let layers = &self.layers;
        Supervision {
            restart: first_set(layers, |s| s.restart).unwrap_or(builtin.restart),
            backoff_initial_s: first_set(layers, |s| s.backoff_initial_s)
                .unwrap_or(builtin.backoff_initial_s),
            backoff_max_s: first_set(layers, |s| s.backoff_max_s).unwrap_or(builtin.backoff_max_s),
            max_restarts: first_set(layers, |s| s.max_restarts).unwrap_or(builtin.max_restarts),
            restart_period_s: first_set(layers, |s| s.restart_period_s)
                .unwrap_or(builtin.restart_period_s),
            ready_timeout_s: first_set(layers, |s| s.ready_timeout_s)
                .unwrap_or(builtin.ready_timeout_s),
            heartbeat_deadline_s: first_set(layers, |s| s.heartbeat_deadline_s)
                .unwrap_or(builtin.heartbeat_deadline_s),
            stop_grace_s: first_set(layers, |s| s.stop_grace_s).unwrap_or(builtin.stop_grace_s),
        }
    }
}

fn first_set<T>(
    layers: &[Layer<'_>],
    field: impl Fn(&SupervisionSettings) -> Option<T>,
) -> Option<T> {
    layers.iter().find_map(|layer| field(layer.settings))
}

/// The plan in start order (see [`Scenario::processes`]). Tolerates invalid
/// scenarios, so that validation can check the plan: only the first world entry
/// counts, and out-of-range instance overrides apply to no instance.
pub(crate) fn expand(scenario: &Scenario) -> Vec<Expanded<'_>> {
    let top = Layer {
        settings: &scenario.supervision,
        field: "supervision".to_owned(),
    };
    let world_entry = scenario
        .processes
        .iter()
        .position(|entry| entry.role == ProcessRole::World);
    let mut plan = match world_entry {
        Some(i) => entry_processes(scenario, i, &top),
        None => vec![Expanded {
            name: "world".to_owned(),
            name_field: "world".to_owned(),
            role: ProcessRole::World,
            binary: Some(WORLD_BINARY.to_owned()),
            lockstep: None,
            args: Vec::new(),
            env: BTreeMap::new(),
            layers: vec![top.clone()],
            field: "world".to_owned(),
        }],
    };
    for (i, entry) in scenario.processes.iter().enumerate() {
        if entry.role != ProcessRole::World {
            plan.extend(entry_processes(scenario, i, &top));
        }
    }
    let covered: HashSet<String> = plan
        .iter()
        .filter(|process| matches!(process.role, ProcessRole::Vehicle | ProcessRole::Companion))
        .map(|process| process.name.clone())
        .collect();
    for (i, vehicle) in scenario.vehicles.iter().enumerate() {
        if vehicle.control.is_some() && !covered.contains(&vehicle.name) {
            plan.push(Expanded {
                name: vehicle.name.clone(),
                name_field: format!("vehicles[{i}].name"),
                role: ProcessRole::Vehicle,
                binary: Some(vehicle_binary(vehicle.model).to_owned()),
                lockstep: None,
                args: Vec::new(),
                env: BTreeMap::new(),
                layers: vec![top.clone()],
                field: format!("vehicles[{i}]"),
            });
        }
        if let Some(name) = vehicle.companion_process()
            && !covered.contains(&name)
        {
            plan.push(Expanded {
                name,
                name_field: format!("vehicles[{i}].companion"),
                role: ProcessRole::Companion,
                binary: Some(COMPANION_BINARY.to_owned()),
                lockstep: None,
                args: Vec::new(),
                env: BTreeMap::new(),
                layers: vec![top.clone()],
                field: format!("vehicles[{i}].companion"),
            });
        }
    }
    if scenario.record.is_some() {
        plan.push(Expanded {
            name: crate::record::RECORDER_PROCESS.to_owned(),
            name_field: "record".to_owned(),
            role: ProcessRole::Recorder,
            binary: Some(RECORDER_PROCESS_BINARY.to_owned()),
            lockstep: None,
            args: Vec::new(),
            env: BTreeMap::new(),
            layers: vec![top.clone()],
            field: "record".to_owned(),
        });
    }
    plan
}

const WORLD_BINARY: &str = "sim-world";
const COMPANION_BINARY: &str = "companion";
const RECORDER_PROCESS_BINARY: &str = "recorder";

fn vehicle_binary(model: VehicleModel) -> &'static str {
    match model {
        VehicleModel::Qdrone | VehicleModel::Bebop | VehicleModel::X550 => "drone",
        VehicleModel::Qbot2e | VehicleModel::Pioneer3dx => "ugv",
    }
}

/// The processes of `processes[i]`: one, or one per instance of a fleet template.
fn entry_processes<'a>(scenario: &'a Scenario, i: usize, top: &Layer<'a>) -> Vec<Expanded<'a>> {
    let entry: &ProcessEntry = &scenario.processes[i];
    let at = format!("processes[{i}]");
    let entry_layer = Layer {
        settings: &entry.supervision,
        field: format!("{at}.supervision"),
    };
    let instances: Vec<(String, Option<usize>)> = match entry.count {
        None => vec![(entry.name.clone(), None)],
        Some(count) => (1..=count.min(MAX_INSTANCES))
            .map(|index| {
                let name = format!("{}-{index}", entry.name);
                (name, entry.instances.iter().position(|o| o.index == index))
            })
            .collect(),
    };
    instances
        .into_iter()
        .map(|(name, instance)| {
            let mut args = entry.args.clone();
            let mut env = entry.env.clone();
            let mut layers = vec![entry_layer.clone(), top.clone()];
            if let Some(j) = instance {
                let instance = &entry.instances[j];
                if let Some(instance_args) = &instance.args {
                    args.clone_from(instance_args);
                }
                env.extend(instance.env.clone());
                layers.insert(
                    0,
                    Layer {
                        settings: &instance.supervision,
                        field: format!("{at}.instances[{j}].supervision"),
                    },
                );
            }
            let binary = entry.binary.clone().or_else(|| match entry.role {
                ProcessRole::World => Some(WORLD_BINARY.to_owned()),
                ProcessRole::Vehicle => scenario
                    .vehicle(&name)
                    .map(|vehicle| vehicle_binary(vehicle.model).to_owned()),
                ProcessRole::MissionServer => Some("mission-server".to_owned()),
                ProcessRole::GroundStation => Some("ground-station".to_owned()),
                ProcessRole::Companion => Some(COMPANION_BINARY.to_owned()),
                ProcessRole::Recorder => Some(RECORDER_PROCESS_BINARY.to_owned()),
                ProcessRole::Service => None,
            });
            Expanded {
                name,
                name_field: format!("{at}.name"),
                role: entry.role,
                binary,
                lockstep: entry.lockstep,
                args,
                env,
                layers,
                field: at.clone(),
            }
        })
        .collect()
}
