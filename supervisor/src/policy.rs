//! Supervision policy, sans-IO: whether an exited process is restarted, after which
//! delay, when restarts escalate, and when a silent process has missed its liveness
//! deadline. Erlang/OTP and systemd semantics.
//!
//! Times are wall-clock offsets since the run started. Supervision is about OS
//! processes, not robots: in lockstep the sim clock stands still while a participant
//! is down, so sim time could never measure a backoff or a missed heartbeat.

use std::collections::VecDeque;
use std::time::Duration;

use scenario::{RestartPolicy, Supervision};

/// Longest supervision wait: the validator's limit on supervision durations.
pub const MAX_WAIT: Duration = Duration::from_secs(scenario::MAX_SUPERVISION_S);

/// A supervision duration in seconds as a [`Duration`], without panicking on a
/// value the validator would reject: saturates at [`MAX_WAIT`] (so `now + d`
/// cannot overflow either); negative and NaN give zero.
pub fn duration_s(seconds: f64) -> Duration {
    match Duration::try_from_secs_f64(seconds) {
        Ok(d) => d.min(MAX_WAIT),
        Err(_) if seconds > 0.0 => MAX_WAIT,
        Err(_) => Duration::ZERO,
    }
}

/// How a process ended, as far as its restart policy cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitKind {
    /// Exit status 0.
    Clean,
    /// A non-zero exit status or a signal the supervisor did not send.
    Abnormal,
    /// The supervisor killed it (liveness deadline missed): abnormal, restartable.
    KilledForLiveness,
}

/// What to do about an exited process.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Start the next incarnation after `delay`.
    Restart { delay: Duration },
    /// Leave it down: its policy does not restart this kind of exit.
    LeaveDown,
    /// Too many restarts in the period: stop the whole run and fail it.
    Escalate { restarts: usize, period: Duration },
}

/// The restart bookkeeping of one process.
#[derive(Debug, Clone)]
pub struct RestartTracker {
    policy: RestartPolicy,
    backoff_initial: Duration,
    backoff_max: Duration,
    max_restarts: usize,
    period: Duration,
    /// When recent restarts were decided, oldest first (within `period`).
    recent: VecDeque<Duration>,
    /// Restarts since the process last stayed up for a whole period (the first
    /// is immediate; the backoff doubles from the second).
    consecutive: u32,
    ready_since: Option<Duration>,
    total: usize,
}

impl RestartTracker {
    pub fn new(supervision: &Supervision) -> Self {
        Self {
            policy: supervision.restart,
            backoff_initial: duration_s(supervision.backoff_initial_s),
            backoff_max: duration_s(supervision.backoff_max_s),
            max_restarts: supervision.max_restarts as usize,
            period: duration_s(supervision.restart_period_s),
            recent: VecDeque::new(),
            consecutive: 0,
            ready_since: None,
            total: 0,
        }
    }

    /// Restarts decided so far.
    pub fn restarts(&self) -> usize {
        self.total
    }

    /// The process reported ready at `now`.
    pub fn on_ready(&mut self, now: Duration) {
        self.ready_since = Some(now);
    }

    /// The process exited at `now`.
    pub fn on_exit(&mut self, now: Duration, exit: ExitKind) -> Decision {
        let stayed_up = self
            .ready_since
            .take()
            .is_some_and(|since| now.saturating_sub(since) >= self.period);
        if stayed_up {
            self.consecutive = 0;
        }
        let restart = match self.policy {
            RestartPolicy::Permanent => true,
            RestartPolicy::Transient => exit != ExitKind::Clean,
            RestartPolicy::Temporary => false,
        };
        if !restart {
            return Decision::LeaveDown;
        }
        while self
            .recent
            .front()
            .is_some_and(|&t| now.saturating_sub(t) > self.period)
        {
            self.recent.pop_front();
        }
        if self.recent.len() >= self.max_restarts {
            return Decision::Escalate {
                restarts: self.recent.len(),
                period: self.period,
            };
        }
        self.recent.push_back(now);
        self.total += 1;
        // The first restart of a run of them is immediate, as OTP's; each further
        // one waits the backoff, doubled each time, up to its cap.
        let delay = match self.consecutive {
            0 => Duration::ZERO,
            n => self
                .backoff_initial
                .saturating_mul(2u32.saturating_pow(n - 1))
                .min(self.backoff_max),
        };
        self.consecutive = self.consecutive.saturating_add(1);
        Decision::Restart { delay }
    }
}

/// The liveness deadline of one process: it must beat at least every `deadline`.
#[derive(Debug, Clone)]
pub struct Liveness {
    deadline: Duration,
    last_beat: Duration,
}

impl Liveness {
    /// Watching starts at `now` (the process's start), as if it had just beaten.
    pub fn new(deadline: Duration, now: Duration) -> Self {
        Self {
            deadline,
            last_beat: now,
        }
    }

    pub fn on_beat(&mut self, now: Duration) {
        self.last_beat = self.last_beat.max(now);
    }

    /// How long it has been silent past its deadline, if it has missed it.
    pub fn missed(&self, now: Duration) -> Option<Duration> {
        let silent = now.saturating_sub(self.last_beat);
        (silent > self.deadline).then_some(silent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn supervision(restart: RestartPolicy) -> Supervision {
        Supervision {
            restart,
            backoff_initial_s: 0.1,
            backoff_max_s: 0.5,
            max_restarts: 3,
            restart_period_s: 10.0,
            ready_timeout_s: 10.0,
            heartbeat_deadline_s: 1.0,
            stop_grace_s: 3.0,
        }
    }

    fn secs(s: f64) -> Duration {
        Duration::from_secs_f64(s)
    }

    #[test]
    fn permanent_restarts_every_exit_transient_only_abnormal_ones_temporary_none() {
        let mut permanent = RestartTracker::new(&supervision(RestartPolicy::Permanent));
        assert!(matches!(
            permanent.on_exit(secs(1.0), ExitKind::Clean),
            Decision::Restart { .. }
        ));
        let mut transient = RestartTracker::new(&supervision(RestartPolicy::Transient));
        assert_eq!(
            transient.on_exit(secs(1.0), ExitKind::Clean),
            Decision::LeaveDown
        );
        assert!(matches!(
            transient.on_exit(secs(2.0), ExitKind::Abnormal),
            Decision::Restart { .. }
        ));
        assert!(matches!(
            transient.on_exit(secs(3.0), ExitKind::KilledForLiveness),
            Decision::Restart { .. }
        ));
        let mut temporary = RestartTracker::new(&supervision(RestartPolicy::Temporary));
        assert_eq!(
            temporary.on_exit(secs(1.0), ExitKind::Abnormal),
            Decision::LeaveDown
        );
        assert_eq!(temporary.restarts(), 0);
    }

    #[test]
    fn the_first_restart_is_immediate_then_the_backoff_doubles_to_its_cap() {
        let mut tracker = RestartTracker::new(&Supervision {
            max_restarts: 10,
            ..supervision(RestartPolicy::Permanent)
        });
        let delays: Vec<Duration> = (0..5)
            .map(
                |i| match tracker.on_exit(secs(f64::from(i)), ExitKind::Abnormal) {
                    Decision::Restart { delay } => delay,
                    other => panic!("{other:?}"),
                },
            )
            .collect();
        assert_eq!(
            delays,
            [secs(0.0), secs(0.1), secs(0.2), secs(0.4), secs(0.5)]
        );
    }

    #[test]
    fn more_restarts_than_the_intensity_within_the_period_escalate() {
        let mut tracker = RestartTracker::new(&supervision(RestartPolicy::Permanent));
        for t in [0.0, 1.0, 2.0] {
            assert!(matches!(
                tracker.on_exit(secs(t), ExitKind::Abnormal),
                Decision::Restart { .. }
            ));
        }
        assert_eq!(
            tracker.on_exit(secs(3.0), ExitKind::Abnormal),
            Decision::Escalate {
                restarts: 3,
                period: secs(10.0)
            }
        );
    }

    #[test]
    fn restarts_older_than_the_period_no_longer_count() {
        let mut tracker = RestartTracker::new(&supervision(RestartPolicy::Permanent));
        for t in [0.0, 1.0, 2.0] {
            tracker.on_exit(secs(t), ExitKind::Abnormal);
        }
        assert!(matches!(
            tracker.on_exit(secs(11.5), ExitKind::Abnormal),
            Decision::Restart { .. }
        ));
        assert_eq!(tracker.restarts(), 4);
    }

    #[test]
    fn a_process_that_stayed_up_a_whole_period_starts_its_backoff_over() {
        let mut tracker = RestartTracker::new(&supervision(RestartPolicy::Permanent));
        tracker.on_exit(secs(0.0), ExitKind::Abnormal);
        tracker.on_exit(secs(1.0), ExitKind::Abnormal);
        tracker.on_ready(secs(2.0));
        assert_eq!(
            tracker.on_exit(secs(13.0), ExitKind::Abnormal),
            Decision::Restart { delay: secs(0.0) }
        );
    }

    #[test]
    fn durations_saturate_instead_of_panicking() {
        assert_eq!(duration_s(1.5), secs(1.5));
        for huge in [1e30, 1e308, f64::INFINITY] {
            assert_eq!(duration_s(huge), MAX_WAIT);
        }
        for bad in [-1.0, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(duration_s(bad), Duration::ZERO);
        }
        let tracker = RestartTracker::new(&Supervision {
            backoff_max_s: 1e308,
            restart_period_s: 1e308,
            ..supervision(RestartPolicy::Permanent)
        });
        assert_eq!(tracker.period, MAX_WAIT);
    }

    #[test]
    fn liveness_is_missed_only_past_the_deadline_since_the_last_beat() {
        let mut liveness = Liveness::new(secs(1.0), secs(0.0));
        assert_eq!(liveness.missed(secs(1.0)), None);
        liveness.on_beat(secs(0.8));
        assert_eq!(liveness.missed(secs(1.7)), None);
        assert_eq!(liveness.missed(secs(2.0)), Some(secs(1.2)));
    }
}
