//! The runtime's errors. Each names what failed and on which service.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("invalid run id {run_id:?}: {reason}")]
    InvalidRunId {
        run_id: String,
        reason: &'static str,
    },

    #[error(
        "run id {run_id:?} is in use by {} (it holds {}): another run has this id",
        owner.map_or_else(|| "another process".to_owned(), |pid| format!("process {pid}")),
        path.display()
    )]
    RunIdInUse {
        run_id: String,
        owner: Option<u32>,
        path: PathBuf,
    },

    #[error("invalid process name {name:?}: {reason}")]
    InvalidProcessName { name: String, reason: &'static str },

    #[error(
        "schema mismatch on service {service:?}: this process speaks schema version {ours}, \
         the service was created with version {theirs}"
    )]
    SchemaMismatch {
        service: String,
        ours: u32,
        theirs: String,
    },

    #[error("cannot {action} on service {service:?}: {detail}")]
    Service {
        service: String,
        action: &'static str,
        detail: String,
    },

    #[error("iceoryx2 {action} failed: {detail}")]
    Iceoryx {
        action: &'static str,
        detail: String,
    },

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl RuntimeError {
    /// A failure of `action` on `service`.
    pub fn service(service: &str, action: &'static str, detail: impl std::fmt::Debug) -> Self {
        Self::Service {
            service: service.to_owned(),
            action,
            detail: format!("{detail:?}"),
        }
    }

    /// A failure of iceoryx2 outside any one service.
    pub fn iceoryx(action: &'static str, detail: impl std::fmt::Debug) -> Self {
        Self::Iceoryx {
            action,
            detail: format!("{detail:?}"),
        }
    }
}
