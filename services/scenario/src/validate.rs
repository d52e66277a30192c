//! Semantic checks of a deserialised scenario. Every violation is collected, each
//! with the path of the field at fault.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Display;

use crate::chaos::{CHAOS_ACTIONS, Chaos};
use crate::faults::{MOCAP_STATION, parse_link};
use crate::plan::{self, Expanded, MAX_INSTANCES};
use crate::schema::{
    Bounds, Check, Control, Failsafe, Fan, FaultAction, Formation, Metric, Mission, Obstacle,
    PathFollowing, PidGains, ProcessEntry, ProcessRole, Scenario, Sensors, Statistic,
    SupervisionSettings, Vehicle, VehicleKind, VehicleModel, World,
};

const NS_PER_S: u32 = 1_000_000_000;

/// Longest supervision duration (s): one day. They are wall-clock waits about OS
/// processes (a backoff, a ready timeout, a grace), and a day outlasts any run.
pub const MAX_SUPERVISION_S: u64 = 86_400;

/// Most points of a depth cloud: `ipc_schema::MAX_CLOUD_POINTS`.
pub const MAX_CLOUD_POINTS: usize = 262_144;

/// Longest vehicle or process name (bytes): `ipc_schema::FixedName`'s buffer.
pub const MAX_NAME_LEN: usize = 31;

/// Most processes of a run, `lab` included: the publisher and subscriber slots
/// of `ipc_schema::services::MAX_PROCESSES` (heartbeats, the clock).
pub const MAX_PROCESSES: usize = 128;

// Physical plausibility limits: generous, but they keep every number a process
// derives from the scenario finite and the physics integrable.
/// Longest run (s of sim time): about 11.6 days, past any experiment of the papers.
const MAX_DURATION_S: f64 = 1.0e6;
/// Largest world coordinate (m): a 20 km field is beyond any lab or outdoor
/// course of the papers, and f64 positions keep sub-micrometre resolution.
const MAX_COORDINATE_M: f64 = 1.0e4;
/// Highest physics rate (Hz): a 10 µs step is far finer than any model needs.
const MAX_PHYSICS_HZ: u32 = 100_000;
/// Highest gravity (m/s²): Jupiter's 24.8 is the largest in the solar system.
const MAX_GRAVITY: f64 = 30.0;
/// Vehicle mass (kg): a 50 g micro quadrotor to the 25 kg of the EU's small
/// unmanned aircraft.
const MASS_KG: (f64, f64) = (0.05, 25.0);
/// Principal moment of inertia (kg·m²): a Crazyflie's 1.4e-5 over ten, to 25 kg
/// at 2 m.
const INERTIA_KG_M2: (f64, f64) = (1.0e-6, 100.0);
/// Top speed override (m/s): past any multirotor or lab robot (a Bebop 2 does 16).
const MAX_SPEED_MPS: f64 = 50.0;
/// Velocity autopilot time constant (s): from 10 ms (RK4 at the 1 ms step is
/// stable down to 0.36 ms) to a minute (Table I's ≈ 5.5 s).
const TIME_CONSTANT_S: (f64, f64) = (0.01, 60.0);
/// Position noise σ of motion capture, a depth camera and a lidar (m): a metre is
/// a broken system (OptiTrack's 2 mm, the sensors' 1 cm).
const MAX_NOISE_M: f64 = 1.0;
/// Strongest outdoor wind per axis and gust σ [m/s]: a gale (Beaufort 8), past
/// which no small multirotor flies.
const MAX_WIND_MPS: f64 = 20.0;
/// Fastest reference of a tree-avoidance flight [m/s]: the paper stays below
/// 1 m/s (Fig. 12) and a lap reaches the autopilot seconds late.
const MAX_TREE_CRUISE_SPEED_MPS: f64 = 2.0;
/// Largest Δr [m]: as large as l_s itself.
const MAX_TREE_EXTRA_RADIUS_M: f64 = 3.0;
/// Horizontal GPS noise σ (m): a degraded receiver's 100 m (the default is 1 m).
const MAX_GPS_NOISE_M: f64 = 100.0;
/// Highest fan outlet speed (m/s): a hurricane's 70.
const MAX_OUTLET_SPEED: f64 = 70.0;

/// A broken rule: the field at fault and what is wrong with it.
#[derive(Debug)]
pub(crate) struct Violation {
    pub field: String,
    pub message: String,
}

pub(crate) fn validate(scenario: &Scenario) -> Vec<Violation> {
    let mut check = Checker::default();
    if scenario.name.trim().is_empty() {
        check.fail("name", "must not be empty");
    }
    check.range(
        "duration_s",
        scenario.duration_s,
        Above(0.0),
        AtMost(MAX_DURATION_S),
    );
    let bounds = world(&mut check, &scenario.world).then_some(&scenario.world.bounds);

    let mut first_use: HashMap<&str, usize> = HashMap::new();
    for (i, vehicle) in scenario.vehicles.iter().enumerate() {
        let at = format!("vehicles[{i}]");
        if let Some(first) = first_use.get(vehicle.name.as_str()) {
            check.fail(
                format!("{at}.name"),
                format!(
                    "duplicate vehicle name {:?} (first used by vehicles[{first}])",
                    vehicle.name
                ),
            );
        } else {
            first_use.insert(&vehicle.name, i);
        }
        self::vehicle(&mut check, bounds, scenario.world.tick_hz, &at, vehicle);
    }

    supervision(&mut check, "supervision", &scenario.supervision);
    process_entries(&mut check, scenario);
    let plan = plan::expand(scenario);
    planned_processes(&mut check, scenario, &plan);
    vehicle_processes(&mut check, scenario, &plan, bounds);
    checks(&mut check, scenario, &plan);
    network(&mut check, scenario, &plan);
    faults(&mut check, scenario, &plan);
    if let Some(chaos) = &scenario.chaos {
        self::chaos(&mut check, scenario, &plan, chaos);
    }
    if let Some(record) = &scenario.record {
        for v in crate::record::validate(record) {
            check.fail(v.field, v.message);
        }
    }
    if let Some(mission) = &scenario.mission {
        self::mission(&mut check, scenario, &plan, mission, bounds);
    }
    if let Some(formation) = &scenario.formation {
        self::formation(&mut check, scenario, formation, bounds);
    }
    if let Some(path_following) = &scenario.path_following {
        self::path_following(&mut check, scenario, &plan, path_following);
    }
    for (i, vehicle) in scenario.vehicles.iter().enumerate() {
        let in_formation = scenario
            .formation
            .as_ref()
            .is_some_and(|f| f.members().any(|m| m == vehicle.name));
        if matches!(vehicle.control, Some(Control::Formation {})) && !in_formation {
            check.fail(
                format!("vehicles[{i}].control.kind"),
                format!(
                    "{:?} flies a formation, and no [formation] lists it",
                    vehicle.name
                ),
            );
        }
    }
    if check.violations.is_empty() {
        for v in crate::placement::validate(scenario) {
            check.fail(v.field, v.message);
        }
    }
    if let Some(generate) = &scenario.generate {
        // The draw itself needs the rest of the scene valid.
        let draw = check.violations.is_empty();
        for v in crate::generate::validate(scenario, generate, draw) {
            check.fail(v.field, v.message);
        }
    }
    check.violations
}

fn formation(
    check: &mut Checker,
    scenario: &Scenario,
    formation: &Formation,
    bounds: Option<&Bounds>,
) {
    let member = |check: &mut Checker, field: String, name: &str, leads: bool| {
        let problem = match scenario.vehicle(name) {
            None => Some(format!("no vehicle named {name:?}")),
            // The paper's drones take velocity commands (§III); the Bebop is the
            // model behind a velocity autopilot.
            Some(v) if v.model != VehicleModel::Bebop => Some(format!(
                "{name:?} must be a velocity-commanded drone: model = \"bebop\""
            )),
            Some(v) if !matches!(v.control, Some(Control::Formation {})) => Some(format!(
                "{name:?} must fly the formation: give it [vehicles.control] kind = \"formation\""
            )),
            Some(v) if v.sensors.mocap.is_none() => Some(format!(
                "{name:?} needs its position: give it [vehicles.sensors.mocap]"
            )),
            Some(v) if leads && v.sensors.depth_camera.is_none() => Some(format!(
                "{name:?} leads and perceives: give it [vehicles.sensors.depth_camera]"
            )),
            Some(_) => None,
        };
        if let Some(message) = problem {
            check.fail(field, message);
        }
    };
    member(
        check,
        "formation.leader".to_owned(),
        &formation.leader,
        true,
    );
    let mut first_use: HashMap<&str, usize> = HashMap::new();
    for (i, worker) in formation.workers.iter().enumerate() {
        let field = format!("formation.workers[{i}]");
        if *worker == formation.leader {
            check.fail(field, format!("{worker:?} is the leader"));
        } else if let Some(first) = first_use.insert(worker, i) {
            check.fail(
                field,
                format!("{worker:?} is listed twice (first at workers[{first}])"),
            );
        } else {
            member(check, field, worker, false);
        }
    }
    if formation.workers.is_empty() {
        check.fail("formation.workers", "must list at least one worker");
    }
    check.inside("formation.goal", &formation.goal, bounds);
    for (name, value) in [
        ("goal_tolerance_m", formation.goal_tolerance_m),
        ("spacing_m", formation.spacing_m),
        ("line_spacing_m", formation.line_spacing_m),
        ("reference_rate_hz", formation.reference_rate_hz),
        ("sample_period_s", formation.sample_period_s),
    ] {
        check.range(&format!("formation.{name}"), value, Above(0.0), Unbounded);
    }
    // A tolerance the leader starts within would have it arrive before it flies.
    if let Some(leader) = scenario.vehicle(&formation.leader)
        && formation.goal_tolerance_m.is_finite()
    {
        let start = leader.initial.position;
        let distance = (0..3)
            .map(|i| (formation.goal[i] - start[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if distance.is_finite() && formation.goal_tolerance_m >= distance {
            check.fail(
                "formation.goal_tolerance_m",
                format!(
                    "must be < {} m, the leader's distance from the goal at the start, or it has arrived before it flies (got {})",
                    (distance * 1000.0).round() / 1000.0,
                    formation.goal_tolerance_m
                ),
            );
        }
    }
    // Issue 13: the Fig. 15 check leaves out a regroup's travel plus at most 2 s.
    check.range(
        "formation.settle_s",
        formation.settle_s,
        AtLeast(0.0),
        AtMost(2.0),
    );
    check.range(
        "formation.arc_deg",
        formation.arc_deg,
        AtLeast(0.0),
        AtMost(180.0),
    );
    // The self-preservation's distance sets cover at most 2.5 m.
    check.range(
        "formation.security_cube_half_m",
        formation.security_cube_half_m,
        Above(0.0),
        AtMost(control::formation::self_preservation::MAX_CUBE_HALF_SIZE_M),
    );
}

fn path_following(
    check: &mut Checker,
    scenario: &Scenario,
    plan: &[Expanded<'_>],
    path_following: &PathFollowing,
) {
    let member = |field: &str, name: &str, kind: VehicleKind| {
        match scenario.vehicle(name) {
            None => Some(format!("no vehicle named {name:?}")),
            Some(v) if v.kind() != kind => Some(format!("{name:?} is not a {kind:?} vehicle")),
            Some(v) if kind == VehicleKind::Ground && v.model != VehicleModel::Pioneer3dx => Some(
                format!("{name:?} must be a Pioneer 3-DX (model = \"pioneer3dx\"): its onboard controller drives the Pioneer's control point within its limits"),
            ),
            Some(v) if kind == VehicleKind::Aerial && v.model != VehicleModel::Bebop => Some(
                format!("{name:?} must be a Bebop (model = \"bebop\"): the station flies its autopilot's normalised inputs"),
            ),
            Some(v) if !matches!(v.control, Some(Control::Station {})) => Some(format!(
                "{name:?} must act on the ground station: give it [vehicles.control] kind = \"station\""
            )),
            Some(v) if v.sensors.mocap.is_none() => Some(format!(
                "the ground station tracks {name:?} by motion capture: fit [vehicles.sensors.mocap]"
            )),
            Some(_) => None,
        }
        .map(|message| (field.to_owned(), message))
    };
    let problems = [
        member(
            "path_following.ugv",
            &path_following.ugv,
            VehicleKind::Ground,
        ),
        member(
            "path_following.uav",
            &path_following.uav,
            VehicleKind::Aerial,
        ),
    ];
    for (field, message) in problems.into_iter().flatten() {
        check.fail(field, message);
    }
    let path = &path_following.path;
    for (name, value) in [
        ("path.x_amplitude_m", path.x_amplitude_m),
        ("path.y_amplitude_m", path.y_amplitude_m),
        ("path.period", path.period),
        (
            "path_error_threshold_m",
            path_following.path_error_threshold_m,
        ),
        (
            "touchdown_descent_mps",
            path_following.touchdown_descent_mps,
        ),
        ("approach_tolerance_m", path_following.approach_tolerance_m),
    ] {
        check.range(
            &format!("path_following.{name}"),
            value,
            Above(0.0),
            AtMost(1e6),
        );
    }
    // The Pioneer 3-DX's lab limit (§V-A).
    check.range(
        "path_following.speed_mps",
        path_following.speed_mps,
        Above(0.0),
        AtMost(control::path_following::pioneer::PioneerLimits::default().max_speed_mps),
    );
    let tick_s = 1.0 / scenario.world.tick_hz.max(1) as f64;
    let period = path_following.control_period_s;
    if check.range(
        "path_following.control_period_s",
        period,
        AtLeast(tick_s),
        AtMost(10.0),
    ) && ((period / tick_s).round() * tick_s - period).abs() > 1e-9
    {
        check.fail(
            "path_following.control_period_s",
            format!("must be a whole number of world ticks ({tick_s} s), got {period}"),
        );
    }
    let steps = &path_following.steps;
    if steps.is_empty() {
        check.fail("path_following.steps", "must list at least one step");
    }
    for (i, step) in steps.iter().enumerate() {
        let at = format!("path_following.steps[{i}].for_s");
        match step.for_s {
            None if i + 1 < steps.len() => check.fail(
                at,
                "missing: every step but the last needs a duration (the last lasts until the run ends)",
            ),
            None => {}
            Some(for_s) => {
                check.range(&at, for_s, Above(0.0), AtMost(1e6));
            }
        }
    }
    if !plan.iter().any(|p| p.role == ProcessRole::GroundStation) {
        check.fail(
            "path_following",
            "a path-following formation needs its ground station: add a [[processes]] entry with role = \"ground-station\"",
        );
    }
}

fn mission(
    check: &mut Checker,
    scenario: &Scenario,
    plan: &[Expanded<'_>],
    mission: &Mission,
    bounds: Option<&Bounds>,
) {
    let flies_missions = |field: &str, name: &str, kind: VehicleKind| {
        match scenario.vehicle(name) {
            None => Some(format!("no vehicle named {name:?}")),
            Some(v) if v.kind() != kind => Some(format!("{name:?} is not a {kind:?} vehicle")),
            Some(v) if !matches!(v.control, Some(Control::Mission { .. })) => Some(format!(
                "{name:?} must fly the mission: give it [vehicles.control] kind = \"mission\""
            )),
            Some(_) => None,
        }
        .map(|message| (field.to_owned(), message))
    };
    let problems = [
        flies_missions("mission.leader", &mission.leader, VehicleKind::Aerial),
        mission
            .follower
            .as_deref()
            .and_then(|f| flies_missions("mission.follower", f, VehicleKind::Ground)),
    ];
    for (field, message) in problems.into_iter().flatten() {
        check.fail(field, message);
    }
    if mission.waypoints.is_empty() {
        check.fail("mission.waypoints", "must list at least one waypoint");
    }
    for (i, waypoint) in mission.waypoints.iter().enumerate() {
        check.inside(&format!("mission.waypoints[{i}]"), waypoint, bounds);
    }
    check.range(
        "mission.takeoff_altitude_m",
        mission.takeoff_altitude_m,
        AtLeast(0.5),
        Unbounded,
    );
    for (name, value) in [
        ("waypoint_tolerance_m", mission.waypoint_tolerance_m),
        ("release_distance_m", mission.release_distance_m),
        ("order_rate_hz", mission.order_rate_hz),
    ] {
        check.range(&format!("mission.{name}"), value, Above(0.0), Unbounded);
    }
    // At least a tick; at most the longest run (the nanosecond count then fits u64).
    check.range(
        "mission.stall_timeout_s",
        mission.stall_timeout_s,
        AtLeast(1e-3),
        AtMost(1e6),
    );
    check.point("mission.landing", &mission.landing);
    if !plan.iter().any(|p| p.role == ProcessRole::MissionServer) {
        check.fail(
            "mission",
            "a mission needs its server: add a [[processes]] entry with role = \"mission-server\"",
        );
    }
}

/// Checks the world; returns whether its bounds are usable for inclusion checks.
fn world(check: &mut Checker, world: &World) -> bool {
    let tick_hz_ok = if world.tick_hz == 0 {
        check.fail("world.tick_hz", "must be > 0 (got 0)");
        false
    } else if !NS_PER_S.is_multiple_of(world.tick_hz) {
        check.fail(
            "world.tick_hz",
            format!(
                "must divide 1000000000, so that a tick lasts a whole number of nanoseconds (got {})",
                world.tick_hz
            ),
        );
        false
    } else {
        true
    };
    if !(1000..=MAX_PHYSICS_HZ).contains(&world.physics_hz) {
        check.fail(
            "world.physics_hz",
            format!(
                "must be in [1000, {MAX_PHYSICS_HZ}] (got {})",
                world.physics_hz
            ),
        );
    } else if tick_hz_ok && !world.physics_hz.is_multiple_of(world.tick_hz) {
        check.fail(
            "world.physics_hz",
            format!(
                "must be a multiple of world.tick_hz = {} (got {})",
                world.tick_hz, world.physics_hz
            ),
        );
    } else if !NS_PER_S.is_multiple_of(world.physics_hz) {
        check.fail(
            "world.physics_hz",
            format!(
                "must divide 1000000000, so that a step lasts a whole number of nanoseconds (got {})",
                world.physics_hz
            ),
        );
    }
    check.range(
        "world.gravity",
        world.gravity,
        AtLeast(0.0),
        AtMost(MAX_GRAVITY),
    );

    if let Some(gap) = world.obstacle_gap_m {
        check.range("world.obstacle_gap_m", gap, AtLeast(0.0), AtMost(100.0));
    }
    let bounds_ok = self::bounds(check, &world.bounds);
    for (i, obstacle) in world.obstacles.iter().enumerate() {
        self::obstacle(
            check,
            bounds_ok.then_some(&world.bounds),
            &format!("world.obstacles[{i}]"),
            obstacle,
        );
    }
    for (i, fan) in world.fans.iter().enumerate() {
        self::fan(
            check,
            bounds_ok.then_some(&world.bounds),
            &format!("world.fans[{i}]"),
            fan,
        );
    }
    if let Some(wind) = &world.wind {
        for (k, v) in wind.mean_mps.iter().enumerate() {
            check.range(
                &format!("world.wind.mean_mps[{k}]"),
                *v,
                AtLeast(-MAX_WIND_MPS),
                AtMost(MAX_WIND_MPS),
            );
        }
        check.range(
            "world.wind.gust_sigma_mps",
            wind.gust_sigma_mps,
            AtLeast(0.0),
            AtMost(MAX_WIND_MPS),
        );
        check.range(
            "world.wind.gust_tau_s",
            wind.gust_tau_s,
            Above(0.0),
            AtMost(3600.0),
        );
    }
    bounds_ok
}

/// Whether the bounds are usable for inclusion checks.
fn bounds(check: &mut Checker, bounds: &Bounds) -> bool {
    let mut finite = true;
    for (end, point) in [("min", &bounds.min), ("max", &bounds.max)] {
        for (axis, &value) in point.iter().enumerate() {
            finite &= check.range(
                &format!("world.bounds.{end}[{axis}]"),
                value,
                AtLeast(-MAX_COORDINATE_M),
                AtMost(MAX_COORDINATE_M),
            );
        }
    }
    if !finite {
        return false;
    }
    let mut ok = true;
    for axis in 0..3 {
        if bounds.max[axis] <= bounds.min[axis] {
            check.fail(
                format!("world.bounds.max[{axis}]"),
                format!(
                    "must be > world.bounds.min[{axis}] = {} (got {})",
                    bounds.min[axis], bounds.max[axis]
                ),
            );
            ok = false;
        }
    }
    if ok && !(bounds.min[2] <= 0.0 && 0.0 < bounds.max[2]) {
        check.fail(
            "world.bounds.min[2]",
            format!(
                "the floor (z = 0) must lie inside the bounds: must be <= 0 (got {})",
                bounds.min[2]
            ),
        );
        ok = false;
    }
    ok
}

fn obstacle(check: &mut Checker, bounds: Option<&Bounds>, at: &str, obstacle: &Obstacle) {
    // The obstacle's axis-aligned extent, when its numbers are valid.
    let (anchor, extent) = match *obstacle {
        Obstacle::Box {
            center,
            size,
            yaw_deg,
        } => {
            let ok = check.point(&format!("{at}.center"), &center)
                & check.positive_each(&format!("{at}.size"), &size)
                & check.finite(&format!("{at}.yaw_deg"), yaw_deg);
            let (sin, cos) = yaw_deg.to_radians().sin_cos();
            let half = [
                (size[0] * cos.abs() + size[1] * sin.abs()) / 2.0,
                (size[0] * sin.abs() + size[1] * cos.abs()) / 2.0,
                size[2] / 2.0,
            ];
            ("center", ok.then(|| around(center, half)))
        }
        Obstacle::Cylinder {
            base,
            radius,
            height,
        } => {
            let ok = check.point(&format!("{at}.base"), &base)
                & check.range(&format!("{at}.radius"), radius, Above(0.0), Unbounded)
                & check.range(&format!("{at}.height"), height, Above(0.0), Unbounded);
            let lo = [base[0] - radius, base[1] - radius, 0.0];
            let hi = [base[0] + radius, base[1] + radius, height];
            ("base", ok.then_some((lo, hi)))
        }
        Obstacle::Wall {
            from,
            to,
            height,
            thickness,
        } => {
            let mut ok = check.point(&format!("{at}.from"), &from)
                & check.point(&format!("{at}.to"), &to)
                & check.range(&format!("{at}.height"), height, Above(0.0), Unbounded)
                & check.range(&format!("{at}.thickness"), thickness, Above(0.0), Unbounded);
            if ok && from == to {
                check.fail(format!("{at}.to"), "must differ from `from`");
                ok = false;
            }
            let half = thickness / 2.0;
            let lo = [from[0].min(to[0]) - half, from[1].min(to[1]) - half, 0.0];
            let hi = [from[0].max(to[0]) + half, from[1].max(to[1]) + half, height];
            ("from", ok.then_some((lo, hi)))
        }
        Obstacle::Sphere { center, radius } => {
            let ok = check.point(&format!("{at}.center"), &center)
                & check.range(&format!("{at}.radius"), radius, Above(0.0), Unbounded);
            ("center", ok.then(|| around(center, [radius; 3])))
        }
    };
    if let (Some(bounds), Some((lo, hi))) = (bounds, extent)
        && !(bounds.contains(lo) && bounds.contains(hi))
    {
        check.fail(
            format!("{at}.{anchor}"),
            format!(
                "the obstacle, spanning {} to {}, leaves the world bounds",
                show(&lo),
                show(&hi)
            ),
        );
    }
}

fn around(center: [f64; 3], half: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    (
        std::array::from_fn(|i| center[i] - half[i]),
        std::array::from_fn(|i| center[i] + half[i]),
    )
}

/// `[x, y, z]` rounded to the millimetre, for messages.
fn show(point: &[f64]) -> String {
    let coordinates: Vec<String> = point
        .iter()
        .map(|v| ((v * 1000.0).round() / 1000.0).to_string())
        .collect();
    format!("[{}]", coordinates.join(", "))
}

fn fan(check: &mut Checker, bounds: Option<&Bounds>, at: &str, fan: &Fan) {
    check.inside(&format!("{at}.position"), &fan.position, bounds);
    check.finite(&format!("{at}.direction_deg"), fan.direction_deg);
    check.range(
        &format!("{at}.diameter"),
        fan.diameter,
        Above(0.0),
        Unbounded,
    );
    check.range(
        &format!("{at}.outlet_speed"),
        fan.outlet_speed,
        AtLeast(0.0),
        AtMost(MAX_OUTLET_SPEED),
    );
    check.range(
        &format!("{at}.turbulence_intensity"),
        fan.turbulence_intensity,
        AtLeast(0.0),
        AtMost(1.0),
    );
}

fn vehicle(
    check: &mut Checker,
    bounds: Option<&Bounds>,
    tick_hz: u32,
    at: &str,
    vehicle: &Vehicle,
) {
    check.name(&format!("{at}.name"), &vehicle.name);

    let position = vehicle.initial.position;
    if check.inside(&format!("{at}.initial.position"), &position, bounds)
        && vehicle.kind() == VehicleKind::Ground
        && position[2] != 0.0
    {
        check.fail(
            format!("{at}.initial.position[2]"),
            format!(
                "a ground vehicle starts on the floor: must be 0 (got {})",
                position[2]
            ),
        );
    }
    check.finite(&format!("{at}.initial.yaw_deg"), vehicle.initial.yaw_deg);
    self::failsafe(check, &format!("{at}.failsafe"), &vehicle.failsafe);
    let failsafe = &vehicle.failsafe;
    // Slower than the world's hard-impact speed (1 m/s), so a blind landing is soft.
    check.range(
        &format!("{at}.failsafe.blind_descent_rate_mps"),
        failsafe.blind_descent_rate_mps,
        Above(0.0),
        Below(1.0),
    );

    params(check, &format!("{at}.params"), vehicle);

    sensors(check, tick_hz, &format!("{at}.sensors"), &vehicle.sensors);
    serial_ports(check, at, vehicle);
    tree_avoidance(check, bounds, tick_hz, at, vehicle);

    let at = format!("{at}.control");
    if let Some(Control::PositionHold {
        setpoint, yaw_deg, ..
    }) = &vehicle.control
    {
        check.inside(&format!("{at}.setpoint"), setpoint, bounds);
        check.finite(&format!("{at}.yaw_deg"), *yaw_deg);
    }
    // A ground robot (the `ugv` process) drives to the setpoint's x-y and stops
    // there; a drone's heading and position controller do not apply.
    if let Some(Control::Mission { controller, gains }) = &vehicle.control
        && vehicle.kind() == VehicleKind::Ground
    {
        for (field, set) in [
            (
                "controller",
                *controller != crate::schema::PositionController::default(),
            ),
            ("gains", gains.is_some()),
        ] {
            if set {
                check.fail(
                    format!("{at}.{field}"),
                    "not for a ground robot: it drives to the orders' x-y with its own controller",
                );
            }
        }
    }
    if let Some(Control::PositionHold {
        yaw_deg,
        controller,
        oscillation,
        gains,
        ..
    }) = &vehicle.control
        && vehicle.kind() == VehicleKind::Ground
    {
        for (field, set) in [
            ("yaw_deg", *yaw_deg != 0.0),
            (
                "controller",
                *controller != crate::schema::PositionController::default(),
            ),
            ("oscillation", oscillation.is_some()),
            ("gains", gains.is_some()),
        ] {
            if set {
                check.fail(
                    format!("{at}.{field}"),
                    "not for a ground robot: it drives to the setpoint's x-y and stops there",
                );
            }
        }
    }
    if let Some(Control::PositionHold {
        oscillation: Some(oscillation),
        ..
    }) = &vehicle.control
    {
        let at = format!("{at}.oscillation");
        check.range(
            &format!("{at}.amplitude"),
            oscillation.amplitude,
            AtLeast(0.0),
            Unbounded,
        );
        check.range(
            &format!("{at}.period_s"),
            oscillation.period_s,
            Above(0.0),
            Unbounded,
        );
        check.range(
            &format!("{at}.start_s"),
            oscillation.start_s,
            AtLeast(0.0),
            Unbounded,
        );
    }
    if let Some(gains) = vehicle.control.as_ref().and_then(Control::gains) {
        for (axis, pid) in [("xy", &gains.xy), ("z", &gains.z)] {
            if let Some(pid) = pid {
                self::gains(check, &format!("{at}.gains.{axis}"), pid);
            }
        }
    }
}

/// The vehicle's serial ports and the companion board that writes to one.
fn serial_ports(check: &mut Checker, at: &str, vehicle: &Vehicle) {
    for (port, timing) in &vehicle.serial {
        check.identifier(&format!("{at}.serial"), port);
        for (field, problem) in timing.validate() {
            check.fail(format!("{at}.serial.{port}.{field}"), problem);
        }
    }
    let Some(companion) = &vehicle.companion else {
        return;
    };
    if !vehicle.serial.contains_key(&companion.port) {
        check.fail(
            format!("{at}.companion.port"),
            format!(
                "the companion writes to the serial port {:?}: declare it as [vehicles.serial.{}]",
                companion.port, companion.port
            ),
        );
    }
    if vehicle.sensors.lidar.is_none() {
        check.fail(
            format!("{at}.companion"),
            "the companion board filters the LiDAR's laps: fit [vehicles.sensors.lidar]",
        );
    }
}

/// A `kind = "tree-avoidance"` vehicle: the X550 with the sensors, the
/// companion and the autopilot configuration it flies.
fn tree_avoidance(
    check: &mut Checker,
    bounds: Option<&Bounds>,
    tick_hz: u32,
    at: &str,
    vehicle: &Vehicle,
) {
    let Some(Control::TreeAvoidance {
        goal,
        altitude_m,
        cruise_speed_mps,
        extra_radius_m,
        ..
    }) = vehicle.control
    else {
        return;
    };
    let control = format!("{at}.control");
    if vehicle.model != VehicleModel::X550 {
        check.fail(
            format!("{at}.model"),
            format!(
                "tree avoidance flies the SDNLC of the paper's 550 mm frame: must be \"x550\" (got {:?})",
                vehicle.model
            ),
        );
    }
    let mut ok = check.range(
        &format!("{control}.altitude_m"),
        altitude_m,
        Above(0.0),
        AtMost(bounds.map_or(f64::MAX, |b| b.max[2])),
    );
    ok &= check.inside(
        &format!("{control}.goal"),
        &[goal[0], goal[1], altitude_m],
        bounds,
    );
    ok &= check.range(
        &format!("{control}.cruise_speed_mps"),
        cruise_speed_mps,
        Above(0.0),
        AtMost(MAX_TREE_CRUISE_SPEED_MPS),
    );
    ok &= check.range(
        &format!("{control}.extra_radius_m"),
        extra_radius_m,
        Above(0.0),
        AtMost(MAX_TREE_EXTRA_RADIUS_M),
    );
    let sensors = &vehicle.sensors;
    for (sensor, fitted) in [
        ("gps", sensors.gps.is_some()),
        ("barometer", sensors.barometer.is_some()),
        ("lidar", sensors.lidar.is_some()),
    ] {
        if !fitted {
            ok = false;
            check.fail(
                format!("{at}.sensors.{sensor}"),
                "the tree-avoidance autopilot flies on GPS and the barometer and sees trees with the LiDAR: fit it",
            );
        }
    }
    if vehicle.companion.is_none() {
        ok = false;
        check.fail(
            format!("{at}.companion"),
            "the tree-avoidance autopilot reads the trees from a companion board: add [vehicles.companion]",
        );
    }
    if ok
        && tick_hz > 0
        && let Some(config) = vehicle.tree_flight(1.0 / f64::from(tick_hz))
        && let Err(e) = config.validate()
    {
        check.fail(control, e.to_string());
    }
}

/// The model overrides: each only where the world's model has it (as
/// `sim_world`'s `vehicle_model` applies them), within physical limits.
fn params(check: &mut Checker, at: &str, vehicle: &Vehicle) {
    let params = &vehicle.params;
    let model = vehicle.model;
    let applies = |name: &str| match name {
        "mass" | "inertia" => matches!(model, VehicleModel::Qdrone | VehicleModel::X550),
        "max_speed" => !matches!(model, VehicleModel::Qdrone | VehicleModel::X550),
        _ => model == VehicleModel::Bebop,
    };
    let set = [
        ("mass", params.mass.is_some()),
        ("inertia", params.inertia.is_some()),
        ("max_speed", params.max_speed.is_some()),
        (
            "horizontal_time_constant_s",
            params.horizontal_time_constant_s.is_some(),
        ),
    ];
    for (name, set) in set {
        if set && !applies(name) {
            check.fail(
                format!("{at}.{name}"),
                format!("does not apply to the {model:?} model"),
            );
        }
    }
    if let Some(mass) = params.mass {
        check.range(
            &format!("{at}.mass"),
            mass,
            AtLeast(MASS_KG.0),
            AtMost(MASS_KG.1),
        );
    }
    if let Some(inertia) = params.inertia {
        let mut ok = true;
        for (i, &moment) in inertia.iter().enumerate() {
            ok &= check.range(
                &format!("{at}.inertia[{i}]"),
                moment,
                AtLeast(INERTIA_KG_M2.0),
                AtMost(INERTIA_KG_M2.1),
            );
        }
        // Principal moments of a rigid body: each at most the sum of the others.
        if ok && let Some(i) = (0..3).find(|&i| 2.0 * inertia[i] > inertia.iter().sum::<f64>()) {
            check.fail(
                format!("{at}.inertia[{i}]"),
                format!(
                    "principal moments obey the triangle inequality: must be <= {} (the sum of the other two; got {})",
                    inertia.iter().sum::<f64>() - inertia[i],
                    inertia[i]
                ),
            );
        }
    }
    if let Some(speed) = params.max_speed {
        check.range(
            &format!("{at}.max_speed"),
            speed,
            Above(0.0),
            AtMost(MAX_SPEED_MPS),
        );
    }
    if let Some(tau) = params.horizontal_time_constant_s {
        check.range(
            &format!("{at}.horizontal_time_constant_s"),
            tau,
            AtLeast(TIME_CONSTANT_S.0),
            AtMost(TIME_CONSTANT_S.1),
        );
    }
}

/// The failsafe timeouts, then the control configurations the vehicle
/// processes build from them (see `components.rs`).
fn failsafe(check: &mut Checker, at: &str, failsafe: &Failsafe) {
    let before = check.violations.len();
    let max = AtMost(control::failsafe::MAX_TIMEOUT_S);
    for (name, value, lo) in [
        ("pose_timeout_s", failsafe.pose_timeout_s, Above(0.0)),
        ("estimate_hold_s", failsafe.estimate_hold_s, AtLeast(0.0)),
        (
            "datalink_loss_timeout_s",
            failsafe.datalink_loss_timeout_s,
            Above(0.0),
        ),
        (
            "datalink_hold_then_land_s",
            failsafe.datalink_hold_then_land_s,
            AtLeast(0.0),
        ),
        ("command_max_age_s", failsafe.command_max_age_s, Above(0.0)),
    ] {
        check.range(&format!("{at}.{name}"), value, lo, max);
    }
    if check.violations.len() > before {
        return;
    }
    use control::failsafe::FailsafeConfigError as E;
    let [order_stale, pose_stale] = failsafe.ugv_stale_stops();
    let built = [
        (failsafe.pose_source().validate(), None),
        (failsafe.datalink().validate(), None),
        (failsafe.command_age().validate(), None),
        (order_stale.validate(), Some("datalink_loss_timeout_s")),
        (pose_stale.validate(), Some("pose_timeout_s")),
    ];
    for (result, stale) in built {
        let Err(e) = result else { continue };
        let (E::NotPositive { field, .. } | E::Negative { field, .. } | E::TooLong { field, .. }) =
            e;
        let field = match (field, stale) {
            ("stale_timeout_s", Some(stale)) => stale,
            ("loss_timeout_s", _) => "datalink_loss_timeout_s",
            ("hold_then_land_s", _) => "datalink_hold_then_land_s",
            ("max_age_s", _) => "command_max_age_s",
            (field, _) => field,
        };
        check.fail(format!("{at}.{field}"), e);
    }
}

fn gains(check: &mut Checker, at: &str, pid: &PidGains) {
    for (name, gain) in [("kp", pid.kp), ("ki", pid.ki), ("kd", pid.kd)] {
        check.range(&format!("{at}.{name}"), gain, AtLeast(0.0), Unbounded);
    }
}

fn sensors(check: &mut Checker, tick_hz: u32, at: &str, sensors: &Sensors) {
    let rate = |check: &mut Checker, sensor: &str, rate_hz: f64, lo: Limit, hi: Limit| {
        let field = format!("{at}.{sensor}.rate_hz");
        if !check.range(&field, rate_hz, lo, hi) {
            return;
        }
        // The world schedules sensors at whole rates.
        if rate_hz.fract() != 0.0 || rate_hz < 1.0 {
            check.fail(
                field,
                format!("must be a whole number of Hz, >= 1 (got {rate_hz})"),
            );
        } else if tick_hz > 0 && rate_hz > f64::from(tick_hz) {
            check.fail(
                field,
                format!(
                    "must not exceed world.tick_hz = {tick_hz}: the world publishes at most once per tick (got {rate_hz})"
                ),
            );
        }
    };
    if let Some(mocap) = &sensors.mocap {
        rate(check, "mocap", mocap.rate_hz, Above(0.0), Unbounded);
        check.range(
            &format!("{at}.mocap.noise_m"),
            mocap.noise_m,
            AtLeast(0.0),
            AtMost(MAX_NOISE_M),
        );
        check.range(
            &format!("{at}.mocap.dropout_probability"),
            mocap.dropout_probability,
            AtLeast(0.0),
            Below(1.0),
        );
    }
    if let Some(gps) = &sensors.gps {
        rate(check, "gps", gps.rate_hz, Above(0.0), AtMost(20.0));
        check.range(
            &format!("{at}.gps.noise_m"),
            gps.noise_m,
            AtLeast(0.0),
            AtMost(MAX_GPS_NOISE_M),
        );
    }
    if let Some(barometer) = &sensors.barometer {
        rate(
            check,
            "barometer",
            barometer.rate_hz,
            Above(0.0),
            AtMost(200.0),
        );
        check.range(
            &format!("{at}.barometer.noise_m"),
            barometer.noise_m,
            AtLeast(0.0),
            AtMost(MAX_NOISE_M),
        );
    }
    if let Some(camera) = &sensors.depth_camera {
        let at = format!("{at}.depth_camera");
        rate(
            check,
            "depth_camera",
            camera.rate_hz,
            Above(0.0),
            AtMost(54.0),
        );
        for (name, pixels) in [("width", camera.width), ("height", camera.height)] {
            if pixels == 0 {
                check.fail(format!("{at}.{name}"), "must be > 0 (got 0)");
            }
        }
        let points = u64::from(camera.width) * u64::from(camera.height);
        if points > MAX_CLOUD_POINTS as u64 {
            check.fail(
                format!("{at}.width"),
                format!(
                    "width × height must be at most {MAX_CLOUD_POINTS}, the largest cloud a sample holds (got {points})"
                ),
            );
        }
        check.range(
            &format!("{at}.h_fov_deg"),
            camera.h_fov_deg,
            Above(0.0),
            Below(180.0),
        );
        check.range(
            &format!("{at}.v_fov_deg"),
            camera.v_fov_deg,
            Above(0.0),
            Below(180.0),
        );
        // Beyond the SR4000's 0.1 m minimum range (the world's camera model).
        check.range(
            &format!("{at}.max_range_m"),
            camera.max_range_m,
            Above(0.1),
            AtMost(10.0),
        );
        check.range(
            &format!("{at}.noise_m"),
            camera.noise_m,
            AtLeast(0.0),
            AtMost(MAX_NOISE_M),
        );
    }
    if let Some(lidar) = &sensors.lidar {
        let at = format!("{at}.lidar");
        rate(check, "lidar", lidar.rate_hz, AtLeast(2.0), AtMost(10.0));
        // The world's Sweep model scans at 1° only.
        if lidar.resolution_deg != 1.0 {
            check.fail(
                format!("{at}.resolution_deg"),
                format!(
                    "the world's lidar scans at 1 degree: must be 1 (got {})",
                    lidar.resolution_deg
                ),
            );
        }
        // Beyond the Sweep's 0.15 m minimum range.
        check.range(
            &format!("{at}.max_range_m"),
            lidar.max_range_m,
            Above(0.15),
            AtMost(40.0),
        );
        check.range(
            &format!("{at}.noise_m"),
            lidar.noise_m,
            AtLeast(0.0),
            AtMost(MAX_NOISE_M),
        );
    }
    if let Some(sonar) = &sensors.ultrasonic {
        let at = format!("{at}.ultrasonic");
        rate(check, "ultrasonic", sonar.rate_hz, Above(0.0), AtMost(20.0));
        check.range(
            &format!("{at}.cone_deg"),
            sonar.cone_deg,
            Above(0.0),
            Below(180.0),
        );
        let limits_ok =
            check.range(
                &format!("{at}.min_m"),
                sonar.min_m,
                AtLeast(0.02),
                Unbounded,
            ) & check.range(&format!("{at}.max_m"), sonar.max_m, Unbounded, AtMost(4.0));
        if limits_ok && sonar.max_m <= sonar.min_m {
            check.fail(
                format!("{at}.max_m"),
                format!("must be > min_m = {} (got {})", sonar.min_m, sonar.max_m),
            );
        }
    }
    if let Some(battery) = &sensors.battery {
        let at = format!("{at}.battery");
        check.range(
            &format!("{at}.capacity_wh"),
            battery.capacity_wh,
            Above(0.0),
            Unbounded,
        );
        check.range(
            &format!("{at}.initial_fraction"),
            battery.initial_fraction,
            Above(0.0),
            AtMost(1.0),
        );
    }
}

/// Checks the `[[processes]]` entries one by one.
fn process_entries(check: &mut Checker, scenario: &Scenario) {
    let mut world_entry = None;
    for (i, entry) in scenario.processes.iter().enumerate() {
        let at = format!("processes[{i}]");
        if entry.role == ProcessRole::World {
            if let Some(first) = world_entry {
                check.fail(
                    format!("{at}.role"),
                    format!("there is one world, already declared by processes[{first}]"),
                );
            } else {
                world_entry = Some(i);
            }
            if entry.name != "world" {
                check.fail(
                    format!("{at}.name"),
                    format!(
                        "the world process is named \"world\" (got {:?})",
                        entry.name
                    ),
                );
            }
            if entry.count.is_some() {
                check.fail(format!("{at}.count"), "there is one world: no `count`");
            }
            if entry.lockstep.is_some() {
                check.fail(
                    format!("{at}.lockstep"),
                    "the world drives the clock: it does not follow it",
                );
            }
        } else {
            check.identifier(&format!("{at}.name"), &entry.name);
        }
        if entry.role == ProcessRole::Service && entry.binary.is_none() {
            check.fail(
                &at,
                "missing field `binary`: a service has no default binary",
            );
        }
        if entry.binary.as_deref() == Some("") {
            check.fail(format!("{at}.binary"), "must not be empty");
        }
        environment(check, &format!("{at}.env"), &entry.env);
        supervision(check, &format!("{at}.supervision"), &entry.supervision);
        instances(check, &at, entry);
    }
}

/// Checks the instance overrides of the entry at `at`.
fn instances(check: &mut Checker, at: &str, entry: &ProcessEntry) {
    if entry.count.is_none() && !entry.instances.is_empty() {
        check.fail(
            format!("{at}.instances"),
            "instance overrides need a fleet template: the entry has no `count`",
        );
    }
    if let Some(count) = entry.count
        && !(1..=MAX_INSTANCES).contains(&count)
    {
        check.fail(
            format!("{at}.count"),
            format!("must be in [1, {MAX_INSTANCES}] (got {count})"),
        );
    }
    let mut first_use: HashMap<u32, usize> = HashMap::new();
    for (j, instance) in entry.instances.iter().enumerate() {
        let at = format!("{at}.instances[{j}]");
        if let Some(count) = entry.count {
            if !(1..=count).contains(&instance.index) {
                check.fail(
                    format!("{at}.index"),
                    format!("must be in [1, count = {count}] (got {})", instance.index),
                );
            } else if let Some(first) = first_use.get(&instance.index) {
                check.fail(
                    format!("{at}.index"),
                    format!(
                        "instance {} is already overridden by instances[{first}]",
                        instance.index
                    ),
                );
            } else {
                first_use.insert(instance.index, j);
            }
        }
        environment(check, &format!("{at}.env"), &instance.env);
        supervision(check, &format!("{at}.supervision"), &instance.supervision);
    }
}

/// Environment variable names must be usable by `execve`.
fn environment(check: &mut Checker, at: &str, env: &BTreeMap<String, String>) {
    for key in env.keys() {
        if key.is_empty() || key.contains(['=', '\0']) {
            check.fail(
                at,
                format!("variable names must be non-empty, without '=' or NUL (got {key:?})"),
            );
        }
    }
}

/// Checks the numbers one supervision table sets.
fn supervision(check: &mut Checker, at: &str, settings: &SupervisionSettings) {
    let durations = [
        ("backoff_initial_s", settings.backoff_initial_s),
        ("backoff_max_s", settings.backoff_max_s),
        ("restart_period_s", settings.restart_period_s),
        ("ready_timeout_s", settings.ready_timeout_s),
        ("heartbeat_deadline_s", settings.heartbeat_deadline_s),
        ("stop_grace_s", settings.stop_grace_s),
    ];
    for (name, value) in durations {
        if let Some(value) = value {
            check.range(
                &format!("{at}.{name}"),
                value,
                Above(0.0),
                AtMost(MAX_SUPERVISION_S as f64),
            );
        }
    }
}

/// Checks the expanded plan: names, and the rules between supervision tables.
fn planned_processes(check: &mut Checker, scenario: &Scenario, plan: &[Expanded<'_>]) {
    if plan.len() + 1 > MAX_PROCESSES {
        let field = if scenario.processes.is_empty() {
            "vehicles"
        } else {
            "processes"
        };
        check.fail(
            field,
            format!(
                "the run has {} processes and lab: at most {MAX_PROCESSES} in all fit the lab's services",
                plan.len()
            ),
        );
    }
    let mut first_use: HashMap<&str, &str> = HashMap::new();
    for process in plan {
        // A vehicle's own name is checked with the vehicle.
        let vehicle_name =
            process.name_field.starts_with("vehicles") && process.name_field.ends_with(".name");
        if process.name.len() > MAX_NAME_LEN && !vehicle_name {
            check.fail(
                &process.name_field,
                format!(
                    "process {:?} has {} bytes: at most {MAX_NAME_LEN} fit the samples' name buffer",
                    process.name,
                    process.name.len()
                ),
            );
        }
        if process.name == "lab" {
            check.fail(
                &process.name_field,
                "\"lab\" is the supervisor's own name: no process may bear it",
            );
        } else if let Some(first) = first_use.get(process.name.as_str()) {
            check.fail(
                &process.name_field,
                format!(
                    "duplicate process name {:?} (first declared by {first})",
                    process.name
                ),
            );
        } else {
            first_use.insert(&process.name, &process.field);
        }
        if process.role == ProcessRole::Companion
            && !scenario
                .vehicles
                .iter()
                .any(|v| v.companion_process().as_ref() == Some(&process.name))
        {
            check.fail(
                &process.name_field,
                format!(
                    "a companion process is named `<vehicle>-companion` after a vehicle with a [vehicles.companion] table, and none makes {:?}",
                    process.name
                ),
            );
        }
        if process.role == ProcessRole::Vehicle && scenario.vehicle(&process.name).is_none() {
            check.fail(
                &process.name_field,
                format!(
                    "a vehicle process bears its vehicle's name, and no vehicle is named {:?}",
                    process.name
                ),
            );
        }
        backoff_order(check, process);
    }
}

/// What the built-in vehicle processes (`drone`, `ugv`) refuse at start-up.
fn vehicle_processes(
    check: &mut Checker,
    scenario: &Scenario,
    plan: &[Expanded<'_>],
    bounds: Option<&Bounds>,
) {
    for process in plan.iter().filter(|p| p.role == ProcessRole::Vehicle) {
        let binary = process.binary.as_deref().map(std::path::Path::new);
        let binary = binary.and_then(|b| b.file_name()).and_then(|b| b.to_str());
        let Some(i) = scenario
            .vehicles
            .iter()
            .position(|v| v.name == process.name)
        else {
            continue;
        };
        let (vehicle, at) = (&scenario.vehicles[i], format!("vehicles[{i}]"));
        let problem = match (binary, vehicle.control) {
            (Some(binary @ ("drone" | "ugv")), None) => Some((
                at,
                format!("the {binary} process needs a [vehicles.control] table"),
            )),
            (Some("drone"), Some(Control::PositionHold { .. } | Control::Mission { .. }))
                if vehicle.model != VehicleModel::Qdrone =>
            {
                Some((
                    format!("{at}.control.kind"),
                    format!(
                        "the drone process flies only QDrones this way; a {:?} flies a formation",
                        vehicle.model
                    ),
                ))
            }
            (Some("drone"), Some(Control::Station {})) if vehicle.model != VehicleModel::Bebop => {
                Some((
                    format!("{at}.control.kind"),
                    format!(
                        "the ground station flies a Bebop's normalised autopilot inputs; a {:?} has no such autopilot",
                        vehicle.model
                    ),
                ))
            }
            (_, Some(Control::Station {}))
                if scenario
                    .path_following
                    .as_ref()
                    .is_none_or(|p| p.ugv != vehicle.name && p.uav != vehicle.name) =>
            {
                Some((
                    format!("{at}.control.kind"),
                    format!(
                        "{:?} acts on the ground station, and no [path_following] names it",
                        vehicle.name
                    ),
                ))
            }
            (Some("ugv"), Some(Control::Station {})) if vehicle.sensors.mocap.is_none() => Some((
                format!("{at}.sensors"),
                "the ground station tracks the ground robot by motion capture: fit [vehicles.sensors.mocap]".to_owned(),
            )),
            (Some("ugv" | "drone"), Some(Control::Station {})) => None,
            (Some("ugv"), _) if vehicle.model != VehicleModel::Qbot2e => Some((
                format!("{at}.model"),
                format!(
                    "the ugv process drives the QBot 2e on its own (its avoidance is sized for its 35 cm base); a {:?} drives on a ground station's commands (kind = \"station\")",
                    vehicle.model
                ),
            )),
            (Some("ugv"), Some(Control::Formation {})) => Some((
                format!("{at}.control.kind"),
                "a ground robot follows orders (\"mission\") or drives to a point (\"position-hold\")".to_owned(),
            )),
            (Some("ugv"), Some(_)) if vehicle.sensors.mocap.is_none() => Some((
                format!("{at}.sensors"),
                "the ground robot drives on motion capture: fit [vehicles.sensors.mocap]".to_owned(),
            )),
            (Some("ugv"), Some(_)) => bounds.and_then(|bounds| {
                let config = vehicle.ugv_avoidance(bounds);
                config.validate().err().map(|e| {
                    (
                        "world.bounds".to_owned(),
                        format!(
                            "{:?} plans over the bounds on a {} m grid: {e}",
                            vehicle.name, config.planner.cell_size_m
                        ),
                    )
                })
            }),
            _ => None,
        };
        if let Some((field, message)) = problem {
            check.fail(field, message);
        }
    }
}

/// The resolved backoff must not start above its cap. The violation is located in
/// the most specific table that sets either end.
fn backoff_order(check: &mut Checker, process: &Expanded<'_>) {
    let resolved = process.supervision();
    let (initial, max) = (resolved.backoff_initial_s, resolved.backoff_max_s);
    let usable = |value: f64| value.is_finite() && value > 0.0;
    if !(usable(initial) && usable(max)) || initial <= max {
        return;
    }
    let layer = process
        .layers
        .iter()
        .find(|layer| {
            layer.settings.backoff_initial_s.is_some() || layer.settings.backoff_max_s.is_some()
        })
        .expect("the built-in backoff is ordered, so some table sets an end");
    if layer.settings.backoff_initial_s.is_some() {
        check.fail(
            format!("{}.backoff_initial_s", layer.field),
            format!("must be <= backoff_max_s = {max} (got {initial})"),
        );
    } else {
        check.fail(
            format!("{}.backoff_max_s", layer.field),
            format!("must be >= backoff_initial_s = {initial} (got {max})"),
        );
    }
}

fn checks(check: &mut Checker, scenario: &Scenario, plan: &[Expanded<'_>]) {
    let mut first_use: HashMap<&str, usize> = HashMap::new();
    for (i, entry) in scenario.checks.iter().enumerate() {
        let at = format!("checks[{i}]");
        if entry.name.trim().is_empty() {
            check.fail(format!("{at}.name"), "must not be empty");
        } else if let Some(first) = first_use.get(entry.name.as_str()) {
            check.fail(
                format!("{at}.name"),
                format!(
                    "duplicate check name {:?} (first used by checks[{first}])",
                    entry.name
                ),
            );
        } else {
            first_use.insert(&entry.name, i);
        }
        for (measures, table, present) in [
            (
                entry.metric.is_mission(),
                "mission",
                scenario.mission.is_some(),
            ),
            (
                entry.metric.is_formation(),
                "formation",
                scenario.formation.is_some(),
            ),
            (
                entry.metric.is_path_following(),
                "path_following",
                scenario.path_following.is_some(),
            ),
        ] {
            if measures && !present {
                check.fail(
                    format!("{at}.metric"),
                    format!(
                        "{:?} measures the [{table}], and the scenario has none",
                        entry.metric.as_str()
                    ),
                );
            }
        }
        let tree_vehicles = scenario
            .vehicles
            .iter()
            .filter(|v| matches!(v.control, Some(Control::TreeAvoidance { .. })))
            .count();
        if entry.metric.is_tree_avoidance() && tree_vehicles != 1 {
            check.fail(
                format!("{at}.metric"),
                format!(
                    "{:?} measures the scenario's tree-avoidance vehicle, and it has {tree_vehicles}: exactly one is measured",
                    entry.metric.as_str()
                ),
            );
        }
        check_subject(check, scenario, plan, &at, entry);
        check_window(check, scenario.duration_s, &at, entry);
        check_limits(check, &at, entry);
        vacuous_distance(check, &at, entry, &scenario.world.bounds);
    }
}

/// The vehicle or process a check measures.
fn check_subject(
    check: &mut Checker,
    scenario: &Scenario,
    plan: &[Expanded<'_>],
    at: &str,
    entry: &Check,
) {
    let metric = entry.metric.as_str();
    match &entry.vehicle {
        None if entry.metric.needs_vehicle() => check.fail(
            at,
            format!("missing field `vehicle`: {metric} measures one vehicle"),
        ),
        None => {}
        Some(_) if !entry.metric.is_per_vehicle() => check.fail(
            format!("{at}.vehicle"),
            format!("{metric} is not measured per vehicle"),
        ),
        Some(name) => match scenario.vehicle(name) {
            None => check.fail(
                format!("{at}.vehicle"),
                format!(
                    "unknown vehicle {name:?} (the vehicles are: {})",
                    listing(scenario.vehicles.iter().map(|v| v.name.as_str()))
                ),
            ),
            Some(vehicle)
                if entry.metric.is_setpoint_error()
                    && !matches!(vehicle.control, Some(Control::PositionHold { .. })) =>
            {
                check.fail(
                    format!("{at}.vehicle"),
                    format!("vehicle {name:?} has no position-hold control, hence no setpoint"),
                );
            }
            Some(_) => {}
        },
    }
    let axis_error = entry.metric == Metric::AxisError;
    let formation_error = entry.metric == Metric::PathFormationError;
    let tree_error = matches!(
        entry.metric,
        Metric::TreeTrackingError | Metric::TreeTruthError
    );
    for (field, present, needed, users) in [
        (
            "axis",
            entry.axis.is_some(),
            axis_error || tree_error,
            "axis_error, tree_tracking_error_m and tree_truth_error",
        ),
        (
            "statistic",
            entry.statistic.is_some(),
            axis_error || formation_error || tree_error,
            "axis_error, path_formation_error, tree_tracking_error_m and tree_truth_error",
        ),
        (
            "component",
            entry.component.is_some(),
            formation_error,
            "path_formation_error",
        ),
    ] {
        if needed && !present {
            check.fail(at, format!("missing field `{field}`: {metric} needs one"));
        } else if !needed && present {
            check.fail(
                format!("{at}.{field}"),
                format!("applies only to {users}, not to {metric}"),
            );
        }
    }
    if entry.metric == Metric::TreeTrackingError && entry.axis == Some(crate::schema::Axis::Yaw) {
        check.fail(
            format!("{at}.axis"),
            "the estimate is of position: x, y or z (yaw is measured by tree_truth_error)",
        );
    }
    if (formation_error || tree_error)
        && let Some(statistic) = entry.statistic
        && !matches!(
            statistic,
            Statistic::Max | Statistic::Mean | Statistic::Rmse
        )
    {
        check.fail(
            format!("{at}.statistic"),
            format!(
                "{metric} is a magnitude: max, mean or rmse (got {:?})",
                statistic.as_str()
            ),
        );
    }
    if let Some(paper) = entry.paper {
        check.finite(&format!("{at}.paper"), paper);
    }
    check_tolerance(check, scenario, at, entry);
    let counts_restarts = entry.metric == Metric::Restarts;
    match &entry.process {
        None if counts_restarts => check.fail(
            at,
            format!("missing field `process`: {metric} counts one process's restarts"),
        ),
        None => {}
        Some(_) if !counts_restarts => check.fail(
            format!("{at}.process"),
            format!("applies only to the restarts metric, not to {metric}"),
        ),
        Some(name) if !plan.iter().any(|process| process.name == *name) => check.fail(
            format!("{at}.process"),
            format!(
                "unknown process {name:?} (the processes are: {})",
                listing(plan.iter().map(|p| p.name.as_str()))
            ),
        ),
        Some(_) => {}
    }
}

/// A tolerance says why it is there, applies to the release rule only, and is
/// smaller than the rule itself.
fn check_tolerance(check: &mut Checker, scenario: &Scenario, at: &str, entry: &Check) {
    let metric = entry.metric.as_str();
    let basis = entry.tolerance_basis.as_deref().map(str::trim);
    match (entry.tolerance_m, basis) {
        (None, None) => {}
        (Some(_), _) | (_, Some(_)) if entry.metric != Metric::MissionReleaseViolations => {
            let field = if entry.tolerance_m.is_some() {
                "tolerance_m"
            } else {
                "tolerance_basis"
            };
            check.fail(
                format!("{at}.{field}"),
                format!("applies only to mission_release_violations, not to {metric}"),
            );
        }
        (Some(_), None | Some("")) => check.fail(
            at,
            "missing field `tolerance_basis`: say what noise bound the tolerance is",
        ),
        (None, Some(_)) => check.fail(
            format!("{at}.tolerance_basis"),
            "a basis without `tolerance_m`",
        ),
        (Some(tolerance), Some(_)) => {
            let rule = scenario
                .mission
                .as_ref()
                .map_or(f64::INFINITY, |m| m.release_distance_m);
            check.range(
                &format!("{at}.tolerance_m"),
                tolerance,
                AtLeast(0.0),
                Below(rule),
            );
        }
    }
}

/// `0 <= from_s < to_s <= duration_s`, for the setpoint metrics only.
fn check_window(check: &mut Checker, duration_s: f64, at: &str, entry: &Check) {
    let window = [("from_s", entry.from_s), ("to_s", entry.to_s)];
    if !entry.metric.has_window() {
        for (name, value) in window {
            if value.is_some() {
                check.fail(
                    format!("{at}.{name}"),
                    format!(
                        "a time window applies only to the setpoint, altitude and bounds metrics, not to {}",
                        entry.metric.as_str()
                    ),
                );
            }
        }
        return;
    }
    let duration = (duration_s.is_finite() && duration_s > 0.0).then_some(duration_s);
    let from_ok = entry.from_s.is_none_or(|from| {
        let hi = duration.map_or(Unbounded, Below);
        check.range(&format!("{at}.from_s"), from, AtLeast(0.0), hi)
    });
    let to_ok = entry.to_s.is_none_or(|to| {
        let hi = duration.map_or(Unbounded, AtMost);
        check.range(&format!("{at}.to_s"), to, Above(0.0), hi)
    });
    if let (Some(from), Some(to)) = (entry.from_s, entry.to_s)
        && from_ok
        && to_ok
        && to <= from
    {
        check.fail(
            format!("{at}.to_s"),
            format!("must be > from_s = {from} (got {to})"),
        );
    }
}

/// At least one finite limit; `min <= max`.
fn check_limits(check: &mut Checker, at: &str, entry: &Check) {
    if let Some(compare) = &entry.compare {
        check.range(
            &format!("{at}.compare.factor"),
            compare.factor,
            Above(0.0),
            AtMost(1e6),
        );
        if compare.scenario.trim().is_empty() {
            check.fail(
                format!("{at}.compare.scenario"),
                "must name the other scenario's file",
            );
        }
    }
    if entry.min.is_none() && entry.max.is_none() && entry.compare.is_none() {
        check.fail(at, "a check needs `max`, `min`, `compare` or a combination");
        return;
    }
    let min_ok = entry
        .min
        .is_none_or(|min| check.finite(&format!("{at}.min"), min));
    let max_ok = entry
        .max
        .is_none_or(|max| check.finite(&format!("{at}.max"), max));
    if let (Some(min), Some(max)) = (entry.min, entry.max)
        && min_ok
        && max_ok
        && max < min
    {
        check.fail(
            format!("{at}.max"),
            format!("must be >= min = {min} (got {max})"),
        );
    }
}

/// A distance metric's `max` at or beyond the bounds' diagonal passes for any
/// vehicle inside them: the check would be vacuous.
fn vacuous_distance(check: &mut Checker, at: &str, entry: &Check, bounds: &Bounds) {
    let distance = matches!(
        entry.metric,
        Metric::SetpointErrorMax
            | Metric::SetpointErrorRms
            | Metric::MissionLandingError
            | Metric::FormationGoalError
            | Metric::FormationDistanceErrorMax
    );
    let diagonal = (0..3)
        .map(|i| (bounds.max[i] - bounds.min[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    if let Some(max) = entry.max
        && distance
        && diagonal.is_finite()
        && max >= diagonal
    {
        check.fail(
            format!("{at}.max"),
            format!(
                "must be < {} m, the world bounds' diagonal: no vehicle inside them is farther, so the check could never fail (got {max})",
                (diagonal * 1000.0).round() / 1000.0
            ),
        );
    }
}

/// `a, b, c`, or `none`.
fn listing<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let names: Vec<&str> = names.collect();
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}

/// One end of an allowed interval.
#[derive(Clone, Copy)]
enum Limit {
    Unbounded,
    /// Exclusive lower limit.
    Above(f64),
    /// Inclusive lower limit.
    AtLeast(f64),
    /// Exclusive upper limit.
    Below(f64),
    /// Inclusive upper limit.
    AtMost(f64),
}
use Limit::{Above, AtLeast, AtMost, Below, Unbounded};

impl Limit {
    fn admits(self, value: f64) -> bool {
        match self {
            Unbounded => true,
            Above(limit) => value > limit,
            AtLeast(limit) => value >= limit,
            Below(limit) => value < limit,
            AtMost(limit) => value <= limit,
        }
    }
}

/// "> 0", "in [2, 10]", ...
fn describe(lo: Limit, hi: Limit) -> String {
    match (lo, hi) {
        (Above(a), Unbounded) => format!("> {a}"),
        (AtLeast(a), Unbounded) => format!(">= {a}"),
        (Unbounded, Below(b)) => format!("< {b}"),
        (Unbounded, AtMost(b)) => format!("<= {b}"),
        _ => {
            let (open, a) = match lo {
                Above(a) => ('(', a),
                AtLeast(a) => ('[', a),
                _ => ('(', f64::NEG_INFINITY),
            };
            let (close, b) = match hi {
                Below(b) => (')', b),
                AtMost(b) => (']', b),
                _ => (')', f64::INFINITY),
            };
            format!("in {open}{a}, {b}{close}")
        }
    }
}

fn network(check: &mut Checker, scenario: &Scenario, plan: &[Expanded<'_>]) {
    for (name, profile) in &scenario.network.profiles {
        let at = format!("network.profiles.{name}");
        check.identifier_like(&at, name);
        for (field, message) in profile.validate() {
            check.fail(format!("{at}.{field}"), message);
        }
    }
    for (i, assignment) in scenario.network.links.iter().enumerate() {
        let at = format!("network.links[{i}]");
        link(check, &format!("{at}.link"), &assignment.link, plan);
        profile_name(
            check,
            &format!("{at}.profile"),
            &assignment.profile,
            scenario,
        );
    }
}

/// The link's ends must be well formed and each match something in the run.
fn link(check: &mut Checker, field: &str, text: &str, plan: &[Expanded<'_>]) {
    let directions = match parse_link(text) {
        Ok(directions) => directions,
        Err(message) => return check.fail(field, message),
    };
    for (from, to) in directions {
        for end in [from, to] {
            let pattern = netem::Pattern::new(&end);
            let known = pattern.matches(MOCAP_STATION)
                || plan.iter().any(|process| pattern.matches(&process.name));
            if !known {
                let names: Vec<&str> = plan.iter().map(|p| p.name.as_str()).collect();
                return check.fail(
                    field,
                    format!(
                        "{end:?} matches no process of the run (it has {}, and {MOCAP_STATION} for the motion-capture station)",
                        names.join(", ")
                    ),
                );
            }
        }
    }
}

fn profile_name(check: &mut Checker, field: &str, name: &str, scenario: &Scenario) {
    if !scenario.network.profiles.contains_key(name) {
        let known: Vec<&str> = scenario
            .network
            .profiles
            .keys()
            .map(String::as_str)
            .collect();
        check.fail(
            field,
            format!(
                "no profile {name:?} in [network.profiles] (it has: {})",
                if known.is_empty() {
                    "none".to_owned()
                } else {
                    known.join(", ")
                }
            ),
        );
    }
}

fn faults(check: &mut Checker, scenario: &Scenario, plan: &[Expanded<'_>]) {
    for (i, fault) in scenario.faults.iter().enumerate() {
        let at = format!("faults[{i}]");
        let duration = scenario
            .duration_s
            .is_finite()
            .then_some(scenario.duration_s);
        check.range(
            &format!("{at}.at_s"),
            fault.at_s,
            AtLeast(0.0),
            duration.map_or(Unbounded, Below),
        );
        let present = [
            ("process", fault.process.is_some()),
            ("link", fault.link.is_some()),
            ("service", fault.service != "*"),
            ("for_s", fault.for_s.is_some()),
            ("mode", fault.mode.is_some()),
            ("profile", fault.profile.is_some()),
            ("times", fault.times.is_some()),
            ("delay_s", fault.delay_s.is_some()),
        ];
        for (name, present) in present {
            match (fault_field_use(fault.action, name), present) {
                (FieldUse::Required, false) => check.fail(
                    at.clone(),
                    format!("action {:?} needs `{name}`", fault.action.as_str()),
                ),
                (FieldUse::Refused, true) => check.fail(
                    format!("{at}.{name}"),
                    format!("does not apply to action {:?}", fault.action.as_str()),
                ),
                _ => {}
            }
        }
        if let Some(for_s) = fault.for_s {
            check.range(&format!("{at}.for_s"), for_s, Above(0.0), Unbounded);
        }
        if let Some(link_text) = &fault.link {
            link(check, &format!("{at}.link"), link_text, plan);
        }
        if let Some(profile) = &fault.profile {
            profile_name(check, &format!("{at}.profile"), profile, scenario);
        }
        if let Some(times) = fault.times
            && times == 0
        {
            check.fail(format!("{at}.times"), "must be >= 1 (got 0)");
        }
        if let Some(delay_s) = fault.delay_s {
            check.range(&format!("{at}.delay_s"), delay_s, Above(0.0), Unbounded);
        }
        if let Some(name) = &fault.process {
            fault_target(check, &format!("{at}.process"), name, plan);
        }
    }
}

/// Records a violation unless `name` is a process of the run that can take
/// process faults.
fn fault_target(check: &mut Checker, field: &str, name: &str, plan: &[Expanded<'_>]) {
    match plan.iter().find(|process| process.name == name) {
        None => {
            let names: Vec<&str> = plan.iter().map(|p| p.name.as_str()).collect();
            check.fail(
                field,
                format!(
                    "no process {name:?} in the run (it has {})",
                    names.join(", ")
                ),
            );
        }
        Some(process) if process.role == ProcessRole::World => check.fail(
            field,
            "the world drives the clock and holds the physics: it cannot take process faults",
        ),
        Some(_) => {}
    }
}

/// Most faults one `[[chaos.faults]]` entry may draw: a campaign, not a flood.
const MAX_CHAOS_COUNT: u32 = 100;

fn chaos(check: &mut Checker, scenario: &Scenario, plan: &[Expanded<'_>], chaos: &Chaos) {
    let duration = scenario.duration_s;
    let from = chaos.from_s;
    let from_ok = check.range("chaos.from_s", from, AtLeast(0.0), Below(duration));
    if let Some(until) = chaos.until_s
        && check.range("chaos.until_s", until, Above(0.0), AtMost(duration))
        && from_ok
        && until <= from
    {
        check.fail(
            "chaos.until_s",
            format!("must be > chaos.from_s = {from} (got {until})"),
        );
    }
    if chaos.faults.is_empty() {
        check.fail("chaos.faults", "must list at least one kind of fault");
    }
    for (i, entry) in chaos.faults.iter().enumerate() {
        let at = format!("chaos.faults[{i}]");
        if !CHAOS_ACTIONS.contains(&entry.action) {
            let names: Vec<&str> = CHAOS_ACTIONS.iter().map(|a| a.as_str()).collect();
            check.fail(
                format!("{at}.action"),
                format!(
                    "chaos draws {} (got {:?}); schedule others in [[faults]]",
                    names.join(", "),
                    entry.action.as_str()
                ),
            );
            continue;
        }
        let [low, high] = entry.count;
        if low > high || high > MAX_CHAOS_COUNT {
            check.fail(
                format!("{at}.count"),
                format!("must be [min, max] with min <= max <= {MAX_CHAOS_COUNT}"),
            );
        }
        let on_links = entry.action == FaultAction::Partition;
        let timed = matches!(entry.action, FaultAction::Partition | FaultAction::Pause);
        for (name, present, applies) in [
            ("links", entry.links.is_some(), on_links),
            ("mode", entry.mode.is_some(), on_links),
            ("processes", entry.processes.is_some(), !on_links),
            ("for_s", entry.for_s.is_some(), timed),
        ] {
            if present && !applies {
                check.fail(
                    format!("{at}.{name}"),
                    format!("does not apply to action {:?}", entry.action.as_str()),
                );
            }
        }
        match (&entry.for_s, timed) {
            (None, true) => check.fail(
                at.clone(),
                format!("action {:?} needs `for_s`", entry.action.as_str()),
            ),
            (Some([low, high]), true)
                if !(low.is_finite()
                    && high.is_finite()
                    && *low > 0.0
                    && low <= high
                    && *high <= duration) =>
            {
                check.fail(
                    format!("{at}.for_s"),
                    format!("must be [min, max] with 0 < min <= max <= duration_s = {duration}"),
                );
            }
            _ => {}
        }
        match (&entry.links, on_links) {
            (None, true) => check.fail(at.clone(), "action \"partition\" needs `links`"),
            (Some(links), true) => {
                if links.is_empty() {
                    check.fail(format!("{at}.links"), "must name at least one link");
                }
                for (k, text) in links.iter().enumerate() {
                    link(check, &format!("{at}.links[{k}]"), text, plan);
                }
            }
            _ => {}
        }
        if let Some(processes) = &entry.processes {
            if processes.is_empty() {
                check.fail(format!("{at}.processes"), "must name at least one process");
            }
            for (k, name) in processes.iter().enumerate() {
                fault_target(check, &format!("{at}.processes[{k}]"), name, plan);
            }
        } else if !on_links && !plan.iter().any(|p| p.role != ProcessRole::World) {
            check.fail(at.clone(), "the run has no process but the world to fault");
        }
    }
}

enum FieldUse {
    Required,
    Optional,
    Refused,
}

/// Whether a `[[faults]]` field applies to `action`.
fn fault_field_use(action: FaultAction, field: &str) -> FieldUse {
    use FaultAction::*;
    use FieldUse::*;
    let on_links = matches!(action, Partition | SetLink);
    match field {
        "link" if on_links => Required,
        "process" if !on_links => Required,
        "service" if on_links => Optional,
        "for_s" => match action {
            Partition | Pause => Required,
            SetLink => Optional,
            _ => Refused,
        },
        "mode" if action == Partition => Optional,
        "profile" if action == SetLink => Required,
        "times" if action == CrashLoop => Optional,
        "delay_s" if action == SlowStart => Required,
        _ => Refused,
    }
}

#[derive(Default)]
struct Checker {
    violations: Vec<Violation>,
}

impl Checker {
    fn fail(&mut self, field: impl Into<String>, message: impl Display) {
        self.violations.push(Violation {
            field: field.into(),
            message: message.to_string(),
        });
    }

    /// Records a violation unless `value` is a name of the lab (`[a-z0-9-]+`).
    fn identifier(&mut self, field: &str, value: &str) {
        let ok = !value.is_empty()
            && value
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if !ok {
            self.fail(
                field,
                format!("must be one or more of a-z, 0-9 and '-' (got {value:?})"),
            );
        }
    }

    /// A vehicle or process name: an identifier that fits `FixedName`.
    fn name(&mut self, field: &str, value: &str) {
        self.identifier(field, value);
        if value.len() > MAX_NAME_LEN {
            self.fail(
                field,
                format!(
                    "must be at most {MAX_NAME_LEN} bytes, the samples' name buffer (got {}: {value:?})",
                    value.len()
                ),
            );
        }
    }

    /// Records a violation unless `value` is a name of `[A-Za-z0-9_-]+`.
    fn identifier_like(&mut self, field: &str, value: &str) {
        let ok = !value.is_empty()
            && value
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !ok {
            self.fail(
                field,
                format!("must be one or more of A-Z, a-z, 0-9, '_' and '-' (got {value:?})"),
            );
        }
    }

    /// Whether `value` is finite; records a violation if not.
    fn finite(&mut self, field: &str, value: f64) -> bool {
        let ok = value.is_finite();
        if !ok {
            self.fail(field, format!("must be a finite number (got {value})"));
        }
        ok
    }

    /// Whether `value` is finite and within the limits; records a violation if not.
    fn range(&mut self, field: &str, value: f64, lo: Limit, hi: Limit) -> bool {
        if !self.finite(field, value) {
            return false;
        }
        let ok = lo.admits(value) && hi.admits(value);
        if !ok {
            self.fail(field, format!("must be {} (got {value})", describe(lo, hi)));
        }
        ok
    }

    /// Whether every coordinate is finite.
    fn point(&mut self, field: &str, point: &[f64]) -> bool {
        let mut ok = true;
        for (i, &value) in point.iter().enumerate() {
            ok &= self.finite(&format!("{field}[{i}]"), value);
        }
        ok
    }

    /// Whether every component is finite and > 0.
    fn positive_each(&mut self, field: &str, values: &[f64]) -> bool {
        let mut ok = true;
        for (i, &value) in values.iter().enumerate() {
            ok &= self.range(&format!("{field}[{i}]"), value, Above(0.0), Unbounded);
        }
        ok
    }

    /// Whether `point` is finite and inside `bounds` (when they are usable).
    fn inside(&mut self, field: &str, point: &[f64; 3], bounds: Option<&Bounds>) -> bool {
        if !self.point(field, point) {
            return false;
        }
        match bounds {
            Some(bounds) if !bounds.contains(*point) => {
                self.fail(
                    field,
                    format!(
                        "must lie inside the world bounds {} to {} (got {})",
                        show(&bounds.min),
                        show(&bounds.max),
                        show(point)
                    ),
                );
                false
            }
            _ => true,
        }
    }
}
