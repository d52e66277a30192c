//! `[path_following]` (ugv-uav-path-following-landing): the shipped files, the
//! defaults, located errors, and the checks that compare two scenarios' runs.

use std::path::Path;

use scenario::{ProcessRole, Scenario, ScenarioErrors, UavTask, UgvTask};

fn shipped(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/path-following")
        .join(name)
}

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

/// A Pioneer and a Bebop on a ground station; `table` is the
/// `[path_following]` body, `extra` goes at the end of the file.
fn file(ugv_model: &str, uav_model: &str, table: &str, extra: &str) -> String {
    format!(
        r#"name = "t"
duration_s = 10.0

[world]
bounds = {{ min = [-2.5, -2.5, 0.0], max = [2.5, 2.5, 3.0] }}

[[vehicles]]
name = "pioneer"
model = "{ugv_model}"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "station"

[[vehicles]]
name = "bebop"
model = "{uav_model}"
initial = {{ position = [0.0, 0.0, 1.2] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "station"

[path_following]
ugv = "pioneer"
uav = "bebop"
{table}
{extra}"#
    )
}

const STEPS: &str = r#"speed_mps = 0.45
[[path_following.steps]]
uav = "navigate"
ugv = "follow"
for_s = 5.0
[[path_following.steps]]
uav = "land"
ugv = "stop"
"#;

const STATION: &str = "[[processes]]\nname = \"ground-station\"\nrole = \"ground-station\"\n";

#[test]
fn every_shipped_path_following_scenario_loads_with_its_station() {
    for name in [
        "path-following-0.45.toml",
        "path-following-0.50.toml",
        "path-following-eq20-0.45.toml",
        "path-following-eq20-0.65.toml",
        "landing-moving-ugv.toml",
        "landing-moving-ugv-wifi.toml",
    ] {
        let scenario = Scenario::from_path(&shipped(name)).unwrap_or_else(|e| panic!("{e}"));
        let station = scenario
            .processes()
            .into_iter()
            .find(|p| p.role == ProcessRole::GroundStation)
            .unwrap_or_else(|| panic!("{name}: no ground station"));
        assert_eq!(station.binary, "ground-station");
        assert!(station.lockstep_participant, "{name}");
        assert!(scenario.path_following.is_some());
    }
}

#[test]
fn a_valid_table_takes_the_paper_s_defaults_and_maps_to_the_station() {
    let scenario = Scenario::from_str(&file("pioneer3dx", "bebop", STEPS, STATION), "x.toml")
        .unwrap_or_else(|e| panic!("{e}"));
    let table = scenario.path_following.unwrap();
    assert_eq!(
        (
            table.path.x_amplitude_m,
            table.path.y_amplitude_m,
            table.path.period
        ),
        (0.8, 1.2, 100.0)
    );
    assert_eq!(
        (
            table.control_period_s,
            table.path_error_threshold_m,
            table.touchdown_descent_mps,
            table.approach_tolerance_m
        ),
        (0.1, 0.5, 0.3, 0.05)
    );
    assert!(!table.cautious);
    assert_eq!(
        (table.steps[1].uav, table.steps[1].ugv, table.steps[1].for_s),
        (UavTask::Land, UgvTask::Stop, None)
    );
    let config = table.station_config();
    assert_eq!(config.steps.len(), 2);
    assert!(control::path_following::station::Station::new(config).is_ok());
}

#[test]
fn members_that_cannot_fly_the_path_following_are_located() {
    let errors = errors_of(&file("qbot2e", "qdrone", STEPS, ""));
    assert!(message(&errors, "path_following.ugv").contains("Pioneer 3-DX"));
    assert!(message(&errors, "path_following.uav").contains("Bebop"));
    assert!(message(&errors, "path_following").contains("role = \"ground-station\""));
}

#[test]
fn a_station_vehicle_outside_the_table_is_located_at_its_control() {
    let text = file("pioneer3dx", "bebop", STEPS, STATION)
        + "\n[[vehicles]]\nname = \"spare\"\nmodel = \"bebop\"\n\
          initial = { position = [1.0, 1.0, 1.0] }\n[vehicles.sensors.mocap]\n\
          [vehicles.control]\nkind = \"station\"\n";
    let errors = errors_of(&text);
    assert!(message(&errors, "vehicles[2].control.kind").contains("no [path_following] names it"));
}

#[test]
fn bad_steps_speeds_and_periods_are_located() {
    let table = r#"speed_mps = 0.9
control_period_s = 0.015
[[path_following.steps]]
uav = "navigate"
ugv = "follow"
[[path_following.steps]]
uav = "land"
ugv = "stop"
for_s = -1.0
"#;
    let errors = errors_of(&file("pioneer3dx", "bebop", table, STATION));
    assert!(message(&errors, "path_following.speed_mps").contains("0.75"));
    assert!(message(&errors, "path_following.control_period_s").contains("whole number"));
    assert!(message(&errors, "path_following.steps[0].for_s").contains("every step but the last"));
    let for_s = message(&errors, "path_following.steps[1].for_s");
    assert!(for_s.contains("got -1"), "{for_s}");
}

#[test]
fn a_formation_error_check_needs_its_component_and_a_magnitude_statistic() {
    let checks = r#"
[[checks]]
name = "rho"
metric = "path_formation_error"
statistic = "rmse"
max = 0.1

[[checks]]
name = "alpha"
metric = "path_formation_error"
component = "alpha"
statistic = "p2p"
max = 0.1

[[checks]]
name = "stray"
metric = "touchdowns"
component = "x"
max = 1
"#;
    let errors = errors_of(&file(
        "pioneer3dx",
        "bebop",
        STEPS,
        &(STATION.to_owned() + checks),
    ));
    assert!(message(&errors, "checks[0]").contains("missing field `component`"));
    assert!(message(&errors, "checks[1].statistic").contains("max, mean or rmse"));
    assert!(message(&errors, "checks[2].component").contains("only to path_formation_error"));
}

#[test]
fn a_path_following_metric_without_the_table_is_refused() {
    let text = r#"name = "t"
duration_s = 1.0
[world]
bounds = { min = [-1.0, -1.0, 0.0], max = [1.0, 1.0, 1.0] }
[[checks]]
name = "n"
metric = "path_deviation_max_m"
max = 0.2
"#;
    assert!(message(&errors_of(text), "checks[0].metric").contains("[path_following]"));
}

#[test]
fn a_comparison_needs_a_file_and_a_positive_factor() {
    let checks = r#"
[[checks]]
name = "ordering"
metric = "path_deviation_max_m"
compare = { scenario = " ", relation = "above", factor = 0.0 }
"#;
    let errors = errors_of(&file(
        "pioneer3dx",
        "bebop",
        STEPS,
        &(STATION.to_owned() + checks),
    ));
    assert!(message(&errors, "checks[0].compare.scenario").contains("other scenario"));
    let factor = message(&errors, "checks[0].compare.factor");
    assert!(factor.contains("got 0"), "{factor}");
}

#[test]
fn a_comparison_alone_is_a_check_and_holds_as_its_relation_says() {
    let scenario = Scenario::from_path(&shipped("path-following-0.50.toml")).unwrap();
    let ordering = scenario
        .checks
        .iter()
        .find_map(|c| c.compare.as_ref())
        .expect("the 0.50 scenario compares with the 0.45 one");
    assert!(ordering.holds(0.061, 0.052) && !ordering.holds(0.052, 0.052));
    assert_eq!(
        ordering.describe(),
        "> 1 × path-following-0.45.toml's (same seed)"
    );
    let compared = scenario::comparison_path(&shipped("path-following-0.50.toml"), ordering);
    assert!(
        compared.is_absolute() && compared.ends_with("path-following/path-following-0.45.toml")
    );
    assert!(Scenario::from_path(&compared).is_ok());
}

#[test]
fn a_scenario_written_elsewhere_still_names_the_compared_file() {
    let origin = shipped("path-following-0.50.toml");
    let text = std::fs::read_to_string(&origin).unwrap();
    // A sweep's grid point, and a run's resolved file.
    let rebased = scenario::rebase_comparisons_text(&text, &origin).unwrap();
    let scenario = Scenario::from_str(&rebased, "elsewhere/v0.toml").unwrap();
    let resolved = Scenario::from_path(&origin)
        .unwrap()
        .resolve(&text, &origin.display().to_string(), 3)
        .unwrap();
    let resolved = Scenario::from_str(&resolved, "run/scenario.resolved.toml").unwrap();
    for written in [scenario, resolved] {
        let file = &written
            .checks
            .iter()
            .find_map(|c| c.compare.as_ref())
            .unwrap()
            .scenario;
        let file = Path::new(file);
        assert!(file.is_absolute(), "{}", file.display());
        assert!(file.exists(), "{}", file.display());
    }
    // Text without a comparison is left as it is, comments and all.
    let plain = std::fs::read_to_string(shipped("path-following-0.45.toml")).unwrap();
    assert_eq!(
        scenario::rebase_comparisons_text(&plain, &origin).unwrap(),
        plain
    );
}
