//! Fuzzy engine benchmark of issue 7 (item 6): evaluations per second of the
//! 49-rule fuzzy PD (uav-ugv-leader-follower Table 3.2, Mamdani centroid) and of
//! the formation's systems (quadral-fuzzy-formation Tables 1–3, center average, and
//! the same sets and rules with a Mamdani centroid), against pyfuzzylite where
//! `python3` with pyfuzzylite 8 is found.
//!
//! ```sh
//! cargo bench -p fleetlab-tests --bench fuzzy [-- --quick]
//! ```
//!
//! Prints a Markdown table and writes it as JSON to `target/bench/fuzzy.json`.

#[path = "common/mod.rs"]
mod common;

use std::hint::black_box;
use std::io::Write;
use std::process::{Command, ExitCode, Stdio};

use control::fuzzy::formation::{leader_obstacle_avoidance, leader_position};
use control::fuzzy::pd::{PdRanges, fuzzy_pd};
use control::fuzzy::{FuzzySystem, Inference};
use serde_json::{Value, json};

use common::{now_ns, print_table};

/// Inputs cycled through while timing (uniform in each input's universe).
const POINTS: usize = 4096;
/// Of which the first few are also evaluated by pyfuzzylite, to check both
/// benchmark the same system.
const CHECK_POINTS: usize = 16;

/// µs per evaluation in the run of 2026-12-13 10:01 (docs/benchmarks.md), before the
/// engine precomputed its rules and sampled centroids only over the fired sets:
/// printed beside this run's figures.
const PREVIOUS_US: [(&str, f64); 5] = [
    ("fuzzy_pd_xy", 13.17),
    ("leader_position", 0.42),
    ("leader_obstacle_avoidance", 0.17),
    ("leader_position_centroid", 20.60),
    ("leader_obstacle_avoidance_centroid", 13.21),
];

/// The formation system's sets and rules with Mamdani min/min/max and centroid.
fn centroid_variant(system: &FuzzySystem) -> FuzzySystem {
    let mut builder = FuzzySystem::builder(Inference::MAMDANI_CENTROID);
    for variable in system.inputs() {
        builder = builder.input(variable.clone());
    }
    for variable in system.outputs() {
        builder = builder.output(variable.clone());
    }
    for rule in system.rules() {
        builder = builder.rule(rule.clone());
    }
    builder.build().expect("the formation's sets have area")
}

/// Deterministic inputs uniform in each universe (xorshift64*).
fn points(system: &FuzzySystem, seed: u64) -> Vec<Vec<f64>> {
    let mut state = seed | 1;
    let mut uniform = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..POINTS)
        .map(|_| {
            system
                .inputs()
                .iter()
                .map(|v| {
                    let (min, max) = v.range();
                    min + (max - min) * uniform()
                })
                .collect()
        })
        .collect()
}

/// Evaluations per second: a warm-up, then the median of `rounds` timed rounds of
/// at least `round_ns` each.
fn rate(system: &mut FuzzySystem, points: &[Vec<f64>], rounds: usize, round_ns: u64) -> f64 {
    let mut outputs = vec![0.0; system.outputs().len()];
    let mut run = |min_ns: u64| {
        let start = now_ns();
        let mut n = 0u64;
        while now_ns() - start < min_ns {
            for p in points {
                system
                    .evaluate(black_box(p), &mut outputs)
                    .expect("finite inputs");
                black_box(&outputs);
            }
            n += points.len() as u64;
        }
        n as f64 * 1e9 / (now_ns() - start) as f64
    };
    run(round_ns / 2);
    let mut rates: Vec<f64> = (0..rounds).map(|_| run(round_ns)).collect();
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}

/// Runs the pyfuzzylite script on the check points; `Err` says why not.
fn pyfuzzylite(request: &Value) -> Result<Value, String> {
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fuzzy_pyfuzzylite.py");
    let mut child = Command::new("python3")
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("python3: {e}"))?;
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(request.to_string().as_bytes())
        .map_err(|e| format!("python3 stdin: {e}"))?;
    let out = child
        .wait_with_output()
        .map_err(|e| format!("python3: {e}"))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().last().unwrap_or("").to_owned();
        return Err(format!(
            "{} failed ({}): {last} (pyfuzzylite 8: `python3 -m pip install pyfuzzylite==8.0.6`)",
            script.display(),
            out.status
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("pyfuzzylite report: {e}"))
}

fn main() -> ExitCode {
    let quick = std::env::args().any(|a| a == "--quick");
    let (rounds, round_ns, py_seconds) = if quick {
        (3, 100_000_000, 0.3)
    } else {
        (5, 300_000_000, 1.0)
    };
    let pd = fuzzy_pd(PdRanges::XY).expect("Table 3.2 is a valid system");
    let leader = leader_position();
    let avoidance = leader_obstacle_avoidance();
    let mut systems: Vec<(&str, &str, FuzzySystem)> = vec![
        ("fuzzy_pd_xy", "Mamdani min/max, centroid (1000)", pd),
        ("leader_position", "product, center average", leader.clone()),
        (
            "leader_obstacle_avoidance",
            "product, center average",
            avoidance.clone(),
        ),
        (
            "leader_position_centroid",
            "Mamdani min/max, centroid (1000)",
            centroid_variant(&leader),
        ),
        (
            "leader_obstacle_avoidance_centroid",
            "Mamdani min/max, centroid (1000)",
            centroid_variant(&avoidance),
        ),
    ];

    let mut measured = Vec::new();
    for (seed, (name, _, system)) in systems.iter_mut().enumerate() {
        let inputs = points(system, 0x5eed + seed as u64);
        let evals = rate(system, &inputs, rounds, round_ns);
        let mut check = Vec::new();
        for p in &inputs[..CHECK_POINTS] {
            let mut out = vec![0.0; system.outputs().len()];
            system.evaluate(p, &mut out).expect("finite inputs");
            check.push(out);
        }
        measured.push((name.to_string(), inputs, evals, check));
    }

    let request = json!({
        "seconds": py_seconds,
        "points": measured
            .iter()
            .map(|(name, inputs, _, _)| (name.clone(), json!(inputs[..CHECK_POINTS])))
            .collect::<serde_json::Map<_, _>>(),
    });
    let python = pyfuzzylite(&request);
    if let Err(why) = &python {
        eprintln!("fuzzy bench: no pyfuzzylite figures: {why}");
    }

    let mut rows = Vec::new();
    let mut results = Vec::new();
    for ((name, inference, system), (_, _, evals, check)) in systems.iter().zip(&measured) {
        let py = python.as_ref().ok().map(|p| &p["systems"][name]);
        let py_scalar = py.and_then(|p| p["scalar_evals_per_s"].as_f64());
        let py_vector = py.and_then(|p| p["vector_evals_per_s"].as_f64());
        // Largest difference from pyfuzzylite's outputs at the check points
        // (pyfuzzylite gives NaN where no rule fires; those points are skipped).
        let agreement = py.and_then(|p| p["outputs"].as_array()).map(|per_output| {
            let mut worst: f64 = 0.0;
            for (o, column) in per_output.iter().enumerate() {
                for (k, value) in column.as_array().into_iter().flatten().enumerate() {
                    if let Some(theirs) = value.as_f64().filter(|v| v.is_finite()) {
                        worst = worst.max((check[k][o] - theirs).abs());
                    }
                }
            }
            worst
        });
        let fmt = |v: Option<f64>| v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.0}"));
        let previous = PREVIOUS_US
            .iter()
            .find(|(system, _)| system == name)
            .map(|&(_, us)| us);
        rows.push(vec![
            name.to_string(),
            inference.to_string(),
            system.rules().len().to_string(),
            format!("{evals:.0}"),
            format!("{:.3}", 1e6 / evals),
            previous.map_or("n/a".into(), |us| format!("{us:.2}")),
            previous.map_or("n/a".into(), |us| format!("{:.1}×", us * evals / 1e6)),
            fmt(py_scalar),
            fmt(py_vector),
            py_scalar.map_or("n/a".into(), |p| format!("{:.0}×", evals / p)),
            py_vector.map_or("n/a".into(), |p| format!("{:.1}×", evals / p)),
            agreement.map_or("n/a".into(), |a| format!("{a:.1e}")),
        ]);
        results.push(json!({
            "system": name,
            "inference": inference,
            "rules": system.rules().len(),
            "inputs": system.inputs().len(),
            "outputs": system.outputs().len(),
            "rust_evals_per_s": evals,
            "rust_us_per_eval": 1e6 / evals,
            "previous_us_per_eval": previous,
            "pyfuzzylite_scalar_evals_per_s": py_scalar,
            "pyfuzzylite_vector_evals_per_s": py_vector,
            "pyfuzzylite_vector_batch": py.and_then(|p| p["vector_batch"].as_u64()),
            "max_abs_difference_from_pyfuzzylite": agreement,
        }));
    }
    print_table(
        "6. Fuzzy engine: evaluations per second (one thread)",
        &[
            "system",
            "inference",
            "rules",
            "Rust evals/s",
            "µs/eval",
            "previous µs/eval",
            "speed-up",
            "pyfuzzylite evals/s (1 point/call)",
            "pyfuzzylite evals/s (numpy batch)",
            "Rust/py scalar",
            "Rust/py batch",
            "max Δ vs pyfuzzylite",
        ],
        &rows,
    );
    let out = json!({
        "bench": "fuzzy",
        "machine": common::machine(),
        "quick": quick,
        "pyfuzzylite": match &python {
            Ok(p) => json!({"version": p["pyfuzzylite"], "numpy": p["numpy"]}),
            Err(why) => json!({"unavailable": why}),
        },
        "systems": results,
    });
    let path = common::write_json("fuzzy", &out);
    println!("\nJSON: {}", path.display());
    ExitCode::SUCCESS
}
