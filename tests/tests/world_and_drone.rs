//! The world and a drone as real processes in lockstep: they fly, repeat exactly,
//! stop cleanly, stay isolated, and refuse bad input with a clear error.

use std::os::unix::process::ExitStatusExt;

use fleetlab_tests::{Observer, TestRun, binary, scenario};
use iceoryx2::prelude::*;
use ipc_schema::{ClockTick, ThrustTorqueCommand, services};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::Publisher;

/// A one-drone lab: the drone takes off from the floor and holds (0.5, -0.3, 1.0).
fn hover_scenario(duration_s: f64) -> String {
    format!(
        r#"
name = "hover-test"
seed = 7
duration_s = {duration_s}

[world]
mode = "lockstep"
tick_hz = 100
physics_hz = 1000
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}

[vehicles.sensors.mocap]
rate_hz = 100.0
noise_m = 0.002

[vehicles.control]
kind = "position-hold"
setpoint = [0.5, -0.3, 1.0]
"#
    )
}

const SETPOINT: [f64; 3] = [0.5, -0.3, 1.0];

/// Starts the world (with `participants`) and, if `with_drone`, the drone.
fn start(
    run: &mut TestRun,
    scenario_path: &std::path::Path,
    seed: u64,
    participants: &str,
    with_drone: bool,
) {
    let mut world = run.command("sim-world", "world", seed);
    world
        .arg("--scenario")
        .arg(scenario_path)
        .args(["--participants", participants]);
    run.spawn("world", world);
    if with_drone {
        let mut drone = run.command("drone", "qdrone", seed);
        drone.arg("--scenario").arg(scenario_path);
        run.spawn("qdrone", drone);
    }
}

/// Runs the hover scenario to its end and returns the run (processes exited).
fn fly(test: &str, seed: u64, duration_s: f64) -> TestRun {
    let mut run = TestRun::new(test);
    let path = run.write_scenario(&hover_scenario(duration_s));
    start(&mut run, &path, seed, "qdrone", true);
    let world = run.wait("world");
    assert!(world.success(), "world: {world}\n{}", run.console("world"));
    let drone = run.wait("qdrone");
    assert!(drone.success(), "drone: {drone}\n{}", run.console("qdrone"));
    run
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// Largest distance from the setpoint over `[from_s, to_s]`, and the sample count.
fn max_error(run: &TestRun, from_s: f64, to_s: f64) -> (f64, usize) {
    let window: Vec<_> = run
        .trajectory("qdrone")
        .into_iter()
        .filter(|(t, _)| (from_s..=to_s).contains(t))
        .collect();
    let worst = window
        .iter()
        .map(|(_, p)| distance(*p, SETPOINT))
        .fold(0.0, f64::max);
    (worst, window.len())
}

#[test]
fn the_drone_takes_off_and_holds_its_hover_point_within_5_cm_for_10_s() {
    let run = fly("hover", 7, 16.0);
    let (worst, samples) = max_error(&run, 6.0, 16.0);
    assert!(
        samples >= 1000,
        "only {samples} trajectory samples in the window"
    );
    assert!(worst < 0.05, "left the hover point by {worst:.4} m");
    // It did take off: at the start it was 1.17 m away.
    let (start_error, _) = max_error(&run, 0.0, 0.0);
    assert!(start_error > 1.0);
    assert_eq!(run.final_state()["sim_time_s"].as_f64(), Some(16.0));
}

#[test]
fn the_same_seed_gives_bit_identical_final_states_and_another_seed_does_not() {
    let first = fly("repeat-a", 11, 4.0).final_state();
    let second = fly("repeat-b", 11, 4.0).final_state();
    let other = fly("repeat-c", 12, 4.0).final_state();
    // serde_json prints f64 in shortest round-trip form: equal text is equal bits.
    assert_eq!(first["vehicles"], second["vehicles"]);
    assert_ne!(first["vehicles"], other["vehicles"]);
}

#[test]
fn two_runs_in_parallel_do_not_interfere() {
    let runs: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = ["par-a", "par-b"]
            .into_iter()
            .map(|name| scope.spawn(move || fly(name, 5, 8.0)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("run"))
            .collect()
    });
    // Same seed, same result: neither run saw the other's samples or acks.
    assert_eq!(
        runs[0].final_state()["vehicles"],
        runs[1].final_state()["vehicles"]
    );
    for run in &runs {
        let (worst, _) = max_error(run, 6.0, 8.0);
        assert!(worst < 0.05, "left the hover point by {worst:.4} m");
    }
}

#[test]
fn sigterm_ends_world_and_drone_with_status_0_and_leaves_no_shared_memory() {
    let mut run = TestRun::new("sigterm");
    let path = run.write_scenario(&hover_scenario(3600.0));
    start(&mut run, &path, 3, "qdrone", true);
    Observer::new(&run).await_tick(200);
    run.signal("qdrone", libc::SIGTERM);
    run.signal("world", libc::SIGTERM);
    let drone = run.wait("qdrone");
    let world = run.wait("world");
    assert_eq!(drone.code(), Some(0), "drone: {}", run.console("qdrone"));
    assert_eq!(world.code(), Some(0), "world: {}", run.console("world"));
    // Both wrote their final words on the way out.
    assert!(run.final_state()["sim_time_s"].as_f64().unwrap() >= 2.0);
    // What a clean exit leaves is only the per-prefix management residue, which
    // the run's owner removes; after that nothing of the run remains.
    run.shutdown();
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}

/// Runs a world whose only participant is this test, acting as the drone: it commands
/// hover thrust every tick and, if `inject_bad`, NaN or infinite thrust on some ticks.
/// Returns the world's final state and how many bad commands the world had to act on.
/// A hover fed by the test's own thrust commands; with `bad`, its first value is sent
/// at tick 50 and every tenth tick after 51, its second at tick 51.
fn probe_run(test: &str, bad: Option<[f64; 2]>) -> (serde_json::Value, u64, String) {
    let mut run = TestRun::new(test);
    let path = run.write_scenario(
        r#"
name = "nan-test"
duration_s = 2.0
[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }
[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = { position = [0.0, 0.0, 1.0] }
"#,
    );
    start(&mut run, &path, 1, "probe", false);
    let ctx = run.join("probe");
    let mut commands =
        Publisher::<ThrustTorqueCommand>::new(&ctx, &services::thrust_torque_command("qdrone"))
            .expect("publisher");
    let mut participant = Participant::new(&ctx).expect("participant");
    participant.ready().expect("ready");
    let hover_thrust = 1.121 * 9.81;
    let mut bad_sent = 0u64;
    let exit = participant
        .run(&ctx, |tick| -> Result<(), runtime::RuntimeError> {
            let thrust_n = match (tick.tick, bad) {
                (50, Some([first, _])) => first,
                (51, Some([_, second])) => second,
                (t, Some([first, _])) if t > 51 && t % 10 == 0 => first,
                _ => hover_thrust,
            };
            // A command sent on the final tick is never applied: the run ends there.
            if thrust_n != hover_thrust && !tick.final_tick.value() {
                bad_sent += 1;
            }
            let command = ThrustTorqueCommand {
                thrust_n,
                ..ThrustTorqueCommand::default()
            };
            commands.send(command, tick.sim_time_ns)?;
            Ok(())
        })
        .expect("participant loop");
    assert_eq!(exit, ClockExit::Finished);
    assert!(run.wait("world").success(), "{}", run.console("world"));
    (run.final_state(), bad_sent, run.console("world"))
}

#[test]
fn a_non_finite_command_is_rejected_counted_and_the_last_valid_one_kept() {
    let (clean, none_sent, _) = probe_run("nan-clean", None);
    let (faulty, bad_sent, world_log) = probe_run("nan-faulty", Some([f64::NAN, f64::INFINITY]));
    assert_eq!(none_sent, 0);
    assert!(bad_sent > 10);
    assert_eq!(clean["vehicles"][0]["rejected_commands"].as_u64(), Some(0));
    assert_eq!(
        faulty["vehicles"][0]["rejected_commands"].as_u64(),
        Some(bad_sent)
    );
    assert_eq!(
        faulty["metrics"]["rejected_commands"].as_u64(),
        Some(bad_sent)
    );
    // The last valid command stayed in force: the flight is bit-identical to the
    // one that never saw a bad command.
    for field in ["position", "orientation", "velocity", "angular_velocity"] {
        assert_eq!(
            faulty["vehicles"][0][field], clean["vehicles"][0][field],
            "{field}"
        );
    }
    assert!(
        world_log.contains("command rejected") && world_log.contains("non-finite"),
        "the rejection is logged:\n{world_log}"
    );
}

#[test]
fn a_command_outside_the_physical_envelope_is_rejected_counted_and_the_last_valid_one_kept() {
    let (clean, _, _) = probe_run("envelope-clean", None);
    // 1e308 N flipped the drone before; a negative thrust no rotor can produce.
    let (faulty, bad_sent, world_log) = probe_run("envelope-faulty", Some([1e308, -50.0]));
    assert!(bad_sent > 10);
    assert_eq!(
        faulty["vehicles"][0]["rejected_commands"].as_u64(),
        Some(bad_sent)
    );
    for field in ["position", "orientation", "velocity", "angular_velocity"] {
        assert_eq!(
            faulty["vehicles"][0][field], clean["vehicles"][0][field],
            "{field}"
        );
    }
    assert!(
        world_log.contains("command rejected") && world_log.contains("physical envelope"),
        "the rejection is logged:\n{world_log}"
    );
}

#[test]
fn a_schema_mismatch_fails_with_the_service_and_both_versions() {
    let mut run = TestRun::new("schema");
    let path = run.write_scenario(&hover_scenario(5.0));
    // A process of another schema created the clock service first.
    let config = run.namespace.iceoryx_config().expect("config");
    let node = NodeBuilder::new()
        .config(&config)
        .create::<ipc::Service>()
        .expect("node");
    let _foreign = node
        .service_builder(&"fleetlab/clock".try_into().unwrap())
        .publish_subscribe::<ClockTick>()
        .create_with_attributes(
            &AttributeSpecifier::new()
                .define(
                    &runtime::ports::SCHEMA_ATTRIBUTE.try_into().unwrap(),
                    &"999".try_into().unwrap(),
                )
                .unwrap(),
        )
        .expect("foreign clock service");
    let mut drone = run.command("drone", "qdrone", 1);
    drone.arg("--scenario").arg(&path);
    run.spawn("qdrone", drone);
    let status = run.wait("qdrone");
    let console = run.console("qdrone");
    assert_eq!(status.code(), Some(1), "{console}");
    assert!(
        console.contains(r#"schema mismatch on service "fleetlab/clock""#)
            && console.contains(&format!("version {}", ipc_schema::SCHEMA_VERSION))
            && console.contains("version 999"),
        "{console}"
    );
    assert!(!console.contains("panicked"), "{console}");
}

#[test]
fn a_scenario_value_out_of_range_is_reported_with_file_line_column_and_field() {
    let run = TestRun::new("badscenario");
    let text = hover_scenario(5.0).replace("rate_hz = 100.0", "rate_hz = -5.0");
    let path = run.write_scenario(&text);
    let line = text
        .lines()
        .position(|l| l.contains("rate_hz = -5.0"))
        .unwrap()
        + 1;
    for binary_name in ["sim-world", "drone", "lab"] {
        let mut command = run.command(binary_name, "qdrone", 1);
        if binary_name == "lab" {
            command.arg("check");
        } else {
            command.arg("--scenario");
        }
        let output = command.arg(&path).output().expect("run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{binary_name}: {stderr}");
        let expected = format!(
            "{}:{line}:11: vehicles[0].sensors.mocap.rate_hz:",
            path.display()
        );
        assert!(
            stderr.contains(&expected),
            "{binary_name} printed:\n{stderr}\nexpected {expected}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn lab_run_runs_the_demo_scenario_and_leaves_a_complete_run_directory() {
    let run = TestRun::new("labrun");
    let out = run.run_dir.join("out");
    let output = std::process::Command::new(binary("lab"))
        .arg("run")
        .arg(scenario("hover.toml"))
        .args(["--run-id", run.namespace.run_id()])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("lab run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "lab run failed:\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "hover");
    assert_eq!(summary["mode"], "lockstep");
    assert_eq!(summary["sim_time_s"].as_f64(), Some(20.0));
    assert!(summary["real_time_factor"].as_f64().unwrap() > 0.0);
    let processes: Vec<&str> = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(processes, ["world", "qdrone"]);
    assert!(
        summary["processes"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["clean"] == true)
    );
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    for event in [
        r#""event":"start""#,
        r#""event":"ready""#,
        r#""event":"exit""#,
        r#""event":"cleanup""#,
    ] {
        assert!(events.contains(event), "no {event} in\n{events}");
    }
    let plot = std::fs::read_to_string(out.join("plots").join("trajectories.svg"))
        .expect("the run's plot");
    assert!(
        plot.starts_with("<svg") && plot.contains("qdrone"),
        "not a plot of the drone"
    );
    for log in ["lab.log", "world.log", "qdrone.log"] {
        assert!(out.join("logs").join(log).is_file(), "missing logs/{log}");
    }
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn a_drone_killed_mid_run_is_replaced_and_the_lockstep_clock_goes_on() {
    let mut run = TestRun::new("respawn");
    // Long enough that the world cannot finish: without its drone it must wait.
    let path = run.write_scenario(&hover_scenario(3600.0));
    start(&mut run, &path, 9, "qdrone", true);
    let mut observer = Observer::new(&run);
    observer.await_tick(150);
    run.signal("qdrone", libc::SIGKILL);
    assert_eq!(run.wait("qdrone").signal(), Some(libc::SIGKILL));
    let tick_at_kill = observer.current_tick();
    // Its replacement opens the same services while the dead node still holds its
    // ports, picks the clock up from the history and acknowledges the waiting tick.
    let mut replacement = run.command("drone", "qdrone", 9);
    replacement
        .env("FLEETLAB_INCARNATION", "1")
        .arg("--scenario")
        .arg(&path);
    run.spawn("qdrone-1", replacement);
    observer.await_tick(tick_at_kill + 200);
    drop(observer);
    run.signal("qdrone-1", libc::SIGTERM);
    run.signal("world", libc::SIGTERM);
    assert!(
        run.wait("qdrone-1").success(),
        "{}",
        run.console("qdrone-1")
    );
    assert!(run.wait("world").success(), "{}", run.console("world"));
}

#[test]
fn a_run_id_reused_after_a_crash_starts_cleanly_over_the_stale_shared_memory() {
    let mut crashed = TestRun::new("stale");
    let path = crashed.write_scenario(&hover_scenario(3600.0));
    start(&mut crashed, &path, 2, "qdrone", true);
    Observer::new(&crashed).await_tick(50);
    crashed.signal("qdrone", libc::SIGKILL);
    crashed.signal("world", libc::SIGKILL);
    crashed.wait("qdrone");
    crashed.wait("world");
    assert!(
        !crashed.namespace.leftover_files().is_empty(),
        "a SIGKILLed run leaves its shared memory behind"
    );
    // A new world and drone in the same namespace clean the dead nodes up and fly.
    let short = crashed.write_scenario(&hover_scenario(2.0));
    start(&mut crashed, &short, 2, "qdrone", true);
    let world = crashed.wait_last("world");
    assert!(world.success(), "{}", crashed.console("world"));
    assert!(crashed.wait_last("qdrone").success());
    assert_eq!(crashed.final_state()["sim_time_s"].as_f64(), Some(2.0));
}

#[test]
fn a_realtime_run_paces_the_clock_without_acknowledgements_and_finishes() {
    let mut run = TestRun::new("realtime");
    let text = hover_scenario(0.5).replace(r#"mode = "lockstep""#, r#"mode = "realtime""#);
    let path = run.write_scenario(&text);
    start(&mut run, &path, 4, "qdrone", true);
    assert!(run.wait("world").success(), "{}", run.console("world"));
    assert!(run.wait("qdrone").success(), "{}", run.console("qdrone"));
    let state = run.final_state();
    assert_eq!(state["sim_time_s"].as_f64(), Some(0.5));
    // The drone flew along: it has left the floor.
    assert!(state["vehicles"][0]["position"][2].as_f64().unwrap() > 0.01);
}

#[test]
fn lab_names_a_missing_process_binary_where_the_scenario_declares_it() {
    let run = TestRun::new("nobinary");
    // A `lab` alone in a directory: the process binaries are not beside it.
    let lonely = run.run_dir.join("bin");
    std::fs::create_dir_all(&lonely).unwrap();
    std::fs::copy(binary("lab"), lonely.join("lab")).unwrap();
    for command in ["run", "check"] {
        let output = std::process::Command::new(lonely.join("lab"))
            .arg(command)
            .arg(scenario("hover.toml"))
            .output()
            .expect("lab");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        let file = scenario("hover.toml").display().to_string();
        for (field, binary) in [("world", "sim-world"), ("vehicles[0]", "drone")] {
            let expected = format!(": {field}: process ");
            let line = stderr
                .lines()
                .find(|line| line.contains(&expected))
                .unwrap_or_else(|| panic!("no error for {field} in\n{stderr}"));
            assert!(line.starts_with(&file), "{line}");
            assert!(
                line.contains(&format!(
                    "{binary} not found (build it with `cargo build --bins`)"
                )),
                "{line}"
            );
        }
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert_eq!(
        run.namespace.leftover_files(),
        Vec::<std::path::PathBuf>::new()
    );
}
