//! Child processes: each in its own process group, killed with the supervisor
//! (parent-death signal), output captured to its log directory, reaped.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::plan::ProcessPlan;

/// Identity the supervisor gives a child (read by `runtime::ProcessArgs`).
pub struct Identity<'a> {
    pub run_id: &'a str,
    pub run_dir: &'a Path,
    pub seed: u64,
    pub incarnation: u32,
}

pub struct Child {
    pub name: String,
    process: std::process::Child,
    status: Option<ExitStatus>,
}

#[derive(Debug, thiserror::Error)]
#[error("cannot start {name} ({binary}): {source}")]
pub struct SpawnError {
    pub name: String,
    pub binary: String,
    pub source: std::io::Error,
}

impl Child {
    pub fn spawn(plan: &ProcessPlan, identity: &Identity) -> Result<Self, SpawnError> {
        let fail = |source| SpawnError {
            name: plan.name.clone(),
            binary: plan.binary.display().to_string(),
            source,
        };
        if !plan.binary.is_file() {
            return Err(fail(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "binary not found: build it with `cargo build --bins`",
            )));
        }
        let logs = identity.run_dir.join("logs");
        std::fs::create_dir_all(&logs).map_err(fail)?;
        let console =
            std::fs::File::create(logs.join(format!("{}.console.log", plan.name))).map_err(fail)?;
        let mut command = Command::new(&plan.binary);
        command
            .args(&plan.args)
            .env("FLEETLAB_RUN_ID", identity.run_id)
            .env("FLEETLAB_PROCESS", &plan.name)
            .env("FLEETLAB_RUN_DIR", identity.run_dir)
            .env("FLEETLAB_SEED", identity.seed.to_string())
            .env("FLEETLAB_INCARNATION", identity.incarnation.to_string())
            .stdin(Stdio::null())
            .stdout(console.try_clone().map_err(fail)?)
            .stderr(console)
            .process_group(0);
        // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            command.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let process = command.spawn().map_err(fail)?;
        Ok(Self {
            name: plan.name.clone(),
            process,
            status: None,
        })
    }

    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// The exit status once the child has exited (reaping it).
    pub fn poll(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.process.try_wait().ok().flatten();
        }
        self.status
    }

    /// Sends `signal` to the child's whole process group.
    pub fn signal_group(&self, signal: libc::c_int) {
        // SAFETY: kill(2) with a negative pid addresses the group the child leads.
        unsafe {
            libc::kill(-(self.pid() as libc::pid_t), signal);
        }
    }

    /// SIGTERM to the group, up to `grace` to exit, then SIGKILL; always reaps.
    pub fn stop(&mut self, grace: Duration) -> ExitStatus {
        if let Some(status) = self.poll() {
            return status;
        }
        self.signal_group(libc::SIGTERM);
        if let Some(status) = self.wait_for(grace) {
            return status;
        }
        self.signal_group(libc::SIGKILL);
        let status = self.process.wait().expect("waiting for a killed child");
        self.status = Some(status);
        status
    }

    /// Waits up to `timeout` for the child to exit on its own.
    pub fn wait_for(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.poll() {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            // Reaping has no wake-up to wait on without a SIGCHLD handler; a short
            // poll bounds the shutdown latency.
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// `"exited 0"`, `"exited 3"` or `"killed by signal 9"`.
pub fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited {code}"),
        (None, Some(signal)) => format!("killed by signal {signal}"),
        (None, None) => "ended".into(),
    }
}
