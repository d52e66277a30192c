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

/// The hover scenario with a generated field of boxes and cylinders around the drone.
fn hover_in_a_field(run: &TestRun) -> std::path::PathBuf {
    let hover = std::fs::read_to_string(scenario("hover.toml")).unwrap();
    run.write_scenario(&format!(
        "{hover}\n[[generate.obstacles]]\nkind = \"box\"\ncount = 4\n\
         region = {{ min = [-2.8, -1.8], max = [2.8, 1.8] }}\nsize_m = [0.2, 0.5]\n\
         height_m = [0.5, 1.5]\nmin_gap_m = 0.3\nkeep_out_m = 0.8\n\n\
         [[generate.obstacles]]\nkind = \"cylinder\"\ncount = 3\n\
         region = {{ min = [-2.8, -1.8], max = [2.8, 1.8] }}\nsize_m = [0.1, 0.3]\n\
         height_m = [1.0, 2.5]\nmin_gap_m = 0.3\nkeep_out_m = 0.8\n"
    ))
}

#[test]
fn a_generated_scene_is_resolved_into_the_run_directory_and_repeats_from_it() {
    let mut run = TestRun::new("sweep_generated");
    let path = hover_in_a_field(&run);
    let resolved_of = |dir: &std::path::Path| {
        let text = std::fs::read_to_string(dir.join("scenario.resolved.toml")).unwrap();
        // The first line names the file it was resolved from.
        text.lines().skip(1).collect::<Vec<_>>().join("\n")
    };
    let first = run.lab_dir().with_file_name("first");
    let status = Command::new(binary("lab"))
        .arg("run")
        .arg(&path)
        .args(["--seed", "11", "--quiet", "--run-id"])
        .arg(format!("{}a", run.namespace.run_id()))
        .arg("--out")
        .arg(&first)
        .status()
        .unwrap();
    assert!(status.success());
    let scene = resolved_of(&first);
    assert!(!scene.contains("generate"), "{scene}");
    assert_eq!(scene.matches("kind = \"box\"").count(), 4, "{scene}");

    // `lab run` on the resolved file repeats the run: the same scene, the same flight.
    run.lab_run_passing(&first.join("scenario.resolved.toml"));
    assert_eq!(resolved_of(&run.lab_dir()), scene);
    let state = |dir: &std::path::Path| std::fs::read(dir.join("world/final_state.json")).unwrap();
    assert_eq!(state(&first), state(&run.lab_dir()));

    // Another seed draws another scene.
    let other = run.lab_dir().with_file_name("other");
    let status = Command::new(binary("lab"))
        .arg("run")
        .arg(&path)
        .args(["--seed", "12", "--duration", "1", "--quiet", "--run-id"])
        .arg(format!("{}b", run.namespace.run_id()))
        .arg("--out")
        .arg(&other)
        .status()
        .unwrap();
    assert_eq!(
        status.code(),
        Some(1),
        "too short to hold: the check fails, the run goes"
    );
    assert_ne!(resolved_of(&other), scene);
}
