//! Tree avoidance (lidar-tree-avoidance-sdnlc): the shipped files, the process
//! plan (the companion board), the serial port, and located errors.

use std::path::Path;

use scenario::{ProcessRole, Scenario, ScenarioErrors};

fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(scenario) => panic!("expected errors, loaded {scenario:?}"),
        Err(errors) => errors,
    }
}

fn message(errors: &ScenarioErrors, field: &str) -> String {
    errors
        .for_field(field)
        .unwrap_or_else(|| panic!("no error at {field}: {errors}"))
        .to_string()
}

/// An X550 flying to (20, 0); `vehicle` is appended to its entry, `extra` to the
/// file.
fn file(model: &str, vehicle: &str, extra: &str) -> String {
    format!(
        r#"name = "t"
duration_s = 10.0

[world]
bounds = {{ min = [-5.0, -10.0, 0.0], max = [30.0, 10.0, 6.0] }}

[[vehicles]]
name = "x550"
model = "{model}"
initial = {{ position = [0.0, 0.0, 0.0] }}
{vehicle}
{extra}"#
    )
}

const FITTED: &str = r#"[vehicles.sensors.gps]
[vehicles.sensors.barometer]
[vehicles.sensors.lidar]
[vehicles.companion]
[vehicles.serial.lidar]
[vehicles.control]
kind = "tree-avoidance"
goal = [20.0, 0.0]"#;

#[test]
fn the_shipped_files_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/lidar-trees");
    for name in [
        "lidar-trees.toml",
        "lidar-trees-no-delay.toml",
        "lidar-trees-wind.toml",
        "lidar-trees-twice-the-points.toml",
        "lidar-trees-forest.toml",
    ] {
        Scenario::from_path(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn a_companion_board_is_its_own_process_after_its_vehicle() {
    let scenario = Scenario::from_str(&file("x550", FITTED, ""), "x.toml").unwrap();
    let plan = scenario.processes();
    let names: Vec<(&str, ProcessRole)> = plan.iter().map(|p| (p.name.as_str(), p.role)).collect();
    assert_eq!(
        names,
        [
            ("world", ProcessRole::World),
            ("x550", ProcessRole::Vehicle),
            ("x550-companion", ProcessRole::Companion),
        ]
    );
    let companion = &plan[2];
    assert_eq!(companion.binary, "companion");
    assert!(companion.lockstep_participant);
    // The port's defaults are the paper's: 115 200 Bd, read at 50 Hz for 50 µs.
    let port = scenario.vehicles[0].serial["lidar"];
    assert!((port.bytes_per_s() - 28.8).abs() < 1e-9);
    let config = scenario.vehicles[0].tree_flight(0.01).unwrap();
    assert!((config.serial_bytes_per_s - 28.8).abs() < 1e-9);
    assert_eq!(config.planner.goal.x, 20.0);
    assert_eq!(config.planner.start.z, 1.0, "z_p defaults to 1 m (§6)");
}

#[test]
fn the_autopilot_needs_its_sensors_its_companion_and_the_x550() {
    let bare = r#"[vehicles.control]
kind = "tree-avoidance"
goal = [20.0, 0.0]"#;
    let errors = errors_of(&file("qdrone", bare, ""));
    assert!(message(&errors, "vehicles[0].model").contains("x550"));
    for sensor in ["gps", "barometer", "lidar"] {
        assert!(
            message(&errors, &format!("vehicles[0].sensors.{sensor}")).contains("fit it"),
            "{sensor}"
        );
    }
    assert!(message(&errors, "vehicles[0].companion").contains("[vehicles.companion]"));
}

#[test]
fn bad_values_are_located() {
    let goal_outside = FITTED.replace("goal = [20.0, 0.0]", "goal = [40.0, 0.0]");
    let errors = errors_of(&file("x550", &goal_outside, ""));
    assert!(message(&errors, "vehicles[0].control.goal").contains("world bounds"));

    let port = FITTED.replace(
        "[vehicles.serial.lidar]",
        "[vehicles.serial.lidar]\nbaud = -1.0\nread_window_s = nan",
    );
    let errors = errors_of(&file("x550", &port, ""));
    assert!(message(&errors, "vehicles[0].serial.lidar.baud").contains("got -1"));
    assert!(message(&errors, "vehicles[0].serial.lidar.read_window_s").contains("NaN"));

    let undeclared = FITTED.replace("[vehicles.serial.lidar]", "[vehicles.serial.gps]");
    let errors = errors_of(&file("x550", &undeclared, ""));
    assert!(message(&errors, "vehicles[0].companion.port").contains("[vehicles.serial.lidar]"));

    let gale = file("x550", FITTED, "").replace(
        "bounds = {",
        "wind = { mean_mps = [30.0, 0.0], gust_tau_s = 0.0 }\nbounds = {",
    );
    let errors = errors_of(&gale);
    assert!(message(&errors, "world.wind.mean_mps[0]").contains("30"));
    assert!(message(&errors, "world.wind.gust_tau_s").contains("0"));

    let speed = FITTED.replace(
        "goal = [20.0, 0.0]",
        "goal = [20.0, 0.0]\ncruise_speed_mps = 5.0",
    );
    let errors = errors_of(&file("x550", &speed, ""));
    assert!(message(&errors, "vehicles[0].control.cruise_speed_mps").contains("5"));
}

#[test]
fn tree_metrics_need_the_tree_avoidance_vehicle_and_their_axis() {
    let check = r#"
[[checks]]
name = "mean e_x"
metric = "tree_tracking_error_m"
statistic = "mean"
max = 0.233"#;
    let errors = errors_of(&file("x550", FITTED, check));
    assert!(message(&errors, "checks[0]").contains("missing field `axis`"));
    let yaw = check.replace(
        "statistic = \"mean\"",
        "statistic = \"mean\"\naxis = \"yaw\"",
    );
    let errors = errors_of(&file("x550", FITTED, &yaw));
    assert!(message(&errors, "checks[0].axis").contains("tree_truth_error"));
    let no_vehicle = r#"[vehicles.sensors.mocap]"#;
    let errors = errors_of(&file(
        "qdrone",
        no_vehicle,
        "\n[[checks]]\nname = \"r\"\nmetric = \"tree_repulsions\"\nmin = 1",
    ));
    assert!(message(&errors, "checks[0].metric").contains("tree-avoidance vehicle"));
}
