//! Tracing setup: every lab process logs to stderr and to `RUN_DIR/logs/NAME.log`;
//! iceoryx2's own log goes through `tracing` too (its `tracing` feature).

use std::fs::OpenOptions;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use tracing_subscriber::field::MakeExt;
use tracing_subscriber::fmt::format::{Writer, debug_fn};
use tracing_subscriber::{EnvFilter, fmt, layer::SubscriberExt, util::SubscriberInitExt};

/// Plain `name=value` fields. The file layer needs a field formatter of its own type:
/// layers with the same one share the formatted fields, and the terminal's colour
/// codes would end up in the file.
fn plain_fields() -> impl for<'w> fmt::FormatFields<'w> + Send + Sync + 'static {
    debug_fn(
        |writer: &mut Writer<'_>, field: &tracing::field::Field, value: &dyn std::fmt::Debug| {
            if field.name() == "message" {
                write!(writer, "{value:?}")
            } else {
                write!(writer, "{field}={value:?}")
            }
        },
    )
    .delimited(" ")
}

use crate::RuntimeError;

/// Path of a process's log file in a run directory.
pub fn log_path(run_dir: &Path, process: &str) -> PathBuf {
    run_dir.join("logs").join(format!("{process}.log"))
}

/// Installs the global subscriber. The filter comes from `RUST_LOG` (default `info`).
/// The log file is appended to, so restarts of a process share one file.
pub fn init(run_dir: &Path, process: &str) -> Result<(), RuntimeError> {
    let path = log_path(run_dir, process);
    let io_error = |source| RuntimeError::Io {
        path: path.clone(),
        source,
    };
    std::fs::create_dir_all(path.parent().expect("log path has a parent")).map_err(io_error)?;
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(io_error)?;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);
    // A second init in the same process (tests) keeps the first subscriber.
    let _ = tracing_subscriber::registry()
        .with(filter)
        .with(
            fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(std::io::stderr().is_terminal())
                .with_target(false),
        )
        .with(
            fmt::layer()
                .fmt_fields(plain_fields())
                .with_writer(Mutex::new(file))
                .with_ansi(false)
                .with_target(false),
        )
        .try_init();
    Ok(())
}
