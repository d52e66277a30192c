//! fleetlab beside the papers' tables: runs the scenarios that reproduce a table
//! and prints fleetlab's values next to the paper's (the `paper` of each check).
//! Today: uav-ugv-leader-follower Table 4.3 (hover, 3 controllers × 3
//! disturbances, `scenarios/hover-table-4-3/`).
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

/// Runs one scenario; its checks from `summary.json`.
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

fn main() -> ExitCode {
    let scenarios = fleetlab_tests::workspace_root()
        .join("scenarios")
        .join("hover-table-4-3");
    let dir = std::env::temp_dir().join(format!("fleetlab-paper-tables-{}", std::process::id()));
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
    let path = common::write_json(
        "paper_tables",
        &json!({ "machine": common::machine(), "table_4_3": results }),
    );
    println!("\nwritten to {}", path.display());
    let _ = std::fs::remove_dir_all(&dir);
    ExitCode::SUCCESS
}
