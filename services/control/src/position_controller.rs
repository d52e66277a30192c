//! The selectable position controller of [`PositionHold`](crate::position_hold::PositionHold)
//! (uav-ugv-leader-follower §3.6, compared in §4.3, Table 4.3): PID, the fuzzy PD
//! of Table 3.2, and the fuzzy PD on a prefiltered reference.
//!
//! # What the paper's controllers command, and how we map it
//!
//! The thesis' controllers take the position error and error rate of one
//! component (x, y, z, yaw) and output the "TRPY" command of the QDrone's
//! onboard stabilizer (Fig. 3.11, Fig. 3.13c: "input X is converted to output
//! Pitch"): thrust for z, pitch for x, roll for y, yaw for yaw. The final X/Y
//! fuzzy controllers have error ±0.5 m, rate ±0.8 m/s and output ±0.6; the
//! thesis gives no units for the output and no ranges for Z and yaw.
//!
//! Our interpretation:
//!
//! * **x, y** — the output is a tilt command toward the axis (the stabilizer's
//!   pitch/roll setpoint, in a frame aligned with the world axes), normalised so
//!   that the full ±0.6 is the stabilizer's tilt envelope (the cascade's 20°):
//!   tilt `= u·20°/0.6` ([`TILT_PER_UNIT_RAD`]), `a = g·tan(tilt)`. Near zero the
//!   centroid gives ≈ 1.56 units per m and ≈ 0.99 per m/s, so `ẍ ≈ −8.9·e − 5.6·ė`
//!   (≈ 3 rad/s, ζ ≈ 0.94). Read as radians (±0.6 rad = ±34°) the loop is 40 %
//!   stiffer and, against the 8 rad/s attitude loop, the 30 ms motor lag and the
//!   estimator, settles into a 2 cm limit cycle (the centroid's gain is highest
//!   near zero); at 0.7 rad per unit it starts to ring.
//! * **z** — the output is the collective thrust offset as a fraction of hover
//!   thrust: `T = m·g·(1 + u)`, i.e. `a_z = g·u`, bounded like the PID by the
//!   descent-acceleration and climb limits. Ranges: the X/Y ones (±0.5 m,
//!   ±0.8 m/s, ±0.6), the evident intent of one controller design reused per
//!   axis, which gives the same ≈ 3.4 rad/s loop as x and y.
//! * **yaw** — the output is the yaw command to the stabilizer's torque channel,
//!   as a yaw angular acceleration `α = 20·u` rad/s², clamped by the yaw torque
//!   limit (which, on the QDrone, already binds at |u| ≈ 0.16). Ranges: the X/Y
//!   ones in radians (±0.5 rad, ±0.8 rad/s, ±0.6); with the scaling that is a
//!   ≈ 4.9 rad/s, ζ ≈ 1.5 loop, close to the PD stabilizer's 5 rad/s. It runs
//!   on the attitude the inner loop flies on (the onboard IMU), every period.
//!
//! The fuzzy PD has no integral: a steady force (a fan, a mass error) leaves an
//! offset, as in the thesis' hover tests (Table 4.3's fuzzy means are 1–2 cm
//! off). With sim-world's fan model (an estimate: 3.2 m/s on the axis 1 m out)
//! the drag is ≈ 1 m/s², and the centroid's plateau near the PS/NS peaks (one
//! set width, 0.17 m) lets the offset grow to ≈ 12 cm.
//!
//! # Reference
//!
//! The thesis names only the third controller "with prefilter", so PID and
//! fuzzy act on the raw reference (a takeoff or a waypoint is a step; the error
//! rate is minus the measured velocity), and [`PositionControllerKind::FuzzyPrefilter`]
//! on the cascade's second-order reference model (its position and velocity;
//! no acceleration feed-forward, as the thesis' prefilter only shapes the
//! reference). [`PositionControllerKind::CascadePid`] is the cascade's own
//! design, PID on the prefiltered reference with acceleration feed-forward,
//! which mission flight and landing rely on for bounded climb and descent
//! rates. Yaw targets are steps in every variant.

use nalgebra::Vector3;

use crate::InputError;
use crate::fuzzy::pd::{PdRanges, fuzzy_pd};
use crate::fuzzy::{FuzzyConfigError, FuzzySystem};

/// Which position controller the cascade's outer loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PositionControllerKind {
    /// PID (eq. 3.9) on the prefiltered reference with acceleration
    /// feed-forward: the cascade's default, flown by missions and landings.
    #[default]
    CascadePid,
    /// The thesis' PID (eq. 3.9) on the raw reference.
    Pid,
    /// The fuzzy PD of Table 3.2 per axis on the raw reference.
    Fuzzy,
    /// The fuzzy PD of Table 3.2 per axis on the prefiltered reference.
    FuzzyPrefilter,
}

impl PositionControllerKind {
    pub fn is_fuzzy(self) -> bool {
        matches!(self, Self::Fuzzy | Self::FuzzyPrefilter)
    }

    /// Whether the controller tracks the reference model rather than the raw target.
    pub fn is_prefiltered(self) -> bool {
        matches!(self, Self::CascadePid | Self::FuzzyPrefilter)
    }
}

/// Universes of the fuzzy PDs; see the [module documentation](self).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyRanges {
    /// x and y: error [m], rate [m/s], tilt command [rad].
    pub horizontal: PdRanges,
    /// z: error [m], rate [m/s], thrust offset [fraction of hover thrust].
    pub vertical: PdRanges,
    /// yaw: error [rad], rate [rad/s], yaw command.
    pub yaw: PdRanges,
    /// Tilt per unit of the x/y command [rad].
    pub tilt_per_unit_rad: f64,
    /// Yaw angular acceleration per unit of the yaw command [rad/s²].
    pub yaw_acceleration_per_unit: f64,
}

impl Default for FuzzyRanges {
    fn default() -> Self {
        Self {
            horizontal: PdRanges::XY,
            vertical: PdRanges::XY,
            yaw: PdRanges::XY,
            tilt_per_unit_rad: TILT_PER_UNIT_RAD,
            yaw_acceleration_per_unit: YAW_ACCELERATION_PER_UNIT,
        }
    }
}

/// Tilt per unit of the x/y fuzzy PDs' command [rad]: the full ±0.6 command is
/// the cascade's default 20° tilt limit.
pub const TILT_PER_UNIT_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0 / 0.6;

/// Yaw angular acceleration per unit of the yaw fuzzy PD's command [rad/s²].
pub const YAW_ACCELERATION_PER_UNIT: f64 = 20.0;

/// The fuzzy PDs of x, y, z and yaw, with their command scalings. Evaluation
/// does not allocate.
#[derive(Debug, Clone)]
pub struct FuzzyPositionController {
    axes: [FuzzySystem; 3],
    yaw: FuzzySystem,
    tilt_per_unit_rad: f64,
    yaw_acceleration_per_unit: f64,
}

impl FuzzyPositionController {
    pub fn new(ranges: FuzzyRanges) -> Result<Self, FuzzyConfigError> {
        Ok(Self {
            axes: [
                fuzzy_pd(ranges.horizontal)?,
                fuzzy_pd(ranges.horizontal)?,
                fuzzy_pd(ranges.vertical)?,
            ],
            yaw: fuzzy_pd(ranges.yaw)?,
            tilt_per_unit_rad: ranges.tilt_per_unit_rad,
            yaw_acceleration_per_unit: ranges.yaw_acceleration_per_unit,
        })
    }

    /// The raw TRPY commands of the x, y, z PDs for world-frame errors
    /// `reference − measured` and their rates: tilt toward +x and +y [rad],
    /// thrust offset [fraction of hover thrust].
    pub fn commands(
        &mut self,
        error: Vector3<f64>,
        error_rate: Vector3<f64>,
    ) -> Result<Vector3<f64>, InputError> {
        let mut command = Vector3::zeros();
        for (axis, pd) in self.axes.iter_mut().enumerate() {
            let mut output = [0.0];
            pd.evaluate(&[error[axis], error_rate[axis]], &mut output)?;
            command[axis] = output[0];
        }
        Ok(command)
    }

    /// The desired world acceleration [m/s²] (without gravity) the commands ask
    /// for: `g·tan(u)` horizontally, `g·u` vertically.
    pub fn acceleration(
        &mut self,
        error: Vector3<f64>,
        error_rate: Vector3<f64>,
        gravity_mps2: f64,
    ) -> Result<Vector3<f64>, InputError> {
        let command = self.commands(error, error_rate)?;
        Ok(Vector3::new(
            gravity_mps2 * (self.tilt_per_unit_rad * command.x).tan(),
            gravity_mps2 * (self.tilt_per_unit_rad * command.y).tan(),
            gravity_mps2 * command.z,
        ))
    }

    /// The desired yaw angular acceleration [rad/s²] for a (wrapped) heading
    /// error and its rate.
    pub fn yaw_acceleration(
        &mut self,
        error_rad: f64,
        error_rate_radps: f64,
    ) -> Result<f64, InputError> {
        let mut output = [0.0];
        self.yaw
            .evaluate(&[error_rad, error_rate_radps], &mut output)?;
        Ok(self.yaw_acceleration_per_unit * output[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_signal_gains_match_the_documented_loop() {
        let mut fuzzy = FuzzyPositionController::new(FuzzyRanges::default()).unwrap();
        let g = 9.81;
        let kp = fuzzy
            .acceleration(Vector3::new(0.02, 0.0, 0.02), Vector3::zeros(), g)
            .unwrap()
            / 0.02;
        let kd = fuzzy
            .acceleration(Vector3::zeros(), Vector3::new(0.0, 0.03, 0.0), g)
            .unwrap()
            / 0.03;
        assert!(
            kp.x > 5.0 && kp.x < 12.0 && kp.z > 12.0 && kp.z < 20.0,
            "kp {kp:?}"
        );
        assert!(kd.y > 3.0 && kd.y < 12.0, "kd {kd:?}");
        assert!(fuzzy.yaw_acceleration(0.1, 0.0).unwrap() > 0.0);
        assert!(fuzzy.yaw_acceleration(0.0, -0.1).unwrap() < 0.0);
    }

    #[test]
    fn kinds() {
        use PositionControllerKind::*;
        assert_eq!(PositionControllerKind::default(), CascadePid);
        assert!(CascadePid.is_prefiltered() && FuzzyPrefilter.is_prefiltered());
        assert!(!Pid.is_prefiltered() && !Fuzzy.is_prefiltered());
        assert!(Fuzzy.is_fuzzy() && FuzzyPrefilter.is_fuzzy() && !Pid.is_fuzzy());
    }
}
