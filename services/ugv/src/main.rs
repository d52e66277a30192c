//! `ugv`: the ground robot's onboard computer. Its algorithms (following the drone's
//! x-y, ultrasonic obstacle detection, the wavefront planner of uav-ugv-leader-follower
//! §3.5) arrive with the leader-follower issue. Until then it refuses to start instead
//! of idling in a run as if it worked; `lab` does not schedule it.

use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!("ugv: the ground robot's controller is not implemented yet (leader-follower issue)");
    ExitCode::from(2)
}
