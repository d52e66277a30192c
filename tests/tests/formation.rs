//! The formation flight of quadral-fuzzy-formation §III on the real binaries
//! through `lab`: one process per drone, the leader's depth cloud read from
//! shared memory, desired positions sent leader → workers over the lab's Wi-Fi.

use fleetlab_tests::{TestRun, check, scenario};

fn log(run: &TestRun, process: &str) -> String {
    std::fs::read_to_string(run.lab_dir().join("logs").join(format!("{process}.log")))
        .unwrap_or_default()
}

#[test]
fn eight_workers_keep_the_formation_across_an_open_field() {
    let mut run = TestRun::new("formation8");
    let summary = run.lab_run_passing(&scenario("quadral-fuzzy-8.toml"));
    let formation = &summary["formation"];
    // Every pair of the nine drones, each sample held to the formation.
    assert_eq!(
        formation["pairs"].as_array().unwrap().len(),
        36,
        "{formation:#}"
    );
    assert!(formation["samples"].as_u64().unwrap() > 150);
    assert!(formation["arrived_s"].as_f64().is_some());
    let pair = &formation["pairs"][0];
    assert_eq!(pair["pair"], serde_json::json!(["leader", "worker-1"]));
    assert!((pair["distance_m"]["median"].as_f64().unwrap() - 4.0).abs() < 0.2);
    // Each worker flew on the leader's references, over the lossy Wi-Fi.
    for k in 1..=8 {
        let worker = format!("worker-{k}");
        assert!(
            log(&run, &worker).contains("formation worker done"),
            "{worker}"
        );
    }
    assert!(run.lab_dir().join("plots").join("formation.svg").exists());
}

#[test]
fn the_quadral_fuzzy_scene_is_flown_to_the_goal_through_the_safe_line() {
    let mut run = TestRun::new("formationscene");
    let summary = run.lab_run_passing(&scenario("quadral-fuzzy.toml"));
    assert_eq!(
        check(&summary, "the fleet reaches the goal")["passed"],
        true
    );
    // The passage switched the formation to the line and back.
    assert_eq!(summary["formation"]["mode_switches"], 2, "{summary:#}");
    // Whatever the workers ask while their places jump at the switches (no
    // feed-forward across a switch), the autopilot saturates it: none rejected.
    assert_eq!(run.lab_final_state()["metrics"]["rejected_commands"], 0);
    let leader = log(&run, "leader");
    assert!(leader.contains("mode=Safe") && leader.contains("mode=Cruiser"));
    // Fig. 15's boxes, for every pair; a third of the samples or more held to
    // the formation's distances.
    let formation = &summary["formation"];
    assert_eq!(formation["pairs"].as_array().unwrap().len(), 6);
    let samples = formation["samples"].as_u64().unwrap();
    assert!(3 * (samples - formation["excluded_samples"].as_u64().unwrap()) >= samples);
    // The leader saw the obstacles in its clouds.
    let csv = std::fs::read_to_string(run.lab_dir().join("formation").join("leader.csv")).unwrap();
    let seen = csv
        .lines()
        .skip(1)
        .filter(|line| line.split(',').nth(4).is_some_and(|n| n != "0"))
        .count();
    assert!(seen > 100, "{seen} references with obstacles in view");
}
