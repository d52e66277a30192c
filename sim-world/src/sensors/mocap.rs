//! Motion-capture pose of a rigid body (OptiTrack-like).
//!
//! Both labs track their vehicles with OptiTrack (uav-ugv-leader-follower §3.3, six
//! cameras, "accuracy of 2 mm"; ugv-uav-path-following-landing §II, eight cameras). The
//! pose is reported in the world frame with Gaussian position noise, a small random
//! rotation, and losses: independent per-frame dropouts and optional occlusion bursts
//! (a marker set hidden for an exponentially distributed time). A lost frame is still
//! reported, as an explicit [`MocapReading::Lost`], because the papers' mission logic
//! reacts to tracking loss ("if OptiTrack … fails to recognize the cars, the QDrone
//! Commander model is instantly canceled", uav-ugv-leader-follower §3.3).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp, Normal};

use super::{ConfigError, Schedule, Sensor, require};

/// Motion-capture configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct MocapConfig {
    /// Frame rate (Hz). Default 120, OptiTrack's usual tracking rate.
    pub rate_hz: u32,
    /// Per-axis position noise σ (m). Default 0.002: the "2 mm" accuracy quoted in
    /// uav-ugv-leader-follower §3.3.
    pub position_sigma_m: f64,
    /// Per-axis orientation noise σ (rad) of a body-frame rotation vector. Default
    /// 0.1° (1.75 mrad), a rigid body of five markers a few cm apart at 2 mm.
    pub orientation_sigma_rad: f64,
    /// Probability that a frame is dropped, independently per frame. Default 0.001.
    pub dropout_probability: f64,
    /// Probability per frame that an occlusion burst starts. Default 0 (off).
    pub occlusion_probability: f64,
    /// Mean occlusion burst duration (ns), exponentially distributed. Default 200 ms.
    pub occlusion_mean_ns: u64,
}

impl Default for MocapConfig {
    fn default() -> Self {
        Self {
            rate_hz: 120,
            position_sigma_m: 0.002,
            orientation_sigma_rad: 0.1_f64.to_radians(),
            dropout_probability: 0.001,
            occlusion_probability: 0.0,
            occlusion_mean_ns: 200_000_000,
        }
    }
}

/// Why a frame carries no pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LossCause {
    /// An isolated dropped frame.
    Dropout,
    /// Inside an occlusion burst.
    Occluded,
}

/// The content of one motion-capture frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MocapReading {
    /// Measured pose of the body frame in the world frame.
    Tracked(Isometry3<f64>),
    /// The body was not tracked in this frame.
    Lost(LossCause),
}

/// One motion-capture frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MocapSample {
    /// Sim time of the frame (ns).
    pub stamp_ns: u64,
    /// Pose or loss.
    pub reading: MocapReading,
}

impl MocapSample {
    /// The measured pose, if tracked.
    pub fn pose(&self) -> Option<&Isometry3<f64>> {
        match &self.reading {
            MocapReading::Tracked(pose) => Some(pose),
            MocapReading::Lost(_) => None,
        }
    }
}

/// A motion-capture rigid body.
#[derive(Clone, Debug)]
pub struct Mocap {
    config: MocapConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    position_noise: Normal<f64>,
    orientation_noise: Normal<f64>,
    occlusion_length: Exp<f64>,
    occluded_until_ns: u64,
}

impl Mocap {
    /// A tracker with `config`, drawing from `rng` (e.g. `noise::stream(seed, "mocap/drone-1")`).
    pub fn new(config: MocapConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "mocap";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(
            config.position_sigma_m >= 0.0,
            S,
            "position_sigma_m",
            "must be ≥ 0",
        )?;
        require(
            config.orientation_sigma_rad >= 0.0,
            S,
            "orientation_sigma_rad",
            "must be ≥ 0",
        )?;
        let probability = |p: f64| (0.0..=1.0).contains(&p);
        require(
            probability(config.dropout_probability),
            S,
            "dropout_probability",
            "must be in [0, 1]",
        )?;
        require(
            probability(config.occlusion_probability),
            S,
            "occlusion_probability",
            "must be in [0, 1]",
        )?;
        require(
            config.occlusion_mean_ns > 0,
            S,
            "occlusion_mean_ns",
            "must be > 0",
        )?;
        let normal = |sigma| Normal::new(0.0, sigma).expect("validated σ");
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            position_noise: normal(config.position_sigma_m),
            orientation_noise: normal(config.orientation_sigma_rad),
            occlusion_length: Exp::new(1.0 / config.occlusion_mean_ns as f64)
                .expect("validated mean"),
            occluded_until_ns: 0,
            config,
            rng,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MocapConfig {
        &self.config
    }

    /// Measures the body whose true pose is `truth` at `now_ns`.
    pub fn sample(&mut self, now_ns: u64, truth: &Isometry3<f64>) -> MocapSample {
        self.schedule.advance(now_ns);
        let reading = if let Some(cause) = self.loss(now_ns) {
            MocapReading::Lost(cause)
        } else {
            let mut draw = |d: &Normal<f64>| {
                Vector3::new(
                    d.sample(&mut self.rng),
                    d.sample(&mut self.rng),
                    d.sample(&mut self.rng),
                )
            };
            let dp = draw(&self.position_noise);
            let dtheta = draw(&self.orientation_noise);
            MocapReading::Tracked(Isometry3::from_parts(
                Translation3::from(truth.translation.vector + dp),
                truth.rotation * UnitQuaternion::from_scaled_axis(dtheta),
            ))
        };
        MocapSample {
            stamp_ns: now_ns,
            reading,
        }
    }

    fn loss(&mut self, now_ns: u64) -> Option<LossCause> {
        if now_ns < self.occluded_until_ns {
            return Some(LossCause::Occluded);
        }
        if self.config.occlusion_probability > 0.0
            && self.rng.random_bool(self.config.occlusion_probability)
        {
            let length = self.occlusion_length.sample(&mut self.rng).round() as u64;
            self.occluded_until_ns = now_ns.saturating_add(length.max(1));
            return Some(LossCause::Occluded);
        }
        (self.config.dropout_probability > 0.0
            && self.rng.random_bool(self.config.dropout_probability))
        .then_some(LossCause::Dropout)
    }
}

impl Sensor for Mocap {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::stream;

    fn truth() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(1.0, -2.0, 0.8),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 1.3),
        )
    }

    fn mean_std(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        (
            mean,
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
        )
    }

    #[test]
    fn mocap_noise_has_the_configured_mean_and_standard_deviation() {
        let config = MocapConfig {
            dropout_probability: 0.0,
            ..MocapConfig::default()
        };
        let (sp, so) = (config.position_sigma_m, config.orientation_sigma_rad);
        let mut mocap = Mocap::new(config, stream(11, "mocap/drone-1")).unwrap();
        let t = truth();
        let n = 10_000;
        let mut errors: [Vec<f64>; 6] = Default::default();
        for k in 0..n {
            let s = mocap.sample(k * 8_333_334, &t);
            let pose = s.pose().expect("no dropouts configured");
            let dp = pose.translation.vector - t.translation.vector;
            let dtheta = (t.rotation.inverse() * pose.rotation).scaled_axis();
            for i in 0..3 {
                errors[i].push(dp[i]);
                errors[3 + i].push(dtheta[i]);
            }
        }
        for (i, e) in errors.iter().enumerate() {
            let sigma = if i < 3 { sp } else { so };
            let (mean, std) = mean_std(e);
            // 4 standard errors of the mean; 4 % on σ (its standard error is 0.7 % here).
            assert!(
                mean.abs() < 4.0 * sigma / (n as f64).sqrt(),
                "axis {i}: mean {mean}"
            );
            assert!(
                (std / sigma - 1.0).abs() < 0.04,
                "axis {i}: std {std} vs {sigma}"
            );
        }
    }

    #[test]
    fn the_same_stream_replays_the_same_mocap_sequence() {
        let t = truth();
        let run = |name| {
            let mut m = Mocap::new(
                MocapConfig {
                    dropout_probability: 0.05,
                    ..Default::default()
                },
                stream(3, name),
            )
            .unwrap();
            (0..500)
                .map(|k| m.sample(k * 10_000_000, &t))
                .collect::<Vec<_>>()
        };
        assert_eq!(run("mocap/ugv"), run("mocap/ugv"));
        assert_ne!(run("mocap/ugv"), run("mocap/drone-1"));
    }

    #[test]
    fn dropped_frames_are_reported_as_lost_at_the_configured_rate() {
        let config = MocapConfig {
            dropout_probability: 0.1,
            ..Default::default()
        };
        let mut m = Mocap::new(config, stream(5, "mocap/drone-2")).unwrap();
        let n = 10_000;
        let lost = (0..n)
            .map(|k| m.sample(k * 10_000_000, &truth()))
            .filter(|s| s.reading == MocapReading::Lost(LossCause::Dropout))
            .count();
        // Binomial(10⁴, 0.1): σ = 30 frames.
        assert!((lost as i64 - 1_000).abs() < 120, "{lost} dropouts");
    }

    #[test]
    fn occlusion_bursts_hide_the_body_for_consecutive_frames() {
        let config = MocapConfig {
            rate_hz: 100,
            dropout_probability: 0.0,
            occlusion_probability: 0.01,
            occlusion_mean_ns: 300_000_000,
            ..Default::default()
        };
        let mut m = Mocap::new(config, stream(9, "mocap/drone-3")).unwrap();
        let occluded: Vec<bool> = (0..20_000)
            .map(|k| m.sample(k * 10_000_000, &truth()).pose().is_none())
            .collect();
        let bursts = occluded.windows(2).filter(|w| !w[0] && w[1]).count();
        let hidden = occluded.iter().filter(|&&o| o).count();
        assert!(bursts > 20, "{bursts} bursts");
        // Mean burst ≈ 300 ms = 30 frames (the onset frame included).
        let mean_len = hidden as f64 / bursts as f64;
        assert!(
            (20.0..45.0).contains(&mean_len),
            "mean burst {mean_len} frames"
        );
        assert!(
            !occluded[occluded.len() - 100..].iter().all(|&o| o),
            "tracking resumes"
        );
    }

    #[test]
    fn invalid_mocap_configs_are_rejected_by_name() {
        let bad = MocapConfig {
            dropout_probability: 1.5,
            ..Default::default()
        };
        let err = Mocap::new(bad, stream(0, "x")).unwrap_err();
        assert_eq!(err.field, "dropout_probability");
        assert!(
            Mocap::new(
                MocapConfig {
                    rate_hz: 0,
                    ..Default::default()
                },
                stream(0, "x")
            )
            .is_err()
        );
    }
}
