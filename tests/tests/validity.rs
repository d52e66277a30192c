//! `lab check` says yes ⇒ `lab run` starts (issue 19): files that used to pass
//! the check and then panic or fail at start-up are refused by both, located;
//! a file at the limits runs.

use std::process::Command;

use fleetlab_tests::{TestRun, binary};

/// One hovering QDrone for 1 s, with the supervision and failsafe tables given.
fn hover(supervision: &str, failsafe: &str) -> String {
    format!(
        r#"
name = "limits"
duration_s = 1.0

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[supervision]
{supervision}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.failsafe]
{failsafe}
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]
"#
    )
}

#[test]
fn files_that_panicked_or_failed_at_start_are_refused_by_check_and_run() {
    let run = TestRun::new("refused");
    let long_name = hover("", "").replace(
        "\"qdrone\"\nmodel",
        &format!("\"{}\"\nmodel", "q".repeat(32)),
    );
    let cases = [
        (
            hover("restart_period_s = 1e308", ""),
            "supervision.restart_period_s",
        ),
        (
            hover("ready_timeout_s = 1e30", ""),
            "supervision.ready_timeout_s",
        ),
        (hover("stop_grace_s = 1e30", ""), "supervision.stop_grace_s"),
        (
            hover("", "pose_timeout_s = 2e9"),
            "vehicles[0].failsafe.pose_timeout_s",
        ),
        (long_name, "vehicles[0].name"),
    ];
    for (text, field) in cases {
        let path = run.write_scenario(&text);
        let mut check = Command::new(binary("lab"));
        check.arg("check").arg(&path);
        for (command, mut lab) in [("check", check), ("run", run.lab_run(&path))] {
            let output = lab.output().expect("lab");
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(
                output.status.code(),
                Some(2),
                "lab {command}, {field}: {stderr}"
            );
            let located = format!("{}:", path.display());
            assert!(
                stderr
                    .lines()
                    .any(|l| l.starts_with(&located) && l.contains(&format!(": {field}: "))),
                "lab {command}, no located error at {field}: {stderr}"
            );
        }
    }
}

#[test]
fn a_file_at_the_limits_runs() {
    let mut run = TestRun::new("limits");
    let supervision = [
        "restart_period_s",
        "backoff_max_s",
        "ready_timeout_s",
        "heartbeat_deadline_s",
        "stop_grace_s",
    ]
    .map(|field| format!("{field} = 86400.0"))
    .join("\n");
    let path = run.write_scenario(&hover(&supervision, "pose_timeout_s = 1e9"));
    let summary = run.lab_run_passing(&path);
    assert_eq!(summary["passed"], true, "{summary:#}");
}

/// Byte ranges of the numbers of `text` before its `[supervision]` table (a
/// start failure must not wait out a mutated backoff), outside strings and
/// comments.
fn numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let end = text.find("[supervision]").unwrap_or(text.len());
    let bytes = text.as_bytes();
    let (mut spans, mut i, mut quoted, mut comment) = (Vec::new(), 0, false, false);
    while i < end {
        match bytes[i] {
            b'\n' => comment = false,
            b'"' if !comment => quoted = !quoted,
            b'#' if !quoted => comment = true,
            b'-' | b'0'..=b'9' if !quoted && !comment && b" [=,".contains(&bytes[i - 1]) => {
                let start = i;
                while i < end && (bytes[i].is_ascii_alphanumeric() || b".+-".contains(&bytes[i])) {
                    i += 1;
                }
                spans.push(start..i);
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    spans
}

/// Property: a sample of the hover scenario's mutants that `lab check` accepts
/// starts under `lab run`: every process reports ready, nothing panics.
#[test]
fn accepted_mutants_start() {
    const VALUES: [&str; 8] = ["0", "-1", "1e-300", "1e308", "0.5", "1000", "1e9", "nan"];
    let original = std::fs::read_to_string(fleetlab_tests::scenario("hover.toml")).expect("hover");
    let spans = numbers(&original);
    let mut state = 19u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 33) % n as u64) as usize
    };
    let mut started = 0;
    for attempt in 0..200 {
        let span = spans[next(spans.len())].clone();
        let mut text = original.clone();
        text.replace_range(span, VALUES[next(VALUES.len())]);
        if scenario::Scenario::from_str(&text, "mutant.toml").is_err() {
            continue;
        }
        let mut run = TestRun::new(&format!("mutant{attempt}"));
        let path = run.write_scenario(&text);
        let mut lab = run.lab_run(&path);
        lab.args(["--duration", "1"]);
        run.spawn("lab", lab);
        let status = run.wait("lab");
        let console = run.console("lab");
        assert!(
            matches!(status.code(), Some(0 | 1)) && !console.contains("panicked"),
            "mutant {attempt}: {status}\n{console}\n{text}"
        );
        // Started: lab read its ready beat, or the lockstep world finished the
        // scenario, which it starts only once every participant has joined. (A
        // process whose whole run is over before lab reads its ready beat takes
        // the beat with it: iceoryx2 drops the samples of a publisher that is
        // gone, eclipse-iceoryx/iceoryx2#39.)
        let events = run.lab_events();
        let world_finished = events
            .iter()
            .any(|e| e["process"] == "world" && e["decision"] == "the scenario is over");
        for process in ["world", "qdrone"] {
            assert!(
                world_finished
                    || events
                        .iter()
                        .any(|e| e["event"] == "ready" && e["process"] == process),
                "mutant {attempt}: {process} never ready\n{console}\n{text}"
            );
        }
        started += 1;
        if started == 6 {
            return;
        }
    }
    panic!("only {started} of 200 mutants were accepted");
}
