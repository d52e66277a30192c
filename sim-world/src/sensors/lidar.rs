//! 360° scanning LiDAR (Scanse Sweep v1), one full revolution per sample.
//!
//! lidar-tree-avoidance-sdnlc §4.1 and §5: the Sweep "rotates at a frequency of 5 Hz",
//! its "resolution … is 1 degree" so a lap has at most 360 points, its range is 40 m,
//! and each reading is a tuple `(l_i, θ_i, H_i)` of distance, angle and "measurement
//! health" `H_i ∈ [0, 254]`, "closer to 254 indicates a more reliable measurement"; the
//! paper keeps readings with `H_i > H_s = 150` (Table 1). The sensor sits at the
//! vehicle's centre of mass, angle 0 along `x_b`, turning counter-clockwise about `z_b`
//! (§4.1, Fig. 2): that is the default mount, and beam `i` is at `i°` in `[0, 2π)`.
//!
//! **Health model** (the paper does not give one): the return quality
//! `q = cos θ · (1 − r / r_max)` falls with the incidence angle θ and the range, and
//! `H = round(254 q + ε)` with `ε ~ N(0, health_sigma²)`, clamped to `[1, 254]`.
//! A perpendicular trunk at 5 m scores ≈ 222; grazing edges and far targets fall below
//! 150. The range noise grows as the return weakens: `σ_r = range_sigma / max(q, 0.1)`.
//!
//! **Missing returns** follow ROS REP 117: `+∞` for nothing within `max_range`, `−∞` for
//! a target closer than `min_range`, both with health 0 and [`ReturnStatus::NoReturn`].
//! The lap is taken at a single instant (no motion skew over the 200 ms revolution).

use nalgebra::{Isometry3, Unit, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, cast_from, incidence_cos, require};
use crate::geometry::Scene;

/// Beams per revolution (1° resolution).
pub const BEAMS: usize = 360;

/// LiDAR configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct LidarConfig {
    /// Revolutions per second (Hz). Default 5 (lidar-tree-avoidance-sdnlc §4.1); the
    /// Sweep supports 1–10 Hz (§5).
    pub rate_hz: u32,
    /// Minimum range (m). Default 0.15, the order of the Sweep's blind zone (the paper's
    /// `l_m = 0.4 m` is its processing window, not a sensor limit).
    pub min_range_m: f64,
    /// Maximum range (m). Default 40 (§5).
    pub max_range_m: f64,
    /// Range noise σ of a strong return (m). Default 0.02 (the paper gives none; a
    /// typical figure for the Sweep's LIDAR-Lite-class ranging core).
    pub range_sigma_m: f64,
    /// Health noise σ (health units). Default 8.
    pub health_sigma: f64,
    /// Returns with health ≤ this are [`ReturnStatus::Weak`]. Default 150, the paper's
    /// threshold `H_s` (Table 1).
    pub weak_health: u8,
    /// Sensor frame in the body frame. Default identity (§4.1, Fig. 2).
    pub mount: Isometry3<f64>,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            rate_hz: 5,
            min_range_m: 0.15,
            max_range_m: 40.0,
            range_sigma_m: 0.02,
            health_sigma: 8.0,
            weak_health: 150,
            mount: Isometry3::identity(),
        }
    }
}

/// Quality flag of one reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReturnStatus {
    /// Health above the weak threshold.
    Ok,
    /// A return with health at or below the weak threshold: noisy, the paper discards it.
    Weak,
    /// No usable echo; the range is ±∞ (REP 117).
    NoReturn,
}

/// One reading `(l_i, θ_i, H_i)` of a revolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LidarReturn {
    /// Measured distance (m); `+∞` no return within range, `−∞` too close.
    pub range_m: f32,
    /// Beam angle (rad), CCW from the sensor's x axis, in `[0, 2π)`.
    pub angle_rad: f32,
    /// Measurement health `H_i` in `[0, 254]`; 0 without a return.
    pub health: u8,
    /// Quality flag.
    pub status: ReturnStatus,
}

/// One revolution: always [`BEAMS`] readings, beam `i` at `i°`.
#[derive(Clone, Debug, PartialEq)]
pub struct LidarScan {
    /// Sim time of the revolution (ns).
    pub stamp_ns: u64,
    /// Readings by beam index.
    pub returns: [LidarReturn; BEAMS],
}

impl Default for LidarScan {
    /// A scan with every beam at its angle and no return.
    fn default() -> Self {
        Self {
            stamp_ns: 0,
            returns: std::array::from_fn(|i| LidarReturn {
                range_m: f32::INFINITY,
                angle_rad: Lidar::beam_angle(i) as f32,
                health: 0,
                status: ReturnStatus::NoReturn,
            }),
        }
    }
}

/// A scanning LiDAR.
#[derive(Clone, Debug)]
pub struct Lidar {
    config: LidarConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    unit_normal: Normal<f64>,
    beams: [Unit<Vector3<f64>>; BEAMS],
}

impl Lidar {
    /// A LiDAR with `config`, drawing from `rng` (e.g. `noise::stream(seed, "lidar/drone-1")`).
    pub fn new(config: LidarConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "lidar";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(
            0.0 <= config.min_range_m && config.min_range_m < config.max_range_m,
            S,
            "min_range_m/max_range_m",
            "must satisfy 0 ≤ min < max",
        )?;
        require(
            config.range_sigma_m >= 0.0,
            S,
            "range_sigma_m",
            "must be ≥ 0",
        )?;
        require(config.health_sigma >= 0.0, S, "health_sigma", "must be ≥ 0")?;
        let beams = std::array::from_fn(|i| {
            let (s, c) = Self::beam_angle(i).sin_cos();
            Unit::new_unchecked(Vector3::new(c, s, 0.0))
        });
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            unit_normal: Normal::new(0.0, 1.0).expect("unit normal"),
            beams,
            config,
            rng,
        })
    }

    /// Angle of beam `i` (rad).
    pub fn beam_angle(i: usize) -> f64 {
        (i as f64).to_radians()
    }

    /// The configuration.
    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// Takes a revolution at `now_ns` from the vehicle at `vehicle` into `out`.
    pub fn sample(
        &mut self,
        now_ns: u64,
        vehicle: &Isometry3<f64>,
        scene: &Scene<'_>,
        out: &mut LidarScan,
    ) {
        self.schedule.advance(now_ns);
        out.stamp_ns = now_ns;
        let sensor = vehicle * self.config.mount;
        let c = &self.config;
        for (i, (dir, ret)) in self.beams.iter().zip(&mut out.returns).enumerate() {
            let angle_rad = Self::beam_angle(i) as f32;
            let no_return = |range_m| LidarReturn {
                range_m,
                angle_rad,
                health: 0,
                status: ReturnStatus::NoReturn,
            };
            *ret = match cast_from(&sensor, dir, scene, c.max_range_m) {
                (_, None) => no_return(f32::INFINITY),
                (_, Some(hit)) if hit.hit.distance < c.min_range_m => no_return(f32::NEG_INFINITY),
                (ray, Some(hit)) => {
                    let r = hit.hit.distance;
                    let q = incidence_cos(&ray, &hit) * (1.0 - r / c.max_range_m);
                    let eps = c.health_sigma * self.unit_normal.sample(&mut self.rng);
                    let health = (254.0 * q + eps).round().clamp(1.0, 254.0) as u8;
                    let sigma = c.range_sigma_m / q.max(0.1);
                    let range = (r + sigma * self.unit_normal.sample(&mut self.rng)).max(0.0);
                    LidarReturn {
                        range_m: range as f32,
                        angle_rad,
                        health,
                        status: if health > c.weak_health {
                            ReturnStatus::Ok
                        } else {
                            ReturnStatus::Weak
                        },
                    }
                }
            };
        }
    }
}

impl Sensor for Lidar {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cylinder, Shape};
    use crate::noise::stream;
    use nalgebra::{Point2, Translation3, UnitQuaternion};

    fn lidar(config: LidarConfig) -> Lidar {
        Lidar::new(config, stream(8, "lidar/drone-1")).unwrap()
    }

    fn at(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        )
    }

    /// Beams (as signed degrees) whose reading is a return.
    fn hit_beams(scan: &LidarScan) -> Vec<i32> {
        let mut v: Vec<i32> = (0..BEAMS)
            .filter(|&i| scan.returns[i].status != ReturnStatus::NoReturn)
            .map(|i| if i >= 180 { i as i32 - 360 } else { i as i32 })
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn a_tree_trunk_ahead_spans_its_angular_width_at_range_d_minus_r() {
        // A trunk of radius 0.5 m with its axis 5 m ahead: half-width asin(0.1) = 5.74°,
        // so beams −5°..=5° hit it (beam 6° passes 5 sin 6° = 0.52 m from the axis).
        let trees = [Shape::Cylinder(Cylinder::new(
            Point2::new(5.0, 0.0),
            0.5,
            0.0,
            8.0,
        ))];
        let mut scan = LidarScan::default();
        let mut exact = lidar(LidarConfig {
            range_sigma_m: 0.0,
            health_sigma: 0.0,
            ..Default::default()
        });
        exact.sample(
            0,
            &at(0.0, 0.0, 1.5, 0.0),
            &Scene::new(&trees, &[]),
            &mut scan,
        );
        assert_eq!(hit_beams(&scan), (-5..=5).collect::<Vec<_>>());
        assert!(
            (scan.returns[0].range_m - 4.5).abs() < 1e-6,
            "centre range {}",
            scan.returns[0].range_m
        );
        assert_eq!(scan.returns[0].status, ReturnStatus::Ok);
        assert_eq!(
            scan.returns[0].health,
            (254.0_f64 * (1.0 - 4.5 / 40.0)).round() as u8
        );
        // Grazing edge beams are weak, as in the paper's Fig. 3.
        assert_eq!(scan.returns[5].status, ReturnStatus::Weak);
        for i in 6..355 {
            assert_eq!(scan.returns[i].range_m, f32::INFINITY);
            assert_eq!(scan.returns[i].health, 0);
        }

        let mut noisy = lidar(LidarConfig::default());
        noisy.sample(
            0,
            &at(0.0, 0.0, 1.5, 0.0),
            &Scene::new(&trees, &[]),
            &mut scan,
        );
        assert_eq!(hit_beams(&scan), (-5..=5).collect::<Vec<_>>());
        assert!((scan.returns[0].range_m - 4.5).abs() < 0.1);
    }

    #[test]
    fn beam_angles_turn_counter_clockwise_from_the_body_x_axis() {
        // The vehicle faces world +y, so a trunk towards world −x is on its left.
        let trees = [Shape::Cylinder(Cylinder::new(
            Point2::new(-5.0, 0.0),
            0.3,
            0.0,
            8.0,
        ))];
        let mut l = lidar(LidarConfig {
            range_sigma_m: 0.0,
            ..Default::default()
        });
        let mut scan = LidarScan::default();
        l.sample(
            0,
            &at(0.0, 0.0, 1.0, std::f64::consts::FRAC_PI_2),
            &Scene::new(&trees, &[]),
            &mut scan,
        );
        assert!((scan.returns[90].range_m - 4.7).abs() < 1e-5);
        assert!((scan.returns[90].angle_rad - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert_eq!(scan.returns[270].range_m, f32::INFINITY);
    }

    #[test]
    fn targets_inside_the_minimum_range_read_minus_infinity() {
        let trees = [Shape::Cylinder(Cylinder::new(
            Point2::new(0.3, 0.0),
            0.2,
            0.0,
            8.0,
        ))];
        let mut l = lidar(LidarConfig::default());
        let mut scan = LidarScan::default();
        l.sample(
            0,
            &at(0.0, 0.0, 1.0, 0.0),
            &Scene::new(&trees, &[]),
            &mut scan,
        );
        assert_eq!(scan.returns[0].range_m, f32::NEG_INFINITY);
        assert_eq!(scan.returns[0].status, ReturnStatus::NoReturn);
    }

    #[test]
    fn far_returns_lose_health_below_the_papers_threshold() {
        let trees = [
            Shape::Cylinder(Cylinder::new(Point2::new(5.0, 0.0), 0.5, 0.0, 8.0)),
            Shape::Cylinder(Cylinder::new(Point2::new(-30.0, 0.0), 0.5, 0.0, 8.0)),
        ];
        let mut l = lidar(LidarConfig::default());
        let mut scan = LidarScan::default();
        l.sample(
            0,
            &at(0.0, 0.0, 1.0, 0.0),
            &Scene::new(&trees, &[]),
            &mut scan,
        );
        assert_eq!(scan.returns[0].status, ReturnStatus::Ok);
        assert!(scan.returns[0].health > 150);
        assert_eq!(scan.returns[180].status, ReturnStatus::Weak);
        assert!((scan.returns[180].range_m - 29.5).abs() < 0.5);
    }
}
