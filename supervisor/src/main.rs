//! `lab`: runs a fleetlab scenario. It starts the world and the other processes in
//! order, each ready before the next; supervises them with OTP-style restart policies,
//! backoff, restart intensity and liveness deadlines; stops everything in reverse
//! order; removes the run's shared memory; and leaves a run directory with logs,
//! `events.jsonl`, `summary.json` (checks and metrics) and plots.

/// `println!` that outlives a closed stdout (`lab run … | head`, a reader that went
/// away): `lab` goes on supervising and writing its run directory instead of
/// panicking on the broken pipe. Defined before the modules, which use it.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod checks;
mod child;
mod child_exits;
mod compare;
mod env;
mod events;
mod formation;
mod inject;
mod links;
mod live;
mod path_following;
mod plan;
mod plot;
mod policy;
mod replay;
mod run;
mod sweep;
mod tree_avoidance;
mod truth;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use scenario::Scenario;

#[derive(Parser)]
#[command(name = "lab", version, about = "Run fleetlab scenarios")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write its run directory.
    Run(run::RunArgs),
    /// Run a scenario over many seeds and a grid of varied values; report pass rates.
    Sweep(sweep::SweepArgs),
    /// Check a scenario file: every error with file, line, column and field.
    Check { scenario: PathBuf },
    /// Print the processes a scenario would start, in order, with their commands.
    List { scenario: PathBuf },
    /// Fire a fault in a running lab: kill, terminate or pause a process, cut or
    /// change links.
    Fault(live::FaultArgs),
    /// Remove the shared memory of runs whose supervisor is dead (killed), and say what.
    Clean,
    /// Replay one process of a recorded run against its recording; report the
    /// first place its outputs differ from the run's, or "identical".
    Replay(replay::ReplayArgs),
    /// Print a run's coordinates (run id and directory, iceoryx2 prefix, root path
    /// and config file) as `export` lines: `eval "$(lab env RUN)"`.
    Env {
        /// The run: its directory (with `run.json`) or its run id.
        run: String,
    },
}

/// Loads a scenario with every check `lab run` would make before starting anything,
/// including that each process's binary exists.
fn load(path: &std::path::Path) -> Result<Scenario, ExitCode> {
    Scenario::from_path_with(path, plan::preflight(path)).map_err(|errors| {
        eprintln!("{errors}");
        ExitCode::from(2)
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Fault(args) => live::fault(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Clean => run::clean(),
        Command::Replay(args) => replay::replay(args),
        Command::Env { run } => env::env(&run),
        Command::Check { scenario } => match load(&scenario) {
            Ok(loaded) => {
                say!(
                    "{}: ok ({} vehicles, {} processes, {} checks)",
                    scenario.display(),
                    loaded.vehicles.len(),
                    loaded.processes().len(),
                    loaded.checks.len()
                );
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Command::List { scenario } => match load(&scenario) {
            Ok(loaded) => {
                for launch in plan::plan(&loaded, &scenario, &plan::Overrides::default()) {
                    let s = &launch.process.supervision;
                    say!(
                        "{}: {}  [restart {:?}, ready in {} s, heartbeat {} s]",
                        launch.name(),
                        launch.command_line(),
                        s.restart,
                        s.ready_timeout_s,
                        s.heartbeat_deadline_s
                    );
                }
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
    }
}
