//! A Bebop flown by a ground station (ugv-uav-path-following-landing Fig. 5): the
//! onboard end of the link. The station computes the autopilot's normalised
//! input every control period and sends it over the lab's Wi-Fi; this process
//! passes the newest fresh input on to the autopilot, and under
//! `control::station_link` hovers when the inputs go stale and lands when the
//! link stays silent (the vehicle's `[vehicles.failsafe]` timeouts).

use control::station_link::StationLink;
use ipc_schema::{AutopilotInput, services};
use nalgebra::Vector4;
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext};
use scenario::{Scenario, Vehicle};

use crate::DroneError;

/// Relays the station's inputs to the autopilot of the vehicle named like the
/// process.
pub fn run(
    args: &ProcessArgs,
    scenario: &Scenario,
    vehicle: &Vehicle,
) -> Result<ClockExit, DroneError> {
    let mut link = StationLink::new(vehicle.failsafe.station_link())
        .map_err(|e| DroneError::Scenario(format!("vehicle {:?}: failsafe: {e}", vehicle.name)))?;
    let name = &args.name;
    let mut ctx = ProcessContext::new(args)?;
    ctx.join_lab_network(scenario);
    let mut inputs = Subscriber::<AutopilotInput>::new(&ctx, &services::station_input(name))?;
    let mut autopilot = Publisher::<AutopilotInput>::new(&ctx, &services::autopilot_input(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!("bebop link ready");
    let mut refused = 0u64;
    let exit = participant.run(&ctx, |tick| -> Result<(), DroneError> {
        let now = tick.sim_time_ns;
        while let Some(input) = inputs.receive(&ctx, now)? {
            let u = Vector4::new(input.forward, input.left, input.up, input.yaw);
            if let Err(reason) = link.offer(now, input.header.stamp_ns, u) {
                refused += 1;
                tracing::debug!(sim_time_s = now as f64 * 1e-9, %reason, "input not acted upon");
            }
        }
        let (action, changed) = link.update(now);
        if let Some(mode) = changed {
            tracing::warn!(sim_time_s = now as f64 * 1e-9, ?mode, "datalink failsafe");
        }
        let (u, hover) = action.drone_input();
        autopilot.send(
            AutopilotInput {
                forward: u[0],
                left: u[1],
                up: u[2],
                yaw: u[3],
                hover: hover.into(),
                ..AutopilotInput::default()
            },
            now,
        )?;
        Ok(())
    })?;
    tracing::info!(refused, inputs = ?inputs.counts(), "link accounting");
    Ok(exit)
}
