//! The worker drone's control of quadral-fuzzy-formation §III-B (Fig. 6),
//! interleaved with self-preservation (§III-C).
//!
//! Three independent fuzzy systems map the goal errors of the worker's
//! desired position in the formation ([`goal_errors`]) to a body-frame
//! velocity command: δe → v_x ([`worker_forward_speed`]), δz → v_z
//! ([`worker_climb_rate`]), δa → ω_z ([`worker_turn_rate`]); v_y is 0 (the
//! worker, like the leader, flies forward and turns, no sideways sliding).
//! v_x ∈ `[0, 1]` has no backward motion: a point behind is reached by
//! turning towards it, which ω_z always does.
//!
//! When [`SelfPreservation`] returns a detour, its `[v_x, v_y]` replaces the
//! tracking `[v_x, v_y]` ("the position control of the drone interleaves
//! between avoiding collisions with other drones or going to the desired
//! position", §III-D). v_z keeps tracking the desired height (the detour is
//! in x/y only), and ω_z is 0, so that the heading the detour's quadrants are
//! measured from holds while the drone slides. The next assessment sees the
//! detour's own motion (sliding back from a neighbour ahead makes it less
//! reachable), so at the cube's edge the worker alternates between detour and
//! tracking, and goes round the neighbour.
//!
//! **Corrections** to the paper's structure, both for a worker whose place
//! moves (the paper's workers "must take quick actions to keep their place"):
//!
//! * *Feed-forward.* On its position error alone a worker follows a moving
//!   place with the lag at which v_x matches the place's speed: 0.21 m at
//!   0.5 m/s, and without bound at the leader's own top speed (Tables 1–2
//!   give leader and worker the same v_x sets), beyond the 0.20 m the paper's
//!   Fig. 15 shows. The place's velocity, which the leader sends with it, is
//!   added to the command in the body frame.
//! * *No turning on the spot.* Within `TURN_FADE_M` of its place the bearing
//!   δa is that of a point a few centimetres away, pose noise; the turn rate
//!   fades out linearly there instead of spinning the worker around it.
//! * *Turn, then go.* v_x is scaled by `max(0, cos δa)`: a worker whose place
//!   is beside it would otherwise fly on at full speed while turning and orbit
//!   the place (with a real autopilot's lag, in loops half a metre wide, which
//!   in a 1.7 m passage reach the walls).
//!
//! **Convergence.** The paper's structure converges without a correction (see
//! the closed-loop tests): |ω_z| up to 3.25 rad/s against v_x ≤ 0.6775 m/s
//! turns the worker on a radius of at most 0.21 m, and v_x is 0 within 5 cm
//! (A1 of the scaled δe), where the worker stops: up to 5 cm of steady-state
//! error. δe is the 3D distance (eq. 2), so a height error alone also drives
//! v_x, while v_z (1.6 m/s per m near 0) closes it. A point moving at 0.5 m/s
//! is followed at the δe where v_x = 0.5 m/s, 0.21 m.

use crate::InputError;
use crate::formation::BodyVelocity;
use crate::formation::errors::goal_errors;
use crate::formation::self_preservation::{Detour, SelfPreservation, SelfPreservationConfig};
use crate::fuzzy::FuzzySystem;
use crate::fuzzy::formation::{worker_climb_rate, worker_forward_speed, worker_turn_rate};
use crate::wavefront::ParamError;

/// Distance to the place within which the turn rate fades out [m] (module
/// doc).
pub const TURN_FADE_M: f64 = 0.1;

/// Where a worker should be: its place in the formation and the velocity of
/// that place (world frame), as the leader sends them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Place {
    pub position_m: [f64; 3],
    pub velocity_mps: [f64; 3],
}

/// What [`WorkerController::update`] decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkerCommand {
    /// The command to fly.
    pub velocity: BodyVelocity,
    /// The detour that replaced tracking, if any.
    pub detour: Option<Detour>,
}

/// A worker drone's position control with self-preservation (§III-B, §III-C).
#[derive(Debug, Clone)]
pub struct WorkerController {
    forward: FuzzySystem,
    climb: FuzzySystem,
    turn: FuzzySystem,
    self_preservation: SelfPreservation,
}

impl WorkerController {
    pub fn new(self_preservation: SelfPreservationConfig) -> Result<Self, ParamError> {
        Ok(Self {
            forward: worker_forward_speed(),
            climb: worker_climb_rate(),
            turn: worker_turn_rate(),
            self_preservation: SelfPreservation::new(self_preservation)?,
        })
    }

    /// The tracking command towards `desired` (world, m) from `position`
    /// (world, m) and heading `yaw_rad`, without self-preservation.
    pub fn track(
        &mut self,
        position: [f64; 3],
        yaw_rad: f64,
        desired: [f64; 3],
    ) -> Result<BodyVelocity, InputError> {
        if !position.iter().chain(&desired).all(|v| v.is_finite()) || !yaw_rad.is_finite() {
            return Err(InputError::NonFinite);
        }
        let errors = goal_errors(position, yaw_rad, desired);
        let (mut vx, mut vz, mut wz) = ([0.0], [0.0], [0.0]);
        self.forward.evaluate(&[errors.distance_m], &mut vx)?;
        self.climb.evaluate(&[errors.height_error_m], &mut vz)?;
        self.turn.evaluate(&[errors.bearing_error_deg], &mut wz)?;
        // Forward only as far as the place lies ahead (module doc).
        let ahead = errors.bearing_error_deg.to_radians().cos().max(0.0);
        Ok(BodyVelocity {
            vx_mps: vx[0] * ahead,
            vy_mps: 0.0,
            vz_mps: vz[0],
            yaw_rate_radps: wz[0] * (errors.distance_m / TURN_FADE_M).min(1.0),
        })
    }

    /// One control step: track the `place`, unless a neighbour (world positions
    /// of the other drones, m) in the security cube calls for a detour.
    /// `velocity` is the worker's measured `(v_x forward [m/s], ω_z [rad/s])`.
    pub fn update(
        &mut self,
        position: [f64; 3],
        yaw_rad: f64,
        velocity: (f64, f64),
        place: &Place,
        neighbours: &[[f64; 3]],
    ) -> Result<WorkerCommand, InputError> {
        if !place.velocity_mps.iter().all(|v| v.is_finite()) {
            return Err(InputError::NonFinite);
        }
        let mut tracking = self.track(position, yaw_rad, place.position_m)?;
        let [vx, vy, vz] = place.velocity_mps;
        let (sin, cos) = yaw_rad.sin_cos();
        tracking.vx_mps += cos * vx + sin * vy;
        tracking.vy_mps += -sin * vx + cos * vy;
        tracking.vz_mps += vz;
        let detour = self
            .self_preservation
            .assess(position, yaw_rad, velocity, neighbours)?;
        let velocity = match detour {
            None => tracking,
            Some(Detour {
                velocity_body: [vx_mps, vy_mps],
                ..
            }) => BodyVelocity {
                vx_mps,
                vy_mps,
                vz_mps: tracking.vz_mps,
                yaw_rate_radps: 0.0,
            },
        };
        Ok(WorkerCommand { velocity, detour })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02;

    fn controller() -> WorkerController {
        WorkerController::new(SelfPreservationConfig::default()).unwrap()
    }

    /// A velocity-tracking quadrotor: position += Rz(yaw)·v·dt, yaw += ω·dt.
    #[derive(Debug, Clone, Copy)]
    struct Kinematic {
        position: [f64; 3],
        yaw: f64,
        velocity: BodyVelocity,
    }

    impl Kinematic {
        fn step(&mut self, command: BodyVelocity) {
            let (sin, cos) = self.yaw.sin_cos();
            self.position[0] += (cos * command.vx_mps - sin * command.vy_mps) * DT;
            self.position[1] += (sin * command.vx_mps + cos * command.vy_mps) * DT;
            self.position[2] += command.vz_mps * DT;
            self.yaw = crate::wrap_angle(self.yaw + command.yaw_rate_radps * DT);
            self.velocity = command;
        }

        fn measured(&self) -> (f64, f64) {
            (self.velocity.vx_mps, self.velocity.yaw_rate_radps)
        }
    }

    fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
        (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
    }

    #[test]
    fn tracking_flies_forward_turns_and_climbs_towards_the_point() {
        let mut worker = controller();
        let ahead = worker.track([0.0; 3], 0.0, [2.0, 0.0, 0.0]).unwrap();
        assert!(ahead.vx_mps > 0.6 && ahead.yaw_rate_radps == 0.0 && ahead.vz_mps == 0.0);
        let left = worker.track([0.0; 3], 0.0, [0.0, 2.0, 1.0]).unwrap();
        assert!(left.yaw_rate_radps > 0.0 && left.vz_mps > 0.0 && left.vy_mps == 0.0);
        let below_right = worker.track([0.0; 3], 1.0, [0.0, -2.0, -1.0]).unwrap();
        assert!(below_right.yaw_rate_radps < 0.0 && below_right.vz_mps < 0.0);
        let there = worker.track([1.0, 2.0, 3.0], 0.4, [1.0, 2.0, 3.0]).unwrap();
        assert_eq!(there, BodyVelocity::default());
    }

    /// Flies `seconds` towards `desired(t)` past static `neighbours`; the
    /// distance to the desired point after each step, and the closest
    /// approach to a neighbour.
    fn fly(
        start: [f64; 3],
        yaw: f64,
        desired: impl Fn(f64) -> [f64; 3],
        feed_forward: bool,
        neighbours: &[[f64; 3]],
        seconds: f64,
    ) -> (Vec<f64>, f64) {
        let mut worker = controller();
        let mut drone = Kinematic {
            position: start,
            yaw,
            velocity: BodyVelocity::default(),
        };
        let mut closest = f64::INFINITY;
        let errors = (0..(seconds / DT) as usize)
            .map(|k| {
                let t = k as f64 * DT;
                let place = Place {
                    position_m: desired(t),
                    velocity_mps: if feed_forward {
                        [0, 1, 2].map(|i| (desired(t + DT)[i] - desired(t)[i]) / DT)
                    } else {
                        [0.0; 3]
                    },
                };
                let command = worker
                    .update(
                        drone.position,
                        drone.yaw,
                        drone.measured(),
                        &place,
                        neighbours,
                    )
                    .unwrap();
                drone.step(command.velocity);
                for &neighbour in neighbours {
                    closest = closest.min(distance(drone.position, neighbour));
                }
                distance(drone.position, desired((k + 1) as f64 * DT))
            })
            .collect();
        (errors, closest)
    }

    /// A place standing still.
    fn at(position_m: [f64; 3]) -> Place {
        Place {
            position_m,
            velocity_mps: [0.0; 3],
        }
    }

    /// v_x vanishes within A1 of the worker's δe, 5 cm: the worker stops there.
    const STOP_M: f64 = 0.05;

    #[test]
    fn converges_to_a_fixed_point_from_any_side() {
        let goal = [4.0, -3.0, 2.0];
        // Goal ahead, behind (3 m and 0.3 m), to the left, above, below, and
        // behind to the side.
        for (offset, yaw) in [
            ([3.0, 0.0, 0.0], 0.0),
            ([-3.0, 0.0, 0.0], 0.0),
            ([-0.3, 0.0, 0.0], 0.0),
            ([0.0, 0.8, 0.0], 0.0),
            ([-0.5, -0.5, 1.5], 0.3),
            ([0.0, 0.0, -2.0], 2.0),
            ([1.0, 1.0, 0.0], -2.5),
        ] {
            let start = [0, 1, 2].map(|i| goal[i] - offset[i]);
            let (errors, _) = fly(start, yaw, |_| goal, false, &[], 20.0);
            let initial = distance(start, goal);
            let reached = errors.iter().position(|&e| e < STOP_M + 0.01);
            assert!(
                reached.is_some_and(|k| k as f64 * DT < 8.0),
                "from {offset:?} yaw {yaw}: {reached:?}"
            );
            let after = &errors[reached.unwrap()..];
            assert!(
                after.iter().all(|&e| e < STOP_M + 0.01),
                "from {offset:?}: left again"
            );
            // Turning around a point behind costs at most a U-turn at top
            // speed and rate (v_x ≤ 0.6775 m/s, |ω_z| ≤ 3.25 rad/s).
            let worst = errors.iter().fold(0.0_f64, |m, &e| m.max(e));
            assert!(
                worst < initial + 2.0 * 0.6775 / 3.25,
                "from {offset:?}: {worst}"
            );
        }
    }

    #[test]
    fn tracks_a_point_moving_at_half_a_metre_per_second() {
        // The lag where v_x = 0.5 m/s: between the centres of A3 (0.25) and
        // A4 (0.6775), crossing over δe ∈ [0.15, 0.25].
        let lag = 0.15 + 0.1 * (0.5 - 0.25) / (0.6775 - 0.25);
        let heading: f64 = 0.6;
        let desired = |t: f64| [1.0 + 0.5 * t * heading.cos(), 0.5 * t * heading.sin(), 1.5];
        for (start, yaw) in [([0.0, 0.0, 1.0], 0.0), ([2.0, 2.0, 0.0], 3.0)] {
            let (errors, _) = fly(start, yaw, desired, false, &[], 40.0);
            for &error in &errors[errors.len() / 2..] {
                assert!(
                    (error - lag).abs() < 1e-3,
                    "from {start:?}: {error} vs {lag}"
                );
            }
        }
    }

    #[test]
    fn with_the_places_velocity_fed_forward_a_moving_place_is_held() {
        let heading: f64 = 0.6;
        let desired = |t: f64| {
            [
                1.0 + 0.6 * t * heading.cos(),
                0.6 * t * heading.sin() + 0.3 * (0.2 * t).sin(),
                1.5,
            ]
        };
        for (start, yaw) in [([0.0, 0.0, 1.0], 0.0), ([2.0, 2.0, 0.0], 3.0)] {
            let (errors, _) = fly(start, yaw, desired, true, &[], 40.0);
            let worst = errors[errors.len() / 2..]
                .iter()
                .fold(0.0_f64, |m, &e| m.max(e));
            assert!(worst < STOP_M + 0.02, "from {start:?}: {worst}");
            let (lagging, _) = fly(start, yaw, desired, false, &[], 40.0);
            assert!(lagging[lagging.len() / 2..].iter().any(|&e| e > 0.2));
        }
    }

    #[test]
    fn a_detour_replaces_the_horizontal_tracking_and_holds_the_heading() {
        let mut worker = controller();
        let (position, yaw, desired) = ([0.0, 0.0, 1.0], 0.0, [3.0, 0.5, 2.0]);
        let tracking = worker.track(position, yaw, desired).unwrap();
        assert!(tracking.yaw_rate_radps > 0.0 && tracking.vz_mps > 0.0);
        let neighbour = [0.7, 0.2, 1.0];
        let command = worker
            .update(position, yaw, (0.6, 0.0), &at(desired), &[neighbour])
            .unwrap();
        let detour = command.detour.expect("a neighbour ahead");
        assert_eq!(detour.neighbour, 0);
        let [vx, vy] = detour.velocity_body;
        assert!(vx < 0.0 && vy < 0.0, "slides back to the right");
        assert_eq!(
            command.velocity,
            BodyVelocity {
                vx_mps: vx,
                vy_mps: vy,
                vz_mps: tracking.vz_mps,
                yaw_rate_radps: 0.0
            }
        );
        // Hovering, the same neighbour is no threat: tracking goes on.
        let hovering = worker
            .update(position, yaw, (0.0, 0.0), &at(desired), &[neighbour])
            .unwrap();
        assert_eq!(
            hovering,
            WorkerCommand {
                velocity: tracking,
                detour: None
            }
        );
    }

    #[test]
    fn goes_round_a_neighbour_near_its_path() {
        let (start, goal) = ([0.0, 0.0, 1.0], [6.0, 0.0, 1.0]);
        let neighbour = [3.0, 0.4, 1.0];
        // Straight, it would pass 0.4 m from the neighbour's centre.
        let (errors, closest) = fly(start, 0.0, |_| goal, false, &[neighbour], 30.0);
        assert!(closest > 1.0, "{closest}");
        assert!(*errors.last().unwrap() < STOP_M + 0.01);
    }

    #[test]
    fn non_finite_input_is_rejected() {
        let mut worker = controller();
        for bad in [f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(
                worker.track([0.0; 3], 0.0, [bad, 0.0, 0.0]),
                Err(InputError::NonFinite)
            );
            assert_eq!(
                worker.track([0.0, bad, 0.0], 0.0, [1.0; 3]),
                Err(InputError::NonFinite)
            );
            assert_eq!(
                worker.track([0.0; 3], bad, [1.0; 3]),
                Err(InputError::NonFinite)
            );
            assert_eq!(
                worker.update([0.0; 3], 0.0, (bad, 0.0), &at([1.0; 3]), &[]),
                Err(InputError::NonFinite)
            );
            let moving = Place {
                position_m: [1.0; 3],
                velocity_mps: [bad, 0.0, 0.0],
            };
            assert_eq!(
                worker.update([0.0; 3], 0.0, (0.0, 0.0), &moving, &[]),
                Err(InputError::NonFinite)
            );
        }
    }
}
