//! Time-of-flight depth camera (MESA SR4000-like) by ray casting.
//!
//! The leader drone of quadral-fuzzy-formation §II-A carries the only 3D sensor of the
//! fleet: "a cloud of points at a resolution of 176 by 144 points with a viewing angle
//! of 69° (h) x 56° (v) … up to 10 meters away … based on the Mesa SR4000". Those are
//! the defaults (the standard SR4000 optics are 43.6° × 34.6°; 69° × 56° is its
//! wide-angle variant, as the paper states).
//!
//! **Cloud layout.** The cloud is *organized*: exactly `width × height` points, index
//! `row * width + col`, row 0 at the top of the image and col 0 at its left as seen
//! from behind the camera. A pixel without a return (nothing within range, or closer
//! than the minimum range) is [`NO_RETURN`]: x, y, z NaN and intensity 0, like
//! PCL's non-dense clouds. Points are in the **sensor frame**, FLU like the body frame:
//! x along the optical axis, y left, z up.
//!
//! **Model.** Pinhole geometry (pixel centres uniformly spaced on the image plane),
//! radial ToF range with Gaussian noise per point, and an amplitude `cos θ / r²`
//! (Lambertian target, θ the incidence angle) normalised to 1 for a perpendicular
//! target at 1 m and clamped to `[0, 1]`, reported as intensity.

use nalgebra::{Isometry3, Unit, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, cast_from, incidence_cos, require};
use crate::geometry::Scene;

/// One point of a cloud, in the sensor frame (m), with a normalised intensity: the
/// shared-memory type itself, so a frame is written straight into the sample that
/// carries it.
pub use ipc_schema::Point;

/// The marker of a pixel without a return: x, y, z NaN, intensity 0.
pub const NO_RETURN: Point = Point {
    x: f32::NAN,
    y: f32::NAN,
    z: f32::NAN,
    intensity: 0.0,
};

/// Whether a pixel has a return.
pub fn has_return(point: &Point) -> bool {
    !point.x.is_nan()
}

/// Depth camera configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthCameraConfig {
    /// Frame rate (Hz). Default 20 (the SR4000 runs up to 50 fps).
    pub rate_hz: u32,
    /// Columns. Default 176 (quadral-fuzzy-formation §II-A).
    pub width: usize,
    /// Rows. Default 144 (ibid.).
    pub height: usize,
    /// Horizontal field of view (rad). Default 69° (ibid.).
    pub hfov_rad: f64,
    /// Vertical field of view (rad). Default 56° (ibid.).
    pub vfov_rad: f64,
    /// Minimum range (m). Default 0.1, the SR4000's near limit.
    pub min_range_m: f64,
    /// Maximum range (m). Default 10 (ibid., "up to 10 meters").
    pub max_range_m: f64,
    /// Per-point radial range noise σ (m). Default 0.01, the SR4000's ±1 cm accuracy.
    pub range_sigma_m: f64,
    /// Sensor frame in the body frame. Default: at the body origin, looking forward.
    pub mount: Isometry3<f64>,
}

impl Default for DepthCameraConfig {
    fn default() -> Self {
        Self {
            rate_hz: 20,
            width: 176,
            height: 144,
            hfov_rad: 69f64.to_radians(),
            vfov_rad: 56f64.to_radians(),
            min_range_m: 0.1,
            max_range_m: 10.0,
            range_sigma_m: 0.01,
            mount: Isometry3::identity(),
        }
    }
}

/// A depth camera with its precomputed pixel rays.
#[derive(Clone, Debug)]
pub struct DepthCamera {
    config: DepthCameraConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    rays: Vec<Unit<Vector3<f64>>>,
}

impl DepthCamera {
    /// A camera with `config`, drawing from `rng` (e.g. `noise::stream(seed, "depth/leader")`).
    pub fn new(config: DepthCameraConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "depth camera";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(
            config.width > 0 && config.height > 0,
            S,
            "width/height",
            "must be > 0",
        )?;
        let fov = |f: f64| f > 0.0 && f < std::f64::consts::PI;
        require(fov(config.hfov_rad), S, "hfov_rad", "must be in (0, π)")?;
        require(fov(config.vfov_rad), S, "vfov_rad", "must be in (0, π)")?;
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
        let (w, h) = (config.width, config.height);
        let (tx, tz) = ((config.hfov_rad / 2.0).tan(), (config.vfov_rad / 2.0).tan());
        // Normalised image coordinate of a pixel centre, -1 at the left/top edge.
        let ndc = |i: usize, n: usize| 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
        let rays = (0..h)
            .flat_map(|row| (0..w).map(move |col| (row, col)))
            .map(|(row, col)| {
                Unit::new_normalize(Vector3::new(1.0, -ndc(col, w) * tx, -ndc(row, h) * tz))
            })
            .collect();
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            noise: Normal::new(0.0, config.range_sigma_m).expect("validated σ"),
            rays,
            config,
            rng,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DepthCameraConfig {
        &self.config
    }

    /// Points per frame: `width × height`, the size `sample`'s buffer must have.
    pub fn points_per_frame(&self) -> usize {
        self.rays.len()
    }

    /// Unit direction of pixel (`row`, `col`) in the sensor frame.
    pub fn pixel_ray(&self, row: usize, col: usize) -> Unit<Vector3<f64>> {
        self.rays[row * self.config.width + col]
    }

    /// Takes a frame at `now_ns` from the vehicle at `vehicle` (body pose in the world)
    /// looking into `scene`, writing the organized cloud into `out[..points_per_frame()]`.
    /// Returns the number of valid points.
    ///
    /// # Panics
    /// If `out` is shorter than [`DepthCamera::points_per_frame`].
    pub fn sample(
        &mut self,
        now_ns: u64,
        vehicle: &Isometry3<f64>,
        scene: &Scene<'_>,
        out: &mut [Point],
    ) -> usize {
        let n = self.rays.len();
        assert!(
            out.len() >= n,
            "depth buffer holds {} points, a frame has {n}",
            out.len()
        );
        self.schedule.advance(now_ns);
        let sensor = vehicle * self.config.mount;
        let (min, max) = (self.config.min_range_m, self.config.max_range_m);
        let mut valid = 0;
        for (dir, point) in self.rays.iter().zip(&mut out[..n]) {
            *point = match cast_from(&sensor, dir, scene, max) {
                (ray, Some(hit)) if hit.hit.distance >= min => {
                    let r = (hit.hit.distance + self.noise.sample(&mut self.rng)).max(0.0);
                    let p = dir.into_inner() * r;
                    valid += 1;
                    Point {
                        x: p.x as f32,
                        y: p.y as f32,
                        z: p.z as f32,
                        intensity: (incidence_cos(&ray, &hit) / (r * r)).min(1.0) as f32,
                    }
                }
                _ => NO_RETURN,
            };
        }
        valid
    }
}

impl Sensor for DepthCamera {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Body, Cuboid, Shape, Sphere};
    use crate::noise::stream;
    use nalgebra::{Point2, Point3, Translation3, UnitQuaternion};

    fn camera(config: DepthCameraConfig) -> (DepthCamera, Vec<Point>) {
        let cam = DepthCamera::new(config, stream(4, "depth/leader")).unwrap();
        let buf = vec![NO_RETURN; cam.points_per_frame()];
        (cam, buf)
    }

    fn hovering_at(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        )
    }

    #[test]
    fn a_wall_filling_the_view_gives_all_176_by_144_points_at_its_depth() {
        let (mut cam, mut cloud) = camera(DepthCameraConfig::default());
        let sigma = cam.config().range_sigma_m;
        let wall = [Shape::Cuboid(Cuboid::wall(
            Point2::new(3.0, -20.0),
            Point2::new(3.0, 20.0),
            0.2,
            20.0,
        ))];
        let valid = cam.sample(
            0,
            &hovering_at(0.0, 0.0, 5.0, 0.0),
            &Scene::new(&wall, &[]),
            &mut cloud,
        );
        assert_eq!(valid, 176 * 144);
        // The wall's near face is at x = 2.9; a radial error e moves x by e·cos(off-axis).
        for p in &cloud {
            assert!(has_return(p));
            assert!((f64::from(p.x) - 2.9).abs() < 6.0 * sigma, "x = {}", p.x);
            assert!(p.intensity > 0.0 && p.intensity <= 1.0);
        }
        let mean_x = cloud.iter().map(|p| f64::from(p.x)).sum::<f64>() / cloud.len() as f64;
        assert!((mean_x - 2.9).abs() < 1e-3, "mean depth {mean_x}");
        // Top-left pixel looks up and to the left.
        assert!(cloud[0].y > 0.0 && cloud[0].z > 0.0);
        assert!(cloud[176 * 144 - 1].y < 0.0 && cloud[176 * 144 - 1].z < 0.0);
    }

    #[test]
    fn the_field_of_view_edges_match_the_configured_angles() {
        let (cam, _) = camera(DepthCameraConfig {
            width: 2,
            height: 2,
            ..Default::default()
        });
        // With 2 × 2 pixels, the pixel centres sit at half the half-angle tangents.
        let d = cam.pixel_ray(0, 0);
        let (tx, tz) = (
            (69f64.to_radians() / 2.0).tan(),
            (56f64.to_radians() / 2.0).tan(),
        );
        assert!((d.y / d.x - tx / 2.0).abs() < 1e-12);
        assert!((d.z / d.x - tz / 2.0).abs() < 1e-12);
    }

    #[test]
    fn pixels_without_a_return_are_nan_and_not_counted() {
        let (mut cam, mut cloud) = camera(DepthCameraConfig::default());
        // A block covering only y ≥ 0 (the left half of the image) at 4 m.
        let block = [Shape::Cuboid(Cuboid::aabb(
            Point3::new(4.0, 0.0, -50.0),
            Point3::new(5.0, 50.0, 50.0),
        ))];
        let valid = cam.sample(
            0,
            &hovering_at(0.0, 0.0, 0.0, 0.0),
            &Scene::new(&block, &[]),
            &mut cloud,
        );
        assert_eq!(valid, 88 * 144);
        for row in 0..144 {
            for col in 0..176 {
                let p = cloud[row * 176 + col];
                assert_eq!(has_return(&p), col < 88, "pixel ({row}, {col})");
                if !has_return(&p) {
                    assert!(p.x.is_nan() && p.y.is_nan() && p.z.is_nan() && p.intensity == 0.0);
                }
            }
        }
    }

    #[test]
    fn points_are_in_the_sensor_frame_whatever_the_vehicle_heading() {
        let config = DepthCameraConfig {
            range_sigma_m: 0.0,
            ..Default::default()
        };
        let (mut cam, mut ahead) = camera(config.clone());
        let (mut turned_cam, mut turned) = camera(config);
        let east = [Shape::Cuboid(Cuboid::aabb(
            Point3::new(3.0, -30.0, -30.0),
            Point3::new(4.0, 30.0, 30.0),
        ))];
        let north = [Shape::Cuboid(Cuboid::aabb(
            Point3::new(-30.0, 3.0, -30.0),
            Point3::new(30.0, 4.0, 30.0),
        ))];
        cam.sample(
            0,
            &hovering_at(0.0, 0.0, 0.0, 0.0),
            &Scene::new(&east, &[]),
            &mut ahead,
        );
        let yaw = std::f64::consts::FRAC_PI_2;
        turned_cam.sample(
            0,
            &hovering_at(0.0, 0.0, 0.0, yaw),
            &Scene::new(&north, &[]),
            &mut turned,
        );
        for (a, b) in ahead.iter().zip(&turned) {
            assert!(
                (a.x - b.x).abs() < 1e-5 && (a.y - b.y).abs() < 1e-5 && (a.z - b.z).abs() < 1e-5
            );
        }
    }

    #[test]
    fn other_drones_appear_in_the_cloud_but_the_carrier_does_not() {
        let (mut cam, mut cloud) = camera(DepthCameraConfig {
            range_sigma_m: 0.0,
            ..Default::default()
        });
        let bodies = [
            Body {
                id: 0,
                shape: Shape::Sphere(Sphere::new(Point3::new(0.0, 0.0, 2.0), 0.3)),
            },
            Body {
                id: 1,
                shape: Shape::Sphere(Sphere::new(Point3::new(2.0, 0.0, 2.0), 0.3)),
            },
        ];
        let scene = Scene::new(&[], &bodies).ignoring(0);
        let valid = cam.sample(0, &hovering_at(0.0, 0.0, 2.0, 0.0), &scene, &mut cloud);
        assert!(valid > 0 && valid < 176 * 144);
        let nearest = cloud
            .iter()
            .filter(|p| has_return(p))
            .map(|p| p.x)
            .fold(f32::INFINITY, f32::min);
        assert!((nearest - 1.7).abs() < 1e-3, "nearest point {nearest}");
    }

    #[test]
    fn the_same_stream_gives_the_same_cloud() {
        let wall = [Shape::Cuboid(Cuboid::aabb(
            Point3::new(3.0, -30.0, -30.0),
            Point3::new(4.0, 30.0, 30.0),
        ))];
        let frame = || {
            let (mut cam, mut cloud) = camera(DepthCameraConfig::default());
            cam.sample(
                0,
                &hovering_at(0.0, 0.0, 0.0, 0.0),
                &Scene::new(&wall, &[]),
                &mut cloud,
            );
            cloud.iter().map(|p| p.x.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(frame(), frame());
    }
}
