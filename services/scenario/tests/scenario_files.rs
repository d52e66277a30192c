//! Loading scenario files: the shipped ones, and the errors users see.

use std::path::{Path, PathBuf};

use scenario::{
    ClockMode, Control, Metric, Mocap, Obstacle, PositionController, RestartPolicy, Scenario,
    ScenarioErrors, VehicleKind, VehicleModel,
};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// Loads `text`, which must be rejected.
fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(scenario) => panic!("expected errors, loaded {scenario:?}"),
        Err(errors) => errors,
    }
}

/// A minimal valid scenario; tests append to it.
const BASE: &str = r#"name = "t"
duration_s = 1.0

[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }
"#;

#[test]
fn the_demo_scenario_parses() {
    let scenario =
        Scenario::from_path(&scenarios_dir().join("hover.toml")).unwrap_or_else(|e| panic!("{e}"));

    assert_eq!(scenario.name, "hover");
    assert_eq!(scenario.duration_s, 20.0);
    assert_eq!(scenario.world.mode, ClockMode::Lockstep);
    assert_eq!(scenario.world.bounds.min, [-3.0, -2.0, 0.0]);
    assert_eq!(scenario.world.bounds.max, [3.0, 2.0, 3.0]);
    assert_eq!(scenario.world.tick_period_ns(), 10_000_000);
    assert_eq!(scenario.world.physics_steps_per_tick(), 10);

    let drone = scenario.vehicle("qdrone").expect("the demo flies `qdrone`");
    assert_eq!(drone.model, VehicleModel::Qdrone);
    assert_eq!(drone.kind(), VehicleKind::Aerial);
    assert_eq!(drone.initial.position, [0.0, 0.0, 0.0]);
    let mocap = drone.sensors.mocap.expect("the demo uses motion capture");
    assert_eq!(mocap.rate_hz, 100.0);
    assert_eq!(mocap.noise_m, 0.002);
    assert_eq!(
        drone.control,
        Some(Control::PositionHold {
            setpoint: [0.0, 0.0, 1.0],
            yaw_deg: 0.0,
            gains: None,
            controller: PositionController::Cascade,
            oscillation: None,
        })
    );
    assert!(scenario.vehicle("nobody").is_none());

    let plan: Vec<_> = scenario
        .processes()
        .into_iter()
        .map(|p| {
            (
                p.name,
                p.binary,
                p.supervision.restart,
                p.supervision.max_restarts,
            )
        })
        .collect();
    assert_eq!(
        plan,
        [
            (
                "world".into(),
                "sim-world".into(),
                RestartPolicy::Temporary,
                3
            ),
            ("qdrone".into(), "drone".into(), RestartPolicy::Permanent, 3),
        ]
    );
    let checks: Vec<_> = scenario
        .checks
        .iter()
        .map(|c| (c.metric, c.vehicle.as_deref(), c.from_s, c.max))
        .collect();
    assert_eq!(
        checks,
        [
            (
                Metric::SetpointErrorMax,
                Some("qdrone"),
                Some(6.0),
                Some(0.05)
            ),
            (Metric::HardContacts, None, None, Some(0.0)),
        ]
    );
}

#[test]
fn every_shipped_scenario_parses() {
    let mut count = 0;
    for entry in std::fs::read_dir(scenarios_dir()).expect("scenarios/ exists") {
        let path = entry.expect("readable directory entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            if let Err(errors) = Scenario::from_path(&path) {
                panic!("{errors}");
            }
            count += 1;
        }
    }
    assert!(count >= 1, "no scenario found in {:?}", scenarios_dir());
}

#[test]
fn an_out_of_range_value_reports_the_exact_line_column_and_field() {
    let text = format!(
        "{BASE}
[[vehicles]]
name = \"a\"
model = \"qdrone\"
initial = {{ position = [0, 0, 0] }}

[[vehicles]]
name = \"b\"
model = \"qdrone\"
initial = {{ position = [1, 0, 0] }}
[vehicles.sensors.mocap]
rate_hz = -5
"
    );
    let errors = errors_of(&text);

    assert_eq!(errors.errors().len(), 1, "{errors}");
    let error = &errors.errors()[0];
    assert_eq!(
        error.field.as_deref(),
        Some("vehicles[1].sensors.mocap.rate_hz")
    );
    assert_eq!((error.line, error.column), (17, 11));
    assert_eq!(error.message, "must be > 0 (got -5)");
    assert_eq!(
        error.to_string(),
        "x.toml:17:11: vehicles[1].sensors.mocap.rate_hz: must be > 0 (got -5)"
    );
}

#[test]
fn several_errors_in_one_file_are_all_reported() {
    let text = r#"name = "t"
duration_s = 0

[world]
tick_hz = 300
physics_hz = 500
bounds = { min = [0, 0, 0], max = [5, -1, 3] }

[[vehicles]]
name = "Drone_1"
model = "bebop"
initial = { position = [1, 0, 9] }
sensors.lidar = { rate_hz = 20, max_range_m = 100 }
"#;
    let errors = errors_of(text);
    let located: Vec<_> = errors
        .errors()
        .iter()
        .map(|e| (e.field.as_deref().unwrap_or(""), e.line, e.column))
        .collect();

    assert_eq!(
        located,
        [
            ("duration_s", 2, 14),
            ("world.tick_hz", 5, 11),
            ("world.physics_hz", 6, 14),
            ("world.bounds.max[1]", 7, 39),
            ("vehicles[0].name", 10, 8),
            ("vehicles[0].sensors.lidar.rate_hz", 13, 29),
            ("vehicles[0].sensors.lidar.max_range_m", 13, 47),
        ],
        "{errors}"
    );
    // One line per error.
    assert_eq!(errors.to_string().lines().count(), located.len());
}

#[test]
fn type_errors_in_different_tables_are_all_reported() {
    let text = format!(
        "{BASE}tick_hz = \"fast\"

[[world.obstacles]]
kind = \"sphere\"
center = [1, 1, 1]
radius = \"big\"

[[vehicles]]
name = \"a\"
model = \"zeppelin\"
initial = {{ position = [0, 0, 0] }}
"
    );
    let errors = errors_of(&text);
    let fields: Vec<_> = errors.errors().iter().map(|e| e.field.as_deref()).collect();

    assert_eq!(
        fields,
        [
            Some("world.tick_hz"),
            Some("world.obstacles[0].radius"),
            Some("vehicles[0].model")
        ],
        "{errors}"
    );
    let radius = errors
        .for_field("world.obstacles[0].radius")
        .expect("reported");
    assert_eq!((radius.line, radius.column), (11, 10));
    assert!(radius.message.contains("invalid type"), "{radius}");
}

#[test]
fn a_syntax_error_reports_line_and_column() {
    let text = format!("{BASE}gravity = = 9.81\n");
    let errors = errors_of(&text);

    let error = &errors.errors()[0];
    assert_eq!((error.line, error.column), (6, 11), "{errors}");
    assert!(error.to_string().starts_with("x.toml:6:11: "), "{error}");
}

#[test]
fn an_unknown_field_is_rejected_with_its_location() {
    let text = format!(
        "{BASE}
[[vehicles]]
name = \"a\"
model = \"qbot2e\"
initial = {{ position = [0, 0, 0] }}
[vehicles.sensors.mocap]
rate_hz = 50
noise = 0.01
"
    );
    let errors = errors_of(&text);

    assert_eq!(errors.errors().len(), 1, "{errors}");
    let error = &errors.errors()[0];
    assert_eq!(
        error.field.as_deref(),
        Some("vehicles[0].sensors.mocap.noise")
    );
    assert_eq!((error.line, error.column), (13, 1));
    assert!(error.message.contains("unknown field `noise`"), "{error}");
}

#[test]
fn an_unknown_top_level_section_is_rejected() {
    let text = format!("{BASE}\n[wifi]\nloss = 0.1\n");
    let errors = errors_of(&text);

    let error = errors.for_field("wifi").expect("reported at `wifi`");
    assert_eq!((error.line, error.column), (7, 2));
}

#[test]
fn an_unknown_obstacle_kind_is_rejected_at_its_kind() {
    let text = format!(
        "{BASE}
[[world.obstacles]]
kind = \"cone\"
center = [0, 0, 1]
"
    );
    let errors = errors_of(&text);

    assert_eq!(errors.errors().len(), 1, "{errors}");
    let error = &errors.errors()[0];
    assert_eq!(error.field.as_deref(), Some("world.obstacles[0].kind"));
    assert_eq!((error.line, error.column), (8, 8));
    assert!(error.message.contains("unknown variant `cone`"), "{error}");
}

#[test]
fn duplicate_vehicle_names_are_rejected() {
    let text = format!(
        "{BASE}
[[vehicles]]
name = \"ugv\"
model = \"qbot2e\"
initial = {{ position = [0, 0, 0] }}

[[vehicles]]
name = \"ugv\"
model = \"pioneer3dx\"
initial = {{ position = [1, 0, 0] }}
"
    );
    let errors = errors_of(&text);

    assert_eq!(errors.errors().len(), 1, "{errors}");
    let error = &errors.errors()[0];
    assert_eq!(error.field.as_deref(), Some("vehicles[1].name"));
    assert_eq!((error.line, error.column), (13, 8));
    assert!(error.message.contains("duplicate vehicle name"), "{error}");
}

#[test]
fn obstacles_and_fans_load_with_their_defaults() {
    let text = format!(
        "{BASE}
[[world.obstacles]]
kind = \"box\"
center = [1, 1, 0.5]
size = [0.4, 0.4, 1]

[[world.obstacles]]
kind = \"wall\"
from = [-2, -1]
to = [-2, 1]
height = 1

[[world.fans]]
position = [-1, 0, 1]
direction_deg = 0
"
    );
    let scenario = Scenario::from_str(&text, "x.toml").unwrap_or_else(|e| panic!("{e}"));

    assert_eq!(
        scenario.world.obstacles,
        [
            Obstacle::Box {
                center: [1.0, 1.0, 0.5],
                size: [0.4, 0.4, 1.0],
                yaw_deg: 0.0
            },
            Obstacle::Wall {
                from: [-2.0, -1.0],
                to: [-2.0, 1.0],
                height: 1.0,
                thickness: 0.1
            },
        ]
    );
    assert_eq!(scenario.world.fans[0].diameter, 0.4);
    assert_eq!(scenario.world.tick_hz, 100);
    assert_eq!(scenario.world.physics_hz, 1000);
}

#[test]
fn an_empty_sensor_table_fits_the_sensor_with_the_papers_numbers() {
    let text = format!(
        "{BASE}
[[vehicles]]
name = \"leader\"
model = \"qdrone\"
initial = {{ position = [0, 0, 0] }}
sensors = {{ mocap = {{}}, lidar = {{}}, depth_camera = {{}}, ultrasonic = {{}} }}
"
    );
    let scenario = Scenario::from_str(&text, "x.toml").unwrap_or_else(|e| panic!("{e}"));
    let sensors = scenario.vehicles[0].sensors;

    assert_eq!(sensors.mocap, Some(Mocap::default()));
    let lidar = sensors.lidar.expect("fitted");
    assert_eq!(
        (lidar.rate_hz, lidar.resolution_deg, lidar.max_range_m),
        (5.0, 1.0, 40.0)
    );
    let camera = sensors.depth_camera.expect("fitted");
    assert_eq!((camera.width, camera.height), (176, 144));
    let sonar = sensors.ultrasonic.expect("fitted");
    assert_eq!(
        (sonar.min_m, sonar.max_m, sonar.cone_deg),
        (0.02, 4.0, 15.0)
    );
    assert!(sensors.gps.is_none() && sensors.battery.is_none());
}

#[test]
fn an_unreadable_file_is_reported_without_a_position() {
    let errors = Scenario::from_path(Path::new("/nonexistent/scenario.toml"))
        .expect_err("the file does not exist");

    let error = &errors.errors()[0];
    assert_eq!((error.line, error.column), (0, 0));
    assert!(
        error
            .to_string()
            .starts_with("/nonexistent/scenario.toml: cannot read"),
        "{error}"
    );
}
