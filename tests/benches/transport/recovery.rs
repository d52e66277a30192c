//! Issue 7 item 5: SIGKILL → the replacement's first published sample.
//!
//! The bench process plays the supervisor and the subscriber: it starts a fleetlab
//! pose publisher (a child, as the world would publish mocap), lets it stream, then
//! kills it with SIGKILL, reaps it, cleans up dead iceoryx2 nodes and respawns it at
//! once with the next incarnation — what `lab` does for a `permanent` process, minus
//! its exit-detection period (≤ 20 ms) and the scenario's backoff (0.1 s by default),
//! which are policy, not mechanism. The replacement reports its start-up milestones
//! (CLOCK_MONOTONIC at `main`, context, publisher created, first send) on stdout.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use iceoryx2::prelude::*;
use ipc_schema::services;
use runtime::ports::{Publisher, Subscriber, Wakeup};
use runtime::{ProcessArgs, ProcessContext, RunNamespace};
use serde_json::json;

use crate::common::{Summary, now_ns, print_table, us};
use crate::paths::{BODY, Res};
use crate::spec::{ChildSpec, Path, Payload, Role};

/// Publishing period of the killed publisher.
const PERIOD_US: u64 = 1_000;
/// How long the publisher streams before the next kill.
const STEADY: Duration = Duration::from_millis(30);
/// Longest wait for a replacement's first sample.
const TIMEOUT_NS: u64 = 10_000_000_000;

/// The child: a fleetlab pose publisher that prints its milestones and publishes
/// until killed (or until stdin closes).
pub fn child(spec: &ChildSpec) -> Res<()> {
    let t_main = now_ns();
    let ctx = ProcessContext::new(&spec.process_args())?;
    let t_context = now_ns();
    let mut publisher = Publisher::new(&ctx, &services::mocap(BODY))?;
    let t_port = now_ns();
    let sample = ipc_schema::MocapPose {
        valid: true.into(),
        ..Default::default()
    };
    let t_first = now_ns();
    publisher.send(sample, t_first)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}",
        json!({"main": t_main, "context": t_context, "port": t_port, "first": t_first})
    )?;
    out.flush()?;
    drop(out);
    // Stop publishing when the bench closes stdin (the end of the run).
    let (stop_tx, stop_rx) = std::sync::mpsc::channel::<()>();
    std::thread::spawn(move || {
        let _ = std::io::copy(&mut std::io::stdin(), &mut std::io::sink());
        let _ = stop_tx.send(());
    });
    while stop_rx.try_recv().is_err() {
        std::thread::sleep(Duration::from_micros(PERIOD_US));
        publisher.send(sample, now_ns())?;
    }
    Ok(())
}

struct Incarnation {
    child: Child,
    milestones: BufReader<std::process::ChildStdout>,
}

fn spawn(spec: &ChildSpec) -> Res<Incarnation> {
    let mut child = Command::new(std::env::current_exe()?)
        .arg(crate::CHILD_FLAG)
        .args(spec.to_args())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()?;
    let stdout = child.stdout.take().ok_or("no stdout")?;
    Ok(Incarnation {
        child,
        milestones: BufReader::new(stdout),
    })
}

/// A row of the table: label, JSON key, the step's time after the kill.
type Step = (&'static str, &'static str, fn(&Kill) -> u64);

/// One kill's timeline, ns of CLOCK_MONOTONIC relative to the kill.
#[derive(serde::Serialize)]
struct Kill {
    reaped: u64,
    cleaned: u64,
    spawned: u64,
    main: u64,
    context: u64,
    port: u64,
    first_publish: u64,
    first_receive: u64,
}

pub fn run(run_id: &str, kills: usize) -> Res<serde_json::Value> {
    let namespace = RunNamespace::new(run_id)?;
    let run_dir = std::env::temp_dir().join("fleetlab-bench").join(run_id);
    std::fs::create_dir_all(&run_dir)?;
    let result = measure(&namespace, &run_dir, kills);
    namespace.remove_resources()?;
    let _ = std::fs::remove_dir_all(&run_dir);
    result
}

fn measure(
    namespace: &RunNamespace,
    run_dir: &std::path::Path,
    kills: usize,
) -> Res<serde_json::Value> {
    let ctx = ProcessContext::new(&ProcessArgs {
        run_id: namespace.run_id().to_owned(),
        name: "supervisor".into(),
        run_dir: run_dir.to_owned(),
        seed: 0,
        incarnation: 0,
    })?;
    let service = services::mocap(BODY);
    let mut subscriber = Subscriber::new(&ctx, &service)?;
    let wakeup = Wakeup::new(&ctx, &service)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| format!("{e:?}"))?;
    let _guard = waitset
        .attach_notification(wakeup.listener())
        .map_err(|e| format!("{e:?}"))?;
    let spec = |incarnation| ChildSpec {
        role: Role::RecoveryPublisher,
        path: Path::Fleetlab,
        payload: Payload::Pose,
        count: 0,
        interval_us: PERIOD_US,
        run_id: namespace.run_id().to_owned(),
        name: runtime::fault::WORLD.into(),
        run_dir: run_dir.to_owned(),
        incarnation,
    };
    // Waits for the first sample of `incarnation`; returns (its stamp, receive time).
    let mut first_of = |incarnation: u32| -> Res<(u64, u64)> {
        let deadline = now_ns() + TIMEOUT_NS;
        while now_ns() < deadline {
            waitset
                .wait_and_process_once_with_timeout(
                    |_| CallbackProgression::Continue,
                    Duration::from_millis(50),
                )
                .map_err(|e| format!("{e:?}"))?;
            wakeup.clear()?;
            while let Some(pose) = subscriber.receive(&ctx, now_ns())? {
                if pose.header.incarnation == incarnation {
                    return Ok((pose.header.stamp_ns, now_ns()));
                }
            }
        }
        Err(format!("no sample of incarnation {incarnation} within 10 s").into())
    };

    let mut current = spawn(&spec(0))?;
    first_of(0)?;
    let mut timeline = Vec::new();
    for kill in 0..kills {
        std::thread::sleep(STEADY);
        let incarnation = kill as u32 + 1;
        let t_kill = now_ns();
        // SAFETY: kill(2) on our own child, not yet reaped.
        unsafe { libc::kill(current.child.id() as i32, libc::SIGKILL) };
        current.child.wait()?;
        let t_reaped = now_ns();
        ctx.node.try_cleanup_dead_nodes();
        let t_cleaned = now_ns();
        let next = spawn(&spec(incarnation))?;
        let t_spawned = now_ns();
        let (first_publish, first_receive) = first_of(incarnation)?;
        current = next;
        let mut line = String::new();
        current.milestones.read_line(&mut line)?;
        let milestones: serde_json::Value = serde_json::from_str(&line)?;
        let at = |key: &str| milestones[key].as_u64().unwrap_or(0).saturating_sub(t_kill);
        timeline.push(Kill {
            reaped: t_reaped - t_kill,
            cleaned: t_cleaned - t_kill,
            spawned: t_spawned - t_kill,
            main: at("main"),
            context: at("context"),
            port: at("port"),
            first_publish: first_publish - t_kill,
            first_receive: first_receive - t_kill,
        });
    }
    drop(current.child.stdin.take());
    current.child.wait()?;

    let column = |f: fn(&Kill) -> u64| Summary::of(&timeline.iter().map(f).collect::<Vec<_>>());
    let steps: [Step; 8] = [
        ("reaped (waitpid returned)", "reaped", |k| k.reaped),
        ("dead nodes cleaned", "cleaned", |k| k.cleaned),
        ("replacement spawned (fork+exec returned)", "spawned", |k| {
            k.spawned
        }),
        ("replacement in main()", "main", |k| k.main),
        ("ProcessContext ready (node)", "context", |k| k.context),
        ("Publisher ready (services, ports)", "port", |k| k.port),
        ("first sample published", "first_publish", |k| {
            k.first_publish
        }),
        (
            "first sample received by a subscriber",
            "first_receive",
            |k| k.first_receive,
        ),
    ];
    let rows: Vec<Vec<String>> = steps
        .iter()
        .map(|(label, _, f)| {
            let s = column(*f);
            vec![label.to_string(), us(s.p50_ns), us(s.p90_ns), us(s.max_ns)]
        })
        .collect();
    print_table(
        &format!("5. Recovery: SIGKILL → replacement, {kills} kills (µs after the kill)"),
        &["step (cumulative)", "median", "p90", "max"],
        &rows,
    );
    let summary: serde_json::Map<String, serde_json::Value> = steps
        .iter()
        .map(|(_, key, f)| (key.to_string(), json!(column(*f))))
        .collect();
    Ok(json!({
        "kills": kills,
        "publisher_period_us": PERIOD_US,
        "summary": summary,
        "kills_timeline_ns": timeline,
    }))
}
