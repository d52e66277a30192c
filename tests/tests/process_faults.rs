//! The scenario's fault schedule on the real binaries: SIGKILL, SIGTERM, pauses,
//! crash loops and slow starts done by `lab` on the world's clock, link faults
//! over the lab's Wi-Fi, and the determinism of it all in lockstep.

use fleetlab_tests::TestRun;
use serde_json::Value;

/// One QDrone holding 1 m over the lab Wi-Fi of uav-ugv-leader-follower (5 ± 2 ms,
/// ≈ 1 % bursty loss on the mocap link), with `faults` appended.
fn hover_with_faults(duration_s: f64, faults: &str) -> String {
    format!(
        r#"
name = "faulty-lab"
seed = 5
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[supervision]
backoff_initial_s = 0.01

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]

[network.profiles.lab_wifi]
delay = {{ base_s = 0.005, jitter_s = 0.002, distribution = "normal" }}
loss = {{ model = "gilbert_elliott", p = 0.003, r = 0.3 }}

[[network.links]]
link = "mocap -> *"
profile = "lab_wifi"
{faults}
"#
    )
}

fn lab_run(run: &mut TestRun, text: &str) -> Value {
    let path = run.write_scenario(text);
    run.lab_run_passing(&path)
}

fn fault_events(run: &TestRun) -> Vec<Value> {
    run.lab_events()
        .into_iter()
        .filter(|e| e["event"] == "fault")
        .collect()
}

fn process<'a>(summary: &'a Value, name: &str) -> &'a Value {
    summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap()
}

/// The world's final state of the run, without the wall-clock parts.
fn final_vehicles(run: &TestRun) -> Value {
    run.lab_final_state()["vehicles"].clone()
}

const SCHEDULE: &str = r#"
[[faults]]
at_s = 3.0
action = "kill"
process = "qdrone"

[[faults]]
at_s = 5.0
action = "partition"
link = "mocap -> qdrone"
for_s = 0.05

[[faults]]
at_s = 6.0
action = "pause"
process = "qdrone"
for_s = 0.3

[[faults]]
at_s = 7.0
action = "set_link"
link = "mocap -> qdrone"
profile = "lab_wifi"
"#;

#[test]
fn one_seed_in_lockstep_makes_the_same_faults_and_the_same_flight_twice() {
    let mut runs: Vec<(String, Value)> = Vec::new();
    for attempt in 0..2 {
        let mut run = TestRun::new(&format!("determinism{attempt}"));
        let summary = lab_run(&mut run, &hover_with_faults(9.0, SCHEDULE));
        assert_eq!(summary["passed"], true, "{summary:#}");
        assert_eq!(process(&summary, "qdrone")["restarts"], 1);
        let faults = std::fs::read_to_string(run.lab_dir().join("faults.jsonl")).unwrap();
        assert!(faults.contains(r#""fault":"kill""#), "{faults}");
        assert!(faults.contains(r#""cause":"outage""#), "{faults}");
        assert!(faults.contains(r#""fate":"delay""#), "{faults}");
        runs.push((faults, final_vehicles(&run)));
    }
    assert!(
        runs[0].0 == runs[1].0,
        "faults.jsonl differs between the runs"
    );
    assert_eq!(runs[0].1, runs[1].1, "final vehicle states differ");
}

#[test]
fn a_killed_drone_is_replaced_at_its_tick_and_flies_on() {
    let mut run = TestRun::new("killed");
    let faults = r#"
[[faults]]
at_s = 2.0
action = "kill"
process = "qdrone"
"#;
    let summary = lab_run(&mut run, &hover_with_faults(6.0, faults));
    assert_eq!(summary["passed"], true, "{summary:#}");
    let events = fault_events(&run);
    assert_eq!(events.len(), 1, "{events:#?}");
    assert_eq!(events[0]["process"], "qdrone");
    assert_eq!(process(&summary, "qdrone")["restarts"], 1);
    let log = std::fs::read_to_string(run.lab_dir().join("faults.jsonl")).unwrap();
    let kill: Value = log
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .find(|d| d["fault"] == "kill")
        .expect("the kill is in faults.jsonl");
    assert_eq!(kill["tick"], 200);
    assert_eq!(kill["t_ns"], 2_000_000_000u64);
    // The replacement took over in the air: still within 10 cm of the setpoint.
    let vehicles = final_vehicles(&run);
    let z = vehicles[0]["position"][2].as_f64().unwrap();
    assert!((z - 1.0).abs() < 0.1, "{vehicles:#}");
}

#[test]
fn a_paused_drone_misses_sim_time_without_a_liveness_kill() {
    let mut run = TestRun::new("paused");
    let faults = r#"
[[faults]]
at_s = 2.0
action = "pause"
process = "qdrone"
for_s = 0.5
"#;
    // A liveness deadline shorter than the wall time a debug-build pause may take.
    let text = hover_with_faults(5.0, faults).replace(
        "backoff_initial_s = 0.01",
        "backoff_initial_s = 0.01\nheartbeat_deadline_s = 0.3",
    );
    let summary = lab_run(&mut run, &text);
    assert_eq!(summary["passed"], true, "{summary:#}");
    let actions: Vec<String> = fault_events(&run)
        .iter()
        .map(|e| e["action"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(actions, ["Stop", "Continue"]);
    assert!(
        !run.lab_events()
            .iter()
            .any(|e| e["event"] == "liveness_miss"),
        "a paused process is not watched"
    );
    assert_eq!(process(&summary, "qdrone")["restarts"], 0);
    // The drone's log says it skipped the ticks it slept through.
    let log = std::fs::read_to_string(run.lab_dir().join("logs").join("qdrone.log")).unwrap();
    assert!(log.contains("ticks missed"), "{log}");
}

#[test]
fn a_crash_loop_escalates_when_it_exceeds_the_restart_intensity() {
    let mut run = TestRun::new("crashloop");
    let faults = r#"
[[faults]]
at_s = 1.0
action = "crash_loop"
process = "qdrone"
times = 10
"#;
    let text = hover_with_faults(3600.0, faults).replace(
        "backoff_initial_s = 0.01",
        "backoff_initial_s = 0.01\nbackoff_max_s = 0.01\nmax_restarts = 3",
    );
    let path = run.write_scenario(&text);
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert_eq!(status.code(), Some(1), "{}", run.console("lab"));
    let summary = run.lab_summary();
    assert!(
        summary["outcome"]
            .as_str()
            .unwrap()
            .contains("exceeded its restart intensity"),
        "{summary:#}"
    );
    let console = std::fs::read_to_string(run.lab_dir().join("logs").join("qdrone.console.log"))
        .unwrap_or_default();
    assert!(console.contains("crashing during start-up"), "{console}");
}

#[test]
fn a_crash_loop_shorter_than_the_intensity_limit_recovers() {
    let mut run = TestRun::new("crashrecover");
    let faults = r#"
[[faults]]
at_s = 1.0
action = "crash_loop"
process = "qdrone"
times = 2
"#;
    let summary = lab_run(&mut run, &hover_with_faults(3.0, faults));
    assert_eq!(summary["passed"], true, "{summary:#}");
    // The kill, then two starts that crash, then one that flies.
    assert_eq!(process(&summary, "qdrone")["restarts"], 3);
}

#[test]
fn a_slow_start_reports_ready_late_and_the_clock_waits_for_it() {
    let mut run = TestRun::new("slowstart");
    let faults = r#"
[[faults]]
at_s = 0.0
action = "slow_start"
process = "qdrone"
delay_s = 0.5
"#;
    let summary = lab_run(&mut run, &hover_with_faults(2.0, faults));
    assert_eq!(summary["passed"], true, "{summary:#}");
    let events = run.lab_events();
    let at = |event: &str| {
        events
            .iter()
            .find(|e| e["event"] == event && e["process"] == "qdrone")
            .and_then(|e| e["t_wall_s"].as_f64())
            .unwrap_or_else(|| panic!("no {event} with t_wall_s in {events:#?}"))
    };
    assert!(at("ready") - at("start") >= 0.5);
}

#[test]
fn the_lab_wifi_demo_scenario_passes_its_checks() {
    let mut run = TestRun::new("labwifidemo");
    run.spawn(
        "lab",
        run.lab_run(&fleetlab_tests::scenario("hover-lab-wifi.toml")),
    );
    let status = run.wait("lab");
    assert!(status.success(), "{}", run.console("lab"));
    let summary = run.lab_summary();
    assert_eq!(summary["passed"], true, "{summary:#}");
    let mocap = summary["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["from"] == "mocap")
        .unwrap();
    assert_eq!(mocap["balanced"], true, "{mocap:#}");
    assert!(mocap["outage_drops"].as_u64().unwrap() > 1000, "{mocap:#}");
}
