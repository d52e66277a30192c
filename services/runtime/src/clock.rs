//! The sim clock and lockstep, both sides.
//!
//! The world drives the clock ([`ClockDriver`]). It starts once every participant has
//! joined (announced that its subscribers exist). Then, at tick k, it advances the physics to
//! `k · period`, publishes the sensor samples due, then publishes tick k. Every other
//! process follows it ([`Participant`]): on tick k it reads its inputs (already in its
//! buffers, as they were sent before the tick), computes, publishes its outputs, and in
//! lockstep mode acknowledges k. The world publishes tick k+1 only when every
//! registered participant acknowledged k, so a lockstep run goes as fast as the
//! machine allows and repeats exactly; a process stopped in a debugger freezes sim
//! time for everyone. In realtime mode the world paces ticks to the wall clock and
//! nobody waits.
//!
//! Wall time appears here only for what is about the machine, not the robots: pacing
//! realtime ticks, and heartbeats, which must keep beating while sim time is frozen.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use ipc_schema::{
    ClockMode, ClockTick, Heartbeat, LinkOverride, LockstepAck, ProcessState, services,
};

use crate::ports::{Publisher, Subscriber, Wakeup};
use crate::{ProcessContext, RuntimeError, source_id};

/// Wall-clock period of heartbeats (liveness, watched by the supervisor).
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);

/// How long the world waits for missing acknowledgements before it logs who is late.
const LATE_PARTICIPANT_REPORT: Duration = Duration::from_secs(5);

/// Why a clock loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockExit {
    /// The world published its final tick (end of the run).
    Finished,
    /// SIGINT or SIGTERM: the process should exit cleanly with status 0.
    Terminated,
}

/// Publishes this process's liveness.
pub struct HeartbeatSender {
    publisher: Publisher<Heartbeat>,
    sample: Heartbeat,
    last_sent: Option<Instant>,
}

impl HeartbeatSender {
    pub fn new(ctx: &ProcessContext) -> Result<Self, RuntimeError> {
        Ok(Self {
            publisher: Publisher::new(ctx, &services::heartbeat())?,
            sample: Heartbeat {
                process: ctx.fixed_name(),
                pid: std::process::id(),
                ..Heartbeat::default()
            },
            last_sent: None,
        })
    }

    /// Reports a lifecycle state now (e.g. [`ProcessState::Ready`] once services are up).
    pub fn report(&mut self, state: ProcessState, sim_time_ns: u64) -> Result<(), RuntimeError> {
        self.sample.state = state.into();
        self.publisher.send(self.sample, sim_time_ns)?;
        self.last_sent = Some(Instant::now());
        Ok(())
    }

    /// Beats if a heartbeat period has passed since the last one.
    pub fn beat_if_due(&mut self, sim_time_ns: u64) -> Result<(), RuntimeError> {
        if self
            .last_sent
            .is_none_or(|t| t.elapsed() >= HEARTBEAT_PERIOD)
        {
            let state = self.sample.state.value();
            self.report(state, sim_time_ns)?;
        }
        Ok(())
    }
}

/// A process that follows the world's clock.
pub struct Participant {
    clock: Subscriber<ClockTick>,
    clock_wakeup: Wakeup,
    /// Link rules the supervisor adds while the run goes (`lab fault`).
    overrides: Subscriber<LinkOverride>,
    acks: Publisher<LockstepAck>,
    heartbeat: HeartbeatSender,
    ack: LockstepAck,
    last_tick: Option<u64>,
    sim_time_ns: u64,
    /// An observer ([`ClockPlan::observers`]): the clock runs ahead of it, so it
    /// finding two ticks waiting is expected, not a missed tick.
    observer: bool,
}

impl Participant {
    /// A participant of an observer process (the recorder): see [`ClockPlan::observers`].
    pub fn observer(ctx: &ProcessContext) -> Result<Self, RuntimeError> {
        Ok(Self {
            observer: true,
            ..Self::new(ctx)?
        })
    }

    pub fn new(ctx: &ProcessContext) -> Result<Self, RuntimeError> {
        let clock_spec = services::clock();
        Ok(Self {
            clock: Subscriber::new(ctx, &clock_spec)?,
            clock_wakeup: Wakeup::new(ctx, &clock_spec)?,
            overrides: Subscriber::new(ctx, &services::link_overrides())?,
            acks: Publisher::new(ctx, &services::lockstep_ack())?,
            heartbeat: HeartbeatSender::new(ctx)?,
            ack: LockstepAck {
                participant: ctx.fixed_name(),
                ..LockstepAck::default()
            },
            last_tick: None,
            sim_time_ns: 0,
            observer: false,
        })
    }

    /// Announces that this process's services are up: to the supervisor (ready
    /// heartbeat) and to the world, which starts the clock only once every participant
    /// has joined, so that every participant sees the run from its first sample.
    /// Create every subscriber before calling this.
    pub fn ready(&mut self) -> Result<(), RuntimeError> {
        if let Some(delay) = injected_ready_delay() {
            tracing::warn!(?delay, "slow-start fault: reporting ready late");
            std::thread::sleep(delay);
        }
        self.ack.tick = LockstepAck::JOIN;
        self.acks.send(self.ack, self.sim_time_ns)?;
        self.heartbeat.report(ProcessState::Ready, self.sim_time_ns)
    }

    /// Runs `on_tick` for the world's ticks, acknowledging each in lockstep mode after
    /// `on_tick` returned (its outputs are published by then). When several ticks are
    /// waiting (the process was paused, or is slower than a realtime clock) only the
    /// newest runs, as a real-time controller that overran skips to the present; the
    /// skipped ticks are logged. A tick seen again (the clock's history after a
    /// reconnect) is not run twice.
    pub fn run<E: From<RuntimeError>>(
        &mut self,
        ctx: &ProcessContext,
        mut on_tick: impl FnMut(&ClockTick) -> Result<(), E>,
    ) -> Result<ClockExit, E> {
        let Self {
            clock,
            clock_wakeup,
            overrides,
            acks,
            heartbeat,
            ack,
            last_tick,
            sim_time_ns,
            observer,
        } = self;
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::iceoryx("waitset creation", e))?;
        let _clock_guard = waitset
            .attach_notification(clock_wakeup.listener())
            .map_err(|e| RuntimeError::iceoryx("waitset attach", e))?;
        loop {
            let woke = waitset
                .wait_and_process_once_with_timeout(
                    |_| CallbackProgression::Continue,
                    HEARTBEAT_PERIOD,
                )
                .map_err(|e| RuntimeError::iceoryx("waitset wait", e))?;
            // `Interrupt` is any signal that cut the wait short (SIGCONT after a pause
            // among them); SIGINT and SIGTERM show as a termination request next time.
            if woke == WaitSetRunResult::TerminationRequest {
                heartbeat.report(ProcessState::Stopping, *sim_time_ns)?;
                return Ok(ClockExit::Terminated);
            }
            clock_wakeup.clear()?;
            let mut newest: Option<ClockTick> = None;
            while let Some(tick) = clock.receive(ctx, *sim_time_ns)? {
                if last_tick.is_none_or(|last| tick.tick > last) {
                    newest = Some(tick);
                }
            }
            // A rule applies from the tick about to run.
            let starts_ns = newest.map_or(*sim_time_ns, |tick| tick.sim_time_ns);
            while let Some(rule) = overrides.receive(ctx, *sim_time_ns)? {
                match ctx.add_link_override(&rule, starts_ns) {
                    Ok(()) => tracing::warn!(
                        sim_time_s = starts_ns as f64 * 1e-9,
                        from = rule.from.as_str(),
                        to = rule.to.as_str(),
                        profile = rule.profile.as_str(),
                        "link changed by lab fault"
                    ),
                    Err(e) => tracing::error!("link change from lab fault refused: {e}"),
                }
            }
            if let Some(tick) = newest {
                if let Some(skipped) = last_tick.and_then(|last| (tick.tick - last).checked_sub(1))
                    && skipped > u64::from(*observer) * OBSERVER_LAG
                {
                    tracing::warn!(
                        skipped,
                        tick = tick.tick,
                        "ticks missed, running the newest"
                    );
                }
                *last_tick = Some(tick.tick);
                *sim_time_ns = tick.sim_time_ns;
                on_tick(&tick)?;
                if tick.mode == ClockMode::Lockstep {
                    ack.tick = tick.tick;
                    acks.send(*ack, tick.sim_time_ns)?;
                }
                if tick.final_tick.value() {
                    heartbeat.report(ProcessState::Stopping, *sim_time_ns)?;
                    return Ok(ClockExit::Finished);
                }
            }
            if last_tick.is_none() {
                // The world may not have been listening yet when this process joined
                // (it can start first): say it again until the clock starts.
                ack.tick = LockstepAck::JOIN;
                acks.send(*ack, *sim_time_ns)?;
            }
            heartbeat.beat_if_due(*sim_time_ns)?;
        }
    }
}

/// The wall-time delay of an injected slow start, if the supervisor set one.
fn injected_ready_delay() -> Option<Duration> {
    let text = std::env::var(crate::context::READY_DELAY_ENV).ok()?;
    match text.parse::<u64>() {
        Ok(ms) => Some(Duration::from_millis(ms)),
        Err(_) => {
            tracing::error!(%text, "{} is not a number of milliseconds", crate::context::READY_DELAY_ENV);
            None
        }
    }
}

/// How many ticks the clock may run ahead of an observer ([`ClockPlan::observers`]).
const OBSERVER_LAG: u64 = 1;

/// The supervisor's name as a lockstep participant (at its fault barriers).
pub const SUPERVISOR: &str = "lab";

/// How the world's clock runs.
#[derive(Debug, Clone, Default)]
pub struct ClockPlan {
    pub mode: ClockMode,
    pub tick_period_ns: u64,
    /// The last tick (the run's duration), or `None` to run until terminated.
    pub final_tick: Option<u64>,
    /// Processes whose acknowledgement every lockstep tick waits for.
    pub participants: Vec<String>,
    /// Ticks whose acknowledgement also waits for the supervisor ([`SUPERVISOR`]):
    /// it injects the process faults scheduled there while the lab stands still.
    pub fault_barriers: Vec<u64>,
    /// Paused participants: `(name, paused after tick, resumed at tick)`; the ticks in
    /// between do not wait for them.
    pub pauses: Vec<(String, u64, u64)>,
    /// Participants that only read the run (the recorder): tick k waits for their
    /// acknowledgement of tick k − 1 or later, not of k itself, so their work overlaps
    /// the next tick instead of lengthening this one. They still miss nothing: at
    /// most two ticks' samples wait in their buffers.
    pub observers: Vec<String>,
}

impl ClockPlan {
    /// Whether `tick` waits for participant `index` ([`Self::participants`]).
    fn awaits(&self, index: usize, tick: u64) -> bool {
        let name = &self.participants[index];
        !self
            .pauses
            .iter()
            .any(|(paused, after, resume)| paused == name && *after < tick && tick < *resume)
    }

    /// The oldest acknowledgement of participant `index` that satisfies `tick`.
    fn oldest_accepted(&self, index: usize, tick: u64) -> u64 {
        let observer = self.observers.contains(&self.participants[index]);
        if observer && tick != LockstepAck::JOIN {
            tick.saturating_sub(OBSERVER_LAG)
        } else {
            tick
        }
    }

    /// Whether `tick` waits for the supervisor.
    fn awaits_supervisor(&self, tick: u64) -> bool {
        self.fault_barriers.binary_search(&tick).is_ok()
    }
}

/// The world's side of the clock.
pub struct ClockDriver {
    acks_wakeup: Wakeup,
    core: DriverCore,
}

/// Everything of the driver but the wake-up listener, which the WaitSet borrows.
struct DriverCore {
    plan: ClockPlan,
    clock: Publisher<ClockTick>,
    acks: Subscriber<LockstepAck>,
    heartbeat: HeartbeatSender,
    /// `(source id, participant index)`, sorted by source id.
    participant_ids: Vec<(u64, usize)>,
    acked: Vec<bool>,
    /// Per participant, the newest tick it acknowledged (observers are awaited
    /// by it).
    newest_ack: Vec<Option<u64>>,
}

impl ClockDriver {
    pub fn new(ctx: &ProcessContext, plan: ClockPlan) -> Result<Self, RuntimeError> {
        let acks_spec = services::lockstep_ack();
        // The supervisor comes last, after the participants proper.
        let mut participant_ids: Vec<(u64, usize)> = plan
            .participants
            .iter()
            .map(String::as_str)
            .chain([SUPERVISOR])
            .enumerate()
            .map(|(index, name)| (source_id(name), index))
            .collect();
        participant_ids.sort_unstable();
        Ok(Self {
            acks_wakeup: Wakeup::new(ctx, &acks_spec)?,
            core: DriverCore {
                acked: vec![false; plan.participants.len() + 1],
                newest_ack: vec![None; plan.participants.len() + 1],
                clock: Publisher::new(ctx, &services::clock())?,
                acks: Subscriber::new(ctx, &acks_spec)?,
                heartbeat: HeartbeatSender::new(ctx)?,
                participant_ids,
                plan,
            },
        })
    }

    /// Announces that the world's services are up.
    pub fn ready(&mut self) -> Result<(), RuntimeError> {
        self.core.heartbeat.report(ProcessState::Ready, 0)
    }

    /// Runs the clock: for each tick k, `step(k, sim_time_ns)` advances the world to
    /// that time and publishes what is due; then tick k is published and, in
    /// lockstep, acknowledged by every participant before k+1.
    pub fn run<E: From<RuntimeError>>(
        &mut self,
        ctx: &ProcessContext,
        mut step: impl FnMut(u64, u64) -> Result<(), E>,
    ) -> Result<ClockExit, E> {
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::iceoryx("waitset creation", e))?;
        let Self { acks_wakeup, core } = self;
        let _acks_guard = waitset
            .attach_notification(acks_wakeup.listener())
            .map_err(|e| RuntimeError::iceoryx("waitset attach", e))?;
        // Samples sent before a participant has subscribed never reach it: the clock
        // starts only when every participant has joined.
        if let Some(exit) = core.await_acks(ctx, &waitset, acks_wakeup, LockstepAck::JOIN, 0)? {
            return Ok(exit);
        }
        let started = Instant::now();
        let period = core.plan.tick_period_ns;
        for tick in 0.. {
            let sim_time_ns = tick * period;
            step(tick, sim_time_ns)?;
            let final_tick = core.plan.final_tick == Some(tick);
            let sample = ClockTick {
                tick,
                sim_time_ns,
                tick_period_ns: period,
                mode: core.plan.mode.into(),
                final_tick: final_tick.into(),
                ..ClockTick::default()
            };
            core.clock.send(sample, sim_time_ns)?;
            let exit = match core.plan.mode {
                ClockMode::Lockstep => {
                    core.await_acks(ctx, &waitset, acks_wakeup, tick, sim_time_ns)?
                }
                ClockMode::Realtime => {
                    let due = started + Duration::from_nanos((tick + 1) * period);
                    core.await_wall_time(&waitset, acks_wakeup, due, sim_time_ns)?
                }
            };
            if let Some(exit) = exit {
                return Ok(exit);
            }
            if final_tick {
                // The last beat: what ends an external world's run for the supervisor.
                core.heartbeat.report(ProcessState::Stopping, sim_time_ns)?;
                return Ok(ClockExit::Finished);
            }
        }
        unreachable!("the tick counter does not end")
    }
}

impl DriverCore {
    /// Waits until every participant acknowledged `tick` (an observer: the tick
    /// before it or later; for [`LockstepAck::JOIN`]: joined); `Some` on termination.
    fn await_acks(
        &mut self,
        ctx: &ProcessContext,
        waitset: &WaitSet<ipc::Service>,
        wakeup: &Wakeup,
        tick: u64,
        sim_time_ns: u64,
    ) -> Result<Option<ClockExit>, RuntimeError> {
        let supervisor = self.plan.participants.len();
        // The oldest tick each participant's acknowledgement may be of (the
        // supervisor's must be of this one).
        let oldest: Vec<u64> = (0..supervisor)
            .map(|index| self.plan.oldest_accepted(index, tick))
            .chain([tick])
            .collect();
        for (index, acked) in self.acked.iter_mut().enumerate() {
            let awaited = if index == supervisor {
                tick != LockstepAck::JOIN && self.plan.awaits_supervisor(tick)
            } else {
                tick == LockstepAck::JOIN || self.plan.awaits(index, tick)
            };
            let answered = self.newest_ack[index].is_some_and(|t| oldest[index] <= t && t <= tick);
            *acked = !awaited || answered;
        }
        let mut pending = self.acked.iter().filter(|acked| !**acked).count();
        let mut waiting_since = Instant::now();
        loop {
            while let Some(ack) = self.acks.receive(ctx, sim_time_ns)? {
                if ack.tick == LockstepAck::JOIN && tick != LockstepAck::JOIN {
                    // A participant (re)joined mid-run, e.g. a restarted one: hand it the
                    // tick it has to acknowledge now rather than at the next timeout.
                    self.clock.serve_late_subscribers()?;
                    continue;
                }
                if ack.tick > tick {
                    continue;
                }
                if let Ok(found) = self
                    .participant_ids
                    .binary_search_by_key(&ack.header.source, |&(id, _)| id)
                {
                    let index = self.participant_ids[found].1;
                    if ack.tick != LockstepAck::JOIN {
                        self.newest_ack[index] = self.newest_ack[index].max(Some(ack.tick));
                    }
                    if ack.tick >= oldest[index] && !self.acked[index] {
                        self.acked[index] = true;
                        pending -= 1;
                    }
                }
            }
            if pending == 0 {
                return Ok(None);
            }
            if waiting_since.elapsed() >= LATE_PARTICIPANT_REPORT {
                let late: Vec<&str> = self
                    .plan
                    .participants
                    .iter()
                    .map(String::as_str)
                    .chain([SUPERVISOR])
                    .zip(&self.acked)
                    .filter(|(_, acked)| !**acked)
                    .map(|(name, _)| name)
                    .collect();
                if tick == LockstepAck::JOIN {
                    tracing::warn!(?late, "waiting for participants to join");
                } else {
                    tracing::warn!(tick, ?late, "lockstep waiting for participants");
                }
                waiting_since = Instant::now();
            }
            match self.wait(waitset, wakeup, HEARTBEAT_PERIOD, sim_time_ns)? {
                Wake::Terminate => return Ok(Some(ClockExit::Terminated)),
                // Nobody answered for a while: a participant may have joined (or
                // restarted) after the tick was sent. Hand it the clock's history.
                Wake::Timeout => self.clock.serve_late_subscribers()?,
                Wake::Event => {}
            }
        }
    }

    /// Waits until the wall clock reaches `due`; `Some` on termination.
    fn await_wall_time(
        &mut self,
        waitset: &WaitSet<ipc::Service>,
        wakeup: &Wakeup,
        due: Instant,
        sim_time_ns: u64,
    ) -> Result<Option<ClockExit>, RuntimeError> {
        loop {
            let now = Instant::now();
            if now >= due {
                self.heartbeat.beat_if_due(sim_time_ns)?;
                return Ok(None);
            }
            let timeout = (due - now).min(HEARTBEAT_PERIOD);
            if self.wait(waitset, wakeup, timeout, sim_time_ns)? == Wake::Terminate {
                return Ok(Some(ClockExit::Terminated));
            }
        }
    }

    /// One WaitSet wait.
    fn wait(
        &mut self,
        waitset: &WaitSet<ipc::Service>,
        wakeup: &Wakeup,
        timeout: Duration,
        sim_time_ns: u64,
    ) -> Result<Wake, RuntimeError> {
        let mut woken = false;
        let result = waitset
            .wait_and_process_once_with_timeout(
                |_| {
                    woken = true;
                    CallbackProgression::Continue
                },
                timeout,
            )
            .map_err(|e| RuntimeError::iceoryx("waitset wait", e))?;
        wakeup.clear()?;
        self.heartbeat.beat_if_due(sim_time_ns)?;
        // An interrupted wait (any signal) is not a termination: see `Participant::run`.
        if result == WaitSetRunResult::TerminationRequest {
            self.heartbeat.report(ProcessState::Stopping, sim_time_ns)?;
            return Ok(Wake::Terminate);
        }
        Ok(if woken { Wake::Event } else { Wake::Timeout })
    }
}

/// Why a wait returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wake {
    Event,
    Timeout,
    Terminate,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_observer_may_answer_the_tick_before_and_others_only_the_tick_itself() {
        let plan = ClockPlan {
            participants: vec!["drone".into(), "recorder".into()],
            observers: vec!["recorder".into()],
            ..ClockPlan::default()
        };
        assert_eq!(plan.oldest_accepted(0, 7), 7);
        assert_eq!(plan.oldest_accepted(1, 7), 6);
        // The first tick has no tick before it; joining is joining.
        assert_eq!(plan.oldest_accepted(1, 0), 0);
        assert_eq!(
            plan.oldest_accepted(1, LockstepAck::JOIN),
            LockstepAck::JOIN
        );
    }

    #[test]
    fn a_paused_participant_is_not_awaited_between_its_pause_and_resume() {
        let plan = ClockPlan {
            participants: vec!["drone".into()],
            pauses: vec![("drone".into(), 10, 20)],
            fault_barriers: vec![10, 20],
            ..ClockPlan::default()
        };
        assert!(plan.awaits(0, 10));
        assert!(!plan.awaits(0, 11) && !plan.awaits(0, 19));
        assert!(plan.awaits(0, 20));
        assert!(plan.awaits_supervisor(20) && !plan.awaits_supervisor(15));
    }
}
