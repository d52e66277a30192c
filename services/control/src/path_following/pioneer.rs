//! The Pioneer 3-DX's velocity controller: a unicycle whose control point is
//! displaced a ahead of the wheel axle's centre (§II, refs. [18], [19]), so
//! that the point moves like a holonomic one.
//!
//! The control point at h = c + a [cos ψ, sin ψ] moves at
//! ḣ = [cos ψ, −a sin ψ; sin ψ, a cos ψ] [v, ω]ᵀ, i.e. in the robot's frame
//! (forward, left) at [v, a ω]: the inverse kinematics are v = v_x, ω = v_y / a.

use nalgebra::Vector2;

/// a: how far the control point lies ahead of the axle's centre [m].
///
/// Choice: the paper does not give it; its authors' group controls the
/// Pioneer at a point ahead of the axle (refs. [18], [19]), and 0.15 m is a
/// common value for the 3-DX (inside its 0.267 m swing radius).
pub const CONTROL_POINT_M: f64 = 0.15;

/// The Pioneer's command limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PioneerLimits {
    /// |v| limit [m/s].
    pub max_speed_mps: f64,
    /// |ω| limit [rad/s].
    pub max_yaw_rate_radps: f64,
}

impl Default for PioneerLimits {
    /// 0.75 m/s, the lab's limit (§V-A: "the upper limit for the velocity of the
    /// Pioneer 3-DX robot (0.75 m/s)"), and 300°/s (Adept's data sheet).
    fn default() -> Self {
        Self {
            max_speed_mps: 0.75,
            max_yaw_rate_radps: 300f64.to_radians(),
        }
    }
}

/// (v [m/s], ω [rad/s]) for the control point's velocity reference
/// `reference` = (forward, left) in the robot's frame [m/s]: v = v_x,
/// ω = v_y / a, each clamped to `limits`.
pub fn unicycle_command(
    reference: &Vector2<f64>,
    control_point_m: f64,
    limits: &PioneerLimits,
) -> (f64, f64) {
    let v = reference
        .x
        .clamp(-limits.max_speed_mps, limits.max_speed_mps);
    let omega = (reference.y / control_point_m)
        .clamp(-limits.max_yaw_rate_radps, limits.max_yaw_rate_radps);
    (v, omega)
}

/// The control point, `control_point_m` ahead of the axle's centre
/// `body_centre` along the heading `yaw` (world [m]).
pub fn control_point(body_centre: &Vector2<f64>, yaw: f64, control_point_m: f64) -> Vector2<f64> {
    let (s, c) = yaw.sin_cos();
    body_centre + control_point_m * Vector2::new(c, s)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    #[test]
    fn the_inverse_kinematics_reproduce_the_control_point_s_velocity() {
        let limits = PioneerLimits::default();
        let reference = Vector2::new(0.3, 0.05);
        let (v, omega) = unicycle_command(&reference, CONTROL_POINT_M, &limits);
        assert_eq!(v, 0.3);
        assert!((omega - 0.05 / 0.15).abs() < 1e-15);
        // Forward kinematics of the displaced point over a short step.
        let (c, yaw, dt) = (Vector2::new(1.0, 2.0), 0.7, 1e-6);
        let before = control_point(&c, yaw, CONTROL_POINT_M);
        let moved = c + v * dt * Vector2::new(yaw.cos(), yaw.sin());
        let after = control_point(&moved, yaw + omega * dt, CONTROL_POINT_M);
        let world = (after - before) / dt;
        let (s, co) = yaw.sin_cos();
        let body = Vector2::new(co * world.x + s * world.y, -s * world.x + co * world.y);
        assert!((body - reference).norm() < 1e-6, "{body}");
    }

    #[test]
    fn commands_are_clamped_to_the_limits() {
        let limits = PioneerLimits::default();
        assert_eq!(limits.max_speed_mps, 0.75);
        assert!((limits.max_yaw_rate_radps - 5.235987755982989).abs() < 1e-12);
        let (v, omega) = unicycle_command(&Vector2::new(-2.0, 3.0), 0.15, &limits);
        assert_eq!((v, omega), (-0.75, limits.max_yaw_rate_radps));
    }

    #[test]
    fn the_control_point_is_ahead_along_the_heading() {
        let p = control_point(&Vector2::new(1.0, 1.0), FRAC_PI_2, 0.15);
        assert!((p - Vector2::new(1.0, 1.15)).norm() < 1e-15);
    }
}
