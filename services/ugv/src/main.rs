//! `ugv`: the onboard computer of one ground robot, the QBot 2e of
//! uav-ugv-leader-follower (§3.2.2, §3.4, §3.5). Each tick of the world's clock it
//! reads its motion-capture pose, its two forward ultrasonic rangers and the mission
//! server's orders (the drone's x-y to follow, Fig. 3.4), runs the follow-or-avoid
//! machine of `control::ugv_avoidance` (straight at the target; a ranger closer than
//! 0.3 m marks the obstacle in the wavefront grid and the robot drives the planned
//! path around it) under the command-age gate and the stale-input stop of
//! `control::failsafe`, and publishes (v, ω) (eq. 3.5) to its body in the world.
//!
//! With `kind = "position-hold"` control instead, the target is the setpoint's x-y
//! (the fixed goals of the obstacle tests of §4.2, Table 4.1), with no orders and no
//! order failsafe.
//!
//! With `kind = "station"` control (a Pioneer 3-DX of ugv-uav-path-following-landing,
//! `station.rs`), it drives on a ground station's velocity references instead.
//!
//! The robot knows obstacles only from its rangers: the scenario's obstacle list is
//! the world's and is never read here.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::failsafe::UgvAction;
use control::ugv_avoidance::{UgvInputs, UgvUpdate};
use control::ugv_onboard::{Goal, Order, UgvOnboard, UgvOnboardConfig};
use control::wavefront::{Pose2, WavefrontPlanner};
use ipc_schema::{
    CommandFrame, MissionCommand, MissionCommandKind, MocapPose, UltrasonicRanges,
    UltrasonicReturn, VelocityCommand, services,
};
use nalgebra::{Point2, Quaternion, UnitQuaternion};
use runtime::clock::{ClockExit, Participant};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessArgs, ProcessContext, RuntimeError};
use scenario::{Control, Scenario, VehicleModel};

#[derive(Parser)]
#[command(about = "A ground robot's onboard computer")]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// The scenario file; this robot is the vehicle named like the process.
    #[arg(long)]
    scenario: PathBuf,
}

mod station;

#[derive(Debug, thiserror::Error)]
enum UgvError {
    #[error("{0}")]
    Scenario(String),
    #[error(transparent)]
    ScenarioFile(#[from] scenario::ScenarioErrors),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

fn main() -> ExitCode {
    let args = Args::parse();
    runtime::process_main(
        &args.process,
        || run(&args),
        |e| matches!(e, UgvError::Scenario(_) | UgvError::ScenarioFile(_)),
    )
}

/// The measurable span of the rangers [m] (HC-SR04: 2–400 cm).
#[derive(Debug, Clone, Copy)]
struct RangerSpan {
    min_m: f64,
    max_m: f64,
}

/// The onboard computer's step and its rangers' span, configured from the scenario.
fn onboard(scenario: &Scenario, name: &str) -> Result<(UgvOnboard, Option<RangerSpan>), UgvError> {
    let fail = |message: String| UgvError::Scenario(format!("vehicle {name:?}: {message}"));
    let vehicle = scenario
        .vehicle(name)
        .ok_or_else(|| UgvError::Scenario(format!("the scenario has no vehicle named {name:?}")))?;
    if vehicle.model != VehicleModel::Qbot2e {
        return Err(fail(format!(
            "the ugv process drives the QBot 2e (its avoidance is sized for its 35 cm base); {:?} has no controller yet",
            vehicle.model
        )));
    }
    let goal = match vehicle.control {
        Some(Control::Mission { .. }) => Goal::Orders,
        Some(Control::PositionHold { setpoint, .. }) => {
            Goal::Fixed(Point2::new(setpoint[0], setpoint[1]))
        }
        Some(_) => {
            return Err(fail(
                "a ground robot follows the mission server's orders (kind = \"mission\") or drives to a point (kind = \"position-hold\")".into(),
            ));
        }
        None => return Err(fail("no [vehicles.control] table".into())),
    };
    if vehicle.sensors.mocap.is_none() {
        return Err(fail(
            "the robot follows the drone on motion capture: fit [vehicles.sensors.mocap]".into(),
        ));
    }
    let failsafe = &vehicle.failsafe;
    let [order_stale, pose_stale] = failsafe.ugv_stale_stops();
    let step = UgvOnboard::new(UgvOnboardConfig {
        goal,
        avoidance: vehicle.ugv_avoidance(&scenario.world.bounds),
        command_age: failsafe.command_age(),
        order_stale,
        pose_stale,
    })
    .map_err(|e| fail(e.to_string()))?;
    let rangers = vehicle.sensors.ultrasonic.map(|u| RangerSpan {
        min_m: u.min_m,
        max_m: u.max_m,
    });
    if rangers.is_none() {
        tracing::warn!("no [vehicles.sensors.ultrasonic]: the robot cannot see obstacles");
    }
    Ok((step, rangers))
}

/// What an order asks of a ground robot: follow the drone's x-y, or stand still
/// (hold, mission end, or an order for a flying vehicle: takeoff, land).
fn order(command: &MissionCommand) -> Order {
    match command.kind.value() {
        MissionCommandKind::GotoWaypoint => {
            Order::Follow(Point2::new(command.target[0], command.target[1]))
        }
        _ => Order::Stop,
    }
}

/// A planar pose from a mocap sample; `None` when the body was not tracked.
fn tracked_pose(sample: &MocapPose) -> Option<Pose2> {
    if !sample.valid.value() {
        return None;
    }
    let [w, x, y, z] = sample.pose.orientation;
    let (_, _, yaw) = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).euler_angles();
    let [px, py, _] = sample.pose.position;
    Some(Pose2::new(px, py, yaw))
}

/// A ranger's reading as the avoidance takes it: the range of an echo, `None`
/// without one. The world flags both a target closer than the minimum range (range
/// pinned to the minimum) and no echo (pinned to the maximum) as not valid; the
/// pinned value tells them apart, and a too-close target reads as the minimum.
fn echo(reading: &UltrasonicReturn, span: RangerSpan) -> Option<f64> {
    let range = f64::from(reading.range_m);
    if !range.is_finite() {
        None
    } else if reading.valid.value() {
        Some(range)
    } else if (range - span.min_m).abs() < (span.max_m - range).abs() {
        Some(span.min_m)
    } else {
        None
    }
}

/// (left, right) from a sample, in mounting order (left first).
fn left_right(sample: &UltrasonicRanges, span: RangerSpan) -> (Option<f64>, Option<f64>) {
    let n = (sample.len as usize).min(sample.rangers.len());
    let at = |i: usize| (i < n).then(|| echo(&sample.rangers[i], span)).flatten();
    (at(0), at(1))
}

/// What the run did, for the exit summary.
#[derive(Debug, Default)]
struct Tally {
    orders_accepted: u64,
    /// Orders not acted upon, by [`control::failsafe::StaleReason::name`].
    orders_rejected: BTreeMap<&'static str, u64>,
    /// Ticks the rangers read below the trigger distance.
    triggered_ticks: u64,
    /// Rising edges of the trigger.
    triggers: u64,
    obstacle_cells_marked: usize,
    replans: u64,
    plan_failures: u64,
    mode_transitions: u64,
    /// Drive → stop changes of the stale-input stop.
    stale_stops: u64,
    rejected_inputs: u64,
    /// Whether the last step was triggered.
    triggered: bool,
}

impl Tally {
    /// Counts and logs what one avoidance step did: the trigger's rising edge,
    /// obstacle marks, plans and their failures, mode transitions.
    fn record(
        &mut self,
        sim_time_s: f64,
        inputs: &UgvInputs,
        update: &UgvUpdate,
        planner: &WavefrontPlanner,
    ) {
        let Pose2 { x, y, yaw } = inputs.pose;
        let (left_m, right_m) = (inputs.left_range_m, inputs.right_range_m);
        if update.triggered {
            self.triggered_ticks += 1;
            if !self.triggered {
                self.triggers += 1;
                let mode = update.mode;
                tracing::info!(
                    sim_time_s,
                    x,
                    y,
                    yaw,
                    ?left_m,
                    ?right_m,
                    ?mode,
                    "avoidance triggered"
                );
            }
        }
        self.triggered = update.triggered;
        if update.new_obstacle_cells > 0 {
            self.obstacle_cells_marked += update.new_obstacle_cells;
            let (cells, total) = (update.new_obstacle_cells, planner.obstacle_cell_count());
            tracing::info!(
                sim_time_s,
                x,
                y,
                yaw,
                ?left_m,
                ?right_m,
                cells,
                total,
                "obstacle marked"
            );
        }
        if update.replanned {
            self.replans += 1;
            tracing::info!(
                sim_time_s,
                path_cells = planner.path().len(),
                "path planned"
            );
        }
        if let Some(error) = update.plan_error {
            self.plan_failures += 1;
            tracing::warn!(sim_time_s, x, y, %error, "no path: stopped");
        }
        if let Some(t) = update.transition {
            self.mode_transitions += 1;
            let target = [inputs.target.x, inputs.target.y];
            tracing::info!(
                sim_time_s, from = ?t.from, to = ?t.to, x, y, ?target,
                "avoidance mode"
            );
        }
    }
}

fn run(args: &Args) -> Result<ClockExit, UgvError> {
    let scenario = Scenario::from_path(&args.scenario)?;
    let name = &args.process.name;
    if let Some(vehicle) = scenario.vehicle(name)
        && matches!(vehicle.control, Some(Control::Station {}))
    {
        return station::run(&args.process, &scenario, vehicle);
    }
    let (mut onboard, rangers) = onboard(&scenario, name)?;
    let goal = onboard.goal();
    let mut ctx = ProcessContext::new(&args.process)?;
    ctx.join_lab_network(&scenario);
    let mut mocap = Subscriber::<MocapPose>::new(&ctx, &services::mocap(name))?;
    let mut ultrasonic = rangers
        .map(|_| Subscriber::<UltrasonicRanges>::new(&ctx, &services::ultrasonic(name)))
        .transpose()?;
    let mut orders = match goal {
        Goal::Orders => Some(Subscriber::<MissionCommand>::new(
            &ctx,
            &services::mission_command(name),
        )?),
        Goal::Fixed(_) => None,
    };
    let mut commands = Publisher::<VelocityCommand>::new(&ctx, &services::velocity_command(name))?;
    let mut participant = Participant::new(&ctx)?;
    participant.ready()?;
    let avoidance = onboard.avoidance().config();
    tracing::info!(
        variant = ?avoidance.variant,
        trigger_distance_m = avoidance.trigger_distance_m,
        ?goal,
        "ugv ready"
    );
    let mut tally = Tally::default();
    let exit = participant.run(&ctx, |tick| -> Result<(), UgvError> {
        let now = tick.sim_time_ns;
        let sim_time_s = now as f64 * 1e-9;
        let dt_s = tick.tick_period_ns as f64 * 1e-9;
        let pose = mocap.latest(&ctx, now)?.as_ref().and_then(tracked_pose);
        // A ping holds until the next one (16–20 Hz against the 100 Hz tick).
        let ranges = match (ultrasonic.as_mut(), rangers) {
            (Some(subscriber), Some(span)) => subscriber
                .latest(&ctx, now)?
                .map(|sample| left_right(&sample, span)),
            _ => None,
        };
        while let Some(command) = match orders.as_mut() {
            Some(orders) => orders.receive(&ctx, now)?,
            None => None,
        } {
            match onboard.offer_order(now, command.header.stamp_ns, order(&command)) {
                Ok(changed) => {
                    tally.orders_accepted += 1;
                    if changed {
                        let (kind, target) = (command.kind.value(), command.target);
                        tracing::info!(sim_time_s, ?kind, ?target, "order");
                    }
                }
                Err(reason) => {
                    *tally.orders_rejected.entry(reason.name()).or_default() += 1;
                    tracing::debug!(sim_time_s, %reason, "order not acted upon");
                }
            }
        }
        let step = onboard.step(now, dt_s, pose, ranges);
        for change in step.stale_changes.into_iter().flatten() {
            let input = change.input.name();
            match change.action {
                UgvAction::Drive => tracing::info!(sim_time_s, input, "inputs fresh: driving"),
                UgvAction::Stop(stale) if change.had_acted => {
                    tally.stale_stops += 1;
                    tracing::warn!(sim_time_s, input, ?stale, "stale input: stopped");
                }
                UgvAction::Stop(stale) => {
                    tracing::info!(sim_time_s, input, ?stale, "waiting for input")
                }
            }
        }
        match &step.avoidance {
            Some(Ok((inputs, update))) => {
                tally.record(sim_time_s, inputs, update, onboard.avoidance().planner());
            }
            Some(Err((inputs, error))) => {
                tally.rejected_inputs += 1;
                tracing::error!(sim_time_s, %error, ?inputs, "inputs rejected: stopped");
            }
            None => {}
        }
        let sample = VelocityCommand {
            frame: CommandFrame::Body.into(),
            vx: step.command.v_mps,
            yaw_rate: step.command.omega_radps,
            ..VelocityCommand::default()
        };
        commands.send(sample, now)?;
        Ok(())
    })?;
    let planner = onboard.avoidance().planner();
    tracing::info!(
        mode = ?onboard.avoidance().mode(),
        last_pose = ?onboard.pose(),
        last_order = ?onboard.order(),
        orders_accepted = tally.orders_accepted,
        orders_rejected = ?tally.orders_rejected,
        triggers = tally.triggers,
        triggered_ticks = tally.triggered_ticks,
        obstacle_cells_marked = tally.obstacle_cells_marked,
        obstacle_cells = planner.obstacle_cell_count(),
        replans = tally.replans,
        plan_failures = tally.plan_failures,
        mode_transitions = tally.mode_transitions,
        stale_stops = tally.stale_stops,
        rejected_inputs = tally.rejected_inputs,
        "summary"
    );
    tracing::info!(stale = ?tally.orders_rejected, "mission orders not acted upon");
    tracing::info!(mocap = ?mocap.counts(), orders = ?orders.as_ref().map(|o| o.counts()), "link accounting");
    Ok(exit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_too_close_target_is_an_echo_and_no_echo_is_none() {
        let span = RangerSpan {
            min_m: 0.02,
            max_m: 4.0,
        };
        let reading = |range_m: f32, valid: bool| UltrasonicReturn {
            range_m,
            valid: valid.into(),
            ..UltrasonicReturn::default()
        };
        assert_eq!(echo(&reading(0.25, true), span), Some(0.25f32 as f64));
        assert_eq!(echo(&reading(0.02, false), span), Some(0.02));
        assert_eq!(echo(&reading(4.0, false), span), None);
        assert_eq!(echo(&reading(f32::NAN, true), span), None);
        let mut sample = UltrasonicRanges {
            len: 1,
            ..UltrasonicRanges::default()
        };
        sample.rangers[0] = reading(0.1, true);
        sample.rangers[1] = reading(0.1, true);
        assert_eq!(left_right(&sample, span), (Some(0.1f32 as f64), None));
    }

    #[test]
    fn yaw_comes_from_the_quaternion_and_untracked_poses_are_dropped() {
        let half = 0.5f64; // half of a 1 rad yaw
        let mut sample = MocapPose {
            valid: true.into(),
            ..MocapPose::default()
        };
        sample.pose.position = [1.0, -0.5, 0.0];
        sample.pose.orientation = [half.cos(), 0.0, 0.0, half.sin()];
        let pose = tracked_pose(&sample).unwrap();
        assert!((pose.yaw - 1.0).abs() < 1e-12 && pose.x == 1.0 && pose.y == -0.5);
        sample.valid = false.into();
        assert_eq!(tracked_pose(&sample), None);
    }
}
