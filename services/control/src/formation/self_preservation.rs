//! The self-preservation system of quadral-fuzzy-formation §III-C: a drone
//! detours when a neighbour comes into its security cube, sliding away from
//! it in proportion to how likely its own motion is to carry it there.
//!
//! * **Security cube and possibility field** (Fig. 7.A). A cube of half-size
//!   [`SelfPreservationConfig::cube_half_size_m`], centred on the drone and
//!   turned with its heading (roll and pitch ignored), carries
//!   `points_per_edge²` points on each face (cell centres, no point shared by
//!   two faces). Each vector from the centre to a point `P` is a direction the
//!   drone can take; its δe, δa (eq. 2, Algorithm 1, relative to the heading)
//!   are fixed in the body frame and computed once, at construction.
//! * **Possibility** of a vector (Fig. 7.B): the algebraic sum of the fuzzy
//!   linear ([`self_preservation_linear`], with the drone's forward speed v_x)
//!   and angular ([`self_preservation_angular`], with its yaw rate ω_z)
//!   systems at the vector's δe, δa.
//! * **Interception area and repulsive force** (Fig. 9.A): the vectors whose
//!   segment from the centre to `P` meets a neighbour's sphere (radius
//!   [`SelfPreservationConfig::neighbour_radius_m`]); the force is their mean
//!   possibility. A neighbour meeting no vector is not in the cube.
//! * **Detour**: the cube is split into four quadrants by the bearing of the
//!   neighbour from the heading ([`Quadrant`]); the drone slides towards the
//!   opposite quadrant's diagonal (±45°, ±135°), "using the linear velocities
//!   on the x and y-axis, weighted by the repulsive force": each of v_x, v_y
//!   is `±detour_speed_mps · force`. Of several neighbours, the one with the
//!   highest force wins (the first one of equal forces).
//!
//! A force of 0 (no intercepted direction is possible for the current motion,
//! e.g. hovering without turning) is no detour: the drone keeps tracking.
//!
//! The field's possibilities are evaluated only for intercepted vectors; an
//! update does not allocate.

use crate::InputError;
use crate::formation::errors::goal_errors;
use crate::fuzzy::formation::{self_preservation_angular, self_preservation_linear};
use crate::fuzzy::{FuzzySystem, SNorm};
use crate::wavefront::{ParamError, positive};

/// The largest cube half-size [m]: its corners, at `√3·2.5 ≈ 4.3` m, stay
/// inside Table 3's δe universe `[0, 5]`, where some distance set fires.
pub const MAX_CUBE_HALF_SIZE_M: f64 = 2.5;

/// The parameters of [`SelfPreservation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfPreservationConfig {
    /// Half the edge of the security cube [m], in `(0, 2.5]`. Default 1 m:
    /// about two QDrone spans (0.4 m with propellers) of clearance between
    /// centres, and small enough for formations spaced 2 m or more (the paper
    /// gives no size). At this size every cube point is "close" (Table 3's
    /// δe set Close is 1 on `[0.5, 2.3]` m): δe weighs directions only in
    /// cubes above 1.33 m.
    pub cube_half_size_m: f64,
    /// Field points along each cube edge, `≥ 1` and fine enough that the
    /// spacing `2·cube_half_size_m / points_per_edge` is at most
    /// `neighbour_radius_m` (a neighbour on the cube then meets some vector).
    /// Default 10: 600 vectors, 0.2 m apart on the surface.
    pub points_per_edge: usize,
    /// Radius of a neighbour's sphere [m], > 0. Default 0.3 m: half a QDrone
    /// span (0.2 m) plus 0.1 m of margin.
    pub neighbour_radius_m: f64,
    /// Detour speed per body axis at force 1 [m/s], > 0. Default 1 m/s, the
    /// top of the v_x universe of §III-C.
    pub detour_speed_mps: f64,
    /// Smallest repulsive force that makes a detour, in `[0, 1]`. Default 0.25,
    /// between the VL and L sets: a drone that is not moving towards its
    /// neighbour is no threat to it. (With any force acting, a hovering
    /// drone's near-zero force holds it still in a detour of near-zero speed,
    /// and it never returns to tracking.)
    pub min_force: f64,
}

impl Default for SelfPreservationConfig {
    fn default() -> Self {
        Self {
            cube_half_size_m: 1.0,
            points_per_edge: 10,
            neighbour_radius_m: 0.3,
            detour_speed_mps: 1.0,
            min_force: 0.25,
        }
    }
}

impl SelfPreservationConfig {
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("cube_half_size_m", self.cube_half_size_m)?;
        if self.cube_half_size_m > MAX_CUBE_HALF_SIZE_M {
            return Err(ParamError::new(
                "cube_half_size_m",
                self.cube_half_size_m,
                "≤ 2.5",
            ));
        }
        positive("neighbour_radius_m", self.neighbour_radius_m)?;
        positive("detour_speed_mps", self.detour_speed_mps)?;
        if !(0.0..=1.0).contains(&self.min_force) {
            return Err(ParamError::new("min_force", self.min_force, "in [0, 1]"));
        }
        let spacing = 2.0 * self.cube_half_size_m / self.points_per_edge as f64;
        if self.points_per_edge == 0 || spacing > self.neighbour_radius_m {
            return Err(ParamError::new(
                "points_per_edge",
                self.points_per_edge as f64,
                "≥ 1 and ≥ 2·cube_half_size_m / neighbour_radius_m",
            ));
        }
        Ok(())
    }
}

/// A quarter of the cube by the bearing from the heading, counter-clockwise
/// positive (§III-C: 0–90°, 90–180°, −180–−90°, −90–0°). A bearing on a
/// border belongs to the quadrant counter-clockwise of it (0° is front-left,
/// 90° back-left, −90° front-right); 180° is back-left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quadrant {
    /// `[0°, 90°)`.
    FrontLeft,
    /// `[90°, 180°]`.
    BackLeft,
    /// `(−180°, −90°)`.
    BackRight,
    /// `[−90°, 0°)`.
    FrontRight,
}

impl Quadrant {
    /// The quadrant of a bearing [deg] in `(−180, 180]`.
    pub fn of_bearing_deg(bearing_deg: f64) -> Self {
        match bearing_deg {
            b if (0.0..90.0).contains(&b) => Self::FrontLeft,
            b if b >= 90.0 => Self::BackLeft,
            b if b < -90.0 => Self::BackRight,
            _ => Self::FrontRight,
        }
    }

    /// The direction of the detour away from a neighbour in this quadrant:
    /// the diagonal of the opposite quadrant [rad], e.g. −135° (back-right)
    /// for a neighbour front-left.
    pub fn detour_direction_rad(self) -> f64 {
        let degrees: f64 = match self {
            Self::FrontLeft => -135.0,
            Self::BackLeft => -45.0,
            Self::BackRight => 45.0,
            Self::FrontRight => 135.0,
        };
        degrees.to_radians()
    }
}

/// The detour chosen by [`SelfPreservation::assess`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detour {
    /// Index of the neighbour detoured from, into the `neighbours` given.
    pub neighbour: usize,
    /// Where that neighbour is.
    pub quadrant: Quadrant,
    /// The repulsive force, the mean possibility of the interception area,
    /// in `(0, 1]`.
    pub force: f64,
    /// `[v_x, v_y]` in the body frame (FLU) [m/s].
    pub velocity_body: [f64; 2],
}

/// One vector of the possibility field, in the body frame.
#[derive(Debug, Clone, Copy)]
struct FieldVector {
    point: [f64; 3],
    distance_m: f64,
    bearing_error_deg: f64,
}

/// The self-preservation system of one drone (§III-C).
#[derive(Debug, Clone)]
pub struct SelfPreservation {
    config: SelfPreservationConfig,
    field: Vec<FieldVector>,
    linear: FuzzySystem,
    angular: FuzzySystem,
}

impl SelfPreservation {
    pub fn new(config: SelfPreservationConfig) -> Result<Self, ParamError> {
        config.validate()?;
        let (h, n) = (config.cube_half_size_m, config.points_per_edge);
        let cell = |k: usize| -h + (k as f64 + 0.5) * 2.0 * h / n as f64;
        let mut field = Vec::with_capacity(6 * n * n);
        for axis in 0..3 {
            for side in [-h, h] {
                for i in 0..n {
                    for j in 0..n {
                        let mut point = [0.0; 3];
                        point[axis] = side;
                        point[(axis + 1) % 3] = cell(i);
                        point[(axis + 2) % 3] = cell(j);
                        let errors = goal_errors([0.0; 3], 0.0, point);
                        field.push(FieldVector {
                            point,
                            distance_m: errors.distance_m,
                            bearing_error_deg: errors.bearing_error_deg,
                        });
                    }
                }
            }
        }
        Ok(Self {
            config,
            field,
            linear: self_preservation_linear(),
            angular: self_preservation_angular(),
        })
    }

    pub fn config(&self) -> &SelfPreservationConfig {
        &self.config
    }

    /// The detour from the neighbour with the highest repulsive force, if any
    /// neighbour is in the security cube with a force > 0.
    ///
    /// `own_velocity` is the drone's `(v_x [m/s] forward, ω_z [rad/s]
    /// counter-clockwise)`, as measured; the fuzzy systems clamp them to
    /// `[−1, 1]`. Positions are world [m].
    pub fn assess(
        &mut self,
        own_position: [f64; 3],
        own_yaw_rad: f64,
        own_velocity: (f64, f64),
        neighbours: &[[f64; 3]],
    ) -> Result<Option<Detour>, InputError> {
        let (vx, yaw_rate) = own_velocity;
        let finite = |values: &[f64]| values.iter().all(|value| value.is_finite());
        if !finite(&own_position)
            || !finite(&[own_yaw_rad, vx, yaw_rate])
            || !neighbours.iter().all(|neighbour| finite(neighbour))
        {
            return Err(InputError::NonFinite);
        }
        let (sin, cos) = own_yaw_rad.sin_cos();
        let reach = self.config.cube_half_size_m * 3f64.sqrt() + self.config.neighbour_radius_m;
        let mut best: Option<Detour> = None;
        for (index, neighbour) in neighbours.iter().enumerate() {
            let [dx, dy, dz] = [0, 1, 2].map(|axis| neighbour[axis] - own_position[axis]);
            let centre = [cos * dx + sin * dy, -sin * dx + cos * dy, dz];
            if norm(centre) > reach {
                continue;
            }
            let Some(force) = self.mean_possibility(centre, vx, yaw_rate)? else {
                continue;
            };
            if force >= self.config.min_force.max(f64::MIN_POSITIVE)
                && best.is_none_or(|best| force > best.force)
            {
                let quadrant =
                    Quadrant::of_bearing_deg(goal_errors([0.0; 3], 0.0, centre).bearing_error_deg);
                let (sin, cos) = quadrant.detour_direction_rad().sin_cos();
                let speed = self.config.detour_speed_mps * force;
                best = Some(Detour {
                    neighbour: index,
                    quadrant,
                    force,
                    velocity_body: [speed * cos.signum(), speed * sin.signum()],
                });
            }
        }
        Ok(best)
    }

    /// The mean possibility of the vectors meeting the sphere at `centre`
    /// (body frame), `None` if none does.
    fn mean_possibility(
        &mut self,
        centre: [f64; 3],
        vx: f64,
        yaw_rate: f64,
    ) -> Result<Option<f64>, InputError> {
        let radius_sq = self.config.neighbour_radius_m.powi(2);
        let (mut sum, mut count) = (0.0, 0usize);
        for vector in &self.field {
            if segment_distance_sq(vector.point, centre) > radius_sq {
                continue;
            }
            let (mut linear, mut angular) = ([0.0], [0.0]);
            let (distance, bearing) = (vector.distance_m, vector.bearing_error_deg);
            self.linear
                .evaluate(&[distance, bearing, vx], &mut linear)?;
            self.angular
                .evaluate(&[distance, bearing, yaw_rate], &mut angular)?;
            sum += SNorm::AlgebraicSum.apply(linear[0], angular[0]);
            count += 1;
        }
        Ok((count > 0).then(|| sum / count as f64))
    }
}

/// Squared distance from `centre` to the segment from the origin to `end`.
fn segment_distance_sq(end: [f64; 3], centre: [f64; 3]) -> f64 {
    let along = dot(end, centre) / dot(end, end);
    let t = along.clamp(0.0, 1.0);
    let offset = [0, 1, 2].map(|axis| centre[axis] - t * end[axis]);
    dot(offset, offset)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system() -> SelfPreservation {
        SelfPreservation::new(SelfPreservationConfig::default()).unwrap()
    }

    /// A world point at `distance` and `bearing_deg` from a drone at
    /// `position` heading `yaw`, at its height.
    fn around(position: [f64; 3], yaw: f64, distance: f64, bearing_deg: f64) -> [f64; 3] {
        let angle = yaw + bearing_deg.to_radians();
        [
            position[0] + distance * angle.cos(),
            position[1] + distance * angle.sin(),
            position[2],
        ]
    }

    #[test]
    fn the_field_covers_the_cube_surface_once() {
        let field = &system().field;
        assert_eq!(field.len(), 600);
        for vector in field {
            let max = vector.point.iter().fold(0.0_f64, |m, p| m.max(p.abs()));
            assert_eq!(max, 1.0, "{:?} on the surface", vector.point);
            assert!(vector.distance_m >= 1.0 && vector.distance_m <= 3f64.sqrt());
        }
        for (i, a) in field.iter().enumerate() {
            assert!(field[i + 1..].iter().all(|b| b.point != a.point));
        }
    }

    #[test]
    fn detours_towards_the_quadrant_opposite_the_neighbour() {
        let (position, yaw) = ([3.0, -2.0, 1.5], 2.0);
        let mut preservation = system();
        // Moving forward reaches the front, backward the back.
        for (bearing, velocity, quadrant, signs) in [
            (40.0, (0.8, 0.0), Quadrant::FrontLeft, [-1.0, -1.0]),
            (-40.0, (0.8, 0.0), Quadrant::FrontRight, [-1.0, 1.0]),
            (140.0, (-0.8, 0.0), Quadrant::BackLeft, [1.0, -1.0]),
            (-140.0, (-0.8, 0.0), Quadrant::BackRight, [1.0, 1.0]),
        ] {
            let neighbour = around(position, yaw, 0.9, bearing);
            let detour = preservation
                .assess(position, yaw, velocity, &[neighbour])
                .unwrap()
                .unwrap_or_else(|| panic!("no detour at {bearing}°"));
            assert_eq!(detour.quadrant, quadrant, "{bearing}°");
            assert_eq!(detour.neighbour, 0);
            assert!(
                detour.force > 0.3 && detour.force <= 1.0,
                "{bearing}°: {}",
                detour.force
            );
            let expected = signs.map(|sign| sign * detour.force);
            assert_eq!(detour.velocity_body, expected, "{bearing}°");
        }
    }

    #[test]
    fn quadrant_borders_and_detour_diagonals() {
        assert_eq!(Quadrant::of_bearing_deg(0.0), Quadrant::FrontLeft);
        assert_eq!(Quadrant::of_bearing_deg(89.9), Quadrant::FrontLeft);
        assert_eq!(Quadrant::of_bearing_deg(90.0), Quadrant::BackLeft);
        assert_eq!(Quadrant::of_bearing_deg(180.0), Quadrant::BackLeft);
        assert_eq!(Quadrant::of_bearing_deg(-179.9), Quadrant::BackRight);
        assert_eq!(Quadrant::of_bearing_deg(-90.0), Quadrant::FrontRight);
        assert_eq!(Quadrant::of_bearing_deg(-0.1), Quadrant::FrontRight);
        for (quadrant, centre) in [
            (Quadrant::FrontLeft, 45.0),
            (Quadrant::BackLeft, 135.0),
            (Quadrant::BackRight, -135.0),
            (Quadrant::FrontRight, -45.0),
        ] {
            let opposite = crate::wrap_angle(f64::to_radians(centre) + std::f64::consts::PI);
            assert!((quadrant.detour_direction_rad() - opposite).abs() < 1e-12);
        }
    }

    #[test]
    fn sliding_along_the_detour_clears_the_cube() {
        let mut preservation = system();
        let (mut position, yaw) = ([0.0, 0.0, 1.0], -0.7);
        let neighbour = around(position, yaw, 0.8, 20.0);
        let start = norm([0, 1, 2].map(|a| neighbour[a] - position[a]));
        let mut steps = 0;
        while let Some(detour) = preservation
            .assess(position, yaw, (0.8, 0.0), &[neighbour])
            .unwrap()
        {
            let [vx, vy] = detour.velocity_body;
            let (sin, cos) = yaw.sin_cos();
            position[0] += 0.02 * (cos * vx - sin * vy);
            position[1] += 0.02 * (sin * vx + cos * vy);
            let now = norm([0, 1, 2].map(|a| neighbour[a] - position[a]));
            assert!(now > start, "moved towards the neighbour");
            steps += 1;
            assert!(steps < 500, "still in the cube");
        }
        assert!(steps > 10, "{steps}");
    }

    #[test]
    fn the_neighbour_in_the_direction_of_motion_wins() {
        let mut preservation = system();
        let (position, yaw) = ([1.0, 1.0, 1.0], 0.3);
        let ahead = around(position, yaw, 0.7, 5.0);
        let aside = around(position, yaw, 1.1, -70.0);
        let behind = around(position, yaw, 0.6, 170.0);
        for (neighbours, winner) in [([ahead, aside, behind], 0), ([behind, aside, ahead], 2)] {
            let detour = preservation
                .assess(position, yaw, (1.0, 0.0), &neighbours)
                .unwrap()
                .unwrap();
            assert_eq!(detour.neighbour, winner);
            assert_eq!(detour.quadrant, Quadrant::FrontLeft);
            assert!(detour.force > 0.9, "{}", detour.force);
            // The neighbour aside alone is weaker, the one behind does not count.
            let alone = preservation
                .assess(position, yaw, (1.0, 0.0), &[aside])
                .unwrap()
                .unwrap();
            assert!(alone.force < detour.force && alone.quadrant == Quadrant::FrontRight);
            assert_eq!(
                preservation
                    .assess(position, yaw, (1.0, 0.0), &[behind])
                    .unwrap(),
                None
            );
        }
    }

    #[test]
    fn turning_towards_a_neighbour_makes_it_a_threat() {
        let mut preservation = system();
        let (position, yaw) = ([0.0; 3], 0.0);
        let left = around(position, yaw, 0.9, 60.0);
        let force = |preservation: &mut SelfPreservation, yaw_rate| {
            preservation
                .assess(position, yaw, (0.0, yaw_rate), &[left])
                .unwrap()
                .map_or(0.0, |detour| detour.force)
        };
        let turning_left = force(&mut preservation, 1.0);
        assert!(turning_left > 0.5, "{turning_left}");
        // Turning away: only the front edge of the area (δa < 50°) is low.
        let turning_right = force(&mut preservation, -1.0);
        assert!(turning_right < 0.05 * turning_left, "{turning_right}");
        assert_eq!(force(&mut preservation, 0.0), 0.0, "hovering: no detour");
    }

    #[test]
    fn nobody_in_the_cube_is_no_detour() {
        let mut preservation = system();
        let position = [2.0, 2.0, 2.0];
        assert_eq!(
            preservation.assess(position, 0.0, (1.0, 1.0), &[]).unwrap(),
            None
        );
        let outside = [
            around(position, 0.0, 1.4, 0.0),
            [2.0, 2.0, 3.4],
            around(position, 0.0, 2.5, 45.0),
        ];
        assert_eq!(
            preservation
                .assess(position, 0.0, (1.0, 1.0), &outside)
                .unwrap(),
            None
        );
        // The same sphere just inside the face is seen.
        let inside = around(position, 0.0, 1.2, 0.0);
        assert!(
            preservation
                .assess(position, 0.0, (1.0, 0.0), &[inside])
                .unwrap()
                .is_some()
        );
    }

    #[test]
    fn non_finite_input_is_rejected() {
        let mut preservation = system();
        let ok = [0.5, 0.0, 0.0];
        for bad in [f64::NAN, f64::INFINITY] {
            for (position, yaw, velocity, neighbour) in [
                ([bad, 0.0, 0.0], 0.0, (1.0, 0.0), ok),
                ([0.0; 3], bad, (1.0, 0.0), ok),
                ([0.0; 3], 0.0, (bad, 0.0), ok),
                ([0.0; 3], 0.0, (1.0, bad), ok),
                ([0.0; 3], 0.0, (1.0, 0.0), [0.0, bad, 0.0]),
            ] {
                assert_eq!(
                    preservation.assess(position, yaw, velocity, &[ok, neighbour]),
                    Err(InputError::NonFinite)
                );
            }
        }
    }

    #[test]
    fn invalid_configurations_are_rejected() {
        let base = SelfPreservationConfig::default();
        for (config, field) in [
            (
                SelfPreservationConfig {
                    cube_half_size_m: 0.0,
                    ..base
                },
                "cube_half_size_m",
            ),
            (
                SelfPreservationConfig {
                    cube_half_size_m: 2.6,
                    ..base
                },
                "cube_half_size_m",
            ),
            (
                SelfPreservationConfig {
                    neighbour_radius_m: f64::NAN,
                    ..base
                },
                "neighbour_radius_m",
            ),
            (
                SelfPreservationConfig {
                    detour_speed_mps: -1.0,
                    ..base
                },
                "detour_speed_mps",
            ),
            (
                SelfPreservationConfig {
                    points_per_edge: 0,
                    ..base
                },
                "points_per_edge",
            ),
            (
                SelfPreservationConfig {
                    points_per_edge: 6,
                    ..base
                },
                "points_per_edge",
            ),
        ] {
            assert_eq!(SelfPreservation::new(config).unwrap_err().field, field);
        }
        assert!(
            SelfPreservation::new(SelfPreservationConfig {
                points_per_edge: 7,
                ..base
            })
            .is_ok()
        );
    }
}
