//! The vehicles' failsafes on the real binaries, triggered through the lab network.

use fleetlab_tests::TestRun;
use serde_json::Value;

/// One QDrone holding 1 m; `faults` appended.
fn hover(duration_s: f64, faults: &str) -> String {
    format!(
        r#"
name = "failsafe"
seed = 2
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]
[vehicles.failsafe]
pose_timeout_s = 0.2
estimate_hold_s = 1.0
{faults}
"#
    )
}

fn lab_run(run: &mut TestRun, text: &str) -> Value {
    let path = run.write_scenario(text);
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert!(status.success(), "{}", run.console("lab"));
    run.lab_summary()
}

fn final_vehicle(run: &TestRun) -> Value {
    let path = run.lab_dir().join("world").join("final_state.json");
    let state: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    state["vehicles"][0].clone()
}

#[test]
fn a_drone_that_loses_mocap_holds_then_lands_softly_and_stays_down() {
    let mut run = TestRun::new("mocaploss");
    // Mocap is cut at 6 s for 4 s; the last pose is that of 5.99 s: hold from
    // 6.19 s, land from 7.19 s (from 1 m, touching down below 0.3 m/s after about
    // 8 s), and the landing is not undone when mocap returns at 10 s.
    let faults = r#"
[[faults]]
at_s = 6.0
action = "partition"
link = "mocap -> qdrone"
for_s = 4.0
"#;
    lab_run(&mut run, &hover(25.0, faults));
    let log = std::fs::read_to_string(run.lab_dir().join("logs").join("qdrone.log")).unwrap();
    let transitions: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("pose-source failsafe"))
        .collect();
    assert_eq!(transitions.len(), 2, "{log}");
    assert!(transitions[0].contains("sim_time_s=6.19 mode=HoldOnEstimate"));
    assert!(transitions[1].contains("sim_time_s=7.19 mode=Land"));
    let vehicle = final_vehicle(&run);
    let z = vehicle["position"][2].as_f64().unwrap();
    assert!(z < 0.05, "landed: {vehicle:#}");
    assert_eq!(vehicle["hard_contacts"], 0, "a soft landing: {vehicle:#}");
    assert!(vehicle["contacts"].as_u64().unwrap() >= 1, "{vehicle:#}");
}

#[test]
fn a_mocap_gap_shorter_than_the_timeout_changes_nothing() {
    let mut run = TestRun::new("mocapgap");
    let faults = r#"
[[faults]]
at_s = 6.0
action = "partition"
link = "mocap -> qdrone"
for_s = 0.15
"#;
    lab_run(&mut run, &hover(9.0, faults));
    let log = std::fs::read_to_string(run.lab_dir().join("logs").join("qdrone.log")).unwrap();
    assert!(!log.contains("pose-source failsafe"), "{log}");
    let z = final_vehicle(&run)["position"][2].as_f64().unwrap();
    assert!((z - 1.0).abs() < 0.05, "still holding 1 m: {z}");
}
