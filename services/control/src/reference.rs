//! Time-varying position references: the "time-dependent signal generator" of the
//! controller tests of uav-ugv-leader-follower (Fig. 3.12, §3.6), which moves the
//! desired position back and forth so the controllers can be compared on tracking.
//! The thesis gives neither waveform, amplitude nor period; they are parameters.

use std::f64::consts::TAU;

use crate::position_hold::PositionTarget;

/// The shape of the oscillation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waveform {
    Sine,
    /// +amplitude for the first half of each period, −amplitude for the second.
    Square,
}

/// An oscillation of one coordinate around its hold value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    pub waveform: Waveform,
    /// Peak offset from the hold value (m, or rad for yaw).
    pub amplitude: f64,
    pub period_s: f64,
    /// The oscillation starts at this sim time (s); before it the offset is 0.
    pub start_s: f64,
}

impl Oscillation {
    /// The offset from the hold value at sim time `t_s`.
    pub fn offset(&self, t_s: f64) -> f64 {
        if t_s < self.start_s {
            return 0.0;
        }
        let phase = ((t_s - self.start_s) / self.period_s).fract();
        match self.waveform {
            Waveform::Sine => self.amplitude * (TAU * phase).sin(),
            Waveform::Square if phase < 0.5 => self.amplitude,
            Waveform::Square => -self.amplitude,
        }
    }
}

/// Which coordinate of a target oscillates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetAxis {
    X,
    Y,
    Z,
    Yaw,
}

/// A hold target with one coordinate oscillating around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingTarget {
    pub base: PositionTarget,
    pub axis: TargetAxis,
    pub oscillation: Oscillation,
}

impl MovingTarget {
    /// The target at sim time `t_s`.
    pub fn at(&self, t_s: f64) -> PositionTarget {
        let mut target = self.base;
        let offset = self.oscillation.offset(t_s);
        match self.axis {
            TargetAxis::X => target.position_m.x += offset,
            TargetAxis::Y => target.position_m.y += offset,
            TargetAxis::Z => target.position_m.z += offset,
            TargetAxis::Yaw => target.yaw_rad += offset,
        }
        target
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_follow_the_waveform_from_the_start() {
        let sine = Oscillation {
            waveform: Waveform::Sine,
            amplitude: 0.3,
            period_s: 8.0,
            start_s: 10.0,
        };
        assert_eq!(sine.offset(9.99), 0.0);
        assert!((sine.offset(12.0) - 0.3).abs() < 1e-12);
        assert!((sine.offset(16.0) + 0.3).abs() < 1e-12);
        let square = Oscillation {
            waveform: Waveform::Square,
            ..sine
        };
        assert_eq!(square.offset(10.0), 0.3);
        assert_eq!(square.offset(13.99), 0.3);
        assert_eq!(square.offset(14.0), -0.3);
        assert_eq!(square.offset(18.0), 0.3);
    }
}
