//! GNSS position estimate (u-blox NEO-M8N-like), in the world frame.
//!
//! lidar-tree-avoidance-sdnlc §5 flies outdoors on an external u-blox NEO-M8N "with an
//! accuracy in the range of 0.6 m and 0.9 m", and §6 judges its tracking errors against
//! that precision. The fix is modelled as `truth + b(t) + w`: a slowly varying bias `b`
//! per axis (first-order Gauss–Markov, [`GaussMarkov`], the standard model of
//! multipath/atmospheric error) plus white noise `w`. The fix is expressed directly in
//! the world frame (a local ENU tangent plane: x east, y north, z up), so no geodetic
//! conversion is involved.

use nalgebra::{Isometry3, Point3, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, require};
use crate::noise::GaussMarkov;

/// GNSS configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct GpsConfig {
    /// Fix rate (Hz). Default 5, the NEO-M8N's update rate with concurrent GNSS as
    /// configured by PX4/ArduPilot on a Pixhawk.
    pub rate_hz: u32,
    /// Stationary σ of the bias per axis (m). Default (0.6, 0.6, 0.9).
    pub bias_sigma_m: Vector3<f64>,
    /// Correlation time of the bias (s). Default 60 s.
    pub bias_tau_s: f64,
    /// White-noise σ per axis (m). Default (0.4, 0.4, 0.6). With the bias this gives
    /// 0.72 m per horizontal axis, inside the paper's 0.6–0.9 m; vertical is ≈1.5×
    /// worse, as usual for GNSS.
    pub white_sigma_m: Vector3<f64>,
    /// Antenna position in the body frame (m). Default: at the body origin.
    pub antenna_offset_m: Vector3<f64>,
}

impl Default for GpsConfig {
    fn default() -> Self {
        Self {
            rate_hz: 5,
            bias_sigma_m: Vector3::new(0.6, 0.6, 0.9),
            bias_tau_s: 60.0,
            white_sigma_m: Vector3::new(0.4, 0.4, 0.6),
            antenna_offset_m: Vector3::zeros(),
        }
    }
}

/// One GNSS fix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsFix {
    /// Sim time of the fix (ns).
    pub stamp_ns: u64,
    /// Estimated antenna position in the world frame (m).
    pub position: Point3<f64>,
}

/// A GNSS receiver.
#[derive(Clone, Debug)]
pub struct Gps {
    config: GpsConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    bias: [GaussMarkov; 3],
    white: [Normal<f64>; 3],
    last_ns: Option<u64>,
}

impl Gps {
    /// A receiver with `config`, drawing from `rng` (e.g. `noise::stream(seed, "gps/drone-1")`).
    pub fn new(config: GpsConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "gps";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(
            config.bias_sigma_m.min() >= 0.0,
            S,
            "bias_sigma_m",
            "must be ≥ 0",
        )?;
        require(
            config.white_sigma_m.min() >= 0.0,
            S,
            "white_sigma_m",
            "must be ≥ 0",
        )?;
        require(config.bias_tau_s > 0.0, S, "bias_tau_s", "must be > 0")?;
        let b = |i: usize| GaussMarkov::new(config.bias_sigma_m[i], config.bias_tau_s);
        let w = |i: usize| Normal::new(0.0, config.white_sigma_m[i]).expect("validated σ");
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            bias: [b(0), b(1), b(2)],
            white: [w(0), w(1), w(2)],
            last_ns: None,
            config,
            rng,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GpsConfig {
        &self.config
    }

    /// The current bias (m), once a fix has been taken.
    pub fn bias(&self) -> Option<Vector3<f64>> {
        Some(Vector3::new(
            self.bias[0].value()?,
            self.bias[1].value()?,
            self.bias[2].value()?,
        ))
    }

    /// Measures the antenna of the body whose true pose is `truth` at `now_ns`.
    pub fn sample(&mut self, now_ns: u64, truth: &Isometry3<f64>) -> GpsFix {
        self.schedule.advance(now_ns);
        let dt_s = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        let antenna = truth * Point3::from(self.config.antenna_offset_m);
        let error = Vector3::from_fn(|i, _| {
            self.bias[i].step(dt_s, &mut self.rng) + self.white[i].sample(&mut self.rng)
        });
        GpsFix {
            stamp_ns: now_ns,
            position: antenna + error,
        }
    }
}

impl Sensor for Gps {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::stream;
    use nalgebra::{Translation3, UnitQuaternion};

    const PERIOD_NS: u64 = 200_000_000;

    fn errors(config: GpsConfig, n: u64) -> Vec<Vector3<f64>> {
        let truth = Isometry3::from_parts(
            Translation3::new(10.0, 5.0, 3.0),
            UnitQuaternion::identity(),
        );
        let mut gps = Gps::new(config, stream(21, "gps/drone-1")).unwrap();
        (0..n)
            .map(|k| gps.sample(k * PERIOD_NS, &truth).position - Point3::new(10.0, 5.0, 3.0))
            .collect()
    }

    #[test]
    fn gps_error_has_the_combined_bias_and_white_sigma() {
        // A short τ so that 100k fixes span many correlation times.
        let config = GpsConfig {
            bias_tau_s: 1.0,
            ..Default::default()
        };
        let expected = config
            .bias_sigma_m
            .zip_map(&config.white_sigma_m, |b, w| b.hypot(w));
        let e = errors(config, 100_000);
        for i in 0..3 {
            let n = e.len() as f64;
            let mean = e.iter().map(|v| v[i]).sum::<f64>() / n;
            let std = (e.iter().map(|v| (v[i] - mean).powi(2)).sum::<f64>() / n).sqrt();
            assert!(mean.abs() < 0.03, "axis {i}: mean {mean}");
            assert!(
                (std / expected[i] - 1.0).abs() < 0.03,
                "axis {i}: std {std}"
            );
        }
        assert!(
            (0.6..=0.9).contains(&expected.x),
            "horizontal σ {} outside the paper's range",
            expected.x
        );
    }

    #[test]
    fn the_gps_bias_varies_slowly_between_fixes() {
        // Bias only: successive fixes 0.2 s apart with τ = 60 s differ by σ√(2(1−φ)) ≈ 0.05 m.
        let config = GpsConfig {
            white_sigma_m: Vector3::zeros(),
            ..Default::default()
        };
        let e = errors(config, 3_000);
        let steps: Vec<f64> = e.windows(2).map(|w| (w[1].x - w[0].x).abs()).collect();
        let rms = (steps.iter().map(|s| s * s).sum::<f64>() / steps.len() as f64).sqrt();
        let phi = (-0.2f64 / 60.0).exp();
        let expected = 0.6 * (2.0 * (1.0 - phi)).sqrt();
        assert!(
            (rms / expected - 1.0).abs() < 0.1,
            "step rms {rms} vs {expected}"
        );
    }

    #[test]
    fn the_gps_measures_the_antenna_not_the_body_origin() {
        let config = GpsConfig {
            bias_sigma_m: Vector3::zeros(),
            white_sigma_m: Vector3::zeros(),
            antenna_offset_m: Vector3::new(0.1, 0.0, 0.2),
            ..Default::default()
        };
        let mut gps = Gps::new(config, stream(1, "gps/ugv")).unwrap();
        let pose = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let fix = gps.sample(0, &pose);
        assert!((fix.position - Point3::new(1.0, 2.1, 0.2)).norm() < 1e-12);
        assert_eq!(gps.bias(), Some(Vector3::zeros()));
    }
}
