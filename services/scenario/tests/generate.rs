//! Generated scenes: the draw is deterministic in the seed, different seeds give
//! different scenes, and every drawn scene honours its constraints.

use scenario::{Control, Footprint, Obstacle, Scenario};

/// A 10 × 8 m field with a fixed column, a drone holding a point drawn in a corner,
/// a ground robot whose start is drawn, and a field of boxes, cylinders and walls
/// between them.
const FIELD: &str = r#"name = "field"
duration_s = 1.0
seed = 3

[world]
bounds = { min = [-5.0, -4.0, 0.0], max = [5.0, 4.0, 3.0] }
obstacles = [{ kind = "cylinder", base = [0.0, 0.0], radius = 0.3, height = 2.0 }]

[[vehicles]]
name = "drone"
model = "qdrone"
initial = { position = [-4.0, -3.0, 0.0] }
[vehicles.sensors.mocap]
rate_hz = 100.0
[vehicles.control]
kind = "position-hold"
setpoint = [4.0, 3.0, 1.0]

[[vehicles]]
name = "rover"
model = "qbot2e"
initial = { position = [4.0, -3.0, 0.0] }

[[generate.starts]]
vehicle = "rover"
region = { min = [2.0, -3.5], max = [4.5, -1.0] }
yaw_deg = [0.0, 360.0]
clearance_m = 0.6

[[generate.points]]
point = "vehicles[0].control.setpoint"
region = { min = [2.5, 1.5], max = [4.5, 3.5] }

[[generate.obstacles]]
kind = "box"
count = 5
region = { min = [-4.5, -3.5], max = [4.5, 3.5] }
size_m = [0.2, 0.8]
height_m = [0.3, 1.5]
min_gap_m = 0.6
keep_out_m = 0.8

[[generate.obstacles]]
kind = "cylinder"
count = 4
region = { min = [-4.5, -3.5], max = [4.5, 3.5] }
size_m = [0.1, 0.4]
height_m = [1.0, 2.5]
min_gap_m = 0.6

[[generate.obstacles]]
kind = "wall"
count = 2
region = { min = [-4.5, -3.5], max = [4.5, 3.5] }
size_m = [1.0, 2.0]
height_m = [0.5, 1.0]
min_gap_m = 0.6
"#;

fn load(text: &str) -> Scenario {
    Scenario::from_str(text, "field.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn resolved(seed: u64) -> String {
    load(FIELD)
        .resolve(FIELD, "field.toml", seed)
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_same_seed_draws_the_same_scene_and_another_seed_another() {
    assert_eq!(resolved(7), resolved(7));
    assert_ne!(resolved(7), resolved(8));
    let scene = load(&resolved(7));
    assert!(
        scene.generate.is_none(),
        "a resolved scenario draws nothing"
    );
    assert_eq!(scene.seed, 7);
    assert_eq!(scene.world.obstacles.len(), 1 + 5 + 4 + 2);
    // Resolving a resolved scenario changes nothing but the header line.
    let again = scene.resolve(&resolved(7), "r.toml", 7).unwrap();
    let body = |text: &str| text.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&again), body(&resolved(7)));
}

#[test]
fn every_drawn_scene_keeps_its_gaps_keep_outs_and_regions() {
    for seed in 0..150 {
        let scene = load(&resolved(seed));
        let obstacles = &scene.world.obstacles;
        let prints: Vec<Footprint> = obstacles.iter().map(Footprint::of).collect();
        for i in 0..prints.len() {
            for j in 0..i {
                let gap = prints[i].clearance(&prints[j]);
                assert!(
                    gap >= 0.6 - 1e-9,
                    "seed {seed}: obstacles {j} and {i} {gap} m apart"
                );
            }
        }
        let rover = scene.vehicle("rover").unwrap().initial.position;
        assert!((2.0..=4.5).contains(&rover[0]) && (-3.5..=-1.0).contains(&rover[1]));
        assert!(
            prints
                .iter()
                .all(|p| p.distance_to_point([rover[0], rover[1]]) >= 0.6 - 1e-9),
            "seed {seed}: the rover starts in an obstacle's clearance"
        );
        let Some(Control::PositionHold { setpoint, .. }) = scene.vehicles[0].control else {
            panic!("the drone holds a point");
        };
        assert!((2.5..=4.5).contains(&setpoint[0]) && (1.5..=3.5).contains(&setpoint[1]));
        assert_eq!(setpoint[2], 1.0, "the drawn point keeps its height");
        // The boxes keep 0.8 m from both starts and the drone's setpoint, the other
        // fields their default 0.5 m from the setpoint.
        for (k, p) in prints[1..].iter().enumerate() {
            assert!(
                p.distance_to_point([setpoint[0], setpoint[1]]) >= 0.5 - 1e-9,
                "seed {seed}: obstacle {k} within 0.5 m of the setpoint"
            );
        }
        for (k, p) in prints[1..6].iter().enumerate() {
            for point in [
                [-4.0, -3.0],
                [rover[0], rover[1]],
                [setpoint[0], setpoint[1]],
            ] {
                assert!(
                    p.distance_to_point(point) >= 0.8 - 1e-9,
                    "seed {seed}: box {k} within 0.8 m of {point:?}"
                );
            }
        }
        for o in &obstacles[1..] {
            let corners_in = match *o {
                Obstacle::Box { center, size, .. } => {
                    let r = size[0].hypot(size[1]) / 2.0;
                    center[0].abs() - r <= 4.5 && center[1].abs() - r <= 3.5
                }
                Obstacle::Cylinder { base, radius, .. } => {
                    base[0].abs() + radius <= 4.5 && base[1].abs() + radius <= 3.5
                }
                Obstacle::Wall { from, to, .. } => [from, to]
                    .iter()
                    .all(|p| p[0].abs() <= 4.5 && p[1].abs() <= 3.5),
                Obstacle::Sphere { .. } => false,
            };
            assert!(corners_in, "seed {seed}: {o:?} leaves the region");
        }
    }
}

#[test]
fn mission_points_are_drawn_in_their_regions_and_obstacles_keep_out_of_them() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/leader-follower.toml"
    );
    let text = std::fs::read_to_string(path).unwrap()
        + r#"
[[generate.points]]
point = "mission.waypoints[1]"
region = { min = [1.0, 0.1], max = [1.4, 0.5] }

[[generate.points]]
point = "mission.landing"
region = { min = [-0.3, -0.3], max = [0.3, 0.3] }

[[generate.obstacles]]
kind = "cylinder"
count = 2
region = { min = [-1.5, -1.5], max = [1.5, 1.5] }
size_m = [0.1, 0.2]
height_m = [1.5, 2.0]
keep_out_m = 0.4
"#;
    let base = load(&text);
    let mut landings = Vec::new();
    for seed in 0..50 {
        let scene = load(&base.resolve(&text, "lf.toml", seed).unwrap());
        let mission = scene.mission.as_ref().unwrap();
        let [x, y, z] = mission.waypoints[1];
        assert!((1.0..=1.4).contains(&x) && (0.1..=0.5).contains(&y) && z == 1.0);
        assert_eq!(mission.waypoints[0], [0.6, 0.3, 1.0], "undrawn points stay");
        let [lx, ly] = mission.landing;
        assert!(lx.abs() <= 0.3 && ly.abs() <= 0.3);
        landings.push(mission.landing);
        for o in &scene.world.obstacles {
            let f = Footprint::of(o);
            for p in [[x, y], mission.landing] {
                assert!(f.distance_to_point(p) >= 0.4 - 1e-9, "seed {seed}: {o:?}");
            }
        }
    }
    landings.dedup();
    assert_eq!(landings.len(), 50, "each seed draws its own landing point");
}

#[test]
fn a_point_must_name_one_the_scenario_has() {
    for (point, message) in [
        ("mission.waypoints[1]", "is not a point of this scenario"),
        (
            "vehicles[1].control.setpoint",
            "is not a point of this scenario",
        ),
        ("formation.goal", "is not a point of this scenario"),
        ("vehicles[0].control.setpoint", "has two regions"),
    ] {
        let text = FIELD.to_owned()
            + &format!(
                "\n[[generate.points]]\npoint = {point:?}\nregion = {{ min = [0.0, 0.0], max = [1.0, 1.0] }}\n"
            );
        let errors = Scenario::from_str(&text, "field.toml")
            .unwrap_err()
            .to_string();
        assert!(
            errors.contains("generate.points[1].point") && errors.contains(message),
            "{point}: {errors}"
        );
    }
}

#[test]
fn obstacles_keep_the_declared_gap_or_are_rejected() {
    let base = FIELD.split("[[generate.starts]]").next().unwrap();
    let with = |obstacles: &str| {
        base.replacen(
            "obstacles = [{ kind = \"cylinder\", base = [0.0, 0.0], radius = 0.3, height = 2.0 }]",
            &format!("obstacle_gap_m = 0.2\nobstacles = [{obstacles}]"),
            1,
        )
    };
    let column = "{ kind = \"cylinder\", base = [0.0, 0.0], radius = 0.3, height = 2.0 }";
    let cases = [
        (
            "{ kind = \"box\", center = [0.35, 0.0, 0.5], size = [0.2, 0.2, 1.0] }",
            Some("touches or overlaps"),
        ),
        (
            "{ kind = \"box\", center = [0.55, 0.0, 0.5], size = [0.2, 0.2, 1.0] }",
            Some("stands too close to"),
        ),
        (
            "{ kind = \"wall\", from = [-1.0, 0.45], to = [1.0, 0.45], height = 1.0, thickness = 0.1 }",
            Some("stands too close to"),
        ),
        // 0.25 m from the column: the gap is kept.
        (
            "{ kind = \"box\", center = [0.65, 0.0, 0.5], size = [0.2, 0.2, 1.0] }",
            None,
        ),
        // Above the column's top: heights do not overlap.
        (
            "{ kind = \"box\", center = [0.0, 0.0, 2.5], size = [1.0, 1.0, 0.5] }",
            None,
        ),
    ];
    for (obstacle, message) in cases {
        let text = with(&format!("{column}, {obstacle}"));
        assert_ne!(text, base);
        match (Scenario::from_str(&text, "field.toml"), message) {
            (Ok(_), None) => {}
            (Err(e), Some(message)) => {
                let e = e.to_string();
                assert!(
                    e.contains("world.obstacles[1]")
                        && e.contains(message)
                        && e.contains("world.obstacles[0]"),
                    "{obstacle}: {e}"
                );
            }
            (result, _) => panic!("{obstacle}: {:?}", result.map(|_| ())),
        }
    }
    // Without the rule, obstacles may overlap.
    let overlapping =
        with(&format!("{column}, {}", cases[0].0)).replace("obstacle_gap_m = 0.2\n", "");
    Scenario::from_str(&overlapping, "field.toml").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_scene_that_cannot_be_drawn_is_a_located_error() {
    let crowded = FIELD.replace("count = 5", "count = 400");
    let errors = Scenario::from_str(&crowded, "field.toml")
        .unwrap_err()
        .to_string();
    assert!(errors.contains("generate.obstacles[0]"), "{errors}");
    assert!(errors.contains("after 1000 draws"), "{errors}");
    assert!(errors.starts_with("field.toml:34:1:"), "{errors}");
}

#[test]
fn generate_fields_are_checked() {
    let cases = [
        ("count = 5", "count = 5000", "generate.obstacles[0].count"),
        (
            "size_m = [0.2, 0.8]",
            "size_m = [0.8, 0.2]",
            "generate.obstacles[0].size_m",
        ),
        (
            "region = { min = [2.0, -3.5], max = [4.5, -1.0] }",
            "region = { min = [2.0, -3.5], max = [9.5, -1.0] }",
            "generate.starts[0].region",
        ),
        (
            "vehicle = \"rover\"",
            "vehicle = \"nobody\"",
            "generate.starts[0].vehicle",
        ),
        (
            "height_m = [0.3, 1.5]",
            "height_m = [0.3, 4.0]",
            "generate.obstacles[0].height_m",
        ),
        (
            "min_gap_m = 0.6\nkeep_out_m",
            "min_gap_m = -1.0\nkeep_out_m",
            "generate.obstacles[0].min_gap_m",
        ),
    ];
    for (from, to, field) in cases {
        let text = FIELD.replacen(from, to, 1);
        assert_ne!(text, FIELD, "{from:?} not in the scenario");
        let errors = Scenario::from_str(&text, "field.toml")
            .unwrap_err()
            .to_string();
        assert!(errors.contains(field), "{to}: {errors}");
    }
}

#[test]
fn a_vehicle_may_not_start_inside_an_obstacle_another_vehicle_or_the_floor() {
    let base = FIELD.split("[[generate.starts]]").next().unwrap();
    let cases = [
        (
            "[-4.0, -3.0, 0.0]",
            "[0.1, 0.1, 0.5]",
            "vehicles[0].initial.position",
            "inside world.obstacles[0]",
        ),
        (
            "[4.0, -3.0, 0.0]",
            "[-4.0, -3.05, 0.0]",
            "vehicles[1].initial.position",
            "starts where vehicles[0]",
        ),
    ];
    for (from, to, field, message) in cases {
        let text = base.replacen(from, to, 1);
        let errors = Scenario::from_str(&text, "field.toml")
            .unwrap_err()
            .to_string();
        assert!(
            errors.contains(field) && errors.contains(message),
            "{to}: {errors}"
        );
    }
    // On top of the column is a start, not a collision.
    let on_top = base.replacen("[-4.0, -3.0, 0.0]", "[0.0, 0.0, 2.0]", 1);
    Scenario::from_str(&on_top, "field.toml").unwrap_or_else(|e| panic!("{e}"));
    let below = base
        .replace("min = [-5.0, -4.0, 0.0]", "min = [-5.0, -4.0, -1.0]")
        .replacen("[-4.0, -3.0, 0.0]", "[-4.0, -3.0, -0.5]", 1);
    let errors = Scenario::from_str(&below, "field.toml")
        .unwrap_err()
        .to_string();
    assert!(errors.contains("starts below the floor"), "{errors}");
}

#[test]
fn altitude_metrics_need_a_vehicle_and_bounds_metrics_take_a_window() {
    let base = FIELD.split("[[generate.starts]]").next().unwrap();
    let with = |check: &str| format!("{base}\n[[checks]]\nname = \"c\"\n{check}\n");
    let errors = Scenario::from_str(&with("metric = \"altitude_max_m\"\nmax = 2.0"), "x.toml")
        .unwrap_err()
        .to_string();
    assert!(errors.contains("missing field `vehicle`"), "{errors}");
    for ok in [
        "metric = \"altitude_min_m\"\nvehicle = \"drone\"\nfrom_s = 0.5\nmin = 0.0",
        "metric = \"out_of_bounds_s\"\nfrom_s = 0.5\nmax = 0.0",
        "metric = \"out_of_bounds_max_m\"\nvehicle = \"rover\"\nmax = 0.0",
        "metric = \"obstacle_contacts\"\nvehicle = \"rover\"\nmax = 0",
        "metric = \"vehicle_contacts\"\nmax = 0",
    ] {
        Scenario::from_str(&with(ok), "x.toml").unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
    let errors = Scenario::from_str(
        &with("metric = \"ground_contacts\"\nfrom_s = 0.5\nmax = 3"),
        "x.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(errors.contains("checks[0].from_s"), "{errors}");
}

#[test]
fn a_check_tolerance_applies_to_the_release_rule_and_says_why() {
    let mission = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/leader-follower.toml"),
    )
    .unwrap();
    let loaded = Scenario::from_str(&mission, "lf.toml").unwrap_or_else(|e| panic!("{e}"));
    let release = loaded
        .checks
        .iter()
        .find(|c| c.tolerance_m.is_some())
        .expect("the release check has a tolerance");
    assert!(
        release
            .tolerance_basis
            .as_deref()
            .is_some_and(|b| b.contains("mocap"))
    );
    let cases = [
        (
            "tolerance_basis = \"3σ",
            "# tolerance_basis = \"3σ",
            "missing field `tolerance_basis`",
        ),
        ("tolerance_m = 0.0085", "tolerance_m = 0.3", "tolerance_m"),
    ];
    for (from, to, message) in cases {
        let text = mission.replacen(from, to, 1);
        assert_ne!(text, mission);
        let errors = Scenario::from_str(&text, "lf.toml")
            .unwrap_err()
            .to_string();
        assert!(errors.contains(message), "{to}: {errors}");
    }
    let on_contacts = mission.replacen(
        "metric = \"contacts\"",
        "metric = \"contacts\"\ntolerance_m = 0.01\ntolerance_basis = \"x\"",
        1,
    );
    let errors = Scenario::from_str(&on_contacts, "lf.toml")
        .unwrap_err()
        .to_string();
    assert!(
        errors.contains("applies only to mission_release_violations"),
        "{errors}"
    );
}
