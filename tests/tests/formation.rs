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
    // The Fig. 15 check does not hold on this seed (docs/paper-tables.md,
    // quadral-fuzzy-formation §IV): the run exits failing, and what is checked
    // is the flight and that the metric is measured and reported as defined.
    run.spawn("lab", run.lab_run(&scenario("quadral-fuzzy.toml")));
    run.wait("lab");
    let summary = run.lab_summary();
    assert_eq!(summary["outcome"], "finished", "{}", run.console("lab"));
    for c in summary["checks"].as_array().unwrap() {
        let fig15 = c["name"].as_str().unwrap().starts_with("pair distances");
        assert!(fig15 || c["passed"] == true, "{c}");
    }
    // The passage switched the formation to the line and back.
    assert_eq!(summary["formation"]["mode_switches"], 2, "{summary:#}");
    // Whatever the workers ask while their places jump at the switches (no
    // feed-forward across a switch), the autopilot saturates it: none rejected.
    assert_eq!(run.lab_final_state()["metrics"]["rejected_commands"], 0);
    let leader = log(&run, "leader");
    assert!(leader.contains("mode=Safe") && leader.contains("mode=Cruiser"));
    // Fig. 15: every sample every 0.2 s from the first reference to the
    // arrival, left out only in the regroup after each of the two switches.
    let formation = &summary["formation"];
    let number = |v: &serde_json::Value| v.as_f64().unwrap();
    let count = |v: &serde_json::Value| v.as_u64().unwrap();
    let samples = count(&formation["samples"]);
    let span_s = number(&formation["arrived_s"]) - number(&formation["first_formed_s"]);
    assert!(
        samples.abs_diff((span_s / 0.2).round() as u64) <= 1,
        "{samples} over {span_s} s"
    );
    let counted = count(&formation["counted_samples"]);
    let left_out = count(&formation["left_out_samples"]);
    assert_eq!(counted + left_out, samples);
    let regroups = formation["left_out"].as_array().unwrap();
    assert_eq!(regroups.len(), 2, "{formation:#}");
    let mut windows_s = 0.0;
    for regroup in regroups {
        let (from, until) = (number(&regroup["from_s"]), number(&regroup["until_s"]));
        // The farthest worker's travel at 0.6775 m/s, plus the 2 s settling.
        let travel_s = number(&regroup["farthest_m"]) / 0.6775;
        assert!((until - from - travel_s - 2.0).abs() < 1e-3, "{regroup}");
        let inside = count(&regroup["samples"]);
        assert!(
            inside.abs_diff(((until - from) / 0.2) as u64) <= 1,
            "{regroup}"
        );
        windows_s += until - from;
    }
    assert_eq!(
        left_out,
        regroups.iter().map(|r| count(&r["samples"])).sum::<u64>(),
        "the regroups do not overlap"
    );
    assert!(
        windows_s < span_s / 2.0,
        "{windows_s} s of {span_s} s left out"
    );
    // The four boxes of Fig. 15, each reference's errors to the three others
    // on every counted sample; the check's value is their largest.
    let boxes = formation["by_reference"].as_array().unwrap();
    let drones: Vec<&str> = boxes.iter().map(|b| b["drone"].as_str().unwrap()).collect();
    assert_eq!(
        drones,
        ["leader", "worker-left", "worker-middle", "worker-right"]
    );
    for b in boxes {
        let e = &b["error_m"];
        assert_eq!(count(&e["count"]), 3 * counted, "{b}");
        assert!(number(&e["min"]) <= number(&e["q1"]) && number(&e["q1"]) <= number(&e["median"]));
        assert!(number(&e["median"]) <= number(&e["q3"]) && number(&e["q3"]) <= number(&e["max"]));
    }
    let pairs = formation["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 6);
    assert!(
        pairs
            .iter()
            .all(|p| count(&p["error_m"]["count"]) == counted)
    );
    let worst = boxes
        .iter()
        .map(|b| number(&b["error_m"]["max"]))
        .fold(0.0, f64::max);
    let fig15 = check(&summary, "pair distances within 0.20 m");
    assert_eq!(number(&fig15["value"]), worst);
    assert_eq!(fig15["passed"], worst <= 0.20);
    assert!(run.lab_dir().join("plots").join("fig15.svg").exists());
    // The leader saw the obstacles in its clouds.
    let csv = std::fs::read_to_string(run.lab_dir().join("formation").join("leader.csv")).unwrap();
    let seen = csv
        .lines()
        .skip(1)
        .filter(|line| line.split(',').nth(4).is_some_and(|n| n != "0"))
        .count();
    assert!(seen > 100, "{seen} references with obstacles in view");
}
