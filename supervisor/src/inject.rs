//! The scenario's process faults, injected by the supervisor on the world's clock.
//!
//! In lockstep the world stops at the end of each fault's tick until the supervisor
//! acknowledges it ([`runtime::clock::SUPERVISOR`]); the supervisor waits until
//! every other participant has acknowledged that tick, so all of them sit idle
//! between two ticks, injects the faults, then acknowledges. A kill therefore lands
//! at the same point of every run with the seed, and the run repeats exactly. In
//! realtime the faults fire as soon as the supervisor sees their tick, and are logged
//! at the tick it saw.

use std::collections::BTreeSet;

use ipc_schema::{LockstepAck, services};
use runtime::ports::{Publisher, Subscriber};
use runtime::{ProcessContext, RuntimeError};
use scenario::{ClockMode, ProcessFault, ProcessFaultKind};

/// What the supervisor must do to one process now.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Kill,
    Terminate,
    Stop,
    Continue,
    /// The next `times` starts crash during start-up (after this kill).
    CrashLoop {
        times: u32,
    },
    /// The next start reports ready late.
    SlowStart {
        delay_ms: u64,
    },
}

/// One injected fault, as `faults.jsonl` records it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Injected {
    pub t_ns: u64,
    pub tick: u64,
    /// The process, or the link (`FROM -> TO`) of a live link fault.
    pub process: String,
    pub fault: &'static str,
    /// The `[[faults]]` entry, or `lab fault` for a live one.
    pub field: String,
}

pub struct Injector {
    mode: ClockMode,
    tick_period_ns: u64,
    faults: Vec<ProcessFault>,
    /// Ticks at which the supervisor acts, in order; `next` is the first not done.
    barriers: Vec<u64>,
    next: usize,
    /// Lockstep participants; paused ones are not awaited (as the world does).
    participants: Vec<String>,
    acks: Subscriber<LockstepAck>,
    ack_publisher: Publisher<LockstepAck>,
    acked: BTreeSet<String>,
    /// Barriers done whose acknowledgement waits until their faults are applied.
    unacked: Vec<u64>,
    /// Whether the paused processes resuming at the current barrier were continued.
    continued: bool,
    /// Slow starts not yet handed out, in time order.
    slow_starts: Vec<ProcessFault>,
    pub injected: Vec<Injected>,
}

impl Injector {
    pub fn new(
        ctx: &ProcessContext,
        mode: ClockMode,
        tick_period_ns: u64,
        faults: Vec<ProcessFault>,
        participants: Vec<String>,
    ) -> Result<Self, RuntimeError> {
        // Slow starts only change the next launch: the clock does not stop for them.
        let mut barriers: Vec<u64> = faults
            .iter()
            .flat_map(|fault| match fault.kind {
                ProcessFaultKind::SlowStart { .. } => vec![],
                ProcessFaultKind::Pause { resume_tick } => vec![fault.tick, resume_tick],
                _ => vec![fault.tick],
            })
            .collect();
        barriers.sort_unstable();
        barriers.dedup();
        let (slow_starts, faults) = faults
            .into_iter()
            .partition(|f| matches!(f.kind, ProcessFaultKind::SlowStart { .. }));
        Ok(Self {
            mode,
            tick_period_ns,
            faults,
            barriers,
            next: 0,
            participants,
            acks: Subscriber::new(ctx, &services::lockstep_ack())?,
            ack_publisher: Publisher::new(ctx, &services::lockstep_ack())?,
            acked: BTreeSet::new(),
            unacked: Vec::new(),
            continued: false,
            slow_starts,
            injected: Vec::new(),
        })
    }

    /// The slow starts due at `tick` (those at tick 0 apply to the initial launch).
    pub fn slow_starts_due(&mut self, tick: u64) -> Vec<(String, Action)> {
        let due = self
            .slow_starts
            .iter()
            .take_while(|f| f.tick <= tick)
            .count();
        let due: Vec<ProcessFault> = self.slow_starts.drain(..due).collect();
        due.into_iter()
            .map(|fault| {
                let ProcessFaultKind::SlowStart { delay_s } = fault.kind else {
                    unreachable!("only slow starts are kept here")
                };
                self.record(tick, &fault.process, "slow_start", &fault.field);
                let delay_ms = (delay_s * 1e3).round() as u64;
                (fault.process, Action::SlowStart { delay_ms })
            })
            .collect()
    }

    /// The actions due now that the world's clock shows `tick`, or none while the
    /// participants are still finishing the barrier tick.
    pub fn due(
        &mut self,
        ctx: &ProcessContext,
        tick: u64,
    ) -> Result<Vec<(String, Action)>, RuntimeError> {
        let mut actions = Vec::new();
        while let Some(&barrier) = self.barriers.get(self.next) {
            if barrier > tick {
                break;
            }
            // Resumed processes first: the barrier tick waits for them too.
            if !self.continued {
                self.continued = true;
                let resumed: Vec<(String, String)> = self
                    .faults
                    .iter()
                    .filter(|f| matches!(f.kind, ProcessFaultKind::Pause { resume_tick } if resume_tick == barrier))
                    .map(|f| (f.process.clone(), f.field.clone()))
                    .collect();
                for (process, field) in resumed {
                    self.record(tick, &process, "continue", &field);
                    actions.push((process, Action::Continue));
                }
            }
            if self.mode == ClockMode::Lockstep && !self.all_acked(ctx, barrier)? {
                return Ok(actions);
            }
            for fault in self.faults.iter().filter(|f| f.tick == barrier) {
                let action = match fault.kind {
                    ProcessFaultKind::Kill => Action::Kill,
                    ProcessFaultKind::Terminate => Action::Terminate,
                    ProcessFaultKind::Pause { .. } => Action::Stop,
                    ProcessFaultKind::CrashLoop { times } => Action::CrashLoop { times },
                    ProcessFaultKind::SlowStart { .. } => unreachable!("kept apart"),
                };
                actions.push((fault.process.clone(), action));
            }
            let recorded: Vec<(String, &'static str, String)> = self
                .faults
                .iter()
                .filter(|f| f.tick == barrier)
                .map(|f| (f.process.clone(), fault_name(f.kind), f.field.clone()))
                .collect();
            for (process, name, field) in recorded {
                self.record(tick, &process, name, &field);
            }
            if self.mode == ClockMode::Lockstep {
                self.unacked.push(barrier);
            }
            self.acked.clear();
            self.continued = false;
            self.next += 1;
        }
        Ok(actions)
    }

    /// Acknowledges the barriers of [`Self::due`]'s actions; call it once they are
    /// applied (a killed process reaped, a paused one stopped): the world goes on.
    pub fn acknowledge(&mut self, ctx: &ProcessContext) -> Result<(), RuntimeError> {
        for barrier in std::mem::take(&mut self.unacked) {
            let ack = LockstepAck {
                participant: ctx.fixed_name(),
                tick: barrier,
                ..LockstepAck::default()
            };
            self.ack_publisher
                .send(ack, barrier * self.tick_period_ns)?;
        }
        Ok(())
    }

    /// Records a fault at `tick`, the clock's tick when it was applied: its barrier
    /// in lockstep, where the clock waits for it; in realtime possibly later.
    fn record(&mut self, tick: u64, process: &str, fault: &'static str, field: &str) {
        self.injected.push(Injected {
            t_ns: tick * self.tick_period_ns,
            tick,
            process: process.to_owned(),
            fault,
            field: field.to_owned(),
        });
    }

    /// Whether every participant the world awaits at `tick` acknowledged it.
    fn all_acked(&mut self, ctx: &ProcessContext, tick: u64) -> Result<bool, RuntimeError> {
        while let Some(ack) = self.acks.receive(ctx, tick * self.tick_period_ns)? {
            if ack.tick == tick {
                self.acked.insert(ack.participant.as_str().to_owned());
            }
        }
        let paused = |name: &str| {
            self.faults.iter().any(|fault| {
                matches!(fault.kind, ProcessFaultKind::Pause { resume_tick }
                    if fault.process == name && fault.tick < tick && tick < resume_tick)
            })
        };
        Ok(self
            .participants
            .iter()
            .all(|name| paused(name) || self.acked.contains(name)))
    }
}

fn fault_name(kind: ProcessFaultKind) -> &'static str {
    match kind {
        ProcessFaultKind::Kill => "kill",
        ProcessFaultKind::Terminate => "terminate",
        ProcessFaultKind::Pause { .. } => "pause",
        ProcessFaultKind::CrashLoop { .. } => "crash_loop",
        ProcessFaultKind::SlowStart { .. } => "slow_start",
    }
}
