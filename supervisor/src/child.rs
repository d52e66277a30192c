//! Child processes: each in its own process group, killed with the supervisor
//! (parent-death signal), output captured to its log directory, reaped.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::plan::Launch;

/// Identity the supervisor gives a child (read by `runtime::ProcessArgs`).
pub struct Identity<'a> {
    pub run_id: &'a str,
    pub run_dir: &'a Path,
    pub seed: u64,
}

/// The debuggers `--debug` can start a process under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Debugger {
    Gdb,
    Lldb,
    Rr,
}

impl Debugger {
    /// The debugger's command line that runs `launch` at once.
    fn wrap(self, launch: &Launch) -> (String, Vec<String>) {
        let program = launch.binary.display().to_string();
        let mut args: Vec<String> = match self {
            Self::Gdb => vec![
                "-q".into(),
                "-ex".into(),
                "run".into(),
                "--args".into(),
                program,
            ],
            Self::Lldb => vec!["-o".into(), "run".into(), "--".into(), program],
            Self::Rr => vec!["record".into(), program],
        };
        args.extend(launch.args.iter().cloned());
        let debugger = match self {
            Self::Gdb => "gdb",
            Self::Lldb => "lldb",
            Self::Rr => "rr",
        };
        (debugger.into(), args)
    }
}

/// The environment that makes a process a member of the run.
pub fn environment(
    launch: &Launch,
    identity: &Identity,
    incarnation: u32,
    fault_env: &[(String, String)],
) -> Vec<(String, String)> {
    let mut env = vec![
        ("FLEETLAB_RUN_ID".to_owned(), identity.run_id.to_owned()),
        ("FLEETLAB_PROCESS".to_owned(), launch.name().to_owned()),
        (
            "FLEETLAB_RUN_DIR".to_owned(),
            identity.run_dir.display().to_string(),
        ),
        ("FLEETLAB_SEED".to_owned(), identity.seed.to_string()),
        ("FLEETLAB_INCARNATION".to_owned(), incarnation.to_string()),
    ];
    env.extend(launch.process.env.iter().cloned());
    env.extend(fault_env.iter().cloned());
    env
}

/// What `--external` prints: the command and environment that make a process the
/// user starts (under a debugger, from an IDE) a member of the run.
pub fn external_instructions(
    launch: &Launch,
    identity: &Identity,
    incarnation: u32,
    fault_env: &[(String, String)],
) -> String {
    let env: Vec<String> = environment(launch, identity, incarnation, fault_env)
        .into_iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    format!(
        "lab: {} is external; start it yourself (under a debugger, from an IDE) with:\n  env {} {}",
        launch.name(),
        env.join(" "),
        launch.command_line()
    )
}

pub struct Child {
    process: std::process::Child,
    status: Option<ExitStatus>,
    /// Whether it leads its own process group (not when it runs under a debugger,
    /// which needs the terminal's).
    own_group: bool,
}

#[derive(Debug, thiserror::Error)]
#[error("cannot start {name} ({binary}): {source}")]
pub struct SpawnError {
    pub name: String,
    pub binary: String,
    pub source: std::io::Error,
}

impl Child {
    /// Starts `launch` with its output in `RUN_DIR/logs/NAME.console.log`, or, with a
    /// debugger, on the supervisor's terminal.
    pub fn spawn(
        launch: &Launch,
        identity: &Identity,
        incarnation: u32,
        fault_env: &[(String, String)],
        debugger: Option<Debugger>,
    ) -> Result<Self, SpawnError> {
        let fail = |source| SpawnError {
            name: launch.name().to_owned(),
            binary: launch.binary.display().to_string(),
            source,
        };
        if !launch.binary.is_file() {
            return Err(fail(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "binary not found: build it with `cargo build --bins`",
            )));
        }
        let mut command = match debugger {
            Some(debugger) => {
                let (program, args) = debugger.wrap(launch);
                let mut command = Command::new(program);
                command.args(args);
                command
            }
            None => {
                let logs = identity.run_dir.join("logs");
                std::fs::create_dir_all(&logs).map_err(fail)?;
                let console = std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(logs.join(format!("{}.console.log", launch.name())))
                    .map_err(fail)?;
                let mut command = Command::new(&launch.binary);
                command
                    .args(&launch.args)
                    .stdin(Stdio::null())
                    .stdout(console.try_clone().map_err(fail)?)
                    .stderr(console)
                    .process_group(0);
                command
            }
        };
        command.envs(environment(launch, identity, incarnation, fault_env));
        let supervisor = std::process::id();
        // SAFETY: prctl and getppid are async-signal-safe; nothing else runs between
        // fork and exec.
        unsafe {
            command.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The supervisor died before the signal was armed: no orphan.
                if libc::getppid() as u32 != supervisor {
                    return Err(std::io::Error::other("the supervisor is gone"));
                }
                Ok(())
            });
        }
        let process = command.spawn().map_err(fail)?;
        Ok(Self {
            process,
            status: None,
            own_group: debugger.is_none(),
        })
    }

    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// Whether the child is stopped (SIGSTOP, job control, a debugger's stop): not
    /// hung, so not to be killed for its silence. From `/proc/PID/stat`'s state.
    pub fn is_stopped(&self) -> bool {
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{}/stat", self.pid())) else {
            return false;
        };
        // The state follows the command name, which may itself hold ") ".
        let state = stat
            .rsplit_once(") ")
            .and_then(|(_, rest)| rest.chars().next());
        matches!(state, Some('T' | 't'))
    }

    /// Waits for the child to exit (reaping it).
    pub fn wait(&mut self) -> std::io::Result<ExitStatus> {
        let status = self.process.wait()?;
        self.status = Some(status);
        Ok(status)
    }

    /// The exit status once the child has exited (reaping it).
    pub fn poll(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.process.try_wait().ok().flatten();
        }
        self.status
    }

    /// Sends `signal` to the child's whole process group (or to the child alone when
    /// it shares the supervisor's group).
    pub fn signal(&self, signal: libc::c_int) {
        let pid = self.pid() as libc::pid_t;
        let target = if self.own_group { -pid } else { pid };
        // SAFETY: kill(2) on a child (or the group it leads) this supervisor has not
        // reaped, so the pid cannot have been reused.
        unsafe {
            libc::kill(target, signal);
        }
    }

    /// SIGTERM, up to `grace` to exit, then SIGKILL; always reaps.
    pub fn stop(&mut self, grace: Duration, give_up: impl Fn() -> bool) -> ExitStatus {
        if let Some(status) = self.poll() {
            return status;
        }
        self.signal(libc::SIGTERM);
        if let Some(status) = self.wait_for(grace, give_up) {
            return status;
        }
        self.kill()
    }

    /// Waits until a child sent SIGSTOP has stopped (or exited), leaving its state
    /// to be reaped as usual.
    pub fn await_stopped(&self) {
        // SAFETY: waitid(2) with WNOWAIT on this unreaped child only reads its state.
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            libc::waitid(
                libc::P_PID,
                self.pid() as libc::id_t,
                &mut info,
                libc::WSTOPPED | libc::WEXITED | libc::WNOWAIT,
            );
        }
    }

    /// SIGKILL and reap.
    pub fn kill(&mut self) -> ExitStatus {
        if let Some(status) = self.poll() {
            return status;
        }
        self.signal(libc::SIGKILL);
        let status = self.process.wait().expect("waiting for a killed child");
        self.status = Some(status);
        status
    }

    /// Waits up to `timeout` for the child to exit on its own; stops waiting early when
    /// `give_up` says so (a second Ctrl-C).
    pub fn wait_for(
        &mut self,
        timeout: Duration,
        give_up: impl Fn() -> bool,
    ) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.poll() {
                return Some(status);
            }
            if Instant::now() >= deadline || give_up() {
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
