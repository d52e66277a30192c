//! Generated scenes: `[generate]` draws parts of a scenario from the run seed —
//! obstacle fields (boxes, cylinders, walls with size ranges, a region, gaps between
//! obstacles and keep-out zones around starts, setpoints, waypoints and goals),
//! start positions within regions, and points of the task within regions (mission
//! waypoints, the landing point, the formation goal, a position-hold setpoint).
//! `lab run` resolves a scenario before anything starts: the drawn obstacles join
//! `world.obstacles`, the drawn starts replace `initial.position`, the drawn points
//! replace their x-y, `seed` becomes the run's, `[generate]` goes, and every
//! process reads that file (`scenario.resolved.toml` in the run directory), so
//! `lab run` on it repeats the run exactly.
//!
//! The draw is deterministic in the seed: one ChaCha8 stream, starts first (in file
//! order), then points (in file order), then each field's obstacles in order, each
//! drawn until it fits, at most `max_tries` times.

mod footprint;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::validate::Violation;
use crate::{Control, Obstacle, Scenario};
pub use footprint::Footprint;

/// The ChaCha8 stream of the scene draw ("generate" in ASCII).
const SCENE_STREAM: u64 = 0x6765_6e65_7261_7465;

/// `[generate]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Generate {
    /// Obstacle fields, drawn in order.
    #[serde(default)]
    pub obstacles: Vec<ObstacleField>,
    /// Start regions, one per vehicle at most, drawn before the obstacles.
    #[serde(default)]
    pub starts: Vec<StartRegion>,
    /// Task points, one region per point at most, drawn after the starts.
    #[serde(default)]
    pub points: Vec<PointRegion>,
    /// Draws of one obstacle or start before the scene is declared impossible.
    /// Default 1000.
    #[serde(default = "default_max_tries")]
    pub max_tries: u32,
}

fn default_max_tries() -> u32 {
    1000
}

/// An x-y rectangle `{ min = [x, y], max = [x, y] }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// The shapes of an obstacle field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldKind {
    Box,
    Cylinder,
    Wall,
}

/// `[[generate.obstacles]]`: `count` obstacles of one kind inside `region`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleField {
    pub kind: FieldKind,
    pub count: u32,
    /// The whole footprint of every obstacle lies in this x-y region.
    pub region: Region,
    /// `[min, max]` (m): a box's side lengths (x and y drawn apart), a cylinder's
    /// diameter, a wall's length.
    pub size_m: [f64; 2],
    /// `[min, max]` height above the floor (m).
    pub height_m: [f64; 2],
    /// `[min, max]` heading of boxes and walls (degrees). Default `[0, 180]`.
    #[serde(default = "default_yaw_range")]
    pub yaw_deg: [f64; 2],
    /// Wall thickness (m). Default 0.1.
    #[serde(default = "default_wall_thickness")]
    pub thickness_m: f64,
    /// Least clearance between the footprint and any other obstacle's (m). Default 0.
    #[serde(default)]
    pub min_gap_m: f64,
    /// Least clearance between the footprint and every vehicle start, position-hold
    /// setpoint, tree-avoidance goal, mission waypoint and landing point, and the
    /// formation goal (m).
    /// Default 0.5.
    #[serde(default = "default_keep_out")]
    pub keep_out_m: f64,
}

fn default_yaw_range() -> [f64; 2] {
    [0.0, 180.0]
}

fn default_wall_thickness() -> f64 {
    0.1
}

fn default_keep_out() -> f64 {
    0.5
}

/// `[[generate.starts]]`: the vehicle's start x-y drawn in `region` (z kept).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRegion {
    pub vehicle: String,
    pub region: Region,
    /// `[min, max]` start heading (degrees); none: the file's `initial.yaw_deg`.
    pub yaw_deg: Option<[f64; 2]>,
    /// Least distance from the start to any obstacle footprint and to every other
    /// vehicle's start (m). Default 0.5.
    #[serde(default = "default_keep_out")]
    pub clearance_m: f64,
}

/// `[[generate.points]]`: the x-y of one point of the task drawn in `region` (z
/// kept).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRegion {
    /// The point, by its path in the file: `mission.waypoints[N]`,
    /// `mission.landing`, `formation.goal` or `vehicles[N].control.setpoint`.
    pub point: String,
    pub region: Region,
    /// Least distance from the point to any written obstacle's footprint (m); drawn
    /// obstacles keep their field's `keep_out_m` from it. Default 0.5.
    #[serde(default = "default_keep_out")]
    pub clearance_m: f64,
}

/// A point of the task that `[[generate.points]]` can draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskPoint {
    Waypoint(usize),
    Landing,
    Goal,
    Setpoint(usize),
}

impl TaskPoint {
    /// The point at `path` in `scenario`, if it names one that exists.
    fn parse(path: &str, scenario: &Scenario) -> Option<Self> {
        let index = |prefix: &str, suffix: &str| {
            path.strip_prefix(prefix)?
                .strip_suffix(suffix)?
                .parse::<usize>()
                .ok()
        };
        let point = match path {
            "mission.landing" => Self::Landing,
            "formation.goal" => Self::Goal,
            _ => index("mission.waypoints[", "]")
                .map(Self::Waypoint)
                .or_else(|| index("vehicles[", "].control.setpoint").map(Self::Setpoint))?,
        };
        point.get(scenario).map(|_| point)
    }

    /// The point's x-y in `scenario`.
    fn get(self, scenario: &Scenario) -> Option<[f64; 2]> {
        match self {
            Self::Waypoint(i) => scenario
                .mission
                .as_ref()?
                .waypoints
                .get(i)
                .map(|w| [w[0], w[1]]),
            Self::Landing => scenario.mission.as_ref().map(|m| m.landing),
            Self::Goal => scenario.formation.as_ref().map(|f| [f.goal[0], f.goal[1]]),
            Self::Setpoint(i) => match scenario.vehicles.get(i)?.control {
                Some(Control::PositionHold { setpoint, .. }) => Some([setpoint[0], setpoint[1]]),
                _ => None,
            },
        }
    }

    /// Sets the point's x-y in `scenario`.
    fn set(self, scenario: &mut Scenario, [x, y]: [f64; 2]) {
        let xy: &mut [f64] = match self {
            Self::Waypoint(i) => &mut scenario.mission.as_mut().expect("validated").waypoints[i],
            Self::Landing => &mut scenario.mission.as_mut().expect("validated").landing,
            Self::Goal => &mut scenario.formation.as_mut().expect("validated").goal,
            Self::Setpoint(i) => match &mut scenario.vehicles[i].control {
                Some(Control::PositionHold { setpoint, .. }) => setpoint,
                _ => unreachable!("validated"),
            },
        };
        xy[0] = x;
        xy[1] = y;
    }

    /// The point's `[x, y, …]` array in the scenario's TOML document.
    fn in_document(self, document: &mut toml::Table) -> Option<&mut Vec<toml::Value>> {
        let table = toml::Value::as_table_mut;
        let (section, key) = match self {
            Self::Waypoint(_) => ("mission", "waypoints"),
            Self::Landing => ("mission", "landing"),
            Self::Goal => ("formation", "goal"),
            Self::Setpoint(i) => {
                let vehicle = document.get_mut("vehicles")?.as_array_mut()?.get_mut(i)?;
                let control = table(vehicle)?.get_mut("control")?;
                return table(control)?.get_mut("setpoint")?.as_array_mut();
            }
        };
        let array = table(document.get_mut(section)?)?
            .get_mut(key)?
            .as_array_mut()?;
        match self {
            Self::Waypoint(i) => array.get_mut(i)?.as_array_mut(),
            _ => Some(array),
        }
    }
}

/// What the draw gives: new obstacles, start poses and task points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    pub obstacles: Vec<Obstacle>,
    /// `(vehicle index, [x, y], yaw_deg)`.
    pub starts: Vec<(usize, [f64; 2], Option<f64>)>,
    /// Drawn task points and their x-y.
    pub points: Vec<(TaskPoint, [f64; 2])>,
}

/// Checks `[generate]`'s fields and, with `try_draw` and nothing else wrong, that
/// the scenario's own seed draws a scene.
pub(crate) fn validate(scenario: &Scenario, generate: &Generate, try_draw: bool) -> Vec<Violation> {
    let mut out = Vec::new();
    let mut fail = |field: String, message: String| out.push(Violation { field, message });
    let bounds = &scenario.world.bounds;
    let region_ok = |region: &Region| {
        (0..2).all(|i| {
            region.min[i].is_finite()
                && region.max[i].is_finite()
                && region.min[i] < region.max[i]
                && region.min[i] >= bounds.min[i]
                && region.max[i] <= bounds.max[i]
        })
    };
    let range_ok = |r: [f64; 2], least: f64| {
        r[0].is_finite() && r[1].is_finite() && r[0] >= least && r[0] <= r[1]
    };
    let region_message = format!(
        "must be a non-empty x-y rectangle inside the world bounds ({:?} to {:?})",
        &bounds.min[..2],
        &bounds.max[..2]
    );
    if generate.max_tries == 0 || generate.max_tries > 1_000_000 {
        fail("generate.max_tries".into(), "must be 1 to 1000000".into());
    }
    for (i, field) in generate.obstacles.iter().enumerate() {
        let at = format!("generate.obstacles[{i}]");
        if field.count > 1000 {
            fail(format!("{at}.count"), "must be at most 1000".into());
        }
        if !region_ok(&field.region) {
            fail(format!("{at}.region"), region_message.clone());
        }
        if !range_ok(field.size_m, f64::MIN_POSITIVE) {
            fail(
                format!("{at}.size_m"),
                "must be [min, max] with 0 < min <= max".into(),
            );
        }
        if !range_ok(field.height_m, f64::MIN_POSITIVE) || field.height_m[1] > bounds.max[2] {
            fail(
                format!("{at}.height_m"),
                format!(
                    "must be [min, max] with 0 < min <= max <= the world's height {}",
                    bounds.max[2]
                ),
            );
        }
        if !range_ok(field.yaw_deg, -360.0) || field.yaw_deg[1] > 360.0 {
            fail(
                format!("{at}.yaw_deg"),
                "must be [min, max] within -360 to 360 degrees".into(),
            );
        }
        for (name, value) in [
            ("thickness_m", field.thickness_m),
            ("min_gap_m", field.min_gap_m),
            ("keep_out_m", field.keep_out_m),
        ] {
            let least = if name == "thickness_m" {
                f64::MIN_POSITIVE
            } else {
                0.0
            };
            if !(value.is_finite() && value >= least && value <= 100.0) {
                fail(
                    format!("{at}.{name}"),
                    format!(
                        "must be {} 0 and at most 100 m",
                        if least > 0.0 { ">" } else { ">=" }
                    ),
                );
            }
        }
    }
    let mut seen = Vec::new();
    for (i, start) in generate.starts.iter().enumerate() {
        let at = format!("generate.starts[{i}]");
        if scenario.vehicle(&start.vehicle).is_none() {
            fail(
                format!("{at}.vehicle"),
                format!("no vehicle {:?}", start.vehicle),
            );
        } else if seen.contains(&start.vehicle.as_str()) {
            fail(
                format!("{at}.vehicle"),
                format!("{:?} has two start regions", start.vehicle),
            );
        }
        seen.push(&start.vehicle);
        if !region_ok(&start.region) {
            fail(format!("{at}.region"), region_message.clone());
        }
        if let Some(yaw) = start.yaw_deg
            && !(range_ok(yaw, -360.0) && yaw[1] <= 360.0)
        {
            fail(
                format!("{at}.yaw_deg"),
                "must be [min, max] within -360 to 360 degrees".into(),
            );
        }
        if !(start.clearance_m.is_finite() && (0.0..=100.0).contains(&start.clearance_m)) {
            fail(
                format!("{at}.clearance_m"),
                "must be >= 0 and at most 100 m".into(),
            );
        }
    }
    let mut seen = Vec::new();
    for (i, point) in generate.points.iter().enumerate() {
        let at = format!("generate.points[{i}]");
        match TaskPoint::parse(&point.point, scenario) {
            None => fail(
                format!("{at}.point"),
                format!(
                    "{:?} is not a point of this scenario: mission.waypoints[N], mission.landing, formation.goal or vehicles[N].control.setpoint (of a position hold)",
                    point.point
                ),
            ),
            Some(target) if seen.contains(&target) => fail(
                format!("{at}.point"),
                format!("{:?} has two regions", point.point),
            ),
            Some(target) => seen.push(target),
        }
        if !region_ok(&point.region) {
            fail(format!("{at}.region"), region_message.clone());
        }
        if !(point.clearance_m.is_finite() && (0.0..=100.0).contains(&point.clearance_m)) {
            fail(
                format!("{at}.clearance_m"),
                "must be >= 0 and at most 100 m".into(),
            );
        }
    }
    if try_draw
        && out.is_empty()
        && let Err(v) = draw(scenario, generate, scenario.seed)
    {
        out.push(v);
    }
    out
}

/// Draws the scene for `seed`; a violation names the field whose constraints could
/// not be met and after how many draws.
pub fn draw(scenario: &Scenario, generate: &Generate, seed: u64) -> Result<Scene, Violation> {
    // The scene's own stream: the sensors' streams, keyed by name, never meet it.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SCENE_STREAM);
    let mut scene = Scene::default();
    let mut starts: Vec<[f64; 2]> = scenario
        .vehicles
        .iter()
        .map(|v| [v.initial.position[0], v.initial.position[1]])
        .collect();
    let fixed: Vec<Footprint> = scenario.world.obstacles.iter().map(Footprint::of).collect();
    for (i, start) in generate.starts.iter().enumerate() {
        let vehicle = scenario
            .vehicles
            .iter()
            .position(|v| v.name == start.vehicle)
            .expect("validated");
        let point = (0..generate.max_tries)
            .map(|_| uniform_in(&mut rng, &start.region))
            .find(|p| {
                fixed.iter().all(|f| f.distance_to_point(*p) >= start.clearance_m)
                    && starts.iter().enumerate().all(|(j, other)| {
                        j == vehicle || (p[0] - other[0]).hypot(p[1] - other[1]) >= start.clearance_m
                    })
            })
            .ok_or_else(|| Violation {
                field: format!("generate.starts[{i}]"),
                message: format!(
                    "no start for {:?} in the region after {} draws: every one was within clearance_m = {} of an obstacle or another start",
                    start.vehicle, generate.max_tries, start.clearance_m
                ),
            })?;
        starts[vehicle] = point;
        let yaw = start.yaw_deg.map(|r| uniform(&mut rng, r));
        scene.starts.push((vehicle, point, yaw));
    }
    let mut with_points = scenario.clone();
    for (i, region) in generate.points.iter().enumerate() {
        let target = TaskPoint::parse(&region.point, scenario).expect("validated");
        let point = (0..generate.max_tries)
            .map(|_| uniform_in(&mut rng, &region.region))
            .find(|p| fixed.iter().all(|f| f.distance_to_point(*p) >= region.clearance_m))
            .ok_or_else(|| Violation {
                field: format!("generate.points[{i}]"),
                message: format!(
                    "no place for {} in the region after {} draws: every one was within clearance_m = {} of an obstacle",
                    region.point, generate.max_tries, region.clearance_m
                ),
            })?;
        target.set(&mut with_points, point);
        scene.points.push((target, point));
    }
    let mut keep_out = keep_out_points(&with_points, &starts);
    // A drawn start keeps its own clearance from the obstacles drawn after it.
    for (start, &(vehicle, _, _)) in generate.starts.iter().zip(&scene.starts) {
        keep_out[vehicle].1 = start.clearance_m;
    }
    let mut placed: Vec<Footprint> = fixed;
    for (i, field) in generate.obstacles.iter().enumerate() {
        for n in 0..field.count {
            let obstacle = (0..generate.max_tries)
                .map(|_| candidate(&mut rng, field))
                .find(|o| {
                    let f = Footprint::of(o);
                    inside(&f, &field.region)
                        && placed.iter().all(|p| f.clearance(p) >= field.min_gap_m.max(f64::MIN_POSITIVE))
                        && keep_out
                            .iter()
                            .all(|(p, own)| f.distance_to_point(*p) >= field.keep_out_m.max(*own))
                })
                .ok_or_else(|| Violation {
                    field: format!("generate.obstacles[{i}]"),
                    message: format!(
                        "placed {n} of {} obstacles; the next did not fit after {} draws (region, min_gap_m = {} and keep_out_m = {} leave no room)",
                        field.count, generate.max_tries, field.min_gap_m, field.keep_out_m
                    ),
                })?;
            placed.push(Footprint::of(&obstacle));
            scene.obstacles.push(obstacle);
        }
    }
    Ok(scene)
}

/// The points obstacles keep away from, each with a clearance of its own (0 here):
/// the vehicles' starts (as drawn, in vehicle order), position-hold setpoints and
/// tree-avoidance goals, mission waypoints and landing point, the formation goal.
fn keep_out_points(scenario: &Scenario, starts: &[[f64; 2]]) -> Vec<([f64; 2], f64)> {
    let mut points = starts.to_vec();
    for vehicle in &scenario.vehicles {
        match vehicle.control {
            Some(Control::PositionHold { setpoint, .. }) => {
                points.push([setpoint[0], setpoint[1]]);
            }
            Some(Control::TreeAvoidance { goal, .. }) => points.push(goal),
            _ => {}
        }
    }
    if let Some(mission) = &scenario.mission {
        points.extend(mission.waypoints.iter().map(|w| [w[0], w[1]]));
        points.push(mission.landing);
    }
    if let Some(formation) = &scenario.formation {
        points.push([formation.goal[0], formation.goal[1]]);
    }
    points.into_iter().map(|p| (p, 0.0)).collect()
}

fn uniform(rng: &mut ChaCha8Rng, [low, high]: [f64; 2]) -> f64 {
    if high > low {
        rng.random_range(low..=high)
    } else {
        low
    }
}

fn uniform_in(rng: &mut ChaCha8Rng, region: &Region) -> [f64; 2] {
    [
        uniform(rng, [region.min[0], region.max[0]]),
        uniform(rng, [region.min[1], region.max[1]]),
    ]
}

/// One random obstacle of the field, anywhere in its region.
fn candidate(rng: &mut ChaCha8Rng, field: &ObstacleField) -> Obstacle {
    let center = uniform_in(rng, &field.region);
    let height = uniform(rng, field.height_m);
    match field.kind {
        FieldKind::Box => Obstacle::Box {
            size: [
                uniform(rng, field.size_m),
                uniform(rng, field.size_m),
                height,
            ],
            center: [center[0], center[1], height / 2.0],
            yaw_deg: uniform(rng, field.yaw_deg),
        },
        FieldKind::Cylinder => Obstacle::Cylinder {
            base: center,
            radius: uniform(rng, field.size_m) / 2.0,
            height,
        },
        FieldKind::Wall => {
            let (half, yaw) = (
                uniform(rng, field.size_m) / 2.0,
                uniform(rng, field.yaw_deg).to_radians(),
            );
            let (s, c) = yaw.sin_cos();
            Obstacle::Wall {
                from: [center[0] - c * half, center[1] - s * half],
                to: [center[0] + c * half, center[1] + s * half],
                height,
                thickness: field.thickness_m,
            }
        }
    }
}

/// Whether the whole footprint lies in the region.
fn inside(footprint: &Footprint, region: &Region) -> bool {
    let within = |p: [f64; 2], margin: f64| {
        (0..2).all(|i| region.min[i] + margin <= p[i] && p[i] <= region.max[i] - margin)
    };
    match *footprint {
        Footprint::Circle { center, radius } => within(center, radius),
        Footprint::Rect { .. } => footprint.corners().iter().all(|c| within(*c, 0.0)),
    }
}

/// `document` with the scene in it: obstacles appended to `world.obstacles`,
/// starts and points set, `[generate]` removed.
pub(crate) fn write(document: &mut toml::Table, scene: &Scene) -> Result<(), String> {
    document.remove("generate");
    if !scene.starts.is_empty() {
        let vehicles = document
            .get_mut("vehicles")
            .and_then(toml::Value::as_array_mut)
            .ok_or("a start region without [[vehicles]]")?;
        for &(index, [x, y], yaw) in &scene.starts {
            let initial = vehicles[index]
                .as_table_mut()
                .and_then(|v| v.get_mut("initial"))
                .and_then(toml::Value::as_table_mut)
                .ok_or("a vehicle without `initial`")?;
            let position = initial
                .get_mut("position")
                .and_then(toml::Value::as_array_mut)
                .ok_or("a vehicle without `initial.position`")?;
            position[0] = x.into();
            position[1] = y.into();
            if let Some(yaw) = yaw {
                initial.insert("yaw_deg".into(), yaw.into());
            }
        }
    }
    for &(target, [x, y]) in &scene.points {
        let xy = target
            .in_document(document)
            .filter(|xy| xy.len() >= 2)
            .ok_or("a drawn point the file does not write as an array")?;
        xy[0] = x.into();
        xy[1] = y.into();
    }
    if !scene.obstacles.is_empty() {
        let world = document
            .get_mut("world")
            .and_then(toml::Value::as_table_mut)
            .ok_or("a scenario without [world]")?;
        let obstacles = world
            .entry("obstacles")
            .or_insert_with(|| toml::Value::Array(Vec::new()))
            .as_array_mut()
            .ok_or("world.obstacles is not an array")?;
        obstacles.extend(scene.obstacles.iter().map(obstacle_value));
    }
    Ok(())
}

fn obstacle_value(obstacle: &Obstacle) -> toml::Value {
    let array = |values: &[f64]| toml::Value::Array(values.iter().map(|v| (*v).into()).collect());
    let mut table = toml::Table::new();
    let mut put = |key: &str, value: toml::Value| {
        table.insert(key.into(), value);
    };
    match *obstacle {
        Obstacle::Box {
            center,
            size,
            yaw_deg,
        } => {
            put("kind", "box".into());
            put("center", array(&center));
            put("size", array(&size));
            put("yaw_deg", yaw_deg.into());
        }
        Obstacle::Cylinder {
            base,
            radius,
            height,
        } => {
            put("kind", "cylinder".into());
            put("base", array(&base));
            put("radius", radius.into());
            put("height", height.into());
        }
        Obstacle::Wall {
            from,
            to,
            height,
            thickness,
        } => {
            put("kind", "wall".into());
            put("from", array(&from));
            put("to", array(&to));
            put("height", height.into());
            put("thickness", thickness.into());
        }
        Obstacle::Sphere { center, radius } => {
            put("kind", "sphere".into());
            put("center", array(&center));
            put("radius", radius.into());
        }
    }
    toml::Value::Table(table)
}
