//! The ground robot's onboard computer (`ugv`) on the real binaries, through `lab`:
//! the QBot 2e of uav-ugv-leader-follower §3.5 follows go-to orders streamed by
//! `fleetlab-probe` (standing in for the mission server) in the paper's 6 × 4 m
//! field, avoids a box it discovers with its rangers (§4.2), and stops when the
//! orders go stale; the shipped obstacle courses (Table 4.1) and the
//! leader-follower mission with obstacles (Fig. 4.20) pass their checks.

use std::path::Path;

use fleetlab_tests::TestRun;
use serde_json::Value;

/// The QBot 2e `qbot` in the 6 × 4 m field, following a ground station that
/// streams "go to `goto`" every tick.
struct Field<'a> {
    duration_s: f64,
    /// `[vehicles.avoidance] variant`.
    variant: &'a str,
    /// Where the robot starts, facing +x.
    start: [f64; 2],
    goto: [f64; 2],
    /// `[[world.obstacles]]` tables.
    obstacles: &'a str,
    /// `[[faults]]` tables.
    faults: &'a str,
}

impl Field<'_> {
    /// The scenario file's text, to be written at `path` (the probe reads it too).
    fn scenario(&self, path: &Path) -> String {
        let Self {
            duration_s,
            variant,
            start: [x0, y0],
            goto: [x, y],
            obstacles,
            faults,
        } = self;
        format!(
            r#"
name = "ugv"
seed = 7
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}
{obstacles}

[[vehicles]]
name = "qbot"
model = "qbot2e"
initial = {{ position = [{x0}, {y0}, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.sensors.ultrasonic]
[vehicles.control]
kind = "mission"
[vehicles.avoidance]
variant = "{variant}"
[vehicles.failsafe]
datalink_loss_timeout_s = 0.5
command_max_age_s = 0.5

[[processes]]
name = "ground"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = ["--scenario", "{}", "--send-goto", "qbot", "--goto", "{x},{y},0"]
{faults}
"#,
            path.display(),
        )
    }
}

/// Writes `field`'s scenario and runs it through `lab`.
fn lab_run(run: &mut TestRun, field: &Field) {
    let path = run.write_scenario(&field.scenario(&run.run_dir.join("scenario.toml")));
    assert_eq!(path, run.run_dir.join("scenario.toml"));
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert!(status.success(), "{}\n{}", run.console("lab"), ugv_log(run));
}

fn ugv_log(run: &TestRun) -> String {
    std::fs::read_to_string(run.lab_dir().join("logs").join("qbot.log")).unwrap_or_default()
}

fn final_qbot(run: &TestRun) -> Value {
    run.lab_final_state()["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "qbot")
        .expect("the qbot's final state")
        .clone()
}

/// One truth row of the qbot: sim time, x-y, planar speed.
#[derive(Debug, Clone, Copy)]
struct Truth {
    t_s: f64,
    xy: [f64; 2],
    speed_mps: f64,
}

fn truth(run: &TestRun) -> Vec<Truth> {
    let text = std::fs::read_to_string(run.lab_dir().join("world").join("truth.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, v, x, y, vx, vy) = (
        col("t_s"),
        col("vehicle"),
        col("x"),
        col("y"),
        col("vx"),
        col("vy"),
    );
    lines
        .map(|line| line.split(',').collect::<Vec<_>>())
        .filter(|f| f[v] == "qbot")
        .map(|f| {
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            Truth {
                t_s: num(t),
                xy: [num(x), num(y)],
                speed_mps: num(vx).hypot(num(vy)),
            }
        })
        .collect()
}

/// Distance of a final state's x-y from `target`.
fn miss(vehicle: &Value, target: [f64; 2]) -> f64 {
    let p = |i: usize| vehicle["position"][i].as_f64().unwrap();
    (p(0) - target[0]).hypot(p(1) - target[1])
}

#[test]
fn in_an_open_field_the_qbot_drives_to_the_target_and_stops_there() {
    let mut run = TestRun::new("ugvopen");
    let target = [1.0, 0.8];
    lab_run(
        &mut run,
        &Field {
            duration_s: 15.0,
            variant: "corrected",
            start: [-1.5, -0.5],
            goto: target,
            obstacles: "",
            faults: "",
        },
    );
    let qbot = final_qbot(&run);
    assert!(miss(&qbot, target) < 0.10, "{qbot:#}");
    assert_eq!(qbot["contacts"], 0, "{qbot:#}");
    let rows = truth(&run);
    // It got there well before the end and stood still from then on.
    let arrived = rows
        .iter()
        .find(|r| (r.xy[0] - target[0]).hypot(r.xy[1] - target[1]) < 0.10)
        .expect("reached the target");
    assert!(arrived.t_s < 12.0, "{arrived:?}");
    let last_second: Vec<&Truth> = rows.iter().filter(|r| r.t_s >= 14.0).collect();
    assert!(
        last_second.iter().all(|r| r.speed_mps < 1e-3),
        "{:?}",
        last_second[0]
    );
    let log = ugv_log(&run);
    assert!(
        !log.contains("avoidance triggered"),
        "nothing to avoid: {log}"
    );
    assert!(
        log.contains("summary") && log.contains("triggers=0 "),
        "{log}"
    );
}

/// A 20 × 60 cm box, 50 cm tall, across the straight line from (−1.5, 0) to the
/// target (1.5, 0): the "wall ahead" of Fig. 4.5's formations (the figure gives
/// no coordinates).
const BOX_AHEAD: &str = r#"
[[world.obstacles]]
kind = "box"
center = [0.0, 0.0, 0.25]
size = [0.2, 0.6, 0.5]
"#;

fn box_course(variant: &str) -> Field<'_> {
    Field {
        duration_s: 30.0,
        variant,
        start: [-1.5, 0.0],
        goto: [1.5, 0.0],
        obstacles: BOX_AHEAD,
        faults: "",
    }
}

#[test]
fn the_corrected_avoidance_drives_around_a_box_without_touching_it() {
    let mut run = TestRun::new("ugvbox");
    let course = box_course("corrected");
    lab_run(&mut run, &course);
    let qbot = final_qbot(&run);
    let log = ugv_log(&run);
    assert_eq!(qbot["contacts"], 0, "{qbot:#}\n{log}");
    assert_eq!(qbot["hard_contacts"], 0, "{qbot:#}");
    assert!(miss(&qbot, course.goto) < 0.10, "{qbot:#}\n{log}");
    assert!(log.contains("obstacle marked"), "{log}");
    // Echoes within 0.6 m go on the map: the detour starts before a ranger
    // reads under the 0.3 m trigger.
    let detour = log.find("from=FollowTarget to=AvoidObstacle");
    let trigger = log.find("avoidance triggered");
    assert!(
        detour.is_some_and(|d| trigger.is_none_or(|t| d < t)),
        "{log}"
    );
    // It leaves the detour only after looking around, then follows.
    assert!(log.contains("from=AvoidObstacle to=Aligning"), "{log}");
    assert!(log.contains("from=Aligning to=FollowTarget"), "{log}");
    assert!(!log.contains("no path"), "{log}");
    // Around the box (x in [−0.1, 0.1], |y| ≤ 0.3), clear of it by more than the
    // robot's 17.5 cm radius.
    let beside = truth(&run)
        .iter()
        .filter(|r| r.xy[0].abs() < 0.1)
        .map(|r| r.xy[1].abs())
        .fold(f64::INFINITY, f64::min);
    assert!(beside > 0.3 + 0.175, "passed the box at |y| = {beside}");
}

#[test]
fn the_paper_avoidance_touches_the_same_box_as_in_table_4_1() {
    // Every test of Table 4.1 had collisions: the paper's variant marks a new row
    // on every triggered tick while it decelerates (§4.2 limitation 1) and its
    // paths hug the marks (limitation 3). It still arrives, as in tests 1, 4, 5.
    let mut run = TestRun::new("ugvboxpaper");
    let course = box_course("paper");
    lab_run(&mut run, &course);
    let qbot = final_qbot(&run);
    let log = ugv_log(&run);
    assert!(qbot["contacts"].as_u64().unwrap() >= 1, "{qbot:#}\n{log}");
    assert_eq!(qbot["hard_contacts"], 0, "slowly, sensors intact: {qbot:#}");
    assert!(miss(&qbot, course.goto) < 0.10, "{qbot:#}\n{log}");
}

#[test]
fn the_qbot_stops_while_its_orders_are_partitioned_and_resumes_after() {
    let mut run = TestRun::new("ugvpartition");
    // The ground station's link is cut from 3 s to 6 s while the robot crosses the
    // field at full speed. The last order heard arrived at 3.0 s (sent at 2.99 s, a
    // peer's sample arrives the tick after): stale, hence stopped, from 3.5 s.
    let faults = r#"
[[faults]]
at_s = 3.0
action = "partition"
link = "ground -> qbot"
for_s = 3.0
"#;
    let target = [2.0, 0.0];
    lab_run(
        &mut run,
        &Field {
            duration_s: 16.0,
            variant: "corrected",
            start: [-2.0, 0.0],
            goto: target,
            obstacles: "",
            faults,
        },
    );
    let log = ugv_log(&run);
    let stops: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("stale input: stopped"))
        .collect();
    assert_eq!(stops.len(), 1, "{log}");
    assert!(
        stops[0].contains("sim_time_s=3.5 ") && stops[0].contains("input=\"orders\""),
        "{log}"
    );
    let rows = truth(&run);
    let at = |t_s: f64| *rows.iter().find(|r| r.t_s >= t_s - 1e-9).unwrap();
    // Driving until the stale timeout, then standing within the wheels' lag.
    assert!(at(3.49).speed_mps > 0.3, "{:?}", at(3.49));
    let stopped: Vec<Truth> = rows
        .iter()
        .filter(|r| (4.2..6.0).contains(&r.t_s))
        .copied()
        .collect();
    assert!(stopped.iter().all(|r| r.speed_mps < 0.02), "{stopped:?}");
    let held = at(4.2).xy;
    assert!((at(5.99).xy[0] - held[0]).abs() < 0.01, "{held:?}");
    assert!(
        held[0] < target[0] - 0.5,
        "stopped short of the target: {held:?}"
    );
    // Fresh orders after the heal: it drives on to the target.
    assert!(at(7.0).speed_mps > 0.2, "{:?}", at(7.0));
    let resumed = log
        .lines()
        .filter(|l| l.contains("inputs fresh: driving") && l.contains("input=\"orders\""))
        .count();
    assert_eq!(resumed, 2, "at the first order and after the heal: {log}");
    let qbot = final_qbot(&run);
    assert!(miss(&qbot, target) < 0.10, "{qbot:#}");
    assert_eq!(qbot["contacts"], 0, "{qbot:#}");
}

#[test]
fn a_healed_link_that_held_its_orders_does_not_replay_them() {
    let mut run = TestRun::new("ugvbacklog");
    // As above, but the link holds what is sent from 3 s to 6 s and releases it at
    // once: 300 orders, up to 3 s old; only those at most 0.5 s old are acted upon.
    let faults = r#"
[[faults]]
at_s = 3.0
action = "partition"
link = "ground -> qbot"
for_s = 3.0
mode = "hold"
"#;
    let target = [2.0, 0.0];
    lab_run(
        &mut run,
        &Field {
            duration_s: 16.0,
            variant: "corrected",
            start: [-2.0, 0.0],
            goto: target,
            obstacles: "",
            faults,
        },
    );
    let log = ugv_log(&run);
    let stale = log
        .lines()
        .find(|l| l.contains("mission orders not acted upon"))
        .unwrap();
    assert!(stale.contains("\"too_old\": 250"), "{stale}");
    assert!(
        log.contains("stale input: stopped sim_time_s=3.5 "),
        "{log}"
    );
    let qbot = final_qbot(&run);
    assert!(miss(&qbot, target) < 0.10, "{qbot:#}");
}

/// The qbot's x-y at every tick of a `lab` run.
fn track(run: &TestRun) -> Vec<[f64; 2]> {
    truth(run).into_iter().map(|r| r.xy).collect()
}

/// The `sim_time_s` of a log line.
fn sim_time_s(line: &str) -> f64 {
    let value = line.split("sim_time_s=").nth(1).expect("sim_time_s");
    value.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn every_obstacle_course_passes_its_checks_with_both_variants() {
    // The checks hold each variant to what it does (the scenarios' headers):
    // the corrected one arrives untouched, the paper's arrives touching.
    for course in 1..=5 {
        for variant in ["", "-paper"] {
            let name = format!("obstacle-course-{course}{variant}");
            let mut run = TestRun::new(&format!("oc{course}{variant}"));
            let path = fleetlab_tests::scenario(&format!("obstacle-courses/{name}.toml"));
            let summary = run.lab_run_passing(&path);
            let checks = summary["checks"].as_array().unwrap();
            assert_eq!(checks.len(), 3, "{name}: {summary:#}");
            let contacts = checks.iter().find(|c| c["name"] == "collisions").unwrap();
            let touched = contacts["value"].as_f64().unwrap() > 0.0;
            assert_eq!(touched, variant == "-paper", "{name}: {contacts}");
        }
    }
}

#[test]
fn on_the_corridor_course_the_corrected_qbot_goes_around_and_the_papers_squeezes_through() {
    // Course 3: a barrier at x in [−0.2, 0.2] with a 40 cm corridor at
    // y in [−0.1, 0.3], the rest closed to |y| ≤ 1.3.
    let in_corridor = |p: &[f64; 2]| p[0].abs() < 0.2 && (-0.1..0.3).contains(&p[1]);
    let beyond_the_ends = |p: &[f64; 2]| p[0].abs() < 0.2 && !(-1.2..=1.3).contains(&p[1]);
    let mut corrected = TestRun::new("occorridor");
    corrected.lab_run_passing(&fleetlab_tests::scenario(
        "obstacle-courses/obstacle-course-3.toml",
    ));
    let around = track(&corrected);
    assert!(
        !around.iter().any(in_corridor),
        "the corrected QBot took the corridor"
    );
    assert!(around.iter().any(beyond_the_ends), "it went around an end");
    let mut paper = TestRun::new("occorridorp");
    paper.lab_run_passing(&fleetlab_tests::scenario(
        "obstacle-courses/obstacle-course-3-paper.toml",
    ));
    let through = track(&paper);
    assert!(
        through.iter().any(in_corridor),
        "the paper's QBot went around"
    );
    assert!(!through.iter().any(beyond_the_ends));
}

#[test]
fn the_leader_follower_mission_with_obstacles_passes_and_the_qbot_waits_beside_ob2() {
    let mut run = TestRun::new("lfobstacles");
    run.lab_run_passing(&fleetlab_tests::scenario("leader-follower-obstacles.toml"));
    let log = ugv_log(&run);
    // OB1 is in the way from the start: the first detour is on the way to the
    // takeoff point, before the first waypoint is released.
    let first_detour = log
        .lines()
        .find(|l| l.contains("from=FollowTarget to=AvoidObstacle"))
        .map(sim_time_s)
        .expect("a detour");
    let events = run.lab_dir().join("mission").join("events.json");
    let events: Value = serde_json::from_str(&std::fs::read_to_string(events).unwrap()).unwrap();
    let first_release = events["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["event"] == "waypoint_released")
        .and_then(|e| e["t_s"].as_f64())
        .unwrap();
    assert!(
        first_detour < first_release,
        "{first_detour} {first_release}"
    );
    // While the drone crosses over OB2 its x-y lies inside the box: the QBot
    // waits beside it instead of stopping with no path.
    assert!(log.contains("to=Waiting"), "{log}");
    assert!(!log.contains("no path"), "{log}");
}

#[test]
fn lab_check_rejects_drone_settings_on_a_ground_robots_position_hold() {
    let run = TestRun::new("ugvcheck");
    let path = run.write_scenario(
        r#"
name = "ugv-hold"
duration_s = 5.0

[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }

[[vehicles]]
name = "qbot"
model = "qbot2e"
initial = { position = [0.0, 0.0, 0.0] }
[vehicles.sensors.mocap]
[vehicles.control]
kind = "position-hold"
setpoint = [1.0, 0.0, 0.0]
yaw_deg = 30.0
controller = "fuzzy"
"#,
    );
    let output = std::process::Command::new(fleetlab_tests::binary("lab"))
        .arg("check")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    for field in ["yaw_deg", "controller"] {
        assert!(
            stderr.contains(&format!(
                "vehicles[0].control.{field}: not for a ground robot"
            )),
            "{field}: {stderr}"
        );
    }
    assert!(!stderr.contains("control.oscillation"), "{stderr}");
}
