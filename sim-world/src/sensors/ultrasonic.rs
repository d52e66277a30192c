//! Ultrasonic ranger (HC-SR04), a cone modelled by a bundle of rays.
//!
//! uav-ugv-leader-follower §3.5.1 and §4: two HC-SR04 "were attached to the front of
//! the robot", "on either side of the QBot 2e, but with both sensors facing forward,
//! creating blind spots on either side", and an obstacle within 30 cm triggers the
//! avoidance. The datasheet gives 2–400 cm, a 15° measuring angle and a recommended
//! measurement cycle over 60 ms.
//!
//! **Model.** The echo comes from the nearest surface inside the cone: a centre ray
//! plus `rings` rings of `rays_per_ring` rays up to the cone's half-angle, nearest hit
//! wins. Sound reflects almost specularly, so a surface struck at more than
//! `max_incidence_rad` from its normal sends no echo back (model assumption): this is
//! what keeps a low-mounted ranger from seeing the floor through its lower rays.
//! Readings outside 2–400 cm are flagged, with the range pinned to the nearer limit.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, cast_from, incidence_cos, require};
use crate::geometry::Scene;

/// Fastest rate the HC-SR04 supports here: one ping per 50 ms, so echoes die out.
pub const MAX_RATE_HZ: u32 = 20;

/// Ultrasonic ranger configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct UltrasonicConfig {
    /// Ping rate (Hz), at most [`MAX_RATE_HZ`]. Default 16 (62.5 ms, the datasheet's
    /// "over 60 ms measurement cycle").
    pub rate_hz: u32,
    /// Minimum range (m). Default 0.02 (datasheet).
    pub min_range_m: f64,
    /// Maximum range (m). Default 4.0 (datasheet).
    pub max_range_m: f64,
    /// Cone half-angle (rad). Default 7.5°, half the datasheet's 15° measuring angle.
    pub cone_half_angle_rad: f64,
    /// Rings of rays around the axis. Default 2.
    pub rings: usize,
    /// Rays per ring. Default 8.
    pub rays_per_ring: usize,
    /// Largest incidence angle that still echoes (rad). Default 60° (model assumption).
    pub max_incidence_rad: f64,
    /// Range noise σ (m). Default 0.003, the datasheet's 3 mm ranging accuracy.
    pub range_sigma_m: f64,
    /// Sensor frame (x along the beam axis) in the body frame. Default identity.
    pub mount: Isometry3<f64>,
}

impl Default for UltrasonicConfig {
    fn default() -> Self {
        Self {
            rate_hz: 16,
            min_range_m: 0.02,
            max_range_m: 4.0,
            cone_half_angle_rad: 7.5f64.to_radians(),
            rings: 2,
            rays_per_ring: 8,
            max_incidence_rad: 60f64.to_radians(),
            range_sigma_m: 0.003,
            mount: Isometry3::identity(),
        }
    }
}

/// Lateral offset of each QBot 2e ranger from the centreline (m). The paper places them
/// "on either side" at the front (Fig. 4.4); ±0.10 m is our reading of that figure.
const QBOT2E_SIDE_OFFSET_M: f64 = 0.10;
/// Forward offset: at the edge of the QBot 2e's 0.35 m diameter base (§3.5.2: radius 17.5 cm).
const QBOT2E_FRONT_OFFSET_M: f64 = 0.16;
/// Mounting height above the ground (m), on the base's top plate.
const QBOT2E_HEIGHT_M: f64 = 0.10;

impl UltrasonicConfig {
    /// The left ranger of the QBot 2e (uav-ugv-leader-follower Fig. 4.4), facing forward.
    pub fn qbot2e_left() -> Self {
        Self::qbot2e(QBOT2E_SIDE_OFFSET_M)
    }

    /// The right ranger of the QBot 2e, facing forward.
    pub fn qbot2e_right() -> Self {
        Self::qbot2e(-QBOT2E_SIDE_OFFSET_M)
    }

    fn qbot2e(y: f64) -> Self {
        Self {
            mount: Isometry3::from_parts(
                Translation3::new(QBOT2E_FRONT_OFFSET_M, y, QBOT2E_HEIGHT_M),
                UnitQuaternion::identity(),
            ),
            ..Self::default()
        }
    }
}

/// Validity of a range reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RangeStatus {
    /// Echo within range.
    Valid,
    /// Target closer than the minimum range; the range reads the minimum.
    TooClose,
    /// No echo within the maximum range; the range reads the maximum.
    OutOfRange,
}

/// One ping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeReading {
    /// Sim time of the ping (ns).
    pub stamp_ns: u64,
    /// Distance (m), pinned to the limits when not [`RangeStatus::Valid`].
    pub range_m: f64,
    /// Validity.
    pub status: RangeStatus,
}

/// An ultrasonic ranger.
#[derive(Clone, Debug)]
pub struct Ultrasonic {
    config: UltrasonicConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    rays: Vec<Unit<Vector3<f64>>>,
    min_incidence_cos: f64,
}

impl Ultrasonic {
    /// A ranger with `config`, drawing from `rng` (e.g. `noise::stream(seed, "sonar/ugv/left")`).
    pub fn new(config: UltrasonicConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "ultrasonic";
        require(
            (1..=MAX_RATE_HZ).contains(&config.rate_hz),
            S,
            "rate_hz",
            "must be in 1..=20 (≥ 50 ms cycle)",
        )?;
        require(
            0.0 <= config.min_range_m && config.min_range_m < config.max_range_m,
            S,
            "min_range_m/max_range_m",
            "must satisfy 0 ≤ min < max",
        )?;
        let half = config.cone_half_angle_rad;
        require(
            (0.0..std::f64::consts::FRAC_PI_2).contains(&half),
            S,
            "cone_half_angle_rad",
            "must be in [0, π/2)",
        )?;
        require(
            config.rays_per_ring > 0 || config.rings == 0,
            S,
            "rays_per_ring",
            "must be > 0 with rings",
        )?;
        require(
            config.range_sigma_m >= 0.0,
            S,
            "range_sigma_m",
            "must be ≥ 0",
        )?;
        let mut rays = vec![Vector3::x_axis()];
        for ring in 1..=config.rings {
            let polar = half * ring as f64 / config.rings as f64;
            for k in 0..config.rays_per_ring {
                let azimuth = std::f64::consts::TAU * k as f64 / config.rays_per_ring as f64;
                let (sp, cp) = polar.sin_cos();
                let (sa, ca) = azimuth.sin_cos();
                rays.push(Unit::new_normalize(Vector3::new(cp, sp * ca, sp * sa)));
            }
        }
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            noise: Normal::new(0.0, config.range_sigma_m).expect("validated σ"),
            rays,
            min_incidence_cos: config.max_incidence_rad.cos(),
            config,
            rng,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &UltrasonicConfig {
        &self.config
    }

    /// Pings at `now_ns` from the vehicle at `vehicle` into `scene`.
    pub fn sample(
        &mut self,
        now_ns: u64,
        vehicle: &Isometry3<f64>,
        scene: &Scene<'_>,
    ) -> RangeReading {
        self.schedule.advance(now_ns);
        let sensor = vehicle * self.config.mount;
        let c = &self.config;
        let nearest = self
            .rays
            .iter()
            .filter_map(|dir| match cast_from(&sensor, dir, scene, c.max_range_m) {
                (ray, Some(hit))
                    if hit.hit.distance == 0.0
                        || incidence_cos(&ray, &hit) >= self.min_incidence_cos =>
                {
                    Some(hit.hit.distance)
                }
                _ => None,
            })
            .reduce(f64::min);
        let (range_m, status) = match nearest {
            None => (c.max_range_m, RangeStatus::OutOfRange),
            Some(d) if d < c.min_range_m => (c.min_range_m, RangeStatus::TooClose),
            Some(d) => {
                let r = (d + self.noise.sample(&mut self.rng)).clamp(c.min_range_m, c.max_range_m);
                (r, RangeStatus::Valid)
            }
        };
        RangeReading {
            stamp_ns: now_ns,
            range_m,
            status,
        }
    }
}

impl Sensor for Ultrasonic {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Cuboid, Shape};
    use crate::noise::stream;
    use nalgebra::{Point2, Point3};

    fn ranger(config: UltrasonicConfig) -> Ultrasonic {
        Ultrasonic::new(config, stream(2, "sonar/ugv/left")).unwrap()
    }

    fn wall_at(x: f64) -> [Shape; 1] {
        [Shape::Cuboid(Cuboid::wall(
            Point2::new(x + 0.05, -3.0),
            Point2::new(x + 0.05, 3.0),
            0.1,
            1.0,
        ))]
    }

    fn ping(r: &mut Ultrasonic, obstacles: &[Shape]) -> RangeReading {
        r.sample(
            0,
            &Isometry3::translation(0.0, 0.0, 0.5),
            &Scene::new(obstacles, &[]),
        )
    }

    #[test]
    fn a_wall_within_two_to_four_hundred_cm_reads_its_distance() {
        let mut r = ranger(UltrasonicConfig::default());
        for d in [0.03, 0.3, 1.0, 3.9] {
            let reading = ping(&mut r, &wall_at(d));
            assert_eq!(reading.status, RangeStatus::Valid, "at {d} m");
            assert!(
                (reading.range_m - d).abs() < 0.015,
                "{} at {d} m",
                reading.range_m
            );
        }
    }

    #[test]
    fn beyond_four_metres_the_ranger_reads_max_and_flags_out_of_range() {
        let mut r = ranger(UltrasonicConfig::default());
        let reading = ping(&mut r, &wall_at(4.2));
        assert_eq!(
            (reading.range_m, reading.status),
            (4.0, RangeStatus::OutOfRange)
        );
        assert_eq!(ping(&mut r, &[]).status, RangeStatus::OutOfRange);
    }

    #[test]
    fn closer_than_two_centimetres_the_ranger_flags_too_close() {
        let mut r = ranger(UltrasonicConfig::default());
        let reading = ping(&mut r, &wall_at(0.01));
        assert_eq!(
            (reading.range_m, reading.status),
            (0.02, RangeStatus::TooClose)
        );
        // The sensor inside an obstacle is too close, not blind.
        let reading = ping(&mut r, &wall_at(-0.05));
        assert_eq!(reading.status, RangeStatus::TooClose);
    }

    #[test]
    fn the_cone_sees_an_edge_seven_degrees_off_axis_but_not_nine() {
        let config = UltrasonicConfig {
            range_sigma_m: 0.0,
            ..Default::default()
        };
        // A block to the right whose left edge is at y = −d·tan(α), 1 m ahead.
        let block = |edge_deg: f64| {
            let y = -(edge_deg.to_radians().tan());
            [Shape::Cuboid(Cuboid::aabb(
                Point3::new(1.0, -3.0, 0.0),
                Point3::new(1.5, y, 1.0),
            ))]
        };
        let mut r = ranger(config);
        let inside = ping(&mut r, &block(7.0));
        assert_eq!(inside.status, RangeStatus::Valid);
        // Seen by the outer ring (7.5°) pointing right: 1 / cos 7.5°.
        assert!((inside.range_m - 1.0 / 7.5f64.to_radians().cos()).abs() < 1e-9);
        assert_eq!(ping(&mut r, &block(9.0)).status, RangeStatus::OutOfRange);
    }

    #[test]
    fn a_low_mounted_ranger_does_not_see_the_floor() {
        let mut left = ranger(UltrasonicConfig::qbot2e_left());
        let floor = [Shape::Ground];
        let reading = left.sample(0, &Isometry3::identity(), &Scene::new(&floor, &[]));
        assert_eq!(reading.status, RangeStatus::OutOfRange);
    }

    #[test]
    fn the_qbot_rangers_sit_left_and_right_and_see_only_their_side() {
        // A thin post 0.5 m ahead of the left ranger only.
        let post = [Shape::Cuboid(Cuboid::aabb(
            Point3::new(0.66, 0.07, 0.0),
            Point3::new(0.7, 0.13, 0.5),
        ))];
        let scene = Scene::new(&post, &[]);
        let mut left = ranger(UltrasonicConfig::qbot2e_left());
        let mut right = ranger(UltrasonicConfig::qbot2e_right());
        let l = left.sample(0, &Isometry3::identity(), &scene);
        assert_eq!(l.status, RangeStatus::Valid);
        assert!((l.range_m - 0.5).abs() < 0.015);
        assert_eq!(
            right.sample(0, &Isometry3::identity(), &scene).status,
            RangeStatus::OutOfRange
        );
    }

    #[test]
    fn pings_faster_than_every_fifty_ms_are_rejected() {
        let err = Ultrasonic::new(
            UltrasonicConfig {
                rate_hz: 25,
                ..Default::default()
            },
            stream(0, "x"),
        )
        .unwrap_err();
        assert_eq!(err.field, "rate_hz");
    }
}
