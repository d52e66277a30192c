//! Transport benchmarks of issue 7 (items 1, 2 and 5): fleetlab's runtime against raw
//! iceoryx2 and a serialized transport, between processes, event-driven.
//!
//! ```sh
//! cargo bench -p fleetlab-tests --bench transport                 # everything
//! cargo bench -p fleetlab-tests --bench transport -- latency      # item 1 only
//! cargo bench -p fleetlab-tests --bench transport -- fanout recovery --quick
//! ```
//!
//! Prints Markdown tables and writes them as JSON to `target/bench/transport.json`.
//! Child processes are this executable again, started with `--child`.

#[path = "../common/mod.rs"]
mod common;
mod paths;
mod recovery;
mod spec;

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, ExitCode, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use runtime::RunNamespace;
use serde_json::{Value, json};

use common::{Summary, now_ns, print_table, us};
use spec::{ChildSpec, Path, Payload, Role};

pub const CHILD_FLAG: &str = "--child";
/// Publishing period of items 1 and 2: 100 Hz, the mocap rate of the scenarios.
const PERIOD_US: u64 = 10_000;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some(CHILD_FLAG) {
        return child_main(&args[1..]);
    }
    // `cargo bench` passes `--bench`; other flags of libtest are ignored too.
    let quick = args.iter().any(|a| a == "--quick");
    let selected: Vec<&str> = args
        .iter()
        .filter(|a| !a.starts_with("--"))
        .map(String::as_str)
        .collect();
    let wanted = |name: &str| selected.is_empty() || selected.contains(&name);
    let started = now_ns();
    let mut bench = Bench {
        quick,
        cases: 0,
        pid: std::process::id(),
    };
    let mut out = json!({
        "bench": "transport",
        "machine": common::machine(),
        "quick": quick,
    });
    let mut failed = false;
    let mut section = |name: &str, result: Result<Value, Box<dyn std::error::Error>>| match result {
        Ok(value) => out[name] = value,
        Err(e) => {
            eprintln!("transport bench: {name}: {e}");
            out[name] = json!({ "error": e.to_string() });
            failed = true;
        }
    };
    if wanted("latency") {
        section("latency", bench.latency());
    }
    if wanted("fanout") {
        section("fanout", bench.fanout());
    }
    if wanted("recovery") {
        let run_id = bench.run_id("recovery");
        section(
            "recovery",
            recovery::run(&run_id, if quick { 20 } else { 30 }),
        );
    }
    out["wall_s"] = json!((now_ns() - started) as f64 / 1e9);
    let path = common::write_json("transport", &out);
    println!("\nJSON: {}", path.display());
    let leftover: Vec<String> = std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("fl_b{}-", bench.pid)))
        .collect();
    if !leftover.is_empty() {
        eprintln!("transport bench: shared memory left behind: {leftover:?}");
        failed = true;
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

fn child_main(args: &[String]) -> ExitCode {
    let spec = match ChildSpec::from_args(args) {
        Ok(spec) => spec,
        Err(e) => {
            eprintln!("bench child: {e}");
            return ExitCode::from(2);
        }
    };
    let result = match spec.role {
        Role::Publisher => paths::publish(&spec).and_then(|report| {
            let mut out = std::io::stdout().lock();
            writeln!(out, "{}", serde_json::to_string(&report)?)?;
            out.flush()?;
            drop(out);
            // Stay alive (and keep the service's memory) until the bench is done.
            std::io::copy(&mut std::io::stdin(), &mut std::io::sink())?;
            Ok(())
        }),
        Role::Subscriber => paths::subscribe(&spec, || {
            println!("ready");
            let _ = std::io::stdout().flush();
        })
        .and_then(|report| {
            println!("{}", serde_json::to_string(&report)?);
            Ok(())
        }),
        Role::RecoveryPublisher => recovery::child(&spec),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench child {} ({:?}): {e}", spec.name, spec.role);
            ExitCode::FAILURE
        }
    }
}

/// A child process and the lines of its stdout, read on a thread.
struct Proc {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
}

impl Proc {
    fn spawn(spec: &ChildSpec) -> Result<Self, Box<dyn std::error::Error>> {
        let mut child = Command::new(std::env::current_exe()?)
            .arg(CHILD_FLAG)
            .args(spec.to_args())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()?;
        let stdout = child.stdout.take().ok_or("no stdout")?;
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(Self {
            stdin: child.stdin.take(),
            child,
            lines,
        })
    }

    fn line(&self, what: &str, timeout: Duration) -> Result<String, Box<dyn std::error::Error>> {
        self.lines
            .recv_timeout(timeout)
            .map_err(|e| format!("child {}: no {what} ({e})", self.child.id()).into())
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        drop(self.stdin.take());
        if self.child.try_wait().ok().flatten().is_none() {
            // Give it a moment to leave on its own (stdin closed), then kill it.
            for _ in 0..100 {
                if self.child.try_wait().ok().flatten().is_some() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// One measured configuration.
#[derive(Clone, Copy)]
struct Case {
    path: Path,
    payload: Payload,
    subscribers: usize,
    /// Samples sent, of which the first `warmup` are not counted.
    count: u64,
    warmup: u64,
    interval_us: u64,
}

/// What one or more runs of a case measured, pooled.
#[derive(Default)]
struct Pooled {
    /// Every delivery after the warm-up, over every subscriber.
    latency: Vec<u64>,
    /// Per sample, the latency of the last subscriber to get it.
    slowest: Vec<u64>,
    delivered: u64,
    expected: u64,
    corrupt: u64,
    sent: u64,
    subscribers: u64,
    pub_cpu_ns: u64,
    sub_cpu_ns: u64,
    wall_ns: u64,
    prepare: Vec<u64>,
    send: Vec<u64>,
}

impl Pooled {
    fn add(&mut self, other: Pooled) {
        self.latency.extend(other.latency);
        self.slowest.extend(other.slowest);
        self.delivered += other.delivered;
        self.expected += other.expected;
        self.corrupt += other.corrupt;
        self.sent += other.sent;
        self.subscribers = other.subscribers;
        self.pub_cpu_ns += other.pub_cpu_ns;
        self.sub_cpu_ns += other.sub_cpu_ns;
        self.wall_ns += other.wall_ns;
        self.prepare.extend(other.prepare);
        self.send.extend(other.send);
    }

    fn summary(&self) -> Measured {
        let sent = self.sent.max(1) as f64;
        Measured {
            latency: Summary::of(&self.latency),
            slowest: Summary::of(&self.slowest),
            delivered: self.delivered,
            expected: self.expected,
            corrupt: self.corrupt,
            pub_cpu_per_sample: self.pub_cpu_ns as f64 / sent,
            sub_cpu_per_sample: self.sub_cpu_ns as f64 / (sent * self.subscribers.max(1) as f64),
            cores: (self.pub_cpu_ns + self.sub_cpu_ns) as f64 / self.wall_ns.max(1) as f64,
            prepare: Summary::of(&self.prepare),
            send: Summary::of(&self.send),
        }
    }
}

/// A case's figures.
struct Measured {
    latency: Summary,
    slowest: Summary,
    delivered: u64,
    expected: u64,
    corrupt: u64,
    /// CPU per sample (ns): publisher, mean subscriber.
    pub_cpu_per_sample: f64,
    sub_cpu_per_sample: f64,
    /// CPU of all processes over the streaming wall time, in cores.
    cores: f64,
    prepare: Summary,
    send: Summary,
}

impl Measured {
    fn json(&self) -> Value {
        json!({
            "latency": self.latency,
            "slowest_subscriber": self.slowest,
            "delivered": self.delivered,
            "expected": self.expected,
            "corrupt": self.corrupt,
            "publisher_prepare": self.prepare,
            "publisher_send": self.send,
            "publisher_cpu_ns_per_sample": self.pub_cpu_per_sample,
            "subscriber_cpu_ns_per_sample": self.sub_cpu_per_sample,
            "cpu_cores": self.cores,
        })
    }
}

struct Bench {
    quick: bool,
    cases: usize,
    pid: u32,
}

impl Bench {
    fn run_id(&mut self, what: &str) -> String {
        self.cases += 1;
        format!("b{}-{}-{what}", self.pid, self.cases)
    }

    /// Rounds per case and samples per round (after a 10-sample warm-up). Paths are
    /// interleaved round by round, so a change of the machine's load (it is shared)
    /// falls on every path alike.
    fn rounds(&self) -> (usize, u64) {
        if self.quick { (2, 40) } else { (8, 60) }
    }

    /// Runs one case in its own run namespace, then removes its shared memory.
    fn measure(&mut self, case: Case) -> Result<Pooled, Box<dyn std::error::Error>> {
        let run_id = self.run_id(case.path.name());
        let namespace = RunNamespace::new(&run_id)?;
        let run_dir = std::env::temp_dir().join("fleetlab-bench").join(&run_id);
        std::fs::create_dir_all(&run_dir)?;
        let result = run_case(case, &run_id, &run_dir);
        namespace.remove_resources()?;
        let _ = std::fs::remove_dir_all(&run_dir);
        result
    }

    /// Runs `paths` × rounds of `case`, interleaved; pooled per path.
    fn interleaved(
        &mut self,
        case: Case,
        paths: &[Path],
    ) -> Result<Vec<Measured>, Box<dyn std::error::Error>> {
        let (rounds, per_round) = self.rounds();
        let mut pooled: Vec<Pooled> = paths.iter().map(|_| Pooled::default()).collect();
        for round in 0..rounds {
            for k in 0..paths.len() {
                // Rotate the order too: no path always runs first.
                let which = (k + round) % paths.len();
                let run = Case {
                    path: paths[which],
                    count: WARMUP + per_round,
                    warmup: WARMUP,
                    ..case
                };
                pooled[which].add(self.measure(run)?);
            }
        }
        Ok(pooled.iter().map(Pooled::summary).collect())
    }

    /// Item 1: one-way latency per payload size, three transports.
    fn latency(&mut self) -> Result<Value, Box<dyn std::error::Error>> {
        // Every size at the mocap rate of the scenarios (100 Hz), so that latency
        // depends on the size only; the period leaves the slowest path (serialized
        // 250 k points, ~8 ms per cloud) idle between samples, so nothing queues.
        let sizes = [
            Payload::Pose,
            Payload::Cloud(1_000),
            Payload::Cloud(25_000),
            Payload::Cloud(100_000),
            Payload::Cloud(250_000),
        ];
        let mut rows = Vec::new();
        let mut results = Vec::new();
        for payload in sizes {
            let case = Case {
                path: Path::Fleetlab,
                payload,
                subscribers: 1,
                count: 0,
                warmup: 0,
                interval_us: PERIOD_US,
            };
            let by_path = self.interleaved(case, &Path::ALL)?;
            let [fleetlab, raw, serialized] = &by_path[..] else {
                unreachable!()
            };
            let ratio = |a: u64, b: u64| a as f64 / b.max(1) as f64;
            let cells = |m: &Measured| {
                format!(
                    "{} / {} / {}",
                    us(m.latency.p50_ns),
                    us(m.latency.p90_ns),
                    us(m.latency.p99_ns)
                )
            };
            rows.push(vec![
                payload.name(),
                human_bytes(payload.bytes()),
                cells(fleetlab),
                cells(raw),
                cells(serialized),
                format!(
                    "{:.2} / {:.2} / {:.2}",
                    ratio(fleetlab.latency.p50_ns, raw.latency.p50_ns),
                    ratio(fleetlab.latency.p90_ns, raw.latency.p90_ns),
                    ratio(fleetlab.latency.p99_ns, raw.latency.p99_ns)
                ),
                format!(
                    "{:.1} / {:.1}",
                    ratio(serialized.latency.p50_ns, fleetlab.latency.p50_ns),
                    ratio(serialized.latency.p99_ns, fleetlab.latency.p99_ns)
                ),
                format!(
                    "{} / {}",
                    us(fleetlab.prepare.p50_ns),
                    us(raw.prepare.p50_ns)
                ),
            ]);
            results.push(json!({
                "payload": payload.name(),
                "bytes": payload.bytes(),
                "period_us": PERIOD_US,
                "fleetlab": fleetlab.json(),
                "raw": raw.json(),
                "serialized": serialized.json(),
                "fleetlab_over_raw": {
                    "p50": ratio(fleetlab.latency.p50_ns, raw.latency.p50_ns),
                    "p90": ratio(fleetlab.latency.p90_ns, raw.latency.p90_ns),
                    "p99": ratio(fleetlab.latency.p99_ns, raw.latency.p99_ns),
                },
                "serialized_over_fleetlab": {
                    "p50": ratio(serialized.latency.p50_ns, fleetlab.latency.p50_ns),
                    "p90": ratio(serialized.latency.p90_ns, fleetlab.latency.p90_ns),
                    "p99": ratio(serialized.latency.p99_ns, fleetlab.latency.p99_ns),
                },
            }));
            for (path, m) in Path::ALL.iter().zip(&by_path) {
                if m.delivered < m.expected || m.corrupt > 0 {
                    eprintln!(
                        "note: {} {}: {} of {} delivered, {} corrupt",
                        path.name(),
                        payload.name(),
                        m.delivered,
                        m.expected,
                        m.corrupt
                    );
                }
            }
        }
        print_table(
            "1. One-way latency, publisher → subscriber process, event-driven, 100 Hz (µs: p50 / p90 / p99)",
            &[
                "payload",
                "size",
                "fleetlab",
                "raw iceoryx2",
                "bincode + UDS",
                "fleetlab/raw",
                "serialized/fleetlab p50 / p99",
                "loan+fill p50 fleetlab / raw",
            ],
            &rows,
        );
        Ok(json!({ "period_us": PERIOD_US, "sizes": results }))
    }

    /// Item 2: one pose publisher, 1, 8, 32 subscriber processes.
    fn fanout(&mut self) -> Result<Value, Box<dyn std::error::Error>> {
        let mut rows = Vec::new();
        let mut results = Vec::new();
        for subscribers in [1, 8, 32] {
            let case = Case {
                path: Path::Fleetlab,
                payload: Payload::Pose,
                subscribers,
                count: 0,
                warmup: 0,
                interval_us: PERIOD_US,
            };
            let paths = [Path::Fleetlab, Path::Raw];
            for (path, m) in paths.iter().zip(self.interleaved(case, &paths)?) {
                rows.push(vec![
                    subscribers.to_string(),
                    path.name().to_owned(),
                    us(m.latency.p50_ns),
                    us(m.latency.p99_ns),
                    us(m.slowest.p50_ns),
                    us(m.slowest.p99_ns),
                    format!("{:.1}", m.pub_cpu_per_sample / 1e3),
                    format!("{:.1}", m.sub_cpu_per_sample / 1e3),
                    format!("{:.1} %", m.cores * 100.0),
                    format!("{}/{}", m.delivered, m.expected),
                ]);
                let mut entry = m.json();
                entry["subscribers"] = json!(subscribers);
                entry["path"] = json!(path.name());
                entry["rate_hz"] = json!(1e6 / PERIOD_US as f64);
                results.push(entry);
            }
        }
        print_table(
            "2. Fan-out: one pose publisher at 100 Hz → N subscriber processes (latency µs; CPU µs per sample)",
            &[
                "N",
                "path",
                "p50",
                "p99",
                "slowest sub p50",
                "slowest sub p99",
                "pub CPU",
                "sub CPU (each)",
                "CPU all procs (of 1 core)",
                "delivered",
            ],
            &rows,
        );
        Ok(json!({ "cases": results }))
    }
}

/// Samples at the start of every run that are not counted.
const WARMUP: u64 = 10;

fn human_bytes(bytes: usize) -> String {
    match bytes {
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.0} KiB", b as f64 / (1 << 10) as f64),
        b => format!("{b} B"),
    }
}

fn run_case(
    case: Case,
    run_id: &str,
    run_dir: &std::path::Path,
) -> Result<Pooled, Box<dyn std::error::Error>> {
    let spec = |role, name: String| ChildSpec {
        role,
        path: case.path,
        payload: case.payload,
        count: case.count,
        interval_us: case.interval_us,
        run_id: run_id.to_owned(),
        name,
        run_dir: run_dir.to_owned(),
        incarnation: 0,
    };
    let mut subscribers = Vec::new();
    for k in 0..case.subscribers {
        subscribers.push(Proc::spawn(&spec(Role::Subscriber, format!("sub-{k}")))?);
    }
    for sub in &subscribers {
        let line = sub.line("ready", Duration::from_secs(30))?;
        if line != "ready" {
            return Err(format!("subscriber said {line:?}").into());
        }
    }
    // The world publishes the lab's sensor streams: the fault layer treats its
    // samples as sent before the tick (never set aside).
    let publisher = Proc::spawn(&spec(Role::Publisher, runtime::fault::WORLD.into()))?;
    let stream_s = case.count * case.interval_us / 1_000_000 + 60;
    let mut reports = Vec::new();
    for sub in &subscribers {
        let line = sub.line("report", Duration::from_secs(stream_s))?;
        reports.push(serde_json::from_str::<Value>(&line)?);
    }
    let pub_report: Value =
        serde_json::from_str(&publisher.line("report", Duration::from_secs(10))?)?;
    drop(publisher);
    drop(subscribers);

    let numbers = |v: &Value| -> Vec<u64> {
        v.as_array()
            .map(|a| a.iter().filter_map(Value::as_u64).collect())
            .unwrap_or_default()
    };
    let after_warmup =
        |v: &Value| -> Vec<u64> { numbers(v).into_iter().skip(case.warmup as usize).collect() };
    let mut pooled = Pooled {
        subscribers: case.subscribers as u64,
        expected: (case.count - case.warmup) * case.subscribers as u64,
        sent: pub_report["sent"].as_u64().unwrap_or(0),
        pub_cpu_ns: pub_report["cpu_ns"].as_u64().unwrap_or(0),
        wall_ns: pub_report["wall_ns"].as_u64().unwrap_or(0),
        prepare: after_warmup(&pub_report["prepare_ns"]),
        send: after_warmup(&pub_report["send_ns"]),
        ..Pooled::default()
    };
    let mut slowest = vec![0u64; case.count as usize];
    let mut seen = vec![0usize; case.count as usize];
    for report in &reports {
        let index = numbers(&report["index"]);
        let latency = numbers(&report["latency_ns"]);
        pooled.corrupt += report["corrupt"].as_u64().unwrap_or(0);
        pooled.sub_cpu_ns += report["cpu_ns"].as_u64().unwrap_or(0);
        for (&i, &l) in index.iter().zip(&latency) {
            if i < case.warmup || i >= case.count {
                continue;
            }
            pooled.delivered += 1;
            pooled.latency.push(l);
            slowest[i as usize] = slowest[i as usize].max(l);
            seen[i as usize] += 1;
        }
    }
    pooled.slowest = (case.warmup as usize..case.count as usize)
        .filter(|&i| seen[i] == case.subscribers)
        .map(|i| slowest[i])
        .collect();
    Ok(pooled)
}
