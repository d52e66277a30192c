//! Differential-drive ground robots (QBot 2e, Pioneer 3-DX), planar, on the floor.
//!
//! Source: uav-ugv-leader-follower, §3.2.2, eq. 3.5–3.8: the unicycle kinematics
//! ẋ = v cos φ, ẏ = v sin φ, φ̇ = ω (eq. 3.5) with rim speeds v_R,L = v ± l·ω (eq. 3.6)
//! and wheel rates ω_R,L = v_R,L / R (eq. 3.7); eq. 3.8 is their composition (its L is
//! eq. 3.6's l). φ is measured from world +x, counter-clockwise (REP 103 yaw).
//!
//! The paper's robots do not change wheel speed instantly (it reports the QBot 2e
//! hitting an obstacle because it "did not have enough time to decelerate"), so each
//! wheel's rim speed follows its set-point with a first-order lag. With equal lags on
//! both wheels, the ratio v_R/v_L is constant after a step, so the path's curvature is
//! that of the set-points from the first instant.

use nalgebra::{UnitQuaternion, Vector2, Vector3};

use super::{BodyShape, Pose, VehicleState};
use crate::integrator::rk4_step;

/// State vector: x, y, heading φ, right and left rim speeds [m/s].
type DiffDriveVector = nalgebra::SVector<f64, 5>;

/// Differential-drive parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffDriveParams {
    /// Wheel radius R [m] (eq. 3.7).
    pub wheel_radius: f64,
    /// Half axle length l: axle centre to each wheel [m] (eq. 3.6).
    pub half_axle: f64,
    /// Largest rim speed of either wheel [m/s]; also the top linear speed.
    pub max_wheel_speed: f64,
    /// Largest yaw rate [rad/s].
    pub max_yaw_rate: f64,
    /// Wheel-speed first-order time constant [s].
    pub wheel_time_constant: f64,
    /// Collision volume.
    pub shape: BodyShape,
}

impl DiffDriveParams {
    /// Quanser QBot 2e (Kobuki base). The paper gives only its 35 cm diameter; wheel
    /// radius 35 mm, wheel track 0.235 m, 0.7 m/s and 180°/s are Quanser's published
    /// figures. The 0.15 s wheel lag is a choice (≈ 4.7 m/s² initial acceleration).
    pub fn qbot2e() -> Self {
        Self {
            wheel_radius: 0.035,
            half_axle: 0.235 / 2.0,
            max_wheel_speed: 0.7,
            max_yaw_rate: std::f64::consts::PI,
            wheel_time_constant: 0.15,
            shape: BodyShape {
                radius: 0.175,
                height: 0.27,
            },
        }
    }

    /// Adept MobileRobots Pioneer 3-DX (ugv-uav-path-following-landing). Speed limited
    /// to 0.75 m/s as configured for the lab (hardware: 1.2 m/s); 195 mm wheels,
    /// 0.33 m wheel track, 300°/s, swing radius 0.267 m, 0.237 m tall (Adept's data
    /// sheet). The 0.25 s wheel lag (heavier, 9 kg robot) is a choice.
    pub fn pioneer3dx() -> Self {
        Self {
            wheel_radius: 0.0975,
            half_axle: 0.165,
            max_wheel_speed: 0.75,
            max_yaw_rate: 300f64.to_radians(),
            wheel_time_constant: 0.25,
            shape: BodyShape {
                radius: 0.267,
                height: 0.237,
            },
        }
    }

    /// The physical envelope of a (v, ω) command (see [`super::ENVELOPE_MARGIN`]):
    /// |v| and |ω| within margin × the top speed and yaw rate.
    pub fn admits_unicycle(&self, v: f64, omega: f64) -> bool {
        let m = super::ENVELOPE_MARGIN;
        v.abs() <= m * self.max_wheel_speed && omega.abs() <= m * self.max_yaw_rate
    }

    /// The physical envelope of wheel-rate commands: each rim speed (eq. 3.7)
    /// within margin × the top wheel speed.
    pub fn admits_wheel_rates(&self, right: f64, left: f64) -> bool {
        let max = super::ENVELOPE_MARGIN * self.max_wheel_speed / self.wheel_radius;
        right.abs() <= max && left.abs() <= max
    }

    /// Rim-speed set-points (v_R, v_L) for a (v, ω) command, eq. 3.6, within limits:
    /// ω is clipped to the yaw-rate limit, then both wheels are scaled down together
    /// so that neither exceeds its top speed (the turn radius is kept).
    pub fn wheel_setpoints(&self, v: f64, omega: f64) -> Vector2<f64> {
        let omega = omega.clamp(-self.max_yaw_rate, self.max_yaw_rate);
        let rims = Vector2::new(v + self.half_axle * omega, v - self.half_axle * omega);
        let excess = rims.amax() / self.max_wheel_speed;
        if excess > 1.0 { rims / excess } else { rims }
    }

    /// (v, ω) from rim speeds: the inverse of eq. 3.6.
    pub fn unicycle(&self, rims: &Vector2<f64>) -> (f64, f64) {
        (
            0.5 * (rims[0] + rims[1]),
            (rims[0] - rims[1]) / (2.0 * self.half_axle),
        )
    }
}

/// A differential-drive robot.
#[derive(Debug, Clone)]
pub struct DiffDrive {
    params: DiffDriveParams,
    state: DiffDriveVector,
    setpoint: Vector2<f64>,
}

impl DiffDrive {
    /// A robot at rest at `pose` (its height is ignored: it stands on the floor).
    pub fn new(params: DiffDriveParams, pose: Pose) -> Self {
        let p = pose.position;
        Self {
            params,
            state: DiffDriveVector::new(p.x, p.y, pose.yaw, 0.0, 0.0),
            setpoint: Vector2::zeros(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &DiffDriveParams {
        &self.params
    }

    /// Current rim speeds (v_R, v_L) [m/s].
    pub fn rim_speeds(&self) -> Vector2<f64> {
        Vector2::new(self.state[3], self.state[4])
    }

    /// Holds a (v, ω) command.
    pub(super) fn set_unicycle(&mut self, v: f64, omega: f64) {
        self.setpoint = self.params.wheel_setpoints(v, omega);
    }

    /// Holds wheel-rate commands [rad/s] (eq. 3.7: v = ω_wheel·R), same limits.
    pub(super) fn set_wheel_rates(&mut self, right: f64, left: f64) {
        let r = self.params.wheel_radius;
        let (v, omega) = self.params.unicycle(&Vector2::new(right * r, left * r));
        self.set_unicycle(v, omega);
    }

    /// The common kinematic state (always level, on the floor at z = 0).
    pub fn vehicle_state(&self) -> VehicleState {
        let s = &self.state;
        let (v, omega) = self.params.unicycle(&self.rim_speeds());
        VehicleState {
            position: Vector3::new(s[0], s[1], 0.0),
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, s[2]),
            linear_velocity: Vector3::new(v * s[2].cos(), v * s[2].sin(), 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, omega),
        }
    }

    /// One RK4 step of `h` seconds of eq. 3.5/3.6 with lagged wheels.
    pub(super) fn step(&mut self, h: f64) {
        let p = self.params;
        let sp = self.setpoint;
        self.state = rk4_step(0.0, &self.state, h, |_, s| {
            let (v, omega) = p.unicycle(&Vector2::new(s[3], s[4]));
            DiffDriveVector::new(
                v * s[2].cos(),
                v * s[2].sin(),
                omega,
                (sp[0] - s[3]) / p.wheel_time_constant,
                (sp[1] - s[4]) / p.wheel_time_constant,
            )
        });
    }

    /// Moves the robot out of a contact by `depth` along the horizontal part of the
    /// unit `normal`. The wheels keep turning (they slip against the obstacle).
    pub(super) fn push_out(&mut self, normal: &Vector3<f64>, depth: f64) {
        let n = Vector2::new(normal.x, normal.y);
        let len = n.norm();
        if len > 0.0 {
            let d = n / len * depth;
            self.state[0] += d.x;
            self.state[1] += d.y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_speeds_drive_the_circle_of_radius_l_times_sum_over_difference() {
        let p = DiffDriveParams::qbot2e();
        let (vr, vl) = (0.3, 0.1);
        let radius = p.half_axle * (vr + vl) / (vr - vl);
        let mut r = DiffDrive::new(p, Pose::default());
        r.set_wheel_rates(vr / p.wheel_radius, vl / p.wheel_radius);
        // Left turn (v_R > v_L) from the origin heading +x: centre at (0, radius).
        let centre = Vector3::new(0.0, radius, 0.0);
        for _ in 0..10_000 {
            r.step(1e-3);
            let d = (r.vehicle_state().position - centre).norm();
            assert!((d - radius).abs() < 1e-9, "distance {d} vs {radius}");
        }
        // And it did go round: 10 s at ω = 0.2/(2l) ≈ 0.85 rad/s is more than a lap.
        assert!(r.state[2] > 2.0 * std::f64::consts::PI);
        assert!((r.vehicle_state().angular_velocity.z - 0.2 / (2.0 * p.half_axle)).abs() < 1e-9);
    }

    #[test]
    fn a_straight_command_is_limited_to_the_top_speed() {
        let mut r = DiffDrive::new(DiffDriveParams::qbot2e(), Pose::default());
        r.set_unicycle(5.0, 0.0);
        for _ in 0..5000 {
            r.step(1e-3);
        }
        let st = r.vehicle_state();
        assert!((st.linear_velocity.x - 0.7).abs() < 1e-9);
        assert!(st.position.y.abs() < 1e-12);
    }

    #[test]
    fn wheel_saturation_keeps_the_turn_radius() {
        let p = DiffDriveParams::pioneer3dx();
        let sp = p.wheel_setpoints(1.0, 1.0);
        assert!((sp.amax() - 0.75).abs() < 1e-12);
        let (v, omega) = p.unicycle(&sp);
        assert!((v / omega - 1.0).abs() < 1e-12);
    }

    #[test]
    fn yaw_rate_is_limited() {
        let p = DiffDriveParams::qbot2e();
        let (_, omega) = p.unicycle(&p.wheel_setpoints(0.0, 10.0));
        assert!((omega - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn wheel_speeds_lag_their_set_points_with_the_documented_time_constant() {
        let p = DiffDriveParams::qbot2e();
        let mut r = DiffDrive::new(p, Pose::default());
        r.set_unicycle(0.5, 0.0);
        for _ in 0..150 {
            r.step(1e-3);
        }
        let expected = 0.5 * (1.0 - (-1.0f64).exp());
        assert!((r.rim_speeds()[0] - expected).abs() < 1e-9);
    }
}
