//! The accelerometer of a flight controller's IMU: the specific force in the body
//! frame, `Rᵀ·(a + g·ẑ)`, with `a` the body's acceleration over the last sample
//! interval (the world's velocities differenced). It reads `+g` upwards at rest,
//! on the ground or hovering. Its errors are not modelled, like the IMU's
//! attitude the world publishes.

use nalgebra::{UnitQuaternion, Vector3};

/// An accelerometer; see the [module documentation](self).
#[derive(Debug, Clone, PartialEq)]
pub struct Accelerometer {
    gravity_mps2: f64,
    last: Option<(u64, Vector3<f64>)>,
}

impl Accelerometer {
    pub fn new(gravity_mps2: f64) -> Self {
        Self {
            gravity_mps2,
            last: None,
        }
    }

    /// The specific force (body frame, m/s²) at `now_ns` of a body with world
    /// velocity `velocity` and attitude `orientation` (body → world). The first
    /// sample, with no interval behind it, reads the body at rest.
    pub fn sample(
        &mut self,
        now_ns: u64,
        velocity: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        let acceleration = match self.last {
            Some((then_ns, before)) if now_ns > then_ns => {
                (velocity - before) / ((now_ns - then_ns) as f64 * 1e-9)
            }
            _ => Vector3::zeros(),
        };
        self.last = Some((now_ns, *velocity));
        orientation.inverse() * (acceleration + Vector3::z() * self.gravity_mps2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_reads_g_up_at_rest_and_the_acceleration_in_the_body_frame() {
        let mut imu = Accelerometer::new(9.81);
        let level = UnitQuaternion::identity();
        let at_rest = imu.sample(0, &Vector3::zeros(), &level);
        assert!((at_rest - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
        // 1 m/s² along world x, seen by a body yawed 90°: along its −y.
        let yawed = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let f = imu.sample(10_000_000, &Vector3::new(0.01, 0.0, 0.0), &yawed);
        assert!((f - Vector3::new(0.0, -1.0, 9.81)).norm() < 1e-9, "{f}");
    }
}
