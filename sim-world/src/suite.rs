//! A vehicle's fitted sensors, built from its scenario entry and sampled from the
//! world's truth as the clock passes their instants. The world process turns each
//! [`Reading`] into a sample on the vehicle's services; the depth camera writes its
//! frame straight into the caller's buffer (a shared-memory loan).

use nalgebra::{Isometry3, Translation3};

use crate::noise;
use crate::sensors::barometer::{AltitudeReading, Barometer, BarometerConfig};
use crate::sensors::battery::{
    Battery, BatteryConfig, BatteryReading, GroundPower, RotorcraftPower,
};
use crate::sensors::depth::{DepthCamera, DepthCameraConfig, Point};
use crate::sensors::gps::{Gps, GpsConfig, GpsFix};
use crate::sensors::lidar::{BEAMS, Lidar, LidarConfig, LidarScan};
use crate::sensors::mocap::{Mocap, MocapConfig, MocapSample};
use crate::sensors::ultrasonic::{RangeReading, Ultrasonic, UltrasonicConfig};
use crate::sensors::{ConfigError, Sensor};
use crate::vehicles::{Command, VehicleState};
use crate::world::{VehicleId, World};

/// Nominal LiPo cell voltage, to turn a scenario's capacity in Wh into Ah.
const NOMINAL_CELL_VOLTAGE_V: f64 = 3.7;

/// Why a vehicle's sensors could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SuiteError {
    #[error(
        "vehicle `{vehicle}`: sensors.{sensor}.rate_hz must be a whole number of Hz, got {rate}"
    )]
    FractionalRate {
        vehicle: String,
        sensor: &'static str,
        rate: f64,
    },
    #[error(
        "vehicle `{vehicle}`: sensors.lidar.resolution_deg: the Sweep model scans {BEAMS} beams at 1°, got {resolution}°"
    )]
    LidarResolution { vehicle: String, resolution: f64 },
    #[error("vehicle `{vehicle}`: {source}")]
    Config {
        vehicle: String,
        source: ConfigError,
    },
}

/// A measurement that is due, borrowed from the suite.
#[derive(Debug)]
pub enum Reading<'a> {
    Mocap(MocapSample),
    Gps(GpsFix),
    Barometer(AltitudeReading),
    /// A full revolution and the sensor's pose in the world when it was taken.
    Lidar(&'a LidarScan, Isometry3<f64>),
    /// The forward rangers, left first.
    Ultrasonic(&'a [RangeReading]),
    Battery(BatteryReading),
}

/// The sensors of one vehicle.
pub struct SensorSuite {
    vehicle: VehicleId,
    mocap: Option<Mocap>,
    gps: Option<Gps>,
    barometer: Option<Barometer>,
    depth: Option<DepthCamera>,
    lidar: Option<(Lidar, LidarScan)>,
    rangers: Vec<Ultrasonic>,
    ranges: Vec<RangeReading>,
    battery: Option<Battery>,
}

fn whole_hz(vehicle: &str, sensor: &'static str, rate: f64) -> Result<u32, SuiteError> {
    if rate.fract() == 0.0 && rate >= 1.0 && rate <= f64::from(u32::MAX) {
        Ok(rate as u32)
    } else {
        Err(SuiteError::FractionalRate {
            vehicle: vehicle.to_owned(),
            sensor,
            rate,
        })
    }
}

/// The pose of a vehicle's body frame in the world.
pub fn body_pose(state: &VehicleState) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(state.position), state.orientation)
}

impl SensorSuite {
    /// The sensors `spec` fits, each drawing from the stream `<sensor>/<vehicle>` of `seed`.
    pub fn from_scenario(
        spec: &scenario::Vehicle,
        vehicle: VehicleId,
        seed: u64,
    ) -> Result<Self, SuiteError> {
        let name = spec.name.as_str();
        let config = |source| SuiteError::Config {
            vehicle: name.to_owned(),
            source,
        };
        let stream = |sensor: &str| noise::stream(seed, &format!("{sensor}/{name}"));
        let sensors = &spec.sensors;
        let mocap = sensors
            .mocap
            .map(|m| {
                let cfg = MocapConfig {
                    rate_hz: whole_hz(name, "mocap", m.rate_hz)?,
                    position_sigma_m: m.noise_m,
                    dropout_probability: m.dropout_probability,
                    ..MocapConfig::default()
                };
                Mocap::new(cfg, stream("mocap")).map_err(config)
            })
            .transpose()?;
        let gps = sensors
            .gps
            .map(|g| {
                let defaults = GpsConfig::default();
                // The scenario's 1-σ splits like the default model between the slow
                // bias and the white part, keeping their ratio.
                let scale = g.noise_m / defaults.bias_sigma_m.x.hypot(defaults.white_sigma_m.x);
                let cfg = GpsConfig {
                    rate_hz: whole_hz(name, "gps", g.rate_hz)?,
                    bias_sigma_m: defaults.bias_sigma_m * scale,
                    white_sigma_m: defaults.white_sigma_m * scale,
                    ..defaults
                };
                Gps::new(cfg, stream("gps")).map_err(config)
            })
            .transpose()?;
        let barometer = sensors
            .barometer
            .map(|b| {
                let cfg = BarometerConfig {
                    rate_hz: whole_hz(name, "barometer", b.rate_hz)?,
                    white_sigma_m: b.noise_m,
                    bias_sigma_m: b.noise_m,
                    ..BarometerConfig::default()
                };
                Barometer::new(cfg, stream("barometer")).map_err(config)
            })
            .transpose()?;
        let depth = sensors
            .depth_camera
            .map(|d| {
                let cfg = DepthCameraConfig {
                    rate_hz: whole_hz(name, "depth_camera", d.rate_hz)?,
                    width: d.width as usize,
                    height: d.height as usize,
                    hfov_rad: d.h_fov_deg.to_radians(),
                    vfov_rad: d.v_fov_deg.to_radians(),
                    max_range_m: d.max_range_m,
                    range_sigma_m: d.noise_m,
                    ..DepthCameraConfig::default()
                };
                DepthCamera::new(cfg, stream("depth")).map_err(config)
            })
            .transpose()?;
        let lidar = sensors
            .lidar
            .map(|l| {
                if l.resolution_deg != 1.0 {
                    return Err(SuiteError::LidarResolution {
                        vehicle: name.to_owned(),
                        resolution: l.resolution_deg,
                    });
                }
                let cfg = LidarConfig {
                    rate_hz: whole_hz(name, "lidar", l.rate_hz)?,
                    max_range_m: l.max_range_m,
                    range_sigma_m: l.noise_m,
                    ..LidarConfig::default()
                };
                Ok((
                    Lidar::new(cfg, stream("lidar")).map_err(config)?,
                    LidarScan::default(),
                ))
            })
            .transpose()?;
        let mut rangers = Vec::new();
        if let Some(u) = sensors.ultrasonic {
            let rate_hz = whole_hz(name, "ultrasonic", u.rate_hz)?;
            for (side, mount) in [
                ("left", UltrasonicConfig::qbot2e_left()),
                ("right", UltrasonicConfig::qbot2e_right()),
            ] {
                let cfg = UltrasonicConfig {
                    rate_hz,
                    min_range_m: u.min_m,
                    max_range_m: u.max_m,
                    cone_half_angle_rad: (u.cone_deg / 2.0).to_radians(),
                    ..mount
                };
                rangers.push(
                    Ultrasonic::new(cfg, stream(&format!("ultrasonic-{side}"))).map_err(config)?,
                );
            }
        }
        let ranges = Vec::with_capacity(rangers.len());
        let battery = sensors
            .battery
            .map(|b| {
                let defaults = BatteryConfig::default();
                let cfg = BatteryConfig {
                    capacity_ah: b.capacity_wh
                        / (f64::from(defaults.cells) * NOMINAL_CELL_VOLTAGE_V),
                    initial_soc: b.initial_fraction,
                    ..defaults
                };
                Battery::new(cfg, stream("battery")).map_err(config)
            })
            .transpose()?;
        Ok(Self {
            vehicle,
            mocap,
            gps,
            barometer,
            depth,
            lidar,
            rangers,
            ranges,
            battery,
        })
    }

    pub fn vehicle(&self) -> VehicleId {
        self.vehicle
    }

    /// Points of one depth frame (the cloud publisher's worst case), if a camera is fitted.
    pub fn depth_frame_points(&self) -> Option<(usize, usize)> {
        self.depth
            .as_ref()
            .map(|camera| (camera.config().width, camera.config().height))
    }

    /// Drains the battery for `dt_ns` of the vehicle's current load (its held command).
    pub fn drain_battery(&mut self, world: &World, dt_ns: u64) {
        let Some(battery) = &mut self.battery else {
            return;
        };
        let Some(vehicle) = world.vehicle(self.vehicle) else {
            return;
        };
        let power_w = if vehicle.model().is_aerial() {
            let thrust = match vehicle.held_command() {
                Some(Command::ThrustTorque { thrust, .. }) => *thrust,
                // A velocity autopilot hovers on about its weight.
                _ => 0.0,
            };
            RotorcraftPower::default().power_w(thrust)
        } else {
            GroundPower::default().power_w(vehicle.state().linear_velocity.norm())
        };
        battery.step(dt_ns, power_w);
    }

    /// Samples every sensor due at the world's current time, except the depth camera
    /// (see [`SensorSuite::depth_due`]), and hands each reading to `emit`.
    pub fn sample_due<E>(
        &mut self,
        world: &World,
        mut emit: impl FnMut(Reading<'_>) -> Result<(), E>,
    ) -> Result<(), E> {
        let now = world.now_ns();
        let Some(state) = world.vehicle_state(self.vehicle) else {
            return Ok(());
        };
        let pose = body_pose(&state);
        let scene = world.scene().ignoring(self.vehicle.0);
        if let Some(mocap) = &mut self.mocap
            && mocap.due(now)
        {
            emit(Reading::Mocap(mocap.sample(now, &pose)))?;
        }
        if let Some(gps) = &mut self.gps
            && gps.due(now)
        {
            emit(Reading::Gps(gps.sample(now, &pose)))?;
        }
        if let Some(barometer) = &mut self.barometer
            && barometer.due(now)
        {
            emit(Reading::Barometer(barometer.sample(now, &pose)))?;
        }
        if let Some((lidar, scan)) = &mut self.lidar
            && lidar.due(now)
        {
            lidar.sample(now, &pose, &scene, scan);
            emit(Reading::Lidar(scan, pose * lidar.config().mount))?;
        }
        if self.rangers.first().is_some_and(|r| r.due(now)) {
            self.ranges.clear();
            for ranger in &mut self.rangers {
                self.ranges.push(ranger.sample(now, &pose, &scene));
            }
            emit(Reading::Ultrasonic(&self.ranges))?;
        }
        if let Some(battery) = &mut self.battery
            && battery.due(now)
        {
            emit(Reading::Battery(battery.sample(now)))?;
        }
        Ok(())
    }

    /// Whether a depth frame is due now.
    pub fn depth_due(&self, world: &World) -> bool {
        self.depth.as_ref().is_some_and(|d| d.due(world.now_ns()))
    }

    /// Takes a depth frame into `out` (at least width × height points); returns the
    /// sensor's pose in the world and the number of valid points.
    pub fn sample_depth(
        &mut self,
        world: &World,
        out: &mut [Point],
    ) -> Option<(Isometry3<f64>, usize)> {
        let camera = self.depth.as_mut()?;
        let state = world.vehicle_state(self.vehicle)?;
        let pose = body_pose(&state);
        let scene = world.scene().ignoring(self.vehicle.0);
        let valid = camera.sample(world.now_ns(), &pose, &scene, out);
        Some((pose * camera.config().mount, valid))
    }
}
