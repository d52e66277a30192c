//! Recording (`lab run --record`): the recorder changes nothing in a lockstep run,
//! holds every sample the run's services carried, and writes an MCAP file an
//! independent reader (the Python `mcap` package) opens, with the Foxglove views.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};

use fleetlab_tests::{TestRun, scenario, workspace_root};
use serde_json::Value;

fn read(path: &std::path::Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `lab run` of `scenario` for `seconds` of sim time, `--record` or not: a run
/// that finishes (its checks, made for the whole scenario, may fail).
fn run(name: &str, scenario: &std::path::Path, seconds: &str, record: bool) -> TestRun {
    let mut run = TestRun::new(name);
    let mut command = run.lab_run(scenario);
    command.args(["--duration", seconds]);
    if record {
        command.arg("--record");
    }
    run.spawn("lab", command);
    let status = run.wait("lab");
    assert!(
        matches!(status.code(), Some(0 | 1)),
        "{}",
        run.console("lab")
    );
    assert_eq!(
        run.lab_summary()["outcome"],
        "finished",
        "{}",
        run.console("lab")
    );
    run
}

/// Samples each service's publishers sent, from the summary's link totals
/// (one entry per receiver: a sender's count once per service and sender).
fn sent_per_service(summary: &Value) -> BTreeMap<String, u64> {
    let mut by_sender: BTreeMap<(String, String), u64> = BTreeMap::new();
    for link in summary["links"].as_array().expect("links") {
        let key = (
            link["service"].as_str().unwrap().to_owned(),
            link["from"].as_str().unwrap().to_owned(),
        );
        by_sender.insert(key, link["sent"].as_u64().unwrap());
    }
    let mut sent = BTreeMap::new();
    for ((service, _), count) in by_sender {
        *sent.entry(service).or_insert(0) += count;
    }
    sent
}

#[test]
fn a_recorded_lockstep_run_is_the_unrecorded_run_and_holds_every_sample_it_carried() {
    let path = scenario("leader-follower.toml");
    let plain = run("recplain", &path, "6", false);
    let recorded = run("recorded", &path, "6", true);
    for file in ["world/truth.csv", "faults.jsonl"] {
        assert!(
            read(&plain.lab_dir().join(file)) == read(&recorded.lab_dir().join(file)),
            "{file} differs with --record"
        );
    }
    let summary = recorded.lab_summary();
    let record = &summary["record"];
    assert_eq!(record["complete"], true, "{record:#}");
    let held: BTreeMap<&str, u64> = record["services"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["service"].as_str().unwrap(),
                s["messages"].as_u64().unwrap(),
            )
        })
        .collect();
    // Every sample a Wi-Fi link carried was sent by its publisher: the recording
    // holds what was sent, before any loss.
    let sent = sent_per_service(&summary);
    assert!(!sent.is_empty());
    for (service, count) in &sent {
        assert_eq!(held.get(service.as_str()), Some(count), "{service}");
    }
    for service in [
        "fleetlab/clock",
        "fleetlab/vehicle/qdrone/cmd/thrust_torque",
        "fleetlab/vehicle/qbot/cmd/velocity",
        "fleetlab/world/truth/qdrone",
    ] {
        assert!(
            held.get(service).is_some_and(|&n| n > 500),
            "{service}: {held:?}"
        );
    }
    // The lab's own control traffic is left out by default.
    assert!(!held.contains_key("fleetlab/heartbeat"));
}

/// The Python `mcap` reader, if this machine has it (`.ci/run` installs it).
fn python_mcap() -> Option<()> {
    let probe = Command::new("python3")
        .args(["-c", "import mcap"])
        .output()
        .ok()?;
    probe.status.success().then_some(())
}

#[test]
fn an_independent_reader_finds_every_channel_and_a_cloud_on_the_worlds_surfaces() {
    if python_mcap().is_none() {
        eprintln!(
            "skipped: the Python mcap package is not installed (`python3 -m pip install mcap`)"
        );
        return;
    }
    let recorded = run("recqf", &scenario("quadral-fuzzy.toml"), "8", true);
    let dir = recorded.lab_dir();
    let output = Command::new("python3")
        .arg(workspace_root().join("tests/scripts/check_record.py"))
        .arg(dir.join("record.mcap"))
        .arg(dir.join("scenario.resolved.toml"))
        .arg("fleetlab/vehicle/leader/depth_cloud")
        .output()
        .expect("python3 runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: Value = serde_json::from_slice(&output.stdout).expect("the reader prints JSON");
    let channels = report["channels"].as_object().unwrap();
    let summary = recorded.lab_summary();
    // Each recorded service is a raw channel with the count the recorder gave
    // (a channel is written with its first message: a silent one has none).
    for service in summary["record"]["services"].as_array().unwrap() {
        let name = service["service"].as_str().unwrap();
        let Some(channel) = channels.get(name) else {
            assert_eq!(service["messages"], 0, "{name} is missing");
            continue;
        };
        assert_eq!(channel["encoding"], "fleetlab/repr-c", "{name}");
        assert_eq!(channel["count"], service["messages"], "{name}");
    }
    for (service, count) in sent_per_service(&summary) {
        assert_eq!(
            channels[&service]["count"].as_u64(),
            Some(count),
            "{service}"
        );
    }
    // The Foxglove views: poses, the vehicles' frames, the cloud, the obstacles.
    for (topic, schema) in [
        ("/mocap/leader", "foxglove.PoseInFrame"),
        ("/tf", "foxglove.FrameTransform"),
        ("/vehicle/leader/depth_cloud", "foxglove.PointCloud"),
        ("/world/obstacles", "foxglove.SceneUpdate"),
    ] {
        assert_eq!(channels[topic]["schema"], schema, "{topic}");
        assert_eq!(channels[topic]["encoding"], "protobuf", "{topic}");
    }
    // The shipped Foxglove layout shows this fleet's topics, each in the file.
    let layout: Value = serde_json::from_str(
        &std::fs::read_to_string(workspace_root().join("docs/foxglove/fleetlab.json")).unwrap(),
    )
    .expect("the layout is JSON");
    let config = &layout["configById"];
    let mut shown: Vec<String> = config["3D!fleet"]["topics"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    for path in config["Plot!heights"]["paths"].as_array().unwrap() {
        let path = path["value"].as_str().unwrap();
        shown.push(path.split('.').next().unwrap().to_owned());
    }
    shown.push(
        config["RawMessages!commands"]["topicPath"]
            .as_str()
            .unwrap()
            .to_owned(),
    );
    let fleet: Vec<&String> = shown
        .iter()
        .filter(|t| t.contains("leader") || t.contains("worker-") || *t == "/world/obstacles")
        .collect();
    assert!(fleet.len() >= 8, "{shown:?}");
    for topic in fleet {
        assert!(
            channels.contains_key(topic.as_str()),
            "the layout shows {topic}, not recorded"
        );
    }
    assert_eq!(
        channels["/vehicle/leader/depth_cloud"]["count"],
        channels["fleetlab/vehicle/leader/depth_cloud"]["count"]
    );
    // The cloud with the most returns, taken to the world by the pose it was sent
    // with, lies on the scene's surfaces within 5 σ of the camera's 1 cm noise.
    let cloud = &report["cloud"];
    assert_eq!(cloud["points"], 176 * 144, "{cloud}");
    assert!(cloud["returns"].as_u64().unwrap() > 1000, "{cloud}");
    assert_eq!(
        cloud["stamp_ns"], cloud["log_time_ns"],
        "stamped with sim time"
    );
    let worst = cloud["max_surface_distance_m"].as_f64().unwrap();
    assert!(
        worst < 0.05,
        "a return {worst} m off every surface: {cloud}"
    );
}

/// `lab replay RUN_DIR --process NAME [extra args]`: its exit status and report.
fn replay(run: &TestRun, process: &str, extra: &[&str]) -> (Option<i32>, Value) {
    let mut lab = replay_command(run, process);
    let output = lab
        .args(["--process", process])
        .args(extra)
        .stdin(Stdio::null())
        .output()
        .expect("lab replay runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.code(), replay_report(run, process, &text))
}

/// `lab replay RUN_DIR --out RUN_DIR/replay-NAME`, to be completed.
fn replay_command(run: &TestRun, process: &str) -> Command {
    let mut lab = Command::new(fleetlab_tests::binary("lab"));
    lab.arg("replay")
        .arg(run.lab_dir())
        .arg("--out")
        .arg(run.lab_dir().join(format!("replay-{process}")));
    lab
}

/// The `replay.json` of a replay of `process`; `output` is what `lab` printed.
fn replay_report(run: &TestRun, process: &str, output: &str) -> Value {
    let path = run
        .lab_dir()
        .join(format!("replay-{process}"))
        .join("replay.json");
    let report =
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("no replay.json ({e}): {output}"));
    serde_json::from_str(&report).unwrap()
}

#[test]
fn a_replayed_ugv_and_drone_send_what_they_sent_in_the_run_and_a_changed_gain_shows_where() {
    let recorded = run("recreplay", &scenario("leader-follower.toml"), "6", true);
    for process in ["qbot", "qdrone", "mission-server"] {
        let (code, report) = replay(&recorded, process, &[]);
        assert_eq!(code, Some(0), "{report:#}");
        assert_eq!(report["identical"], true, "{report:#}");
        assert!(report["compared"].as_u64().unwrap() > 100, "{report:#}");
    }

    // The drone's altitude loop with other gains: its thrust moves from the tick
    // its first order makes it climb; nothing it sent before differs.
    let resolved =
        std::fs::read_to_string(recorded.lab_dir().join("scenario.resolved.toml")).unwrap();
    let changed = resolved.replacen(
        "[vehicles.control]\nkind = \"mission\"\n",
        "[vehicles.control]\nkind = \"mission\"\ngains = { z = { kp = 9.0, ki = 1.0, kd = 4.0 } }\n",
        1,
    );
    assert_ne!(
        changed, resolved,
        "the drone's control table is where the test expects it"
    );
    let path = recorded.lab_dir().join("changed.toml");
    std::fs::write(&path, changed).unwrap();
    let (code, report) = replay(&recorded, "qdrone", &["--scenario", path.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{report:#}");
    assert_eq!(report["identical"], false);
    let first = &report["first_divergence"];
    assert_eq!(
        first["service"], "fleetlab/vehicle/qdrone/cmd/thrust_torque",
        "{report:#}"
    );
    assert!(first["tick"].as_u64().is_some(), "{report:#}");
    // The field that moved first, by name, with both values.
    let detail = first["detail"].as_str().unwrap();
    assert!(
        detail.starts_with("ThrustTorqueCommand thrust_n: recorded "),
        "{report:#}"
    );
}

#[test]
fn a_replayed_process_can_be_left_to_the_user_or_started_under_gdb() {
    let recorded = run("recdebug", &scenario("leader-follower.toml"), "3", true);

    // `--external NAME` prints the command; the process started from it is
    // replayed as the spawned one is.
    let mut lab = replay_command(&recorded, "qdrone")
        .args(["--external", "qdrone"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("lab replay");
    let mut drone = fleetlab_tests::start_external(lab.stdout.take().unwrap());
    let lab_status = lab.wait().unwrap();
    assert!(drone.wait().unwrap().success());
    let report = replay_report(&recorded, "qdrone", "");
    assert_eq!(lab_status.code(), Some(0), "{report:#}");
    assert_eq!(report["identical"], true, "{report:#}");
    assert_eq!(report["exit"], "external", "{report:#}");

    if Command::new("gdb").arg("--version").output().is_err() {
        eprintln!("skipped the --debug half: gdb not installed (`apt-get install gdb`)");
        return;
    }
    // `--debug NAME`: gdb runs the process to its end (and quits on the closed
    // stdin); the replay is as identical as without it.
    let output = replay_command(&recorded, "qbot")
        .args(["--debug", "qbot", "--debugger", "gdb"])
        .stdin(Stdio::null())
        .output()
        .expect("lab replay");
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    let report = replay_report(&recorded, "qbot", &text);
    assert!(text.contains("exited normally"), "{text}");
    assert_eq!(output.status.code(), Some(0), "{text}\n{report:#}");
    assert_eq!(report["identical"], true, "{report:#}");
}
