//! Physical parameters of a thrust/torque quadrotor; defaults are the Quanser
//! QDrone of uav-ugv-leader-follower Table 3.1.

use nalgebra::Vector3;

/// Standard gravity [m/s²] (Table 3.1: g = 9.81).
pub const GRAVITY_MPS2: f64 = 9.81;

/// Table 3.1 with its units (one misprint corrected, see [`JYY_KGM2`]).
pub mod qdrone_table_3_1 {
    /// `M`, total mass [kg].
    pub const MASS_KG: f64 = 1.121;
    /// `Jxx`, roll moment of inertia [kg·m²].
    pub const JXX_KGM2: f64 = 0.01;
    /// `Jyy`, pitch moment of inertia [kg·m²]. Table 3.1 prints 0.082, which no
    /// rigid body can have (principal moments obey `Jyy ≤ Jxx + Jzz` = 0.0248):
    /// the decimal point slipped. Quanser's QDrone value 0.0082 is used, as in
    /// `sim-world`'s QDrone model.
    pub const JYY_KGM2: f64 = 0.0082;
    /// `Jzz`, yaw moment of inertia [kg·m²].
    pub const JZZ_KGM2: f64 = 0.0148;
    /// `b`, maximum commanded thrust force of one motor [N] (eq. 3.3: `T = b·u`, u ∈ [0, 1]).
    pub const MAX_MOTOR_THRUST_N: f64 = 5.11;
    /// `d`, normalized yaw torque constant [N·m per unit command] (eq. 3.4).
    pub const YAW_TORQUE_CONSTANT_NM: f64 = 0.0487;
    /// `L_Roll`, roll motor-to-motor distance [m].
    pub const ROLL_MOTOR_DISTANCE_M: f64 = 0.2136;
    /// `L_Pitch`, pitch motor-to-motor distance [m].
    pub const PITCH_MOTOR_DISTANCE_M: f64 = 0.1758;
}

/// Mass, inertia and actuator envelope of a quadrotor driven by total thrust
/// along body z and body torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorParams {
    pub mass_kg: f64,
    /// Diagonal of the body inertia tensor (Jxx, Jyy, Jzz) [kg·m²].
    pub inertia_kgm2: Vector3<f64>,
    pub gravity_mps2: f64,
    /// Upper bound of the total thrust [N].
    pub max_thrust_n: f64,
    /// Bounds of |τ| about body x, y, z [N·m].
    pub max_torque_nm: Vector3<f64>,
}

impl QuadrotorParams {
    /// The QDrone of Table 3.1. Thrust: four motors at `b`, 20.44 N (1.86× the
    /// 11.0 N hover weight). Torques, from eq. 3.2–3.4 with each motor swinging
    /// ±¼ of its range about hover (so roll/pitch/yaw commands keep thrust
    /// authority): `τφ ≤ ½·L_Roll·b` = 0.546 N·m, `τθ ≤ ½·L_Pitch·b` = 0.449 N·m,
    /// `τψ ≤ d` = 0.0487 N·m.
    pub fn qdrone() -> Self {
        use qdrone_table_3_1::*;
        Self {
            mass_kg: MASS_KG,
            inertia_kgm2: Vector3::new(JXX_KGM2, JYY_KGM2, JZZ_KGM2),
            gravity_mps2: GRAVITY_MPS2,
            max_thrust_n: 4.0 * MAX_MOTOR_THRUST_N,
            max_torque_nm: Vector3::new(
                0.5 * ROLL_MOTOR_DISTANCE_M * MAX_MOTOR_THRUST_N,
                0.5 * PITCH_MOTOR_DISTANCE_M * MAX_MOTOR_THRUST_N,
                YAW_TORQUE_CONSTANT_NM,
            ),
        }
    }

    /// Thrust that balances gravity [N].
    pub fn hover_thrust_n(&self) -> f64 {
        self.mass_kg * self.gravity_mps2
    }
}

impl Default for QuadrotorParams {
    fn default() -> Self {
        Self::qdrone()
    }
}
