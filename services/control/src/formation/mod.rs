//! The formation flight of quadral-fuzzy-formation §III, outside the fuzzy
//! systems themselves (those are in [`crate::fuzzy::formation`]).
//!
//! * [`errors`]: the goal errors δe, δa, δz (eq. 2, Algorithm 1, eq. 3) that
//!   feed every position controller of §III-A/B and the self-preservation map.
//! * [`self_preservation`]: the security cube, possibility field and detour
//!   of §III-C.
//! * [`worker`]: the worker drone's position control (§III-B, Fig. 6) with
//!   the self-preservation interleave.
//!
//! Frames (REP 103): world z up, yaw counter-clockwise from +x; body frame FLU
//! with roll and pitch ignored (the paper's controllers act on v_x, v_y, v_z
//! and ω_z only).

pub mod errors;
pub mod geometry;
pub mod leader;
pub mod maintenance;
pub mod self_preservation;
pub mod worker;

/// A velocity command in the body frame (FLU, yaw only): what the leader and
/// worker controllers of §III-A/B output and a velocity-tracking quadrotor
/// flies.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyVelocity {
    /// Forward [m/s].
    pub vx_mps: f64,
    /// Left [m/s].
    pub vy_mps: f64,
    /// Up [m/s].
    pub vz_mps: f64,
    /// Counter-clockwise about z [rad/s].
    pub yaw_rate_radps: f64,
}
