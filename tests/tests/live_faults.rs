//! `lab fault` on a running lab: a live partition reaches the receiving process
//! over the control service and cuts exactly the samples sent during its second
//! from the moment the receiver learns of it; a live kill is done at once; both
//! are recorded.

use fleetlab_tests::{Observer, TestRun, binary};
use serde_json::Value;

fn scenario(path: &std::path::Path) -> String {
    let probe = |name: &str| {
        format!(
            r#"
[[processes]]
name = "{name}"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = ["--scenario", "{}", "--record-mocap", "qdrone"]
"#,
            path.display()
        )
    };
    format!(
        r#"
name = "live"
seed = 1
duration_s = 3600.0

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[supervision]
backoff_initial_s = 0.01

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
{}{}"#,
        probe("listener"),
        probe("victim")
    )
}

/// Runs `lab fault RUN_DIR ARGS`; returns its exit status and stderr.
fn lab_fault(run: &TestRun, args: &[&str]) -> (Option<i32>, String) {
    let output = std::process::Command::new(binary("lab"))
        .arg("fault")
        .arg(run.lab_dir())
        .args(args)
        .output()
        .expect("lab fault runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn live_faults_reach_a_running_lab() {
    let mut run = TestRun::new("live");
    let path = run.lab_dir().with_extension("toml");
    std::fs::write(&path, scenario(&path)).unwrap();
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    observer.await_ready("victim", None);
    observer.await_tick(100);

    assert_eq!(
        lab_fault(&run, &["partition", "mocap -> listener", "--for", "1"]).0,
        Some(0)
    );
    assert_eq!(lab_fault(&run, &["kill", "victim"]).0, Some(0));
    let (status, stderr) = lab_fault(&run, &["kill", "nobody"]);
    assert_eq!(status, Some(1));
    assert!(stderr.contains("no process \"nobody\""), "{stderr}");
    // The kill replaces the victim; then let sim time pass the partition's end.
    let first = observer.ready["victim"];
    observer.await_ready("victim", Some(first));
    let now = observer.current_tick();
    observer.await_tick(now + 300);
    run.signal("lab", libc::SIGTERM);
    run.wait("lab");
    let (status, stderr) = lab_fault(&run, &["kill", "victim"]);
    assert_eq!(status, Some(2));
    assert!(stderr.contains("is not running"), "{stderr}");

    let summary = run.lab_summary();
    let victim = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "victim")
        .unwrap();
    assert_eq!(victim["restarts"], 1, "{summary:#}");
    let log = std::fs::read_to_string(run.lab_dir().join("faults.jsonl")).unwrap();
    let records: Vec<Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let live: Vec<&Value> = records
        .iter()
        .filter(|r| r["field"] == "lab fault")
        .collect();
    assert_eq!(live.len(), 2, "{live:#?}");
    let partition = live.iter().find(|r| r["fault"] == "partition").unwrap();
    assert_eq!(partition["process"], "mocap -> listener");
    // One second of samples was cut, from when the listener learnt of the
    // partition (at or after the request), and nothing else.
    let requested = partition["t_ns"].as_u64().unwrap();
    let cut: Vec<u64> = records
        .iter()
        .filter(|r| r["to"] == "listener" && r["cause"] == "outage")
        .map(|r| r["t_ns"].as_u64().unwrap())
        .collect();
    assert_eq!(cut.len(), 100, "{cut:?}");
    let start = cut[0];
    assert!(
        start >= requested,
        "{start} before the request at {requested}"
    );
    assert!(cut.windows(2).all(|w| w[1] - w[0] == 10_000_000), "{cut:?}");
    let csv = std::fs::read_to_string(run.lab_dir().join("probe").join("listener.csv")).unwrap();
    let delivered_in_window = csv
        .lines()
        .skip(1)
        .filter_map(|line| line.split(',').nth(1)?.parse::<u64>().ok())
        .filter(|stamp| (start..start + 1_000_000_000).contains(stamp))
        .count();
    assert_eq!(delivered_in_window, 0);
}
