//! The control configurations the vehicle processes build from a scenario. They
//! are built here, once, so that validation checks exactly what the processes
//! construct: a scenario that loads starts its processes.

use control::failsafe::{
    CommandAgeGateConfig, DatalinkFailsafeConfig, PoseSourceFailsafeConfig, UgvStaleStopConfig,
};
use control::ugv_avoidance::UgvAvoidanceConfig;
use control::wavefront::WavefrontConfig;
use nalgebra::Point2;

use crate::schema::{AvoidanceVariant, Bounds, Failsafe, Vehicle};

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
