//! What `lab check` accepts, `lab run` starts: the limits behind the issue-19
//! regressions, each a located error naming the field. The files are the shipped
//! scenarios with one value changed.

use std::path::Path;

use scenario::{Scenario, ScenarioErrors};

fn shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `name` with the first `from` replaced by `to`.
fn changed(name: &str, from: &str, to: &str) -> String {
    let text = shipped(name);
    assert!(text.contains(from), "{name} has no {from:?}");
    text.replacen(from, to, 1)
}

fn errors_of(text: &str) -> ScenarioErrors {
    match Scenario::from_str(text, "x.toml") {
        Ok(_) => panic!("expected errors, loaded:\n{text}"),
        Err(errors) => errors,
    }
}

/// `text` is rejected at `field` (located in the file) with a message containing `says`.
fn rejected(text: &str, field: &str, says: &str) {
    let errors = errors_of(text);
    let error = errors
        .for_field(field)
        .unwrap_or_else(|| panic!("no error at {field}:\n{errors}"));
    assert!(error.line > 0, "{error}");
    assert!(error.message.contains(says), "{error}");
}

#[test]
fn supervision_durations_are_at_most_a_day() {
    for (from, to, field) in [
        (
            "restart_period_s = 10.0",
            "restart_period_s = 1e308",
            "supervision.restart_period_s",
        ),
        (
            "heartbeat_deadline_s = 1.0",
            "heartbeat_deadline_s = 1e308",
            "supervision.heartbeat_deadline_s",
        ),
        (
            "max_restarts = 3",
            "max_restarts = 3\nbackoff_max_s = 1e308",
            "supervision.backoff_max_s",
        ),
        (
            "max_restarts = 3",
            "max_restarts = 3\nready_timeout_s = 1e30",
            "supervision.ready_timeout_s",
        ),
        (
            "max_restarts = 3",
            "max_restarts = 3\nstop_grace_s = 1e30",
            "supervision.stop_grace_s",
        ),
    ] {
        rejected(&changed("hover.toml", from, to), field, "in (0, 86400]");
    }
    assert!(
        Scenario::from_str(
            &changed(
                "hover.toml",
                "restart_period_s = 10.0",
                "restart_period_s = 86400"
            ),
            "x.toml"
        )
        .is_ok()
    );
}

#[test]
fn world_bounds_and_physics_are_physical() {
    let bounds = "bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }";
    let huge = "bounds = { min = [-1e308, -1e308, -1e308], max = [1e308, 1e308, 1e308] }";
    let text = changed("hover.toml", bounds, huge);
    for field in ["world.bounds.min[0]", "world.bounds.max[2]"] {
        rejected(&text, field, "in [-10000, 10000]");
    }
    rejected(
        &changed("hover.toml", "gravity = 9.81", "gravity = 1e308"),
        "world.gravity",
        "in [0, 30]",
    );
    rejected(
        &changed("hover.toml", "physics_hz = 1000", "physics_hz = 1000000000"),
        "world.physics_hz",
        "in [1000, 100000]",
    );
    rejected(
        &changed("hover.toml", "duration_s = 20.0", "duration_s = 1e308"),
        "duration_s",
        "in (0, 1000000]",
    );
}

#[test]
fn a_ground_robot_plans_over_bounds_its_grid_can_hold() {
    // 16 Mi cells of 10 cm: a 400 m square fits, 1 km does not.
    let text = changed(
        "leader-follower.toml",
        "bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }",
        "bounds = { min = [-500.0, -500.0, 0.0], max = [500.0, 500.0, 3.0] }",
    );
    rejected(&text, "world.bounds", "MAX_CELLS");
}

#[test]
fn vehicle_parameters_are_physical_and_fit_the_model() {
    let with_params = |params: &str| {
        changed(
            "hover.toml",
            "initial = { position = [0.0, 0.0, 0.0], yaw_deg = 0.0 }",
            &format!(
                "initial = {{ position = [0.0, 0.0, 0.0], yaw_deg = 0.0 }}\nparams = {params}"
            ),
        )
    };
    rejected(
        &with_params("{ mass = 1e-300 }"),
        "vehicles[0].params.mass",
        "in [0.05, 25]",
    );
    rejected(
        &with_params("{ inertia = [0.01, 0.01, 0.03] }"),
        "vehicles[0].params.inertia[2]",
        "triangle inequality",
    );
    rejected(
        &with_params("{ inertia = [1e-300, 0.01, 0.01] }"),
        "vehicles[0].params.inertia[0]",
        "in [0.000001, 100]",
    );
    // The world's QDrone is thrust/torque-driven: it has no top speed to set.
    rejected(
        &with_params("{ max_speed = 2.0 }"),
        "vehicles[0].params.max_speed",
        "does not apply to the Qdrone model",
    );
    assert!(Scenario::from_str(&with_params("{ inertia = [0.01, 0.01, 0.02] }"), "x.toml").is_ok());
}

#[test]
fn names_fit_the_samples_name_buffer() {
    let long = "q".repeat(32);
    let text = shipped("hover.toml")
        .replace("name = \"qdrone\"", &format!("name = \"{long}\""))
        .replace("vehicle = \"qdrone\"", &format!("vehicle = \"{long}\""));
    rejected(&text, "vehicles[0].name", "at most 31 bytes");
    let fits = shipped("hover.toml")
        .replace("name = \"qdrone\"", &format!("name = \"{}\"", &long[..31]))
        .replace(
            "vehicle = \"qdrone\"",
            &format!("vehicle = \"{}\"", &long[..31]),
        );
    assert!(Scenario::from_str(&fits, "x.toml").is_ok());
}

#[test]
fn a_fleet_instance_name_must_fit_too() {
    let text = shipped("hover.toml")
        + "\n[[processes]]\nname = \"a-rather-long-service-name-xy\"\nrole = \"service\"\nbinary = \"true\"\ncount = 10\n";
    rejected(
        &text,
        "processes[0].name",
        "\"a-rather-long-service-name-xy-10\" has 32 bytes",
    );
}

#[test]
fn at_most_128_processes_with_lab() {
    let fleet = |count: u32| {
        shipped("hover.toml")
            + &format!(
                "\n[[processes]]\nname = \"svc\"\nrole = \"service\"\nbinary = \"true\"\ncount = {count}\n"
            )
    };
    // world, qdrone, the fleet and lab.
    assert!(Scenario::from_str(&fleet(125), "x.toml").is_ok());
    rejected(&fleet(126), "processes", "at most 128");
}

#[test]
fn failsafe_timeouts_are_what_the_onboard_failsafes_accept() {
    let text = changed(
        "hover.toml",
        "[vehicles.control]",
        "[vehicles.failsafe]\npose_timeout_s = 2e9\n\n[vehicles.control]",
    );
    rejected(
        &text,
        "vehicles[0].failsafe.pose_timeout_s",
        "in (0, 1000000000]",
    );
    // Positive, yet less than the nanosecond the failsafe counts in.
    let text = changed(
        "hover.toml",
        "[vehicles.control]",
        "[vehicles.failsafe]\ncommand_max_age_s = 1e-12\n\n[vehicles.control]",
    );
    rejected(
        &text,
        "vehicles[0].failsafe.command_max_age_s",
        "at least 1 ns",
    );
}

#[test]
fn a_model_runs_only_under_a_process_that_flies_it() {
    let text = changed("hover.toml", "model = \"qdrone\"", "model = \"bebop\"");
    rejected(
        &text,
        "vehicles[0].control.kind",
        "a Bebop flies a formation",
    );
    let text = changed(
        "leader-follower.toml",
        "model = \"qbot2e\"",
        "model = \"pioneer3dx\"",
    );
    rejected(&text, "vehicles[1].model", "drives the QBot 2e");
}

#[test]
fn a_mission_drone_takes_a_position_controller_and_a_ground_robot_does_not() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/leader-follower-controllers/leader-follower-fuzzy.toml");
    let fuzzy = Scenario::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        fuzzy.vehicle("qdrone").unwrap().control,
        Some(scenario::Control::Mission {
            gains: None,
            controller: scenario::PositionController::Fuzzy
        })
    );
    let text = shipped("leader-follower.toml");
    let qbot = text
        .rfind("kind = \"mission\"")
        .expect("the QBot's control");
    let text = format!(
        "{}kind = \"mission\"\ncontroller = \"pid\"{}",
        &text[..qbot],
        &text[qbot + "kind = \"mission\"".len()..]
    );
    rejected(
        &text,
        "vehicles[1].control.controller",
        "not for a ground robot",
    );
}

#[test]
fn sensor_noise_and_link_delays_are_bounded() {
    rejected(
        &changed("hover.toml", "noise_m = 0.002", "noise_m = 1e308"),
        "vehicles[0].sensors.mocap.noise_m",
        "in [0, 1]",
    );
    rejected(
        &changed("hover-lab-wifi.toml", "base_s = 0.005", "base_s = 9.2e18"),
        "network.profiles.lab_wifi.delay.base_s",
        "in [0, 3600] s",
    );
}

#[test]
fn a_goal_tolerance_the_leader_starts_within_is_vacuous() {
    let vacuous = changed(
        "quadral-fuzzy.toml",
        "goal = [37.0, 0.0, 2.0]",
        "goal = [37.0, 0.0, 2.0]\ngoal_tolerance_m = 1e308",
    );
    rejected(
        &vacuous,
        "formation.goal_tolerance_m",
        "has arrived before it flies",
    );
}

#[test]
fn sensor_rates_are_whole_hertz_as_the_world_schedules_them() {
    rejected(
        &changed("hover.toml", "rate_hz = 100.0", "rate_hz = 33.5"),
        "vehicles[0].sensors.mocap.rate_hz",
        "whole number of Hz",
    );
}

#[test]
fn depth_cameras_fit_a_cloud_sample_and_lidars_scan_as_the_world_does() {
    rejected(
        &changed(
            "quadral-fuzzy.toml",
            "[vehicles.sensors.depth_camera]",
            "[vehicles.sensors.depth_camera]\nwidth = 1000\nheight = 1000",
        ),
        "vehicles[0].sensors.depth_camera.width",
        "at most 262144",
    );
    let lidar = |field: &str| {
        changed(
            "hover.toml",
            "[vehicles.sensors.battery]",
            &format!("[vehicles.sensors.lidar]\n{field}\n\n[vehicles.sensors.battery]"),
        )
    };
    rejected(
        &lidar("resolution_deg = 0.5"),
        "vehicles[0].sensors.lidar.resolution_deg",
        "must be 1",
    );
    rejected(
        &lidar("max_range_m = 0.1"),
        "vehicles[0].sensors.lidar.max_range_m",
        "in (0.15, 40]",
    );
}

#[test]
fn a_distance_check_no_vehicle_in_the_lab_can_fail_is_vacuous() {
    rejected(
        &changed("hover.toml", "max = 0.05", "max = 1e308"),
        "checks[0].max",
        "could never fail",
    );
}
