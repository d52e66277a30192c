//! fleetlab beside the papers' tables: runs the scenarios that reproduce a table
//! and prints fleetlab's values next to the paper's (the `paper` of each check).
//! Today: uav-ugv-leader-follower Table 4.3 (hover, 3 controllers × 3
//! disturbances, `scenarios/hover-table-4-3/`) and Table 4.1 (the obstacle
//! courses, corrected and paper avoidance, `scenarios/obstacle-courses/`).
//!
//! ```sh
//! cargo build --release --workspace --bins
//! cargo bench -p fleetlab-tests --bench paper_tables
//! ```
//!
//! Prints Markdown tables and writes `target/bench/paper_tables.json`.

#[path = "common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

use serde_json::{Value, json};

const CONTROLLERS: [&str; 3] = ["pid", "fuzzy", "fuzzy-prefilter"];
const DISTURBANCES: [&str; 3] = ["none", "fan-0", "fan-45"];
const AXES: [&str; 4] = ["x", "y", "z", "yaw"];

fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("bench executable path");
    let path = exe
        .parent()
        .and_then(Path::parent)
        .expect("inside target/<profile>/deps")
        .join(name);
    assert!(
        path.is_file(),
        "{} is missing: `cargo build --release --workspace --bins` first",
        path.display()
    );
    path
}

/// Runs one scenario (its run directory is `out`); its checks from `summary.json`.
fn run(scenario: &Path, out: &Path) -> Vec<Value> {
    let _ = std::fs::remove_dir_all(out);
    let name = scenario.file_stem().unwrap().to_string_lossy().into_owned();
    let run_id = format!("pt{}-{}", std::process::id(), &name[..name.len().min(20)]);
    let status = Command::new(binary("lab"))
        .arg("run")
        .arg(scenario)
        .args(["--quiet", "--run-id", &run_id])
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .expect("lab runs");
    if !status.success() {
        eprintln!("{name}: a check failed, see {}", out.display());
    }
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("summary JSON");
    summary["checks"].as_array().cloned().unwrap_or_default()
}

fn cell(checks: &[Value], name: &str) -> (Option<f64>, Option<f64>) {
    checks
        .iter()
        .find(|c| c["name"] == name)
        .map_or((None, None), |c| (c["value"].as_f64(), c["paper"].as_f64()))
}

fn show(value: Option<f64>) -> String {
    value.map_or_else(|| "–".to_owned(), |v| format!("{:.1}", v * 1e3))
}

/// Table 4.3: the nine hover scenarios, RMSE and peak-to-peak per axis.
fn table_4_3(dir: &Path) -> Vec<Value> {
    let scenarios = fleetlab_tests::workspace_root()
        .join("scenarios")
        .join("hover-table-4-3");
    let mut results = Vec::new();
    let mut runs = Vec::new();
    for disturbance in DISTURBANCES {
        for controller in CONTROLLERS {
            let name = format!("hover-{controller}-{disturbance}");
            let checks = run(&scenarios.join(format!("{name}.toml")), &dir.join(&name));
            runs.push(((disturbance, controller), checks));
        }
    }
    for statistic in ["rmse", "p2p"] {
        let mut rows = Vec::new();
        for axis in AXES {
            let mut row = vec![axis.to_owned()];
            for ((disturbance, controller), checks) in &runs {
                let (value, paper) = cell(checks, &format!("{axis} {statistic}"));
                row.push(format!("{} / {}", show(value), show(paper)));
                results.push(json!({
                    "disturbance": disturbance, "controller": controller, "axis": axis,
                    "statistic": statistic, "fleetlab": value, "paper": paper,
                }));
            }
            rows.push(row);
        }
        let header: Vec<String> = std::iter::once("axis".to_owned())
            .chain(runs.iter().map(|((d, c), _)| format!("{d} {c}")))
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        common::print_table(
            &format!(
                "uav-ugv-leader-follower Table 4.3, hover {statistic} of the error (fleetlab / paper, mm or mrad)"
            ),
            &header,
            &rows,
        );
    }
    results
}

/// Table 4.1 as printed: per test, collisions, attempts to success ("-": none)
/// and whether the robot arrived.
const TABLE_4_1: [(u32, &str, bool); 5] = [
    (2, "1", true),
    (2, "3", true),
    (1, "-", false),
    (1, "1", true),
    (1, "1", true),
];

/// Within this of the goal the robot has arrived (m): the courses' check.
const ARRIVED_WITHIN_M: f64 = 0.1;

/// One obstacle-course run: arrived (its check passed), collisions, and the
/// sim time at which it first came within [`ARRIVED_WITHIN_M`] of the goal.
struct CourseRun {
    arrived: bool,
    collisions: Option<f64>,
    arrival_s: Option<f64>,
}

fn course_run(scenario: &Path, out: &Path) -> CourseRun {
    let checks = run(scenario, out);
    let passed = |name: &str| {
        checks
            .iter()
            .any(|c| c["name"] == name && c["passed"] == true)
    };
    let loaded = scenario::Scenario::from_path(scenario).expect("the course parses");
    let goal = match loaded.vehicles[0].control {
        Some(scenario::Control::PositionHold { setpoint, .. }) => [setpoint[0], setpoint[1]],
        _ => panic!(
            "{}: the QBot drives to a position-hold setpoint",
            scenario.display()
        ),
    };
    let truth = std::fs::read_to_string(out.join("world").join("truth.csv")).expect("truth.csv");
    let mut lines = truth.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let (t, x, y) = (col("t_s"), col("x"), col("y"));
    let arrival_s = lines
        .map(|line| line.split(',').collect::<Vec<_>>())
        .filter(|f| f[col("vehicle")] == "qbot")
        .map(|f| {
            let num = |i: usize| f[i].parse::<f64>().expect("number");
            (num(t), (num(x) - goal[0]).hypot(num(y) - goal[1]))
        })
        .find(|&(_, distance)| distance <= ARRIVED_WITHIN_M)
        .map(|(t_s, _)| t_s);
    CourseRun {
        arrived: passed("the goal is reached"),
        collisions: cell(&checks, "collisions").0,
        arrival_s,
    }
}

/// Table 4.1: the five obstacle courses with either avoidance.
fn table_4_1(dir: &Path) -> Vec<Value> {
    let scenarios = fleetlab_tests::workspace_root()
        .join("scenarios")
        .join("obstacle-courses");
    let yes_no = |arrived: bool| if arrived { "yes" } else { "no" };
    let mut results = Vec::new();
    let mut rows = Vec::new();
    for (course, (collisions, attempts, arrived)) in (1..).zip(TABLE_4_1) {
        let mut row = vec![
            course.to_string(),
            format!("{} / {collisions} / {attempts}", yes_no(arrived)),
        ];
        for variant in ["corrected", "paper"] {
            let suffix = if variant == "paper" { "-paper" } else { "" };
            let name = format!("obstacle-course-{course}{suffix}");
            let got = course_run(&scenarios.join(format!("{name}.toml")), &dir.join(&name));
            row.push(format!(
                "{} / {} / {}",
                yes_no(got.arrived),
                got.collisions.map_or("–".into(), |c| format!("{c:.0}")),
                got.arrival_s.map_or("–".into(), |t| format!("{t:.1} s")),
            ));
            results.push(json!({
                "course": course, "variant": variant, "arrived": got.arrived,
                "collisions": got.collisions, "arrival_s": got.arrival_s,
                "paper": { "arrived": arrived, "collisions": collisions, "attempts": attempts },
            }));
        }
        rows.push(row);
    }
    common::print_table(
        "uav-ugv-leader-follower Table 4.1, obstacle courses (arrived / collisions / time to the goal; the paper: arrived / collisions / attempts to success)",
        &["course", "paper", "fleetlab corrected", "fleetlab paper"],
        &rows,
    );
    results
}

fn main() -> ExitCode {
    let dir = std::env::temp_dir().join(format!("fleetlab-paper-tables-{}", std::process::id()));
    let table_4_3 = table_4_3(&dir);
    let table_4_1 = table_4_1(&dir);
    let path = common::write_json(
        "paper_tables",
        &json!({ "machine": common::machine(), "table_4_3": table_4_3, "table_4_1": table_4_1 }),
    );
    println!("\nwritten to {}", path.display());
    let _ = std::fs::remove_dir_all(&dir);
    ExitCode::SUCCESS
}
