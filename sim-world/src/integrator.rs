//! Fixed-step classical Runge–Kutta (RK4) and the world's stepping policy.
//!
//! The world integrates every body at a fine internal step (1 kHz by default, never
//! coarser) between control ticks. Commands are a zero-order hold: whatever command a
//! vehicle holds when a tick starts is applied, unchanged, to every internal step of
//! that tick. The clock is kept in integer nanoseconds so it never drifts.

use nalgebra::SVector;

/// A state that RK4 can advance: a point of a vector space whose derivative has the
/// same shape (`ẏ` is a `Self` too).
pub trait OdeState: Copy {
    /// `self + h·d`, component-wise.
    fn add_scaled(&self, h: f64, d: &Self) -> Self;
}

impl<const N: usize> OdeState for SVector<f64, N> {
    fn add_scaled(&self, h: f64, d: &Self) -> Self {
        self + d * h
    }
}

impl OdeState for f64 {
    fn add_scaled(&self, h: f64, d: &Self) -> Self {
        self + h * d
    }
}

/// One classical RK4 step of `ẏ = f(t, y)` from `(t, y)` over `h`.
///
/// Global error is O(h⁴). The step is allocation-free: all stages live on the stack.
pub fn rk4_step<S: OdeState>(t: f64, y: &S, h: f64, mut f: impl FnMut(f64, &S) -> S) -> S {
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &y.add_scaled(0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &y.add_scaled(0.5 * h, &k2));
    let k4 = f(t + h, &y.add_scaled(h, &k3));
    // y + h/6 (k1 + 2k2 + 2k3 + k4), written with add_scaled only.
    y.add_scaled(h / 6.0, &k1)
        .add_scaled(h / 3.0, &k2)
        .add_scaled(h / 3.0, &k3)
        .add_scaled(h / 6.0, &k4)
}

/// The coarsest internal step the world accepts: 1 ms (1 kHz).
pub const MAX_INTERNAL_STEP_NS: u64 = 1_000_000;

/// Why a [`StepPolicy`] was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepPolicyError {
    /// The internal step must be positive and at most [`MAX_INTERNAL_STEP_NS`].
    #[error("internal step of {0} ns is outside 1..={MAX_INTERNAL_STEP_NS} ns")]
    OutOfRange(u64),
}

/// How a control tick is cut into internal integration steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepPolicy {
    internal_step_ns: u64,
}

impl Default for StepPolicy {
    /// 1 kHz internal integration.
    fn default() -> Self {
        Self {
            internal_step_ns: MAX_INTERNAL_STEP_NS,
        }
    }
}

impl StepPolicy {
    /// A policy whose internal steps are at most `internal_step_ns` long (≥ 1 kHz).
    pub fn new(internal_step_ns: u64) -> Result<Self, StepPolicyError> {
        if internal_step_ns == 0 || internal_step_ns > MAX_INTERNAL_STEP_NS {
            return Err(StepPolicyError::OutOfRange(internal_step_ns));
        }
        Ok(Self { internal_step_ns })
    }

    /// The longest internal step, in nanoseconds.
    pub fn internal_step_ns(&self) -> u64 {
        self.internal_step_ns
    }

    /// The substeps covering a span of `span_ns` that starts at `start_ns`: as many
    /// equal-length steps as needed so that none exceeds the internal step. Each item
    /// is `(t_begin_ns, t_end_ns)`; the last one ends exactly at `start_ns + span_ns`
    /// (integer arithmetic, no accumulated rounding).
    pub fn substeps(&self, start_ns: u64, span_ns: u64) -> impl Iterator<Item = (u64, u64)> {
        let n = span_ns.div_ceil(self.internal_step_ns);
        // u128 keeps k·span exact for any span a u64 clock can hold.
        let at = move |k: u64| start_ns + ((k as u128 * span_ns as u128) / n.max(1) as u128) as u64;
        (0..n).map(move |k| (at(k), at(k + 1)))
    }
}

/// Nanoseconds to seconds.
pub fn ns_to_s(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Integrates the harmonic oscillator ẍ = −x from (1, 0) to t = 1 with `n` steps
    /// and returns the error against cos/−sin.
    fn oscillator_error(n: u32) -> f64 {
        let h = 1.0 / f64::from(n);
        let mut y = Vector2::new(1.0, 0.0);
        for k in 0..n {
            y = rk4_step(f64::from(k) * h, &y, h, |_, s| Vector2::new(s[1], -s[0]));
        }
        (y - Vector2::new(1.0f64.cos(), -(1.0f64.sin()))).norm()
    }

    #[test]
    fn rk4_matches_an_exponential_to_high_precision() {
        let h = 1e-3;
        let mut y = 1.0;
        for k in 0..1000 {
            y = rk4_step(f64::from(k) * h, &y, h, |_, y| -2.0 * y);
        }
        assert!((y - (-2.0f64).exp()).abs() < 1e-13, "y = {y}");
    }

    #[test]
    fn rk4_converges_with_fourth_order() {
        let coarse = oscillator_error(20);
        let fine = oscillator_error(40);
        let order = (coarse / fine).log2();
        assert!((3.8..4.2).contains(&order), "observed order {order}");
    }

    #[test]
    fn rk4_uses_the_time_argument_for_non_autonomous_odes() {
        // ẏ = 3t², y(0) = 0 → y(2) = 8; RK4 is exact for cubic integrands.
        let h = 0.5;
        let mut y = 0.0;
        for k in 0..4 {
            y = rk4_step(f64::from(k) * h, &y, h, |t, _| 3.0 * t * t);
        }
        assert!((y - 8.0).abs() < 1e-12, "y = {y}");
    }

    #[test]
    fn policy_refuses_steps_coarser_than_one_millisecond_or_zero() {
        assert_eq!(StepPolicy::new(0), Err(StepPolicyError::OutOfRange(0)));
        assert_eq!(
            StepPolicy::new(2_000_000),
            Err(StepPolicyError::OutOfRange(2_000_000))
        );
        assert_eq!(
            StepPolicy::new(250_000).unwrap().internal_step_ns(),
            250_000
        );
    }

    #[test]
    fn substeps_tile_the_tick_exactly_without_exceeding_the_internal_step() {
        let policy = StepPolicy::default();
        let steps: Vec<_> = policy.substeps(5, 3_333_333).collect();
        assert_eq!(steps.len(), 4);
        assert_eq!(steps.first().unwrap().0, 5);
        assert_eq!(steps.last().unwrap().1, 5 + 3_333_333);
        for w in steps.windows(2) {
            assert_eq!(w[0].1, w[1].0);
        }
        assert!(steps.iter().all(|(a, b)| b - a <= 1_000_000 && b > a));
    }

    #[test]
    fn an_empty_tick_has_no_substeps() {
        assert_eq!(StepPolicy::default().substeps(7, 0).count(), 0);
    }
}
