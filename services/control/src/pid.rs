//! A discrete PID controller for robotics loops.
//!
//! This is the form of uav-ugv-leader-follower eq. 3.9,
//! `u = Kp·e + Ki·∫e dt + Kd·ė`, whose inputs are the position error and the
//! velocity error, with what a real loop needs around it:
//!
//! * the derivative taken on the measurement (no kick on setpoint steps) or on
//!   the error ([`DerivativeSource`]), by finite difference ([`Pid::update`]) or
//!   from a supplied rate such as a velocity estimate ([`Pid::update_with_rates`],
//!   exactly eq. 3.9's velocity-error input);
//! * a first-order low-pass on the derivative, time constant
//!   [`PidConfig::derivative_filter_tau_s`];
//! * output limits, an absolute bound on the integral term, and anti-windup
//!   against the output limits ([`AntiWindup`]);
//! * an explicit time step per update, in simulated seconds: no clock inside.
//!
//! The integrator stores the integral *term* (`Ki·∫e`), so gain changes are
//! bumpless.
//!
//! Non-finite inputs or a non-positive time step return an error and leave the
//! state untouched: the caller holds its last command ([`Pid::last_output`]) and
//! the next valid sample continues as if the bad one never happened.

use crate::InputError;

/// Proportional, integral and derivative gains, in output units per error unit
/// (per error·second for `ki`, per error/second for `kd`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// What the derivative term differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DerivativeSource {
    /// `D = −Kd·ṁ`: a setpoint step does not kick the output (the usual choice).
    #[default]
    Measurement,
    /// `D = Kd·ė = Kd·(ṡ − ṁ)`: tracks a moving setpoint, kicks on a step.
    Error,
}

/// How the integrator is kept from winding up while the output saturates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AntiWindup {
    /// Conditional integration (clamping): while the output is saturated, the
    /// error is not integrated if it would push the output further into the limit.
    ConditionalIntegration,
    /// Back-calculation (Åström & Hägglund): the integrator is driven by
    /// `(u_saturated − u_unsaturated) / tracking_time_s` on top of `Ki·e`, so in
    /// saturation it settles where the unsaturated output exceeds the limit by
    /// `Ki·e·tracking_time_s`.
    BackCalculation { tracking_time_s: f64 },
}

/// Configuration of a [`Pid`]; [`PidConfig::new`] gives an unbounded PID with
/// derivative on measurement, no derivative filter and conditional integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidConfig {
    pub gains: PidGains,
    pub derivative_source: DerivativeSource,
    /// Time constant of the first-order low-pass on the derivative [s]; 0 disables it.
    pub derivative_filter_tau_s: f64,
    /// Lower output limit (may be `f64::NEG_INFINITY`).
    pub output_min: f64,
    /// Upper output limit (may be `f64::INFINITY`).
    pub output_max: f64,
    /// Absolute bound on the integral term `|Ki·∫e|`, in output units.
    pub integral_limit: f64,
    pub anti_windup: AntiWindup,
}

impl PidConfig {
    pub fn new(gains: PidGains) -> Self {
        Self {
            gains,
            derivative_source: DerivativeSource::Measurement,
            derivative_filter_tau_s: 0.0,
            output_min: f64::NEG_INFINITY,
            output_max: f64::INFINITY,
            integral_limit: f64::INFINITY,
            anti_windup: AntiWindup::ConditionalIntegration,
        }
    }

    pub fn with_output_limits(self, output_min: f64, output_max: f64) -> Self {
        Self {
            output_min,
            output_max,
            ..self
        }
    }

    pub fn with_derivative_source(self, derivative_source: DerivativeSource) -> Self {
        Self {
            derivative_source,
            ..self
        }
    }

    pub fn with_derivative_filter(self, derivative_filter_tau_s: f64) -> Self {
        Self {
            derivative_filter_tau_s,
            ..self
        }
    }

    pub fn with_integral_limit(self, integral_limit: f64) -> Self {
        Self {
            integral_limit,
            ..self
        }
    }

    pub fn with_anti_windup(self, anti_windup: AntiWindup) -> Self {
        Self {
            anti_windup,
            ..self
        }
    }

    fn validate(&self) -> Result<(), PidConfigError> {
        let PidGains { kp, ki, kd } = self.gains;
        if ![kp, ki, kd].iter().all(|gain| gain.is_finite()) {
            return Err(PidConfigError::NonFiniteGain);
        }
        if self.output_min.is_nan() || self.output_max.is_nan() || self.output_min > self.output_max
        {
            return Err(PidConfigError::InvalidOutputLimits);
        }
        if !(self.derivative_filter_tau_s >= 0.0 && self.derivative_filter_tau_s.is_finite()) {
            return Err(PidConfigError::InvalidFilterTimeConstant);
        }
        if self.integral_limit.is_nan() || self.integral_limit < 0.0 {
            return Err(PidConfigError::InvalidIntegralLimit);
        }
        if let AntiWindup::BackCalculation { tracking_time_s } = self.anti_windup
            && !(tracking_time_s > 0.0 && tracking_time_s.is_finite())
        {
            return Err(PidConfigError::InvalidTrackingTime);
        }
        Ok(())
    }
}

/// A rejected [`PidConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PidConfigError {
    #[error("PID gains must be finite")]
    NonFiniteGain,
    #[error("PID output limits must satisfy min <= max")]
    InvalidOutputLimits,
    #[error("derivative filter time constant must be finite and >= 0")]
    InvalidFilterTimeConstant,
    #[error("integral limit must be >= 0")]
    InvalidIntegralLimit,
    #[error("back-calculation tracking time must be finite and > 0")]
    InvalidTrackingTime,
}

/// A PID controller; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct Pid {
    config: PidConfig,
    integral_term: f64,
    filtered_derivative: f64,
    previous: Option<PreviousSample>,
    last_output: f64,
}

#[derive(Debug, Clone, Copy)]
struct PreviousSample {
    error: f64,
    measurement: f64,
}

impl Pid {
    pub fn new(config: PidConfig) -> Result<Self, PidConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            integral_term: 0.0,
            filtered_derivative: 0.0,
            previous: None,
            last_output: 0.0,
        })
    }

    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// One control step with the derivative by finite difference of the
    /// measurement or the error. The first step after construction or
    /// [`reset`](Self::reset) has no previous sample and uses a zero derivative.
    pub fn update(
        &mut self,
        setpoint: f64,
        measurement: f64,
        dt_s: f64,
    ) -> Result<f64, InputError> {
        check_inputs(&[setpoint, measurement], dt_s)?;
        let error = setpoint - measurement;
        let derivative = match self.previous {
            None => 0.0,
            Some(previous) => match self.config.derivative_source {
                DerivativeSource::Measurement => -(measurement - previous.measurement) / dt_s,
                DerivativeSource::Error => (error - previous.error) / dt_s,
            },
        };
        Ok(self.step(error, derivative, measurement, dt_s))
    }

    /// One control step with supplied rates (eq. 3.9 with the velocity error as
    /// `ė`): the derivative is `−measurement_rate` or
    /// `setpoint_rate − measurement_rate` per [`DerivativeSource`], still low-passed.
    pub fn update_with_rates(
        &mut self,
        setpoint: f64,
        measurement: f64,
        setpoint_rate: f64,
        measurement_rate: f64,
        dt_s: f64,
    ) -> Result<f64, InputError> {
        check_inputs(
            &[setpoint, measurement, setpoint_rate, measurement_rate],
            dt_s,
        )?;
        let derivative = match self.config.derivative_source {
            DerivativeSource::Measurement => -measurement_rate,
            DerivativeSource::Error => setpoint_rate - measurement_rate,
        };
        Ok(self.step(setpoint - measurement, derivative, measurement, dt_s))
    }

    /// The output of the last successful update (0 after construction or reset).
    pub fn last_output(&self) -> f64 {
        self.last_output
    }

    /// The integral term `Ki·∫e`, in output units.
    pub fn integral_term(&self) -> f64 {
        self.integral_term
    }

    /// Forgets the integrator, the derivative filter and the previous sample.
    pub fn reset(&mut self) {
        self.integral_term = 0.0;
        self.filtered_derivative = 0.0;
        self.previous = None;
        self.last_output = 0.0;
    }

    fn step(&mut self, error: f64, raw_derivative: f64, measurement: f64, dt_s: f64) -> f64 {
        let PidGains { kp, ki, kd } = self.config.gains;
        let tau = self.config.derivative_filter_tau_s;
        self.filtered_derivative +=
            dt_s / (tau + dt_s) * (raw_derivative - self.filtered_derivative);

        let limit = self.config.integral_limit;
        let proportional_and_derivative = kp * error + kd * self.filtered_derivative;
        let candidate_integral = (self.integral_term + ki * error * dt_s).clamp(-limit, limit);
        let unsaturated = proportional_and_derivative + candidate_integral;
        let mut output = unsaturated.clamp(self.config.output_min, self.config.output_max);

        self.integral_term = match self.config.anti_windup {
            AntiWindup::ConditionalIntegration => {
                let excess = unsaturated - output;
                if excess != 0.0 && excess.signum() == (ki * error).signum() {
                    output = (proportional_and_derivative + self.integral_term)
                        .clamp(self.config.output_min, self.config.output_max);
                    self.integral_term
                } else {
                    candidate_integral
                }
            }
            AntiWindup::BackCalculation { tracking_time_s } => (candidate_integral
                + (output - unsaturated) * dt_s / tracking_time_s)
                .clamp(-limit, limit),
        };
        self.previous = Some(PreviousSample { error, measurement });
        self.last_output = output;
        output
    }
}

fn check_inputs(values: &[f64], dt_s: f64) -> Result<(), InputError> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(InputError::InvalidTimeStep(dt_s));
    }
    if values.iter().any(|value| !value.is_finite()) {
        return Err(InputError::NonFinite);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn gains(kp: f64, ki: f64, kd: f64) -> PidGains {
        PidGains { kp, ki, kd }
    }

    /// First-order plant `τ·ẏ = −y + u + disturbance`, explicit Euler.
    fn first_order_step(y: f64, u: f64, disturbance: f64) -> f64 {
        const TAU_S: f64 = 0.5;
        y + DT / TAU_S * (-y + u + disturbance)
    }

    #[test]
    fn proportional_response_is_kp_times_error() {
        let mut pid = Pid::new(PidConfig::new(gains(2.5, 0.0, 0.0))).unwrap();
        assert_eq!(pid.update(1.0, 0.2, DT).unwrap(), 2.5 * 0.8);
        assert_eq!(pid.update(-1.0, 0.0, DT).unwrap(), -2.5);
    }

    #[test]
    fn output_limits_are_respected() {
        let config = PidConfig::new(gains(10.0, 0.0, 0.0)).with_output_limits(-1.0, 2.0);
        let mut pid = Pid::new(config).unwrap();
        assert_eq!(pid.update(1.0, 0.0, DT).unwrap(), 2.0);
        assert_eq!(pid.update(-1.0, 0.0, DT).unwrap(), -1.0);
    }

    #[test]
    fn integral_removes_steady_state_error_on_first_order_plant() {
        let run = |ki: f64| {
            let mut pid = Pid::new(PidConfig::new(gains(2.0, ki, 0.0))).unwrap();
            let mut y = 0.0;
            for _ in 0..2000 {
                let u = pid.update(1.0, y, DT).unwrap();
                y = first_order_step(y, u, -0.5);
            }
            y
        };
        let proportional_only = run(0.0);
        assert!(
            (proportional_only - 0.5).abs() < 1e-3,
            "P-only settles at Kp/(1+Kp)·r + d/(1+Kp): {proportional_only}"
        );
        let with_integral = run(3.0);
        assert!(
            (with_integral - 1.0).abs() < 1e-4,
            "PI removes the offset: {with_integral}"
        );
    }

    #[test]
    fn anti_windup_bounds_the_integrator_under_saturation() {
        let strategies = [
            AntiWindup::ConditionalIntegration,
            AntiWindup::BackCalculation {
                tracking_time_s: 0.2,
            },
        ];
        for anti_windup in strategies {
            let config = PidConfig::new(gains(1.0, 2.0, 0.0))
                .with_output_limits(-1.0, 1.0)
                .with_anti_windup(anti_windup);
            let mut pid = Pid::new(config).unwrap();
            // The actuator cannot reach the setpoint: error 5 for 10 s.
            for _ in 0..1000 {
                assert!(pid.update(5.0, 0.0, DT).unwrap() <= 1.0);
            }
            // Without anti-windup the integral term would be Ki·e·t = 100.
            let bound = match anti_windup {
                // The integral never pushes the output beyond the limit: P already saturates.
                AntiWindup::ConditionalIntegration => 1e-12,
                // Equilibrium u_unsat − u_max = Ki·e·Tt: I = 1 + 2·5·0.2 − 5 = −2, less
                // the Ki·e·dt that each step integrates before the correction: −2.1.
                AntiWindup::BackCalculation { .. } => 2.1 + 1e-9,
            };
            assert!(
                pid.integral_term().abs() <= bound,
                "{anti_windup:?}: {}",
                pid.integral_term()
            );
            // Once the error reverses, the output leaves saturation on the very next step.
            assert!(pid.update(-0.5, 0.0, DT).unwrap() < 0.0, "{anti_windup:?}");
        }
    }

    #[test]
    fn integral_limit_clamps_the_integral_term() {
        let config = PidConfig::new(gains(0.0, 1.0, 0.0)).with_integral_limit(0.3);
        let mut pid = Pid::new(config).unwrap();
        for _ in 0..1000 {
            pid.update(1.0, 0.0, DT).unwrap();
        }
        assert_eq!(pid.integral_term(), 0.3);
    }

    #[test]
    fn derivative_filter_attenuates_a_step() {
        let kick = |tau_s: f64| {
            let config = PidConfig::new(gains(0.0, 0.0, 1.0))
                .with_derivative_source(DerivativeSource::Error)
                .with_derivative_filter(tau_s);
            let mut pid = Pid::new(config).unwrap();
            pid.update(0.0, 0.0, DT).unwrap();
            pid.update(1.0, 0.0, DT).unwrap()
        };
        let unfiltered = kick(0.0);
        assert!((unfiltered - 1.0 / DT).abs() < 1e-9);
        let filtered = kick(0.09);
        // First-order low-pass, one step: Kd·Δe/dt · dt/(τ + dt).
        assert!((filtered - 1.0 / (0.09 + DT)).abs() < 1e-9, "{filtered}");
        assert!(filtered < 0.11 * unfiltered);
    }

    #[test]
    fn derivative_on_measurement_does_not_kick_on_setpoint_step() {
        let config = PidConfig::new(gains(1.0, 0.0, 1.0));
        let mut pid = Pid::new(config).unwrap();
        pid.update(0.0, 0.0, DT).unwrap();
        assert_eq!(pid.update(1.0, 0.0, DT).unwrap(), 1.0);
        // A measurement moving up at 2/s gives D = −Kd·2.
        assert!((pid.update(1.0, 0.02, DT).unwrap() - (0.98 - 2.0)).abs() < 1e-9);
    }

    #[test]
    fn supplied_rates_form_the_velocity_error_of_eq_3_9() {
        let on_error =
            PidConfig::new(gains(2.0, 0.0, 0.5)).with_derivative_source(DerivativeSource::Error);
        let mut pid = Pid::new(on_error).unwrap();
        // e = 1, ė = 0.4 − 1.0.
        let output = pid.update_with_rates(1.0, 0.0, 0.4, 1.0, DT).unwrap();
        assert!((output - (2.0 - 0.5 * 0.6)).abs() < 1e-12);
        let mut pid =
            Pid::new(on_error.with_derivative_source(DerivativeSource::Measurement)).unwrap();
        let output = pid.update_with_rates(1.0, 0.0, 0.4, 1.0, DT).unwrap();
        assert!((output - (2.0 - 0.5)).abs() < 1e-12);
    }

    #[test]
    fn non_finite_input_is_an_error_and_leaves_the_state_untouched() {
        let config = PidConfig::new(gains(1.0, 1.0, 1.0));
        let mut clean = Pid::new(config).unwrap();
        let mut disturbed = Pid::new(config).unwrap();
        let samples = [0.0, 0.1, 0.25, 0.3];
        for (index, &measurement) in samples.iter().enumerate() {
            let expected = clean.update(1.0, measurement, DT).unwrap();
            assert_eq!(disturbed.update(1.0, measurement, DT).unwrap(), expected);
            if index == 1 {
                assert_eq!(
                    disturbed.update(1.0, f64::NAN, DT),
                    Err(InputError::NonFinite)
                );
                assert_eq!(
                    disturbed.update(f64::INFINITY, 0.0, DT),
                    Err(InputError::NonFinite)
                );
                assert_eq!(
                    disturbed.update_with_rates(1.0, 0.0, 0.0, f64::NAN, DT),
                    Err(InputError::NonFinite)
                );
                assert_eq!(
                    disturbed.last_output(),
                    expected,
                    "caller holds the last output"
                );
            }
        }
        assert_eq!(disturbed.integral_term(), clean.integral_term());
    }

    #[test]
    fn invalid_time_step_is_an_error() {
        let mut pid = Pid::new(PidConfig::new(gains(1.0, 0.0, 0.0))).unwrap();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                pid.update(1.0, 0.0, dt),
                Err(InputError::InvalidTimeStep(_))
            ));
        }
    }

    #[test]
    fn reset_forgets_integral_and_previous_sample() {
        let mut pid = Pid::new(PidConfig::new(gains(0.0, 1.0, 1.0))).unwrap();
        pid.update(1.0, 0.0, DT).unwrap();
        pid.update(1.0, 0.5, DT).unwrap();
        pid.reset();
        assert_eq!(pid.integral_term(), 0.0);
        assert_eq!(pid.last_output(), 0.0);
        // No previous sample: no derivative from the jump back to 0.
        assert!((pid.update(1.0, 0.0, DT).unwrap() - DT).abs() < 1e-12);
    }

    #[test]
    fn invalid_configs_are_rejected() {
        let base = PidConfig::new(gains(1.0, 0.0, 0.0));
        assert_eq!(
            Pid::new(PidConfig::new(gains(f64::NAN, 0.0, 0.0))).err(),
            Some(PidConfigError::NonFiniteGain)
        );
        assert_eq!(
            Pid::new(base.with_output_limits(1.0, -1.0)).err(),
            Some(PidConfigError::InvalidOutputLimits)
        );
        assert_eq!(
            Pid::new(base.with_derivative_filter(-1.0)).err(),
            Some(PidConfigError::InvalidFilterTimeConstant)
        );
        assert_eq!(
            Pid::new(base.with_integral_limit(-1.0)).err(),
            Some(PidConfigError::InvalidIntegralLimit)
        );
        assert_eq!(
            Pid::new(base.with_anti_windup(AntiWindup::BackCalculation {
                tracking_time_s: 0.0
            }))
            .err(),
            Some(PidConfigError::InvalidTrackingTime)
        );
    }
}
