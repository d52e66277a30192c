//! The three position controllers of uav-ugv-leader-follower §3.6 (`pid`,
//! `fuzzy`, `fuzzy-prefilter`) flying the QDrone in `lab`: takeoff to 1 m over
//! the lab Wi-Fi, then a hover held within a few centimetres after 6 s.

use fleetlab_tests::TestRun;

/// One QDrone holding 1 m with `controller` over the lab's Wi-Fi, with a check
/// on the setpoint error from 6 s on.
fn hover(controller: &str) -> String {
    format!(
        r#"
name = "hover-{controller}"
seed = 5
duration_s = 9.0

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
controller = "{controller}"

[network.profiles.lab_wifi]
delay = {{ base_s = 0.005, jitter_s = 0.002, distribution = "normal" }}
loss = {{ model = "gilbert_elliott", p = 0.003, r = 0.3 }}

[[network.links]]
link = "mocap -> *"
profile = "lab_wifi"

[[checks]]
name = "hover"
metric = "setpoint_error_max_m"
vehicle = "qdrone"
from_s = 6.0
max = 0.03
"#
    )
}

fn fly(controller: &str) {
    let mut run = TestRun::new(&format!("ctl-{controller}"));
    let path = run.write_scenario(&hover(controller));
    let summary = run.lab_run_passing(&path);
    println!("{controller}: checks {}", summary["checks"]);
    assert_eq!(summary["passed"], true, "{summary:#}");
}

#[test]
fn pid_holds_the_hover() {
    fly("pid");
}

#[test]
fn fuzzy_holds_the_hover() {
    fly("fuzzy");
}

#[test]
fn fuzzy_prefilter_holds_the_hover() {
    fly("fuzzy-prefilter");
}

#[test]
fn the_position_control_scenarios_track_the_moving_setpoint() {
    let rmse = |controller: &str| {
        let mut run = TestRun::new(&format!("poscontrol{controller}"));
        let path = fleetlab_tests::scenario(&format!("position-control-{controller}.toml"));
        let summary = run.lab_run_passing(&path);
        summary["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == "x tracking rmse")
            .and_then(|c| c["value"].as_f64())
            .unwrap()
    };
    let (pid, fuzzy, prefilter) = (rmse("pid"), rmse("fuzzy"), rmse("fuzzy-prefilter"));
    // The fuzzy PD tracks the sine closer than the PID (as the thesis found); the
    // prefilter, a second-order lag on the reference, trails it most.
    assert!(fuzzy < pid, "fuzzy {fuzzy} vs pid {pid}");
    assert!(prefilter > fuzzy, "prefilter {prefilter} vs fuzzy {fuzzy}");
}
