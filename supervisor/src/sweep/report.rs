//! A sweep's results, sans-IO: each run's record read from its `summary.json`, and
//! the aggregates `lab sweep` prints and writes — per check (and per grid point) the
//! passed count, the value's minimum, median and maximum, and the worst seed.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The pseudo-check of a whole run: passed when `lab run` passed (every check, every
/// process clean, the scenario finished); its value is the sim time reached.
pub const RUN_ROW: &str = "(run)";

/// One check of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckValue {
    pub name: String,
    pub passed: bool,
    pub value: Option<f64>,
    pub limit: String,
    /// How far inside its limits the value is (negative: outside), in the value's
    /// unit; `None` without a value. The worst seed of a check has the least margin.
    pub margin: Option<f64>,
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub variant: usize,
    pub seed: u64,
    /// The run directory, as given to `lab run --out`.
    pub run_dir: String,
    /// The `lab run …` command that repeats this run.
    pub reproduce: String,
    pub passed: bool,
    /// `finished`, `interrupted`, `failed: …`, or why there is no summary.
    pub outcome: String,
    pub sim_time_s: Option<f64>,
    pub wall_time_s: Option<f64>,
    pub checks: Vec<CheckValue>,
}

/// The limits of a check as the scenario states them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Limits {
    /// Distance of `value` inside the limits (negative outside); infinite when the
    /// check has neither limit.
    pub fn margin(self, value: f64) -> f64 {
        let above_min = self.min.map_or(f64::INFINITY, |min| value - min);
        let below_max = self.max.map_or(f64::INFINITY, |max| max - value);
        above_min.min(below_max)
    }
}

impl RunRecord {
    /// The record of a run from its `summary.json` (`None`: the run left none), the
    /// limits of each check by name.
    pub fn from_summary(
        run: RunIdentity,
        summary: Option<&Value>,
        limits: impl Fn(&str) -> Limits,
        exit: &str,
    ) -> Self {
        let RunIdentity {
            variant,
            seed,
            run_dir,
            reproduce,
        } = run;
        let Some(summary) = summary else {
            return Self {
                variant,
                seed,
                run_dir,
                reproduce,
                passed: false,
                outcome: format!("no summary.json ({exit})"),
                sim_time_s: None,
                wall_time_s: None,
                checks: Vec::new(),
            };
        };
        let checks = summary["checks"]
            .as_array()
            .map(Vec::as_slice)
            .unwrap_or_default()
            .iter()
            .map(|check| {
                let name = check["name"].as_str().unwrap_or("?").to_owned();
                let value = check["value"].as_f64();
                CheckValue {
                    margin: value.map(|v| limits(&name).margin(v)),
                    passed: check["passed"].as_bool().unwrap_or(false),
                    limit: check["limit"].as_str().unwrap_or("").to_owned(),
                    value,
                    name,
                }
            })
            .collect();
        Self {
            variant,
            seed,
            run_dir,
            reproduce,
            passed: summary["passed"].as_bool().unwrap_or(false),
            outcome: summary["outcome"].as_str().unwrap_or("?").to_owned(),
            sim_time_s: summary["sim_time_s"].as_f64(),
            wall_time_s: summary["wall_time_s"].as_f64(),
            checks,
        }
    }

    /// The checks that failed, by name.
    pub fn failed_checks(&self) -> Vec<&str> {
        self.checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.name.as_str())
            .collect()
    }

    /// The whole run as a check row.
    fn run_row(&self) -> CheckValue {
        CheckValue {
            name: RUN_ROW.to_owned(),
            passed: self.passed,
            value: self.sim_time_s,
            limit: "passed".to_owned(),
            // A failed run ranks below any passed one, then by the sim time it reached.
            margin: Some(if self.passed { 0.0 } else { -1.0 }),
        }
    }
}

/// Which run a record is: its grid point, seed, directory and command.
#[derive(Debug, Clone)]
pub struct RunIdentity {
    pub variant: usize,
    pub seed: u64,
    pub run_dir: String,
    pub reproduce: String,
}

/// The aggregate of one check over a set of runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckSummary {
    pub check: String,
    /// The grid point, or `None` for all runs together.
    pub variant: Option<usize>,
    pub passed: usize,
    pub total: usize,
    pub min: Option<f64>,
    pub median: Option<f64>,
    pub max: Option<f64>,
    /// The seed whose value is least inside (or farthest outside) the limits; a run
    /// with no value is worst of all.
    pub worst_seed: Option<u64>,
    pub worst_value: Option<f64>,
    pub limit: String,
}

/// Per check, in the order the runs name them (the run row first): the aggregate of
/// the runs for which `include` holds.
pub fn summarise(
    runs: &[RunRecord],
    variant: Option<usize>,
    include: impl Fn(&RunRecord) -> bool,
) -> Vec<CheckSummary> {
    let runs: Vec<&RunRecord> = runs.iter().filter(|r| include(r)).collect();
    let mut names: Vec<String> = vec![RUN_ROW.to_owned()];
    for run in &runs {
        for check in &run.checks {
            if !names.contains(&check.name) {
                names.push(check.name.clone());
            }
        }
    }
    names
        .into_iter()
        .map(|name| {
            let rows: Vec<(u64, CheckValue)> = runs
                .iter()
                .map(|run| {
                    let row = if name == RUN_ROW {
                        Some(run.run_row())
                    } else {
                        run.checks.iter().find(|c| c.name == name).cloned()
                    };
                    // A run that never got to evaluate the check failed it.
                    let row = row.unwrap_or_else(|| CheckValue {
                        name: name.clone(),
                        passed: false,
                        value: None,
                        limit: String::new(),
                        margin: None,
                    });
                    (run.seed, row)
                })
                .collect();
            aggregate(&name, variant, &rows)
        })
        .collect()
}

fn aggregate(name: &str, variant: Option<usize>, rows: &[(u64, CheckValue)]) -> CheckSummary {
    let mut values: Vec<f64> = rows.iter().filter_map(|(_, c)| c.value).collect();
    values.sort_by(f64::total_cmp);
    let rank = |c: &CheckValue| {
        (
            c.passed,
            c.value.is_some(),
            c.margin.unwrap_or(f64::NEG_INFINITY),
            c.value.unwrap_or(f64::NEG_INFINITY),
        )
    };
    let worst = rows.iter().min_by(|(_, a), (_, b)| {
        let (a, b) = (rank(a), rank(b));
        a.0.cmp(&b.0)
            .then(a.1.cmp(&b.1))
            .then(a.2.total_cmp(&b.2))
            .then(a.3.total_cmp(&b.3))
    });
    CheckSummary {
        check: name.to_owned(),
        variant,
        passed: rows.iter().filter(|(_, c)| c.passed).count(),
        total: rows.len(),
        min: values.first().copied(),
        median: median(&values),
        max: values.last().copied(),
        worst_seed: worst.map(|(seed, _)| *seed),
        worst_value: worst.and_then(|(_, c)| c.value),
        limit: rows
            .iter()
            .map(|(_, c)| c.limit.as_str())
            .find(|l| !l.is_empty())
            .unwrap_or("")
            .to_owned(),
    }
}

/// The median of sorted `values` (the mean of the middle two for an even count).
fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2]),
        _ => Some((sorted[n / 2 - 1] + sorted[n / 2]) / 2.0),
    }
}

/// The rows as an aligned text table, a grid-point column when `variant_label` names
/// each point.
pub fn table(rows: &[CheckSummary], variant_label: Option<&dyn Fn(usize) -> String>) -> String {
    let number = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.4}"));
    let mut header = vec!["check"];
    if variant_label.is_some() {
        header.push("varied");
    }
    header.extend(["passed", "min", "median", "max", "worst seed", "limit"]);
    let mut lines: Vec<Vec<String>> = vec![header.into_iter().map(str::to_owned).collect()];
    for row in rows {
        let mut line = vec![row.check.clone()];
        if let Some(label) = variant_label {
            line.push(row.variant.map_or_else(|| "all".to_owned(), label));
        }
        line.extend([
            format!("{}/{}", row.passed, row.total),
            number(row.min),
            number(row.median),
            number(row.max),
            row.worst_seed.map_or_else(
                || "–".to_owned(),
                |s| format!("{s} ({})", number(row.worst_value)),
            ),
            row.limit.clone(),
        ]);
        lines.push(line);
    }
    let widths: Vec<usize> = (0..lines[0].len())
        .map(|i| {
            lines
                .iter()
                .map(|l| l[i].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for (n, line) in lines.iter().enumerate() {
        let cells: Vec<String> = line
            .iter()
            .zip(&widths)
            .map(|(cell, width)| format!("{cell:<width$}"))
            .collect();
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
        if n == 0 {
            let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
            out.push_str(&rule.join("  "));
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn record(variant: usize, seed: u64, summary: Option<Value>) -> RunRecord {
        RunRecord::from_summary(
            RunIdentity {
                variant,
                seed,
                run_dir: format!("runs/v{variant}-s{seed}"),
                reproduce: format!("lab run x.toml --seed {seed}"),
            },
            summary.as_ref(),
            |_| Limits {
                min: None,
                max: Some(0.05),
            },
            "exit status 1",
        )
    }

    fn summary(passed: bool, error: Option<f64>, sim: f64) -> Value {
        json!({
            "passed": passed,
            "outcome": "finished",
            "sim_time_s": sim,
            "wall_time_s": 1.0,
            "checks": [{
                "name": "hold", "passed": error.is_some_and(|e| e <= 0.05),
                "value": error, "limit": "≤ 0.05"
            }],
        })
    }

    #[test]
    fn margins_measure_the_distance_inside_either_limit() {
        let both = Limits {
            min: Some(1.0),
            max: Some(3.0),
        };
        assert_eq!(both.margin(1.5), 0.5);
        assert_eq!(both.margin(2.9), 0.10000000000000009);
        assert_eq!(both.margin(4.0), -1.0);
        assert_eq!(Limits::default().margin(7.0), f64::INFINITY);
    }

    #[test]
    fn a_check_summary_counts_passes_and_names_the_worst_seed() {
        let runs = vec![
            record(0, 1, Some(summary(true, Some(0.01), 20.0))),
            record(0, 2, Some(summary(false, Some(0.09), 20.0))),
            record(0, 3, Some(summary(true, Some(0.04), 20.0))),
            record(0, 4, Some(summary(false, Some(0.07), 20.0))),
        ];
        let rows = summarise(&runs, None, |_| true);
        assert_eq!(rows[0].check, RUN_ROW);
        assert_eq!((rows[0].passed, rows[0].total), (2, 4));
        let hold = &rows[1];
        assert_eq!((hold.passed, hold.total), (2, 4));
        assert_eq!(hold.min, Some(0.01));
        assert_eq!(hold.median, Some((0.04 + 0.07) / 2.0));
        assert_eq!(hold.max, Some(0.09));
        assert_eq!((hold.worst_seed, hold.worst_value), (Some(2), Some(0.09)));
        assert_eq!(hold.limit, "≤ 0.05");
    }

    #[test]
    fn a_run_without_a_summary_or_a_value_is_the_worst() {
        let runs = vec![
            record(0, 1, Some(summary(false, Some(0.5), 20.0))),
            record(0, 2, Some(summary(false, None, 3.0))),
            record(0, 3, None),
        ];
        assert_eq!(runs[2].outcome, "no summary.json (exit status 1)");
        let rows = summarise(&runs, None, |_| true);
        // The run row: all failed; the one with no sim time at all is the worst.
        assert_eq!(rows[0].worst_seed, Some(3));
        let hold = &rows[1];
        assert_eq!((hold.passed, hold.total), (0, 3));
        assert_eq!(hold.worst_seed, Some(2));
        assert_eq!((hold.min, hold.max), (Some(0.5), Some(0.5)));
    }

    #[test]
    fn rows_per_grid_point_keep_only_its_runs() {
        let runs = vec![
            record(0, 1, Some(summary(true, Some(0.01), 20.0))),
            record(1, 1, Some(summary(false, Some(0.2), 20.0))),
            record(1, 2, Some(summary(true, Some(0.02), 20.0))),
        ];
        let rows = summarise(&runs, Some(1), |r| r.variant == 1);
        assert_eq!((rows[1].passed, rows[1].total), (1, 2));
        assert_eq!(rows[1].variant, Some(1));
        let label = |v: usize| format!("k={v}");
        let text = table(&rows, Some(&label));
        assert!(text.lines().next().unwrap().starts_with("check"), "{text}");
        let hold = text.lines().find(|l| l.starts_with("hold")).unwrap();
        let cells: Vec<&str> = hold.split_whitespace().collect();
        assert_eq!(cells[..3], ["hold", "k=1", "1/2"], "{text}");
        assert!(text.contains("1 (0.2000)"), "{text}");
    }
}
