//! lidar-tree-avoidance-sdnlc on the real binaries through `lab`: the world's
//! Sweep scans the trunks, the companion board filters each lap (eq. 12) and
//! writes it to the autopilot's serial port, the lab times the port as the
//! Pixhawk reads it (115 200 Bd, 50 Hz, 50 µs), and the autopilot flies round
//! the trees on GPS and the barometer under the SDNLC.

use fleetlab_tests::{TestRun, check, scenario};
use serde_json::Value;

fn events(run: &TestRun) -> Vec<Value> {
    let path = run
        .lab_dir()
        .join("tree-avoidance")
        .join("x550-events.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let log: Value = serde_json::from_str(&text).expect("events JSON");
    log["events"].as_array().expect("events").clone()
}

#[test]
fn the_x550_flies_round_the_papers_trees_on_laps_one_and_a_half_seconds_late() {
    let mut run = TestRun::new("lidartrees");
    let summary = run.lab_run_passing(&scenario("lidar-trees/lidar-trees.toml"));
    let report = &summary["tree_avoidance"];
    // The first repulsion is from the tree at (5.6, 1.7), as the autopilot
    // located it on its GPS estimate (the NEO-M8N's bias: within 1.5 m).
    let first = &report["first_repulsion"]["obstacle"];
    let (x, y) = (first[0].as_f64().unwrap(), first[1].as_f64().unwrap());
    assert!((x - 5.6).hypot(y - 1.7) < 1.5, "{report:#}");
    let delay = check(&summary, "the laps reach the autopilot")["value"]
        .as_f64()
        .unwrap();
    assert!((1.0..2.0).contains(&delay), "{delay}");

    // Every lap the autopilot read is the companion's lap of that time, all of
    // its points intact; the laps written while the port was busy were skipped
    // by the writer, and the link report counts them.
    let companion = std::fs::read_to_string(
        run.lab_dir()
            .join("tree-avoidance")
            .join("x550-companion.csv"),
    )
    .unwrap();
    let kept: Vec<(f64, u64)> = companion
        .lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            (f[0].parse().unwrap(), f[3].parse().unwrap())
        })
        .collect();
    let laps: Vec<Value> = events(&run)
        .into_iter()
        .filter(|e| e["event"] == "lap")
        .collect();
    assert!(laps.len() > 50);
    for lap in &laps {
        let sent = lap["sent_s"].as_f64().unwrap();
        let (_, points) = kept
            .iter()
            .find(|(t, _)| (t - sent).abs() < 1e-6)
            .unwrap_or_else(|| panic!("no companion lap at {sent} s"));
        assert_eq!(lap["points"].as_u64(), Some(*points), "{lap}");
        assert_eq!(lap["corrupt"].as_u64(), Some(0));
        assert_eq!(lap["complete"], true);
        // A lap with points takes 6 bytes each, plus its end, at 28.8 B/s.
        let reading_s = lap["t_s"].as_f64().unwrap() - sent;
        let expected = 6.0 * (*points as f64 + 1.0) / 28.8;
        assert!(
            (reading_s - expected).abs() < 0.045,
            "{reading_s} vs {expected}"
        );
    }
    let links: Value = serde_json::from_str(
        &std::fs::read_to_string(run.lab_dir().join("links").join("x550.0.json")).unwrap(),
    )
    .unwrap();
    let serial = links["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["class"] == "serial")
        .expect("the serial link's report");
    assert_eq!(serial["sender"], "x550-companion");
    assert_eq!(
        serial["queue_drops"].as_u64().unwrap()
            + serial["delivered"].as_u64().unwrap()
            + serial["held"].as_u64().unwrap(),
        serial["taken"].as_u64().unwrap(),
        "{serial:#}"
    );
    assert!(
        serial["queue_drops"].as_u64().unwrap() > 0,
        "the writer blocked"
    );
}

#[test]
fn without_the_serial_delay_the_laps_arrive_within_a_poll_and_the_trunks_are_kept_farther() {
    let mut run = TestRun::new("lidarnodelay");
    let summary = run.lab_run_passing(&scenario("lidar-trees/lidar-trees-no-delay.toml"));
    let farther = check(&summary, "without the delay");
    assert!(
        farther["value"].as_f64().unwrap() > farther["compared"].as_f64().unwrap(),
        "{farther:#}"
    );
    assert!(
        run.lab_dir()
            .join("compared/lidar-trees/summary.json")
            .exists()
    );
}
