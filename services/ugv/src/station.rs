//! A Pioneer 3-DX driven by a ground station (ugv-uav-path-following-landing
//! Fig. 5): the robot's onboard velocity controller. The station sends the
//! velocity reference of the robot's control point, in the robot's frame, every
//! control period over the lab's Wi-Fi; this process turns the newest fresh one
//! into (v, ω) (`control::path_following::pioneer`) and stops when the references
//! go stale or the link falls silent (`control::station_link`, the vehicle's
//! `[vehicles.failsafe]` timeouts).

use control::path_following::pioneer::{CONTROL_POINT_M, PioneerLimits, unicycle_command};
use control::station_link::StationLink;
use ipc_schema::{CommandFrame, VelocityCommand, services};
use nalgebra::{Vector2, Vector4};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext};
use scenario::{Scenario, Vehicle};

use crate::UgvError;

/// Drives the vehicle named like the process on the station's references.
pub fn run(
    args: &ProcessArgs,
    scenario: &Scenario,
    vehicle: &Vehicle,
) -> Result<ClockExit, UgvError> {
    let mut link = StationLink::new(vehicle.failsafe.station_link())
        .map_err(|e| UgvError::Scenario(format!("vehicle {:?}: failsafe: {e}", vehicle.name)))?;
    let limits = PioneerLimits::default();
    let name = &args.name;
    let mut ctx = ProcessContext::new(args)?;
    ctx.join_lab_network(scenario);
    let mut references =
        Subscriber::<VelocityCommand>::new(&ctx, &services::station_reference(name))?;
    let mut drive = Publisher::<VelocityCommand>::new(&ctx, &services::velocity_command(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    tracing::info!("pioneer ready");
    let mut refused = 0u64;
    let exit = participant.run(&ctx, |tick| -> Result<(), UgvError> {
        let now = tick.sim_time_ns;
        while let Some(reference) = references.receive(&ctx, now)? {
            let command = Vector4::new(reference.vx, reference.vy, 0.0, 0.0);
            if let Err(reason) = link.offer(now, reference.header.stamp_ns, command) {
                refused += 1;
                tracing::debug!(sim_time_s = now as f64 * 1e-9, %reason, "reference not acted upon");
            }
        }
        let (action, changed) = link.update(now);
        if let Some(mode) = changed {
            tracing::warn!(sim_time_s = now as f64 * 1e-9, ?mode, "datalink failsafe: stopped");
        }
        let reference = action.ground_reference();
        let (v, omega) = unicycle_command(
            &Vector2::new(reference[0], reference[1]),
            CONTROL_POINT_M,
            &limits,
        );
        drive.send(
            VelocityCommand {
                frame: CommandFrame::Body.into(),
                vx: v,
                yaw_rate: omega,
                ..VelocityCommand::default()
            },
            now,
        )?;
        Ok(())
    })?;
    tracing::info!(refused, references = ?references.counts(), "link accounting");
    Ok(exit)
}
