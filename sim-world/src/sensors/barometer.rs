//! Barometric altimeter (the Pixhawk's MS5611: lidar-tree-avoidance-sdnlc §5, "a
//! barometer to estimate the height"), as an altitude in the world frame.
//!
//! The reading is `z + b(t) + w`: a slowly drifting bias `b` (first-order
//! Gauss–Markov, [`GaussMarkov`]: weather, temperature and the rotors' downwash
//! move a barometer's zero by decimetres over minutes) plus white noise `w`. The
//! altitude is the body origin's height above the world's z = 0 (the take-off
//! point's pressure level).

use nalgebra::Isometry3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, require};
use crate::noise::GaussMarkov;

/// Barometer configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct BarometerConfig {
    /// Sample rate (Hz). Default 50.
    pub rate_hz: u32,
    /// White-noise σ (m). Default 0.1 (0.012 mbar, the MS5611's resolution at
    /// its highest oversampling).
    pub white_sigma_m: f64,
    /// Stationary σ of the drift (m). Default 0.1.
    pub bias_sigma_m: f64,
    /// Correlation time of the drift (s). Default 120.
    pub bias_tau_s: f64,
}

impl Default for BarometerConfig {
    fn default() -> Self {
        Self {
            rate_hz: 50,
            white_sigma_m: 0.1,
            bias_sigma_m: 0.1,
            bias_tau_s: 120.0,
        }
    }
}

/// One altitude reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltitudeReading {
    /// Sim time of the reading (ns).
    pub stamp_ns: u64,
    /// Altitude (m).
    pub altitude_m: f64,
}

/// A barometric altimeter.
#[derive(Clone, Debug)]
pub struct Barometer {
    schedule: Schedule,
    rng: ChaCha8Rng,
    bias: GaussMarkov,
    white: Normal<f64>,
    last_ns: Option<u64>,
}

impl Barometer {
    /// An altimeter with `config`, drawing from `rng`.
    pub fn new(config: BarometerConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "barometer";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(
            config.white_sigma_m >= 0.0 && config.white_sigma_m.is_finite(),
            S,
            "white_sigma_m",
            "must be finite and ≥ 0",
        )?;
        require(
            config.bias_sigma_m >= 0.0 && config.bias_sigma_m.is_finite(),
            S,
            "bias_sigma_m",
            "must be finite and ≥ 0",
        )?;
        require(config.bias_tau_s > 0.0, S, "bias_tau_s", "must be > 0")?;
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            bias: GaussMarkov::new(config.bias_sigma_m, config.bias_tau_s),
            white: Normal::new(0.0, config.white_sigma_m).expect("validated σ"),
            last_ns: None,
            rng,
        })
    }

    /// Measures the body whose true pose is `truth` at `now_ns`.
    pub fn sample(&mut self, now_ns: u64, truth: &Isometry3<f64>) -> AltitudeReading {
        self.schedule.advance(now_ns);
        let dt_s = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        let error = self.bias.step(dt_s, &mut self.rng) + self.white.sample(&mut self.rng);
        AltitudeReading {
            stamp_ns: now_ns,
            altitude_m: truth.translation.vector.z + error,
        }
    }
}

impl Sensor for Barometer {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::stream;
    use nalgebra::Translation3;

    #[test]
    fn readings_scatter_about_the_true_altitude_at_the_configured_spread() {
        let mut baro = Barometer::new(BarometerConfig::default(), stream(3, "baro/x")).unwrap();
        let truth = Isometry3::from_parts(Translation3::new(1.0, 2.0, 1.5), Default::default());
        let n = 5_000;
        let errors: Vec<f64> = (0..n)
            .map(|i| baro.sample(i * 20_000_000, &truth).altitude_m - 1.5)
            .collect();
        let mean = errors.iter().sum::<f64>() / n as f64;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        // 100 s of a 120 s drift: the mean wanders by about its σ; the spread
        // about it is the white noise's.
        assert!(mean.abs() < 0.4, "{mean}");
        assert!((0.08..0.16).contains(&sd), "{sd}");
    }

    #[test]
    fn a_bad_config_names_its_field() {
        let bad = BarometerConfig {
            white_sigma_m: f64::NAN,
            ..BarometerConfig::default()
        };
        let err = Barometer::new(bad, stream(1, "baro/x")).unwrap_err();
        assert_eq!(err.field, "white_sigma_m");
    }
}
