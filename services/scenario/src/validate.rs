//! Semantic checks of a deserialised scenario. Every violation is collected, each
//! with the path of the field at fault.

use std::collections::HashMap;
use std::fmt::Display;

use crate::schema::{
    Bounds, Control, Fan, Obstacle, PidGains, Scenario, Sensors, Vehicle, VehicleKind, World,
};

const NS_PER_S: u32 = 1_000_000_000;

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
    check.range("duration_s", scenario.duration_s, Above(0.0), Unbounded);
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
    check.violations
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
    if world.physics_hz < 1000 {
        check.fail(
            "world.physics_hz",
            format!("must be >= 1000 (got {})", world.physics_hz),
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
    check.range("world.gravity", world.gravity, AtLeast(0.0), Unbounded);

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
    bounds_ok
}

/// Whether the bounds are usable for inclusion checks.
fn bounds(check: &mut Checker, bounds: &Bounds) -> bool {
    let finite =
        check.point("world.bounds.min", &bounds.min) & check.point("world.bounds.max", &bounds.max);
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
        Unbounded,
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
    let name_ok = !vehicle.name.is_empty()
        && vehicle
            .name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
    if !name_ok {
        check.fail(
            format!("{at}.name"),
            format!(
                "must be one or more of a-z, 0-9 and '-' (got {:?})",
                vehicle.name
            ),
        );
    }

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

    let params = &vehicle.params;
    if let Some(mass) = params.mass {
        check.range(&format!("{at}.params.mass"), mass, Above(0.0), Unbounded);
    }
    if let Some(inertia) = &params.inertia {
        check.positive_each(&format!("{at}.params.inertia"), inertia);
    }
    if let Some(max_speed) = params.max_speed {
        check.range(
            &format!("{at}.params.max_speed"),
            max_speed,
            Above(0.0),
            Unbounded,
        );
    }

    sensors(check, tick_hz, &format!("{at}.sensors"), &vehicle.sensors);

    if let Some(Control::PositionHold {
        setpoint,
        yaw_deg,
        gains,
    }) = &vehicle.control
    {
        let at = format!("{at}.control");
        check.inside(&format!("{at}.setpoint"), setpoint, bounds);
        check.finite(&format!("{at}.yaw_deg"), *yaw_deg);
        if let Some(gains) = gains {
            for (axis, pid) in [("xy", &gains.xy), ("z", &gains.z)] {
                if let Some(pid) = pid {
                    self::gains(check, &format!("{at}.gains.{axis}"), pid);
                }
            }
        }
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
        if check.range(&field, rate_hz, lo, hi) && tick_hz > 0 && rate_hz > f64::from(tick_hz) {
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
            Unbounded,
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
            Unbounded,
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
        check.range(
            &format!("{at}.max_range_m"),
            camera.max_range_m,
            Above(0.0),
            AtMost(10.0),
        );
        check.range(
            &format!("{at}.noise_m"),
            camera.noise_m,
            AtLeast(0.0),
            Unbounded,
        );
    }
    if let Some(lidar) = &sensors.lidar {
        let at = format!("{at}.lidar");
        rate(check, "lidar", lidar.rate_hz, AtLeast(2.0), AtMost(10.0));
        check.range(
            &format!("{at}.resolution_deg"),
            lidar.resolution_deg,
            Above(0.0),
            AtMost(360.0),
        );
        check.range(
            &format!("{at}.max_range_m"),
            lidar.max_range_m,
            Above(0.0),
            AtMost(40.0),
        );
        check.range(
            &format!("{at}.noise_m"),
            lidar.noise_m,
            AtLeast(0.0),
            Unbounded,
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
