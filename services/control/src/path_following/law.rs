//! The control layer of §IV-A…C: the speed along the path, the formation
//! controller, the interface from the formation space to the robots' spaces,
//! and the UAV's orientation controller.
//!
//! Pipeline per control period: V_d (eq. 20 or a constant) → V_e (eq. 7) →
//! q̇_d (eq. 6) → q̇_r (eq. 4) → ẋ_r (eq. 10) → v_r₁, v_r₂ (eq. 11–13), and
//! ψ̇_r for the UAV (eq. 14–17).

use nalgebra::{Vector3, Vector4, Vector6};

use super::virtual_structure::{ALPHA, inverse_jacobian};
use crate::wrap_angle;

/// The gains of eq. (4), (14) and (18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// L₁ (diagonal): the saturation of each formation variable's correction
    /// in eq. (4) [m/s for x, y, z, ρ; rad/s for α, β].
    pub l1: Vector6<f64>,
    /// L₂ (diagonal): the gain inside the tanh of eq. (4) [1/m, 1/rad].
    pub l2: Vector6<f64>,
    /// L₃: the saturation of the yaw correction, eq. (14) [rad/s].
    pub l3: f64,
    /// L₄: the gain inside its tanh, eq. (14) [1/rad].
    pub l4: f64,
    /// L_d (diagonal): the velocity-error gains of the dynamic compensation,
    /// eq. (18), [forward, left, up, yaw] [1/s].
    pub ld: Vector4<f64>,
}

impl Default for Gains {
    /// Eq. (19): L₁ = diag[1.2 1.2 1 3 1.5 1.5], L₂ = I, L₃ = 1, L₄ = 1,
    /// L_d = diag[2 2 1.8 5] (the same in every experiment of §V).
    fn default() -> Self {
        Self {
            l1: Vector6::new(1.2, 1.2, 1.0, 3.0, 1.5, 1.5),
            l2: Vector6::repeat(1.0),
            l3: 1.0,
            l4: 1.0,
            ld: Vector4::new(2.0, 2.0, 1.8, 5.0),
        }
    }
}

impl Gains {
    /// True when every gain is finite and > 0 (the paper's matrices are
    /// positive definite).
    pub fn is_valid(&self) -> bool {
        self.l1
            .iter()
            .chain(self.l2.iter())
            .chain(self.ld.iter())
            .chain([self.l3, self.l4].iter())
            .all(|g| g.is_finite() && *g > 0.0)
    }
}

/// Above this |ψ̇₁| the cautious navigation of eq. (20) slows down [rad/s].
pub const CAUTIOUS_YAW_RATE_THRESHOLD_RADPS: f64 = 0.5;

/// How V_d, the desired speed along the path, is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedRule {
    /// A constant V_d (§V-A's first experiments, 0.45 and 0.5 m/s).
    Constant { speed_mps: f64 },
    /// The cautious navigation of eq. (20): V_d = V_dmax / (1 + |ψ̇₁|) while the
    /// UGV turns faster than [`CAUTIOUS_YAW_RATE_THRESHOLD_RADPS`], else V_dmax.
    Cautious { max_speed_mps: f64 },
}

impl SpeedRule {
    /// V_d [m/s] for the UGV's present yaw rate ψ̇₁ [rad/s], eq. (20).
    pub fn desired_speed(&self, ugv_yaw_rate_radps: f64) -> f64 {
        match *self {
            Self::Constant { speed_mps } => speed_mps,
            Self::Cautious { max_speed_mps } => {
                let rate = ugv_yaw_rate_radps.abs();
                if rate > CAUTIOUS_YAW_RATE_THRESHOLD_RADPS {
                    max_speed_mps / (1.0 + rate)
                } else {
                    max_speed_mps
                }
            }
        }
    }

    /// The largest V_d the rule gives [m/s].
    pub fn max_speed_mps(&self) -> f64 {
        match *self {
            Self::Constant { speed_mps } => speed_mps,
            Self::Cautious { max_speed_mps } => max_speed_mps,
        }
    }
}

/// V_e, eq. (7): 0 while the robot is farther than e_c from the path (the task
/// is then positioning onto c_n), V_d otherwise.
pub fn path_speed(v_d: f64, distance_m: f64, threshold_m: f64) -> f64 {
    if distance_m > threshold_m { 0.0 } else { v_d }
}

/// q̇_d of eq. (6) with the rest of eq. (5) zero: V_e along the tangent ψ_T,
/// ż_fd = 0 and the shape rates omitted (§IV-A: "they bear no influence on the
/// path-following strategy").
pub fn desired_formation_velocity(v_e: f64, path_heading_rad: f64) -> Vector6<f64> {
    let (s, c) = path_heading_rad.sin_cos();
    Vector6::new(v_e * c, v_e * s, 0.0, 0.0, 0.0, 0.0)
}

/// q̃ = q_d − q of eq. (5), with α̃ wrapped to (−π, π] (the azimuth is an angle;
/// β lies in [−π/2, π/2] and needs no wrapping).
pub fn formation_error(q: &Vector6<f64>, q_d: &Vector6<f64>) -> Vector6<f64> {
    let mut error = q_d - q;
    error[ALPHA] = wrap_angle(error[ALPHA]);
    error
}

/// The formation controller, eq. (4): q̇_r = q̇_d + L₁ tanh(L₂ q̃).
pub fn formation_velocity(
    q: &Vector6<f64>,
    q_d: &Vector6<f64>,
    q_dot_d: &Vector6<f64>,
    gains: &Gains,
) -> Vector6<f64> {
    let error = formation_error(q, q_d);
    q_dot_d
        + gains
            .l1
            .component_mul(&gains.l2.component_mul(&error).map(f64::tanh))
}

/// The robots' world-frame velocity references, eq. (10): ẋ_r = J⁻¹(q) q̇_r,
/// [ẋ₁ ẏ₁ ż₁ ẋ₂ ẏ₂ ż₂].
pub fn robot_velocities(q: &Vector6<f64>, q_dot_r: &Vector6<f64>) -> Vector6<f64> {
    inverse_jacobian(q) * q_dot_r
}

/// Each robot's reference in its own frame (forward, left, up), eq. (11)–(13):
/// v_r = K⁻¹ ẋ_r with K⁻¹ the block-diagonal yaw rotations of eq. (12).
/// Returns (v_r₁ for the UGV, v_r₂ for the UAV).
pub fn to_robot_frames(
    x_dot_r: &Vector6<f64>,
    ugv_yaw: f64,
    uav_yaw: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let rotate = |v: Vector3<f64>, yaw: f64| {
        let (s, c) = yaw.sin_cos();
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    };
    (
        rotate(x_dot_r.fixed_rows::<3>(0).into_owned(), ugv_yaw),
        rotate(x_dot_r.fixed_rows::<3>(3).into_owned(), uav_yaw),
    )
}

/// The UAV's yaw-rate reference, eq. (14)–(17):
/// ψ̇_r = ψ̇_d₂ + L₃ tanh(L₄ ψ̃) with ψ̇_d₂ = ψ̇_d₁ (eq. 15), ψ̃ = ψ_d − ψ₂ (eq. 16)
/// wrapped to (−π, π], ψ_d = ψ₁ (eq. 17): the UAV faces the way the UGV does.
pub fn yaw_rate_reference(
    ugv_yaw: f64,
    uav_yaw: f64,
    ugv_yaw_rate_desired: f64,
    l3: f64,
    l4: f64,
) -> f64 {
    ugv_yaw_rate_desired + l3 * (l4 * wrap_angle(ugv_yaw - uav_yaw)).tanh()
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use super::*;
    use crate::path_following::virtual_structure::inverse;

    #[test]
    fn default_gains_are_eq_19() {
        let g = Gains::default();
        assert_eq!(g.l1.as_slice(), &[1.2, 1.2, 1.0, 3.0, 1.5, 1.5]);
        assert_eq!(g.l2, Vector6::repeat(1.0));
        assert_eq!((g.l3, g.l4), (1.0, 1.0));
        assert_eq!(g.ld.as_slice(), &[2.0, 2.0, 1.8, 5.0]);
        assert!(g.is_valid());
        assert!(
            !Gains {
                l3: 0.0,
                ..Gains::default()
            }
            .is_valid()
        );
    }

    #[test]
    fn eq_20_slows_down_only_above_half_a_radian_per_second() {
        let rule = SpeedRule::Cautious {
            max_speed_mps: 0.45,
        };
        assert_eq!(rule.desired_speed(0.0), 0.45);
        assert_eq!(rule.desired_speed(0.5), 0.45);
        assert_eq!(rule.desired_speed(-0.5), 0.45);
        assert!((rule.desired_speed(1.0) - 0.225).abs() < 1e-15);
        assert!((rule.desired_speed(-2.0) - 0.15).abs() < 1e-15);
        assert!((rule.desired_speed(0.500001) - 0.45 / 1.500001).abs() < 1e-15);
        let constant = SpeedRule::Constant { speed_mps: 0.45 };
        assert_eq!(constant.desired_speed(3.0), 0.45);
        assert_eq!(
            (rule.max_speed_mps(), constant.max_speed_mps()),
            (0.45, 0.45)
        );
    }

    #[test]
    fn eq_7_stops_the_virtual_robot_away_from_the_path() {
        assert_eq!(path_speed(0.45, 0.3, 0.2), 0.0);
        assert_eq!(path_speed(0.45, 0.2, 0.2), 0.45);
        assert_eq!(path_speed(0.45, 0.0, 0.2), 0.45);
        let q_dot_d = desired_formation_velocity(0.5, PI / 3.0);
        assert!(
            (q_dot_d - Vector6::new(0.25, 0.5 * 0.75f64.sqrt(), 0.0, 0.0, 0.0, 0.0)).norm() < 1e-15
        );
    }

    #[test]
    fn eq_4_is_the_feed_forward_plus_a_saturated_correction() {
        let gains = Gains::default();
        let q = Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 1.0);
        let q_dot_d = Vector6::new(0.3, -0.1, 0.0, 0.0, 0.0, 0.0);
        // At the desired formation only the feed-forward remains.
        assert_eq!(formation_velocity(&q, &q, &q_dot_d, &gains), q_dot_d);
        // Large errors saturate at L₁.
        let far = q + Vector6::new(100.0, -100.0, 100.0, 100.0, 0.0, -100.0);
        let r = formation_velocity(&q, &far, &Vector6::zeros(), &gains);
        let expected = Vector6::new(1.2, -1.2, 1.0, 3.0, 0.0, -1.5);
        assert!((r - expected).norm() < 1e-12, "{r}");
        // Small errors: L₁L₂ q̃.
        let near = q + Vector6::new(1e-6, 0.0, 0.0, 2e-6, -1e-6, 0.0);
        let r = formation_velocity(&q, &near, &q_dot_d, &gains);
        let expected = q_dot_d + Vector6::new(1.2e-6, 0.0, 0.0, 6e-6, -1.5e-6, 0.0);
        assert!((r - expected).norm() < 1e-15);
    }

    #[test]
    fn the_azimuth_error_is_wrapped() {
        let q = Vector6::new(0.0, 0.0, 0.0, 1.0, 3.0, 0.5);
        let q_d = Vector6::new(0.0, 0.0, 0.0, 1.0, -3.0, 0.5);
        let e = formation_error(&q, &q_d);
        assert!((e[ALPHA] - (2.0 * PI - 6.0)).abs() < 1e-12);
        let r = formation_velocity(&q, &q_d, &Vector6::zeros(), &Gains::default());
        assert!(r[ALPHA] > 0.0, "the short way round, counter-clockwise");
    }

    #[test]
    fn eq_10_gives_the_rates_of_the_inverse_transformation() {
        let q = Vector6::new(0.2, 0.1, 0.0, 0.75, 2.0, 4.0 * PI / 9.0);
        let q_dot = Vector6::new(0.3, -0.2, 0.0, 0.1, 0.4, -0.2);
        let x_dot = robot_velocities(&q, &q_dot);
        let dt = 1e-6;
        let (a1, a2) = inverse(&(q + q_dot * dt));
        let (b1, b2) = inverse(&(q - q_dot * dt));
        let fd1 = (a1 - b1) / (2.0 * dt);
        let fd2 = (a2 - b2) / (2.0 * dt);
        assert!((x_dot.fixed_rows::<3>(0) - fd1).norm() < 1e-8);
        assert!((x_dot.fixed_rows::<3>(3) - fd2).norm() < 1e-8);
    }

    #[test]
    fn eq_11_to_13_rotate_each_reference_into_its_robot_s_frame() {
        let x_dot = Vector6::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.5);
        // UGV facing +y: world +x is its right. UAV facing −x: world +y is its right.
        let (v1, v2) = to_robot_frames(&x_dot, FRAC_PI_2, PI);
        assert!((v1 - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        assert!((v2 - Vector3::new(0.0, -1.0, 0.5)).norm() < 1e-15);
        // Norms and vertical parts are kept.
        let x_dot = Vector6::new(0.3, -0.4, 0.1, -0.2, 0.7, -0.3);
        let (v1, v2) = to_robot_frames(&x_dot, 0.7, -2.1);
        assert!((v1.norm() - x_dot.fixed_rows::<3>(0).norm()).abs() < 1e-15);
        assert!((v2.norm() - x_dot.fixed_rows::<3>(3).norm()).abs() < 1e-15);
        assert_eq!((v1.z, v2.z), (0.1, -0.3));
    }

    #[test]
    fn eq_14_to_17_turn_the_uav_towards_the_ugv_s_heading_the_short_way() {
        assert_eq!(yaw_rate_reference(0.4, 0.4, 0.2, 1.0, 1.0), 0.2);
        let r = yaw_rate_reference(0.5, 0.0, 0.0, 1.0, 1.0);
        assert!((r - 0.5f64.tanh()).abs() < 1e-15);
        // ψ₁ = 3, ψ₂ = −3: the error is 6 − 2π ≈ −0.28, not +6.
        let r = yaw_rate_reference(3.0, -3.0, 0.0, 1.0, 2.0);
        assert!((r - (2.0 * (6.0 - 2.0 * PI)).tanh()).abs() < 1e-12);
        // L₃ bounds the correction.
        let r = yaw_rate_reference(FRAC_PI_2, -FRAC_PI_2 + 0.01, 0.1, 0.7, 50.0);
        assert!((r - 0.8).abs() < 1e-12);
    }
}
