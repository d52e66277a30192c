//! # runtime
//!
//! What every fleetlab process runs on. A process builds a [`ProcessContext`] from its
//! command line and environment; the context places its iceoryx2 node in the run's
//! namespace ([`RunNamespace`]: own prefix and root path, so parallel runs never see
//! each other), opens typed ports from `ipc-schema` specifications ([`ports`]), and
//! follows or drives the world's clock ([`clock`]). Every receive goes through the
//! fault layer ([`fault`]) on the receiving side of its link.

pub mod clock;
pub mod context;
pub mod error;
pub mod fault;
pub mod logging;
pub mod namespace;
pub mod network;
pub mod ports;

pub use context::{ProcessArgs, ProcessContext};
pub use error::RuntimeError;
pub use namespace::RunNamespace;

// The scenario validator's limits are the schema's (`scenario` has no IPC crate).
const _: () = assert!(scenario::MAX_NAME_LEN == ipc_schema::MAX_NAME_LEN);
const _: () = assert!(scenario::MAX_CLOUD_POINTS == ipc_schema::MAX_CLOUD_POINTS);
const _: () = assert!(scenario::MAX_PROCESSES == ipc_schema::services::MAX_PROCESSES);

/// The body of every lab process's `main`: starts logging, runs `run`, and turns its
/// outcome into the exit status the supervisor reads — 0 after a clean end (the
/// world's final tick, SIGINT or SIGTERM), 2 for bad input (`is_input_error`: the
/// scenario, the arguments), 1 for any other failure. Errors are logged.
pub fn process_main<E: std::fmt::Display>(
    args: &ProcessArgs,
    run: impl FnOnce() -> Result<clock::ClockExit, E>,
    is_input_error: impl Fn(&E) -> bool,
) -> std::process::ExitCode {
    if let Err(e) = logging::init(&args.run_dir, &args.name) {
        eprintln!("error: {e}");
        return std::process::ExitCode::from(2);
    }
    match run() {
        Ok(exit) => {
            tracing::info!(?exit, "{} stopped", args.name);
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            tracing::error!("{e}");
            std::process::ExitCode::from(if is_input_error(&e) { 2 } else { 1 })
        }
    }
}

/// Stable 64-bit id of a process name (FNV-1a), carried in every sample header.
pub fn source_id(process_name: &str) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    process_name.bytes().fold(OFFSET, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(PRIME)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn source_id_is_stable_fnv1a() {
        // Reference value of FNV-1a 64 for "a".
        assert_eq!(super::source_id("a"), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(super::source_id("drone-1"), super::source_id("drone-2"));
    }
}
