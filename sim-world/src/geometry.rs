//! Obstacle primitives with exact ray casting and signed distances.
//!
//! The shapes are the obstacles of the papers' labs: boxes and walls (the pedestals and
//! barriers of uav-ugv-leader-follower §4), vertical cylinders (the tree trunks of
//! lidar-tree-avoidance-sdnlc §4.2, modelled there as circles of radius `r_obs`),
//! spheres (vehicle bounding volumes) and the ground plane z = 0.
//!
//! All shapes are closed solids in the world frame (z up). A ray whose origin is inside
//! or on the surface of a solid hits it at distance 0 with normal `-dir`: a sensor
//! buried in an obstacle is blind, it does not see the obstacle's far side. Every
//! function here is allocation-free; [`Scene::cast`] costs one pass over its slices.

use nalgebra::{Point2, Point3, Unit, Vector2, Vector3};

/// A half-line `origin + t·dir`, `t ≥ 0`, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start point (m).
    pub origin: Point3<f64>,
    /// Unit direction.
    pub dir: Unit<Vector3<f64>>,
}

impl Ray {
    /// A ray from `origin` along the unit direction `dir`.
    pub fn new(origin: Point3<f64>, dir: Unit<Vector3<f64>>) -> Self {
        Self { origin, dir }
    }

    /// The point at distance `t` along the ray.
    pub fn at(&self, t: f64) -> Point3<f64> {
        self.origin + self.dir.into_inner() * t
    }
}

/// Where a ray meets a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray (m), in `[0, max_range]`.
    pub distance: f64,
    /// Outward unit surface normal at the hit; `-dir` when the ray starts inside.
    pub normal: Unit<Vector3<f64>>,
}

impl Hit {
    fn inside(ray: &Ray) -> Self {
        Self {
            distance: 0.0,
            normal: -ray.dir,
        }
    }
}

/// The surface point nearest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Signed distance (m): positive outside, negative inside, 0 on the surface.
    pub distance: f64,
    /// Nearest point on the surface.
    pub point: Point3<f64>,
    /// Outward unit normal of the surface at `point`.
    pub normal: Unit<Vector3<f64>>,
}

/// Overlap of a sphere (a vehicle's bounding volume) with a shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Penetration depth (m), > 0.
    pub depth: f64,
    /// Unit normal pointing from the shape towards the sphere's centre.
    pub normal: Unit<Vector3<f64>>,
    /// Nearest point of the shape's surface to the sphere's centre.
    pub point: Point3<f64>,
}

/// A sphere, e.g. a vehicle's bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre (m).
    pub center: Point3<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
}

/// A box with vertical z axis, rotated by `yaw` about its centre (yaw 0: axis-aligned).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    center: Point3<f64>,
    half_extents: Vector3<f64>,
    yaw: f64,
    cos: f64,
    sin: f64,
    /// Radius of the sphere through its corners, for the ray pre-test.
    bound_radius: f64,
}

/// A vertical cylinder (a tree trunk, a post) between heights `z_min` and `z_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Axis position in the x-y plane (m).
    pub axis: Point2<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// Bottom cap height (m).
    pub z_min: f64,
    /// Top cap height (m), > `z_min`.
    pub z_max: f64,
}

/// An obstacle primitive. Walls are [`Cuboid::wall`]s; the ground is the half-space z ≤ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned or yawed box.
    Cuboid(Cuboid),
    /// Vertical cylinder.
    Cylinder(Cylinder),
    /// Sphere.
    Sphere(Sphere),
    /// Ground plane z = 0 (solid below).
    Ground,
}

/// Smallest root pair of `a t² + 2 b t + c = 0` (`a > 0`), computed without cancellation.
fn quadratic_roots(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (r0, r1) = (q / a, c / q);
    Some(if r0 <= r1 { (r0, r1) } else { (r1, r0) })
}

/// Entry and exit parameters of the slab `lo ≤ o + t d ≤ hi`; `None` if parallel and outside.
fn slab(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d == 0.0 {
        return (lo <= o && o <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    Some(if a <= b { (a, b) } else { (b, a) })
}

impl Sphere {
    /// A sphere of `radius` about `center`.
    pub fn new(center: Point3<f64>, radius: f64) -> Self {
        Self { center, radius }
    }

    /// Whether `ray` can meet anything inside this sphere within `max_range`:
    /// false only when it certainly cannot (the cheap rejection before an exact
    /// test; a ray starting inside always may). Margins keep a grazing ray.
    fn may_hit(&self, ray: &Ray, max_range: f64) -> bool {
        let to_centre = self.center - ray.origin;
        let radius = self.radius * (1.0 + 1e-9) + 1e-9;
        let (distance_sq, radius_sq) = (to_centre.norm_squared(), radius * radius);
        if distance_sq <= radius_sq {
            return true;
        }
        let along = to_centre.dot(&ray.dir);
        let miss_sq = distance_sq - along * along;
        along > 0.0 && miss_sq <= radius_sq && along - (radius_sq - miss_sq).sqrt() <= max_range
    }

    /// Nearest hit of `ray` within `max_range`.
    pub fn ray_hit(&self, ray: &Ray, max_range: f64) -> Option<Hit> {
        let o = ray.origin - self.center;
        let c = o.norm_squared() - self.radius * self.radius;
        if c <= 0.0 {
            return Some(Hit::inside(ray));
        }
        let b = o.dot(&ray.dir);
        if b >= 0.0 {
            return None;
        }
        let (t, _) = quadratic_roots(1.0, b, c)?;
        (t <= max_range).then(|| Hit {
            distance: t,
            normal: Unit::new_normalize(ray.at(t) - self.center),
        })
    }

    /// Signed distance and nearest surface point to `p`.
    pub fn proximity(&self, p: &Point3<f64>) -> Proximity {
        let v = p - self.center;
        let n = v.norm();
        let normal = if n > 0.0 {
            Unit::new_unchecked(v / n)
        } else {
            Vector3::z_axis()
        };
        Proximity {
            distance: n - self.radius,
            point: self.center + normal.into_inner() * self.radius,
            normal,
        }
    }
}

impl Cuboid {
    /// The sphere through its corners.
    fn bounding_sphere(&self) -> Sphere {
        Sphere::new(self.center, self.bound_radius)
    }

    /// A box of `half_extents` about `center`, rotated by `yaw` (rad, CCW about +z).
    pub fn new(center: Point3<f64>, half_extents: Vector3<f64>, yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        Self {
            center,
            half_extents,
            yaw,
            cos,
            sin,
            bound_radius: half_extents.norm(),
        }
    }

    /// The axis-aligned box spanning the corners `min` and `max`.
    pub fn aabb(min: Point3<f64>, max: Point3<f64>) -> Self {
        Self::new(nalgebra::center(&min, &max), (max - min) / 2.0, 0.0)
    }

    /// A wall: the box of `thickness` centred on the segment `a`→`b`, from z = 0 to `height`.
    pub fn wall(a: Point2<f64>, b: Point2<f64>, thickness: f64, height: f64) -> Self {
        let d = b - a;
        let mid = nalgebra::center(&a, &b);
        Self::new(
            Point3::new(mid.x, mid.y, height / 2.0),
            Vector3::new(d.norm() / 2.0, thickness / 2.0, height / 2.0),
            d.y.atan2(d.x),
        )
    }

    /// Centre (m).
    pub fn center(&self) -> Point3<f64> {
        self.center
    }

    /// Half extents along the box's own axes (m).
    pub fn half_extents(&self) -> Vector3<f64> {
        self.half_extents
    }

    /// Yaw (rad).
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// `yaw().sin_cos()`, computed once at construction (the contact tests need it
    /// every physics step).
    pub fn yaw_sin_cos(&self) -> (f64, f64) {
        (self.sin, self.cos)
    }

    fn vec_to_local(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.cos * v.x + self.sin * v.y,
            -self.sin * v.x + self.cos * v.y,
            v.z,
        )
    }

    fn vec_to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
            v.z,
        )
    }

    /// Nearest hit of `ray` within `max_range` (slab method in the box frame).
    pub fn ray_hit(&self, ray: &Ray, max_range: f64) -> Option<Hit> {
        let o = self.vec_to_local(&(ray.origin - self.center));
        let d = self.vec_to_local(&ray.dir);
        let h = self.half_extents;
        let (mut t_enter, mut t_exit, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
        for i in 0..3 {
            let (t0, t1) = slab(o[i], d[i], -h[i], h[i])?;
            if t0 > t_enter {
                t_enter = t0;
                axis = i;
            }
            t_exit = t_exit.min(t1);
        }
        if t_enter > t_exit || t_exit < 0.0 {
            return None;
        }
        if t_enter < 0.0 {
            return Some(Hit::inside(ray));
        }
        if t_enter > max_range {
            return None;
        }
        let mut n = Vector3::zeros();
        n[axis] = -d[axis].signum();
        Some(Hit {
            distance: t_enter,
            normal: Unit::new_unchecked(self.vec_to_world(&n)),
        })
    }

    /// Signed distance and nearest surface point to `p`.
    pub fn proximity(&self, p: &Point3<f64>) -> Proximity {
        let q = self.vec_to_local(&(p - self.center));
        let h = self.half_extents;
        let clamped = q.zip_map(&h, |qi, hi| qi.clamp(-hi, hi));
        let diff = q - clamped;
        let (distance, local_point, local_normal) = if diff != Vector3::zeros() {
            let d = diff.norm();
            (d, clamped, diff / d)
        } else {
            // Inside or on the surface: the nearest face is the one with the smallest gap.
            let gaps = h - q.abs();
            let axis = gaps.imin();
            let sign = if q[axis] >= 0.0 { 1.0 } else { -1.0 };
            let mut point = q;
            point[axis] = sign * h[axis];
            let mut n = Vector3::zeros();
            n[axis] = sign;
            (-gaps[axis], point, n)
        };
        Proximity {
            distance,
            point: self.center + self.vec_to_world(&local_point),
            normal: Unit::new_unchecked(self.vec_to_world(&local_normal)),
        }
    }
}

impl Cylinder {
    /// The smallest sphere about its centre that holds it.
    fn bounding_sphere(&self) -> Sphere {
        let half_height = (self.z_max - self.z_min) / 2.0;
        Sphere::new(
            Point3::new(self.axis.x, self.axis.y, self.z_min + half_height),
            (self.radius * self.radius + half_height * half_height).sqrt(),
        )
    }

    /// A vertical cylinder about `axis` with `radius`, from `z_min` to `z_max`.
    pub fn new(axis: Point2<f64>, radius: f64, z_min: f64, z_max: f64) -> Self {
        Self {
            axis,
            radius,
            z_min,
            z_max,
        }
    }

    /// Nearest hit of `ray` within `max_range`: side quadratic intersected with the cap slab.
    pub fn ray_hit(&self, ray: &Ray, max_range: f64) -> Option<Hit> {
        let o = Vector2::new(ray.origin.x - self.axis.x, ray.origin.y - self.axis.y);
        let d = Vector2::new(ray.dir.x, ray.dir.y);
        let a = d.norm_squared();
        let c = o.norm_squared() - self.radius * self.radius;
        let (s0, s1) = if a == 0.0 {
            if c > 0.0 {
                return None;
            }
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            quadratic_roots(a, o.dot(&d), c)?
        };
        let (z0, z1) = slab(ray.origin.z, ray.dir.z, self.z_min, self.z_max)?;
        let (t_enter, t_exit) = (s0.max(z0), s1.min(z1));
        if t_enter > t_exit || t_exit < 0.0 {
            return None;
        }
        if t_enter < 0.0 {
            return Some(Hit::inside(ray));
        }
        if t_enter > max_range {
            return None;
        }
        let normal = if s0 >= z0 {
            let p = ray.at(t_enter);
            Unit::new_normalize(Vector3::new(p.x - self.axis.x, p.y - self.axis.y, 0.0))
        } else if ray.dir.z > 0.0 {
            -Vector3::z_axis()
        } else {
            Vector3::z_axis()
        };
        Some(Hit {
            distance: t_enter,
            normal,
        })
    }

    /// Signed distance and nearest surface point to `p`.
    pub fn proximity(&self, p: &Point3<f64>) -> Proximity {
        let radial = Vector2::new(p.x - self.axis.x, p.y - self.axis.y);
        let rho = radial.norm();
        let u = if rho > 0.0 {
            radial / rho
        } else {
            Vector2::x()
        };
        let inside = rho <= self.radius && self.z_min <= p.z && p.z <= self.z_max;
        if inside {
            let side = self.radius - rho;
            let bottom = p.z - self.z_min;
            let top = self.z_max - p.z;
            let (gap, point, normal) = if side <= bottom && side <= top {
                let q = self.axis + u * self.radius;
                (
                    side,
                    Point3::new(q.x, q.y, p.z),
                    Vector3::new(u.x, u.y, 0.0),
                )
            } else if bottom <= top {
                (bottom, Point3::new(p.x, p.y, self.z_min), -Vector3::z())
            } else {
                (top, Point3::new(p.x, p.y, self.z_max), Vector3::z())
            };
            return Proximity {
                distance: -gap,
                point,
                normal: Unit::new_unchecked(normal),
            };
        }
        let q = self.axis + u * rho.min(self.radius);
        let point = Point3::new(q.x, q.y, p.z.clamp(self.z_min, self.z_max));
        let diff = p - point;
        let distance = diff.norm();
        Proximity {
            distance,
            point,
            normal: Unit::new_unchecked(diff / distance),
        }
    }
}

impl Shape {
    /// A sphere holding the solid, within which every hit [`Shape::ray_hit`] reports
    /// lies (the one its pre-test uses); `None` for the unbounded ground.
    pub fn bounding_sphere(&self) -> Option<Sphere> {
        match self {
            Shape::Cuboid(b) => Some(b.bounding_sphere()),
            Shape::Cylinder(c) => Some(c.bounding_sphere()),
            Shape::Sphere(s) => Some(*s),
            Shape::Ground => None,
        }
    }

    /// The corners of a box holding the solid, within which every hit lies (a box's
    /// own, a cylinder's upright bounding box); `None` for spheres and the ground.
    pub fn box_corners(&self) -> Option<[Point3<f64>; 8]> {
        let (center, half, (sin, cos)) = match self {
            Shape::Cuboid(b) => (b.center, b.half_extents, (b.sin, b.cos)),
            Shape::Cylinder(c) => {
                let half_height = (c.z_max - c.z_min) / 2.0;
                let center = Point3::new(c.axis.x, c.axis.y, c.z_min + half_height);
                (
                    center,
                    Vector3::new(c.radius, c.radius, half_height),
                    (0.0, 1.0),
                )
            }
            Shape::Sphere(_) | Shape::Ground => return None,
        };
        Some(std::array::from_fn(|i| {
            let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            let (x, y) = (sign(1) * half.x, sign(2) * half.y);
            center + Vector3::new(cos * x - sin * y, sin * x + cos * y, sign(4) * half.z)
        }))
    }

    /// Nearest hit of `ray` within `max_range`, or `None`.
    pub fn ray_hit(&self, ray: &Ray, max_range: f64) -> Option<Hit> {
        match self {
            Shape::Cuboid(b) => b
                .bounding_sphere()
                .may_hit(ray, max_range)
                .then(|| b.ray_hit(ray, max_range))
                .flatten(),
            Shape::Cylinder(c) => c
                .bounding_sphere()
                .may_hit(ray, max_range)
                .then(|| c.ray_hit(ray, max_range))
                .flatten(),
            Shape::Sphere(s) => s.ray_hit(ray, max_range),
            Shape::Ground => {
                if ray.origin.z <= 0.0 {
                    return Some(Hit::inside(ray));
                }
                if ray.dir.z >= 0.0 {
                    return None;
                }
                let t = ray.origin.z / -ray.dir.z;
                (t <= max_range).then_some(Hit {
                    distance: t,
                    normal: Vector3::z_axis(),
                })
            }
        }
    }

    /// Signed distance (negative inside), nearest surface point and its outward normal.
    pub fn proximity(&self, p: &Point3<f64>) -> Proximity {
        match self {
            Shape::Cuboid(b) => b.proximity(p),
            Shape::Cylinder(c) => c.proximity(p),
            Shape::Sphere(s) => s.proximity(p),
            Shape::Ground => Proximity {
                distance: p.z,
                point: Point3::new(p.x, p.y, 0.0),
                normal: Vector3::z_axis(),
            },
        }
    }

    /// Contact with a sphere (a vehicle's bounding sphere), if they overlap.
    pub fn sphere_contact(&self, sphere: &Sphere) -> Option<Contact> {
        let prox = self.proximity(&sphere.center);
        (prox.distance < sphere.radius).then_some(Contact {
            depth: sphere.radius - prox.distance,
            normal: prox.normal,
            point: prox.point,
        })
    }
}

/// A vehicle's collision volume in a [`Scene`], identified by the World's vehicle id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// The World's id of the vehicle.
    pub id: u32,
    /// Its volume at the current instant (usually a bounding [`Sphere`]).
    pub shape: Shape,
}

/// What a scene ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The obstacle at this index of [`Scene`]'s obstacle slice.
    Obstacle(usize),
    /// The vehicle with this id.
    Body(u32),
}

/// The nearest hit of a scene ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneHit {
    /// Distance and normal.
    pub hit: Hit,
    /// What was hit.
    pub target: Target,
}

/// A borrowed view of the world's solids for one sensor sample: static obstacles and the
/// vehicles' volumes, optionally ignoring the sensing vehicle's own body.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    obstacles: &'a [Shape],
    bodies: &'a [Body],
    ignore: Option<u32>,
}

impl<'a> Scene<'a> {
    /// A scene of `obstacles` and vehicle `bodies`.
    pub fn new(obstacles: &'a [Shape], bodies: &'a [Body]) -> Self {
        Self {
            obstacles,
            bodies,
            ignore: None,
        }
    }

    /// The same scene without the body `id` (the vehicle carrying the sensor).
    pub fn ignoring(self, id: u32) -> Self {
        Self {
            ignore: Some(id),
            ..self
        }
    }

    /// The shapes [`Scene::cast`] tries, in its order: the obstacles, then the bodies
    /// not ignored.
    pub fn shapes(&self) -> impl Iterator<Item = (&'a Shape, Target)> + use<'a> {
        let ignore = self.ignore;
        let obstacles = self.obstacles.iter().enumerate();
        let bodies = self.bodies.iter().filter(move |b| Some(b.id) != ignore);
        obstacles
            .map(|(i, shape)| (shape, Target::Obstacle(i)))
            .chain(bodies.map(|body| (&body.shape, Target::Body(body.id))))
    }

    /// Nearest hit of `ray` within `max_range` over all obstacles and bodies; on equal
    /// distances the first in slice order (obstacles before bodies) wins.
    pub fn cast(&self, ray: &Ray, max_range: f64) -> Option<SceneHit> {
        cast_among(self.shapes(), ray, max_range)
    }
}

/// Nearest hit of `ray` within `max_range` over `shapes`, tried in order; on equal
/// distances the first wins. Leaving out shapes that `ray` cannot hit within
/// `max_range` gives the same result, since a shape without a hit changes nothing.
pub fn cast_among<'s>(
    shapes: impl IntoIterator<Item = (&'s Shape, Target)>,
    ray: &Ray,
    max_range: f64,
) -> Option<SceneHit> {
    let mut best: Option<SceneHit> = None;
    let mut range = max_range;
    for (shape, target) in shapes {
        if let Some(hit) = shape.ray_hit(ray, range)
            && best.is_none_or(|b| hit.distance < b.hit.distance)
        {
            range = hit.distance;
            best = Some(SceneHit { hit, target });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounding_sphere_rejection_never_drops_a_hit() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut uniform = |lo: f64, hi: f64| Uniform::new(lo, hi).unwrap().sample(&mut rng);
        let shapes = [
            Shape::Cuboid(Cuboid::new(
                Point3::new(1.0, -0.5, 0.6),
                Vector3::new(0.2, 4.0, 0.6),
                0.4,
            )),
            Shape::Cylinder(Cylinder::new(Point2::new(-1.0, 1.0), 0.3, 0.0, 3.0)),
        ];
        let (mut hits, mut rejected) = (0, 0);
        for _ in 0..20_000 {
            let origin = Point3::new(uniform(-4.0, 4.0), uniform(-4.0, 4.0), uniform(0.0, 3.0));
            let towards = Vector3::new(uniform(-1.5, 1.5), uniform(-1.5, 1.5), uniform(0.0, 1.5));
            let r = Ray::new(origin, Unit::new_normalize(towards - origin.coords * 0.3));
            let range = uniform(0.5, 10.0);
            for shape in &shapes {
                let exact = match shape {
                    Shape::Cuboid(b) => b.ray_hit(&r, range),
                    Shape::Cylinder(c) => c.ray_hit(&r, range),
                    _ => unreachable!("only solids here"),
                };
                assert_eq!(shape.ray_hit(&r, range), exact, "{r:?} within {range}");
                hits += usize::from(exact.is_some());
                rejected += usize::from(exact.is_none());
            }
        }
        assert!(
            hits > 1000 && rejected > 1000,
            "{hits} hits, {rejected} misses"
        );
    }

    const EPS: f64 = 1e-9;

    fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
        Ray::new(Point3::from(o), Unit::new_normalize(Vector3::from(d)))
    }

    fn assert_hit(hit: Option<Hit>, distance: f64, normal: [f64; 3]) {
        let hit = hit.expect("expected a hit");
        assert!(
            (hit.distance - distance).abs() < EPS,
            "distance {} != {distance}",
            hit.distance
        );
        assert!(
            (hit.normal.into_inner() - Vector3::from(normal)).norm() < EPS,
            "normal {:?} != {normal:?}",
            hit.normal
        );
    }

    #[test]
    fn a_ray_hits_an_axis_aligned_box_on_the_facing_side() {
        let b = Shape::Cuboid(Cuboid::aabb(
            Point3::new(2.0, -1.0, 0.0),
            Point3::new(3.0, 1.0, 2.0),
        ));
        assert_hit(
            b.ray_hit(&ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), 10.0),
            2.0,
            [-1.0, 0.0, 0.0],
        );
        assert_hit(
            b.ray_hit(&ray([2.5, 0.0, 5.0], [0.0, 0.0, -1.0]), 10.0),
            3.0,
            [0.0, 0.0, 1.0],
        );
        assert_hit(
            b.ray_hit(&ray([2.5, 4.0, 1.0], [0.0, -1.0, 0.0]), 10.0),
            3.0,
            [0.0, 1.0, 0.0],
        );
    }

    #[test]
    fn a_ray_hits_a_yawed_box_at_the_exact_rotated_face() {
        // Unit cube yawed 45°: its corner points at -x, at distance √2/2 from the centre.
        let b = Shape::Cuboid(Cuboid::new(
            Point3::new(5.0, 0.0, 0.0),
            Vector3::new(0.5, 0.5, 0.5),
            std::f64::consts::FRAC_PI_4,
        ));
        let h = b
            .ray_hit(&ray([0.0, 0.1, 0.0], [1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        // It enters through the face y' = +0.5 of the box frame, at x = 5 - √2/2 + 0.1.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((h.distance - (5.0 - s + 0.1)).abs() < EPS);
        assert!((h.normal.into_inner() - Vector3::new(-s, s, 0.0)).norm() < EPS);
    }

    #[test]
    fn a_wall_spans_its_segment_with_its_thickness_and_height() {
        let w = Shape::Cuboid(Cuboid::wall(
            Point2::new(3.0, -2.0),
            Point2::new(3.0, 2.0),
            0.1,
            2.5,
        ));
        assert_hit(
            w.ray_hit(&ray([0.0, 1.9, 1.0], [1.0, 0.0, 0.0]), 10.0),
            2.95,
            [-1.0, 0.0, 0.0],
        );
        assert_hit(
            w.ray_hit(&ray([6.0, 0.0, 1.0], [-1.0, 0.0, 0.0]), 10.0),
            2.95,
            [1.0, 0.0, 0.0],
        );
        assert!(
            w.ray_hit(&ray([0.0, 2.1, 1.0], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
        assert!(
            w.ray_hit(&ray([0.0, 0.0, 2.6], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn a_ray_hits_a_cylinder_side_with_a_radial_normal() {
        let c = Shape::Cylinder(Cylinder::new(Point2::new(4.0, 0.0), 0.5, 0.0, 3.0));
        assert_hit(
            c.ray_hit(&ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]), 10.0),
            3.5,
            [-1.0, 0.0, 0.0],
        );
        // Off-centre by y = 0.3: x = 4 - 0.4, normal (-0.8, 0.6).
        assert_hit(
            c.ray_hit(&ray([0.0, 0.3, 1.0], [1.0, 0.0, 0.0]), 10.0),
            3.6,
            [-0.8, 0.6, 0.0],
        );
    }

    #[test]
    fn a_ray_hits_a_cylinder_cap_from_above_and_below() {
        let c = Shape::Cylinder(Cylinder::new(Point2::new(0.0, 0.0), 1.0, 1.0, 3.0));
        assert_hit(
            c.ray_hit(&ray([0.2, 0.0, 10.0], [0.0, 0.0, -1.0]), 20.0),
            7.0,
            [0.0, 0.0, 1.0],
        );
        assert_hit(
            c.ray_hit(&ray([0.2, 0.0, 0.0], [0.0, 0.0, 1.0]), 20.0),
            1.0,
            [0.0, 0.0, -1.0],
        );
        // A slanted ray entering through the top cap: from (0, 0, 4) towards (0.5, 0, 3).
        let r = ray([0.0, 0.0, 4.0], [0.5, 0.0, -1.0]);
        assert_hit(c.ray_hit(&r, 20.0), 1.25_f64.sqrt(), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn a_ray_passing_above_a_cylinder_or_beside_it_misses() {
        let c = Shape::Cylinder(Cylinder::new(Point2::new(4.0, 0.0), 0.5, 0.0, 3.0));
        assert!(
            c.ray_hit(&ray([0.0, 0.0, 3.1], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
        assert!(
            c.ray_hit(&ray([0.0, 0.6, 1.0], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
        assert!(
            c.ray_hit(&ray([0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
        assert!(
            c.ray_hit(&ray([4.0, 2.0, 5.0], [0.0, 0.0, -1.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn a_ray_hits_a_sphere_at_the_near_intersection() {
        let s = Shape::Sphere(Sphere::new(Point3::new(0.0, 0.0, 5.0), 1.0));
        assert_hit(
            s.ray_hit(&ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), 10.0),
            4.0,
            [0.0, 0.0, -1.0],
        );
        // Offset by 0.6: chord point at z = 5 - 0.8, normal (0.6, 0, -0.8).
        assert_hit(
            s.ray_hit(&ray([0.6, 0.0, 0.0], [0.0, 0.0, 1.0]), 10.0),
            4.2,
            [0.6, 0.0, -0.8],
        );
        assert!(
            s.ray_hit(&ray([1.1, 0.0, 0.0], [0.0, 0.0, 1.0]), 10.0)
                .is_none()
        );
        assert!(
            s.ray_hit(&ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn a_ray_hits_the_ground_at_height_over_sine_of_depression() {
        let r = ray([0.0, 0.0, 2.0], [1.0, 0.0, -1.0]);
        assert_hit(
            Shape::Ground.ray_hit(&r, 10.0),
            2.0 * 2f64.sqrt(),
            [0.0, 0.0, 1.0],
        );
        assert!(
            Shape::Ground
                .ray_hit(&ray([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn hits_beyond_max_range_are_misses() {
        let r = ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        let shapes = [
            Shape::Cuboid(Cuboid::aabb(
                Point3::new(5.0, -1.0, 0.0),
                Point3::new(6.0, 1.0, 2.0),
            )),
            Shape::Cylinder(Cylinder::new(Point2::new(5.5, 0.0), 0.5, 0.0, 2.0)),
            Shape::Sphere(Sphere::new(Point3::new(5.5, 0.0, 1.0), 0.5)),
        ];
        for s in &shapes {
            assert!(s.ray_hit(&r, 4.99).is_none(), "{s:?}");
            assert_hit(s.ray_hit(&r, 5.0), 5.0, [-1.0, 0.0, 0.0]);
        }
        assert!(
            Shape::Ground
                .ray_hit(&ray([0.0, 0.0, 3.0], [0.0, 0.0, -1.0]), 2.9)
                .is_none()
        );
    }

    #[test]
    fn a_ray_starting_inside_any_solid_hits_at_zero_facing_back() {
        let inside = [
            (
                Shape::Cuboid(Cuboid::aabb(
                    Point3::new(-1.0, -1.0, 0.0),
                    Point3::new(1.0, 1.0, 2.0),
                )),
                [0.0, 0.0, 1.0],
            ),
            (
                Shape::Cylinder(Cylinder::new(Point2::new(0.0, 0.0), 1.0, 0.0, 2.0)),
                [0.5, 0.0, 1.0],
            ),
            (
                Shape::Sphere(Sphere::new(Point3::new(0.0, 0.0, 1.0), 1.0)),
                [0.0, 0.3, 1.2],
            ),
            (Shape::Ground, [0.0, 0.0, -0.1]),
        ];
        for (shape, origin) in inside {
            assert_hit(
                shape.ray_hit(&ray(origin, [0.0, 1.0, 0.0]), 10.0),
                0.0,
                [0.0, -1.0, 0.0],
            );
        }
    }

    #[test]
    fn the_scene_returns_the_nearest_of_many_and_what_it_was() {
        let obstacles = [
            Shape::Ground,
            Shape::Cylinder(Cylinder::new(Point2::new(8.0, 0.0), 0.3, 0.0, 5.0)),
            Shape::Cuboid(Cuboid::aabb(
                Point3::new(6.0, -1.0, 0.0),
                Point3::new(7.0, 1.0, 3.0),
            )),
        ];
        let bodies = [
            Body {
                id: 7,
                shape: Shape::Sphere(Sphere::new(Point3::new(0.0, 0.0, 1.0), 0.2)),
            },
            Body {
                id: 3,
                shape: Shape::Sphere(Sphere::new(Point3::new(4.0, 0.0, 1.0), 0.25)),
            },
        ];
        let r = ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        let scene = Scene::new(&obstacles, &bodies).ignoring(7);
        let hit = scene.cast(&r, 40.0).unwrap();
        assert_eq!(hit.target, Target::Body(3));
        assert!((hit.hit.distance - 3.75).abs() < EPS);

        let no_bodies = Scene::new(&obstacles, &[]);
        let hit = no_bodies.cast(&r, 40.0).unwrap();
        assert_eq!(hit.target, Target::Obstacle(2));
        assert!((hit.hit.distance - 6.0).abs() < EPS);

        // Without ignoring the carrier, its own sphere blinds the ray at distance 0.
        let blind = Scene::new(&obstacles, &bodies).cast(&r, 40.0).unwrap();
        assert_eq!(blind.target, Target::Body(7));
        assert_eq!(blind.hit.distance, 0.0);

        let down = ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]);
        assert_eq!(
            no_bodies.cast(&down, 40.0).unwrap().target,
            Target::Obstacle(0)
        );
        assert!(
            no_bodies
                .cast(&ray([0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]), 40.0)
                .is_none()
        );
        assert!(no_bodies.cast(&r, 5.9).is_none());
    }

    #[test]
    fn box_proximity_is_signed_with_the_nearest_face_inside() {
        let b = Shape::Cuboid(Cuboid::new(
            Point3::new(1.0, 1.0, 1.0),
            Vector3::new(1.0, 0.5, 1.0),
            std::f64::consts::FRAC_PI_2,
        ));
        // Yawed 90°: the local x half-extent 1.0 lies along world y.
        let out = b.proximity(&Point3::new(1.0, 3.0, 1.0));
        assert!((out.distance - 1.0).abs() < EPS);
        assert!((out.point - Point3::new(1.0, 2.0, 1.0)).norm() < EPS);
        assert!((out.normal.into_inner() - Vector3::y()).norm() < EPS);
        let inside = b.proximity(&Point3::new(1.3, 1.0, 1.0));
        assert!((inside.distance + 0.2).abs() < EPS);
        assert!((inside.point - Point3::new(1.5, 1.0, 1.0)).norm() < EPS);
        assert!((inside.normal.into_inner() - Vector3::x()).norm() < EPS);
        // Nearest to an edge: diagonal distance.
        let edge = b.proximity(&Point3::new(2.5, 3.0, 1.0));
        assert!((edge.distance - 2f64.sqrt()).abs() < EPS);
    }

    #[test]
    fn cylinder_proximity_handles_side_cap_and_rim() {
        let c = Shape::Cylinder(Cylinder::new(Point2::new(0.0, 0.0), 1.0, 0.0, 2.0));
        let side = c.proximity(&Point3::new(0.0, 3.0, 1.0));
        assert!((side.distance - 2.0).abs() < EPS);
        assert!((side.normal.into_inner() - Vector3::y()).norm() < EPS);
        let top = c.proximity(&Point3::new(0.2, 0.0, 2.5));
        assert!((top.distance - 0.5).abs() < EPS);
        assert!((top.point - Point3::new(0.2, 0.0, 2.0)).norm() < EPS);
        let rim = c.proximity(&Point3::new(4.0, 0.0, 6.0));
        assert!((rim.distance - 5.0).abs() < EPS);
        assert!((rim.normal.into_inner() - Vector3::new(0.6, 0.0, 0.8)).norm() < EPS);
        let inside = c.proximity(&Point3::new(0.0, 0.0, 1.9));
        assert!((inside.distance + 0.1).abs() < EPS);
        assert!((inside.normal.into_inner() - Vector3::z()).norm() < EPS);
        let near_side = c.proximity(&Point3::new(0.0, -0.8, 1.0));
        assert!((near_side.distance + 0.2).abs() < EPS);
        assert!((near_side.normal.into_inner() + Vector3::y()).norm() < EPS);
    }

    #[test]
    fn a_vehicle_sphere_touching_an_obstacle_reports_depth_and_normal() {
        let wall = Shape::Cuboid(Cuboid::wall(
            Point2::new(0.0, -5.0),
            Point2::new(0.0, 5.0),
            0.2,
            2.0,
        ));
        let drone = Sphere::new(Point3::new(0.35, 1.0, 1.0), 0.3);
        let c = wall.sphere_contact(&drone).unwrap();
        assert!((c.depth - 0.05).abs() < EPS);
        assert!((c.normal.into_inner() - Vector3::x()).norm() < EPS);
        assert!((c.point - Point3::new(0.1, 1.0, 1.0)).norm() < EPS);
        assert!(
            wall.sphere_contact(&Sphere::new(Point3::new(0.41, 1.0, 1.0), 0.3))
                .is_none()
        );
        let landed = Shape::Ground.sphere_contact(&Sphere::new(Point3::new(0.0, 0.0, 0.1), 0.15));
        assert!((landed.unwrap().depth - 0.05).abs() < EPS);
        let other = Shape::Sphere(Sphere::new(Point3::new(1.0, 0.0, 0.0), 0.5));
        let c = other
            .sphere_contact(&Sphere::new(Point3::new(1.0, 0.9, 0.0), 0.5))
            .unwrap();
        assert!((c.depth - 0.1).abs() < EPS);
        assert!((c.normal.into_inner() - Vector3::y()).norm() < EPS);
    }
}
