//! The control configurations the vehicle processes build from a scenario. They
//! are built here, once, so that validation checks exactly what the processes
//! construct: a scenario that loads starts its processes.

use control::failsafe::{
    CommandAgeGateConfig, DatalinkFailsafeConfig, PoseSourceFailsafeConfig, UgvStaleStopConfig,
};
use control::ugv_avoidance::UgvAvoidanceConfig;
use control::wavefront::WavefrontConfig;
use nalgebra::Point2;

use crate::schema::{AvoidanceVariant, Bounds, Failsafe, Mission, Vehicle};

impl Mission {
    /// The mission server's state machine configuration.
    pub fn server_config(&self) -> control::mission_server::MissionConfig {
        use control::mission_server::MissionConfig;
        use nalgebra::{Vector2, Vector3};
        MissionConfig {
            waypoints: self.waypoints.iter().copied().map(Vector3::from).collect(),
            takeoff_altitude_m: self.takeoff_altitude_m,
            waypoint_tolerance_m: self.waypoint_tolerance_m,
            release_distance_m: self.release_distance_m,
            landing_m: Vector2::from(self.landing),
            has_follower: self.follower.is_some(),
            pose_max_age_ns: MissionConfig::DEFAULT_POSE_MAX_AGE_NS,
            landed_height_m: MissionConfig::DEFAULT_LANDED_HEIGHT_M,
            stall_timeout_ns: Some((self.stall_timeout_s * 1e9).round() as u64),
            stall_policy: self.stall_policy,
        }
    }
}

impl Failsafe {
    /// The pose-source failsafe of a drone.
    pub fn pose_source(&self) -> PoseSourceFailsafeConfig {
        PoseSourceFailsafeConfig {
            pose_timeout_s: self.pose_timeout_s,
            estimate_hold_s: self.estimate_hold_s,
        }
    }

    /// The datalink failsafe of a drone flying orders (latched landing).
    pub fn datalink(&self) -> DatalinkFailsafeConfig {
        DatalinkFailsafeConfig {
            loss_timeout_s: self.datalink_loss_timeout_s,
            hold_then_land_s: self.datalink_hold_then_land_s,
            recover_from_land: false,
        }
    }

    /// The command-age gate on mission orders.
    pub fn command_age(&self) -> CommandAgeGateConfig {
        CommandAgeGateConfig {
            max_age_s: self.command_max_age_s,
            ..CommandAgeGateConfig::default()
        }
    }

    /// The onboard end of a ground station's command link.
    pub fn station_link(&self) -> control::station_link::StationLinkConfig {
        control::station_link::StationLinkConfig {
            command_age: self.command_age(),
            datalink: self.datalink(),
        }
    }

    /// A ground robot's stops on stale orders and on a stale pose.
    pub fn ugv_stale_stops(&self) -> [UgvStaleStopConfig; 2] {
        [self.datalink_loss_timeout_s, self.pose_timeout_s]
            .map(|stale_timeout_s| UgvStaleStopConfig { stale_timeout_s })
    }
}

impl Bounds {
    /// The wavefront grid over the field. §3.5.2 covers the 6 × 4 m field with a
    /// 60 × 40 matrix of 10 cm cells with walls on its edges; here the field is
    /// the world's bounds (the paper's grid for bounds of [−3, 3] × [−2, 2] m).
    pub fn wavefront_grid(&self, mut grid: WavefrontConfig) -> WavefrontConfig {
        let cells = |axis: usize| {
            let span = (self.max[axis] - self.min[axis]) / grid.cell_size_m;
            (span - 1e-9).ceil().max(1.0) as usize
        };
        grid.cols = cells(0);
        grid.rows = cells(1);
        grid.origin_m = Point2::new(self.min[0], self.min[1]);
        grid
    }
}

impl Vehicle {
    /// The tree-avoidance autopilot of a `kind = "tree-avoidance"` vehicle
    /// (lidar-tree-avoidance-sdnlc), its SDNLC at the world's control period
    /// `period_s`, dating laps by its companion's serial port; `None` for any
    /// other control.
    pub fn tree_flight(&self, period_s: f64) -> Option<control::tree_flight::TreeFlightConfig> {
        use control::lidar_avoidance::planner::{self, PlannerConfig};
        use control::tree_flight::TreeFlightConfig;
        let Some(crate::schema::Control::TreeAvoidance {
            goal,
            altitude_m,
            cruise_speed_mps,
            extra_radius_m,
            obstacle_pose,
        }) = self.control
        else {
            return None;
        };
        let [x, y, _] = self.initial.position;
        let mut planner = PlannerConfig::new(
            nalgebra::Vector3::new(x, y, altitude_m),
            nalgebra::Vector3::new(goal[0], goal[1], altitude_m),
        );
        planner.cruise_speed_mps = cruise_speed_mps;
        planner.extra_radius_m = extra_radius_m;
        planner.yaw_rad = self.initial.yaw_deg.to_radians();
        planner.obstacle_pose = match obstacle_pose {
            crate::schema::ObstaclePose::ScanTime => planner::ObstaclePose::ScanTime,
            crate::schema::ObstaclePose::Current => planner::ObstaclePose::Current,
        };
        let port = self
            .companion
            .as_ref()
            .and_then(|companion| self.serial.get(&companion.port))
            .copied()
            .unwrap_or_default();
        let mut config = TreeFlightConfig::new(planner, port.bytes_per_s());
        config.sdnlc =
            control::sdnlc::SdnlcConfig::designed(control::sdnlc::x550_params(), period_s);
        Some(config)
    }

    /// A ground robot's avoidance, planning over the world `bounds`.
    pub fn ugv_avoidance(&self, bounds: &Bounds) -> UgvAvoidanceConfig {
        let mut config = match self.avoidance.variant {
            AvoidanceVariant::Paper => UgvAvoidanceConfig::paper(),
            AvoidanceVariant::Corrected => UgvAvoidanceConfig::corrected(),
        };
        config.planner = bounds.wavefront_grid(config.planner);
        config
    }
}

impl crate::schema::PathFollowing {
    /// The ground station's mission (ugv-uav-path-following-landing §IV–V) with the
    /// paper's gains (eq. 19) and formations (§V-A).
    pub fn station_config(&self) -> control::path_following::station::StationConfig {
        use crate::schema::{UavTask, UgvTask};
        use control::path_following::law::{Gains, SpeedRule};
        use control::path_following::path::FigureEight;
        use control::path_following::station::{self, FormationShape, StationConfig};
        let path = &self.path;
        StationConfig {
            path: FigureEight {
                x_amplitude_m: path.x_amplitude_m,
                y_amplitude_m: path.y_amplitude_m,
                period: path.period,
            },
            speed: if self.cautious {
                SpeedRule::Cautious {
                    max_speed_mps: self.speed_mps,
                }
            } else {
                SpeedRule::Constant {
                    speed_mps: self.speed_mps,
                }
            },
            path_error_threshold_m: self.path_error_threshold_m,
            control_point_m: control::path_following::pioneer::CONTROL_POINT_M,
            gains: Gains::default(),
            navigation: FormationShape::navigation(),
            landing: FormationShape::landing(),
            touchdown_descent_mps: self.touchdown_descent_mps,
            approach_tolerance_m: self.approach_tolerance_m,
            steps: self
                .steps
                .iter()
                .map(|step| station::Step {
                    uav: match step.uav {
                        UavTask::Navigate => station::UavTask::Navigate,
                        UavTask::Land => station::UavTask::Land,
                    },
                    ugv: match step.ugv {
                        UgvTask::Follow => station::UgvTask::Follow,
                        UgvTask::Stop => station::UgvTask::Stop,
                    },
                    for_s: step.for_s,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_field_gives_the_paper_grid() {
        let bounds = Bounds {
            min: [-3.0, -2.0, 0.0],
            max: [3.0, 2.0, 3.0],
        };
        for preset in [WavefrontConfig::paper(), WavefrontConfig::corrected()] {
            assert_eq!(bounds.wavefront_grid(preset), preset);
        }
        let odd = Bounds {
            min: [0.0, 0.0, 0.0],
            max: [5.05, 3.0, 3.0],
        };
        let grid = odd.wavefront_grid(WavefrontConfig::corrected());
        assert_eq!((grid.cols, grid.rows), (51, 30), "covers the whole field");
        assert_eq!(grid.origin_m, Point2::new(0.0, 0.0));
    }
}
