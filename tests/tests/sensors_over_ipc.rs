//! The world's sensors reach a vehicle process through shared memory: a depth cloud
//! as a zero-copy `[Point]` slice, a LiDAR scan, ultrasonic ranges, GPS, battery and
//! mocap, each where the scene puts it.

use fleetlab_tests::TestRun;
use ipc_schema::{
    BatteryState, LaserScan, MocapPose, PositionEstimate, ThrustTorqueCommand, UltrasonicRanges,
    services,
};
use runtime::RuntimeError;
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{CloudSubscriber, Publisher, Subscriber};

/// A drone hovering at 1 m in front of a wall whose face is at x = 1.9, and a QBot
/// 0.9 m from the same wall.
const SCENE: &str = r#"
name = "sensors"
duration_s = 0.3
[world]
bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }
[[world.obstacles]]
kind = "wall"
from = [1.95, -1.9]
to = [1.95, 1.9]
height = 2.5
thickness = 0.1

[[vehicles]]
name = "leader"
model = "qdrone"
initial = { position = [0.0, 0.0, 1.0] }
[vehicles.sensors.mocap]
[vehicles.sensors.gps]
[vehicles.sensors.depth_camera]
[vehicles.sensors.lidar]
[vehicles.sensors.battery]

[[vehicles]]
name = "qbot"
model = "qbot2e"
initial = { position = [1.0, 1.0, 0.0] }
[vehicles.sensors.ultrasonic]
"#;

/// The first depth frame, as the probe read it from shared memory.
struct CloudSeen {
    width: u32,
    height: u32,
    points: usize,
    centre: [f32; 3],
    sensor_position: [f64; 3],
    /// The received points lie in a shared-memory mapping of this process.
    read_in_place: bool,
}

/// Whether `bytes` lie inside one file mapping under `/dev/shm` of this
/// process (`/proc/self/maps`): data read there was not copied out of the
/// publisher's shared memory.
fn in_shared_memory(bytes: &[u8]) -> bool {
    let (start, end) = (
        bytes.as_ptr() as usize,
        bytes.as_ptr() as usize + bytes.len(),
    );
    std::fs::read_to_string("/proc/self/maps")
        .expect("/proc/self/maps")
        .lines()
        .filter(|line| line.contains("/dev/shm/"))
        .filter_map(|line| {
            let (from, to) = line.split_whitespace().next()?.split_once('-')?;
            Some((
                usize::from_str_radix(from, 16).ok()?,
                usize::from_str_radix(to, 16).ok()?,
            ))
        })
        .any(|(from, to)| from <= start && end <= to)
}

/// What the probe saw.
#[derive(Default)]
struct Seen {
    cloud: Option<CloudSeen>,
    scan: Option<LaserScan>,
    ranges: Option<UltrasonicRanges>,
    gps: Option<PositionEstimate>,
    battery: Option<BatteryState>,
    mocap: Option<MocapPose>,
}

#[test]
fn every_fitted_sensor_delivers_what_the_scene_implies() {
    let mut run = TestRun::new("sensors");
    let path = run.write_scenario(SCENE);
    let mut world = run.command("sim-world", "world", 3);
    world
        .arg("--scenario")
        .arg(&path)
        .args(["--participants", "probe"]);
    run.spawn("world", world);

    let ctx = run.join("probe");
    let mut cloud = CloudSubscriber::new(&ctx, &services::depth_cloud("leader")).unwrap();
    let mut scan = Subscriber::<LaserScan>::new(&ctx, &services::laser_scan("leader")).unwrap();
    let mut gps =
        Subscriber::<PositionEstimate>::new(&ctx, &services::position_estimate("leader")).unwrap();
    let mut battery = Subscriber::<BatteryState>::new(&ctx, &services::battery("leader")).unwrap();
    let mut mocap = Subscriber::<MocapPose>::new(&ctx, &services::mocap("leader")).unwrap();
    let mut ranges =
        Subscriber::<UltrasonicRanges>::new(&ctx, &services::ultrasonic("qbot")).unwrap();
    let mut thrust =
        Publisher::<ThrustTorqueCommand>::new(&ctx, &services::thrust_torque_command("leader"))
            .unwrap();
    let mut participant = Participant::new(&ctx).unwrap();
    participant.ready().unwrap();
    let mut seen = Seen::default();
    let exit = participant
        .run(&ctx, |tick| -> Result<(), RuntimeError> {
            let now = tick.sim_time_ns;
            if seen.cloud.is_none()
                && let Some(frame) = cloud.receive(&ctx, now)?
            {
                let header = frame.header();
                let (w, h) = (header.width, header.height);
                let centre = frame.points()[(h / 2 * w + w / 2) as usize];
                let points = frame.points();
                // SAFETY: `Point` is four `f32`s (`#[repr(C)]`, no padding).
                let bytes = unsafe {
                    std::slice::from_raw_parts(
                        points.as_ptr().cast::<u8>(),
                        std::mem::size_of_val(points),
                    )
                };
                seen.cloud = Some(CloudSeen {
                    width: w,
                    height: h,
                    points: points.len(),
                    centre: [centre.x, centre.y, centre.z],
                    sensor_position: header.sensor_pose.position,
                    read_in_place: in_shared_memory(bytes),
                });
            }
            seen.scan = seen.scan.or(scan.latest(&ctx, now)?);
            seen.ranges = seen.ranges.or(ranges.latest(&ctx, now)?);
            seen.gps = seen.gps.or(gps.latest(&ctx, now)?);
            seen.battery = seen.battery.or(battery.latest(&ctx, now)?);
            seen.mocap = seen.mocap.or(mocap.latest(&ctx, now)?);
            let hover = ThrustTorqueCommand {
                thrust_n: 1.121 * 9.81,
                ..ThrustTorqueCommand::default()
            };
            thrust.send(hover, now)?;
            Ok(())
        })
        .unwrap();
    assert_eq!(exit, ClockExit::Finished);
    assert!(run.wait("world").success(), "{}", run.console("world"));

    // Depth: the SR4000-like 176 × 144 organised cloud; the centre pixel looks
    // straight at the wall 1.9 m ahead, in the sensor frame.
    let CloudSeen {
        width,
        height,
        points,
        centre,
        sensor_position: sensor,
        read_in_place,
    } = seen.cloud.expect("a depth frame");
    assert_eq!((width, height, points), (176, 144, 176 * 144));
    assert!(read_in_place, "the cloud was copied out of shared memory");
    assert!((centre[0] - 1.9).abs() < 0.05, "centre pixel {centre:?}");
    assert!(
        centre[1].abs() < 0.05 && centre[2].abs() < 0.05,
        "centre pixel {centre:?}"
    );
    assert!((sensor[2] - 1.0).abs() < 0.01, "sensor pose {sensor:?}");

    // LiDAR: beam 0 (straight ahead) hits the wall; beam 180 looks back through the
    // open lab (bounds are not walls) and has no return within 40 m.
    let scan = seen.scan.expect("a scan");
    assert_eq!(scan.len, 360);
    let ahead = scan.returns[0];
    // Eq. (12) of lidar-tree-avoidance keeps returns stronger than 150.
    assert!(ahead.health > 150, "beam 0's health {}", ahead.health);
    assert!(
        (ahead.range_m - 1.9).abs() < 0.1,
        "beam 0 read {}",
        ahead.range_m
    );
    assert_eq!(scan.returns[180].health, 0, "no return");

    // Ultrasonic: both QBot rangers (mounted 0.16 m ahead of its centre) see the wall.
    let ranges = seen.ranges.expect("ultrasonic ranges");
    assert_eq!(ranges.len, 2);
    for ranger in &ranges.rangers[..2] {
        assert!(ranger.valid.value());
        assert!(
            (ranger.range_m - (0.9 - 0.16)).abs() < 0.03,
            "read {}",
            ranger.range_m
        );
    }

    // GPS: metre-level noise around the truth; battery full; mocap within millimetres.
    let gps = seen.gps.expect("a GPS fix");
    let gps_error =
        ((gps.position[0]).powi(2) + gps.position[1].powi(2) + (gps.position[2] - 1.0).powi(2))
            .sqrt();
    assert!(gps_error < 5.0, "GPS {:?}", gps.position);
    let battery = seen.battery.expect("a battery report");
    assert!(battery.fraction > 0.99 && battery.fraction <= 1.0);
    assert!(battery.voltage_v > 11.0, "{} V", battery.voltage_v);
    let mocap = seen.mocap.expect("a mocap pose");
    assert!(mocap.valid.value());
    assert!((mocap.pose.position[2] - 1.0).abs() < 0.01);
    assert_eq!(mocap.body.as_str(), "leader");
}
