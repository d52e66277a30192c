//! The UGV–UAV formation of ugv-uav-path-following-landing (§III–V): a Pioneer
//! 3-DX follows a path while a Bebop 2 keeps a relative pose to it, and lands
//! on it at any instant, whether it stands or drives.
//!
//! The control structure of Fig. 4, layer by layer:
//!
//! * [`virtual_structure`]: the formation variables q = [x_f y_f z_f ρ_f α_f
//!   β_f] with the UGV as the virtual robot (§III, eq. 2–3) and the Jacobian of
//!   the inverse transformation (eq. 8–9).
//! * [`path`]: the path parametrisation layer (§IV) — the figure eight of §V-A
//!   and the nearest-point tracker giving c_n, ψ_T and ñ.
//! * [`law`]: the control layer — the speed along the path (eq. 7, eq. 20),
//!   the formation controller (eq. 4–6), the interface to the robots' spaces
//!   (eq. 10–13) and the UAV's orientation controller (eq. 14–17), gains of
//!   eq. 19.
//! * [`compensation`]: the UAV's dynamic compensation (eq. 18) on the
//!   identified Bebop model (eq. 1, Table I), to the autopilot's normalised
//!   inputs.
//! * [`pioneer`]: the Pioneer's control point and its inverse kinematics,
//!   control-point velocity → (v, ω).
//! * [`station`]: the ground station's mission (the paper's Matlab loop at
//!   0.1 s): navigate, approach the landing formation, touch down, stay landed,
//!   take off again; one pure step per control period.
//!
//! Frames (REP 103): world x, y on the floor, z up, yaw counter-clockwise from
//! +x; each robot's own frame is forward, left, up (the paper's K⁻¹ of eq. 12
//! rotates by its yaw only). SI units throughout: m, s, rad.

pub mod compensation;
pub mod law;
pub mod path;
pub mod pioneer;
pub mod station;
pub mod virtual_structure;
