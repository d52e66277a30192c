//! The process part of a scenario: the expanded plan the supervisor starts, the
//! resolution of supervision settings, checks, and the errors of each rule.

use scenario::{
    Metric, PlannedProcess, ProcessRole, RestartPolicy, Scenario, ScenarioErrors, Supervision,
};

/// A minimal valid scenario; tests append to it.
const BASE: &str = r#"name = "t"
duration_s = 10.0

[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }
"#;

/// A vehicle table with a position-hold controller and motion capture, starting at
/// an x of its own (no two vehicles may start in one place).
fn controlled(name: &str, model: &str) -> String {
    let x = f64::from(name.bytes().map(u32::from).sum::<u32>() % 30) * 0.15 - 2.25;
    format!(
        "
[[vehicles]]
name = \"{name}\"
model = \"{model}\"
initial = {{ position = [{x}, 0, 0] }}
sensors = {{ mocap = {{}} }}
control = {{ kind = \"position-hold\", setpoint = [0, 0, 1] }}
"
    )
}

fn load(text: &str) -> Scenario {
    Scenario::from_str(text, "x.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Loads `text`, which must be rejected.
fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(scenario) => panic!("expected errors, loaded {scenario:?}"),
        Err(errors) => errors,
    }
}

/// (field, line, column) of every error, in file order.
fn located(errors: &ScenarioErrors) -> Vec<(&str, usize, usize)> {
    errors
        .errors()
        .iter()
        .map(|e| (e.field.as_deref().unwrap_or(""), e.line, e.column))
        .collect()
}

fn find<'a>(plan: &'a [PlannedProcess], name: &str) -> &'a PlannedProcess {
    plan.iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no process {name:?} in {plan:#?}"))
}

#[test]
fn the_plan_is_the_world_then_the_entries_in_order_then_the_uncovered_controlled_vehicles() {
    let mut text = BASE.to_owned();
    text += &controlled("lead", "qdrone");
    // Each model as its process flies it: a Bebop flies formations only, and
    // the ugv process drives the QBot 2e only.
    text += &controlled("scout-1", "qdrone");
    text += &controlled("scout-2", "qbot2e");
    text += "
[[vehicles]]
name = \"idle\"
model = \"qdrone\"
initial = { position = [1, 1, 0] }
";
    text += &controlled("rover", "qbot2e");
    text += r#"
[[processes]]
name = "logger"
role = "service"
binary = "/opt/lab/logger"
env = { B = "2", A = "1" }

[[processes]]
name = "world"
role = "world"
args = ["--verbose"]

[[processes]]
name = "scout"
role = "vehicle"
count = 2
args = ["--fast"]
env = { MODE = "a", LEVEL = "1" }

[[processes.instances]]
index = 2
args = ["--slow"]
env = { LEVEL = "2" }

[[processes]]
name = "mission-server"
role = "mission-server"
"#;
    let plan = load(&text).processes();

    let summary: Vec<_> = plan
        .iter()
        .map(|p| {
            (
                p.name.as_str(),
                p.role,
                p.binary.as_str(),
                p.field.as_str(),
                p.lockstep_participant,
            )
        })
        .collect();
    assert_eq!(
        summary,
        [
            (
                "world",
                ProcessRole::World,
                "sim-world",
                "processes[1]",
                false
            ),
            (
                "logger",
                ProcessRole::Service,
                "/opt/lab/logger",
                "processes[0]",
                false
            ),
            (
                "scout-1",
                ProcessRole::Vehicle,
                "drone",
                "processes[2]",
                true
            ),
            ("scout-2", ProcessRole::Vehicle, "ugv", "processes[2]", true),
            (
                "mission-server",
                ProcessRole::MissionServer,
                "mission-server",
                "processes[3]",
                true
            ),
            ("lead", ProcessRole::Vehicle, "drone", "vehicles[0]", true),
            ("rover", ProcessRole::Vehicle, "ugv", "vehicles[4]", true),
        ]
    );
    let pairs = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|&(k, v)| (k.to_owned(), v.to_owned()))
            .collect()
    };
    assert_eq!(plan[0].args, ["--verbose"]);
    assert_eq!(
        plan[1].env,
        pairs(&[("A", "1"), ("B", "2")]),
        "sorted by key"
    );
    assert_eq!(plan[2].args, ["--fast"]);
    assert_eq!(plan[2].env, pairs(&[("LEVEL", "1"), ("MODE", "a")]));
    // The override replaces the arguments and is merged over the environment.
    assert_eq!(plan[3].args, ["--slow"]);
    assert_eq!(plan[3].env, pairs(&[("LEVEL", "2"), ("MODE", "a")]));
    assert!(plan[5].args.is_empty() && plan[5].env.is_empty());
}

#[test]
fn a_scenario_without_processes_runs_the_world_and_one_process_per_controlled_vehicle() {
    let plan = load(&format!("{BASE}{}", controlled("a", "qdrone"))).processes();

    let names: Vec<_> = plan
        .iter()
        .map(|p| (p.name.as_str(), p.field.as_str()))
        .collect();
    assert_eq!(names, [("world", "world"), ("a", "vehicles[0]")]);
}

#[test]
fn a_record_table_adds_the_recorder_last_as_the_one_lockstep_observer() {
    let plan = load(&format!("{BASE}{}\n[record]\n", controlled("a", "qdrone"))).processes();

    let roles: Vec<_> = plan
        .iter()
        .map(|p| (p.name.as_str(), p.lockstep_participant, p.lockstep_observer))
        .collect();
    assert_eq!(
        roles,
        [
            ("world", false, false),
            ("a", true, false),
            ("recorder", true, true)
        ]
    );
}

#[test]
fn supervision_resolves_instance_then_entry_then_top_level_then_the_builtin_default() {
    let text = format!(
        "{BASE}{}
[supervision]
backoff_initial_s = 0.2
stop_grace_s = 1.0

[[processes]]
name = \"worker\"
role = \"service\"
binary = \"worker\"
count = 2
supervision = {{ restart = \"transient\", backoff_initial_s = 0.3, max_restarts = 2 }}

[[processes.instances]]
index = 2
supervision = {{ restart = \"temporary\", max_restarts = 7 }}
",
        controlled("lead", "qdrone")
    );
    let plan = load(&text).processes();

    let builtin = Supervision::builtin(ProcessRole::Service);
    assert_eq!(
        (builtin.backoff_initial_s, builtin.backoff_max_s),
        (0.1, 5.0)
    );
    assert_eq!((builtin.max_restarts, builtin.restart_period_s), (5, 10.0));
    assert_eq!(
        (
            builtin.ready_timeout_s,
            builtin.heartbeat_deadline_s,
            builtin.stop_grace_s
        ),
        (10.0, 1.0, 3.0)
    );
    let top_level = Supervision {
        backoff_initial_s: 0.2,
        stop_grace_s: 1.0,
        ..builtin
    };
    // The world's built-in policy is temporary: a restart would lose the physics.
    assert_eq!(
        find(&plan, "world").supervision,
        Supervision {
            restart: RestartPolicy::Temporary,
            ..top_level
        }
    );
    assert_eq!(
        find(&plan, "lead").supervision,
        Supervision {
            restart: RestartPolicy::Permanent,
            ..top_level
        }
    );
    assert_eq!(
        find(&plan, "worker-1").supervision,
        Supervision {
            restart: RestartPolicy::Transient,
            backoff_initial_s: 0.3,
            max_restarts: 2,
            ..top_level
        }
    );
    assert_eq!(
        find(&plan, "worker-2").supervision,
        Supervision {
            restart: RestartPolicy::Temporary,
            backoff_initial_s: 0.3,
            max_restarts: 7,
            ..top_level
        }
    );
}

#[test]
fn checks_load_with_their_metric_subject_window_and_limits() {
    let text = format!(
        "{BASE}{}
[[checks]]
name = \"holds\"
metric = \"setpoint_error_rms_m\"
vehicle = \"lead\"
from_s = 2.0
to_s = 10.0
max = 0.1

[[checks]]
name = \"the world never restarts\"
metric = \"restarts\"
process = \"world\"
max = 0

[[checks]]
name = \"keeps up\"
metric = \"real_time_factor\"
min = 0.5
",
        controlled("lead", "qdrone")
    );
    let checks = load(&text).checks;

    let metrics: Vec<_> = checks.iter().map(|c| c.metric).collect();
    assert_eq!(
        metrics,
        [
            Metric::SetpointErrorRms,
            Metric::Restarts,
            Metric::RealTimeFactor
        ]
    );
    assert_eq!(checks[0].vehicle.as_deref(), Some("lead"));
    assert_eq!((checks[0].from_s, checks[0].to_s), (Some(2.0), Some(10.0)));
    assert_eq!((checks[0].min, checks[0].max), (None, Some(0.1)));
    assert_eq!(checks[1].process.as_deref(), Some("world"));
    assert_eq!((checks[2].min, checks[2].max), (Some(0.5), None));
}

#[test]
fn a_check_on_an_unknown_process_or_vehicle_is_located_at_that_field() {
    let text = format!(
        "{BASE}{}
[[checks]]
name = \"no restart\"
metric = \"restarts\"
process = \"ghost\"
max = 0

[[checks]]
name = \"holds\"
metric = \"setpoint_error_max_m\"
vehicle = \"nobody\"
max = 0.05
",
        controlled("lead", "qdrone")
    );
    let errors = errors_of(&text);

    assert_eq!(
        located(&errors),
        [("checks[0].process", 17, 11), ("checks[1].vehicle", 23, 11)],
        "{errors}"
    );
    assert_eq!(
        errors.errors()[0].message,
        "unknown process \"ghost\" (the processes are: world, lead)"
    );
    assert_eq!(
        errors.errors()[1].message,
        "unknown vehicle \"nobody\" (the vehicles are: lead)"
    );
}

#[test]
fn every_process_and_check_rule_broken_in_one_file_is_reported_at_its_field() {
    let text = r#"name = "t"
duration_s = 10.0

[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }

[supervision]
backoff_max_s = 0.05
stop_grace_s = -1

[[vehicles]]
name = "idle"
model = "qdrone"
initial = { position = [0, 0, 0] }

[[processes]]
name = "logger"
role = "service"

[[processes]]
name = "world"
role = "world"

[[processes]]
name = "world"
role = "world"

[[processes]]
name = "worker"
role = "service"
binary = "worker"
count = 2

[[processes.instances]]
index = 3

[[processes.instances]]
index = 1

[[processes.instances]]
index = 1

[[processes]]
name = "worker-2"
role = "service"
binary = "worker"

[[processes]]
name = "ghost"
role = "vehicle"

[[processes]]
name = "lab"
role = "service"
binary = "lab-helper"

[[processes]]
name = "pool"
role = "service"
binary = "worker"
count = 0

[[checks]]
name = "holds"
metric = "setpoint_error_max_m"
vehicle = "idle"
from_s = 8.0
to_s = 4.0
max = 0.05

[[checks]]
name = "holds"
metric = "contacts"
min = 2
max = 1
"#;
    let errors = errors_of(text);

    assert_eq!(
        located(&errors),
        [
            // The default backoff_initial_s (0.1) exceeds this cap.
            ("supervision.backoff_max_s", 8, 17),
            ("supervision.stop_grace_s", 9, 16),
            ("processes[0]", 16, 1),
            ("processes[2].role", 26, 8),
            ("processes[3].instances[0].index", 35, 9),
            ("processes[3].instances[2].index", 41, 9),
            ("processes[4].name", 44, 8),
            ("processes[5].name", 49, 8),
            ("processes[6].name", 53, 8),
            ("processes[7].count", 61, 9),
            ("checks[0].vehicle", 66, 11),
            ("checks[0].to_s", 68, 8),
            ("checks[1].name", 72, 8),
            ("checks[1].max", 75, 7),
        ],
        "{errors}"
    );
    let message = |field| &errors.for_field(field).expect("reported").message;
    assert_eq!(
        message("supervision.backoff_max_s"),
        "must be >= backoff_initial_s = 0.1 (got 0.05)"
    );
    assert_eq!(
        message("processes[0]"),
        "missing field `binary`: a service has no default binary"
    );
    assert_eq!(
        message("processes[3].instances[2].index"),
        "instance 1 is already overridden by instances[1]"
    );
    assert_eq!(
        message("processes[4].name"),
        "duplicate process name \"worker-2\" (first declared by processes[3])"
    );
    assert_eq!(
        message("checks[0].vehicle"),
        "vehicle \"idle\" has no position-hold control, hence no setpoint"
    );
    assert_eq!(message("checks[0].to_s"), "must be > from_s = 8 (got 4)");
}

#[test]
fn extra_checks_are_reported_like_built_in_ones_at_the_process_binary() {
    let text = format!(
        "{BASE}{}
[[processes]]
name = \"logger\"
role = \"service\"
binary = \"no-such-logger\"
",
        controlled("lead", "qdrone")
    );
    let missing_binaries = |scenario: &Scenario| {
        scenario
            .processes()
            .into_iter()
            .filter(|p| p.binary != "sim-world")
            .map(|p| {
                let field = if p.field.starts_with("processes") {
                    format!("{}.binary", p.field)
                } else {
                    p.field
                };
                (field, format!("binary {:?} not found", p.binary))
            })
            .collect()
    };
    let errors = Scenario::from_str_with(&text, "x.toml", missing_binaries)
        .expect_err("the extra check fails");

    assert_eq!(
        located(&errors),
        [("vehicles[0]", 7, 1), ("processes[0].binary", 17, 10)],
        "{errors}"
    );
    assert_eq!(
        errors.errors()[1].to_string(),
        "x.toml:17:10: processes[0].binary: binary \"no-such-logger\" not found"
    );
}

#[test]
fn extra_checks_run_only_once_the_built_in_validation_passes() {
    let text = BASE.replace("duration_s = 10.0", "duration_s = -1.0");
    let errors = Scenario::from_str_with(&text, "x.toml", |_| -> Vec<(String, String)> {
        panic!("extra checks must not see an invalid scenario")
    })
    .expect_err("the duration is negative");

    assert_eq!(located(&errors), [("duration_s", 2, 14)]);
    assert!(Scenario::from_str_with(BASE, "x.toml", |_| Vec::new()).is_ok());
}
