//! Velocity and attitude-rate estimates from pose samples alone.
//!
//! Motion capture gives pose, not velocity, so each of the six pose channels
//! (x, y, z, roll, pitch, yaw) runs an alpha-beta filter: predict
//! `x̂ ← x̂ + v̂·T`, then correct with the residual `r = z − x̂` as
//! `x̂ ← x̂ + α·r`, `v̂ ← v̂ + β·r/T`, where `T` is the time since the last
//! valid sample. Angle residuals and estimates are wrapped to (−π, π].
//!
//! An invalid sample (`None`, e.g. mocap lost track, or any non-finite value)
//! holds the last estimate unchanged; the elapsed time accumulates so that the
//! next valid sample is predicted across the whole gap.
//! [`PoseEstimator::time_since_valid_pose_s`] tells a failsafe how stale it is.

use nalgebra::Vector3;

use crate::{InputError, wrap_angle};

/// A measured pose: world position [m] and ZYX Euler attitude [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position_m: Vector3<f64>,
    /// (roll φ, pitch θ, yaw ψ) with `R = Rz(ψ)·Ry(θ)·Rx(φ)`.
    pub roll_pitch_yaw_rad: Vector3<f64>,
}

impl Pose {
    pub fn new(position_m: Vector3<f64>, roll_pitch_yaw_rad: Vector3<f64>) -> Self {
        Self {
            position_m,
            roll_pitch_yaw_rad,
        }
    }

    /// A pose from a world-from-body rotation quaternion.
    pub fn from_quaternion(
        position_m: Vector3<f64>,
        attitude: &nalgebra::UnitQuaternion<f64>,
    ) -> Self {
        let (roll, pitch, yaw) = attitude.euler_angles();
        Self::new(position_m, Vector3::new(roll, pitch, yaw))
    }

    pub fn is_finite(&self) -> bool {
        self.position_m
            .iter()
            .chain(self.roll_pitch_yaw_rad.iter())
            .all(|value| value.is_finite())
    }
}

/// Alpha-beta filter gains, `0 < α ≤ 1`, `0 < β ≤ 2`, `4 − 2α − β > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaBetaGains {
    pub alpha: f64,
    pub beta: f64,
}

impl AlphaBetaGains {
    /// The tracking-index-optimal β for a given α (Kalata):
    /// `β = 2·(2 − α) − 4·√(1 − α)`.
    pub fn optimal_for_alpha(alpha: f64) -> Self {
        Self {
            alpha,
            beta: 2.0 * (2.0 - alpha) - 4.0 * (1.0 - alpha).sqrt(),
        }
    }
}

/// Estimator gains for the translation and rotation channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimatorConfig {
    pub translation: AlphaBetaGains,
    pub rotation: AlphaBetaGains,
}

impl Default for PoseEstimatorConfig {
    /// Tuned for 100 Hz mocap with 2 mm / 0.1° noise: α = 0.3 on position
    /// (velocity noise ≈ 0.075·σ/T ≈ 0.015 m/s, which the outer loop's Kd and the
    /// inner loop's gain would otherwise turn into torque chatter), α = 0.5 on
    /// attitude (less lag for the inner loop's rate damping).
    fn default() -> Self {
        Self {
            translation: AlphaBetaGains::optimal_for_alpha(0.3),
            rotation: AlphaBetaGains::optimal_for_alpha(0.5),
        }
    }
}

/// The estimated state: pose and its time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    pub pose: Pose,
    /// World-frame velocity [m/s].
    pub velocity_mps: Vector3<f64>,
    /// Euler angle rates (φ̇, θ̇, ψ̇) [rad/s].
    pub euler_rates_radps: Vector3<f64>,
}

impl PoseEstimate {
    /// Body angular rates (p, q, r) [rad/s] from the Euler rates (ZYX kinematics).
    pub fn body_rates_radps(&self) -> Vector3<f64> {
        let (roll, pitch) = (
            self.pose.roll_pitch_yaw_rad.x,
            self.pose.roll_pitch_yaw_rad.y,
        );
        let (roll_rate, pitch_rate, yaw_rate) = (
            self.euler_rates_radps.x,
            self.euler_rates_radps.y,
            self.euler_rates_radps.z,
        );
        Vector3::new(
            roll_rate - pitch.sin() * yaw_rate,
            roll.cos() * pitch_rate + roll.sin() * pitch.cos() * yaw_rate,
            -roll.sin() * pitch_rate + roll.cos() * pitch.cos() * yaw_rate,
        )
    }
}

/// Alpha-beta pose estimator; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct PoseEstimator {
    config: PoseEstimatorConfig,
    estimate: Option<PoseEstimate>,
    time_since_valid_pose_s: f64,
}

impl PoseEstimator {
    pub fn new(config: PoseEstimatorConfig) -> Self {
        Self {
            config,
            estimate: None,
            time_since_valid_pose_s: 0.0,
        }
    }

    /// Feeds one sample, `dt_s` after the previous call (valid or not). The first
    /// valid sample initialises the estimate at rest. Returns the estimate, `None`
    /// before any valid sample, or an error (state untouched) if `dt_s` is not
    /// finite and > 0.
    pub fn update(
        &mut self,
        sample: Option<&Pose>,
        dt_s: f64,
    ) -> Result<Option<&PoseEstimate>, InputError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(InputError::InvalidTimeStep(dt_s));
        }
        self.time_since_valid_pose_s += dt_s;
        let Some(pose) = sample.filter(|pose| pose.is_finite()) else {
            return Ok(self.estimate.as_ref());
        };
        let elapsed = self.time_since_valid_pose_s;
        self.time_since_valid_pose_s = 0.0;
        let estimate = match self.estimate {
            Some(mut estimate) => {
                let PoseEstimatorConfig {
                    translation,
                    rotation,
                } = self.config;
                for axis in 0..3 {
                    let (position, velocity) = alpha_beta(
                        translation,
                        estimate.pose.position_m[axis],
                        estimate.velocity_mps[axis],
                        pose.position_m[axis],
                        elapsed,
                        |residual| residual,
                    );
                    estimate.pose.position_m[axis] = position;
                    estimate.velocity_mps[axis] = velocity;
                    let (angle, rate) = alpha_beta(
                        rotation,
                        estimate.pose.roll_pitch_yaw_rad[axis],
                        estimate.euler_rates_radps[axis],
                        pose.roll_pitch_yaw_rad[axis],
                        elapsed,
                        wrap_angle,
                    );
                    estimate.pose.roll_pitch_yaw_rad[axis] = wrap_angle(angle);
                    estimate.euler_rates_radps[axis] = rate;
                }
                estimate
            }
            None => PoseEstimate {
                pose: Pose::new(pose.position_m, pose.roll_pitch_yaw_rad.map(wrap_angle)),
                velocity_mps: Vector3::zeros(),
                euler_rates_radps: Vector3::zeros(),
            },
        };
        self.estimate = Some(estimate);
        Ok(self.estimate.as_ref())
    }

    pub fn estimate(&self) -> Option<&PoseEstimate> {
        self.estimate.as_ref()
    }

    /// Simulated time since the last valid sample [s].
    pub fn time_since_valid_pose_s(&self) -> f64 {
        self.time_since_valid_pose_s
    }

    /// Forgets the estimate; the next valid sample re-initialises it at rest.
    pub fn reset(&mut self) {
        self.estimate = None;
        self.time_since_valid_pose_s = 0.0;
    }
}

fn alpha_beta(
    gains: AlphaBetaGains,
    value: f64,
    rate: f64,
    measurement: f64,
    elapsed_s: f64,
    residual_map: impl Fn(f64) -> f64,
) -> (f64, f64) {
    let predicted = value + rate * elapsed_s;
    let residual = residual_map(measurement - predicted);
    (
        predicted + gains.alpha * residual,
        rate + gains.beta * residual / elapsed_s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn pose_at(x: f64, yaw: f64) -> Pose {
        Pose::new(Vector3::new(x, 0.0, 0.0), Vector3::new(0.0, 0.0, yaw))
    }

    #[test]
    fn converges_to_constant_velocity_without_lag() {
        let mut estimator = PoseEstimator::new(PoseEstimatorConfig::default());
        for step in 0..200 {
            let t = step as f64 * DT;
            estimator
                .update(Some(&pose_at(1.5 * t, 0.3 * t)), DT)
                .unwrap();
        }
        let estimate = estimator.estimate().unwrap();
        assert!((estimate.velocity_mps.x - 1.5).abs() < 1e-6);
        assert!((estimate.pose.position_m.x - 1.5 * 1.99).abs() < 1e-6);
        assert!((estimate.euler_rates_radps.z - 0.3).abs() < 1e-6);
    }

    #[test]
    fn yaw_rate_is_continuous_across_the_wrap() {
        let mut estimator = PoseEstimator::new(PoseEstimatorConfig::default());
        for step in 0..400 {
            // 2 rad/s through ±π at t ≈ 1.57 s.
            estimator
                .update(Some(&pose_at(0.0, wrap_angle(2.0 * step as f64 * DT))), DT)
                .unwrap();
            let rate = estimator.estimate().unwrap().euler_rates_radps.z;
            if step > 100 {
                assert!((rate - 2.0).abs() < 1e-6, "step {step}: {rate}");
            }
        }
    }

    #[test]
    fn invalid_samples_hold_the_estimate_and_the_gap_is_bridged() {
        let mut estimator = PoseEstimator::new(PoseEstimatorConfig::default());
        for step in 0..200 {
            estimator
                .update(Some(&pose_at(step as f64 * DT, 0.0)), DT)
                .unwrap();
        }
        let held = *estimator.estimate().unwrap();
        let mut not_finite = pose_at(0.0, 0.0);
        not_finite.position_m.y = f64::NAN;
        assert_eq!(estimator.update(None, DT), Ok(Some(&held)));
        assert_eq!(estimator.update(Some(&not_finite), DT), Ok(Some(&held)));
        assert!(estimator.update(None, 0.0).is_err());
        assert!((estimator.time_since_valid_pose_s() - 2.0 * DT).abs() < 1e-12);
        // The next valid sample lies on the same 1 m/s line, 3 ticks later.
        let resumed = *estimator
            .update(Some(&pose_at(202.0 * DT, 0.0)), DT)
            .unwrap()
            .unwrap();
        assert!((resumed.velocity_mps.x - 1.0).abs() < 1e-6);
        assert!((resumed.pose.position_m.x - 2.02).abs() < 1e-6);
        assert_eq!(estimator.time_since_valid_pose_s(), 0.0);
    }

    #[test]
    fn body_rates_equal_euler_rates_when_level() {
        let estimate = PoseEstimate {
            pose: pose_at(0.0, 1.0),
            velocity_mps: Vector3::zeros(),
            euler_rates_radps: Vector3::new(0.1, 0.2, 0.3),
        };
        assert!((estimate.body_rates_radps() - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
    }

    #[test]
    fn quaternion_pose_uses_zyx_euler_angles() {
        let attitude = nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.2, 2.0);
        let pose = Pose::from_quaternion(Vector3::zeros(), &attitude);
        assert!((pose.roll_pitch_yaw_rad - Vector3::new(0.1, -0.2, 2.0)).norm() < 1e-12);
    }
}
