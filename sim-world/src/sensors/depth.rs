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

use super::{ConfigError, Schedule, Sensor, incidence_cos, require};
use crate::geometry::{Ray, Scene, Shape, Target, cast_among};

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

/// Side of the square pixel tiles the shapes are sorted into (the last ones clipped).
const TILE: usize = 8;

/// Slack (m, and relative to the distances involved) added to a bounding sphere before
/// a tile or the range may exclude it: far above the rounding of a ray's direction and
/// of the sphere's centre in the sensor frame (≈ 1e-15 relative), so a shape left out
/// is one no ray of the tile can hit.
const CULL_SLACK: f64 = 1e-6;

/// A shape's bounds in the sensor frame (see [`Tiles::sort`]).
type Bound = (Vector3<f64>, f64, f64, Option<[Vector3<f64>; 8]>);

/// The image cut into [`TILE`]² pixel tiles, each with the scene's shapes that may meet
/// one of its rays, sorted once per frame: a pixel's ray then tries only its tile's
/// shapes, in the scene's order, and finds exactly the hit the whole scene gives
/// ([`cast_among`]).
#[derive(Clone, Debug)]
struct Tiles {
    across: usize,
    /// Per tile, the inward unit normals of the planes through the optical centre
    /// bounding its pixel rays (left, right, top, bottom, front), sensor frame.
    walls: Vec<[Vector3<f64>; 5]>,
    /// The tiles' shapes, tile after tile; tile `i`'s end at `ends[i]`.
    shapes: Vec<(Shape, Target)>,
    ends: Vec<usize>,
    /// This frame's shapes within range, with their bounds in the sensor frame:
    /// sphere centre, grown radius, slack and box corners (none for the ground).
    bounds: Vec<(Shape, Target, Option<Bound>)>,
}

impl Tiles {
    /// The tiles of a `width × height` image whose pixel rays are `(1, u[col], v[row])`.
    fn new(u: &[f64], v: &[f64]) -> Self {
        let bounds = |values: &[f64]| {
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
            (lo, hi)
        };
        let mut walls = Vec::new();
        for rows in v.chunks(TILE) {
            let (v_lo, v_hi) = bounds(rows);
            for cols in u.chunks(TILE) {
                let (u_lo, u_hi) = bounds(cols);
                // y ≤ u_hi·x, y ≥ u_lo·x, z ≤ v_hi·x, z ≥ v_lo·x, x ≥ 0.
                walls.push([
                    Vector3::new(u_hi, -1.0, 0.0).normalize(),
                    Vector3::new(-u_lo, 1.0, 0.0).normalize(),
                    Vector3::new(v_hi, 0.0, -1.0).normalize(),
                    Vector3::new(-v_lo, 0.0, 1.0).normalize(),
                    Vector3::x(),
                ]);
            }
        }
        Self {
            across: u.len().div_ceil(TILE),
            ends: Vec::with_capacity(walls.len()),
            walls,
            shapes: Vec::new(),
            bounds: Vec::new(),
        }
    }

    /// Sorts `scene`'s shapes into the tiles for a sensor at `sensor` seeing up to
    /// `max_range`. A shape is left out of a tile when its bounding sphere, grown by
    /// [`CULL_SLACK`], lies wholly beyond the range or outside one of the tile's
    /// planes, or all the corners of its box do: every hit lies in that sphere and
    /// box, and every ray of the tile inside the planes. The ground has no bounding sphere and stays everywhere.
    fn sort(&mut self, sensor: &Isometry3<f64>, scene: &Scene<'_>, max_range: f64) {
        self.bounds.clear();
        for (shape, target) in scene.shapes() {
            let bound = match shape.bounding_sphere() {
                None => None,
                Some(sphere) => {
                    let centre = sensor.inverse_transform_point(&sphere.center).coords;
                    let distance = centre.norm();
                    let slack = CULL_SLACK * (1.0 + distance + sphere.radius);
                    if distance - sphere.radius - slack > max_range {
                        continue;
                    }
                    let corners = shape
                        .box_corners()
                        .map(|c| c.map(|p| sensor.inverse_transform_point(&p).coords));
                    Some((centre, sphere.radius + slack, slack, corners))
                }
            };
            self.bounds.push((*shape, target, bound));
        }
        self.shapes.clear();
        self.ends.clear();
        for walls in &self.walls {
            for (shape, target, bound) in &self.bounds {
                // Outside a plane: the sphere, or else every corner of the box.
                let seen = bound.is_none_or(|(centre, radius, slack, corners)| {
                    walls.iter().all(|wall| {
                        wall.dot(&centre) >= -radius
                            && corners.is_none_or(|c| c.iter().any(|p| wall.dot(p) >= -slack))
                    })
                });
                if seen {
                    self.shapes.push((*shape, *target));
                }
            }
            self.ends.push(self.shapes.len());
        }
    }

    /// The shapes of pixel (`row`, `col`)'s tile.
    fn of(&self, row: usize, col: usize) -> &[(Shape, Target)] {
        let tile = row / TILE * self.across + col / TILE;
        let start = if tile == 0 { 0 } else { self.ends[tile - 1] };
        &self.shapes[start..self.ends[tile]]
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
    tiles: Tiles,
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
        let u: Vec<f64> = (0..w).map(|col| -ndc(col, w) * tx).collect();
        let v: Vec<f64> = (0..h).map(|row| -ndc(row, h) * tz).collect();
        let rays = v
            .iter()
            .flat_map(|&v| {
                u.iter()
                    .map(move |&u| Unit::new_normalize(Vector3::new(1.0, u, v)))
            })
            .collect();
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            noise: Normal::new(0.0, config.range_sigma_m).expect("validated σ"),
            rays,
            tiles: Tiles::new(&u, &v),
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
        self.tiles.sort(&sensor, scene, max);
        let origin = sensor.translation.vector.into();
        let width = self.config.width;
        let mut valid = 0;
        for (i, (dir, point)) in self.rays.iter().zip(&mut out[..n]).enumerate() {
            let ray = Ray::new(origin, sensor.rotation * *dir);
            let shapes = self.tiles.of(i / width, i % width);
            *point = match cast_among(shapes.iter().map(|(s, t)| (s, *t)), &ray, max) {
                Some(hit) if hit.hit.distance >= min => {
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
    use crate::geometry::{Body, Cuboid, Cylinder, Sphere};
    use crate::noise::stream;
    use crate::sensors::cast_from;
    use nalgebra::{Point2, Point3, Translation3, UnitQuaternion};
    use rand::SeedableRng;
    use rand_distr::Uniform;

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

    /// The frame as cast before the tiles: every pixel's ray against the whole scene.
    fn untiled_sample(
        cam: &mut DepthCamera,
        vehicle: &Isometry3<f64>,
        scene: &Scene<'_>,
        out: &mut [Point],
    ) -> usize {
        let sensor = vehicle * cam.config.mount;
        let (min, max) = (cam.config.min_range_m, cam.config.max_range_m);
        let mut valid = 0;
        for (dir, point) in cam.rays.iter().zip(out.iter_mut()) {
            *point = match cast_from(&sensor, dir, scene, max) {
                (ray, Some(hit)) if hit.hit.distance >= min => {
                    let r = (hit.hit.distance + cam.noise.sample(&mut cam.rng)).max(0.0);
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

    /// Uniform in `[lo, hi)`.
    fn draw<T: rand_distr::uniform::SampleUniform>(rng: &mut ChaCha8Rng, lo: T, hi: T) -> T {
        Uniform::new(lo, hi).unwrap().sample(rng)
    }

    #[test]
    fn the_tiled_frame_is_the_untiled_frame_to_the_bit_on_random_scenes() {
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        let (mut frames, mut culled_some) = (0, false);
        for scene_index in 0..24 {
            let at = |rng: &mut ChaCha8Rng| {
                Point3::new(
                    draw(rng, -12.0, 12.0),
                    draw(rng, -12.0, 12.0),
                    draw(rng, 0.0, 4.0),
                )
            };
            let mut obstacles = vec![Shape::Ground];
            for _ in 0..draw(&mut rng, 2, 14) {
                let p = at(&mut rng);
                obstacles.push(match draw(&mut rng, 0, 3) {
                    0 => Shape::Cuboid(Cuboid::new(
                        p,
                        Vector3::new(
                            draw(&mut rng, 0.05, 2.0),
                            draw(&mut rng, 0.05, 2.0),
                            draw(&mut rng, 0.05, 2.0),
                        ),
                        draw(&mut rng, -3.2, 3.2),
                    )),
                    1 => Shape::Cylinder(Cylinder::new(
                        p.xy(),
                        draw(&mut rng, 0.05, 1.0),
                        0.0,
                        draw(&mut rng, 0.5, 6.0),
                    )),
                    _ => Shape::Cuboid(Cuboid::wall(
                        p.xy(),
                        at(&mut rng).xy(),
                        draw(&mut rng, 0.05, 0.4),
                        draw(&mut rng, 0.5, 6.0),
                    )),
                });
            }
            let bodies: Vec<Body> = (0..draw(&mut rng, 1, 6))
                .map(|id| Body {
                    id,
                    shape: if id % 2 == 0 {
                        Shape::Sphere(Sphere::new(at(&mut rng), draw(&mut rng, 0.1, 0.6)))
                    } else {
                        let p = at(&mut rng);
                        Shape::Cylinder(Cylinder::new(p.xy(), 0.3, p.z, p.z + 0.2))
                    },
                })
                .collect();
            let config = DepthCameraConfig {
                width: if scene_index % 3 == 0 {
                    176
                } else {
                    draw(&mut rng, 1, 120)
                },
                height: if scene_index % 3 == 0 {
                    144
                } else {
                    draw(&mut rng, 1, 100)
                },
                hfov_rad: draw(&mut rng, 0.2, 3.0),
                vfov_rad: draw(&mut rng, 0.2, 3.0),
                max_range_m: draw(&mut rng, 2.0, 15.0),
                mount: Isometry3::rotation(Vector3::new(0.0, draw(&mut rng, -0.5, 0.5), 0.0)),
                ..Default::default()
            };
            let (mut tiled, mut cloud) = camera(config.clone());
            let (mut untiled, mut expected) = camera(config);
            let scene = Scene::new(&obstacles, &bodies).ignoring(0);
            for _ in 0..6 {
                let pose = Isometry3::from_parts(
                    at(&mut rng).coords.into(),
                    UnitQuaternion::from_euler_angles(
                        draw(&mut rng, -0.6, 0.6),
                        draw(&mut rng, -0.6, 0.6),
                        draw(&mut rng, -3.2, 3.2),
                    ),
                );
                let valid = tiled.sample(0, &pose, &scene, &mut cloud);
                let expected_valid = untiled_sample(&mut untiled, &pose, &scene, &mut expected);
                assert_eq!(valid, expected_valid, "scene {scene_index}");
                for (i, (a, b)) in cloud.iter().zip(&expected).enumerate() {
                    let bits = |p: &Point| [p.x, p.y, p.z, p.intensity].map(f32::to_bits);
                    assert_eq!(bits(a), bits(b), "scene {scene_index}, pixel {i}");
                }
                let tried = tiled.tiles.shapes.len();
                culled_some |= tried < tiled.tiles.ends.len() * scene.shapes().count();
                frames += usize::from(valid > 0 && valid < cloud.len());
            }
        }
        assert!(
            frames > 50 && culled_some,
            "{frames} frames with hits and misses"
        );
    }
}
