//! Parrot Bebop 2 behind its onboard autopilot: the identified first-order model.
//!
//! Source: ugv-uav-path-following-landing, §II, eq. (1) and Table I:
//! ẍ = f₁·u − f₂·ẋ, with ẍ the accelerations in the world frame and ẋ the velocities
//! in the vehicle frame, so f₁, f₂ carry the yaw rotation. The paper's axes (front,
//! left, up, counter-clockwise) are FLU with REP 103 yaw, so no remapping is needed.
//!
//! Input mapping (the paper sends u ∈ [−1, 1]⁴; we receive body-frame velocity
//! commands). The autopilot's job is to reach the commanded velocity, so each
//! command is divided by that axis' steady-state speed at |u| = 1 (K₁/K₂, K₃/K₄,
//! K₅/K₆, K₇/K₈) and clipped to [−1, 1]. A constant command is then reached exactly
//! in steady state, and the fastest reachable speeds are those the identified model
//! allows (≈ 4.6 m/s forward, 0.99 m/s vertical, matching the paper's 1 m/s limit,
//! and 2.08 rad/s yaw, close to its 100°/s).
//!
//! Wind enters where the model's damping does: f₂ acts on the air-relative velocity,
//! so a steady wind w drifts the vehicle at w plus its commanded speed.

use nalgebra::{UnitQuaternion, Vector3, Vector4};

use super::{BodyShape, Pose, VehicleState};
use crate::integrator::rk4_step;

/// State vector: world position (x, y, z), yaw ψ, world velocity, yaw rate.
type BebopVector = nalgebra::SVector<f64, 8>;

/// Bebop 2 parameters (Table I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BebopParams {
    /// K₁ … K₈ of Table I.
    pub k: [f64; 8],
    /// Cap on the commanded horizontal speed [m/s]; the model's own limit is K₁/K₂.
    pub max_horizontal_speed: f64,
    /// Autopilot tilt limit at |u| = 1 [rad] (paper: 5°). Used to report attitude.
    pub max_tilt: f64,
    /// Collision volume.
    pub shape: BodyShape,
}

impl Default for BebopParams {
    fn default() -> Self {
        Self {
            k: [0.8417, 0.1823, 0.8354, 0.1710, 3.966, 4.001, 9.8524, 4.7295],
            max_horizontal_speed: 0.8417 / 0.1823,
            max_tilt: 5f64.to_radians(),
            // Bebop 2 with propellers: 38.2 × 32.8 × 8.9 cm.
            shape: BodyShape {
                radius: 0.20,
                height: 0.09,
            },
        }
    }
}

impl BebopParams {
    /// Makes the forward and lateral responses first order with time constant
    /// `tau_s` (K₂ = K₄ = 1/τ), keeping their steady-state speeds K₁/K₂, K₃/K₄.
    pub fn set_horizontal_time_constant(&mut self, tau_s: f64) {
        for (gain, damping) in [(0, 1), (2, 3)] {
            let top_speed = self.k[gain] / self.k[damping];
            self.k[damping] = 1.0 / tau_s;
            self.k[gain] = top_speed / tau_s;
        }
    }

    /// Steady-state speeds at |u| = 1: forward, lateral, vertical [m/s], yaw [rad/s].
    pub fn max_speeds(&self) -> Vector4<f64> {
        let k = &self.k;
        Vector4::new(k[0] / k[1], k[2] / k[3], k[4] / k[5], k[6] / k[7])
    }

    /// The physical envelope of a velocity command. Unlike the other models', it is
    /// no multiple of the top speeds: beyond them the autopilot saturates (the
    /// horizontal cap, then u clipped to [−1, 1]), and correct controllers ask for
    /// more: the formation worker's climb rate alone spans ±4 m/s, 4× the top
    /// vertical speed, and a controller's gains times a large error are not
    /// bounded by the vehicle. Such a demand means "that way, as fast as you
    /// can", so every demand the model can saturate is admitted; only
    /// one too large to square (a component or their squares' sum beyond f64, e.g.
    /// 1e308), whose horizontal cap would come out as a zero command, is rejected.
    pub fn admits(&self, linear: &Vector3<f64>, yaw_rate: f64) -> bool {
        Vector4::new(linear.x, linear.y, linear.z, yaw_rate)
            .norm_squared()
            .is_finite()
    }

    /// Normalised autopilot input u ∈ [−1, 1]⁴ for a body-frame velocity command
    /// (its horizontal part first capped to `max_horizontal_speed`).
    pub fn normalised_input(&self, linear: &Vector3<f64>, yaw_rate: f64) -> Vector4<f64> {
        let horizontal = linear.xy().norm();
        let cap = if horizontal > self.max_horizontal_speed {
            self.max_horizontal_speed / horizontal
        } else {
            1.0
        };
        Vector4::new(linear.x * cap, linear.y * cap, linear.z, yaw_rate)
            .component_div(&self.max_speeds())
            .map(|u| u.clamp(-1.0, 1.0))
    }
}

/// Choice: how fast the autopilot's hover brakes the horizontal ground velocity
/// (a first-order time constant [s]). Parrot documents no figure; 0.5 s stops a
/// drone flying at 1 m/s in about 1.5 s, where the identified damping alone
/// (1/K₂ ≈ 5.5 s) would let it glide 5 m.
pub const HOVER_TIME_CONSTANT_S: f64 = 0.5;

/// A Bebop 2 under velocity autopilot.
#[derive(Debug, Clone)]
pub struct Bebop {
    params: BebopParams,
    state: BebopVector,
    input: Vector4<f64>,
    /// The piloting command's hover (ARSDK `PCMD` with flag = 0): the
    /// autopilot ignores the forward and left inputs and brakes the horizontal
    /// ground velocity itself (its optical flow), holding the vertical and yaw
    /// inputs.
    hover: bool,
    on_floor: bool,
}

impl Bebop {
    /// A Bebop at rest at `pose`, zero input.
    pub fn new(params: BebopParams, pose: Pose) -> Self {
        let p = pose.position;
        Self {
            params,
            state: BebopVector::from_column_slice(&[p.x, p.y, p.z, pose.yaw, 0., 0., 0., 0.]),
            input: Vector4::zeros(),
            hover: false,
            // Spawned on the ground (z = 0) means already resting.
            on_floor: pose.position.z <= 0.0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &BebopParams {
        &self.params
    }

    /// The held normalised input u.
    pub fn input(&self) -> &Vector4<f64> {
        &self.input
    }

    /// Holds a body-frame velocity command (zero-order hold).
    pub(super) fn set_velocity_command(&mut self, linear: &Vector3<f64>, yaw_rate: f64) {
        self.input = self.params.normalised_input(linear, yaw_rate);
        self.hover = false;
    }

    /// Holds a normalised autopilot input u ∈ [−1, 1]⁴ (zero-order hold); with
    /// `hover`, its forward and left parts are the autopilot's own.
    pub(super) fn set_input(&mut self, input: &Vector4<f64>, hover: bool) {
        self.input = *input;
        self.hover = hover;
    }

    /// True while resting on (or touching) its floor.
    pub fn on_floor(&self) -> bool {
        self.on_floor
    }

    /// The common kinematic state. Roll and pitch are the autopilot's tilt set-points
    /// (u scaled by the tilt limit), which the model itself treats as small.
    pub fn vehicle_state(&self) -> VehicleState {
        let s = &self.state;
        let tilt = if self.on_floor {
            0.0
        } else {
            self.params.max_tilt
        };
        VehicleState {
            position: Vector3::new(s[0], s[1], s[2]),
            // +u_x pitches nose down (REP 103: +θ); +u_y needs a left-down roll (−φ).
            orientation: UnitQuaternion::from_euler_angles(
                -self.input[1] * tilt,
                self.input[0] * tilt,
                s[3],
            ),
            linear_velocity: Vector3::new(s[4], s[5], s[6]),
            angular_velocity: Vector3::new(0.0, 0.0, s[7]),
        }
    }

    /// Eq. (1), with f₂ applied to the air-relative velocity in the vehicle frame.
    fn derivative(&self, s: &BebopVector, wind: &Vector3<f64>) -> BebopVector {
        let k = &self.params.k;
        let (sin, cos) = s[3].sin_cos();
        let mut u = self.input;
        if self.hover {
            // Tilt against the vehicle-frame ground velocity so that it decays
            // with HOVER_TIME_CONSTANT_S: K₁u − K₂v = −v/τ.
            let ground = (cos * s[4] + sin * s[5], -sin * s[4] + cos * s[5]);
            let rate = 1.0 / HOVER_TIME_CONSTANT_S;
            u[0] = (-(rate - k[1]) * ground.0 / k[0]).clamp(-1.0, 1.0);
            u[1] = (-(rate - k[3]) * ground.1 / k[2]).clamp(-1.0, 1.0);
        }
        let air = Vector3::new(s[4], s[5], s[6]) - wind;
        // Vehicle-frame air velocity (inverse yaw rotation).
        let vb = (cos * air.x + sin * air.y, -sin * air.x + cos * air.y);
        let ab = (k[0] * u[0] - k[1] * vb.0, k[2] * u[1] - k[3] * vb.1);
        BebopVector::from_column_slice(&[
            s[4],
            s[5],
            s[6],
            s[7],
            cos * ab.0 - sin * ab.1,
            sin * ab.0 + cos * ab.1,
            k[4] * u[2] - k[5] * air.z,
            k[6] * u[3] - k[7] * s[7],
        ])
    }

    /// One RK4 step of `h` seconds, then the floor constraint. Returns the downward
    /// speed removed by a touchdown.
    pub(super) fn step(
        &mut self,
        h: f64,
        floor_z: f64,
        wind: &impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Option<f64> {
        if self.on_floor && self.input[2] <= 0.0 {
            // Landed, motors idle: nothing moves until a climb is commanded.
            return None;
        }
        self.state = rk4_step(0.0, &self.state, h, |_, s| {
            self.derivative(s, &wind(&Vector3::new(s[0], s[1], s[2])))
        });
        let s = &mut self.state;
        if s[2] > floor_z {
            self.on_floor = false;
            return None;
        }
        let impact = (!self.on_floor && s[6] < 0.0).then_some(-s[6]);
        s[2] = floor_z;
        if self.input[2] <= 0.0 {
            s.fixed_rows_mut::<4>(4).fill(0.0);
        } else {
            s[6] = s[6].max(0.0);
        }
        self.on_floor = true;
        impact
    }

    /// Moves a resting body with its support: rotation by `yaw` about the vertical
    /// through `pivot`, then `translation`.
    pub(super) fn carry(&mut self, translation: &Vector3<f64>, yaw: f64, pivot: &Vector3<f64>) {
        let s = &mut self.state;
        let (sin, cos) = yaw.sin_cos();
        let rel = Vector3::new(s[0], s[1], s[2]) - pivot;
        s[0] = pivot.x + cos * rel.x - sin * rel.y + translation.x;
        s[1] = pivot.y + sin * rel.x + cos * rel.y + translation.y;
        s[2] += translation.z;
        s[3] += yaw;
    }

    /// Moves the body out of a contact by `depth` along the unit `normal` and removes
    /// its velocity component into the surface.
    pub(super) fn push_out(&mut self, normal: &Vector3<f64>, depth: f64) {
        let s = &mut self.state;
        let p = Vector3::new(s[0], s[1], s[2]) + normal * depth;
        let mut v = Vector3::new(s[4], s[5], s[6]);
        let vn = v.dot(normal);
        if vn < 0.0 {
            v -= normal * vn;
        }
        s.fixed_rows_mut::<3>(0).copy_from(&p);
        s.fixed_rows_mut::<3>(4).copy_from(&v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calm(_: &Vector3<f64>) -> Vector3<f64> {
        Vector3::zeros()
    }

    fn airborne(yaw: f64) -> Bebop {
        Bebop::new(
            BebopParams::default(),
            Pose {
                position: Vector3::new(0.0, 0.0, 1.0),
                yaw,
            },
        )
    }

    #[test]
    fn a_unit_forward_step_matches_the_first_order_solution_of_eq_1() {
        let mut b = airborne(0.0);
        let k = b.params().k;
        b.set_velocity_command(&Vector3::new(k[0] / k[1], 0.0, 0.0), 0.0);
        assert!((b.input()[0] - 1.0).abs() < 1e-15);
        for step in 1..=5000 {
            b.step(1e-3, 0.0, &calm);
            if step % 500 == 0 {
                let t = f64::from(step) * 1e-3;
                let expected = k[0] / k[1] * (1.0 - (-k[1] * t).exp());
                let v = b.vehicle_state().linear_velocity.x;
                assert!((v - expected).abs() < 1e-10, "t={t}: {v} vs {expected}");
            }
        }
    }

    #[test]
    fn a_faster_horizontal_response_keeps_the_top_speeds() {
        let mut p = BebopParams::default();
        let before = p.max_speeds();
        p.set_horizontal_time_constant(1.0);
        assert!((p.max_speeds() - before).norm() < 1e-12);
        assert_eq!((p.k[1], p.k[3]), (1.0, 1.0));
        let mut b = Bebop::new(
            p,
            Pose {
                position: Vector3::new(0.0, 0.0, 1.0),
                yaw: 0.0,
            },
        );
        b.set_velocity_command(&Vector3::new(0.0, 0.5, 0.0), 0.0);
        for _ in 0..1000 {
            b.step(1e-3, 0.0, &calm);
        }
        // One time constant: 1 − 1/e of the commanded speed.
        let vy = b.vehicle_state().linear_velocity.y;
        assert!((vy - 0.5 * (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{vy}");
    }

    #[test]
    fn the_vertical_and_yaw_channels_are_first_order_too() {
        let mut b = airborne(0.0);
        let k = b.params().k;
        b.set_velocity_command(&Vector3::new(0.0, 0.0, -0.5), 1.0);
        for _ in 0..1000 {
            b.step(1e-3, 0.0, &calm);
        }
        let uz = -0.5 / (k[4] / k[5]);
        let uy = 1.0 / (k[6] / k[7]);
        let st = b.vehicle_state();
        let vz = k[4] / k[5] * uz * (1.0 - (-k[5]).exp());
        let r = k[6] / k[7] * uy * (1.0 - (-k[7]).exp());
        assert!((st.linear_velocity.z - vz).abs() < 1e-9);
        assert!((st.angular_velocity.z - r).abs() < 1e-9);
    }

    #[test]
    fn a_body_frame_command_moves_along_the_heading() {
        let yaw = std::f64::consts::FRAC_PI_2;
        let mut b = airborne(yaw);
        b.set_velocity_command(&Vector3::new(0.5, 0.0, 0.0), 0.0);
        for _ in 0..60_000 {
            b.step(1e-3, 0.0, &calm);
        }
        let v = b.vehicle_state().linear_velocity;
        // 60 s ≫ 1/K₂ ≈ 5.5 s: the commanded 0.5 m/s is reached, along world +y.
        assert!((v.y - 0.5).abs() < 1e-3 && v.x.abs() < 1e-9, "{v}");
    }

    #[test]
    fn commands_beyond_the_autopilot_range_are_clipped_to_unit_input() {
        let p = BebopParams {
            max_horizontal_speed: f64::INFINITY,
            ..BebopParams::default()
        };
        let u = p.normalised_input(&Vector3::new(50.0, -50.0, 3.0), -9.0);
        assert_eq!(u, Vector4::new(1.0, -1.0, 1.0, -1.0));
    }

    #[test]
    fn every_admitted_demand_saturates_in_its_direction() {
        let p = BebopParams::default();
        let huge = Vector3::new(1e150, 0.0, -1e150);
        assert!(p.admits(&huge, 0.0));
        assert_eq!(
            p.normalised_input(&huge, 0.0),
            Vector4::new(1.0, 0.0, -1.0, 0.0)
        );
        // Beyond f64's squares the cap would compute a zero command: rejected.
        assert!(!p.admits(&Vector3::new(1e155, 0.0, 0.0), 0.0));
    }

    #[test]
    fn the_horizontal_speed_cap_keeps_the_commanded_direction() {
        let p = BebopParams {
            max_horizontal_speed: 0.5,
            ..BebopParams::default()
        };
        let u = p.normalised_input(&Vector3::new(3.0, 4.0, 0.0), 0.0);
        let v = u.xy().component_mul(&p.max_speeds().xy());
        assert!((v - nalgebra::Vector2::new(0.3, 0.4)).norm() < 1e-12);
    }

    #[test]
    fn a_steady_wind_drifts_the_vehicle_at_the_wind_speed() {
        let mut b = airborne(0.3);
        let wind = |_: &Vector3<f64>| Vector3::new(1.0, 0.0, 0.0);
        for _ in 0..60_000 {
            b.step(1e-3, 0.0, &wind);
        }
        let v = b.vehicle_state().linear_velocity;
        assert!((v - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-3, "{v}");
    }

    #[test]
    fn a_landed_bebop_stays_down_until_a_climb_is_commanded() {
        let mut b = Bebop::new(BebopParams::default(), Pose::default());
        b.set_velocity_command(&Vector3::new(1.0, 0.0, 0.0), 0.0);
        for _ in 0..1000 {
            b.step(1e-3, 0.0, &calm);
        }
        assert!(b.on_floor());
        assert_eq!(b.vehicle_state().position, Vector3::zeros());
        b.set_velocity_command(&Vector3::new(0.0, 0.0, 0.5), 0.0);
        for _ in 0..1000 {
            b.step(1e-3, 0.0, &calm);
        }
        assert!(!b.on_floor());
        assert!(b.vehicle_state().position.z > 0.1);
    }

    #[test]
    fn a_hovering_autopilot_brakes_to_a_stop_where_zero_input_glides() {
        let mut gliding = airborne(0.3);
        let mut hovering = airborne(0.3);
        for b in [&mut gliding, &mut hovering] {
            b.set_input(&Vector4::new(0.4, 0.2, 0.0, 0.0), false);
            for _ in 0..3000 {
                b.step(1e-3, 0.0, &calm);
            }
        }
        gliding.set_input(&Vector4::zeros(), false);
        hovering.set_input(&Vector4::zeros(), true);
        let start = hovering.vehicle_state().position;
        for _ in 0..3000 {
            gliding.step(1e-3, 0.0, &calm);
            hovering.step(1e-3, 0.0, &calm);
        }
        let speed = |b: &Bebop| b.vehicle_state().linear_velocity.xy().norm();
        // From ≈ 0.8 m/s: braked within 3 s, where the glide keeps 0.45 of it.
        assert!(speed(&hovering) < 0.01, "{}", speed(&hovering));
        assert!(speed(&gliding) > 0.3, "{}", speed(&gliding));
        let drift = (hovering.vehicle_state().position - start).xy().norm();
        assert!(drift < 0.6, "{drift}");
    }
}
