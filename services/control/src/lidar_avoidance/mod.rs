//! Tree avoidance with a 2-D scanning LiDAR (lidar-tree-avoidance-sdnlc §4):
//! a quadrotor flies a straight line at a constant altitude, a Sweep v1.0 on
//! top of it (5 Hz, 1° resolution, 360 returns per lap) finds the trunks, and
//! the Pixhawk repels the vehicle from a trunk that comes closer than the
//! safety distance, flies round it on an arc and rejoins the line (Fig. 1, 7).
//!
//! The pipeline, stage by stage:
//!
//! * [`filter`]: acquisition and filtering (§4.1): the Sweep's returns
//!   M_i = (l_i, θ̄_i, H_i), the thresholding of eq. (12) (Table 1: H_s = 150,
//!   l_m = 0.4 m, l_M = 5 m) and the 6-byte frame in which the Arduino sends
//!   each kept point to the Pixhawk.
//! * [`obstacles`]: obstacle detection (§4.2): consecutive kept points closer
//!   than d_m = 0.15 m (eq. 13) form one obstacle, a circle of radius r_obs
//!   (eq. 14) at range l_obs (eq. 15) and bearing θ_obs (eq. 16); only those
//!   with a point inside l_s = 3 m are obstacles.
//! * [`planner`]: collision avoidance and path planning (§4.2–4.3, Fig. 7): the
//!   obstacle in the world (eq. 19–20), the repulsion point (eq. 17–18), the
//!   evasion arc and the rejoining of the line, as a pure state machine that
//!   turns the vehicle's pose and the (late) obstacles into a moving position
//!   reference for the position controller (§3, §6).
//!
//! Frames (REP 103): world x, y horizontal, z up, yaw ψ counter-clockwise from
//! +x; body x forward, y left, z up. The sensor sits at the centre of mass with
//! θ̄ = 0 on x_b and turns counter-clockwise about z_b (§4.1, Fig. 2), so a
//! sensor angle is a body-frame bearing. SI units throughout: m, s, rad.
//!
//! Ambiguities of the paper resolved here (each marked "Choice" where it is
//! implemented):
//! * The wire format (§4.1 says only "distance and angle, with a 6-byte
//!   format"): sync byte, range u16 in mm, angle u16 in 0.01°, checksum
//!   ([`filter::encode`]).
//! * Clustering runs on every point that passed eq. (12); a cluster is an
//!   obstacle when its nearest point is inside l_s ([`obstacles`]). The walk
//!   round the lap starts after its largest angular gap, and the mean angle of
//!   eq. (16) is taken on angles unwrapped along the group, so a trunk
//!   straddling θ̄ = 0 is one obstacle with the right extremes and bearing.
//! * Eq. (17)–(20) pair x with sin and y with cos, the compass convention; with
//!   θ̄ = 0 on x_b and counter-clockwise rotation the obstacle is at world
//!   bearing ψ + θ_obs, i.e. x_obs = x + l_obs cos(ψ + θ_obs), y_obs = y +
//!   l_obs sin(ψ + θ_obs) ([`planner::obstacle_position`]).
//! * Eq. (17)–(18) move the vehicle by l_s − l_obs − Δr, which leaves it Δr
//!   *inside* the safety circle and re-triggers the repulsion at once. Here it
//!   moves away from the centre until its clearance (distance to the nearest
//!   measured point of the trunk) is l_s + Δr, and the arc of Fig. 7d has the
//!   radius of that point (d_s = l_s + the trunk's radius to its nearest
//!   point), so the whole evasion stays Δr outside the trigger.
//! * Step 4 triggers "at a distance smaller than l_m" (0.4 m, the sensor's
//!   minimum range); l_s = 3 m is meant (§4.2's definition of an obstacle).
//! * The side of the evasion ("according to the analysis made in step 3"): the
//!   shorter way round to where the arc ends; from the line that is the side
//!   opposite to the trunk's centre. Ties (a trunk dead ahead) pass it on the
//!   right.
//! * The obstacles arrive ~1.5 s late (§4.1). The planner projects them from
//!   the pose the vehicle had when the lap was taken, kept in a small ring
//!   buffer, and judges them against where the vehicle is now;
//!   [`planner::ObstaclePose::Current`] is the paper's use of the current pose.
//! * A goal within l_s of a trunk cannot be reached (§6, Fig. 15): the vehicle
//!   flies round to the point of the arc nearest the goal and holds there
//!   ([`planner::Mode::Blocked`]) instead of trying again and again.

pub mod filter;
pub mod obstacles;
pub mod planner;

#[cfg(test)]
mod test_support;
