//! Quanser QDrone: a full 6-DoF rigid body driven by four saturating motors.
//!
//! Source: uav-ugv-leader-follower, §3.2.1, eq. 3.1–3.4 and Table 3.1.
//!
//! Frame mapping (done once, here). The paper's eq. 3.1 names φ, θ, ψ after the axes
//! they rotate about (φ̈ = F_φ/J_xx, θ̈ = F_θ/J_yy, ψ̈ = F_ψ/J_zz), so φ is roll, θ pitch
//! and ψ yaw, whatever the text's labels say. We read F_φ, F_θ, F_ψ as the body torques
//! about FLU x, y, z. Eq. 3.2 then fixes the motor layout in FLU: motors 3, 4 sit on the
//! left (+y) because they raise positive roll, motors 1, 3 at the rear (−x) because
//! positive pitch (nose down, REP 103) needs more rear thrust, and motors 1, 4 (one
//! diagonal) produce positive (counter-clockwise) reaction torque.
//!
//! The printed eq. 3.1 has evident typos (its ẍ/ÿ terms mix ψ and θ, and its z̈ term
//! uses cos φ·sin θ instead of cos φ·cos θ). It is the small-print form of the
//! standard Newton–Euler rigid body, which is what is integrated here:
//! p̈ = R·[0, 0, F_z]/m − g·ẑ + F_ext/m, ω̇ = J⁻¹(τ − ω × Jω), q̇ = ½ q ⊗ (0, ω).

use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector4};

use super::{BodyShape, GRAVITY, Pose, VehicleState};
use crate::integrator::{OdeState, rk4_step};

/// A thrust and body-torque demand (the paper's virtual controls F_z, F_φ, F_θ, F_ψ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Total thrust along body +z [N].
    pub thrust: f64,
    /// Body torques about FLU x, y, z [N·m].
    pub torque: Vector3<f64>,
}

/// The motor commands one wrench demand maps to, after saturation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorAllocation {
    /// Per-motor commands u_i ∈ [0, 1] (%PWM of eq. 3.3), after clipping.
    pub commands: Vector4<f64>,
    /// True when at least one motor was clipped.
    pub saturated: bool,
    /// The wrench the clipped commands actually produce (eq. 3.2/3.3).
    pub achieved: Wrench,
}

/// QDrone parameters. Defaults are Table 3.1 plus documented choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QDroneParams {
    /// Mass M [kg] (Table 3.1: 1.121).
    pub mass: f64,
    /// Gravitational acceleration g [m/s²] (Table 3.1: 9.81).
    pub gravity: f64,
    /// Principal moments (J_xx, J_yy, J_zz) [kg·m²].
    pub inertia: Vector3<f64>,
    /// Roll motor-to-motor distance L_Roll [m]; eq. 3.2 uses L_Roll/2 as lever arm.
    pub l_roll: f64,
    /// Pitch motor-to-motor distance L_Pitch [m]; lever arm L_Pitch/2.
    pub l_pitch: f64,
    /// Thrust factor b [N]: T_i = b·u_i (eq. 3.3), so b is each motor's maximum thrust.
    pub b: f64,
    /// Yaw torque constant d [N·m]: reaction torque of one motor at u_i = 1 (eq. 3.4).
    pub d: f64,
    /// First-order motor time constant [s]; 0 makes thrust follow the command at once.
    pub motor_time_constant: f64,
    /// Linear translational drag on the air-relative velocity, body frame [N·s/m].
    pub drag: Vector3<f64>,
    /// Collision volume.
    pub shape: BodyShape,
}

impl Default for QDroneParams {
    fn default() -> Self {
        Self {
            mass: 1.121,
            gravity: GRAVITY,
            // Table 3.1 prints J_yy = 0.082, which no rigid body can have: principal
            // moments obey J_yy ≤ J_xx + J_zz = 0.0248. The decimal point slipped;
            // Quanser's QDrone value, 0.0082, is used (J_xx 0.01 and J_zz 0.0148 as printed).
            inertia: Vector3::new(0.01, 0.0082, 0.0148),
            l_roll: 0.2136,
            l_pitch: 0.1758,
            b: 5.11,
            d: 0.0487,
            // Not in the paper: a typical 5-inch brushless motor/prop spin-up constant.
            motor_time_constant: 0.03,
            // Not in the paper: small rotor (blade-flapping) drag, mostly horizontal.
            drag: Vector3::new(0.25, 0.25, 0.10),
            // Motor diagonal/2 + 5-inch prop radius ≈ 0.20 m; frame height ≈ 0.12 m.
            shape: BodyShape {
                radius: 0.20,
                height: 0.12,
            },
        }
    }
}

impl QDroneParams {
    /// The 550 mm carbon X-frame of lidar-tree-avoidance-sdnlc §5 (920 kV motors,
    /// a Pixhawk, GPS mast and Sweep on top). Table 1 gives the mass (1.5 kg; §2
    /// says 1.4 kg, Table 1's is taken); the rest are estimates for such a frame,
    /// the same as the SDNLC's nominal model (`control::sdnlc::x550`): the world
    /// is the truth the controller's model approximates, so each is written in its
    /// own crate.
    pub fn x550() -> Self {
        // X layout: each motor 0.275 m from the centre, 0.194 m from each axis.
        let lever_arm = 0.275 * std::f64::consts::FRAC_1_SQRT_2;
        Self {
            mass: 1.5,
            gravity: GRAVITY,
            inertia: Vector3::new(0.0285, 0.0285, 0.0508),
            l_roll: 2.0 * lever_arm,
            l_pitch: 2.0 * lever_arm,
            // About 0.9 kgf per motor (920 kV, 10" props, 4S).
            b: 9.0,
            // 0.016 N·m of reaction torque per newton of thrust.
            d: 0.016 * 9.0,
            // 10" props spin up more slowly than the QDrone's 5".
            motor_time_constant: 0.05,
            drag: Vector3::new(0.3, 0.3, 0.15),
            // Half the diagonal + a 10" prop's radius; up to the Sweep on its mast.
            shape: BodyShape {
                radius: 0.40,
                height: 0.25,
            },
        }
    }

    /// Thrust that balances gravity, m·g [N].
    pub fn hover_thrust(&self) -> f64 {
        self.mass * self.gravity
    }

    /// Eq. 3.2 with eq. 3.3: the wrench produced by motor thrusts T_i [N].
    ///
    /// The yaw row is written as in eq. 3.4 (F_ψ = d·Σ±u_i = (d/b)·Σ±T_i): eq. 3.2's
    /// F_ψ = d·Σ±T_i would give N²·m with Table 3.1's d in N·m, and would contradict
    /// the 1/(4d) entries of eq. 3.4.
    pub fn wrench_from_thrusts(&self, t: &Vector4<f64>) -> Wrench {
        Wrench {
            thrust: t.sum(),
            torque: Vector3::new(
                0.5 * self.l_roll * (-t[0] - t[1] + t[2] + t[3]),
                0.5 * self.l_pitch * (t[0] - t[1] + t[2] - t[3]),
                self.d / self.b * (t[0] - t[1] - t[2] + t[3]),
            ),
        }
    }

    /// The physical envelope of a demand (see [`super::ENVELOPE_MARGIN`]): thrust in
    /// [0, margin·4b] and each torque within margin × what the rotors produce with
    /// one side (or one diagonal) at u = 1 and the other at 0 (eq. 3.2–3.4):
    /// |τφ| ≤ L_Roll·b, |τθ| ≤ L_Pitch·b, |τψ| ≤ 2d.
    pub fn admits(&self, demand: &Wrench) -> bool {
        let m = super::ENVELOPE_MARGIN;
        let torque = Vector3::new(self.l_roll * self.b, self.l_pitch * self.b, 2.0 * self.d);
        (0.0..=m * 4.0 * self.b).contains(&demand.thrust)
            && demand
                .torque
                .iter()
                .zip(torque.iter())
                .all(|(t, max)| t.abs() <= m * max)
    }

    /// Eq. 3.4 then per-motor saturation: maps a wrench demand to motor commands
    /// u_i, clips each to [0, 1] and recomputes the wrench actually produced.
    pub fn allocate(&self, demand: &Wrench) -> MotorAllocation {
        let (fz, tau) = (demand.thrust, demand.torque);
        let a = fz / (4.0 * self.b);
        let r = tau.x / (2.0 * self.b * self.l_roll);
        let p = tau.y / (2.0 * self.b * self.l_pitch);
        let y = tau.z / (4.0 * self.d);
        let raw = Vector4::new(a - r + p + y, a - r - p - y, a + r + p - y, a + r - p + y);
        let commands = raw.map(|u| u.clamp(0.0, 1.0));
        MotorAllocation {
            commands,
            saturated: commands != raw,
            achieved: self.wrench_from_thrusts(&(commands * self.b)),
        }
    }
}

/// The integrated state: position and velocity in the world frame, attitude
/// quaternion (body → world), body angular rate, and the four motor thrusts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// Position of the body reference point, world frame [m].
    pub position: Vector3<f64>,
    /// Linear velocity, world frame [m/s].
    pub velocity: Vector3<f64>,
    /// Attitude; kept unit-norm after every step.
    pub attitude: Quaternion<f64>,
    /// Angular velocity, body frame [rad/s].
    pub rate: Vector3<f64>,
    /// Motor thrusts T_i [N] (lagged towards the commanded ones).
    pub motor_thrust: Vector4<f64>,
}

impl OdeState for RigidBodyState {
    fn add_scaled(&self, h: f64, d: &Self) -> Self {
        Self {
            position: self.position + d.position * h,
            velocity: self.velocity + d.velocity * h,
            attitude: self.attitude + d.attitude * h,
            rate: self.rate + d.rate * h,
            motor_thrust: self.motor_thrust + d.motor_thrust * h,
        }
    }
}

/// A QDrone: parameters, integrated state and the held motor commands.
#[derive(Debug, Clone)]
pub struct QDrone {
    params: QDroneParams,
    state: RigidBodyState,
    allocation: MotorAllocation,
    on_floor: bool,
}

impl QDrone {
    /// A QDrone at rest at `pose`, motors stopped.
    pub fn new(params: QDroneParams, pose: Pose) -> Self {
        let allocation = params.allocate(&Wrench {
            thrust: 0.0,
            torque: Vector3::zeros(),
        });
        Self {
            params,
            state: RigidBodyState {
                position: pose.position,
                velocity: Vector3::zeros(),
                attitude: *UnitQuaternion::from_euler_angles(0.0, 0.0, pose.yaw).quaternion(),
                rate: Vector3::zeros(),
                motor_thrust: Vector4::zeros(),
            },
            allocation,
            // Spawned on the ground (z = 0) means already resting: no touchdown event.
            on_floor: pose.position.z <= 0.0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &QDroneParams {
        &self.params
    }

    /// The full integrated state (including motor thrusts).
    pub fn rigid_body(&self) -> &RigidBodyState {
        &self.state
    }

    /// Overwrites the integrated state (e.g. to start a test in hover).
    pub fn set_rigid_body(&mut self, state: RigidBodyState) {
        self.state = state;
    }

    /// The allocation of the held command (saturation flag and achieved wrench).
    pub fn allocation(&self) -> &MotorAllocation {
        &self.allocation
    }

    /// Holds a new wrench demand (zero-order hold until the next one).
    pub(super) fn set_demand(&mut self, demand: &Wrench) {
        self.allocation = self.params.allocate(demand);
    }

    /// True while the body touches its floor.
    pub fn on_floor(&self) -> bool {
        self.on_floor
    }

    /// The common kinematic state.
    pub fn vehicle_state(&self) -> VehicleState {
        VehicleState {
            position: self.state.position,
            orientation: UnitQuaternion::new_normalize(self.state.attitude),
            linear_velocity: self.state.velocity,
            angular_velocity: self.state.rate,
        }
    }

    fn derivative(
        &self,
        s: &RigidBodyState,
        thrust_cmd: &Vector4<f64>,
        wind: &impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> RigidBodyState {
        let p = &self.params;
        let lagged = p.motor_time_constant > 0.0;
        let thrusts = if lagged { s.motor_thrust } else { *thrust_cmd };
        let w = p.wrench_from_thrusts(&thrusts);
        let q = UnitQuaternion::new_normalize(s.attitude);
        let air_body = q.inverse_transform_vector(&(s.velocity - wind(&s.position)));
        let drag = q.transform_vector(&(-p.drag.component_mul(&air_body)));
        let accel = q.transform_vector(&Vector3::new(0.0, 0.0, w.thrust / p.mass)) + drag / p.mass
            - Vector3::new(0.0, 0.0, p.gravity);
        let jw = p.inertia.component_mul(&s.rate);
        let rate_dot = (w.torque - s.rate.cross(&jw)).component_div(&p.inertia);
        RigidBodyState {
            position: s.velocity,
            velocity: accel,
            attitude: s.attitude * Quaternion::from_imag(s.rate) * 0.5,
            rate: rate_dot,
            motor_thrust: if lagged {
                (thrust_cmd - s.motor_thrust) / p.motor_time_constant
            } else {
                Vector4::zeros()
            },
        }
    }

    /// One RK4 step of `h` seconds with the held command, then the floor constraint
    /// at height `floor_z`. Returns the downward speed removed by a touchdown.
    pub(super) fn step(
        &mut self,
        h: f64,
        floor_z: f64,
        wind: &impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Option<f64> {
        let thrust_cmd = self.allocation.commands * self.params.b;
        if self.params.motor_time_constant <= 0.0 {
            self.state.motor_thrust = thrust_cmd;
        }
        let before = self.state.position;
        let mut next = rk4_step(0.0, &self.state, h, |_, s| {
            self.derivative(s, &thrust_cmd, wind)
        });
        next.attitude = *UnitQuaternion::new_normalize(next.attitude).quaternion();
        self.state = next;
        self.apply_floor(floor_z, before)
    }

    /// The floor is unilateral: the body never sinks below it, and rests on it (no
    /// motion at all, back at its pre-step spot `before`) while its thrust's vertical
    /// part cannot lift the weight.
    fn apply_floor(&mut self, floor_z: f64, before: Vector3<f64>) -> Option<f64> {
        let s = &mut self.state;
        if s.position.z > floor_z {
            self.on_floor = false;
            return None;
        }
        let impact = (!self.on_floor && s.velocity.z < 0.0).then_some(-s.velocity.z);
        s.position.z = floor_z;
        let q = UnitQuaternion::new_normalize(s.attitude);
        let lift = q
            .transform_vector(&Vector3::new(0.0, 0.0, s.motor_thrust.sum()))
            .z;
        if lift <= self.params.hover_thrust() {
            // Landed: skids level the airframe, friction holds it.
            let (_, _, yaw) = q.euler_angles();
            s.attitude = *UnitQuaternion::from_euler_angles(0.0, 0.0, yaw).quaternion();
            s.position = Vector3::new(before.x, before.y, floor_z);
            s.velocity = Vector3::zeros();
            s.rate = Vector3::zeros();
        } else {
            s.velocity.z = s.velocity.z.max(0.0);
        }
        self.on_floor = true;
        impact
    }

    /// Moves a resting body with its support: rotation by `yaw` about the vertical
    /// through `pivot`, then `translation`.
    pub(super) fn carry(&mut self, translation: &Vector3<f64>, yaw: f64, pivot: &Vector3<f64>) {
        let r = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        let s = &mut self.state;
        s.position = pivot + r.transform_vector(&(s.position - pivot)) + translation;
        s.attitude = *(r * UnitQuaternion::new_normalize(s.attitude)).quaternion();
    }

    /// Moves the body out of a contact by `depth` along the unit `normal` and removes
    /// its velocity component into the surface.
    pub(super) fn push_out(&mut self, normal: &Vector3<f64>, depth: f64) {
        self.state.position += normal * depth;
        let vn = self.state.velocity.dot(normal);
        if vn < 0.0 {
            self.state.velocity -= normal * vn;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calm(_: &Vector3<f64>) -> Vector3<f64> {
        Vector3::zeros()
    }

    fn hover_demand(p: &QDroneParams) -> Wrench {
        Wrench {
            thrust: p.hover_thrust(),
            torque: Vector3::zeros(),
        }
    }

    #[test]
    fn hover_thrust_is_mass_times_gravity_for_table_3_1() {
        let p = QDroneParams::default();
        assert!((p.hover_thrust() - 1.121 * 9.81).abs() < 1e-12);
        let a = p.allocate(&hover_demand(&p));
        assert!(!a.saturated);
        // Four equal motors at u = m·g / (4b) ≈ 0.538.
        for u in a.commands.iter() {
            assert!((u - 1.121 * 9.81 / (4.0 * 5.11)).abs() < 1e-12);
        }
        assert!((a.achieved.thrust - p.hover_thrust()).abs() < 1e-12);
    }

    #[test]
    fn holding_hover_thrust_in_the_air_keeps_the_drone_still() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(
            p,
            Pose {
                position: Vector3::new(1.0, -2.0, 1.5),
                yaw: 0.7,
            },
        );
        d.set_demand(&hover_demand(&p));
        let mut s = *d.rigid_body();
        s.motor_thrust = d.allocation().commands * p.b;
        d.set_rigid_body(s);
        for _ in 0..10_000 {
            d.step(1e-3, 0.0, &calm);
        }
        let st = d.vehicle_state();
        assert!((st.position - Vector3::new(1.0, -2.0, 1.5)).norm() < 1e-9);
        assert!(st.linear_velocity.norm() < 1e-9);
        assert!((st.roll_pitch_yaw().2 - 0.7).abs() < 1e-9);
    }

    #[test]
    fn zero_thrust_free_fall_follows_z0_minus_half_g_t_squared() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(
            p,
            Pose {
                position: Vector3::new(0.0, 0.0, 20.0),
                yaw: 0.0,
            },
        );
        // Without drag the fall is exactly ballistic; RK4 integrates it exactly.
        d.params.drag = Vector3::zeros();
        for _ in 0..1000 {
            d.step(1e-3, 0.0, &calm);
        }
        let z = d.vehicle_state().position.z;
        assert!((z - (20.0 - 0.5 * GRAVITY)).abs() < 1e-9, "z = {z}");
        assert!((d.vehicle_state().linear_velocity.z + GRAVITY).abs() < 1e-9);
    }

    #[test]
    fn a_demand_beyond_motor_authority_is_clipped_per_motor() {
        let p = QDroneParams::default();
        let a = p.allocate(&Wrench {
            thrust: 30.0, // > 4·b = 20.44 N
            torque: Vector3::new(0.5, 0.0, 0.0),
        });
        assert!(a.saturated);
        assert!(a.commands.iter().all(|u| (0.0..=1.0).contains(u)));
        assert_eq!(a.commands, Vector4::new(1.0, 1.0, 1.0, 1.0));
        // The achieved wrench is recomputed from the clipped motors: no roll torque left.
        assert!((a.achieved.thrust - 4.0 * p.b).abs() < 1e-12);
        assert!(a.achieved.torque.norm() < 1e-12);
    }

    #[test]
    fn allocation_inverts_eq_3_2_inside_the_motor_range() {
        let p = QDroneParams::default();
        let demand = Wrench {
            thrust: 12.0,
            torque: Vector3::new(0.05, -0.04, 0.02),
        };
        let a = p.allocate(&demand);
        assert!(!a.saturated);
        assert!((a.achieved.thrust - demand.thrust).abs() < 1e-12);
        assert!((a.achieved.torque - demand.torque).norm() < 1e-12);
    }

    #[test]
    fn negative_motor_demands_are_clipped_to_zero() {
        let p = QDroneParams::default();
        let a = p.allocate(&Wrench {
            thrust: 1.0,
            torque: Vector3::new(0.0, 0.0, 0.1),
        });
        assert!(a.saturated);
        assert_eq!(a.commands[1], 0.0);
        assert_eq!(a.commands[2], 0.0);
    }

    #[test]
    fn positive_pitch_torque_tilts_the_nose_down_and_accelerates_towards_plus_x() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(
            p,
            Pose {
                position: Vector3::new(0.0, 0.0, 2.0),
                yaw: 0.0,
            },
        );
        d.params.motor_time_constant = 0.0;
        d.set_demand(&Wrench {
            thrust: p.hover_thrust(),
            torque: Vector3::new(0.0, 0.01, 0.0),
        });
        for _ in 0..200 {
            d.step(1e-3, 0.0, &calm);
        }
        let st = d.vehicle_state();
        assert!(st.roll_pitch_yaw().1 > 0.0);
        assert!(st.linear_velocity.x > 0.0);
        assert!(st.roll_pitch_yaw().0.abs() < 1e-12);
    }

    #[test]
    fn a_landed_drone_with_thrust_below_weight_stays_put() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(p, Pose::default());
        d.set_demand(&Wrench {
            thrust: 0.9 * p.hover_thrust(),
            torque: Vector3::new(0.01, 0.0, 0.0),
        });
        for _ in 0..3000 {
            assert_eq!(d.step(1e-3, 0.0, &calm), None);
        }
        let st = d.vehicle_state();
        assert!(d.on_floor());
        assert_eq!(st.position, Vector3::zeros());
        assert_eq!(st.linear_velocity, Vector3::zeros());
    }

    #[test]
    fn thrust_above_weight_lifts_off_once_the_motors_spin_up() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(p, Pose::default());
        d.set_demand(&Wrench {
            thrust: 1.2 * p.hover_thrust(),
            torque: Vector3::zeros(),
        });
        for _ in 0..1000 {
            d.step(1e-3, 0.0, &calm);
        }
        assert!(!d.on_floor());
        assert!(d.vehicle_state().position.z > 0.05);
    }

    #[test]
    fn a_falling_drone_reports_its_touchdown_speed_and_never_goes_below_the_floor() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(
            p,
            Pose {
                position: Vector3::new(0.0, 0.0, 0.5),
                yaw: 0.0,
            },
        );
        let mut impact = None;
        for _ in 0..1000 {
            if let Some(v) = d.step(1e-3, 0.0, &calm) {
                impact = Some(v);
            }
            assert!(d.vehicle_state().position.z >= 0.0);
        }
        let v = impact.expect("touchdown reported");
        // √(2 g h) ≈ 3.13 m/s, a little less with drag.
        assert!((2.9..3.2).contains(&v), "impact {v}");
    }

    #[test]
    fn a_steady_wind_pushes_a_hovering_drone_downwind() {
        let p = QDroneParams::default();
        let mut d = QDrone::new(
            p,
            Pose {
                position: Vector3::new(0.0, 0.0, 1.0),
                yaw: 0.0,
            },
        );
        d.params.motor_time_constant = 0.0;
        d.set_demand(&hover_demand(&p));
        let wind = |_: &Vector3<f64>| Vector3::new(0.0, 3.0, 0.0);
        for _ in 0..500 {
            d.step(1e-3, 0.0, &wind);
        }
        let v = d.vehicle_state().linear_velocity;
        assert!(v.y > 0.0 && v.x.abs() < 1e-12);
    }

    #[test]
    fn inertia_satisfies_the_triangle_inequality_of_principal_moments() {
        let j = QDroneParams::default().inertia;
        assert!(j.x <= j.y + j.z && j.y <= j.x + j.z && j.z <= j.x + j.y);
    }
}
