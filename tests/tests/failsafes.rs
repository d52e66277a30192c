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
    run.lab_run_passing(&path)
}

fn final_vehicle(run: &TestRun) -> Value {
    run.lab_final_state()["vehicles"][0].clone()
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

/// A QDrone flying the orders of a ground station that streams "go to (0, 0, 1)"
/// every tick, then "(0.5, 0, 1)" from `switch_at_s`; `faults` appended.
fn mission(scenario: &std::path::Path, duration_s: f64, switch_at_s: f64, faults: &str) -> String {
    format!(
        r#"
name = "mission-failsafe"
seed = 4
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "mission"
[vehicles.failsafe]
datalink_loss_timeout_s = 1.0
datalink_hold_then_land_s = 3.0
command_max_age_s = 0.5

[[processes]]
name = "ground"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = ["--scenario", "{}", "--send-goto", "qdrone", "--goto", "0,0,1", "--switch-at", "{switch_at_s}", "--then-goto", "0.5,0,1"]
{faults}
"#,
        scenario.display()
    )
}

fn drone_log(run: &TestRun) -> String {
    std::fs::read_to_string(run.lab_dir().join("logs").join("qdrone.log")).unwrap()
}

/// The drone's position at sim time `t_s` (the first truth row at or after it).
fn position_at(run: &TestRun, t_s: f64) -> [f64; 3] {
    let text = std::fs::read_to_string(run.lab_dir().join("world").join("truth.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|line| line.split(',').collect::<Vec<_>>())
        .find(|f| f[0].parse::<f64>().unwrap() >= t_s - 1e-9)
        .map(|f| [2, 3, 4].map(|i| f[i].parse::<f64>().unwrap()))
        .expect("a row")
}

#[test]
fn a_short_mission_link_loss_holds_and_the_healed_link_resumes_without_replaying() {
    let mut run = TestRun::new("dlhold");
    let path = run.lab_dir().with_extension("toml");
    // The link goes down at 8 s for 2 s and holds what is sent, then releases it
    // all at once: 200 orders up to 2 s old, the target having moved at 9 s. The
    // last order heard arrived at 8.0 s (a peer's order arrives the tick after it
    // was sent): hold from 9.0 s.
    let faults = r#"
[[faults]]
at_s = 8.0
action = "partition"
link = "ground -> qdrone"
for_s = 2.0
mode = "hold"
"#;
    std::fs::write(&path, mission(&path, 16.0, 9.0, faults)).unwrap();
    lab_run(&mut run, &std::fs::read_to_string(&path).unwrap());
    let log = drone_log(&run);
    let failsafe: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("datalink failsafe"))
        .collect();
    assert_eq!(failsafe.len(), 2, "{log}");
    assert!(failsafe[0].contains("sim_time_s=9.0 mode=Hold"), "{log}");
    assert!(failsafe[1].contains("sim_time_s=10.0") && failsafe[1].contains("mode=Nominal"));
    // Held where it was, at (0, 0, 1), while the new target was not heard of.
    let held = position_at(&run, 9.9);
    assert!(
        held[0].abs() < 0.02 && (held[2] - 1.0).abs() < 0.05,
        "{held:?}"
    );
    // The backlog was not acted upon: every released order older than 0.5 s was
    // rejected; then fresh orders took it to (0.5, 0, 1).
    let stale = log
        .lines()
        .find(|l| l.contains("mission orders not acted upon"))
        .unwrap();
    assert!(stale.contains("\"too_old\": 150"), "{stale}");
    let end = position_at(&run, 15.9);
    assert!(
        (end[0] - 0.5).abs() < 0.02 && (end[2] - 1.0).abs() < 0.05,
        "{end:?}"
    );
}

#[test]
fn a_long_mission_link_loss_lands_the_drone_and_it_stays_down() {
    let mut run = TestRun::new("dlland");
    let path = run.lab_dir().with_extension("toml");
    let faults = r#"
[[faults]]
at_s = 8.0
action = "partition"
link = "ground -> qdrone"
for_s = 10.0
"#;
    std::fs::write(&path, mission(&path, 24.0, 100.0, faults)).unwrap();
    lab_run(&mut run, &std::fs::read_to_string(&path).unwrap());
    let log = drone_log(&run);
    let failsafe: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("datalink failsafe"))
        .collect();
    assert_eq!(failsafe.len(), 2, "{log}");
    assert!(failsafe[0].contains("sim_time_s=9.0 mode=Hold"), "{log}");
    assert!(failsafe[1].contains("sim_time_s=12.0 mode=Land"), "{log}");
    assert!(log.contains("landed: motors off"), "{log}");
    let vehicle = final_vehicle(&run);
    assert!(
        vehicle["position"][2].as_f64().unwrap() < 0.05,
        "{vehicle:#}"
    );
    assert_eq!(vehicle["hard_contacts"], 0, "{vehicle:#}");
}
