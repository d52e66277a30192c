//! `[network]` and `[[faults]]`: located errors, and the rules and process faults
//! a valid file resolves to.

use scenario::{ProcessFaultKind, Scenario, ScenarioErrors};

fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(scenario) => panic!("expected errors, loaded {scenario:?}"),
        Err(errors) => errors,
    }
}

/// A drone under control (so a process `qdrone` exists) and a lab Wi-Fi profile.
const BASE: &str = r#"name = "t"
duration_s = 30.0

[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = { position = [0.0, 0.0, 0.0] }
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]

[network.profiles.lab_wifi]
delay = { base_s = 0.005, jitter_s = 0.002, distribution = "normal" }
loss = { model = "gilbert_elliott", p = 0.003, r = 0.3 }
"#;

#[test]
fn a_profile_value_out_of_range_is_located_at_its_field() {
    let text =
        format!("{BASE}\n[network.profiles.bad]\nloss = {{ model = \"bernoulli\", p = 1.5 }}\n");
    let errors = errors_of(&text);
    let error = errors
        .for_field("network.profiles.bad.loss.p")
        .unwrap_or_else(|| panic!("{errors}"));
    assert_eq!((error.line, error.column), (21, 35), "{error}");
    assert!(error.message.contains("1.5"), "{error}");
}

#[test]
fn a_link_to_no_process_and_an_unknown_profile_are_reported_together() {
    let text = format!(
        "{BASE}\n[[network.links]]\nlink = \"mocap -> ugv\"\nprofile = \"lab_wifi\"\n\n[[network.links]]\nlink = \"mocap -> *\"\nprofile = \"bad_wifi\"\n"
    );
    let errors = errors_of(&text);
    let link = errors
        .for_field("network.links[0].link")
        .unwrap_or_else(|| panic!("{errors}"));
    assert!(
        link.message.contains("\"ugv\" matches no process"),
        "{link}"
    );
    let profile = errors
        .for_field("network.links[1].profile")
        .unwrap_or_else(|| panic!("{errors}"));
    assert!(
        profile.message.contains("lab_wifi"),
        "lists the known ones: {profile}"
    );
}

#[test]
fn a_malformed_link_says_how_to_write_one() {
    let text =
        format!("{BASE}\n[[network.links]]\nlink = \"mocap => qdrone\"\nprofile = \"lab_wifi\"\n");
    let errors = errors_of(&text);
    let error = errors.for_field("network.links[0].link").unwrap();
    assert!(error.message.contains("\"FROM -> TO\""), "{error}");
}

#[test]
fn faults_are_checked_against_their_action() {
    let text = format!(
        r#"{BASE}
[[faults]]
at_s = 40.0
action = "kill"
process = "qdrone"

[[faults]]
at_s = 1.0
action = "pause"
process = "qdrone"

[[faults]]
at_s = 1.0
action = "kill"
process = "world"

[[faults]]
at_s = 1.0
action = "partition"
link = "mocap -> qdrone"
for_s = 1.0
profile = "lab_wifi"

[[faults]]
at_s = 1.0
action = "explode"
process = "qdrone"
"#
    );
    let errors = errors_of(&text);
    let message = |field: &str| {
        errors
            .for_field(field)
            .unwrap_or_else(|| panic!("no error at {field}: {errors}"))
            .message
            .clone()
    };
    // Unknown actions are caught by the type layer, before the rules below.
    assert!(message("faults[4].action").contains("explode"));
    let text = text.replace("action = \"explode\"", "action = \"terminate\"");
    let errors = errors_of(&text);
    let message = |field: &str| {
        errors
            .for_field(field)
            .unwrap_or_else(|| panic!("no error at {field}: {errors}"))
            .message
            .clone()
    };
    let at_s = message("faults[0].at_s");
    assert!(at_s.contains("[0, 30)"), "{at_s}");
    assert!(message("faults[1]").contains("needs `for_s`"));
    assert!(message("faults[2].process").contains("the world drives the clock"));
    assert!(message("faults[3].profile").contains("does not apply"));
}

#[test]
fn a_valid_schedule_resolves_to_rules_and_ticks() {
    let text = format!(
        r#"{BASE}
[[network.links]]
link = "mocap -> *"
profile = "lab_wifi"

[[faults]]
at_s = 12.0
action = "partition"
link = "mocap <-> qdrone"
for_s = 3.0
mode = "hold"

[[faults]]
at_s = 20.005
action = "pause"
process = "qdrone"
for_s = 2.0

[[faults]]
at_s = 5.0
action = "crash_loop"
process = "qdrone"
"#
    );
    let scenario = Scenario::from_str(&text, "x.toml").unwrap_or_else(|e| panic!("{e}"));
    let rules = scenario.link_rules();
    assert_eq!(
        rules.len(),
        3,
        "the assignment, then both directions of the partition"
    );
    assert_eq!((rules[0].from_ns, rules[0].until_ns), (0, u64::MAX));
    assert_eq!(
        (rules[1].from_ns, rules[1].until_ns),
        (12_000_000_000, 15_000_000_000)
    );
    assert!(rules[1].from.matches("mocap") && rules[1].to.matches("qdrone"));
    assert!(rules[2].from.matches("qdrone") && rules[2].to.matches("mocap"));
    assert_eq!(rules[1].origin, "faults[0]");

    let faults = scenario.process_faults();
    // In time order; ticks at 100 Hz, a fault between ticks acts at the next one.
    assert_eq!(faults[0].kind, ProcessFaultKind::CrashLoop { times: 3 });
    assert_eq!(faults[0].tick, 500);
    assert_eq!(faults[1].tick, 2001);
    assert_eq!(
        faults[1].kind,
        ProcessFaultKind::Pause { resume_tick: 2201 }
    );
    assert_eq!(faults[1].field, "faults[1]");
}

#[test]
fn a_pause_ending_within_its_own_tick_is_continued_at_the_next_one() {
    let text = format!(
        "{BASE}\n[[faults]]\nat_s = 1.005\naction = \"pause\"\nprocess = \"qdrone\"\nfor_s = 0.001\n"
    );
    let scenario = Scenario::from_str(&text, "x.toml").unwrap_or_else(|e| panic!("{e}"));
    let faults = scenario.process_faults();
    assert_eq!(faults[0].tick, 101);
    assert_eq!(faults[0].kind, ProcessFaultKind::Pause { resume_tick: 102 });
}

#[test]
fn an_axis_error_check_needs_its_axis_and_statistic_and_only_it_takes_them() {
    let text = format!(
        r#"{BASE}
[[checks]]
name = "x rmse"
metric = "axis_error"
vehicle = "qdrone"
axis = "x"

[[checks]]
name = "contacts"
metric = "contacts"
statistic = "rmse"
"#
    );
    let errors = errors_of(&text);
    let missing = errors
        .for_field("checks[0]")
        .unwrap_or_else(|| panic!("{errors}"));
    assert!(
        missing.message.contains("missing field `statistic`"),
        "{missing}"
    );
    let refused = errors
        .for_field("checks[1].statistic")
        .unwrap_or_else(|| panic!("{errors}"));
    assert!(
        refused.message.contains("applies only to axis_error"),
        "{refused}"
    );
}
