//! ugv-uav-path-following-landing on the real binaries through `lab`: the ground
//! station reads both vehicles' motion capture and commands the Pioneer and the
//! Bebop over the lab's Wi-Fi; touchdown, riding and take-off go through the
//! world's contact model.

use fleetlab_tests::{TestRun, check, scenario};
use serde_json::Value;

/// `(t_s, [x, y, z])` of one vehicle, every tick, from the `lab` run's truth.
fn track(run: &TestRun, vehicle: &str) -> Vec<(f64, [f64; 3])> {
    let path = run.lab_dir().join("world").join("truth.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|line| line.split(',').collect::<Vec<_>>())
        .filter(|f| f[1] == vehicle)
        .map(|f| {
            let n = |i: usize| f[i].parse::<f64>().expect("number");
            (n(0), [n(2), n(3), n(4)])
        })
        .collect()
}

fn at(track: &[(f64, [f64; 3])], t_s: f64) -> [f64; 3] {
    track
        .iter()
        .find(|(t, _)| *t >= t_s)
        .map_or_else(|| track.last().expect("a track").1, |(_, p)| *p)
}

fn horizontal(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The Pioneer's speed over the 0.2 s after `t_s`, on the truth.
fn speed(track: &[(f64, [f64; 3])], t_s: f64) -> f64 {
    horizontal(at(track, t_s + 0.2), at(track, t_s)) / 0.2
}

const PIONEER_TOP_M: f64 = 0.237;

#[test]
fn the_cautious_formation_follows_the_figure_eight_and_lands_on_the_static_ugv() {
    let mut run = TestRun::new("pfeq20");
    let summary = run.lab_run_passing(&scenario("path-following/path-following-eq20-0.45.toml"));
    let report = &summary["path_following"];
    assert_eq!(
        report["touchdowns"].as_array().unwrap().len(),
        1,
        "{report:#}"
    );
    assert!(report["path_deviation_m"]["max"].as_f64().unwrap() < 0.2);
    // Eq. (20) slowed the robot in the bends: V_d logged below V_dmax.
    let station =
        std::fs::read_to_string(run.lab_dir().join("path-following").join("station.csv")).unwrap();
    let header: Vec<&str> = station.lines().next().unwrap().split(',').collect();
    let v_d = header.iter().position(|h| *h == "v_d_mps").unwrap();
    let slowest = station
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(v_d)?.parse::<f64>().ok())
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    assert!(slowest < 0.45 / 1.5, "V_d never below {slowest}");
    // The ordering claim ran the 0.50 scenario with the same seed beside this run.
    let ordering = check(&summary, "ñ max with eq. (20)");
    assert!(
        ordering["compared"].as_f64().unwrap() > ordering["value"].as_f64().unwrap(),
        "{ordering:#}"
    );
    assert!(
        run.lab_dir()
            .join("compared/path-following-0.50/summary.json")
            .exists()
    );
    // The drone rests on the Pioneer's top, centred, at the end.
    let (bebop, pioneer) = (track(&run, "bebop"), track(&run, "pioneer"));
    let end = bebop.last().unwrap().0;
    let (b, p) = (at(&bebop, end), at(&pioneer, end));
    assert!((b[2] - PIONEER_TOP_M).abs() < 0.005, "bebop at {b:?}");
    assert!(horizontal(b, p) < 0.067, "bebop {b:?}, pioneer {p:?}");
    for plot in ["path-following.svg", "path-following.png"] {
        assert!(run.lab_dir().join("plots").join(plot).exists(), "{plot}");
    }
}

#[test]
fn the_drone_lands_on_the_moving_ugv_rides_it_takes_off_from_it_and_lands_again() {
    let mut run = TestRun::new("pfmoving");
    run.spawn(
        "lab",
        run.lab_run(&scenario("path-following/landing-moving-ugv.toml")),
    );
    run.wait("lab");
    let summary = run.lab_summary();
    let report = &summary["path_following"];
    let touchdowns = report["touchdowns"].as_array().unwrap();
    let rides = report["rides"].as_array().unwrap();
    // At rest on the robot from the start, then two touchdowns, no bounce.
    assert_eq!(touchdowns.len(), 2, "{report:#}");
    assert_eq!(rides.len(), 3, "{report:#}");
    let pioneer = track(&run, "pioneer");
    let bebop = track(&run, "bebop");
    let first = touchdowns[0]["t_s"].as_f64().unwrap();
    let (ride_from, ride_to) = (rides[1][0].as_f64().unwrap(), rides[1][1].as_f64().unwrap());
    assert_eq!(ride_from, first);
    // The robot drove at V_d ≈ 0.5 m/s (eq. 20 in the bends) under the landing drone.
    assert!(speed(&pioneer, first) > 0.15, "{}", speed(&pioneer, first));
    // Riding: carried by the robot, resting on its top, for the step's 10 s
    // (plus the station's land detection), and off it while it still drives.
    assert!(ride_to - ride_from > 10.0 && ride_to - ride_from < 11.5);
    let mid = 0.5 * (ride_from + ride_to);
    assert!((at(&bebop, mid)[2] - PIONEER_TOP_M).abs() < 0.005);
    assert!(horizontal(at(&bebop, mid), at(&pioneer, mid)) < 0.1);
    assert!(horizontal(at(&bebop, ride_to), at(&bebop, ride_from)) > 1.0);
    assert!(speed(&pioneer, ride_to) > 0.15);
    // The final landing is on the robot stopped, and the drone stays there.
    let last = touchdowns[1]["t_s"].as_f64().unwrap();
    assert!(speed(&pioneer, last) < 0.02, "{}", speed(&pioneer, last));
    assert!(rides[2][1].as_f64().unwrap() >= 99.9);
    for name in [
        "the drone touches down 2×",
        "each touchdown is centred",
        "every step of the mission",
        "no hard contact",
        "the formation follows the path",
    ] {
        assert_eq!(check(&summary, name)["passed"], true, "{name}");
    }
}

#[test]
fn a_silent_ground_station_stops_the_pioneer_and_the_bebop_hovers_then_lands() {
    let mut run = TestRun::new("pfsilent");
    let path = scenario("path-following/path-following-0.45.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[faults]]\nat_s = 10.0\naction = \"pause\"\nprocess = \"ground-station\"\nfor_s = 30.0\n";
    let path = run.write_scenario(&text);
    run.spawn("lab", run.lab_run(&path));
    run.wait("lab");
    let (pioneer, bebop) = (track(&run, "pioneer"), track(&run, "bebop"));
    // The commands stop at 10 s: after their 0.5 s age the robot stops…
    assert!(speed(&pioneer, 9.0) > 0.1);
    for t_s in [12.0, 15.0, 30.0] {
        assert!(speed(&pioneer, t_s) < 0.01, "moving at {t_s} s");
    }
    // …the drone hovers where it was (the datalink hold, 1 s + 5 s)…
    let hover = at(&bebop, 12.0);
    assert!(hover[2] > 1.0 && horizontal(at(&bebop, 15.5), hover) < 0.3);
    // …then lands, on whatever is under it, softly.
    assert!(at(&bebop, 30.0)[2] < 0.3, "{:?}", at(&bebop, 30.0));
    let log = std::fs::read_to_string(run.lab_dir().join("logs").join("bebop.log")).unwrap();
    assert!(
        log.contains("mode=Hold") && log.contains("mode=Land"),
        "{log}"
    );
    assert_eq!(check(&run.lab_summary(), "no hard contact")["passed"], true);
}

#[test]
fn a_killed_ground_station_goes_on_with_the_mission_instead_of_starting_it_over() {
    let mut run = TestRun::new("pfrestart");
    let path = scenario("path-following/landing-moving-ugv.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[faults]]\nat_s = 15.0\naction = \"kill\"\nprocess = \"ground-station\"\n";
    let path = run.write_scenario(&text);
    run.spawn("lab", run.lab_run(&path));
    run.wait("lab");
    let events: Value = serde_json::from_str(
        &std::fs::read_to_string(run.lab_dir().join("path-following/events.json")).unwrap(),
    )
    .unwrap();
    let events = events["events"].as_array().unwrap();
    let steps: Vec<u64> = events
        .iter()
        .filter(|e| e["event"] == "step_started")
        .map(|e| e["step"].as_u64().unwrap())
        .collect();
    // Every step once, in order, across the two incarnations, the restart marked.
    assert_eq!(steps, [0, 1, 2, 3, 4], "{events:#?}");
    assert_eq!(
        events.iter().filter(|e| e["event"] == "restarted").count(),
        1,
        "{events:#?}"
    );
    let summary = run.lab_summary();
    assert_eq!(
        summary["processes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == "ground-station")
            .unwrap()["restarts"],
        1
    );
    for name in [
        "the drone touches down 2×",
        "no hard contact",
        "every step of the mission",
    ] {
        assert_eq!(check(&summary, name)["passed"], true, "{name}: {summary:#}");
    }
}
