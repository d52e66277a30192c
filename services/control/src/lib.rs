//! The papers' algorithms as pure, sans-IO code: no IPC, no clock, no allocation
//! in update paths. Every update takes an explicit time step in simulated seconds.
//!
//! * [`failsafe`]: PX4-style datalink, pose-source, command-age and UGV stale-input
//!   failsafes on absolute sim time in ns, merged per drone as in Fig. 3.6.
//! * [`landing`]: the open-loop descent of a drone that lost its pose source.
//! * [`mission_flight`]: a drone flying a mission server's orders under the
//!   command-age gate and the datalink and pose-source failsafes.
//! * [`mission_server`]: the mission server of uav-ugv-leader-follower Fig. 3.5
//!   (takeoff, waypoints released under the follower's 0.25 m rule, landing at
//!   the centre), with the events a run's checks verify.
//! * [`station_link`]: the onboard end of a ground station's command link: the
//!   newest fresh command, else hold, then land (ugv-uav-path-following-landing).
//! * [`reference`]: time-varying position references (the controller tests'
//!   signal generator, Fig. 3.12).
//! * [`pid`]: the PID of uav-ugv-leader-follower eq. 3.9, with derivative filter,
//!   output limits and anti-windup.
//! * [`quadrotor`]: the QDrone's physical parameters (Table 3.1).
//! * [`sdnlc`]: the suboptimal discrete nonlinear controller of
//!   lidar-tree-avoidance §3 (z–ψ, y–φ, x–θ subsystems on the tracking error)
//!   with the paper's 550 mm X-frame parameters.
//! * [`pose_estimator`]: velocity and rate estimates from motion-capture poses.
//! * [`position_hold`]: the QDrone cascade, pose + setpoint → thrust and torques.
//! * [`position_controller`]: its selectable position controller (§3.6): PID,
//!   the fuzzy PD of Table 3.2 per axis, the fuzzy PD on a prefiltered reference.
//! * [`fuzzy`]: the fuzzy inference engine, with the fuzzy PD of
//!   uav-ugv-leader-follower Table 3.2 and the fuzzy systems of
//!   quadral-fuzzy-formation §III (leader, workers, self-preservation,
//!   formation deviation).
//! * [`formation`]: the formation flight of quadral-fuzzy-formation §III: goal
//!   errors (eq. 2–3, Algorithm 1), the body-frame velocity command, the
//!   self-preservation detour and the worker controller.
//! * [`perception`]: the formation leader's obstacle detection on its depth
//!   cloud (quadral-fuzzy-formation §III-A.2, §III-D): fleet members and ground
//!   removed, voxel clustering, the closest obstacle's δe, δy, δz and the
//!   safe-mode condition.
//! * [`wavefront`]: the wavefront planner of uav-ugv-leader-follower §3.5.2 on
//!   the 0.1 m occupancy grid, with ranger-trigger marking and inflation.
//! * [`path_following`]: the UGV–UAV formation of ugv-uav-path-following-landing
//!   §III–V: the virtual structure (eq. 2–3, 9), the figure-eight path and its
//!   nearest-point tracker, the formation controller (eq. 4–17, 20), the Bebop's
//!   dynamic compensation (eq. 18), the Pioneer's control point and the ground
//!   station's navigate/land mission.
//! * [`ugv_avoidance`]: the QBot 2e's follow-or-avoid mode machine (§3.5, §4.2)
//!   with a pure-pursuit path follower, in the paper's and a corrected variant.
//! * [`ugv_onboard`]: the QBot 2e's onboard step: the standing order under the
//!   command-age gate, the two stale-input stops, follow-or-avoid.
//! * [`lidar_avoidance`]: the tree avoidance of lidar-tree-avoidance §4: the
//!   LiDAR lap's thresholding (eq. 12) and 6-byte link frame, the obstacles as
//!   circles (eq. 13–16), and the line / repulsion / evasion-arc planner
//!   (eq. 17–20, Fig. 7) on late scans.
//!
//! * [`gps_estimator`]: an outdoor vehicle's position and velocity from GPS and
//!   the barometer (a Kalman filter per axis on the commanded acceleration).
//! * [`tree_flight`]: the Pixhawk's loop of lidar-tree-avoidance §3–4, §6: the
//!   estimate, the laps read from the serial port, the take-off, the planner and
//!   the SDNLC, one pure step per control period.
//!
//! Conventions (shared with `sim-world`): SI units; world frame right-handed, z
//! up, yaw counter-clockwise from +x (REP 103); body frame FLU; attitude ZYX
//! Euler angles, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.

pub mod failsafe;
pub mod formation;
pub mod fuzzy;
pub mod gps_estimator;
pub mod landing;
pub mod lidar_avoidance;
pub mod mission_flight;
pub mod mission_server;
pub mod path_following;
pub mod perception;
pub mod pid;
pub mod pose_estimator;
pub mod position_controller;
pub mod position_hold;
pub mod quadrotor;
pub mod reference;
pub mod sdnlc;
pub mod station_link;
pub mod tree_flight;
pub mod ugv_avoidance;
pub mod ugv_onboard;
pub mod wavefront;

use std::f64::consts::{PI, TAU};

/// An update rejected before it touched any state.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("non-finite input")]
    NonFinite,
    #[error("time step must be finite and > 0, got {0} s")]
    InvalidTimeStep(f64),
}

/// Wraps an angle to `(−π, π]` radians.
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let wrapped = (angle_rad + PI).rem_euclid(TAU) - PI;
    if wrapped == -PI { PI } else { wrapped }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
