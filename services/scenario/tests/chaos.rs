//! Chaos campaigns: the draw is deterministic in the seed, stays inside what the
//! file declares, resolves into plain `[[faults]]`, and bad declarations are
//! located errors.

use scenario::{FaultAction, Scenario};

fn leader_follower() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/leader-follower.toml"
    );
    std::fs::read_to_string(path).unwrap()
}

const CAMPAIGN: &str = r#"
[chaos]
from_s = 2.0
until_s = 25.0

[[chaos.faults]]
action = "kill"
count = [1, 3]
processes = ["qdrone", "mission-server"]

[[chaos.faults]]
action = "pause"
count = [0, 2]
for_s = [0.1, 1.5]

[[chaos.faults]]
action = "partition"
count = [1, 1]
links = ["mission-server <-> *", "mocap -> qbot"]
for_s = [0.5, 2.0]
mode = "hold"
"#;

fn campaign() -> (String, Scenario) {
    let text = leader_follower() + CAMPAIGN;
    let scenario = Scenario::from_str(&text, "lf.toml").unwrap_or_else(|e| panic!("{e}"));
    (text, scenario)
}

fn resolved(seed: u64) -> Scenario {
    let (text, scenario) = campaign();
    let resolved = scenario.resolve(&text, "lf.toml", seed).unwrap();
    Scenario::from_str(&resolved, "resolved.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_same_seed_draws_the_same_faults_and_another_seed_others() {
    assert_eq!(resolved(4).faults, resolved(4).faults);
    assert_ne!(resolved(4).faults, resolved(5).faults);
    let once = resolved(4);
    assert!(once.chaos.is_none(), "a resolved scenario draws nothing");
    let (text, _) = campaign();
    let again = once.resolve(&text.replace(CAMPAIGN, ""), "x.toml", 4);
    assert!(again.is_ok());
}

#[test]
fn every_draw_stays_inside_its_declaration() {
    let mut kills_seen = [0usize; 4];
    let mut paused = std::collections::BTreeSet::new();
    for seed in 0..200 {
        let faults = resolved(seed).faults;
        let of = |action| faults.iter().filter(|f| f.action == action).count();
        let kills = of(FaultAction::Kill);
        assert!((1..=3).contains(&kills), "seed {seed}: {kills} kills");
        kills_seen[kills] += 1;
        assert!(of(FaultAction::Pause) <= 2);
        assert_eq!(of(FaultAction::Partition), 1);
        for f in &faults {
            assert!((2.0..25.0).contains(&f.at_s), "seed {seed}: {f:?}");
            assert_eq!((f.at_s * 1000.0).round() / 1000.0, f.at_s, "whole ms");
            match f.action {
                FaultAction::Kill => {
                    let p = f.process.as_deref().unwrap();
                    assert!(p == "qdrone" || p == "mission-server", "{p}");
                    assert!(f.for_s.is_none());
                }
                FaultAction::Pause => {
                    let p = f.process.as_deref().unwrap();
                    assert_ne!(p, "world", "the world takes no process faults");
                    paused.insert(p.to_owned());
                    assert!((0.1..=1.5).contains(&f.for_s.unwrap()));
                }
                FaultAction::Partition => {
                    let l = f.link.as_deref().unwrap();
                    assert!(l == "mission-server <-> *" || l == "mocap -> qbot", "{l}");
                    assert!((0.5..=2.0).contains(&f.for_s.unwrap()));
                    assert_eq!(f.mode, Some(netem::OutageMode::Hold));
                }
                other => panic!("drew {other:?}"),
            }
        }
    }
    assert!(kills_seen[1..].iter().all(|&n| n > 20), "{kills_seen:?}");
    // With no `processes`, pauses are drawn from every process but the world.
    let all: std::collections::BTreeSet<String> = ["mission-server", "qbot", "qdrone"]
        .map(String::from)
        .into();
    assert_eq!(paused, all);
}

#[test]
fn chaos_does_not_move_a_generated_scene() {
    let (text, _) = campaign();
    let field = r#"
[[generate.obstacles]]
kind = "cylinder"
count = 2
region = { min = [-2.5, -1.5], max = [2.5, 1.5] }
size_m = [0.1, 0.2]
height_m = [1.5, 2.0]
"#;
    let obstacles = |text: &str| {
        let scenario = Scenario::from_str(text, "x.toml").unwrap_or_else(|e| panic!("{e}"));
        let resolved = scenario.resolve(text, "x.toml", 9).unwrap();
        Scenario::from_str(&resolved, "r.toml")
            .unwrap()
            .world
            .obstacles
    };
    assert_eq!(
        obstacles(&(text.clone() + field)),
        obstacles(&(text.replace(CAMPAIGN, "") + field))
    );
}

#[test]
fn bad_campaigns_are_located_errors() {
    let cases = [
        (
            "action = \"kill\"",
            "action = \"crash_loop\"",
            "chaos.faults[0].action",
            "chaos draws kill, terminate, pause, partition",
        ),
        (
            "count = [1, 3]",
            "count = [3, 1]",
            "chaos.faults[0].count",
            "min <= max",
        ),
        (
            "count = [1, 3]",
            "count = [1, 300]",
            "chaos.faults[0].count",
            "<= 100",
        ),
        (
            "processes = [\"qdrone\", \"mission-server\"]",
            "processes = [\"qdrone\", \"world\"]",
            "chaos.faults[0].processes[1]",
            "cannot take process faults",
        ),
        (
            "processes = [\"qdrone\", \"mission-server\"]",
            "processes = [\"nobody\"]",
            "chaos.faults[0].processes[0]",
            "no process \"nobody\"",
        ),
        (
            "processes = [\"qdrone\", \"mission-server\"]",
            "for_s = [1.0, 2.0]",
            "chaos.faults[0].for_s",
            "does not apply",
        ),
        (
            "for_s = [0.1, 1.5]",
            "for_s = [1.5, 0.1]",
            "chaos.faults[1].for_s",
            "0 < min <= max",
        ),
        ("for_s = [0.1, 1.5]", "", "chaos.faults[1]", "needs `for_s`"),
        (
            "links = [\"mission-server <-> *\", \"mocap -> qbot\"]",
            "",
            "chaos.faults[2]",
            "needs `links`",
        ),
        (
            "\"mocap -> qbot\"",
            "\"mocap -> nobody\"",
            "chaos.faults[2].links[1]",
            "nobody",
        ),
        (
            "until_s = 25.0",
            "until_s = 1.0",
            "chaos.until_s",
            "must be > chaos.from_s",
        ),
        (
            "from_s = 2.0",
            "from_s = 40.0",
            "chaos.from_s",
            "must be in [0, 30)",
        ),
    ];
    for (from, to, field, message) in cases {
        let text = (leader_follower() + CAMPAIGN).replacen(from, to, 1);
        let errors = match Scenario::from_str(&text, "lf.toml") {
            Ok(_) => panic!("{to}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            errors.contains(field) && errors.contains(message),
            "{to}: {errors}"
        );
        assert!(errors.starts_with("lf.toml:"), "{errors}");
    }
}
