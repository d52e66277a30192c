//! Lockstep throughput and scaling (issue 7, items 3 and 4): sim seconds per wall
//! second of whole `lab` runs, each against a baseline run in the same session
//! with the same number of processes doing no work (`fleetlab-probe --idle`), so
//! the efficiency ratio holds on a noisy machine.
//!
//! ```sh
//! cargo build --release --workspace --bins
//! cargo bench -p fleetlab-tests --bench lockstep            # --quick: shorter runs
//! cargo bench -p fleetlab-tests --bench lockstep -- quadral-fuzzy scaling  # only these
//! cargo bench -p fleetlab-tests --bench lockstep -- recording              # the recorder's cost
//! ```
//!
//! The rate is measured between the last process's ready event and the world's
//! exit (`events.jsonl`), so process start-up is not in it. Prints Markdown tables
//! and writes `target/bench/lockstep.json`.

#[path = "common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

use serde_json::{Value, json};

/// One measured `lab` run.
struct Measured {
    processes: usize,
    sim_s: f64,
    wall_s: f64,
}

impl Measured {
    fn real_time_factor(&self) -> f64 {
        self.sim_s / self.wall_s
    }

    /// Wall time per 10 ms tick (µs).
    fn tick_us(&self) -> f64 {
        self.wall_s / (self.sim_s * 100.0) * 1e6
    }
}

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

const WORLD: &str = r#"
[world]
bounds = { min = [-20.0, -20.0, 0.0], max = [20.0, 20.0, 3.0] }
"#;

/// `n` QDrones hovering 1 m above a 2 m grid, each with its onboard computer.
fn hover_fleet(n: usize, duration_s: f64) -> String {
    let mut text = format!("name = \"bench-hover-{n}\"\nduration_s = {duration_s}\n{WORLD}");
    for i in 0..n {
        let (x, y) = ((i % 8) as f64 * 2.0 - 7.0, (i / 8) as f64 * 2.0 - 7.0);
        text.push_str(&format!(
            r#"
[[vehicles]]
name = "qdrone-{i}"
model = "qdrone"
initial = {{ position = [{x}, {y}, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [{x}, {y}, 1.0]
"#
        ));
    }
    text
}

/// The baseline of `hover_fleet(n)`: `n` QDrones without controllers (the world's
/// physics and mocap as in the fleet) and `n` participants that do no work.
fn idle_fleet(n: usize, duration_s: f64, scenario_path: &Path) -> String {
    let mut text = hover_fleet(n, duration_s)
        .replace("bench-hover", "bench-idle")
        .replace("[vehicles.control]\nkind = \"position-hold\"\n", "")
        .lines()
        .filter(|line| !line.starts_with("setpoint"))
        .collect::<Vec<_>>()
        .join("\n");
    text.push_str(&format!(
        r#"
[[processes]]
name = "idle"
role = "service"
binary = "fleetlab-probe"
lockstep = true
count = {n}
args = ["--scenario", "{}", "--idle"]
"#,
        scenario_path.display()
    ));
    text
}

/// Runs `lab` on `text` for `duration_s` of sim time; the rate between the last
/// ready and the world's exit.
fn run(dir: &Path, name: &str, duration_s: f64, text: &dyn Fn(&Path) -> String) -> Measured {
    let scenario = dir.join(format!("{name}.toml"));
    std::fs::write(&scenario, text(&scenario)).expect("write the scenario");
    let out = dir.join(name);
    let _ = std::fs::remove_dir_all(&out);
    let run_id = format!("bl{}-{name}", std::process::id());
    let status = Command::new(binary("lab"))
        .arg("run")
        .arg(&scenario)
        .args(["--quiet", "--run-id", &run_id])
        .args(["--duration", &duration_s.to_string()])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .expect("lab runs");
    // A speed measurement needs the run to reach its end, not to pass its checks
    // (quadral-fuzzy's Fig. 15 check fails on every seed: docs/paper-tables.md).
    let summary: Value = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .and_then(|text| serde_json::from_str(&text).ok())
        .unwrap_or_default();
    assert!(
        matches!(status.code(), Some(0 | 1)) && summary["outcome"] == "finished",
        "lab run {name} did not finish: see {}",
        out.display()
    );
    let events: Vec<Value> = std::fs::read_to_string(out.join("events.jsonl"))
        .expect("events")
        .lines()
        .map(|l| serde_json::from_str(l).expect("event"))
        .collect();
    let at = |pred: &dyn Fn(&Value) -> bool| {
        events
            .iter()
            .filter(|e| pred(e))
            .filter_map(|e| e["t_wall_s"].as_f64())
            .fold(f64::NAN, f64::max)
    };
    let last_ready = at(&|e| e["event"] == "ready");
    let world_exit = at(&|e| e["event"] == "exit" && e["process"] == "world");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("summary JSON");
    Measured {
        processes: summary["processes"].as_array().map_or(0, Vec::len),
        sim_s: summary["sim_time_s"].as_f64().unwrap_or(0.0),
        wall_s: world_exit - last_ready,
    }
}

/// Runs the scenario and its baseline `REPEATS` times, alternating so both see the
/// same machine, and returns the runs of median rate.
fn measure_pair(
    dir: &Path,
    name: &str,
    duration_s: f64,
    scenario: &dyn Fn(&Path) -> String,
    baseline: &dyn Fn(&Path) -> String,
) -> (Measured, Measured) {
    let mut runs: Vec<(Measured, Measured)> = (0..REPEATS)
        .map(|_| {
            (
                run(dir, name, duration_s, scenario),
                run(dir, &format!("{name}-idle"), duration_s, baseline),
            )
        })
        .collect();
    let median = |runs: &mut Vec<(Measured, Measured)>, pick: fn(&(Measured, Measured)) -> f64| {
        runs.sort_by(|a, b| pick(a).total_cmp(&pick(b)));
        pick(&runs[runs.len() / 2])
    };
    let fleet_rate = median(&mut runs, |r| r.0.real_time_factor());
    let idle_rate = median(&mut runs, |r| r.1.real_time_factor());
    let processes = runs[0].0.processes;
    let at_rate = |rate: f64| Measured {
        processes,
        sim_s: duration_s,
        wall_s: duration_s / rate,
    };
    (at_rate(fleet_rate), at_rate(idle_rate))
}

/// (real time ×, empty loop ×, efficiency) of the runs of 2026-12-13 in
/// docs/benchmarks.md, printed beside this run's figures.
const PREVIOUS: [(&str, f64, f64, f64); 3] = [
    ("hover", 244.0, 272.0, 0.90),
    ("hover-lab-wifi", 153.0, 255.0, 0.60),
    ("quadral-fuzzy", 16.0, 138.0, 0.12),
];

/// Runs of each measurement; the median is reported.
const REPEATS: usize = 3;

fn main() -> ExitCode {
    let quick = std::env::args().any(|a| a == "--quick");
    // Names (scenarios, `scaling`) select sections; none selects all.
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let selected = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    let dir = std::env::temp_dir().join(format!("fleetlab-bench-lockstep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("bench directory");
    // Sim time per run: long enough that a run takes about a second of wall time.
    let scale = if quick { 0.25 } else { 1.0 };

    // Item 3: the scenarios against the empty loop with as many processes.
    let hover_scenario = fleetlab_tests::workspace_root().join("scenarios");
    let mut rows = Vec::new();
    let mut results = Vec::new();
    let scenarios = [
        ("hover", 1, "hover.toml"),
        ("hover-lab-wifi", 1, "hover-lab-wifi.toml"),
        // Four drones, the leader's 176 × 144 depth cloud at 20 Hz ray cast by
        // the world and read in place by the leader (quadral-fuzzy-formation).
        ("quadral-fuzzy", 4, "quadral-fuzzy.toml"),
    ];
    for (name, drones, file) in scenarios.into_iter().filter(|s| selected(s.0)) {
        let text = std::fs::read_to_string(hover_scenario.join(file)).expect("scenario");
        let duration_s = 200.0 * scale;
        let (measured, baseline) =
            measure_pair(&dir, name, duration_s, &|_| text.clone(), &|path| {
                idle_fleet(drones, duration_s, path)
            });
        let efficiency = measured.real_time_factor() / baseline.real_time_factor();
        let previous = PREVIOUS.iter().find(|p| p.0 == name).map_or_else(
            || "n/a".to_owned(),
            |(_, rtf, empty, eff)| format!("{rtf:.0}× / {empty:.0}× / {eff:.2}"),
        );
        rows.push(vec![
            name.to_owned(),
            measured.processes.to_string(),
            format!("{:.0}×", measured.real_time_factor()),
            format!("{:.0}×", baseline.real_time_factor()),
            format!("{efficiency:.2}"),
            previous,
        ]);
        results.push(json!({
            "scenario": name,
            "processes": measured.processes,
            "real_time_factor": measured.real_time_factor(),
            "empty_loop_real_time_factor": baseline.real_time_factor(),
            "efficiency": efficiency,
        }));
    }
    common::print_table(
        "Lockstep throughput (sim s per wall s; efficiency = scenario / empty loop)",
        &[
            "scenario",
            "processes",
            "real time ×",
            "empty loop ×",
            "efficiency",
            "previous (2026-12-13)",
        ],
        &rows,
    );

    // Issue 17: what recording costs, quadral-fuzzy recorded (`[record]`: every
    // service, every cloud, the Foxglove views) against the same run unrecorded.
    let mut recording = Vec::new();
    if selected("recording") {
        let text =
            std::fs::read_to_string(hover_scenario.join("quadral-fuzzy.toml")).expect("scenario");
        let duration_s = 85.0 * scale;
        let (recorded, plain) = measure_pair(
            &dir,
            "qf-recorded",
            duration_s,
            &|_| format!("{text}\n[record]\n"),
            &|_| text.clone(),
        );
        let slowdown = plain.real_time_factor() / recorded.real_time_factor() - 1.0;
        common::print_table(
            "Recording quadral-fuzzy (goal: at most 10 % slower)",
            &["recorded ×", "unrecorded ×", "slower by"],
            &[vec![
                format!("{:.1}×", recorded.real_time_factor()),
                format!("{:.1}×", plain.real_time_factor()),
                format!("{:.0} %", 100.0 * slowdown),
            ]],
        );
        recording.push(json!({
            "recorded_real_time_factor": recorded.real_time_factor(),
            "unrecorded_real_time_factor": plain.real_time_factor(),
            "slowdown": slowdown,
        }));
    }

    // Item 4: N hovering drones, each its own process, against N idle participants.
    let sizes: &[usize] = if !selected("scaling") {
        &[]
    } else if quick {
        &[4, 8, 16]
    } else {
        &[4, 8, 16, 32, 64]
    };
    let mut scaling = Vec::new();
    let mut rows = Vec::new();
    for &n in sizes {
        let duration_s = (400.0 / n as f64).max(10.0) * scale;
        let (fleet, idle) = measure_pair(
            &dir,
            &format!("fleet-{n}"),
            duration_s,
            &|_| hover_fleet(n, duration_s),
            &|path| idle_fleet(n, duration_s, path),
        );
        rows.push(vec![
            n.to_string(),
            format!("{:.1}×", fleet.real_time_factor()),
            format!("{:.0}", fleet.tick_us()),
            format!("{:.1}", fleet.tick_us() / n as f64),
            format!("{:.0}", idle.tick_us()),
            format!("{:.2}", idle.real_time_factor() / fleet.real_time_factor()),
        ]);
        scaling.push(json!({
            "drones": n,
            "real_time_factor": fleet.real_time_factor(),
            "tick_us": fleet.tick_us(),
            "tick_us_per_drone": fleet.tick_us() / n as f64,
            "idle_tick_us": idle.tick_us(),
        }));
    }
    common::print_table(
        "Scaling: N hovering QDrones in lockstep (a tick is 10 ms of sim time)",
        &[
            "N",
            "real time ×",
            "µs / tick",
            "µs / tick / drone",
            "idle µs / tick",
            "cost / idle",
        ],
        &rows,
    );
    let path = common::write_json(
        "lockstep",
        &json!({
            "machine": common::machine(),
            "repeats": REPEATS,
            "throughput": results,
            "recording": recording,
            "scaling": scaling,
        }),
    );
    println!("\nwritten to {}", path.display());
    let _ = std::fs::remove_dir_all(&dir);
    ExitCode::SUCCESS
}
