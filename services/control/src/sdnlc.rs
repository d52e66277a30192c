//! The suboptimal discrete nonlinear controller (SDNLC) of lidar-tree-avoidance
//! §3: a finite-horizon, stage-wise (Bellman-like, Riccati-free) quadratic law
//! for affine discrete systems, applied to the quadrotor model of §2 split into
//! the z–ψ, y–φ and x–θ subsystems. One call per control period `T` (Table 1:
//! 10 ms); pure, no clock, no allocation.
//!
//! # The law (§3.1)
//!
//! For `x̄(k+1) = f0(x̄(k)) + f1(x̄(k))·u(k)` (eq. 3) and the index of eq. 4,
//! each stage of the sequence minimises the next state's weighted norm plus the
//! input's (eq. 5–6, 9 and the general case):
//!
//! ```text
//! ũ(N−k) = −[f1ᵀ E f1 + R]⁻¹ f1ᵀ E f0(x̄(N−k)),  E = H for k = 1, E = Q for k = 2…N
//! ```
//!
//! ([`suboptimal_control`]; [`suboptimal_sequence`] rolls the whole sequence out
//! through the model). Each stage depends on its own state and on `E` only, so
//! applied as a receding horizon (first control each period, [`Sdnlc::update`])
//! the law is the `E = Q` stage when `N ≥ 2`, the `E = H` stage when `N = 1`.
//!
//! # Subsystems, on the tracking error (§3.2–3.3)
//!
//! Each subsystem's state is the error to the [`Reference`] and its Euler model
//! carries the reference's feed-forward, so the law drives the error to zero:
//!
//! * z–ψ, `x̄ = [z − z_r, ż − ż_r, wrap(ψ − ψ_r), ψ̇]`, `U = [u, τ_ψ]` (eq. 10):
//!   `f0 = [x̄1 + T x̄2, x̄2 − T(g + z̈_r), x̄3 + T x̄4, x̄4]`,
//!   `f1 = [[0, 0], [T cosθ cosφ / m, 0], [0, 0], [0, T]]` — the `g` of eq. 1 is
//!   in `f0`, so `f1ᵀEf0` produces the hover thrust. With
//!   [`ThrustPenalty::AboutFeedForward`] (default) `R` weighs `u − u_ff`,
//!   `u_ff = m(g + z̈_r)/(cosθ cosφ)`, i.e. the same law on the model rewritten in
//!   the shifted input; [`ThrustPenalty::Absolute`] is eq. 4 to the letter.
//! * y–φ, `x̄ = [y_h − y_r, ẏ_h − ẏ_r, φ − φ_r, φ̇]`, `τ_φ`: `ÿ_h = −(u/m) sin φ`.
//! * x–θ, `x̄ = [x_h − x_r, ẋ_h − ẋ_r, θ − θ_r, θ̇]`, `τ_θ`:
//!   `ẍ_h = (u/m) cos φ sin θ`.
//!
//! Both lateral models are `f0 = [x̄1 + T x̄2, x̄2 + T(k·sin(x̄3 + α_r) − a_r),
//! x̄3 + T x̄4, x̄4]`, `f1 = [0, 0, 0, T]ᵀ`, with `k` the current thrust `u(k)`
//! (the z–ψ output of the same step, after saturation) and attitude as known
//! parameters (eq. 11 as an affine model in τ). `α_r` is the tilt that yields the
//! reference acceleration, `k·sin α_r = a_r`.
//!
//! Frames: fleetlab's (REP 103, `R = Rz(ψ)·Ry(θ)·Rx(φ)`, positive pitch nose
//! down, positive roll right side down). Body z is `Rz(ψ)·(cosφ sinθ, −sinφ,
//! cosφ cosθ)`, so in the heading frame (world rotated by the measured yaw, the
//! `_h` above) positive pitch accelerates +x and positive roll accelerates −y.
//! The paper's eq. 1 (`mẍ = −u sinθ`, `mÿ = u cosθ sinφ`) is written in
//! another frame; its signs and the place of the cosine factor are replaced by
//! these, which `sim-world`'s QDrone integrates.
//!
//! # Weights
//!
//! With `f1 = [0, 0, 0, T]ᵀ`, only row 4 of `E` enters the lateral laws, and the
//! paper's `E_{y,φ}` pattern has no `e42`, so the velocity error enters only as
//! `e41·T` (its `F_φ` = `[e41 T, e41 T², e43 T, e43 T² + e44 T]/(e44 T² + R)`):
//! the position loop's damping is then `ζ ≈ ωT/2` and it does not settle
//! (checked in the tests). The weights here are rank one, `E = w wᵀ ≥ 0`
//! ([`lateral_weights`], [`vertical_yaw_weights`]), which keeps the couplings of
//! the paper's patterns (e14/e41, e34/e43) and adds e24/e42. The law then reads
//! `s(k+1) = ρ·wᵀf0(x̄(k))` for `s = wᵀx̄` and `ρ = R/(R + T²w4²)`: a discrete
//! reaching law onto the plane `s = 0`, on which the reduced dynamics have the
//! chosen poles. `H = Q`, so `N` does not change the applied control.
//!
//! # Garbled print, and what is used instead
//!
//! * Eq. 1 drops `u` from the ÿ and z̈ lines, and §3.2's `z̈ = u cosθ cosφ − mg`
//!   drops `/m`: `m z̈ = u cosθ cosφ − m g` is used, as the paper's own `f1`
//!   (`t_s cosθ cosφ / m`) has it.
//! * §3.2's `F1`, `F2` are printed as 2-row vectors: they are a scalar factor
//!   `m T c/(r11 m² + E22 T² c²)` times the row `[E21, E21 T + E22]` (and
//!   `E22 g T`), which is what the general formula gives (checked in the tests).
//! * The `ũ(N−2)` line mixes `f1(x̄(N−2))` and `f1(x̄(N−1))`; the general case
//!   (one state per stage) is used.
//! * The E patterns differ between subsystems (`E_{x,θ}` even prints ẽ43 in
//!   the (3, 4) slot); all weights here are symmetric, see below.
//! * "Similar steps … τ_θ": x–θ is y–φ's law on its own (sign-corrected) model.
//!
//! Not modelled (as eq. 2): gyroscopic torques and the difference between
//! Euler-angle and body accelerations (τ is taken as the body angular
//! acceleration, [`SdnlcConfig::wrench`] multiplies it by the inertia); the
//! heading frame's rotation rate; the rate of the tilt reference (it would need
//! the reference jerk). Body rates are converted to Euler-angle rates for the
//! state.

use std::f64::consts::FRAC_PI_4;

use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector2, Vector3, Vector4};

use crate::InputError;
use crate::quadrotor::{GRAVITY_MPS2, QuadrotorParams};
use crate::wrap_angle;

/// The paper's vehicle (§5, Table 1): a 550 mm carbon X-frame quadrotor with
/// 920 kV motors. Everything but the mass is an estimate, marked as such.
pub mod x550 {
    /// Vehicle mass [kg]: Table 1's 1.5 kg (§2 says 1.4 kg; Table 1 lists the
    /// parameters actually used, so it is taken).
    pub const MASS_KG: f64 = 1.5;
    /// Motor-to-motor diagonal [m] ("550-millimeter" frame, §5).
    pub const DIAGONAL_M: f64 = 0.55;
    /// Lever arm of each motor about body x and y in the X layout [m]:
    /// `(0.55/2)·sin 45°` = 0.194 m.
    pub const LEVER_ARM_M: f64 = DIAGONAL_M / 2.0 * std::f64::consts::FRAC_1_SQRT_2;
    /// Roll/pitch inertia [kg·m²] (estimate). Lumped masses (4 × 75 g
    /// motor+prop+ESC at 0.275 m, 4 × 50 g arms, a 0.9 kg hub, battery, GPS
    /// mast and Sweep lidar) give about 0.018–0.02; the larger figure usual
    /// for 550 mm 1.5 kg frames (gear, wiring, props' own inertia) is taken.
    /// τ is an angular acceleration, so the inertia only scales torques and
    /// their saturation: the larger value makes the limit check conservative.
    pub const JXX_KGM2: f64 = 0.0285;
    /// See [`JXX_KGM2`] (symmetric frame).
    pub const JYY_KGM2: f64 = 0.0285;
    /// Yaw inertia [kg·m²] (estimate; lumped masses give 0.034–0.04).
    /// `Jzz ≤ Jxx + Jyy` = 0.057 as a rigid body requires.
    pub const JZZ_KGM2: f64 = 0.0508;
    /// Maximum thrust of one motor [N] (estimate: 920 kV, 10" props, 4S,
    /// about 0.9 kgf). Four motors give 36 N, thrust/weight 2.45.
    pub const MAX_MOTOR_THRUST_N: f64 = 9.0;
    /// Reaction torque per newton of thrust [N·m/N] (estimate, typical of 10"
    /// props: 0.01–0.02 m).
    pub const YAW_TORQUE_PER_THRUST_M: f64 = 0.016;
}

/// The 550 mm frame of [`x550`]. Torque limits as in
/// [`QuadrotorParams::qdrone`]: each motor swinging ±¼ of its range about hover
/// (2.25 N), so torque commands keep thrust authority:
/// `|τφ|, |τθ| ≤ 4·0.194·2.25` = 1.75 N·m, `|τψ| ≤ 4·0.016·2.25` = 0.144 N·m.
pub fn x550_params() -> QuadrotorParams {
    use x550::*;
    let swing_n = 0.25 * MAX_MOTOR_THRUST_N;
    let tilt_torque_nm = 4.0 * LEVER_ARM_M * swing_n;
    QuadrotorParams {
        mass_kg: MASS_KG,
        inertia_kgm2: Vector3::new(JXX_KGM2, JYY_KGM2, JZZ_KGM2),
        gravity_mps2: GRAVITY_MPS2,
        max_thrust_n: 4.0 * MAX_MOTOR_THRUST_N,
        max_torque_nm: Vector3::new(
            tilt_torque_nm,
            tilt_torque_nm,
            4.0 * YAW_TORQUE_PER_THRUST_M * swing_n,
        ),
    }
}

/// One stage of the suboptimal sequence (eq. 6 and the general case of §3.1):
/// `ũ = −[f1ᵀ E f1 + R]⁻¹ f1ᵀ E f0`. `None` when `f1ᵀEf1 + R` is not positive
/// definite (never for `E ≥ 0`, `R > 0`, see eq. 7).
pub fn suboptimal_control<const N: usize, const M: usize>(
    f0: &SVector<f64, N>,
    f1: &SMatrix<f64, N, M>,
    e: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Option<SVector<f64, M>> {
    let f1t_e = f1.transpose() * e;
    let hessian = f1t_e * f1 + r;
    let gradient = f1t_e * f0;
    hessian
        .cholesky()
        .map(|cholesky| -cholesky.solve(&gradient))
}

/// A discrete affine system `x̄(k+1) = f0(x̄(k)) + f1(x̄(k))·u(k)` (eq. 3).
pub trait AffineModel<const N: usize, const M: usize> {
    fn f0(&self, x: &SVector<f64, N>) -> SVector<f64, N>;
    fn f1(&self, x: &SVector<f64, N>) -> SMatrix<f64, N, M>;

    /// The next state under `u`.
    fn step(&self, x: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N> {
        self.f0(x) + self.f1(x) * u
    }
}

/// The weights of eq. 4 and the horizon `N` of one subsystem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights<const N: usize, const M: usize> {
    /// Terminal weight `H ≥ 0`, the `E` of the last stage (`k = 1`).
    pub h: SMatrix<f64, N, N>,
    /// Stage weight `Q ≥ 0`, the `E` of the other stages (`k = 2…N`).
    pub q: SMatrix<f64, N, N>,
    /// Input weight `R > 0`.
    pub r: SMatrix<f64, M, M>,
    /// Horizon `N ≥ 1` (`t_f = N·T`).
    pub horizon: usize,
}

impl<const N: usize, const M: usize> Weights<N, M> {
    /// The `E` of stage `j` (0-based from now) of an `N`-stage sequence.
    pub fn stage_weight(&self, stage: usize) -> &SMatrix<f64, N, N> {
        if stage + 1 >= self.horizon {
            &self.h
        } else {
            &self.q
        }
    }

    /// Checks `H, Q ≥ 0` and `R > 0` (symmetric, finite) and `N ≥ 1`.
    pub fn validate(&self, subsystem: &'static str) -> Result<(), SdnlcConfigError> {
        if self.horizon == 0 {
            return Err(SdnlcConfigError::InvalidHorizon(subsystem));
        }
        if !(positive_semidefinite(&self.h) && positive_semidefinite(&self.q)) {
            return Err(SdnlcConfigError::InvalidStateWeight(subsystem));
        }
        let r_symmetric = is_symmetric(&self.r);
        if !(r_symmetric && self.r.iter().all(|v| v.is_finite()) && self.r.cholesky().is_some()) {
            return Err(SdnlcConfigError::InvalidInputWeight(subsystem));
        }
        Ok(())
    }
}

fn is_symmetric<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    (m - m.transpose()).amax() <= 1e-12 * scale
}

/// Finite, symmetric, and positive semi-definite within a relative `1e-9`.
fn positive_semidefinite<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    if !m.iter().all(|v| v.is_finite()) || !is_symmetric(m) {
        return false;
    }
    let shift = 1e-9 * m.amax().max(f64::MIN_POSITIVE);
    (m + SMatrix::<f64, N, N>::identity() * shift)
        .cholesky()
        .is_some()
}

/// The whole suboptimal sequence of §3.1 from `x0`: stage `j` applies the
/// general-case formula with `E = Q`, the last (`k = 1`) with `E = H`, each at
/// the state predicted by `model` under the previous stages. Writes
/// `controls[..horizon]` and returns the predicted final state `x̄(N)`; `None`
/// when `controls` is shorter than the horizon or a stage fails.
pub fn suboptimal_sequence<const N: usize, const M: usize>(
    model: &impl AffineModel<N, M>,
    x0: &SVector<f64, N>,
    weights: &Weights<N, M>,
    controls: &mut [SVector<f64, M>],
) -> Option<SVector<f64, N>> {
    let controls = controls.get_mut(..weights.horizon)?;
    let mut x = *x0;
    for (stage, control) in controls.iter_mut().enumerate() {
        let (f0, f1) = (model.f0(&x), model.f1(&x));
        *control = suboptimal_control(&f0, &f1, weights.stage_weight(stage), &weights.r)?;
        x = f0 + f1 * *control;
    }
    Some(x)
}

/// Euler model (eq. 10) of the z–ψ error `[e_z, e_ż, e_ψ, ψ̇]`, input
/// `[u − thrust_offset, τ_ψ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalYawModel {
    pub period_s: f64,
    pub mass_kg: f64,
    pub gravity_mps2: f64,
    /// `cos θ(k) cos φ(k)`, a known parameter at step k.
    pub cos_tilt: f64,
    /// Reference vertical acceleration `z̈_r` [m/s²].
    pub reference_acceleration_mps2: f64,
    /// Thrust the input is measured from [N] (`u_ff`, or 0 for eq. 4 as printed).
    pub thrust_offset_n: f64,
}

// §3.2 prints `ẍ2 = u cosθ cosφ − mg`; `f1`'s `/m` is applied to `u` only.
impl AffineModel<4, 2> for VerticalYawModel {
    fn f0(&self, x: &Vector4<f64>) -> Vector4<f64> {
        let t = self.period_s;
        let offset_accel = self.thrust_offset_n * self.cos_tilt / self.mass_kg;
        Vector4::new(
            x[0] + t * x[1],
            x[1] + t * (offset_accel - self.gravity_mps2 - self.reference_acceleration_mps2),
            x[2] + t * x[3],
            x[3],
        )
    }

    fn f1(&self, _x: &Vector4<f64>) -> SMatrix<f64, 4, 2> {
        let t = self.period_s;
        let mut f1 = SMatrix::<f64, 4, 2>::zeros();
        f1[(1, 0)] = t * self.cos_tilt / self.mass_kg;
        f1[(3, 1)] = t;
        f1
    }
}

/// Euler model of a lateral error `[e_p, e_v, α − α_r, α̇]` (y–φ, x–θ; eq. 11),
/// input the angular acceleration τ: `ë_p = k·sin α − a_r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralModel {
    pub period_s: f64,
    /// `k` [m/s²]: `−u/m` for y–φ, `u·cos φ/m` for x–θ, at step k.
    pub acceleration_per_sine_mps2: f64,
    /// Tilt reference `α_r` [rad].
    pub reference_angle_rad: f64,
    /// Reference acceleration along the axis (heading frame) [m/s²].
    pub reference_acceleration_mps2: f64,
}

// Eq. 11 (`mÿ = u cosθ sinφ`) and eq. 1 (`mẍ = −u sinθ`) are in the paper's
// frame; `k` carries fleetlab's sign and cosine factor (see the module docs).
impl AffineModel<4, 1> for LateralModel {
    fn f0(&self, x: &Vector4<f64>) -> Vector4<f64> {
        let t = self.period_s;
        let acceleration =
            self.acceleration_per_sine_mps2 * (x[2] + self.reference_angle_rad).sin();
        Vector4::new(
            x[0] + t * x[1],
            x[1] + t * (acceleration - self.reference_acceleration_mps2),
            x[2] + t * x[3],
            x[3],
        )
    }

    fn f1(&self, _x: &Vector4<f64>) -> SMatrix<f64, 4, 1> {
        SMatrix::<f64, 4, 1>::new(0.0, 0.0, 0.0, self.period_s)
    }
}

/// Input weight giving reaching factor `ρ` for a rank-one `E = w wᵀ` whose
/// input column is `b = f1ᵀw`: `ρ = R/(R + b²)`.
fn reaching_input_weight(rho: f64, input_gain: f64) -> f64 {
    rho / (1.0 - rho) * input_gain * input_gain
}

/// Rank-one lateral weights `H = Q = w wᵀ`, `w = [w1, w2, w3, 1]`, such that on
/// `s = wᵀx̄ = 0` the linearised error (`ë_p ≈ k·(α − α_r)`, `k` = ±g) has the
/// poles `−poles` [rad/s]: `s³ + w3 s² + k w2 s + k w1 = Π(s + p_i)`; `R` gives
/// `s(k+1) = ρ·wᵀf0` (`ρ` = `reaching_factor` ∈ (0, 1), about `1 − λT` for a
/// reaching rate λ).
pub fn lateral_weights(
    poles_radps: [f64; 3],
    reaching_factor: f64,
    acceleration_per_rad_mps2: f64,
    period_s: f64,
    horizon: usize,
) -> Weights<4, 1> {
    let [a, b, c] = poles_radps;
    let k = acceleration_per_rad_mps2;
    let w = Vector4::new(a * b * c / k, (a * b + a * c + b * c) / k, a + b + c, 1.0);
    let e = w * w.transpose();
    Weights {
        h: e,
        q: e,
        r: SMatrix::<f64, 1, 1>::new(reaching_input_weight(reaching_factor, period_s)),
        horizon,
    }
}

/// Rank-one z–ψ weights: `E = blockdiag(w_z w_zᵀ, w_ψ w_ψᵀ)`, `w = [a, 1]`, so
/// the sliding variables `a·e + ė` reach zero by factors `ρ_z`, `ρ_ψ` per step
/// and the errors then decay at `−a`. The thrust's input gain is `T/m` (level).
pub fn vertical_yaw_weights(
    altitude: (f64, f64),
    yaw: (f64, f64),
    mass_kg: f64,
    period_s: f64,
    horizon: usize,
) -> Weights<4, 2> {
    let block = |a: f64| {
        let w = Vector2::new(a, 1.0);
        w * w.transpose()
    };
    let mut e = Matrix4::zeros();
    e.fixed_view_mut::<2, 2>(0, 0).copy_from(&block(altitude.0));
    e.fixed_view_mut::<2, 2>(2, 2).copy_from(&block(yaw.0));
    Weights {
        h: e,
        q: e,
        r: Matrix2::from_diagonal(&Vector2::new(
            reaching_input_weight(altitude.1, period_s / mass_kg),
            reaching_input_weight(yaw.1, period_s),
        )),
        horizon,
    }
}

/// Lateral (x and y) surface poles [rad/s]: outer 1.5 and 2 rad/s, attitude 4.
/// Choice: an attitude pole of 8 rad/s made the torques chatter between their
/// limits on the X550 once the command reaches the motors one period after the
/// measurements (as in a lockstep run) through their 50 ms lag, and a GPS fix
/// moves the velocity estimate (`tree_flight`'s test with GPS noise).
pub const LATERAL_POLES_RADPS: [f64; 3] = [1.5, 2.0, 4.0];
/// Lateral reaching factor ρ per 10 ms step (reaching rate ≈ 20 /s).
pub const LATERAL_REACHING_FACTOR: f64 = 0.8;
/// Altitude pole [rad/s] and reaching factor (≈ 10 /s).
pub const ALTITUDE_DESIGN: (f64, f64) = (1.5, 0.9);
/// Yaw pole [rad/s] and reaching factor (≈ 10 /s).
pub const YAW_DESIGN: (f64, f64) = (1.0, 0.9);
/// Default horizon: `t_f = N·T` = 1 s at 10 ms (immaterial to the applied
/// control since `H = Q`).
pub const DEFAULT_HORIZON: usize = 100;

/// What the z–ψ thrust weight `r11` penalises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ThrustPenalty {
    /// `u − u_ff`, `u_ff = m(g + z̈_r)/(cosθ cosφ)`: the error settles to zero.
    #[default]
    AboutFeedForward,
    /// `u` itself (eq. 4 as printed: energy). The hover thrust then costs a
    /// steady altitude error `−ρ g T / ((1 − ρ) a)` below the reference (for
    /// `E = w wᵀ`, `w = [a, 1]`), 0.59 m with the default altitude design.
    Absolute,
}

/// A rejected [`SdnlcConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SdnlcConfigError {
    #[error("period must be finite and > 0")]
    InvalidPeriod,
    #[error("mass, gravity, inertia, thrust and torque limits must be finite and > 0")]
    InvalidVehicle,
    #[error("reference tilt limit must be in (0, π/2)")]
    InvalidTiltLimit,
    #[error("{0}: H and Q must be finite, symmetric and positive semi-definite")]
    InvalidStateWeight(&'static str),
    #[error("{0}: R must be finite, symmetric and positive definite")]
    InvalidInputWeight(&'static str),
    #[error("{0}: horizon must be ≥ 1")]
    InvalidHorizon(&'static str),
}

/// The SDNLC's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdnlcConfig {
    /// Mass, inertia (τ → torque), thrust and torque limits.
    pub vehicle: QuadrotorParams,
    /// Sample time `T` [s] (Table 1: 0.01).
    pub period_s: f64,
    /// z–ψ weights (eq. 10), input `[u, τ_ψ]`.
    pub vertical_yaw: Weights<4, 2>,
    /// y–φ weights (eq. 11), input `τ_φ`.
    pub lateral_y: Weights<4, 1>,
    /// x–θ weights, input `τ_θ`.
    pub lateral_x: Weights<4, 1>,
    pub thrust_penalty: ThrustPenalty,
    /// Bound of the tilt references φ_r, θ_r [rad] (§2: |φ|, |θ| < π/4).
    pub max_reference_tilt_rad: f64,
}

impl SdnlcConfig {
    /// Weights of the default design ([`LATERAL_POLES_RADPS`],
    /// [`ALTITUDE_DESIGN`], [`YAW_DESIGN`]) for `vehicle` at `period_s`.
    pub fn designed(vehicle: QuadrotorParams, period_s: f64) -> Self {
        let g = vehicle.gravity_mps2;
        let lateral = |k| {
            lateral_weights(
                LATERAL_POLES_RADPS,
                LATERAL_REACHING_FACTOR,
                k,
                period_s,
                DEFAULT_HORIZON,
            )
        };
        Self {
            vehicle,
            period_s,
            vertical_yaw: vertical_yaw_weights(
                ALTITUDE_DESIGN,
                YAW_DESIGN,
                vehicle.mass_kg,
                period_s,
                DEFAULT_HORIZON,
            ),
            // Roll right (+φ) accelerates −y; pitch nose down (+θ) accelerates +x.
            lateral_y: lateral(-g),
            lateral_x: lateral(g),
            thrust_penalty: ThrustPenalty::default(),
            max_reference_tilt_rad: FRAC_PI_4,
        }
    }

    pub fn validate(&self) -> Result<(), SdnlcConfigError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.period_s) {
            return Err(SdnlcConfigError::InvalidPeriod);
        }
        let v = &self.vehicle;
        let vehicle_valid = positive(v.mass_kg)
            && positive(v.gravity_mps2)
            && positive(v.max_thrust_n)
            && v.inertia_kgm2.iter().all(|&j| positive(j))
            && v.max_torque_nm.iter().all(|&t| positive(t));
        if !vehicle_valid {
            return Err(SdnlcConfigError::InvalidVehicle);
        }
        if !(positive(self.max_reference_tilt_rad)
            && self.max_reference_tilt_rad < std::f64::consts::FRAC_PI_2)
        {
            return Err(SdnlcConfigError::InvalidTiltLimit);
        }
        self.vertical_yaw.validate("z–ψ")?;
        self.lateral_y.validate("y–φ")?;
        self.lateral_x.validate("x–θ")
    }

    /// The SDNLC inputs as the actuator command: thrust clamped to
    /// `[0, max_thrust]`, torque `J·τ` (τ as body angular acceleration, eq. 2)
    /// clamped per axis to `±max_torque`. Returns `(thrust_n, torque_nm)`.
    pub fn wrench(&self, inputs: &SdnlcInputs) -> (f64, Vector3<f64>) {
        let v = &self.vehicle;
        let torque = v
            .inertia_kgm2
            .component_mul(&inputs.angular_acceleration_radps2)
            .zip_map(&v.max_torque_nm, |t, max| t.clamp(-max, max));
        (inputs.thrust_n.clamp(0.0, v.max_thrust_n), torque)
    }
}

impl Default for SdnlcConfig {
    /// The [`x550_params`] vehicle at Table 1's `T` = 10 ms.
    fn default() -> Self {
        Self::designed(x550_params(), 0.01)
    }
}

/// The measured state (the process estimates velocities from GPS).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadState {
    /// World position [m].
    pub position_m: Vector3<f64>,
    /// World velocity [m/s].
    pub velocity_mps: Vector3<f64>,
    /// (roll φ, pitch θ, yaw ψ), `R = Rz(ψ)·Ry(θ)·Rx(φ)` [rad].
    pub roll_pitch_yaw_rad: Vector3<f64>,
    /// Body angular velocity (FLU) [rad/s].
    pub body_rates_radps: Vector3<f64>,
}

impl QuadState {
    fn is_finite(&self) -> bool {
        [
            &self.position_m,
            &self.velocity_mps,
            &self.roll_pitch_yaw_rad,
            &self.body_rates_radps,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
    }
}

/// The trajectory to track, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub position_m: Vector3<f64>,
    pub velocity_mps: Vector3<f64>,
    pub acceleration_mps2: Vector3<f64>,
    /// Heading ψ_r [rad] (ψ̇_r = ψ̈_r = 0).
    pub yaw_rad: f64,
}

impl Reference {
    /// Holding `position_m` at heading `yaw_rad`.
    pub fn hold(position_m: Vector3<f64>, yaw_rad: f64) -> Self {
        Self {
            position_m,
            velocity_mps: Vector3::zeros(),
            acceleration_mps2: Vector3::zeros(),
            yaw_rad,
        }
    }

    fn is_finite(&self) -> bool {
        [
            &self.position_m,
            &self.velocity_mps,
            &self.acceleration_mps2,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
            && self.yaw_rad.is_finite()
    }
}

/// The four SDNLC inputs of eq. 1–2.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SdnlcInputs {
    /// Total thrust `u` [N].
    pub thrust_n: f64,
    /// `(τ_φ, τ_θ, τ_ψ)`, angular accelerations [rad/s²].
    pub angular_acceleration_radps2: Vector3<f64>,
}

/// One period's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Total thrust along body +z, saturated [N].
    pub thrust_n: f64,
    /// Body torques (FLU), saturated [N·m].
    pub torque_nm: Vector3<f64>,
    /// The laws' raw inputs, before saturation.
    pub raw: SdnlcInputs,
    /// True when the thrust or a torque was clipped.
    pub saturated: bool,
    /// Tilt references `(φ_r, θ_r)` [rad].
    pub tilt_reference_rad: Vector2<f64>,
}

/// Euler-angle rates `(φ̇, θ̇, ψ̇)` of body rates `(p, q, r)` for ZYX angles.
pub fn euler_rates(
    roll_pitch_yaw_rad: &Vector3<f64>,
    body_rates_radps: &Vector3<f64>,
) -> Vector3<f64> {
    let (sin_roll, cos_roll) = roll_pitch_yaw_rad.x.sin_cos();
    let cos_pitch = roll_pitch_yaw_rad.y.cos();
    let tan_pitch = roll_pitch_yaw_rad.y.tan();
    let (p, q, r) = (body_rates_radps.x, body_rates_radps.y, body_rates_radps.z);
    let yawing = q * sin_roll + r * cos_roll;
    Vector3::new(
        p + yawing * tan_pitch,
        q * cos_roll - r * sin_roll,
        yawing / cos_pitch,
    )
}

/// Thrust below which no tilt reference is formed [N].
const MIN_TILT_THRUST_N: f64 = 1e-6;

/// The SDNLC; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct Sdnlc {
    config: SdnlcConfig,
    last: Option<Output>,
}

impl Sdnlc {
    pub fn new(config: SdnlcConfig) -> Result<Self, SdnlcConfigError> {
        config.validate()?;
        Ok(Self { config, last: None })
    }

    pub fn config(&self) -> &SdnlcConfig {
        &self.config
    }

    /// The last accepted update's output.
    pub fn last_output(&self) -> Option<&Output> {
        self.last.as_ref()
    }

    /// The first control of each subsystem's sequence (receding horizon): z–ψ
    /// first, then y–φ and x–θ with its saturated thrust as parameter. Rejects
    /// non-finite inputs before touching any state.
    pub fn update(
        &mut self,
        state: &QuadState,
        reference: &Reference,
    ) -> Result<Output, InputError> {
        if !(state.is_finite() && reference.is_finite()) {
            return Err(InputError::NonFinite);
        }
        let c = &self.config;
        let v = &c.vehicle;
        let t = c.period_s;
        let (roll, pitch, yaw) = (
            state.roll_pitch_yaw_rad.x,
            state.roll_pitch_yaw_rad.y,
            state.roll_pitch_yaw_rad.z,
        );
        // Eq. 2's states are Euler-angle rates: convert the measured body rates.
        let rates = euler_rates(&state.roll_pitch_yaw_rad, &state.body_rates_radps);
        let position_error = state.position_m - reference.position_m;
        let velocity_error = state.velocity_mps - reference.velocity_mps;
        let accel_ref = reference.acceleration_mps2;

        // z–ψ (eq. 10).
        let cos_tilt = roll.cos() * pitch.cos();
        let thrust_offset_n = match c.thrust_penalty {
            // Choice: beyond 60° of tilt (cosθ cosφ < ½) the feed-forward stops growing.
            ThrustPenalty::AboutFeedForward => {
                (v.mass_kg * (v.gravity_mps2 + accel_ref.z) / cos_tilt.max(0.5)).max(0.0)
            }
            ThrustPenalty::Absolute => 0.0,
        };
        let vertical_model = VerticalYawModel {
            period_s: t,
            mass_kg: v.mass_kg,
            gravity_mps2: v.gravity_mps2,
            cos_tilt,
            reference_acceleration_mps2: accel_ref.z,
            thrust_offset_n,
        };
        let x_zpsi = Vector4::new(
            position_error.z,
            velocity_error.z,
            wrap_angle(yaw - reference.yaw_rad),
            rates.z,
        );
        let u_zpsi = first_control(&vertical_model, &x_zpsi, &c.vertical_yaw);
        let thrust_raw = thrust_offset_n + u_zpsi[0];
        let thrust_n = thrust_raw.clamp(0.0, v.max_thrust_n);

        // Choice: the paper flies at ψ ≈ 0 and eq. 1 has no yaw; the lateral
        // errors are taken in the heading frame (world rotated by the measured
        // yaw), its rotation rate neglected.
        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        let heading = |w: &Vector3<f64>| {
            Vector2::new(
                cos_yaw * w.x + sin_yaw * w.y,
                -sin_yaw * w.x + cos_yaw * w.y,
            )
        };
        let (e_p, e_v, a_r) = (
            heading(&position_error),
            heading(&velocity_error),
            heading(&accel_ref),
        );
        // Choice: the tilt giving the reference acceleration, `k·sin α_r = a_r`,
        // bounded by §2's |φ|, |θ| < π/4; its rate (needs the jerk) is neglected.
        let max_sin = c.max_reference_tilt_rad.sin();
        let tilt_reference = |k: f64, a: f64| {
            if thrust_n > MIN_TILT_THRUST_N {
                (a / k).clamp(-max_sin, max_sin).asin()
            } else {
                0.0
            }
        };

        // y–φ (eq. 11 in fleetlab's frame): ÿ_h = −(u/m) sin φ, with the
        // saturated thrust of this step as the known parameter u(k).
        let k_y = -thrust_n / v.mass_kg;
        let roll_ref = tilt_reference(k_y, a_r.y);
        let y_model = LateralModel {
            period_s: t,
            acceleration_per_sine_mps2: k_y,
            reference_angle_rad: roll_ref,
            reference_acceleration_mps2: a_r.y,
        };
        let x_y = Vector4::new(e_p.y, e_v.y, roll - roll_ref, rates.x);
        let tau_roll = first_control(&y_model, &x_y, &c.lateral_y)[0];

        // x–θ: ẍ_h = (u/m) cos φ sin θ.
        let k_x = thrust_n * roll.cos() / v.mass_kg;
        let pitch_ref = tilt_reference(k_x, a_r.x);
        let x_model = LateralModel {
            period_s: t,
            acceleration_per_sine_mps2: k_x,
            reference_angle_rad: pitch_ref,
            reference_acceleration_mps2: a_r.x,
        };
        let x_x = Vector4::new(e_p.x, e_v.x, pitch - pitch_ref, rates.y);
        let tau_pitch = first_control(&x_model, &x_x, &c.lateral_x)[0];

        let raw = SdnlcInputs {
            thrust_n: thrust_raw,
            angular_acceleration_radps2: Vector3::new(tau_roll, tau_pitch, u_zpsi[1]),
        };
        let (thrust_n, torque_nm) = c.wrench(&raw);
        let unclipped = v
            .inertia_kgm2
            .component_mul(&raw.angular_acceleration_radps2);
        let output = Output {
            thrust_n,
            torque_nm,
            raw,
            saturated: thrust_n != thrust_raw || torque_nm != unclipped,
            tilt_reference_rad: Vector2::new(roll_ref, pitch_ref),
        };
        self.last = Some(output);
        Ok(output)
    }
}

/// Stage 0 of the receding horizon: `E = Q` (`N ≥ 2`) or `H` (`N = 1`).
/// Cannot fail for validated weights (`E ≥ 0`, `R > 0`); zero if it did.
fn first_control<const N: usize, const M: usize>(
    model: &impl AffineModel<N, M>,
    x: &SVector<f64, N>,
    weights: &Weights<N, M>,
) -> SVector<f64, M> {
    suboptimal_control(
        &model.f0(x),
        &model.f1(x),
        weights.stage_weight(0),
        &weights.r,
    )
    .unwrap_or_else(SVector::zeros)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    const T: f64 = 0.01;

    /// Eq. 1–2 in fleetlab's frame: p̈ = (u/m)·Rz(ψ)(cosφ sinθ, −sinφ, cosφ cosθ)
    /// − g ẑ, Euler-angle accelerations = τ.
    #[derive(Debug, Clone, Copy)]
    struct Plant {
        p: Vector3<f64>,
        v: Vector3<f64>,
        angles: Vector3<f64>,
        angle_rates: Vector3<f64>,
    }

    impl Plant {
        fn at(p: Vector3<f64>, yaw: f64) -> Self {
            Self {
                p,
                v: Vector3::zeros(),
                angles: Vector3::new(0.0, 0.0, yaw),
                angle_rates: Vector3::zeros(),
            }
        }

        fn derivative(&self, thrust: f64, tau: &Vector3<f64>, params: &QuadrotorParams) -> Self {
            let (phi, theta, psi) = (self.angles.x, self.angles.y, self.angles.z);
            let body_z_heading =
                Vector3::new(phi.cos() * theta.sin(), -phi.sin(), phi.cos() * theta.cos());
            let (s, c) = psi.sin_cos();
            let body_z = Vector3::new(
                c * body_z_heading.x - s * body_z_heading.y,
                s * body_z_heading.x + c * body_z_heading.y,
                body_z_heading.z,
            );
            Self {
                p: self.v,
                v: body_z * (thrust / params.mass_kg) - Vector3::z() * params.gravity_mps2,
                angles: self.angle_rates,
                angle_rates: *tau,
            }
        }

        fn add(&self, h: f64, d: &Self) -> Self {
            Self {
                p: self.p + d.p * h,
                v: self.v + d.v * h,
                angles: self.angles + d.angles * h,
                angle_rates: self.angle_rates + d.angle_rates * h,
            }
        }

        fn euler(&self, h: f64, thrust: f64, tau: &Vector3<f64>, params: &QuadrotorParams) -> Self {
            self.add(h, &self.derivative(thrust, tau, params))
        }

        fn rk4(&self, h: f64, thrust: f64, tau: &Vector3<f64>, params: &QuadrotorParams) -> Self {
            let k1 = self.derivative(thrust, tau, params);
            let k2 = self.add(h / 2.0, &k1).derivative(thrust, tau, params);
            let k3 = self.add(h / 2.0, &k2).derivative(thrust, tau, params);
            let k4 = self.add(h, &k3).derivative(thrust, tau, params);
            Self {
                p: self.p + (k1.p + k2.p * 2.0 + k3.p * 2.0 + k4.p) * (h / 6.0),
                v: self.v + (k1.v + k2.v * 2.0 + k3.v * 2.0 + k4.v) * (h / 6.0),
                angles: self.angles
                    + (k1.angles + k2.angles * 2.0 + k3.angles * 2.0 + k4.angles) * (h / 6.0),
                angle_rates: self.angle_rates
                    + (k1.angle_rates
                        + k2.angle_rates * 2.0
                        + k3.angle_rates * 2.0
                        + k4.angle_rates)
                        * (h / 6.0),
            }
        }

        /// Body rates of the Euler-angle rates (inverse of [`euler_rates`]).
        fn measure(&self) -> QuadState {
            let (phi, theta) = (self.angles.x, self.angles.y);
            let d = self.angle_rates;
            QuadState {
                position_m: self.p,
                velocity_mps: self.v,
                roll_pitch_yaw_rad: self.angles,
                body_rates_radps: Vector3::new(
                    d.x - d.z * theta.sin(),
                    d.y * phi.cos() + d.z * theta.cos() * phi.sin(),
                    -d.y * phi.sin() + d.z * theta.cos() * phi.cos(),
                ),
            }
        }

        fn to_vector(self) -> SVector<f64, 12> {
            let mut x = SVector::<f64, 12>::zeros();
            x.fixed_rows_mut::<3>(0).copy_from(&self.p);
            x.fixed_rows_mut::<3>(3).copy_from(&self.v);
            x.fixed_rows_mut::<3>(6).copy_from(&self.angles);
            x.fixed_rows_mut::<3>(9).copy_from(&self.angle_rates);
            x
        }

        fn from_vector(x: &SVector<f64, 12>) -> Self {
            Self {
                p: x.fixed_rows::<3>(0).into(),
                v: x.fixed_rows::<3>(3).into(),
                angles: x.fixed_rows::<3>(6).into(),
                angle_rates: x.fixed_rows::<3>(9).into(),
            }
        }
    }

    /// The angular accelerations the saturated torques produce.
    fn applied_tau(output: &Output, params: &QuadrotorParams) -> Vector3<f64> {
        output.torque_nm.component_div(&params.inertia_kgm2)
    }

    fn max_modulus(eigenvalues: &[nalgebra::Complex<f64>]) -> f64 {
        eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max)
    }

    #[test]
    fn generic_formula_matches_hand_computed_scalar_case() {
        // x(k+1) = 1.0·x + 0.5·u, E = 2, R = 1, x = 3:
        // u = −(0.5·2·0.5 + 1)⁻¹·0.5·2·(1.0·3) = −3/1.5 = −2.
        let u = suboptimal_control(
            &SVector::<f64, 1>::new(3.0),
            &SMatrix::<f64, 1, 1>::new(0.5),
            &SMatrix::<f64, 1, 1>::new(2.0),
            &SMatrix::<f64, 1, 1>::new(1.0),
        )
        .unwrap();
        assert!((u[0] + 2.0).abs() < 1e-12);
        // It minimises ½E(f0 + f1 u)² + ½R u² (eq. 5): the gradient vanishes.
        let gradient = 0.5 * 2.0 * (3.0 + 0.5 * u[0]) + 1.0 * u[0];
        assert!(gradient.abs() < 1e-12);
        // R = 0 is refused only if f1ᵀEf1 is singular too.
        assert!(
            suboptimal_control(
                &SVector::<f64, 1>::new(3.0),
                &SMatrix::<f64, 1, 1>::new(0.0),
                &SMatrix::<f64, 1, 1>::new(2.0),
                &SMatrix::<f64, 1, 1>::new(0.0),
            )
            .is_none()
        );
    }

    #[test]
    fn vertical_law_is_the_papers_f1_f2() {
        // §3.2: ũ = −F1·[x1, x2] + F2, F1 = c0·[E21, E21 T + E22],
        // F2 = c0·E22 g T, c0 = m T c/(r11 m² + E22 T² c²) (E12 = E21, ψ block apart).
        let (m, g, c) = (1.5, 9.81, 0.9);
        let (e21, e22, r11) = (3.0, 2.0, 1e-5);
        let mut e = Matrix4::zeros();
        e[(0, 0)] = 5.0;
        e[(0, 1)] = e21;
        e[(1, 0)] = e21;
        e[(1, 1)] = e22;
        e[(3, 3)] = 1.0;
        let model = VerticalYawModel {
            period_s: T,
            mass_kg: m,
            gravity_mps2: g,
            cos_tilt: c,
            reference_acceleration_mps2: 0.0,
            thrust_offset_n: 0.0,
        };
        let x = Vector4::new(0.3, -0.2, 0.0, 0.0);
        let u = suboptimal_control(
            &model.f0(&x),
            &model.f1(&x),
            &e,
            &(Matrix2::identity() * r11),
        )
        .unwrap();
        let c0 = m * T * c / (r11 * m * m + e22 * T * T * c * c);
        let expected = -c0 * (e21 * x[0] + (e21 * T + e22) * x[1]) + c0 * e22 * g * T;
        assert!(
            (u[0] - expected).abs() < 1e-9 * expected.abs(),
            "{u} vs {expected}"
        );
    }

    #[test]
    fn sequence_first_stage_is_the_receding_control_and_last_uses_h() {
        let config = SdnlcConfig::default();
        let model = LateralModel {
            period_s: T,
            acceleration_per_sine_mps2: -config.vehicle.gravity_mps2,
            reference_angle_rad: 0.0,
            reference_acceleration_mps2: 0.0,
        };
        let mut weights = config.lateral_y;
        weights.horizon = 5;
        weights.h = weights.q * 4.0;
        let x0 = Vector4::new(0.5, 0.1, -0.05, 0.2);
        let mut controls = [SVector::<f64, 1>::zeros(); 5];
        let final_state = suboptimal_sequence(&model, &x0, &weights, &mut controls).unwrap();
        assert_eq!(controls[0], first_control(&model, &x0, &weights));
        // Roll out by hand: stages 0–3 with Q, stage 4 with H.
        let mut x = x0;
        for (stage, u) in controls.iter().enumerate() {
            let e = if stage == 4 { weights.h } else { weights.q };
            let expected =
                suboptimal_control(&model.f0(&x), &model.f1(&x), &e, &weights.r).unwrap();
            assert!((expected - u).norm() < 1e-12);
            x = model.step(&x, u);
        }
        assert!((x - final_state).norm() < 1e-12);
        assert!(suboptimal_sequence(&model, &x0, &weights, &mut controls[..4]).is_none());
    }

    #[test]
    fn config_validation() {
        let good = SdnlcConfig::default();
        assert_eq!(good.validate(), Ok(()));
        let mut bad = good;
        bad.period_s = 0.0;
        assert_eq!(bad.validate(), Err(SdnlcConfigError::InvalidPeriod));
        let mut bad = good;
        bad.vehicle.inertia_kgm2.y = f64::NAN;
        assert_eq!(bad.validate(), Err(SdnlcConfigError::InvalidVehicle));
        let mut bad = good;
        bad.lateral_x.q[(0, 0)] = -1.0;
        assert_eq!(
            bad.validate(),
            Err(SdnlcConfigError::InvalidStateWeight("x–θ"))
        );
        let mut bad = good;
        bad.lateral_y.h[(0, 3)] += 1.0; // not symmetric
        assert_eq!(
            bad.validate(),
            Err(SdnlcConfigError::InvalidStateWeight("y–φ"))
        );
        let mut bad = good;
        bad.vertical_yaw.r[(1, 1)] = 0.0;
        assert_eq!(
            bad.validate(),
            Err(SdnlcConfigError::InvalidInputWeight("z–ψ"))
        );
        let mut bad = good;
        bad.lateral_y.horizon = 0;
        assert_eq!(bad.validate(), Err(SdnlcConfigError::InvalidHorizon("y–φ")));
        let mut bad = good;
        bad.max_reference_tilt_rad = 2.0;
        assert_eq!(bad.validate(), Err(SdnlcConfigError::InvalidTiltLimit));
        assert!(Sdnlc::new(bad).is_err());
    }

    #[test]
    fn non_finite_input_is_rejected_without_touching_state() {
        let mut sdnlc = Sdnlc::new(SdnlcConfig::default()).unwrap();
        let mut state = Plant::at(Vector3::new(0.0, 0.0, 1.0), 0.0).measure();
        let reference = Reference::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let first = sdnlc.update(&state, &reference).unwrap();
        state.body_rates_radps.y = f64::NAN;
        assert_eq!(sdnlc.update(&state, &reference), Err(InputError::NonFinite));
        let mut bad_reference = reference;
        bad_reference.acceleration_mps2.x = f64::INFINITY;
        state.body_rates_radps.y = 0.0;
        assert_eq!(
            sdnlc.update(&state, &bad_reference),
            Err(InputError::NonFinite)
        );
        assert_eq!(sdnlc.last_output(), Some(&first));
    }

    #[test]
    fn x550_parameters_and_wrench() {
        let params = x550_params();
        eprintln!(
            "x550: m {} kg, J {:?} kg·m², thrust ≤ {} N, torque ≤ {:.3?} N·m",
            params.mass_kg,
            params.inertia_kgm2.as_slice(),
            params.max_thrust_n,
            params.max_torque_nm.as_slice()
        );
        assert_eq!(params.mass_kg, 1.5);
        assert!((params.max_torque_nm.x - 1.75).abs() < 0.01);
        assert!((params.max_torque_nm.z - 0.144).abs() < 1e-9);
        let j = params.inertia_kgm2;
        assert!(j.z <= j.x + j.y);
        let config = SdnlcConfig::default();
        let (thrust, torque) = config.wrench(&SdnlcInputs {
            thrust_n: 50.0,
            angular_acceleration_radps2: Vector3::new(10.0, -100.0, 1.0),
        });
        assert_eq!(thrust, 36.0);
        assert!((torque.x - 0.285).abs() < 1e-12);
        assert_eq!(torque.y, -params.max_torque_nm.y);
        assert!((torque.z - 0.0508).abs() < 1e-12);
        let (thrust, _) = config.wrench(&SdnlcInputs {
            thrust_n: -1.0,
            ..Default::default()
        });
        assert_eq!(thrust, 0.0);
    }

    #[test]
    fn hover_needs_the_hover_thrust_and_nothing_else() {
        let config = SdnlcConfig::default();
        let mut sdnlc = Sdnlc::new(config).unwrap();
        let hover = Vector3::new(2.0, -1.0, 1.0);
        let output = sdnlc
            .update(
                &Plant::at(hover, 0.7).measure(),
                &Reference::hold(hover, 0.7),
            )
            .unwrap();
        assert!((output.thrust_n - config.vehicle.hover_thrust_n()).abs() < 1e-9);
        assert!(output.torque_nm.norm() < 1e-12);
        assert!(!output.saturated);
    }

    /// The 12-state closed loop (Euler plant of eq. 1–2 and the SDNLC) about
    /// hover, by central differences.
    fn closed_loop_jacobian(config: SdnlcConfig) -> SMatrix<f64, 12, 12> {
        let params = config.vehicle;
        let hover = Vector3::new(0.0, 0.0, 1.0);
        let reference = Reference::hold(hover, 0.0);
        let map = |x: &SVector<f64, 12>| {
            let plant = Plant::from_vector(x);
            let output = Sdnlc::new(config)
                .unwrap()
                .update(&plant.measure(), &reference)
                .unwrap();
            plant
                .euler(
                    config.period_s,
                    output.thrust_n,
                    &applied_tau(&output, &params),
                    &params,
                )
                .to_vector()
        };
        let x0 = Plant::at(hover, 0.0).to_vector();
        let h = 1e-6;
        let mut jacobian = SMatrix::<f64, 12, 12>::zeros();
        for i in 0..12 {
            let mut dx = SVector::<f64, 12>::zeros();
            dx[i] = h;
            jacobian.set_column(i, &((map(&(x0 + dx)) - map(&(x0 - dx))) / (2.0 * h)));
        }
        jacobian
    }

    #[test]
    fn linearised_loops_are_stable() {
        let jacobian = closed_loop_jacobian(SdnlcConfig::default());
        // Subsystem blocks: (z, ż, ψ, ψ̇), (y, ẏ, φ, φ̇), (x, ẋ, θ, θ̇).
        let block = |idx: [usize; 4]| Matrix4::from_fn(|r, c| jacobian[(idx[r], idx[c])]);
        let blocks = [
            ("z–ψ", block([2, 5, 8, 11])),
            ("y–φ", block([1, 4, 6, 9])),
            ("x–θ", block([0, 3, 7, 10])),
        ];
        for (name, m) in &blocks {
            let eig = m.complex_eigenvalues();
            let rho = max_modulus(eig.as_slice());
            let rates: Vec<String> = eig
                .iter()
                .map(|l| format!("{:.4}{:+.4}i", l.re, l.im))
                .collect();
            // Continuous equivalents s = ln(λ)/T and their damping ratios.
            let damping = eig
                .iter()
                .map(|l| {
                    let s = l.ln() / T;
                    -s.re / s.norm()
                })
                .fold(f64::INFINITY, f64::min);
            let poles: Vec<String> = eig
                .iter()
                .map(|l| {
                    let s = l.ln() / T;
                    format!("{:.2}{:+.2}i", s.re, s.im)
                })
                .collect();
            eprintln!(
                "{name}: eigenvalues [{}], max |λ| = {rho:.5}; s = ln(λ)/T = [{}] rad/s, min ζ = {damping:.2}",
                rates.join(", "),
                poles.join(", ")
            );
            assert!(rho < 1.0, "{name}: |λ| = {rho}");
            assert!(damping > 0.5, "{name}: ζ = {damping}");
        }
        let rho = max_modulus(jacobian.complex_eigenvalues().as_slice());
        eprintln!("full 12-state loop: max |λ| = {rho:.5}");
        assert!(rho < 0.99);
        // The subsystems decouple at hover: the blocks carry the whole spectrum.
        let mut off_blocks = jacobian;
        for idx in [[2, 5, 8, 11], [1, 4, 6, 9], [0, 3, 7, 10]] {
            for r in idx {
                for c in idx {
                    off_blocks[(r, c)] = 0.0;
                }
            }
        }
        assert!(off_blocks.amax() < 1e-6, "coupling {}", off_blocks.amax());
    }

    #[test]
    fn papers_lateral_pattern_without_e42_does_not_settle() {
        // The paper's E_{y,φ} has no e42 (velocity error only through e41·T).
        let mut config = SdnlcConfig::default();
        for weights in [&mut config.lateral_x, &mut config.lateral_y] {
            for e in [&mut weights.h, &mut weights.q] {
                e[(1, 3)] = 0.0;
                e[(3, 1)] = 0.0;
                e[(1, 1)] = 0.0; // keeps E ≥ 0; row 2 does not enter the law
                e[(0, 1)] = 0.0;
                e[(1, 0)] = 0.0;
                e[(1, 2)] = 0.0;
                e[(2, 1)] = 0.0;
            }
        }
        assert_eq!(config.validate(), Ok(()));
        let rho = max_modulus(
            closed_loop_jacobian(config)
                .complex_eigenvalues()
                .as_slice(),
        );
        eprintln!("paper's E pattern (e42 = 0), same other weights: max |λ| = {rho:.5}");
        assert!(rho >= 1.0);
    }

    struct Run {
        final_plant: Plant,
        max_tilt_rad: f64,
        max_abs_delta: SdnlcInputs,
        max_abs_delta_after_first: SdnlcInputs,
        saturated_steps: usize,
        peak_error: Vector3<f64>,
    }

    /// Flies `steps` control periods; `integrate` advances the plant over one
    /// period with the command held. `reference(k)` is the reference at step k.
    fn fly(
        config: SdnlcConfig,
        mut plant: Plant,
        steps: usize,
        reference: impl Fn(usize) -> Reference,
        integrate: impl Fn(&Plant, f64, &Vector3<f64>) -> Plant,
    ) -> (Run, Vec<(Plant, Output)>) {
        let params = config.vehicle;
        let mut sdnlc = Sdnlc::new(config).unwrap();
        let mut trace = Vec::with_capacity(steps);
        let mut previous: Option<Output> = None;
        let mut run = Run {
            final_plant: plant,
            max_tilt_rad: 0.0,
            max_abs_delta: SdnlcInputs::default(),
            max_abs_delta_after_first: SdnlcInputs::default(),
            saturated_steps: 0,
            peak_error: Vector3::zeros(),
        };
        for k in 0..steps {
            let r = reference(k);
            let output = sdnlc.update(&plant.measure(), &r).unwrap();
            if let Some(prev) = previous {
                let d_thrust = (output.thrust_n - prev.thrust_n).abs();
                let d_tau = (applied_tau(&output, &params) - applied_tau(&prev, &params)).abs();
                let bump = |m: &mut SdnlcInputs| {
                    m.thrust_n = m.thrust_n.max(d_thrust);
                    m.angular_acceleration_radps2 = m.angular_acceleration_radps2.sup(&d_tau);
                };
                bump(&mut run.max_abs_delta);
                // A jump: the reference left its own velocity's prediction.
                let prev_ref = reference(k - 1);
                let jumped =
                    (r.position_m - prev_ref.position_m - prev_ref.velocity_mps * T).norm() > 1e-9
                        || r.yaw_rad != prev_ref.yaw_rad;
                if !jumped {
                    bump(&mut run.max_abs_delta_after_first);
                }
            }
            previous = Some(output);
            if output.saturated {
                run.saturated_steps += 1;
            }
            plant = integrate(&plant, output.thrust_n, &applied_tau(&output, &params));
            run.max_tilt_rad = run
                .max_tilt_rad
                .max((plant.angles.x.cos() * plant.angles.y.cos()).acos());
            run.peak_error = run
                .peak_error
                .sup(&(plant.p - reference(k + 1).position_m).abs());
            trace.push((plant, output));
        }
        run.final_plant = plant;
        (run, trace)
    }

    fn euler_plant(params: QuadrotorParams) -> impl Fn(&Plant, f64, &Vector3<f64>) -> Plant {
        move |p, thrust, tau| p.euler(T, thrust, tau, &params)
    }

    fn rk4_plant(params: QuadrotorParams) -> impl Fn(&Plant, f64, &Vector3<f64>) -> Plant {
        move |p, thrust, tau| {
            let mut next = *p;
            for _ in 0..10 {
                next = next.rk4(0.001, thrust, tau, &params);
            }
            next
        }
    }

    fn assert_settled(name: &str, plant: &Plant, target: &Reference, tolerance_m: f64) {
        let error = (plant.p - target.position_m).norm();
        let yaw_error = wrap_angle(plant.angles.z - target.yaw_rad).abs();
        eprintln!(
            "{name}: final position error {:.2e} m, yaw error {:.2e} rad, speed {:.2e} m/s",
            error,
            yaw_error,
            plant.v.norm()
        );
        assert!(error < tolerance_m, "{name}: {error} m");
        assert!(yaw_error < 0.01, "{name}: yaw {yaw_error}");
        assert!(plant.v.norm() < 0.01);
    }

    #[test]
    fn subsystems_stabilise_the_euler_model_from_an_offset() {
        let config = SdnlcConfig::default();
        let target = Reference::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        // x = 1 m, y = −1 m, z = 0 (→ 1 m), ψ = 0.3 rad.
        let start = Plant::at(Vector3::new(1.0, -1.0, 0.0), 0.3);
        let (run, trace) = fly(config, start, 1500, |_| target, euler_plant(config.vehicle));
        let settle = |axis: usize, band: f64| {
            trace
                .iter()
                .rposition(|(p, _)| (p.p[axis] - target.position_m[axis]).abs() > band)
                .map_or(0.0, |k| (k + 1) as f64 * T)
        };
        eprintln!(
            "Euler model from (1, −1, 0) m, ψ 0.3: 2 cm settling x {:.2} s, y {:.2} s, z {:.2} s; \
             max tilt {:.1}°, {} saturated steps",
            settle(0, 0.02),
            settle(1, 0.02),
            settle(2, 0.02),
            run.max_tilt_rad.to_degrees(),
            run.saturated_steps
        );
        assert_settled("Euler model", &run.final_plant, &target, 1e-3);
        assert!(run.max_tilt_rad < FRAC_PI_4);
        // No overshoot beyond 5 % on any axis.
        let overshoot_x = trace.iter().map(|(p, _)| -p.p.x).fold(f64::MIN, f64::max);
        let overshoot_y = trace.iter().map(|(p, _)| p.p.y).fold(f64::MIN, f64::max);
        let overshoot_z = trace
            .iter()
            .map(|(p, _)| p.p.z - 1.0)
            .fold(f64::MIN, f64::max);
        eprintln!("overshoot x {overshoot_x:.3} m, y {overshoot_y:.3} m, z {overshoot_z:.3} m");
        assert!(overshoot_x < 0.05 && overshoot_y < 0.05 && overshoot_z < 0.05);
    }

    #[test]
    fn absolute_thrust_penalty_leaves_the_predicted_altitude_offset() {
        let config = SdnlcConfig {
            thrust_penalty: ThrustPenalty::Absolute,
            ..SdnlcConfig::default()
        };
        let target = Reference::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let (run, _) = fly(
            config,
            Plant::at(target.position_m, 0.0),
            2000,
            |_| target,
            euler_plant(config.vehicle),
        );
        let (a, rho) = ALTITUDE_DESIGN;
        let predicted = -rho * config.vehicle.gravity_mps2 * T / ((1.0 - rho) * a);
        let offset = run.final_plant.p.z - 1.0;
        eprintln!(
            "Absolute thrust penalty (eq. 4 as printed): altitude offset {offset:.4} m (predicted {predicted:.4} m)"
        );
        assert!((offset - predicted).abs() < 1e-3);
    }

    #[test]
    fn tracks_an_x_ramp_with_bounded_error() {
        let config = SdnlcConfig::default();
        let speed = 0.5;
        let reference = |k: usize| Reference {
            position_m: Vector3::new(speed * k as f64 * T, 0.0, 1.0),
            velocity_mps: Vector3::new(speed, 0.0, 0.0),
            acceleration_mps2: Vector3::zeros(),
            yaw_rad: 0.0,
        };
        let start = Plant::at(Vector3::new(0.0, 0.0, 1.0), 0.0);
        for (name, integrate) in [
            (
                "Euler",
                Box::new(euler_plant(config.vehicle))
                    as Box<dyn Fn(&Plant, f64, &Vector3<f64>) -> Plant>,
            ),
            ("RK4", Box::new(rk4_plant(config.vehicle))),
        ] {
            let steps = 2000;
            let (run, trace) = fly(config, start, steps, reference, integrate);
            let steady = trace[steps - 500..]
                .iter()
                .enumerate()
                .map(|(i, (p, _))| (p.p.x - reference(steps - 500 + i + 1).position_m.x).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "{name}: x ramp 0.5 m/s: peak error {:.3} m (start at rest), steady error over the last 5 s {:.2e} m",
                run.peak_error.x, steady
            );
            assert!(steady < 1e-3);
            assert!(run.peak_error.x < 0.3);
        }
    }

    #[test]
    fn control_stays_smooth_through_a_reference_step() {
        let config = SdnlcConfig::default();
        let before = Reference::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let after = Reference::hold(Vector3::new(0.5, 0.5, 1.5), 0.2);
        let step_at = 100;
        let reference = |k: usize| if k < step_at { before } else { after };
        let (run, trace) = fly(
            config,
            Plant::at(before.position_m, 0.0),
            1500,
            reference,
            rk4_plant(config.vehicle),
        );
        let d = run.max_abs_delta;
        let d1 = run.max_abs_delta_after_first;
        eprintln!(
            "0.5 m step in x, y, z + 0.2 rad yaw: max |Δ| per step u {:.2} N, τφ {:.2}, τθ {:.2}, τψ {:.2} rad/s² \
             (at the step); after it u {:.3} N, τφ {:.3}, τθ {:.3}, τψ {:.3} rad/s²; {} saturated steps; tilt ≤ {:.1}°",
            d.thrust_n,
            d.angular_acceleration_radps2.x,
            d.angular_acceleration_radps2.y,
            d.angular_acceleration_radps2.z,
            d1.thrust_n,
            d1.angular_acceleration_radps2.x,
            d1.angular_acceleration_radps2.y,
            d1.angular_acceleration_radps2.z,
            run.saturated_steps,
            run.max_tilt_rad.to_degrees()
        );
        // Smooth: after the step itself, no input moves by more than a small
        // fraction of its range in one period.
        let limits = config
            .vehicle
            .max_torque_nm
            .component_div(&config.vehicle.inertia_kgm2);
        assert!(d1.thrust_n < 0.05 * config.vehicle.max_thrust_n);
        for axis in 0..3 {
            assert!(
                d1.angular_acceleration_radps2[axis] < 0.1 * limits[axis],
                "axis {axis}"
            );
        }
        // And no chattering: the roll input changes direction only a few times.
        let tau: Vec<f64> = trace
            .iter()
            .map(|(_, o)| o.raw.angular_acceleration_radps2.x)
            .collect();
        let reversals = tau
            .windows(3)
            .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0 && (w[2] - w[1]).abs() > 1e-3)
            .count();
        eprintln!("τφ direction reversals: {reversals}");
        assert!(reversals < 10);
        assert_settled("step (RK4)", &run.final_plant, &after, 1e-3);
    }

    #[test]
    fn closed_loop_against_the_continuous_nonlinear_model() {
        // RK4 at 1 ms, control held over each 10 ms period.
        let config = SdnlcConfig::default();
        let target = Reference::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let start = Plant::at(Vector3::new(1.0, -1.0, 0.0), 0.3);
        let (run, _) = fly(config, start, 1500, |_| target, rk4_plant(config.vehicle));
        eprintln!(
            "RK4 1 ms model from (1, −1, 0) m, ψ 0.3: max tilt {:.1}°, {} saturated steps",
            run.max_tilt_rad.to_degrees(),
            run.saturated_steps
        );
        assert_settled("RK4 model", &run.final_plant, &target, 1e-3);
        assert!(run.max_tilt_rad < FRAC_PI_4);
    }

    #[test]
    fn flies_sim_worlds_qdrone_with_550mm_parameters() {
        use sim_world::vehicles::QDroneParams;
        use sim_world::vehicles::{Command, Vehicle, VehicleModel};
        let params = x550_params();
        let sim_params = QDroneParams {
            mass: params.mass_kg,
            gravity: params.gravity_mps2,
            inertia: params.inertia_kgm2,
            l_roll: 2.0 * x550::LEVER_ARM_M,
            l_pitch: 2.0 * x550::LEVER_ARM_M,
            b: x550::MAX_MOTOR_THRUST_N,
            d: x550::YAW_TORQUE_PER_THRUST_M * x550::MAX_MOTOR_THRUST_N,
            ..QDroneParams::default()
        };
        let mut vehicle = Vehicle::new(
            VehicleModel::QDrone(sim_params),
            sim_world::vehicles::Pose::default(),
        );
        let mut sdnlc = Sdnlc::new(SdnlcConfig::default()).unwrap();
        let target = Reference::hold(Vector3::new(1.0, -1.0, 1.0), 0.3);
        let mut max_tilt: f64 = 0.0;
        let mut saturated = 0;
        for _ in 0..1500 {
            let s = vehicle.state();
            let (roll, pitch, yaw) = s.roll_pitch_yaw();
            let output = sdnlc
                .update(
                    &QuadState {
                        position_m: s.position,
                        velocity_mps: s.linear_velocity,
                        roll_pitch_yaw_rad: Vector3::new(roll, pitch, yaw),
                        body_rates_radps: s.angular_velocity,
                    },
                    &target,
                )
                .unwrap();
            vehicle
                .apply_command(Command::ThrustTorque {
                    thrust: output.thrust_n,
                    torque: output.torque_nm,
                })
                .unwrap();
            if vehicle.motor_allocation().is_some_and(|a| a.saturated) {
                saturated += 1;
            }
            for _ in 0..10 {
                vehicle.step(0.001, 0.0, &|_| Vector3::zeros());
            }
            max_tilt = max_tilt.max(
                (vehicle.state().orientation * Vector3::z())
                    .z
                    .clamp(-1.0, 1.0)
                    .acos(),
            );
        }
        let s = vehicle.state();
        let error = s.position - target.position_m;
        let yaw_error = wrap_angle(s.roll_pitch_yaw().2 - target.yaw_rad);
        eprintln!(
            "sim-world QDrone (550 mm params, 30 ms motor lag, rotor drag), takeoff to (1, −1, 1) m, ψ 0.3: \
             error after 15 s ({:.3}, {:.3}, {:.3}) m, yaw {:.4} rad, max tilt {:.1}°, {} steps with a motor clipped",
            error.x,
            error.y,
            error.z,
            yaw_error,
            max_tilt.to_degrees(),
            saturated
        );
        assert!(error.norm() < 0.05, "{error}");
        assert!(yaw_error.abs() < 0.02);
        assert!(max_tilt < FRAC_PI_4);
    }
}
