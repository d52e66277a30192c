//! `lab sweep`: one scenario over many seeds and a grid of varied values, each run a
//! normal `lab run` in its own namespace and run directory, `--jobs` at a time; then
//! per check the pass count, the value's distribution and the worst seed, written as
//! `sweep.json`, `sweep.csv` and `sweep.svg`/`.png`, with the command that repeats
//! every failing run.
//!
//! A sweep directory holds `sweep.plan.json` (what it runs), `scenarios/` (the
//! scenario of each grid point), `runs/v<I>-s<SEED>/` (the run directories) and the
//! results. The same command again resumes it: runs that left a summary are kept.
//! `lab sweep --report DIR` summarises the runs there without running any.

mod grid;
mod plot;
mod report;

use std::collections::{BTreeMap, VecDeque};
use std::io::IsTerminal;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::sync::atomic::Ordering;
use std::time::Duration;

use scenario::Scenario;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::run::ModeArg;
use grid::{Variant, Vary};
use report::{CheckSummary, Limits, RunIdentity, RunRecord};

/// How often the sweep looks at its runs.
const POLL_PERIOD: Duration = Duration::from_millis(20);

/// The seeds of a sweep.
#[derive(Debug, Clone)]
pub struct Seeds(Vec<u64>);

impl std::str::FromStr for Seeds {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        grid::parse_seeds(text).map(Self)
    }
}

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The scenario file.
    #[arg(required_unless_present = "report")]
    scenario: Option<PathBuf>,
    /// Seeds: inclusive ranges and lists, e.g. `1..20`, `1,4,7`, `1..5,9`.
    #[arg(long, default_value = "1..10")]
    seeds: Seeds,
    /// Runs at a time (default: the number of cores).
    #[arg(long)]
    jobs: Option<std::num::NonZeroUsize>,
    /// Vary a scenario value by its TOML path over the listed values (TOML syntax;
    /// repeat for a grid), e.g. `network.profiles.wifi.loss=0,0.1,0.3`.
    #[arg(long, value_name = "KEY=V1,V2,…")]
    vary: Vec<Vary>,
    /// The sweep directory (default: sweeps/NAME-TIME).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The fraction of runs that must pass for exit status 0.
    #[arg(long, default_value_t = 1.0)]
    min_pass: f64,
    /// Sim seconds per run (default: the scenario's duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Clock mode of every run (default: the scenario's).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Summarise the sweep in DIR from the runs it holds; run nothing.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scenario", "out", "vary", "duration", "mode"])]
    report: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// What a sweep runs: written first, so the same command resumes it and `--report`
/// can summarise it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Plan {
    /// The scenario as given on the command line.
    scenario: String,
    /// FNV-1a of the scenario's text: a resumed sweep must run the same scenario.
    scenario_hash: String,
    seeds: Vec<u64>,
    vary: Vec<Vary>,
    variants: Vec<Variant>,
    duration_s: Option<f64>,
    mode: Option<String>,
}

impl Plan {
    /// The scenario file a grid point runs: the original when nothing is varied.
    fn scenario_of(&self, dir: &Path, variant: usize) -> PathBuf {
        if self.vary.is_empty() {
            PathBuf::from(&self.scenario)
        } else {
            dir.join("scenarios").join(format!("v{variant}.toml"))
        }
    }

    fn run_dir(dir: &Path, variant: usize, seed: u64) -> PathBuf {
        dir.join("runs").join(format!("v{variant}-s{seed}"))
    }

    /// The `lab run` arguments of one run (after `run SCENARIO`).
    fn run_options(&self, seed: u64) -> Vec<String> {
        let mut args = vec!["--seed".to_owned(), seed.to_string()];
        if let Some(duration) = self.duration_s {
            args.extend(["--duration".to_owned(), duration.to_string()]);
        }
        if let Some(mode) = &self.mode {
            args.extend(["--mode".to_owned(), mode.clone()]);
        }
        args
    }
}

pub fn sweep(args: SweepArgs) -> ExitCode {
    if !(0.0..=1.0).contains(&args.min_pass) {
        eprintln!("error: --min-pass must be a fraction in [0, 1]");
        return ExitCode::from(2);
    }
    let (dir, plan) = match &args.report {
        Some(dir) => match read_plan(dir) {
            Ok(plan) => (dir.clone(), plan),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        None => match prepare(&args) {
            Ok(prepared) => prepared,
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        },
    };
    let limits = match check_limits(&plan, &dir) {
        Ok(limits) => limits,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let interrupted = if args.report.is_none() {
        match execute(&plan, &dir, &limits, &args) {
            Ok(interrupted) => interrupted,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    } else {
        false
    };
    let records = collect(&plan, &dir, &limits);
    match write_report(&plan, &dir, &limits, &records, args.min_pass) {
        Ok(true) if !interrupted => ExitCode::SUCCESS,
        Ok(_) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Checks the options, writes (or, resuming, compares) the plan and the grid's
/// scenario files, and validates every one of them before anything runs.
fn prepare(args: &SweepArgs) -> Result<(PathBuf, Plan), String> {
    let scenario_path = args.scenario.as_ref().expect("clap requires it");
    let text = std::fs::read_to_string(scenario_path)
        .map_err(|e| format!("error: cannot read {}: {e}", scenario_path.display()))?;
    let scenario = Scenario::from_path_with(scenario_path, crate::plan::preflight(scenario_path))
        .map_err(|e| e.to_string())?;
    if args.seeds.0.is_empty() {
        return Err("error: --seeds names no seed".into());
    }
    let mut keys: Vec<&str> = args.vary.iter().map(|v| v.key.as_str()).collect();
    keys.sort_unstable();
    if let Some(pair) = keys.windows(2).find(|pair| pair[0] == pair[1]) {
        return Err(format!("error: --vary {} is given twice", pair[0]));
    }
    let plan = Plan {
        scenario: scenario_path.display().to_string(),
        scenario_hash: format!("{:016x}", runtime::source_id(&text)),
        seeds: args.seeds.0.clone(),
        vary: args.vary.clone(),
        variants: grid::variants(&args.vary),
        duration_s: args.duration,
        mode: args.mode.map(|m| {
            match m {
                ModeArg::Lockstep => "lockstep",
                ModeArg::Realtime => "realtime",
            }
            .to_owned()
        }),
    };
    let dir = args.out.clone().unwrap_or_else(|| {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        PathBuf::from("sweeps").join(format!("{}-{secs}", scenario.name))
    });
    match read_plan(&dir) {
        Ok(existing) if existing == plan => {}
        Ok(_) => {
            return Err(format!(
                "error: {} holds another sweep (its sweep.plan.json names other runs); choose another --out",
                dir.display()
            ));
        }
        Err(_) if dir.join("sweep.plan.json").exists() => {
            return Err(format!(
                "error: {} has an unreadable sweep.plan.json",
                dir.display()
            ));
        }
        Err(_) => {}
    }
    let io = |path: &Path, e: std::io::Error| format!("error: {}: {e}", path.display());
    std::fs::create_dir_all(dir.join("runs")).map_err(|e| io(&dir, e))?;
    if !plan.vary.is_empty() {
        std::fs::create_dir_all(dir.join("scenarios")).map_err(|e| io(&dir, e))?;
    }
    for variant in &plan.variants {
        if plan.vary.is_empty() {
            break;
        }
        let varied = grid::apply(&text, variant).map_err(|e| format!("error: --vary: {e}"))?;
        // Written elsewhere, it must still name the files the original names.
        let varied = scenario::rebase_comparisons_text(&varied, Path::new(&plan.scenario))
            .map_err(|e| format!("error: {}: {e}", plan.scenario))?;
        let path = plan.scenario_of(&dir, variant.index);
        let header = format!(
            "# lab sweep grid point {}: {} set in {}\n",
            variant.index, variant, plan.scenario
        );
        std::fs::write(&path, header + &varied).map_err(|e| io(&path, e))?;
        Scenario::from_path_with(&path, crate::plan::preflight(&path))
            .map_err(|e| format!("{e}\n(grid point {}: {variant})", variant.index))?;
    }
    let path = dir.join("sweep.plan.json");
    let json = serde_json::to_string_pretty(&plan).expect("a plan serialises");
    std::fs::write(&path, json + "\n").map_err(|e| io(&path, e))?;
    Ok((dir, plan))
}

fn read_plan(dir: &Path) -> Result<Plan, String> {
    let path = dir.join("sweep.plan.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Each grid point's check limits, by check name, from its scenario.
fn check_limits(plan: &Plan, dir: &Path) -> Result<Vec<BTreeMap<String, Limits>>, String> {
    plan.variants
        .iter()
        .map(|variant| {
            let path = plan.scenario_of(dir, variant.index);
            let scenario = Scenario::from_path(&path).map_err(|e| e.to_string())?;
            Ok(scenario
                .checks
                .iter()
                .map(|c| {
                    (
                        c.name.clone(),
                        Limits {
                            min: c.min,
                            max: c.max,
                        },
                    )
                })
                .collect())
        })
        .collect()
}

/// A run id unique to the sweep directory, grid point and seed, within
/// `RunNamespace`'s 32 characters.
fn run_id(dir: &Path, variant: usize, seed: u64) -> String {
    let place = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_owned());
    let tag = runtime::source_id(&place.display().to_string());
    let id = format!("sw{:06x}-v{variant}-s{seed}", tag & 0xff_ffff);
    if id.len() <= 32 {
        id
    } else {
        format!(
            "sw{:016x}",
            runtime::source_id(&format!("{}-{variant}-{seed}", place.display()))
        )
    }
}

/// Whether a run left a summary of a run that was not interrupted.
fn finished(run_dir: &Path) -> bool {
    read_summary(run_dir).is_some_and(|s| s["outcome"] != "interrupted")
}

fn read_summary(run_dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(run_dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// The `lab` executable as invoked, for commands a person can paste.
fn lab_command() -> String {
    std::env::args().next().unwrap_or_else(|| "lab".to_owned())
}

fn reproduce(plan: &Plan, dir: &Path, variant: usize, seed: u64) -> String {
    let mut words = vec![
        lab_command(),
        "run".to_owned(),
        plan.scenario_of(dir, variant).display().to_string(),
    ];
    words.extend(plan.run_options(seed));
    words.join(" ")
}

/// One running `lab run`.
struct Running {
    variant: usize,
    seed: u64,
    child: std::process::Child,
}

/// Runs every run of the plan that has not finished, `--jobs` at a time. Returns
/// whether a signal stopped the sweep.
fn execute(
    plan: &Plan,
    dir: &Path,
    limits: &[BTreeMap<String, Limits>],
    args: &SweepArgs,
) -> Result<bool, Box<dyn std::error::Error>> {
    // Never "stopped": a second signal is passed on to the runs, not an exit.
    let signals = crate::run::install_signal_counter(&std::sync::Arc::new(
        std::sync::atomic::AtomicBool::new(false),
    ))?;
    let jobs = args
        .jobs
        .map(std::num::NonZeroUsize::get)
        .or_else(|| std::thread::available_parallelism().ok().map(Into::into))
        .unwrap_or(1);
    let all: Vec<(usize, u64)> = plan
        .variants
        .iter()
        .flat_map(|v| plan.seeds.iter().map(move |s| (v.index, *s)))
        .collect();
    let mut queue: VecDeque<(usize, u64)> = all
        .iter()
        .copied()
        .filter(|(v, s)| !finished(&Plan::run_dir(dir, *v, *s)))
        .collect();
    let kept = all.len() - queue.len();
    let bar = progress_bar(all.len() as u64, args.quiet);
    bar.set_position(kept as u64);
    if kept > 0 {
        say(
            &bar,
            format!(
                "lab sweep: {kept} of {} runs already in {}, kept",
                all.len(),
                dir.display()
            ),
        );
    }
    let mut running: Vec<Running> = Vec::new();
    let mut failed = 0usize;
    let mut forwarded = 0usize;
    loop {
        let received = signals.load(Ordering::SeqCst);
        if received > 0 {
            queue.clear();
        }
        // Each signal the sweep receives is passed once to every run: the first stops
        // them cleanly, a second hurries them.
        while forwarded < received {
            forwarded += 1;
            for run in &running {
                // SAFETY: kill(2) on a child we have not reaped yet.
                unsafe { libc::kill(run.child.id() as i32, libc::SIGTERM) };
            }
        }
        while running.len() < jobs
            && let Some((variant, seed)) = queue.pop_front()
        {
            running.push(start(plan, dir, variant, seed)?);
        }
        if running.is_empty() {
            break;
        }
        let mut index = 0;
        while index < running.len() {
            if let Some(status) = running[index].child.try_wait()? {
                let run = running.swap_remove(index);
                let record = record(
                    plan,
                    dir,
                    limits,
                    run.variant,
                    run.seed,
                    &status.to_string(),
                );
                if !record.passed {
                    failed += 1;
                    say(
                        &bar,
                        format!(
                            "FAIL {} seed {}: {}{}",
                            plan.variants[run.variant],
                            run.seed,
                            record.outcome,
                            failed_list(&record)
                        ),
                    );
                }
                bar.inc(1);
                bar.set_message(format!("{failed} failed"));
            } else {
                index += 1;
            }
        }
        std::thread::sleep(POLL_PERIOD);
    }
    bar.finish_and_clear();
    Ok(signals.load(Ordering::SeqCst) > 0)
}

/// A line above the progress bar, or on stderr when there is no bar.
fn say(bar: &indicatif::ProgressBar, line: String) {
    if bar.is_hidden() {
        eprintln!("{line}");
    } else {
        bar.println(line);
    }
}

fn failed_list(record: &RunRecord) -> String {
    let failed = record.failed_checks();
    if failed.is_empty() {
        String::new()
    } else {
        format!(" (failed: {})", failed.join(", "))
    }
}

fn progress_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {msg}, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    bar.set_message("0 failed");
    bar.enable_steady_tick(Duration::from_millis(500));
    bar
}

/// The `lab` every run of a sweep is: this very executable, even if its file is
/// replaced (rebuilt) while the sweep runs.
const THIS_LAB: &str = "/proc/self/exe";

/// Starts `lab run` for one run, in a fresh run directory, its output to
/// `lab.console.log` there. An error names the path.
fn start(plan: &Plan, dir: &Path, variant: usize, seed: u64) -> Result<Running, String> {
    let run_dir = Plan::run_dir(dir, variant, seed);
    let mut options = plan.run_options(seed);
    options.push("--quiet".into());
    Ok(Running {
        variant,
        seed,
        child: start_lab_run(
            &plan.scenario_of(dir, variant),
            &options,
            &run_dir,
            &run_id(dir, variant, seed),
        )?,
    })
}

/// Starts a child `lab run SCENARIO OPTIONS --out RUN_DIR --run-id RUN_ID` (this
/// very executable) in a fresh `run_dir`, its output to `lab.console.log` there;
/// in its own process group (a Ctrl-C reaches the parent, which passes it on
/// once), and ended if the parent dies. An error names the path.
pub(crate) fn start_lab_run(
    scenario: &Path,
    options: &[String],
    run_dir: &Path,
    run_id: &str,
) -> Result<std::process::Child, String> {
    let at = |path: &Path| {
        let path = path.display().to_string();
        move |e: std::io::Error| format!("{path}: {e}")
    };
    if run_dir.exists() {
        // An interrupted run is run again from scratch.
        std::fs::remove_dir_all(run_dir).map_err(at(run_dir))?;
    }
    std::fs::create_dir_all(run_dir).map_err(at(run_dir))?;
    let console_path = run_dir.join("lab.console.log");
    let console = std::fs::File::create(&console_path).map_err(at(&console_path))?;
    let mut command = Command::new(THIS_LAB);
    command
        .arg("run")
        .arg(scenario)
        .args(options)
        .arg("--out")
        .arg(run_dir)
        .args(["--run-id", run_id])
        .stdin(Stdio::null())
        .stdout(console.try_clone().map_err(at(&console_path))?)
        .stderr(console)
        .process_group(0);
    // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.spawn().map_err(at(Path::new(THIS_LAB)))
}

fn record(
    plan: &Plan,
    dir: &Path,
    limits: &[BTreeMap<String, Limits>],
    variant: usize,
    seed: u64,
    exit: &str,
) -> RunRecord {
    let run_dir = Plan::run_dir(dir, variant, seed);
    RunRecord::from_summary(
        RunIdentity {
            variant,
            seed,
            run_dir: run_dir.display().to_string(),
            reproduce: reproduce(plan, dir, variant, seed),
        },
        read_summary(&run_dir).as_ref(),
        |name| limits[variant].get(name).copied().unwrap_or_default(),
        exit,
    )
}

/// Every run of the plan as the sweep directory has it.
fn collect(plan: &Plan, dir: &Path, limits: &[BTreeMap<String, Limits>]) -> Vec<RunRecord> {
    plan.variants
        .iter()
        .flat_map(|v| plan.seeds.iter().map(move |s| (v.index, *s)))
        .map(|(variant, seed)| {
            let exists = Plan::run_dir(dir, variant, seed).exists();
            record(
                plan,
                dir,
                limits,
                variant,
                seed,
                if exists {
                    "see lab.console.log"
                } else {
                    "not run"
                },
            )
        })
        .collect()
}

/// Prints the tables and the failing runs, writes `sweep.json`, `sweep.csv` and the
/// plot. Returns whether the pass rate meets `min_pass`.
fn write_report(
    plan: &Plan,
    dir: &Path,
    limits: &[BTreeMap<String, Limits>],
    records: &[RunRecord],
    min_pass: f64,
) -> Result<bool, Box<dyn std::error::Error>> {
    let total = records.len();
    let passed = records.iter().filter(|r| r.passed).count();
    let rate = passed as f64 / total.max(1) as f64;
    let meets = total > 0 && rate >= min_pass;
    let overall = report::summarise(records, None, |_| true);
    let by_variant: Vec<CheckSummary> = if plan.vary.is_empty() {
        Vec::new()
    } else {
        plan.variants
            .iter()
            .flat_map(|v| report::summarise(records, Some(v.index), |r| r.variant == v.index))
            .collect()
    };
    let label = |index: usize| plan.variants[index].to_string();
    say!(
        "{} over seeds {} ({} runs{}):",
        plan.scenario,
        seed_text(&plan.seeds),
        total,
        if plan.vary.is_empty() {
            String::new()
        } else {
            format!(", {} grid points", plan.variants.len())
        }
    );
    say!("{}", report::table(&overall, None).trim_end());
    if !by_variant.is_empty() {
        say!("\nper grid point:");
        say!("{}", report::table(&by_variant, Some(&label)).trim_end());
    }
    let failing: Vec<&RunRecord> = records.iter().filter(|r| !r.passed).collect();
    if !failing.is_empty() {
        say!("\nfailing runs (each command repeats one):");
        for run in &failing {
            say!("  {}  # {}{}", run.reproduce, run.outcome, failed_list(run));
        }
    }
    let variants: Vec<Value> = plan
        .variants
        .iter()
        .map(|v| {
            json!({
                "index": v.index,
                "label": v.to_string(),
                "assignments": v.assignments.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
                "scenario": plan.scenario_of(dir, v.index).display().to_string(),
            })
        })
        .collect();
    let summary = json!({
        "scenario": plan.scenario,
        "seeds": plan.seeds,
        "vary": plan.vary,
        "variants": variants,
        "min_pass": min_pass,
        "runs_total": total,
        "runs_passed": passed,
        "pass_rate": rate,
        "meets_min_pass": meets,
        "checks": overall,
        "by_variant": by_variant,
        "failing": failing.iter().map(|r| json!({
            "variant": r.variant,
            "seed": r.seed,
            "outcome": r.outcome,
            "failed_checks": r.failed_checks(),
            "reproduce": r.reproduce,
            "run_dir": r.run_dir,
        })).collect::<Vec<_>>(),
        "runs": records,
    });
    let path = dir.join("sweep.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
        .map_err(|e| format!("{}: {e}", path.display()))?;
    write_csv(&dir.join("sweep.csv"), plan, records)?;
    let plotted = plot::draw(dir, plan, limits, records);
    match &plotted {
        Ok(paths) => {
            for path in paths {
                tracing::info!(plot = %path.display(), "sweep drawn");
            }
        }
        Err(e) => eprintln!("warning: no sweep plot: {e}"),
    }
    say!(
        "sweep: {passed}/{total} runs passed ({:.0} %, --min-pass {:.0} %: {}); {}",
        rate * 100.0,
        min_pass * 100.0,
        if meets { "met" } else { "NOT met" },
        dir.display()
    );
    Ok(meets)
}

/// The seeds as a person would type them: runs of consecutive seeds as ranges.
fn seed_text(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}..{}", seeds[i], seeds[j])
        } else {
            seeds[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
}

/// One row per run and check (a run without checks has one row): the grid point's
/// values, the seed, the run's and the check's result.
fn write_csv(
    path: &Path,
    plan: &Plan,
    records: &[RunRecord],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut out = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut header: Vec<String> = vec!["variant".into()];
    header.extend(plan.vary.iter().map(|v| v.key.clone()));
    header.extend(
        [
            "seed",
            "run_passed",
            "outcome",
            "sim_time_s",
            "check",
            "check_passed",
            "value",
            "limit",
            "run_dir",
        ]
        .map(str::to_owned),
    );
    out.write_record(&header)?;
    let number = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
    for run in records {
        let mut base: Vec<String> = vec![run.variant.to_string()];
        base.extend(
            plan.variants[run.variant]
                .assignments
                .iter()
                .map(|(_, v)| v.clone()),
        );
        base.extend([
            run.seed.to_string(),
            run.passed.to_string(),
            run.outcome.clone(),
            number(run.sim_time_s),
        ]);
        let rows: Vec<[String; 4]> = if run.checks.is_empty() {
            vec![Default::default()]
        } else {
            run.checks
                .iter()
                .map(|c| {
                    [
                        c.name.clone(),
                        c.passed.to_string(),
                        number(c.value),
                        c.limit.clone(),
                    ]
                })
                .collect()
        };
        for row in rows {
            let mut line = base.clone();
            line.extend(row);
            line.push(run.run_dir.clone());
            out.write_record(&line)?;
        }
    }
    out.flush()?;
    Ok(())
}
