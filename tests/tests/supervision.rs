//! `lab` supervising real processes: ordered start, restarts with their policy,
//! restart intensity, liveness, a clean stop on SIGTERM, external processes, and
//! `lab check` on broken files.

use std::process::{Command, Stdio};

use fleetlab_tests::{Observer, TestRun, binary};

/// One hovering QDrone, run for `duration_s`, with the supervision table given.
fn hover(duration_s: f64, supervision: &str, extra: &str) -> String {
    format!(
        r#"
name = "supervised"
seed = 3
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[supervision]
{supervision}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]
{extra}
"#
    )
}

/// Index of the first event `event` of `process`.
fn position(events: &[serde_json::Value], event: &str, process: &str) -> usize {
    events
        .iter()
        .position(|e| e["event"] == event && e["process"] == process)
        .unwrap_or_else(|| panic!("no {event} of {process} in {events:#?}"))
}

#[test]
fn lab_starts_each_process_once_the_previous_one_is_ready() {
    let mut run = TestRun::new("order");
    let path = run.write_scenario(&hover(2.0, "", ""));
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert!(status.success(), "{}", run.console("lab"));
    let events = run.lab_events();
    let order = [
        position(&events, "start", "world"),
        position(&events, "ready", "world"),
        position(&events, "start", "qdrone"),
        position(&events, "ready", "qdrone"),
        position(&events, "exit", "world"),
    ];
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
    assert_eq!(run.lab_summary()["passed"], true);
}

#[test]
fn a_sigkilled_child_is_restarted_and_the_run_goes_on_with_its_replacement() {
    let mut run = TestRun::new("restart");
    let path = run.write_scenario(&hover(3600.0, "backoff_initial_s = 0.05", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let first = observer.await_ready("qdrone", None);
    let tick_at_kill = observer.current_tick();
    // SAFETY: kill(2) on the drone's pid, reported by its own heartbeat.
    unsafe { libc::kill(first as i32, libc::SIGKILL) };
    let second = observer.await_ready("qdrone", Some(first));
    assert_ne!(first, second);
    // In lockstep the clock moves only if the replacement acknowledges ticks.
    observer.await_tick(tick_at_kill + 100);
    drop(observer);
    run.signal("lab", libc::SIGTERM);
    run.wait("lab");

    let events = run.lab_events();
    let exit = position(&events, "exit", "qdrone");
    let restart = position(&events, "restart", "qdrone");
    assert!(exit < restart);
    assert_eq!(events[exit]["status"], "killed by signal 9");
    assert_eq!(events[restart]["incarnation"], 1);
    let summary = run.lab_summary();
    let drone = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "qdrone")
        .unwrap()
        .clone();
    assert_eq!(drone["restarts"], 1);
    assert_eq!(drone["recovery_ms"].as_array().unwrap().len(), 1);
    assert!(summary["metrics"]["recovery_ms_median"].as_f64().unwrap() > 0.0);
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn a_crash_loop_exceeds_the_restart_intensity_and_fails_the_run_loudly() {
    let mut run = TestRun::new("crashloop");
    // The drone dies at start on an argument it does not know.
    let extra = r#"
[[processes]]
name = "qdrone"
role = "vehicle"
args = ["--no-such-flag"]
"#;
    let path = run.write_scenario(&hover(
        5.0,
        "backoff_initial_s = 0.01\nbackoff_max_s = 0.02\nmax_restarts = 3\nrestart_period_s = 30.0",
        extra,
    ));
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert_eq!(status.code(), Some(1));
    let console = run.console("lab");
    assert!(
        console.contains("qdrone exceeded its restart intensity (3 restarts within 30 s)"),
        "{console}"
    );
    let events = run.lab_events();
    assert_eq!(events.iter().filter(|e| e["event"] == "restart").count(), 3);
    position(&events, "escalation", "qdrone");
    let summary = run.lab_summary();
    assert!(
        summary["outcome"]
            .as_str()
            .unwrap()
            .starts_with("failed: qdrone exceeded")
    );
    assert_eq!(summary["passed"], false);
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn a_hung_child_misses_its_liveness_deadline_and_is_replaced() {
    let mut run = TestRun::new("hung");
    // A probe whose first incarnation deadlocks at 0.5 s: it stops beating without
    // being stopped (a stopped process is ridden out, see `lifecycle.rs`).
    let path = run.run_dir.join("scenario.toml");
    let probe = format!(
        r#"
[[processes]]
name = "hanger"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = ["--scenario", "{}", "--idle", "--hang-at", "0.5"]
"#,
        path.display()
    );
    run.write_scenario(&hover(3600.0, "heartbeat_deadline_s = 0.5", &probe));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let hung = observer.await_ready("hanger", None);
    let replacement = observer.await_ready("hanger", Some(hung));
    assert_ne!(hung, replacement);
    drop(observer);
    run.signal("lab", libc::SIGTERM);
    run.wait("lab");
    let events = run.lab_events();
    let miss = position(&events, "liveness_miss", "hanger");
    assert!(events[miss]["silent_ms"].as_f64().unwrap() > 500.0);
    assert!(miss < position(&events, "restart", "hanger"));
}

/// Whether a process or process group exists (kill(2) with signal 0).
fn exists(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the target exists.
    unsafe { libc::kill(pid, 0) == 0 }
}

#[test]
fn sigterm_to_lab_leaves_no_process_no_group_member_and_no_shared_memory() {
    let mut run = TestRun::new("labterm");
    let path = run.write_scenario(&hover(3600.0, "", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let drone = observer.await_ready("qdrone", None) as i32;
    let world = observer.await_ready("world", None) as i32;
    drop(observer);
    run.signal("lab", libc::SIGTERM);
    assert_eq!(
        run.wait("lab").code(),
        Some(1),
        "an interrupted run does not pass"
    );
    for pid in [drone, world] {
        assert!(!exists(pid), "process {pid} survived");
        assert!(!exists(-pid), "a member of process group {pid} survived");
    }
    assert_eq!(run.lab_summary()["outcome"], "interrupted");
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn an_external_process_started_from_the_printed_command_completes_the_run() {
    let run = TestRun::new("external");
    let path = run.write_scenario(&hover(2.0, "", ""));
    let mut lab = run
        .lab_run(&path)
        .args(["--external", "qdrone"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("lab");
    let mut drone = fleetlab_tests::start_external(lab.stdout.take().unwrap());
    let lab_status = lab.wait().unwrap();
    assert!(drone.wait().unwrap().success());
    assert!(lab_status.success(), "lab: {lab_status}");
}

/// `lab check` on `text`: exit status 2 and the errors it printed.
fn check(run: &TestRun, text: &str) -> (String, String) {
    let path = run.write_scenario(text);
    let output = std::process::Command::new(binary("lab"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("lab check");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    (path.display().to_string(), stderr)
}

/// The 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn lab_check_reports_each_kind_of_broken_file_at_its_line_and_field() {
    let run = TestRun::new("check");
    let base = hover(5.0, "", "");
    let cases: Vec<(String, &str, &str)> = vec![
        (
            base.replace("seed = 3", "seed = 3\nspeed = 4"),
            "speed = 4",
            "speed",
        ),
        (
            base.replace("duration_s = 5", "duration_s = \"long\""),
            "duration_s = \"long\"",
            "duration_s",
        ),
        (
            base.replace("duration_s = 5", "duration_s = -5"),
            "duration_s = -5",
            "duration_s",
        ),
        (
            format!(
                "{base}\n[[processes]]\nname = \"logger\"\nrole = \"service\"\nbinary = \"no-such-binary\"\n"
            ),
            "binary = \"no-such-binary\"",
            "processes[0].binary",
        ),
        (
            format!(
                "{base}\n[[vehicles]]\nname = \"qdrone\"\nmodel = \"qdrone\"\ninitial = {{ position = [1.0, 0.0, 0.0] }}\n"
            ),
            "initial = { position = [1.0",
            "vehicles[1].name",
        ),
        (
            format!(
                "{base}\n[[checks]]\nname = \"stable\"\nmetric = \"restarts\"\nprocess = \"ghost\"\nmax = 0\n"
            ),
            "process = \"ghost\"",
            "checks[0].process",
        ),
    ];
    for (text, needle, field) in cases {
        let (file, stderr) = check(&run, &text);
        let line = line_of(&text, needle);
        // The duplicate name is reported at its `name` key, one line above `initial`.
        let line = if field == "vehicles[1].name" {
            line - 2
        } else {
            line
        };
        let located = format!("{file}:{line}:");
        let error = stderr
            .lines()
            .find(|l| l.contains(&format!(": {field}: ")))
            .unwrap_or_else(|| panic!("no error at {field} in:\n{stderr}"));
        assert!(
            error.starts_with(&located),
            "expected {located}… {field}, got {error}"
        );
    }
}

#[test]
fn a_process_started_under_gdb_flies_the_scenario_to_its_end() {
    if Command::new("gdb").arg("--version").output().is_err() {
        eprintln!("skipped: gdb not installed (`apt-get install gdb`)");
        return;
    }
    let mut run = TestRun::new("gdb");
    let path = run.write_scenario(&hover(2.0, "", ""));
    let mut lab = run.lab_run(&path);
    lab.args(["--debug", "qdrone", "--debugger", "gdb"]);
    run.spawn("lab", lab);
    let status = run.wait("lab");
    let console = run.console("lab");
    assert!(status.success(), "{console}");
    // gdb ran the drone to its end: it reports the inferior's normal exit.
    assert!(console.contains("exited normally"), "{console}");
    assert_eq!(run.lab_summary()["passed"], true);
}
