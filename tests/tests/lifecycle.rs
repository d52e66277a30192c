//! `lab`'s own lifecycle under hostile conditions: a run over before the supervisor
//! read the last ready beat, a pause shorter than a tick, a second run with the same
//! id, a world stopped from outside, late faults in realtime, SIGHUP, SIGQUIT and
//! SIGUSR1/2, a full disk, and the shared memory SIGKILLed `lab`s leave behind.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use iceoryx2::prelude::{CallbackProgression, WaitSetBuilder, ipc};
use ipc_schema::{ClockTick, LockstepAck, services};
use runtime::ports::{Publisher, Subscriber, Wakeup};
use serde_json::Value;

use fleetlab_tests::{Observer, TestRun, binary};

/// One hovering QDrone for `duration_s` in `mode`, with `extra` appended.
fn hover(duration_s: f64, mode: &str, extra: &str) -> String {
    format!(
        r#"
name = "lifecycle"
seed = 4
duration_s = {duration_s}

[world]
mode = "{mode}"
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[supervision]
backoff_initial_s = 0.01

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [0.0, 0.0, 1.0]
{extra}
"#
    )
}

fn no_leftovers(run: &TestRun) {
    assert_eq!(run.namespace.leftover_files(), Vec::<PathBuf>::new());
    assert!(
        !run.namespace.lock_path().exists(),
        "{} is left",
        run.namespace.lock_path().display()
    );
}

/// The faults `lab` logged in `faults.jsonl`.
fn process_faults(run: &TestRun) -> Vec<Value> {
    std::fs::read_to_string(run.lab_dir().join("faults.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|d| d["fault"].is_string())
        .collect()
}

/// Waits until process `pid` (not necessarily a child) has exited, up to `timeout`,
/// on its pidfd; true if it has.
fn await_exit(pid: u32, timeout: Duration) -> bool {
    // SAFETY: pidfd_open(2) and poll(2) on a descriptor this function owns and closes.
    unsafe {
        let fd = libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) as libc::c_int;
        if fd < 0 {
            return true;
        }
        let mut poll = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ready = libc::poll(&mut poll, 1, timeout.as_millis() as libc::c_int);
        libc::close(fd);
        ready == 1
    }
}

/// Joins the clock as participant `name` and acknowledges every tick to the final
/// one, without a heartbeat: `lab` never sees it ready.
fn acknowledge_every_tick_silently(run: &TestRun, name: &str) {
    let ctx = run.join(name);
    let mut acks = Publisher::<LockstepAck>::new(&ctx, &services::lockstep_ack()).unwrap();
    let mut clock = Subscriber::<ClockTick>::new(&ctx, &services::clock()).unwrap();
    let wakeup = Wakeup::new(&ctx, &services::clock()).unwrap();
    let waitset = WaitSetBuilder::new().create::<ipc::Service>().unwrap();
    let _guard = waitset.attach_notification(wakeup.listener()).unwrap();
    let mut ack = LockstepAck {
        participant: ctx.fixed_name(),
        tick: LockstepAck::JOIN,
        ..LockstepAck::default()
    };
    let mut started = false;
    loop {
        // Joins until the clock starts (the world may not listen yet).
        if !started {
            acks.send(ack, 0).unwrap();
        }
        waitset
            .wait_and_process_once_with_timeout(
                |_| CallbackProgression::Continue,
                Duration::from_millis(100),
            )
            .unwrap();
        wakeup.clear().unwrap();
        while let Some(tick) = clock.receive(&ctx, 0).unwrap() {
            started = true;
            ack.tick = tick.tick;
            acks.send(ack, tick.sim_time_ns).unwrap();
            if tick.final_tick.value() {
                return;
            }
        }
    }
}

#[test]
fn a_run_over_before_lab_read_the_last_ready_beat_ends_and_reports_its_end() {
    let mut run = TestRun::new("readyrace");
    let path = run.write_scenario(&hover(0.05, "lockstep", ""));
    let mut lab = run.lab_run(&path);
    lab.args(["--external", "qdrone"]);
    run.spawn("lab", lab);
    acknowledge_every_tick_silently(&run, "qdrone");
    // Before the fix `lab` waited for the ready beat for ever.
    run.wait("lab");
    let summary = run.lab_summary();
    assert_eq!(summary["outcome"], "finished", "{summary:#}");
    assert_eq!(summary["sim_time_s"].as_f64(), Some(0.05));
    no_leftovers(&run);
}

#[test]
fn a_pause_ending_within_the_tick_it_starts_in_does_not_freeze_the_run() {
    let mut run = TestRun::new("shortpause");
    let faults = r#"
[[faults]]
at_s = 1.005
action = "pause"
process = "qdrone"
for_s = 0.001
"#;
    let path = run.write_scenario(&hover(2.0, "lockstep", faults));
    let summary = run.lab_run_passing(&path);
    assert_eq!(summary["passed"], true, "{summary:#}");
    let faults = process_faults(&run);
    let tick_of = |fault: &str| {
        faults
            .iter()
            .find(|f| f["fault"] == fault)
            .unwrap_or_else(|| panic!("no {fault} in {faults:#?}"))["tick"]
            .clone()
    };
    // Stopped at the end of tick 101, continued at the next one.
    assert_eq!(tick_of("pause"), 101);
    assert_eq!(tick_of("continue"), 102);
}

#[test]
fn a_run_with_an_external_world_ends_when_that_world_stops() {
    let run = TestRun::new("externalworld");
    let path = run.write_scenario(&hover(0.5, "lockstep", ""));
    let mut lab = run
        .lab_run(&path)
        .args(["--external", "world"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(lab.stdout.take().unwrap());
    let mut line = String::new();
    while !line.trim_start().starts_with("env ") {
        line.clear();
        assert!(stdout.read_line(&mut line).unwrap() > 0, "no command");
    }
    // `env K=V ... BINARY ARGS`, run as printed.
    let words: Vec<&str> = line.split_whitespace().skip(1).collect();
    let (assignments, command): (Vec<&str>, Vec<&str>) =
        words.iter().partition(|w| w.contains('='));
    let mut world = Command::new(command[0]);
    world
        .args(&command[1..])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    for assignment in assignments {
        let (key, value) = assignment.split_once('=').unwrap();
        world.env(key, value);
    }
    let mut world = world.spawn().unwrap();
    assert!(world.wait().unwrap().success());
    // Before the fix `lab` waited for ever for a world it cannot reap.
    assert!(lab.wait().unwrap().success());
    assert_eq!(run.lab_summary()["outcome"], "finished");
    no_leftovers(&run);
}

#[test]
fn a_second_lab_with_a_run_id_in_use_is_refused_and_the_first_goes_on() {
    let mut run = TestRun::new("sameid");
    let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    observer.await_ready("qdrone", None);
    run.spawn("lab-2", run.lab_run(&path));
    assert_eq!(run.wait_last("lab-2").code(), Some(2));
    let console = run.console("lab-2");
    assert!(
        console.contains(&format!(
            "run id \"{}\" is in use by process",
            run.namespace.run_id()
        )),
        "{console}"
    );
    // The first run's clock still goes.
    let tick = observer.current_tick();
    observer.await_tick(tick + 50);
    drop(observer);
    run.signal("lab", libc::SIGTERM);
    assert_eq!(run.wait("lab").code(), Some(1));
    assert_eq!(run.lab_summary()["outcome"], "interrupted");
    no_leftovers(&run);
}

#[test]
fn a_world_stopped_from_outside_fails_the_run_even_without_checks() {
    let mut run = TestRun::new("worldterm");
    let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let world = observer.await_ready("world", None);
    observer.await_ready("qdrone", None);
    observer.await_tick(100);
    drop(observer);
    // SAFETY: kill(2) on the world's pid, reported by its own heartbeat.
    unsafe { libc::kill(world as i32, libc::SIGTERM) };
    assert_eq!(run.wait("lab").code(), Some(1), "{}", run.console("lab"));
    let summary = run.lab_summary();
    let outcome = summary["outcome"].as_str().unwrap();
    assert!(
        outcome.starts_with("failed: the world stopped at sim time")
            && outcome.contains("before the scenario's end at 3600 s"),
        "{outcome}"
    );
    assert_eq!(summary["passed"], false);
    assert!(
        summary["sim_time_s"].as_f64().unwrap() >= 1.0,
        "{summary:#}"
    );
    no_leftovers(&run);
}

#[test]
fn a_run_whose_world_was_killed_reports_the_sim_time_it_reached() {
    let mut run = TestRun::new("worldkill");
    let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let world = observer.await_ready("world", None);
    observer.await_ready("qdrone", None);
    observer.await_tick(150);
    drop(observer);
    // SAFETY: kill(2) on the world's pid, reported by its own heartbeat.
    unsafe { libc::kill(world as i32, libc::SIGKILL) };
    assert_eq!(run.wait("lab").code(), Some(1));
    let summary = run.lab_summary();
    assert!(
        !run.lab_dir().join("world/final_state.json").exists(),
        "a killed world writes no final state"
    );
    assert_eq!(summary["outcome"], "failed: the world killed by signal 9");
    assert!(
        summary["sim_time_s"].as_f64().unwrap() >= 1.5,
        "{summary:#}"
    );
    no_leftovers(&run);
}

#[test]
fn in_realtime_a_fault_applied_late_is_logged_at_the_time_it_was_applied() {
    let mut run = TestRun::new("latefault");
    let faults = r#"
[[faults]]
at_s = 2.0
action = "kill"
process = "qdrone"
"#;
    let path = run.write_scenario(&hover(4.0, "realtime", faults));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    observer.await_ready("qdrone", None);
    // `lab` is held past the fault's tick: it can only kill the drone later.
    run.signal("lab", libc::SIGSTOP);
    assert!(
        observer.current_tick() < 200,
        "the fault may be done already"
    );
    observer.await_tick(250);
    run.signal("lab", libc::SIGCONT);
    drop(observer);
    assert!(run.wait("lab").success(), "{}", run.console("lab"));
    let faults = process_faults(&run);
    let kill = faults.iter().find(|f| f["fault"] == "kill").unwrap();
    let tick = kill["tick"].as_u64().unwrap();
    assert!(tick > 250, "{kill}");
    assert_eq!(kill["t_ns"].as_u64(), Some(tick * 10_000_000));
}

#[test]
fn sighup_sigquit_and_sigusr_stop_lab_cleanly_with_a_summary() {
    for (name, signal) in [
        ("sighup", libc::SIGHUP),
        ("sigquit", libc::SIGQUIT),
        ("sigusr1", libc::SIGUSR1),
        ("sigusr2", libc::SIGUSR2),
    ] {
        let mut run = TestRun::new(name);
        let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
        run.spawn("lab", run.lab_run(&path));
        let mut observer = Observer::new(&run);
        let pids = [
            observer.await_ready("world", None),
            observer.await_ready("qdrone", None),
        ];
        drop(observer);
        run.signal("lab", signal);
        assert_eq!(run.wait("lab").code(), Some(1), "{name}");
        assert_eq!(run.lab_summary()["outcome"], "interrupted", "{name}");
        for pid in pids {
            assert!(await_exit(pid, Duration::ZERO), "{name}: {pid} survived");
        }
        no_leftovers(&run);
    }
}

/// Starts a long run, SIGKILLs its `lab` and waits until its children (killed by
/// their parent-death signal) are gone; returns the run, its files still there.
fn killed_lab(test: &str) -> TestRun {
    let mut run = TestRun::new(test);
    let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let pids = [
        observer.await_ready("world", None),
        observer.await_ready("qdrone", None),
    ];
    drop(observer);
    run.signal("lab", libc::SIGKILL);
    run.wait("lab");
    for pid in pids {
        assert!(await_exit(pid, Duration::from_secs(10)), "{pid} survived");
    }
    run
}

#[test]
fn lab_clean_removes_and_reports_what_a_sigkilled_lab_left() {
    let run = killed_lab("cleankilled");
    let left = run.namespace.leftover_files();
    let output = Command::new(binary("lab")).arg("clean").output().unwrap();
    let report = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{report}");
    // Another test's `lab run` may have swept it first.
    if !left.is_empty() {
        let line = report
            .lines()
            .find(|l| l.contains(&format!("removed dead run {}:", run.namespace.run_id())))
            .unwrap_or_else(|| panic!("{} files left, not reported: {report}", left.len()));
        let under_root = left
            .iter()
            .filter(|f| f.starts_with(run.namespace.root_path()))
            .count();
        assert!(
            line.contains(&format!(
                "{} files in /dev/shm, {under_root} under",
                left.len() - under_root
            )),
            "{line}"
        );
    }
    no_leftovers(&run);
}

#[test]
fn a_new_lab_run_removes_what_a_sigkilled_lab_left() {
    let killed = killed_lab("sweepkilled");
    let mut next = TestRun::new("sweepnext");
    let path = next.write_scenario(&hover(0.1, "lockstep", ""));
    next.lab_run_passing(&path);
    no_leftovers(&killed);
    no_leftovers(&next);
}

/// The pids of live processes that belong to `run_id` (by their environment).
fn processes_of(run_id: &str) -> Vec<u32> {
    let tag = format!("FLEETLAB_RUN_ID={run_id}");
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|entry| entry.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/environ"))
                .is_ok_and(|env| env.split(|b| *b == 0).any(|var| var == tag.as_bytes()))
        })
        .collect()
}

#[test]
fn a_hundred_labs_sigkilled_at_random_moments_leave_nothing_once_one_more_runs() {
    const KILLS: u64 = 100;
    let mut killed = Vec::new();
    // The moments are drawn with a fixed seed: a wall-time delay after the spawn is
    // what "a random moment" of a lab's life means (start-up, the dead-run sweep,
    // spawning, the first ticks); nothing waits on it.
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    for i in 0..KILLS {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let mut run = TestRun::new(&format!("kill100n{i}"));
        let path = run.write_scenario(&hover(3600.0, "lockstep", ""));
        run.spawn("lab", run.lab_run(&path));
        std::thread::sleep(Duration::from_micros(state % 400_000));
        run.signal("lab", libc::SIGKILL);
        run.wait("lab");
        killed.push(run);
    }
    // The orphans end by their parent-death signal; wait (bounded) for the last.
    for run in &killed {
        for pid in processes_of(run.namespace.run_id()) {
            assert!(await_exit(pid, Duration::from_secs(10)), "{pid} survived");
        }
    }
    let mut next = TestRun::new("kill100next");
    let path = next.write_scenario(&hover(0.1, "lockstep", ""));
    next.lab_run_passing(&path);
    for run in &killed {
        no_leftovers(run);
    }
    no_leftovers(&next);
}

/// A small tmpfs, unmounted when dropped; none where mounting is not allowed.
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(run: &TestRun, size: &str) -> Option<Self> {
        let dir = run.run_dir.join("disk");
        std::fs::create_dir_all(&dir).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        mounted.then_some(Self(dir))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_fails_the_run_naming_the_files_it_could_not_write() {
    let run = TestRun::new("diskfull");
    let Some(disk) = SmallDisk::mount(&run, "256k") else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let path = run.write_scenario(&hover(10.0, "lockstep", ""));
    let output = Command::new(binary("lab"))
        .arg("run")
        .arg(&path)
        .args(["--run-id", run.namespace.run_id(), "--out"])
        .arg(disk.0.join("run"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    // Which file fills the disk first depends on the scheduler (the world's truth
    // or a link report); every error names its file.
    let errors = stderr
        .lines()
        .filter(|l| l.contains("No space left on device") || l.contains("EOF while parsing"))
        .collect::<Vec<_>>();
    assert!(!errors.is_empty(), "{stderr}");
    for line in &errors {
        assert!(line.contains(disk.0.to_str().unwrap()), "no path: {line}");
    }
    drop(disk);
    assert_eq!(run.namespace.leftover_files(), Vec::<PathBuf>::new());
}

#[test]
fn in_realtime_a_world_stopped_past_its_heartbeat_deadline_is_ridden_out_not_killed() {
    let mut run = TestRun::new("stalledworld");
    let path = run.write_scenario(&hover(4.0, "realtime", ""));
    run.spawn("lab", run.lab_run(&path));
    let mut observer = Observer::new(&run);
    let world = observer.await_ready("world", None);
    observer.await_tick(50);
    // The world's host stalls for twice its 1 s heartbeat deadline: the stall is
    // the stimulus, wall time by nature; nothing waits on it.
    // SAFETY: kill(2) on a process of this test's run.
    unsafe { libc::kill(world as i32, libc::SIGSTOP) };
    std::thread::sleep(Duration::from_secs(2));
    unsafe { libc::kill(world as i32, libc::SIGCONT) };
    drop(observer);
    assert!(run.wait("lab").success(), "{}", run.console("lab"));
    let events = run.lab_events();
    assert!(
        !events.iter().any(|e| e["event"] == "liveness_miss"),
        "{events:?}"
    );
    assert_eq!(run.lab_summary()["outcome"], "finished");
    no_leftovers(&run);
}
