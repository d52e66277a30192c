//! The lab network on the real binaries: loss, delay, reordering, rate limits and
//! partitions as the receiving process sees them, the accounting of every sample in
//! `summary.json`, and the decision log.
//!
//! Each run has a QDrone standing on the floor (no controller) whose motion capture
//! publishes at 100 Hz, and `fleetlab-probe` processes, lockstep participants that
//! record every pose their link delivers. Each probe has its own link profile.

use std::collections::BTreeMap;
use std::path::Path;

use fleetlab_tests::TestRun;
use serde_json::Value;

const TICK_NS: u64 = 10_000_000;

/// A delivered sample as a probe recorded it.
#[derive(Debug, Clone, Copy)]
struct Delivery {
    seq: u64,
    stamp_ns: u64,
    delivered_ns: u64,
    points: usize,
}

fn deliveries(run: &TestRun, probe: &str) -> Vec<Delivery> {
    let path = run.lab_dir().join("probe").join(format!("{probe}.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            Delivery {
                seq: f[0].parse().unwrap(),
                stamp_ns: f[1].parse().unwrap(),
                delivered_ns: f[2].parse().unwrap(),
                points: f[3].parse().unwrap(),
            }
        })
        .collect()
}

/// A scenario with the standing QDrone, `profiles` and one probe per
/// `(name, probe arguments, profile)`, linked from `sender`.
fn scenario(
    path_of_scenario: &Path,
    duration_s: f64,
    sensors: &str,
    profiles: &str,
    probes: &[(&str, &str, &str, &str)],
    extra: &str,
) -> String {
    let mut text = format!(
        r#"
name = "network"
seed = 11
duration_s = {duration_s}

[world]
bounds = {{ min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }}

[[vehicles]]
name = "qdrone"
model = "qdrone"
initial = {{ position = [0.0, 0.0, 0.0] }}
{sensors}

{profiles}
{extra}
"#
    );
    let scenario = path_of_scenario.display();
    for (name, args, sender, profile) in probes {
        let args: Vec<String> = ["--scenario", &scenario.to_string()]
            .into_iter()
            .map(str::to_owned)
            .chain(args.split_whitespace().map(str::to_owned))
            .map(|a| format!("{a:?}"))
            .collect();
        text.push_str(&format!(
            r#"
[[processes]]
name = "{name}"
role = "service"
binary = "fleetlab-probe"
lockstep = true
args = [{}]
"#,
            args.join(", ")
        ));
        if !profile.is_empty() {
            text.push_str(&format!(
                "\n[[network.links]]\nlink = \"{sender} -> {name}\"\nprofile = \"{profile}\"\n"
            ));
        }
    }
    text
}

fn run_lab(run: &mut TestRun, text: &str, path: &Path) -> Value {
    std::fs::write(path, text).unwrap();
    run.lab_run_passing(path)
}

/// The summary's totals of the link `from -> to`.
fn link<'a>(summary: &'a Value, from: &str, to: &str) -> &'a Value {
    summary["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["from"] == from && l["to"] == to)
        .unwrap_or_else(|| panic!("no link {from} -> {to} in {:#}", summary["links"]))
}

fn count(value: &Value, key: &str) -> u64 {
    value[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} in {value:#}"))
}

/// Every sample of the link is accounted for, and the receiver saw all of them but
/// `unseen`: `received = sent − unseen − injected drops − future drops − overflow
/// drops + duplicates`, where the receiver's own record gives `received`.
fn assert_balanced(link: &Value, deliveries: &[Delivery], unseen: u64) {
    assert_eq!(link["balanced"], true, "{link:#}");
    assert_eq!(count(link, "unseen"), unseen, "{link:#}");
    let received = deliveries.len() as u64 + count(link, "held_at_end");
    assert_eq!(
        received,
        count(link, "sent")
            - unseen
            - count(link, "injected_drops")
            - count(link, "future_drops")
            - count(link, "overflow_drops")
            + count(link, "duplicated"),
        "{link:#}"
    );
}

/// Lengths of the runs of consecutive lost sequence numbers below `end`.
fn burst_lengths(deliveries: &[Delivery], end: u64) -> Vec<u64> {
    let mut bursts = Vec::new();
    let mut expected = 0;
    for seq in deliveries.iter().map(|d| d.seq).chain([end]) {
        if seq > expected {
            bursts.push(seq - expected);
        }
        expected = seq + 1;
    }
    bursts
}

#[test]
fn loss_models_on_a_100_hz_pose_link_match_their_statistics_and_every_sample_is_accounted() {
    let mut run = TestRun::new("loss");
    let path = run.lab_dir().with_extension("toml");
    let profiles = r#"
[network.profiles.bernoulli_20]
loss = { model = "bernoulli", p = 0.2 }
[network.profiles.bursty_wifi]
loss = { model = "gilbert_elliott", p = 0.02, r = 0.25 }
"#;
    let text = scenario(
        &path,
        100.0,
        "[vehicles.sensors.mocap]",
        profiles,
        &[
            (
                "bernoulli",
                "--record-mocap qdrone",
                "mocap",
                "bernoulli_20",
            ),
            ("gilbert", "--record-mocap qdrone", "mocap", "bursty_wifi"),
        ],
        "",
    );
    let summary = run_lab(&mut run, &text, &path);

    let bernoulli = deliveries(&run, "bernoulli");
    let link_b = link(&summary, "mocap", "bernoulli");
    let sent = count(link_b, "sent");
    assert!(sent >= 10_000, "{link_b:#}");
    assert_balanced(link_b, &bernoulli, 0);
    let loss = 1.0 - bernoulli.len() as f64 / sent as f64;
    // 4 standard deviations of a binomial proportion.
    let sigma = (0.2f64 * 0.8 / sent as f64).sqrt();
    assert!((loss - 0.2).abs() < 4.0 * sigma, "Bernoulli loss {loss}");

    let gilbert = deliveries(&run, "gilbert");
    let link_g = link(&summary, "mocap", "gilbert");
    assert_balanced(link_g, &gilbert, 0);
    let sent = count(link_g, "sent");
    let loss = 1.0 - gilbert.len() as f64 / sent as f64;
    // Stationary loss p / (p + r) = 0.074; bursts are geometric with mean 1/r = 4.
    let bursts = burst_lengths(&gilbert, sent);
    let mean_burst = bursts.iter().sum::<u64>() as f64 / bursts.len() as f64;
    assert!(
        (loss - 0.02 / 0.27).abs() < 0.03,
        "Gilbert-Elliott loss {loss}"
    );
    let burst_sigma = (0.75f64).sqrt() / 0.25 / (bursts.len() as f64).sqrt();
    assert!(
        (mean_burst - 4.0).abs() < 4.0 * burst_sigma,
        "mean burst {mean_burst} over {} bursts",
        bursts.len()
    );
    // Bernoulli losses come mostly alone: mean run 1 / (1 - p) = 1.25.
    let bernoulli_bursts = burst_lengths(&bernoulli, count(link_b, "sent"));
    let mean = bernoulli_bursts.iter().sum::<u64>() as f64 / bernoulli_bursts.len() as f64;
    assert!((mean - 1.25).abs() < 0.1, "Bernoulli mean run {mean}");

    // The decision log has one line per injected drop, for each link.
    let log = std::fs::read_to_string(run.lab_dir().join("faults.jsonl")).unwrap();
    let mut drops: BTreeMap<String, u64> = BTreeMap::new();
    for line in log.lines() {
        let decision: Value = serde_json::from_str(line).unwrap();
        if decision["fate"] == "drop" {
            *drops
                .entry(decision["to"].as_str().unwrap().to_owned())
                .or_default() += 1;
        }
    }
    assert_eq!(drops["bernoulli"], count(link_b, "injected_drops"));
    assert_eq!(drops["gilbert"], count(link_g, "injected_drops"));
    assert_eq!(summary["faults"], drops.values().sum::<u64>());
    assert!(run.lab_dir().join("plots").join("links.svg").is_file());
}

#[test]
fn delay_profiles_delay_by_sim_time_and_reorder_only_when_allowed() {
    let mut run = TestRun::new("delay");
    let path = run.lab_dir().with_extension("toml");
    let profiles = r#"
[network.profiles.sdnlc_delay]
delay = { base_s = 1.5 }
[network.profiles.jitter_any_order]
delay = { base_s = 1.5, jitter_s = 0.02 }
order = "any"
[network.profiles.jitter_fifo]
delay = { base_s = 1.5, jitter_s = 0.02 }
"#;
    let text = scenario(
        &path,
        20.0,
        "[vehicles.sensors.mocap]",
        profiles,
        &[
            ("fixed", "--record-mocap qdrone", "mocap", "sdnlc_delay"),
            (
                "reorder",
                "--record-mocap qdrone",
                "mocap",
                "jitter_any_order",
            ),
            ("fifo", "--record-mocap qdrone", "mocap", "jitter_fifo"),
            ("direct", "--record-mocap qdrone", "mocap", ""),
        ],
        "",
    );
    let summary = run_lab(&mut run, &text, &path);

    let direct = deliveries(&run, "direct");
    assert!(direct.iter().all(|d| d.delivered_ns == d.stamp_ns));
    let fixed = deliveries(&run, "fixed");
    assert!(!fixed.is_empty());
    assert!(
        fixed
            .iter()
            .all(|d| d.delivered_ns - d.stamp_ns == 1_500_000_000),
        "every sample exactly 1.5 s late"
    );
    // The last 1.5 s of samples are still in flight when the run ends.
    let fixed_link = link(&summary, "mocap", "fixed");
    assert_balanced(fixed_link, &fixed, 0);
    assert_eq!(count(fixed_link, "held_at_end"), 150, "{fixed_link:#}");

    for probe in ["reorder", "fifo"] {
        let got = deliveries(&run, probe);
        // Released within ±20 ms of 1.5 s, seen at the next tick.
        for d in &got {
            let late = d.delivered_ns - d.stamp_ns;
            assert!(
                (1_480_000_000..=1_520_000_000 + TICK_NS).contains(&late),
                "{probe}: {d:?}"
            );
        }
        assert_balanced(link(&summary, "mocap", probe), &got, 0);
    }
    let reordered = |got: &[Delivery]| got.windows(2).filter(|w| w[1].seq < w[0].seq).count();
    assert!(reordered(&deliveries(&run, "reorder")) > 100);
    assert_eq!(reordered(&deliveries(&run, "fifo")), 0);
    assert_eq!(count(link(&summary, "mocap", "fifo"), "reordered"), 0);
    assert!(count(link(&summary, "mocap", "reorder"), "reordered") > 100);
}

#[test]
fn a_rate_limit_on_a_point_cloud_link_spaces_clouds_by_their_size() {
    let mut run = TestRun::new("rate");
    let path = run.lab_dir().with_extension("toml");
    // 160 × 120 points of 16 bytes: 307 200 bytes and the cloud header per cloud,
    // 5 clouds/s offered to a 1 MB/s link with a 2 MB queue.
    let sensors = r#"
[vehicles.sensors.depth_camera]
rate_hz = 5.0
width = 160
height = 120
"#;
    let profiles = r#"
[network.profiles.one_megabyte]
rate = { bytes_per_s = 1000000, queue_bytes = 2000000 }
"#;
    let text = scenario(
        &path,
        10.0,
        sensors,
        profiles,
        &[
            ("relay", "--relay-cloud qdrone --cloud-points 19200", "", ""),
            (
                "ground",
                "--record-downlink qdrone",
                "relay",
                "one_megabyte",
            ),
        ],
        "",
    );
    let summary = run_lab(&mut run, &text, &path);
    let clouds = deliveries(&run, "ground");
    assert!(clouds.len() >= 10, "{clouds:?}");
    assert!(clouds.iter().all(|c| c.points == 19_200));
    let cloud_s = (19_200 * 16) as f64 / 1e6;
    // Back to back on the link: one cloud's transmission time apart, to the tick.
    for pair in clouds.windows(2).skip(1) {
        let gap_s = (pair[1].delivered_ns - pair[0].delivered_ns) as f64 * 1e-9;
        assert!(
            (gap_s - cloud_s).abs() <= 0.011,
            "gap {gap_s} s in {clouds:?}"
        );
    }
    // The backlog grows by 0.107 s of traffic per cloud and overflows the queue. The
    // relay's cloud of the final tick would arrive after the run: unseen.
    let downlink = link(&summary, "relay", "ground");
    assert!(count(downlink, "queue_drops") > 0, "{downlink:#}");
    assert_balanced(downlink, &clouds, 1);
}

#[test]
fn partitions_drop_or_hold_and_release_what_was_sent_while_they_lasted() {
    let mut run = TestRun::new("partition");
    let path = run.lab_dir().with_extension("toml");
    let faults = r#"
[[faults]]
at_s = 2.0
action = "partition"
link = "mocap -> dropped"
for_s = 1.0

[[faults]]
at_s = 2.0
action = "partition"
link = "mocap -> held"
for_s = 1.0
mode = "hold"
"#;
    let text = scenario(
        &path,
        5.0,
        "[vehicles.sensors.mocap]",
        "",
        &[
            ("dropped", "--record-mocap qdrone", "mocap", ""),
            ("held", "--record-mocap qdrone", "mocap", ""),
        ],
        faults,
    );
    let summary = run_lab(&mut run, &text, &path);
    let during = |d: &Delivery| (2_000_000_000..3_000_000_000).contains(&d.stamp_ns);
    let dropped = deliveries(&run, "dropped");
    assert!(!dropped.iter().any(during));
    assert_eq!(
        count(link(&summary, "mocap", "dropped"), "outage_drops"),
        100
    );
    assert_balanced(link(&summary, "mocap", "dropped"), &dropped, 0);
    let held = deliveries(&run, "held");
    let released: Vec<&Delivery> = held.iter().filter(|d| during(d)).collect();
    assert_eq!(released.len(), 100);
    assert!(released.iter().all(|d| d.delivered_ns == 3_000_000_000));
    assert_balanced(link(&summary, "mocap", "held"), &held, 0);
}
