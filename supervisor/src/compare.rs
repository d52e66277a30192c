//! Checks that hold a run against a run of another scenario (a check's
//! `compare`): the claims a paper makes between two of its experiments, e.g. that
//! the path deviation at a constant 0.5 m/s exceeds the one at 0.45 m/s
//! (ugv-uav-path-following-landing Fig. 9 against Fig. 6).
//!
//! After the run, `lab run` runs each other scenario once, with the same seed,
//! into `RUN_DIR/compared/<file stem>/` (a child `lab run --no-compare`, so
//! comparisons never nest), measures each comparing check's metric there exactly
//! as it measured it here (same metric, vehicle, window), and the check passes
//! only if its limits hold and its value lies as required against the other's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use scenario::{Check, Scenario};

use crate::checks::{self, CheckResult};

/// What a scenario's comparisons need before anything starts: every other file
/// loads, and measures what the check measures. `(field, message)` pairs, as
/// the scenario's own validation reports them.
pub fn problems(scenario: &Scenario, origin: &Path) -> Vec<(String, String)> {
    let mut problems = Vec::new();
    for (i, check) in scenario.checks.iter().enumerate() {
        let Some(comparison) = &check.compare else {
            continue;
        };
        let field = format!("checks[{i}].compare.scenario");
        let path = scenario::comparison_path(origin, comparison);
        match Scenario::from_path(&path) {
            Err(errors) => problems.push((
                field,
                format!("{}: does not load:\n{errors}", path.display()),
            )),
            Ok(other) => {
                let metric = check.metric;
                let missing = [
                    (
                        metric.is_path_following(),
                        other.path_following.is_none(),
                        "[path_following]",
                    ),
                    (
                        metric.is_formation(),
                        other.formation.is_none(),
                        "[formation]",
                    ),
                    (metric.is_mission(), other.mission.is_none(), "[mission]"),
                ]
                .into_iter()
                .find_map(|(needs, lacks, table)| (needs && lacks).then_some(table));
                if let Some(table) = missing {
                    problems.push((
                        field,
                        format!(
                            "{}: {} measures the {table}, and that scenario has none",
                            path.display(),
                            metric.as_str()
                        ),
                    ));
                } else if let Some(vehicle) = &check.vehicle
                    && other.vehicle(vehicle).is_none()
                {
                    problems.push((
                        field,
                        format!("{}: has no vehicle {vehicle:?}", path.display()),
                    ));
                }
            }
        }
    }
    problems
}

/// The compared run's directory for a scenario file.
fn compared_dir(run_dir: &Path, file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or_else(|| "other".into(), |s| s.to_string_lossy().into_owned());
    run_dir.join("compared").join(stem)
}

/// Runs the other scenario of every comparing check (once per file) and
/// settles those checks. `results` are the run's check results, in the order
/// of `scenario.checks`; `skip` (a compared run itself) leaves the comparisons
/// out and says so.
pub fn settle(
    scenario: &Scenario,
    origin: &Path,
    run_dir: &Path,
    seed: u64,
    results: &mut [CheckResult],
    skip: bool,
) {
    let mut runs: BTreeMap<PathBuf, Result<(Scenario, PathBuf), String>> = BTreeMap::new();
    for (check, result) in scenario.checks.iter().zip(results.iter_mut()) {
        let Some(comparison) = &check.compare else {
            continue;
        };
        result.limit = match result.limit.as_str() {
            "no limit" => comparison.describe(),
            limit => format!("{limit}, {}", comparison.describe()),
        };
        if skip {
            result.limit.push_str(" (not compared: --no-compare)");
            continue;
        }
        let file = scenario::comparison_path(origin, comparison);
        let index = runs.len();
        let run = runs
            .entry(file.clone())
            .or_insert_with(|| run_other(&file, index, run_dir, seed));
        let other = match run {
            Ok((other, dir)) => measure(other, dir, check),
            Err(e) => Err(e.clone()),
        };
        match other {
            Ok(other) => {
                result.compared = other;
                result.passed &= match (result.value, other) {
                    (Some(value), Some(other)) => comparison.holds(value, other),
                    _ => false,
                };
            }
            Err(e) => {
                tracing::error!(check = %check.name, "no comparison: {e}");
                result.passed = false;
                result.limit.push_str(&format!(" (not compared: {e})"));
            }
        }
    }
}

/// Runs `file` (this run's `index`-th compared file) with `seed` into
/// `RUN_DIR/compared/…` and loads the scenario it ran (its resolved file).
fn run_other(
    file: &Path,
    index: usize,
    run_dir: &Path,
    seed: u64,
) -> Result<(Scenario, PathBuf), String> {
    let dir = compared_dir(run_dir, file);
    // Unique among the runs on this machine: this `lab`'s pid and the index.
    let run_id = format!("cmp{}-{index}", std::process::id());
    let options = [
        "--seed".to_owned(),
        seed.to_string(),
        "--quiet".to_owned(),
        "--no-compare".to_owned(),
    ];
    tracing::info!(scenario = %file.display(), out = %dir.display(), "running the compared scenario");
    let mut child = crate::sweep::start_lab_run(file, &options, &dir, &run_id)?;
    let status = child
        .wait()
        .map_err(|e| format!("waiting for {}: {e}", file.display()))?;
    let resolved = dir.join("scenario.resolved.toml");
    let other = Scenario::from_path(&resolved).map_err(|e| {
        format!(
            "{} ended ({status}) without a scenario to measure: {e}",
            file.display()
        )
    })?;
    Ok((other, dir))
}

/// The check's metric, measured on the other run as on this one.
fn measure(other: &Scenario, dir: &Path, check: &Check) -> Result<Option<f64>, String> {
    let mut alone = other.clone();
    alone.checks = vec![Check {
        compare: None,
        ..check.clone()
    }];
    let results = checks::evaluate(&alone, dir, 0.0, 0.0, &[])
        .map_err(|e| format!("measuring {}: {e}", dir.display()))?;
    Ok(results.checks.first().and_then(|c| c.value))
}
