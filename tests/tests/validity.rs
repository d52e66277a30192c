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
