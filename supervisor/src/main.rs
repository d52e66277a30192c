//! `lab`: runs a fleetlab scenario. It starts the world and the vehicles' onboard
//! processes in order, waits for each to be ready, lets the scenario run to its end
//! (or Ctrl-C), stops everything in reverse order, removes the run's shared memory and
//! leaves a run directory with logs, `events.jsonl` and `summary.json`.

mod child;
mod events;
mod plan;
mod plot;
mod run;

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
    /// Check a scenario file: every error with file, line, column and field.
    Check { scenario: PathBuf },
    /// Print the processes a scenario would start, in order, with their commands.
    List { scenario: PathBuf },
}

fn load(path: &std::path::Path) -> Result<Scenario, ExitCode> {
    Scenario::from_path(path).map_err(|errors| {
        eprintln!("{errors}");
        ExitCode::from(2)
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Check { scenario } => match load(&scenario) {
            Ok(loaded) => {
                println!(
                    "{}: ok ({} vehicles)",
                    scenario.display(),
                    loaded.vehicles.len()
                );
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Command::List { scenario } => {
            let loaded = match load(&scenario) {
                Ok(loaded) => loaded,
                Err(code) => return code,
            };
            match plan::plan(&loaded, &scenario, &plan::Overrides::default()) {
                Ok(processes) => {
                    for process in processes {
                        println!("{}: {}", process.name, process.command_line());
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
    }
}
