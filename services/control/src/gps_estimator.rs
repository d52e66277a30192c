//! The outdoor vehicle's position and velocity from GPS and the barometer
//! (lidar-tree-avoidance-sdnlc §5–6: the Pixhawk flies on an external u-blox
//! NEO-M8N and "has a barometer to estimate the height").
//!
//! One Kalman filter per world axis on `[p, v]`, predicted each control period
//! with the world-frame acceleration the IMU measures (its accelerometer's
//! specific force rotated by its attitude, less g) and corrected by each GPS fix
//! (x, y) and each barometer reading (z). Choice: the height comes from the
//! barometer only, as in PX4's EKF2 with its default height source; GPS
//! altitude (σ 0.6 m white plus a 0.9 m bias) would put a 1 m flight into the
//! ground. The GPS's slow bias is not observable without another reference: the
//! estimate follows it, as the paper's errors "against GPS" do.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::InputError;

/// The filter's noise model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsEstimatorConfig {
    /// σ of one GPS fix per horizontal axis [m]. Choice: 0.5 m, the NEO-M8N's
    /// fix-to-fix scatter (fleetlab's model: 0.4 m white at its default).
    pub gps_sigma_m: f64,
    /// σ of one barometer reading [m] (the MS5611's 0.1 m).
    pub barometer_sigma_m: f64,
    /// σ of the acceleration the prediction gets wrong (the accelerometer's
    /// errors, vibration) [m/s²]. Choice: 0.2.
    pub acceleration_sigma_mps2: f64,
}

impl Default for GpsEstimatorConfig {
    fn default() -> Self {
        Self {
            gps_sigma_m: 0.5,
            barometer_sigma_m: 0.1,
            acceleration_sigma_mps2: 0.2,
        }
    }
}

impl GpsEstimatorConfig {
    /// Every σ finite and > 0.
    pub fn validate(&self) -> Result<(), InputError> {
        let ok = [
            self.gps_sigma_m,
            self.barometer_sigma_m,
            self.acceleration_sigma_mps2,
        ]
        .iter()
        .all(|s| s.is_finite() && *s > 0.0);
        if ok {
            Ok(())
        } else {
            Err(InputError::NonFinite)
        }
    }
}

/// Initial velocity variance of an axis when its first measurement arrives
/// [(m/s)²]: the vehicle is taken to stand still within 1 m/s.
const INITIAL_VELOCITY_VARIANCE: f64 = 1.0;

/// One axis: state `[p, v]` and its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    state: Vector2<f64>,
    covariance: Matrix2<f64>,
}

impl Axis {
    fn first(position: f64, variance: f64) -> Self {
        Self {
            state: Vector2::new(position, 0.0),
            covariance: Matrix2::new(variance, 0.0, 0.0, INITIAL_VELOCITY_VARIANCE),
        }
    }

    /// Constant acceleration `a` over `dt`, white acceleration noise of
    /// variance `q` (the discrete Wiener-process model).
    fn predict(&mut self, dt: f64, a: f64, q: f64) {
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        self.state = f * self.state + Vector2::new(0.5 * dt * dt, dt) * a;
        let (dt2, dt3, dt4) = (dt * dt, dt * dt * dt, dt * dt * dt * dt);
        let noise = Matrix2::new(dt4 / 4.0, dt3 / 2.0, dt3 / 2.0, dt2) * q;
        self.covariance = f * self.covariance * f.transpose() + noise;
    }

    /// A position measurement of variance `r`.
    fn correct(&mut self, measured: f64, r: f64) {
        let innovation = measured - self.state.x;
        let s = self.covariance[(0, 0)] + r;
        let gain = self.covariance.column(0) / s;
        self.state += gain * innovation;
        let p = self.covariance;
        self.covariance = p - gain * p.row(0);
    }
}

/// The estimate; see the [module documentation](self).
#[derive(Debug, Clone, PartialEq)]
pub struct GpsEstimator {
    config: GpsEstimatorConfig,
    /// x, y (from the first GPS fix), z (from the first barometer reading).
    axes: [Option<Axis>; 3],
    last_t_s: Option<f64>,
}

impl GpsEstimator {
    pub fn new(config: GpsEstimatorConfig) -> Result<Self, InputError> {
        config.validate()?;
        Ok(Self {
            config,
            axes: [None; 3],
            last_t_s: None,
        })
    }

    /// Advances to `t_s` under the world-frame acceleration `acceleration`
    /// (held since the last call). Times must not go back.
    pub fn predict(&mut self, t_s: f64, acceleration: &Vector3<f64>) -> Result<(), InputError> {
        if !(t_s.is_finite() && acceleration.iter().all(|a| a.is_finite())) {
            return Err(InputError::NonFinite);
        }
        let dt = self.last_t_s.map_or(0.0, |last| t_s - last);
        if dt < 0.0 {
            return Err(InputError::InvalidTimeStep(dt));
        }
        self.last_t_s = Some(t_s);
        let q = self.config.acceleration_sigma_mps2.powi(2);
        for (axis, a) in self.axes.iter_mut().zip(acceleration.iter()) {
            if let Some(axis) = axis {
                axis.predict(dt, *a, q);
            }
        }
        Ok(())
    }

    /// A GPS fix: corrects x and y (its altitude is not used).
    pub fn gps(&mut self, position: &Vector3<f64>) -> Result<(), InputError> {
        if !position.iter().all(|p| p.is_finite()) {
            return Err(InputError::NonFinite);
        }
        let r = self.config.gps_sigma_m.powi(2);
        for (axis, measured) in self.axes[..2].iter_mut().zip([position.x, position.y]) {
            match axis {
                Some(axis) => axis.correct(measured, r),
                None => *axis = Some(Axis::first(measured, r)),
            }
        }
        Ok(())
    }

    /// A barometer reading: corrects z.
    pub fn barometer(&mut self, altitude_m: f64) -> Result<(), InputError> {
        if !altitude_m.is_finite() {
            return Err(InputError::NonFinite);
        }
        let r = self.config.barometer_sigma_m.powi(2);
        match &mut self.axes[2] {
            Some(axis) => axis.correct(altitude_m, r),
            none => *none = Some(Axis::first(altitude_m, r)),
        }
        Ok(())
    }

    /// Position and velocity, once every axis has had a measurement.
    pub fn estimate(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let [Some(x), Some(y), Some(z)] = self.axes else {
            return None;
        };
        Some((
            Vector3::new(x.state.x, y.state.x, z.state.x),
            Vector3::new(x.state.y, y.state.y, z.state.y),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A vehicle flying x = 0.5 t, y = 0, z = 1 under white GPS and
    /// barometer noise; the estimate after 20 s.
    fn fly(seed: u64) -> (Vector3<f64>, Vector3<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let gps = Normal::new(0.0, 0.4).unwrap();
        let baro = Normal::new(0.0, 0.1).unwrap();
        let mut estimator = GpsEstimator::new(GpsEstimatorConfig::default()).unwrap();
        for step in 0..=2000 {
            let t = f64::from(step) * 0.01;
            estimator.predict(t, &Vector3::zeros()).unwrap();
            if step % 20 == 0 {
                let truth = Vector3::new(0.5 * t, 0.0, 1.0);
                let noise = Vector3::new(gps.sample(&mut rng), gps.sample(&mut rng), 0.0);
                estimator.gps(&(truth + noise)).unwrap();
            }
            if step % 2 == 0 {
                estimator.barometer(1.0 + baro.sample(&mut rng)).unwrap();
            }
        }
        estimator.estimate().expect("every axis measured")
    }

    #[test]
    fn it_smooths_the_fixes_and_finds_the_velocity() {
        for seed in 0..10 {
            let (position, velocity) = fly(seed);
            assert!((position.x - 10.0).abs() < 0.35, "{seed}: {position}");
            assert!(position.y.abs() < 0.35, "{seed}: {position}");
            assert!((position.z - 1.0).abs() < 0.06, "{seed}: {position}");
            assert!((velocity.x - 0.5).abs() < 0.2, "{seed}: {velocity}");
            assert!(velocity.y.abs() < 0.2 && velocity.z.abs() < 0.1);
        }
    }

    #[test]
    fn the_commanded_acceleration_carries_it_between_fixes() {
        let mut estimator = GpsEstimator::new(GpsEstimatorConfig::default()).unwrap();
        estimator.predict(0.0, &Vector3::zeros()).unwrap();
        estimator.gps(&Vector3::zeros()).unwrap();
        estimator.barometer(0.0).unwrap();
        let up = Vector3::new(0.0, 0.0, 2.0);
        for step in 1..=50 {
            estimator.predict(f64::from(step) * 0.01, &up).unwrap();
        }
        let (position, velocity) = estimator.estimate().unwrap();
        assert!((velocity.z - 1.0).abs() < 1e-9 && (position.z - 0.25).abs() < 1e-9);
    }

    #[test]
    fn nothing_until_each_axis_is_measured_and_bad_inputs_are_refused() {
        let mut estimator = GpsEstimator::new(GpsEstimatorConfig::default()).unwrap();
        estimator.gps(&Vector3::new(1.0, 2.0, 3.0)).unwrap();
        assert_eq!(estimator.estimate(), None, "no height yet");
        estimator.barometer(0.5).unwrap();
        assert_eq!(
            estimator.estimate().map(|(p, _)| p),
            Some(Vector3::new(1.0, 2.0, 0.5))
        );
        assert_eq!(estimator.barometer(f64::NAN), Err(InputError::NonFinite));
        estimator.predict(1.0, &Vector3::zeros()).unwrap();
        assert!(matches!(
            estimator.predict(0.5, &Vector3::zeros()),
            Err(InputError::InvalidTimeStep(_))
        ));
    }
}
