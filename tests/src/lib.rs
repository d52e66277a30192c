//! Harness for tests that run the real fleetlab binaries.
//!
//! Each [`TestRun`] has its own run id, hence its own iceoryx2 prefix and root path,
//! so tests run in parallel without seeing each other; dropping it kills what is
//! still running and removes the run's shared memory. The binaries are the ones
//! `cargo build --bins` put beside the test executable's `deps/` directory.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use iceoryx2::prelude::{CallbackProgression, WaitSet, WaitSetBuilder, ipc};
use ipc_schema::{ClockTick, Heartbeat, ProcessState, services};
use runtime::ports::{Subscriber, Wakeup};
use runtime::{ProcessContext, RunNamespace};

static RUN_COUNTER: AtomicU32 = AtomicU32::new(0);

/// The check of a run's `summary.json` whose name starts with `name_starts`;
/// panics with the summary if there is none.
pub fn check<'a>(summary: &'a serde_json::Value, name_starts: &str) -> &'a serde_json::Value {
    summary["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .find(|c| {
            c["name"]
                .as_str()
                .is_some_and(|n| n.starts_with(name_starts))
        })
        .unwrap_or_else(|| panic!("no check {name_starts:?} in {summary:#}"))
}

/// The workspace's root directory.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lives in the workspace")
        .to_owned()
}

/// A shipped scenario file.
pub fn scenario(name: &str) -> PathBuf {
    workspace_root().join("scenarios").join(name)
}

/// Path of a workspace binary, built by `cargo build --bins`.
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test-binary>  →  target/<profile>/<name>
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test executable inside target/<profile>/deps");
    let path = profile_dir.join(name);
    assert!(
        path.is_file(),
        "{} is missing: build the binaries first (`cargo build --bins`)",
        path.display()
    );
    path
}

/// Starts the process `lab … --external NAME` leaves to the user, as a person
/// would: reads `lab`'s output up to the `env K=V … BINARY ARGS` line it printed
/// and runs that line (quiet, no stdin).
pub fn start_external(lab_stdout: impl std::io::Read) -> Child {
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(lab_stdout).lines();
    let line = loop {
        let line = lines
            .next()
            .expect("lab printed no command")
            .expect("lab's output is text");
        if line.trim_start().starts_with("env ") {
            break line;
        }
    };
    let words: Vec<&str> = line.split_whitespace().skip(1).collect();
    let (assignments, command): (Vec<&str>, Vec<&str>) =
        words.iter().partition(|w| w.contains('='));
    let mut process = Command::new(command[0]);
    process
        .args(&command[1..])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    for assignment in assignments {
        let (key, value) = assignment.split_once('=').expect("K=V");
        process.env(key, value);
    }
    process.spawn().expect("the external process starts")
}

/// One isolated run: run id, run directory, spawned processes.
pub struct TestRun {
    pub namespace: RunNamespace,
    pub run_dir: PathBuf,
    children: Vec<(String, Child)>,
}

impl TestRun {
    /// A fresh run whose id names the test, the test process and a counter.
    pub fn new(test: &str) -> Self {
        let n = RUN_COUNTER.fetch_add(1, Ordering::Relaxed);
        let short: String = test
            .chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .take(20)
            .collect();
        let run_id = format!("t{}-{}-{n}", short, std::process::id());
        let namespace = RunNamespace::new(&run_id).expect("valid run id");
        let run_dir = std::env::temp_dir().join("fleetlab-tests").join(&run_id);
        let _ = std::fs::remove_dir_all(&run_dir);
        std::fs::create_dir_all(&run_dir).expect("create the run directory");
        Self {
            namespace,
            run_dir,
            children: Vec::new(),
        }
    }

    /// Joins the run from the test process itself, as the lab process `name` (a
    /// participant or an observer the test drives).
    pub fn join(&self, name: &str) -> runtime::ProcessContext {
        runtime::ProcessContext::new(&runtime::ProcessArgs {
            run_id: self.namespace.run_id().to_owned(),
            name: name.into(),
            run_dir: self.run_dir.clone(),
            seed: 0,
            incarnation: 0,
        })
        .expect("join the run")
    }

    /// Writes a scenario file into the run directory.
    pub fn write_scenario(&self, text: &str) -> PathBuf {
        let path = self.run_dir.join("scenario.toml");
        std::fs::write(&path, text).expect("write scenario");
        path
    }

    /// The command for a lab process of this run, with its identity in the environment.
    pub fn command(&self, binary_name: &str, process: &str, seed: u64) -> Command {
        let mut command = Command::new(binary(binary_name));
        command
            .env("FLEETLAB_RUN_ID", self.namespace.run_id())
            .env("FLEETLAB_PROCESS", process)
            .env("FLEETLAB_RUN_DIR", &self.run_dir)
            .env("FLEETLAB_SEED", seed.to_string())
            .env("FLEETLAB_INCARNATION", "0")
            .stdin(Stdio::null());
        command
    }

    /// `lab run SCENARIO` for this run: its run id, its run directory as `--out`, quiet.
    pub fn lab_run(&self, scenario: &Path) -> Command {
        let mut command = Command::new(binary("lab"));
        command
            .arg("run")
            .arg(scenario)
            .args(["--quiet", "--run-id", self.namespace.run_id()])
            .arg("--out")
            .arg(self.lab_dir())
            .stdin(Stdio::null());
        command
    }

    /// The run directory `lab` writes (inside the test's own).
    pub fn lab_dir(&self) -> PathBuf {
        self.run_dir.join("lab")
    }

    /// The supervisor's `events.jsonl`, one JSON value per event.
    pub fn lab_events(&self) -> Vec<serde_json::Value> {
        std::fs::read_to_string(self.lab_dir().join("events.jsonl"))
            .unwrap_or_default()
            .lines()
            .map(|line| serde_json::from_str(line).expect("an event is JSON"))
            .collect()
    }

    /// Runs `lab` on `scenario` to its end and returns its `summary.json`; panics
    /// with lab's console unless it exits with status 0.
    pub fn lab_run_passing(&mut self, scenario: &Path) -> serde_json::Value {
        self.spawn("lab", self.lab_run(scenario));
        let status = self.wait("lab");
        assert!(status.success(), "{}", self.console("lab"));
        self.lab_summary()
    }

    /// The world's final state of the `lab` run (`world/final_state.json`).
    pub fn lab_final_state(&self) -> serde_json::Value {
        let path = self.lab_dir().join("world").join("final_state.json");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        serde_json::from_str(&text).expect("final state is JSON")
    }

    /// The supervisor's `summary.json`.
    pub fn lab_summary(&self) -> serde_json::Value {
        let path = self.lab_dir().join("summary.json");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        serde_json::from_str(&text).expect("summary is JSON")
    }

    /// Starts a process of this run; the run owns it from now on.
    pub fn spawn(&mut self, process: &str, mut command: Command) {
        let log = std::fs::File::create(self.run_dir.join(format!("{process}.console.log")))
            .expect("console log");
        command
            .stdout(log.try_clone().expect("clone log"))
            .stderr(log);
        let child = command.spawn().expect("spawn lab process");
        self.children.push((process.to_owned(), child));
    }

    /// Waits for a process to exit on its own (the test runner's timeout bounds it).
    /// With several processes of that name, the first one started.
    pub fn wait(&mut self, process: &str) -> ExitStatus {
        self.child(process).wait().expect("wait for child")
    }

    /// Like [`TestRun::wait`], for the process of that name started last.
    pub fn wait_last(&mut self, process: &str) -> ExitStatus {
        self.children
            .iter_mut()
            .rev()
            .find(|(name, _)| name == process)
            .unwrap_or_else(|| panic!("no process {process} in this run"))
            .1
            .wait()
            .expect("wait for child")
    }

    /// Sends `signal` to a process.
    pub fn signal(&mut self, process: &str, signal: i32) {
        let pid = self.child(process).id() as i32;
        // SAFETY: kill(2) on a child this run spawned and has not reaped.
        unsafe {
            libc::kill(pid, signal);
        }
    }

    fn child(&mut self, process: &str) -> &mut Child {
        &mut self
            .children
            .iter_mut()
            .find(|(name, _)| name == process)
            .unwrap_or_else(|| panic!("no process {process} in this run"))
            .1
    }

    /// A process's console output, for assertion messages.
    pub fn console(&self, process: &str) -> String {
        std::fs::read_to_string(self.run_dir.join(format!("{process}.console.log")))
            .unwrap_or_default()
    }

    /// The world's final state record (of a run started without `lab`).
    pub fn final_state(&self) -> serde_json::Value {
        let path = self.run_dir.join("world").join("final_state.json");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}\nworld console:\n{}",
                path.display(),
                self.console("world")
            )
        });
        serde_json::from_str(&text).expect("final state is JSON")
    }

    /// The world's ground-truth trajectory of `vehicle`: `(t_s, [x, y, z])` per tick.
    pub fn trajectory(&self, vehicle: &str) -> Vec<(f64, [f64; 3])> {
        let path = self.run_dir.join("world").join("truth.csv");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
        let (t, v, x, y, z) = (col("t_s"), col("vehicle"), col("x"), col("y"), col("z"));
        lines
            .map(|line| line.split(',').collect::<Vec<_>>())
            .filter(|fields| fields[v] == vehicle)
            .map(|f| {
                let num = |i: usize| f[i].parse::<f64>().expect("number");
                (num(t), [num(x), num(y), num(z)])
            })
            .collect()
    }

    /// Kills what is still running, reaps it and removes the run's shared memory;
    /// returns the files that were left behind before the removal.
    pub fn shutdown(&mut self) -> Vec<PathBuf> {
        for (_, child) in &mut self.children {
            if child.try_wait().ok().flatten().is_none() {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        self.children.clear();
        let left = self.namespace.leftover_files();
        self.namespace
            .remove_resources()
            .expect("remove run resources");
        // A `lab` killed here leaves its run id's lock file.
        let _ = std::fs::remove_file(self.namespace.lock_path());
        left
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        self.shutdown();
        // Keep the run directory of a failing test for inspection, and of every test
        // with FLEETLAB_KEEP_RUNS set.
        if !std::thread::panicking() && std::env::var_os("FLEETLAB_KEEP_RUNS").is_none() {
            let _ = std::fs::remove_dir_all(&self.run_dir);
        }
    }
}

/// The test's view of a running lab: which processes report ready (with their pids)
/// and how far the clock has gone. It is neither a participant nor supervised.
pub struct Observer {
    ctx: ProcessContext,
    heartbeats: Subscriber<Heartbeat>,
    clock: Subscriber<ClockTick>,
    wakeup: Wakeup,
    waitset: WaitSet<ipc::Service>,
    /// The pid of the latest ready beat of each process.
    pub ready: BTreeMap<String, u32>,
    /// The newest tick seen.
    pub tick: Option<u64>,
}

impl Observer {
    pub fn new(run: &TestRun) -> Self {
        let ctx = run.join("observer");
        let spec = services::heartbeat();
        Self {
            heartbeats: Subscriber::new(&ctx, &spec).expect("heartbeat subscriber"),
            clock: Subscriber::new(&ctx, &services::clock()).expect("clock subscriber"),
            wakeup: Wakeup::new(&ctx, &spec).expect("heartbeat wakeup"),
            waitset: WaitSetBuilder::new()
                .create::<ipc::Service>()
                .expect("waitset"),
            ctx,
            ready: BTreeMap::new(),
            tick: None,
        }
    }

    /// Waits for the next heartbeat (or 100 ms) and takes in what arrived.
    fn pump(&mut self) {
        {
            let _guard = self
                .waitset
                .attach_notification(self.wakeup.listener())
                .expect("attach");
            self.waitset
                .wait_and_process_once_with_timeout(
                    |_| CallbackProgression::Continue,
                    Duration::from_millis(100),
                )
                .expect("wait");
        }
        self.wakeup.clear().expect("clear");
        while let Some(beat) = self.heartbeats.receive(&self.ctx, 0).expect("heartbeats") {
            if beat.state == ProcessState::Ready {
                self.ready
                    .insert(beat.process.as_str().to_owned(), beat.pid);
            }
        }
        if let Some(tick) = self.clock.latest(&self.ctx, 0).expect("clock") {
            self.tick = Some(tick.tick);
        }
    }

    /// Waits until `process` beats ready from a pid other than `not_pid`; returns it.
    pub fn await_ready(&mut self, process: &str, not_pid: Option<u32>) -> u32 {
        loop {
            if let Some(&pid) = self.ready.get(process)
                && Some(pid) != not_pid
            {
                return pid;
            }
            self.pump();
        }
    }

    /// Waits until the world's clock has passed `tick`.
    pub fn await_tick(&mut self, tick: u64) {
        while self.tick.is_none_or(|t| t <= tick) {
            self.pump();
        }
    }

    /// The newest tick, waiting for the first one.
    pub fn current_tick(&mut self) -> u64 {
        while self.tick.is_none() {
            self.pump();
        }
        self.tick.expect("a tick")
    }
}
