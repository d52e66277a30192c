//! fleetlab samples as Foxglove messages, so the Foxglove app plays a recording
//! with no plugin: poses in the world frame and the transforms of the 3D panel,
//! the depth cloud and the LiDAR scan as point clouds, the scenario's obstacles as
//! a scene. Pure conversions; every message is stamped with sim time.

use foxglove::bytes::Bytes;
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, PackedElementField, PointCloud,
    Pose as FoxglovePose, PoseInFrame, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive,
    Timestamp, Vector3, packed_element_field::NumericType,
};
use ipc_schema::{CloudHeader, LaserScan, Pose, TruthState};
use scenario::Obstacle;

/// The frame every fleetlab pose is given in.
pub const WORLD_FRAME: &str = "world";

/// Sim time as a Foxglove timestamp (the run starts at the epoch).
pub fn timestamp(sim_time_ns: u64) -> Timestamp {
    let sec = u32::try_from(sim_time_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (sim_time_ns % 1_000_000_000) as u32)
}

fn pose(pose: &Pose) -> FoxglovePose {
    let [x, y, z] = pose.position;
    let [w, qx, qy, qz] = pose.orientation;
    FoxglovePose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: qx,
            y: qy,
            z: qz,
            w,
        }),
    }
}

/// A pose in the world frame.
pub fn pose_in_world(sim_time_ns: u64, world_pose: &Pose) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp(sim_time_ns)),
        frame_id: WORLD_FRAME.to_owned(),
        pose: Some(pose(world_pose)),
    }
}

/// The vehicle's frame (named after it) in the world, from its true pose: what
/// the 3D panel draws the vehicle and its sensors in.
pub fn vehicle_frame(sim_time_ns: u64, vehicle: &str, truth: &TruthState) -> FrameTransform {
    let FoxglovePose {
        position,
        orientation,
    } = pose(&truth.pose);
    FrameTransform {
        timestamp: Some(timestamp(sim_time_ns)),
        parent_frame_id: WORLD_FRAME.to_owned(),
        child_frame_id: vehicle.to_owned(),
        translation: position,
        rotation: orientation,
    }
}

/// The `x, y, z, intensity` float layout of [`ipc_schema::Point`].
fn point_fields() -> Vec<PackedElementField> {
    ["x", "y", "z", "intensity"]
        .iter()
        .zip((0u32..).step_by(4))
        .map(|(name, offset)| PackedElementField {
            name: (*name).to_owned(),
            offset,
            r#type: NumericType::Float32 as i32,
        })
        .collect()
}

/// A depth cloud at the sensor's pose, given as its points' bytes (the `[Point]`
/// slice as sent). Only its returns are kept: a non-return is NaN, which the
/// viewer would skip anyway, and most of a frame is sky, so the view is a fraction
/// of the cloud's size (the raw channel keeps every point).
pub fn depth_cloud(header: &CloudHeader, points: &[u8]) -> PointCloud {
    let stride = size_of::<ipc_schema::Point>();
    let mut data = Vec::new();
    for point in points.chunks_exact(stride) {
        // `x` first (native order: the sample never left this host).
        let x = f32::from_ne_bytes([point[0], point[1], point[2], point[3]]);
        if !x.is_nan() {
            data.extend_from_slice(point);
        }
    }
    PointCloud {
        timestamp: Some(timestamp(header.header.stamp_ns)),
        frame_id: WORLD_FRAME.to_owned(),
        pose: Some(pose(&header.sensor_pose)),
        point_stride: stride as u32,
        fields: point_fields(),
        data: Bytes::from(data),
    }
}

/// A LiDAR scan as the points of its returns in the scan plane, at the sensor's
/// pose; returns without a range (health 0) are left out.
pub fn scan_cloud(scan: &LaserScan) -> PointCloud {
    let len = (scan.len as usize).min(scan.returns.len());
    let mut data = Vec::with_capacity(len * 16);
    for r in scan.returns[..len].iter().filter(|r| r.health > 0) {
        let (sin, cos) = r.angle_rad.sin_cos();
        for value in [r.range_m * cos, r.range_m * sin, 0.0, f32::from(r.health)] {
            data.extend_from_slice(&value.to_le_bytes());
        }
    }
    PointCloud {
        timestamp: Some(timestamp(scan.header.stamp_ns)),
        frame_id: WORLD_FRAME.to_owned(),
        pose: Some(pose(&scan.sensor_pose)),
        point_stride: 16,
        fields: point_fields(),
        data: Bytes::from(data),
    }
}

/// The scenario's obstacles, as one scene entity in the world frame.
pub fn obstacles(obstacles: &[Obstacle]) -> SceneUpdate {
    const GREY: Color = Color {
        r: 0.55,
        g: 0.55,
        b: 0.6,
        a: 0.8,
    };
    let at = |[x, y, z]: [f64; 3], yaw: f64| FoxglovePose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: (yaw / 2.0).sin(),
            w: (yaw / 2.0).cos(),
        }),
    };
    let size = |[x, y, z]: [f64; 3]| Some(Vector3 { x, y, z });
    let mut entity = SceneEntity {
        timestamp: Some(timestamp(0)),
        frame_id: WORLD_FRAME.to_owned(),
        id: "obstacles".to_owned(),
        ..SceneEntity::default()
    };
    for obstacle in obstacles {
        match *obstacle {
            Obstacle::Box {
                center,
                size: extents,
                yaw_deg,
            } => entity.cubes.push(CubePrimitive {
                pose: Some(at(center, yaw_deg.to_radians())),
                size: size(extents),
                color: Some(GREY),
            }),
            Obstacle::Cylinder {
                base: [x, y],
                radius,
                height,
            } => entity.cylinders.push(CylinderPrimitive {
                pose: Some(at([x, y, height / 2.0], 0.0)),
                size: size([2.0 * radius, 2.0 * radius, height]),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(GREY),
            }),
            Obstacle::Wall {
                from,
                to,
                height,
                thickness,
            } => {
                let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
                let center = [
                    (from[0] + to[0]) / 2.0,
                    (from[1] + to[1]) / 2.0,
                    height / 2.0,
                ];
                entity.cubes.push(CubePrimitive {
                    pose: Some(at(center, dy.atan2(dx))),
                    size: size([dx.hypot(dy), thickness, height]),
                    color: Some(GREY),
                });
            }
            Obstacle::Sphere { center, radius } => entity.spheres.push(SpherePrimitive {
                pose: Some(at(center, 0.0)),
                size: size([2.0 * radius; 3]),
                color: Some(GREY),
            }),
        }
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![entity],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_schema::{Header, LaserReturn};

    #[test]
    fn sim_time_is_the_timestamp_from_the_epoch() {
        let t = timestamp(12_345_000_001);
        assert_eq!((t.sec(), t.nsec()), (12, 345_000_001));
    }

    #[test]
    fn quaternions_are_reordered_from_w_first_to_foxgloves_x_first() {
        let p = pose(&Pose {
            position: [1.0, 2.0, 3.0],
            orientation: [0.5, 0.1, 0.2, 0.3],
        });
        let q = p.orientation.unwrap();
        assert_eq!((q.w, q.x, q.y, q.z), (0.5, 0.1, 0.2, 0.3));
        assert_eq!(p.position.unwrap().z, 3.0);
    }

    #[test]
    fn a_scan_becomes_the_points_of_its_ranged_returns() {
        let mut scan = LaserScan {
            header: Header::new(1, 0, 0, 2_000_000_000),
            len: 3,
            ..LaserScan::default()
        };
        scan.returns[0] = LaserReturn {
            range_m: 2.0,
            angle_rad: 0.0,
            health: 1,
            ..LaserReturn::default()
        };
        scan.returns[1] = LaserReturn {
            range_m: 0.0,
            angle_rad: 1.0,
            health: 0,
            ..LaserReturn::default()
        };
        scan.returns[2] = LaserReturn {
            range_m: 1.0,
            angle_rad: std::f32::consts::FRAC_PI_2,
            health: 1,
            ..LaserReturn::default()
        };
        let cloud = scan_cloud(&scan);
        let floats: Vec<f32> = cloud
            .data
            .chunks(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(floats.len(), 8, "two points of four floats");
        assert_eq!(&floats[..3], &[2.0, 0.0, 0.0]);
        assert!(floats[4].abs() < 1e-6 && (floats[5] - 1.0).abs() < 1e-6);
        assert_eq!(cloud.timestamp.unwrap().sec(), 2);
    }

    #[test]
    fn a_depth_cloud_keeps_its_returns_byte_for_byte_and_drops_the_rest() {
        let point = |x: f32| ipc_schema::Point {
            x,
            y: 2.0,
            z: 3.0,
            intensity: 0.5,
        };
        let points = [point(1.0), point(f32::NAN), point(-4.0), point(f32::NAN)];
        let bytes: Vec<u8> = points
            .iter()
            .flat_map(|p| [p.x, p.y, p.z, p.intensity])
            .flat_map(f32::to_ne_bytes)
            .collect();
        let header = CloudHeader::default();
        let cloud = depth_cloud(&header, &bytes);
        assert_eq!(cloud.point_stride, 16);
        assert_eq!(&cloud.data[..16], &bytes[..16]);
        assert_eq!(&cloud.data[16..], &bytes[32..48]);
        assert_eq!(cloud.data.len(), 32, "two returns of four");
    }

    #[test]
    fn a_wall_is_a_box_along_its_centre_line() {
        let scene = obstacles(&[Obstacle::Wall {
            from: [0.0, 0.0],
            to: [0.0, 4.0],
            height: 2.0,
            thickness: 0.2,
        }]);
        let cube = &scene.entities[0].cubes[0];
        let size = cube.size.unwrap();
        assert_eq!((size.x, size.y, size.z), (4.0, 0.2, 2.0));
        let q = cube.pose.unwrap().orientation.unwrap();
        let yaw = 2.0 * q.z.atan2(q.w);
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
