//! The mission server (uav-ugv-leader-follower §3.4, Fig. 3.5) on the real binaries
//! through `lab`: a QDrone flying its orders over the lab's Wi-Fi.

use fleetlab_tests::TestRun;
use serde_json::Value;

/// The 0.6 × 0.6 m square of Fig. 4.17 at 1 m, centred on the takeoff point (the
/// workspace centre, §4.2), corners counter-clockwise from (+x, +y).
const SQUARE: [[f64; 3]; 4] = [
    [0.3, 0.3, 1.0],
    [-0.3, 0.3, 1.0],
    [-0.3, -0.3, 1.0],
    [0.3, -0.3, 1.0],
];

/// One QDrone flying the mission server's orders, no follower; `faults` appended.
fn square_mission(faults: &str) -> String {
    let waypoints: Vec<String> = SQUARE
        .iter()
        .map(|[x, y, z]| format!("[{x}, {y}, {z}]"))
        .collect();
    format!(
        r#"
name = "mission-square"
seed = 7
duration_s = 30.0

[world]
bounds = {{ min = [-2.0, -2.0, 0.0], max = [2.0, 2.0, 2.5] }}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
[vehicles.sensors.mocap]
[vehicles.control]
kind = "mission"

[[processes]]
name = "mission-server"
role = "mission-server"

[mission]
leader = "qdrone"
waypoints = [{}]
takeoff_altitude_m = 1.0
waypoint_tolerance_m = 0.1
release_distance_m = 0.25
landing = [0.0, 0.0]

[[checks]]
name = "soft landing"
metric = "hard_contacts"
vehicle = "qdrone"
max = 0
{faults}
"#,
        waypoints.join(", ")
    )
}

fn read_json(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn log(run: &TestRun, process: &str) -> String {
    let path = run.lab_dir().join("logs").join(format!("{process}.log"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn floats(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// Runs the square mission through `lab` (which must succeed) and returns the
/// mission server's event file.
fn fly(run: &mut TestRun, faults: &str) -> Value {
    let path = run.write_scenario(&square_mission(faults));
    run.spawn("lab", run.lab_run(&path));
    let status = run.wait("lab");
    assert!(status.success(), "{}", run.console("lab"));
    read_json(&run.lab_dir().join("mission").join("events.json"))
}

/// Every waypoint released, then reached, in order and in sim time, each reach
/// within the tolerance of its waypoint, then the mission end and the landing.
fn assert_square_flown_in_order(file: &Value) {
    let events = file["events"].as_array().expect("events");
    let names: Vec<&str> = events
        .iter()
        .map(|e| e["event"].as_str().unwrap())
        .collect();
    let mut expected = vec!["takeoff_complete"];
    for _ in SQUARE {
        expected.extend(["waypoint_released", "waypoint_reached"]);
    }
    expected.extend(["mission_end_released", "landed"]);
    assert_eq!(names, expected, "{file:#}");
    assert_eq!(file["phase"], "landed", "{file:#}");
    let times: Vec<f64> = events.iter().map(|e| e["t_s"].as_f64().unwrap()).collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "events out of time order: {file:#}"
    );
    let indexed =
        |name: &str| -> Vec<&Value> { events.iter().filter(|e| e["event"] == name).collect() };
    for (i, (released, reached)) in indexed("waypoint_released")
        .into_iter()
        .zip(indexed("waypoint_reached"))
        .enumerate()
    {
        assert_eq!(released["index"], i, "{file:#}");
        assert_eq!(reached["index"], i, "{file:#}");
        // No follower, so no distance at release.
        assert_eq!(released["follower_distance_m"], Value::Null);
        let at = floats(&reached["position"]);
        let miss = at
            .iter()
            .zip(SQUARE[i])
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(miss <= 0.1, "waypoint {i} reached at {at:?}");
    }
}

/// The drone is down at the landing point (the centre), after a soft landing it
/// was ordered to make.
fn assert_landed_at_the_centre(run: &TestRun) {
    let drone_log = log(run, "qdrone");
    assert!(
        drone_log
            .lines()
            .any(|l| l.contains("landed: motors off") && l.contains("cause=Some(Ordered)")),
        "{drone_log}"
    );
    let state = run.lab_final_state();
    let drone = &state["vehicles"][0];
    let p = floats(&drone["position"]);
    assert!(p[2] < 0.05, "landed: {drone:#}");
    assert!(p[0].hypot(p[1]) < 0.05, "at the landing point: {drone:#}");
    assert_eq!(drone["hard_contacts"], 0, "{drone:#}");
}

#[test]
fn a_drone_flies_the_square_in_order_then_lands_at_the_centre() {
    let mut run = TestRun::new("missionsquare");
    let file = fly(&mut run, "");
    assert_square_flown_in_order(&file);
    assert_eq!(file["follower"], Value::Null);
    assert_eq!(file["leader_losses"], 0, "{file:#}");
    // The server's log carries each event with its sim time.
    let server_log = log(&run, "mission-server");
    let reached: Vec<&str> = server_log
        .lines()
        .filter(|l| l.contains("waypoint reached"))
        .collect();
    assert_eq!(reached.len(), SQUARE.len(), "{server_log}");
    assert!(reached.iter().all(|l| l.contains("sim_time_s=")));
    assert!(!log(&run, "qdrone").contains("datalink failsafe"));
    assert_landed_at_the_centre(&run);
}

#[test]
fn a_killed_server_resumes_the_mission_where_it_was_instead_of_flying_it_again() {
    let mut run = TestRun::new("missionresume");
    let kill = r#"
[[faults]]
at_s = 8.0
action = "kill"
process = "mission-server"
"#;
    let file = fly(&mut run, kill);
    // Every event once, in order, across the two incarnations: the replacement
    // released no waypoint a second time.
    assert_square_flown_in_order(&file);
    assert_eq!(file["incarnation"], 1, "{file:#}");
    let replaced_at = run
        .lab_events()
        .iter()
        .find(|e| e["event"] == "restart" && e["process"] == "mission-server")
        .map(|e| e["t_wall_s"].clone());
    assert!(replaced_at.is_some(), "the server was restarted");
    assert!(
        log(&run, "mission-server").contains("mission resumed from"),
        "{}",
        log(&run, "mission-server")
    );
    assert_landed_at_the_centre(&run);
}

#[test]
fn the_server_stops_ordering_while_the_drone_is_not_tracked_and_resumes_after() {
    let mut run = TestRun::new("missionlost");
    // The mission server loses the drone's mocap (the drone keeps its own) for 3 s
    // while the drone flies to waypoint 1: no more orders, so the drone's datalink
    // failsafe holds it; tracked again, the orders resume and the mission ends
    // normally.
    let faults = r#"
[[faults]]
at_s = 6.0
action = "partition"
link = "mocap -> mission-server"
for_s = 3.0
"#;
    let file = fly(&mut run, faults);
    assert_square_flown_in_order(&file);
    assert_eq!(file["leader_losses"], 1, "{file:#}");
    // The last pose before the cut is that of 5.99 s; older than 100 ms from 6.1 s
    // until the first one after it, at 9.0 s.
    assert_eq!(file["ticks_without_leader"], 290, "{file:#}");
    let server_log = log(&run, "mission-server");
    assert!(
        server_log.contains("leader not tracked: orders stopped sim_time_s=6.1\n"),
        "{server_log}"
    );
    assert!(
        server_log.contains("leader tracked again: orders resumed sim_time_s=9.0\n"),
        "{server_log}"
    );
    let drone_log = log(&run, "qdrone");
    let failsafe: Vec<&str> = drone_log
        .lines()
        .filter(|l| l.contains("datalink failsafe"))
        .collect();
    assert_eq!(failsafe.len(), 2, "{drone_log}");
    assert!(failsafe[0].contains("mode=Hold"), "{drone_log}");
    assert!(failsafe[1].contains("mode=Nominal"), "{drone_log}");
    assert_landed_at_the_centre(&run);
}

/// The summary's totals of the link `from -> to` on the drone's orders.
fn order_link<'a>(summary: &'a Value, from: &str) -> &'a Value {
    summary["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["service"] == "fleetlab/mission/qdrone" && l["from"] == from)
        .unwrap_or_else(|| panic!("no orders from {from} in {:#}", summary["links"]))
}

#[test]
fn orders_stamped_u64_max_by_a_foreign_sender_are_rejected_counted_and_the_real_ones_flown() {
    let mut run = TestRun::new("futureorders");
    // A second ground station orders the drone away every tick, each order
    // stamped u64::MAX: set aside until then, it would never be counted and, ahead
    // of the real server's orders, would hold them back for ever.
    let foreign = format!(
        r#"
[[processes]]
name = "foreign"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = ["--scenario", "{}", "--send-goto", "qdrone", "--goto", "1.5,1.5,2", "--stamp-ns", "{}"]
"#,
        run.lab_dir().with_file_name("scenario.toml").display(),
        u64::MAX
    );
    let file = fly(&mut run, &foreign);
    assert_square_flown_in_order(&file);
    assert_landed_at_the_centre(&run);
    let summary = run.lab_summary();
    let rejected = order_link(&summary, "foreign");
    assert_eq!(rejected["balanced"], true, "{rejected:#}");
    assert_eq!(rejected["complete"], true, "{rejected:#}");
    let taken = rejected["taken"].as_u64().unwrap();
    // Nearly every one of the 3001 sent (30 s at 100 Hz).
    assert!(taken > 2900, "{rejected:#}");
    assert_eq!(rejected["future_drops"], taken, "{rejected:#}");
    assert_eq!(rejected["delivered"], 0, "{rejected:#}");
    assert_eq!(rejected["held_at_end"], 0, "{rejected:#}");
    let real = order_link(&summary, "mission-server");
    assert_eq!(real["balanced"], true, "{real:#}");
    assert_eq!(real["future_drops"], 0, "{real:#}");
    // Before, the real orders taken in the tick they were sent waited behind the
    // foreign ones for ever: 1324 of 1502 were lost, seen as overflow.
    assert_eq!(real["overflow_drops"], 0, "{real:#}");
    assert_eq!(real["overflowed"], false, "{real:#}");
    assert_eq!(summary["links_overflowed"], 0, "{:#}", summary["links"]);
    let count = |key: &str| real[key].as_u64().unwrap();
    assert_eq!(
        count("delivered") + count("unseen"),
        count("sent"),
        "{real:#}"
    );
    // Each rejection is in the decision log, at the drone's present.
    let faults = std::fs::read_to_string(run.lab_dir().join("faults.jsonl")).unwrap();
    let logged: Vec<Value> = faults
        .lines()
        .map(|line| serde_json::from_str::<Value>(line).unwrap())
        .filter(|d| d["cause"] == "future_stamp")
        .collect();
    assert_eq!(logged.len() as u64, taken);
    assert!(logged.iter().all(|d| d["from"] == "foreign"
        && d["to"] == "qdrone"
        && d["stamp_ns"] == u64::MAX
        && d["t_ns"].as_u64().unwrap() <= 30_000_000_000));
}

#[test]
fn the_leader_follower_scenario_passes_its_checks() {
    let mut run = TestRun::new("leaderfollower");
    run.spawn(
        "lab",
        run.lab_run(&fleetlab_tests::scenario("leader-follower.toml")),
    );
    let status = run.wait("lab");
    assert!(status.success(), "{}", run.console("lab"));
    let summary = run.lab_summary();
    assert_eq!(summary["passed"], true, "{summary:#}");
    let names: Vec<&str> = summary["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 6, "{names:?}");
}

/// `(event, index or to, phase)` of each mission event of the `lab` run.
fn mission_events(run: &TestRun) -> Vec<(String, Value, Value)> {
    let file = read_json(&run.lab_dir().join("mission").join("events.json"));
    file["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let at = if e["event"] == "skipped" {
                e["to"].clone()
            } else {
                e["index"].clone()
            };
            (
                e["event"].as_str().unwrap().to_owned(),
                at,
                e["phase"].clone(),
            )
        })
        .collect()
}

#[test]
fn a_waypoint_the_follower_cannot_reach_stalls_the_mission_and_the_policy_decides_the_rest() {
    let blocked = fleetlab_tests::scenario("leader-follower-blocked-waypoint.toml");
    let text = std::fs::read_to_string(&blocked).unwrap();
    let stall_then = |policy: &str| {
        let mut run = TestRun::new(&format!("stall{policy}"));
        let path = run.write_scenario(&text.replace(
            r#"stall_policy = "skip""#,
            &format!(r#"stall_policy = "{policy}""#),
        ));
        run.spawn("lab", run.lab_run(&path));
        let status = run.wait("lab");
        let events = mission_events(&run);
        let stall = events
            .iter()
            .position(|(event, _, _)| event == "stalled")
            .unwrap_or_else(|| panic!("no stall: {events:?}"));
        // The stall is in the box's waypoint: reached by the drone, never released
        // by the rule because the QBot cannot come within 0.25 m.
        assert_eq!(events[stall].2, "waypoint", "{events:?}");
        assert!(events[..stall].contains(&("waypoint_reached".into(), 1.into(), Value::Null)));
        assert!(
            !events
                .iter()
                .any(|(e, i, _)| e == "waypoint_released" && *i == 2)
        );
        (status, events[stall + 1..].to_vec(), run.lab_summary())
    };

    let (status, after, summary) = stall_then("skip");
    assert!(status.success(), "{summary:#}");
    let names: Vec<&str> = after.iter().map(|(e, _, _)| e.as_str()).collect();
    assert_eq!(after[0].1, 2, "skipped to waypoint 2: {after:?}");
    assert_eq!(
        names,
        [
            "skipped",
            "waypoint_reached",
            "waypoint_released",
            "waypoint_reached",
            "mission_end_released",
            "landed"
        ]
    );

    let (status, after, summary) = stall_then("land");
    assert!(!status.success(), "waypoints 2 and 3 are never flown");
    assert_eq!(after[0], ("skipped".into(), Value::Null, Value::Null));
    assert_eq!(after.last().unwrap().0, "landed", "{after:?}");
    assert_eq!(
        fleetlab_tests::check(&summary, "the drone lands at the centre")["passed"],
        true
    );

    // The thesis's server waits for ever: the stall is reported, nothing else.
    let (status, after, summary) = stall_then("report");
    assert!(!status.success());
    assert!(after.is_empty(), "{after:?}");
    assert_eq!(
        fleetlab_tests::check(&summary, "the mission ends")["passed"],
        false
    );
}
