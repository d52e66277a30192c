//! `lab sweep` end to end: a small grid of real runs, its counts and files, the
//! command that repeats a failing run, resuming, and re-summarising.

use std::process::Command;

use fleetlab_tests::{TestRun, binary, scenario};
use serde_json::Value;

fn read_json(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The hover scenario over seeds 1–3 and two limits of its hold check: the tight
/// one (1 mm, below the 2 mm mocap noise) fails every seed, so half the runs pass.
fn sweep(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(binary("lab"))
        .arg("sweep")
        .arg(scenario("hover.toml"))
        .args(["--seeds", "1..3", "--vary", "checks[0].max=0.05,0.001"])
        .args(["--duration", "8", "--jobs", "2", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("lab sweep runs")
}

#[test]
fn a_sweep_counts_every_run_and_each_failing_run_can_be_repeated() {
    let run = TestRun::new("sweep_grid");
    let out = run.run_dir.join("sweep");
    let result = sweep(&out, &[]);
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert_eq!(
        result.status.code(),
        Some(1),
        "half the runs fail:\n{stdout}"
    );

    let summary = read_json(&out.join("sweep.json"));
    assert_eq!(summary["runs_total"], 6, "{summary:#}");
    assert_eq!(summary["runs_passed"], 3);
    assert_eq!(summary["meets_min_pass"], false);
    let by_variant = summary["by_variant"].as_array().unwrap();
    let hold = |variant: u64| {
        by_variant
            .iter()
            .find(|row| row["variant"] == variant && row["check"] == "qdrone holds 1 m within 5 cm")
            .unwrap()
            .clone()
    };
    assert_eq!(
        (hold(0)["passed"].clone(), hold(0)["total"].clone()),
        (3.into(), 3.into())
    );
    assert_eq!(
        (hold(1)["passed"].clone(), hold(1)["total"].clone()),
        (0.into(), 3.into())
    );
    let failing = summary["failing"].as_array().unwrap();
    assert_eq!(failing.len(), 3);
    assert!(failing.iter().all(|f| f["variant"] == 1));
    for file in ["sweep.csv", "sweep.svg", "sweep.png", "sweep.plan.json"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // One header and a row per run and check (two checks each).
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6 * 2, "{csv}");
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .starts_with("variant,checks[0].max,seed,")
    );
    assert!(
        stdout.contains("failing runs (each command repeats one):"),
        "{stdout}"
    );

    // The failing run's command, run again, gives the same final state byte for byte.
    let worst = &failing[1];
    let words: Vec<&str> = worst["reproduce"].as_str().unwrap().split(' ').collect();
    assert_eq!(words[1], "run", "{words:?}");
    let again = run.lab_dir();
    let status = Command::new(words[0])
        .args(&words[1..])
        .args(["--quiet", "--run-id", run.namespace.run_id(), "--out"])
        .arg(&again)
        .status()
        .unwrap();
    assert_eq!(
        status.code(),
        Some(1),
        "the repeated run fails as in the sweep"
    );
    let original = std::path::Path::new(worst["run_dir"].as_str().unwrap());
    let state = |dir: &std::path::Path| std::fs::read(dir.join("world/final_state.json")).unwrap();
    assert_eq!(state(original), state(&again), "{}", worst["reproduce"]);

    // The same command again keeps every run; `--report` re-summarises with another bar.
    let resumed = sweep(&out, &[]);
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(stderr.contains("6 of 6 runs already in"), "{stderr}");
    assert_eq!(read_json(&out.join("sweep.json"))["runs_total"], 6);
    let report = Command::new(binary("lab"))
        .args(["sweep", "--quiet", "--min-pass", "0.5", "--report"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        report.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&report.stdout)
    );
    assert_eq!(read_json(&out.join("sweep.json"))["meets_min_pass"], true);

    // A different grid in the same directory is refused, not mixed in.
    let other = Command::new(binary("lab"))
        .arg("sweep")
        .arg(scenario("hover.toml"))
        .args(["--seeds", "4", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("holds another sweep"));
}

#[test]
fn a_grid_point_that_is_not_a_valid_scenario_is_rejected_before_any_run() {
    let run = TestRun::new("sweep_invalid");
    let out = run.run_dir.join("sweep");
    let result = Command::new(binary("lab"))
        .arg("sweep")
        .arg(scenario("hover.toml"))
        .args([
            "--seeds",
            "1",
            "--vary",
            "world.tick_hz=100,-5",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("v1.toml:") && stderr.contains("world.tick_hz"),
        "{stderr}"
    );
    assert!(
        stderr.contains("grid point 1: world.tick_hz=-5"),
        "{stderr}"
    );
    assert!(!out.join("runs/v0-s1").exists(), "nothing ran");
}
