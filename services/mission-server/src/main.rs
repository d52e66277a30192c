//! `mission-server`: the ground station (waypoint sequencing, the leader-follower
//! release rule, formation path following, landing orders). It arrives with the
//! leader-follower issue. Until then it refuses to start instead of idling in a run
//! as if it worked; `lab` does not schedule it.

use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!("mission-server: not implemented yet (leader-follower issue)");
    ExitCode::from(2)
}
